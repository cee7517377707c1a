"""A procedural stand-in for the Hand (MANO) dataset, with MANO's exact mesh counts.

The real Hand meshes come from the MANO model, whose licence forbids redistribution. This module
builds a template right hand with the same counts as MANO (778 vertices, 1538 faces, one open
wrist boundary loop of 16 edges: a disk, ``F = 2V - 2 - b``) and poses it per sample with linear
blend skinning (LBS) over a 16-joint skeleton (wrist + 3 joints for each of five fingers, MANO's
joint count), plus shape variation. It is the project's embedded default dataset, so that the demo
and tests run without downloads.

Construction (a "glove" or "pillow" surface; steps 1 and 2, the flat grid, are in
:mod:`~lit_meshwm.data.procedural.hand_silhouette`, the rest, the skeleton, sampling and posing here):

1. A structured 2D quad grid shaped like a hand silhouette in the ``z = 0`` plane: a palm block
   (16 x 11 cells), four finger strips (4 cells wide) on the palm's distal edge, a thumb strip on
   its radial side, and a wrist stub (8 cells wide) on its proximal edge. Fingertips are
   half-disks (a Coons patch), so the outline is smooth.
2. The grid is doubled into a dorsal (``+z``) and a palmar (``-z``) sheet that share the
   silhouette outline, except along the wrist edge, which stays open: its 9 + 9 - 2 = 16
   vertices form the boundary loop.
3. Each sheet is inflated by ``h = sqrt(R^2 - (R - d)^2)``, with ``d`` the 2D distance to the
   outline and ``R`` the local half-thickness (the half-width on fingers), so finger
   cross-sections are circles (8 vertices around) and fingertips hemispheres.
4. The thumb is swung palmar and rolled at its carpometacarpal joint once, by LBS, to give the
   rest pose stored in :func:`hand_template`.

One fingertip (the thumb's) ends in 6 outline vertices instead of 5: a grid outline has even
length, and the odd vertex is what makes the count land on exactly 778.

Units are metres (the rest hand is 0.18 m from wrist crease to middle fingertip, 0.2 m with the
wrist stub), with the wrist joint at the origin, fingers along ``+y``, the back of the hand
towards ``+z`` and the thumb towards ``-x``. Each sample is a 28-vector (:data:`PARAM_NAMES`):
flexion of 15 joints, spread of 4 fingers, 5 finger lengths, palm width and thickness, overall
scale (about the wrist joint). :func:`sample_hand_params` keeps flexion inside ranges for which
posed hands do not pass through themselves (0 of 1604 sampled hands did, when this was written).

Example:
    >>> frames = generate_hands(4, seed=0)  # (4, 778, 3) float32
    >>> hand_template().faces.shape
    (1538, 3)
"""
from __future__ import annotations

import dataclasses
import functools
import logging
from typing import Optional

import numpy as np

from lit_meshwm.data.procedural.hand_silhouette import (
    _FINGER_FAN,
    _FINGER_LENGTH,
    _FINGER_RADIUS,
    _PALM_R,
    _THUMB_RADIUS,
    _blend,
    _boundary_edges,
    _build_silhouette,
    _rot2,
    _segment_distance,
    _smoothstep,
    _triangulate,
)

__all__ = [
    "HandParamsError",
    "HandTemplate",
    "JOINT_NAMES",
    "NUM_BOUNDARY_EDGES",
    "NUM_FACES",
    "NUM_JOINTS",
    "NUM_PARAMS",
    "NUM_VERTICES",
    "PARAM_NAMES",
    "generate_hands",
    "hand_template",
    "pose_hand",
    "pose_hands",
    "rest_params",
    "sample_hand_params",
]

log = logging.getLogger(__name__)

NUM_VERTICES = 778
NUM_FACES = 1538
NUM_BOUNDARY_EDGES = 16
NUM_JOINTS = 16

#: Joint order: 0 wrist, then (MCP, PIP, DIP) for index 1-3, middle 4-6, ring 7-9, little 10-12,
#: and (CMC, MCP, IP) for the thumb 13-15.
JOINT_NAMES: tuple[str, ...] = (
    "wrist",
    "index1", "index2", "index3",
    "middle1", "middle2", "middle3",
    "ring1", "ring2", "ring3",
    "little1", "little2", "little3",
    "thumb1", "thumb2", "thumb3",
)  # fmt: skip

#: Layout of one parameter vector of :func:`sample_hand_params` / :func:`pose_hand` (angles in
#: radians, positive flexion curls towards the palm, positive spread turns a finger towards the
#: little-finger side, scales are factors around 1).
PARAM_NAMES: tuple[str, ...] = (
    "index_mcp_flex", "middle_mcp_flex", "ring_mcp_flex", "little_mcp_flex",
    "index_pip_flex", "middle_pip_flex", "ring_pip_flex", "little_pip_flex",
    "index_dip_flex", "middle_dip_flex", "ring_dip_flex", "little_dip_flex",
    "index_spread", "middle_spread", "ring_spread", "little_spread",
    "thumb_cmc_flex", "thumb_cmc_abduct", "thumb_mcp_flex", "thumb_ip_flex",
    "index_length", "middle_length", "ring_length", "little_length", "thumb_length",
    "palm_width", "palm_thickness", "scale",
)  # fmt: skip
NUM_PARAMS = len(PARAM_NAMES)

_MM = 1e-3  # the construction below is in millimetres (the silhouette's layout: hand_silhouette.py)

# --- skeleton layout (millimetres) -------------------------------------------------------
_MCP_BEHIND_WEB = 18.0  # the knuckle (MCP) joints sit this far proximal of the web line
_PHALANX_RATIO = (0.47, 0.29)  # proximal, middle phalanx as fractions of MCP-to-tip
_THUMB_CMC = (-20.0, 14.0)
_THENAR = (24.0, 6.0, 34.0)  # palm region following the thumb: depth, lateral reach, falloff (mm)
_THUMB_MCP_T, _THUMB_IP_T = 10.0, 38.0  # along the thumb axis from its attachment line
_THUMB_REST_TILT = -40.0  # degrees about +y: the thumb swings palmar (-z) at rest
_THUMB_REST_ROLL = 35.0  # degrees the thumb is rolled about its own axis at rest
_FLEX_PLANE_FAN = (0.5, 0.0, 0.0, 0.0)  # fraction of each finger's rest fan kept by its flexion plane
_PIVOT_DEPTH = 0.5  # joints sit this fraction of the local radius towards the palm side, so a
# bent joint folds less skin into itself on its inner side


@dataclasses.dataclass(frozen=True, eq=False)
class HandTemplate:
    """The rest hand and its skeleton.

    Attributes:
        vertices: ``(778, 3)`` float64 rest-pose positions in metres.
        faces: ``(1538, 3)`` int64 triangles, outward (counter-clockwise) orientation.
        joints: ``(16, 3)`` float64 joint positions (order :data:`JOINT_NAMES`).
        parents: ``(16,)`` int64 parent joint of each joint (``-1`` for the wrist).
        skin_weights: ``(778, 16)`` float64 LBS weights, rows sum to 1.
        wrist_boundary: ``(16,)`` int64 vertex ids of the open wrist loop, in loop order.
        flex_axes: ``(16, 3)`` float64 unit flexion axis of each joint (wrist: unused).
        spread_axes: ``(16, 3)`` float64 unit abduction axis of each joint (used at MCP and
            thumb CMC joints).
        chain_dirs: ``(5, 3)`` float64 unit rest direction of each finger (index, middle, ring,
            little, thumb), used to scale finger lengths.
        chain_coord: ``(5, 778)`` float64 per-vertex distance along each finger beyond its base
            joint (0 before it), times the vertex's membership of that finger.
        palm_weight: ``(778,)`` float64 skin weight of the wrist joint (the palm region), used to
            scale palm thickness.
    """

    vertices: np.ndarray
    faces: np.ndarray
    joints: np.ndarray
    parents: np.ndarray
    skin_weights: np.ndarray
    wrist_boundary: np.ndarray
    flex_axes: np.ndarray
    spread_axes: np.ndarray
    chain_dirs: np.ndarray
    chain_coord: np.ndarray
    palm_weight: np.ndarray


class HandParamsError(ValueError):
    """Pose/shape parameters with the wrong shape or non-finite values."""


# =====================================================================================
# 3D template and skeleton
# =====================================================================================


def _rodrigues(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about unit ``axis (..., 3)`` by ``angle (...)`` -> ``(..., 3, 3)``."""
    axis = np.broadcast_to(axis, np.shape(angle) + (3,))
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    C = 1 - c
    return np.stack(
        [
            np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], -1),
            np.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], -1),
            np.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], -1),
        ],
        -2,
    )


def _skin(
    verts: np.ndarray, joints: np.ndarray, parents: np.ndarray, weights: np.ndarray, rots: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Batched LBS. ``verts (N, V, 3)``, ``joints (N, J, 3)``, ``rots (N, J, 3, 3)`` local rotations
    about each joint -> posed vertices ``(N, V, 3)`` and posed joints ``(N, J, 3)``."""
    N, J = rots.shape[:2]
    A = np.empty((N, J, 3, 3))
    t = np.empty((N, J, 3))
    for j in range(J):  # parents precede children
        Rj, Jj = rots[:, j], joints[:, j]
        local_t = Jj - np.einsum("nab,nb->na", Rj, Jj)  # (N, 3)
        p = parents[j]
        if p < 0:
            A[:, j], t[:, j] = Rj, local_t
        else:
            A[:, j] = A[:, p] @ Rj
            t[:, j] = np.einsum("nab,nb->na", A[:, p], local_t) + t[:, p]
    At = np.concatenate([A.reshape(N, J, 9), t], -1)  # (N, J, 12)
    M = np.matmul(weights, At)  # (N, V, 12) blended affine maps
    M3 = M[..., :9].reshape(N, -1, 3, 3)  # (N, V, 3, 3)
    posed = (M3 * verts[:, :, None, :]).sum(-1) + M[..., 9:]  # (N, V, 3)
    posed_joints = np.einsum("njab,njb->nja", A, joints) + t
    return posed, posed_joints


def _finger_pivot(k: int, origin: np.ndarray, d2: np.ndarray, t_mcp: float) -> np.ndarray:
    """Joint ``t_mcp`` mm along finger ``k`` from its MCP, sunk towards the palm side."""
    r0 = _FINGER_RADIUS[k]
    t_cap = _FINGER_LENGTH[k] - 0.8 * r0
    t_web = t_mcp - _MCP_BEHIND_WEB
    rad = _PALM_R if t_web <= 0 else r0 * (1 - 0.2 * min(t_web, t_cap) / t_cap)
    return np.array([*(origin + t_web * d2), -_PIVOT_DEPTH * rad])


def _chain_weights(t: np.ndarray, knots: tuple[float, ...], widths: tuple[float, ...]) -> np.ndarray:
    """Weights ``(V, 4)`` of (parent, bone1, bone2, bone3) for an axial coordinate ``t (V,)``."""
    s = [_blend(t, k, w) for k, w in zip(knots, widths)]
    return np.stack([1 - s[0], s[0] - s[1], s[1] - s[2], s[2]], -1)


@functools.lru_cache(maxsize=1)
def hand_template() -> HandTemplate:
    """The rest-pose stand-in hand: geometry, skeleton and skinning weights (built once).

    Returns:
        A :class:`HandTemplate` with ``vertices (778, 3)``, ``faces (1538, 3)``,
        ``joints (16, 3)``, ``parents (16,)``, ``skin_weights (778, 16)`` and
        ``wrist_boundary (16,)``.
    """
    g, info = _build_silhouette()
    pts = np.stack(g.pts)  # (N2, 2) millimetres
    radius = np.asarray(g.radius)
    part = np.asarray(g.part)
    axial = np.asarray(g.axial)
    n2 = len(pts)

    # outline: 2D boundary; glued = outline minus the inner vertices of the wrist edge
    quads_as_tris = np.asarray(
        [(f[0], f[1], f[2]) for f in g.faces] + [(f[0], f[2], f[3]) for f in g.faces if len(f) == 4]
    )
    bnd = _boundary_edges(quads_as_tris)
    wrist_row = info["wrist_row"]
    wrist_inner = np.zeros(n2, dtype=bool)
    wrist_inner[wrist_row[1:-1]] = True
    glued = np.zeros(n2, dtype=bool)
    glued[bnd.ravel()] = True
    glued &= ~wrist_inner
    wrist_edges = {tuple(sorted(e)) for e in zip(wrist_row[:-1], wrist_row[1:])}
    seams = np.asarray([e for e in bnd if tuple(sorted(e)) not in wrist_edges])
    tris2 = _triangulate(g, glued, pts)  # (F2, 3), counter-clockwise seen from +z

    # inflate: distance to the glued outline, circles of radius R
    dist = _segment_distance(pts, pts[seams[:, 0]], pts[seams[:, 1]]).min(1)  # (N2,)
    dist[glued] = 0.0
    dd = np.minimum(dist, radius)
    h = np.sqrt(np.maximum(radius**2 - (radius - dd) ** 2, 0.0))
    # a flatter back and a fuller palm side on the palm, round fingers
    palmness = np.where(part < 0, 1.0, 0.0)
    finger_base = (part >= 0) & (axial < 20.0)
    palmness[finger_base] = 1 - _smoothstep(axial[finger_base] / 20.0)
    h_top = h * (1.0 - 0.12 * palmness)
    h_bot = h * (1.0 + 0.08 * palmness)

    # 3D vertices: dorsal copy of all 2D vertices, palmar copy of the non-glued ones
    bottom_of = np.full(n2, -1, dtype=np.int64)
    free = np.flatnonzero(~glued)
    bottom_of[free] = n2 + np.arange(len(free))
    bottom_of[glued] = np.flatnonzero(glued)
    top = np.column_stack([pts, h_top])
    bot = np.column_stack([pts[free], -h_bot[free]])
    verts = np.concatenate([top, bot])  # (V, 3) mm, flat rest pose
    faces = np.concatenate([tris2, bottom_of[tris2][:, ::-1]])  # top CCW from +z, bottom from -z
    wrist_boundary = np.concatenate([wrist_row, bottom_of[wrist_row[-2:0:-1]]]).astype(np.int64)

    # vertex -> 2D source point, for weights computed in the plane
    src = np.concatenate([np.arange(n2), free])
    vpart, vpts = part[src], pts[src]

    # --- skeleton --------------------------------------------------------------------
    joints = np.zeros((NUM_JOINTS, 3))
    parents = np.array([-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0, 13, 14], dtype=np.int64)
    flex_axes = np.zeros((NUM_JOINTS, 3))
    spread_axes = np.tile([0.0, 0.0, 1.0], (NUM_JOINTS, 1))
    weights = np.zeros((len(verts), NUM_JOINTS))
    chain_dirs = np.zeros((5, 3))
    chain_coord = np.zeros((5, len(verts)))
    z = np.array([0.0, 0.0, 1.0])

    # membership of palm vertices in each finger by column (fingers own whole columns,
    # neighbours share the crotch columns), fading out towards the wrist through the weights
    palm_ids = info["palm"]
    col_of = np.full(n2, np.nan)
    for row in range(palm_ids.shape[0]):
        col_of[palm_ids[row]] = np.arange(17)
    vcol = col_of[src]
    member = np.zeros((4, len(verts)))
    for k in range(4):
        knots_c = [4 * k - 1, 4 * k + 1, 4 * k + 3, 4 * k + 5]
        m = np.interp(vcol, knots_c, [0.0, 1.0, 1.0, 0.0], left=0.0, right=0.0)
        if k == 0:
            m = np.where(vcol <= 1, 1.0, m)
        if k == 3:
            m = np.where(vcol >= 15, 1.0, m)
        member[k] = np.where(vpart == -1, m, 0.0) + (vpart == k)
    member[:, vpart == -1] /= np.maximum(member[:, vpart == -1].sum(0), 1e-9)

    root_w = np.ones(len(verts))
    for k in range(4):
        origin, d2 = info["finger_frames"][k]
        d = np.array([d2[0], d2[1], 0.0])
        L = _FINGER_LENGTH[k] + _MCP_BEHIND_WEB
        knots = (0.0, _PHALANX_RATIO[0] * L, sum(_PHALANX_RATIO) * L)  # MCP, PIP, DIP from the MCP
        mcp, pip, dip = (_finger_pivot(k, origin, d2, t) for t in knots)
        j0 = 1 + 3 * k
        joints[j0 : j0 + 3] = [mcp, pip, dip]
        # flexion planes fan out less than the fingers, so curled fingertips keep their spacing
        # instead of converging (and colliding) near the palm
        e2, _ = _rot2(_FLEX_PLANE_FAN[k] * _FINGER_FAN[k])
        flex_axes[j0 : j0 + 3] = np.cross(z, [e2[0], e2[1], 0.0])
        t = (verts[:, :2] - mcp[:2]) @ d2  # (V,) along the finger from its MCP
        r = _FINGER_RADIUS[k]
        cw = _chain_weights(t, knots, (12.0, 0.75 * r, 0.65 * r))
        m = member[k]
        weights[:, j0 : j0 + 3] = m[:, None] * cw[:, 1:]
        root_w -= m * (1 - cw[:, 0])
        chain_dirs[k] = d
        chain_coord[k] = m * np.maximum(t, 0.0)

    # thumb: CMC inside the palm, MCP and IP along the strip; the thenar follows the CMC
    t_origin, d2 = info["thumb_frame"]
    d = np.array([d2[0], d2[1], 0.0])
    t_th = (vpts - t_origin) @ d2  # (V,) along the thumb from its attachment line
    lat = (vpts - t_origin) @ np.array([-d2[1], d2[0]])
    cmc = np.array([*_THUMB_CMC, -_PIVOT_DEPTH * _PALM_R])
    mcp = np.array([*(t_origin + _THUMB_MCP_T * d2), -_PIVOT_DEPTH * 0.95 * _THUMB_RADIUS])
    ip = np.array([*(t_origin + _THUMB_IP_T * d2), -_PIVOT_DEPTH * 0.85 * _THUMB_RADIUS])
    joints[13:16] = [cmc, mcp, ip]
    flex_axes[13:16] = np.cross(z, d)
    # the CMC turns in the palm's frame: in front of the palm about the palm's long axis (its
    # "spread" axis, like the rest swing) and palmar about the in-plane normal of the thumb
    spread_axes[13] = [0.0, 1.0, 0.0]
    in_thumb = (vpart == 4).astype(float)
    # thenar: palm vertices near the thumb's base, fading with distance into the palm
    depth, lat0, lat_w = _THENAR
    thenar = (vpart == -1) * (1 - _smoothstep((-t_th - 2.0) / depth)) * (1 - _smoothstep((np.abs(lat) - lat0) / lat_w))
    m_th = np.maximum(in_thumb, thenar)
    s_cmc = np.where(vpart == 4, 1.0, _smoothstep((t_th + _THENAR[0] + 2.0) / (_THENAR[0] + 2.0)))
    s_mcp = _blend(t_th, _THUMB_MCP_T, 7.0) * in_thumb
    s_ip = _blend(t_th, _THUMB_IP_T, 6.5) * in_thumb
    w_cmc = m_th * s_cmc
    weights[:, 13] = w_cmc - s_mcp
    weights[:, 14] = s_mcp - s_ip
    weights[:, 15] = s_ip
    root_w -= w_cmc
    chain_dirs[4] = d
    chain_coord[4] = in_thumb * np.maximum(t_th - _THUMB_MCP_T, 0.0)

    weights[:, 0] = np.maximum(root_w, 0.0)
    weights = np.maximum(weights, 0.0)
    weights /= weights.sum(1, keepdims=True)

    # --- rest pose: swing the thumb palmar and roll it (once, by LBS) -----------------
    rots = np.tile(np.eye(3), (1, NUM_JOINTS, 1, 1))
    tilt_axis = np.array([0.0, 1.0, 0.0])  # along the palm's radial edge
    R_rest = _rodrigues(tilt_axis, np.deg2rad(_THUMB_REST_TILT)) @ _rodrigues(d, np.deg2rad(_THUMB_REST_ROLL))
    rots[0, 13] = R_rest
    posed, posed_joints = _skin(verts[None], joints[None], parents, weights, rots)
    verts, joints = posed[0], posed_joints[0]
    flex_axes[14:16] = flex_axes[14:16] @ R_rest.T  # MCP and IP roll with the thumb
    chain_dirs[4] = R_rest @ chain_dirs[4]
    t_rest = (verts - joints[14]) @ chain_dirs[4]
    chain_coord[4] = in_thumb * np.maximum(t_rest, 0.0)

    tpl = HandTemplate(
        vertices=verts * _MM,
        faces=faces.astype(np.int64),
        joints=joints * _MM,
        parents=parents,
        skin_weights=weights,
        wrist_boundary=wrist_boundary,
        flex_axes=flex_axes,
        spread_axes=spread_axes,
        chain_dirs=chain_dirs,
        chain_coord=chain_coord * _MM,
        palm_weight=weights[:, 0].copy(),
    )
    for field in dataclasses.fields(tpl):
        getattr(tpl, field.name).setflags(write=False)
    if len(tpl.vertices) != NUM_VERTICES or len(tpl.faces) != NUM_FACES:
        raise RuntimeError(f"hand stand-in built {len(tpl.vertices)} vertices / {len(tpl.faces)} faces")
    log.debug("built hand stand-in template: %d vertices, %d faces", len(tpl.vertices), len(tpl.faces))
    return tpl


# =====================================================================================
# Sampling and posing
# =====================================================================================


def sample_hand_params(num: int, seed: int) -> np.ndarray:
    """Draw ``num`` pose/shape parameter vectors.

    Flexion follows a shared "grip" level per hand plus per-finger noise, with the distal joints
    coupled to the proximal ones, and ranges limited so fingers do not pass through each other
    or the palm (no tight fist): MCP -10..70 deg, PIP 0..85 deg, DIP 0..50 deg. Shape: finger lengths
    +-10 %, palm width +-8 %, palm thickness +-10 %, overall scale +-10 %.

    Args:
        num: number of hands.
        seed: seed of ``np.random.default_rng``.

    Returns:
        ``(num, 28)`` float32 parameters laid out as :data:`PARAM_NAMES`.
    """
    if num < 0:
        raise ValueError(f"num must be >= 0, got {num}")
    rng = np.random.default_rng(seed)
    deg = np.pi / 180
    grip = np.where(rng.random(num) < 0.2, rng.uniform(0, 0.15, num), rng.uniform(0, 1, num))  # (num,)
    curl = np.clip(grip[:, None] + rng.normal(0, 0.18, (num, 4)), 0, 1)  # (num, 4)
    mcp = np.clip(-10 + 80 * curl + rng.normal(0, 6, (num, 4)), -10, 70) * deg
    pip = np.clip(85 * curl + rng.normal(0, 8, (num, 4)), 0, 85) * deg
    dip = np.clip(0.6 * pip / deg + rng.normal(0, 5, (num, 4)), 0, 50) * deg
    spread_level = rng.uniform(-0.2, 1.0, (num, 1)) * (1 - 0.6 * curl.mean(1, keepdims=True))
    spread = spread_level * np.array([-9.0, -2.0, 6.0, 13.0]) + np.clip(rng.normal(0, 0.8, (num, 4)), -2, 2)
    for k in range(1, 4):  # neighbours close in by at most 1.5 deg on their rest fan
        spread[:, k] = np.maximum(spread[:, k], spread[:, k - 1] - 1.5)
    spread *= deg
    thumb = np.stack(
        [
            # the thumb stays clear of a curled index finger ("thumbs up" rather than a fist)
            rng.uniform(-10, 25, num) * (1 - 0.8 * curl[:, 0]),  # CMC swing in front of the palm
            rng.uniform(-15, 15 - 25 * curl[:, 0]),  # CMC palmar abduction
            rng.uniform(0, 40, num) * (1 - 0.5 * curl[:, 0]),  # MCP flexion
            rng.uniform(0, 55, num) * (1 - 0.4 * curl[:, 0]),  # IP flexion
        ],
        -1,
    ) * deg
    lengths = 1 + np.clip(rng.normal(0, 0.04, (num, 1)) + rng.normal(0, 0.025, (num, 5)), -0.1, 0.1)
    palm_w = rng.uniform(0.92, 1.08, (num, 1))
    palm_t = rng.uniform(0.9, 1.1, (num, 1))
    scale = rng.uniform(0.9, 1.1, (num, 1))
    params = np.concatenate([mcp, pip, dip, spread, thumb, lengths, palm_w, palm_t, scale], 1)
    return params.astype(np.float32)


def _check_params(params: np.ndarray) -> np.ndarray:
    params = np.asarray(params, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != NUM_PARAMS:
        raise HandParamsError(f"params must have shape (N, {NUM_PARAMS}), got {params.shape}")
    if not np.isfinite(params).all():
        raise HandParamsError("params contain non-finite values")
    return params


def pose_hands(params: np.ndarray, template: Optional[HandTemplate] = None, chunk: int = 256) -> np.ndarray:
    """Pose a batch of hands: shape the template, then skin it (vectorised over the batch).

    Args:
        params: ``(N, 28)`` parameters (:data:`PARAM_NAMES`).
        template: the template (default :func:`hand_template`).
        chunk: hands posed at once (bounds memory to about ``chunk * 0.2`` MB).

    Returns:
        ``(N, 778, 3)`` float32 vertex positions in metres.
    """
    params = _check_params(params)
    tpl = template if template is not None else hand_template()
    out = np.empty((len(params), len(tpl.vertices), 3), dtype=np.float32)
    for s in range(0, len(params), chunk):
        out[s : s + chunk] = _pose_chunk(params[s : s + chunk], tpl)
    return out


def _pose_chunk(p: np.ndarray, tpl: HandTemplate) -> np.ndarray:
    N = len(p)
    mcp, pip, dip, spread = p[:, 0:4], p[:, 4:8], p[:, 8:12], p[:, 12:16]
    thumb, lengths = p[:, 16:20], p[:, 20:25]
    palm_w, palm_t, scale = p[:, 25], p[:, 26], p[:, 27]

    # shape, in the rest frame: finger lengths along each finger, then palm width / thickness
    stretch = (lengths - 1)[:, :, None] * tpl.chain_coord[None]  # (N, 5, V)
    verts = tpl.vertices[None] + np.einsum("nkv,kc->nvc", stretch, tpl.chain_dirs)  # (N, V, 3)
    joints = np.repeat(tpl.joints[None], N, 0)  # (N, J, 3)
    for k, (j0, base) in enumerate([(1, 1), (4, 4), (7, 7), (10, 10), (13, 14)]):
        for j in range(j0, j0 + 3):
            if j < base:
                continue
            tj = (tpl.joints[j] - tpl.joints[base]) @ tpl.chain_dirs[k]
            joints[:, j] += (lengths[:, k] - 1)[:, None] * max(tj, 0.0) * tpl.chain_dirs[k]
    verts[..., 0] *= palm_w[:, None]
    joints[..., 0] *= palm_w[:, None]
    verts[..., 2] *= 1 + (palm_t[:, None] - 1) * tpl.palm_weight[None]

    # pose: local rotations about each joint
    rots = np.tile(np.eye(3), (N, NUM_JOINTS, 1, 1))
    fa, sa = tpl.flex_axes, tpl.spread_axes
    for k in range(4):
        j0 = 1 + 3 * k
        # spread is applied after flexion (about the palm normal), so it swings the curled finger
        rots[:, j0] = _rodrigues(sa[j0], -spread[:, k]) @ _rodrigues(fa[j0], mcp[:, k])
        rots[:, j0 + 1] = _rodrigues(fa[j0 + 1], pip[:, k])
        rots[:, j0 + 2] = _rodrigues(fa[j0 + 2], dip[:, k])
    rots[:, 13] = _rodrigues(sa[13], -thumb[:, 0]) @ _rodrigues(fa[13], thumb[:, 1])
    rots[:, 14] = _rodrigues(fa[14], thumb[:, 2])
    rots[:, 15] = _rodrigues(fa[15], thumb[:, 3])
    posed, _ = _skin(verts, joints, tpl.parents, tpl.skin_weights, rots)
    return posed * scale[:, None, None]  # scaled about the wrist joint (the origin)


def pose_hand(params: np.ndarray, template: Optional[HandTemplate] = None) -> np.ndarray:
    """Pose one hand.

    Args:
        params: ``(28,)`` parameters (:data:`PARAM_NAMES`); all zeros except the last 9 (scales)
            at 1 is the rest pose.
        template: the template (default :func:`hand_template`).

    Returns:
        ``(778, 3)`` float32 vertex positions in metres.
    """
    params = np.asarray(params)
    if params.shape != (NUM_PARAMS,):
        raise HandParamsError(f"params must have shape ({NUM_PARAMS},), got {params.shape}")
    return pose_hands(params[None], template)[0]


def rest_params() -> np.ndarray:
    """The ``(28,)`` float32 parameters of the rest pose (no flexion, unit scales)."""
    p = np.zeros(NUM_PARAMS, dtype=np.float32)
    p[20:] = 1.0
    return p


def generate_hands(num: int, seed: int) -> np.ndarray:
    """The stand-in dataset: ``num`` posed hands sharing :func:`hand_template`'s faces.

    Args:
        num: number of hands (the Hand split is 1554 train + 50 test).
        seed: seed of the pose/shape draw.

    Returns:
        ``(num, 778, 3)`` float32 vertex positions in metres.
    """
    return pose_hands(sample_hand_params(num, seed))
