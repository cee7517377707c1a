"""Laplacian smoothing attack layer."""
from __future__ import annotations

import torch

from lit_meshwm.attacks.base import Attack, replace
from lit_meshwm.geometry import neighbour_mean


class LaplacianSmoothing(Attack):
    r"""One step of uniform Laplacian smoothing, :math:`V' = V - \alpha_s L V` with
    :math:`L = I - D^{-1} A`, i.e. :math:`V' = (1 - \alpha_s) V + \alpha_s \bar V_{\mathcal{N}}`
    (the paper's supplement, :math:`\alpha_s \sim U[0, 0.2]`).

    Args:
        alpha (tuple[float, float]): range of :math:`\alpha_s`. (default: ``(0, 0.2)``)
    """

    strength_name = "alpha"

    def __init__(self, alpha: tuple[float, float] = (0.0, 0.2)):
        super().__init__(alpha)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        a = strength[batch].unsqueeze(-1)  # (N, 1)
        mean = neighbour_mean(pos, mesh.edge_index)  # (N, 3)
        isolated = torch.bincount(mesh.edge_index[0], minlength=pos.size(0)) == 0
        mean = torch.where(isolated.unsqueeze(-1), pos, mean)  # vertices without neighbours stay put
        return replace(mesh, pos=pos - a * (pos - mean))
