"""The extended Reed-Solomon code under the message code word (:mod:`lit_meshwm.watermark.codec`).

For ``L = 64`` a code word is ``n = 16`` symbols of ``m = 4`` bits (GF(16)): an *extended*
Reed-Solomon code ``[16, 16 - e, e + 1]`` with ``e`` parity symbols, i.e. a narrow-sense RS code of
length 15 (``e - 1`` parity symbols, ``reedsolo`` with ``c_exp=4``, ``fcr=1``) plus one overall-parity
symbol (the XOR of the other 15). Other ``L`` use the smallest symbol size ``m >= 4`` with
``L // m <= 2**m`` symbols (:func:`symbol_layout`).
"""
from __future__ import annotations

import functools
import operator

import reedsolo

from lit_meshwm.watermark.messages import MessageError

__all__ = ["ExtendedReedSolomon", "symbol_layout"]

# Primitive polynomials of GF(2^m), fixed so that the code word format never depends on a search.
_PRIM_POLYS = {4: 0x13, 5: 0x25, 6: 0x43, 7: 0x89, 8: 0x11D}


def symbol_layout(num_bits: int) -> tuple[int, int, int]:
    """``(symbol_bits m, num_symbols n, spare_bits)``: smallest ``m >= 4`` with ``L // m <= 2**m``."""
    for m in range(4, 9):
        n = num_bits // m
        if n <= 2**m:
            return m, n, num_bits - n * m
    raise MessageError(f"num_bits: at most {8 * 256} bits are supported, got {num_bits}")


class ExtendedReedSolomon:
    """``[n, n - e, e + 1]`` extended RS code over GF(2^m), symbols as ints, code words as lists.

    The first ``n - 1`` symbols form a systematic narrow-sense RS code word (generator roots
    ``a^1 .. a^(e-1)``); the last symbol is the XOR (value at 1) of the first ``n - 1``.

    Bounded-distance decoding (``E <= e // 2`` symbol errors) tries two hypotheses and keeps the
    candidate that is close enough (at most one can be):

    * the parity symbol is right: then ``r' = r_main + r_parity * g / g(1)`` is, up to the errors,
      a code word of the RS code with roots ``a^0 .. a^(e-1)`` (``e`` syndromes, ``fcr=0``);
    * the parity symbol is wrong: then ``r_main`` has at most ``E - 1`` errors, which its own
      ``e - 1`` parities fix.
    """

    def __init__(self, symbol_bits: int, num_symbols: int, ecc_symbols: int) -> None:
        self.m, self.n, self.ecc = symbol_bits, num_symbols, ecc_symbols
        self.k = num_symbols - ecc_symbols
        prim, nsize = _PRIM_POLYS[symbol_bits], 2**symbol_bits - 1
        common = dict(nsize=nsize, prim=prim, generator=2, c_exp=symbol_bits)
        self._main = reedsolo.RSCodec(nsym=ecc_symbols - 1, fcr=1, **common) if ecc_symbols >= 2 else None
        self._wide = reedsolo.RSCodec(nsym=ecc_symbols, fcr=0, **common) if ecc_symbols >= 1 else None
        if self._wide is None:
            return
        exp, log = self._wide.gf_exp, self._wide.gf_log
        self._mul = lambda a, b: 0 if a == 0 or b == 0 else exp[log[a] + log[b]]
        gen = list(self._main.gen[ecc_symbols - 1]) if self._main is not None else [1]
        g_at_1 = functools.reduce(operator.xor, gen)  # nonzero: 1 is not a root of g
        inv = exp[nsize - log[g_at_1]]
        self._shift = [self._mul(c, inv) for c in gen]  # p = g / g(1): p(1) = 1, p(a^j) = 0

    def encode(self, data: list[int]) -> list[int]:
        if self.ecc == 0:
            return list(data)
        main = list(self._main.encode(bytearray(data))) if self._main is not None else list(data)
        return main + [functools.reduce(operator.xor, main, 0)]

    def _add_shift(self, word: bytearray, parity: int) -> bytearray:
        out = bytearray(word)
        offset = len(word) - len(self._shift)
        for i, c in enumerate(self._shift):
            out[offset + i] ^= self._mul(parity, c)
        return out

    def decode(self, received: list[int]) -> list[int] | None:
        """The code word within ``ecc // 2`` symbol errors of ``received`` (length n), or ``None``."""
        if self.ecc == 0:
            return list(received)
        assert self._wide is not None  # ecc >= 1
        main_r, parity = bytearray(received[:-1]), received[-1]
        candidates: list[list[int]] = []
        try:  # hypothesis 1: the overall parity symbol is right
            _, full, _ = self._wide.decode(self._add_shift(main_r, parity))
        except reedsolo.ReedSolomonError:
            pass
        else:
            candidates.append(list(self._add_shift(full, parity)[: self.k]))
        if self._main is not None:  # hypothesis 2: it is wrong
            try:
                data, _, _ = self._main.decode(main_r)
            except reedsolo.ReedSolomonError:
                pass
            else:
                candidates.append(list(data))
        else:  # ecc == 1: the first n - 1 symbols are the data
            candidates.append(list(main_r))
        for data in candidates:
            word = self.encode(data)
            if 2 * sum(a != b for a, b in zip(word, received)) <= self.ecc:  # unique: distance ecc + 1
                return word
        return None
