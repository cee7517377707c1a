"""Similarity transforms: uniform scaling, translation, rotation about a random axis, and all three.

The benchmark of Wang et al. (SMI 2010) applies a random similarity transform (translation,
rotation about a random axis, uniform scaling). All layers here act per mesh, about the origin
(meshes are centred by the unit-cube normalisation), and are differentiable.
"""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor

from lit_meshwm.attacks.base import DEG, Attack, _rand, _randn, replace


def random_unit_vectors(num: int, generator: Optional[torch.Generator], like: Tensor) -> Tensor:
    """``(num, 3)`` directions uniform on the unit sphere (normalised Gaussians)."""
    v = _randn((num, 3), generator, like)  # (B, 3)
    return v / v.norm(dim=-1, keepdim=True).clamp(min=1e-12)


def axis_angle_matrices(axis: Tensor, angle: Tensor) -> Tensor:
    """Rodrigues' formula: unit ``axis (B, 3)`` and ``angle (B,)`` in radians -> ``(B, 3, 3)`` rotations."""
    x, y, z = axis.unbind(-1)
    zero = torch.zeros_like(x)
    k = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], -1).view(-1, 3, 3)  # (B, 3, 3) cross matrix
    eye = torch.eye(3, dtype=axis.dtype, device=axis.device).expand_as(k)
    s, c = torch.sin(angle).view(-1, 1, 1), torch.cos(angle).view(-1, 1, 1)
    return eye + s * k + (1 - c) * (k @ k)


def _sample_range(rng: tuple[float, float], num: int, generator, like: Tensor) -> Tensor:
    lo, hi = rng
    return lo + (hi - lo) * _rand((num,), generator, like)  # (B,)


class UniformScaling(Attack):
    r"""Uniform scaling about the origin, :math:`V' = s V` (``s = 1`` is the identity).

    Training samples :math:`s \sim U[s_{min}, s_{max}]` per mesh; evaluation applies exactly ``s``.

    Args:
        scale (tuple[float, float]): range of the scale factor, both > 0. (default: ``(0.5, 2.0)``)
    """

    strength_name = "scale"

    def __init__(self, scale: tuple[float, float] = (0.5, 2.0)):
        super().__init__(scale)
        if self.range[0] <= 0:
            raise ValueError(f"UniformScaling: scale factors must be > 0, got {self.range}")

    def apply(self, mesh, strength, batch, num_graphs, generator):
        return replace(mesh, pos=mesh.pos * strength[batch].unsqueeze(-1))  # (N, 3)


class Translation(Attack):
    r"""Translation by a vector of length exactly ``distance`` in a direction uniform on the sphere.

    Args:
        distance (tuple[float, float]): range of the translation length (unit-cube meshes).
            (default: ``(0, 0.5)``)
    """

    strength_name = "distance"

    def __init__(self, distance: tuple[float, float] = (0.0, 0.5)):
        super().__init__(distance)
        if self.range[0] < 0:
            raise ValueError(f"Translation: distances must be >= 0, got {self.range}")

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        shift = random_unit_vectors(num_graphs, generator, pos) * strength.unsqueeze(-1)  # (B, 3)
        return replace(mesh, pos=pos + shift[batch])


class RandomAxisRotation(Attack):
    r"""Rotation about the origin by exactly ``degrees`` around an axis uniform on the sphere.

    Unlike :class:`~lit_meshwm.attacks.Rotation` (per-axis Euler angles, the paper's layer), the
    rotation angle here is the strength itself: ``strength=30`` rotates every mesh by 30 degrees.

    Args:
        degrees (tuple[float, float]): range of the rotation angle. (default: ``(0, 180)``)
    """

    strength_name = "degrees"

    def __init__(self, degrees: tuple[float, float] = (0.0, 180.0)):
        super().__init__(degrees)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        rot = axis_angle_matrices(random_unit_vectors(num_graphs, generator, pos), strength * DEG)  # (B, 3, 3)
        return replace(mesh, pos=torch.einsum("nij,nj->ni", rot[batch], pos))  # (N, 3)


class SimilarityTransform(Attack):
    r"""The benchmark's random similarity transform, :math:`V' = s R V + t`.

    ``R`` rotates by exactly ``strength`` degrees about a random axis (uniform on the sphere); the
    scale :math:`s \sim U[s_{min}, s_{max}]` and the translation ``t`` (random direction, length
    :math:`\sim U[d_{min}, d_{max}]`) are always random, also in evaluation. So ``strength=0`` applies
    only the random scale and translation; with ``scale=(1, 1)`` and ``distance=(0, 0)`` it is the
    identity. For an exact scale or translation, use :class:`UniformScaling` / :class:`Translation`.

    Args:
        degrees (tuple[float, float]): range of the rotation angle (the strength). (default: ``(0, 180)``)
        scale (tuple[float, float]): range of the uniform scale factor. (default: ``(0.5, 2.0)``)
        distance (tuple[float, float]): range of the translation length. (default: ``(0, 0.5)``)
    """

    strength_name = "degrees"

    def __init__(
        self,
        degrees: tuple[float, float] = (0.0, 180.0),
        scale: tuple[float, float] = (0.5, 2.0),
        distance: tuple[float, float] = (0.0, 0.5),
    ):
        super().__init__(degrees)
        self.scale = (float(scale[0]), float(scale[1]))
        self.distance = (float(distance[0]), float(distance[1]))
        if not 0 < self.scale[0] <= self.scale[1]:
            raise ValueError(f"SimilarityTransform: scale must satisfy 0 < min <= max, got {self.scale}")
        if not 0 <= self.distance[0] <= self.distance[1]:
            raise ValueError(f"SimilarityTransform: distance must satisfy 0 <= min <= max, got {self.distance}")

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        rot = axis_angle_matrices(random_unit_vectors(num_graphs, generator, pos), strength * DEG)  # (B, 3, 3)
        s = _sample_range(self.scale, num_graphs, generator, pos)  # (B,)
        t = random_unit_vectors(num_graphs, generator, pos)  # (B, 3)
        t = t * _sample_range(self.distance, num_graphs, generator, pos).unsqueeze(-1)
        out = torch.einsum("nij,nj->ni", rot[batch], pos) * s[batch].unsqueeze(-1) + t[batch]  # (N, 3)
        return replace(mesh, pos=out)

    def extra_repr(self) -> str:
        return f"degrees={self.range}, scale={self.scale}, distance={self.distance}"


__all__ = [
    "RandomAxisRotation",
    "SimilarityTransform",
    "Translation",
    "UniformScaling",
    "axis_angle_matrices",
    "random_unit_vectors",
]
