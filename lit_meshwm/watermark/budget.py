"""The distortion budget of an embedding, and the distortion a mark costs on the user's own mesh.

A budget is what a user asks for: a preset or an MRMS, as a fraction of the mesh's bounding-box
diagonal (the mesh watermarking benchmark's convention, METRO's MRMS)::

    preset      MRMS / diagonal   channels
    invisible   2.7e-4            keyed pose-invariant spectral channel + keyed coordinate lattice (default)
    balanced    1e-3              the same channels, four times the amplitude
    robust      (none)            the trained networks with informed embedding, the spectral channel of
                                  the connectivity, the lattice: the pipeline of the paper's protocol,
                                  robust to cropping and remeshing, and visible (MRMS 7-9e-3 measured)

A numeric budget (``0 < mrms <= 0.01``) runs the invisible channels at that MRMS. Every channel of a
numeric or preset budget fits inside it, and an embedding that would turn face normals by more than
``max_normal_deg`` at the 99th percentile (5 deg for ``invisible`` and numbers up to 3e-4, 10 deg above
and for ``balanced``) or by more than ``max_mean_normal_deg`` on average (1 deg and 2 deg), or fold a
face (over 90 deg), is made weaker until it does not.

:func:`measure_distortion` is what ``meshwm embed`` reports: in the mesh's own units, relative to the
diagonal, computed from the vertex displacement (no surface sampling, milliseconds):

- ``mrms_diag``: the area-weighted RMS over the surface of the displacement's component along the
  original face normals (each face integrated exactly, the displacement linear on it): to first order
  the RMS surface-to-surface distance that METRO (and ``tools/distortion.py``) samples;
- ``hd_diag``: the largest vertex displacement, an upper bound of the Hausdorff distance;
- ``ndev_mean``, ``ndev_p99`` (degrees): the change of each face's normal; ``flipped``: faces turned by
  more than 90 degrees.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from lit_meshwm.geometry.mesh import cross3, face_corners

__all__ = ["BUDGETS", "Budget", "DistortionMeter", "face_normals_np", "measure_distortion", "resolve_budget"]

MAX_NUMERIC_BUDGET = 0.01
UNFOLD_ROUNDS = 3  # rounds of putting back the corners of the faces a mark folded over (DistortionMeter.unfold)


@dataclass(frozen=True)
class Budget:
    """A distortion budget: ``name`` (a preset or ``"custom"``) and ``mrms`` (fraction of the diagonal;
    ``None`` for ``robust``, which has none), ``max_normal_deg`` and ``max_mean_normal_deg`` (99th
    percentile and mean of the face-normal change the invisible channels may reach)."""

    name: str
    mrms: Optional[float]
    max_normal_deg: float = 5.0
    max_mean_normal_deg: float = 1.0

    def admits(self, distortion: dict) -> bool:
        """Whether a :func:`measure_distortion` fits: MRMS, the normal change's 99th percentile and mean,
        and no face folded."""
        assert self.mrms is not None  # only the invisible channels are budgeted
        return (distortion["mrms_diag"] <= self.mrms and distortion["ndev_p99"] <= self.max_normal_deg
                and distortion["ndev_mean"] <= self.max_mean_normal_deg and distortion["flipped"] == 0)

    @property
    def invisible_channels(self) -> bool:
        """Whether the mark is written by the budgeted channels (not the robust networks)."""
        return self.mrms is not None


BUDGETS = {
    "invisible": Budget("invisible", 2.7e-4),
    "balanced": Budget("balanced", 1e-3, max_normal_deg=10.0, max_mean_normal_deg=2.0),
    "robust": Budget("robust", None),
}


def resolve_budget(budget: Union[str, float, Budget, None]) -> Budget:
    """A :class:`Budget` from a preset name, an MRMS fraction (``0 < x <= 0.01``, also as a string)
    or a :class:`Budget`; ``None``: ``invisible``.

    Raises:
        ValueError: unknown preset, or a number outside ``(0, 0.01]``.
    """
    if budget is None:
        return BUDGETS["invisible"]
    if isinstance(budget, Budget):
        return budget
    if isinstance(budget, str) and budget.strip().lower() in BUDGETS:
        return BUDGETS[budget.strip().lower()]
    try:
        value = float(budget)
    except (TypeError, ValueError):
        raise ValueError(f"budget: expected one of {', '.join(BUDGETS)} or an MRMS fraction of the "
                         f"diagonal in (0, {MAX_NUMERIC_BUDGET:g}], got {budget!r}") from None
    if not 0.0 < value <= MAX_NUMERIC_BUDGET:
        raise ValueError(f"budget: an MRMS fraction of the diagonal must be in (0, {MAX_NUMERIC_BUDGET:g}], "
                         f"got {budget!r}")
    low = value <= 3e-4
    return Budget("custom", value, max_normal_deg=5.0 if low else 10.0, max_mean_normal_deg=1.0 if low else 2.0)


def face_normals_np(x: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(unit normals (F, 3), areas (F,))`` of ``x (V, 3)``, ``faces (F, 3)`` in numpy; degenerate faces
    get a zero normal (the torch version for training is :func:`lit_meshwm.geometry.face_normals`)."""
    corners = face_corners(x, faces)  # (3, 3, F)
    n, norm = cross3(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return (n / np.maximum(norm, 1e-300)).T, norm / 2.0


class DistortionMeter:
    """:func:`measure_distortion` against one ``original (V, 3)`` on ``faces (F, 3)``, for many marked
    versions: the original's normals, areas, edges and diagonal are computed once (the embedder measures
    every step it tries), and each version's displacement is gathered at the faces' corners once."""

    def __init__(self, original: np.ndarray, faces: np.ndarray, diag: Optional[float] = None):
        self.x = np.asarray(original, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.used = np.zeros(len(self.x), dtype=bool)  # the vertices in faces (a mask: no sort)
        self.used[self.faces.ravel()] = True
        if diag is None:
            used = self.x[self.used]
            diag = float(np.linalg.norm(used.max(0) - used.min(0))) if len(used) else 0.0
        self.diag = max(float(diag), 1e-300)
        self.ft = np.ascontiguousarray(self.faces.T)  # (3, F)
        corners = face_corners(self.x, self.faces)  # (3, 3, F)
        self.e1, self.e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]  # (3, F) edges from corner 0
        n0, norm0 = cross3(self.e1, self.e2)
        self.n0t = n0 / np.maximum(norm0, 1e-300)  # (3, F) unit normals
        self.area = norm0 / 2.0
        self.total = float(self.area.sum())
        self.ok0 = norm0 > 0.5e-300  # not degenerate (a unit normal, not a zero one)

    def _normals(self, marked: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(displacement (3, V), its value at the corners (3 components, 3 corners, F), marked normals
        (3, F) unnormalised and their norms (F,))``."""
        d = np.ascontiguousarray((np.asarray(marked, dtype=np.float64) - self.x).T)  # (3, V)
        dc = np.take(d, self.ft, axis=1)  # (3, 3, F)
        n1, norm1 = cross3(self.e1 + dc[:, 1] - dc[:, 0], self.e2 + dc[:, 2] - dc[:, 0])
        return d, dc, n1, norm1

    def folded(self, marked: np.ndarray) -> np.ndarray:
        """The faces ``(F,)`` bool that ``marked (V, 3)`` turns by more than 90 deg (``flipped``)."""
        _, _, n1, norm1 = self._normals(marked)
        return self.ok0 & (norm1 > 0.5e-300) & ((self.n0t * n1).sum(0) < 0.0)

    def unfold(self, marked: np.ndarray, fallback: np.ndarray, rounds: int = UNFOLD_ROUNDS) -> np.ndarray:
        """``marked (V, 3)`` with the corners of the faces it folds put back at ``fallback (V, 3)``, up to
        ``rounds`` times (putting a corner back can fold a neighbouring face); a copy when any moved."""
        for _ in range(int(rounds)):
            folded = self.folded(marked)
            if not folded.any():
                break
            corners = np.unique(self.faces[folded])
            marked = marked.copy()
            marked[corners] = fallback[corners]
        return marked

    def __call__(self, marked: np.ndarray) -> dict:
        d, dc, n1, norm1 = self._normals(marked)
        n0 = self.n0t
        e = dc[0] * n0[0] + dc[1] * n0[1] + dc[2] * n0[2]  # (3 corners, F): normal component at each corner
        mean_sq = (e[0] ** 2 + e[1] ** 2 + e[2] ** 2 + e[0] * e[1] + e[1] * e[2] + e[2] * e[0]) / 6.0  # (F,)
        mrms = float(np.sqrt((mean_sq * self.area).sum() / self.total)) if self.total > 0 else 0.0
        ok = self.ok0 & (norm1 > 0.5e-300)
        cos = (n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2]) / np.maximum(norm1, 1e-300)
        angle = np.degrees(np.arccos(np.clip(cos[ok], -1.0, 1.0)))
        moved = (d * d).sum(0)[self.used]
        return {
            "mrms_diag": mrms / self.diag,
            "hd_diag": float(np.sqrt(moved.max())) / self.diag if len(moved) else 0.0,
            "ndev_mean": float(angle.mean()) if len(angle) else 0.0,
            "ndev_p99": float(np.percentile(angle, 99)) if len(angle) else 0.0,
            "flipped": int((angle > 90.0).sum()),
        }


def measure_distortion(original: np.ndarray, marked: np.ndarray, faces: np.ndarray,
                       diag: Optional[float] = None) -> dict:
    """Distortion of ``marked (V, 3)`` against ``original (V, 3)`` on ``faces (F, 3)`` (see the module
    docstring): ``mrms_diag``, ``hd_diag``, ``ndev_mean``, ``ndev_p99``, ``flipped``.

    Args:
        diag: The bounding-box diagonal to divide by (default: of the vertices in ``faces``).
    """
    return DistortionMeter(original, faces, diag)(marked)
