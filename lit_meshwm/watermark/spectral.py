"""A second, classical channel for the same code word: QIM on Laplacian spectral coefficients.

The trained extractor reads the watermark from local geometry (its inputs include the Laplacian
coordinates), which additive noise of the paper's training strength (sigma 0.03 per coordinate in the
unit cube, more than the 0.03 vertex RMS of the mark itself) swamps: one pass reads ~65 % of the bits.
Noise of that kind leaves the connectivity alone, and projected on the smooth end of the mesh's own
spectrum it is small: each coefficient of an orthonormal eigenvector gets noise of sigma, whatever the
size of the mesh, while the shape's coefficients there are large. This channel writes the ``L`` channel
bits into those coefficients (the idea of Ohbuchi et al. 2002 and of the Laplacian baseline of Cayre et
al. 2003, made blind with quantisation index modulation):

- **basis**: the ``K`` smallest eigenpairs of the combinatorial graph Laplacian ``D - A`` of the merged
  mesh (connectivity only, so vertex order and positions do not change it);
- **coefficients**: ``c_k = U_k^T (X - mean X)`` ``(K, 3)``: translation-invariant, permuted with the
  vertices, and at most sign-flipped by the solver (the lattices below are symmetric about 0);
- **scale**: ``S = sqrt(sum |c_k|^2)`` over the smoothest eigenvectors (the reference band, which the
  carriers' changes leave alone): similarity-invariant and hardly moved by noise;
- **bits**: the x, y, z coefficients of the next ``ceil(L / 3)`` eigenvectors whose eigenvalue is apart
  from both neighbours (a degenerate eigenspace has no stable basis); bit ``b`` puts ``v = c / S`` on
  the lattice ``D (j + b / 2)``, ``j`` any integer, with the step ``D = step / sqrt(N)``
  (``step * S / sqrt(N)`` is about ``step`` times the shape's RMS radius in absolute units).

Reading is blind: the same basis of the (attacked) mesh, ``u = frac(v / D)``, logit ``-A cos(2 pi u)``,
and a key-free presence statistic, the lattice coherence ``z = sum cos(4 pi u) / sqrt(L / 2)`` (about
``N(0, 1)`` for a mesh without the mark or with another connectivity, ``sqrt(2 L)`` = 11.3 for an intact
one). It needs the embedding's connectivity and orientation: cropping, simplification, remeshing and
rotation give ``z`` near 0, and the API then reads the coordinate lattice (:mod:`lit_meshwm.watermark.lattice`)
or the trained extractor instead (:meth:`lit_meshwm.watermark.watermarker.MeshWatermarker.extract_logits`).

Cost: one sparse shift-invert eigensolve (``scipy.sparse.linalg.eigsh`` on a minimum-degree factorisation)
of the 48 eigenpairs, measured on one thread on the real meshes of ``../shared/meshes``, the other core
busy: 0.02 s at 810 vertices, 0.08 s at 3225, 0.16 s at 6890, 0.70 s at 14587, 2.4 s at 49999 (eigsh's
own factorisation: 4.7 s at 49999, the same below 15k).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["SpectralBasis", "SpectralChannel", "laplacian_basis"]

DENSE_BELOW = 400  # vertices: dense eigh (exact, deterministic) below, sparse shift-invert above
SHIFT = 1e-3  # shift-invert about -SHIFT: L + SHIFT I is positive definite (L's smallest eigenvalue is 0)
COARSE_ABOVE = 5000  # vertices: a coarse basis (laplacian_basis(coarse=True)) above, the exact one below
COARSE_RATIO = 8  # vertices per cluster of a coarse basis
COARSE_MAX = 6000  # clusters of a coarse basis, at most
COARSE_SMOOTHING = 3  # damped Jacobi steps on the clusters' indicators
COARSE_DROP = 0.01  # entries of the smoothed indicators below this are dropped (eigenvalues +0.3-0.6 %)
COARSE_EXTRA = 20  # eigenvectors of the clusters' graph beyond k, the start of the smoothed problem's step
COARSE_NAMED = 0.9  # a coarse basis needs this share of vertices named uniquely by the connectivity
START_CLUSTERS = 6  # clusters of the clusters' graph per eigenvector wanted, for the start (_two_level_start) ...
START_ABOVE = 6  # ... which is used when the clusters' graph has at least this many times as many clusters


@dataclass
class SpectralBasis:
    """The ``K`` smoothest eigenpairs of a mesh's combinatorial Laplacian ``L = D - A``: ``eigvals (K,)``
    ascending, ``vectors (N, K)`` orthonormal, the vertex ``degrees (N,)`` (``D``) and ``walk (K, K)``,
    ``U^T D^-1 L U`` (one random-walk Laplacian step in this basis: the invariant channel's smoothing
    model). A ``coarse`` basis is the Galerkin approximation of :func:`laplacian_basis`: orthonormal,
    smooth, but ``L U != U diag(eigvals)``."""

    eigvals: np.ndarray
    vectors: np.ndarray
    degrees: np.ndarray
    walk: np.ndarray
    coarse: bool = False


def laplacian_basis(faces: np.ndarray, num_vertices: int, k: int, coarse: bool = False) -> SpectralBasis:
    """The ``min(k, N - 1)`` smallest eigenpairs of ``D - A`` for ``faces (F, 3)`` on ``N`` vertices.

    With ``coarse`` and more than ``COARSE_ABOVE`` vertices, the Galerkin approximation on a coarse
    space instead (what smoothed-aggregation multigrid uses): the vertices are clustered by connectivity
    alone (:func:`lit_meshwm.geometry.coarsen.coarsen_labels`, ``N / COARSE_RATIO`` clusters, at most
    ``COARSE_MAX``), the clusters' indicator vectors are smoothed by ``COARSE_SMOOTHING`` damped Jacobi
    steps into ``P (N, C)`` (its entries below ``COARSE_DROP`` dropped), and ``P^T L P v = mu P^T P v``
    is solved on the ``C`` clusters (nearly: :func:`_galerkin_basis`); ``U = P V`` has orthonormal
    columns. Its eigenvalues are above ``L``'s (7-27 % on the procedural meshes of 10k and 100k vertices)
    and its vectors are not ``L``'s, but they depend on the connectivity alone, like ``L``'s: a reader of
    the same connectivity rebuilds the same basis. A mesh whose vertices the connectivity does not tell
    apart (fewer than ``COARSE_NAMED`` of them with a name of their own: a mirror symmetry) gets the exact
    basis, since its clusters would depend on the vertex order; when the connectivity's names pair up
    into a mirror (:func:`_involution`), from two half-size eigensolves (:func:`_mirrored_basis`; this
    is done below ``COARSE_ABOVE`` too). Measured on one thread (110 eigenpairs, exact -> coarse): 0.76
    -> 0.25 s at 10k vertices (procedural), 7.2 -> 1.2 s on the 50k-vertex real skull, 12.9 -> 1.5 s at
    100k (procedural); with the two-level start (:func:`_two_level_start`) the coarse basis takes 0.72-0.81
    s on the skull (1.00-1.08 s beside it without) and 1.05-1.09 s at 100k (1.27-1.43 s).
    """
    import scipy.sparse as sp

    n = int(num_vertices)
    faces = np.asarray(faces, dtype=np.int64)
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    adj = ((adj + adj.T) > 0).astype(np.float64)
    degrees = np.asarray(adj.sum(1)).ravel()
    lap = (sp.diags(degrees) - adj).tocsr()
    k = min(int(k), n - 1)
    if n < DENSE_BELOW:
        w, u = np.linalg.eigh(lap.toarray())
        return _exact(w[:k], u[:, :k], degrees)
    if coarse:
        from lit_meshwm.geometry.coarsen import vertex_names

        names = vertex_names(faces, n)
        if n > COARSE_ABOVE and len(np.unique(names)) >= COARSE_NAMED * n:
            return _galerkin_basis(faces, names, lap, degrees, k)
        # else a symmetry (clusters would follow the vertex order): the exact basis, split by the mirror
        mirror = _involution(names, adj)
        if mirror is not None:
            return _mirrored_basis(lap, mirror, degrees, k)
    w, u = _shift_invert(lap.tocsc(), k)
    return _exact(w, u, degrees)


def _involution(names: np.ndarray, adj) -> Optional[np.ndarray]:
    """The automorphism ``sigma (N,)`` of the graph ``adj`` that swaps the two vertices of each pair of
    equal Weisfeiler-Lehman names and fixes the vertices whose name is their own (a mirror symmetry of
    the connectivity, as of the SMPL body's), or ``None``: a name shared by more than two vertices, no
    pair at all, or a swap that is not an automorphism."""
    order = np.argsort(names, kind="stable")
    sorted_names = names[order]
    starts = np.flatnonzero(np.r_[True, sorted_names[1:] != sorted_names[:-1]])
    sizes = np.diff(np.r_[starts, len(names)])
    if sizes.max() > 2 or not (sizes == 2).any():
        return None
    sigma = np.arange(len(names))
    first = order[starts[sizes == 2]]
    second = order[starts[sizes == 2] + 1]
    sigma[first], sigma[second] = second, first
    swapped = adj[sigma][:, sigma]
    return sigma if (swapped != adj).nnz == 0 else None


def _mirrored_basis(lap, sigma: np.ndarray, degrees: np.ndarray, k: int) -> SpectralBasis:
    """The exact ``k`` smallest eigenpairs of ``lap`` when it commutes with the involution ``sigma``: its
    eigenvectors are symmetric (``u[sigma] = u``) or antisymmetric, so the two halves are solved apart, on
    about ``N / 2`` unknowns each (the 6890-vertex SMPL body's 228 eigenpairs: 2.3 -> 0.6 s)."""
    import scipy.sparse as sp

    n = len(sigma)
    pairs = np.flatnonzero(sigma > np.arange(n))
    fixed = np.flatnonzero(sigma == np.arange(n))
    half = 1.0 / np.sqrt(2.0)
    cols_s = np.r_[np.arange(len(pairs)), np.arange(len(pairs)), len(pairs) + np.arange(len(fixed))]
    rows_s = np.r_[pairs, sigma[pairs], fixed]
    vals_s = np.r_[np.full(2 * len(pairs), half), np.ones(len(fixed))]
    sym = sp.csr_matrix((vals_s, (rows_s, cols_s)), shape=(n, len(pairs) + len(fixed)))
    anti = sp.csr_matrix((np.r_[np.full(len(pairs), half), np.full(len(pairs), -half)],
                          (np.r_[pairs, sigma[pairs]], np.r_[np.arange(len(pairs)), np.arange(len(pairs))])),
                         shape=(n, len(pairs)))
    halves = [(q, *_shift_invert((q.T @ lap @ q).tocsc(), min(k // 2 + 16, q.shape[1] - 1))) for q in (sym, anti)]
    w = np.concatenate([part[1] for part in halves])
    if len(w) < k or np.sort(w)[k - 1] > min(float(part[1][-1]) for part in halves):
        w, u = _shift_invert(lap.tocsc(), k)  # a half holds more than k / 2 + 16 of the k smallest
        return _exact(w, u, degrees)
    u = np.concatenate([np.asarray(q @ y) for q, _, y in halves], axis=1)
    order = np.argsort(w, kind="stable")[:k]
    return _exact(w[order], np.ascontiguousarray(u[:, order]), degrees)


def _exact(w: np.ndarray, u: np.ndarray, degrees: np.ndarray) -> SpectralBasis:
    """The exact basis: ``L U = U diag(w)``, so ``walk = U^T D^-1 U diag(w)``."""
    return SpectralBasis(w, u, degrees, (u.T @ (u / np.maximum(degrees, 1.0)[:, None])) * w[None, :])


def _galerkin_basis(faces: np.ndarray, names: np.ndarray, lap, degrees: np.ndarray, k: int) -> SpectralBasis:
    """The coarse basis of :func:`laplacian_basis` (``coarse=True``). The Galerkin problem of the smoothed
    clusters is not solved by Lanczos itself (its matrices are dense-ish: 40-60 entries a row): the
    clusters' own graph (unsmoothed, 7 entries a row) is, for ``k + COARSE_EXTRA`` eigenvectors, and one
    step of inverse iteration of the smoothed problem and a Rayleigh-Ritz step on them follow (measured:
    the eigenvalues within 1-4 % of the smoothed problem's own, in half its time). A large clusters' graph
    (at least ``START_ABOVE * START_CLUSTERS`` clusters per eigenvector: from about 37k vertices) is not
    solved by Lanczos either but approximated the same way once more (:func:`_two_level_start`)."""
    import scipy.linalg as dense
    import scipy.sparse as sp

    from lit_meshwm.geometry.coarsen import coarsen_labels

    n = len(degrees)
    labels = coarsen_labels(faces, n, max(min(n // COARSE_RATIO, COARSE_MAX), 4 * k), names=names)
    c = int(labels.max()) + 1
    k = min(k, c - 1)
    p = sp.csr_matrix((np.ones(n), (np.arange(n), labels)), shape=(n, c))
    # the clusters' graph: P0^T L P0 on the mass P0^T P0 = diag(sizes), as a standard problem
    scale = sp.diags(1.0 / np.sqrt(np.bincount(labels, minlength=c).astype(np.float64)))
    graph = (scale @ (p.T @ lap @ p) @ scale).tocsc()
    size = min(k + COARSE_EXTRA, c - 1)
    if c >= START_ABOVE * START_CLUSTERS * size:
        y = _two_level_start(faces, labels, graph, size)
    else:  # (1.5 k Lanczos vectors instead of ARPACK's 2 k + 1: measured 0.66 -> 0.48 s at 6000 clusters)
        _, y = _shift_invert(graph, size)
    jacobi = (sp.eye(n, format="csr") - (2.0 / 3.0) * sp.diags(1.0 / np.maximum(degrees, 1.0)) @ lap).tocsr()
    for _ in range(COARSE_SMOOTHING):
        p = jacobi @ p
    p.data[p.data < COARSE_DROP] = 0.0  # a third of the entries: the products below cost 0.6x (rows sum to 1 again)
    p.eliminate_zeros()
    p.data /= np.repeat(np.asarray(p.sum(1)).ravel(), np.diff(p.indptr))
    lp = (lap @ p).tocsr()
    pt = p.T.tocsr()
    a, b = (pt @ lp).tocsc(), (pt @ p).tocsc()
    v = _factor(a + SHIFT * b).solve(np.asfortranarray(b @ (scale @ y)))  # one inverse iteration
    v /= np.sqrt(np.einsum("ij,ij->j", v, b @ v))[None, :]
    ritz_a, ritz_b = v.T @ (a @ v), v.T @ (b @ v)
    w, z = dense.eigh((ritz_a + ritz_a.T) / 2.0, (ritz_b + ritz_b.T) / 2.0)
    v = np.ascontiguousarray(v @ z[:, :k])  # (C-ordered: sparse products with it are several times faster)
    walk = v.T @ ((pt @ sp.diags(1.0 / np.maximum(degrees, 1.0)) @ lp) @ v)  # V^T P^T D^-1 L P V on the clusters
    return SpectralBasis(w[:k], p @ v, degrees, walk, coarse=True)


def _two_level_start(faces: np.ndarray, labels: np.ndarray, graph, size: int) -> np.ndarray:
    """``size`` orthonormal columns ``(C, size)`` close to the smallest eigenvectors of the clusters' graph
    ``graph (C, C)`` (a standard problem), for :func:`_galerkin_basis`'s inverse iteration to start from:
    the clusters (``labels`` of the vertices of ``faces``) are clustered again by connectivity, into
    ``START_CLUSTERS * size``; that graph's Galerkin problem (its indicators smoothed by ``COARSE_SMOOTHING``
    Jacobi steps of ``graph``) is solved densely, and one step of inverse iteration on ``graph`` and a
    Rayleigh-Ritz step follow. Measured against ARPACK's eigenvectors of ``graph`` as the start (procedural
    meshes of 40k and 100k vertices, the real 50k-vertex skull; 130 vectors of 5000-6000 clusters): the
    basis's eigenvalues within 0.3-0.4 % (0.03-0.04 % on average), the start in 0.19-0.21 s instead of
    0.34-0.45 s. It depends on the connectivity alone, like the clusters."""
    import scipy.linalg as dense
    import scipy.sparse as sp

    from lit_meshwm.geometry.coarsen import cluster_faces, coarsen_labels

    c = graph.shape[0]
    groups = coarsen_labels(cluster_faces(faces, labels, c), c, START_CLUSTERS * size)
    if int(groups.max()) < size:  # (not enough groups for the vectors: the clusters' graph itself)
        return _shift_invert(graph, size)[1]
    q = sp.csr_matrix((np.ones(c), (np.arange(c), groups)), shape=(c, int(groups.max()) + 1))
    # (a cluster with no neighbour, a small separate part, has a zero row: its indicator stays as it is)
    inverse_degree = sp.diags(1.0 / np.maximum(graph.diagonal(), 1e-300))
    jacobi = (sp.eye(c, format="csr") - (2.0 / 3.0) * inverse_degree @ graph).tocsr()
    for _ in range(COARSE_SMOOTHING):
        q = jacobi @ q
    qt = q.T.tocsr()
    _, z = dense.eigh((qt @ graph @ q).toarray(), (qt @ q).toarray(), subset_by_index=[0, size - 1])
    y = _factor(graph + SHIFT * sp.eye(c, format="csc")).solve(np.asfortranarray(q @ z))  # one inverse iteration
    ritz_a, ritz_b = y.T @ (graph @ y), y.T @ y
    _, z = dense.eigh((ritz_a + ritz_a.T) / 2.0, (ritz_b + ritz_b.T) / 2.0)
    return y @ z


def _factor(matrix):
    """SuperLU of a symmetric positive definite sparse matrix: a symmetric (minimum-degree on A^T + A)
    ordering without pivoting fills about half of what the default (COLAMD, partial pivoting) does."""
    import scipy.sparse.linalg as sla

    return sla.splu(matrix.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                    options={"SymmetricMode": True})


def _shift_invert(lap, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` smallest eigenpairs of ``lap`` (sparse CSC, symmetric, semi-definite): ascending ``w``,
    orthonormal ``x``. ARPACK gets ``1.5 k`` Lanczos vectors (its ``2 k + 1`` took 2.2 s instead of 1.8 s
    for the 228 of the 6890-vertex SMPL body, as long for 110 at 3k-10k vertices)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    n = lap.shape[0]
    # shift-invert with our own factorisation of the SPD ``L + shift I`` (half the fill of eigsh's, so
    # both the factorisation and each of the ~2.5 k solves cost about half)
    lu = _factor(lap + SHIFT * sp.eye(n, format="csc"))
    op = sla.LinearOperator((n, n), matvec=lu.solve, dtype=np.float64)
    v0 = 1.0 + np.sin(np.arange(n, dtype=np.float64))  # deterministic start (not the constant vector)
    w, u = sla.eigsh(lap, k=k, sigma=-SHIFT, which="LM", v0=v0, OPinv=op, ncv=min(n, max(k + k // 2, 20)))
    order = np.argsort(w)
    return w[order], u[:, order]


@dataclass(frozen=True)
class SpectralChannel:
    """QIM of ``num_bits`` bits on Laplacian spectral coefficients (see the module docstring).

    Args:
        num_bits: ``L``, the channel bits.
        step: Quantisation step ``D * sqrt(N)`` in units of the reference scale ``S / sqrt(N)`` (about
            the RMS radius, ~0.3-0.45 in the unit cube): 1.0 reads through Gaussian noise sigma 0.03
            (``scripts/spectral_probe.py``); the vertex RMS it adds is about ``0.3 step sqrt(L / (12 N))``,
            more on round shapes (measured 0.007-0.045 on 16 meshes of 550-15k vertices).
        num_ref: Smallest number of reference eigenvectors (the first is the constant one).
        num_eigs: Eigenpairs computed: the reference band, ``ceil(L / 3)`` carriers and spares for the
            degenerate ones that are skipped.
        gap: Relative eigenvalue gap (of the largest computed eigenvalue) below which two neighbours count
            as degenerate.
        amplitude: ``A``, the logit of a bit read exactly on its lattice point.
    """

    num_bits: int = 64
    step: float = 1.0
    num_ref: int = 8
    num_eigs: int = 48
    gap: float = 1e-6
    amplitude: float = 6.0

    def __post_init__(self):
        enough = int(self.num_eigs) > int(self.num_ref) + self.num_carriers
        if not float(self.step) > 0 or int(self.num_ref) < 2 or not enough:
            raise ValueError(f"SpectralChannel: need step > 0, num_ref >= 2, num_eigs > num_ref + num_bits / 3, "
                             f"got {self}")

    @property
    def num_carriers(self) -> int:
        """Carrier eigenvectors: three coefficients (x, y, z) each."""
        return -(-int(self.num_bits) // 3)

    def basis(self, faces: np.ndarray, num_vertices: int) -> SpectralBasis:
        return laplacian_basis(faces, num_vertices, self.num_eigs)

    def layout(self, basis: SpectralBasis) -> Optional[tuple[int, np.ndarray]]:
        """``(num_ref, carriers)``: the reference band ``[0, num_ref)`` and the carrier indices, or
        ``None`` when the spectrum has too few separated eigenvalues (a tiny or very symmetric mesh)."""
        w = basis.eigvals
        tol = self.gap * max(float(w[-1]), 1e-12)
        apart = np.diff(w) > tol  # (K-1,): eigenvalue i+1 is apart from i
        ref = next((i for i in range(self.num_ref, len(w)) if apart[i - 1]), None)  # band ends at a gap
        if ref is None:
            return None
        lone = np.zeros(len(w), dtype=bool)
        lone[1:-1] = apart[:-1] & apart[1:]
        carriers = np.flatnonzero(lone[ref:]) + ref
        need = self.num_carriers
        return (ref, carriers[:need]) if len(carriers) >= need else None

    def _parts(self, x: np.ndarray, basis: SpectralBasis):
        layout = self.layout(basis)
        if layout is None:
            return None
        ref, carriers = layout
        c = basis.vectors.T @ (x - x.mean(0))  # (K, 3)
        s = float(np.sqrt((c[:ref] ** 2).sum()))
        if not s > 0:
            return None
        return c, s, float(self.step) / np.sqrt(len(x)), carriers

    def embed(self, x: np.ndarray, basis: SpectralBasis, bits: np.ndarray) -> Optional[np.ndarray]:
        """Displacement ``(N, 3)`` that writes ``bits (L,)`` into ``x (N, 3)``, or ``None`` when the mesh
        has no usable layout (:meth:`layout`)."""
        parts = self._parts(x, basis)
        if parts is None:
            return None
        c, s, d, carriers = parts
        v = c[carriers].reshape(-1)[: self.num_bits] / s  # (L,) carrier components, x y z of each eigenvector
        offset = np.asarray(bits, dtype=np.float64).reshape(-1) / 2.0  # (L,) 0 or 1/2
        q = d * (np.round(v / d - offset) + offset)  # nearest point of the bit's lattice
        delta = np.zeros((len(carriers) * 3,))
        delta[: self.num_bits] = (q - v) * s
        return basis.vectors[:, carriers] @ delta.reshape(-1, 3)

    def read(self, x: np.ndarray, basis: SpectralBasis) -> Optional[tuple[np.ndarray, float]]:
        """``(logits (L,), coherence z)`` of ``x (N, 3)``, or ``None`` without a usable layout."""
        parts = self._parts(x, basis)
        if parts is None:
            return None
        c, s, d, carriers = parts
        u = 2.0 * np.pi * (c[carriers].reshape(-1)[: self.num_bits] / s / d)
        z = float(np.cos(2.0 * u).sum() / np.sqrt(self.num_bits / 2.0))
        return -float(self.amplitude) * np.cos(u), z
