r"""Curvature-null projection: a displacement moved to a nearby one that keeps every vertex curvature.

The paper's vertex curvature :math:`cur(i) = \sum_{j \in \mathcal{N}(i)} \cos\theta_{ij}`
(:func:`lit_meshwm.losses.curvature.vertex_curvature`) gives one constraint per vertex, so the displacements
that leave all of them unchanged form a manifold of dimension about :math:`2N` in the :math:`3N` of all
displacements: there is room to move vertices without any curvature change (rigid motions are a small part
of it). :func:`curvature_null` takes a displacement :math:`d` of vertices :math:`x` and returns a nearby one
on that manifold by Gauss-Newton steps, each the minimum-norm correction

.. math::
    d \leftarrow d - J^T (J J^T + \epsilon I)^{-1} \big(cur(x + d) - cur(x)\big), \qquad J = \partial cur / \partial x
    \text{ at } x + d,

solved by Jacobi-preconditioned conjugate gradients (:math:`J` is assembled in closed form as a sparse matrix once
per step: about 21 non-zeros per vertex), each vertex's move cut to its mean edge length (``TRUST``), with a
backtracking line search. ``l_cur`` then falls to the residual that the steps leave. It is a fixed geometric
layer, not a learned one, and it needs the faces (the vertex normals). The gradient is that of the linearised
projection at the result, :math:`g \mapsto g - J^T (J J^T + \epsilon I)^{-1} J g`, from one more CG solve, so no
graph of the iterations is kept.

What it does not keep: a sum of cosines does not see a vertex slide across a thin triangle, so the correction
folds some faces over that the input displacement kept. Measured with ``meshwm_general_64_dense`` (4 steps,
the paper's unit cube) on the real meshes of ``../shared/meshes``: 0.25-1.8 % of the faces (the raw displacement
folds 0-0.08 %); holding the folded faces' normals as further constraints, or halving the correction at their
corners, gave the curvature change back (``docs/training.md``).
"""
from __future__ import annotations

from typing import Callable, Optional

import torch
from torch import Tensor

from lit_meshwm.geometry import vertex_normals
from lit_meshwm.losses.curvature import vertex_curvature

#: Tikhonov term of the CG system, relative to its mean diagonal (keeps rows of degenerate vertices solvable).
DAMPING = 1e-6
#: Mean squared curvature change (l_cur) below which no further step is taken.
TOLERANCE = 1e-8
#: Fractions of a Gauss-Newton step tried in turn, the first that lowers the curvature residual kept.
LINE_SEARCH = (1.0, 0.5, 0.25)
#: Longest move of a vertex in one Gauss-Newton step, in its mean edge length at the input (a trust region per
#: vertex: without it a step can throw a vertex of a thin part 60 edge lengths away while the residual falls).
TRUST = 1.0


class _Pattern:
    """Where ``J``'s entries go, from the topology alone (one sort per projection, reused by every step).

    ``J``'s entries, as (row ``i``, vertex ``k``, 3 values): an edge ``ij`` gives ``g_ij`` at ``j`` and
    ``-g_ij`` at ``i``; a face ``f`` gives each of its corners ``i`` the value ``q_i x w_k`` at each of its
    vertices ``k`` (:func:`_operators`), 2 E + 9 F entries in this order, duplicates summed."""

    def __init__(self, face: Tensor, edge_index: Tensor, n: int):
        row, col = edge_index
        rows = torch.cat([row, row] + [face[a] for a in range(3) for _ in range(3)])
        verts = torch.cat([col, row] + [face[b] for _ in range(3) for b in range(3)])
        keys, self.inverse = torch.unique(rows * n + verts, return_inverse=True)  # sorted by row, then vertex
        r, k = keys // n, keys % n
        self.n, self.size = n, len(keys)
        self.cols = (3 * k.unsqueeze(-1) + torch.arange(3, device=k.device)).reshape(-1)  # (3U,), ascending in a row
        self.crow = torch.zeros(n + 1, dtype=torch.long, device=k.device)
        self.crow[1:] = torch.bincount(r, minlength=n).cumsum(0) * 3
        r3 = r.repeat_interleave(3)
        self.order = torch.argsort(self.cols * n + r3)  # the transpose's rows 3k + c, then i
        self.t_cols = r3[self.order]
        self.t_crow = torch.zeros(3 * n + 1, dtype=torch.long, device=k.device)
        self.t_crow[1:] = torch.bincount(self.cols, minlength=3 * n).cumsum(0)

    def matrices(self, vals: Tensor) -> tuple[Tensor, Tensor]:
        """``J (N, 3N)`` and ``J^T (3N, N)`` (CSR) from the entries' values ``(2 E + 9 F, 3)``."""
        summed = vals.new_zeros(self.size, 3).index_add(0, self.inverse, vals).reshape(-1)  # (3U,)
        n = self.n
        mat = torch.sparse_csr_tensor(self.crow, self.cols, summed, (n, 3 * n), check_invariants=False)
        mat_t = torch.sparse_csr_tensor(self.t_crow, self.t_cols, summed[self.order], (3 * n, n),
                                        check_invariants=False)
        return mat, mat_t


def _operators(x: Tensor, face: Tensor, edge_index: Tensor, pattern: _Pattern) -> tuple[Callable, Callable, Tensor]:
    r"""``(v -> J^T v, u -> J u, scale)`` at ``x``: ``J`` in closed form, assembled once as a sparse matrix, and
    ``scale (N,)`` about the squared norm of each of its rows, the Jacobi preconditioner.

    With :math:`u_{ij}` the unit edge, :math:`l_{ij}` its length and :math:`n_i = m_i / |m_i|` the normal of
    the sum :math:`m_i` of incident face normals :math:`c_f = (x_b - x_a) \times (x_c - x_a)`:
    :math:`\partial \cos\theta_{ij} / \partial x_j = (n_i - (u_{ij} \cdot n_i) u_{ij}) / l_{ij} = g_{ij}`
    (and :math:`-g_{ij}` for :math:`x_i`), and through the normal
    :math:`\delta cur_i = q_i \cdot \delta m_i`, :math:`q_i = (I - n_i n_i^T) \sum_j u_{ij} / |m_i|`, where
    :math:`\partial (q \cdot c_f) / \partial x_k = q \times w_k` (:math:`w_a = x_c - x_b` and cyclically).
    Vertices without a normal (:func:`lit_meshwm.geometry.vertex_normals` gives them 0) get zero rows, as there.
    ``scale`` is :math:`\sum_j 1/l_{ij}^2 + (\sum_j 1/l_{ij})^2`: a neighbour's move along the normal changes
    :math:`\cos\theta_{ij}` by about :math:`1/l_{ij}` of it, the vertex's own by the sum (edge lengths vary a
    hundredfold on real meshes).
    """
    x = x.detach()
    n, length = vertex_normals(x, face, with_length=True)  # (N, 3), (N, 1)
    row, col = edge_index
    e = x[col] - x[row]
    ell = e.norm(dim=-1, keepdim=True).clamp(min=1e-12)
    u = e / ell  # (E, 3)
    g = (n[row] - (u * n[row]).sum(-1, keepdim=True) * u) / ell  # (E, 3)
    s = torch.zeros_like(x).index_add(0, row, u)
    q = (s - (s * n).sum(-1, keepdim=True) * n) / length.clamp(min=1e-12)
    q = torch.where(n.norm(dim=-1, keepdim=True) > 0.5, q, torch.zeros_like(q))
    f0, f1, f2 = face
    w = (x[f2] - x[f1], x[f0] - x[f2], x[f1] - x[f0])
    qf = [q[corner] for corner in face]
    vals = torch.cat([g, -g] + [torch.cross(qf[a], w[b], dim=-1) for a in range(3) for b in range(3)])
    mat, mat_t = pattern.matrices(vals)
    inv = 1.0 / ell[:, 0]
    sums = x.new_zeros(x.size(0))
    scale = sums.index_add(0, row, inv.pow(2)) + sums.index_add(0, row, inv).pow(2)

    def jt(v: Tensor) -> Tensor:
        return (mat_t @ v).view(-1, 3)  # (N, 3)

    def j(du: Tensor) -> Tensor:
        return mat @ du.reshape(-1)  # (N,)

    return jt, j, scale


def _solve(jt: Callable, j: Callable, b: Tensor, scale: Tensor, iters: int) -> Tensor:
    """``iters`` steps of Jacobi-preconditioned conjugate gradients (``scale``: see :func:`_operators`) on
    ``(J J^T + eps I) y = b`` from ``y = 0``, ``eps``: ``DAMPING`` times the mean of ``scale``."""
    damping = DAMPING * float(scale.mean())
    m_inv = 1.0 / (scale + damping)
    y, r = torch.zeros_like(b), b.clone()
    z = m_inv * r
    p, rz = z.clone(), (r * z).sum()
    for _ in range(iters):
        if rz <= 0:
            break
        ap = j(jt(p)) + damping * p
        alpha = rz / (p * ap).sum().clamp(min=torch.finfo(b.dtype).tiny)
        y, r = y + alpha * p, r - alpha * ap
        z = m_inv * r
        rz_new = (r * z).sum()
        p, rz = z + (rz_new / rz) * p, rz_new
    return y


def _line_search(d: Tensor, step: Tensor, pos: Tensor, face: Tensor, edge_index: Tensor, cur0: Tensor,
                 residual: float) -> Optional[tuple[Tensor, Tensor]]:
    """``(d - t step, its curvature)`` for the first ``t`` in ``LINE_SEARCH`` that lowers the curvature residual
    below ``residual``, or ``None``: a full Gauss-Newton step overshoots where the displacement is large against
    the edges."""
    for t in LINE_SEARCH:
        trial = d - t * step
        cur = vertex_curvature(pos + trial, face, edge_index)
        if float((cur - cur0).pow(2).sum()) < residual:
            return trial, cur
    return None


class _CurvatureNull(torch.autograd.Function):
    @staticmethod
    def forward(ctx, delta: Tensor, pos: Tensor, face: Tensor, edge_index: Tensor, steps: int, cg_iters: int):
        pos, d = pos.detach(), delta.detach()
        with torch.no_grad():
            cur0 = vertex_curvature(pos, face, edge_index)
            pattern = _Pattern(face, edge_index, pos.size(0))
            row, col = edge_index
            degree = torch.bincount(row, minlength=pos.size(0)).clamp(min=1)
            reach = TRUST * pos.new_zeros(pos.size(0)).index_add(0, row, (pos[col] - pos[row]).norm(dim=-1)) / degree
            cur = vertex_curvature(pos + d, face, edge_index)
            for _ in range(steps):
                residual = float((cur - cur0).pow(2).sum())
                if residual <= TOLERANCE * len(cur):
                    break
                x = pos + d
                jt, j, scale = _operators(x, face, edge_index, pattern)
                step = jt(_solve(jt, j, cur - cur0, scale, cg_iters))
                step = step * (reach / step.norm(dim=-1).clamp(min=1e-12)).clamp(max=1).unsqueeze(-1)
                found = _line_search(d, step, pos, face, edge_index, cur0, residual)
                if found is None:
                    break
                d, cur = found
        ctx.save_for_backward(pos + d, face, edge_index)
        ctx.cg_iters, ctx.pattern = cg_iters, pattern
        return d

    @staticmethod
    def backward(ctx, grad: Tensor):
        x, face, edge_index = ctx.saved_tensors
        with torch.no_grad():
            jt, j, scale = _operators(x, face, edge_index, ctx.pattern)
            out = grad - jt(_solve(jt, j, j(grad), scale, ctx.cg_iters))
        return out, None, None, None, None, None


def curvature_null(delta: Tensor, pos: Tensor, face: Tensor, edge_index: Tensor, steps: int = 2,
                   cg_iters: int = 60) -> Tensor:
    r"""The displacement near ``delta (N, 3)`` that keeps the vertex curvature of ``pos (N, 3)``.

    Args:
        delta: displacement of ``pos`` (a batch of meshes is one system: its blocks do not interact).
        pos: vertices; ``face (3, F)``; ``edge_index (2, E)`` both directions.
        steps: Gauss-Newton steps (0: ``delta`` unchanged).
        cg_iters: conjugate-gradient iterations per step (the residual l_cur falls with both).

    Returns:
        ``(N, 3)``; differentiable in ``delta`` (the linearised projection at the result).
    """
    if steps <= 0:
        return delta
    return _CurvatureNull.apply(delta, pos, face, edge_index, int(steps), int(cg_iters))
