"""Single layers: the paper's GraphConv and graph residual block."""
from lit_meshwm.nn.graph_conv import GraphConv
from lit_meshwm.nn.res_block import GraphResBlock

__all__ = ["GraphConv", "GraphResBlock"]
