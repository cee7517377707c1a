import pytest
import torch
from helpers import assert_close
from torch_geometric.data import Batch, Data

from lit_meshwm.attacks import LaplacianSmoothing
from lit_meshwm.attacks.benchmark import IteratedLaplacianSmoothing, UniformNoise, mean_distance_to_centroid

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


@pytest.mark.parametrize("attack", [UniformNoise(), IteratedLaplacianSmoothing()], ids=lambda a: a.name)
def test_strength_zero_is_the_identity(attack, two_mesh_batch):
    out = attack(two_mesh_batch, strength=0, generator=gen())
    assert torch.equal(out.pos, two_mesh_batch.pos) and torch.equal(out.face, two_mesh_batch.face)


def test_mean_distance_to_centroid_per_mesh(two_mesh_batch):
    d = mean_distance_to_centroid(two_mesh_batch.pos, two_mesh_batch.batch, 2)
    for g, mesh in enumerate(two_mesh_batch.to_data_list()):
        p = mesh.pos
        assert abs(float(d[g]) - float((p - p.mean(0)).norm(dim=-1).mean())) < 1e-6


def test_uniform_noise_is_bounded_by_a_and_fills_the_interval(icosphere, torus):
    batch = Batch.from_data_list([icosphere, torus])
    out = UniformNoise()(batch, strength=0.003, generator=gen())
    amp = 0.003 * mean_distance_to_centroid(batch.pos, batch.batch, 2)  # (2,)
    delta = (out.pos - batch.pos) / amp[batch.batch].unsqueeze(-1)  # (N, 3), in [-1, 1]
    assert float(delta.abs().max()) <= 1 + 1e-4
    assert float(delta.abs().max()) > 0.95 and abs(float(delta.mean())) < 0.1
    assert abs(float(delta.std()) - 3**-0.5) < 0.05  # std of U[-1, 1]


def test_iterated_smoothing_one_step_is_the_paper_layer_and_k_steps_compose(icosphere):
    one = IteratedLaplacianSmoothing(lam=0.1)(icosphere, strength=1)
    assert_close(one.pos, LaplacianSmoothing()(icosphere, strength=0.1).pos, atol=1e-6)
    three = IteratedLaplacianSmoothing(lam=0.1)(icosphere, strength=3)
    ref = icosphere
    for _ in range(3):
        ref = LaplacianSmoothing()(ref, strength=0.1)
    assert_close(three.pos, ref.pos, atol=1e-6)


def test_iterations_are_per_mesh_in_a_batch(two_mesh_batch):
    gen_ = gen(4)
    s = IteratedLaplacianSmoothing().sample_strength(2, gen(4))
    out = IteratedLaplacianSmoothing()(two_mesh_batch, generator=gen_)
    alone = [IteratedLaplacianSmoothing()(m, strength=float(k)).pos for m, k in zip(two_mesh_batch.to_data_list(), s)]
    assert s[0] != s[1]
    assert_close(out.pos, torch.cat(alone), atol=1e-6)


def test_vertices_without_neighbours_stay_put():
    pos = torch.tensor([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]])
    face = torch.tensor([[0], [1], [2]])
    mesh = Data(pos=pos, face=face, edge_index=torch.tensor([[0, 0, 1, 1, 2, 2], [1, 2, 0, 2, 0, 1]]))
    out = IteratedLaplacianSmoothing()(mesh, strength=10)
    assert torch.equal(out.pos[3], pos[3]) and not torch.equal(out.pos[0], pos[0])


def test_sampled_strengths_cover_the_range():
    s = IteratedLaplacianSmoothing().sample_strength(3000, gen())
    assert set(s.tolist()) == set(float(k) for k in range(51))
    u = UniformNoise().sample_strength(3000, gen())
    assert 0 <= float(u.min()) < 1e-4 and 0.0049 < float(u.max()) <= 0.005


def test_fractional_iterations_and_bad_ranges_raise(icosphere):
    with pytest.raises(ValueError, match="integer"):
        IteratedLaplacianSmoothing()(icosphere, strength=2.5)
    with pytest.raises(ValueError, match="iterations"):
        IteratedLaplacianSmoothing((0.5, 3))
    with pytest.raises(ValueError, match="intensity"):
        UniformNoise((-0.1, 0.1))


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("attack", [UniformNoise(), IteratedLaplacianSmoothing((1, 5))], ids=lambda a: a.name)
def test_input_untouched_dtype_device_kept_and_gradients_flow(attack, device, two_mesh_batch):
    mesh = two_mesh_batch.to(device)
    mesh.pos = mesh.pos.double().requires_grad_()
    before = mesh.pos.detach().clone()
    out = attack(mesh, generator=gen(5))
    assert torch.equal(mesh.pos.detach(), before)
    assert out.pos.dtype == torch.float64 and out.pos.device == mesh.pos.device and out.pos.shape == before.shape
    out.pos.square().sum().backward()
    assert attack.differentiable and float(mesh.pos.grad.abs().sum()) > 0


def test_repr_is_stable():
    assert repr(UniformNoise()) == "UniformNoise(intensity=(0.0, 0.005))"
    assert repr(IteratedLaplacianSmoothing()) == "IteratedLaplacianSmoothing(iterations=(0, 50), lam=0.1)"
