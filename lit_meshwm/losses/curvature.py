"""Curvature-consistency loss :math:`l_{cur}` (the paper's Eqs. 5-7)."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor

from lit_meshwm.geometry import vertex_normals


def vertex_curvature(pos: Tensor, face: Tensor, edge_index: Tensor, normals: Optional[Tensor] = None) -> Tensor:
    r"""Per-vertex curvature :math:`cur(i) = \sum_{j \in \mathcal{N}(i)} \cos\theta_{ij}`, where
    :math:`\cos\theta_{ij} = (v_j - v_i)^T n_i / \|v_j - v_i\|` and :math:`n_i` is the unit
    (area-weighted) vertex normal, computed differentiably from the faces.

    Args:
        pos: ``(N, 3)``; face: ``(3, F)``; edge_index: ``(2, E)`` both directions.

    Returns:
        ``(N,)`` curvature (0 for flat neighbourhoods, > 0 concave, < 0 convex).
    """
    if normals is None:
        normals = vertex_normals(pos, face)  # (N, 3)
    row, col = edge_index[0], edge_index[1]
    e = pos[col] - pos[row]  # (E, 3)
    cos = (e * normals[row]).sum(-1) / e.norm(dim=-1).clamp(min=1e-12)  # (E,)
    return torch.zeros(pos.size(0), dtype=pos.dtype, device=pos.device).index_add(0, row, cos)


def curvature_consistency(
    pos: Tensor, pos_w: Tensor, face: Tensor, edge_index: Tensor, cur: Optional[Tensor] = None
) -> Tensor:
    r""":math:`l_{cur} = \frac{1}{N}\sum_i (cur(i, M_{in}) - cur(i', M_{wm}))^2`, mean over all
    vertices of the batch. Pass a precomputed ``cur`` of the original mesh to skip recomputing it."""
    if cur is None:
        cur = vertex_curvature(pos, face, edge_index)
    return (cur - vertex_curvature(pos_w, face, edge_index)).pow(2).mean()
