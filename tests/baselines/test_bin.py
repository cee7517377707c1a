import logging

import numpy as np
import pytest
import trimesh

from lit_meshwm.baselines import BaselineInputError, BinWatermarker

from ._meshes import (
    hausdorff_vertices,
    load_shared_mesh,
    make_gapped_blob,
    make_spiky_blob,
    permute_vertices,
    random_bits,
    shared_mesh_paths,
    similarity,
)


@pytest.mark.parametrize("mesh_name", ["blob", "bumpy_sphere_fine", "torus"])
@pytest.mark.parametrize("method", ["mean", "variance"])
@pytest.mark.parametrize("bins", ["equal_count", "uniform"])
def test_bin_round_trips_random_bits_exactly(mesh_name, method, bins, request):
    verts, faces = request.getfixturevalue(mesh_name)
    wm = BinWatermarker(64, method=method, bins=bins)
    for seed in range(3):
        bits = random_bits(64, seed)
        verts_w = wm.embed(verts, faces, bits)
        assert verts_w.shape == verts.shape
        np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
        # Every bin keeps (almost) its full margin, not just the right sign.
        assert np.all(wm.extract(verts_w, faces) * (2.0 * bits - 1.0) >= 0.95 * wm.alpha - 1e-12)


@pytest.mark.parametrize(
    "kwargs", [{"trim": 0.05}, {"bins": "uniform"}], ids=["equal_count_as_in_evaluate", "cho"]
)
def test_bin_distortion_is_paper_like(bumpy_sphere_fine, blob, kwargs):
    # Paper Table 1: Bin HD ~0.003 on unit-cube meshes. Equal-count bins stretch over sparse norm
    # tails (the bumpy sphere's bumps: max displacement ~0.01 with trim=0); evaluate trims 5 %.
    for verts, faces in (bumpy_sphere_fine, blob):
        verts_w = BinWatermarker(64, **kwargs).embed(verts, faces, random_bits(64, 1))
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


@pytest.mark.parametrize("bins", ["equal_count", "uniform"])
def test_bin_empty_bins_are_logged_and_score_zero(bins, caplog):
    # A regular torus has its vertices on a few norm rings: most bins are empty (equal-count
    # edges coincide where many vertices share one norm).
    mesh = trimesh.creation.torus(1.0, 0.35, major_sections=48, minor_sections=24)
    verts, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    wm = BinWatermarker(64, bins=bins)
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
    "kwargs",
    [{"alpha": 0.0}, {"alpha": 0.6}, {"method": "median"}, {"trim": 0.5}, {"num_bits": 0},
     {"bins": "quantile"}],
)
def test_bin_rejects_bad_settings(kwargs):
    with pytest.raises(ValueError):
        BinWatermarker(**kwargs)


def test_bin_rejects_faces_out_of_range(blob):
    verts, faces = blob
    with pytest.raises(ValueError, match="faces"):
        BinWatermarker(64).extract(verts, faces + verts.shape[0])


# Meshes on which Cho's equal-width bins leave bins empty: a few far-out vertices (trim 0), and a
# norm gap (an inner and an outer band) that no trim removes.
SPARSE_NORM_MESHES = {
    "spiky": (make_spiky_blob, {}),
    "gapped": (make_gapped_blob, {}),
    "gapped_trim": (make_gapped_blob, {"trim": 0.05}),
}


@pytest.mark.parametrize("case", sorted(SPARSE_NORM_MESHES))
def test_uniform_bins_are_empty_on_sparse_norms_and_equal_count_bins_are_not(case):
    make, kwargs = SPARSE_NORM_MESHES[case]
    verts, _ = make()
    center = verts.mean(axis=0)
    uniform = BinWatermarker(64, bins="uniform", **kwargs)._layout(verts, center)
    assert np.sum(uniform.counts == 0) >= 3
    equal = BinWatermarker(64, **kwargs)._layout(verts, center)
    assert equal.counts.min() >= 3 and equal.counts.max() - equal.counts.min() <= 1


@pytest.mark.parametrize("case", sorted(SPARSE_NORM_MESHES))
@pytest.mark.parametrize("method", ["mean", "variance"])
def test_bin_default_bins_round_trip_exactly_where_uniform_bins_are_empty(case, method, caplog):
    make, kwargs = SPARSE_NORM_MESHES[case]
    verts, faces = make()
    bits = np.ones(64, dtype=np.uint8)  # an empty bin reads 0
    with caplog.at_level(logging.WARNING, logger="lit_meshwm.baselines.bin"):
        uniform = BinWatermarker(64, method=method, bins="uniform", **kwargs)
        verts_u = uniform.embed(verts, faces, bits)
        assert not np.array_equal(uniform.extract_bits(verts_u, faces), bits)
        assert "bins are empty" in caplog.text
        caplog.clear()
        wm = BinWatermarker(64, method=method, **kwargs)
        for seed in range(3):
            bits = random_bits(64, seed) if seed else bits
            verts_w = wm.embed(verts, faces, bits)
            np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
            margins = wm.extract(verts_w, faces) * (2.0 * bits - 1.0)
            assert np.all(margins >= 0.95 * wm.alpha - 1e-12)
            # Stored in float32 (as evaluate does), it still reads back exactly.
            verts_32 = verts_w.astype(np.float32).astype(np.float64)
            np.testing.assert_array_equal(wm.extract_bits(verts_32, faces), bits)
    assert caplog.text == ""


@pytest.mark.parametrize("mesh_name", ["blob", "bumpy_sphere_fine", "mirror_blob"])
@pytest.mark.parametrize("method", ["mean", "variance"])
def test_bin_equal_count_edges_survive_embedding(mesh_name, method, request):
    # The vertices that define the edges (order statistics) are in no bin and do not move, every
    # other vertex stays inside its bin, and the centre of mass is restored: the watermarked mesh,
    # about its own centre, has the same edges, each defined by the same vertex, and the same bins.
    # mirror_blob: the norms come in tied pairs, an edge vertex's twin is on the edge too and must
    # stay out of the bins though rounding noise splits the tie. (When clipping at the bin edges
    # keeps the first pass from restoring the centre exactly, e.g. on the spiky blob, the next pass
    # works about the new centre and new edges, as extraction will.)
    verts, faces = request.getfixturevalue(mesh_name)
    wm = BinWatermarker(64, method=method, trim=0.05)
    verts_w = wm.embed(verts, faces, random_bits(64, 5))
    before = wm._layout(verts, verts.mean(axis=0))
    after = wm._layout(verts_w, verts_w.mean(axis=0))
    edge_verts = np.flatnonzero(np.isin(before.rho, before.edges))
    assert edge_verts.size >= 65
    np.testing.assert_array_equal(verts_w[edge_verts], verts[edge_verts])
    np.testing.assert_allclose(verts_w.mean(axis=0), verts.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(after.edges, before.edges, rtol=1e-12)
    np.testing.assert_array_equal(after.bin_id, before.bin_id)
    assert np.abs(verts_w - verts).max() > 1e-4


def test_bin_uniform_bins_are_chos_equal_width_bins(blob):
    verts, _ = blob
    layout = BinWatermarker(64, bins="uniform")._layout(verts, verts.mean(axis=0))
    np.testing.assert_allclose(layout.widths, layout.widths[0], rtol=1e-9)
    np.testing.assert_allclose(layout.edges[[0, -1]], [layout.rho.min(), layout.rho.max()])


@pytest.mark.skipif(not shared_mesh_paths(), reason="../shared/meshes is absent")
@pytest.mark.parametrize("path", shared_mesh_paths(), ids=lambda p: p.stem)
@pytest.mark.parametrize("method", ["mean", "variance"])
@pytest.mark.parametrize("trim", [0.0, 0.05])
def test_bin_round_trips_exactly_on_the_real_meshes(path, method, trim):
    verts, faces = load_shared_mesh(path)
    wm = BinWatermarker(64, method=method, trim=trim)
    bits = random_bits(64, 13)
    verts_w = wm.embed(verts, faces, bits)
    assert wm._layout(verts, verts.mean(axis=0)).counts.min() > 0
    np.testing.assert_array_equal(wm.extract_bits(verts_w.astype(np.float32), faces), bits)
