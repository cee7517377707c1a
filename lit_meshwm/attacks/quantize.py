"""Coordinate quantisation (the benchmark's "2^b levels per axis over the bounding box")."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor

from lit_meshwm.attacks.base import Attack, replace


def check_integer_strength(name: str, strength: Tensor) -> None:
    """Raise a one-line ``ValueError`` if a strength that counts something is not an integer."""
    bad = strength != strength.round()
    if bool(bad.any()):
        raise ValueError(f"{name}: strength must be an integer, got {float(strength[bad][0])}")


def sample_integers(rng: tuple[float, float], num: int, generator: Optional[torch.Generator]) -> Tensor:
    """``(num,)`` integers uniform on ``{lo, ..., hi}`` (as floats)."""
    lo, hi = int(round(rng[0])), int(round(rng[1]))
    return torch.randint(lo, hi + 1, (num,), generator=generator).float()


def segment_min_max(pos: Tensor, batch: Tensor, num_graphs: int) -> tuple[Tensor, Tensor]:
    """Per-mesh bounding box ``(B, 3), (B, 3)`` of ``pos (N, 3)``."""
    index = batch.unsqueeze(-1).expand_as(pos)  # (N, 3)
    lo = pos.new_full((num_graphs, 3), float("inf")).scatter_reduce(0, index, pos, "amin")
    hi = pos.new_full((num_graphs, 3), float("-inf")).scatter_reduce(0, index, pos, "amax")
    return lo, hi


class Quantization(Attack):
    r"""Quantise each coordinate to ``2^b`` levels spanning the mesh's own bounding box.

    Per mesh and axis, the box :math:`[m, M]` is cut into :math:`2^b` cells of width
    :math:`\Delta = (M - m) / 2^b`; each coordinate moves to the centre of its cell,
    :math:`x' = m + (\lfloor (x - m) / \Delta \rfloor + \tfrac12)\Delta` (the maximum goes to the
    last cell; an axis of zero extent is left as it is). So at most :math:`2^b` distinct values per
    axis and :math:`|x' - x| \le \Delta / 2`.
    ``b`` is an integer: training draws it uniformly from ``{b_min, ..., b_max}``.

    Differentiable through a straight-through estimator: the forward pass is quantised, the
    gradient with respect to ``pos`` is the identity.

    Args:
        bits (tuple[int, int]): range of the number of bits per coordinate. (default: ``(7, 11)``)
    """

    strength_name = "bits"

    def __init__(self, bits: tuple[int, int] = (7, 11)):
        super().__init__(bits)
        lo, hi = self.range
        if lo != round(lo) or hi != round(hi) or not 1 <= lo <= hi <= 30:
            raise ValueError(f"Quantization: bits must be integers in [1, 30], got {self.range}")

    def sample_strength(self, num_graphs: int, generator: Optional[torch.Generator] = None) -> Tensor:
        return sample_integers(self.range, num_graphs, generator)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        check_integer_strength(self.name, strength)
        if bool((strength < 1).any()):
            raise ValueError(f"Quantization: bits must be >= 1, got {float(strength.min())}")
        pos = mesh.pos
        x = pos.detach()
        lo, hi = segment_min_max(x, batch, num_graphs)  # (B, 3)
        levels = torch.pow(2.0, strength).to(x.dtype).unsqueeze(-1)  # (B, 1)
        step = (hi - lo) / levels  # (B, 3)
        lo, step, levels = lo[batch], step[batch], levels[batch]  # (N, 3), (N, 3), (N, 1)
        flat = step == 0  # (N, 3) a degenerate axis keeps its single value
        safe = torch.where(flat, torch.ones_like(step), step)
        cell = torch.minimum(torch.floor((x - lo) / safe), levels - 1)  # (N, 3) in {0, ..., 2^b - 1}
        q = torch.where(flat, x, lo + (cell + 0.5) * step)  # (N, 3)
        return replace(mesh, pos=q + (pos - x))  # straight-through: value q exactly, d pos_q / d pos = I

    def extra_repr(self) -> str:
        return f"bits=({int(self.range[0])}, {int(self.range[1])})"


__all__ = ["Quantization", "check_integer_strength", "sample_integers", "segment_min_max"]
