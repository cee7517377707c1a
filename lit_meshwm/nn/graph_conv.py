"""The paper's topology-agnostic GraphConv, as a PyG ``MessagePassing`` layer with a sparse fast path."""
from __future__ import annotations

from torch import Tensor
from torch_geometric.nn import MessagePassing
from torch_geometric.nn.dense.linear import Linear

from lit_meshwm.geometry.adjacency import spmm
from lit_meshwm.nn.typing import Adj


class GraphConv(MessagePassing):
    r"""Isotropic graph convolution with degree normalisation, from `"Deep 3D Mesh Watermarking with
    Self-Adaptive Robustness" <https://arxiv.org/abs/2109.07202>`_ (Wang et al., Eq. 2):

    .. math::
        \mathbf{f}_i' = \mathbf{W}_0 \mathbf{f}_i + \mathbf{W}_1 \frac{1}{|\mathcal{N}(i)|}
        \sum_{j \in \mathcal{N}(i)} \mathbf{f}_j

    Without degree normalisation (the paper's ablation) the neighbour term is a plain sum.
    Parameter names follow :class:`torch_geometric.nn.GraphConv` (``lin_rel`` = :math:`W_1` with the
    bias, ``lin_root`` = :math:`W_0`), so ``GraphConv(aggr="mean")`` weights load unchanged.

    Two equivalent execution paths:

    - ``edge_index`` ``(2, E)``: PyG gather/scatter message passing (the reference);
    - a ``torch.sparse_csr`` adjacency from :func:`lit_meshwm.geometry.mean_adjacency` (built with the
      same ``degree_norm``): :meth:`message_and_aggregate` is one sparse-dense product (the fast path).

    Args:
        in_channels (int): input feature size.
        out_channels (int): output feature size.
        degree_norm (bool, optional): mean (``True``) or sum aggregation. (default: ``True``)
        bias (bool, optional): learn an additive bias. (default: ``True``)

    Shapes:
        - **input:** node features :math:`(N, C_{in})`, edge indices :math:`(2, E)` or sparse :math:`(N, N)`
        - **output:** node features :math:`(N, C_{out})`
    """

    def __init__(self, in_channels: int, out_channels: int, degree_norm: bool = True, bias: bool = True):
        super().__init__(aggr="mean" if degree_norm else "add")
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.degree_norm = degree_norm
        self.lin_rel = Linear(in_channels, out_channels, bias=bias)
        self.lin_root = Linear(in_channels, out_channels, bias=False)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        super().reset_parameters()
        self.lin_rel.reset_parameters()
        self.lin_root.reset_parameters()

    def forward(self, x: Tensor, edge_index: Adj) -> Tensor:
        out = self.propagate(edge_index, x=x)  # (N, C_in)
        return self.lin_rel(out) + self.lin_root(x)  # (N, C_out)

    def message(self, x_j: Tensor) -> Tensor:
        return x_j

    def message_and_aggregate(self, adj_t: Tensor, x: Tensor) -> Tensor:
        # adj_t rows are already 1/deg (or 1) weighted: the mean is one SpMM (sort-free backward).
        return spmm(adj_t, x)

    def __repr__(self) -> str:
        return (
            f"{self.__class__.__name__}({self.in_channels}, {self.out_channels}, "
            f"degree_norm={self.degree_norm})"
        )
