"""Face-turn penalty: what the paper's curvature does not see, a face turned over by the watermark."""
from __future__ import annotations

import torch
from torch import Tensor

from lit_meshwm.geometry.normals import face_normals


def face_turn(pos: Tensor, pos_w: Tensor, face: Tensor, cos_limit: float = 0.5) -> Tensor:
    r"""Mean over faces of :math:`\max(0, c - \cos\phi_f)`, :math:`\phi_f` the angle between a face's normal
    before and after (``c = cos_limit``: 0.5 lets a face turn by up to 60 degrees for free). A sum of cosines
    per vertex (:func:`lit_meshwm.losses.curvature.vertex_curvature`) keeps its value while a vertex slides
    across a thin triangle and folds it over; this term charges for it. Faces of zero area count as unturned.

    Args:
        pos, pos_w: ``(N, 3)`` vertices before and after; ``face (3, F)``.
    """
    n0, n1 = face_normals(pos, face), face_normals(pos_w, face)  # unit (zero for degenerate faces)
    valid = (n0.norm(dim=-1) > 0.5) & (n1.norm(dim=-1) > 0.5)
    cos = torch.where(valid, (n0 * n1).sum(-1), torch.ones_like(n0[:, 0]))
    return (cos_limit - cos).clamp(min=0).mean()
