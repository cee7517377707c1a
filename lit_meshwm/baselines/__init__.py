"""Classical mesh watermarking baselines (numpy/scipy, no torch).

- ``"bin"``: :class:`BinWatermarker`, Cho, Prost, Jung 2007 (vertex-norm histogram).
- ``"lm"``: :class:`LMWatermarker`, Bors, Luo 2013 (the same bins, Levenberg-Marquardt
  displacements that keep the surface).
- ``"laplacian"``: :class:`LaplacianWatermarker`, Cayre et al. 2003 (spectral coefficient
  triplets per patch).

All take numpy ``verts (N, 3)``, ``faces (F, 3)``, ``bits (L,)`` and extract blindly, see
:class:`ClassicalWatermarker`. Build one by name with :func:`build_baseline`.
"""

from __future__ import annotations

from typing import Any

from lit_meshwm.baselines.base import BaselineInputError, ClassicalWatermarker
from lit_meshwm.baselines.bin import BinWatermarker
from lit_meshwm.baselines.laplacian import LaplacianWatermarker
from lit_meshwm.baselines.lm import LMWatermarker

__all__ = [
    "BASELINES",
    "BaselineInputError",
    "BinWatermarker",
    "ClassicalWatermarker",
    "LMWatermarker",
    "LaplacianWatermarker",
    "build_baseline",
]

BASELINES: dict[str, type[ClassicalWatermarker]] = {
    "bin": BinWatermarker,
    "lm": LMWatermarker,
    "laplacian": LaplacianWatermarker,
}


def build_baseline(name: str, num_bits: int = 64, **kwargs: Any) -> ClassicalWatermarker:
    """Build a classical watermarker by registry name.

    Args:
        name: one of ``"bin"``, ``"lm"``, ``"laplacian"``.
        num_bits: message length ``L`` (default: ``64``).
        **kwargs: the class's other constructor arguments (e.g. ``alpha``, ``strength``).

    Returns:
        The watermarker instance.
    """
    if name not in BASELINES:
        raise BaselineInputError(
            f"name: unknown baseline {name!r}, expected one of {sorted(BASELINES)}"
        )
    return BASELINES[name](num_bits=num_bits, **kwargs)
