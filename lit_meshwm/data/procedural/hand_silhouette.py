"""The Hand stand-in's 2D silhouette: the quad grid of a flat right hand, in millimetres.

Steps 1 and 2 of the construction in :mod:`lit_meshwm.data.procedural.hand`: a palm block, four finger
strips with half-disk (Coons patch) tips, a thumb strip and a wrist stub in the ``z = 0`` plane
(:func:`_build_silhouette`), the layout constants that size them, and the planar helpers that
triangulate the grid without joining two outline vertices and measure distances to the outline.
"""
from __future__ import annotations

from typing import Any, overload

import numpy as np

# --- silhouette layout (millimetres) -------------------------------------------------------
_PALM_ROWS = 11  # palm cells along y
_STUB_ROWS = 2  # wrist stub cells along y (its last row is the open wrist edge)
_STUB_LENGTH = 16.0
_FINGER_WIDTH = (21.0, 21.0, 20.0, 17.5)  # web-to-web width of index, middle, ring, little
_FINGER_ROWS = (10, 11, 10, 8)  # rows along each finger strip
_FINGER_LENGTH = (72.0, 80.0, 75.0, 60.0)  # web line to tip
_FINGER_RADIUS = (9.8, 10.0, 9.5, 8.3)  # proximal radius; tapers to 80 % at the tip
_FINGER_FAN = (-6.0, 0.0, 5.0, 11.0)  # rest direction, degrees from +y towards +x
_WEB_Y = (96.0, 102.0, 102.0, 97.0, 86.0)  # y of the web line at columns 0, 4, 8, 12, 16
_PALM_BASE_X = (-35.0, -26.0, 26.0, 35.0)  # x of palm bottom columns 0, 4, 12, 16
_THUMB_ROWS = 9
_THUMB_ATTACH = (2, 6)  # palm rows where the thumb strip meets the palm's radial side
_THUMB_LENGTH = 66.0
_THUMB_RADIUS = 11.0
_THUMB_ANGLE = 48.0  # degrees from +y towards -x
_PALM_R = 12.5  # inflation radius (half-thickness) of the palm
_STUB_R = 16.0
_HEEL_RISE = 8.0  # the palm's proximal corners sit this much above the wrist crease


# =====================================================================================
# 2D silhouette grid
# =====================================================================================


@overload
def _smoothstep(x: float) -> float: ...
@overload
def _smoothstep(x: np.ndarray) -> np.ndarray: ...
def _smoothstep(x: Any) -> Any:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _blend(t: np.ndarray, center: float, half_width: float) -> np.ndarray:
    """0 well before ``center``, 1 well after, a smooth ramp over ``center +- half_width``."""
    return _smoothstep((t - center + half_width) / (2.0 * half_width))


def _rot2(deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction ``deg`` degrees from +y towards +x, and its left normal (towards -x)."""
    a = np.deg2rad(deg)
    d = np.array([np.sin(a), np.cos(a)])
    return d, np.array([-d[1], d[0]])


class _Grid2D:
    """Accumulates 2D vertices, quads/triangles and per-vertex tags."""

    def __init__(self) -> None:
        self.pts: list[np.ndarray] = []
        self.faces: list[tuple[int, ...]] = []
        self.radius: list[float] = []  # inflation radius R
        self.part: list[int] = []  # -1 palm, -2 stub, 0..3 fingers, 4 thumb
        self.axial: list[float] = []  # distance along the part's axis from its attachment

    def add(self, p: np.ndarray, radius: float, part: int, axial: float = 0.0) -> int:
        self.pts.append(np.asarray(p, dtype=np.float64))
        self.radius.append(radius)
        self.part.append(part)
        self.axial.append(axial)
        return len(self.pts) - 1

    def strip(self, rows: list[list[int]]) -> None:
        """Quads between consecutive rows of equal length."""
        for a, b in zip(rows[:-1], rows[1:]):
            for i in range(len(a) - 1):
                self.faces.append((a[i], a[i + 1], b[i + 1], b[i]))


def _cap_rows(
    center: np.ndarray, d: np.ndarray, n: np.ndarray, rho: float, tip_count: int
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The two rows of a half-disk fingertip (a Coons patch on the cap's half-disk).

    Returns the middle row (5 points, its ends on the side arcs) and the tip row (``tip_count``
    points on the frontal arc); the cap's base row (5 points on the diameter) is the caller's.
    ``n`` points to the strip's ``i = 0`` side.
    """

    def arc(psi: float) -> np.ndarray:  # psi from d towards n
        return center + rho * (np.cos(psi) * d + np.sin(psi) * n)

    beta = np.deg2rad(45.0)
    x = -np.cos(np.pi * np.arange(5) / 4)  # -1 .. 1, cosine spaced (i = 0 at +n side -> x=-1)
    base = [center - rho * xi * n for xi in x]
    tip5 = [arc(beta * (-xi)) for xi in x]
    s = 0.5
    side0, side1 = arc(np.pi / 2 - s * (np.pi / 2 - beta)), arc(-np.pi / 2 + s * (np.pi / 2 - beta))
    mid = []
    for i, u in enumerate(np.linspace(0.0, 1.0, 5)):
        # Coons patch: ruled in s between base/tip plus ruled in u between the side arcs, minus
        # the bilinear corner term
        ruled_s = (1 - s) * base[i] + s * tip5[i]
        ruled_u = (1 - u) * side0 + u * side1
        corners = (1 - u) * ((1 - s) * base[0] + s * tip5[0]) + u * ((1 - s) * base[4] + s * tip5[4])
        mid.append(ruled_s + ruled_u - corners)
    tip = [arc(beta * (1 - 2 * k / (tip_count - 1))) for k in range(tip_count)]
    return mid, tip


def _build_silhouette() -> tuple[_Grid2D, dict[str, Any]]:
    """The 2D hand grid (millimetres) and the vertex ids/frames the skeleton needs."""
    g = _Grid2D()
    H = _PALM_ROWS
    web_cols = np.array([0, 4, 8, 12, 16], dtype=float)
    web_y = np.interp(np.arange(17), web_cols, _WEB_Y)
    top_x = np.concatenate([[0.0], np.cumsum(np.repeat(np.array(_FINGER_WIDTH) / 4, 4))])
    top_x -= top_x[-1] / 2  # (17,) web-line x of each palm column
    base_x = np.interp(np.arange(17), [0, 4, 12, 16], _PALM_BASE_X)
    # the heel of the hand rounds up into the wrist beside the stub
    heel = _HEEL_RISE * (np.clip(4 - np.arange(17), 0, 4) ** 2 + np.clip(np.arange(17) - 12, 0, 4) ** 2) / 16

    # palm: rows r = 0 (wrist crease, y = 0) .. H (web line)
    palm = np.zeros((H + 1, 17), dtype=int)
    for r in range(H + 1):
        f = r / H
        for c in range(17):
            x = (1 - f) * base_x[c] + f * top_x[c]
            if c == 16:  # hypothenar bulge on the ulnar side
                x += 3.0 * np.sin(np.pi * f)
            elif c == 15:
                x += 1.5 * np.sin(np.pi * f)
            y = f * web_y[c] + (1 - f) * heel[c]
            R = _PALM_R + (_STUB_R - _PALM_R) * (1 - _smoothstep(y / 35.0))
            palm[r, c] = g.add(np.array([x, y]), R, -1, axial=y)
    for r in range(H):
        for c in range(16):
            g.faces.append((palm[r, c], palm[r, c + 1], palm[r + 1, c + 1], palm[r + 1, c]))

    # fingers on the web line
    finger_rows: list[list[list[int]]] = []
    finger_frames = []
    for k in range(4):
        cols = list(range(4 * k, 4 * k + 5))
        row0 = [int(palm[H, c]) for c in cols]
        p0 = np.array(g.pts[row0[0]])
        p4 = np.array(g.pts[row0[-1]])
        origin = (p0 + p4) / 2
        d, n = _rot2(_FINGER_FAN[k])
        L, rows_k, r0 = _FINGER_LENGTH[k], _FINGER_ROWS[k], _FINGER_RADIUS[k]
        rho = 0.8 * r0
        t_cap = L - rho
        n_cyl = rows_k - 2  # rows 1 .. n_cyl are cylinder rows, the last one at t_cap
        rows = [row0]
        x = -np.cos(np.pi * np.arange(5) / 4)
        for j in range(1, n_cyl + 1):
            t = t_cap * j / n_cyl
            rad = r0 * (1 - 0.2 * t / t_cap)
            R = rad + (_PALM_R - rad) * (1 - _smoothstep(t / 14.0))
            # i = 0 on the +n (radial, -x) side, so rows run with the palm columns
            ideal = [origin + t * d - rad * xi * n for xi in x]
            w = _smoothstep(t / (1.6 * t_cap / n_cyl))
            row = []
            for i in range(5):
                straight = g.pts[row0[i]] + t * d
                row.append(g.add((1 - w) * straight + w * ideal[i], R, k, axial=t))
            rows.append(row)
        mid, tip = _cap_rows(origin + t_cap * d, d, n, rho, 5)
        rows.append([g.add(p, rho, k, axial=t_cap + 0.5 * rho) for p in mid])
        g.strip(rows)
        tip_ids = [g.add(p, rho, k, axial=L) for p in tip]
        g.strip([rows[-1], tip_ids])
        rows.append(tip_ids)
        finger_rows.append(rows)
        finger_frames.append((origin, d))

    # thumb on the radial side (palm column 0, rows a .. b)
    a, b = _THUMB_ATTACH
    row0 = [int(palm[r, 0]) for r in range(b, a - 1, -1)]  # distal to proximal
    attach = np.array([g.pts[i] for i in row0])
    t_origin = attach.mean(0)
    d, n = _rot2(-_THUMB_ANGLE)
    n = -n  # i = 0 on the distal side (row0 runs distal to proximal)
    L, r0 = _THUMB_LENGTH, _THUMB_RADIUS
    rho = 0.78 * r0
    t_cap = L - rho
    n_cyl = _THUMB_ROWS - 2
    rows = [row0]
    x = -np.cos(np.pi * np.arange(5) / 4)
    for j in range(1, n_cyl + 1):
        t = t_cap * j / n_cyl
        rad = r0 * (1 - 0.22 * t / t_cap)
        R = rad + (_PALM_R - rad) * (1 - _smoothstep(t / 16.0))
        ideal = [t_origin + t * d - rad * xi * n for xi in x]
        w = _smoothstep(t / (2.2 * t_cap / n_cyl))
        row = []
        for i in range(5):
            straight = attach[i] + t * d
            row.append(g.add((1 - w) * straight + w * ideal[i], R, 4, axial=t))
        rows.append(row)
    mid, tip = _cap_rows(t_origin + t_cap * d, d, n, rho, 6)
    rows.append([g.add(p, rho, 4, axial=t_cap + 0.5 * rho) for p in mid])
    g.strip(rows)
    tip_ids = [g.add(p, rho, 4, axial=L) for p in tip]
    # 5 -> 6 fan that never joins two outline vertices by an inner edge
    pr, q = rows[-1], tip_ids
    g.faces += [
        (pr[0], pr[1], q[0]), (pr[1], q[1], q[0]), (pr[1], pr[2], q[1]),
        (pr[2], q[2], q[1]), (pr[2], q[3], q[2]), (pr[2], pr[3], q[3]),
        (pr[3], q[4], q[3]), (pr[3], q[5], q[4]), (pr[3], pr[4], q[5]),
    ]  # fmt: skip
    thumb_frame = (t_origin, d)

    # wrist stub below the palm (columns 4 .. 12), its last row is the open wrist edge
    stub_rows = [[int(palm[0, c]) for c in range(4, 13)]]
    for j in range(1, _STUB_ROWS + 1):
        y = -_STUB_LENGTH * j / _STUB_ROWS
        row = []
        for i, c in enumerate(range(4, 13)):
            x0 = g.pts[stub_rows[0][i]][0]
            row.append(g.add(np.array([x0 * (1 + 0.02 * j), y]), _STUB_R, -2, axial=y))
        stub_rows.append(row)
    g.strip(stub_rows)

    info = {
        "palm": palm,
        "fingers": finger_rows,
        "finger_frames": finger_frames,
        "thumb_frame": thumb_frame,
        "wrist_row": stub_rows[-1],
    }
    return g, info


def _triangulate(g: _Grid2D, glued: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Split quads along a diagonal that does not join two glued (outline) vertices."""
    tri_list = []
    for f in g.faces:
        if len(f) == 3:
            tri_list.append(f)
            continue
        a, b, c, d = f
        ok_ac = not (glued[a] and glued[c])
        ok_bd = not (glued[b] and glued[d])
        if ok_ac and (not ok_bd or np.linalg.norm(pts[a] - pts[c]) <= np.linalg.norm(pts[b] - pts[d])):
            tri_list += [(a, b, c), (a, c, d)]
        else:
            tri_list += [(a, b, d), (b, c, d)]
    tris = np.asarray(tri_list, dtype=np.int64)
    e1, e2 = pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    flip = area < 0
    tris[flip] = tris[flip][:, ::-1]
    return tris


def _boundary_edges(tris: np.ndarray) -> np.ndarray:
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    key = np.sort(e, axis=1)
    uniq, count = np.unique(key, axis=0, return_counts=True)
    return uniq[count == 1]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``(N, 2)`` to segments ``(S, 2) -> (N, S)``."""
    ab = b - a  # (S, 2)
    ap = p[:, None] - a[None]  # (N, S, 2)
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(ap - t[..., None] * ab, axis=-1)
