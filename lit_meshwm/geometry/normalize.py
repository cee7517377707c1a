"""Unit-cube normalisation (the paper normalises meshes "to a unit cube") and its inverse."""
from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor


@dataclass(frozen=True)
class Normalization:
    """``pos_normalised = (pos - center) / scale``; undo with :meth:`denormalize`."""

    center: tuple[float, float, float]
    scale: float

    def normalize(self, pos: Tensor) -> Tensor:
        return (pos - pos.new_tensor(self.center)) / self.scale

    def denormalize(self, pos: Tensor) -> Tensor:
        return pos * self.scale + pos.new_tensor(self.center)


def normalize_unit_cube(pos: Tensor) -> tuple[Tensor, Normalization]:
    """Centre the bounding box at the origin and scale its longest side to 1 (``[-0.5, 0.5]^3``).

    Returns the normalised ``(N, 3)`` positions and the :class:`Normalization` that undoes it.
    """
    lo, hi = pos.min(0).values, pos.max(0).values  # (3,)
    center = (lo + hi) / 2
    scale = float((hi - lo).max())
    if not scale > 0:
        raise ValueError("cannot normalise a mesh whose bounding box has zero size")
    norm = Normalization((float(center[0]), float(center[1]), float(center[2])), scale)
    return norm.normalize(pos), norm
