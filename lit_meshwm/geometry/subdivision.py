"""Undoing one step of 1-to-4 subdivision (midpoint or Loop): the coarse mesh a subdivided mesh came from.

One step of midpoint or Loop subdivision splits every triangle into four: each coarse vertex stays
(*even* vertices; Loop moves it, midpoint does not) and each coarse edge gets a new *odd* vertex, at its
midpoint or, for Loop, at ``3/8 (a + b) + 1/8 (c + d)`` (``a, b`` the edge's ends, ``c, d`` the vertices
opposite it; the midpoint on a boundary edge). The connectivity tells the two kinds apart: no two even
vertices are adjacent, and two even vertices that were joined by a coarse edge share exactly one
neighbour, the odd vertex of that edge, while an even and an odd vertex two rings apart share two. So
the even vertices are one connected component of the graph "not adjacent, exactly one common
neighbour" (:func:`coarse_connectivity`), checked against the whole 1-to-4 structure before use.

Positions (:func:`unsubdivide`): midpoint subdivision leaves the coarse vertices where they were; for
Loop they are the least-squares solution of the odd vertices' rule (three equations per coarse vertex,
whatever weights the even rule used). The hypothesis whose rule fits the odd vertices better is kept.
numpy and scipy only; linear in the number of vertices.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Optional

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

from lit_meshwm.geometry.cache import ConnectivityCache

__all__ = ["CoarseMesh", "coarse_connectivity", "unsubdivide"]

MAX_SEEDS = 8  # candidate components of the even vertices tried
_STRUCTURES = ConnectivityCache(4)  # the last few connectivities' structures (a read under several keys)


class CoarseMesh(NamedTuple):
    """A mesh before one step of subdivision: ``vertices (V0, 3)``, ``faces (F0, 3)``, the fine index
    of each coarse vertex ``even (V0,)``, ``scheme`` (``"midpoint"`` or ``"loop"``) and ``residual`` (the
    RMS misfit of the odd vertices to that scheme's rule, over the mean coarse edge length)."""

    vertices: np.ndarray
    faces: np.ndarray
    even: np.ndarray
    scheme: str
    residual: float


def _adjacency(faces: np.ndarray, n: int) -> sp.csr_matrix:
    import scipy.sparse as sp  # (scipy.sparse is imported where it is used: 0.25 s at start-up otherwise)

    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    a = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    a = ((a + a.T) > 0).astype(np.int32)
    a.setdiag(0)
    a.eliminate_zeros()
    return a.tocsr()


def coarse_connectivity(faces: np.ndarray, num_vertices: int
                        ) -> Optional[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(even (V0,), coarse faces (F0, 3) over 0..V0-1, odd_edge (V, 2))`` when ``faces (F, 3)`` is
    exactly one step of 1-to-4 subdivision of a coarse mesh, else ``None``.

    ``odd_edge[u]`` is the coarse edge (coarse indices) of odd vertex ``u`` (``-1`` for even vertices).
    Coarse faces keep the orientation of the fine ones.
    """
    f = np.asarray(faces, dtype=np.int64)
    n = int(num_vertices)
    if len(f) == 0 or len(f) % 4 or n < 6:
        return None
    return _STRUCTURES.get(f, n, "1-to-4", lambda: _structure(f, n))


def _structure(f: np.ndarray, n: int) -> Optional[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    adj = _adjacency(f, n)
    valence = np.diff(adj.indptr)
    # the odd vertices, one per coarse edge (at least 3/2 of the F / 4 coarse faces), have valence 6
    # inside and 4 on a boundary: most meshes fail this count and cost no more
    if 8 * int(np.isin(valence, (4, 6)).sum()) < 3 * len(f):
        return None
    common = (adj @ adj).tocsr()  # common-neighbour counts
    common.setdiag(0)
    # pairs at distance 2 with exactly one common neighbour: coarse edges (and some odd-odd pairs)
    once = common.multiply(common == 1).tocsr()
    once = (once - once.multiply(adj)).tocsr()  # drop adjacent pairs
    once.eliminate_zeros()
    from scipy.sparse.csgraph import connected_components

    _, label = connected_components(once, directed=False)
    # extraordinary vertices (valence other than 6 inside, 4 on a boundary) are always even; else any
    # face has an even corner or is central, so vertex 0's neighbourhood holds an even vertex
    seeds = list(np.flatnonzero((valence != 6) & (valence != 4))[:MAX_SEEDS])
    seeds += [0, *adj.indices[adj.indptr[0]:adj.indptr[1]]]
    tried: set[int] = set()
    for s in seeds:
        comp = int(label[s])
        if comp in tried or len(tried) >= MAX_SEEDS:
            continue
        tried.add(comp)
        found = _check(f, n, adj, once, label == comp)
        if found is not None:
            return found
    return None


def _check(f: np.ndarray, n: int, adj: sp.csr_matrix, once: sp.csr_matrix, is_even: np.ndarray
           ) -> Optional[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The coarse structure when ``is_even (V,)`` marks the coarse vertices of a 1-to-4 split."""
    even = np.flatnonzero(is_even)
    if len(even) < 3 or adj[even][:, even].nnz:  # two even vertices adjacent
        return None
    # every odd vertex: exactly two even neighbours, joined by a coarse edge
    odd = np.flatnonzero(~is_even)
    to_even = adj[odd][:, even].tocsr()
    if np.any(np.diff(to_even.indptr) != 2):
        return None
    ends = to_even.indices.reshape(-1, 2)  # coarse indices of each odd vertex's edge
    if np.any(np.asarray(once[even[ends[:, 0]], even[ends[:, 1]]]).ravel() == 0):
        return None
    key = np.sort(ends, axis=1)
    if len(np.unique(key[:, 0] * len(even) + key[:, 1])) != len(odd):  # one odd vertex per coarse edge
        return None
    odd_edge = np.full((n, 2), -1, dtype=np.int64)
    odd_edge[odd] = ends
    kinds = is_even[f].sum(1)  # even corners per fine face: 1 (corner face) or 0 (central face)
    if np.any(kinds > 1) or int((kinds == 0).sum()) * 4 != len(f):
        return None
    corner = f[kinds == 1]
    roll = np.argmax(is_even[corner], axis=1)  # rotate each corner face so that its even vertex comes first
    idx = (roll[:, None] + np.arange(3)[None, :]) % 3
    corner = np.take_along_axis(corner, idx, axis=1)
    coarse_of = np.full(n, -1, dtype=np.int64)
    coarse_of[even] = np.arange(len(even))
    e0 = coarse_of[corner[:, 0]]
    far = []
    for j in (1, 2):  # the other end of the odd vertex's coarse edge
        ab = odd_edge[corner[:, j]]
        far.append(np.where(ab[:, 0] == e0, ab[:, 1], ab[:, 0]))
    tri = np.stack([e0, far[0], far[1]], 1)
    if np.any(tri[:, 1] == tri[:, 2]):
        return None
    canon = np.sort(tri, axis=1)
    _, first, counts = np.unique(canon, axis=0, return_index=True, return_counts=True)
    if np.any(counts != 3) or len(first) * 4 != len(f):  # each coarse face seen from its three corners
        return None
    return even, tri[np.sort(first)], odd_edge


def _opposite(faces: np.ndarray, edges: np.ndarray, num_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """For each coarse edge ``(E, 2)``: the vertices opposite it in its faces ``(E, 2)`` (``-1``: boundary)."""
    rows = []
    for j in range(3):
        a, b, c = faces[:, j], faces[:, (j + 1) % 3], faces[:, (j + 2) % 3]
        rows.append(np.stack([np.minimum(a, b), np.maximum(a, b), c], 1))
    r = np.concatenate(rows)
    keys = r[:, 0] * num_vertices + r[:, 1]
    order = np.argsort(keys, kind="stable")
    keys, r = keys[order], r[order]
    q = np.minimum(edges[:, 0], edges[:, 1]) * num_vertices + np.maximum(edges[:, 0], edges[:, 1])
    lo = np.searchsorted(keys, q, side="left")
    hi = np.searchsorted(keys, q, side="right")
    first = r[np.minimum(lo, len(r) - 1), 2]
    second = np.where(hi - lo >= 2, r[np.minimum(lo + 1, len(r) - 1), 2], -1)
    return first, second


def unsubdivide(vertices: np.ndarray, faces: np.ndarray) -> Optional[CoarseMesh]:
    """The coarse mesh ``(V, 3), (F, 3)`` came from by one step of midpoint or Loop subdivision, or
    ``None`` when its connectivity is not such a step (see the module docstring)."""
    v = np.asarray(vertices, dtype=np.float64)
    structure = coarse_connectivity(faces, len(v))
    if structure is None:
        return None
    even, coarse_faces, odd_edge = structure
    odd = np.flatnonzero(odd_edge[:, 0] >= 0)
    ab = odd_edge[odd]
    m = len(even)
    c, d = _opposite(coarse_faces, ab, m)
    inner = d >= 0
    # midpoint: the coarse vertices are the even ones, as they were
    mid = v[even]
    edge = float(np.linalg.norm(mid[ab[:, 0]] - mid[ab[:, 1]], axis=1).mean())
    if not edge > 0:
        return None

    def misfit(x: np.ndarray, loop: bool) -> float:
        pred = 0.5 * (x[ab[:, 0]] + x[ab[:, 1]])
        if loop:
            pred[inner] = 0.375 * (x[ab[inner, 0]] + x[ab[inner, 1]]) + 0.125 * (x[c[inner]] + x[d[inner]])
        return float(np.sqrt(np.mean(np.sum((v[odd] - pred) ** 2, axis=1)))) / edge

    r_mid = misfit(mid, False)
    import scipy.sparse as sp
    from scipy.sparse.linalg import cg, spsolve

    # Loop: least squares over the odd rule (3/8, 3/8, 1/8, 1/8 inside, 1/2, 1/2 on a boundary), with a
    # weak pull (1e-9) to the even vertices so that the system is never singular
    rows = np.repeat(np.arange(len(odd)), 4)
    cols = np.stack([ab[:, 0], ab[:, 1], np.where(inner, c, ab[:, 0]), np.where(inner, d, ab[:, 1])], 1).ravel()
    w = np.where(inner[:, None], [0.375, 0.375, 0.125, 0.125], [0.25, 0.25, 0.25, 0.25]).ravel()
    rule = sp.csr_matrix((w, (rows, cols)), shape=(len(odd), m))
    lam = 1e-9
    normal = (rule.T @ rule + lam * sp.identity(m)).tocsr()
    rhs = rule.T @ v[odd] + lam * mid
    loop = np.empty((m, 3))
    for axis in range(3):  # conjugate gradients from the even vertices (Loop moved them little); exact LU if stuck
        x, info = cg(normal, rhs[:, axis], x0=mid[:, axis], rtol=1e-13, atol=0.0, maxiter=2000)
        loop[:, axis] = x if info == 0 else spsolve(normal.tocsc(), rhs[:, axis])
    r_loop = misfit(loop, True)
    if r_mid <= r_loop:
        return CoarseMesh(mid, coarse_faces.copy(), even.copy(), "midpoint", r_mid)
    return CoarseMesh(loop, coarse_faces.copy(), even.copy(), "loop", r_loop)
