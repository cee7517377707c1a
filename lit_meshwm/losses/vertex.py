"""Vertex loss :math:`l_m`."""
from __future__ import annotations

from torch import Tensor


def vertex_mse(pos: Tensor, pos_w: Tensor) -> Tensor:
    r""":math:`l_m = \frac{1}{N}\sum_i \|v_i - v_i'\|_2^2` over all vertices of the batch (squared
    distance summed over xyz, averaged over vertices)."""
    return (pos_w - pos).pow(2).sum(-1).mean()
