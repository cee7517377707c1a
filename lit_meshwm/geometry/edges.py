"""Graph connectivity from triangle faces or tetrahedra.

Edges are undirected, stored in both directions, without duplicates or self-loops and sorted by
(row, col) — the order the CSR fast path of :class:`lit_meshwm.nn.GraphConv` relies on.
"""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor


def _undirected(pairs: Tensor, num_nodes: int) -> Tensor:
    """(2, M) possibly repeated, one-directional pairs -> sorted, unique, both directions, no loops."""
    row, col = pairs[0], pairs[1]
    row, col = torch.cat([row, col]), torch.cat([col, row])  # (2M,)
    keep = row != col
    row, col = row[keep], col[keep]
    key = torch.unique(row * num_nodes + col)  # sorted by (row, col)
    return torch.stack([key // num_nodes, key % num_nodes])  # (2, E)


def edges_from_faces(face: Tensor, num_nodes: Optional[int] = None) -> Tensor:
    """Undirected edge index of a triangle mesh.

    Args:
        face: ``(3, F)`` long triangle indices (PyG layout).
        num_nodes: number of vertices (default: ``face.max() + 1``).

    Returns:
        ``(2, E)`` long edge index, both directions, sorted by row then column.
    """
    if face.dim() != 2 or face.size(0) != 3:
        raise ValueError(f"face must have shape (3, F), got {tuple(face.shape)}")
    if num_nodes is None:
        num_nodes = int(face.max()) + 1 if face.numel() else 0
    pairs = torch.cat([face[[0, 1]], face[[1, 2]], face[[2, 0]]], dim=1)  # (2, 3F)
    return _undirected(pairs.long(), num_nodes)


def edges_from_tets(tet: Tensor, num_nodes: Optional[int] = None) -> Tensor:
    """Undirected edge index of a tetrahedral mesh: the 6 edges of every tet.

    Args:
        tet: ``(4, T)`` long tetrahedron indices.
    """
    if tet.dim() != 2 or tet.size(0) != 4:
        raise ValueError(f"tet must have shape (4, T), got {tuple(tet.shape)}")
    if num_nodes is None:
        num_nodes = int(tet.max()) + 1 if tet.numel() else 0
    idx = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    pairs = torch.cat([tet[list(p)] for p in idx], dim=1)  # (2, 6T)
    return _undirected(pairs.long(), num_nodes)


def faces_from_tets(tet: Tensor) -> Tensor:
    """The 4 triangles of every tetrahedron, ``(4, T) -> (3, 4T)`` (the paper's 2591 tets -> 10364 faces)."""
    return torch.cat([tet[[0, 2, 1]], tet[[0, 1, 3]], tet[[1, 2, 3]], tet[[0, 3, 2]]], dim=1)
