"""Building blocks of the procedural families: connectivities and smooth random deformations.

Connectivities of about a wanted vertex count (quads split along random diagonals; icospheres, cube-
spheres and UV spheres, periodic torus grids, discs by Delaunay) and the deformations the families
apply to them (random sinusoid fields, radial displacement with bumps, warps, taper and twist,
random rotations). Used by :mod:`lit_meshwm.data.procedural.shapes`.
"""
from __future__ import annotations

import functools
from typing import Optional

import numpy as np

from lit_meshwm.data.procedural.surface import Mesh, _orient


def _quads(q00, q10, q11, q01, rng, flip_p: float) -> np.ndarray:
    """Two triangles per quad (corner index arrays), the diagonal flipped with probability ``flip_p``."""
    flip = rng.random(len(q00)) < flip_p
    t1 = np.where(flip[:, None], np.stack([q00, q10, q01], 1), np.stack([q00, q10, q11], 1))
    t2 = np.where(flip[:, None], np.stack([q10, q11, q01], 1), np.stack([q00, q11, q01], 1))
    return np.concatenate([t1, t2])


# ----------------------------------------------------------------------------------------------
# Connectivities
# ----------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=8)
def _icosphere(level: int) -> Mesh:
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=level)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


ICO_COUNTS = {level: 10 * 4 ** level + 2 for level in range(7)}  # 12, 42, 162, 642, 2562, 10242, 40962


def _cube_sphere(n: int, rng, flip_p: float) -> Mesh:
    """Unit directions of a cube surface gridded ``n x n`` per side (``6 n^2 + 2`` vertices)."""
    n = max(1, int(n))
    a, b = (x.ravel() for x in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    side_pts, quads = [], []
    i, j = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    offset = 0
    for axis in range(3):
        for side in (0, n):
            p = np.zeros((len(a), 3), dtype=np.int64)
            p[:, axis] = side
            p[:, (axis + 1) % 3], p[:, (axis + 2) % 3] = a, b
            side_pts.append(p)
            q = offset + i * (n + 1) + j
            quads.append((q, q + n + 1, q + n + 2, q + 1))
            offset += len(a)
    pts = np.concatenate(side_pts)
    key = (pts[:, 0] * (n + 1) + pts[:, 1]) * (n + 1) + pts[:, 2]
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    faces = np.concatenate([_quads(inverse[q00], inverse[q10], inverse[q11], inverse[q01], rng, flip_p)
                            for q00, q10, q11, q01 in quads])
    v = pts[first].astype(np.float64) - n / 2
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v, _orient(v, faces, v[faces].mean(1))


def _uv_sphere(n_lat: int, n_lon: int, rng, flip_p: float) -> Mesh:
    """Unit UV sphere: ``n_lat - 1`` rings of ``n_lon`` vertices plus two poles (fans)."""
    n_lat, n_lon = max(3, n_lat), max(4, n_lon)
    theta = np.pi * np.arange(1, n_lat) / n_lat
    phi = 2 * np.pi * np.arange(n_lon) / n_lon + rng.uniform(0, 2 * np.pi)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    v = np.concatenate([[[0, 0, 1.0]], ring, [[0, 0, -1.0]]])
    k, j = (x.ravel() for x in np.meshgrid(np.arange(n_lat - 2), np.arange(n_lon), indexing="ij"))
    idx = lambda kk, jj: 1 + kk * n_lon + jj % n_lon  # noqa: E731
    parts = [_quads(idx(k, j), idx(k, j + 1), idx(k + 1, j + 1), idx(k + 1, j), rng, flip_p)]
    jj = np.arange(n_lon)
    parts.append(np.stack([np.zeros(n_lon, dtype=np.int64), idx(0, jj), idx(0, jj + 1)], 1))
    south = len(v) - 1
    parts.append(np.stack([np.full(n_lon, south), idx(n_lat - 2, jj + 1), idx(n_lat - 2, jj)], 1))
    faces = np.concatenate(parts).astype(np.int64)
    return v, _orient(v, faces, v[faces].mean(1))


def _native(rng, count: int, native: Optional[bool]) -> tuple[bool, int]:
    """Whether a parametric family builds its own connectivity at ``count`` vertices (half the time
    unless forced) and how many vertices to build: ``count``, or 1.6-3x for decimation."""
    native = bool(rng.random() < 0.5) if native is None else native
    return native, count if native else int(count * rng.uniform(1.6, 3.0))


def _sphere_base(rng, count: int, kinds=("ico", "cube", "uv"), native: Optional[bool] = None
                 ) -> tuple[np.ndarray, np.ndarray, bool]:
    """A unit-sphere connectivity with about ``count`` vertices; ``native`` False when it is denser
    (to be decimated). Icospheres only come in levels, so they are native only near 642 / 2562 / 10242."""
    kind = kinds[rng.integers(len(kinds))]
    native, want = _native(rng, count, native)
    if kind == "ico" and count > 6000:  # the next icosphere level has 40962 vertices
        kind = "cube"
    flip_p = float(rng.choice([0.0, 0.5, 1.0]))
    if kind == "ico":
        near = [lv for lv, c in ICO_COUNTS.items() if count / 1.2 <= c <= count * 1.2]
        if native and near:
            v, f = _icosphere(near[0])
        else:
            level = min(lv for lv, c in ICO_COUNTS.items() if c >= 1.5 * count or lv == 5)
            v, f = _icosphere(level)
            native = False
        return v.copy(), f.copy(), native
    if kind == "cube":
        return (*_cube_sphere(round(np.sqrt(max(want - 2, 6) / 6)), rng, flip_p), native)
    n_lat = max(3, round(np.sqrt(want / 2)))
    return (*_uv_sphere(n_lat, max(4, round(want / (n_lat - 1))), rng, flip_p), native)


def _torus_grid(nu: int, nv: int, rng, flip_p: float) -> tuple[np.ndarray, np.ndarray]:
    """Periodic ``nu x nv`` (major x minor) grid: angles ``(V, 2)`` and triangles."""
    i, j = (x.ravel() for x in np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij"))
    idx = lambda a, b: (a % nu) * nv + b % nv  # noqa: E731
    faces = _quads(idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1), rng, flip_p)
    ang = np.stack([2 * np.pi * i / nu, 2 * np.pi * j / nv], 1)
    return ang, faces


# ----------------------------------------------------------------------------------------------
# Deformations
# ----------------------------------------------------------------------------------------------

def _waves(x: np.ndarray, rng, freq: float, num: int = 8, out_dim: int = 1) -> np.ndarray:
    """A smooth random field ``(V, out_dim)``: ``num`` sinusoids of frequency ~``freq`` (unit RMS-ish)."""
    w = rng.normal(0.0, freq, size=(num, x.shape[1]))
    phase = rng.uniform(0, 2 * np.pi, size=num)
    amp = rng.normal(size=(num, out_dim)) * np.sqrt(2.0 / num)
    return np.sin(x @ w.T + phase) @ amp


def _warp(v: np.ndarray, rng, amp: float, freq: float) -> np.ndarray:
    """A smooth random displacement of size ~``amp`` (kept below the fold-over limit ``amp * freq < 0.35``)."""
    amp = min(amp, 0.35 / max(freq, 1e-6))
    return v + amp * _waves(v, rng, freq, num=6, out_dim=3)


def _radial(d: np.ndarray, rng, amp: float, freq: float, bumps: int = 0) -> np.ndarray:
    """A positive radius ``(V,)`` over unit directions: low-frequency log-radius waves plus Gaussian bumps."""
    log_r = amp * _waves(d, rng, freq)[:, 0]
    for _ in range(bumps):
        c = rng.normal(size=3)
        c /= np.linalg.norm(c)
        width = rng.uniform(0.15, 0.5)
        log_r += rng.uniform(-0.25, 0.45) * np.exp(-(1 - d @ c) / width ** 2)
    return np.exp(log_r)


def _taper_twist(v: np.ndarray, rng) -> np.ndarray:
    """Barr's taper and twist along z, each with probability 0.4."""
    v = v.copy()
    z = v[:, 2] / max(float(np.abs(v[:, 2]).max()), 1e-9)
    if rng.random() < 0.4:
        t = rng.uniform(-0.5, 0.5, size=2)
        v[:, 0] *= 1 + t[0] * z
        v[:, 1] *= 1 + t[1] * z
    if rng.random() < 0.4:
        ang = rng.uniform(-1.2, 1.2) * z
        c, s = np.cos(ang), np.sin(ang)
        v[:, 0], v[:, 1] = c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]
    return v


def _rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _disc_points(count: int, rng) -> np.ndarray:
    """About ``count`` 2D points evenly spread over the unit disc (jittered Vogel spiral) plus a boundary ring."""
    m = max(8, int(round(2 * np.sqrt(np.pi * count) * 0.9)))
    inner = max(1, count - m)
    spacing = np.sqrt(np.pi / inner)
    i = np.arange(inner) + 0.5
    r = np.sqrt(i / inner) * (1 - 0.5 * spacing)
    a = i * np.pi * (3 - np.sqrt(5)) + rng.uniform(0, 2 * np.pi)
    pts = np.stack([r * np.cos(a), r * np.sin(a)], 1) + rng.normal(0, 0.15 * spacing, size=(inner, 2))
    pts = pts[np.linalg.norm(pts, axis=1) < 1 - 0.45 * spacing]
    b = 2 * np.pi * (np.arange(m) + rng.uniform(-0.2, 0.2, size=m)) / m
    return np.concatenate([pts, np.stack([np.cos(b), np.sin(b)], 1)])


def _delaunay(pts: np.ndarray) -> np.ndarray:
    from scipy.spatial import Delaunay

    tri = Delaunay(pts).simplices.astype(np.int64)
    p = pts[tri]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    tri[cross < 0] = tri[cross < 0][:, [0, 2, 1]]
    return tri[np.abs(cross) > 1e-12]
