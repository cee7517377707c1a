"""Laplacian: the spectral-coefficient triplet watermark of Cayre et al. (2003).

Cayre, Rondao-Alface, Schmitt, Macq, Maitre, "Application of spectral decomposition to compression
and watermarking of 3D triangle mesh geometry", Signal Processing: Image Communication 18(4), 2003.
The mesh is cut into patches of about 500 vertices; in each, the x, y, z coordinates are projected
on the eigenvectors of the patch's combinatorial Laplacian, and every used frequency carries one
(repeated, scrambled) bit in the relative position of the middle value of its coefficient triplet.
Smoke-run: see ``tests/baselines/test_laplacian.py``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph
import scipy.sparse.linalg

from lit_meshwm.baselines.base import BaselineInputError, ClassicalWatermarker, _adjacency
from lit_meshwm.geometry.cache import ConnectivityCache

logger = logging.getLogger(__name__)

__all__ = ["LaplacianWatermarker"]

_DENSE_FIEDLER_MAX = 64  # subgraphs up to this size get a dense Fiedler vector, larger ones ARPACK
_NULL_EIGENVALUE = 1e-8  # eigenvalues below this are translation (piecewise-constant) modes
_SLACK = 0.05  # a coefficient is moved only when its margin is below (1 - _SLACK) of the target
_DEGENERATE_SPREAD = 1e-12  # triplets with Cmax - Cmin below this (relative) carry nothing
_PCA_MIN_GAP = 0.05  # warn below this relative gap between principal variances
_PCA_MIN_SKEW = 0.02  # warn below this normalised third moment along an axis
_CACHE_SIZE = 8  # spectral bases kept (shared by all instances), keyed by the connectivity
_CACHE_MAX_VERTS = 20_000  # larger meshes are not cached (their bases are big)


@dataclass
class _PatchBasis:
    """Spectral basis of one patch for the used frequencies.

    ``eigvecs`` are the orthonormal eigenvectors ``U`` of ``D^{-1/2} (D - A) D^{-1/2}``; the
    eigenvectors of ``I - D^{-1} A`` are ``V = D^{-1/2} U`` (D-orthonormal), so the coefficients
    are ``c = V^T D x = U^T D^{1/2} x`` and a change ``dc`` moves the vertices by ``D^{-1/2} U dc``.

    Shapes: ``verts (n,)`` global vertex indices, ``eigvecs (n, K)``, ``sqrt_deg (n,)``,
    ``frequencies (K,)`` eigenvalue ranks within the patch.
    """

    verts: np.ndarray
    eigvecs: np.ndarray
    sqrt_deg: np.ndarray
    frequencies: np.ndarray

    def coefficients(self, xyz: np.ndarray) -> np.ndarray:
        """``(K, 3)`` spectral coefficients of the patch's coordinates ``xyz (N, 3)``."""
        return self.eigvecs.T @ (self.sqrt_deg[:, None] * xyz[self.verts])

    def displacement(self, delta_coeffs: np.ndarray) -> np.ndarray:
        """``(n, 3)`` vertex displacement of a coefficient change ``(K, 3)``."""
        return (self.eigvecs @ delta_coeffs) / self.sqrt_deg[:, None]


_BASES_CACHE = ConnectivityCache(_CACHE_SIZE)


class LaplacianWatermarker(ClassicalWatermarker):
    r"""Cayre et al.'s spectral triplet watermark ("Laplacian"), blind given the connectivity.

    From Cayre, Rondao-Alface, Schmitt, Macq, Maitre, "Application of spectral decomposition to
    compression and watermarking of 3D triangle mesh geometry", Signal Processing: Image
    Communication 18(4), 2003.

    **Patches.** ``P = ceil(N / patch_size)`` patches by recursive spectral bisection of the mesh
    graph (split at the median of the Fiedler vector, in proportion to the patch counts). It uses
    the connectivity only, so it is the same before and after embedding, and it does not depend on
    the vertex order when the Fiedler eigenvalues are simple (generic irregular meshes; highly
    symmetric meshes such as an icosphere are handled consistently only in the same order).

    **Spectrum.** Per patch, the combinatorial Laplacian :math:`L = I - D^{-1}A` (1 on the
    diagonal, :math:`-1/d_i` for neighbours), solved as the symmetric
    :math:`D^{-1/2}(D - A)D^{-1/2}` with dense ``numpy.linalg.eigh`` (the patches are small);
    the eigenvectors :math:`V` are D-orthonormal and sign-fixed (positive third moment).
    Coefficients :math:`(P_k, Q_k, R_k) = V^\top D (x, y, z)`; the constant (translation) modes
    and the ``skip_low`` lowest frequencies are skipped, the next ``num_coeffs`` are used.

    **Triplet rule.** Sort into :math:`C_{min} \le C_{inter} \le C_{max}`; the relative position
    :math:`p = (C_{inter} - C_{min}) / (C_{max} - C_{min})` splits into four quarters reading
    0, 1, 0, 1 (bit 1 iff :math:`C_{inter}` is above the midpoint of its half of
    :math:`[C_{min}, C_{max}]`). Embedding moves :math:`C_{inter}` to the nearest point of a
    correct quarter at least ``strength / 8`` from its edges (``strength = 1``: the quarter centre);
    coefficients already there are left alone. Bits are scrambled with ``key`` (a permutation and
    an XOR mask) and repeated cyclically over all used coefficients; extraction votes.

    Invariant to translation and uniform scaling; to rotation only with ``pca_align`` (a canonical
    PCA frame, ill-defined for shapes with near-equal principal axes or symmetric ones);
    to vertex reordering on generic meshes (see above). Needs the original connectivity: any
    change of the faces (simplification, subdivision, cropping, remeshing) breaks it.

    Args:
        num_bits: message length ``L`` (default: ``64``).
        strength: margin of the triplet rule, ``(0, 1]`` (default: ``0.5``).
        patch_size: target number of vertices per patch (default: ``500``).
        skip_low: number of lowest non-constant frequencies left unchanged (default: ``4``).
        num_coeffs: number of used frequencies per patch (default: ``100``).
        key: secret seed of the bit scrambling (default: ``0``).
        pca_align: embed and extract in the mesh's PCA frame (default: ``False``).
        max_passes: embedding passes with ``pca_align``, the first plus repairs in the frame of the
            watermarked mesh (default: ``10``).
        cache_bases: keep the patches and eigenvectors of the last 8 connectivities (keyed by a
            hash of the faces and the patch settings, shared by all instances, meshes up to 20k
            vertices), so meshes sharing one template topology pay for them once
            (default: ``True``).

    Shapes:
        - verts ``(N, 3)``, faces ``(F, 3)``, bits ``(L,)`` -> ``(N, 3)``
        - extract: ``(L,)`` vote margins in ``[-1, 1]``
    """

    name = "laplacian"

    def __init__(
        self,
        num_bits: int = 64,
        strength: float = 0.5,
        patch_size: int = 500,
        skip_low: int = 4,
        num_coeffs: int = 100,
        key: int = 0,
        pca_align: bool = False,
        max_passes: int = 10,
        cache_bases: bool = True,
    ) -> None:
        super().__init__(num_bits)
        if not 0.0 < strength <= 1.0:
            raise BaselineInputError(f"strength: expected 0 < strength <= 1, got {strength}")
        if patch_size < 8:
            raise BaselineInputError(f"patch_size: expected >= 8, got {patch_size}")
        if skip_low < 0 or num_coeffs < 1 or max_passes < 1:
            raise BaselineInputError("skip_low must be >= 0, num_coeffs and max_passes >= 1")
        self.strength = float(strength)
        self.patch_size = int(patch_size)
        self.skip_low = int(skip_low)
        self.num_coeffs = int(num_coeffs)
        self.key = int(key)
        self.pca_align = bool(pca_align)
        self.max_passes = int(max_passes)
        self.cache_bases = bool(cache_bases)

    def _repr_args(self) -> dict[str, object]:
        return {
            "num_bits": self.num_bits, "strength": self.strength, "patch_size": self.patch_size,
            "skip_low": self.skip_low, "num_coeffs": self.num_coeffs, "pca_align": self.pca_align,
        }

    # ----------------------------------------------------------------------------------------
    # topology: patches, bases, slots
    # ----------------------------------------------------------------------------------------

    def _bases(self, faces: np.ndarray, num_verts: int) -> list[_PatchBasis]:
        """Patches and their spectral bases: a function of the connectivity only."""
        if not self.cache_bases or num_verts > _CACHE_MAX_VERTS:
            return self._compute_bases(faces, num_verts)
        params = (self.patch_size, self.skip_low, self.num_coeffs)
        return _BASES_CACHE.get(faces, num_verts, params, lambda: self._compute_bases(faces, num_verts))

    def _compute_bases(self, faces: np.ndarray, num_verts: int) -> list[_PatchBasis]:
        adj = _adjacency(faces, num_verts)
        num_parts = max(1, int(np.ceil(num_verts / self.patch_size)))
        labels = _spectral_partition(adj, num_parts)  # (N,)
        bases = []
        for p in range(num_parts):
            members = np.flatnonzero(labels == p)
            sub = adj[members][:, members]
            bases.append(_patch_basis(sub, members, self.skip_low, self.num_coeffs))
        num_slots = sum(b.frequencies.size for b in bases)
        if num_slots < self.num_bits:
            raise BaselineInputError(
                f"verts/faces: the mesh gives {num_slots} usable spectral coefficients, fewer than "
                f"num_bits={self.num_bits}; use a larger mesh or a larger num_coeffs"
            )
        return bases

    def _slots(self, num_slots: int) -> tuple[np.ndarray, np.ndarray]:
        """Keyed scrambling: the bit index ``(S,)`` and XOR mask ``(S,)`` of each coefficient."""
        rng = np.random.default_rng(self.key)
        perm = rng.permutation(self.num_bits)  # (L,)
        mask = rng.integers(0, 2, num_slots).astype(np.uint8)  # (S,)
        return perm[np.arange(num_slots) % self.num_bits], mask

    # ----------------------------------------------------------------------------------------
    # embedding / extraction
    # ----------------------------------------------------------------------------------------

    def _embed(self, verts: np.ndarray, faces: np.ndarray, bits: np.ndarray) -> np.ndarray:
        bases = self._bases(faces, verts.shape[0])
        num_slots = sum(b.frequencies.size for b in bases)
        slot_bit, mask = self._slots(num_slots)
        wanted = bits[slot_bit] ^ mask  # (S,) uint8
        if not self.pca_align:
            verts_w, _ = _embed_in_frame(verts, bases, wanted, self.strength)
            return verts_w
        verts_w = verts
        for it in range(self.max_passes):
            mean, rot = _pca_frame(verts_w, warn=it == 0)  # (3,), (3, 3)
            canon = (verts_w - mean) @ rot.T  # (N, 3)
            canon_w, moved = _embed_in_frame(canon, bases, wanted, self.strength)
            if moved == 0:
                break
            verts_w = canon_w @ rot + mean  # (N, 3)
        else:
            logger.warning("%s: PCA frame did not settle in %d passes", self.name, self.max_passes)
        return verts_w.copy() if verts_w is verts else verts_w

    def _extract(self, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
        bases = self._bases(faces, verts.shape[0])
        if self.pca_align:
            mean, rot = _pca_frame(verts)
            verts = (verts - mean) @ rot.T  # (N, 3)
        coeffs = np.concatenate([b.coefficients(verts) for b in bases])  # (S, 3)
        slot_bit, mask = self._slots(coeffs.shape[0])
        read, valid = _triplet_read(coeffs)  # (S,), (S,)
        votes = np.where(valid, 2.0 * (read ^ mask).astype(np.float64) - 1.0, 0.0)  # (S,)
        sums = np.bincount(slot_bit, weights=votes, minlength=self.num_bits)  # (L,)
        counts = np.bincount(slot_bit, minlength=self.num_bits)  # (L,)
        return sums / np.maximum(counts, 1)


def _embed_in_frame(
    xyz: np.ndarray, bases: list[_PatchBasis], wanted: np.ndarray, strength: float
) -> tuple[np.ndarray, int]:
    """Apply the triplet rule to every used coefficient; moved ``(N, 3)`` and how many changed."""
    xyz_w = xyz.copy()
    start = 0
    moved = 0
    for basis in bases:
        coeffs = basis.coefficients(xyz)  # (K, 3)
        stop = start + coeffs.shape[0]
        new = _triplet_write(coeffs, wanted[start:stop], strength)  # (K, 3)
        delta = new - coeffs
        changed = np.any(delta != 0, axis=1)
        moved += int(changed.sum())
        if changed.any():
            xyz_w[basis.verts] += basis.displacement(delta)
        start = stop
    return xyz_w, moved


def _triplet_read(coeffs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bits ``(S,)`` (quarter parity of ``C_inter``) and validity ``(S,)`` of triplets ``(S, 3)``.
    """
    c = np.sort(coeffs, axis=1)  # (S, 3)
    spread = c[:, 2] - c[:, 0]
    valid = spread > _DEGENERATE_SPREAD * np.maximum(np.abs(c).max(axis=1), 1e-300)
    pos = (c[:, 1] - c[:, 0]) / np.where(valid, spread, 1.0)  # (S,)
    quarter = np.clip(np.floor(4.0 * pos), 0, 3).astype(np.int64)
    return (quarter % 2).astype(np.uint8), valid


def _triplet_write(coeffs: np.ndarray, wanted: np.ndarray, strength: float) -> np.ndarray:
    """Move each triplet's middle value into a quarter of the wanted parity; ``(S, 3)``."""
    order = np.argsort(coeffs, axis=1, kind="stable")  # (S, 3)
    rows = np.arange(coeffs.shape[0])
    cmin, cint, cmax = (coeffs[rows, order[:, j]] for j in range(3))
    spread = cmax - cmin
    valid = spread > _DEGENERATE_SPREAD * np.maximum(np.abs(coeffs).max(axis=1), 1e-300)
    pos = (cint - cmin) / np.where(valid, spread, 1.0)  # (S,)
    margin = strength / 8.0
    # Wanted-parity quarters start at 0, 0.5 (bit 0) or 0.25, 0.75 (bit 1).
    starts = np.stack([0.25 * wanted, 0.25 * wanted + 0.5], axis=1)  # (S, 2)
    lo, hi = starts + margin, starts + 0.25 - margin  # (S, 2)
    candidate = np.clip(pos[:, None], lo, hi)  # (S, 2)
    best = np.argmin(np.abs(candidate - pos[:, None]), axis=1)
    target = candidate[rows, best]  # (S,)
    # Already inside a wanted quarter with (almost) the full margin: leave it.
    inner_lo, inner_hi = starts + (1 - _SLACK) * margin, starts + 0.25 - (1 - _SLACK) * margin
    keep = np.any((pos[:, None] >= inner_lo) & (pos[:, None] <= inner_hi), axis=1) | ~valid
    new = coeffs.copy()
    change = ~keep
    new[rows[change], order[change, 1]] = cmin[change] + target[change] * spread[change]
    return new


# --------------------------------------------------------------------------------------------
# graph spectra
# --------------------------------------------------------------------------------------------


def _laplacian(adj: sp.csr_matrix) -> sp.csr_matrix:
    deg = np.asarray(adj.sum(axis=1)).ravel()
    return (sp.diags(deg) - adj).tocsr()


def _fiedler(adj: sp.csr_matrix) -> np.ndarray:
    """Order vector ``(n,)`` of a subgraph: its sign-fixed Fiedler vector (component ranks if
    the subgraph is disconnected)."""
    n = adj.shape[0]
    num_comp, comp = scipy.sparse.csgraph.connected_components(adj, directed=False)
    if num_comp > 1:
        # Largest components first; ties by their smallest vertex (order-dependent only then).
        sizes = np.bincount(comp)
        first = np.full(num_comp, n)
        np.minimum.at(first, comp, np.arange(n))
        rank = np.empty(num_comp)
        rank[np.lexsort((first, -sizes))] = np.arange(num_comp)
        return rank[comp]
    lap = _laplacian(adj)
    if n <= _DENSE_FIEDLER_MAX:
        f = np.linalg.eigh(lap.toarray())[1][:, 1]
    else:
        # Shift-invert just below 0; a fixed start vector keeps ARPACK deterministic.
        vals, vecs = scipy.sparse.linalg.eigsh(
            lap.tocsc(), k=2, sigma=-1e-3, which="LM", v0=np.linspace(1.0, 2.0, n)
        )
        f = vecs[:, np.argsort(vals)[1]]
    return f if np.sum(f**3) >= 0 else -f


def _spectral_partition(adj: sp.csr_matrix, num_parts: int) -> np.ndarray:
    """Recursive spectral bisection into ``num_parts`` near-equal patches; labels ``(N,)``."""
    labels = np.zeros(adj.shape[0], dtype=np.int64)
    stack = [(np.arange(adj.shape[0]), num_parts, 0)]
    while stack:
        members, parts, offset = stack.pop()
        if parts == 1:
            labels[members] = offset
            continue
        f = _fiedler(adj[members][:, members])
        order = np.lexsort((np.arange(members.size), f))  # by Fiedler value (ties: index)
        left_parts = parts // 2
        split = int(round(members.size * left_parts / parts))
        stack.append((members[order[:split]], left_parts, offset))
        stack.append((members[order[split:]], parts - left_parts, offset + left_parts))
    return labels


def _patch_basis(
    adj: sp.csr_matrix, members: np.ndarray, skip_low: int, num_coeffs: int
) -> _PatchBasis:
    """Eigenvectors of the patch's ``I - D^{-1} A`` for the used frequency band."""
    n = members.size
    deg = np.asarray(adj.sum(axis=1)).ravel()
    sqrt_deg = np.sqrt(np.maximum(deg, 1.0))  # (n,); isolated vertices get weight 1
    lap = _laplacian(adj).toarray() / sqrt_deg[:, None] / sqrt_deg[None, :]  # (n, n) symmetric
    num_null = scipy.sparse.csgraph.connected_components(adj, directed=False)[0]
    first = num_null + skip_low
    last = min(first + num_coeffs, n)
    if first >= last:
        return _PatchBasis(members, np.zeros((n, 0)), sqrt_deg, np.zeros(0, dtype=np.int64))
    # numpy's full divide-and-conquer solve measured faster than scipy's subset solve ("evr") at
    # n ~ 400, and keeps to numpy's BLAS: mixing numpy's and scipy's OpenBLAS thread pools on a
    # busy machine slowed the solve up to 20x.
    vals, vecs = np.linalg.eigh(lap)  # (n,), (n, n)
    vals, vecs = vals[first:last], vecs[:, first:last]  # (K,), (n, K)
    if vals[0] < _NULL_EIGENVALUE:
        logger.warning("laplacian: patch of %d vertices has a null mode in its used band", n)
    vecs = vecs * np.where(np.sum(vecs**3, axis=0) >= 0, 1.0, -1.0)[None, :]
    return _PatchBasis(members, vecs, sqrt_deg, np.arange(first, last))


def _pca_frame(verts: np.ndarray, warn: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Centroid ``(3,)`` and rotation ``(3, 3)`` whose rows are the principal axes, largest first.

    Each axis points to where the vertices' third moment along it is positive. With ``warn``, a
    warning is logged when axes have near-equal variances or near-zero third moments.
    """
    mean = verts.mean(axis=0)
    centred = verts - mean  # (N, 3)
    vals, vecs = np.linalg.eigh(centred.T @ centred / verts.shape[0])  # ascending
    rot = vecs[:, ::-1].T  # (3, 3) rows = axes, largest variance first
    skew = np.sum((centred @ rot.T) ** 3, axis=0)  # (3,)
    rot = rot * np.where(skew >= 0, 1.0, -1.0)[:, None]
    gaps = -np.diff(vals[::-1]) / max(vals[-1], 1e-300)  # (2,) relative eigenvalue gaps
    spread = np.sqrt(np.maximum(vals[::-1], 1e-300)) ** 3 * verts.shape[0]
    if warn and (np.any(gaps < _PCA_MIN_GAP) or np.any(np.abs(skew) / spread < _PCA_MIN_SKEW)):
        logger.warning(
            "laplacian: the PCA frame is ill-defined (relative axis gaps %s, normalised third "
            "moments %s); pca_align may not survive the watermark",
            np.round(gaps, 3).tolist(), np.round(skew / spread, 3).tolist(),
        )
    return mean, rot
