"""One attack per mini-batch, drawn with normalised weights (the paper's attack-layer selection)."""
from __future__ import annotations

from typing import Optional, Sequence, cast

import torch
from torch import Tensor, nn
from torch_geometric.data import Data

from lit_meshwm.attacks.base import Attack


class RandomAttack(nn.Module):
    """Picks one of ``attacks`` per call (uniformly unless ``weights`` are given) and applies it with a
    strength sampled from its range.

    Args:
        attacks (list[Attack]): the attack layers.
        weights (list[float], optional): sampling weights, normalised to probabilities.
    """

    probs: Tensor  # buffer

    def __init__(self, attacks: Sequence[Attack], weights: Optional[Sequence[float]] = None):
        super().__init__()
        if len(attacks) == 0:
            raise ValueError("RandomAttack needs at least one attack")
        self.attacks = nn.ModuleList(attacks)
        w = torch.ones(len(attacks)) if weights is None else torch.as_tensor(weights, dtype=torch.float)
        if w.numel() != len(attacks) or (w < 0).any() or w.sum() <= 0:
            raise ValueError(f"RandomAttack: weights {list(w.tolist())} do not match {len(attacks)} attacks")
        self.register_buffer("probs", w / w.sum(), persistent=False)

    @property
    def names(self) -> list[str]:
        return [cast(Attack, a).name for a in self.attacks]

    def forward(self, mesh: Data, generator: Optional[torch.Generator] = None) -> tuple[Data, str]:
        i = int(torch.multinomial(self.probs.cpu(), 1, generator=generator))
        attack = cast(Attack, self.attacks[i])
        return attack(mesh, generator=generator), attack.name
