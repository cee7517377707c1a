"""Shared test helpers: vertex permutation and a tolerance assert that reports where it failed."""
from __future__ import annotations

import numpy as np
import torch
import trimesh
from torch import nn
from torch_geometric.data import Data

from lit_meshwm.geometry import edges_from_faces


def permute_vertices(data: Data, perm: torch.Tensor) -> Data:
    """Relabel the mesh so that new vertex ``k`` is old vertex ``perm[k]``; faces follow."""
    inv = torch.empty_like(perm)
    inv[perm] = torch.arange(perm.numel())
    face = inv[data.face]
    out = data.clone()
    out.pos, out.face = data.pos[perm], face
    out.edge_index = edges_from_faces(face, perm.numel())
    return out


def assert_close(actual, expected, rtol=1e-5, atol=1e-6, msg=""):
    diff = (actual - expected).abs()
    tol = atol + rtol * expected.abs()
    if not bool((diff <= tol).all()):
        idx = int(torch.argmax(diff - tol))
        raise AssertionError(
            f"{msg} max abs diff {float(diff.max()):.3g} at flat index {idx} "
            f"(actual {float(actual.flatten()[idx]):.6g}, expected {float(expected.flatten()[idx]):.6g})"
        )


class OracleExtractor(nn.Module):
    """Returns fixed logits whatever the mesh (to test the message layer through the API)."""

    def __init__(self, logits):
        super().__init__()
        self.num_bits = len(logits)
        self.register_buffer("logits", torch.as_tensor(np.asarray(logits), dtype=torch.float32).view(1, -1))

    def forward(self, pos, edge_index, batch=None, num_graphs=None, adj=None):
        return self.logits


def irregular_sphere(seed=0, n=1500):
    """A mesh with irregular connectivity: the convex hull of random points on a bumpy sphere."""
    rng = np.random.default_rng(seed)
    p = rng.standard_normal((n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p *= (1.0 + 0.2 * np.sin(4 * p[:, :1]) * np.cos(3 * p[:, 1:2]))
    hull = trimesh.convex.convex_hull(p)
    d = np.asarray(hull.vertices)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)  # the hull's connectivity, the bumps put back
    v = d * (1.0 + 0.2 * np.sin(4 * d[:, :1]) * np.cos(3 * d[:, 1:2]))
    return v, np.asarray(hull.faces, dtype=np.int64)
