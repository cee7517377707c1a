"""Geometric attack layers: identity and rotation."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor
from torch_geometric.data import Data

from lit_meshwm.attacks.base import DEG, Attack, _rand, graph_ids, replace


class Identity(Attack):
    """No attack (keeps the clean-mesh accuracy in the training mix)."""

    def __init__(self):
        super().__init__((0.0, 0.0))

    def apply(self, mesh, strength, batch, num_graphs, generator):
        return replace(mesh)

    def extra_repr(self) -> str:
        return ""


def rotation_matrices(angles: Tensor) -> Tensor:
    """``(B, 3)`` Euler angles in radians (about x, then y, then z) -> ``(B, 3, 3)`` ``Rz Ry Rx``."""
    cx, cy, cz = torch.cos(angles).unbind(-1)
    sx, sy, sz = torch.sin(angles).unbind(-1)
    one, zero = torch.ones_like(cx), torch.zeros_like(cx)
    rx = torch.stack([one, zero, zero, zero, cx, -sx, zero, sx, cx], -1).view(-1, 3, 3)
    ry = torch.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], -1).view(-1, 3, 3)
    rz = torch.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], -1).view(-1, 3, 3)
    return rz @ ry @ rx


class Rotation(Attack):
    r"""Rotation about the origin (meshes are centred by the unit-cube normalisation).

    Training: each mesh gets per-axis angles :math:`\theta_x, \theta_y, \theta_z \sim U[-\theta, \theta]`
    with :math:`\theta` = ``max(degrees)`` (the paper's supplement, :math:`\theta = 15^\circ`).
    Evaluation with ``strength=s``: every axis is rotated by exactly ``s`` degrees with a random sign.

    Args:
        degrees (tuple[float, float]): range of the per-axis angle magnitude. (default: ``(0, 15)``)
    """

    strength_name = "degrees"

    def __init__(self, degrees: tuple[float, float] = (0.0, 15.0)):
        super().__init__(degrees)

    def forward(self, mesh: Data, strength: Optional[float] = None, generator: Optional[torch.Generator] = None):
        batch, num_graphs = graph_ids(mesh)
        pos = mesh.pos
        lo, hi = self.range
        if strength is None:  # magnitudes ~U[lo, hi], random signs: U[-hi, hi] when lo = 0
            mag = lo + (hi - lo) * _rand((num_graphs, 3), generator, pos)
        else:
            mag = torch.full((num_graphs, 3), float(strength), dtype=pos.dtype, device=pos.device)
        sign = torch.where(_rand((num_graphs, 3), generator, pos) < 0.5, -1.0, 1.0).to(pos.dtype)
        rot = rotation_matrices(mag * sign * DEG)  # (B, 3, 3)
        pos_atk = torch.einsum("nij,nj->ni", rot[batch], pos)  # (N, 3)
        return replace(mesh, pos=pos_atk)
