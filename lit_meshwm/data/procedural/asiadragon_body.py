"""The Asiadragon stand-in's body and its tetrahedralisation (the first two steps of
:mod:`lit_meshwm.data.procedural.asiadragon`).

The body is a union of variable-radius tubes around Catmull-Rom spines (a trunk and four legs) with
its implicit function :func:`body_sdf`; it is filled by Delaunay-carving points on and inside the
tubes, repairing the carved boundary into a closed manifold surface and peeling off surface slivers,
with the point density and the number of extra interior points that give exactly
:data:`NUM_VERTICES` vertices (:func:`_tetrahedralise`, :func:`_search_tetrahedralisation`).
"""
from __future__ import annotations

import dataclasses
import functools
import logging

import numpy as np

from lit_meshwm.data.tet import boundary_faces, orient_tets, tet_faces
from lit_meshwm.geometry.mesh import compact

log = logging.getLogger(__name__)

NUM_VERTICES = 959  # the real asianDragon.veg

_DENSITY, _EXTRA = 0.604, 15  # found by _search_tetrahedralisation (959 vertices, clean)
_MIN_QUALITY = 0.05
_CAP_CENTRE = 0.2  # interior point this many end radii inside each end cap
_INSIDE_MARGIN = -0.004  # a tet is kept when body_sdf(centroid) < this
_SLIVER_QUALITY = 0.1  # surface tets flatter than this are peeled off


@dataclasses.dataclass(frozen=True)
class _Tube:
    """A variable-radius tube: spine knots ``(K, 3)`` (Catmull-Rom interpolated) and radii ``(K,)``."""

    name: str
    knots: np.ndarray
    radii: np.ndarray
    ring_points: int  # points around one ring of the surface


def _catmull_rom(knots: np.ndarray, num: int) -> np.ndarray:
    """A uniform Catmull-Rom curve through ``knots`` ``(K, D)`` -> ``(num, D)``."""
    k = np.concatenate([2 * knots[:1] - knots[1:2], knots, 2 * knots[-1:] - knots[-2:-1]])  # (K+2, D)
    t = np.linspace(0.0, len(knots) - 1.0, num)
    i = np.minimum(t.astype(int), len(knots) - 2)
    u = (t - i)[:, None]
    p0, p1, p2, p3 = k[i], k[i + 1], k[i + 2], k[i + 3]
    return 0.5 * (
        2 * p1 + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u**2 + (-p0 + 3 * p1 - 3 * p2 + p3) * u**3
    )


def _resample(tube: _Tube, num: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense spine points ``(num, 3)``, radii ``(num,)`` and arclength ``(num,)`` of a tube."""
    pts = _catmull_rom(tube.knots, num)
    rad = _catmull_rom(tube.radii[:, None], num)[:, 0]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return pts, rad, arc


@functools.lru_cache(maxsize=1)
def _tubes() -> tuple[_Tube, ...]:
    """The dragon's parts (x: tail -> head, y: left, z: up)."""
    trunk = _Tube(
        "trunk",
        knots=np.array([
            [-1.25, 0.10, 0.40], [-1.00, -0.12, 0.36], [-0.72, -0.16, 0.38], [-0.42, 0.02, 0.45],
            [-0.12, 0.12, 0.50], [0.18, 0.06, 0.52], [0.42, -0.06, 0.56], [0.60, -0.06, 0.70],
            [0.70, 0.00, 0.86], [0.86, 0.02, 0.95], [1.02, 0.02, 0.93], [1.14, 0.02, 0.88],
        ]),
        radii=np.array([0.040, 0.055, 0.075, 0.105, 0.130, 0.135, 0.118, 0.085, 0.075, 0.105, 0.075, 0.050]),
        ring_points=12,
    )
    # legs hang from the trunk's underside, symmetric about its spine where they attach
    tpts = _catmull_rom(trunk.knots, 400)
    legs = []
    for name, hip, side in (("front_left", 0.30, 1), ("front_right", 0.30, -1),
                            ("hind_left", -0.40, 1), ("hind_right", -0.40, -1)):
        _, y0, z0 = tpts[np.abs(tpts[:, 0] - hip).argmin()]
        knee = -0.06 if hip > 0 else 0.08  # front knees point forward, hind knees backward
        legs.append(_Tube(
            name,
            knots=np.array([
                [hip, y0 + 0.05 * side, z0 - 0.04], [hip + 0.02, y0 + 0.13 * side, 0.30],
                [hip - knee, y0 + 0.17 * side, 0.16], [hip + 0.04, y0 + 0.18 * side, 0.04],
            ]),
            radii=np.array([0.060, 0.050, 0.042, 0.040]),
            ring_points=8,
        ))
    return (trunk, *legs)


@functools.lru_cache(maxsize=None)
def _spine_tree(name: str):
    """A KD-tree over the dense spine samples of the tube called ``name`` (built once)."""
    from scipy.spatial import cKDTree

    tube = next(t for t in _tubes() if t.name == name)
    pts, rad, arc = _resample(tube)
    return cKDTree(pts), rad, arc


def _tube_distance(points: np.ndarray, tube: _Tube, k: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Distance to one tube's surface (< 0 inside) and the arclength fraction of the nearest spine sample.

    ``min_s |p - c(s)| - r(s)`` over the ``k`` spine samples nearest to each point (the radius
    varies slowly, so the minimiser is among them).
    """
    tree, rad, arc = _spine_tree(tube.name)
    d, j = tree.query(points, k=k)  # (P, k)
    val = d - rad[j]
    best = val.argmin(1)
    rows = np.arange(len(points))
    return val[rows, best], arc[j[rows, best]] / arc[-1]


def body_sdf(points: np.ndarray) -> np.ndarray:
    """The body's implicit function at ``(P, 3)`` points: < 0 inside, 0 on the surface, > 0 outside."""
    return np.min([_tube_distance(points, t)[0] for t in _tubes()], axis=0)


def _frames_along(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation-minimising frames ``(tangent, normal, binormal)`` along a polyline ``(S, 3)``."""
    tan = np.gradient(pts, axis=0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0]) if abs(tan[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.empty_like(tan)
    n = ref - tan[0] * (ref @ tan[0])
    for i in range(len(tan)):  # parallel transport
        n = n - tan[i] * (n @ tan[i])
        n /= np.linalg.norm(n)
        normal[i] = n
    return tan, normal, np.cross(tan, normal)


def _surface_points(tube: _Tube, density: float, phase_seed: int) -> np.ndarray:
    """Points on staggered rings around the tube, closed by hemispherical end caps.

    ``ring_points`` points per ring; rings ``~ 0.866 x`` the point spacing apart (near-equilateral
    triangles), divided by ``density`` (which thus scales the point count almost linearly). Every
    point is jittered a little along and around the tube (staying on its surface), so that no
    four points are cocircular: exact rings would make Delaunay produce flat tets in their planes.
    """
    pts, rad, arc = _resample(tube)
    tan, nrm, bin_ = _frames_along(pts)
    m = tube.ring_points
    rng = np.random.default_rng(phase_seed)
    out = []
    spacing = 0.866 * 2 * np.pi / m / density  # ring spacing / local radius

    def at(values: np.ndarray, s: np.ndarray) -> np.ndarray:  # linear interpolation along the arclength
        return np.stack([np.interp(s, arc, values[:, c]) for c in range(values.shape[1])], -1)

    def ring(s: float, count: int, stagger: int) -> np.ndarray:
        ds = rng.uniform(-0.12, 0.12, count) * spacing * float(np.interp(s, arc, rad))
        sj = np.where((s + ds < 0) | (s + ds > arc[-1]), s - ds, s + ds)  # end rings: jitter inwards
        theta = 2 * np.pi * (np.arange(count) + 0.5 * stagger + rng.uniform(-0.12, 0.12, count)) / count
        offset = np.cos(theta)[:, None] * at(nrm, sj) + np.sin(theta)[:, None] * at(bin_, sj)
        offset /= np.linalg.norm(offset, axis=1, keepdims=True)
        return at(pts, sj) + np.interp(sj, arc, rad)[:, None] * offset

    # ring positions: evenly spaced in u(s) = int ds / (spacing r(s)), with rings at both ends
    u = np.concatenate([[0.0], np.cumsum(np.diff(arc) / (spacing * 0.5 * (rad[1:] + rad[:-1])))])
    for k, uk in enumerate(np.linspace(0.0, u[-1], max(2, int(round(u[-1])) + 1))):
        out.append(ring(float(np.interp(uk, u, arc)), m, k % 2))
    for end, sign in ((0, -1.0), (len(pts) - 1, 1.0)):  # hemispheres of the end radius
        r = rad[end]
        num_rings = max(1, int(round(0.5 * np.pi / spacing)) - 1)
        for k, phi in enumerate(np.linspace(0, 0.5 * np.pi, num_rings + 2)[1:-1], 1):
            count = max(3, int(round(m * np.cos(phi))))
            theta = 2 * np.pi * (np.arange(count) + 0.5 * (k % 2) + rng.uniform(-0.12, 0.12, count)) / count
            tilt = phi + rng.uniform(-0.1, 0.1, count) * spacing
            c = pts[end] + sign * tan[end] * r * np.sin(tilt)[:, None]
            rr = (r * np.cos(tilt))[:, None]
            out.append(c + rr * (np.cos(theta)[:, None] * nrm[end] + np.sin(theta)[:, None] * bin_[end]))
        out.append((pts[end] + sign * tan[end] * r)[None])
    return np.concatenate(out)


def _axis_points(tube: _Tube, seed: int, spacing_factor: float = 1.1) -> np.ndarray:
    """Points near a tube's axis, about a local radius apart (inner support for the tets).

    Each is pushed off the axis by up to a fifth of the radius: collinear points would give
    zero-volume tets.
    """
    pts, rad, arc = _resample(tube)
    _, nrm, bin_ = _frames_along(pts)
    rng = np.random.default_rng(1000 + seed)
    out, s = [], rad[0]
    while s < arc[-1] - rad[-1]:
        j = min(np.searchsorted(arc, s), len(arc) - 1)
        a, b = rng.uniform(-0.2, 0.2, 2) * rad[j]
        out.append(pts[j] + a * nrm[j] + b * bin_[j])
        s += spacing_factor * rad[j]
    tan = np.gradient(pts, axis=0)[[0, -1]]
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    caps = [pts[0] - _CAP_CENTRE * rad[0] * tan[0], pts[-1] + _CAP_CENTRE * rad[-1] * tan[1]]  # inside the end caps
    return np.concatenate([np.asarray(out).reshape(-1, 3), caps])


def _extra_points() -> np.ndarray:
    """Extra interior points, thickest part of the trunk first: used to land on an exact vertex count."""
    trunk = _tubes()[0]
    pts, rad, arc = _resample(trunk)
    _, nrm, bin_ = _frames_along(pts)
    order = np.argsort(-rad[::8], kind="stable") * 8  # every 8th spine sample, thickest first
    angles = np.arange(len(order)) * 2.39996  # golden-angle turns between consecutive points
    off = np.cos(angles)[:, None] * nrm[order] + np.sin(angles)[:, None] * bin_[order]
    return pts[order] + 0.5 * rad[order, None] * off


def _candidate_points(density: float, extra: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Surface points and interior points of the whole body (surface points inside another tube are removed)."""
    tubes = _tubes()
    surf, inner = [], []
    for k, tube in enumerate(tubes):
        p = _surface_points(tube, density, phase_seed=k)
        others = [t for t in tubes if t is not tube]
        d_other = np.min([_tube_distance(p, t)[0] for t in others], axis=0)
        surf.append(p[d_other > 0.008])
        inner.append(_axis_points(tube, seed=k))
    inner.append(_extra_points()[:extra])
    return np.concatenate(surf), np.concatenate(inner)


def _tet_quality(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Normalised volume ``6 sqrt(2) |vol| / l_rms^3`` per tet: 1 for a regular tet, 0 for a sliver."""
    p = vertices[tets]  # (T, 4, 3)
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    vol = np.abs(np.einsum("ij,ij->i", np.cross(a, b), c)) / 6.0
    e = [p[:, i] - p[:, j] for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))]
    l_rms = np.sqrt(np.mean([np.einsum("ij,ij->i", v, v) for v in e], axis=0))
    return 6 * np.sqrt(2) * vol / np.maximum(l_rms, 1e-12) ** 3


def _boundary_count(tets: np.ndarray) -> np.ndarray:
    """``(T,)`` number of each tet's faces that lie on the boundary (belong to no other tet)."""
    tri = np.sort(tet_faces(tets), axis=1)  # (4T, 3): row k * T + t is face k of tet t
    _, inv, cnt = np.unique(tri, axis=0, return_inverse=True, return_counts=True)
    return (cnt[inv.reshape(-1)] == 1).reshape(4, -1).sum(0)


def _pinched_vertices(faces: np.ndarray) -> np.ndarray:
    """Vertices of a triangle surface that are not manifold (their triangles form more than one fan)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    v = faces.reshape(-1)  # corner vertex
    a, b = faces[:, [1, 2, 0]].reshape(-1), faces[:, [2, 0, 1]].reshape(-1)  # the corner's opposite edge
    n = int(faces.max()) + 1
    keys, inv = np.unique(np.concatenate([v * n + a, v * n + b]), return_inverse=True)  # link nodes (v, u)
    m = len(v)
    graph = coo_matrix((np.ones(m), (inv[:m], inv[m:])), shape=(len(keys), len(keys)))
    _, label = connected_components(graph, directed=False)
    fans = np.unique(np.stack([keys // n, label], 1), axis=0)[:, 0]  # one row per (vertex, fan)
    return np.flatnonzero(np.bincount(fans) > 1)


def _defect_vertices(tets: np.ndarray, required: np.ndarray) -> tuple[int, np.ndarray]:
    """Defects of a carved tet mesh and the vertices involved.

    A defect is a boundary edge not in exactly two boundary triangles, a pinched boundary vertex,
    or a ``required`` vertex that is in no tet.
    """
    bf = boundary_faces(tets)
    e = np.sort(bf[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    bad_edges = edges[counts != 2]
    pinched = _pinched_vertices(bf) if len(bf) else np.zeros(0, dtype=np.int64)
    orphans = np.setdiff1d(required, np.unique(tets))
    count = len(bad_edges) + len(pinched) + len(orphans)
    return count, np.unique(np.concatenate([bad_edges.reshape(-1), pinched, orphans]))


def _defects(tets: np.ndarray, required: np.ndarray) -> int:
    return _defect_vertices(tets, required)[0]


def _is_clean(tets: np.ndarray, num_vertices: int) -> bool:
    """The boundary is a closed manifold surface and every vertex ``0..num_vertices-1`` is in some tet."""
    return _defects(tets, np.arange(num_vertices)) == 0


def _repair(points: np.ndarray, candidates: np.ndarray, keep: np.ndarray, required: np.ndarray,
            rounds: int = 60) -> np.ndarray:
    """Greedy local repair of the carved surface: toggle (add back or remove) Delaunay tets that touch a
    defect, nearest the surface first, keeping each toggle that lowers the number of defects."""
    keep = keep.copy()
    sdf = np.abs(body_sdf(points[candidates].mean(1)))
    count, where = _defect_vertices(candidates[keep], required)
    for _ in range(rounds):
        if not count:
            break
        near = np.flatnonzero(np.isin(candidates, where).any(1))
        for t in near[np.argsort(sdf[near], kind="stable")]:
            keep[t] = not keep[t]
            c, w = _defect_vertices(candidates[keep], required)
            if c < count:
                count, where = c, w
                break
            keep[t] = not keep[t]
        else:
            break
    return keep


def _peel_slivers(verts: np.ndarray, tets: np.ndarray, min_quality: float) -> np.ndarray:
    """Remove flat tets lying on the surface (two or more boundary faces), flattest first, one at a
    time, each only if that adds no defect (:func:`_defect_vertices`) to the boundary surface."""
    required = np.unique(tets)
    defects = _defects(tets, required)
    while True:
        quality = _tet_quality(verts, tets)
        cand = np.flatnonzero((_boundary_count(tets) >= 2) & (quality < min_quality))
        for t in cand[np.argsort(quality[cand])]:
            trial = np.delete(tets, t, axis=0)
            d = _defects(trial, required)
            if d <= defects:
                tets, defects = trial, d
                break
        else:
            return tets


def _tetrahedralise(density: float, extra: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay-carve the body's points: ``(V, 3)`` vertices and ``(T, 4)`` positively oriented tets."""
    from scipy.spatial import Delaunay

    surf, axis = _candidate_points(density, extra)
    pts = np.concatenate([surf, axis])
    tets = Delaunay(pts, qhull_options="Qbb Qc Qz Q12").simplices.astype(np.int64)
    inside = body_sdf(pts[tets].mean(1)) < _INSIDE_MARGIN  # centroid well inside the body
    keep = _repair(pts, tets, inside, np.unique(tets[inside]))
    tets = _peel_slivers(pts, tets[keep], _SLIVER_QUALITY)
    verts, tets, _ = compact(pts, tets)
    return verts, orient_tets(verts, tets)


def _acceptable(verts: np.ndarray, tets: np.ndarray) -> bool:
    return (len(verts) == NUM_VERTICES and _is_clean(tets, len(verts))
            and float(_tet_quality(verts, tets).min()) > _MIN_QUALITY)


def _search_tetrahedralisation() -> tuple[np.ndarray, np.ndarray]:
    """Scan point densities (and extra interior points) for an acceptable 959-vertex tet mesh."""
    for density in np.arange(0.62, 0.48, -0.002):
        base = len(_tetrahedralise(float(density))[0])
        if base > NUM_VERTICES or NUM_VERTICES - base > len(_extra_points()):
            continue
        verts, tets = _tetrahedralise(float(density), NUM_VERTICES - base)
        if _acceptable(verts, tets):
            log.info("dragon stand-in: density %.3f with %d extra points", density, NUM_VERTICES - base)
            return verts, tets
    raise RuntimeError("no acceptable tetrahedralisation of the dragon stand-in found")  # pragma: no cover
