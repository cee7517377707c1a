"""Element reordering (the benchmark's "permute vertices and faces"): same surface, new indices.

Each mesh of a batch is permuted inside its own block of vertices (and faces), so ``batch``,
``ptr`` and the per-graph counts stay as they are. Strength is unused by both layers.
"""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor

from lit_meshwm.attacks.base import Attack, replace


def _grouped_permutation(group: Tensor, generator: Optional[torch.Generator]) -> Tensor:
    """A random permutation of ``range(len(group))`` that keeps items grouped by ``group`` (ascending)
    and shuffles them inside each group."""
    shuffle = torch.randperm(group.numel(), generator=generator).to(group.device)  # (M,)
    return shuffle[torch.argsort(group[shuffle], stable=True)]


def _drop_cached_adjacency(attrs: dict, mesh) -> None:
    if getattr(mesh, "adj", None) is not None:
        attrs["adj"] = None  # a cached adjacency refers to the old vertex order


def _shuffle_faces(face: Tensor, batch: Tensor, generator: Optional[torch.Generator]) -> Tensor:
    order = _grouped_permutation(batch[face[0]], generator)  # (F,)
    return face[:, order]


class VertexReorder(Attack):
    """Random permutation of the vertices of each mesh; faces and edges are re-indexed and
    ``edge_index`` re-sorted by row. Positions keep their values (gradients flow through the gather).

    ``strength`` is ignored (one random permutation per mesh and call); the range is ``(1, 1)`` for
    the record. With ``shuffle_faces=True`` the face order is permuted too (the benchmark's element
    reordering).

    Args:
        shuffle_faces (bool): also permute the face order. (default: ``False``)
    """

    def __init__(self, shuffle_faces: bool = False):
        super().__init__((1.0, 1.0))
        self.shuffle_faces = shuffle_faces

    def apply(self, mesh, strength, batch, num_graphs, generator):
        pos = mesh.pos
        n = pos.size(0)
        perm = _grouped_permutation(batch, generator)  # (N,) new vertex k is old vertex perm[k]; batch[perm] == batch
        inv = torch.empty_like(perm)
        inv[perm] = torch.arange(n, device=perm.device)  # (N,) old index -> new index
        face = inv[mesh.face]  # (3, F)
        ei = inv[mesh.edge_index]  # (2, E)
        ei = ei[:, torch.argsort(ei[0] * n + ei[1])]  # sorted by (row, col)
        if self.shuffle_faces:
            face = _shuffle_faces(face, batch, generator)
        attrs = dict(pos=pos[perm], face=face, edge_index=ei)
        _drop_cached_adjacency(attrs, mesh)
        return replace(mesh, **attrs)

    def extra_repr(self) -> str:
        return f"shuffle_faces={self.shuffle_faces}"


class FaceReorder(Attack):
    """Random permutation of the face order of each mesh (vertices and edges untouched, the face
    set unchanged). ``strength`` is ignored; the layer is differentiable (positions pass through)."""

    def __init__(self):
        super().__init__((1.0, 1.0))

    def apply(self, mesh, strength, batch, num_graphs, generator):
        return replace(mesh, face=_shuffle_faces(mesh.face, batch, generator))

    def extra_repr(self) -> str:
        return ""


__all__ = ["FaceReorder", "VertexReorder"]
