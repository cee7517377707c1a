"""Implicit surfaces for the procedural corpus: signed distance primitives and marching tetrahedra.

:class:`_SDF` combines capsules, ellipsoids and tori by smooth union and subtraction;
:func:`marching_tets` extracts the zero level set of a field sampled on a grid as an outward-oriented
manifold triangle mesh (Kuhn split of each cube); :func:`_mesh_sdf` samples, extracts, keeps the
largest component and smooths it (the genus and creature families of
:mod:`lit_meshwm.data.procedural.shapes`).
"""
from __future__ import annotations

import itertools
from typing import Callable

import numpy as np

from lit_meshwm.data.procedural.surface import Mesh, _largest_component, _orient, _sides


def _kuhn_tets() -> np.ndarray:
    """The 6 tets of the Kuhn (Freudenthal) split of a cube, as corner bits ``x | y << 1 | z << 2``
    (consistent across neighbouring cubes, so the extracted surface is manifold)."""
    tets = []
    for a, b, _ in itertools.permutations(range(3)):
        tets.append([0, 1 << a, (1 << a) | (1 << b), 7])
    return np.array(tets)


_KUHN = _kuhn_tets()


def _mt_table() -> dict[int, np.ndarray]:
    """Inside-mask (4 bits) -> ``(T, 3, 2)`` tet-local edges of the triangles of that case."""
    table = {}
    for mask in range(1, 15):
        ins = [i for i in range(4) if mask >> i & 1]
        outs = [i for i in range(4) if not mask >> i & 1]
        if len(ins) in (1, 3):
            lone = ins[0] if len(ins) == 1 else outs[0]
            tris = [[(lone, o) for o in range(4) if o != lone]]
        else:
            (a, b), (c, d) = ins, outs
            tris = [[(a, c), (a, d), (b, d)], [(a, c), (b, d), (b, c)]]
        table[mask] = np.array(tris)
    return table


_MT = _mt_table()


def marching_tets(field: np.ndarray, lo: np.ndarray, h: float) -> Mesh:
    """The zero level set of ``field`` sampled on a grid (``field[i, j, k]`` at ``lo + h (i, j, k)``),
    negative inside, as an outward-oriented manifold triangle mesh (marching tetrahedra on the
    Kuhn split; a vertex per crossed grid edge). The field must be positive on the grid's border."""
    f = np.asarray(field, dtype=np.float64)
    f = np.where(np.abs(f) < 1e-9, 1e-9, f)
    n0, n1, n2 = f.shape
    inside = f < 0
    corners = [(bit & 1, bit >> 1 & 1, bit >> 2 & 1) for bit in range(8)]
    c = [inside[dx:n0 - 1 + dx, dy:n1 - 1 + dy, dz:n2 - 1 + dz] for dx, dy, dz in corners]
    active = np.logical_or.reduce(c) & ~np.logical_and.reduce(c)
    ci, cj, ck = np.nonzero(active)
    base = (ci * n1 + cj) * n2 + ck
    offs = np.array([(dx * n1 + dy) * n2 + dz for dx, dy, dz in corners])
    tet = (base[:, None, None] + offs[_KUHN][None]).reshape(-1, 4)  # (6C, 4) grid point ids
    kind = np.tile(np.arange(6), len(base))  # which Kuhn tet (for its gradient)
    flat = f.ravel()
    val = flat[tet]
    mask = ((val < 0) * np.array([1, 2, 4, 8])).sum(1)
    # per-kind inverse of the corner offset matrix: gradient of the linear interpolant = inv @ (f_i - f_0)
    cpos = np.array(corners, dtype=np.float64)[_KUHN] * h  # (6, 4, 3)
    inv = np.linalg.inv(cpos[:, 1:] - cpos[:, :1])  # (6, 3, 3)
    grad = np.einsum("tij,tj->ti", inv[kind], val[:, 1:] - val[:, :1])
    end_parts, grad_parts = [], []
    for m, tris in _MT.items():
        sel = np.nonzero(mask == m)[0]
        if not len(sel):
            continue
        e = tet[sel][:, tris]  # (S, T, 3, 2) grid ids
        end_parts.append(e.reshape(-1, 3, 2))
        grad_parts.append(np.repeat(grad[sel], len(tris), axis=0))
    if not end_parts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    ends = np.concatenate(end_parts)  # (F, 3, 2)
    grads = np.concatenate(grad_parts)
    p, q = ends[..., 0].ravel(), ends[..., 1].ravel()
    npts = n0 * n1 * n2
    key = np.minimum(p, q) * npts + np.maximum(p, q)
    _, first, faces = np.unique(key, return_index=True, return_inverse=True)
    p, q = p[first], q[first]
    t = np.clip(flat[p] / (flat[p] - flat[q]), 0.01, 0.99)[:, None]

    def coords(g):
        return lo + h * np.stack([g // (n1 * n2), g // n2 % n1, g % n2], 1).astype(np.float64)

    v = coords(p) + t * (coords(q) - coords(p))
    faces = faces.reshape(-1, 3)
    return v, _orient(v, faces, grads)


def _smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (blend radius ``k``)."""
    if k <= 0:
        return np.minimum(a, b)
    hh = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1 - hh) + a * hh - k * hh * (1 - hh)


class _SDF:
    """A signed distance-like field built from primitives with smooth union / subtraction, and its
    bounding box (grown by every primitive)."""

    def __init__(self, k: float):
        self.k = k
        self.terms: list[tuple[str, Callable]] = []
        self.lo, self.hi = np.full(3, np.inf), np.full(3, -np.inf)

    def _grow(self, c, r):
        self.lo, self.hi = np.minimum(self.lo, np.asarray(c) - r), np.maximum(self.hi, np.asarray(c) + r)

    def capsule(self, a, b, ra, rb=None, op="union"):
        a, b = np.asarray(a, float), np.asarray(b, float)
        rb = ra if rb is None else rb

        def fn(p):
            pa, ba = p - a, b - a
            t = np.clip(pa @ ba / max(ba @ ba, 1e-12), 0, 1)
            return np.linalg.norm(pa - t[:, None] * ba, axis=1) - (ra + (rb - ra) * t)

        self.terms.append((op, fn))
        if op == "union":
            self._grow(a, ra)
            self._grow(b, rb)

    def ellipsoid(self, c, axes, rot=None, op="union"):
        c, axes = np.asarray(c, float), np.asarray(axes, float)
        rot = np.eye(3) if rot is None else rot

        def fn(p):
            q = (p - c) @ rot
            return (np.linalg.norm(q / axes, axis=1) - 1) * axes.min()

        self.terms.append((op, fn))
        if op == "union":
            self._grow(c, axes.max())

    def torus(self, c, big, small, rot=None, op="union"):
        c = np.asarray(c, float)
        rot = np.eye(3) if rot is None else rot

        def fn(p):
            q = (p - c) @ rot
            return np.hypot(np.hypot(q[:, 0], q[:, 1]) - big, q[:, 2]) - small

        self.terms.append((op, fn))
        if op == "union":
            self._grow(c, big + small)

    def __call__(self, p: np.ndarray) -> np.ndarray:
        d = None
        for op, fn in self.terms:
            x = fn(p)
            if d is None:
                d = x
            elif op == "union":
                d = _smin(d, x, self.k)
            else:  # subtraction: max(d, -x), smoothed
                d = -_smin(-d, x, self.k)
        assert d is not None, "an _SDF needs at least one primitive"
        return d


def _laplacian_smooth(v: np.ndarray, f: np.ndarray, iterations: int = 2, step: float = 0.5) -> np.ndarray:
    """A few steps of uniform Laplacian smoothing (the shape barely moves on a fine mesh)."""
    import scipy.sparse as sp

    a, b = _sides(f)
    adj = sp.coo_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]), np.concatenate([b, a]))),
                        shape=(len(v), len(v))).tocsr()
    adj.data[:] = 1.0
    deg = np.asarray(adj.sum(1)).ravel()[:, None]
    for _ in range(iterations):
        v = v + step * (adj @ v / deg - v)
    return v


def _mesh_sdf(sdf: _SDF, rng, count: int, warp: float = 0.0) -> Mesh:
    """Mesh an :class:`_SDF` (optionally domain-warped) with at least ``count`` vertices where the
    grid allows (one finer pass if the first falls short)."""
    lo, hi = sdf.lo - 2 * sdf.k - warp - 0.05, sdf.hi + 2 * sdf.k + warp + 0.05
    size = float((hi - lo).max())
    freq = rng.uniform(1.5, 3.5) / size
    wave = (rng.normal(0, freq, size=(4, 3)), rng.uniform(0, 2 * np.pi, 4), rng.normal(size=(4, 3)) * 0.5)

    def field(p):
        if warp > 0:
            w, ph, a = wave
            p = p + warp * np.sin(p @ w.T + ph) @ a
        return sdf(p)

    cells = 44
    for _ in range(2):
        h = size / cells
        shape = np.ceil((hi - lo) / h).astype(int) + 1
        axes = [lo[i] + h * np.arange(shape[i]) for i in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        v, f = marching_tets(field(grid).reshape(shape), lo, h)
        if len(f):
            v, f = _largest_component(v, f)
            v = _laplacian_smooth(v, f)  # evens out marching-tets slivers, which trip the decimator
        if len(v) >= 1.3 * count or cells >= 90:
            break
        cells = int(min(90, cells * np.sqrt(1.5 * count / max(len(v), 1)) + 1))
    return v, f
