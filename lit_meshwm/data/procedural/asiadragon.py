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

The body and its tetrahedralisation are in :mod:`~lit_meshwm.data.procedural.asiadragon_body`; the
skinning data of the template (:func:`dragon_template`), the sampling and the posing here.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
from typing import Optional

import numpy as np

from lit_meshwm.data.procedural.asiadragon_body import (
    _DENSITY,
    _EXTRA,
    NUM_VERTICES,
    _acceptable,
    _resample,
    _search_tetrahedralisation,
    _tetrahedralise,
    _Tube,
    _tube_distance,
    _tubes,
    body_sdf,
)
from lit_meshwm.data.tet import tet_edge_index

log = logging.getLogger(__name__)

VERSION = 1  # bump when the template or the deformation model changes (invalidates caches)

_TRUNK_SEGMENTS = 48
_MODES = 4  # curvature modes along the trunk
_BUDGET = (0.5, 1.2, 0.9)  # typical total twist, sway, bend along the trunk (radians)
_LEG_SWING = 0.35  # largest hip swing (radians)
_LEG_SEGMENTS = 8
_LEG_RAMP = (0.2, 0.75)  # the swing weight rises from 0 to 1 between these fractions of the leg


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
