"""Bit-level metrics."""
from __future__ import annotations

from torch import Tensor


def bit_accuracy(msg_logits: Tensor, msg: Tensor) -> Tensor:
    """Fraction of bits decoded correctly; a logit ``> 0`` decodes to 1 (threshold 0 on logits, i.e.
    0.5 on probabilities). Mean over bits and meshes, as a 0-dim tensor."""
    return ((msg_logits > 0).to(msg.dtype) == msg).float().mean()


def bit_accuracy_per_mesh(msg_logits: Tensor, msg: Tensor) -> Tensor:
    """``(B,)`` per-mesh bit accuracy."""
    return ((msg_logits > 0).to(msg.dtype) == msg).float().mean(-1)
