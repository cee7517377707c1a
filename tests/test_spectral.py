"""The spectral QIM channel: basis, layout, round trip, what it reads through and what it does not."""
import warnings

import numpy as np
import pytest
import trimesh
from helpers import irregular_sphere as irregular

from lit_meshwm.watermark.spectral import SpectralChannel, laplacian_basis


def unit_cube(v):
    lo, hi = v.min(0), v.max(0)
    return (v - (lo + hi) / 2) / (hi - lo).max()


@pytest.fixture(scope="module")
def marked():
    v, f = irregular()
    x = unit_cube(v)
    ch = SpectralChannel()
    basis = ch.basis(f, len(x))
    bits = np.random.default_rng(1).integers(0, 2, 64)
    disp = ch.embed(x, basis, bits)
    return ch, x, f, bits, x + disp, disp


def test_basis_is_orthonormal_ascending_and_starts_with_the_constant_vector():
    v, f = irregular(n=600)
    b = laplacian_basis(f, len(v), 20)
    assert b.vectors.shape == (len(v), 20)
    np.testing.assert_allclose(b.vectors.T @ b.vectors, np.eye(20), atol=1e-8)
    assert np.all(np.diff(b.eigvals) >= -1e-12) and abs(b.eigvals[0]) < 1e-8
    assert np.allclose(np.abs(b.vectors[:, 0]), 1 / np.sqrt(len(v)), atol=1e-6)
    f = np.asarray(f)
    edges = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1), axis=0)
    np.testing.assert_array_equal(b.degrees, np.bincount(edges.ravel(), minlength=len(v)))  # distinct neighbours


def test_dense_and_sparse_solvers_agree():
    v, f = irregular(n=800)
    from lit_meshwm.watermark import spectral

    sparse = laplacian_basis(f, len(v), 30)
    old = spectral.DENSE_BELOW
    spectral.DENSE_BELOW = 10**9
    try:
        dense = laplacian_basis(f, len(v), 30)
    finally:
        spectral.DENSE_BELOW = old
    np.testing.assert_allclose(sparse.eigvals, dense.eigvals, atol=1e-8)
    np.testing.assert_allclose(np.abs(sparse.vectors.T @ dense.vectors).diagonal(), 1.0, atol=1e-6)


def test_bits_come_back_exactly_with_full_coherence(marked):
    ch, x, f, bits, xw, disp = marked
    logits, z = ch.read(xw, ch.basis(f, len(xw)))
    assert np.array_equal(logits > 0, bits.astype(bool))
    assert np.allclose(np.abs(logits), ch.amplitude, rtol=1e-6)
    assert z == pytest.approx(np.sqrt(2 * 64), rel=1e-6)


def test_the_displacement_is_smooth_and_its_rms_follows_the_step(marked):
    ch, x, f, bits, xw, disp = marked
    rms = np.sqrt((disp ** 2).sum(1).mean())
    n = len(x)
    radius = np.sqrt(((x - x.mean(0)) ** 2).sum(1).mean())
    expected = radius * ch.step * np.sqrt(64 / 12 / n)  # step D S ~ step * radius; D^2 / 12 per bit
    assert 0.5 * expected < rms < 1.5 * expected
    basis = ch.basis(f, n)
    ref, carriers = ch.layout(basis)
    coeff = basis.vectors.T @ disp
    assert np.abs(coeff[:ref]).max() < 1e-9  # the reference band (and the centroid) is left alone
    assert np.abs(coeff[carriers]).max() > 0


def test_it_reads_through_similarity_reordering_and_gaussian_noise(marked):
    ch, x, f, bits, xw, disp = marked
    n = len(xw)
    rng = np.random.default_rng(3)
    perm = rng.permutation(n)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(n)
    moved = 2.5 * xw[perm] + np.array([1.0, -2.0, 0.5])
    logits, z = ch.read(moved, ch.basis(inv[f], n))
    assert np.array_equal(logits > 0, bits.astype(bool)) and z > 10
    noisy = xw + 0.03 * rng.standard_normal(xw.shape)  # the paper's training strength, unit cube
    logits, z = ch.read(noisy, ch.basis(f, n))
    assert ((logits > 0) == bits.astype(bool)).mean() >= 0.95 and z > 4


def test_unmarked_meshes_and_other_connectivity_are_incoherent(marked):
    ch, x, f, bits, xw, disp = marked
    zs = []
    for seed in range(4):
        v, g = irregular(seed=10 + seed)
        zs.append(ch.read(unit_cube(v), ch.basis(g, len(v)))[1])
    # the marked mesh with another connectivity: its own hull of a subset of its vertices
    keep = np.random.default_rng(0).random(len(xw)) < 0.8
    hull = trimesh.convex.convex_hull(xw[keep])
    zs.append(ch.read(np.asarray(hull.vertices), ch.basis(np.asarray(hull.faces), len(hull.vertices)))[1])
    assert max(abs(z) for z in zs) < 4.0, zs


def test_a_symmetric_or_tiny_mesh_has_no_layout():
    ch = SpectralChannel()
    ico = trimesh.creation.icosphere(subdivisions=2)  # icosahedral symmetry: degenerate eigenvalues
    assert ch.layout(ch.basis(np.asarray(ico.faces), len(ico.vertices))) is None
    tet = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    assert ch.layout(ch.basis(tet, 4)) is None
    assert ch.embed(np.eye(4, 3), ch.basis(tet, 4), np.zeros(64)) is None


def test_bad_settings_are_refused():
    with pytest.raises(ValueError):
        SpectralChannel(step=0.0)
    with pytest.raises(ValueError):
        SpectralChannel(num_eigs=10)


def test_coarse_basis_is_orthonormal_close_to_the_exact_one_and_ignores_vertex_order():
    v, f = irregular(n=20000)  # 6875 vertices, above COARSE_ABOVE
    exact = laplacian_basis(f, len(v), 40)
    coarse = laplacian_basis(f, len(v), 40, coarse=True)
    assert coarse.coarse and not exact.coarse
    np.testing.assert_allclose(coarse.vectors.T @ coarse.vectors, np.eye(40), atol=1e-8)
    assert np.all(coarse.eigvals[1:] >= exact.eigvals[1:] - 1e-9)  # Galerkin: upper bounds
    assert np.all(coarse.eigvals[1:] <= 1.6 * exact.eigvals[1:])
    assert np.all(np.abs(exact.vectors[:, :6].T @ coarse.vectors[:, :6]).diagonal() > 0.9)  # the smoothest agree
    perm = np.random.default_rng(0).permutation(len(v))
    moved = laplacian_basis(np.argsort(perm)[f], len(v), 40, coarse=True)  # the same connectivity, reordered
    np.testing.assert_allclose(moved.eigvals, coarse.eigvals, rtol=1e-8, atol=1e-12)
    apart = np.flatnonzero(np.minimum(np.diff(coarse.eigvals)[:-1], np.diff(coarse.eigvals)[1:]) > 1e-6) + 1
    cos = np.abs((coarse.vectors[perm].T @ moved.vectors).diagonal())
    np.testing.assert_allclose(cos[apart], 1.0, atol=1e-6)


def test_the_two_level_start_gives_the_same_coarse_basis_and_ignores_vertex_order(monkeypatch):
    import lit_meshwm.watermark.spectral as spectral

    v, f = irregular(n=20000)  # 6875 vertices: 859 clusters, of which the start makes 360 for 60 vectors
    arpack = laplacian_basis(f, len(v), 40, coarse=True)
    calls = []
    start = spectral._two_level_start
    monkeypatch.setattr(spectral, "START_ABOVE", 2)  # (the default takes it from 37k vertices up)
    monkeypatch.setattr(spectral, "_two_level_start", lambda *a: calls.append(1) or start(*a))
    two = laplacian_basis(f, len(v), 40, coarse=True)
    assert calls and two.coarse
    np.testing.assert_allclose(two.vectors.T @ two.vectors, np.eye(40), atol=1e-8)
    np.testing.assert_allclose(two.eigvals, arpack.eigvals, rtol=1e-2, atol=1e-12)  # the same basis, nearly
    perm = np.random.default_rng(0).permutation(len(v))
    moved = laplacian_basis(np.argsort(perm)[f], len(v), 40, coarse=True)
    np.testing.assert_allclose(moved.eigvals, two.eigvals, rtol=1e-8, atol=1e-12)
    apart = np.flatnonzero(np.minimum(np.diff(two.eigvals)[:-1], np.diff(two.eigvals)[1:]) > 1e-6) + 1
    np.testing.assert_allclose(np.abs((two.vectors[perm].T @ moved.vectors).diagonal())[apart], 1.0, atol=1e-6)


def test_the_two_level_start_takes_separate_small_parts(monkeypatch):
    import lit_meshwm.watermark.spectral as spectral

    v, f = irregular(n=20000)
    tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # 10 separate tetrahedra: clusters of their own
    f = np.concatenate([f, *(tet + len(v) + 4 * i for i in range(10))])
    seen = []
    start = spectral._two_level_start

    def spy(faces, labels, graph, size):
        seen.append(graph.diagonal())
        return start(faces, labels, graph, size)

    monkeypatch.setattr(spectral, "START_ABOVE", 2)
    monkeypatch.setattr(spectral, "_two_level_start", spy)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # (no division by a zero degree)
        basis = laplacian_basis(f, len(v) + 40, 40, coarse=True)
    assert seen and (seen[0] == 0).sum() >= 1  # a part that is one cluster: a zero row of the clusters' graph
    assert basis.coarse and np.isfinite(basis.vectors).all()
    np.testing.assert_allclose(basis.vectors.T @ basis.vectors, np.eye(40), atol=1e-8)
    assert np.sum(basis.eigvals < 1e-9) == 11  # a constant vector per part


def test_a_symmetric_mesh_gets_the_exact_basis():
    sphere = trimesh.creation.icosphere(5)  # 10242 vertices the connectivity cannot tell apart
    b = laplacian_basis(np.asarray(sphere.faces), len(sphere.vertices), 20, coarse=True)
    assert not b.coarse


def mirrored_disk(n: int = 700, seed: int = 0):
    """A triangulated disk with one mirror symmetry of its connectivity (x -> -x) and no other."""
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(seed)
    half = rng.random((n, 2)) * [1.0, 2.0] - [0.0, 1.0]
    half = half[half[:, 0] > 0.02]
    axis = np.c_[np.zeros(25), np.linspace(-1.0, 1.0, 25)]
    pts = np.r_[axis, half]
    tri = Delaunay(pts).simplices
    mirror = np.r_[np.arange(len(axis)), len(pts) + np.arange(len(half))]  # axis points map to themselves
    flat = np.r_[pts, half * [-1.0, 1.0]]
    faces = np.r_[tri, mirror[tri][:, ::-1]]
    v = np.c_[flat, 0.2 * np.cos(3 * flat[:, 1]) + 0.1 * flat[:, 0] ** 2]
    return v, faces


def test_a_mirror_symmetric_connectivity_gets_the_exact_basis_from_its_two_halves():
    v, f = mirrored_disk()
    whole = laplacian_basis(f, len(v), 60)  # the plain exact solve
    split = laplacian_basis(f, len(v), 60, coarse=True)  # found the mirror: two half-size solves
    assert not split.coarse
    np.testing.assert_allclose(split.eigvals, whole.eigvals, rtol=1e-9, atol=1e-12)
    apart = np.flatnonzero(np.minimum(np.diff(whole.eigvals)[:-1], np.diff(whole.eigvals)[1:]) > 1e-6) + 1
    cos = (split.vectors.T @ whole.vectors).diagonal()
    np.testing.assert_allclose(np.abs(cos[apart]), 1.0, atol=1e-6)
    sign = np.sign(cos[apart])
    aligned = split.walk[np.ix_(apart, apart)] * sign[:, None] * sign[None, :]
    np.testing.assert_allclose(aligned, whole.walk[np.ix_(apart, apart)], atol=1e-9)


def test_the_involution_is_the_mirror_and_nothing_else_is_taken_for_one():
    import scipy.sparse as sp

    from lit_meshwm.geometry.coarsen import vertex_names
    from lit_meshwm.watermark.spectral import _involution

    def graph(f, n):
        e = np.r_[f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]
        a = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
        return ((a + a.T) > 0).astype(float)

    v, f = mirrored_disk()
    sigma = _involution(vertex_names(f, len(v)), graph(f, len(v)))
    assert sigma is not None
    np.testing.assert_allclose(v[sigma][:, 0], -v[:, 0])  # x -> -x
    np.testing.assert_allclose(v[sigma][:, 1], v[:, 1])
    irregular_v, irregular_f = irregular(n=600)  # no two vertices share a name
    assert _involution(vertex_names(irregular_f, len(irregular_v)), graph(irregular_f, len(irregular_v))) is None
    sphere = trimesh.creation.icosphere(2)  # names shared by many vertices: not a mirror's pairs
    sf = np.asarray(sphere.faces)
    assert _involution(vertex_names(sf, len(sphere.vertices)), graph(sf, len(sphere.vertices))) is None
