"""The combined training objective."""
from __future__ import annotations

from typing import Literal, Optional

from torch import Tensor, nn

from lit_meshwm.losses.curvature import curvature_consistency
from lit_meshwm.losses.fold import face_turn
from lit_meshwm.losses.message import message_bce, message_mse
from lit_meshwm.losses.vertex import vertex_mse


class WatermarkLoss(nn.Module):
    r""":math:`\mathcal{L} = \lambda_1 l_w + \lambda_2 l_{cur} + \lambda_3 l_m` (paper: 1, 1, 5).

    Args:
        w_msg (float): :math:`\lambda_1`. (default: ``1.0``)
        w_curvature (float): :math:`\lambda_2`; 0 skips the term (the ablation). (default: ``1.0``)
        w_vertex (float): :math:`\lambda_3`. (default: ``5.0``)
        msg_loss (str): ``"mse"`` (the paper's :math:`l_w`) or ``"bce"`` on logits. (default: ``"mse"``)
        curvature_budget (float, optional): penalise only the part of :math:`l_{cur}` above this value,
            :math:`\lambda_2 \max(0, l_{cur} - b)`: a budget rather than a trade-off, so the message
            loss is free below it (a recipe option, beyond the paper). (default: ``None``, the paper)
        w_fold (float): weight of :func:`lit_meshwm.losses.fold.face_turn`, faces turned past ``fold_cos``
            (beyond the paper: what l_cur does not see). (default: ``0.0``, off)
        fold_cos (float): the cosine below which a face's turn costs. (default: ``0.5``, 60 degrees)
    """

    def __init__(
        self,
        w_msg: float = 1.0,
        w_curvature: float = 1.0,
        w_vertex: float = 5.0,
        msg_loss: Literal["mse", "bce"] = "mse",
        curvature_budget: Optional[float] = None,
        w_fold: float = 0.0,
        fold_cos: float = 0.5,
    ):
        super().__init__()
        if msg_loss not in ("mse", "bce"):
            raise ValueError(f"msg_loss must be 'mse' or 'bce', got {msg_loss!r}")
        self.w_msg, self.w_curvature, self.w_vertex = w_msg, w_curvature, w_vertex
        self.msg_loss = msg_loss
        if curvature_budget is not None and curvature_budget < 0:
            raise ValueError(f"curvature_budget must be >= 0, got {curvature_budget}")
        self.curvature_budget = curvature_budget
        self.w_fold, self.fold_cos = w_fold, fold_cos

    def forward(
        self, msg_logits: Tensor, msg: Tensor, pos: Tensor, pos_w: Tensor, face: Tensor, edge_index: Tensor
    ) -> dict[str, Tensor]:
        l_w = (message_mse if self.msg_loss == "mse" else message_bce)(msg_logits, msg)
        l_m = vertex_mse(pos, pos_w)
        l_cur = curvature_consistency(pos, pos_w, face, edge_index)
        total = self.w_msg * l_w + self.w_vertex * l_m
        if self.w_curvature:
            excess = l_cur if self.curvature_budget is None else (l_cur - self.curvature_budget).clamp(min=0)
            total = total + self.w_curvature * excess
        out = {"loss": total, "loss_msg": l_w, "loss_vertex": l_m, "loss_curvature": l_cur}
        if self.w_fold:
            out["loss_fold"] = face_turn(pos, pos_w, face, self.fold_cos)
            out["loss"] = total + self.w_fold * out["loss_fold"]
        return out

    def extra_repr(self) -> str:
        return (f"w_msg={self.w_msg}, w_curvature={self.w_curvature}, w_vertex={self.w_vertex}, "
                f"msg_loss={self.msg_loss}, curvature_budget={self.curvature_budget}, w_fold={self.w_fold}")
