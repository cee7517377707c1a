import pytest
import torch
from helpers import assert_close
from scipy.spatial.transform import Rotation

from lit_meshwm.geometry.frame import principal_frame, to_frame, unit_cube_frame, vectors_from_frame


def _cloud(seed):
    g = torch.Generator().manual_seed(seed)
    p = torch.randn(400, 3, generator=g) * torch.tensor([3.0, 2.0, 1.0])
    return p + 0.3 * p.pow(2)  # distinct variances and skewed: a well-defined frame


@pytest.mark.parametrize("seed", range(3))
def test_canonical_coordinates_are_similarity_and_order_invariant_per_mesh(seed):
    p = _cloud(seed)
    rot = torch.tensor(Rotation.random(random_state=seed).as_matrix(), dtype=torch.float32)
    order = torch.randperm(400, generator=torch.Generator().manual_seed(seed))
    q = (2.5 * p @ rot.T + torch.tensor([1.0, 2.0, 3.0]))[order]
    batch = torch.cat([torch.zeros(400, dtype=torch.long), torch.ones(400, dtype=torch.long)])
    pos = torch.cat([p, q])
    frame = principal_frame(pos, batch, 2)
    c, r, s = frame
    assert torch.allclose(torch.linalg.det(r), torch.ones(2), atol=1e-5)
    assert_close(r.transpose(1, 2) @ r, torch.eye(3).expand(2, 3, 3), atol=1e-5)
    canon = to_frame(pos, frame, batch)
    assert_close(canon[:400].pow(2).sum(-1).mean(), torch.tensor(1.0), atol=1e-5)  # unit RMS radius
    # the same point set, whatever its pose and order: compare sorted canonical coordinates
    a, b = canon[:400], canon[400:]
    assert_close(a[a[:, 0].argsort()], b[b[:, 0].argsort()], atol=1e-4)
    v = torch.randn(400, 3)
    w = vectors_from_frame(torch.cat([v, v]), frame, batch)
    assert_close(w[400:], 2.5 * w[:400] @ rot.T, atol=1e-4)  # canonical vectors come back in each pose


def test_frame_carries_no_gradient():
    p = _cloud(0).requires_grad_()
    c, r, s = principal_frame(p)
    assert not (c.requires_grad or r.requires_grad or s.requires_grad)
    to_frame(p, (c, r, s), torch.zeros(400, dtype=torch.long)).sum().backward()
    assert p.grad is not None


def test_unit_cube_frame_puts_each_mesh_of_a_batch_in_its_own_box_without_gradient_through_it():
    from lit_meshwm.watermark.refine import bbox_frame

    a, b = _cloud(0), 5.0 * _cloud(1) + 3.0
    pos = torch.cat([a, b]).requires_grad_(True)
    batch = torch.cat([torch.zeros(400, dtype=torch.long), torch.ones(400, dtype=torch.long)])
    out = unit_cube_frame(pos, batch, 2)
    for g, cloud in ((0, a), (1, b)):
        part = out[batch == g].detach()
        assert_close(part, bbox_frame(cloud), atol=1e-5)
        side = part.max(0).values - part.min(0).values
        assert float(side.max()) == pytest.approx(1.0)
        assert torch.allclose(part.max(0).values, -part.min(0).values, atol=1e-5)
    out.sum().backward()  # the frame is a constant: d out / d pos = 1 / scale per mesh
    scale_a = float((a.max(0).values - a.min(0).values).max())
    assert_close(pos.grad[:400], torch.full((400, 3), 1.0 / scale_a), atol=1e-6)


def test_local_frame_scalars_are_invariant_and_vectors_turn_with_each_mesh(icosphere):
    from lit_meshwm.geometry.frame import local_frame

    p = icosphere.pos.double() * torch.tensor([3.0, 2.0, 1.0], dtype=torch.float64)  # float64: exact checks
    p = p + 0.5 * p[:, [1, 2, 0]].pow(2)  # warped: on a scaled sphere every smooth band is parallel to the radius
    n, ei = p.size(0), icosphere.edge_index
    rot = torch.tensor(Rotation.random(random_state=1).as_matrix())
    shift = torch.tensor([1.0, 2.0, 3.0], dtype=torch.float64)
    pos = torch.cat([p, 2.5 * p @ rot.T + shift])  # a batch: the mesh and a turned copy
    batch = torch.arange(2).repeat_interleave(n)
    scalars, vectors, scale = local_frame(pos, torch.cat([ei, ei + n], dim=1), batch, 2)
    assert scalars.shape == (2 * n, 13) and vectors.shape == (2 * n, 3, 3)
    assert_close(scalars[n:], scalars[:n], atol=1e-9)
    assert_close(vectors[n:], vectors[:n] @ rot.T, atol=1e-9)
    assert_close(scale[1], 2.5 * scale[0], atol=1e-9)
    gram = vectors[:n] @ vectors[:n].transpose(1, 2)  # orthogonal, unit length except where undefined
    assert_close(gram - torch.diag_embed(gram.diagonal(dim1=1, dim2=2)), torch.zeros(n, 3, 3, dtype=torch.float64),
                 atol=1e-9)
    lengths = gram.diagonal(dim1=1, dim2=2)
    assert bool((lengths <= 1 + 1e-9).all()) and bool((lengths[:, 0] > 1 - 1e-9).all())
    assert float((lengths[:, 1] > 1 - 1e-9).double().mean()) > 0.25  # e_2 fades out only near the axes
    mirrored, _, _ = local_frame(p * torch.tensor([-1.0, 1.0, 1.0], dtype=torch.float64), ei)
    sign = torch.ones(13, dtype=torch.float64)
    sign[[6, 12]] = -1  # the triple product and the Laplacian along e_3 = e_1 x e_2 are pseudo-scalars
    assert_close(mirrored, scalars[:n] * sign, atol=1e-9)
