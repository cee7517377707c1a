"""Additive noise attack layers."""
from __future__ import annotations

from lit_meshwm.attacks.base import Attack, _randn, replace


class GaussianNoise(Attack):
    r"""Zero-mean Gaussian noise on every coordinate, :math:`\sigma_g \sim U[\sigma_{min}, \sigma_{max}]`
    per mesh (the paper: :math:`U[0, 0.03]` on unit-cube meshes).

    Args:
        std (tuple[float, float]): range of the standard deviation. (default: ``(0, 0.03)``)
    """

    strength_name = "std"

    def __init__(self, std: tuple[float, float] = (0.0, 0.03)):
        super().__init__(std)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        noise = _randn(pos.shape, generator, pos) * strength[batch].unsqueeze(-1)  # (N, 3)
        return replace(mesh, pos=pos + noise)
