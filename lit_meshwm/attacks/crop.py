"""Cropping attack layer (the paper's supplement)."""
from __future__ import annotations

import math

import torch
from torch import Tensor

from lit_meshwm.attacks.base import Attack, _rand, keep_vertices


class Cropping(Attack):
    r"""Cut a mesh with a plane and keep a ratio :math:`\beta_c \sim U[\beta, 1]` of its vertices.

    Per mesh: normalise to the unit cube; take the farthest vertex (from the centre) in the negative
    octant and in the positive octant (falling back to the extremes of :math:`x + y + z` when an
    octant is empty); cut with a plane perpendicular to the line joining them, placed so that
    :math:`\lceil \beta_c N \rceil` vertices stay, on a side chosen at random. The output is a smaller
    mesh with re-indexed faces and edges; gradients flow through the kept vertices.

    Args:
        keep (tuple[float, float]): range of the keep ratio. (default: ``(0.8, 1.0)``)
    """

    changes_topology = True
    strength_name = "keep"

    def __init__(self, keep: tuple[float, float] = (0.8, 1.0)):
        super().__init__(keep)
        if not 0.0 < self.range[0] <= self.range[1] <= 1.0:
            raise ValueError(f"Cropping: keep ratios must lie in (0, 1], got {self.range}")

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos.detach()
        flip = _rand((num_graphs,), generator, pos) < 0.5
        keep = torch.zeros(pos.size(0), dtype=torch.bool, device=pos.device)
        ptr = torch.cat([batch.new_zeros(1), torch.cumsum(torch.bincount(batch, minlength=num_graphs), 0)])
        for g in range(num_graphs):
            lo_i, hi_i = int(ptr[g]), int(ptr[g + 1])
            if hi_i > lo_i:
                keep[lo_i:hi_i] = crop_mask(pos[lo_i:hi_i], float(strength[g]), bool(flip[g]))
        return keep_vertices(mesh, keep)


def crop_mask(pos: Tensor, keep: float, flip: bool = False) -> Tensor:
    """``(n,)`` bool: the vertices of one mesh ``pos (n, 3)`` that :class:`Cropping` keeps at ratio
    ``keep`` on the side ``flip`` (see the class docstring)."""
    n = pos.size(0)
    lo, hi = pos.min(0).values, pos.max(0).values
    p = (pos - (lo + hi) / 2) / (hi - lo).max().clamp(min=1e-12)  # (n, 3) in the unit cube
    norm = p.norm(dim=-1)
    neg, posi = (p < 0).all(-1), (p > 0).all(-1)
    s = p.sum(-1)
    a = p[torch.where(neg, norm, -1.0).argmax()] if neg.any() else p[s.argmin()]
    b = p[torch.where(posi, norm, -1.0).argmax()] if posi.any() else p[s.argmax()]
    t = (p - a) @ (b - a)  # (n,) position along the line
    if flip:
        t = -t
    k = min(n, max(1, math.ceil(keep * n - 1e-6)))
    mask = torch.zeros(n, dtype=torch.bool, device=pos.device)
    mask[torch.topk(t, k, largest=False).indices] = True
    return mask
