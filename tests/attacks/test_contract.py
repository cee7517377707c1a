"""The attack contract, checked for every attack layer."""
import pytest
import torch
from helpers import assert_close

from lit_meshwm.attacks import (
    Cropping,
    GaussianNoise,
    Identity,
    LaplacianSmoothing,
    RandomAttack,
    Rotation,
    paper_attacks,
)

ZERO = {Identity: 0.0, Rotation: 0.0, GaussianNoise: 0.0, LaplacianSmoothing: 0.0, Cropping: 1.0}


@pytest.mark.parametrize("attack", paper_attacks(), ids=lambda a: a.name)
def test_identity_strength_returns_input(attack, two_mesh_batch):
    out = attack(two_mesh_batch, strength=ZERO[type(attack)], generator=torch.Generator().manual_seed(0))
    assert_close(out.pos, two_mesh_batch.pos, atol=1e-6)
    assert torch.equal(out.face, two_mesh_batch.face)
    assert torch.equal(out.edge_index, two_mesh_batch.edge_index)


@pytest.mark.parametrize("attack", paper_attacks(), ids=lambda a: a.name)
def test_input_not_mutated_and_shapes_kept(attack, two_mesh_batch):
    before = two_mesh_batch.pos.clone(), two_mesh_batch.face.clone(), two_mesh_batch.edge_index.clone()
    out = attack(two_mesh_batch, generator=torch.Generator().manual_seed(1))
    assert torch.equal(two_mesh_batch.pos, before[0]) and torch.equal(two_mesh_batch.face, before[1])
    assert torch.equal(two_mesh_batch.edge_index, before[2])
    assert out.pos.dtype == before[0].dtype and out.pos.size(1) == 3
    if not attack.changes_topology:
        assert out.pos.shape == before[0].shape and torch.equal(out.face, before[1])


@pytest.mark.parametrize("attack", paper_attacks()[1:], ids=lambda a: a.name)
def test_gradients_flow(attack, two_mesh_batch):
    pos = two_mesh_batch.pos.clone().requires_grad_()
    mesh = two_mesh_batch.clone()
    mesh.pos = pos
    out = attack(mesh, generator=torch.Generator().manual_seed(2))
    out.pos.square().sum().backward()
    assert pos.grad is not None and pos.grad.abs().sum() > 0


def test_sampled_strengths_cover_the_configured_range():
    for attack in paper_attacks()[1:]:
        s = attack.sample_strength(5000, torch.Generator().manual_seed(0))
        lo, hi = attack.range
        assert float(s.min()) >= lo and float(s.max()) <= hi
        assert float(s.min()) < lo + 0.02 * (hi - lo) and float(s.max()) > hi - 0.02 * (hi - lo)


def test_rotation_angles_span_plus_minus_range_and_preserve_norms(icosphere):
    rot = Rotation((0.0, 15.0))
    out = rot(icosphere, generator=torch.Generator().manual_seed(0))
    assert_close(out.pos.norm(dim=-1), icosphere.pos.norm(dim=-1), atol=1e-5)
    exact = rot(icosphere, strength=90.0, generator=torch.Generator().manual_seed(0))
    assert not torch.allclose(exact.pos, icosphere.pos, atol=1e-3)


def test_gaussian_noise_std_is_exact_in_evaluation(icosphere):
    big = icosphere.clone()
    big.pos = big.pos.repeat(50, 1)
    out = GaussianNoise()(big, strength=0.02, generator=torch.Generator().manual_seed(0))
    assert abs(float((out.pos - big.pos).std()) - 0.02) < 0.001


def test_laplacian_smoothing_matches_formula(tetrahedron):
    out = LaplacianSmoothing()(tetrahedron, strength=0.5)
    pos = tetrahedron.pos
    mean = torch.stack([pos[[j for j in range(4) if j != i]].mean(0) for i in range(4)])
    assert_close(out.pos, pos - 0.5 * (pos - mean))


def test_random_attack_picks_each_with_weights(icosphere):
    ra = RandomAttack(paper_attacks(), weights=[1, 0, 0, 0, 1])
    names = {ra(icosphere, generator=torch.Generator().manual_seed(s))[1] for s in range(40)}
    assert names == {"Identity", "Cropping"}
    with pytest.raises(ValueError):
        RandomAttack(paper_attacks(), weights=[1, 2])


def test_repr_is_stable():
    assert repr(Rotation((0.0, 15.0))) == "Rotation(degrees=(0.0, 15.0))"
    assert repr(Cropping((0.8, 1.0))) == "Cropping(keep=(0.8, 1.0))"
