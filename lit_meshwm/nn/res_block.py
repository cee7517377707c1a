"""Graph residual block: two GraphConv + BN + ReLU with a shortcut (the paper's Fig. 2)."""
from __future__ import annotations

from torch import Tensor, nn

from lit_meshwm.nn.graph_conv import GraphConv
from lit_meshwm.nn.typing import Adj


class GraphResBlock(nn.Module):
    r"""``out = ReLU(BN(conv2(ReLU(BN(conv1(x)))))) + shortcut(x)``.

    The shortcut is the identity when the sizes match and a bias-free linear map otherwise (the first
    block maps xyz to 64 features).

    Args:
        in_channels (int): input feature size.
        out_channels (int): output feature size.
        degree_norm (bool, optional): degree normalisation in both convolutions. (default: ``True``)
        batch_norm (bool, optional): BatchNorm after each convolution (the paper's ablation turns it
            off). (default: ``True``)

    Shapes:
        - **input:** :math:`(N, C_{in})`, adjacency; **output:** :math:`(N, C_{out})`
    """

    def __init__(self, in_channels: int, out_channels: int, degree_norm: bool = True, batch_norm: bool = True):
        super().__init__()
        self.in_channels, self.out_channels = in_channels, out_channels
        self.conv1 = GraphConv(in_channels, out_channels, degree_norm=degree_norm)
        self.conv2 = GraphConv(out_channels, out_channels, degree_norm=degree_norm)
        self.norm1 = nn.BatchNorm1d(out_channels) if batch_norm else nn.Identity()
        self.norm2 = nn.BatchNorm1d(out_channels) if batch_norm else nn.Identity()
        self.act = nn.ReLU()
        self.shortcut = (
            nn.Identity() if in_channels == out_channels else nn.Linear(in_channels, out_channels, bias=False)
        )

    def forward(self, x: Tensor, adj: Adj) -> Tensor:
        h = self.act(self.norm1(self.conv1(x, adj)))  # (N, C_out)
        h = self.act(self.norm2(self.conv2(h, adj)))  # (N, C_out)
        return h + self.shortcut(x)  # (N, C_out)

    def __repr__(self) -> str:
        return f"{self.__class__.__name__}({self.in_channels}, {self.out_channels})"
