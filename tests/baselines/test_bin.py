import logging

import numpy as np
import pytest
import trimesh

from lit_meshwm.baselines import BaselineInputError, BinWatermarker

from ._meshes import hausdorff_vertices, permute_vertices, random_bits, similarity


@pytest.mark.parametrize("mesh_name", ["blob", "bumpy_sphere_fine", "torus"])
@pytest.mark.parametrize("method", ["mean", "variance"])
def test_bin_round_trips_random_bits_exactly(mesh_name, method, request):
    verts, faces = request.getfixturevalue(mesh_name)
    wm = BinWatermarker(64, method=method)
    for seed in range(3):
        bits = random_bits(64, seed)
        verts_w = wm.embed(verts, faces, bits)
        assert verts_w.shape == verts.shape
        np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
        # Every bin keeps (almost) its full margin, not just the right sign.
        assert np.all(wm.extract(verts_w, faces) * (2.0 * bits - 1.0) >= 0.95 * wm.alpha - 1e-12)


def test_bin_default_distortion_is_paper_like(bumpy_sphere_fine, blob):
    # Paper Table 1: Bin HD ~0.003 on unit-cube meshes.
    for verts, faces in (bumpy_sphere_fine, blob):
        verts_w = BinWatermarker(64).embed(verts, faces, random_bits(64, 1))
        assert 1e-4 < hausdorff_vertices(verts, verts_w) < 0.006


def test_bin_moves_vertices_only_along_rays_from_the_centre(blob):
    verts, faces = blob
    verts_w = BinWatermarker(64).embed(verts, faces, random_bits(64, 2))
    centre = verts.mean(axis=0)
    cross = np.cross(verts - centre, verts_w - centre)
    assert np.abs(cross).max() < 1e-3 * np.abs(verts_w - verts).max()


def test_bin_extraction_survives_rotation_scaling_translation(blob):
    verts, faces = blob
    wm = BinWatermarker(64)
    bits = random_bits(64, 3)
    verts_w = wm.embed(verts, faces, bits)
    for seed in range(3):
        np.testing.assert_array_equal(wm.extract_bits(similarity(verts_w, seed), faces), bits)


def test_bin_extraction_survives_vertex_and_face_reordering(blob):
    verts, faces = blob
    wm = BinWatermarker(64)
    bits = random_bits(64, 4)
    verts_w = wm.embed(verts, faces, bits)
    verts_p, faces_p, _ = permute_vertices(verts_w, faces, seed=5)
    faces_p = faces_p[np.random.default_rng(6).permutation(faces_p.shape[0])]
    np.testing.assert_array_equal(wm.extract_bits(verts_p, faces_p), bits)


def test_bin_embedding_is_vertex_permutation_equivariant(blob):
    verts, faces = blob
    wm = BinWatermarker(64)
    bits = random_bits(64, 7)
    verts_p, faces_p, perm = permute_vertices(verts, faces, seed=8)
    delta = wm.embed(verts, faces, bits) - verts
    delta_p = wm.embed(verts_p, faces_p, bits) - verts_p
    np.testing.assert_allclose(delta_p, delta[perm], atol=1e-12)


def test_bin_is_deterministic(blob):
    verts, faces = blob
    bits = random_bits(64, 9)
    np.testing.assert_array_equal(
        BinWatermarker(64).embed(verts, faces, bits), BinWatermarker(64).embed(verts, faces, bits)
    )


def test_bin_keeps_float32_input_as_float32_and_still_reads_back(blob):
    verts, faces = blob
    wm = BinWatermarker(64)
    bits = random_bits(64, 10)
    verts_w = wm.embed(verts.astype(np.float32), faces, bits)
    assert verts_w.dtype == np.float32
    np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)


def test_bin_trim_leaves_the_extreme_norms_untouched(blob):
    verts, faces = blob
    wm = BinWatermarker(64, trim=0.05)
    bits = random_bits(64, 11)
    verts_w = wm.embed(verts, faces, bits)
    np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
    rho = np.linalg.norm(verts - verts.mean(axis=0), axis=1)
    k = int(0.05 * verts.shape[0])
    outside = (rho < np.sort(rho)[k]) | (rho > np.sort(rho)[-1 - k])
    np.testing.assert_array_equal(verts_w[outside], verts[outside])


def test_bin_empty_bins_are_logged_and_score_zero(caplog):
    # A regular torus has its vertices on a few norm rings: most bins are empty.
    mesh = trimesh.creation.torus(1.0, 0.35, major_sections=48, minor_sections=24)
    verts, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    wm = BinWatermarker(64)
    with caplog.at_level(logging.WARNING, logger="lit_meshwm.baselines.bin"):
        verts_w = wm.embed(verts, faces, random_bits(64, 12))
    assert "bins are empty" in caplog.text
    scores = wm.extract(verts_w, faces)
    assert np.sum(scores == 0.0) > 32


@pytest.mark.parametrize(
    "bits", [np.zeros(63), np.zeros((2, 64)), np.full(64, 2), np.full(64, 0.5)]
)
def test_bin_rejects_malformed_bits(blob, bits):
    verts, faces = blob
    with pytest.raises(ValueError, match="bits"):
        BinWatermarker(64).embed(verts, faces, bits)


def test_bin_rejects_a_mesh_too_small_for_its_bins():
    mesh = trimesh.creation.icosphere(2)  # 162 vertices < 64 bins x 4
    verts = np.asarray(mesh.vertices) * np.array([1.0, 0.7, 0.5])
    with pytest.raises(BaselineInputError, match="at least 256 vertices"):
        BinWatermarker(64).embed(verts, mesh.faces, random_bits(64))


def test_bin_rejects_a_perfect_sphere():
    mesh = trimesh.creation.icosphere(3)  # all norms equal
    with pytest.raises(BaselineInputError, match="span no range"):
        BinWatermarker(64).embed(mesh.vertices, mesh.faces, random_bits(64))


@pytest.mark.parametrize(
    "kwargs", [{"alpha": 0.0}, {"alpha": 0.6}, {"method": "median"}, {"trim": 0.5}, {"num_bits": 0}]
)
def test_bin_rejects_bad_settings(kwargs):
    with pytest.raises(ValueError):
        BinWatermarker(**kwargs)


def test_bin_rejects_faces_out_of_range(blob):
    verts, faces = blob
    with pytest.raises(ValueError, match="faces"):
        BinWatermarker(64).extract(verts, faces + verts.shape[0])
