"""Watermark embedding sub-network (the paper's Fig. 3, top)."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor, nn
from torch_geometric.nn import global_mean_pool

from lit_meshwm.geometry.frame import vectors_from_frame
from lit_meshwm.models.features import INPUT_FEATURES, MeshNetwork
from lit_meshwm.nn import GraphConv, GraphResBlock, curvature_null


class MeshEmbedder(MeshNetwork):
    r"""Embeds ``num_bits`` message bits into vertex positions.

    ``F`` (``num_blocks`` residual blocks, xyz -> ``hidden_channels``) learns per-vertex features; the
    message encoder ``E`` (one fully connected layer) maps the bits to a code that is expanded over the
    vertices (a symmetric function, so embedding is equivariant to vertex reordering);
    ``[xyz, F(xyz), code]`` goes through the aggregation module ``A`` (``num_agg_blocks`` residual
    blocks) and a final GraphConv branch to 3 coordinates.

    The paper's branch outputs the watermarked coordinates themselves (``residual=False``, default).
    ``residual=True`` outputs a displacement added to the input, scaled by ``offset_scale`` — a
    recipe option: the network starts near the identity map, while a message-dependent displacement of
    size ~``offset_scale`` is there from the first step for the extractor to learn from (a zero-initialised
    branch never starts: measured, the message gradient through a random extractor is too weak).

    ``message_mode="carrier"`` (a recipe option, beyond the paper) makes the displacement linear in the
    message: the last GraphConv outputs one 3D vector field per bit and the displacement is
    :math:`\frac{s}{\sqrt{L}} \sum_k (2 m_k - 1) \mathbf{c}_k(v)` (spread-spectrum style, always
    residual); measured on the Hand stand-in it learns markedly faster than the concatenated code.

    Args:
        num_bits (int): message length ``L``. (default: ``64``)
        hidden_channels (int): feature width. (default: ``64``)
        num_blocks (int): residual blocks in ``F``. (default: ``5``)
        num_agg_blocks (int): residual blocks in ``A``. (default: ``2``)
        degree_norm (bool): degree normalisation in every GraphConv. (default: ``True``)
        batch_norm (bool): BatchNorm in every residual block. (default: ``True``)
        residual (bool): predict a displacement instead of coordinates. (default: ``False``)
        offset_scale (float): multiplies the predicted displacement when ``residual``. (default: ``1.0``)
        displacement_rms (float, optional): rescale each mesh's displacement to exactly this vertex RMS
            (a hard distortion budget instead of a loss weight; the network then only shapes the
            displacement). A recipe option, beyond the paper. (default: ``None``)
        frame (str): ``"world"`` (the paper), ``"principal"``: work in each mesh's principal frame
            (see :meth:`MeshNetwork.canonical`; displacements are mapped back to world coordinates), or
            ``"local"``: see rotation-invariant scalars only and output every displacement as coefficients
            over per-vertex vectors that turn with the mesh (:meth:`MeshNetwork.local_inputs`; needs
            ``input_features="invariant"`` and a displacement: ``residual`` or ``"carrier"``), so the
            displacement of a turned mesh is the turned displacement.
        sparse (bool): run GraphConv on a sparse CSR adjacency (fast path) instead of gather/scatter.
        input_features (str): what ``F`` sees per vertex (:func:`lit_meshwm.models.features.vertex_features`):
            ``"xyz"`` (the paper), ``"xyz+laplacian"``, ``"invariant"`` (``frame="local"`` only) or
            ``"laplacian+bands"``: no coordinates, the Laplacian coordinates and rotation-invariant band
            scalars, which the aggregation then also sees in place of xyz. (default: ``"xyz"``)
        curvature_null (int): Gauss-Newton steps of :func:`lit_meshwm.nn.curvature_projection.curvature_null` on the
            (budgeted) displacement, which then keeps every vertex curvature up to the residual the steps leave
            (l_cur about 0); needs ``face``. A fixed geometric layer, beyond the paper. (default: ``0``, off)
        curvature_null_iters (int): conjugate-gradient iterations per step. (default: ``60``)

    Shapes:
        - **input:** ``pos (N, 3)``, ``edge_index (2, E)``, ``batch (N,)``, ``msg (B, L)``, ``face (3, F)``
          (needed by ``curvature_null`` only)
        - **output:** ``pos_w (N, 3)``
    """

    def __init__(
        self,
        num_bits: int = 64,
        hidden_channels: int = 64,
        num_blocks: int = 5,
        num_agg_blocks: int = 2,
        degree_norm: bool = True,
        batch_norm: bool = True,
        residual: bool = False,
        offset_scale: float = 1.0,
        sparse: bool = True,
        input_features: str = "xyz",
        message_mode: str = "concat",
        displacement_rms: Optional[float] = None,
        frame: str = "world",
        curvature_null: int = 0,
        curvature_null_iters: int = 60,
    ):
        super().__init__()
        self._init_mesh_network(input_features, hidden_channels, num_blocks, degree_norm, batch_norm, sparse, frame)
        self.num_bits = num_bits
        self.residual = residual
        self.offset_scale = offset_scale
        self.msg_encoder = nn.Linear(num_bits, hidden_channels)
        if frame == "local" and not (residual or message_mode == "carrier"):
            raise ValueError("frame='local' outputs a displacement: it needs residual=True or message_mode='carrier'")
        # the aggregation also sees the network's input: the coordinates, or what stands in for them
        agg_in = 3 if input_features in ("xyz", "xyz+laplacian") else INPUT_FEATURES[input_features]
        agg_in += 2 * hidden_channels
        sizes = [agg_in] + [hidden_channels] * num_agg_blocks
        self.aggregation = nn.ModuleList(
            GraphResBlock(a, b, degree_norm=degree_norm, batch_norm=batch_norm) for a, b in zip(sizes, sizes[1:])
        )
        if message_mode not in ("concat", "carrier"):
            raise ValueError(f"message_mode must be 'concat' or 'carrier', got {message_mode!r}")
        self.message_mode = message_mode
        if displacement_rms is not None and not (displacement_rms > 0 and (residual or message_mode == "carrier")):
            raise ValueError("displacement_rms needs a positive value and a displacement (residual or carrier mode)")
        self.displacement_rms = displacement_rms
        if curvature_null and not (residual or message_mode == "carrier"):
            raise ValueError("curvature_null projects a displacement: it needs residual=True or message_mode='carrier'")
        self.curvature_null, self.curvature_null_iters = int(curvature_null), int(curvature_null_iters)
        # "carrier": one learned 3D vector field per bit, displacement = sum_k (2 m_k - 1) field_k / sqrt(L)
        self.to_xyz = GraphConv(hidden_channels, self.vector_dim * (num_bits if message_mode == "carrier" else 1),
                                degree_norm=degree_norm)

    def forward(
        self,
        pos: Tensor,
        edge_index: Tensor,
        msg: Tensor,
        batch: Optional[Tensor] = None,
        adj: Optional[Tensor] = None,
        face: Optional[Tensor] = None,
    ) -> Tensor:
        if msg.dim() != 2 or msg.size(1) != self.num_bits:
            raise ValueError(f"msg must have shape (B, {self.num_bits}), got {tuple(msg.shape)}")
        if batch is None:
            batch = pos.new_zeros(pos.size(0), dtype=torch.long)
        if adj is None:
            adj = self.adjacency(edge_index, pos.size(0), pos.dtype)
        num_graphs = msg.size(0)
        world, vectors = pos, None  # vectors: the local frame's (N, D, 3), frame="local" only
        if self.frame == "local":
            feat, first, vectors, _ = self.local_inputs(pos, edge_index, batch, num_graphs, adj)  # (N, D, 3)
            frame = None
        else:
            pos, frame = self.canonical(pos, batch, num_graphs)
            first = self.network_input(pos, edge_index, adj, batch, num_graphs)  # (N, C)
            feat = self.features(first, adj)  # (N, H)
            if self.input_features == "xyz+laplacian":
                first = pos  # (N, 3)
        code = self.msg_encoder(msg)[batch]  # (B, H) -> (N, H)
        h = torch.cat([first, feat, code], dim=-1)  # (N, C + 2H)
        for block in self.aggregation:
            h = block(h, adj)  # (N, H)
        out = self.to_xyz(h, adj)  # (N, D) or (N, D L), D: 3 world or local-frame components
        if self.message_mode == "carrier":
            fields = out.view(-1, self.num_bits, self.vector_dim)  # (N, L, D)
            if vectors is not None:
                fields = torch.einsum("nlj,njc->nlc", fields, vectors)  # (N, L, 3)
            signs = (2 * msg - 1)[batch]  # (N, L)
            delta = torch.einsum("nl,nlc->nc", signs, fields) / self.num_bits**0.5  # (N, 3)
        elif self.residual:
            delta = out if vectors is None else torch.einsum("nj,njc->nc", out, vectors)
        else:
            return out if frame is None else vectors_from_frame(out, frame, batch) + frame[0][batch]
        delta = self.offset_scale * delta
        if frame is not None:
            delta = vectors_from_frame(delta, frame, batch)
        if self.displacement_rms is not None:  # every mesh gets exactly this vertex RMS displacement
            rms = global_mean_pool(delta.pow(2).sum(-1, keepdim=True), batch, size=num_graphs).sqrt()  # (B, 1)
            delta = delta * (self.displacement_rms / rms.clamp(min=1e-12))[batch]
        if self.curvature_null:
            if face is None:
                raise ValueError("curvature_null needs the faces: pass face (3, F)")
            delta = curvature_null(delta, world, face, edge_index, self.curvature_null, self.curvature_null_iters)
        return world + delta
