"""The feature learning module F: cascaded graph residual blocks."""
from __future__ import annotations

from typing import Optional, Sequence

import torch
from torch import Tensor, nn
from torch_geometric.utils import scatter

from lit_meshwm.geometry import mean_adjacency
from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.geometry.frame import NUM_LOCAL_SCALARS, NUM_LOCAL_VECTORS, local_frame, principal_frame, to_frame
from lit_meshwm.nn import GraphResBlock
from lit_meshwm.nn.typing import Adj

FRAMES = ("world", "principal", "local")
# the bands (a, b) of "laplacian+bands": S^a x - S^b x, S the neighbour mean; (0, 1) is the Laplacian
BANDS = ((0, 1), (1, 4), (4, 16), (16, 48))
NUM_BAND_SCALARS = len(BANDS) * (len(BANDS) + 1) // 2 + len(BANDS) - 2  # Gram entries, consecutive triple products
# name -> number of input channels of the first residual block ("invariant": frame="local" only)
INPUT_FEATURES = {"xyz": 3, "xyz+laplacian": 6, "invariant": NUM_LOCAL_SCALARS, "laplacian+bands": 3 + NUM_BAND_SCALARS}
LAPLACIAN_SCALE = 20.0  # unit-cube meshes of ~1k vertices have Laplacian coordinates of ~0.01-0.05
BAND_CLAMP = 10.0  # the band scalars are O(1) on average; a spike or a cut's rim is clipped here


def vertex_features(pos: Tensor, edge_index: Tensor, kind: str = "xyz", mean_adj: Optional[Tensor] = None,
                    batch: Optional[Tensor] = None, num_graphs: Optional[int] = None) -> Tensor:
    """Per-vertex network input ``(N, C)``.

    ``"xyz"``: the coordinates (the paper). ``"xyz+laplacian"``: plus the uniform Laplacian (differential)
    coordinates ``pos - mean(neighbours)`` (scaled by :data:`LAPLACIAN_SCALE`), which carry local detail
    largely independent of the pose — a recipe option that makes small displacements visible to the
    extractor from the first step. ``"laplacian+bands"``: the scaled Laplacian coordinates and no
    coordinates, plus :func:`band_scalars` (``batch``, ``num_graphs``: which mesh each vertex is in).
    ``mean_adj``: a degree-normalised CSR adjacency to reuse.
    """
    if kind == "xyz":
        return pos
    if kind == "laplacian+bands":
        bands = band_vectors(pos, edge_index, mean_adj)
        return torch.cat([LAPLACIAN_SCALE * bands[0], band_scalars(bands, batch, num_graphs)], dim=-1)  # (N, 15)
    mean = neighbour_mean(pos, edge_index, mean_adj)  # (N, 3)
    return torch.cat([pos, LAPLACIAN_SCALE * (pos - mean)], dim=-1)  # (N, 6)


def band_vectors(pos: Tensor, edge_index: Tensor, mean_adj: Optional[Tensor] = None,
                 steps: Sequence[tuple[int, int]] = BANDS) -> list[Tensor]:
    """``[S^a x - S^b x for (a, b) in steps]``, each ``(N, 3)`` (``S``: the neighbour mean)."""
    smoothed = [pos]
    for _ in range(max(b for _, b in steps)):
        smoothed.append(neighbour_mean(smoothed[-1], edge_index, mean_adj))
    return [smoothed[a] - smoothed[b] for a, b in steps]


def band_scalars(bands: list[Tensor], batch: Optional[Tensor] = None, num_graphs: Optional[int] = None) -> Tensor:
    r"""Rotation-invariant scalars of the band vectors ``(N, 3)`` of :data:`BANDS` ``(N, 12)``: every
    band divided by its RMS length over its mesh, then the entries of their Gram matrix
    :math:`\langle b_i, b_j \rangle` (``i <= j``) and the triple products :math:`\det[b_i, b_{i+1}, b_{i+2}]`,
    clipped to ``+-BAND_CLAMP``.

    They hold each vertex's surface detail and its shape at four scales, from the one ring to about 48
    rings, and nothing of where the mesh lies or how it is turned: a rotation or a translation of the mesh
    leaves them exactly as they were (a reflection changes the triple products' signs), a uniform scaling
    too, and a crop only within about 48 rings of the cut. What the coordinates give a world-frame network
    (where on the shape a vertex is, so that 64 carriers can differ) comes from these instead.
    """
    if batch is None:
        batch = bands[0].new_zeros(bands[0].size(0), dtype=torch.long)
    num_graphs = num_graphs if num_graphs is not None else int(batch.max()) + 1 if batch.numel() else 1
    unit = []
    for b in bands:
        rms = scatter(b.pow(2).sum(-1), batch, 0, dim_size=num_graphs, reduce="mean").sqrt().clamp(min=1e-12)
        unit.append(b / rms[batch].unsqueeze(-1))
    stack = torch.stack(unit, dim=1)  # (N, K, 3)
    gram = torch.einsum("nic,njc->nij", stack, stack)
    i, j = torch.triu_indices(len(unit), len(unit), device=stack.device)
    triple = [torch.linalg.det(stack[:, k:k + 3]) for k in range(len(unit) - 2)]
    return torch.cat([gram[:, i, j], torch.stack(triple, dim=-1)], dim=-1).clamp(-BAND_CLAMP, BAND_CLAMP)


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

    def network_input(self, pos: Tensor, edge_index: Tensor, adj, batch: Optional[Tensor] = None,
                      num_graphs: Optional[int] = None) -> Tensor:
        """The network input of ``pos`` (:func:`vertex_features`): ``(N, C)``."""
        mean_adj = adj if self.sparse and self.degree_norm else None
        return vertex_features(pos, edge_index, self.input_features, mean_adj, batch, num_graphs)

    def vertex_features(self, pos: Tensor, edge_index: Tensor, adj, batch: Optional[Tensor] = None,
                        num_graphs: Optional[int] = None) -> Tensor:
        """``F`` applied to the network input of ``pos``: ``(N, hidden_channels)``."""
        return self.features(self.network_input(pos, edge_index, adj, batch, num_graphs), adj)
