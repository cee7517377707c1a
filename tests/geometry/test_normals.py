"""Vertex normals: unit on a surface, 0 where incident face normals cancel (interior tet vertices)."""
from __future__ import annotations

import numpy as np
import torch

from lit_meshwm.data.tet import orient_tets, tet_faces
from lit_meshwm.geometry import edges_from_faces, vertex_normals
from lit_meshwm.losses import curvature_consistency


def _cube_with_centre():
    """A cube's 8 corners and its centre (index 8), as 12 tets: the centre and each boundary triangle."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float64)
    pos = np.vstack([corners, [[0.5, 0.5, 0.5]]]) * 0.7 + 0.1  # off-grid values: float32 rounding happens
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    tets = orient_tets(pos, np.array([[8, *t] for t in tris]))
    return pos, torch.from_numpy(tet_faces(tets)).t().contiguous()


def test_interior_tet_vertex_has_no_normal_in_float32_and_float64():
    pos, face = _cube_with_centre()
    for dtype in (torch.float32, torch.float64):
        n = vertex_normals(torch.from_numpy(pos).to(dtype), face)
        assert torch.equal(n[8], torch.zeros(3, dtype=dtype))  # rounding noise is not a direction
        assert torch.allclose(n[:8].norm(dim=-1), torch.ones(8, dtype=dtype), atol=1e-6)
        outward = torch.from_numpy(pos[:8] - pos[8]).to(dtype)
        assert bool(((n[:8] * outward).sum(-1) > 0).all())  # corners point away from the centre


def test_curvature_loss_on_a_tet_mesh_does_not_depend_on_the_precision():
    pos, face = _cube_with_centre()
    edge_index = edges_from_faces(face, 9)
    g = torch.Generator().manual_seed(0)
    pos_w = torch.from_numpy(pos) + 0.01 * torch.randn(9, 3, generator=g, dtype=torch.float64)
    l64 = curvature_consistency(torch.from_numpy(pos), pos_w, face, edge_index)
    l32 = curvature_consistency(torch.from_numpy(pos).float(), pos_w.float(), face, edge_index)
    assert float(l64) > 0
    assert abs(float(l32) - float(l64)) < 1e-4 * float(l64) + 1e-7


def test_normals_of_an_open_surface_are_unit_and_differentiable():
    pos = torch.tensor([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]], requires_grad=True)
    face = torch.tensor([[0, 1], [1, 3], [2, 2]])  # two triangles
    n = vertex_normals(pos, face)
    assert torch.allclose(n.norm(dim=-1), torch.ones(4))
    n[:, 2].sum().backward()
    assert pos.grad is not None and torch.isfinite(pos.grad).all()
