import math

import pytest
import torch

from lit_meshwm.attacks import Attack, Cropping, Rotation
from lit_meshwm.attacks.grid import EvalAttack, benchmark_grid, build_grid, default_grid, paper_grid
from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.models import MeshExtractor

GRID = default_grid()


def test_default_grid_is_the_paper_grid_then_the_benchmark_grid():
    families = [e.family for e in GRID]
    assert families == [e.family for e in paper_grid()] + [e.family for e in benchmark_grid()]
    assert len(set(families)) == len(families)
    assert all(isinstance(e, EvalAttack) and isinstance(e.attack, Attack) and e.strengths and e.label for e in GRID)


def test_paper_grid_strengths_and_training_strengths():
    grid = {e.family: e for e in paper_grid()}
    assert grid["rotation"].strengths == [0, 5, 10, 15, 20, 30, 45, 90, 180]
    assert isinstance(grid["rotation"].attack, Rotation)
    assert grid["gaussian_noise"].strengths == [0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05]
    assert grid["smoothing"].strengths == [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    assert grid["crop"].strengths == [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3]
    assert {k: e.training_strength for k, e in grid.items()} == {
        "rotation": 15.0, "gaussian_noise": 0.03, "smoothing": 0.2, "crop": 0.8}
    for e in grid.values():  # the training strength is the edge of the attack's training range
        assert e.training_strength in e.attack.range


def test_benchmark_grid_strengths():
    grid = {e.family: e for e in benchmark_grid()}
    assert grid["uniform_noise"].strengths == [0.0005, 0.001, 0.003, 0.005]
    assert grid["iterated_smoothing"].strengths == [5, 10, 30, 50] and grid["iterated_smoothing"].attack.lam == 0.1
    assert grid["quantization"].strengths == [11, 10, 9, 8, 7]
    assert grid["simplification"].strengths == [0.1, 0.3, 0.5, 0.7, 0.9]
    assert grid["subdivision_midpoint"].attack.scheme == "midpoint" and grid["subdivision_loop"].attack.scheme == "loop"
    assert grid["subdivision_loop"].strengths == [1.0]
    assert isinstance(grid["benchmark_crop"].attack, Cropping)
    assert [round(1 - k, 2) for k in grid["benchmark_crop"].strengths] == [0.1, 0.3, 0.5]  # fraction removed
    assert grid["reordering"].attack.shuffle_faces
    assert all(e.training_strength is None for e in grid.values())


def test_build_grid_selects_families_and_groups_in_order():
    assert [e.family for e in build_grid()] == [e.family for e in GRID]
    assert [e.family for e in build_grid(["quantization", "rotation"])] == ["quantization", "rotation"]
    assert [e.family for e in build_grid(["paper", "rotation"])] == [e.family for e in paper_grid()]
    assert [e.family for e in build_grid("benchmark")] == [e.family for e in benchmark_grid()]
    with pytest.raises(ValueError, match="unknown attack family 'jpeg'.*rotation"):
        build_grid(["jpeg"])


def test_grid_keys_read_well():
    e = build_grid(["rotation"])[0]
    assert e.key(15.0) == "rotation=15" and e.key(0.005) == "rotation=0.005"


POINTS = [(e, s) for e in GRID for s in e.strengths]


def test_every_grid_attack_leaves_its_input_untouched_on_a_batch(two_mesh_batch):
    before = {k: two_mesh_batch[k].clone() for k in ("pos", "face", "edge_index", "batch", "ptr")}
    for e in GRID:
        out = e.attack(two_mesh_batch, strength=e.strengths[-1], generator=torch.Generator().manual_seed(0))
        assert out.num_graphs == 2 and out.pos.dtype == torch.float32, e.family
        assert out.batch.size(0) == out.pos.size(0) and out.ptr.tolist()[-1] == out.pos.size(0), e.family
        assert out.edge_index.max() < out.pos.size(0) and out.face.max() < out.pos.size(0), e.family
        assert all(torch.equal(two_mesh_batch[k], v) for k, v in before.items()), e.family


def test_the_extractor_reads_every_attacked_mesh_at_every_grid_strength():
    torch.manual_seed(0)
    mesh = mesh_to_data(*synthetic.icosphere(2))
    extractor = MeshExtractor(num_bits=8, hidden_channels=8, num_blocks=1).eval()
    assert len(POINTS) == 61
    with torch.no_grad():
        for e, s in POINTS:
            out = e.attack(mesh, strength=s, generator=torch.Generator().manual_seed(1))
            logits = extractor(out.pos, out.edge_index)
            assert logits.shape == (1, 8) and bool(torch.isfinite(logits).all()), (e.family, s)
            assert out.pos.size(0) >= 1 and not math.isnan(float(out.pos.sum())), (e.family, s)
