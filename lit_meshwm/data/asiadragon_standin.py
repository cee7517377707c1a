"""A procedural stand-in for the Asiadragon dataset: a dragon-like tet mesh and its deformations.

The paper's Asiadragon set is FEM deformations of the Vega ``asianDragon`` tet mesh (959
vertices, 2591 tets) distributed by Zhou et al. 2020; it is not shipped here. This module builds
a volumetric body of the same kind and size and deforms it smoothly:

* **Body.** A union of variable-radius tubes around Catmull-Rom spines: a long S-curved trunk
  that tapers into a tail at one end and rises through a neck into a head and snout at the
  other, and four bent legs (front knees forward, hind knees back). :func:`body_sdf` is the
  minimum over tubes of "distance to the spine minus the local radius".
* **Tetrahedralisation (once, ~1 s).** Points on each tube's surface, on staggered rings whose
  spacing follows the local radius (so thin parts keep enough points around), each jittered a
  little along the surface (exact rings give Delaunay flat tets), closed by hemispherical caps;
  surface points inside another tube are dropped. Interior points near the tube axes and inside
  the caps. Delaunay (scipy/Qhull) of all points; tets whose centroid is not inside the body
  are dropped, a greedy local repair adds back or removes tets at the few places where the
  boundary is not a closed manifold surface, then flat surface tets (slivers) are peeled off one
  at a time as long as the boundary stays manifold. The point density and the number of extra interior points
  are fixed so that the result has exactly :data:`NUM_VERTICES` = 959 vertices, like the real
  template: 959 vertices (878 on the boundary), 2659 tets (4 x 2659 = 10636 tet faces; the
  real mesh: 2591 and 10364), a closed genus-0 manifold boundary of 1752 triangles, all tets
  positively oriented with normalised volume >= 0.075 (:func:`dragon_template`).
* **Deformations.** A spine-parameterised skinning. The trunk is a chain of 48 segments pinned
  at its middle (the tail and the head move most); each frame draws smooth random twist,
  sideways sway and up/down bending curvature profiles along it (4 cosine modes plus a constant,
  decaying with order), integrates them into per-segment rotations and joint positions, and
  moves every vertex with its segments' rigid transforms blended by cubic B-spline weights of
  its (Laplacian-smoothed) trunk coordinate. Each leg is a chain of 8 segments that bends by a
  random hip swing spread over its upper half, carried by the body at its hip. Over 2000 frames
  the edges' length changes stay within -7 % / +7 % (99.9 % of them) and no tet inverts.

Frame ``i`` depends only on ``(seed, i)`` (a smaller set is a prefix of a larger one), and
everything is vectorised over frames: 8103 frames take 3-4 s. Units are arbitrary (the
body is about 2.5 long); meshes are normalised to the unit cube downstream.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
from typing import Optional

import numpy as np

log = logging.getLogger(__name__)

VERSION = 1  # bump when the template or the deformation model changes (invalidates caches)
NUM_VERTICES = 959  # the real asianDragon.veg

_TRUNK_SEGMENTS = 48
_DENSITY, _EXTRA = 0.604, 15  # found by _search_tetrahedralisation (959 vertices, clean)
_MIN_QUALITY = 0.05
_MODES = 4  # curvature modes along the trunk
_BUDGET = (0.5, 1.2, 0.9)  # typical total twist, sway, bend along the trunk (radians)
_LEG_SWING = 0.35  # largest hip swing (radians)
_LEG_SEGMENTS = 8
_LEG_RAMP = (0.2, 0.75)  # the swing weight rises from 0 to 1 between these fractions of the leg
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


def _edge_face_counts(faces: np.ndarray) -> np.ndarray:
    """How many of the triangles ``(F, 3)`` share each of their distinct edges."""
    e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    return np.unique(e, axis=0, return_counts=True)[1]


def _boundary_count(tets: np.ndarray) -> np.ndarray:
    """``(T,)`` number of each tet's faces that lie on the boundary (belong to no other tet)."""
    from lit_meshwm.data.tet import tet_faces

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
    from lit_meshwm.data.tet import boundary_faces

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

    from lit_meshwm.data.tet import orient_tets

    surf, axis = _candidate_points(density, extra)
    pts = np.concatenate([surf, axis])
    tets = Delaunay(pts, qhull_options="Qbb Qc Qz Q12").simplices.astype(np.int64)
    inside = body_sdf(pts[tets].mean(1)) < _INSIDE_MARGIN  # centroid well inside the body
    keep = _repair(pts, tets, inside, np.unique(tets[inside]))
    tets = _peel_slivers(pts, tets[keep], _SLIVER_QUALITY)
    used = np.unique(tets)
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    verts = pts[used]
    return verts, orient_tets(verts, remap[tets])


@dataclasses.dataclass(frozen=True, eq=False)
class DragonTemplate:
    """The stand-in's rest tet mesh and its skinning data.

    Attributes:
        vertices: ``(V, 3)`` float64 rest positions (V = :data:`NUM_VERTICES` = 959).
        tets: ``(T, 4)`` int64 positively oriented tets.
        spine: ``(S + 1, 3)`` float64 trunk joint positions (tail to snout, S segments).
        segment: ``(V,)`` float64 continuous trunk coordinate of every vertex (0..S).
        leg_spines: ``(4, L + 1, 3)`` float64 joint positions down each leg (hip first).
        leg_segment: ``(4, V)`` float64 continuous coordinate of every vertex along each leg (0..L).
        leg_mask: ``(4, V)`` float64 how much each vertex belongs to each leg (0..1, smooth).
        hip_axes: ``(4, 3)`` float64 unit swing axis of each leg.
        hip_coordinate: ``(4,)`` float64 trunk coordinate of each hip (leg vertices move with it).
    """

    vertices: np.ndarray
    tets: np.ndarray
    spine: np.ndarray
    segment: np.ndarray
    leg_spines: np.ndarray
    leg_segment: np.ndarray
    leg_mask: np.ndarray
    hip_axes: np.ndarray
    hip_coordinate: np.ndarray

    @property
    def num_vertices(self) -> int:
        return int(self.vertices.shape[0])


def _tet_neighbours(tets: np.ndarray, num_vertices: int):
    """Row-normalised ``(V, V)`` scipy sparse mean-of-neighbours operator over the tet edges."""
    import scipy.sparse as sp

    from lit_meshwm.data.tet import tet_edge_index

    row, col = tet_edge_index(tets, num_vertices).numpy()
    adj = sp.csr_matrix((np.ones(len(row)), (row, col)), shape=(num_vertices, num_vertices))
    return sp.diags(1.0 / np.maximum(adj.sum(1).A1, 1)) @ adj


def _smooth_field(values: np.ndarray, neighbours, iterations: int = 30, step: float = 0.5) -> np.ndarray:
    """Laplacian-smooth a per-vertex field over the tet graph (so that skinning coordinates vary slowly)."""
    for _ in range(iterations):
        values = (1 - step) * values + step * (neighbours @ values)
    return values


def _polyline_coordinate(points: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """Continuous segment coordinate (0..S) of the nearest point on the polyline ``joints`` ``(S + 1, 3)``."""
    a, b = joints[:-1], joints[1:]  # (S, 3)
    ab = b - a
    t = (np.einsum("vsc,sc->vs", points[:, None] - a[None], ab) / np.einsum("sc,sc->s", ab, ab)).clip(0, 1)
    d = np.linalg.norm(points[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1)  # (V, S)
    s = d.argmin(1)
    return s + t[np.arange(len(points)), s]


def _joints_along(tube: _Tube, num_segments: int) -> np.ndarray:
    """``num_segments + 1`` joints evenly spaced (in arclength) along a tube's spine."""
    pts, _, arc = _resample(tube)
    return np.stack([np.interp(np.linspace(0, arc[-1], num_segments + 1), arc, pts[:, c]) for c in range(3)], -1)


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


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


@functools.lru_cache(maxsize=1)
def dragon_template() -> DragonTemplate:
    """The stand-in's rest tet mesh and skinning data (built once per process, ~1 s, deterministic).

    959 vertices (878 on the boundary), 2659 positively oriented tets with normalised volume
    (:func:`_tet_quality`) >= 0.075, a closed genus-0 manifold boundary of 1752 triangles. The point
    density and the number of extra interior points that give this were found by
    :func:`_search_tetrahedralisation`; should another scipy/Qhull build give a different result
    from them, the search runs again (several seconds).
    """
    verts, tets = _tetrahedralise(_DENSITY, _EXTRA)
    if not _acceptable(verts, tets):  # pragma: no cover - depends on the Qhull build
        log.warning("dragon stand-in: stored parameters give %d vertices here; searching again", len(verts))
        verts, tets = _search_tetrahedralisation()
    tubes = _tubes()
    spine = _joints_along(tubes[0], _TRUNK_SEGMENTS)
    neighbours = _tet_neighbours(tets, len(verts))
    segment = _smooth_field(_polyline_coordinate(verts, spine), neighbours)
    leg_spines, leg_segment, leg_mask, axes, hip_coordinate = [], [], [], [], []
    for leg in tubes[1:5]:
        joints = _joints_along(leg, _LEG_SEGMENTS)
        dist, _ = _tube_distance(verts, leg)
        leg_spines.append(joints)
        leg_segment.append(_polyline_coordinate(verts, joints))
        leg_mask.append(_smoothstep((0.06 - dist) / 0.06))  # 1 on/in the leg, 0 beyond a leg radius outside
        down = joints[-1] - joints[0]
        axis = np.cross(down, [1.0, 0.0, 0.0])  # swings forward/backward about a sideways axis
        axes.append(axis / np.linalg.norm(axis))
        hip_coordinate.append(float(_polyline_coordinate(joints[:1], spine)[0]))
    log.debug("dragon stand-in template: %d vertices, %d tets", len(verts), len(tets))
    return DragonTemplate(verts, tets, spine, segment, np.stack(leg_spines), np.stack(leg_segment),
                          np.stack(leg_mask), np.stack(axes), np.asarray(hip_coordinate))


def _rotations(axis_angle: np.ndarray) -> np.ndarray:
    """Rodrigues: ``(..., 3)`` axis-angle vectors -> ``(..., 3, 3)`` rotation matrices."""
    theta = np.linalg.norm(axis_angle, axis=-1, keepdims=True)  # (..., 1)
    k = axis_angle / np.maximum(theta, 1e-12)
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    zero = np.zeros_like(kx)
    K = np.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], -1).reshape(*k.shape[:-1], 3, 3)
    s, c = np.sin(theta)[..., None], np.cos(theta)[..., None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def sample_params(num: int, seed: int, start: int = 0) -> dict[str, np.ndarray]:
    """Random deformation parameters of frames ``start .. start + num - 1``.

    Frame ``i`` depends only on ``(seed, i)``, so a smaller dataset is a prefix of a larger one.

    Returns:
        ``bend`` ``(num, S, 3)`` per-segment rotation increments (axis-angle, radians) in each
        segment's local frame (x: twist about the spine, y: lateral sway, z: up/down bending), and
        ``legs`` ``(num, 4)`` hip swing angles (radians).
    """
    S = _TRUNK_SEGMENTS
    u = (np.arange(S) + 0.5) / S  # segment centres along the trunk, tail 0 .. snout 1
    k = np.arange(1, _MODES + 1)
    basis = np.cos(np.pi * k[:, None] * u[None])  # (M, S) smooth curvature profiles
    draws = np.stack([np.random.default_rng([seed, start + i]).standard_normal(3 * _MODES + 3 + 4)
                      for i in range(num)]).reshape(num, -1) if num else np.zeros((0, 3 * _MODES + 7))
    coef = draws[:, : 3 * _MODES].reshape(num, 3, _MODES) / k ** 1.5  # (num, 3, M), decaying with order
    bias = draws[:, 3 * _MODES : 3 * _MODES + 3, None]  # (num, 3, 1) uniform curvature
    profile = np.einsum("nam,ms->nas", coef, basis) + 0.5 * bias  # (num, 3, S), std ~1
    profile *= np.array(_BUDGET)[None, :, None] / S  # radians per segment
    legs = np.tanh(draws[:, -4:]) * _LEG_SWING  # (num, 4)
    return {"bend": np.transpose(profile, (0, 2, 1)), "legs": legs}


def pose_dragons(params: dict[str, np.ndarray], template: Optional[DragonTemplate] = None,
                 chunk: int = 256) -> np.ndarray:
    """Deform the template: ``params`` of ``num`` frames (:func:`sample_params`) -> ``(num, V, 3)`` float32."""
    tpl = template or dragon_template()
    num = params["bend"].shape[0]
    out = np.empty((num, tpl.num_vertices, 3), dtype=np.float32)
    for a in range(0, num, chunk):
        out[a : a + chunk] = _pose_chunk({k: v[a : a + chunk] for k, v in params.items()}, tpl)
    return out


def _bspline_weights(c: np.ndarray, num: int) -> tuple[np.ndarray, np.ndarray]:
    """Uniform cubic B-spline blending of ``num`` items at continuous coordinates ``c`` ``(V,)``.

    Returns:
        ``index`` ``(V, 4)`` item indices (clamped at the ends) and ``weight`` ``(V, 4)`` summing to 1.
    """
    i = np.floor(c).astype(np.int64)
    t = (c - i)[:, None]
    w = np.concatenate([(1 - t) ** 3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3], 1) / 6
    index = np.clip(i[:, None] + np.arange(-1, 3)[None], 0, num - 1)
    return index, w


def _chain(joints: np.ndarray, inc: np.ndarray, pinned: int) -> tuple[np.ndarray, np.ndarray]:
    """Rigid transforms of a chain of segments bent by per-segment rotation increments.

    Args:
        joints: ``(S + 1, 3)`` rest joint positions.
        inc: ``(n, S, 3, 3)`` rotation of each segment relative to its neighbour towards ``pinned``.
        pinned: the segment that keeps its rest pose.

    Returns:
        ``rot`` ``(n, S, 3, 3)`` and ``shift`` ``(n, S, 3)``: segment ``s`` maps ``x -> rot_s x + shift_s``.
    """
    n, S = inc.shape[:2]
    seg = joints[1:] - joints[:-1]  # (S, 3)
    rot = np.empty((n, S, 3, 3))
    rot[:, pinned] = np.eye(3)
    for s in range(pinned + 1, S):
        rot[:, s] = inc[:, s] @ rot[:, s - 1]
    for s in range(pinned - 1, -1, -1):
        rot[:, s] = inc[:, s] @ rot[:, s + 1]
    start = np.empty((n, S + 1, 3))  # deformed joints: walk the rotated segments from the pinned one
    start[:, pinned] = joints[pinned]
    for s in range(pinned, S):
        start[:, s + 1] = start[:, s] + rot[:, s] @ seg[s]
    for s in range(pinned - 1, -1, -1):
        start[:, s] = start[:, s + 1] - rot[:, s] @ seg[s]
    return rot, start[:, :-1] - np.einsum("nsij,sj->nsi", rot, joints[:-1])


def _blend_matrix(coord: np.ndarray, num_segments: int) -> np.ndarray:
    """``(V, S)`` cubic-B-spline weights of each vertex on the chain's segments (rows sum to 1)."""
    index, w = _bspline_weights(coord - 0.5, num_segments)  # (V, 4): blend around segment centres
    out = np.zeros((len(coord), num_segments))
    np.add.at(out, (np.repeat(np.arange(len(coord)), 4), index.reshape(-1)), w.reshape(-1))
    return out


def _blend(rot: np.ndarray, shift: np.ndarray, coord: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Move ``points`` (``(V, 3)`` or per frame ``(n, V, 3)``) with their chain segments' rigid
    transforms, blended by cubic B-spline weights at their chain coordinates ``coord`` ``(V,)``."""
    n, S = rot.shape[:2]
    W = _blend_matrix(coord, S)  # (V, S)
    rot_v = (W @ rot.reshape(n, S, 9)).reshape(n, -1, 3, 3)  # (n, V, 3, 3)
    shift_v = W @ shift  # (n, V, 3)
    if points.ndim == 2:
        return np.einsum("nvij,vj->nvi", rot_v, points) + shift_v
    return np.einsum("nvij,nvj->nvi", rot_v, points) + shift_v


def _pose_chunk(p: dict[str, np.ndarray], tpl: DragonTemplate) -> np.ndarray:
    S = len(tpl.spine) - 1
    seg = tpl.spine[1:] - tpl.spine[:-1]  # (S, 3)
    tan = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    side = np.cross([0.0, 0.0, 1.0], tan)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    local = np.stack([tan, side, np.cross(tan, side)], -1)  # (S, 3, 3): twist, sway, bend axes (world)
    inc = _rotations(np.einsum("sij,nsj->nsi", local, p["bend"]))  # (n, S, 3, 3)
    rot, shift = _chain(tpl.spine, inc, pinned=S // 2)  # pinned at the middle of the body
    # legs: a chain hanging from the hip, its swing spread over the knee region (a smooth bend);
    # a leg vertex is first bent by its leg, then carried by the body at the hip's trunk coordinate
    L = tpl.leg_spines.shape[1] - 1
    frac = np.arange(L + 1) / L
    ramp = _smoothstep((frac - _LEG_RAMP[0]) / (_LEG_RAMP[1] - _LEG_RAMP[0]))  # (L + 1,) cumulative swing
    share = np.diff(ramp)  # (L,) share of the swing taken by each segment
    n = inc.shape[0]
    local_pos = np.broadcast_to(tpl.vertices, (n, *tpl.vertices.shape)).copy()  # (n, V, 3) after leg bends
    coord = tpl.segment.copy()
    for leg in range(4):
        sel = np.flatnonzero(tpl.leg_mask[leg] > 0)
        if not len(sel):
            continue
        angle = p["legs"][:, leg, None, None] * share[None, :, None] * tpl.hip_axes[leg]  # (n, L, 3)
        leg_rot, leg_shift = _chain(tpl.leg_spines[leg], _rotations(angle), pinned=0)
        bent = _blend(leg_rot, leg_shift, tpl.leg_segment[leg, sel], tpl.vertices[sel])  # (n, k, 3)
        w = tpl.leg_mask[leg, sel]
        local_pos[:, sel] += w[None, :, None] * (bent - local_pos[:, sel])
        coord[sel] += w * (tpl.hip_coordinate[leg] - coord[sel])
    pos = _blend(rot, shift, coord, local_pos)
    return pos.astype(np.float32)


def generate_dragons(num: int, seed: int) -> np.ndarray:
    """The stand-in dataset: ``num`` deformed dragons sharing :func:`dragon_template`'s tets.

    Returns:
        ``(num, 959, 3)`` float32 vertex positions.
    """
    if num < 0:
        raise ValueError(f"num must be >= 0, got {num}")
    tpl = dragon_template()
    frames = pose_dragons(sample_params(num, seed), tpl)
    return frames


__all__ = ["DragonTemplate", "NUM_VERTICES", "VERSION", "body_sdf", "dragon_template", "generate_dragons",
           "pose_dragons", "sample_params"]
