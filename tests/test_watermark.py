"""The invisible default: distortion budgets, the keyed pose-invariant channel, the keyed lattice, and
the API's budgeted embed / extract / detect (tiny procedural meshes; the trained networks are not used)."""
from __future__ import annotations

import numpy as np
import pytest
from helpers import irregular_sphere
from scipy.spatial.transform import Rotation

from lit_meshwm import watermark as api
from lit_meshwm.errors import MeshWMError
from lit_meshwm.evaluation.cases import procedural_meshes
from lit_meshwm.watermark import BUDGETS, invariant, measure_distortion, resolve_budget
from lit_meshwm.watermark.budget import DistortionMeter
from lit_meshwm.watermark.invariant import (
    _PAIRS,
    PLACEMENT_TOLERANCE,
    InvariantChannel,
    _inverse,
    bernstein_pvalue,
    surface_placements,
)
from lit_meshwm.watermark.lattice import LatticeChannel
from lit_meshwm.watermark.spectral import laplacian_basis
from lit_meshwm.watermark.watermarker import MAX_CORRECTED_BITS


def blob(seed=0, n=6000):
    """An irregular, elongated closed mesh (distinct principal extents: a stable spectral frame)."""
    v, f = irregular_sphere(seed, n)
    return v * np.array([1.6, 1.0, 0.6]), f


def smooth(v, f, iterations, lam=0.1):
    """The benchmark's iterated uniform Laplacian smoothing."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    nbr_sum = np.zeros_like(v)
    deg = np.bincount(e.ravel(), minlength=len(v)).astype(float)[:, None]
    for _ in range(iterations):
        nbr_sum[:] = 0
        np.add.at(nbr_sum, e[:, 0], v[e[:, 1]])
        np.add.at(nbr_sum, e[:, 1], v[e[:, 0]])
        v = v + lam * (nbr_sum / deg - v)
    return v


BITS = np.random.default_rng(3).integers(0, 2, 64)


# ---- budgets and distortion -------------------------------------------------------------------


def test_budget_presets_and_numbers():
    assert resolve_budget(None) is BUDGETS["invisible"] and BUDGETS["invisible"].mrms == 2.7e-4
    assert resolve_budget("Balanced").mrms == 1e-3
    assert resolve_budget("robust").mrms is None and not resolve_budget("robust").invisible_channels
    assert resolve_budget("5e-4").mrms == 5e-4 and resolve_budget(5e-4).name == "custom"
    for bad in ("loud", 0, -1e-4, 0.5, float("nan")):
        with pytest.raises(ValueError, match="budget"):
            resolve_budget(bad)


def test_measure_distortion_of_a_known_move():
    g = np.stack(np.meshgrid(np.linspace(0, 1, 11), np.linspace(0, 1, 11), indexing="ij"), -1).reshape(-1, 2)
    v = np.c_[g, np.zeros(len(g))]
    q = np.arange(121).reshape(11, 11)[:-1, :-1].ravel()
    f = np.concatenate([np.c_[q, q + 11, q + 1], np.c_[q + 1, q + 11, q + 12]])
    same = measure_distortion(v, v, f)
    assert same["mrms_diag"] == 0 and same["hd_diag"] == 0 and same["flipped"] == 0 and same["ndev_p99"] < 1e-6
    lifted = measure_distortion(v, v + [0, 0, 0.01], f)  # the whole sheet along its normal
    assert lifted["mrms_diag"] == pytest.approx(0.01 / np.sqrt(2)) and lifted["ndev_mean"] < 1e-6
    slid = measure_distortion(v, v + [0.01, 0, 0], f)  # along the surface: no surface distance
    assert slid["mrms_diag"] == pytest.approx(0.0, abs=1e-12) and slid["hd_diag"] == pytest.approx(0.01 / np.sqrt(2))
    folded = v.copy()
    folded[60, 2] = 0.0
    folded[60, :2] += [0.25, 0.25]  # the centre vertex dragged over its neighbours: faces turn over
    assert measure_distortion(v, folded, f)["flipped"] > 0
    mask = DistortionMeter(v, f).folded(folded)  # which faces: those at the dragged vertex only
    assert mask.sum() == measure_distortion(v, folded, f)["flipped"] and np.all(np.any(f[mask] == 60, axis=1))


def test_bernstein_bound_is_a_probability_that_falls():
    assert bernstein_pvalue(0.0, 128) == 1.0 and bernstein_pvalue(-3.0, 128) == 1.0
    assert 1e-9 < bernstein_pvalue(6.0, 128) < bernstein_pvalue(4.0, 128) < 1e-2


# ---- the pose-invariant channel ---------------------------------------------------------------


@pytest.fixture(scope="module")
def marked():
    mesh = procedural_meshes(5)[4]  # genus-4 of the general corpus: 2982 vertices, irregular
    v, f = mesh.vertices, mesh.faces
    ch = InvariantChannel()
    disp, j = ch.embed(v, f, BITS, "owner", BUDGETS["invisible"])
    return ch, v, f, v + disp, j


def test_budget_admits_only_what_fits_every_limit():
    ok = {"mrms_diag": 2e-4, "ndev_p99": 4.0, "ndev_mean": 0.9, "flipped": 0}
    budget = BUDGETS["invisible"]
    assert budget.admits(ok)
    for name, value in (("mrms_diag", 3e-4), ("ndev_p99", 5.5), ("ndev_mean", 1.1), ("flipped", 1)):
        assert not budget.admits({**ok, name: value}), name
    assert resolve_budget(1e-3).max_mean_normal_deg == 2.0 and resolve_budget(2e-4).max_mean_normal_deg == 1.0


def test_invariant_embedding_fits_its_budget(marked):
    ch, v, f, w, j = marked
    d = measure_distortion(v, w, f)
    assert 0 < d["mrms_diag"] <= 2.7e-4 and d["ndev_p99"] <= 5.0 and d["ndev_mean"] <= 1.0 and d["flipped"] == 0
    louder = ch.embed(v, f, BITS, "owner", resolve_budget(1e-3))
    assert louder[1] > j and measure_distortion(v, v + louder[0], f)["mrms_diag"] > d["mrms_diag"]


def test_surface_placement_writes_the_same_coefficients_with_less_normal_motion(marked):
    ch, v, f, _, _ = marked
    lay = ch.layout(f, len(v))
    own = ch.displacement(lay, v, BITS, "owner", 0)  # the carriers' own displacement
    place = surface_placements(lay.vectors, v, f, [(0.02, 2.0)])[0]
    placed = ch.displacement(lay, v, BITS, "owner", 0, place)
    u = lay.vectors
    # the reader's view, to the float32 system's tolerance
    np.testing.assert_allclose(u.T @ placed, u.T @ own, atol=PLACEMENT_TOLERANCE * np.abs(u.T @ own).max())
    g = u.T @ own
    np.testing.assert_allclose(place(2.0 * g), 2.0 * placed, rtol=1e-9, atol=1e-15)  # linear
    assert not np.allclose(placed, own)
    assert measure_distortion(v, v + placed, f)["mrms_diag"] < 0.8 * measure_distortion(v, v + own, f)["mrms_diag"]


def test_a_placement_that_misses_the_tolerance_is_corrected_along_the_basis(marked, monkeypatch):
    ch, v, f, _, _ = marked
    u = ch.layout(f, len(v)).vectors
    g = np.random.default_rng(1).standard_normal((u.shape[1], 3))
    monkeypatch.setattr(invariant, "PLACEMENT_TOLERANCE", 0.0)  # every float32 system misses that
    np.testing.assert_allclose(u.T @ surface_placements(u, v, f, [(0.1, 0.3)])[0](g), g, atol=1e-12 * np.abs(g).max())


def test_inverse_of_symmetric_3x3_entries():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((50, 3, 3))
    q = a @ a.transpose(0, 2, 1) + 0.1 * np.eye(3)
    q[7] = 0.0  # a vertex in no face: the identity
    entries = np.stack([q[:, i, j] for i, j in _PAIRS])
    want = np.linalg.inv(q[np.arange(50) != 7])
    got = _inverse(entries)
    np.testing.assert_allclose(got[:, 7], [1, 0, 0, 1, 0, 1])
    np.testing.assert_allclose(np.stack([want[:, i, j] for i, j in _PAIRS]), got[:, np.arange(50) != 7], rtol=1e-9)


def test_invariant_embedding_takes_the_placement_of_the_largest_step(marked):
    ch, v, f, w, j = marked
    alone = InvariantChannel(placements=()).embed(v, f, BITS, "owner", BUDGETS["invisible"])
    assert alone is not None and j >= alone[1]
    read = ch.read(w, f, "owner")
    assert read.pvalue < 1e-6 and read.step == j and np.array_equal(read.logits > 0, BITS.astype(bool))


def test_unfolding_puts_back_the_corners_of_folded_faces_only():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 0, 0]])
    f = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3]])
    meter = DistortionMeter(v, f)
    w = v.copy()
    w[2] = [0.0, -1.0, 0.0]  # face 0 turns over
    assert meter(w)["flipped"] > 0
    back = meter.unfold(w, v)
    assert meter(back)["flipped"] == 0 and np.array_equal(back[4], w[4]) and np.array_equal(w[2], [0.0, -1.0, 0.0])
    calm = v + 0.01
    assert np.array_equal(meter.unfold(calm, v), calm)


def test_a_step_that_only_folds_slivers_is_taken_with_their_corners_left_in_place(monkeypatch):
    from lit_meshwm.evaluation.bench import irregular_ellipsoid

    v, f = irregular_ellipsoid(10000)  # the convex hull of random points: slivers that a tiny move turns over
    ch = InvariantChannel(placements=())
    disp, j = ch.embed(v, f, BITS, "owner", BUDGETS["invisible"])
    assert measure_distortion(v, v + disp, f)["flipped"] == 0
    read = ch.read(v + disp, f, "owner")
    assert read.pvalue < 1e-6 and np.array_equal(read.logits > 0, BITS.astype(bool))
    monkeypatch.setattr(DistortionMeter, "unfold", lambda self, marked, fallback, rounds=0: marked)
    assert ch.embed(v, f, BITS, "owner", BUDGETS["invisible"])[1] < j  # a fold alone used to refuse the step


def test_a_step_over_the_budget_is_not_unfolded_and_the_step_found_is_the_same(monkeypatch):
    import lit_meshwm.watermark.invariant as invariant
    from lit_meshwm.evaluation.bench import irregular_ellipsoid

    v, f = irregular_ellipsoid(10000)  # slivers: most steps tried fold a few faces
    ch = InvariantChannel(placements=())
    calls = []
    unfold = DistortionMeter.unfold
    monkeypatch.setattr(DistortionMeter, "unfold", lambda self, *a, **k: calls.append(1) or unfold(self, *a, **k))
    fit = ch.embedder(v, f)
    small = fit(BITS, "owner", resolve_budget(2.0e-4))  # first a smaller budget: a larger step is not unfolded ...
    skipped = len(calls)
    found = fit(BITS, "owner", BUDGETS["invisible"])  # ... and unfolded when a larger budget needs them
    monkeypatch.setattr(invariant, "UNFOLD_WITHIN", float("inf"))  # every step unfolded, as before
    calls.clear()
    every = ch.embedder(v, f)
    assert every(BITS, "owner", resolve_budget(2.0e-4))[1] == small[1]
    assert len(calls) > skipped
    again = every(BITS, "owner", BUDGETS["invisible"])
    assert again[1] == found[1] and np.array_equal(again[0], found[0])


def test_a_smaller_budget_retry_reuses_the_marks_measured_and_finds_what_a_new_search_finds(marked):
    ch, v, f, _, _ = marked
    smaller = resolve_budget(2.0e-4)
    fit = ch.embedder(v, f)
    fit(BITS, "owner", BUDGETS["invisible"])
    again = fit(BITS, "owner", smaller)
    fresh = ch.embedder(v, f)(BITS, "owner", smaller)
    assert again[1] == fresh[1] and np.array_equal(again[0], fresh[0])


@pytest.mark.parametrize("degrees", [0, 5, 45, 90, 180])
def test_invariant_channel_reads_any_pose(marked, degrees):
    ch, v, f, w, _ = marked
    rot = Rotation.from_rotvec(np.deg2rad(degrees) * np.array([0.3, -0.8, 0.5]) / np.linalg.norm([0.3, -0.8, 0.5]))
    perm = np.random.default_rng(degrees).permutation(len(w))
    inv = np.argsort(perm)
    moved = 2.5 * rot.apply(w)[perm] + [10.0, -3.0, 7.0]  # turned, scaled, moved, reordered
    read = ch.read(moved, inv[f], "owner")
    assert read.pvalue < 1e-6 and np.array_equal(read.logits > 0, BITS.astype(bool))


def test_invariant_channel_reads_through_noise_and_smoothing(marked):
    ch, v, f, w, _ = marked
    rng = np.random.default_rng(0)
    radius = np.linalg.norm(w - w.mean(0), axis=1).mean()
    noisy = w + rng.uniform(-1, 1, w.shape) * 0.003 * radius  # the benchmark's uniform noise 0.3 %
    for attacked in (noisy, smooth(w, f, 10)):
        read = ch.read(attacked, f, "owner")
        assert read.pvalue < 1e-6 and (np.asarray(read.logits > 0) == BITS.astype(bool)).mean() >= 0.95
    assert ch.read(smooth(w, f, 10), f, "owner").smoothing > 0  # the reader undid the smoothing


def test_invariant_channel_on_a_coarse_basis_reads_any_pose_and_noise():
    v, f = blob(0, 20000)  # 6875 vertices: the layout's basis is the coarse one (spectral.COARSE_ABOVE)
    ch = InvariantChannel()
    assert ch.layout(f, len(v)) is not None and laplacian_basis(f, len(v), 8, coarse=True).coarse
    disp, _ = ch.embed(v, f, BITS, "owner", BUDGETS["invisible"])
    w = v + disp
    assert measure_distortion(v, w, f)["mrms_diag"] <= 2.7e-4
    perm = np.random.default_rng(1).permutation(len(w))
    turned = 2.0 * Rotation.from_rotvec([0.0, 2.0, 1.0]).apply(w)[perm]
    radius = np.linalg.norm(w - w.mean(0), axis=1).mean()
    noisy = turned + np.random.default_rng(2).uniform(-1, 1, w.shape) * 0.006 * radius
    for attacked in (turned, noisy):
        read = ch.read(attacked, np.argsort(perm)[f], "owner")
        assert read.pvalue < 1e-6 and (np.asarray(read.logits > 0) == BITS.astype(bool)).mean() >= 0.95


def test_invariant_channel_needs_the_key(marked):
    ch, v, f, w, _ = marked
    for other in ("intruder", None):
        read = ch.read(w, f, other)
        assert read.pvalue > 1e-3 and 16 <= (np.asarray(read.logits > 0) == BITS.astype(bool)).sum() <= 48
    assert ch.read(v, f, "owner").pvalue > 1e-3  # the unmarked mesh


def test_invariant_channel_declines_a_mesh_too_small_or_too_round():
    tiny = irregular_sphere(1, 80)  # fewer vertices than eigenpairs
    assert InvariantChannel().embed(*tiny, BITS, "k", BUDGETS["invisible"]) is None
    v, f = irregular_sphere(1, 3000)
    squashed = v * [1.0, 1.0, 0.5]  # two equal principal extents: the frame could turn about the third
    ch = InvariantChannel(min_frame_gap=0.5)
    assert ch.embed(squashed, f, BITS, "k", BUDGETS["invisible"]) is None


# ---- the keyed lattice -------------------------------------------------------------------------


def test_lattice_is_keyed():
    v, f = blob(1, 800)
    lat = LatticeChannel()
    on = lat.embed(v, f, BITS, salt=1234)
    assert np.array_equal(lat.read(on, f, salt=1234).logits > 0, BITS.astype(bool))
    other = lat.read(on, f, salt=99)
    assert other is None or (np.asarray(other.logits > 0) == BITS.astype(bool)).mean() < 0.8


def test_lattice_quick_search_reads_a_large_mesh_as_the_full_search_does(monkeypatch):
    from lit_meshwm.watermark import lattice

    g = np.stack(np.meshgrid(np.arange(160.0), np.arange(160.0), indexing="ij"), -1).reshape(-1, 2)
    v = np.c_[g, 3.0 * np.sin(g[:, :1] / 9.0) * np.cos(g[:, 1:] / 13.0)]  # 25600 vertices: a bumpy sheet
    q = np.arange(160 * 160).reshape(160, 160)[:-1, :-1].ravel()
    f = np.concatenate([np.c_[q, q + 160, q + 1], np.c_[q + 1, q + 160, q + 161]])
    lat = LatticeChannel()
    on = lat.embed(v, f, BITS, salt=7)
    noisy = on + np.random.default_rng(0).normal(0, 0.02 * 2.0 ** lat.exponent(v, f), on.shape)
    sizes, read_at, quick_sample = [], LatticeChannel._read_at, lattice.QUICK_SAMPLE

    def spy(self, x, k, salt=0):
        sizes.append(len(x))
        return read_at(self, x, k, salt)

    monkeypatch.setattr(LatticeChannel, "_read_at", spy)
    for x in (on, noisy):
        sizes.clear()
        quick = lat.read(x, f, salt=7)
        assert sizes[0] < len(v) and sizes[-1] == len(v) and len(sizes) == 8  # 7 steps on a sample, then one read
        monkeypatch.setattr(lattice, "QUICK_SAMPLE", 10**9)  # the full search alone
        full = lat.read(x, f, salt=7)
        monkeypatch.setattr(lattice, "QUICK_SAMPLE", quick_sample)
        assert quick.exponent == full.exponent and quick.coherence == full.coherence
        np.testing.assert_array_equal(quick.logits, full.logits)
        assert np.array_equal(quick.logits > 0, BITS.astype(bool))
    assert lat.read(v, f, salt=7) is None  # no mark: neither search claims one


# ---- the API's default -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def wm():
    return api.load()  # the shipped card; the invisible default writes no network displacement


def test_default_is_invisible_and_reports_its_distortion(wm):
    v, f = blob(2)
    result = wm.watermark((v, f), "ACME-0042", key="k")
    w, _ = result.mesh
    assert wm.budget.name == "invisible" and result.report["invariant_channel"]
    d = result.distortion
    assert d == measure_distortion(v, w, f) and d["mrms_diag"] <= 2.7e-4 and d["flipped"] == 0
    res = wm.extract((w, f), key="k")
    assert res.ok and res.message == "ACME-0042" and res.channel == "lattice"  # intact: the invariant is not read
    assert res.report["invariant_pvalue"] is None and res.report["lattice_coherence"] >= 50


def test_default_reads_after_a_similarity_and_never_invents(wm):
    v, f = blob(4)
    w, _ = wm.embed((v, f), "LOT-7", key="k")
    turned = 3.0 * Rotation.from_euler("xyz", [120, -75, 40], degrees=True).apply(w) + 5.0
    res = wm.extract((turned, f), key="k")
    assert res.ok and res.message == "LOT-7" and res.channel == "invariant"
    for mesh, key in (((w, f), "wrong"), ((w, f), None), ((v, f), "k")):  # another key, no key, unmarked
        miss = wm.extract(mesh, key=key)
        assert miss.message is None and not miss.ok and miss.channel is None
        assert not wm.detect(mesh, key=key) and not wm.detect(mesh, key=key, message="LOT-7")


def test_a_copied_raw_read_does_not_forge_the_owners_mark(wm):
    v, f = blob(5)
    w, _ = wm.embed((v, f), "ACME-0042", key="owner")
    raw = wm.extract((w, f), key=None, kind="bits")  # what an attacker without the key can read
    other_v, other_f = blob(6)
    forged, _ = wm.embed((other_v, other_f), raw.bits, key=None)
    assert not wm.detect((forged, other_f), key="owner", message="ACME-0042")
    assert wm.extract((forged, other_f), key="owner").message is None


def test_budget_setting_is_validated():
    with pytest.raises(MeshWMError, match="budget"):
        api.load(budget="loud")


def test_a_second_mark_under_another_key_leaves_the_first_detectable(wm):
    mesh = procedural_meshes(5)[4]  # genus-4: 2982 vertices
    v, f = mesh.vertices, mesh.faces
    w, _ = wm.embed((v, f), "ACME-0042", key="owner")
    both, _ = wm.embed((w, f), "EVIL-9999", key="other")  # the pools overlap in half of their coefficients
    assert wm.detect((both, f), key="owner", message="ACME-0042")
    assert wm.extract((both, f), key="other").message == "EVIL-9999"
    owner = wm.extract((both, f), key="owner")  # damaged: the text or nothing, never another text
    assert owner.message in (None, "ACME-0042")
    assert owner.message is None or owner.num_bit_errors <= MAX_CORRECTED_BITS


def test_rotation_by_5_deg_and_loop_subdivision_read_back(wm):
    from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays

    mesh = procedural_meshes(5)[4]
    w, _ = wm.embed((mesh.vertices, mesh.faces), "ACME-0042", key="k")
    turned = attack_arrays(w, mesh.faces, AttackSpec("rotation", 5.0), 0)
    assert wm.extract(turned, key="k").message == "ACME-0042"  # the invariant channel reads any pose
    loop = attack_arrays(w, mesh.faces, AttackSpec("subdivision_loop", 1.0), 0)
    read = wm.extract(loop, key="k")  # read on the mesh the subdivision came from
    assert read.message == "ACME-0042" and read.report["subdivided"] == "loop"
    assert read.channel == "lattice"  # the coarse coordinates are the marked ones: the lattice reads intact
    unmarked = attack_arrays(mesh.vertices, mesh.faces, AttackSpec("subdivision_loop", 1.0), 0)
    miss = wm.extract(unmarked, key="k")
    assert miss.message is None and miss.channel is None and miss.report["subdivided"] == "loop"
    assert wm.extract(loop, key="other").message is None
