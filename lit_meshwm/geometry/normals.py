"""Differentiable face and vertex normals."""
from __future__ import annotations

import torch
from torch import Tensor


def face_normals(pos: Tensor, face: Tensor, normalized: bool = True) -> Tensor:
    """Face normals ``(F, 3)``; unnormalised, their length is twice the face area."""
    v0, v1, v2 = pos[face[0]], pos[face[1]], pos[face[2]]  # (F, 3) each
    n = torch.cross(v1 - v0, v2 - v0, dim=-1)  # (F, 3)
    return torch.nn.functional.normalize(n, dim=-1, eps=1e-12) if normalized else n


def vertex_normals(pos: Tensor, face: Tensor, eps: float = 1e-12) -> Tensor:
    """Area-weighted unit vertex normals ``(N, 3)`` (sum of incident face normals, then normalised).

    Vertices without faces (e.g. interior tet vertices have faces too; isolated ones do not) get 0.
    """
    fn = face_normals(pos, face, normalized=False)  # (F, 3), area-weighted
    n = torch.zeros_like(pos)
    for k in range(3):
        n = n.index_add(0, face[k], fn)
    return torch.nn.functional.normalize(n, dim=-1, eps=eps)
