"""Bin: the vertex-norm histogram watermark of Cho, Prost and Jung (2007).

Cho, Prost, Jung, "An oblivious watermarking for 3-D polygonal meshes using distribution of vertex
norms", IEEE Trans. Signal Processing 55(1), 2007. The vertex norms about the centre of mass are
split into ``L`` bins between ``rho_min`` and ``rho_max`` (by default equal-population bins,
Cho's equal-width bins with ``bins="uniform"``); each bin is normalised to ``[0, 1]`` and carries
one bit in its mean (Method I: ``1/2 +- alpha``) or in its variance after mapping to ``[-1, 1]``
(Method II: ``1/3 +- alpha``), changed by the power map ``x -> x^k`` with
``k`` found per bin by bisection. Smoke-run: see ``tests/baselines/test_bin.py``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from lit_meshwm.baselines.base import BaselineInputError, ClassicalWatermarker

logger = logging.getLogger(__name__)

__all__ = ["BinWatermarker"]

_METHODS = ("mean", "variance")
_BINS = ("equal_count", "uniform")
_MIN_VERTS_PER_BIN = 4  # a mesh needs at least num_bits * this many vertices
_EDGE_EPS = 1e-6  # vertices this close to a bin edge (normalised) are left in place
_ON_EDGE = 1e-12  # norms this close to an edge (relative to the largest) count as on the edge
_LOG_K_RANGE = np.log(1e4)  # bisection interval for k: [1e-4, 1e4]
_SLACK = 0.05  # a bin is repaired when its margin falls below (1 - _SLACK) * alpha


@dataclass
class _BinLayout:
    """Where each vertex falls in the norm histogram, for a given centre.

    Shapes: ``center (3,)``, ``rho (N,)``, ``unit (N, 3)``, ``bin_id (N,)`` (-1 outside every bin),
    ``x (N,)`` (position inside the bin, in [0, 1]), ``edges (L + 1,)`` (bin ``b`` is the open
    interval ``(edges[b], edges[b + 1])``), ``counts (L,)``.
    """

    center: np.ndarray
    rho: np.ndarray
    unit: np.ndarray
    bin_id: np.ndarray
    x: np.ndarray
    edges: np.ndarray
    counts: np.ndarray

    @property
    def widths(self) -> np.ndarray:
        """``(L,)`` bin widths ``edges[b + 1] - edges[b]``."""
        return np.diff(self.edges)

    @property
    def editable(self) -> np.ndarray:
        """``(N,)`` bool: vertices inside a bin and away from its edges (these may move)."""
        return (self.bin_id >= 0) & (self.x > _EDGE_EPS) & (self.x < 1.0 - _EDGE_EPS)


def _bin_layout(
    verts: np.ndarray, center: np.ndarray, num_bits: int, trim: float, bins: str = "equal_count"
) -> _BinLayout:
    """Histogram the vertex norms about ``center`` into ``num_bits`` bins.

    The range is ``[rho_(k), rho_(N-1-k)]`` (order statistics of the norms,
    ``k = floor(trim * N)``). ``bins="uniform"`` (Cho) splits it into equal widths;
    ``bins="equal_count"`` puts edge ``i`` at the order statistic
    ``rho_(k + round(i (N - 1 - 2k) / L))``, so every bin holds the same number of vertices (up to
    one). Each bin is the *open* interval between its edges: a vertex whose norm
    equals an edge (in particular every vertex that defines an edge) is in no bin and is never
    moved, so the edges survive embedding. "Equals" allows a relative ``1e-12``: vertices that tie
    with an edge vertex (mirror-symmetric meshes) stay out of the bins when moving the others and
    restoring the centre change their norms by rounding noise.
    """
    n = verts.shape[0]
    offset = verts - center  # (N, 3)
    rho = np.linalg.norm(offset, axis=1)  # (N,)
    unit = offset / np.maximum(rho, 1e-300)[:, None]  # (N, 3)
    k = int(np.floor(trim * n))
    rho_sorted = np.sort(rho)
    rho_lo, rho_hi = float(rho_sorted[k]), float(rho_sorted[n - 1 - k])
    if not rho_hi - rho_lo > 1e-9 * max(rho_hi, 1e-300):
        raise BaselineInputError(
            "verts: the vertex norms about the centre of mass span no range (a sphere-like mesh?); "
            "the norm-histogram methods need varied norms"
        )
    if bins == "uniform":
        edges = rho_lo + (rho_hi - rho_lo) * np.arange(num_bits + 1) / num_bits  # (L + 1,)
        edges[-1] = rho_hi
    else:
        ranks = k + np.floor(np.arange(num_bits + 1) * (n - 1 - 2 * k) / num_bits + 0.5)
        edges = rho_sorted[ranks.astype(np.int64)]  # (L + 1,)
    # Bin b holds edges[b] < rho < edges[b + 1]; ties with an edge (and the range's ends) are out.
    b = np.clip(np.searchsorted(edges, rho, side="right") - 1, 0, num_bits - 1)  # (N,)
    lo, hi = edges[b], edges[b + 1]  # (N,)
    tol = _ON_EDGE * rho_hi
    inside = (rho > lo + tol) & (rho < hi - tol)
    bin_id = np.where(inside, b, -1).astype(np.int64)  # (N,)
    x = np.where(inside, (rho - lo) / np.where(inside, hi - lo, 1.0), 0.0)  # (N,)
    counts = np.bincount(bin_id[inside], minlength=num_bits)  # (L,)
    return _BinLayout(center, rho, unit, bin_id, x, edges, counts)


def _bin_statistic(
    x: np.ndarray, bin_id: np.ndarray, counts: np.ndarray, method: str
) -> np.ndarray:
    """Per-bin mean of ``x`` (Method I) or of ``(2x - 1)^2`` (Method II); ``(L,)``, NaN if empty."""
    inside = bin_id >= 0
    values = x[inside] if method == "mean" else (2.0 * x[inside] - 1.0) ** 2
    sums = np.bincount(bin_id[inside], weights=values, minlength=counts.shape[0])  # (L,)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def _power_map(x: np.ndarray, k: np.ndarray, method: str) -> np.ndarray:
    """Cho's histogram map: ``x^k`` (Method I) or ``sign(y)|y|^k`` on ``y = 2x - 1`` (Method II)."""
    if method == "mean":
        return x**k
    y = 2.0 * x - 1.0
    return 0.5 * (np.sign(y) * np.abs(y) ** k + 1.0)


def _solve_power(
    x: np.ndarray,
    bin_id: np.ndarray,
    editable: np.ndarray,
    counts: np.ndarray,
    targets: np.ndarray,
    active: np.ndarray,
    method: str,
    steps: int,
) -> np.ndarray:
    """Per-bin exponent ``k`` (``(L,)``) so that the mapped bin statistic hits ``targets``.

    The statistic falls monotonically with ``k``, so all bins are bisected together on ``log k``.
    Inactive bins get ``k = 1`` (no change).
    """
    num_bits = counts.shape[0]
    lo = np.full(num_bits, -_LOG_K_RANGE)
    hi = np.full(num_bits, _LOG_K_RANGE)
    bins_e = bin_id[editable]
    x_e = x[editable]
    # Fixed vertices (edges of a bin) count in the statistic but do not move.
    fixed = (bin_id >= 0) & ~editable
    fixed_vals = x[fixed] if method == "mean" else (2.0 * x[fixed] - 1.0) ** 2
    fixed_sums = np.bincount(bin_id[fixed], weights=fixed_vals, minlength=num_bits)  # (L,)
    denom = np.maximum(counts, 1)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)  # (L,)
        mapped = _power_map(x_e, np.exp(mid)[bins_e], method)
        vals = mapped if method == "mean" else (2.0 * mapped - 1.0) ** 2
        stat = (np.bincount(bins_e, weights=vals, minlength=num_bits) + fixed_sums) / denom
        too_high = stat > targets  # statistic too high: need larger k
        lo = np.where(too_high, mid, lo)
        hi = np.where(too_high, hi, mid)
    return np.where(active, np.exp(0.5 * (lo + hi)), 1.0)


class BinWatermarker(ClassicalWatermarker):
    r"""Cho et al.'s vertex-norm histogram watermark ("Bin"), blind, ``L`` bits in ``L`` bins.

    From Cho, Prost, Jung, "An oblivious watermarking for 3-D polygonal meshes using distribution
    of vertex norms", IEEE Trans. Signal Processing 55(1), 2007. With
    :math:`\rho_i = \|v_i - c\|` about the vertex mean :math:`c` and the normalised position
    :math:`\tilde\rho_i \in [0, 1]` of vertex :math:`i` in its bin, bit 1 of Method I demands
    :math:`\mathrm{mean}(\tilde\rho) \ge 1/2 + \alpha` and bit 0 :math:`\le 1/2 - \alpha`,
    reached by :math:`\tilde\rho \mapsto \tilde\rho^{k}`; bins that already satisfy their bit are
    left alone.
    Moving vertices shifts the vertex mean, hence all norms: a radial least-norm correction that
    keeps every bin's statistic puts the mean back exactly, so blind extraction sees the same bins;
    each bin is then re-checked about the watermarked mesh's own centre (and repaired if it kept
    less than 95 % of its margin). Invariant to rotation, uniform scaling, translation and
    vertex/face reordering; weak to cropping and to noise beyond about ``alpha`` bin widths.

    Bins: Cho's equal-width bins (``bins="uniform"``) leave a bin empty wherever the norm histogram
    has a gap wider than ``(rho_max - rho_min) / L`` (sparse tails such as fingertips, a few far-out
    vertices); an empty bin cannot carry its bit (a warning is logged, its score is 0), so the clean
    round trip falls short of 100 %: 99.94 % on the Hand and 99.97 % on the Asiadragon stand-ins in
    ``evaluate`` (``trim=0.05``), and no ``trim`` in ``[0, 0.2]`` leaves both without an empty bin.
    The default ``bins="equal_count"`` puts the edges at order statistics of the norms, edge ``i``
    at rank ``round(i (N_used - 1) / L)`` of the used range, so every bin holds the same number of
    vertices (up to one) and none is empty. This keeps blind extraction exact: the edge-defining
    vertices lie on the edges, hence in no bin, and never move; every moved vertex stays strictly
    inside its bin (the power map is monotonic and fixes the normalised positions 0 and 1; positions
    are clipped to ``[1e-6, 1 - 1e-6]``) and the centre of mass is restored, so the norm ranking at
    the edges is kept and the extractor recomputes the same edges (if clipping keeps a pass from
    restoring the centre exactly, the next pass re-bins about the new centre, as extraction will). A
    rounding error that swaps an edge vertex with its neighbour (e.g. storing in float32) only hands
    the edge to that neighbour, a change of the order of the rounding error, where a fixed edge
    would move the vertex into the next bin (and shift that bin's statistic by about ``1 / count``).
    The price: equal-count bins are wide where norms are sparse, and the power map moves a vertex by
    a fraction of its bin's width, so the largest displacement grows (``evaluate``'s surface HD on
    the stand-ins 0.0022-0.0025 -> 0.0033-0.0043 with ``trim=0.05``, MRMS unchanged); ``trim`` (the
    vertices at each end of the norm range are left out of the bins, unmoved) keeps the outermost
    bins narrow: without it the Hand stand-in's HD is 0.0087.

    Args:
        num_bits: message length ``L`` = number of bins (default: ``64``).
        alpha: strength, the margin of the bin statistic around 1/2 (Method I) or 1/3
            (Method II) (default: ``0.1``).
        method: ``"mean"`` (Cho's Method I) or ``"variance"`` (Method II) (default: ``"mean"``).
        trim: fraction of vertices at each end of the norm range left out of the bins, in
            ``[0, 0.5)``; ``0`` is Cho's ``[rho_min, rho_max]`` (default: ``0.0``).
        bins: ``"equal_count"`` (edges at order statistics: no empty bin unless many vertices
            share one norm, so the clean round trip is exact) or ``"uniform"`` (Cho's equal-width
            bins) (default: ``"equal_count"``).
        bisection_steps: bisection iterations for each bin's exponent ``k`` (default: ``40``).
        max_passes: embedding passes, the first plus repairs, each about the current centre
            (default: ``10``).

    Shapes:
        - verts ``(N, 3)``, faces ``(F, 3)``, bits ``(L,)`` -> ``(N, 3)``
        - extract: ``(L,)`` signed margins, statistic minus 1/2 (Method I) or 1/3 (Method II)
    """

    name = "bin"

    def __init__(
        self,
        num_bits: int = 64,
        alpha: float = 0.1,
        method: str = "mean",
        trim: float = 0.0,
        bins: str = "equal_count",
        bisection_steps: int = 40,
        max_passes: int = 10,
    ) -> None:
        super().__init__(num_bits)
        if method not in _METHODS:
            raise BaselineInputError(f"method: expected one of {_METHODS}, got {method!r}")
        neutral = 0.5 if method == "mean" else 1.0 / 3.0
        if not 0.0 < alpha < min(neutral, 1.0 - neutral):
            raise BaselineInputError(f"alpha: expected 0 < alpha < {neutral:.3f}, got {alpha}")
        if not 0.0 <= trim < 0.5:
            raise BaselineInputError(f"trim: expected 0 <= trim < 0.5, got {trim}")
        if bins not in _BINS:
            raise BaselineInputError(f"bins: expected one of {_BINS}, got {bins!r}")
        if bisection_steps < 1 or max_passes < 1:
            raise BaselineInputError("bisection_steps and max_passes must be >= 1")
        self.alpha = float(alpha)
        self.method = method
        self.trim = float(trim)
        self.bins = bins
        self.bisection_steps = int(bisection_steps)
        self.max_passes = int(max_passes)

    @property
    def neutral(self) -> float:
        """The statistic of a uniform histogram: 1/2 (Method I) or 1/3 (Method II)."""
        return 0.5 if self.method == "mean" else 1.0 / 3.0

    def _repr_args(self) -> dict[str, object]:
        return {
            "num_bits": self.num_bits, "alpha": self.alpha, "method": self.method,
            "trim": self.trim, "bins": self.bins,
        }

    def _check_size(self, verts: np.ndarray) -> None:
        needed = self.num_bits * _MIN_VERTS_PER_BIN
        usable = verts.shape[0] - 2 * int(np.floor(self.trim * verts.shape[0]))
        if usable < needed:
            raise BaselineInputError(
                f"verts: {self.name} needs at least {needed} vertices in its bins for "
                f"num_bits={self.num_bits} ({_MIN_VERTS_PER_BIN} per bin), got {usable}"
            )

    def _layout(self, verts: np.ndarray, center: np.ndarray) -> _BinLayout:
        return _bin_layout(verts, center, self.num_bits, self.trim, self.bins)

    def _targets(self, bits: np.ndarray) -> np.ndarray:
        return self.neutral + self.alpha * (2.0 * bits - 1.0)  # (L,)

    def _needs_change(self, layout: _BinLayout, bits: np.ndarray) -> np.ndarray:
        """``(L,)`` bool: bins that can move and whose margin is below ``(1 - slack) * alpha``."""
        stat = _bin_statistic(layout.x, layout.bin_id, layout.counts, self.method)  # (L,)
        margin = (stat - self.neutral) * (2.0 * bits - 1.0)  # (L,), NaN for empty bins
        movable = np.bincount(
            layout.bin_id[layout.editable], minlength=self.num_bits
        ) > 0  # (L,)
        with np.errstate(invalid="ignore"):
            return movable & (margin < (1.0 - _SLACK) * self.alpha)

    def _modify(
        self,
        verts: np.ndarray,
        faces: np.ndarray,
        layout: _BinLayout,
        bits: np.ndarray,
        active: np.ndarray,
    ) -> np.ndarray:
        """Move the ``active`` bins' vertices radially with Cho's power map to their targets."""
        editable = layout.editable
        k = _solve_power(
            layout.x, layout.bin_id, editable, layout.counts, self._targets(bits), active,
            self.method, self.bisection_steps,
        )  # (L,)
        move = editable & active[np.maximum(layout.bin_id, 0)]  # (N,)
        x_new = layout.x.copy()
        mapped = _power_map(layout.x[move], k[layout.bin_id[move]], self.method)
        x_new[move] = np.clip(mapped, _EDGE_EPS, 1 - _EDGE_EPS)
        return _place_radially(verts, layout, x_new, move)

    def _embed(self, verts: np.ndarray, faces: np.ndarray, bits: np.ndarray) -> np.ndarray:
        self._check_size(verts)
        verts_w = verts
        # Moving vertices shifts the vertex mean, hence every norm and possibly which vertices
        # define the edges. _recentre cancels the shift (radially, keeping each bin's statistic);
        # the loop re-checks every bin about the watermarked mesh's own centre, as blind extraction
        # will, and repairs what lost its margin. Normally the first pass is the only one.
        for it in range(self.max_passes + 1):
            layout = self._layout(verts_w, verts_w.mean(axis=0))
            if it == 0:
                self._warn_on_empty(layout.counts)
            active = self._needs_change(layout, bits)  # (L,)
            if not active.any() or it == self.max_passes:
                break
            verts_w = self._modify(verts_w, faces, layout, bits, active)  # (N, 3)
            verts_w = _recentre(verts_w, self._layout(verts_w, layout.center), self.method)
        if active.any():
            logger.warning(
                "%s: %d bins still below margin after %d passes: %s",
                self.name, int(active.sum()), self.max_passes, np.flatnonzero(active).tolist(),
            )
        self._warn_on_mismatch(verts_w, faces, bits, layout.counts > 0)
        return verts_w.copy() if verts_w is verts else verts_w

    def _warn_on_empty(self, counts: np.ndarray) -> None:
        empty = np.flatnonzero(counts == 0)
        if empty.size:
            logger.warning(
                "%s: %d of %d bins are empty, their bits cannot be embedded: %s",
                self.name, empty.size, self.num_bits, empty.tolist(),
            )

    def _warn_on_mismatch(
        self, verts_w: np.ndarray, faces: np.ndarray, bits: np.ndarray, usable: np.ndarray
    ) -> None:
        got = self._extract(verts_w, faces) > 0
        bad = np.flatnonzero(usable & (got != bits.astype(bool)))
        if bad.size:
            logger.warning(
                "%s: %d bits do not read back after embedding: %s",
                self.name, bad.size, bad.tolist(),
            )

    def _extract(self, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
        self._check_size(verts)
        layout = self._layout(verts, verts.mean(axis=0))
        stat = _bin_statistic(layout.x, layout.bin_id, layout.counts, self.method)  # (L,)
        return np.nan_to_num(stat - self.neutral, nan=0.0)


def _recentre(verts_w: np.ndarray, layout: _BinLayout, method: str) -> np.ndarray:
    """Nudge vertices along their rays so that the vertex mean is ``layout.center`` again.

    The vertices were moved within their bins about the centre, which shifted the mean by ``s``;
    ``layout`` is ``verts_w``'s layout about the old centre (the same bins as before the move).
    Radial changes ``d_i`` of the movable vertices with ``sum_i d_i u_i = -N s`` cancel it exactly;
    each bin's statistic is kept by ``sum_{i in b} d_i = 0`` (Method I, exact) or
    ``sum_{i in b} (2 x_i - 1) d_i = 0`` (Method II, to first order). The least-norm solution is
    weighted by the distance to the bin edges (``min(x, 1 - x)`` times the bin width), so vertices
    near an edge hardly move; the edge-defining vertices are in no bin and do not move at all.
    """
    center = layout.center
    shift = verts_w.mean(axis=0) - center  # (3,)
    if not np.any(shift):
        return verts_w
    idx = np.flatnonzero(layout.editable)  # (n,)
    bins, x, unit = layout.bin_id[idx], layout.x[idx], layout.unit[idx]
    width = layout.widths[bins]  # (n,)
    used, row = np.unique(bins, return_inverse=True)
    constraints = np.zeros((3 + used.size, idx.size))  # (3 + B, n)
    constraints[:3] = unit.T
    constraints[3 + row, np.arange(idx.size)] = 1.0 if method == "mean" else 2.0 * x - 1.0
    rhs = np.concatenate([-verts_w.shape[0] * shift, np.zeros(used.size)])
    weight = np.minimum(x, 1.0 - x) * width  # (n,)
    gram = (constraints * weight) @ constraints.T  # (3 + B, 3 + B)
    multipliers = np.linalg.lstsq(gram, rhs, rcond=None)[0]
    d_rho = weight * (constraints.T @ multipliers)  # (n,)
    x_new = layout.x.copy()
    x_new[idx] = np.clip(x + d_rho / width, _EDGE_EPS, 1.0 - _EDGE_EPS)
    move = np.zeros(verts_w.shape[0], dtype=bool)
    move[idx] = True
    return _place_radially(verts_w, layout, x_new, move)


def _place_radially(
    verts: np.ndarray, layout: _BinLayout, x_new: np.ndarray, move: np.ndarray
) -> np.ndarray:
    """Put the ``move`` vertices at bin position ``x_new`` along their rays from the centre."""
    b = layout.bin_id[move]  # (M,)
    rho_new = layout.edges[b] + x_new[move] * layout.widths[b]  # (M,)
    verts_w = verts.copy()
    verts_w[move] = layout.center + layout.unit[move] * rho_new[:, None]
    return verts_w
