"""Independent remeshing to a fixed vertex count and the remeshed (non-template) DataModules."""
import numpy as np
import pytest
import torch
import trimesh
from torch_geometric.loader import DataLoader

from lit_meshwm.data.datamodules import RemeshedDataModule
from lit_meshwm.data.datasets import PackedMeshDataset, pack_meshes
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.data.remesh import (
    decimate_to_vertices,
    remesh_frames,
    remesh_to_vertices,
    subdivision,
    surface_defects,
)
from lit_meshwm.geometry import edges_from_faces

SMALL = dict(num_train=8, num_val=2, num_test=3, batch_size=4)


def test_closed_mesh_is_remeshed_to_exactly_1024_vertices_on_its_surface():
    verts, faces = synthetic.icosphere(2)  # 162 vertices
    v, f = remesh_to_vertices(verts, faces, 1024)
    m = trimesh.Trimesh(v, f, process=False)
    assert len(v) == 1024 and len(f) == 2044  # closed genus 0: F = 2V - 4
    assert m.is_watertight and m.is_winding_consistent and m.euler_number == 2
    assert np.abs(np.linalg.norm(v, axis=1) - 1).max() < 0.02  # still the unit sphere


def test_open_mesh_hits_the_vertex_count_exactly_whatever_its_boundary():
    verts, faces = synthetic.grid_patch(20)  # 400 vertices, an open square
    v, f = remesh_to_vertices(verts + np.array([0, 0, 1e-3]) * np.sin(verts[:, :1] * 7), faces, 1024)
    m = trimesh.Trimesh(v, f, process=False)
    assert len(v) == 1024 and len(m.outline().entities) == 1  # one boundary loop kept
    assert len(np.unique(f)) == 1024  # no unreferenced vertex


def test_shapes_of_one_template_get_their_own_connectivity():
    verts, faces = synthetic.icosphere(2)
    shapes = remesh_frames(synthetic.smooth_deformations(verts, 4, seed=0), faces, 1024, log_every=0)
    assert [len(v) for v, _ in shapes] == [1024] * 4
    assert len({f.tobytes() for _, f in shapes}) == 4


def test_shared_subdivision_keeps_the_geometry_and_counts():
    verts, faces = synthetic.icosphere(1)  # V 42, E 120, F 80
    sub = subdivision(42, faces, min_vertices=100)
    assert sub.num_vertices == 42 + 120 and sub.faces.shape == (320, 3)
    pos = sub.apply(verts)
    np.testing.assert_allclose(pos[:42], verts)
    area = trimesh.Trimesh(pos, sub.faces, process=False).area
    assert np.isclose(area, trimesh.Trimesh(verts, faces, process=False).area)


def test_decimating_to_more_vertices_than_the_mesh_has_is_refused():
    verts, faces = synthetic.icosphere(1)
    with pytest.raises(ValueError, match="more than 100"):
        decimate_to_vertices(verts, faces, 100)


def test_packed_meshes_rebuild_the_same_sorted_edges_and_batch():
    verts, faces = synthetic.icosphere(1)
    meshes = [(verts * (i + 1) + i, faces) for i in range(3)]
    ds = PackedMeshDataset(pack_meshes(meshes)).subset([2, 0])
    assert len(ds) == 2 and not ds.template
    d = ds[0]
    assert torch.equal(d.edge_index, edges_from_faces(d.face, 42))
    assert d.face.dtype == torch.long and abs(float((d.pos.max(0).values - d.pos.min(0).values).max()) - 1) < 1e-6
    torch.testing.assert_close(d.pos * d.scale + d.center, torch.tensor(meshes[2][0], dtype=torch.float32))
    batch = next(iter(DataLoader(ds, batch_size=2)))
    assert batch.num_graphs == 2 and batch.edge_index.max() < batch.num_nodes


def test_remeshed_hand_is_a_cached_non_template_set_of_1024_vertex_shapes(tmp_path):
    dm = RemeshedDataModule("hand", cache_dir=str(tmp_path), **SMALL)
    dm.setup()
    assert dm.name == "hand_remeshed" and dm.data_source == "stand-in"
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 8, "val": 2, "test": 3}
    shapes = [dm.splits[k][i] for k in ("train", "test") for i in range(2)]
    assert all(d.pos.shape == (1024, 3) for d in shapes) and not dm.splits["train"].template
    assert len({d.face.numpy().tobytes() for d in shapes}) == 4  # every shape its own faces
    assert all(surface_defects(d.face.t().numpy()) == 0 for d in shapes)
    assert [c["built"] for c in dm.cache_info] == [True, True]
    again = RemeshedDataModule("hand", cache_dir=str(tmp_path), **SMALL)
    again.setup()
    assert [c["built"] for c in again.cache_info] == [False, False]
    torch.testing.assert_close(again.splits["test"][2].pos, dm.splits["test"][2].pos)
    other = RemeshedDataModule("hand", target_vertices=900, cache_dir=str(tmp_path), **SMALL)
    other.setup()
    assert [c["built"] for c in other.cache_info] == [False, True]  # same source, new remeshing
    assert other.splits["val"][0].pos.shape == (900, 3)


def test_remeshed_asiadragon_remeshes_the_closed_boundary_surface(tmp_path):
    dm = RemeshedDataModule("asiadragon", cache_dir=str(tmp_path), num_train=3, num_val=1, num_test=1,
                            source_frames="standin")
    dm.setup()
    d = dm.splits["train"][1]
    m = trimesh.Trimesh(d.pos.numpy(), d.face.t().numpy(), process=False)
    assert d.pos.shape == (1024, 3) and d.face.shape == (3, 2044)
    assert m.is_watertight and m.euler_number == 2
