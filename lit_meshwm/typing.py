"""Shared type aliases (cf. ``torch_geometric/typing.py``)."""
from __future__ import annotations

from typing import Optional, Union

from torch import Tensor

Pos = Tensor  # (N, 3) float vertex positions
Face = Tensor  # (3, F) long triangle indices (PyG layout, column-major)
EdgeIndex = Tensor  # (2, E) long, both directions, sorted by row
Msg = Tensor  # (B, L) float message bits in {0, 1}
OptTensor = Optional[Tensor]
Adj = Union[Tensor]  # an edge_index (2, E) or a torch sparse CSR adjacency (N, N)
