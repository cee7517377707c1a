"""Distortion metrics against brute-force oracles, closed forms and invariances."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
import trimesh
from scipy.spatial.distance import cdist

import lit_meshwm.metrics.distance as dist_mod
from lit_meshwm.metrics.distance import (
    DistortionReport,
    MeshMetricInputError,
    chamfer_distance,
    distortion,
    mrms,
    paired_max_displacement,
    point_to_surface_distance,
    snr_db,
    surface_hausdorff,
    vertex_hausdorff,
)

# samples per surface in tests that do not need the default 20k (keeps the file fast)
FEW = 3000


# --------------------------------------------------------------------------- helpers


def grid(n: int, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Flat ``n x n``-vertex square ``[0, size]^2`` in the z = 0 plane, ``2 (n-1)^2`` faces."""
    xs = np.linspace(0.0, size, n)
    x, y = np.meshgrid(xs, xs, indexing="ij")
    verts = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)  # (n*n, 3)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])  # (2 (n-1)^2, 3)
    return verts, faces


def sphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def oracle_point_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Exact distance by enumerating the minimiser candidates of a convex quadratic on a triangle.

    The closest point is either the in-plane stationary point (if it lies inside) or the
    clamped projection on one of the three edges: take the best of all of them.
    """
    candidates = []
    for s, e in ((a, b), (b, c), (c, a)):
        d = e - s
        dd = float(d @ d)
        t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((p - s) @ d) / dd))
        candidates.append(s + t * d)
    basis = np.stack([b - a, c - a], axis=1)  # (3, 2)
    x = np.linalg.lstsq(basis, p - a, rcond=None)[0]  # (2,)
    if x[0] >= 0.0 and x[1] >= 0.0 and x.sum() <= 1.0:
        candidates.append(a + basis @ x)
    return min(float(np.linalg.norm(p - q)) for q in candidates)


def oracle_point_surface(points: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Brute force: every point against every triangle."""
    tri = verts[faces]
    return np.array([min(oracle_point_triangle(p, *t) for t in tri) for p in points])


def max_circumradius(verts: np.ndarray, faces: np.ndarray) -> float:
    """Largest triangle circumradius: bounds the distance from any surface point to a vertex."""
    tri = verts[faces]
    la = np.linalg.norm(tri[:, 1] - tri[:, 2], axis=1)
    lb = np.linalg.norm(tri[:, 0] - tri[:, 2], axis=1)
    lc = np.linalg.norm(tri[:, 0] - tri[:, 1], axis=1)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return float(np.max(la * lb * lc / (4.0 * area)))


def relabel(verts: np.ndarray, faces: np.ndarray, perm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """New vertex ``i`` is old vertex ``perm[i]``; faces follow through the inverse permutation."""
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    return verts[perm], inv[faces]


def reorder_faces(faces: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Shuffle faces and rotate each face's corners cyclically (orientation kept)."""
    rolled = np.stack([np.roll(f, int(r)) for f, r in zip(faces, rng.integers(0, 3, len(faces)))])
    return rolled[rng.permutation(len(faces))]


def assert_reports_close(r1: DistortionReport, r2: DistortionReport, rtol: float = 1e-12) -> None:
    for key, v1 in r1.as_dict().items():
        v2 = r2.as_dict()[key]
        assert (math.isnan(v1) and math.isnan(v2)) or v1 == pytest.approx(v2, rel=rtol, abs=1e-15), key


# --------------------------------------------------------------------------- point-to-surface


@pytest.mark.parametrize("seed", range(2))
def test_point_to_surface_distance_matches_brute_force_oracle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    verts, faces = sphere(1)
    verts = verts + rng.normal(0.0, 0.05, verts.shape)
    # points near the surface, inside, far outside and exactly on vertices
    points = np.concatenate([
        verts[rng.integers(0, len(verts), 40)] * rng.uniform(0.8, 1.2, (40, 1)),
        rng.normal(0.0, 0.3, (20, 3)),
        rng.normal(0.0, 3.0, (20, 3)),
        verts[:5],
    ])
    got = point_to_surface_distance(points, verts, faces)
    np.testing.assert_allclose(got, oracle_point_surface(points, verts, faces), rtol=1e-10, atol=1e-12)


def test_point_to_surface_distance_matches_trimesh_closest_point() -> None:
    # points well off the surface: for points within ~1e-4 of it trimesh 5.2's tie-break
    # (squared distances vs tol.merge) sometimes returns a neighbouring, farther triangle
    rng = np.random.default_rng(0)
    mesh = trimesh.creation.torus(1.0, 0.3, major_sections=24, minor_sections=8)
    points = rng.uniform(-1.5, 1.5, (500, 3))
    _, expected, _ = trimesh.proximity.closest_point(mesh, points)
    got = point_to_surface_distance(points, mesh.vertices, mesh.faces)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_point_to_surface_distance_is_exact_with_mixed_triangle_sizes_and_degenerates() -> None:
    # one huge triangle, a fine grid far from it, a sliver and a collinear (zero-area) triangle
    g_verts, g_faces = grid(6, size=0.2)
    big = np.array([[-5.0, -5.0, 1.0], [5.0, -5.0, 1.0], [0.0, 5.0, 1.5]])
    sliver = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.5, 1e-7, -1.0]])
    collinear = np.array([[0.0, 1.0, -2.0], [0.5, 1.0, -2.0], [1.0, 1.0, -2.0]])
    verts = np.concatenate([g_verts, big, sliver, collinear])
    n = len(g_verts)
    faces = np.concatenate([g_faces, np.arange(n, n + 9).reshape(3, 3)])
    rng = np.random.default_rng(1)
    points = np.concatenate([rng.uniform(-1.0, 1.5, (150, 3)), rng.uniform(-6.0, 6.0, (50, 3))])
    assert len(dist_mod._Surface(verts, faces).groups) > 1  # the huge triangle has its own KD-tree
    got = point_to_surface_distance(points, verts, faces)
    np.testing.assert_allclose(got, oracle_point_surface(points, verts, faces), rtol=1e-10, atol=1e-12)


def test_point_to_surface_distance_stays_exact_when_candidate_lists_overflow(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    # a fan of 64 triangles around one vertex: a point above it has all 64 within reach,
    # and with 2 neighbours per first KD query most points need the widened re-query
    monkeypatch.setattr(dist_mod, "_NUM_NEIGHBOURS", 2)
    angles = np.linspace(0.0, 2.0 * np.pi, 65)[:-1]
    rim = np.stack([np.cos(angles), np.sin(angles), 0.1 * np.sin(3 * angles)], axis=1)
    verts = np.concatenate([np.zeros((1, 3)), rim])
    faces = np.stack([np.zeros(64, dtype=np.int64), 1 + np.arange(64), 1 + (np.arange(64) + 1) % 64], axis=1)
    rng = np.random.default_rng(2)
    points = np.concatenate([rng.normal(0.0, 0.2, (60, 3)), rng.normal(0.0, 1.0, (60, 3))])
    with caplog.at_level(logging.DEBUG, logger=dist_mod.__name__):
        got = point_to_surface_distance(points, verts, faces)
    assert "more than 2 candidates" in caplog.text
    np.testing.assert_allclose(got, oracle_point_surface(points, verts, faces), rtol=1e-10, atol=1e-12)


# --------------------------------------------------------------------------- vertex metrics


def test_vertex_hausdorff_and_chamfer_match_pairwise_distance_matrix() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(70, 3))
    d = cdist(a, b)  # (50, 70)
    assert vertex_hausdorff(a, b) == pytest.approx(max(d.min(1).max(), d.min(0).max()), rel=1e-12)
    assert chamfer_distance(a, b) == pytest.approx(np.mean(d.min(1) ** 2) + np.mean(d.min(0) ** 2), rel=1e-12)
    assert paired_max_displacement(a, b[:50]) == pytest.approx(np.diag(d[:, :50]).max(), rel=1e-12)


def test_snr_db_matches_formula_and_ignores_common_translation_and_scale() -> None:
    rng = np.random.default_rng(0)
    v = rng.normal(size=(30, 3))
    w = v + rng.normal(0.0, 0.01, v.shape)
    expected = 10.0 * np.log10(np.sum((v - v.mean(0)) ** 2) / np.sum((w - v) ** 2))
    assert snr_db(v, w) == pytest.approx(expected, rel=1e-12)
    assert snr_db(3.0 * v + 7.0, 3.0 * w + 7.0) == pytest.approx(expected, rel=1e-9)
    assert snr_db(v, v) == math.inf


# --------------------------------------------------------------------------- closed forms


def test_identical_meshes_give_zero_distortion_and_infinite_snr() -> None:
    verts, faces = sphere(2)
    report = distortion(verts, faces, verts.copy(), faces.copy(), num_samples=FEW)
    assert report.hd_vertex == 0.0
    assert report.hd_surface < 1e-12
    assert report.mrms < 1e-12
    assert report.chamfer == 0.0
    assert report.max_displacement == 0.0
    assert report.snr_db == math.inf


@pytest.mark.parametrize("t", [1e-3, 0.05, 0.7])
def test_translating_a_flat_square_along_its_normal_by_t_gives_t(t: float) -> None:
    verts, faces = grid(5)
    moved = verts + np.array([0.0, 0.0, t])
    report = distortion(verts, faces, moved, faces, num_samples=FEW)
    assert report.hd_surface == pytest.approx(t, rel=1e-12)
    assert report.hd_vertex == pytest.approx(t, rel=1e-12)
    assert report.mrms == pytest.approx(t, rel=1e-12)
    assert report.mrms_relative == pytest.approx(t / math.sqrt(2.0), rel=1e-12)
    assert report.chamfer == pytest.approx(2.0 * t * t, rel=1e-12)
    assert report.max_displacement == pytest.approx(t, rel=1e-12)
    signal = np.sum((verts - verts.mean(0)) ** 2)
    assert report.snr_db == pytest.approx(10.0 * math.log10(signal / (len(verts) * t * t)), rel=1e-12)


def test_sliding_a_unit_square_in_plane_by_s_gives_hausdorff_s_and_rms_of_a_strip() -> None:
    # every point of A within s of the edge x = 0 is (s - x) away from B = A + (s, 0, 0),
    # so the one-sided mean square is int_0^s (s - x)^2 dx = s^3 / 3 (unit area), both ways
    s = 0.1
    verts, faces = grid(6)
    moved = verts + np.array([s, 0.0, 0.0])
    assert surface_hausdorff(verts, faces, moved, faces) == pytest.approx(s, rel=1e-12)
    # 20k samples: the RMS estimate has a ~1.5 % standard error here
    assert mrms(verts, faces, moved, faces) == pytest.approx(math.sqrt(s**3 / 3.0), rel=0.06)


def test_mrms_relative_divides_by_the_bounding_box_diagonal_of_the_first_mesh() -> None:
    verts, faces = sphere(2)
    rng = np.random.default_rng(0)
    small = (verts + rng.normal(0.0, 0.01, verts.shape)) * 0.5
    a = mrms(verts * 0.5, faces, small, faces, num_samples=FEW)
    rel = mrms(verts * 0.5, faces, small, faces, num_samples=FEW, relative=True)
    diag = np.linalg.norm(verts.max(0) - verts.min(0)) * 0.5
    assert rel == pytest.approx(a / diag, rel=1e-12)


# --------------------------------------------------------------------------- invariances


def test_surface_metrics_are_symmetric_in_their_two_meshes() -> None:
    a_verts, a_faces = sphere(2)
    b_verts, b_faces = sphere(3)
    b_verts = b_verts * 1.02 + 0.01
    ab = distortion(a_verts, a_faces, b_verts, b_faces, num_samples=FEW)
    ba = distortion(b_verts, b_faces, a_verts, a_faces, num_samples=FEW)
    for key in ("hd_vertex", "hd_surface", "mrms", "chamfer"):
        assert getattr(ab, key) == pytest.approx(getattr(ba, key), rel=1e-12), key


@pytest.mark.parametrize("seed", range(2))
def test_vertex_and_face_reordering_leave_every_metric_unchanged(seed: int) -> None:
    rng = np.random.default_rng(seed)
    verts, faces = sphere(2)
    wm = verts + rng.normal(0.0, 0.01, verts.shape)
    ref = distortion(verts, faces, wm, faces, num_samples=FEW, seed=seed)
    # the same vertex permutation on both keeps the correspondence: every metric is unchanged
    perm = rng.permutation(len(verts))
    pv, pf = relabel(verts, faces, perm)
    assert_reports_close(distortion(pv, pf, wm[perm], pf, num_samples=FEW, seed=seed), ref)
    # faces shuffled and corners rotated, independently on each mesh
    fa, fb = reorder_faces(faces, rng), reorder_faces(faces, rng)
    assert_reports_close(distortion(verts, fa, wm, fb, num_samples=FEW, seed=seed), ref)
    # an independent relabelling of one mesh only breaks the pairing, not the unpaired metrics
    qv, qf = relabel(wm, faces, rng.permutation(len(verts)))
    other = distortion(verts, faces, qv, qf, num_samples=FEW, seed=seed)
    for key in ("hd_vertex", "hd_surface", "mrms", "mrms_relative", "chamfer"):
        assert getattr(other, key) == pytest.approx(getattr(ref, key), rel=1e-12), key


@pytest.mark.parametrize("scale", [1e-4, 1e4])
def test_metrics_scale_with_the_mesh_units(scale: float) -> None:
    # no absolute tolerance inside the search may break exactness at small or large scales
    rng = np.random.default_rng(0)
    verts, faces = sphere(2)
    wm = verts + rng.normal(0.0, 0.01, verts.shape)
    ref = distortion(verts, faces, wm, faces, num_samples=FEW)
    got = distortion(verts * scale, faces, wm * scale, faces, num_samples=FEW)
    for key in ("hd_vertex", "hd_surface", "mrms", "max_displacement", "bbox_diagonal"):
        assert getattr(got, key) == pytest.approx(getattr(ref, key) * scale, rel=1e-9), key
    assert got.chamfer == pytest.approx(ref.chamfer * scale**2, rel=1e-9)
    assert got.mrms_relative == pytest.approx(ref.mrms_relative, rel=1e-9)
    assert got.snr_db == pytest.approx(ref.snr_db, rel=1e-9)


def test_same_seed_repeats_exactly_and_other_seeds_agree_statistically() -> None:
    verts, faces = sphere(2)
    wm = verts + np.random.default_rng(0).normal(0.0, 0.01, verts.shape)
    first = distortion(verts, faces, wm, faces, num_samples=FEW, seed=3)
    assert distortion(verts, faces, wm, faces, num_samples=FEW, seed=3) == first
    other = distortion(verts, faces, wm, faces, num_samples=FEW, seed=4)
    assert other.mrms != first.mrms
    assert other.mrms == pytest.approx(first.mrms, rel=0.05)


# --------------------------------------------------------------------------- bounds


@pytest.mark.parametrize("seed", range(3))
def test_surface_hausdorff_is_at_most_the_paired_max_displacement_for_shared_connectivity(seed: int) -> None:
    # a surface point with barycentric weights l moves by at most sum_j l_j |a_j - b_j|
    rng = np.random.default_rng(seed)
    verts, faces = sphere(2)
    moved = verts + rng.normal(0.0, 0.02, verts.shape) + rng.normal(0.0, 0.05, 3)
    report = distortion(verts, faces, moved, faces, num_samples=FEW, seed=seed)
    assert report.hd_surface <= report.max_displacement * (1 + 1e-12)
    assert report.hd_vertex <= report.max_displacement * (1 + 1e-12)


@pytest.mark.parametrize("b_subdivisions", [1, 2, 3])
def test_vertex_and_surface_hausdorff_differ_by_at_most_the_covering_radius(b_subdivisions: int) -> None:
    # HD_s <= HD_v + max(cov_A, cov_B) and HD_v <= HD_s + max(cov_A, cov_B), cov <= circumradius;
    # the second needs the vertices among the samples, so it holds for the sampled HD too
    rng = np.random.default_rng(b_subdivisions)
    a_verts, a_faces = sphere(2)
    b_verts, b_faces = sphere(b_subdivisions)
    b_verts = b_verts * 1.03 + rng.normal(0.0, 0.02, b_verts.shape)
    report = distortion(a_verts, a_faces, b_verts, b_faces, num_samples=FEW)
    cov = max(max_circumradius(a_verts, a_faces), max_circumradius(b_verts, b_faces))
    assert abs(report.hd_surface - report.hd_vertex) <= cov
    assert report.hd_surface > 0.0 and report.hd_vertex > 0.0


def test_neither_hausdorff_bounds_the_other_in_general() -> None:
    # same vertices, the bent quad's diagonal flipped: vertex HD 0, surface HD > 0
    quad = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.5], [0.0, 1.0, 0.0]])
    diag_02, diag_13 = np.array([[0, 1, 2], [0, 2, 3]]), np.array([[0, 1, 3], [1, 2, 3]])
    flip = distortion(quad, diag_02, quad, diag_13, num_samples=FEW)
    assert flip.hd_vertex == 0.0 and flip.hd_surface > 0.1
    # a flat grid with its centre vertex slid in the plane: same surface, vertex HD 0.2
    verts, faces = grid(3)
    slid = verts.copy()
    slid[4, 0] += 0.2
    slide = distortion(verts, faces, slid, faces, num_samples=FEW)
    assert slide.hd_surface < 1e-12 and slide.hd_vertex == pytest.approx(0.2, rel=1e-12)


# --------------------------------------------------------------------------- report


def test_distortion_report_agrees_with_the_single_metric_functions() -> None:
    rng = np.random.default_rng(0)
    verts, faces = sphere(2)
    wm = verts + rng.normal(0.0, 0.01, verts.shape)
    report = distortion(verts, faces, wm, faces, num_samples=FEW, seed=1)
    assert report.hd_vertex == vertex_hausdorff(verts, wm)
    assert report.hd_surface == surface_hausdorff(verts, faces, wm, faces, num_samples=FEW, seed=1)
    assert report.mrms == mrms(verts, faces, wm, faces, num_samples=FEW, seed=1)
    assert report.mrms_relative == pytest.approx(
        mrms(verts, faces, wm, faces, num_samples=FEW, seed=1, relative=True), rel=1e-12
    )
    assert report.chamfer == chamfer_distance(verts, wm)
    assert report.snr_db == snr_db(verts, wm)
    assert report.max_displacement == paired_max_displacement(verts, wm)
    assert set(report.as_dict()) >= {"hd_vertex", "hd_surface", "mrms", "chamfer", "snr_db"}


def test_distortion_with_a_different_vertex_count_gives_nan_paired_metrics() -> None:
    a_verts, a_faces = sphere(2)
    b = trimesh.Trimesh(a_verts, a_faces, process=False).subdivide()  # same surface, more vertices
    report = distortion(a_verts, a_faces, b.vertices, b.faces, num_samples=FEW)
    assert math.isnan(report.snr_db) and math.isnan(report.max_displacement)
    # midpoint subdivision keeps the surface: the new vertices sit on A, the old ones on B
    assert report.hd_surface < 1e-12
    assert report.hd_vertex > 0.0 and np.isfinite(report.chamfer)


def test_torch_tensors_give_the_same_result_as_numpy_arrays() -> None:
    torch = pytest.importorskip("torch")
    verts, faces = sphere(1)
    wm = verts + 0.01
    expected = distortion(verts, faces, wm, faces, num_samples=500)
    tv, tf, tw = torch.from_numpy(verts), torch.from_numpy(faces), torch.from_numpy(wm)
    assert distortion(tv, tf, tw, tf, num_samples=500) == expected
    # float32 input is accepted (and computed in float64 after its own rounding)
    assert vertex_hausdorff(tv.float(), wm) == pytest.approx(expected.hd_vertex, abs=1e-6)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda v, f: vertex_hausdorff(v[:, :2], v), "a_verts: expected vertices of shape"),
        (lambda v, f: vertex_hausdorff(v, np.zeros((0, 3))), "b_verts: has no vertices"),
        (lambda v, f: snr_db(v, v[:-1]), "wm_verts: paired metric needs the same vertex count"),
        (lambda v, f: paired_max_displacement(v, np.full_like(v, np.nan)), "b_verts: contains NaN"),
        (lambda v, f: surface_hausdorff(v, f.T, v, f), "PyG's (3, F) layout"),
        (lambda v, f: surface_hausdorff(v, f, v, f + len(v)), "b_faces: vertex index out of range"),
        (lambda v, f: surface_hausdorff(v, f.astype(float), v, f), "a_faces: expected integer"),
        (lambda v, f: mrms(v, f, v, f, num_samples=0), "num_samples: expected a positive integer"),
        (lambda v, f: distortion(v, f, v, f, seed=-1), "seed: expected a non-negative integer"),
    ],
)
def test_bad_input_raises_a_one_line_error_naming_the_argument(call, message: str) -> None:
    verts, faces = sphere(1)
    with pytest.raises(MeshMetricInputError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        call(verts, faces)
    assert isinstance(info.value, ValueError) and "\n" not in str(info.value)
