"""The radial channel: a copy moved, turned or rescaled reads in linear time; nothing else reads."""
import numpy as np
import pytest
from helpers import irregular_sphere

from lit_meshwm.evaluation.bench import _rotation, irregular_ellipsoid
from lit_meshwm.watermark.radial import RadialChannel


def similarity(x, seed):
    """``x`` turned by a random rotation (any angle), scaled and translated."""
    rng = np.random.default_rng(seed)
    q = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    q *= np.sign(np.linalg.det(q))
    return rng.uniform(0.01, 100.0) * x @ q.T + rng.uniform(-1e3, 1e3, 3)


@pytest.fixture(scope="module")
def marked():
    v, f = irregular_ellipsoid(6000, seed=2)
    v = 40.0 * v + np.array([120.0, -30.0, 5.0])  # its own units and position
    ch = RadialChannel()
    bits = np.random.default_rng(3).integers(0, 2, 64)
    return ch, v, f, bits, ch.embed(v, v, f, bits, salt=11)


def correct(read, bits):
    return read is not None and bool(((read.logits > 0) == bits.astype(bool)).all())


def test_one_vertex_in_eight_moves_along_its_direction_from_the_centroid_by_at_most_a_step(marked):
    ch, v, f, _, w = marked
    index, _ = ch.carriers(f, len(v), 11)
    moved = np.flatnonzero(np.abs(w - v).max(1) > 0)
    assert set(moved) <= set(index) and 0.10 < len(index) / len(v) < 0.15
    c = w.mean(0)
    radius = np.sqrt(((w - c) ** 2).sum(1).mean())
    step = radius * 2.0 ** -ch.exponent(radius, w, f)
    assert step <= radius / ch.radius_steps
    d = w[index] - v[index]
    assert np.abs(np.linalg.norm(d, axis=1)).max() <= step * 1.01
    u = (v[index] - c) / np.linalg.norm(v[index] - c, axis=1, keepdims=True)  # radial: along the direction
    assert np.allclose(np.cross(d, u), 0.0, atol=1e-3 * step)
    t = np.linalg.norm(w[index] - c, axis=1) / step  # on the half-step lattice in the writer's own frame
    assert np.abs(2 * t - np.round(2 * t)).max() < 1e-3


def test_the_bits_come_back_at_any_pose_scale_position_and_vertex_order(marked):
    ch, v, f, bits, w = marked
    read = ch.read(w, f, 11)
    assert correct(read, bits) and read.coherence > 50
    for seed in range(6):
        assert correct(ch.read(similarity(w, seed), f, 11), bits), seed
    order = np.random.default_rng(0).permutation(len(w))
    inv = np.argsort(order)
    assert correct(ch.read(similarity(w, 9)[order], inv[f][:, [1, 2, 0]], 11), bits)
    assert correct(ch.read(w.astype(np.float32).astype(np.float64), f, 11), bits)  # a float32 file


def test_the_key_and_the_mark_are_needed(marked):
    ch, v, f, _, w = marked
    assert ch.read(w, f, 12) is None  # another key
    assert ch.read(v, f, 11) is None  # not marked
    rng = np.random.default_rng(1)
    diag = np.linalg.norm(np.ptp(w, axis=0))
    assert ch.read(w + rng.normal(0.0, 1e-4 * diag, w.shape), f, 11) is None  # noise takes it away


def test_meshes_without_the_mark_are_not_read():
    ch = RadialChannel()
    for seed in range(3):
        v, f = irregular_ellipsoid(5000, seed=seed)
        assert all(ch.read(v, f, salt) is None for salt in range(5))
    # every vertex at the same distance from the centre: all votes alike but for their signs
    v, f = irregular_sphere(seed=1, n=6000)
    v = v / np.linalg.norm(v - v.mean(0), axis=1, keepdims=True)
    assert all(ch.read(v, f, salt) is None for salt in range(5))


def test_a_mirror_symmetric_mesh_without_the_mark_is_not_read():
    # mirror pairs have the same name and the same distance: one vote, or they would agree on any mesh
    v, f = irregular_ellipsoid(3000, seed=4)
    v = v + np.array([2.0, 0.0, 0.0])
    p = np.concatenate([v, v * np.array([-1.0, 1.0, 1.0])])  # a shape and its mirror image
    f = np.concatenate([f, f[:, ::-1] + len(v)])
    ch = RadialChannel(min_order=0.0)  # the distances' order alone would refuse an unmarked mesh: test the votes
    names = ch.carriers(f, len(p), 0)[1]
    assert len(np.unique(names)) == len(names) // 2  # the names pair up
    assert all(ch.read(p, f, salt) is None for salt in range(8))


def test_too_few_carriers_are_not_written():
    v, f = irregular_ellipsoid(1000)
    assert RadialChannel().embed(v, v, f, np.zeros(64, dtype=np.int64)) is None


def test_the_default_pipeline_reads_a_moved_copy_with_this_channel_alone():
    import lit_meshwm

    v, f = irregular_ellipsoid(6000, seed=5)
    wm = lit_meshwm.load()
    result = wm.watermark((v, f), "ACME-0042", key="k")
    assert result.report["radial_channel"] and result.report["lattice_channel"]
    moved = result.mesh[0] @ (0.3 * _rotation((1.0, -2.0, 0.5), 2.5)).T + 7.0, result.mesh[1]
    res = wm.extract(moved, key="k")
    assert res.message == "ACME-0042" and res.channel == "radial"
    assert res.report["coherence"] is None  # the invariant channel's eigensolve was not needed
    assert wm.extract(moved, key="other").message is None
    assert wm.extract(result.mesh, key="k").channel == "lattice"  # as written: the lattice alone


def test_a_regular_grid_whose_vertices_share_one_name_is_not_written():
    from lit_meshwm.evaluation.bench import torus_grid

    v, f = torus_grid(10000)
    ch = RadialChannel()
    shares = [len(ch.carriers(f, len(v), salt)[0]) / len(v) for salt in range(40)]
    assert set(shares) <= {0.0, 1.0} and 1.0 in shares  # all of them or none
    salt = shares.index(1.0)
    assert ch.embed(v, v, f, np.zeros(64, dtype=np.int64), salt) is None
