"""Single layers: the paper's GraphConv and graph residual block, and the curvature-null projection."""
from lit_meshwm.nn.curvature_projection import curvature_null
from lit_meshwm.nn.graph_conv import GraphConv
from lit_meshwm.nn.res_block import GraphResBlock

__all__ = ["GraphConv", "GraphResBlock", "curvature_null"]
