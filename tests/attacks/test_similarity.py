import math

import pytest
import torch
from helpers import assert_close

from lit_meshwm.attacks.similarity import (
    RandomAxisRotation,
    SimilarityTransform,
    Translation,
    UniformScaling,
    axis_angle_matrices,
    random_unit_vectors,
)

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


def fit_affine(src, dst):
    """``M (4, 3)`` with ``[src, 1] @ M = dst`` (least squares)."""
    a = torch.cat([src, torch.ones(src.size(0), 1, dtype=src.dtype)], 1).double()
    return torch.linalg.lstsq(a, dst.double()).solution


def rotation_angle_deg(rot):
    """Angle of a rotation matrix, well conditioned near 0 and 180 degrees."""
    skew = (rot - rot.t()) / 2
    sin = float(torch.stack([skew[2, 1], skew[0, 2], skew[1, 0]]).norm())
    return math.degrees(math.atan2(sin, (float(torch.trace(rot)) - 1) / 2))


@pytest.mark.parametrize(
    "attack, identity",
    [(UniformScaling(), 1.0), (Translation(), 0.0), (RandomAxisRotation(), 0.0),
     (SimilarityTransform(scale=(1.0, 1.0), distance=(0.0, 0.0)), 0.0)],
    ids=["UniformScaling", "Translation", "RandomAxisRotation", "SimilarityTransform"],
)
def test_identity_strength_returns_the_input(attack, identity, two_mesh_batch):
    out = attack(two_mesh_batch, strength=identity, generator=gen())
    assert_close(out.pos, two_mesh_batch.pos, atol=1e-6)
    assert torch.equal(out.face, two_mesh_batch.face) and torch.equal(out.batch, two_mesh_batch.batch)


def test_scaling_multiplies_every_norm_by_exactly_s(two_mesh_batch):
    out = UniformScaling()(two_mesh_batch, strength=1.7)
    assert_close(out.pos.norm(dim=-1), 1.7 * two_mesh_batch.pos.norm(dim=-1), rtol=1e-6)


def test_sampled_scales_cover_the_range_per_mesh(two_mesh_batch):
    s = UniformScaling().sample_strength(4000, gen())
    assert 0.5 <= float(s.min()) < 0.52 and 1.98 < float(s.max()) <= 2.0
    out = UniformScaling()(two_mesh_batch, generator=gen(3))
    ratio = out.pos.norm(dim=-1) / two_mesh_batch.pos.norm(dim=-1).clamp(min=1e-9)
    per_mesh = [ratio[two_mesh_batch.batch == g] for g in range(2)]
    assert all(float(r.std()) < 1e-5 for r in per_mesh)  # one factor per mesh
    assert abs(float(per_mesh[0].mean() - per_mesh[1].mean())) > 1e-3


def test_translation_has_exactly_the_requested_length_and_one_direction_per_mesh(two_mesh_batch):
    out = Translation()(two_mesh_batch, strength=0.3, generator=gen())
    delta = out.pos - two_mesh_batch.pos  # (N, 3)
    for g in range(2):
        d = delta[two_mesh_batch.batch == g]
        assert_close(d, d[:1].expand_as(d), atol=1e-6)
        assert abs(float(d[0].norm()) - 0.3) < 1e-6
    assert not torch.allclose(delta[0], delta[-1], atol=1e-3)


def test_random_unit_vectors_are_unit_and_spread():
    v = random_unit_vectors(2000, gen(), torch.zeros(1))
    assert_close(v.norm(dim=-1), torch.ones(2000), atol=1e-6)
    assert float(v.mean(0).norm()) < 0.1


def test_axis_angle_matrices_are_rotations_by_the_angle():
    axis = random_unit_vectors(5, gen(), torch.zeros(1, dtype=torch.float64))
    angle = torch.tensor([0.0, 0.3, 1.0, 2.0, math.pi], dtype=torch.float64)
    rot = axis_angle_matrices(axis, angle)
    eye = torch.eye(3, dtype=torch.float64).expand(5, 3, 3)
    assert_close(rot @ rot.transpose(1, 2), eye, atol=1e-12)
    assert_close(torch.linalg.det(rot), torch.ones(5, dtype=torch.float64), atol=1e-12)
    assert_close(torch.einsum("bij,bj->bi", rot, axis), axis, atol=1e-12)  # the axis is fixed
    assert_close(rot.diagonal(dim1=1, dim2=2).sum(-1), 1 + 2 * torch.cos(angle), atol=1e-12)


@pytest.mark.parametrize("degrees", [5.0, 90.0, 180.0])
def test_random_axis_rotation_rotates_by_exactly_the_strength(degrees, icosphere):
    out = RandomAxisRotation()(icosphere, strength=degrees, generator=gen(1))
    m = fit_affine(icosphere.pos, out.pos)
    assert float(m[3].abs().max()) < 1e-5  # about the origin
    assert abs(rotation_angle_deg(m[:3].t()) - degrees) < 1e-2
    assert_close(out.pos.norm(dim=-1), icosphere.pos.norm(dim=-1), atol=1e-5)


def test_similarity_transform_rotates_exactly_and_scales_translates_within_range(icosphere):
    for seed in range(4):
        out = SimilarityTransform()(icosphere, strength=60.0, generator=gen(seed))
        m = fit_affine(icosphere.pos, out.pos)
        lin = m[:3].t()  # s R
        s = float(torch.linalg.det(lin)) ** (1 / 3)
        assert 0.5 <= s <= 2.0
        assert_close(lin @ lin.t() / s**2, torch.eye(3, dtype=torch.float64), atol=1e-5)  # similarity
        assert abs(rotation_angle_deg(lin / s) - 60.0) < 1e-2
        assert float(m[3].norm()) <= 0.5 + 1e-5


def test_similarity_at_strength_zero_is_only_scale_and_translation(icosphere):
    out = SimilarityTransform()(icosphere, strength=0.0, generator=gen(2))
    lin = fit_affine(icosphere.pos, out.pos)[:3].t()
    s = float(lin[0, 0])
    assert_close(lin, s * torch.eye(3, dtype=torch.float64), atol=1e-5)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("attack", [UniformScaling(), Translation(), RandomAxisRotation(), SimilarityTransform()],
                         ids=lambda a: a.name)
def test_input_untouched_dtype_device_kept_and_gradients_flow(attack, device, two_mesh_batch):
    mesh = two_mesh_batch.to(device)
    mesh.pos = mesh.pos.double().requires_grad_()
    before = mesh.pos.detach().clone()
    out = attack(mesh, generator=gen(5))
    assert torch.equal(mesh.pos.detach(), before)
    assert out.pos.dtype == torch.float64 and out.pos.device == mesh.pos.device and out.pos.shape == before.shape
    out.pos.square().sum().backward()
    assert attack.differentiable and mesh.pos.grad is not None and float(mesh.pos.grad.abs().sum()) > 0


def test_a_batch_is_scaled_like_each_mesh_alone(two_mesh_batch):
    out = UniformScaling()(two_mesh_batch, strength=0.8)
    alone = [UniformScaling()(m, strength=0.8) for m in two_mesh_batch.to_data_list()]
    assert all(getattr(a, "batch", None) is None for a in alone)
    assert torch.equal(out.pos, torch.cat([a.pos for a in alone]))


def test_bad_ranges_raise_and_repr_is_stable():
    with pytest.raises(ValueError, match="scale"):
        UniformScaling((0.0, 2.0))
    with pytest.raises(ValueError, match="distance"):
        Translation((-1.0, 0.5))
    with pytest.raises(ValueError, match="scale"):
        SimilarityTransform(scale=(2.0, 1.0))
    assert repr(UniformScaling()) == "UniformScaling(scale=(0.5, 2.0))"
    assert repr(Translation()) == "Translation(distance=(0.0, 0.5))"
    assert repr(RandomAxisRotation()) == "RandomAxisRotation(degrees=(0.0, 180.0))"
    assert repr(SimilarityTransform()) == (
        "SimilarityTransform(degrees=(0.0, 180.0), scale=(0.5, 2.0), distance=(0.0, 0.5))"
    )
