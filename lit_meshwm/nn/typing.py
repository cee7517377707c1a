"""Type aliases of the graph layers (cf. ``torch_geometric/typing.py``)."""
from __future__ import annotations

from typing import Union

from torch import Tensor

Adj = Union[Tensor]  # an edge_index (2, E) or a torch sparse CSR adjacency (N, N)
