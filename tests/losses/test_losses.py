import numpy as np
import pytest
import torch
from helpers import assert_close

from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.geometry import vertex_normals
from lit_meshwm.losses import (
    WatermarkLoss,
    curvature_consistency,
    face_turn,
    message_bce,
    message_mse,
    vertex_curvature,
    vertex_mse,
)


def _naive_normals(pos, faces):
    n = np.zeros_like(pos)
    for a, b, c in faces:
        fn = np.cross(pos[b] - pos[a], pos[c] - pos[a])
        for v in (a, b, c):
            n[v] += fn
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _naive_curvature(pos, faces):
    n = _naive_normals(pos, faces)
    nbrs = [set() for _ in range(len(pos))]
    for f in faces:
        for i in range(3):
            for j in range(3):
                if i != j:
                    nbrs[f[i]].add(f[j])
    cur = np.zeros(len(pos))
    for i in range(len(pos)):
        for j in nbrs[i]:
            e = pos[j] - pos[i]
            cur[i] += e @ n[i] / np.linalg.norm(e)
    return cur


@pytest.fixture
def bumpy():
    verts, faces = synthetic.icosphere(2)
    frames = synthetic.smooth_deformations(verts, 2, seed=0)
    return mesh_to_data(frames[0], faces), mesh_to_data(frames[1], faces)


def test_vertex_normals_and_curvature_match_loop_oracle(bumpy):
    a, _ = bumpy
    faces = a.face.t().numpy()
    pos = a.pos.double()
    assert_close(vertex_normals(pos, a.face), torch.from_numpy(_naive_normals(pos.numpy(), faces)), atol=1e-9)
    cur = vertex_curvature(pos, a.face, a.edge_index)
    assert_close(cur, torch.from_numpy(_naive_curvature(pos.numpy(), faces)), atol=1e-9)


def test_curvature_is_zero_on_a_flat_patch_and_negative_on_a_convex_sphere(grid, icosphere):
    assert float(vertex_curvature(grid.pos, grid.face, grid.edge_index).abs().max()) < 1e-5
    assert float(vertex_curvature(icosphere.pos, icosphere.face, icosphere.edge_index).max()) < 0


def test_curvature_consistency_oracle_and_zero_when_unchanged(bumpy):
    a, b = bumpy
    pos0, pos1 = a.pos.double(), b.pos.double()
    faces = a.face.t().numpy()
    expected = np.mean((_naive_curvature(pos0.numpy(), faces) - _naive_curvature(pos1.numpy(), faces)) ** 2)
    assert abs(float(curvature_consistency(pos0, pos1, a.face, a.edge_index)) - expected) < 1e-9
    assert float(curvature_consistency(pos0, pos0, a.face, a.edge_index)) == 0.0


def test_vertex_mse_and_message_losses_against_formulas():
    pos = torch.randn(10, 3, dtype=torch.float64)
    pos_w = pos + 0.1
    assert abs(float(vertex_mse(pos, pos_w)) - 0.03) < 1e-12
    msg = torch.tensor([[1.0, 0.0, 1.0, 0.0]])
    logits = torch.tensor([[1.0, -1.0, 0.0, 3.0]])
    # (z+1)/2 = [1, 0, 0.5, 2] vs [1, 0, 1, 0] -> (0 + 0 + 0.25 + 4) / 4
    assert abs(float(message_mse(logits, msg)) - 4.25 / 4) < 1e-6
    expected_bce = -np.mean([np.log(1 / (1 + np.exp(-1))), np.log(1 - 1 / (1 + np.exp(1))), np.log(0.5),
                             np.log(1 - 1 / (1 + np.exp(-3)))])
    assert abs(float(message_bce(logits, msg)) - expected_bce) < 1e-6


def test_watermark_loss_weights_and_zero_distortion(bumpy):
    a, _ = bumpy
    msg = torch.randint(0, 2, (1, 8)).float()
    logits = msg * 2 - 1  # perfect in the paper's MSE units
    out = WatermarkLoss()(logits, msg, a.pos, a.pos, a.face, a.edge_index)
    assert float(out["loss"]) == 0.0
    pos_w = a.pos + 0.01 * torch.randn_like(a.pos)
    out = WatermarkLoss(w_msg=1, w_curvature=2, w_vertex=5)(logits, msg, a.pos, pos_w, a.face, a.edge_index)
    assert_close(out["loss"], 2 * out["loss_curvature"] + 5 * out["loss_vertex"])
    with pytest.raises(ValueError):
        WatermarkLoss(msg_loss="l1")


def test_curvature_budget_penalises_only_the_excess(bumpy):
    a, _ = bumpy
    msg = torch.tensor([[1.0, 0.0, 1.0, 0.0]])
    logits = 2 * msg - 1
    pos_w = a.pos + 0.01 * torch.randn(a.pos.shape, generator=torch.Generator().manual_seed(0))
    plain = WatermarkLoss(w_curvature=10, w_vertex=0)(logits, msg, a.pos, pos_w, a.face, a.edge_index)
    l_cur = float(plain["loss_curvature"])
    below = WatermarkLoss(w_curvature=10, w_vertex=0, curvature_budget=2 * l_cur)(logits, msg, a.pos, pos_w, a.face,
                                                                                  a.edge_index)
    above = WatermarkLoss(w_curvature=10, w_vertex=0, curvature_budget=l_cur / 4)(logits, msg, a.pos, pos_w, a.face,
                                                                                  a.edge_index)
    assert float(below["loss"]) == pytest.approx(float(below["loss_msg"]))  # under budget: no curvature term
    assert float(above["loss"] - above["loss_msg"]) == pytest.approx(10 * 0.75 * l_cur, rel=1e-4)
    assert float(below["loss_curvature"]) == pytest.approx(l_cur)  # the logged l_cur is always the full value
    with pytest.raises(ValueError):
        WatermarkLoss(curvature_budget=-1.0)


def test_face_turn_charges_folded_faces_only():
    pos = torch.tensor([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 2, 2]])
    face = torch.tensor([[0, 1], [1, 3], [2, 2]])  # two triangles of a unit square; vertex 4 is unused
    assert float(face_turn(pos, pos, face)) == 0.0
    c, s_ = float(np.cos(0.5)), float(np.sin(0.5))  # a rigid turn of 29 degrees: under the 60-degree limit
    rot = torch.tensor([[c, -s_, 0], [s_, c, 0], [0, 0, 1]], dtype=torch.float32) @ torch.tensor(
        [[1.0, 0, 0], [0, c, -s_], [0, s_, c]])
    assert float(face_turn(pos, pos @ rot.T, face)) == pytest.approx(0.0, abs=1e-6)
    folded = pos.clone()
    folded[3] = torch.tensor([0.2, 0.2, 0.0])  # vertex 3 slides across the diagonal: face 1 turns over
    assert float(face_turn(pos, folded, face)) == pytest.approx((0.5 + 1.0) / 2)
    degenerate = pos.clone()
    degenerate[3] = degenerate[1]  # face 1 collapses to a segment: no normal, no charge
    assert float(face_turn(pos, degenerate, face)) == 0.0


def test_watermark_loss_adds_the_fold_term_when_weighted(bumpy):
    a, _ = bumpy
    msg = torch.tensor([[1.0, 0.0, 1.0, 0.0]])
    logits = 2 * msg - 1
    pos_w = a.pos + 0.05 * torch.randn(a.pos.shape, generator=torch.Generator().manual_seed(0))
    plain = WatermarkLoss()(logits, msg, a.pos, pos_w, a.face, a.edge_index)
    fold = WatermarkLoss(w_fold=3.0)(logits, msg, a.pos, pos_w, a.face, a.edge_index)
    assert "loss_fold" not in plain and float(fold["loss_fold"]) > 0
    assert_close(fold["loss"], plain["loss"] + 3.0 * fold["loss_fold"])
