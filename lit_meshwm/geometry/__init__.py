"""Mesh maths, one copy of each piece.

- Differentiable, parameter-free maths on PyG tensors ``(pos (N, 3), face (3, F), edge_index (2, E))``:
  :mod:`~lit_meshwm.geometry.adjacency` (mean adjacency, sparse products), :mod:`~lit_meshwm.geometry.edges`
  (edges from faces or tets), :mod:`~lit_meshwm.geometry.frame` (unit-cube, principal and local frames),
  :mod:`~lit_meshwm.geometry.normalize`, :mod:`~lit_meshwm.geometry.normals`.
- Mesh preparation in numpy on ``(vertices (V, 3), faces (F, 3))``, the layout of mesh files:
  :mod:`~lit_meshwm.geometry.mesh` (seams, compaction, clustering, field transfer) and
  :mod:`~lit_meshwm.geometry.coarsen` (connectivity-only coarsening, the proxy of large meshes) and
  :mod:`~lit_meshwm.geometry.subdivision` (undoing one step of midpoint or Loop subdivision), with
  :mod:`~lit_meshwm.geometry.cache` (values of a connectivity kept for the next read).

The tensor functions are exported here lazily, so that the numpy modules import without torch (the
default, invisible embedding never loads it).
"""
from importlib import import_module

_TENSOR_API = {
    "mean_adjacency": "adjacency", "neighbour_mean": "adjacency", "spmm": "adjacency",
    "transpose_symmetric": "adjacency", "edges_from_faces": "edges", "edges_from_tets": "edges",
    "faces_from_tets": "edges", "local_frame": "frame", "principal_frame": "frame", "to_frame": "frame",
    "unit_cube_frame": "frame",
    "vectors_from_frame": "frame", "Normalization": "normalize", "normalize_unit_cube": "normalize",
    "face_normals": "normals", "vertex_normals": "normals",
}

__all__ = sorted(_TENSOR_API)


def __getattr__(name: str):
    if name in _TENSOR_API:
        return getattr(import_module(f"lit_meshwm.geometry.{_TENSOR_API[name]}"), name)
    raise AttributeError(f"module 'lit_meshwm.geometry' has no attribute {name!r}")
