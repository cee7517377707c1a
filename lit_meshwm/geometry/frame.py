"""Per-mesh frames: the canonical one (centroid, principal axes, RMS radius) and the unit cube."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor
from torch_geometric.utils import scatter


@torch.no_grad()
def principal_frame(pos: Tensor, batch: Optional[Tensor] = None, num_graphs: Optional[int] = None
                    ) -> tuple[Tensor, Tensor, Tensor]:
    r"""Centroid ``c (B, 3)``, rotation ``R (B, 3, 3)`` and scale ``s (B,)`` of every mesh of a batch.

    The columns of ``R`` are the principal axes of the vertex cloud (eigenvectors of its covariance,
    largest variance first), each signed so that the third moment of the coordinates along it is
    positive, and ``det R = 1``; ``s`` is the RMS distance to the centroid. The canonical coordinates
    :math:`(p - c) R / s` are then invariant to rotation, translation, uniform scaling and vertex
    order, and stable under noise, smoothing and mild cropping; they are ill-defined for shapes with
    (near-)equal principal variances or (near-)symmetric third moments, e.g. a sphere.
    Computed without gradient: the frame is treated as a constant of the mesh.
    """
    if batch is None:
        batch = pos.new_zeros(pos.size(0), dtype=torch.long)
        num_graphs = 1
    num_graphs = num_graphs if num_graphs is not None else int(batch.max()) + 1
    pos = pos.double()
    c = scatter(pos, batch, 0, dim_size=num_graphs, reduce="mean")  # (B, 3)
    x = pos - c[batch]  # (N, 3)
    cov = scatter(x.unsqueeze(2) * x.unsqueeze(1), batch, 0, dim_size=num_graphs, reduce="mean")  # (B, 3, 3)
    _, vecs = torch.linalg.eigh(cov)  # ascending eigenvalues
    rot = vecs.flip(-1)  # (B, 3, 3), largest variance first
    proj = torch.einsum("ni,nij->nj", x, rot[batch])  # (N, 3)
    skew = scatter(proj.pow(3), batch, 0, dim_size=num_graphs, reduce="sum")  # (B, 3)
    sign = torch.where(skew < 0, -1.0, 1.0).to(rot.dtype)  # (B, 3)
    rot = rot * sign.unsqueeze(1)
    det = torch.linalg.det(rot)  # +-1: make it a rotation by flipping the least certain axis
    rot[:, :, 2] = rot[:, :, 2] * det.sign().unsqueeze(-1)
    s = scatter(x.pow(2).sum(-1), batch, 0, dim_size=num_graphs, reduce="mean").sqrt().clamp(min=1e-12)  # (B,)
    dtype = torch.get_default_dtype() if not pos.dtype.is_floating_point else torch.float32
    return c.to(dtype), rot.to(dtype), s.to(dtype)


def to_frame(pos: Tensor, frame: tuple[Tensor, Tensor, Tensor], batch: Tensor) -> Tensor:
    """World positions ``(N, 3)`` -> canonical coordinates ``(p - c) R / s``."""
    c, rot, s = frame
    return torch.einsum("ni,nij->nj", pos - c[batch], rot[batch]) / s[batch].unsqueeze(-1)


def vectors_from_frame(vec: Tensor, frame: tuple[Tensor, Tensor, Tensor], batch: Tensor) -> Tensor:
    """Canonical displacement vectors ``(N, 3)`` -> world vectors ``s R v`` (no translation)."""
    _, rot, s = frame
    return torch.einsum("nj,nij->ni", vec, rot[batch]) * s[batch].unsqueeze(-1)


def unit_cube_frame(pos: Tensor, batch: Optional[Tensor] = None, num_graphs: Optional[int] = None) -> Tensor:
    """``pos (N, 3)`` of every mesh of a batch moved to its own bounding-box centre and scaled to
    longest side 1, the frame held constant (no gradient through it): what the user API does to a
    mesh before reading it, and :func:`lit_meshwm.watermark.refine.bbox_frame` for batches."""
    if batch is None:
        batch = pos.new_zeros(pos.size(0), dtype=torch.long)
        num_graphs = 1
    num_graphs = num_graphs if num_graphs is not None else int(batch.max()) + 1
    with torch.no_grad():
        lo = scatter(pos, batch, 0, dim_size=num_graphs, reduce="min")  # (B, 3)
        hi = scatter(pos, batch, 0, dim_size=num_graphs, reduce="max")
        center, scale = (lo + hi) / 2, (hi - lo).amax(-1).clamp(min=1e-12)  # (B, 3), (B,)
    return (pos - center[batch]) / scale[batch].unsqueeze(-1)
