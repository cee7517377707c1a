import numpy as np
import pytest

from lit_meshwm.baselines import BASELINES, ClassicalWatermarker, build_baseline


def test_registry_builds_every_baseline_by_name():
    assert set(BASELINES) == {"bin", "lm", "laplacian"}
    for name, cls in BASELINES.items():
        wm = build_baseline(name, num_bits=32)
        assert isinstance(wm, cls) and isinstance(wm, ClassicalWatermarker)
        assert wm.name == name and wm.num_bits == 32
        assert repr(wm).startswith(f"{cls.__name__}(num_bits=32")


def test_registry_passes_keyword_arguments_through():
    assert build_baseline("bin", alpha=0.05).alpha == 0.05
    assert build_baseline("laplacian", pca_align=True).pca_align is True


def test_registry_rejects_an_unknown_name():
    with pytest.raises(ValueError, match="unknown baseline 'dct'"):
        build_baseline("dct")


def test_extract_bits_thresholds_scores_at_zero(blob):
    verts, faces = blob
    wm = build_baseline("bin")
    bits = np.random.default_rng(0).integers(0, 2, 64)
    verts_w = wm.embed(verts, faces, bits)
    hard = wm.extract_bits(verts_w, faces)
    assert hard.dtype == np.uint8
    np.testing.assert_array_equal(hard, (wm.extract(verts_w, faces) > 0).astype(np.uint8))
