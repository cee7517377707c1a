"""The feature learning module F: cascaded graph residual blocks."""
from __future__ import annotations

from typing import Optional

import torch
from torch import Tensor, nn

from lit_meshwm.geometry import mean_adjacency
from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.geometry.frame import NUM_LOCAL_SCALARS, NUM_LOCAL_VECTORS, local_frame, principal_frame, to_frame
from lit_meshwm.nn import GraphResBlock
from lit_meshwm.nn.typing import Adj

FRAMES = ("world", "principal", "local")
# name -> number of input channels of the first residual block ("invariant": frame="local" only)
INPUT_FEATURES = {"xyz": 3, "xyz+laplacian": 6, "invariant": NUM_LOCAL_SCALARS}
LAPLACIAN_SCALE = 20.0  # unit-cube meshes of ~1k vertices have Laplacian coordinates of ~0.01-0.05


def vertex_features(pos: Tensor, edge_index: Tensor, kind: str = "xyz", mean_adj: Optional[Tensor] = None) -> Tensor:
    """Per-vertex network input ``(N, C)``.

    ``"xyz"``: the coordinates (the paper). ``"xyz+laplacian"``: plus the uniform Laplacian (differential)
    coordinates ``pos - mean(neighbours)`` (scaled by :data:`LAPLACIAN_SCALE`), which carry local detail
    largely independent of the pose — a recipe option that makes small displacements visible to the
    extractor from the first step. ``mean_adj``: a degree-normalised CSR adjacency to reuse.
    """
    if kind == "xyz":
        return pos
    mean = neighbour_mean(pos, edge_index, mean_adj)  # (N, 3)
    return torch.cat([pos, LAPLACIAN_SCALE * (pos - mean)], dim=-1)  # (N, 6)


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


class MeshNetwork(nn.Module):
    """What the embedder and the extractor share: the input features, the GraphConv operand and ``F``."""

    def _init_mesh_network(
        self, input_features: str, hidden_channels: int, num_blocks: int, degree_norm: bool, batch_norm: bool,
        sparse: bool, frame: str = "world",
    ) -> None:
        if input_features not in INPUT_FEATURES:
            raise ValueError(f"input_features must be one of {sorted(INPUT_FEATURES)}, got {input_features!r}")
        if frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
        if (frame == "local") != (input_features == "invariant"):
            raise ValueError(f"frame='local' and input_features='invariant' go together, got frame={frame!r} and "
                             f"input_features={input_features!r}")
        self.input_features, self.degree_norm, self.sparse, self.frame = input_features, degree_norm, sparse, frame
        # the number of components of a vector the network outputs: world xyz, or local-frame coefficients
        self.vector_dim = NUM_LOCAL_VECTORS if frame == "local" else 3
        self.features = FeatureModule(INPUT_FEATURES[input_features], hidden_channels, num_blocks, degree_norm,
                                      batch_norm)

    def canonical(self, pos: Tensor, batch: Tensor, num_graphs: int) -> tuple[Tensor, Optional[tuple]]:
        """The coordinates the network sees and the frame they are in (``None``: world coordinates).

        ``frame="local"`` networks do not use it (:meth:`local_inputs`).
        ``frame="principal"`` (a recipe option, beyond the paper): each mesh is moved to its centroid,
        rotated to its principal axes and scaled to unit RMS radius first (see
        :func:`~lit_meshwm.geometry.frame.principal_frame`), so embedding and extraction are invariant to
        rotation, translation and uniform scaling.
        """
        if self.frame == "world":
            return pos, None
        frame = principal_frame(pos, batch, num_graphs)
        return to_frame(pos, frame, batch), frame

    def local_inputs(self, pos: Tensor, edge_index: Tensor, batch: Tensor, num_graphs: int, adj
                     ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """``frame="local"`` (a recipe option, beyond the paper): ``F`` of the rotation-invariant scalars of
        :func:`~lit_meshwm.geometry.frame.local_frame` ``(N, H)``, its scalars ``(N, C)`` and its equivariant
        vectors ``(N, D, 3)``, and each mesh's RMS radius ``(B,)``. Vectors the network outputs are
        coefficients over those vectors, so both networks are exactly invariant (equivariant, for
        displacements) to rotation and translation, and the extractor also to uniform scaling, without a
        canonical frame that a crop or a symmetric shape could flip."""
        mean_adj = adj if self.sparse and self.degree_norm else None
        scalars, vectors, scale = local_frame(pos, edge_index, batch, num_graphs, mean_adj)
        return self.features(scalars, adj), scalars, vectors, scale

    def adjacency(self, edge_index: Tensor, num_nodes: int, dtype: torch.dtype):
        """The operand every GraphConv receives: CSR (fast path) or the edge index itself."""
        if self.sparse:
            return mean_adjacency(edge_index, num_nodes, normalize=self.degree_norm, dtype=dtype)
        return edge_index

    def vertex_features(self, pos: Tensor, edge_index: Tensor, adj) -> Tensor:
        """``F`` applied to the network input of ``pos``: ``(N, hidden_channels)``."""
        mean_adj = adj if self.sparse and self.degree_norm else None
        return self.features(vertex_features(pos, edge_index, self.input_features, mean_adj), adj)
