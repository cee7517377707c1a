"""Watermark extracting sub-network (the paper's Fig. 3, bottom)."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor, nn
from torch_geometric.nn import global_mean_pool

from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.models.features import LAPLACIAN_SCALE, MeshNetwork


class MeshExtractor(MeshNetwork):
    r"""Reads ``num_bits`` logits from a (possibly attacked) mesh of any size and topology.

    ``num_blocks`` residual blocks, global average pooling (symmetric, so the output is invariant to
    vertex reordering) and a two-layer MLP. Logits ``> 0`` decode to bit 1.

    Args:
        num_bits (int): message length ``L``. (default: ``64``)
        hidden_channels (int): feature width. (default: ``64``)
        num_blocks (int): residual blocks. (default: ``5``)
        mlp_channels (int): hidden size of the MLP. (default: ``hidden_channels``)
        degree_norm, batch_norm, sparse, input_features, frame: as in :class:`MeshEmbedder`.
        readout (str): ``"mean"`` (the paper: global average pooling, then the MLP) or ``"correlation"``
            (a recipe option, beyond the paper): the MLP's logits plus, per bit ``k``, a matched filter
            :math:`\frac{1}{N}\sum_v \langle w_k(v), r(v) \rangle` of learned per-vertex weights
            ``w_k`` (a linear head on the features) against a fixed per-vertex signal ``r``, batch-normalised.
            A displacement-carried bit is a correlation; pooling followed by an MLP has to discover that
            product, the readout has it built in (measured: much faster training, docs/training.md).
        correlate (str): the signal ``r``: ``"laplacian"`` (the uniform Laplacian coordinates, where a
            small displacement stands out of the shape) or ``"laplacian+xyz"`` (plus the centred
            coordinates, for smooth displacements). (default: ``"laplacian"``)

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
        readout: str = "mean",
        correlate: str = "laplacian",
        frame: str = "world",
    ):
        super().__init__()
        self._init_mesh_network(input_features, hidden_channels, num_blocks, degree_norm, batch_norm, sparse, frame)
        self.num_bits = num_bits
        mlp_channels = mlp_channels or hidden_channels
        self.mlp = nn.Sequential(
            nn.Linear(hidden_channels, mlp_channels), nn.ReLU(), nn.Linear(mlp_channels, num_bits)
        )
        if readout not in ("mean", "correlation"):
            raise ValueError(f"readout must be 'mean' or 'correlation', got {readout!r}")
        if correlate not in ("laplacian", "laplacian+xyz"):
            raise ValueError(f"correlate must be 'laplacian' or 'laplacian+xyz', got {correlate!r}")
        self.readout, self.correlate = readout, correlate
        self.num_signals = 3 if correlate == "laplacian" else 6
        if readout == "correlation":
            self.probe = nn.Linear(hidden_channels, self.num_signals * num_bits)
            self.corr_norm = nn.BatchNorm1d(num_bits)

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
        if num_graphs is None:
            num_graphs = int(batch.max()) + 1 if batch.numel() else 1
        pos, _ = self.canonical(pos, batch, num_graphs)
        feat = self.vertex_features(pos, edge_index, adj)  # (N, H)
        pooled = global_mean_pool(feat, batch, size=num_graphs)  # (B, H)
        logits = self.mlp(pooled)  # (B, L)
        if self.readout == "correlation":
            mean_adj = adj if self.sparse and self.degree_norm else None
            signal = LAPLACIAN_SCALE * (pos - neighbour_mean(pos, edge_index, mean_adj))  # (N, 3)
            if self.correlate == "laplacian+xyz":
                centred = pos - global_mean_pool(pos, batch, size=num_graphs)[batch]  # (N, 3)
                signal = torch.cat([signal, centred], dim=-1)  # (N, 6)
            weights = self.probe(feat).view(-1, self.num_bits, self.num_signals)  # (N, L, S)
            corr = torch.einsum("nls,ns->nl", weights, signal)  # (N, L)
            logits = logits + self.corr_norm(global_mean_pool(corr, batch, size=num_graphs))
        return logits
