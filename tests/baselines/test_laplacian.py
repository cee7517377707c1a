import numpy as np
import pytest
import trimesh

from lit_meshwm.baselines import BaselineInputError, LaplacianWatermarker

from ._meshes import hausdorff_vertices, permute_vertices, random_bits, similarity


@pytest.mark.parametrize("mesh_name", ["bumpy_sphere", "torus", "banana"])
def test_laplacian_round_trips_random_bits_exactly(mesh_name, request):
    verts, faces = request.getfixturevalue(mesh_name)
    wm = LaplacianWatermarker(64)
    for seed in range(2):
        bits = random_bits(64, seed)
        verts_w = wm.embed(verts, faces, bits)
        assert verts_w.shape == verts.shape
        np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
        # Every coefficient votes for its bit: the vote margin is 1.
        np.testing.assert_allclose(wm.extract(verts_w, faces) * (2.0 * bits - 1.0), 1.0)


def test_laplacian_default_distortion_is_paper_like(bumpy_sphere):
    # Paper Table 1: Laplacian HD 0.021 (Hand) to 0.032 (Asiadragon) on unit-cube meshes.
    verts, faces = bumpy_sphere
    verts_w = LaplacianWatermarker(64).embed(verts, faces, random_bits(64, 1))
    assert 0.005 < hausdorff_vertices(verts, verts_w) < 0.05


def test_laplacian_splits_a_mesh_into_patches_of_at_most_patch_size(torus):
    verts, faces = torus  # 1152 vertices -> 3 patches
    bases = LaplacianWatermarker(64)._bases(faces, verts.shape[0])
    sizes = sorted(b.verts.size for b in bases)
    assert len(bases) == 3 and max(sizes) <= 500 and sum(sizes) == verts.shape[0]
    assert np.unique(np.concatenate([b.verts for b in bases])).size == verts.shape[0]


def test_laplacian_extraction_survives_translation_and_uniform_scaling(banana):
    verts, faces = banana
    wm = LaplacianWatermarker(64)
    bits = random_bits(64, 2)
    verts_w = wm.embed(verts, faces, bits)
    moved = verts_w * 2.5 + np.array([1.0, -3.0, 0.5])
    np.testing.assert_array_equal(wm.extract_bits(moved, faces), bits)


def test_laplacian_with_pca_align_survives_rotation(banana):
    verts, faces = banana
    wm = LaplacianWatermarker(64, pca_align=True)
    bits = random_bits(64, 3)
    verts_w = wm.embed(verts, faces, bits)
    np.testing.assert_array_equal(wm.extract_bits(verts_w, faces), bits)
    for seed in range(3):
        np.testing.assert_array_equal(wm.extract_bits(similarity(verts_w, seed), faces), bits)


def test_laplacian_without_pca_align_is_not_rotation_invariant(banana):
    # Documented limitation: the x, y, z triplets change under rotation.
    verts, faces = banana
    wm = LaplacianWatermarker(64)
    bits = random_bits(64, 4)
    verts_w = wm.embed(verts, faces, bits)
    assert np.mean(wm.extract_bits(similarity(verts_w, 0), faces) == bits) < 0.9


def test_laplacian_extraction_survives_vertex_reordering_on_an_irregular_mesh(banana):
    # Patches come from Fiedler vectors, which do not depend on the vertex order when the mesh
    # has no symmetry (a generic triangulation like this convex-hull one).
    verts, faces = banana
    wm = LaplacianWatermarker(64)
    bits = random_bits(64, 5)
    verts_w = wm.embed(verts, faces, bits)
    verts_p, faces_p, perm = permute_vertices(verts_w, faces, seed=6)
    np.testing.assert_array_equal(wm.extract_bits(verts_p, faces_p), bits)
    # ... and the embedding itself is permutation-equivariant.
    verts_p0, faces_p0, _ = permute_vertices(verts, faces, seed=6)
    delta_p = wm.embed(verts_p0, faces_p0, bits) - verts_p0
    np.testing.assert_allclose(delta_p, (verts_w - verts)[perm], atol=1e-9)


def test_laplacian_extraction_survives_face_reordering_on_any_mesh(bumpy_sphere):
    verts, faces = bumpy_sphere
    wm = LaplacianWatermarker(64)
    bits = random_bits(64, 7)
    verts_w = wm.embed(verts, faces, bits)
    faces_p = faces[np.random.default_rng(8).permutation(faces.shape[0])][:, [1, 2, 0]]
    np.testing.assert_array_equal(wm.extract_bits(verts_w, faces_p), bits)


def test_laplacian_is_deterministic_and_the_basis_cache_changes_nothing(bumpy_sphere):
    verts, faces = bumpy_sphere
    bits = random_bits(64, 9)
    cached = LaplacianWatermarker(64)
    first = cached.embed(verts, faces, bits)
    np.testing.assert_array_equal(cached.embed(verts, faces, bits), first)
    uncached = LaplacianWatermarker(64, cache_bases=False)
    np.testing.assert_array_equal(uncached.embed(verts, faces, bits), first)


def test_laplacian_needs_the_secret_key(bumpy_sphere):
    verts, faces = bumpy_sphere
    bits = random_bits(64, 10)
    verts_w = LaplacianWatermarker(64, key=1).embed(verts, faces, bits)
    assert np.mean(LaplacianWatermarker(64, key=2).extract_bits(verts_w, faces) == bits) < 0.8


def test_laplacian_rejects_a_mesh_with_too_few_coefficients():
    mesh = trimesh.creation.icosphere(1)  # 42 vertices: 37 usable coefficients < 64 bits
    with pytest.raises(BaselineInputError, match="fewer than num_bits=64"):
        LaplacianWatermarker(64).embed(mesh.vertices, mesh.faces, random_bits(64))


@pytest.mark.parametrize("bits", [np.zeros(65), np.full(64, -1)])
def test_laplacian_rejects_malformed_bits(bumpy_sphere, bits):
    verts, faces = bumpy_sphere
    with pytest.raises(ValueError, match="bits"):
        LaplacianWatermarker(64).embed(verts, faces, bits)


@pytest.mark.parametrize(
    "kwargs", [{"strength": 0.0}, {"strength": 1.5}, {"patch_size": 2}, {"num_coeffs": 0}]
)
def test_laplacian_rejects_bad_settings(kwargs):
    with pytest.raises(ValueError):
        LaplacianWatermarker(64, **kwargs)
