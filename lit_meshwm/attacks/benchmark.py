"""Geometry attacks of the mesh-watermarking benchmark (Wang et al., SMI 2010; MEPP's
Various_Processing): uniform additive noise and iterated Laplacian smoothing. Both are
differentiable and keep the topology."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor
from torch_geometric.nn import global_mean_pool

from lit_meshwm.attacks.base import Attack, _rand, replace
from lit_meshwm.attacks.quantize import check_integer_strength, sample_integers
from lit_meshwm.geometry import mean_adjacency


def mean_distance_to_centroid(pos: Tensor, batch: Tensor, num_graphs: int) -> Tensor:
    """``(B,)`` mean Euclidean distance of each mesh's vertices to its vertex centroid."""
    centroid = global_mean_pool(pos, batch, size=num_graphs)  # (B, 3)
    dist = (pos - centroid[batch]).norm(dim=-1, keepdim=True)  # (N, 1)
    return global_mean_pool(dist, batch, size=num_graphs).squeeze(-1)  # (B,)


class UniformNoise(Attack):
    r"""The benchmark's additive noise: every coordinate gets :math:`U[-A, A]` with
    :math:`A = \text{intensity} \times` the mean distance of the mesh's vertices to its centroid
    (per mesh; the amplitude is computed from the detached positions).

    The benchmark grid is intensity 0.05, 0.1, 0.3, 0.5 % (``0.0005`` ... ``0.005``).

    Args:
        intensity (tuple[float, float]): range of the relative amplitude. (default: ``(0, 0.005)``)
    """

    strength_name = "intensity"

    def __init__(self, intensity: tuple[float, float] = (0.0, 0.005)):
        super().__init__(intensity)
        if self.range[0] < 0:
            raise ValueError(f"UniformNoise: intensity must be >= 0, got {self.range}")

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        amp = strength * mean_distance_to_centroid(pos.detach(), batch, num_graphs)  # (B,)
        noise = (2 * _rand(pos.shape, generator, pos) - 1) * amp[batch].unsqueeze(-1)  # (N, 3) in [-A, A]
        return replace(mesh, pos=pos + noise)


class IteratedLaplacianSmoothing(Attack):
    r"""``k`` iterations of :math:`v \leftarrow v + \lambda (\bar v_{\mathcal N(v)} - v)` (uniform
    weights over the ``edge_index`` neighbours; vertices without neighbours stay put).

    The strength is the integer number of iterations ``k`` (training draws it uniformly from
    ``{k_min, ..., k_max}``); :math:`\lambda` is fixed. The benchmark grid: :math:`\lambda = 0.1`,
    5 / 10 / 30 / 50 iterations. ``k = 0`` is the identity.

    Args:
        iterations (tuple[int, int]): range of ``k``. (default: ``(0, 50)``)
        lam (float): the step :math:`\lambda`. (default: ``0.1``)
    """

    strength_name = "iterations"

    def __init__(self, iterations: tuple[int, int] = (0, 50), lam: float = 0.1):
        super().__init__(iterations)
        lo, hi = self.range
        if lo != round(lo) or hi != round(hi) or lo < 0:
            raise ValueError(f"IteratedLaplacianSmoothing: iterations must be integers >= 0, got {self.range}")
        self.lam = float(lam)

    def sample_strength(self, num_graphs: int, generator: Optional[torch.Generator] = None) -> Tensor:
        return sample_integers(self.range, num_graphs, generator)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        check_integer_strength(self.name, strength)
        if bool((strength < 0).any()):
            raise ValueError(f"IteratedLaplacianSmoothing: iterations must be >= 0, got {float(strength.min())}")
        pos = mesh.pos
        n = pos.size(0)
        adj = mean_adjacency(mesh.edge_index, n, dtype=pos.dtype)
        has_nbr = (torch.bincount(mesh.edge_index[0], minlength=n) > 0).unsqueeze(-1)  # (N, 1)
        iters = strength.round().long()[batch]  # (N,)
        for it in range(int(strength.max()) if strength.numel() else 0):
            step = self.lam * (torch.sparse.mm(adj, pos) - pos)  # (N, 3)
            active = has_nbr & (iters > it).unsqueeze(-1)  # (N, 1)
            pos = torch.where(active, pos + step, pos)
        return replace(mesh, pos=pos)

    def extra_repr(self) -> str:
        return f"iterations=({int(self.range[0])}, {int(self.range[1])}), lam={self.lam}"


__all__ = ["IteratedLaplacianSmoothing", "UniformNoise", "mean_distance_to_centroid"]
