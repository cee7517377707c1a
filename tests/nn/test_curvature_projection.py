import math

import pytest
import torch
from torch_geometric.data import Batch

import lit_meshwm.nn.curvature_projection as projection
from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.geometry import mean_adjacency
from lit_meshwm.losses.curvature import vertex_curvature
from lit_meshwm.models import MeshEmbedder
from lit_meshwm.nn import curvature_null


def smooth_field(mesh, rms, seed=0, smoothing=3):
    """A smooth random displacement of vertex RMS ``rms`` (a watermark-like field, not white noise)."""
    d = torch.randn(mesh.pos.shape, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    adj = mean_adjacency(mesh.edge_index, mesh.num_nodes).to(torch.float64)
    for _ in range(smoothing):
        d = adj @ d
    return d * rms / d.norm(dim=-1).pow(2).mean().sqrt()


def l_cur(mesh, d):
    pos = mesh.pos.double()
    return float((vertex_curvature(pos + d, mesh.face, mesh.edge_index)
                  - vertex_curvature(pos, mesh.face, mesh.edge_index)).pow(2).mean())


@pytest.fixture
def torus64():
    return mesh_to_data(*synthetic.torus(16, 8))


def test_projection_removes_the_curvature_change(torus64):
    d = smooth_field(torus64, 0.02)
    out = curvature_null(d, torus64.pos.double(), torus64.face, torus64.edge_index, steps=3, cg_iters=60)
    before, after = l_cur(torus64, d), l_cur(torus64, out)
    assert before > 1e-3
    assert after < 1e-3 * before
    # the nearest such displacement: it keeps most of the field
    assert (out - d).norm() < 0.6 * d.norm()


def test_zero_steps_and_rigid_motions_are_left_alone(torus64):
    d = smooth_field(torus64, 0.02)
    assert curvature_null(d, torus64.pos, torus64.face, torus64.edge_index, steps=0) is d
    c, s = math.cos(0.3), math.sin(0.3)
    rot = torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    pos = torus64.pos.double()
    rigid = pos @ rot.T + torch.tensor([0.1, -0.2, 0.05], dtype=torch.float64) - pos  # keeps every curvature
    out = curvature_null(rigid, pos, torus64.face, torus64.edge_index, steps=2, cg_iters=30)
    torch.testing.assert_close(out, rigid, rtol=0, atol=1e-9)


def test_gradient_is_the_projection_onto_the_null_space(torus64):
    pos = torus64.pos.double()
    d = smooth_field(torus64, 0.02).requires_grad_(True)
    out = curvature_null(d, pos, torus64.face, torus64.edge_index, steps=3, cg_iters=100)
    g = torch.randn(out.shape, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    (pg,) = torch.autograd.grad(out, d, g)

    def cur(x):
        return vertex_curvature(x, torus64.face, torus64.edge_index)

    x = (pos + out).detach()
    jg = torch.autograd.functional.jvp(cur, x, g)[1]
    jpg = torch.autograd.functional.jvp(cur, x, pg)[1]
    assert jpg.norm() < 1e-3 * jg.norm()  # the gradient keeps the curvature to first order
    assert float((pg * g).sum()) == pytest.approx(float((pg * pg).sum()), rel=1e-4)  # an orthogonal projection
    assert pg.norm() < g.norm()


def test_a_batch_is_one_system(two_mesh_batch):
    b = two_mesh_batch
    d = torch.cat([smooth_field(m, 0.02, seed=i) for i, m in enumerate(b.to_data_list())])
    out = curvature_null(d, b.pos.double(), b.face, b.edge_index, steps=3, cg_iters=60)
    for i, m in enumerate(b.to_data_list()):
        part = b.batch == i
        assert l_cur(m, out[part]) < 0.05 * l_cur(m, d[part])


def test_float32_is_close_to_float64(torus64):
    d = smooth_field(torus64, 0.02)
    out64 = curvature_null(d, torus64.pos.double(), torus64.face, torus64.edge_index, 2, 60)
    out32 = curvature_null(d.float(), torus64.pos.float(), torus64.face, torus64.edge_index, 2, 60)
    assert (out32.double() - out64).norm() < 1e-3 * d.norm()


def test_embedder_option(icosphere):
    b = Batch.from_data_list([icosphere, icosphere])
    msg = torch.randint(0, 2, (2, 8), generator=torch.Generator().manual_seed(0)).float()
    kwargs = dict(num_bits=8, hidden_channels=16, num_blocks=1, num_agg_blocks=1, message_mode="carrier",
                  displacement_rms=0.02)
    torch.manual_seed(0)
    plain = MeshEmbedder(**kwargs).eval()
    null = MeshEmbedder(**kwargs, curvature_null=3)
    null.load_state_dict(plain.state_dict())
    null.eval()
    with pytest.raises(ValueError, match="needs the faces"):
        null(b.pos, b.edge_index, msg, b.batch)
    with pytest.raises(ValueError, match="projects a displacement"):
        MeshEmbedder(num_bits=8, curvature_null=2)
    with torch.no_grad():
        raw = plain(b.pos, b.edge_index, msg, b.batch) - b.pos
        out = null(b.pos, b.edge_index, msg, b.batch, face=b.face) - b.pos
    mesh = Batch.from_data_list([icosphere, icosphere])
    assert l_cur(mesh, out.double()) < 0.01 * l_cur(mesh, raw.double())
    # trainable through it: the message gradient reaches the embedder's weights
    null.train()
    loss = (null(b.pos, b.edge_index, msg, b.batch, face=b.face) - b.pos).pow(2).sum()
    loss.backward()
    grads = [p.grad for p in null.to_xyz.parameters()]
    assert grads and all(g is not None and g.abs().sum() > 0 for g in grads)


def test_closed_form_jacobian_matches_autograd(torus64, two_mesh_batch):
    from lit_meshwm.nn.curvature_projection import _operators, _Pattern

    for mesh in (torus64, two_mesh_batch):
        x = mesh.pos.double() + smooth_field(mesh, 0.02)
        jt, j, _ = _operators(x, mesh.face, mesh.edge_index, _Pattern(mesh.face, mesh.edge_index, len(x)))

        def f(y):
            return vertex_curvature(y, mesh.face, mesh.edge_index)

        g = torch.Generator().manual_seed(2)
        u = torch.randn(x.shape, generator=g, dtype=torch.float64)
        v = torch.randn(len(x), generator=g, dtype=torch.float64)
        torch.testing.assert_close(j(u), torch.autograd.functional.jvp(f, x, u)[1], rtol=1e-9, atol=1e-9)
        torch.testing.assert_close(jt(v), torch.autograd.functional.vjp(f, x, v)[1], rtol=1e-9, atol=1e-9)


def test_no_vertex_moves_farther_than_its_edges_per_step(torus64, monkeypatch):
    pos = torus64.pos.double()
    row, col = torus64.edge_index
    degree = torch.bincount(row, minlength=pos.size(0))
    reach = pos.new_zeros(pos.size(0)).index_add(0, row, (pos[col] - pos[row]).norm(dim=-1)) / degree
    d = 0.5 * reach.unsqueeze(-1) * torch.randn(pos.shape, generator=torch.Generator().manual_seed(1), dtype=pos.dtype)

    def correction(steps):
        out = curvature_null(d, pos, torus64.face, torus64.edge_index, steps=steps, cg_iters=60)
        return float(((out - d).norm(dim=-1) / reach).max())

    assert correction(1) <= 1 + 1e-9 and correction(3) <= 3 + 1e-9
    monkeypatch.setattr(projection, "TRUST", math.inf)  # the untrusted Gauss-Newton step throws vertices away
    assert correction(1) > 1.5
