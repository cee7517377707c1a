"""Differentiable, parameter-free mesh maths on ``(pos, face, edge_index)``: the single source of mesh maths."""
from lit_meshwm.geometry.adjacency import mean_adjacency, neighbour_mean, spmm, transpose_symmetric
from lit_meshwm.geometry.edges import edges_from_faces, edges_from_tets, faces_from_tets
from lit_meshwm.geometry.frame import principal_frame, to_frame, unit_cube_frame, vectors_from_frame
from lit_meshwm.geometry.normalize import Normalization, normalize_unit_cube
from lit_meshwm.geometry.normals import face_normals, vertex_normals

__all__ = [
    "Normalization",
    "edges_from_faces",
    "edges_from_tets",
    "face_normals",
    "faces_from_tets",
    "mean_adjacency",
    "neighbour_mean",
    "normalize_unit_cube",
    "principal_frame",
    "spmm",
    "to_frame",
    "transpose_symmetric",
    "unit_cube_frame",
    "vectors_from_frame",
    "vertex_normals",
]
