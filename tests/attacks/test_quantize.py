import pytest
import torch
from helpers import assert_close
from torch_geometric.data import Batch

from lit_meshwm.attacks.quantize import Quantization, segment_min_max

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


@pytest.mark.parametrize("bits", [2, 3, 5])
def test_at_b_bits_each_axis_has_at_most_2_to_the_b_values(bits, icosphere):
    out = Quantization()(icosphere, strength=bits)
    for axis in range(3):
        assert torch.unique(out.pos[:, axis]).numel() <= 2**bits
    if bits <= 3:
        assert torch.unique(out.pos[:, 0]).numel() == 2**bits  # a sphere fills every coarse cell


@pytest.mark.parametrize("bits", [7, 11])
def test_values_are_the_centres_of_the_cells_of_each_mesh_box(bits, two_mesh_batch):
    out = Quantization()(two_mesh_batch, strength=bits)
    lo, hi = segment_min_max(two_mesh_batch.pos, two_mesh_batch.batch, 2)  # (2, 3)
    step = ((hi - lo) / 2**bits)[two_mesh_batch.batch]  # (N, 3)
    delta = (out.pos - two_mesh_batch.pos).abs()
    assert bool((delta <= step / 2 + 1e-6).all())
    cell = (out.pos - lo[two_mesh_batch.batch]) / step - 0.5
    assert_close(cell, cell.round(), atol=1e-2)


def test_each_mesh_of_a_batch_is_quantised_over_its_own_box(icosphere, torus):
    small = icosphere.clone()
    small.pos = small.pos * 0.1
    batch = Batch.from_data_list([small, torus])
    out = Quantization()(batch, strength=4)
    alone = [Quantization()(m, strength=4).pos for m in (small, torus)]
    assert_close(out.pos, torch.cat(alone), atol=1e-7)


def test_a_flat_axis_stays_flat(grid):
    out = Quantization()(grid, strength=8)
    assert torch.isfinite(out.pos).all() and torch.equal(out.pos[:, 2], grid.pos[:, 2])


def test_sampled_bits_are_integers_covering_the_range():
    s = Quantization().sample_strength(500, torch.Generator().manual_seed(0))
    assert set(s.tolist()) == {7.0, 8.0, 9.0, 10.0, 11.0}


def test_fractional_or_bad_bits_raise(icosphere):
    with pytest.raises(ValueError, match="integer"):
        Quantization()(icosphere, strength=8.5)
    with pytest.raises(ValueError, match="bits"):
        Quantization((0, 8))


@pytest.mark.parametrize("device", DEVICES)
def test_straight_through_gradient_is_the_identity_and_input_untouched(device, two_mesh_batch):
    mesh = two_mesh_batch.to(device)
    mesh.pos = mesh.pos.double().requires_grad_()
    before = mesh.pos.detach().clone()
    out = Quantization()(mesh, generator=torch.Generator().manual_seed(1))
    assert out.pos.dtype == torch.float64 and out.pos.device == mesh.pos.device
    w = torch.randn(out.pos.shape, dtype=torch.float64, device=device)
    (out.pos * w).sum().backward()
    assert torch.equal(mesh.pos.grad, w) and torch.equal(mesh.pos.detach(), before)
    assert Quantization.differentiable and not Quantization.changes_topology


def test_repr_is_stable():
    assert repr(Quantization()) == "Quantization(bits=(7, 11))"
