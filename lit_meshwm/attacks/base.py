"""The attack contract: ``attack(mesh, strength=None, generator=None) -> mesh``.

``mesh`` is a PyG ``Data`` or ``Batch`` with ``pos (N, 3)``, ``face (3, F)``, ``edge_index (2, E)``
(sorted by row) and, for batches, ``batch (N,)``. Attacks never mutate their input: they return a
shallow copy with new tensors. ``strength=None`` samples a strength per mesh uniformly from the
configured range (training); a number applies exactly that strength to every mesh (evaluation).
Randomness comes from ``torch`` only, through the optional ``generator``.
"""
from __future__ import annotations

import copy
import math
from typing import Optional, Sequence

import torch
from torch import Tensor, nn
from torch_geometric.data import Data


def graph_ids(mesh: Data) -> tuple[Tensor, int]:
    """``(batch (N,), num_graphs)`` of a ``Data`` (one graph) or ``Batch``."""
    batch = getattr(mesh, "batch", None)
    if batch is None:
        return torch.zeros(mesh.pos.size(0), dtype=torch.long, device=mesh.pos.device), 1
    return batch, int(mesh.num_graphs)


def replace(mesh: Data, **attrs) -> Data:
    """Shallow copy of ``mesh`` with some attributes replaced (the input stays untouched)."""
    out = copy.copy(mesh)
    for key, value in attrs.items():
        setattr(out, key, value)
    return out


class Attack(nn.Module):
    """Base class of attack layers.

    Subclasses implement :meth:`apply` for a per-mesh strength vector and declare whether they are
    differentiable (gradients reach ``pos``) and whether they change the topology.

    Args:
        strength (tuple[float, float]): the range strengths are sampled from in training.
    """

    differentiable: bool = True
    changes_topology: bool = False
    strength_name: str = "strength"

    def __init__(self, strength: Sequence[float] = (0.0, 0.0)):
        super().__init__()
        lo, hi = float(strength[0]), float(strength[1])
        if hi < lo:
            raise ValueError(f"{type(self).__name__}: range ({lo}, {hi}) has max < min")
        self.range = (lo, hi)

    @property
    def name(self) -> str:
        return type(self).__name__

    def sample_strength(self, num_graphs: int, generator: Optional[torch.Generator] = None) -> Tensor:
        """``(B,)`` strengths drawn uniformly from the configured range."""
        lo, hi = self.range
        return lo + (hi - lo) * torch.rand(num_graphs, generator=generator)

    def forward(
        self, mesh: Data, strength: Optional[float] = None, generator: Optional[torch.Generator] = None
    ) -> Data:
        batch, num_graphs = graph_ids(mesh)
        if strength is None:
            s = self.sample_strength(num_graphs, generator)
        else:
            s = torch.full((num_graphs,), float(strength))
        return self.apply(mesh, s.to(mesh.pos.device, mesh.pos.dtype), batch, num_graphs, generator)

    def apply(  # type: ignore[override]  # the attack hook shadows nn.Module.apply(fn), by design
        self, mesh: Data, strength: Tensor, batch: Tensor, num_graphs: int, generator: Optional[torch.Generator]
    ) -> Data:
        raise NotImplementedError

    def extra_repr(self) -> str:
        return f"{self.strength_name}={self.range}"


def _rand(shape, generator, like: Tensor) -> Tensor:
    return torch.rand(shape, generator=generator).to(like.device, like.dtype)


def _randn(shape, generator, like: Tensor) -> Tensor:
    return torch.randn(shape, generator=generator).to(like.device, like.dtype)


DEG = math.pi / 180.0


def keep_vertices(mesh: Data, keep: Tensor) -> Data:
    """The sub-mesh on the vertices where ``keep (N,)`` is True: faces and edges whose vertices are all
    kept, re-indexed (order preserved, so ``edge_index`` stays sorted by row). Gradients flow to the
    kept positions."""
    batch, num_graphs = graph_ids(mesh)
    new_id = torch.cumsum(keep.long(), 0) - 1  # (N,) new index of kept vertices
    face = mesh.face
    face = new_id[face[:, keep[face].all(0)]]  # (3, F')
    ei = mesh.edge_index
    ei = new_id[ei[:, keep[ei].all(0)]]  # (2, E')
    attrs = dict(pos=mesh.pos[keep], face=face, edge_index=ei)
    if getattr(mesh, "adj", None) is not None:
        attrs["adj"] = None
    is_batch = getattr(mesh, "batch", None) is not None
    if is_batch:
        attrs["batch"] = batch[keep]
        attrs["ptr"] = _ptr(attrs["batch"], num_graphs)
    out = replace(mesh, **attrs)
    out.num_nodes = int(keep.sum())
    if is_batch:
        rebuild_slices(out, mesh, num_graphs)
    return out


def _ptr(index: Tensor, num_graphs: int) -> Tensor:
    counts = torch.bincount(index, minlength=num_graphs)
    return torch.cat([counts.new_zeros(1), torch.cumsum(counts, 0)])


def rebuild_slices(out: Data, mesh: Data, num_graphs: int) -> None:
    """Update PyG's per-graph bookkeeping of a ``Batch`` whose ``pos``/``face``/``edge_index`` changed,
    so that ``out.to_data_list()`` still splits it into its meshes."""
    if not hasattr(mesh, "_slice_dict"):
        return
    slices, incs = copy.copy(mesh._slice_dict), copy.copy(mesh._inc_dict)
    ptr = out.ptr.cpu()
    slices.update(
        pos=ptr,
        face=_ptr(out.batch[out.face[0]].cpu(), num_graphs),
        edge_index=_ptr(out.batch[out.edge_index[0]].cpu(), num_graphs),
    )
    incs.update(face=ptr[:-1], edge_index=ptr[:-1])
    out._slice_dict, out._inc_dict = slices, incs
