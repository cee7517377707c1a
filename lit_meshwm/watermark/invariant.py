r"""A pose-invariant, keyed spectral channel: QIM of Laplacian coefficients in the spectrum's own frame.

The connectivity's spectral channel (:mod:`lit_meshwm.watermark.spectral`) reads through noise, quantisation and
smoothing, but its coefficients turn with the mesh: any rotation beyond a few degrees loses it. Here the
same kind of coefficients are expressed in a frame the mesh's own spectrum defines, which turns with it:

- **basis**: the smallest eigenpairs ``(mu_k, u_k)`` of the combinatorial Laplacian ``D - A`` of the
  merged mesh (connectivity only); each ``u_k``'s sign is fixed by its skewness ``sum_i u_ik^3``
  (the solver's sign is arbitrary; vertex order does not change the skewness);
- **coefficients**: ``C = U^T (X - mean X)`` ``(K, 3)``; a rotation ``R`` and a scale ``s`` give
  ``s C R^T``, a translation nothing;
- **frame**: the SVD of the reference band ``C[1:r] = P S W^T`` (the smoothest eigenvectors, the
  shape's coarse layout, which the carriers leave alone); ``W`` turns with the mesh (``W -> R W``) once
  the columns' signs are fixed by the skewness of ``P``'s columns, so ``C W`` is invariant. A spectrum
  whose reference singular values are nearly equal (a sphere-like layout) has no stable frame: the
  channel declines;
- **scale**: ``S = ||C[:r]||``;
- **bits**: ``M = repeat * L`` coefficients of ``C W / S``, drawn by the key from a pool of ``pool``
  (x, y, z of the next eigenvectors whose eigenvalue is apart from its neighbours and whose skewness
  fixes its sign; two keys share ``M / pool`` of them), each carry one bit, by
  dithered QIM with step ``d = beta sqrt(12 / M)``: the bit ``b`` of coefficient ``m`` sits on the
  lattice ``d (j + dither_m + b / 2)``. The key draws which bit each coefficient carries (every bit
  ``repeat`` times) and the dithers: without it the lattice is unknown, the raw read is chance and the
  presence statistic is ``N(0, 1)``;
- **amplitude**: the QIM error is uniform, so the vertex RMS of the mark is ``beta S / sqrt(N)``;
  ``beta = base 2^(j / 4)`` is chosen per mesh at embedding, the largest that fits the distortion
  budget, and the reader tries every ``j`` of the grid;
- **placement along the surface**: the reader sees only ``U^T D`` of a displacement ``D (N, 3)``, so
  every ``D`` with the same ``K x 3`` coefficients writes the same mark. The embedder can write the one
  that costs least, ``sum_i t_i^T Q_i t_i`` for vertex ``i`` moving by ``t_i``, subject to ``U^T D = G``:
  ``D_i = M_i (U lambda)_i`` with ``M_i = Q_i^-1`` and the ``3K x 3K`` system ``U^T M U lambda = G``.
  Summed over the faces ``f`` at ``i``, with ``s_if = A_f |grad phi_i|^2`` (``phi_i`` the hat function
  of ``i`` on ``f``; ``|opposite edge|^2 / 4 A_f``, large on slivers)::

      Q_i = sum_f  (A_f / 3 a + turn s_if) n_f n_f^T  +  along s_if I          (a: the mean vertex area)

  The first term is ``i``'s share of the squared normal motion (the MRMS the benchmark measures), the
  second the turning of ``f``'s normal (only ``t``'s component along ``n_f`` turns it), the third
  keeps the motion within the surface smaller than the faces (a face folds when a vertex crosses its
  opposite edge). So flat faces stay flat, a sharp edge's vertices slide along it, and the surface
  moves by less: on the real meshes of ``../shared/meshes`` the same coefficients cost 1.3-1.7x (the
  810-v SMPL hand) to 2.0-4.6x (the armadillo) less MRMS, for the two ``placements``. A mesh of thin
  limbs full of small faces (the SMPL body) turns more normals that way: the embedder tries the
  carriers' own displacement and each placement and keeps the one that fits the largest step.

Reading is blind but keyed: ``u_m = v_m / d - dither_m``, coefficient logit ``-amplitude cos(2 pi u_m)``
summed per bit, presence ``z = sum_m cos(4 pi u_m) / sqrt(M / 2)`` (the bits do not change it). The
reader also undoes Laplacian smoothing: ``n`` iterations of ``x <- x - lambda L_rw x`` act on the
coefficients, to first order, as the ``K x K`` matrix ``T^n``, ``T = U^T (I - lambda D^-1 (D - A)) U``
(what leaks in from the eigenvectors beyond ``K`` is ignored), so ``T^-n C`` is read for each ``n`` of a
grid. The ``(j, n)`` of largest ``z`` wins; its
p-value is Bernstein's bound for a sum of ``M`` terms in ``[-1, 1]`` of variance ``1/2``, times the
number of ``(j, n)`` tried (a family-wise bound).

Like every spectral channel it needs the embedding's connectivity: simplification, subdivision,
remeshing and cropping take it away (the coordinate lattice reads most of those). Its cost is one sparse
eigensolve of 110 eigenpairs: exact up to ``spectral.COARSE_ABOVE`` vertices (0.06 s at 810 on one
core), above it on a coarse space of the connectivity's own clusters (``laplacian_basis(coarse=True)``:
0.7-0.8 s on the real 50k-vertex skull instead of 7.2 s), so the smoothing model ``T`` comes with the basis (``walk``);
meshes of more than ``MAX_VERTICES`` merged vertices get none (the lattice alone).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from lit_meshwm.geometry.cache import ConnectivityCache
from lit_meshwm.geometry.mesh import cross3, face_corners
from lit_meshwm.watermark.budget import Budget, DistortionMeter
from lit_meshwm.watermark.messages import Key, key_seed
from lit_meshwm.watermark.spectral import laplacian_basis

__all__ = ["InvariantChannel", "InvariantRead"]

SMOOTHING_ITERATIONS = (0, 1, 2, 3, 5, 7, 10, 14, 20, 30, 40, 50)  # hypotheses of the reader (lambda 0.1)
SMOOTHING_LAMBDA = 0.1
SEARCH_ABOVE = 2  # steps above the estimate the embedder also tries
UNFOLD_WITHIN = 1.05  # a step whose MRMS is above this times the budget is not unfolded: putting the corners of
# the few faces it folds back cannot bring it in (it moved the MRMS by under 0.05 % on the bench's 100k mesh)
MAX_VERTICES = 100_000  # the channel's placements and step search grow with N: above this, no channel
_LAYOUTS = ConnectivityCache(4)  # the last few connectivities' layouts


@dataclass(frozen=True)
class InvariantRead:
    """What :meth:`InvariantChannel.read` found: bit ``logits (L,)``, presence ``coherence`` (``z``), its
    family-wise ``pvalue``, the step index ``j`` and the smoothing iterations ``n`` undone."""

    logits: np.ndarray
    coherence: float
    pvalue: float
    step: int
    smoothing: int


@dataclass
class _Layout:
    vectors: np.ndarray  # (N, K) sign-fixed eigenvectors
    ref: int  # reference band [0, ref)
    carriers: np.ndarray  # (C,) eigenvector indices
    signed: np.ndarray  # (K,) bool: the eigenvector's sign is fixed by its skewness
    smoothing: np.ndarray  # (K, K): one smoothing iteration in this basis, U^T (I - lambda L_rw) U


_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))  # the entries of a symmetric 3 x 3 matrix
_ROWS = 2048  # vertices per chunk of the placement system's products (the temporaries stay in cache)
PLACEMENT_TOLERANCE = 1e-5  # relative miss of U^T D = G above which a placement corrects each call


def surface_placements(vectors: np.ndarray, x: np.ndarray, faces: np.ndarray, weights
                       ) -> list[Callable[[np.ndarray], np.ndarray]]:
    """For each ``(along, turn)`` of ``weights``, ``G (K, 3) -> D (N, 3)``: the displacement of least
    cost whose coefficients on ``vectors (N, K)`` (orthonormal columns) are ``G`` (module docstring: the
    cost of vertex ``i`` moving by ``t`` is ``t^T Q_i t``). One ``3K x 3K`` factorisation each, its
    products in float32 (half the time of float64); each call is a solve and two products (and, when
    the float32 system misses ``U^T D = G`` by more than ``PLACEMENT_TOLERANCE`` of ``G``, the exact
    correction along ``vectors``)."""
    n, k = vectors.shape
    corners = face_corners(x, faces)  # (3, 3, F)
    ft = np.asarray(faces, dtype=np.int64).T  # (3, F)
    normals, norm = cross3(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area = norm / 2.0
    normals /= np.maximum(norm, 1e-300)
    mean_area = max(float(area.sum()) / max(n, 1), 1e-300)
    # A_f |grad phi_i|^2 = |opposite edge|^2 / (4 A_f) per corner: 0.58 on an equilateral face, large on a sliver
    opposite = corners[:, [1, 2, 0]] - corners[:, [2, 0, 1]]  # (3, 3 corners, F)
    stiff = np.minimum((opposite**2).sum(0) / np.maximum(4.0 * area, 1e-300), 1e6).ravel()  # (3F,) corner-major
    at = ft.ravel()
    across = [np.tile(normals[a] * normals[b], 3) for a, b in _PAIRS]  # (3F,) n_f n_f^T entries at each corner
    on_sides = np.bincount(at, stiff, minlength=n)
    u32 = vectors.astype(np.float32)
    places = []
    for along, turn in weights:
        w = np.tile(area / (3.0 * mean_area), 3) + float(turn) * stiff  # (3F,)
        q = np.stack([np.bincount(at, w * across[i], minlength=n) + (float(along) * on_sides if a == b else 0.0)
                      for i, (a, b) in enumerate(_PAIRS)])  # (6, N) the entries of Q_i
        places.append(_placement(vectors, u32, _inverse(q)))
    return places


def _inverse(q: np.ndarray) -> np.ndarray:
    """The entries ``(6, N)`` (``_PAIRS``) of the inverses of symmetric positive definite 3 x 3 matrices
    given by theirs; a vertex in no face (a zero matrix) gets the identity (cost ``|t|^2``)."""
    a, b, c, d, e, f = q
    lone = (a + d + f) == 0
    a, d, f = a + lone, d + lone, f + lone
    cof = np.stack([d * f - e * e, c * e - b * f, b * e - c * d, a * f - c * c, b * c - a * e, a * d - b * b])
    return cof / (a * cof[0] + b * cof[1] + c * cof[2])


def _placement(vectors: np.ndarray, u32: np.ndarray, m: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """One placement of :func:`surface_placements` from the entries ``m (6, N)`` of its ``Q_i^-1``."""
    import scipy.linalg as sla

    n, k = vectors.shape
    weights = np.ascontiguousarray(m.T, dtype=np.float32)  # (N, 6)
    blocks = np.zeros((k, 6 * k))
    scaled = np.empty((_ROWS, 6, k), dtype=np.float32)
    chunk = np.empty((k, 6 * k), dtype=np.float32)
    for s in range(0, n, _ROWS):  # U^T diag(m_ab) U for the six entries, in one product per chunk
        part = u32[s:s + _ROWS]
        rows = len(part)
        np.multiply(weights[s:s + _ROWS, :, None], part[:, None, :], out=scaled[:rows])
        np.matmul(part.T, scaled[:rows].reshape(rows, 6 * k), out=chunk)
        blocks += chunk  # (summed in float64)
    system = np.empty((k, 3, k, 3))
    for i, (a, b) in enumerate(_PAIRS):
        block = blocks[:, i * k:(i + 1) * k]
        system[:, a, :, b] = block
        system[:, b, :, a] = block.T
    factor = sla.cho_factor(system.reshape(3 * k, 3 * k))
    full = [[0, 1, 2], [1, 3, 4], [2, 4, 5]]  # the entry of _PAIRS at (a, b)

    def solve(g: np.ndarray) -> np.ndarray:
        y = vectors @ sla.cho_solve(factor, g.reshape(-1)).reshape(k, 3)  # (N, 3)
        return np.stack([sum(m[full[a][b]] * y[:, b] for b in range(3)) for a in range(3)], axis=1)

    # The float32 system misses U^T D = G by 1e-7 - 3e-6 of G on the real meshes and the bench's (far
    # below the QIM step); an ill-conditioned one (slivers) may miss more: then every call is corrected
    # along U, exactly, for two more passes over U.
    probe = np.random.default_rng(0).standard_normal((k, 3))
    corrected = bool(np.abs(vectors.T @ solve(probe) - probe).max() > PLACEMENT_TOLERANCE * np.abs(probe).max())

    def place(coefficients: np.ndarray) -> np.ndarray:
        g = np.asarray(coefficients, dtype=np.float64)
        out = solve(g)
        return out + vectors @ (g - vectors.T @ out) if corrected else out

    return place


def _cube_sums(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_i u_ik^3, sum_i |u_ik|^3)`` per column of ``u (N, K)``, a chunk of rows at a time (a whole
    ``(N, K)`` temporary is a pass over memory and its page faults: 0.12 -> 0.02 s at 100k vertices)."""
    n, k = u.shape
    skew, size = np.zeros(k), np.zeros(k)
    buf = np.empty((min(n, _ROWS), k))
    for s in range(0, n, _ROWS):
        part = u[s:s + _ROWS]
        cubes = buf[:len(part)]
        np.multiply(part, part, out=cubes)
        cubes *= part  # (u**3 would call pow: ten times slower)
        skew += cubes.sum(0)
        size += np.abs(cubes, out=cubes).sum(0)
    return skew, size


def bernstein_pvalue(z: float, m: int) -> float:
    """Upper bound of ``P(sum of m i.i.d. terms in [-1, 1], mean 0, variance 1/2 >= z sqrt(m / 2))``."""
    t = float(z) * math.sqrt(m / 2.0)
    if t <= 0:
        return 1.0
    return float(math.exp(-t * t / (2.0 * (m / 2.0 + t / 3.0))))


@dataclass(frozen=True)
class InvariantChannel:
    """The pose-invariant keyed spectral channel (see the module docstring).

    Args:
        num_bits: ``L``.
        repeat: Coefficients per bit (``M = repeat L``).
        num_ref: Reference eigenvectors (the first is the constant one).
        spares: Eigenpairs computed beyond the reference band and the carriers, for the ones skipped.
        base: ``beta`` at ``j = 0`` (vertex RMS in units of ``S / sqrt(N)``).
        steps: Range ``(lo, hi)`` of ``j`` (4 per octave) the embedder may choose and the reader tries.
        gap: Relative eigenvalue gap (of the largest computed) below which neighbours count as degenerate.
        min_skew: Smallest ``|sum u^3| / sum |u|^3`` that fixes an eigenvector's sign.
        min_frame_gap: Smallest relative gap of the reference singular values (a stable frame).
        amplitude: Logit of a coefficient read exactly on its lattice point.
        pool: The key picks its ``M`` coefficients from the first ``pool`` (at most ``M``: all of them):
            two keys share only ``M / pool`` of their carriers, so a second mark re-quantises only that
            part of the first (measured: the first mark is still detected with its key and message).
        placements: ``(along, turn)`` weights of the placements along the surface the embedder tries
            besides the carriers' own displacement (module docstring; ``()``: none); it keeps the one
            that fits the largest step.
    """

    num_bits: int = 64
    repeat: int = 2
    num_ref: int = 8
    spares: int = 16
    base: float = 2e-3
    steps: tuple = (-12, 12)
    gap: float = 1e-5
    min_skew: float = 1e-3
    min_frame_gap: float = 0.02
    amplitude: float = 3.0
    pool: int = 256
    placements: tuple = ((0.1, 0.3), (0.02, 2.0))

    @property
    def num_coefficients(self) -> int:
        return int(self.repeat) * int(self.num_bits)

    @property
    def pool_size(self) -> int:
        """Coefficients the key chooses its ``M`` from (``pool``, at least ``M``)."""
        return max(int(self.pool), self.num_coefficients)

    @property
    def num_carriers(self) -> int:
        return -(-self.pool_size // 3)

    @property
    def num_tries(self) -> int:
        """``(j, n)`` pairs the reader tries (the family-wise factor of its p-value)."""
        return (int(self.steps[1]) - int(self.steps[0]) + 1) * len(SMOOTHING_ITERATIONS)

    def beta(self, j: int) -> float:
        return float(self.base) * 2.0 ** (int(j) / 4.0)

    # ---- basis and frame ---------------------------------------------------------------------

    def layout(self, faces: np.ndarray, num_vertices: int) -> Optional[_Layout]:
        """The sign-fixed basis, reference band and carriers of a connectivity, or ``None`` (too few
        usable eigenvectors: a tiny or very symmetric mesh). A mirror-symmetric connectivity has
        antisymmetric eigenvectors of skewness 0, which cannot carry: more spares are computed (twice at
        most) to find enough of the others. The layout depends on the connectivity alone (not on the
        positions or the key), so the last few are cached: an embedding's read-back, and every key or
        attack that keeps the faces, reuse the eigensolve."""
        if num_vertices > MAX_VERTICES:
            return None
        params = (self.num_ref, self.num_carriers, self.spares, self.gap, self.min_skew)
        return _LAYOUTS.get(faces, num_vertices, params, lambda: self._search_layout(faces, num_vertices))

    def _search_layout(self, faces: np.ndarray, num_vertices: int) -> Optional[_Layout]:
        sizes = [int(self.num_ref) + self.num_carriers + s
                 for s in (self.spares, self.spares + self.num_carriers // 2, 3 * self.spares + self.num_carriers)]
        ref = int(self.num_ref)
        i = 0
        while i < len(sizes):
            k = sizes[i]
            lay, lone, usable = self._layout(faces, num_vertices, k)
            if lay is not None:
                return lay
            if lone * sizes[-1] / k < self.num_carriers:
                # Too few simple eigenvalues even at the largest size (a regular grid's spectrum is all
                # pairs): more spares only help a mirror symmetry, whose simple eigenvectors lack sign.
                return None
            # the next size at which as many usable eigenvectors per computed one would be enough (the
            # SMPL body: 110 -> 228 directly)
            i = next((j for j in range(i + 1, len(sizes))
                      if usable * (sizes[j] - ref) >= self.num_carriers * (k - ref)), len(sizes) - 1)
            if sizes[i] <= k:
                return None
        return None

    def _layout(self, faces: np.ndarray, num_vertices: int, k: int) -> tuple[Optional[_Layout], int, int]:
        """The layout of the ``k`` lowest eigenvectors, or ``None``; how many of them beyond the reference
        band are simple, and how many of those can carry (their sign fixed too)."""
        if num_vertices < k + 2:
            return None, 0, 0
        basis = laplacian_basis(faces, num_vertices, k, coarse=True)
        u, w = basis.vectors, basis.eigvals
        skew, size = _cube_sums(u)
        signed = np.abs(skew) >= float(self.min_skew) * size
        sign = np.where(skew < 0, -1.0, 1.0)
        u *= sign[None, :]  # (the basis is this layout's own)
        tol = float(self.gap) * max(float(w[-1]), 1e-12)
        apart = np.diff(w) > tol
        lone = np.zeros(len(w), dtype=bool)
        lone[1:-1] = apart[:-1] & apart[1:]
        ref = int(self.num_ref)
        carriers = np.flatnonzero(lone[ref:] & signed[ref:]) + ref
        if len(carriers) < self.num_carriers:
            return None, int(lone[ref:].sum()), len(carriers)
        walk = sign[:, None] * basis.walk * sign[None, :]  # U^T D^-1 (D - A) U in the signs of u
        step = np.eye(len(w)) - SMOOTHING_LAMBDA * walk  # U^T (I - lambda D^-1 (D - A)) U
        return _Layout(u, ref, carriers[: self.num_carriers], signed, step), int(lone[ref:].sum()), len(carriers)

    def _frame(self, c: np.ndarray, lay: _Layout, strict: bool) -> Optional[tuple[np.ndarray, float]]:
        """``(W (3, 3), S)`` of coefficients ``c (K, 3)``, or ``None`` without a stable frame. The
        columns' signs come from the reference rows whose own sign is fixed (``W`` itself does not
        depend on the rows' signs)."""
        ref = lay.ref
        p, sv, wt = np.linalg.svd(c[1:ref], full_matrices=False)  # (r-1, 3), (3,), (3, 3)
        if not sv[0] > 0:
            return None
        gaps = -np.diff(sv) / sv[0]
        if strict and (gaps.min() < float(self.min_frame_gap)):
            return None
        sign = np.where((p[lay.signed[1:ref]] ** 3).sum(0) < 0, -1.0, 1.0)  # (3,)
        return wt.T * sign[None, :], float(np.sqrt((c[:ref] ** 2).sum()))

    def _keyed(self, key: Key) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(bit of each coefficient (M,), dither (M,), which pool coefficients (M,))`` from the key."""
        rng = np.random.default_rng(key_seed(key, "invariant-spectral"))
        bit_of = rng.permutation(self.num_coefficients) % int(self.num_bits)
        dither = rng.random(self.num_coefficients)
        m, pool = self.num_coefficients, self.pool_size
        which = np.arange(m) if pool == m else np.sort(rng.permutation(pool)[:m])
        return bit_of, dither, which

    def _canonical(self, lay: _Layout, c: np.ndarray, strict: bool):
        """``(v (pool,), W, S)`` of coefficients ``c (K, 3)``, or ``None`` without a frame."""
        frame = self._frame(c, lay, strict)
        if frame is None:
            return None
        w, s = frame
        if not s > 0:
            return None
        v = (c[lay.carriers] @ w).reshape(-1)[: self.pool_size] / s  # (pool,)
        return v, w, s

    # ---- embed and read ------------------------------------------------------------------------

    def displacement(self, lay: _Layout, x: np.ndarray, bits: np.ndarray, key: Key, j: int,
                     place: Optional[Callable[[np.ndarray], np.ndarray]] = None, parts=None) -> Optional[np.ndarray]:
        """The displacement ``(N, 3)`` that writes ``bits (L,)`` into ``x (N, 3)`` at step ``j``: the
        carriers' own, or ``place`` of its coefficients ``(K, 3)`` (:func:`surface_placements`).
        ``parts``: ``x``'s :meth:`_canonical` (strict), if known."""
        parts = self._canonical(lay, lay.vectors.T @ (x - x.mean(0)), strict=True) if parts is None else parts
        if parts is None:
            return None
        v, w, s = parts
        bit_of, dither, which = self._keyed(key)
        v = v[which]  # (M,) the key's coefficients
        d = self.beta(j) * math.sqrt(12.0 / self.num_coefficients)
        offset = dither + np.asarray(bits, dtype=np.float64)[bit_of] / 2.0  # (M,)
        q = d * (np.round(v / d - offset) + offset)
        delta = np.zeros(len(lay.carriers) * 3)
        delta[which] = (q - v) * s
        coefficients = np.zeros((lay.vectors.shape[1], 3))
        coefficients[lay.carriers] = delta.reshape(-1, 3) @ w.T  # back to the mesh's axes
        return lay.vectors @ coefficients if place is None else place(coefficients)

    def embed(self, x: np.ndarray, faces: np.ndarray, bits: np.ndarray, key: Key, budget: Budget,
              diag: Optional[float] = None) -> Optional[tuple[np.ndarray, int]]:
        """``(displacement (N, 3), j)``: the largest step of the grid whose mark fits ``budget``
        (:meth:`~lit_meshwm.watermark.budget.Budget.admits`: its MRMS, its normal-change limits, no face
        folded), over the carriers' own displacement and each of ``placements``; ``None`` when the mesh
        has no layout or frame, or even the smallest step does not fit."""
        fit = self.embedder(x, faces, diag)
        return None if fit is None else fit(bits, key, budget)

    def embedder(self, x: np.ndarray, faces: np.ndarray, diag: Optional[float] = None,
                 meter: Optional[DistortionMeter] = None
                 ) -> Optional[Callable[[np.ndarray, Key, Budget], Optional[tuple[np.ndarray, int]]]]:
        """:meth:`embed` as ``fit(bits, key, budget)``, with what depends on the mesh alone (the layout,
        the frame check, the distortion meter and the placements' factorisations) done once: the
        pipeline tries smaller budgets with it when the lattice's share does not fit. ``None``: the mesh
        has no layout or frame. ``meter``: the caller's :class:`DistortionMeter` of ``x`` (default: a new one)."""
        x = np.asarray(x, dtype=np.float64)
        lay = self.layout(faces, len(x))
        if lay is None:
            return None
        parts = self._canonical(lay, lay.vectors.T @ (x - x.mean(0)), strict=True)
        if parts is None:
            return None  # no stable frame
        meter = DistortionMeter(x, faces, diag) if meter is None else meter
        places = [None, *surface_placements(lay.vectors, x, faces, self.placements)]
        memo: dict = {}  # (bits, key) -> per placement, its marks measured so far: a smaller budget's retry
        # (the pipeline's, when the lattice's share does not fit) reuses them, as a step's mark does not depend on it

        def fit(bits: np.ndarray, key: Key, budget: Budget) -> Optional[tuple[np.ndarray, int]]:
            seen = memo.setdefault((np.asarray(bits).tobytes(), key), [{} for _ in places])
            best: Optional[tuple[np.ndarray, int]] = None
            for place, marks in zip(places, seen):
                found = self._largest_step(lay, x, parts, bits, key, budget, meter, place,
                                           None if best is None else best[1] + 1, marks)
                best = found or best
            return best

        return fit

    def _largest_step(self, lay: _Layout, x: np.ndarray, parts, bits: np.ndarray, key: Key, budget: Budget,
                      meter: DistortionMeter, place: Optional[Callable[[np.ndarray], np.ndarray]],
                      floor: Optional[int], marks: Optional[dict] = None) -> Optional[tuple[np.ndarray, int]]:
        """The largest ``j >= floor`` (default: the grid's lowest) whose mark, placed by ``place``, fits.
        ``marks``: the steps' displacements and distortions measured before for these bits and key (updated)."""
        marks = {} if marks is None else marks
        assert budget.mrms is not None  # an invisible-channel budget
        unfold_within = UNFOLD_WITHIN * float(budget.mrms)

        def measured(j: int) -> tuple[np.ndarray, dict]:
            disp = self.displacement(lay, x, bits, key, j, place, parts)
            assert disp is not None  # the frame was found, and does not depend on the step
            return disp, meter(x + disp)

        def mark(j: int) -> tuple[np.ndarray, dict]:
            if j not in marks:
                disp, m = marks["probe"] if j == 0 else measured(j)
                marks[j] = disp, m, bool(m["flipped"])  # (the faces it folds not put back yet)
            disp, m, folds = marks[j]
            if folds and m["mrms_diag"] <= unfold_within:
                # a sliver turned over: its corners stay put (a few vertices' share of the coefficients is far
                # below the QIM step); not when the MRMS is over the budget anyway
                disp = meter.unfold(x + disp, x) - x
                m = meter(x + disp)
                marks[j] = disp, m, False
            return disp, m

        lo, hi = int(self.steps[0]), int(self.steps[1])
        lo = lo if floor is None else max(lo, int(floor))
        if "probe" not in marks:  # step 0 as is: its distortion estimates the largest step that fits
            marks["probe"] = measured(0)
        m = marks["probe"][1]
        room = min(float(budget.mrms) / max(m["mrms_diag"], 1e-300),
                   float(budget.max_normal_deg) / max(m["ndev_p99"], 1e-300),
                   float(budget.max_mean_normal_deg) / max(m["ndev_mean"], 1e-300))
        start = min(hi, int(math.floor(4.0 * math.log2(room))) + SEARCH_ABOVE)
        for j in range(start, lo - 1, -1):  # the QIM error is random: the distortion is not monotone in j
            disp, m = mark(j)
            if budget.admits(m):
                return disp, j
        return None

    def read(self, x: np.ndarray, faces: np.ndarray, key: Key) -> Optional[InvariantRead]:
        """The most coherent read over the step and smoothing grids, or ``None`` without a layout."""
        x = np.asarray(x, dtype=np.float64)
        lay = self.layout(faces, len(x))
        if lay is None:
            return None
        bit_of, dither, which = self._keyed(key)
        m = self.num_coefficients
        best = None
        c = lay.vectors.T @ (x - x.mean(0))  # (K, 3) as read
        undo = np.linalg.inv(lay.smoothing)
        done = 0
        for n in SMOOTHING_ITERATIONS:
            for _ in range(n - done):  # the coefficients before n smoothing iterations
                c = undo @ c
            done = n
            parts = self._canonical(lay, c, strict=False)
            if parts is None:
                continue
            v = parts[0][which]
            for j in range(int(self.steps[0]), int(self.steps[1]) + 1):
                d = self.beta(j) * math.sqrt(12.0 / m)
                u = 2.0 * np.pi * (v / d - dither)
                z = float(np.cos(2.0 * u).sum() / math.sqrt(m / 2.0))
                if best is None or z > best[0]:
                    best = (z, u, j, n)
        if best is None:
            return None
        z, u, j, n = best
        logits = np.bincount(bit_of, -float(self.amplitude) * np.cos(u), minlength=int(self.num_bits))
        pvalue = min(1.0, bernstein_pvalue(z, m) * self.num_tries)
        return InvariantRead(logits, z, pvalue, j, n)
