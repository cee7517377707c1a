"""Differentiable face and vertex normals."""
from __future__ import annotations

import torch
from torch import Tensor


def face_normals(pos: Tensor, face: Tensor, normalized: bool = True) -> Tensor:
    """Face normals ``(F, 3)``; unnormalised, their length is twice the face area."""
    v0, v1, v2 = pos[face[0]], pos[face[1]], pos[face[2]]  # (F, 3) each
    n = torch.cross(v1 - v0, v2 - v0, dim=-1)  # (F, 3)
    return torch.nn.functional.normalize(n, dim=-1, eps=1e-12) if normalized else n


def vertex_normals(pos: Tensor, face: Tensor, eps: float = 1e-12, rel_eps: float = 1e-5, with_length: bool = False):
    """Area-weighted unit vertex normals ``(N, 3)`` (sum of incident face normals, then normalised).

    A vertex gets 0 where it has no surface normal: no incident face, or incident face normals that
    cancel, i.e. a sum shorter than ``rel_eps`` times the sum of their lengths. The interior vertices of
    a tet mesh given as its tets' (outward) faces are such vertices: every interior face comes twice,
    once from each side, so the sum is exactly 0; in float32 it is rounding noise ~1e-9 of the area,
    which normalising would turn into a random unit vector (and ``l_cur`` into noise).

    ``with_length=True`` returns ``(normals, length (N, 1))``, the length of each sum before normalising (what
    the normal's derivative divides by).
    """
    fn = face_normals(pos, face, normalized=False)  # (F, 3), area-weighted
    n = torch.zeros_like(pos)
    area = pos.new_zeros(pos.size(0))
    for k in range(3):
        n = n.index_add(0, face[k], fn)
        area = area.index_add(0, face[k], fn.detach().norm(dim=-1))
    length = n.norm(dim=-1, keepdim=True)  # (N, 1)
    keep = length.detach() > (rel_eps * area).unsqueeze(-1).clamp(min=eps)
    normals = torch.where(keep, n / length.clamp(min=eps), torch.zeros_like(n))
    return (normals, length) if with_length else normals
