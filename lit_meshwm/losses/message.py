"""Message losses on extractor logits ``(B, L)`` against bits ``(B, L)`` in {0, 1}."""
from __future__ import annotations

import torch.nn.functional as F
from torch import Tensor


def message_mse(msg_logits: Tensor, msg: Tensor) -> Tensor:
    r"""The paper's :math:`l_w = \frac{1}{L}\|w_{in} - w_{ext}\|^2` with :math:`w_{ext} = (z + 1)/2`.

    The extractor outputs logits ``z`` decoded by ``z > 0``; the paper's output in {0, 1} units is
    ``(z + 1) / 2`` (so its 0.5 threshold is our 0). Mean over bits and meshes.
    """
    return ((msg_logits + 1) / 2 - msg).pow(2).mean()


def message_bce(msg_logits: Tensor, msg: Tensor) -> Tensor:
    """Binary cross-entropy on logits (HiDDeN-style recipes); mean over bits and meshes."""
    return F.binary_cross_entropy_with_logits(msg_logits, msg)
