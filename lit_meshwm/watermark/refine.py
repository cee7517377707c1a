"""Informed embedding: refine the embedder's displacement against the fixed extractor, per mesh.

The embedder is one forward pass that has to work for every mesh; on a mesh unlike its training data
(another shape class, another pose) its displacement carries the message only weakly (in one pass the
general model reads about three bits in four). Because the extractor is differentiable, the displacement of
*this* mesh can be improved at embedding time: a few Adam steps on the displacement field that push
every bit's logit past a margin, each step read through one of the training attack layers or of the
attack views (:class:`LinearView`: what extraction rebuilds after a crop or a simplification;
expectation over transformation), with the curvature-consistency term ``l_cur`` of the training loss as a penalty
and the vertex RMS of the displacement projected back to its budget after every step. The extractor
stays blind and unchanged; only the embedding costs more (about 20-40 ms per step on a 2000-vertex
mesh, one CPU thread). This is the per-image optimisation of Fernandez et al. ("Watermarking images in
self-supervised latent spaces", ICASSP 2022) applied to a trained mesh extractor, started from the
embedder's output rather than from zero.

Everything here is tensor-level (``pos (N, 3)``, ``face (3, F)``, ``edge_index (2, E)``);
:class:`lit_meshwm.watermark.watermarker.MeshWatermarker` calls :func:`refine_displacement` on the mesh (or proxy) the
network sees.
"""
from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch_geometric.data import Data

from lit_meshwm.losses.curvature import vertex_curvature
from lit_meshwm.watermark.settings import RefineConfig

__all__ = ["LinearView", "RefineConfig", "bbox_frame", "moments_frame", "refine_displacement", "repair_curvature"]


def bbox_frame(pos: Tensor) -> Tensor:
    """``pos (..., N, 3)`` moved to its bounding-box centre and scaled to longest side 1, each mesh of a
    leading batch on its own (frame held constant)."""
    with torch.no_grad():
        lo, hi = pos.min(-2, keepdim=True).values, pos.max(-2, keepdim=True).values  # (..., 1, 3)
        center, scale = (lo + hi) / 2, (hi - lo).amax(-1, keepdim=True).clamp(min=1e-12)  # (..., 1, 1)
    return (pos - center) / scale


def moments_frame(radius: float) -> Callable[[Tensor], Tensor]:
    """``pos (..., N, 3)`` moved to its centroid and scaled to RMS radius ``radius``, each mesh of a
    leading batch on its own (frame held constant)."""

    def frame(pos: Tensor) -> Tensor:
        with torch.no_grad():
            center = pos.mean(-2, keepdim=True)  # (..., 1, 3)
            rms = (pos - center).pow(2).sum(-1, keepdim=True).mean(-2, keepdim=True).sqrt()  # (..., 1, 1)
            scale = rms.clamp(min=1e-12) / radius
        return (pos - center) / scale

    return frame


def refine_displacement(
    extractor: nn.Module,
    pos: Tensor,
    face: Tensor,
    edge_index: Tensor,
    bits: Tensor,
    displacement: Tensor,
    attacks: Sequence[nn.Module],
    config: RefineConfig = RefineConfig(),
    frame: Callable[[Tensor], Tensor] = bbox_frame,
    budget: Optional[float] = None,
    views: Sequence[Callable[[Tensor], tuple[Tensor, Tensor]]] = (),
    project: Optional[Callable[[Tensor], Tensor]] = None,
    reference: Optional[Tensor] = None,
) -> Tensor:
    """Refined displacement ``(N, 3)`` of one mesh.

    Args:
        extractor: The (eval-mode) extractor; its parameters are not changed.
        pos: ``(N, 3)`` the mesh in the network frame; face ``(3, F)``; edge_index ``(2, E)``.
        bits: ``(L,)`` or ``(1, L)`` 0/1 channel bits.
        displacement: ``(N, 3)`` the embedder's displacement (the starting point).
        attacks: Attack layers, one per step in turn (their training ranges are sampled).
        config: See :class:`RefineConfig`.
        frame: How extraction re-normalises an (attacked) mesh before reading it.
        budget: Vertex RMS the displacement is projected back to (default: the starting one's).
        views: Attacked readings that the attack layers cannot model, each a callable ``pos_w (N, 3)
            -> (pos (M, 3), edge_index (2, E'))`` already in the frame extraction reads it in (e.g.
            :class:`LinearView`); the steps go through the attacks, then the views, in turn.
        project: A linear projection ``(N, 3) -> (N, 3)`` applied to the displacement after every step
            (before the budget), e.g. off a band of the spectrum that another channel holds.
        reference: ``(N, 3)`` the mesh whose curvature the penalty keeps (default ``pos``): the
            unmarked mesh when ``pos`` already carries another channel's displacement, which the
            refined one then also offsets.

    Returns:
        ``(N, 3)`` displacement with vertex RMS <= ``budget``, detached.
    """
    readings: list[Callable[..., Any]] = [*attacks, *views]  # attack layers, then views
    if config.steps == 0 or not readings:
        return displacement.detach()
    sign = (2.0 * bits.reshape(-1) - 1.0).to(pos)  # (L,)
    if budget is None:
        budget = float(displacement.detach().pow(2).sum(-1).mean().sqrt())
    generator = torch.Generator().manual_seed(int(config.seed))
    params = [p for p in extractor.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        with torch.enable_grad():
            cur0 = vertex_curvature(pos if reference is None else reference, face, edge_index).detach()  # (N,)
            delta = displacement.detach().clone().requires_grad_(True)
            opt = torch.optim.Adam([delta], lr=float(config.lr))
            for step in range(int(config.steps)):
                pos_w = pos + delta
                if step % len(readings) < len(attacks):
                    attack = readings[step % len(readings)]
                    mesh = attack(Data(pos=pos_w, face=face, edge_index=edge_index, num_nodes=pos.size(0)),
                                  generator=generator)
                    logits = extractor(frame(mesh.pos), mesh.edge_index).reshape(-1)  # (L,)
                else:
                    logits = extractor(*readings[step % len(readings)](pos_w)).reshape(-1)  # (L,)
                loss = F.softplus(float(config.margin) - sign * logits).mean()
                if config.w_curvature:
                    l_cur = (vertex_curvature(pos_w, face, edge_index) - cur0).pow(2).mean()
                    loss = loss + float(config.w_curvature) * l_cur
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                with torch.no_grad():
                    if project is not None:
                        delta.copy_(project(delta))
                    rms = delta.pow(2).sum(-1).mean().sqrt()
                    if rms > budget:
                        delta.mul_(budget / rms)
    finally:
        for p in params:
            p.requires_grad_(True)
    return delta.detach()


class LinearView:
    """An attacked reading of the mesh, linear in its displacement: ``pos_w -> base + J (pos_w - pos)``.

    For attacks whose effect on what extraction reads is a re-meshing (cropping or simplifying a large
    mesh, after which extraction rebuilds its proxy from scratch): ``base (M, 3)`` is what extraction
    reads of the attacked *unwatermarked* mesh, ``J (M, N)`` (sparse) how its positions follow the
    network mesh's displacement, ``edge_index (2, E')`` its edges.
    """

    def __init__(self, pos: Tensor, base: Tensor, jacobian: Tensor, edge_index: Tensor):
        self.pos, self.base, self.jacobian, self.edge_index = pos, base, jacobian, edge_index

    def __call__(self, pos_w: Tensor) -> tuple[Tensor, Tensor]:
        return self.base + torch.sparse.mm(self.jacobian, pos_w - self.pos), self.edge_index


def repair_curvature(
    pos: Tensor,
    face: Tensor,
    edge_index: Tensor,
    displacement: Tensor,
    steps: int = 50,
    lr: float = 0.04,
    weight: float = 1.0,
    offset: Optional[Tensor] = None,
) -> Tensor:
    """A displacement near ``displacement`` that changes the mesh's curvature far less.

    Minimises ``weight * l_cur(pos, pos + d) + mean |d - d0|^2 / mean |d0|^2`` over ``d`` with Adam,
    from ``d = d0``, then scales ``d`` down to ``d0``'s vertex RMS if it grew. Meant for a displacement
    interpolated onto a mesh denser than the one it was computed on: its kinks at the coarse spacing
    become dents at the fine one, which the fidelity term (relative, so scale free) does not need.
    Measured through the API (88-minute general model, proxy path, 3 texts each) on the three real
    meshes above 5000 vertices: l_cur 0.48 / 0.092 / 0.15 after the smoothing used before (1.5 / 1.0 /
    0.7 unsmoothed) -> 0.0048 / 0.0023 / 0.0030, with 3.7 points more bits than smoothed
    (``docs/embedding.md``). Cost: one forward/backward of ``l_cur`` per step, about 0.19 s at 100k
    vertices on one thread.

    Args:
        pos: ``(N, 3)`` the mesh; face ``(3, F)``; edge_index ``(2, E)`` both directions.
        displacement: ``(N, 3)`` the starting displacement ``d0``.
        steps: Adam steps (0: ``d0`` unchanged).
        lr: Adam learning rate as a fraction of ``d0``'s vertex RMS (scale free; 0.04 is about 1e-3 in
            the unit cube for the 0.03 budget), decayed linearly to 0.
        weight: Weight of ``l_cur`` against the fidelity term.
        offset: ``(N, 3)`` a fixed displacement the mesh also carries (another channel's): ``l_cur`` is
            that of ``pos + offset + d``, so ``d`` also offsets its curvature change.

    Returns:
        ``(N, 3)`` displacement, detached, vertex RMS <= that of ``d0``; ``d0`` itself when the steps
        did not lower ``l_cur``.
    """
    d0 = displacement.detach()
    base = pos if offset is None else pos + offset.detach()
    scale = d0.pow(2).sum(-1).mean()
    if steps <= 0 or not scale > 0:
        return d0
    with torch.enable_grad():
        cur0 = vertex_curvature(pos, face, edge_index).detach()  # (N,)
        d = d0.clone().requires_grad_(True)
        opt = torch.optim.Adam([d], lr=float(lr) * float(scale.sqrt()))
        decay = torch.optim.lr_scheduler.LambdaLR(opt, lambda i: 1.0 - i / steps)  # settles: no Adam jitter left
        for _ in range(int(steps)):
            l_cur = (vertex_curvature(base + d, face, edge_index) - cur0).pow(2).mean()
            loss = float(weight) * l_cur + (d - d0).pow(2).sum(-1).mean() / scale
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            decay.step()
    d = d.detach()
    rms, rms0 = d.pow(2).sum(-1).mean().sqrt(), scale.sqrt()
    if rms > rms0:
        d = d * (rms0 / rms)

    def l_cur_of(x: Tensor) -> float:
        return float((vertex_curvature(base + x, face, edge_index) - cur0).pow(2).mean())

    return d if l_cur_of(d) < l_cur_of(d0) else d0  # an already smooth field stays as it is
