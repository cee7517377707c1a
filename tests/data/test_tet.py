"""Vega .veg reading/writing and tet-mesh connectivity (tiny meshes written by the tests)."""
import numpy as np
import pytest
import torch
import trimesh

from lit_meshwm.data import MeshFileError
from lit_meshwm.data.tet import (
    boundary_faces,
    orient_tets,
    read_veg,
    signed_volumes,
    tet_edge_index,
    tet_faces,
    write_veg,
)
from lit_meshwm.geometry import edges_from_tets, faces_from_tets

# two tets glued on the triangle (1, 2, 3): 5 vertices, 9 edges, 7 distinct triangles
VERTS = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]])
TETS = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])

VEG = """# Vega mesh file.
# 5 vertices, 2 elements

*VERTICES
5 3 0 0
1 0 0 0
2, 1, 0, 0
3 0 1 0
4 0 0 1
5 1 1 1

*ELEMENTS
TET
2 4 0
1 1 2 3 4
2 2 3 4 5

*MATERIAL defaultMaterial
ENU, 1000, 1e6, 0.45

*REGION
allElements, defaultMaterial
"""


def write(path, text):
    path.write_text(text)
    return path


def test_veg_reader_gives_0_based_tets_and_ignores_material_blocks(tmp_path):
    mesh = read_veg(write(tmp_path / "two.veg", VEG))
    np.testing.assert_allclose(mesh.vertices, VERTS)
    np.testing.assert_array_equal(mesh.tets, TETS)
    assert mesh.num_vertices == 5 and mesh.num_tets == 2


def test_written_veg_reads_back_identically(tmp_path):
    verts = np.random.default_rng(0).normal(size=(5, 3))
    mesh = read_veg(write_veg(tmp_path / "w.veg", verts, TETS))
    np.testing.assert_allclose(mesh.vertices, verts, rtol=1e-8)
    np.testing.assert_array_equal(mesh.tets, TETS)


def test_zero_based_veg_and_include_are_understood(tmp_path):
    write(tmp_path / "elements.veg", "*ELEMENTS\nTET\n2 4 0\n0 0 1 2 3\n1 1 2 3 4\n")
    text = "*VERTICES\n5 3 0 0\n" + "".join(f"{i} {x} {y} {z}\n" for i, (x, y, z) in enumerate(VERTS))
    mesh = read_veg(write(tmp_path / "main.veg", text + "*INCLUDE elements.veg\n"))
    np.testing.assert_array_equal(mesh.tets, TETS)


@pytest.mark.parametrize("text,problem", [
    (VEG.replace("5 1 1 1\n", ""), "truncated: *VERTICES declares 5 entries, found 4"),
    (VEG.replace("2 2 3 4 5\n", ""), "truncated: *ELEMENTS TET declares 2 entries, found 1"),
    (VEG[: VEG.index("*ELEMENTS")], "no *ELEMENTS"),
    (VEG.replace("TET", "CUBIC"), "only TET"),
    (VEG.replace("2 2 3 4 5", "2 2 3 4 9"), "out of range"),
    (VEG.replace("2 2 3 4 5", "2 2 3 4 4"), "repeats a vertex"),
    (VEG.replace("5 1 1 1", "5 1 nan 1"), "NaN"),
    ("", "empty"),
])
def test_bad_veg_files_raise_one_line_errors_naming_the_file(tmp_path, text, problem):
    path = write(tmp_path / "bad.veg", text)
    with pytest.raises(MeshFileError) as info:
        read_veg(path)
    msg = str(info.value)
    assert str(path) in msg and problem in msg and "\n" not in msg


def test_missing_veg_file_is_a_mesh_file_error(tmp_path):
    with pytest.raises(MeshFileError, match="no such file"):
        read_veg(tmp_path / "absent.veg")


def test_tet_graph_has_every_tet_edge_in_both_directions():
    ei = tet_edge_index(TETS, 5)
    assert ei.shape == (2, 2 * 9)  # 6 + 6 edges, 3 shared
    assert torch.equal(ei, edges_from_tets(torch.from_numpy(TETS).t()))
    pairs = {tuple(p) for p in ei.t().tolist()}
    for t in TETS:
        for a in t:
            for b in t:
                if a != b:
                    assert (int(a), int(b)) in pairs


def test_tet_faces_are_four_triangles_per_tet_with_shared_ones_listed_twice():
    faces = tet_faces(TETS)
    assert faces.shape == (8, 3)
    assert torch.equal(torch.from_numpy(faces).t(), faces_from_tets(torch.from_numpy(TETS).t()))
    distinct = np.unique(np.sort(faces, 1), axis=0)
    assert len(distinct) == 7  # the glued triangle appears twice (once per tet)
    assert len(boundary_faces(TETS)) == 6


def test_oriented_tets_have_positive_volume_and_an_outward_closed_boundary():
    flipped = TETS[:, [1, 0, 2, 3]]
    assert (signed_volumes(VERTS, flipped) < 0).all()
    tets = orient_tets(VERTS, flipped)
    assert (signed_volumes(VERTS, tets) > 0).all()
    surface = trimesh.Trimesh(VERTS, boundary_faces(tets), process=False)
    assert surface.is_watertight and surface.is_winding_consistent and surface.volume > 0
    np.testing.assert_allclose(surface.volume, signed_volumes(VERTS, tets).sum())
