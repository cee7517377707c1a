"""Watermark extracting sub-network (the paper's Fig. 3, bottom)."""
from __future__ import annotations

from typing import Optional, Sequence, Union

import torch
from torch import Tensor, nn
from torch_geometric.nn import global_mean_pool

from lit_meshwm.geometry import mean_adjacency
from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.models.features import LAPLACIAN_SCALE, MeshNetwork, band_vectors

READOUTS = ("mean", "correlation", "matched")
CORRELATE = ("laplacian", "laplacian+xyz", "laplacian+band")


class MeshExtractor(MeshNetwork):
    r"""Reads ``num_bits`` logits from a (possibly attacked) mesh of any size and topology.

    ``num_blocks`` residual blocks, global average pooling (symmetric, so the output is invariant to
    vertex reordering) and a two-layer MLP. Logits ``> 0`` decode to bit 1.

    Args:
        num_bits (int): message length ``L``. (default: ``64``)
        hidden_channels (int): feature width. (default: ``64``)
        num_blocks (int): residual blocks. (default: ``5``)
        mlp_channels (int): hidden size of the MLP. (default: ``hidden_channels``)
        degree_norm, batch_norm, sparse, input_features, frame: as in :class:`MeshEmbedder`. With
            ``frame="local"`` the matched filters' weights are combinations of the local frame's vectors and
            the signals are in units of each mesh's RMS radius, so the logits are invariant to rotation,
            translation and uniform scaling.
        readout (str): ``"mean"`` (the paper: global average pooling, then the MLP) or ``"correlation"``
            (a recipe option, beyond the paper): the MLP's logits plus, per bit ``k``, a matched filter
            :math:`\frac{1}{N}\sum_v \langle w_k(v), r(v) \rangle` of learned per-vertex weights
            ``w_k`` (a linear head on the features) against a fixed per-vertex signal ``r``, batch-normalised.
            A displacement-carried bit is a correlation; pooling followed by an MLP has to discover that
            product, the readout has it built in (measured: much faster training, docs/training.md).
            ``"matched"``: the same matched filters (the same weights, so a ``"correlation"`` card loads
            into it) and nothing else: no MLP term and no shift, each bit's correlation only scaled by
            its normalisation's gain over its running standard deviation, so a logit has the sign of its
            correlation. The correlation of a smooth displacement shrinks with the mesh's resolution
            (about 5x from 800 to 7k-50k vertices, measured on the real meshes), while the
            normalisation's per-bit shift and the MLP term do not: on dense meshes they decide bits the
            correlation alone gets right (``docs/training.md``, "Density").
        correlate (str): the signal ``r``: ``"laplacian"`` (the uniform Laplacian coordinates, where a
            small displacement stands out of the shape), ``"laplacian+xyz"`` (plus the centred
            coordinates, for smooth displacements) or ``"laplacian+band"``: plus a second matched filter,
            with its own weights and normalisation, against the band-pass coordinates
            :math:`S^a x - S^b x` of every ``(a, b)`` in ``band_steps`` (:math:`S`: the neighbour mean).
            Gaussian noise is white and mostly lands in the Laplacian band, while the displacements the
            models learn are smooth: measured on real meshes with ``meshwm_general_64``, noise of
            sigma 0.03 is 12-141x the displacement in the Laplacian band and 0.8-4.8x in
            :math:`S^4 - S^{16}` (``scripts/band_probe.py``). The band filter's normalisation starts
            with zero gain, so a card trained without it reads exactly as before until it is trained
            (``init_from`` such a card starts the band weights from its Laplacian ones:
            :meth:`band_from_laplacian`). A recipe option; measured, it does not close the real-mesh gap
            by itself (+0.9 points with the card frozen: ``docs/training.md``). (default: ``"laplacian"``)
        band_steps (list of (int, int)): the smoothing steps ``(a, b)``, ``a < b``, of each band of
            ``"laplacian+band"``. (default: ``((1, 4), (4, 16))``)

    Shapes:
        - **input:** ``pos (N, 3)``, ``edge_index (2, E)``, ``batch (N,)``
        - **output:** ``msg_logits (B, L)``
    """

    NEUTRAL_AT_INIT = ("band_probe.", "band_norm.")
    """State-dict prefixes that start with no effect on the logits: ``init_from`` a card without them
    (``correlate="laplacian"``) starts them fresh."""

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
        band_steps: Sequence[Sequence[int]] = ((1, 4), (4, 16)),
    ):
        super().__init__()
        self._init_mesh_network(input_features, hidden_channels, num_blocks, degree_norm, batch_norm, sparse, frame)
        self.num_bits = num_bits
        mlp_channels = mlp_channels or hidden_channels
        self.mlp = nn.Sequential(
            nn.Linear(hidden_channels, mlp_channels), nn.ReLU(), nn.Linear(mlp_channels, num_bits)
        )
        if readout not in READOUTS:
            raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
        if correlate not in CORRELATE:
            raise ValueError(f"correlate must be one of {CORRELATE}, got {correlate!r}")
        if correlate == "laplacian+band" and readout == "mean":
            raise ValueError("correlate='laplacian+band' needs a correlation readout")
        self.readout, self.correlate = readout, correlate
        self.num_signals = 6 if correlate == "laplacian+xyz" else 3
        if readout != "mean":
            # per bit, one weight vector per 3D signal: world components or local-frame coefficients
            self.probe = nn.Linear(hidden_channels, self.num_signals // 3 * self.vector_dim * num_bits)
            self.corr_norm = nn.BatchNorm1d(num_bits)
        self.band_steps = tuple((int(a), int(b)) for a, b in band_steps)
        if correlate == "laplacian+band":
            if not self.band_steps or any(not 0 <= a < b for a, b in self.band_steps):
                raise ValueError(f"band_steps must be pairs (a, b) with 0 <= a < b, got {band_steps!r}")
            self.band_probe = nn.Linear(hidden_channels, self.vector_dim * len(self.band_steps) * num_bits)
            self.band_norm = nn.BatchNorm1d(num_bits)
            nn.init.zeros_(self.band_norm.weight)  # zero gain: the band filter adds nothing until trained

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
        vectors: Optional[Tensor] = None
        unit: Union[float, Tensor] = LAPLACIAN_SCALE
        if self.frame == "local":  # signals in units of each mesh's RMS radius: invariant to uniform scaling
            feat, _, vectors, scale = self.local_inputs(pos, edge_index, batch, num_graphs, adj)  # (N, D, 3)
            unit = LAPLACIAN_SCALE / scale[batch].unsqueeze(-1)  # (N, 1)
        else:
            pos, _ = self.canonical(pos, batch, num_graphs)
            feat = self.vertex_features(pos, edge_index, adj, batch, num_graphs)  # (N, H)
        if self.readout == "mean":
            return self.mlp(global_mean_pool(feat, batch, size=num_graphs))  # (B, L)
        mean_adj = adj if self.sparse and self.degree_norm else None
        signal = unit * (pos - neighbour_mean(pos, edge_index, mean_adj))  # (N, 3)
        if self.correlate == "laplacian+xyz":
            centred = pos - global_mean_pool(pos, batch, size=num_graphs)[batch]  # (N, 3)
            signal = torch.cat([signal, centred * unit / LAPLACIAN_SCALE], dim=-1)  # (N, 6)
        corr = self._correlate(self.probe, feat, signal, batch, num_graphs, vectors)
        logits = self._normalise(corr, self.corr_norm)
        if self.readout == "correlation":
            logits = logits + self.mlp(global_mean_pool(feat, batch, size=num_graphs))
        if self.correlate == "laplacian+band":
            band = unit * band_coordinates(pos, edge_index, self.band_steps, mean_adj)  # (N, 3 K)
            corr = self._correlate(self.band_probe, feat, band, batch, num_graphs, vectors)
            logits = logits + self._normalise(corr, self.band_norm)
        return logits

    def _normalise(self, corr: Tensor, bn: nn.BatchNorm1d) -> Tensor:
        """``corr (B, L)`` through ``bn`` (``"correlation"``), or (``"matched"``) times its gain over its
        running standard deviation, with no shift; training then updates the running variance from the
        batch's second moment, so training and inference compute the same function."""
        if self.readout == "correlation":
            return bn(corr)
        var = bn.running_var
        assert var is not None, "the matched readout needs running statistics (BatchNorm1d's default)"
        if bn.training and corr.size(0) > 1:
            with torch.no_grad():
                m = bn.momentum if bn.momentum is not None else 0.1
                var.mul_(1 - m).add_(m * corr.detach().pow(2).mean(0))
        return corr * bn.weight / (var + bn.eps).sqrt()

    @torch.no_grad()
    def band_from_laplacian(self) -> None:
        """Start every band's weights as the Laplacian filter's (the same per-vertex carriers, read in the
        lower bands), so a band filter added to a trained card is informative from its first step; its
        zero gain still leaves the logits as they were."""
        k = len(self.band_steps)
        d = self.vector_dim
        weight = self.probe.weight.view(self.num_bits, 1, d, -1).expand(-1, k, -1, -1)  # (L, K, D, H)
        self.band_probe.weight.copy_(weight.reshape_as(self.band_probe.weight))
        self.band_probe.bias.copy_(self.probe.bias.view(self.num_bits, 1, d).expand(-1, k, -1).reshape(-1))

    def _correlate(self, probe: nn.Linear, feat: Tensor, signal: Tensor, batch: Tensor, num_graphs: int,
                   vectors: Optional[Tensor] = None) -> Tensor:
        """Per bit, the mean over each mesh's vertices of the learned weights ``probe(feat)`` against
        ``signal (N, S)`` (``S / 3`` 3D vectors): ``(B, L)``. With ``vectors (N, D, 3)`` (``frame="local"``)
        the probe gives each weight vector's coefficients over them."""
        weights = probe(feat)
        if vectors is None:
            weights = weights.view(-1, self.num_bits, signal.size(1))  # (N, L, S)
        else:
            weights = weights.view(-1, self.num_bits, signal.size(1) // 3, vectors.size(1))  # (N, L, S/3, D)
            weights = torch.einsum("nlkj,njc->nlkc", weights, vectors).flatten(2)  # (N, L, S)
        corr = torch.einsum("nls,ns->nl", weights, signal)  # (N, L)
        return global_mean_pool(corr, batch, size=num_graphs)


def band_coordinates(pos: Tensor, edge_index: Tensor, steps: Sequence[tuple[int, int]],
                     mean_adj: Optional[Tensor] = None) -> Tensor:
    """``[S^a pos - S^b pos for (a, b) in steps]`` ``(N, 3 K)``, ``S`` the neighbour mean (isolated vertices
    go to 0 after one step). ``(0, 1)`` is the uniform Laplacian coordinates."""
    if mean_adj is None:
        mean_adj = mean_adjacency(edge_index, pos.size(0), dtype=pos.dtype)
    return torch.cat(band_vectors(pos, edge_index, mean_adj, steps), dim=-1)
