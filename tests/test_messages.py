"""Tests for the message layer: packing, Reed-Solomon correction, keys and detection p-values."""

import math
import random
from fractions import Fraction

import numpy as np
import pytest
from scipy.stats import binom, norm

from lit_meshwm.watermark import codec
from lit_meshwm.watermark.codec import MessageCodec, capacity_table
from lit_meshwm.watermark.messages import (
    DEFAULT_ALPHABET,
    MessageError,
    MessageTooLongError,
    apply_key,
    detect,
    detection_pvalue,
    detection_threshold,
    remove_key,
)


def _flip_symbols(
    codec: MessageCodec, channel: np.ndarray, num_symbols: int, rng: np.random.Generator
) -> np.ndarray:
    """Corrupt ``num_symbols`` distinct RS symbols (random nonzero bit patterns) of a code word."""
    m, n = codec.symbol_bits, codec.num_symbols
    payload = remove_key(channel, codec.key)
    for s in rng.choice(n, size=num_symbols, replace=False):
        pattern = int(rng.integers(1, 2**m))
        payload[s * m : (s + 1) * m] ^= ((pattern >> np.arange(m - 1, -1, -1)) & 1).astype(np.uint8)
    return apply_key(payload, codec.key)


# ---- capacity and round trips -----------------------------------------------------------------


def test_default_codec_fits_nine_characters_and_48_bit_integers():
    codec = MessageCodec()
    assert (codec.symbol_bits, codec.num_symbols) == (4, 16)
    assert codec.data_bits == 48 and codec.max_int == 2**48 - 1
    assert codec.text_capacity == 9 and codec.correctable_symbols == 2
    assert len(DEFAULT_ALPHABET) == 40


def test_capacity_table_matches_module_docstring():
    doc = codec.__doc__
    for row in capacity_table()[:11]:
        assert f"{row.data_bits:>6} {row.text_chars:>11}      0 .. 2^{row.data_bits}-1" in doc
    assert [r.text_chars for r in capacity_table()[:5]] == [12, 11, 10, 9, 9]


@pytest.mark.parametrize("key", [None, "secret", 1234, b"\x00raw"])
@pytest.mark.parametrize("text", ["ACME-0042", "", "A", "ZZZZZZZZZ", "9 _.-0AZ "])
def test_text_round_trip(text, key):
    codec = MessageCodec(key=key)
    bits = codec.encode_text(text)
    assert bits.shape == (64,) and bits.dtype == np.uint8
    result = codec.decode_text(bits)
    assert result.ok and result.text == text and result.num_corrected == 0
    assert np.array_equal(apply_key(result.codeword, key), bits)


@pytest.mark.parametrize("value", [0, 1, 42, 2**32 + 7, 2**48 - 1])
def test_int_round_trip(value):
    codec = MessageCodec(key="k")
    result = codec.decode_int(codec.encode_int(np.int64(value) if value < 2**40 else value))
    assert result.ok and result.value == value


def test_raw_bits_round_trip_and_validation():
    codec = MessageCodec(key=7)
    bits = np.random.default_rng(0).integers(0, 2, 64)
    assert np.array_equal(codec.decode_bits(codec.encode_bits(bits)).bits, bits)
    assert np.array_equal(codec.decode_bits(codec.encode_bits(bits.astype(float))).bits, bits)
    with pytest.raises(MessageError, match=r"shape \(64,\)"):
        codec.encode_bits(bits[:63])
    with pytest.raises(MessageError, match="0 or 1"):
        codec.encode_bits(np.full(64, 2))


@pytest.mark.parametrize("num_bits, symbol_bits, spare", [(32, 4, 0), (48, 4, 0), (128, 5, 3)])
def test_other_payload_lengths_round_trip_and_correct(num_bits, symbol_bits, spare):
    codec = MessageCodec(num_bits=num_bits, ecc_symbols=4, key="k")
    assert codec.symbol_bits == symbol_bits and codec.num_bits - codec.num_symbols * symbol_bits == spare
    rng = np.random.default_rng(num_bits)
    value = random.Random(num_bits).randrange(codec.max_int + 1)
    noisy = _flip_symbols(codec, codec.encode_int(value), 2, rng)
    result = codec.decode_int(noisy)
    assert result.ok and result.value == value and result.num_corrected == 2


# ---- error correction --------------------------------------------------------------------------


@pytest.mark.parametrize("ecc", [1, 2, 3, 4, 6, 8])
def test_ecc_corrects_any_errors_within_half_the_parity_symbols(ecc):
    codec = MessageCodec(ecc_symbols=ecc, key="k")
    rng, t = np.random.default_rng(ecc), ecc // 2
    for trial in range(40):
        value = random.Random(trial).randrange(codec.max_int + 1)
        result = codec.decode_int(_flip_symbols(codec, codec.encode_int(value), t, rng))
        assert result.ok and result.value == value and result.num_corrected == t


def test_ecc_corrects_two_single_bit_flips_in_a_text():
    codec = MessageCodec(key="k")
    bits = codec.encode_text("ACME-0042")
    for i, j in [(0, 1), (5, 63), (17, 40)]:
        noisy = bits.copy()
        noisy[[i, j]] ^= 1
        result = codec.decode_text(noisy)
        assert result.ok and result.text == "ACME-0042" and result.num_bit_errors == 2


@pytest.mark.parametrize("ecc", [1, 3, 5])
def test_odd_ecc_reports_not_ok_one_error_beyond_the_radius(ecc):
    codec = MessageCodec(ecc_symbols=ecc, key="k")
    rng = np.random.default_rng(ecc)
    for trial in range(40):
        value = random.Random(trial).randrange(codec.max_int + 1)
        result = codec.decode_int(_flip_symbols(codec, codec.encode_int(value), ecc // 2 + 1, rng))
        assert not result.ok and result.value is None and result.codeword is None


def test_even_ecc_beyond_the_radius_mostly_reports_not_ok():
    codec = MessageCodec(ecc_symbols=4, key="k")
    rng = np.random.default_rng(0)
    outcomes = []
    for trial in range(100):
        value = random.Random(trial).randrange(codec.max_int + 1)
        result = codec.decode_int(_flip_symbols(codec, codec.encode_int(value), 3, rng))
        assert result.value != value  # three symbol errors are never "corrected" to the truth
        outcomes.append(result.ok)
        if result.ok:
            assert result.num_corrected <= 2
    # a random word lies within 2 symbols of some code word with probability 27241 / 65536 = 0.42
    assert np.mean(outcomes) < 0.6


def test_decode_text_reports_not_ok_for_a_code_word_that_holds_no_text():
    codec = MessageCodec()
    result = codec.decode_text(codec.encode_int(codec.max_int))
    assert not result.ok and result.text is None


# ---- soft decoding -----------------------------------------------------------------------------


def test_soft_logits_decode_like_their_signs_when_clean():
    codec = MessageCodec(key="k")
    bits = codec.encode_text("ACME-0042")
    logits = (2.0 * bits - 1) * np.random.default_rng(0).uniform(0.5, 3.0, 64)
    assert codec.decode_text(logits).text == "ACME-0042"


def test_soft_decoding_fixes_low_confidence_errors_beyond_the_hard_radius():
    codec = MessageCodec(key="k")
    bits = codec.encode_text("ACME-0042")
    logits = (2.0 * bits - 1) * 3.0
    payload = remove_key(logits, "k")
    payload[[0, 4, 8, 12]] *= -0.1  # four wrong, low-confidence bits in four symbols
    noisy = apply_key(payload, "k")
    hard = codec.decode_text((noisy > 0).astype(np.uint8))
    assert hard.text != "ACME-0042"
    soft = codec.decode_text(noisy)
    assert soft.ok and soft.text == "ACME-0042" and soft.num_corrected == 4


def test_soft_decoding_with_equal_magnitudes_is_hard_decoding():
    codec = MessageCodec(key="k")
    rng = np.random.default_rng(1)
    for trial in range(20):
        noisy = _flip_symbols(codec, codec.encode_int(trial), 2 + trial % 2, rng)
        soft, hard = codec.decode_int(2.0 * noisy - 1), codec.decode_int(noisy)
        assert (soft.ok, soft.value, soft.num_corrected) == (hard.ok, hard.value, hard.num_corrected)


def test_soft_decoding_beats_hard_decoding_on_a_noisy_channel():
    codec = MessageCodec(key="k")
    rng, mu = np.random.default_rng(0), -norm.ppf(0.05)  # 5 % raw bit errors
    counts = {"hard": [0, 0], "soft": [0, 0]}
    for trial in range(40):
        value = random.Random(trial).randrange(codec.max_int + 1)
        logits = (2.0 * codec.encode_int(value) - 1) * mu + rng.normal(size=64)
        for name, scores in (("hard", (logits > 0).astype(np.uint8)), ("soft", logits)):
            result = codec.decode_int(scores)
            counts[name][0] += result.ok and result.value == value
            counts[name][1] += result.ok and result.value != value
    assert counts["soft"][0] > counts["hard"][0] + 5
    assert counts["soft"][1] < counts["hard"][1]


# ---- bad input ---------------------------------------------------------------------------------


def test_too_long_text_raises_with_the_capacity():
    with pytest.raises(MessageTooLongError, match="capacity is 9") as info:
        MessageCodec().encode_text("ACME-00420")
    assert isinstance(info.value, ValueError) and "\n" not in str(info.value)
    assert MessageCodec(ecc_symbols=2).decode_text(MessageCodec(ecc_symbols=2).encode_text("ACME-00420")).ok


@pytest.mark.parametrize(
    "text, match", [("acme", "upper case"), ("ACME!", r"\['!'\]"), ("É", "not in the alphabet")]
)
def test_characters_outside_the_alphabet_raise(text, match):
    with pytest.raises(MessageError, match=match):
        MessageCodec().encode_text(text)


@pytest.mark.parametrize("value", [-1, 2**48, True, 1.5])
def test_integers_out_of_range_raise(value):
    with pytest.raises(ValueError, match="value"):
        MessageCodec().encode_int(value)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"ecc_symbols": 15}, "ecc_symbols"), ({"num_bits": 4}, "num_bits"), ({"alphabet": "AA"}, "alphabet"),
     ({"key": 1.5}, "key"), ({"soft_margin": 0.5}, "soft_margin")],
)
def test_bad_codec_settings_raise(kwargs, match):
    with pytest.raises(MessageError, match=match):
        MessageCodec(**kwargs)


@pytest.mark.parametrize(
    "scores, match",
    [
        (np.zeros(63), "last dimension 64"),
        (np.full(64, np.nan), "NaN"),
        (np.full(64, 2), "0 or 1"),
        (np.array(["a"] * 64), "dtype"),
    ],
)
def test_bad_scores_raise(scores, match):
    with pytest.raises(MessageError, match=match):
        MessageCodec().decode_text(scores)


def test_repr_hides_the_key():
    assert "hunter2" not in repr(MessageCodec(key="hunter2")) and "<set>" in repr(MessageCodec(key="hunter2"))


# ---- keys --------------------------------------------------------------------------------------


@pytest.mark.parametrize("key", [None, "alice", -5])
def test_keys_round_trip_on_bits_and_logits(key):
    rng = np.random.default_rng(0)
    bits = rng.integers(0, 2, (3, 64)).astype(np.uint8)
    logits = rng.normal(size=(3, 64))
    assert np.array_equal(remove_key(apply_key(bits, key), key), bits)
    assert np.array_equal(remove_key(apply_key(logits, key), key), logits)
    # logits > 0 mean bit 1 on both sides of the key
    assert np.array_equal(remove_key(logits, key) > 0, remove_key((logits > 0).astype(np.uint8), key) == 1)


def test_public_whitening_never_leaves_constant_payloads_constant():
    for payload in (np.zeros(64, np.uint8), np.ones(64, np.uint8)):
        channel = apply_key(payload, None)
        assert 20 <= channel.sum() <= 44
    zero = MessageCodec().encode_int(0)
    assert 20 <= zero.sum() <= 44 and np.array_equal(zero, MessageCodec().encode_text(""))


def test_keys_of_different_types_differ():
    bits = np.zeros(64, np.uint8)
    channels = [apply_key(bits, k) for k in ("42", 42, b"42", None)]
    assert all(not np.array_equal(a, b) for i, a in enumerate(channels) for b in channels[i + 1 :])


def test_wrong_keys_give_chance_bit_agreement():
    codec = MessageCodec(key="alice")
    bits = codec.encode_text("ACME-0042")
    payload = remove_key(bits, "alice")
    agreement = np.array([(remove_key(bits, f"mallory-{i}") == payload).mean() for i in range(500)])
    assert abs(agreement.mean() - 0.5) < 0.02 and agreement.max() < 0.8
    assert MessageCodec(key="bob").decode_text(bits).text != "ACME-0042"


# ---- detection ---------------------------------------------------------------------------------


@pytest.mark.parametrize("num_bits", [1, 8, 33, 64])
def test_detection_pvalue_equals_the_binomial_tail(num_bits):
    for k in range(num_bits + 1):
        direct = Fraction(sum(math.comb(num_bits, i) for i in range(k, num_bits + 1)), 2**num_bits)
        assert detection_pvalue(k, num_bits) == float(direct)
        assert detection_pvalue(k, num_bits) == pytest.approx(binom.sf(k - 1, num_bits, 0.5), rel=1e-9)


def test_detection_threshold_for_64_bits_at_1e6_is_51():
    assert detection_threshold(64, 1e-6) == 51
    assert detection_pvalue(51, 64) <= 1e-6 < detection_pvalue(50, 64)
    assert [detection_threshold(64, f) for f in (1e-2, 1e-4, 1.0)] == [42, 48, 0]


def test_detection_threshold_raises_when_unreachable():
    with pytest.raises(MessageError, match="unreachable"):
        detection_threshold(16, 1e-6)
    with pytest.raises(MessageError, match="fpr"):
        detection_threshold(64, 0.0)
    with pytest.raises(MessageError, match="num_matching"):
        detection_pvalue(65, 64)


def test_detect_false_positive_rate_on_20k_random_score_vectors():
    rng = np.random.default_rng(0)
    expected = MessageCodec(key="k").encode_text("ACME-0042")
    scores = rng.normal(size=(20_000, 64))
    results = [detect(s, expected) for s in scores]
    rate = np.mean([r.detected for r in results])
    assert rate <= 1e-4  # analytic tail at the threshold: 9.4e-7, i.e. 0.02 expected hits
    assert results[0].threshold == 51
    # matching counts follow Bin(64, 1/2)
    counts = np.array([r.num_matching for r in results])
    assert abs(counts.mean() - 32) < 0.1 and abs(counts.std() - 4) < 0.1


def test_detect_finds_the_mark_and_rejects_wrong_keys():
    marked = MessageCodec(key="alice").encode_text("ACME-0042")
    noisy = marked.copy()
    noisy[:8] ^= 1  # 8 bit errors
    hit = MessageCodec(key="alice").detect(noisy, "ACME-0042")
    assert hit.detected and hit.num_matching == 56 and hit.pvalue < 1e-9
    wrong = [MessageCodec(key=f"mallory-{i}").detect(marked, "ACME-0042").detected for i in range(1000)]
    assert sum(wrong) == 0


def test_blind_detection_false_positive_rate_matches_the_union_bound():
    codec = MessageCodec(num_bits=32, ecc_symbols=4, key="k")  # 16 data bits, 16 redundant bits
    threshold = codec.blind_threshold(1e-2)  # accepts code words within 2 bits
    bound = codec.blind_pvalue(codec.num_bits - threshold)
    assert threshold == 30 and bound == pytest.approx((1 + 32 + 496) / 2**16)
    bits = np.random.default_rng(0).integers(0, 2, (3000, 32)).astype(np.uint8)
    rate = np.mean([codec.detect(b, fpr=1e-2).detected for b in bits])
    assert 0.3 * bound < rate <= 1.6 * bound  # the bound is exact here: radius-2 balls are disjoint


def test_blind_detection_of_the_default_code():
    codec = MessageCodec(key="k")
    with pytest.raises(MessageError, match="ecc_symbols"):
        codec.detect(codec.encode_text("ACME-0042"))  # floor 2^-16 > 1e-6
    noisy = codec.encode_text("ACME-0042")
    noisy[3] ^= 1
    found = codec.detect(noisy, fpr=1e-3)
    assert found.detected and found.num_matching == 63 and found.pvalue == pytest.approx(65 / 2**16)
    bits = np.random.default_rng(1).integers(0, 2, (2000, 64)).astype(np.uint8)
    assert np.mean([codec.detect(b, fpr=1e-3).detected for b in bits]) <= 5e-3  # bound 9.9e-4
    strong = MessageCodec(ecc_symbols=5, key="k")
    assert strong.detect(strong.encode_text("ACME-004")).detected  # 2^-20 <= 1e-6


def test_blind_detect_accepts_float_logits():
    codec = MessageCodec()
    bits = codec.encode_text("ACME-0042")
    logits = (bits.astype(float) * 2 - 1) * 3.0
    res = codec.detect(logits, None, fpr=1e-4)
    assert res.detected


def test_a_code_word_read_as_is_decodes_as_chase_would(monkeypatch):
    """The shortcut for an intact code word (every bit confident) gives what the full Chase-II list
    decoding gives, on intact reads, on reads with flipped bits of low or high confidence."""
    codec = MessageCodec(key="k")
    rng = np.random.default_rng(0)
    payloads = []
    for i in range(60):
        bits = codec.encode_text(f"ACME-{i:04d}").astype(np.float64)
        logits = (2.0 * bits - 1.0) * rng.uniform(0.1, 5.0, bits.size)
        flips = rng.choice(bits.size, size=i % 4, replace=False)
        logits[flips] *= -rng.uniform(0.05, 2.0, flips.size)
        payloads.append(codec._payload(logits)[0])
    m, n, _ = codec._layout
    as_read = [codec._code_word_as_read(codec._symbols((p > 0).astype(np.int64)), np.abs(p[: n * m])) for p in payloads]
    assert 10 <= sum(w is not None for w in as_read) < len(payloads)  # the intact ones take the shortcut
    fast = [codec._decode_word(p, True) for p in payloads]
    monkeypatch.setattr(MessageCodec, "_code_word_as_read", lambda self, received, confidence: None)
    full = [codec._decode_word(p, True) for p in payloads]
    for (hard_a, word_a), (hard_b, word_b) in zip(fast, full):
        np.testing.assert_array_equal(hard_a, hard_b)
        assert word_a == word_b
