"""A third channel for the same code word: QIM of the vertex coordinates themselves, in the file's units.

Cropping and simplification are the attacks that neither of the other two channels reads well: they
change the connectivity, so the spectral channel (:mod:`lit_meshwm.watermark.spectral`) loses its basis, and the
trained extractor reads 80-95 % of the bits from what is left. But both leave most vertices where they
were: a crop keeps the kept vertices' coordinates, a quadric simplification that removes 30 % of the
faces moves only the vertices it collapses into (about one in six). So do midpoint subdivision, vertex
reordering, re-export to another format and any editing that does not touch the watermarked region.
Dither modulation of the coordinates (the oldest spatial-domain mesh watermark, made blind) reads
through all of them:

- **step**: ``delta = 2^k``, the largest power of two (in the mesh's own units) below both
  ``diag / diag_steps`` (bounding-box diagonal) and ``edge / edge_steps`` (the 10th percentile of the
  edge lengths), so the change (at most ``delta`` per coordinate, ``delta / sqrt(12)`` RMS) stays far
  below the mesh's detail;
- **bits**: each coordinate ``t = x / delta`` of each vertex carries one bit ``b`` on the lattice
  ``j + b / 2``, ``j`` an integer. A hash of the vertex's *cell* (the intervals
  ``[cell m + 1/4, cell (m + 1) + 1/4)`` of each axis), the axis and a salt drawn from the key says
  which: one coordinate in ``PILOT_EVERY`` is a pilot and carries 0; the others carry a channel bit, the
  hash's index, XOR the hash's sign bit (without the key, which coordinate carries which bit with which
  sign is unknown, and the raw read is chance; so that a bias of ``cos(2 pi t)`` in an unmarked mesh, e.g. coordinates
  rounded to float16 or on a grid of their own, spreads over both values of every bit instead of
  agreeing with itself). The new value is the nearest lattice point of that bit inside the same
  interval, so the cell, and all the hash names, can be read back from the marked coordinate alone;
  every channel bit gets about ``3 N (1 - 1/PILOT_EVERY) / L`` votes spread over the mesh;
- **reading** (blind): ``v = sign cos(2 pi t)`` (+1 for bit 0, -1 for bit 1), summed per bit over
  the non-pilots: ``S_b``, with ``Q_b = sum v^2``; logit ``-S_b / sqrt(Q_b)`` (about ``N(0, 1)``
  without the mark). The presence
  statistic is the key-free agreement of the votes within each bit,
  ``z = sum_b sum_{i<j} v_i v_j / sqrt(sum_b sum_{i<j} v_i^2 v_j^2)``: about ``N(0, 1)`` when the
  coordinates are off the lattice (any mesh without the mark, or a mark that noise, smoothing, rotation
  or a similarity moved), tens to hundreds with it. The step is not known to the reader: it tries the
  exponents around its own estimate and takes the one of largest ``z`` among those with
  ``z >= min_coherence`` whose bits are not nearly all alike (the marked coordinates agree with
  themselves at every step below the mark's, as every cos(2 pi t) is 1 there, so no sign is
  taken out of them; at twice the mark's step the votes agree a little).
  The lattice's phase per axis comes from the second harmonic ``mean exp(4 pi i t)`` (blind to the
  bits), up to half a step, and the pilots tell which half: a translation by up to half a step is read
  where it is (not as the complement of the code word, which is a code word too); a larger one moves
  the vertices to other cells and takes the mark away. The harmonic's magnitude must be at least
  ``min_order``: noise of about a step could otherwise read every bit flipped (uniform noise of
  amplitude ``a`` multiplies the votes by ``sinc(2 a)``, negative for ``a`` between a half and one
  step, and its pilots with them).

It is fragile to anything that moves every vertex (noise, smoothing, quantisation, rotation, a
similarity): those are read by the other channels. A mesh with a coordinate farther than ``2^21``
steps from the origin (float32 files would not hold the lattice) gets no mark.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

from lit_meshwm.geometry.coarsen import splitmix64_finalize as _mix
from lit_meshwm.geometry.mesh import face_corners
from lit_meshwm.watermark.messages import Key, key_seed

if TYPE_CHECKING:
    from lit_meshwm.watermark.prepare import PreparedMesh

__all__ = ["LatticeChannel", "LatticeRead"]

_MAX_STEPS_FROM_ORIGIN = 2.0**21  # float32 has 24 bits: keep 3 of them below the half step
PILOT_EVERY = 8  # one coordinate (cell and axis) in 8 carries bit 0
SEARCH_SAMPLE = 50_000  # vertices the step search reads (every n-th); the chosen step then reads all
QUICK_SAMPLE = 10_000  # vertices a first, quick step search reads; its step is taken at this coherence or more
QUICK_COHERENCE = 20.0
EDGE_SAMPLE = 20_000  # faces (every n-th) whose edges give the step's 10th-percentile edge length


@dataclass(frozen=True)
class LatticeRead:
    """What :meth:`LatticeChannel.read` found: ``logits (L,)``, coherence ``z`` and the step exponent."""

    logits: np.ndarray
    coherence: float
    exponent: int


def short_edge(x: np.ndarray, faces: np.ndarray) -> Optional[float]:
    """The 10th percentile of the edge lengths of ``x (N, 3)``, ``faces (F, 3)`` (of every n-th face, at most
    ~``EDGE_SAMPLE``; inner edges counted twice); ``None`` when every edge is degenerate."""
    c = face_corners(x, np.asarray(faces)[:: max(1, len(faces) // EDGE_SAMPLE)])  # (3, 3, F')
    d = c[:, [1, 2, 0]] - c
    lengths = np.sqrt((d * d).sum(0)).ravel()
    lengths = lengths[lengths > 0]
    return float(np.percentile(lengths, 10)) if len(lengths) else None



def coherent_votes(index: np.ndarray, votes: np.ndarray, num_bits: int, min_coherence: float, min_each: int
                   ) -> Optional[tuple[np.ndarray, float]]:
    """``(logits (L,), coherence z)`` of ``votes (M,)`` (+1: bit 0, -1: bit 1, independent without the
    mark) for the bits ``index (M,)``: the logits ``-S_b / sqrt(Q_b)`` and the key-free agreement of the
    votes within each bit (the module docstring's ``z``); ``None`` below ``min_coherence`` or with fewer than
    ``min_each`` bits of either sign."""
    s = np.bincount(index, votes, minlength=num_bits)  # (L,)
    q = np.bincount(index, votes * votes, minlength=num_bits)
    r = np.bincount(index, votes**4, minlength=num_bits)
    var = float((q * q - r).sum()) / 2.0
    if not var > 0:
        return None
    z = float((s * s - q).sum()) / 2.0 / np.sqrt(var)
    if z < min_coherence or min((s > 0).sum(), (s < 0).sum()) < min_each:
        return None
    return -s / np.sqrt(np.maximum(q, 1e-12)), z


@dataclass(frozen=True)
class LatticeChannel:
    """QIM of ``num_bits`` bits on the vertex coordinates (see the module docstring).

    Args:
        num_bits: ``L``, the channel bits.
        diag_steps: The step is at most the bounding-box diagonal over this.
        edge_steps: ... and at most the 10th-percentile edge length over this.
        cell: Length of a cell along each axis, in steps (at least 2: both bits' lattice points in it).
        search: Exponents tried on either side of the reader's estimate of the step.
        min_coherence: ``z`` needed to read the channel (7 tries of a ~N(0, 1) statistic).
        min_each: Fewest bits of each sign a read must have (the channel bits are whitened: 64 of them
            with fewer than 12 ones or zeros come up with probability 3e-7).
        min_order: Smallest ``|mean exp(4 pi i t)|`` per axis (1: every coordinate on the half-step
            lattice). Uniform noise of amplitude ``a`` between a half and one step flips every bit
            coherently, and leaves at most 0.13 (``sinc(4 a)``); the kept quarter of the vertices
            after a midpoint subdivision leaves about 0.25, a 50 % simplification about 0.3-0.6.
    """

    num_bits: int = 64
    diag_steps: float = 4096.0
    edge_steps: float = 64.0
    cell: int = 4
    search: int = 3
    min_coherence: float = 6.0
    min_each: int = 12
    min_order: float = 0.2

    def __post_init__(self):
        if int(self.cell) < 2 or not float(self.diag_steps) > 0 or not float(self.edge_steps) > 0:
            raise ValueError(f"LatticeChannel: need cell >= 2 and positive step divisors, got {self}")

    def exponent(self, x: np.ndarray, faces: np.ndarray) -> Optional[int]:
        """The step exponent ``k`` (``delta = 2^k``) for the mesh ``x (N, 3)``, ``faces (F, 3)``."""
        diag = float(np.linalg.norm(x.max(0) - x.min(0)))
        edge = short_edge(x, faces)
        if not diag > 0 or edge is None:
            return None
        size = min(diag / float(self.diag_steps), edge / float(self.edge_steps))
        return int(np.floor(np.log2(size))) if size > 0 and np.isfinite(size) else None

    def _cells_and_bits(self, t: np.ndarray, salt: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(interval start, bit index, sign, pilot)``, each ``(N, 3)``, of coordinates ``t`` in steps.

        From one hash of the cell, the axis and ``salt`` (the key's, :func:`lit_meshwm.watermark.messages.key_seed`;
        without the key the assignment of coordinates to bits and signs is unknown): the channel bit the
        coordinate carries, a sign (``-1``: it carries the bit flipped, so that a bias of the votes cancels)
        and whether it is a pilot (one in ``PILOT_EVERY``: it carries bit 0, which tells a lattice shifted
        by half a step)."""
        c = int(self.cell)
        cells = np.floor((t - 0.25) / c).astype(np.int64)  # (N, 3)
        with np.errstate(over="ignore"):
            u = cells.view(np.uint64)
            h = _mix(u[:, 0] * np.uint64(0x9E3779B97F4A7C15) ^ _mix(u[:, 1] + np.uint64(0x632BE59BD9B4E019))
                     ^ _mix(u[:, 2] * np.uint64(0xD6E8FEB86659FD93) + np.uint64(1)) ^ np.uint64(salt))  # (N,)
            per_axis = _mix(h[:, None] + np.arange(1, 4, dtype=np.uint64)[None, :])  # (N, 3)
        index = (per_axis % np.uint64(self.num_bits)).astype(np.int64)
        sign = np.where((per_axis >> np.uint64(32)) & np.uint64(1), -1.0, 1.0)
        pilot = ((per_axis >> np.uint64(40)) % np.uint64(PILOT_EVERY)) == 0
        return cells * c + 0.25, index, sign, pilot

    def _fits(self, x: np.ndarray, k: int) -> bool:
        return float(np.abs(x).max()) < _MAX_STEPS_FROM_ORIGIN * 2.0**k

    def embed(self, x: np.ndarray, faces: np.ndarray, bits: np.ndarray, salt: int = 0) -> Optional[np.ndarray]:
        """The vertices ``x (N, 3)`` (distinct positions, the mesh's units) with ``bits (L,)`` written into
        their coordinates, or ``None`` (no usable step). Vertices that would land on another vertex's
        new position keep theirs (the mesh's vertex set stays as distinct as it was)."""
        x = np.asarray(x, dtype=np.float64)
        k = self.exponent(x, faces)
        if k is None or not self._fits(x, k):
            return None
        step = 2.0**k
        t = x / step
        lo, idx, sign, pilot = self._cells_and_bits(t, salt)
        carried = np.where(pilot, 0, np.asarray(bits, dtype=np.int64).reshape(-1)[idx]) ^ (sign < 0)  # (N, 3)
        half = carried / 2.0  # 0 or 1/2
        q = np.round(t - half) + half
        q = np.where(q < lo, q + 1.0, q)
        q = np.where(q >= lo + int(self.cell), q - 1.0, q)
        out = q * step
        halves = (2.0 * q).astype(np.int64).view(np.uint64)  # (N, 3) the new positions, exactly
        with np.errstate(over="ignore"):
            key = _mix(_mix(_mix(halves[:, 0]) ^ halves[:, 1]) ^ halves[:, 2])  # (N,) one word per position
        _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
        clash = counts[inverse] > 1  # (a 64-bit hash collision only keeps two more vertices unmarked)
        out[clash] = x[clash]
        return out

    def read(self, x: np.ndarray, faces: np.ndarray, salt: int = 0, search: str = "both") -> Optional[LatticeRead]:
        """The channel's logits in the vertices ``x (N, 3)`` (distinct positions), or ``None`` when no
        exponent near the reader's estimate shows the lattice. The exponents are tried on every n-th
        vertex, first ~``QUICK_SAMPLE`` of them: a coherence of ``QUICK_COHERENCE`` there (an unmarked
        mesh's is ~N(0, 1)) settles the step, else ~``SEARCH_SAMPLE``; the step found reads all.
        ``search``: ``"quick"`` or ``"full"``, only that search (meshes of up to ``2 QUICK_SAMPLE``
        vertices have only the full one, which ``"quick"`` then runs)."""
        x = np.asarray(x, dtype=np.float64)
        k0 = self.exponent(x, faces)
        if k0 is None:
            return None
        if len(x) > 2 * QUICK_SAMPLE and search != "full":  # a clear mark shows its step on a small sample already
            quick = self._search(x[:: len(x) // QUICK_SAMPLE], k0, salt)
            if quick is not None and quick.coherence >= QUICK_COHERENCE:
                found = self._read_at(x, quick.exponent, salt)
                if found is not None:
                    return found
            if search == "quick":
                return None
        sample = x[:: max(1, len(x) // SEARCH_SAMPLE)]  # the exponent is found on at most ~2x this many
        best = self._search(sample, k0, salt)
        return best if best is None or len(sample) == len(x) else self._read_at(x, best.exponent, salt)

    def _search(self, x: np.ndarray, k0: int, salt: int) -> Optional[LatticeRead]:
        """The most coherent :meth:`_read_at` of ``x`` over the exponents within ``search`` of ``k0``."""
        best = None
        for k in range(k0 + int(self.search), k0 - int(self.search) - 1, -1):
            found = self._read_at(x, k, salt)
            if found is not None and (best is None or found.coherence > best.coherence):
                best = found
        return best

    # ---- the pipeline's interface: a prepared mesh and a key ------------------------------------

    def write(self, mesh: PreparedMesh, out: np.ndarray, bits: np.ndarray, key: Key) -> bool:
        """Put the watermarked vertices ``out (V, 3)`` (in place, the input's units) of a prepared mesh on
        the lattice of ``bits`` under ``key``; whether it was written (no usable step: not)."""
        moved = self.embed(out[mesh.rep], mesh.merged_faces, bits, key_seed(key, "lattice"))  # (P, 3)
        if moved is None:
            return False
        mesh.place(out, moved)
        return True

    def read_mesh(self, mesh: PreparedMesh, vertices: np.ndarray, key: Key, search: str = "both"
                  ) -> Optional[LatticeRead]:
        """:meth:`read` of the merged vertices of ``vertices (V, 3)`` under ``key``."""
        return self.read(vertices[mesh.rep], mesh.merged_faces, key_seed(key, "lattice"), search)

    def _read_at(self, x: np.ndarray, k: int, salt: int = 0) -> Optional[LatticeRead]:
        """The read at the step ``2^k``, or ``None`` when the lattice is not there."""
        L = int(self.num_bits)
        if not self._fits(x, k):
            return None
        t = x / 2.0**k
        # the lattice's phase per axis, from the second harmonic (blind to the bits), is known up to half
        # a step; the pilots (bit 0) tell the rest: a moved lattice is read where it is
        harmonic = np.exp(4j * np.pi * t).mean(0)  # (3,)
        if np.abs(harmonic).min() < float(self.min_order):
            return None
        shift = np.angle(harmonic) / (4.0 * np.pi)  # (3,) in (-1/4, 1/4]
        t = t - shift
        _, idx, sign, pilot = self._cells_and_bits(t, salt)
        votes = np.cos(2.0 * np.pi * t) * sign  # (N, 3)
        flipped = np.array([votes[pilot[:, a], a].sum() < 0 for a in range(3)])  # (3,) half a step off
        if flipped.any():
            t = t + np.where(flipped, np.where(shift >= 0, 0.5, -0.5), 0.0)  # the smaller total shift
            _, idx, sign, pilot = self._cells_and_bits(t, salt)
            votes = np.cos(2.0 * np.pi * t) * sign
        data = ~pilot
        found = coherent_votes(idx[data], votes[data], L, float(self.min_coherence), int(self.min_each))
        return None if found is None else LatticeRead(found[0], found[1], k)
