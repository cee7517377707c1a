"""Row-normalised sparse adjacency: the fast path of mean aggregation over mesh neighbours."""
from __future__ import annotations

import warnings
from typing import Optional

import torch
from torch import Tensor


def mean_adjacency(
    edge_index: Tensor, num_nodes: int, normalize: bool = True, dtype: Optional[torch.dtype] = None
) -> Tensor:
    """Sparse CSR adjacency ``A`` with ``A[i, j] = 1/deg(i)`` (or 1 without degree normalisation).

    ``A @ x`` is then the mean (or sum) of the neighbours' features. Built in O(E) without sorting,
    because ``edge_index`` is sorted by row everywhere in lit_meshwm (see :mod:`.edges`); a batch of
    such graphs, concatenated with node offsets, stays sorted.

    Args:
        edge_index: ``(2, E)`` long, sorted by row.
        num_nodes: ``N``.
        normalize: divide by the degree (the paper's degree normalisation).

    Returns:
        ``(N, N)`` ``torch.sparse_csr`` tensor.
    """
    row, col = edge_index[0], edge_index[1]
    deg = torch.bincount(row, minlength=num_nodes)  # (N,)
    crow = torch.zeros(num_nodes + 1, dtype=torch.long, device=row.device)
    crow[1:] = torch.cumsum(deg, 0)
    dtype = dtype or torch.get_default_dtype()
    if normalize:
        values = (1.0 / deg.clamp(min=1).to(dtype))[row]  # (E,)
    else:
        values = torch.ones(row.numel(), dtype=dtype, device=row.device)
    with warnings.catch_warnings():  # "CSR support is in beta": the ops used here are stable
        warnings.simplefilter("ignore", UserWarning)
        return torch.sparse_csr_tensor(crow, col, values, size=(num_nodes, num_nodes), check_invariants=False)


def neighbour_mean(x: Tensor, edge_index: Tensor, adj: Optional[Tensor] = None) -> Tensor:
    """Mean of each vertex's neighbours' rows of ``x`` ``(N, C) -> (N, C)``; isolated vertices give 0."""
    if adj is None:
        adj = mean_adjacency(edge_index, x.size(0), dtype=x.dtype)
    return spmm(adj, x)


def transpose_symmetric(adj: Tensor) -> Tensor:
    """``A^T`` of a :func:`mean_adjacency` CSR in O(E), without sorting.

    The sparsity pattern of a mesh adjacency is symmetric, so ``A^T`` has the same ``crow``/``col``;
    only the values move: ``A^T[i, j] = A[j, i] = 1/deg(j)``, i.e. ``1/deg[col]``.
    """
    crow, col, values = adj.crow_indices(), adj.col_indices(), adj.values()
    deg = (crow[1:] - crow[:-1]).to(values.dtype)  # (N,)
    if values.numel() and bool(torch.all(values == 1)):
        values_t = values
    else:
        values_t = (1.0 / deg.clamp(min=1))[col]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return torch.sparse_csr_tensor(crow, col, values_t, size=adj.shape, check_invariants=False)


class _SymmetricSpMM(torch.autograd.Function):
    """``A @ x`` whose backward uses the precomputed ``A^T`` (torch's generic CSR backward sorts)."""

    @staticmethod
    def forward(ctx, adj: Tensor, adj_t: Tensor, x: Tensor) -> Tensor:
        ctx.save_for_backward(adj_t)
        return torch.sparse.mm(adj, x)

    @staticmethod
    def backward(ctx, grad: Tensor):
        (adj_t,) = ctx.saved_tensors
        return None, None, torch.sparse.mm(adj_t, grad)


def spmm(adj: Tensor, x: Tensor) -> Tensor:
    """``adj @ x`` for a :func:`mean_adjacency` CSR, with a sort-free backward pass."""
    if not x.requires_grad:
        return torch.sparse.mm(adj, x)
    adj_t = getattr(adj, "_lit_transpose", None)
    if adj_t is None:
        adj_t = transpose_symmetric(adj)
        setattr(adj, "_lit_transpose", adj_t)  # built once per adjacency, reused by every layer
    return _SymmetricSpMM.apply(adj, adj_t, x)
