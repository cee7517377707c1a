"""Informed embedding (lit_meshwm.watermark.refine): the refined displacement is read better by the same
extractor, stays within its budget, keeps l_cur in check and leaves the extractor untouched."""
import numpy as np
import pytest
import torch
import trimesh

from lit_meshwm.attacks import GaussianNoise, Identity, paper_attacks
from lit_meshwm.geometry import edges_from_faces
from lit_meshwm.losses.curvature import curvature_consistency
from lit_meshwm.watermark.refine import RefineConfig, bbox_frame, moments_frame, refine_displacement


@pytest.fixture(scope="module")
def mesh():
    m = trimesh.creation.icosphere(subdivisions=3)
    v = m.vertices * [0.5, 0.35, 0.25]
    v = v * (1 + 0.15 * np.sin(3 * m.vertices[:, :1]) * np.cos(2 * m.vertices[:, 1:2]))  # a lumpy ellipsoid
    pos = torch.as_tensor(v, dtype=torch.float32)
    face = torch.as_tensor(m.faces.T.copy(), dtype=torch.long)
    return pos, face, edges_from_faces(face, pos.size(0))


@pytest.fixture(scope="module")
def extractor():
    import lit_meshwm

    torch.manual_seed(0)
    return lit_meshwm.load().extractor  # the shipped default model (64 bits)


def _acc(extractor, pos, edge_index, bits):
    with torch.no_grad():
        return float(((extractor(bbox_frame(pos), edge_index).view(-1) > 0).float() == bits).float().mean())


def _start(pos, seed=1, rms=0.02):
    g = torch.Generator().manual_seed(seed)
    d = torch.randn(pos.shape, generator=g)
    return d * rms / d.pow(2).sum(-1).mean().sqrt()


def test_refinement_makes_an_untrained_extractor_read_the_bits_within_the_budget(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.tensor([1, 0] * 32, dtype=torch.float32)
    d0 = _start(pos)
    before = _acc(extractor, pos + d0, ei, bits)
    d = refine_displacement(extractor, pos, face, ei, bits, d0, [Identity()], RefineConfig(steps=60, w_curvature=0))
    assert _acc(extractor, pos + d, ei, bits) >= 0.95 and before < 0.7
    assert float(d.pow(2).sum(-1).mean().sqrt()) <= 0.02 * (1 + 1e-5)
    assert not d.requires_grad


def test_a_projection_keeps_the_refined_displacement_off_a_band(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.tensor([1, 0] * 32, dtype=torch.float32)
    g = torch.Generator().manual_seed(0)
    band, _ = torch.linalg.qr(torch.randn(pos.size(0), 12, generator=g))  # (N, 12) orthonormal columns
    d = refine_displacement(extractor, pos, face, ei, bits, _start(pos), [Identity()], RefineConfig(steps=10),
                            project=lambda x: x - band @ (band.T @ x))
    assert float((band.T @ d).abs().max()) < 1e-5 and float(d.abs().max()) > 0
    free = refine_displacement(extractor, pos, face, ei, bits, _start(pos), [Identity()], RefineConfig(steps=10))
    assert float((band.T @ free).abs().max()) > 1e-3


def test_the_curvature_reference_makes_refinement_offset_another_displacement(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.tensor([1, 0] * 32, dtype=torch.float32)
    mark = 0.02 * torch.randn(pos.shape, generator=torch.Generator().manual_seed(2))  # rough: a large l_cur
    base = pos + mark
    cfg = RefineConfig(steps=30, w_curvature=100.0)
    plain = refine_displacement(extractor, base, face, ei, bits, _start(pos), [Identity()], cfg)
    offset = refine_displacement(extractor, base, face, ei, bits, _start(pos), [Identity()], cfg, reference=pos)
    assert (curvature_consistency(pos, base + offset, face, ei)
            < 0.7 * curvature_consistency(pos, base + plain, face, ei))


def test_refinement_through_noise_is_what_makes_the_bits_survive_noise(mesh, extractor):
    from torch_geometric.data import Data

    pos, face, ei = mesh
    noise = GaussianNoise((0.02, 0.03))
    under_noise = {"identity": [], "noise": []}
    for pattern in ([0, 1, 1, 0], [1, 1, 0, 1]):
        bits = torch.tensor(pattern * 16, dtype=torch.float32)
        for name, attacks in (("identity", [Identity()]), ("noise", [noise])):
            d = refine_displacement(extractor, pos, face, ei, bits, _start(pos), attacks,
                                    RefineConfig(steps=80, w_curvature=0))
            g = torch.Generator().manual_seed(5)
            under_noise[name] += [_acc(extractor, noise(Data(pos=pos + d, face=face, edge_index=ei), strength=0.03,
                                                        generator=g).pos, ei, bits) for _ in range(8)]
    mean = {k: sum(v) / len(v) for k, v in under_noise.items()}
    assert mean["noise"] > mean["identity"] + 0.03


def test_the_curvature_penalty_keeps_l_cur_lower(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.tensor([1, 0] * 32, dtype=torch.float32)
    d0 = _start(pos, rms=0.005)
    lcur = {}
    for w in (0.0, 30.0):
        d = refine_displacement(extractor, pos, face, ei, bits, d0, [Identity()], RefineConfig(steps=60, w_curvature=w),
                                budget=0.02)
        lcur[w] = float(curvature_consistency(pos, pos + d, face, ei))
    assert lcur[30.0] < 0.5 * lcur[0.0]


def test_zero_steps_is_the_identity_and_the_extractor_is_unchanged(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.ones(64)
    d0 = _start(pos)
    unrefined = refine_displacement(extractor, pos, face, ei, bits, d0, paper_attacks(), RefineConfig(steps=0))
    assert torch.equal(unrefined, d0)
    before = {k: v.clone() for k, v in extractor.state_dict().items()}
    refine_displacement(extractor, pos, face, ei, bits, d0, paper_attacks(), RefineConfig(steps=5))
    assert all(torch.equal(before[k], v) for k, v in extractor.state_dict().items())
    assert all(p.requires_grad for p in extractor.parameters()) and not extractor.training


def test_refinement_is_deterministic(mesh, extractor):
    pos, face, ei = mesh
    bits = torch.tensor([1, 0] * 32, dtype=torch.float32)
    runs = [refine_displacement(extractor, pos, face, ei, bits, _start(pos), paper_attacks(), RefineConfig(steps=10))
            for _ in range(2)]
    assert torch.equal(runs[0], runs[1])


def test_frames_mirror_the_api_normalisations(mesh):
    pos = mesh[0] * 3.0 + torch.tensor([5.0, -1.0, 2.0])
    x = bbox_frame(pos)
    assert torch.allclose((x.max(0).values + x.min(0).values) / 2, torch.zeros(3), atol=1e-6)
    assert float((x.max(0).values - x.min(0).values).max()) == pytest.approx(1.0)
    y = moments_frame(0.3)(pos)
    assert torch.allclose(y.mean(0), torch.zeros(3), atol=1e-6)
    assert float(y.pow(2).sum(-1).mean().sqrt()) == pytest.approx(0.3, rel=1e-5)


@pytest.mark.parametrize("bad", [dict(steps=-1), dict(lr=0.0), dict(w_curvature=-1.0)])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError, match="refine"):
        RefineConfig(**bad)
