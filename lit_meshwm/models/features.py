"""The feature learning module F: cascaded graph residual blocks."""
from __future__ import annotations

from torch import Tensor, nn

from lit_meshwm.nn import GraphResBlock
from lit_meshwm.typing import Adj


class FeatureModule(nn.Module):
    """``num_blocks`` graph residual blocks, ``in_channels -> hidden_channels -> ... -> hidden_channels``.

    Shapes: ``(N, C_in)`` -> ``(N, hidden_channels)``.
    """

    def __init__(
        self,
        in_channels: int = 3,
        hidden_channels: int = 64,
        num_blocks: int = 5,
        degree_norm: bool = True,
        batch_norm: bool = True,
    ):
        super().__init__()
        sizes = [in_channels] + [hidden_channels] * num_blocks
        self.blocks = nn.ModuleList(
            GraphResBlock(a, b, degree_norm=degree_norm, batch_norm=batch_norm) for a, b in zip(sizes, sizes[1:])
        )

    def forward(self, x: Tensor, adj: Adj) -> Tensor:
        for block in self.blocks:
            x = block(x, adj)
        return x
