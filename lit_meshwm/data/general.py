"""A diverse procedural training corpus for a *general* watermarking model (meshes never seen in training).

The Hand and Asiadragon sets teach a model one shape class each; a model that must watermark an
arbitrary mesh (a cow, a skull, a body, an armadillo) needs to see many topologies, genera, open
and closed surfaces, connectivities and vertex counts. :class:`GeneralMeshDataModule` generates
such a corpus from seeds (everything procedural: **not real data**, ``data_source ==
"procedural"``), caches it packed under ``<cache_dir>/processed/`` (default ``data/general``) and
serves it as a non-template set (every mesh its own topology).

Families (:data:`FAMILIES`; meshes are assigned round-robin, so each gets an equal share):

=============  ======================================================================  ========
family         what                                                                    surface
=============  ======================================================================  ========
blob           icosphere / cube-sphere with smooth random radial displacement + bumps  closed, genus 0
ellipsoid      random-axes ellipsoid on a UV sphere, icosphere or cube-sphere          closed, genus 0
superquadric   superellipsoids (rounded boxes, pillows, octahedra), tapered / twisted  closed, genus 0
torus          tori with random radii, elliptic / bumpy sections, twisted and warped   closed, genus 1
genus          implicit surfaces: chains of tori, plates with holes, spheres with      closed, genus 1-5
               handles (marching tetrahedra, then decimation)
creature       implicit smooth unions of capsules: quadrupeds, bipeds, branching trees  closed, genus 0 (mostly)
terrain        height fields over discs with wavy boundaries or squares (grid or        open, 1 boundary
               Delaunay connectivity), bowl / saddle bent
cap            closed shapes cut by a plane and / or with holes punched (hemispheres,   open, 1-5 boundaries
               caps, cut tori)
tube           cylinders open at both ends or one (cups), bent, with radius profiles   open, 1-2 boundaries
hand           the Hand stand-in (:mod:`.procedural.hand`) in random poses: MANO       open, 1 boundary
               connectivity or remeshed
asiadragon     the Asiadragon stand-in's boundary surface (:mod:`.procedural.asiadragon`) closed, genus 0
               in random poses: its own connectivity or remeshed
=============  ======================================================================  ========

Every mesh draws a target vertex count log-uniformly in ``[min_vertices, max_vertices]``
(default 500-5000). Parametric families then either build their own ("native") connectivity at
about that count (regular grids with random quad diagonals, UV poles, Delaunay) or a denser mesh
that quadric decimation (:func:`lit_meshwm.data.remesh.decimate_to_vertices`) brings to the
target (irregular, curvature-adaptive triangles). The Hand and Asiadragon stand-ins keep their own
connectivity 40 % of the time and are otherwise remeshed to the target: decimated, or first Loop-
subdivided when they have fewer vertices (midpoint subdivision, as in
:func:`~lit_meshwm.data.remesh.remesh_to_vertices`, leaves collinear vertices that the decimation
folds into zero-area triangles). Implicit surfaces are meshed by marching tetrahedra
(:func:`marching_tets`), smoothed twice and decimated. Then a random rotation, and every mesh is checked
(:func:`mesh_problems`: finite, one connected, edge- and vertex-manifold, consistently oriented
surface without degenerate or duplicated triangles, vertex count in bounds) and redrawn from the
next seed if it fails. Mesh ``i`` of split ``s`` comes from its own seed ``(seed, s, i, attempt)``,
so the splits are disjoint by construction and a mesh does not change when the split sizes do.
"""
from __future__ import annotations

import functools
import itertools
import logging
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np
import torch

from lit_meshwm.data.datamodules import SPLITS, MeshDataModule, PackedMeshDataset, default_data_dir, pack_meshes
from lit_meshwm.data.datasets import cache_key
from lit_meshwm.data.procedural import asiadragon, hand
from lit_meshwm.errors import DataError
from lit_meshwm.geometry.mesh import compact_faces

log = logging.getLogger(__name__)

VERSION = 1  # bump when any generator changes (invalidates caches)
FAMILIES = ("blob", "ellipsoid", "superquadric", "torus", "genus", "creature", "terrain", "cap", "tube", "hand",
            "asiadragon")
MAX_ATTEMPTS = 12  # seeds tried per mesh before giving up
Mesh = tuple[np.ndarray, np.ndarray]


# ----------------------------------------------------------------------------------------------
# Surface checks
# ----------------------------------------------------------------------------------------------

def _sides(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directed sides ``(3F,)`` start and end vertices of every triangle (side k: corner k -> k+1)."""
    return faces.reshape(-1), faces[:, [1, 2, 0]].reshape(-1)


def surface_stats(faces: np.ndarray, num_vertices: Optional[int] = None) -> dict:
    """Edges, boundary loops, Euler characteristic and genus of a connected manifold triangle mesh."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = int(num_vertices if num_vertices is not None else faces.max() + 1)
    a, b = _sides(faces.astype(np.int64))
    keys, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)
    bkeys = keys[counts == 1]
    loops = 0
    if len(bkeys):
        u, w = bkeys // n, bkeys % n
        g = sp.coo_matrix((np.ones(len(u)), (u, w)), shape=(n, n))
        k, lab = connected_components(g, directed=False)
        loops = len(np.unique(lab[np.concatenate([u, w])]))
    chi = n - len(keys) + len(faces)
    return {"edges": len(keys), "boundary_loops": loops, "euler": chi, "genus": (2 - chi - loops) // 2,
            "closed": loops == 0}


def mesh_problems(vertices: np.ndarray, faces: np.ndarray, min_vertices: Optional[int] = None,
                  max_vertices: Optional[int] = None) -> list[str]:
    """What is wrong with a mesh for the corpus (empty list: nothing).

    Checked: finite positions, a non-flat bounding box, face indices in range, every vertex used,
    no degenerate (repeated-index or zero-area) or duplicated triangles, every edge in at most two
    triangles, consistent orientation (no directed edge twice), every vertex manifold (its
    triangles form one fan), one connected component, vertex count within the bounds.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    n = len(v)
    out = []
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or not len(f):
        return [f"bad shapes {v.shape} / {f.shape}"]
    if min_vertices is not None and n < min_vertices:
        out.append(f"{n} vertices < {min_vertices}")
    if max_vertices is not None and n > max_vertices:
        out.append(f"{n} vertices > {max_vertices}")
    if not np.isfinite(v).all():
        return out + ["non-finite positions"]
    extent = v.max(0) - v.min(0)
    if not extent.max() > 0:
        return out + ["zero-size bounding box"]
    if f.min() < 0 or f.max() >= n:
        return out + ["face index out of range"]
    if len(np.unique(f)) != n:
        out.append(f"{n - len(np.unique(f))} unreferenced vertices")
    if ((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])).any():
        return out + ["degenerate triangles (repeated vertex)"]
    area2 = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    if (area2 <= 1e-12 * float(extent.max()) ** 2).any():
        out.append(f"{int((area2 <= 1e-12 * float(extent.max()) ** 2).sum())} zero-area triangles")
    s = np.sort(f, axis=1)
    if len(np.unique((s[:, 0] * n + s[:, 1]) * n + s[:, 2])) != len(f):
        out.append("duplicated triangles")
    a, b = _sides(f)
    ukey = np.minimum(a, b) * n + np.maximum(a, b)
    _, inverse, counts = np.unique(ukey, return_inverse=True, return_counts=True)
    if (counts > 2).any():
        return out + [f"{int((counts > 2).sum())} edges in more than two triangles"]
    if len(np.unique(a * n + b)) != len(a):
        out.append("inconsistent orientation (a directed edge twice)")
    # vertex manifoldness: corners (face, k) of one vertex joined across shared edges form one fan
    order = np.argsort(inverse, kind="stable")
    paired = counts[inverse[order]] == 2
    first, second = order[paired][0::2], order[paired][1::2]  # sides (3F index) sharing an edge
    fa, ka = first // 3, first % 3
    fb, kb = second // 3, second % 3
    same = f[fb, kb] == f[fa, ka]  # second side runs the same way (only if orientation is inconsistent)
    ua, wa = fa * 3 + ka, fa * 3 + (ka + 1) % 3  # corners of the side's start / end vertex in face a
    ub = np.where(same, fb * 3 + kb, fb * 3 + (kb + 1) % 3)
    wb = np.where(same, fb * 3 + (kb + 1) % 3, fb * 3 + kb)
    m = 3 * len(f)
    g = sp.coo_matrix((np.ones(2 * len(ua)), (np.concatenate([ua, wa]), np.concatenate([ub, wb]))), shape=(m, m))
    fans = connected_components(g, directed=False)[0]
    if fans != len(np.unique(f)):
        out.append(f"{fans - len(np.unique(f))} non-manifold vertices (more than one fan)")
    g = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    parts = connected_components(g, directed=False)[0]
    if parts != 1:
        out.append(f"{parts} connected components")
    return out


def _largest_component(v: np.ndarray, f: np.ndarray) -> Mesh:
    """The connected component with the most triangles (compacted)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = len(v)
    a, b = _sides(f)
    k, lab = connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    if k > 1:
        fl = lab[f[:, 0]]
        f = f[fl == np.bincount(fl).argmax()]
    return compact_faces(v, f)


def _remove_bowties(v: np.ndarray, f: np.ndarray, rounds: int = 6) -> Mesh:
    """Remove the triangles around vertices with more than two boundary edges (bow-ties left by cuts)."""
    for _ in range(rounds):
        n = len(v)
        a, b = _sides(f)
        _, inv, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_inverse=True, return_counts=True)
        bnd = counts[inv] == 1
        per_vertex = np.bincount(np.concatenate([a[bnd], b[bnd]]), minlength=n)
        bad = per_vertex > 2
        if not bad.any():
            break
        f = f[~bad[f].any(1)]
        v, f = _largest_component(v, f)
    return v, f


def _orient(v: np.ndarray, f: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip the triangles whose normal points against ``outward`` ``(F, 3)``."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    flip = (n * outward).sum(1) < 0
    f = f.copy()
    f[flip] = f[flip][:, [0, 2, 1]]
    return f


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
    a, b = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    a, b = a.ravel(), b.ravel()
    pts, quads = [], []
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()
    offset = 0
    for axis in range(3):
        for side in (0, n):
            p = np.zeros((len(a), 3), dtype=np.int64)
            p[:, axis] = side
            p[:, (axis + 1) % 3], p[:, (axis + 2) % 3] = a, b
            pts.append(p)
            q = offset + i * (n + 1) + j
            quads.append((q, q + n + 1, q + n + 2, q + 1))
            offset += len(a)
    pts = np.concatenate(pts)
    key = (pts[:, 0] * (n + 1) + pts[:, 1]) * (n + 1) + pts[:, 2]
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    faces = np.concatenate([_quads(*[inverse[c] for c in q], rng, flip_p) for q in quads])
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
    k, j = np.meshgrid(np.arange(n_lat - 2), np.arange(n_lon), indexing="ij")
    k, j = k.ravel(), j.ravel()
    idx = lambda kk, jj: 1 + kk * n_lon + jj % n_lon  # noqa: E731
    faces = [_quads(idx(k, j), idx(k, j + 1), idx(k + 1, j + 1), idx(k + 1, j), rng, flip_p)]
    jj = np.arange(n_lon)
    faces.append(np.stack([np.zeros(n_lon, dtype=np.int64), idx(0, jj), idx(0, jj + 1)], 1))
    south = len(v) - 1
    faces.append(np.stack([np.full(n_lon, south), idx(n_lat - 2, jj + 1), idx(n_lat - 2, jj)], 1))
    faces = np.concatenate(faces).astype(np.int64)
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
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.ravel(), j.ravel()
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


# ----------------------------------------------------------------------------------------------
# Implicit surfaces: signed distance primitives and marching tetrahedra
# ----------------------------------------------------------------------------------------------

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
    ends, grads = [], []
    for m, tris in _MT.items():
        sel = np.nonzero(mask == m)[0]
        if not len(sel):
            continue
        e = tet[sel][:, tris]  # (S, T, 3, 2) grid ids
        ends.append(e.reshape(-1, 3, 2))
        grads.append(np.repeat(grad[sel], len(tris), axis=0))
    if not ends:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    ends = np.concatenate(ends)  # (F, 3, 2)
    grads = np.concatenate(grads)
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


# ----------------------------------------------------------------------------------------------
# Families: each returns (vertices, faces, native); native=False asks for decimation to the target
# ----------------------------------------------------------------------------------------------

def _blob(rng, count, native=None):
    d, f, native = _sphere_base(rng, count, kinds=("ico", "ico", "cube"), native=native)
    r = _radial(d, rng, amp=rng.uniform(0.1, 0.4), freq=rng.uniform(1.0, 3.0), bumps=int(rng.integers(0, 5)))
    v = d * r[:, None] * rng.uniform(0.6, 1.0, size=3)
    return v, f, native


def _ellipsoid(rng, count, native=None):
    d, f, native = _sphere_base(rng, count, native=native)
    v = d * np.exp(rng.uniform(np.log(0.25), 0, size=3))
    if rng.random() < 0.5:
        v = _warp(v, rng, amp=rng.uniform(0.01, 0.05), freq=rng.uniform(1, 3))
    return v, f, native


def _superquadric(rng, count, native=None):
    native, want = _native(rng, count, native)
    d, f = _cube_sphere(round(np.sqrt(max(want - 2, 6) / 6)), rng, float(rng.choice([0.0, 0.5, 1.0])))
    e1, e2 = np.exp(rng.uniform(np.log(0.12), np.log(2.0), size=2))
    axes = rng.uniform(0.4, 1.0, size=3)
    q = np.abs(d / axes)
    big = (q[:, 0] ** (2 / e2) + q[:, 1] ** (2 / e2)) ** (e2 / e1) + q[:, 2] ** (2 / e1)
    v = d * big[:, None] ** (-e1 / 2)
    v = _taper_twist(v, rng)
    if rng.random() < 0.3:
        v = _warp(v, rng, amp=rng.uniform(0.01, 0.05), freq=rng.uniform(1, 3))
    return v, f, native


def _torus(rng, count, native=None):
    native, want = _native(rng, count, native)
    ratio = rng.uniform(0.15, 0.6)  # minor / major radius
    nv = max(6, round(np.sqrt(want * ratio * rng.uniform(0.7, 1.4))))
    nu = max(8, round(want / nv))
    ang, f = _torus_grid(nu, nv, rng, float(rng.choice([0.0, 0.5, 1.0])))
    a, b = ang[:, 0], ang[:, 1]
    r = ratio * np.exp(rng.uniform(0, 0.3) * _waves(np.stack([np.cos(a), np.sin(a), np.cos(b), np.sin(b)], 1),
                                                     rng, freq=rng.uniform(0.5, 2.0))[:, 0])
    r = np.minimum(r, 0.9)
    twist = b + int(rng.choice([0, 0, 1, -1])) * a  # the section turns once around the ring (seen when elliptic)
    ell = rng.uniform(0.5, 1.5)
    rho = 1 + r * np.cos(twist)
    v = np.stack([rho * np.cos(a), rho * np.sin(a), r * ell * np.sin(twist)], 1)
    canon = np.stack([(1 + 0.5 * np.cos(b)) * np.cos(a), (1 + 0.5 * np.cos(b)) * np.sin(a), 0.5 * np.sin(b)], 1)
    out = canon - np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], 1)
    f = _orient(canon, f, out[f].mean(1))
    v = v * np.array([1.0, rng.uniform(0.6, 1.0), 1.0])
    if rng.random() < 0.6:
        v = _warp(v, rng, amp=rng.uniform(0.02, 0.12), freq=rng.uniform(0.8, 2.0))
    return v, f, native


def _genus(rng, count):
    kind = rng.choice(["tori", "plate", "handles"])
    sdf = _SDF(k=rng.uniform(0.02, 0.08))
    if kind == "tori":  # a chain of 2-4 tori whose rings overlap: genus = number of tori
        num = int(rng.integers(2, 5))
        x = 0.0
        prev = None
        for i in range(num):
            big = rng.uniform(0.4, 0.6)
            small = big * rng.uniform(0.2, 0.35)
            if prev is not None:
                x += (prev + big) * rng.uniform(0.75, 0.88)
            tilt = rng.uniform(-0.35, 0.35)
            rot = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
            sdf.torus([x, rng.uniform(-0.1, 0.1), 0], big, small, rot)
            prev = big
    elif kind == "plate":  # an ellipsoidal plate with 1-5 holes
        axes = np.array([rng.uniform(0.8, 1.2), rng.uniform(0.5, 0.9), rng.uniform(0.15, 0.3)])
        sdf.ellipsoid([0, 0, 0], axes)
        holes = []
        for _ in range(200):
            if len(holes) >= int(rng.integers(1, 6)) or len(holes) >= 5:
                break
            r = rng.uniform(0.08, 0.22)
            c = rng.uniform(-1, 1, size=2) * (axes[:2] - r - 0.15)
            if np.linalg.norm(c / (axes[:2] - r - 0.1)) > 1:
                continue
            if all(np.linalg.norm(c - h) > r + hr + 0.12 for h, hr in holes):
                holes.append((c, r))
        for c, r in holes:
            sdf.capsule([c[0], c[1], -1], [c[0], c[1], 1], r, op="subtract")
    else:  # a body with 1-3 handles
        axes = rng.uniform(0.4, 0.7, size=3)
        sdf.ellipsoid([0, 0, 0], axes)
        for _ in range(int(rng.integers(1, 4))):
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            w = np.cross(u, rng.normal(size=3))
            w /= np.linalg.norm(w)
            big = rng.uniform(0.25, 0.4)
            rot = np.stack([u, np.cross(w, u), w], 1)  # handle in the plane of u and w x u
            sdf.torus(u * (axes.min() + big * 0.55), big, big * rng.uniform(0.2, 0.35), rot)
    v, f = _mesh_sdf(sdf, rng, count, warp=rng.uniform(0, 0.05))
    return v, f, False


def _creature(rng, count):
    kind = rng.choice(["quadruped", "biped", "tree"])
    sdf = _SDF(k=rng.uniform(0.03, 0.09))
    if kind == "quadruped":
        length, rt = rng.uniform(0.6, 1.2), rng.uniform(0.12, 0.25)
        if rng.random() < 0.5:
            sdf.capsule([-length / 2, 0, 0], [length / 2, 0, 0], rt, rt * rng.uniform(0.7, 1.2))
        else:
            sdf.ellipsoid([0, 0, 0], [length / 2 + rt, rt, rt * rng.uniform(0.8, 1.2)])
        leg1, leg2, rl = rng.uniform(0.15, 0.4), rng.uniform(0.15, 0.4), rng.uniform(0.04, 0.1)
        for sx in (-1, 1):
            for sy in (-1, 1):
                hip = np.array([sx * length / 2 * rng.uniform(0.7, 0.95), sy * rt * 0.6, -rt * 0.3])
                knee = hip + [rng.uniform(-0.1, 0.1), sy * rng.uniform(0, 0.08), -leg1]
                foot = knee + [rng.uniform(-0.1, 0.15), 0, -leg2]
                sdf.capsule(hip, knee, rl * 1.2, rl)
                sdf.capsule(knee, foot, rl, rl * rng.uniform(0.6, 1.0))
        neck0 = np.array([length / 2, 0, 0.05])
        neck1 = neck0 + [rng.uniform(0.1, 0.3), 0, rng.uniform(0.1, 0.4)]
        sdf.capsule(neck0, neck1, rt * 0.6, rt * 0.45)
        head = neck1 + [rng.uniform(0.05, 0.15), 0, 0]
        sdf.ellipsoid(head, [rng.uniform(0.12, 0.25), rng.uniform(0.08, 0.15), rng.uniform(0.08, 0.15)])
        if rng.random() < 0.5:  # ears / horns
            for sy in (-1, 1):
                sdf.capsule(head + [0, sy * 0.06, 0.06], head + [-0.05, sy * 0.12, rng.uniform(0.12, 0.2)], 0.03, 0.01)
        if rng.random() < 0.7:  # tail
            p = np.array([-length / 2 - rt * 0.5, 0, 0])
            for _ in range(int(rng.integers(1, 4))):
                q = p + [-rng.uniform(0.1, 0.25), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.15)]
                sdf.capsule(p, q, 0.05, 0.035)
                p = q
    elif kind == "biped":
        height, rt = rng.uniform(0.5, 0.8), rng.uniform(0.12, 0.22)
        sdf.ellipsoid([0, 0, height / 2], [rt * rng.uniform(0.6, 1.0), rt * rng.uniform(1.0, 1.6), height / 2])
        sdf.capsule([0, 0, height], [0, 0, height + 0.12], rt * 0.35)
        sdf.ellipsoid([rng.uniform(0, 0.05), 0, height + 0.22], rng.uniform(0.09, 0.16, size=3))
        arm1, arm2, ra = rng.uniform(0.2, 0.35), rng.uniform(0.2, 0.35), rng.uniform(0.035, 0.07)
        for sy in (-1, 1):
            shoulder = np.array([0, sy * rt * 1.2, height * 0.9])
            d1 = np.array([rng.uniform(-0.5, 0.5), sy * rng.uniform(0.1, 1.0), -rng.uniform(-0.3, 1.0)])
            elbow = shoulder + arm1 * d1 / np.linalg.norm(d1)
            d2 = d1 + rng.normal(0, 0.5, size=3)
            hand = elbow + arm2 * d2 / np.linalg.norm(d2)
            sdf.capsule(shoulder, elbow, ra * 1.2, ra)
            sdf.capsule(elbow, hand, ra, ra * 0.8)
            hip = np.array([0, sy * rt * 0.6, 0.05])
            knee = hip + [rng.uniform(-0.1, 0.15), sy * rng.uniform(0, 0.08), -rng.uniform(0.25, 0.45)]
            foot = knee + [rng.uniform(-0.15, 0.05), 0, -rng.uniform(0.25, 0.45)]
            sdf.capsule(hip, knee, ra * 1.6, ra * 1.2)
            sdf.capsule(knee, foot, ra * 1.2, ra)
            sdf.ellipsoid(foot + [0.05, 0, -0.02], [0.09, 0.04, 0.03])
    else:  # a random branching tree (coral, antlers, a many-limbed body)
        sdf.ellipsoid([0, 0, 0], rng.uniform(0.15, 0.35, size=3))
        stack = [(np.zeros(3), rng.normal(size=3), rng.uniform(0.07, 0.14), 0)]
        while stack:
            p, d, r, depth = stack.pop()
            for _ in range(int(rng.integers(2, 4)) if depth < 2 else 0):
                d2 = d / np.linalg.norm(d) + rng.normal(0, 0.8, size=3)
                d2 /= np.linalg.norm(d2)
                q = p + d2 * rng.uniform(0.2, 0.45)
                sdf.capsule(p, q, r, r * 0.75)
                stack.append((q, d2, r * 0.75, depth + 1))
    v, f = _mesh_sdf(sdf, rng, count, warp=rng.uniform(0, 0.04))
    return v, f, False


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


def _terrain(rng, count):
    native, want = _native(rng, count, bool(rng.random() < 0.6))
    domain = rng.choice(["disc", "grid", "scatter"])
    if domain == "disc":  # a disc with a wavy (star-shaped) boundary
        pts = _disc_points(want, rng)
        f = _delaunay(pts)
        ang = np.arctan2(pts[:, 1], pts[:, 0])
        k = np.arange(1, 6)
        radius = np.exp((rng.normal(0, 0.25, size=5) / k) @ np.cos(np.outer(k, ang) + rng.uniform(0, 6.3, (5, 1))))
        xy = pts * radius[:, None] * [1.0, rng.uniform(0.5, 1.0)]
    else:
        aspect = rng.uniform(0.4, 1.0)
        nx = max(3, round(np.sqrt(want / aspect)))
        ny = max(3, round(want / nx))
        if domain == "grid":
            i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
            q = (i * ny + j).ravel()
            f = _quads(q, q + ny, q + ny + 1, q + 1, rng, float(rng.choice([0.0, 0.5, 1.0])))
            u, w = np.meshgrid(np.linspace(0, 1, nx), np.linspace(0, aspect, ny), indexing="ij")
            xy = np.stack([u.ravel(), w.ravel()], 1)
        else:  # jittered interior points, an evenly sampled border
            u, w = np.meshgrid(np.linspace(0, 1, nx)[1:-1], np.linspace(0, aspect, ny)[1:-1], indexing="ij")
            inner = np.stack([u.ravel(), w.ravel()], 1) + rng.uniform(-0.3, 0.3, size=(u.size, 2)) / nx
            tx, ty = np.linspace(0, 1, nx)[:-1], np.linspace(0, aspect, ny)[:-1]
            border = np.concatenate([np.stack([tx, 0 * tx], 1), np.stack([0 * ty + 1, ty], 1),
                                     np.stack([1 - tx, 0 * tx + aspect], 1), np.stack([0 * ty, aspect - ty], 1)])
            xy = np.concatenate([inner, border])
            f = _delaunay(xy)
        xy = (xy - xy.mean(0)) * 2
    size = float(np.ptp(xy, axis=0).max())
    height = rng.uniform(0.03, 0.25) * size * _waves(xy / size, rng, freq=rng.uniform(2, 7), num=10)[:, 0]
    for _ in range(int(rng.integers(0, 6))):
        c = xy[rng.integers(len(xy))]
        height += rng.uniform(-0.2, 0.3) * size * np.exp(-((xy - c) ** 2).sum(1) / (rng.uniform(0.05, 0.3) * size) ** 2)
    height += (xy ** 2) @ rng.uniform(-0.4, 0.4, size=2) / size  # bowl / saddle / cylinder bend
    v = np.concatenate([xy, height[:, None]], 1)
    return v, f, native


def _cap(rng, count):
    mode = rng.choice(["plane", "holes", "both"])
    q = rng.uniform(0.35, 0.9) if mode != "holes" else 1.0  # share of the vertices below the cutting plane
    gen = [_blob, _ellipsoid, _superquadric, _torus][rng.integers(4)]  # a closed shape, then cut
    v, f, _ = gen(rng, int(min(count * rng.uniform(1.4, 2.0) / q, 4 * count)), native=True)
    v = v @ _rotation(rng).T
    centroid = v[f].mean(1)
    keep = np.ones(len(f), dtype=bool)
    if mode in ("plane", "both"):  # a hemisphere / cap: keep what lies below a random plane
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        keep &= centroid @ axis <= np.quantile(v @ axis, q)
    if mode in ("holes", "both"):
        size = float(np.ptp(v, axis=0).max())
        for _ in range(int(rng.integers(1, 5))):
            c = v[rng.integers(len(v))]
            keep &= np.linalg.norm(centroid - c, axis=1) > rng.uniform(0.05, 0.2) * size
    v, f = _largest_component(v, f[keep])
    v, f = _remove_bowties(v, f)
    return v, f, False


def _tube(rng, count):
    native, want = _native(rng, count, None)
    length, r0 = rng.uniform(1.0, 3.0), rng.uniform(0.2, 0.6)
    nu = max(6, round(np.sqrt(want * 2 * np.pi * r0 / length)))
    nv = max(3, round(want / nu))
    i, j = np.meshgrid(np.arange(nv), np.arange(nu), indexing="ij")  # i along, j around
    theta = 2 * np.pi * j.ravel() / nu + (i.ravel() % 2) * np.pi / nu * rng.integers(0, 2)
    z = length * i.ravel() / (nv - 1)
    idx = lambda a, b: a * nu + b % nu  # noqa: E731
    ii, jj = np.meshgrid(np.arange(nv - 1), np.arange(nu), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    flip_p = float(rng.choice([0.0, 0.5, 1.0]))
    f = _quads(idx(ii, jj), idx(ii, jj + 1), idx(ii + 1, jj + 1), idx(ii + 1, jj), rng, flip_p)
    canon = np.stack([np.cos(theta), np.sin(theta), z], 1)
    outward = [np.concatenate([canon[f][:, :, :2].mean(1), np.zeros((len(f), 1))], 1)]
    faces = [f]
    v = canon
    caps = int(rng.choice([0, 0, 1]))  # open at both ends, or a cup
    for end in range(caps):
        ring = idx(0 if end == 0 else nv - 1, np.arange(nu))
        c = len(v)
        v = np.concatenate([v, [[0.0, 0.0, 0.0 if end == 0 else length]]])
        fan = np.stack([np.full(nu, c), ring, np.roll(ring, -1)], 1)
        faces.append(fan)
        outward.append(np.tile([0.0, 0.0, -1.0 if end == 0 else 1.0], (nu, 1)))
    f = np.concatenate(faces)
    f = _orient(v, f, np.concatenate(outward))
    # radius profile along the tube, elliptic section, then a bend of the axis
    t = v[:, 2] / length
    rad = r0 * np.exp(rng.uniform(0.05, 0.4) * _waves(t[:, None], rng, freq=rng.uniform(2, 8), num=4)[:, 0])
    rad *= 1 + rng.uniform(0, 0.2) * _waves(np.stack([v[:, 0], v[:, 1], t], 1), rng, freq=2.0)[:, 0]
    x, y = v[:, 0] * rad, v[:, 1] * rad * rng.uniform(0.6, 1.0)
    kappa = rng.uniform(0, np.pi) / length
    if kappa > 1e-3 and 1 / kappa > 2 * float(np.abs(x).max()):
        rho, phi = 1 / kappa, kappa * v[:, 2]
        v = np.stack([rho - (rho - x) * np.cos(phi), y, (rho - x) * np.sin(phi)], 1)
    else:
        v = np.stack([x, y, v[:, 2]], 1)
    return v, f, native


@functools.lru_cache(maxsize=1)
def _dragon_surface() -> tuple[np.ndarray, np.ndarray]:
    """Vertex ids of the Asiadragon stand-in's boundary surface and its outward triangles (compacted)."""
    from lit_meshwm.data.tet import boundary_faces, orient_tets

    tpl = asiadragon.dragon_template()
    faces = boundary_faces(orient_tets(tpl.vertices, tpl.tets))
    used = np.unique(faces)
    remap = np.full(tpl.num_vertices, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return used, remap[faces]


def _hand(rng, count):
    v = hand.generate_hands(1, int(rng.integers(2**31)))[0].astype(np.float64)
    return v, np.asarray(hand.hand_template().faces, dtype=np.int64), rng.random() < 0.4


def _asiadragon(rng, count):
    used, faces = _dragon_surface()
    v = asiadragon.generate_dragons(1, int(rng.integers(2**31)))[0].astype(np.float64)[used]
    return v, faces.copy(), rng.random() < 0.4


GENERATORS: dict[str, Callable] = {
    "blob": _blob, "ellipsoid": _ellipsoid, "superquadric": _superquadric, "torus": _torus, "genus": _genus,
    "creature": _creature, "terrain": _terrain, "cap": _cap, "tube": _tube, "hand": _hand, "asiadragon": _asiadragon,
}
assert tuple(GENERATORS) == FAMILIES


_AGGRESSIVENESS = (5.0, 3.0, 7.0, 2.0)  # fast_simplification's agg, tried in turn until the result is clean


def _resize(v: np.ndarray, f: np.ndarray, target: int) -> Mesh:
    """Remesh to ``target`` vertices: Loop subdivision while there are fewer than 1.5x ``target``
    (upwards; midpoint subdivision would leave collinear vertices that decimation folds into
    zero-area triangles), then quadric decimation to exactly ``target``
    (:func:`lit_meshwm.data.remesh.decimate_to_vertices`), the first result without
    :func:`mesh_problems` among a few decimation aggressiveness values."""
    import trimesh.remesh

    from lit_meshwm.data import remesh

    for _ in range(4):
        if len(v) >= 1.5 * target:
            break
        v, f = trimesh.remesh.subdivide_loop(v, f, iterations=1)
    best, score = None, None
    for agg in _AGGRESSIVENESS:
        try:
            out = remesh.decimate_to_vertices(v, f, target, agg=agg)
        except DataError:  # a stalled decimation: try another aggressiveness
            continue
        s = (len(mesh_problems(*out)), abs(len(out[0]) - target))
        if best is None or s < score:
            best, score = out, s
        if s[0] == 0 and s[1] <= 0.02 * target:  # open meshes land within a few vertices of the target
            break
    if best is None:
        raise DataError(f"decimation to {target} vertices stalled")
    return best


def make_mesh(family: str, rng: np.random.Generator, min_vertices: int = 500, max_vertices: int = 5000) -> Mesh:
    """One mesh of ``family``: ``(vertices (V, 3) float64, faces (F, 3) int64)``, unchecked (see
    :func:`mesh_problems`), randomly rotated, in its generator's units (not yet normalised)."""
    target = int(round(np.exp(rng.uniform(np.log(min_vertices), np.log(max_vertices)))))
    v, f, native = GENERATORS[family](rng, target)
    if not len(f):
        return v, f
    v, f = _largest_component(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64))
    lo, hi = v.min(0), v.max(0)
    v = (v - (lo + hi) / 2) / max(float((hi - lo).max()), 1e-12)
    if not (native and min_vertices <= len(v) <= max_vertices) and len(v) != target:
        v, f = _resize(v, f, target)
    return v @ _rotation(rng).T, f


def generate_split(families: Sequence[str], num: int, split: int, seed: int, min_vertices: int, max_vertices: int,
                   label: str = "general") -> tuple[list[Mesh], list[str], dict]:
    """``num`` checked meshes of one split: mesh ``i`` is of family ``families[i % len]``, drawn from the
    seed ``(seed, split, i, attempt)`` (the first attempt that passes :func:`mesh_problems`).

    Returns the meshes, their family names and ``{family: seconds}``.
    """
    meshes, names, seconds = [], [], {k: 0.0 for k in families}
    t_start = time.perf_counter()
    for i in range(num):
        family = families[i % len(families)]
        t0 = time.perf_counter()
        problems = []
        for attempt in range(MAX_ATTEMPTS):
            rng = np.random.default_rng([seed, split, i, attempt])
            try:
                v, f = make_mesh(family, rng, min_vertices, max_vertices)
            except (ValueError, DataError, np.linalg.LinAlgError) as exc:  # e.g. a stalled decimation
                problems = [str(exc)]
                continue
            problems = mesh_problems(v, f, min_vertices, max_vertices)
            if not problems:
                break
            log.debug("%s: %s mesh %d attempt %d rejected: %s", label, family, i, attempt, "; ".join(problems))
        else:
            raise DataError(f"{label}: no valid {family} mesh in {MAX_ATTEMPTS} attempts ({'; '.join(problems)}); "
                            f"widen min_vertices / max_vertices")
        meshes.append((v, f))
        names.append(family)
        seconds[family] += time.perf_counter() - t0
        if (i + 1) % 250 == 0 and i + 1 < num:
            rate = (i + 1) / (time.perf_counter() - t_start)
            log.info("%s: %d / %d meshes (%.0f / s, %.0f s left)", label, i + 1, num, rate, (num - i - 1) / rate)
    return meshes, names, seconds


class GeneralMeshDataModule(MeshDataModule):
    """A diverse **procedural** corpus for a general watermarking model (see the module docstring).

    Every mesh has its own topology (a non-template set, stored as a :class:`PackedMeshDataset`),
    is normalised to the unit cube like the other datasets and has ``min_vertices`` to
    ``max_vertices`` vertices. The corpus is generated once (about 1-2 minutes for the defaults on
    one core) and cached under ``<cache_dir>/processed/`` with a key of every parameter.

    Args:
        families (list of str, optional): which of :data:`FAMILIES` to use (default: all), assigned
            round-robin.
        num_train, num_val, num_test (int): split sizes (disjoint: every mesh its own seed).
        min_vertices, max_vertices (int): vertex-count range (targets drawn log-uniformly).
        cache_dir (str, optional): cache folder (default ``$LIT_MESHWM_DATA/general`` or ``data/general``).
    """

    name = "general"

    def __init__(
        self,
        families: Optional[list[str]] = None,
        num_train: int = 2000,
        num_val: int = 100,
        num_test: int = 100,
        min_vertices: int = 500,
        max_vertices: int = 5000,
        cache_dir: Optional[str] = None,
        batch_size: int = 16,
        num_workers: int = 0,
        seed: int = 0,
    ):
        super().__init__(batch_size, num_workers, seed)
        families = list(FAMILIES if families is None else families)
        unknown = [k for k in families if k not in FAMILIES]
        if unknown or not families:
            raise DataError(f"families must be a non-empty list of {', '.join(FAMILIES)}; got {families}")
        if not 100 <= min_vertices <= max_vertices < 2**15:
            raise DataError(f"need 100 <= min_vertices <= max_vertices < 32768, got {min_vertices}, {max_vertices}")
        if min(num_train, num_val, num_test) < 0 or num_train < 1:
            raise DataError(f"split sizes must be >= 0 (train >= 1), got {num_train}, {num_val}, {num_test}")
        self.families = families
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test
        self.min_vertices, self.max_vertices = min_vertices, max_vertices
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / self.name
        self.split_rule = ""
        self.packed: Optional[dict] = None

    def cache_params(self) -> dict:
        from lit_meshwm.data import remesh

        return {"kind": "general", "version": VERSION, "families": self.families, "seed": self.seed,
                "sizes": [self.num_train, self.num_val, self.num_test],
                "vertices": [self.min_vertices, self.max_vertices],
                "remesh": remesh.VERSION, "hand": getattr(hand, "VERSION", 1),
                "asiadragon": asiadragon.VERSION, "format": 1}

    def build_splits(self) -> dict:
        path = self.cache_dir / "processed" / f"general-{cache_key(self.cache_params())}.pt"
        sizes = dict(zip(SPLITS, (self.num_train, self.num_val, self.num_test)))

        def build() -> dict:
            t0 = time.perf_counter()
            meshes, names, seconds = [], [], {k: 0.0 for k in self.families}
            for s, split in enumerate(SPLITS):
                m, n, sec = generate_split(self.families, sizes[split], s, self.seed, self.min_vertices,
                                           self.max_vertices, label=f"{self.name} {split}")
                meshes += m
                names += n
                for k, x in sec.items():
                    seconds[k] += x
            stats = [surface_stats(f, len(v)) for v, f in meshes]
            packed = pack_meshes(meshes)
            family_id = {k: i for i, k in enumerate(self.families)}
            packed.update(
                split=torch.repeat_interleave(torch.arange(3), torch.tensor([sizes[k] for k in SPLITS])),
                family=torch.tensor([family_id[k] for k in names], dtype=torch.long),
                genus=torch.tensor([s["genus"] for s in stats], dtype=torch.long),
                boundary_loops=torch.tensor([s["boundary_loops"] for s in stats], dtype=torch.long),
                family_names=list(self.families),
                family_seconds=[float(seconds[k]) for k in self.families],
            )
            log.info("%s: generated %d meshes in %.1f s (%s)", self.name, len(meshes), time.perf_counter() - t0,
                     ", ".join(f"{k} {seconds[k]:.1f} s" for k in self.families))
            return packed

        obj = self._cached(path, build)
        self.packed = obj
        self.data_source, self.source_path = "procedural", None
        self.split_rule = ("procedural: mesh i of each split drawn from its own seed (seed, split, i), "
                           f"families round-robin ({len(self.families)} families)")
        split_start = np.searchsorted(obj["split"].numpy(), np.arange(3))  # meshes are stored split by split
        names = [f"{obj['family_names'][int(k)]}-{i - split_start[int(s)]}" for i, (k, s) in
                 enumerate(zip(obj["family"], obj["split"]))]
        counts = obj["num_nodes"]
        log.info("%s: %d PROCEDURAL meshes (%d families), %d..%d vertices", self.name, len(counts),
                 len(self.families), int(counts.min()), int(counts.max()))
        data = PackedMeshDataset(obj, names=names)
        return {k: data.subset(torch.nonzero(obj["split"] == i).view(-1)) for i, k in enumerate(SPLITS)}

    def sample_picks(self) -> list[tuple[str, int]]:
        """``(split, index)`` of the first training mesh of every family (for the describe PNG)."""
        return [("train", i) for i in range(min(len(self.families), self.num_train))]

    def family_table(self) -> list[dict]:
        """Per family: meshes per split, vertex counts (min / median / max), closed meshes, genera, boundary loops."""
        self.setup()
        p = self.packed
        rows = []
        for i, name in enumerate(p["family_names"]):
            sel = p["family"] == i
            nodes = p["num_nodes"][sel].numpy()
            rows.append({
                "family": name,
                "counts": {k: int((sel & (p["split"] == s)).sum()) for s, k in enumerate(SPLITS)},
                "vertices": (int(nodes.min()), int(np.median(nodes)), int(nodes.max())) if len(nodes) else None,
                "closed": int((sel & (p["boundary_loops"] == 0)).sum()),
                "genus": sorted({int(g) for g in p["genus"][sel]}),
                "boundary_loops": sorted({int(b) for b in p["boundary_loops"][sel]}),
                "seconds": float(p["family_seconds"][i]),
            })
        return rows


__all__ = ["FAMILIES", "GENERATORS", "GeneralMeshDataModule", "VERSION", "generate_split", "make_mesh",
           "marching_tets", "mesh_problems", "surface_stats"]
