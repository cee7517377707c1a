"""The coordinate-lattice channel: step, round trip, what it reads through, what it does not, false reads."""
import numpy as np
import pytest
from helpers import irregular_sphere

from lit_meshwm.attacks.topology import simplify_with_map
from lit_meshwm.watermark.lattice import LatticeChannel


@pytest.fixture(scope="module")
def marked():
    v, f = irregular_sphere()
    v = 40.0 * v + np.array([120.0, -30.0, 5.0])  # its own units and position
    ch = LatticeChannel()
    bits = np.random.default_rng(3).integers(0, 2, 64)
    return ch, v, f, bits, ch.embed(v, f, bits)


def accuracy(read, bits):
    return float(((read.logits > 0) == bits.astype(bool)).mean())


def test_the_step_is_a_power_of_two_below_the_diagonal_and_the_short_edges(marked):
    ch, v, f, _, _ = marked
    k = ch.exponent(v, f)
    diag = np.linalg.norm(np.ptp(v, axis=0))
    e = np.linalg.norm(v[f[:, [0, 1, 2]].ravel()] - v[f[:, [1, 2, 0]].ravel()], axis=1)
    assert 2.0**k <= min(diag / ch.diag_steps, np.percentile(e, 10) / ch.edge_steps) < 2.0 ** (k + 1)
    assert ch.diag_steps == 4096 and ch.edge_steps == 64
    assert ch.exponent(v * 2.0, f) == k + 1  # it scales with the mesh


def test_the_mark_is_small_and_keeps_the_vertices_distinct(marked):
    ch, v, f, _, w = marked
    step = 2.0 ** ch.exponent(v, f)
    assert np.abs(w - v).max() <= 1.0 * step + 1e-9  # at most one step (the nearest point in the same cell)
    assert 0.2 * step < np.sqrt(((w - v) ** 2).sum(1).mean()) < 0.6 * step  # ~ half a step RMS
    assert len(np.unique(w, axis=0)) == len(v)
    t = w / step
    assert np.allclose(t * 2, np.round(t * 2))  # on the half-step lattice


def test_the_bits_come_back_exactly_and_survive_a_float32_file(marked):
    ch, v, f, bits, w = marked
    read = ch.read(w, f)
    assert read is not None and accuracy(read, bits) == 1.0 and read.exponent == ch.exponent(v, f)
    assert read.coherence > 100
    read32 = ch.read(w.astype(np.float32).astype(np.float64), f)
    assert read32 is not None and accuracy(read32, bits) == 1.0


def test_it_reads_through_a_crop_and_a_simplification(marked):
    ch, v, f, bits, w = marked
    keep = w[:, 0] <= np.quantile(w[:, 0], 0.8)  # a crop keeps the kept vertices where they were
    new_id = np.cumsum(keep) - 1
    read = ch.read(w[keep], new_id[f[keep[f].all(1)]])
    assert read is not None and accuracy(read, bits) == 1.0
    rng = np.random.default_rng(0)
    order = rng.permutation(len(w))  # and the vertex order is not used
    inv = np.argsort(order)
    assert accuracy(ch.read(w[order], inv[f]), bits) == 1.0
    for ratio in (0.1, 0.3):  # quadric simplification moves only the vertices it collapses into
        xs, fs, _ = simplify_with_map(w, f, ratio)
        read = ch.read(xs, fs)
        assert read is not None and accuracy(read, bits) == 1.0, ratio


def test_anything_that_moves_every_vertex_takes_it_away(marked):
    ch, v, f, bits, w = marked
    rng = np.random.default_rng(1)
    step = 2.0 ** ch.exponent(v, f)
    assert ch.read(w + rng.normal(0, step, w.shape), f) is None  # noise of one step
    assert ch.read(w * 1.01, f) is None  # a scaling
    assert ch.read(w + np.array([0.0, 1.0, 0.0]), f) is None  # a translation by many steps: other cells
    for a in (0.6, 0.75, 0.9):  # uniform noise of about a step would read every bit flipped: refused
        assert ch.read(w + rng.uniform(-a * step, a * step, w.shape), f) is None, a
    assert accuracy(ch.read(w + rng.uniform(-0.1 * step, 0.1 * step, w.shape), f), bits) == 1.0


def test_a_lattice_moved_by_up_to_half_a_step_is_read_where_it_is(marked):
    """The second harmonic gives the shift up to half a step, the pilots the rest: never the complement
    (which is a code word too)."""
    ch, v, f, bits, w = marked
    step = 2.0 ** ch.exponent(v, f)
    for s in (0.05, 0.3, 0.45, 0.5, -0.5, -0.3):
        assert accuracy(ch.read(w + s * step, f), bits) == 1.0, s
    for axis in range(3):
        shift = np.zeros(3)
        shift[axis] = 0.5 * step
        assert accuracy(ch.read(w + shift, f), bits) == 1.0, axis


def test_meshes_without_the_mark_are_not_read():
    ch = LatticeChannel()
    for seed in range(4):
        v, f = irregular_sphere(seed=seed, n=800)
        assert ch.read(10.0 * v, f) is None
    # coordinates on a grid of their own agree at every step below it, but on bit 0 only
    v, f = irregular_sphere(seed=5, n=800)
    step = 2.0 ** ch.exponent(v, f)
    assert ch.read(np.round(v / step) * step, f) is None
    assert ch.read(np.round(v / (2 * step)) * 2 * step, f) is None
    # float16 coordinates bias cos(2 pi t): the public signs cancel the bias (it read before them)
    v, f = irregular_sphere(seed=0, n=3000)
    assert ch.read(v.astype(np.float16).astype(np.float64), f) is None


def test_far_from_the_origin_there_is_no_mark():
    v, f = irregular_sphere(n=600)
    ch = LatticeChannel()
    far = v + 1e7  # float32 could not hold the lattice here
    assert ch.embed(far, f, np.zeros(64, dtype=np.uint8)) is None
    assert ch.read(far, f) is None
    with pytest.raises(ValueError, match="cell"):
        LatticeChannel(cell=1)
