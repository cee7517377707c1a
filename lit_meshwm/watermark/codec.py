"""The message code: text and integer payloads packed into an extended Reed-Solomon code word.

**The code.** For ``L = 64`` a code word is ``n = 16`` symbols of ``m = 4`` bits (GF(16)). It is an
*extended* Reed-Solomon code ``[16, 16 - e, e + 1]`` with ``e = ecc_symbols``: a narrow-sense RS
code of length 15 (``e - 1`` parity symbols, ``reedsolo`` with ``c_exp=4``, ``fcr=1``) plus one
overall-parity symbol (XOR of the other 15). The extension adds one to the minimum distance, so
the code is MDS and uses all 64 bits; hard decoding corrects any ``e // 2`` symbol errors (and,
for odd ``e``, detects one more). Small symbols suit the watermark channel, whose errors are
independent bit flips: one symbol error costs 4 bits of a code word, not 6 or 8. Other ``L`` use
the smallest symbol size ``m >= 4`` with ``L // m <= 2**m`` symbols; leftover bits are fixed
to 0 (they still count in detection).

**Text packing.** Texts over an ``N``-character alphabet are packed as one integer in bijective
base ``N`` (all strings of length ``0..C``), so 9 characters of the 40-character default alphabet
(``A-Z 0-9``, space, ``- _ .``) need 48 bits where 6 bits per character would need 54.

**Capacity for L = 64** (default alphabet of 40 characters; ``capacity_table()`` computes it)::

    ecc_symbols  data bits  text chars  integer range   corrects (symbols)  blind-detection floor
    0                64          12      0 .. 2^64-1  0                   1 (no blind test)
    1                60          11      0 .. 2^60-1  0 (detects 1)       6.2e-02
    2                56          10      0 .. 2^56-1  1                   3.9e-03
    3                52           9      0 .. 2^52-1  1 (detects 2)       2.4e-04
    4 (default)      48           9      0 .. 2^48-1  2                   1.5e-05
    5                44           8      0 .. 2^44-1  2 (detects 3)       9.5e-07
    6                40           7      0 .. 2^40-1  3                   6.0e-08
    7                36           6      0 .. 2^36-1  3 (detects 4)       3.7e-09
    8                32           6      0 .. 2^32-1  4                   2.3e-10
    9                28           5      0 .. 2^28-1  4                   1.5e-11
    10               24           4      0 .. 2^24-1  5                   9.1e-13

"corrects" is the number of 4-bit symbol errors that hard decoding fixes for sure (so at least
that many bit flips, up to 4 times as many when flips share symbols). The default
``ecc_symbols=4`` fits ``"ACME-0042"`` and corrects any 2 symbol errors.

**Soft decoding.** Given logits, the decoder runs Chase-II list decoding: it hard-decodes all
``2**chase_bits`` flip patterns of the least confident bits, keeps the code word whose
disagreeing bits have the smallest total ``|logit|``, and answers ``ok=False`` when the runner-up
is within a factor ``soft_margin`` (ambiguous). On a Gaussian-logit channel (logits
``+-mu + N(0, 1)``, ``mu`` set for the raw bit error rate, 1000 random integers per row, default
codec) it both corrects more and answers wrong far less often than hard decoding::

    raw bit error rate   hard: right / wrong   soft: right / wrong
          2 %              0.860 / 0.046         0.987 / 0.000
          5 %              0.404 / 0.224         0.718 / 0.008
          8 %              0.129 / 0.336         0.319 / 0.036
         12 %              0.016 / 0.399         0.045 / 0.082
    unmarked N(0,1) logits: ok on 42 % (hard) and 10.5 % (soft) of inputs

It gives no hard guarantee: it may reject, as ambiguous, a word that hard decoding would have
fixed; pass integer bits to get the bounded-distance guarantee.

Keys and detection statistics: :mod:`lit_meshwm.watermark.messages`; the code itself:
:mod:`lit_meshwm.watermark.reedsolomon`.
"""
from __future__ import annotations

import logging
import math
import operator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from lit_meshwm.watermark.messages import (
    DEFAULT_ALPHABET,
    DetectionResult,
    Key,
    MessageError,
    MessageTooLongError,
    _as_bits_or_scores,
    _check_count,
    _check_fpr,
    _hard,
    _key_bytes,
    apply_key,
    detect,
    remove_key,
)
from lit_meshwm.watermark.reedsolomon import ExtendedReedSolomon, symbol_layout

logger = logging.getLogger(__name__)

__all__ = ["CapacityRow", "DecodeResult", "MessageCodec", "capacity_table", "symbol_layout"]

# --------------------------------------------------------------------------------------------
# Text packing
# --------------------------------------------------------------------------------------------


def _num_strings(alphabet_size: int, max_len: int) -> int:
    """Number of strings of length ``0..max_len``."""
    return sum(alphabet_size**i for i in range(max_len + 1))


def _text_capacity(alphabet_size: int, data_bits: int) -> int:
    capacity = 0
    while _num_strings(alphabet_size, capacity + 1) <= 2**data_bits:
        capacity += 1
    return capacity


class CapacityRow(NamedTuple):
    """One row of :func:`capacity_table`."""

    ecc_symbols: int
    data_bits: int
    text_chars: int
    max_int: int
    corrects: int
    blind_floor: float


def capacity_table(num_bits: int = 64, alphabet: str = DEFAULT_ALPHABET) -> list[CapacityRow]:
    """Capacity of every ``ecc_symbols`` setting for ``num_bits`` and an alphabet.

    Args:
        num_bits: Payload length ``L``.
        alphabet: Text alphabet (its size sets the text capacity).

    Returns:
        One :class:`CapacityRow` per valid ``ecc_symbols`` (``0 .. n - 2``): data bits, text
        characters, largest integer, correctable symbol errors (``ecc // 2``) and the smallest
        p-value blind detection can reach (``2^(data_bits - L)``).
    """
    m, n, _ = symbol_layout(num_bits)
    rows = []
    for ecc in range(n - 1):
        data_bits = (n - ecc) * m
        rows.append(
            CapacityRow(
                ecc, data_bits, _text_capacity(len(alphabet), data_bits), 2**data_bits - 1, ecc // 2,
                2.0 ** (data_bits - num_bits),
            )
        )
    return rows


# --------------------------------------------------------------------------------------------
# The codec
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class DecodeResult:
    """Outcome of decoding extracted bits or scores.

    Attributes:
        ok: A code word was found (received cleanly, or corrected within the code's radius) and it
            holds a valid message. ``ok=False`` means the error count exceeded what the code can
            fix *and* the decoder could tell; beyond the radius a wrong code word can still be
            found (``ok=True`` on about 40 % of random inputs with the default code): use
            :meth:`MessageCodec.detect` to decide whether a mark is present at all.
        text: Decoded text (``decode_text``), else ``None``.
        value: Decoded integer (``decode_int`` / ``decode_text``: the packed data), else ``None``.
        num_corrected: Symbols that differ between the hard decisions and the code word.
        num_bit_errors: Bits (of ``L``) that differ between the hard decisions and the code word.
        bits: Hard decisions of the received payload after key removal, shape ``(L,)`` uint8.
        codeword: The corrected payload bits, shape ``(L,)`` uint8, or ``None`` when not ``ok``.

    Results compare by identity (they hold arrays); compare fields instead.
    """

    ok: bool
    text: str | None = None
    value: int | None = None
    num_corrected: int = 0
    num_bit_errors: int = 0
    bits: np.ndarray | None = None
    codeword: np.ndarray | None = None


@dataclass(frozen=True)
class MessageCodec:
    """Text / integer / raw payloads <-> ``num_bits`` channel bits, with RS correction and a key.

    Every ``encode_*`` returns *channel* bits (the key, or the public whitening, already applied)
    and every ``decode_*`` takes channel bits or logits, shape ``(L,)``.

    Args:
        num_bits: Payload length ``L`` (default 64: 16 symbols of 4 bits).
        ecc_symbols: Parity symbols ``e``; hard decoding corrects ``e // 2`` symbol errors.
            Default 4: 9 characters or integers below ``2**48``, 2 symbol errors. See the module
            docstring for the trade-off table. Valid range ``0 .. n - 2``.
        alphabet: Characters allowed in texts (unique; default ``A-Z 0-9``, space, ``- _ .``).
        key: Secret key (``str``, ``int`` or ``bytes``) or ``None`` for the public whitening.
            Not shown in ``repr``.
        chase_bits: Least confident bits flipped by soft decoding (``2**chase_bits`` hard
            decodes, about 10 ms for 6); 0 turns soft decoding off (logits are thresholded).
        soft_margin: Soft decoding answers ``ok=False`` when the second best code word costs at
            most this many times the best (higher: fewer wrong answers, more refusals).

    Example:
        >>> codec = MessageCodec(key="secret")
        >>> codec.decode_text(codec.encode_text("ACME-0042")).text
        'ACME-0042'
    """

    num_bits: int = 64
    ecc_symbols: int = 4
    alphabet: str = DEFAULT_ALPHABET
    key: Key = None
    chase_bits: int = 6
    soft_margin: float = 2.0

    if TYPE_CHECKING:  # derived state, set by __post_init__ (not dataclass fields at run time)
        _rs: ExtendedReedSolomon = field(init=False, repr=False, compare=False)
        _layout: tuple[int, int, int] = field(init=False, repr=False, compare=False)
        _data_bits: int = field(init=False, repr=False, compare=False)
        _char_index: dict[str, int] = field(init=False, repr=False, compare=False)
        _text_capacity: int = field(init=False, repr=False, compare=False)
        _weights: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        num_bits = _check_count(self.num_bits, "num_bits", 8, 8 * 256)
        m, n, spare = symbol_layout(num_bits)
        ecc = _check_count(self.ecc_symbols, "ecc_symbols", 0, n - 2)
        if len(self.alphabet) < 2 or len(set(self.alphabet)) != len(self.alphabet):
            raise MessageError(f"alphabet: expected at least 2 unique characters, got {self.alphabet!r}")
        _key_bytes(self.key)  # validate early
        _check_count(self.chase_bits, "chase_bits", 0, 12)
        if not float(self.soft_margin) >= 1.0:
            raise MessageError(f"soft_margin: expected a number >= 1, got {self.soft_margin}")
        data_bits = (n - ecc) * m
        set_ = object.__setattr__
        set_(self, "_rs", ExtendedReedSolomon(m, n, ecc))
        set_(self, "_layout", (m, n, spare))
        set_(self, "_data_bits", data_bits)
        set_(self, "_char_index", {c: i for i, c in enumerate(self.alphabet)})
        set_(self, "_text_capacity", _text_capacity(len(self.alphabet), data_bits))
        set_(self, "_weights", 1 << np.arange(m - 1, -1, -1))  # (m,) MSB first

    def __repr__(self) -> str:
        return (
            f"MessageCodec(num_bits={self.num_bits}, ecc_symbols={self.ecc_symbols}, "
            f"alphabet={self.alphabet!r}, key={'<set>' if self.key is not None else None}, "
            f"chase_bits={self.chase_bits}, soft_margin={self.soft_margin})"
        )

    # ---- capacity -------------------------------------------------------------------------

    @property
    def symbol_bits(self) -> int:
        """Bits per RS symbol ``m`` (4 for ``L <= 64``)."""
        return self._layout[0]

    @property
    def num_symbols(self) -> int:
        """Symbols per code word ``n`` (16 for ``L = 64``)."""
        return self._layout[1]

    @property
    def data_bits(self) -> int:
        """Information bits ``(n - ecc_symbols) * m`` (48 by default)."""
        return self._data_bits

    @property
    def text_capacity(self) -> int:
        """Longest text in characters (9 by default)."""
        return self._text_capacity

    @property
    def max_int(self) -> int:
        """Largest integer payload, ``2**data_bits - 1``."""
        return (1 << self._data_bits) - 1

    @property
    def correctable_symbols(self) -> int:
        """Symbol errors corrected for sure (``ecc_symbols // 2``)."""
        return self.ecc_symbols // 2

    # ---- encoding -------------------------------------------------------------------------

    def _encode_value(self, value: int) -> np.ndarray:
        m, n, spare = self._layout
        k = n - self.ecc_symbols
        data = [(value >> (m * (k - 1 - j))) & ((1 << m) - 1) for j in range(k)]
        word = np.asarray(self._rs.encode(data), dtype=np.int64)  # (n,)
        bits = ((word[:, None] >> np.arange(m - 1, -1, -1)) & 1).reshape(-1)  # (n * m,)
        payload = np.concatenate([bits, np.zeros(spare, dtype=np.int64)]).astype(np.uint8)  # (L,)
        return apply_key(payload, self.key)

    def encode_text(self, text: str) -> np.ndarray:
        """Encode a text into channel bits.

        Args:
            text: Up to :attr:`text_capacity` characters of :attr:`alphabet` (may be empty).

        Returns:
            Channel bits, shape ``(L,)`` uint8.

        Raises:
            MessageTooLongError: More characters than the capacity.
            MessageError: A character outside the alphabet.
        """
        if not isinstance(text, str):
            raise MessageError(f"text: expected str, got {type(text).__name__}")
        if len(text) > self._text_capacity:
            raise MessageTooLongError(
                f"text {text!r} has {len(text)} characters; capacity is {self._text_capacity} "
                f"(num_bits={self.num_bits}, ecc_symbols={self.ecc_symbols})"
            )
        bad = sorted({c for c in text if c not in self._char_index})
        if bad:
            upper = any(c.upper() in self._char_index for c in bad)
            hint = " (the alphabet is upper case)" if upper else ""
            raise MessageError(
                f"text {text!r}: characters {bad} are not in the alphabet {self.alphabet!r}{hint}"
            )
        size = len(self.alphabet)
        digits = 0
        for c in text:
            digits = digits * size + self._char_index[c]
        return self._encode_value(_num_strings(size, len(text) - 1) + digits if text else 0)

    def encode_int(self, value: int) -> np.ndarray:
        """Encode an integer ``0 <= value <= max_int`` (``2**48 - 1`` by default) into channel bits.

        Returns:
            Channel bits, shape ``(L,)`` uint8.

        Raises:
            MessageTooLongError: ``value`` above :attr:`max_int`.
            MessageError: Negative or not an integer.
        """
        if isinstance(value, bool):
            raise MessageError("value: expected an integer, got bool")
        try:
            value = operator.index(value)
        except TypeError:
            raise MessageError(f"value: expected an integer, got {type(value).__name__}") from None
        if value < 0:
            raise MessageError(f"value: expected 0 <= value <= {self.max_int}, got {value}")
        if value > self.max_int:
            raise MessageTooLongError(
                f"value {value} is out of range 0 .. 2^{self._data_bits}-1 "
                f"(num_bits={self.num_bits}, ecc_symbols={self.ecc_symbols})"
            )
        return self._encode_value(value)

    def encode_bits(self, bits: Any) -> np.ndarray:
        """Raw payload (no error correction), key applied: ``decode_bits(encode_bits(b)).bits == b``.

        Args:
            bits: Payload bits, shape ``(L,)``, values 0/1 (bool, integer, or 0.0/1.0 floats).

        Returns:
            Channel bits, shape ``(L,)`` uint8.
        """
        arr = np.asarray(bits)
        if arr.shape != (self.num_bits,):
            raise MessageError(f"bits: expected shape ({self.num_bits},), got {arr.shape}")
        if np.issubdtype(arr.dtype, np.floating) and np.isin(arr, (0.0, 1.0)).all():
            arr = arr.astype(np.uint8)
        payload, is_soft = _as_bits_or_scores(arr, "bits", self.num_bits)
        if is_soft:
            raise MessageError("bits: expected values 0 or 1")
        return apply_key(payload, self.key)

    def encode(self, message: str | int | np.ndarray) -> np.ndarray:
        """Dispatch on type: ``str`` -> :meth:`encode_text`, ``int`` -> :meth:`encode_int`, array -> bits."""
        if isinstance(message, str):
            return self.encode_text(message)
        if isinstance(message, (int, np.integer)) and not isinstance(message, bool):
            return self.encode_int(int(message))
        return self.encode_bits(message)

    # ---- decoding -------------------------------------------------------------------------

    def _payload(self, scores: Any) -> tuple[np.ndarray, bool]:
        arr, is_soft = _as_bits_or_scores(scores, "scores", self.num_bits)
        if arr.ndim != 1:
            raise MessageError(f"scores: expected shape ({self.num_bits},), got {arr.shape}")
        return remove_key(arr, self.key), is_soft

    def _symbols(self, bits: np.ndarray) -> list[int]:
        m, n, _ = self._layout
        return (bits[: n * m].reshape(n, m).astype(np.int64) @ self._weights).tolist()  # (n,)

    def _decode_word(
        self, payload: np.ndarray, is_soft: bool, chase: bool = True
    ) -> tuple[np.ndarray, list[int] | None]:
        """Bounded-distance decoding of hard bits; Chase-II list decoding of logits.

        With logits, every pattern of flips of the ``chase_bits`` least confident bits is decoded;
        among the distinct code words found, the one whose disagreeing bits carry the least total
        confidence wins, unless the runner-up costs at most ``soft_margin`` times as much
        (ambiguous: ``None``). Logits of equal magnitude carry no reliability: hard decoding.
        """
        m, n, _ = self._layout
        hard = _hard(payload, is_soft)  # (L,)
        received = self._symbols(hard)  # (n,)
        confidence = np.abs(payload[: n * m])  # (n * m,)
        if not (is_soft and chase) or self.chase_bits == 0 or self.ecc_symbols == 0 or np.ptp(confidence) == 0:
            return hard, self._rs.decode(received)
        as_read = self._code_word_as_read(received, confidence)
        if as_read is not None:
            return hard, as_read
        least = np.argsort(confidence, kind="stable")[: self.chase_bits].tolist()
        masks = [1 << (m - 1 - b % m) for b in least]
        costs: dict[tuple[int, ...], float] = {}
        for pattern in range(1 << len(least)):
            trial = list(received)
            for j, bit in enumerate(least):
                if pattern >> j & 1:
                    trial[bit // m] ^= masks[j]
            word = self._rs.decode(trial)
            if word is None or tuple(word) in costs:
                continue
            disagree = self._word_bits(word)[: n * m] != hard[: n * m]  # (n * m,)
            costs[tuple(word)] = float(confidence[disagree].sum())
        if not costs:
            return hard, None
        ranked = sorted(costs.items(), key=lambda item: item[1])
        if len(ranked) > 1 and ranked[1][1] <= self.soft_margin * ranked[0][1]:
            logger.debug("soft decoding ambiguous: costs %.3g vs %.3g", ranked[0][1], ranked[1][1])
            return hard, None
        return hard, list(ranked[0][0])

    def _code_word_as_read(self, received: list[int], confidence: np.ndarray) -> list[int] | None:
        """``received`` when it is a code word and every bit carries confidence: it costs 0 and every
        other code word disagrees on bits of positive confidence, so Chase-II would pick it, unambiguously
        (this skips its ``2^chase_bits`` decodes: most reads of an intact mark)."""
        if not confidence.min() > 0:
            return None
        word = self._rs.decode(received)
        return word if word is not None and word == received else None

    def _word_bits(self, word: list[int]) -> np.ndarray:
        m, _, spare = self._layout
        bits = ((np.asarray(word, dtype=np.int64)[:, None] >> np.arange(m - 1, -1, -1)) & 1).reshape(-1)
        return np.concatenate([bits, np.zeros(spare, dtype=np.int64)]).astype(np.uint8)  # (L,)

    def _decode(self, scores: Any, use_soft: bool = True) -> DecodeResult:
        payload, is_soft = self._payload(scores)
        hard, word = self._decode_word(payload, is_soft, chase=use_soft)
        if word is None:
            logger.debug("message decoding failed: more errors than %d parity symbols fix", self.ecc_symbols)
            return DecodeResult(ok=False, bits=hard)
        m, n, _ = self._layout
        received = self._symbols(hard)
        codeword = self._word_bits(word)
        value = 0
        for symbol in word[: n - self.ecc_symbols]:
            value = (value << m) | symbol
        return DecodeResult(
            ok=True,
            value=value,
            num_corrected=sum(int(a != b) for a, b in zip(word, received)),
            num_bit_errors=int((codeword != hard).sum()),
            bits=hard,
            codeword=codeword,
        )

    def decode_int(self, scores: Any) -> DecodeResult:
        """Decode an integer payload.

        Args:
            scores: Channel bits or logits (``> 0`` means 1), shape ``(L,)``. Bits: bounded-
                distance decoding. Logits: Chase list decoding (see the class docstring).

        Returns:
            :class:`DecodeResult` with ``value`` (``None`` when not ``ok``).
        """
        result = self._decode(scores)
        return result if result.ok else DecodeResult(ok=False, bits=result.bits)

    def decode_text(self, scores: Any) -> DecodeResult:
        """Decode a text payload.

        Args:
            scores: Channel bits or logits (``> 0`` means 1), shape ``(L,)``.

        Returns:
            :class:`DecodeResult` with ``text``; ``ok=False`` (and ``text=None``) when decoding
            fails or the code word does not hold a valid text.
        """
        result = self._decode(scores)
        if not result.ok:
            return result
        size, value = len(self.alphabet), result.value
        assert value is not None  # ok results carry the value
        length, offset = 0, 0
        while value >= offset + size**length:
            offset += size**length
            length += 1
        if length > self._text_capacity:
            logger.debug("message decoding: code word holds no valid text (value %d)", value)
            return DecodeResult(ok=False, bits=result.bits)
        digits, chars = value - offset, []
        for _ in range(length):
            digits, index = divmod(digits, size)
            chars.append(self.alphabet[index])
        return DecodeResult(
            ok=True,
            text="".join(reversed(chars)),
            value=value,
            num_corrected=result.num_corrected,
            num_bit_errors=result.num_bit_errors,
            bits=result.bits,
            codeword=result.codeword,
        )

    def decode_bits(self, scores: Any) -> DecodeResult:
        """Raw payload: hard decisions after key removal (``ok=True``, nothing corrected)."""
        payload, is_soft = self._payload(scores)
        hard = _hard(payload, is_soft)
        return DecodeResult(ok=True, bits=hard, codeword=hard.copy())

    # ---- detection ------------------------------------------------------------------------

    def blind_pvalue(self, num_bit_errors: int) -> float:
        """Union bound ``min(1, 2^D * sum_{i <= r} C(L, i) / 2^L)`` for a code word ``r`` bits away.

        Under H0 (fair random bits) this bounds the probability that *any* of the ``2^D`` code
        words lies within ``r`` bits of the received word; it is exact when the balls of radius
        ``r`` around code words do not overlap (``2r`` below the code's bit distance).
        """
        r = _check_count(num_bit_errors, "num_bit_errors", 0, self.num_bits)
        count = sum(math.comb(self.num_bits, i) for i in range(r + 1)) << self._data_bits
        return min(1.0, count / (1 << self.num_bits))

    def blind_threshold(self, fpr: float = 1e-6) -> int:
        """Smallest number of matching bits that blind detection accepts at ``fpr``.

        Raises:
            MessageError: If even an exact code word (``2^(D - L)``) is above ``fpr``.
        """
        fpr = _check_fpr(fpr)
        floor = self.blind_pvalue(0)
        if floor > fpr:
            raise MessageError(
                f"blind detection cannot reach fpr={fpr:g} with {self._data_bits} data bits in "
                f"{self.num_bits} (best p-value is 2^-{self.num_bits - self._data_bits}={floor:.2g}): "
                "pass the "
                f"expected message, raise ecc_symbols, or use fpr >= {floor:.2g}"
            )
        r = 0
        while r + 1 <= self.num_bits and self.blind_pvalue(r + 1) <= fpr:
            r += 1
        return self.num_bits - r

    def detect(
        self, scores: Any, message: str | int | np.ndarray | None = None, fpr: float = 1e-6
    ) -> DetectionResult:
        """Test whether ``scores`` carry this codec's mark (with its key).

        Args:
            scores: Channel bits or logits, shape ``(L,)``.
            message: The expected message (text, int or raw bits): a binomial test on the matching
                bits (:func:`detect`). ``None``: blind detection, decode to the nearest code word
                and bound the p-value over all code words (:meth:`blind_pvalue`).
            fpr: Target false-positive rate.

        Returns:
            A :class:`DetectionResult`.

        Raises:
            MessageError: Blind detection cannot reach ``fpr`` with this code (see
                :meth:`blind_threshold`).
        """
        if message is not None:
            return detect(scores, self.encode(message), fpr)
        threshold = self.blind_threshold(fpr)
        result = self._decode(scores, use_soft=False)
        if not result.ok:
            return DetectionResult(False, 1.0, 0, threshold)
        num_matching = self.num_bits - result.num_bit_errors
        pvalue = self.blind_pvalue(result.num_bit_errors)
        return DetectionResult(num_matching >= threshold, pvalue, num_matching, threshold)
