"""Cotangent Laplace-Beltrami spectra: the operator against a loop oracle, the sphere's known
eigenvalues, Parseval, and where smooth and rough displacements put their power."""
from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from lit_meshwm.viz.spectrum import (
    SpectrumError,
    compute_spectra,
    cotangent_laplacian,
    laplace_beltrami_basis,
    plot_spectra,
    power_spectrum,
)


def _sphere(sub=2):
    m = trimesh.creation.icosphere(sub)
    return np.asarray(m.vertices), np.asarray(m.faces)


def _naive_cotangent(verts, faces):
    """Loop oracle: for every face and corner, half the cotangent goes to the opposite edge."""
    n = len(verts)
    lap = np.zeros((n, n))
    mass = np.zeros(n)
    for f in faces:
        a, b, c = verts[f]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
        for k in range(3):
            o, i, j = f[k], f[(k + 1) % 3], f[(k + 2) % 3]
            u, w = verts[i] - verts[o], verts[j] - verts[o]
            cot = np.dot(u, w) / np.linalg.norm(np.cross(u, w))
            lap[i, j] -= 0.5 * cot
            lap[j, i] -= 0.5 * cot
            lap[i, i] += 0.5 * cot
            lap[j, j] += 0.5 * cot
            mass[o] += area / 3
    return lap, mass


def test_cotangent_laplacian_matches_a_loop_oracle_on_a_random_mesh():
    rng = np.random.default_rng(0)
    verts, faces = _sphere(1)
    verts = verts + rng.normal(0, 0.05, verts.shape)
    lap, mass = cotangent_laplacian(verts, faces)
    ref_lap, ref_mass = _naive_cotangent(verts, faces)
    np.testing.assert_allclose(lap.toarray(), ref_lap, atol=1e-12)
    np.testing.assert_allclose(mass, ref_mass, atol=1e-14)
    np.testing.assert_allclose(lap @ np.ones(len(verts)), 0.0, atol=1e-12)  # constants are harmonic


def test_sphere_eigenvalues_are_the_spherical_harmonics_l_times_l_plus_1():
    verts, faces = _sphere(3)  # 642 vertices: the sparse shift-invert path
    basis = laplace_beltrami_basis(verts, faces, k=16)
    lam = basis.eigenvalues / (4 * np.pi)  # unit total area: lambda * area = l (l + 1) on a unit sphere
    expected = np.repeat([0, 2, 6, 12], [1, 3, 5, 7]).astype(float)
    np.testing.assert_allclose(lam, expected, atol=0.05 * expected.max())
    gram = basis.eigenvectors.T @ (basis.mass[:, None] * basis.eigenvectors)
    np.testing.assert_allclose(gram, np.eye(16), atol=1e-8)  # M-orthonormal


def test_sparse_and_dense_solvers_agree():
    from lit_meshwm.viz import spectrum

    verts, faces = _sphere(3)
    sparse = laplace_beltrami_basis(verts, faces, k=10)
    old = spectrum.DENSE_MAX_VERTICES
    spectrum.DENSE_MAX_VERTICES = 10_000
    try:
        dense = laplace_beltrami_basis(verts, faces, k=10)
    finally:
        spectrum.DENSE_MAX_VERTICES = old
    np.testing.assert_allclose(sparse.eigenvalues, dense.eigenvalues, rtol=1e-6, atol=1e-8)


def test_full_spectrum_keeps_all_the_power_parseval():
    verts, faces = _sphere(1)
    verts = verts * [1.0, 0.7, 1.3]
    basis = laplace_beltrami_basis(verts, faces, k=len(verts))
    assert basis.power(verts).sum() == pytest.approx((basis.mass * (verts ** 2).sum(1)).sum(), rel=1e-9)


def test_spectrum_does_not_change_with_the_vertex_order():
    verts, faces = _sphere(2)
    verts = verts * [1.0, 0.8, 1.2]
    perm = np.random.default_rng(1).permutation(len(verts))
    inv = np.argsort(perm)
    a = power_spectrum(verts, faces, k=12)
    b = power_spectrum(verts[perm], inv[faces], k=12)
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-12)


def test_smooth_displacement_puts_its_residual_power_in_low_coefficients_and_noise_does_not():
    verts, faces = _sphere(3)
    normals = verts / np.linalg.norm(verts, axis=1, keepdims=True)
    smooth = verts + 0.01 * (1 + verts[:, 0])[:, None] * normals  # degree-1 and 2 harmonics only
    noisy = verts + np.random.default_rng(0).normal(0, 0.01, verts.shape)
    res_s = compute_spectra([(verts, faces)], [smooth], k=60)
    res_n = compute_spectra([(verts, faces)], [noisy], k=60)
    assert res_s.low_frequency_share(0.2) > 0.99
    assert res_n.low_frequency_share(0.2) < 0.5
    translated = compute_spectra([(verts, faces)], [verts + [0.1, 0.0, 0.0]], k=20)
    assert translated.residual.argmax() == 0 and translated.low_frequency_share(0.05) > 0.999999


def test_mean_spectrum_averages_meshes_of_different_sizes():
    a, b = _sphere(1), _sphere(2)
    res = compute_spectra([a, b], k=8)
    np.testing.assert_allclose(res.original, (power_spectrum(*a, k=8) + power_spectrum(*b, k=8)) / 2)
    assert res.residual is None and res.num_meshes == 2
    json.dumps(res.to_dict())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"k": 0}, "k=0"),
        ({"k": 50}, "fewer than k=50"),
        ({"k": 4, "watermarked": []}, "0 watermarked meshes for 1 originals"),
        ({"k": 4, "watermarked": [np.zeros((5, 3))]}, "same vertices in the same order"),
    ],
)
def test_bad_requests_are_refused_in_one_line(kwargs, match):
    verts, faces = _sphere(1)  # 42 vertices
    with pytest.raises(SpectrumError, match=match) as info:
        compute_spectra([(verts, faces)], **kwargs)
    assert "\n" not in str(info.value)


def test_plot_has_labelled_log_axes_and_writes_a_png(tmp_path):
    verts, faces = _sphere(2)
    res = compute_spectra([(verts, faces)], [verts * 1.01], k=20)
    fig = plot_spectra(res, tmp_path / "spec.png")
    assert (tmp_path / "spec.png").stat().st_size > 10_000
    axes = fig.get_axes()
    assert len(axes) == 2
    for ax in axes:
        assert ax.get_yscale() == "log"
        assert "eigenvalue" in ax.get_xlabel() and "power" in ax.get_ylabel()
