"""Per-mesh frames: the canonical one (centroid, principal axes, RMS radius) and the unit cube; and the
per-vertex local frame of rotation-invariant scalars and equivariant vectors."""
from __future__ import annotations

from typing import Optional

import torch
import torch.nn.functional as F
from torch import Tensor
from torch_geometric.utils import scatter

from lit_meshwm.geometry.adjacency import mean_adjacency, neighbour_mean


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
    dtype = pos.dtype if pos.dtype.is_floating_point else torch.get_default_dtype()  # of the result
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


LOCAL_BANDS = ((2, 8), (8, 32))
"""The smoothing steps ``(a, b)`` of the band vectors :math:`S^a x - S^b x` of :func:`local_frame`: smooth
bands, so that neither the watermark's own displacement nor noise moves the frame much."""
NUM_LOCAL_SCALARS = 13
NUM_LOCAL_VECTORS = 3
LOCAL_FRAME_TOLERANCE = 0.1
"""Below this length (in RMS radii) the vectors :func:`local_frame`'s frame is made of are not rescaled to
unit length but shrink with it: where a direction is undefined (at the centroid, or where the band is
parallel to the radius, as on a symmetry axis) the frame fades out instead of jumping."""
LOCAL_LAPLACIAN_SCALE = 6.0
"""Multiplies the Laplacian coordinates (in units of the RMS radius) among :func:`local_frame`'s scalars:
about what :data:`lit_meshwm.models.features.LAPLACIAN_SCALE` gives a unit-cube mesh's, whose RMS radius is
about 0.3."""


def local_frame(pos: Tensor, edge_index: Tensor, batch: Optional[Tensor] = None, num_graphs: Optional[int] = None,
                mean_adj: Optional[Tensor] = None) -> tuple[Tensor, Tensor, Tensor]:
    r"""Per-vertex rotation-invariant scalars ``(N, 13)``, an orthonormal frame ``(N, 3, 3)`` and the scale
    ``s (B,)`` of every mesh: what a network needs to be exactly invariant to rotation, translation and
    uniform scaling while still placing and reading 3D displacements.

    Everything is built from the graph and the centred coordinates: the band vectors
    :math:`b = S^a x - S^b x` of :data:`LOCAL_BANDS` (:math:`S`: the neighbour mean) and the radius
    :math:`r = x - c` (``c``: the centroid), each divided by its RMS length over its mesh.

    The frame of a vertex is :math:`e_1 = r / |r|`, :math:`e_2` the unit part of the coarser band
    orthogonal to :math:`e_1` (mostly along the surface normal) and :math:`e_3 = e_1 \times e_2`: orthogonal
    vectors of unit length almost everywhere, so a displacement has the same reach all over the surface
    (vectors with one RMS length per mesh vanish where the surface is flat, and were measured to learn
    far more slowly). Where a direction is undefined its vector shrinks continuously to zero
    (:data:`LOCAL_FRAME_TOLERANCE`). The frame turns with the mesh: ``local_frame(x R^T)`` gives ``frame R^T``.

    The 13 scalars are the inner products of the two bands and the radius (6), their triple product
    :math:`\det[b_1, b_2, r]`, the quadratic forms :math:`r^T C r`, :math:`r^T C^2 r`,
    :math:`r^T (C + 0.01)^{-1} r` of the radius's covariance ``C`` (3: where along the shape's long and short
    directions a vertex lies; with :math:`|r|^2` they give its squared principal coordinates without choosing
    axes, so they stay continuous where two principal variances are equal), and the Laplacian coordinates
    :math:`x - S x` in the vertex's frame, in units of the RMS radius (3: the local detail a small
    displacement changes, which world-frame networks see as ``"xyz+laplacian"``). The triple product and
    the third Laplacian component change sign under a reflection. ``s`` is the RMS radius.
    """
    if batch is None:
        batch = pos.new_zeros(pos.size(0), dtype=torch.long)
        num_graphs = 1
    num_graphs = num_graphs if num_graphs is not None else int(batch.max()) + 1
    if mean_adj is None:
        mean_adj = mean_adjacency(edge_index, pos.size(0), dtype=pos.dtype)

    def unit_rms(v: Tensor) -> tuple[Tensor, Tensor]:
        rms = scatter(v.pow(2).sum(-1), batch, 0, dim_size=num_graphs, reduce="mean").sqrt().clamp(min=1e-12)
        return v / rms[batch].unsqueeze(-1), rms

    centred = pos - scatter(pos, batch, 0, dim_size=num_graphs, reduce="mean")[batch]  # (N, 3); far from the
    smoothed = [centred]  # origin, differences of smoothed raw coordinates would lose float32 digits
    for _ in range(max(b for _, b in LOCAL_BANDS)):
        smoothed.append(neighbour_mean(smoothed[-1], edge_index, mean_adj))
    bands = [unit_rms(smoothed[a] - smoothed[b])[0] for a, b in LOCAL_BANDS]  # 2 x (N, 3)
    radius, scale = unit_rms(centred)  # (N, 3), (B,)
    primary = torch.stack(bands + [radius], dim=1)  # (N, 3, 3)
    # unit length, shrinking continuously to 0 where the direction is undefined
    e1 = F.normalize(radius, dim=-1, eps=LOCAL_FRAME_TOLERANCE)
    e2 = F.normalize(bands[1] - (bands[1] * e1).sum(-1, keepdim=True) * e1, dim=-1, eps=LOCAL_FRAME_TOLERANCE)
    frame = torch.stack([e1, e2, torch.linalg.cross(e1, e2, dim=-1)], dim=1)  # (N, 3, 3)
    gram = torch.einsum("nic,njc->nij", primary, primary)  # (N, 3, 3)
    i, j = torch.triu_indices(3, 3, device=pos.device)
    triple = torch.linalg.det(primary).unsqueeze(-1)  # (N, 1)
    cov = scatter(radius.unsqueeze(2) * radius.unsqueeze(1), batch, 0, dim_size=num_graphs, reduce="mean")  # trace 1
    eye = torch.eye(3, dtype=pos.dtype, device=pos.device)
    forms = torch.stack([3 * cov, 9 * cov @ cov, torch.linalg.inv(cov + 0.01 * eye) / 3], dim=1)  # (B, 3, 3, 3)
    shape = torch.einsum("ni,nkij,nj->nk", radius, forms[batch], radius)  # (N, 3)
    laplacian = (centred - smoothed[1]) / scale[batch].unsqueeze(-1)  # (N, 3), in RMS radii
    detail = LOCAL_LAPLACIAN_SCALE * torch.einsum("nc,njc->nj", laplacian, frame)  # (N, 3)
    scalars = torch.cat([gram[:, i, j], triple, shape, detail], dim=-1)  # (N, 13)
    return scalars, frame, scale
