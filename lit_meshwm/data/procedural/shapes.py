"""A diverse procedural training corpus for a *general* watermarking model (meshes never seen in training).

The Hand and Asiadragon sets teach a model one shape class each; a model that must watermark an
arbitrary mesh (a cow, a skull, a body, an armadillo) needs to see many topologies, genera, open
and closed surfaces, connectivities and vertex counts. This module generates such meshes from
seeds (everything procedural: **not real data**); :class:`~lit_meshwm.data.general.GeneralMeshDataModule`
serves them (``data_source == "procedural"``), cached packed under ``<cache_dir>/processed/`` (default
``data/general``), as a non-template set (every mesh its own topology). The building blocks live next
door: :mod:`~lit_meshwm.data.procedural.primitives` (connectivities, deformations),
:mod:`~lit_meshwm.data.procedural.sdf` (implicit surfaces, marching tetrahedra) and
:mod:`~lit_meshwm.data.procedural.surface` (the checks and repairs).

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
hand           the Hand stand-in (:mod:`.hand`) in random poses: MANO                 open, 1 boundary
               connectivity or remeshed
asiadragon     the Asiadragon stand-in's boundary surface (:mod:`.asiadragon`)            closed, genus 0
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
(:func:`~lit_meshwm.data.procedural.sdf.marching_tets`), smoothed twice and decimated. Then a random
rotation, and every mesh is checked (:func:`~lit_meshwm.data.procedural.surface.mesh_problems`: finite,
one connected, edge- and vertex-manifold, consistently oriented surface without degenerate or
duplicated triangles, vertex count in bounds) and redrawn from the next seed if it fails. Mesh ``i``
of split ``s`` comes from its own seed ``(seed, s, i, attempt)``, so the splits are disjoint by
construction and a mesh does not change when the split sizes do.
"""
from __future__ import annotations

import functools
import logging
import time
from typing import Callable, Sequence

import numpy as np

from lit_meshwm.data.procedural.asiadragon import dragon_template, generate_dragons
from lit_meshwm.data.procedural.hand import generate_hands, hand_template
from lit_meshwm.data.procedural.primitives import (
    _cube_sphere,
    _delaunay,
    _disc_points,
    _native,
    _quads,
    _radial,
    _rotation,
    _sphere_base,
    _taper_twist,
    _torus_grid,
    _warp,
    _waves,
)
from lit_meshwm.data.procedural.sdf import _SDF, _mesh_sdf
from lit_meshwm.data.procedural.surface import Mesh, _largest_component, _orient, _remove_bowties, mesh_problems
from lit_meshwm.data.remesh import decimate_to_vertices
from lit_meshwm.data.tet import boundary_faces, orient_tets
from lit_meshwm.errors import DataError
from lit_meshwm.geometry.mesh import compact

log = logging.getLogger(__name__)

VERSION = 1  # bump when any generator changes (invalidates caches)
FAMILIES = ("blob", "ellipsoid", "superquadric", "torus", "genus", "creature", "terrain", "cap", "tube", "hand",
            "asiadragon")
MAX_ATTEMPTS = 12  # seeds tried per mesh before giving up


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
    tpl = dragon_template()
    _, faces, new_id = compact(tpl.vertices, boundary_faces(orient_tets(tpl.vertices, tpl.tets)))
    return np.flatnonzero(new_id >= 0), faces


def _hand(rng, count):
    v = generate_hands(1, int(rng.integers(2**31)))[0].astype(np.float64)
    return v, np.asarray(hand_template().faces, dtype=np.int64), rng.random() < 0.4


def _asiadragon(rng, count):
    used, faces = _dragon_surface()
    v = generate_dragons(1, int(rng.integers(2**31)))[0].astype(np.float64)[used]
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

    for _ in range(4):
        if len(v) >= 1.5 * target:
            break
        v, f = trimesh.remesh.subdivide_loop(v, f, iterations=1)
    best, score = None, None
    for agg in _AGGRESSIVENESS:
        try:
            out = decimate_to_vertices(v, f, target, agg=agg)
        except DataError:  # a stalled decimation: try another aggressiveness
            continue
        s = (len(mesh_problems(*out)), abs(len(out[0]) - target))
        if score is None or s < score:  # best and score are set together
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


__all__ = ["FAMILIES", "GENERATORS", "MAX_ATTEMPTS", "VERSION", "generate_split", "make_mesh"]
