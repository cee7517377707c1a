import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from lit_meshwm.attacks.topology import Simplification, Subdivision, merge_meshes, simplify_with_map, split_meshes
from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.geometry import edges_from_faces

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


def assert_consistent(out, num_graphs):
    """batch/ptr/face/edge_index agree with each other and never join two meshes."""
    n = out.pos.size(0)
    counts = torch.bincount(out.batch, minlength=num_graphs)
    assert out.ptr.tolist() == [0] + torch.cumsum(counts, 0).tolist() and out.num_graphs == num_graphs
    assert bool((out.batch.diff() >= 0).all()) and out.num_nodes == n
    assert out.face.min() >= 0 and out.face.max() < n
    assert bool((out.batch[out.face] == out.batch[out.face[0]]).all())  # faces inside one mesh
    assert torch.equal(out.edge_index, edges_from_faces(out.face, n))  # rebuilt, sorted by row
    assert bool((out.batch[out.edge_index[0]] == out.batch[out.edge_index[1]]).all())


@pytest.fixture
def sphere_and_torus():
    return Batch.from_data_list([mesh_to_data(*synthetic.icosphere(2)), mesh_to_data(*synthetic.torus(16, 8))])


@pytest.mark.parametrize("ratio", [0.1, 0.5, 0.9])
def test_simplification_removes_about_the_requested_fraction_per_mesh(ratio, sphere_and_torus):
    out = Simplification()(sphere_and_torus, strength=ratio)
    assert_consistent(out, 2)
    for before, after in zip(sphere_and_torus.to_data_list(), out.to_data_list()):
        target = (1 - ratio) * before.face.size(1)
        assert abs(after.face.size(1) - target) <= 0.05 * before.face.size(1) + 2
        assert after.pos.size(0) < before.pos.size(0)


@pytest.mark.parametrize(
    "attack, strength", [(Simplification(), 0.5), (Subdivision("midpoint"), 1), (Subdivision("loop"), 1)], ids=str
)
def test_a_batch_gives_the_same_meshes_as_each_mesh_alone(attack, strength, sphere_and_torus):
    out = attack(sphere_and_torus, strength=strength)
    assert_consistent(out, 2)
    for part, mesh in zip(out.to_data_list(), sphere_and_torus.to_data_list()):
        alone = attack(mesh, strength=strength)
        assert getattr(alone, "batch", None) is None
        assert torch.equal(part.pos, alone.pos) and torch.equal(part.face, alone.face)
        assert torch.equal(part.edge_index, alone.edge_index)


@pytest.mark.parametrize("attack, identity", [(Simplification(), 0.0), (Subdivision(), 0)], ids=str)
def test_identity_strength_returns_the_same_mesh(attack, identity, two_mesh_batch):
    out = attack(two_mesh_batch, strength=identity)
    assert torch.equal(out.pos, two_mesh_batch.pos) and torch.equal(out.face, two_mesh_batch.face)
    assert torch.equal(out.edge_index, two_mesh_batch.edge_index) and torch.equal(out.ptr, two_mesh_batch.ptr)


def test_midpoint_subdivision_of_an_icosphere_has_the_exact_counts():
    mesh = mesh_to_data(*synthetic.icosphere(1))  # 42 vertices, 120 edges, 80 faces
    out = Subdivision("midpoint")(mesh, strength=1)
    assert out.pos.size(0) == 42 + 120 and out.face.size(1) == 4 * 80
    assert torch.equal(out.pos[:42], mesh.pos)  # original vertices kept in place
    ei = mesh.edge_index[:, mesh.edge_index[0] < mesh.edge_index[1]]
    mids = sorted(map(tuple, ((mesh.pos[ei[0]] + mesh.pos[ei[1]]) / 2).tolist()))
    assert np.allclose(sorted(map(tuple, out.pos[42:].tolist())), mids, atol=1e-6)


def test_loop_subdivision_smooths_and_handles_an_open_boundary(grid, icosphere):
    out = Subdivision("loop")(icosphere, strength=1)
    assert out.pos.size(0) == 162 + 480 and out.face.size(1) == 4 * 320
    assert not torch.allclose(out.pos[:162], icosphere.pos)  # Loop moves the old vertices
    patch = Subdivision("loop")(grid, strength=1)
    assert patch.face.size(1) == 4 * grid.face.size(1) and torch.isfinite(patch.pos).all()


def test_two_iterations_quadruple_twice(two_mesh_batch):
    out = Subdivision("midpoint", iterations=2)(two_mesh_batch)
    assert out.face.size(1) == 16 * two_mesh_batch.face.size(1)
    assert_consistent(out, 2)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("attack", [Simplification(), Subdivision("loop")], ids=repr)
def test_input_untouched_dtype_and_device_kept(attack, device, two_mesh_batch):
    mesh = two_mesh_batch.to(device)
    mesh.pos = mesh.pos.double()
    before = [t.clone() for t in (mesh.pos, mesh.face, mesh.edge_index, mesh.batch)]
    out = attack(mesh, generator=torch.Generator().manual_seed(0))
    assert all(torch.equal(a, b) for a, b in zip((mesh.pos, mesh.face, mesh.edge_index, mesh.batch), before))
    assert out.pos.dtype == torch.float64 and out.pos.device == mesh.pos.device
    assert out.face.device == mesh.pos.device and out.batch.device == mesh.pos.device
    assert attack.differentiable == isinstance(attack, Simplification) and attack.changes_topology


def test_simplification_gradient_is_the_mean_over_each_collapse(two_mesh_batch):
    mesh = two_mesh_batch.clone()
    mesh.pos = mesh.pos.double().requires_grad_(True)
    out = Simplification()(mesh, strength=0.3)
    plain = Simplification()(two_mesh_batch.clone(), strength=0.3)
    assert out.pos.size(0) == plain.pos.size(0) and torch.allclose(out.pos.detach().float(), plain.pos, atol=1e-5)
    weights = torch.randn(out.pos.size(0), 3, dtype=torch.float64)
    (out.pos * weights).sum().backward()
    # each input vertex's gradient: the weight of the output vertex it collapsed into / that collapse's size
    verts, faces = split_meshes(two_mesh_batch)[0]
    _, _, mapping = simplify_with_map(verts, faces, float(torch.tensor(0.3)))  # the strength as the layer sees it
    count = np.bincount(mapping)
    n0 = len(verts)
    expected = weights[: count.size].numpy()[mapping] / count[mapping][:, None]
    assert np.allclose(mesh.pos.grad[:n0].numpy(), expected)


def test_single_mesh_output_has_no_batch_and_drops_a_cached_adjacency(icosphere):
    mesh = icosphere.clone()
    mesh.adj = torch.zeros(1)
    out = Simplification()(mesh, strength=0.3)
    assert getattr(out, "batch", None) is None and getattr(out, "adj", None) is None
    assert out.num_nodes == out.pos.size(0) and out.pos.dtype == torch.float32


def test_split_and_merge_round_trip(two_mesh_batch):
    out = merge_meshes(two_mesh_batch, split_meshes(two_mesh_batch))
    for key in ("pos", "face", "edge_index", "batch", "ptr"):
        assert torch.equal(out[key], two_mesh_batch[key]), key


def test_sampled_strengths_cover_the_range_and_bad_values_raise(icosphere):
    s = Simplification().sample_strength(2000, torch.Generator().manual_seed(0))
    assert 0 <= float(s.min()) < 0.01 and 0.89 < float(s.max()) <= 0.9
    assert set(Subdivision(iterations=(0, 2)).sample_strength(200).tolist()) == {0.0, 1.0, 2.0}
    with pytest.raises(ValueError, match="ratio"):
        Simplification((0.0, 1.0))
    with pytest.raises(ValueError, match="ratio"):
        Simplification()(icosphere, strength=1.0)
    with pytest.raises(ValueError, match="scheme"):
        Subdivision("sqrt3")
    with pytest.raises(ValueError, match="integer"):
        Subdivision()(icosphere, strength=0.5)


def test_repr_is_stable():
    assert repr(Simplification()) == "Simplification(ratio=(0.0, 0.9))"
    assert repr(Subdivision("loop")) == "Subdivision(scheme='loop', iterations=1)"
    assert repr(Subdivision(iterations=(1, 2))) == "Subdivision(scheme='midpoint', iterations=(1, 2))"
