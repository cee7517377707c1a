"""Watermark extracting sub-network (the paper's Fig. 3, bottom)."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor, nn
from torch_geometric.nn import global_mean_pool

from lit_meshwm.models.features import MeshNetwork


class MeshExtractor(MeshNetwork):
    r"""Reads ``num_bits`` logits from a (possibly attacked) mesh of any size and topology.

    ``num_blocks`` residual blocks, global average pooling (symmetric, so the output is invariant to
    vertex reordering) and a two-layer MLP. Logits ``> 0`` decode to bit 1.

    Args:
        num_bits (int): message length ``L``. (default: ``64``)
        hidden_channels (int): feature width. (default: ``64``)
        num_blocks (int): residual blocks. (default: ``5``)
        mlp_channels (int): hidden size of the MLP. (default: ``hidden_channels``)
        degree_norm, batch_norm, sparse: as in :class:`MeshEmbedder`.

    Shapes:
        - **input:** ``pos (N, 3)``, ``edge_index (2, E)``, ``batch (N,)``
        - **output:** ``msg_logits (B, L)``
    """

    def __init__(
        self,
        num_bits: int = 64,
        hidden_channels: int = 64,
        num_blocks: int = 5,
        mlp_channels: Optional[int] = None,
        degree_norm: bool = True,
        batch_norm: bool = True,
        sparse: bool = True,
        input_features: str = "xyz",
    ):
        super().__init__()
        self._init_mesh_network(input_features, hidden_channels, num_blocks, degree_norm, batch_norm, sparse)
        self.num_bits = num_bits
        mlp_channels = mlp_channels or hidden_channels
        self.mlp = nn.Sequential(
            nn.Linear(hidden_channels, mlp_channels), nn.ReLU(), nn.Linear(mlp_channels, num_bits)
        )

    def forward(
        self,
        pos: Tensor,
        edge_index: Tensor,
        batch: Optional[Tensor] = None,
        num_graphs: Optional[int] = None,
        adj: Optional[Tensor] = None,
    ) -> Tensor:
        if batch is None:
            batch = pos.new_zeros(pos.size(0), dtype=torch.long)
            num_graphs = 1
        if adj is None:
            adj = self.adjacency(edge_index, pos.size(0), pos.dtype)
        feat = self.vertex_features(pos, edge_index, adj)  # (N, H)
        pooled = global_mean_pool(feat, batch, size=num_graphs)  # (B, H)
        return self.mlp(pooled)  # (B, L)
