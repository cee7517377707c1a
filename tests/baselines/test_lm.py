import numpy as np
import pytest
import trimesh

from lit_meshwm.baselines import BinWatermarker, LMWatermarker

from ._meshes import (
    hausdorff_vertices,
    load_shared_mesh,
    make_blob,
    make_gapped_blob,
    make_spiky_blob,
    permute_vertices,
    random_bits,
    shared_mesh_paths,
    similarity,
)


@pytest.fixture(scope="module")
def embedded(blob):
    """One L-M embedding of the 500-vertex blob, shared by the read-back tests."""
    verts, faces = blob
    wm = LMWatermarker(64)
    bits = random_bits(64, 0)
    return wm, bits, wm.embed(verts, faces, bits)


def test_lm_round_trips_random_bits_exactly(blob, embedded):
    verts, faces = blob
    wm, bits, verts_w = embedded
    np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
    assert np.all(wm.extract(verts_w, faces) * (2.0 * bits - 1.0) >= 0.95 * wm.alpha - 1e-12)
    bits2 = random_bits(64, 1)
    np.testing.assert_array_equal(wm.extract_bits(wm.embed(verts, faces, bits2), faces), bits2)


@pytest.mark.parametrize("kwargs", [{"method": "variance"}, {"solver": "trf"}])
def test_lm_round_trips_with_method_ii_and_the_sparse_solver(kwargs):
    verts, faces = make_blob(400, seed=1)
    wm = LMWatermarker(64, **kwargs)
    bits = random_bits(64, 2)
    np.testing.assert_array_equal(wm.extract_bits(wm.embed(verts, faces, bits), faces), bits)


def test_lm_reads_the_same_as_bin(blob, embedded):
    verts, faces = blob
    wm, bits, verts_w = embedded
    bin_scores = BinWatermarker(64).extract(verts_w, faces)
    np.testing.assert_array_equal(wm.extract(verts_w, faces), bin_scores)


def test_lm_stays_closer_to_the_original_surface_than_bin(blob, embedded):
    verts, faces = blob
    _, bits, verts_lm = embedded
    verts_bin = BinWatermarker(64).embed(verts, faces, bits)
    original = trimesh.Trimesh(verts, faces, process=False)
    dist_lm = trimesh.proximity.closest_point(original, verts_lm)[1].mean()
    dist_bin = trimesh.proximity.closest_point(original, verts_bin)[1].mean()
    assert dist_lm < 0.8 * dist_bin
    assert hausdorff_vertices(verts, verts_lm) < 0.01  # paper Table 1: L-M HD 0.003-0.006


def test_lm_extraction_survives_rotation_scaling_translation_and_reordering(blob, embedded):
    _, faces = blob
    wm, bits, verts_w = embedded
    np.testing.assert_array_equal(wm.extract_bits(similarity(verts_w, seed=3), faces), bits)
    verts_p, faces_p, _ = permute_vertices(verts_w, faces, seed=4)
    np.testing.assert_array_equal(wm.extract_bits(verts_p, faces_p[::-1]), bits)


def test_lm_is_deterministic(blob, embedded):
    verts, faces = blob
    wm, bits, verts_w = embedded
    np.testing.assert_array_equal(LMWatermarker(64).embed(verts, faces, bits), verts_w)


def test_lm_rejects_bad_settings_and_bits(blob):
    verts, faces = blob
    with pytest.raises(ValueError, match="solver"):
        LMWatermarker(64, solver="newton")
    with pytest.raises(ValueError, match="bits"):
        LMWatermarker(64).embed(verts, faces, np.ones(32))
    with pytest.raises(ValueError, match="at least"):
        LMWatermarker(128).embed(verts, faces, np.ones(128))


@pytest.mark.parametrize("make", [make_spiky_blob, make_gapped_blob], ids=["spiky", "gapped"])
@pytest.mark.parametrize("method", ["mean", "variance"])
def test_lm_default_bins_round_trip_exactly_where_uniform_bins_are_empty(make, method):
    # Cho's equal-width bins leave bins empty here (a few far-out vertices / a norm gap), so the
    # uniform-bin L-M cannot carry every bit; the default equal-count bins carry all 64.
    verts, faces = make()
    bits = np.ones(64, dtype=np.uint8)  # an empty bin reads 0
    uniform = LMWatermarker(64, method=method, bins="uniform")
    assert not np.array_equal(uniform.extract_bits(uniform.embed(verts, faces, bits), faces), bits)
    wm = LMWatermarker(64, method=method)
    for bits in (bits, random_bits(64, 6)):
        verts_w = wm.embed(verts, faces, bits)
        np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
        np.testing.assert_array_equal(wm.extract_bits(verts_w.astype(np.float32), faces), bits)


@pytest.mark.skipif(not shared_mesh_paths(), reason="../shared/meshes is absent")
@pytest.mark.parametrize("path", shared_mesh_paths(), ids=lambda p: p.stem)
def test_lm_round_trips_exactly_on_the_real_meshes(path):
    # evaluate's settings (trim 0.05); the sparse solver keeps the 7k-50k-vertex meshes at ~1-2 s.
    verts, faces = load_shared_mesh(path)
    wm = LMWatermarker(64, trim=0.05, solver="trf")
    bits = random_bits(64, 14)
    verts_w = wm.embed(verts, faces, bits)
    np.testing.assert_array_equal(wm.extract_bits(verts_w.astype(np.float32), faces), bits)
