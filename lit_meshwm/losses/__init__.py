"""Losses: plain functions, one per file, and the weighted :class:`WatermarkLoss`."""
from lit_meshwm.losses.curvature import curvature_consistency, vertex_curvature
from lit_meshwm.losses.fold import face_turn
from lit_meshwm.losses.message import message_bce, message_mse
from lit_meshwm.losses.vertex import vertex_mse
from lit_meshwm.losses.watermark import WatermarkLoss

__all__ = [
    "WatermarkLoss", "curvature_consistency", "face_turn", "message_bce", "message_mse", "vertex_curvature",
    "vertex_mse",
]
