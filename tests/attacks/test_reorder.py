import pytest
import torch

from lit_meshwm.attacks.reorder import FaceReorder, VertexReorder
from lit_meshwm.geometry import edges_from_faces
from lit_meshwm.models import MeshExtractor

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


def face_set(mesh):
    """Faces as sets of oriented position triples (rotated so the smallest corner comes first)."""
    out = set()
    for f in mesh.face.t().tolist():
        tri = [tuple(mesh.pos[i].tolist()) for i in f]
        k = tri.index(min(tri))
        out.add(tuple(tri[k:] + tri[:k]))
    return out


def edge_set(mesh):
    return {(tuple(mesh.pos[i].tolist()), tuple(mesh.pos[j].tolist())) for i, j in mesh.edge_index.t().tolist()}


def assert_sorted_edges(mesh):
    n = mesh.pos.size(0)
    key = mesh.edge_index[0] * n + mesh.edge_index[1]
    assert bool((key[1:] > key[:-1]).all())


@pytest.mark.parametrize("shuffle_faces", [False, True])
def test_vertex_reorder_keeps_positions_faces_and_edges_as_sets(shuffle_faces, two_mesh_batch):
    out = VertexReorder(shuffle_faces)(two_mesh_batch, generator=gen())
    assert not torch.equal(out.pos, two_mesh_batch.pos)  # really permuted
    assert sorted(map(tuple, out.pos.tolist())) == sorted(map(tuple, two_mesh_batch.pos.tolist()))
    assert face_set(out) == face_set(two_mesh_batch)
    assert edge_set(out) == edge_set(two_mesh_batch)
    assert_sorted_edges(out)
    assert torch.equal(out.edge_index, edges_from_faces(out.face, out.pos.size(0)))


def test_vertex_reorder_keeps_every_vertex_in_its_own_mesh(two_mesh_batch):
    out = VertexReorder(shuffle_faces=True)(two_mesh_batch, generator=gen(1))
    assert torch.equal(out.batch, two_mesh_batch.batch) and torch.equal(out.ptr, two_mesh_batch.ptr)
    for g, part in enumerate(out.to_data_list()):
        orig = two_mesh_batch.get_example(g)
        assert face_set(part) == face_set(orig)
        assert part.face.min() >= 0 and part.face.max() < orig.num_nodes
    assert bool((out.batch[out.face[0]].diff() >= 0).all())  # faces stay grouped by mesh


def test_face_reorder_permutes_the_faces_only(two_mesh_batch):
    out = FaceReorder()(two_mesh_batch, generator=gen(2))
    assert torch.equal(out.pos, two_mesh_batch.pos) and torch.equal(out.edge_index, two_mesh_batch.edge_index)
    assert not torch.equal(out.face, two_mesh_batch.face)
    cols = lambda f: sorted(map(tuple, f.t().tolist()))  # noqa: E731
    assert cols(out.face) == cols(two_mesh_batch.face)
    assert bool((out.batch[out.face[0]].diff() >= 0).all())
    assert [d.face.size(1) for d in out.to_data_list()] == [80, 120]


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("attack", [VertexReorder(), VertexReorder(True), FaceReorder()], ids=repr)
def test_input_untouched_device_kept_and_gradients_flow(attack, device, two_mesh_batch):
    mesh = two_mesh_batch.to(device)
    mesh.pos = mesh.pos.clone().requires_grad_()
    before = [t.detach().clone() for t in (mesh.pos, mesh.face, mesh.edge_index)]
    out = attack(mesh, generator=gen(3))
    assert all(torch.equal(a.detach(), b) for a, b in zip((mesh.pos, mesh.face, mesh.edge_index), before))
    assert out.pos.device == mesh.pos.device and out.pos.dtype == mesh.pos.dtype
    out.pos.square().sum().backward()
    assert attack.differentiable and not attack.changes_topology
    assert torch.allclose(mesh.pos.grad, 2 * mesh.pos.detach())


def test_vertex_reorder_drops_a_cached_adjacency(icosphere):
    mesh = icosphere.clone()
    mesh.adj = torch.zeros(1)
    out = VertexReorder()(mesh, generator=gen())
    assert getattr(out, "adj", None) is None and mesh.adj is not None
    assert getattr(out, "batch", None) is None


def test_the_extractor_reads_the_same_message_after_reordering(two_mesh_batch):
    torch.manual_seed(0)
    ext = MeshExtractor(num_bits=8, hidden_channels=8, num_blocks=1).eval()
    out = VertexReorder(shuffle_faces=True)(two_mesh_batch, generator=gen(4))
    with torch.no_grad():
        a = ext(two_mesh_batch.pos, two_mesh_batch.edge_index, two_mesh_batch.batch, 2)
        b = ext(out.pos, out.edge_index, out.batch, 2)
    assert torch.allclose(a, b, atol=1e-5)


def test_repr_is_stable():
    assert repr(VertexReorder()) == "VertexReorder(shuffle_faces=False)"
    assert repr(FaceReorder()) == "FaceReorder()"
