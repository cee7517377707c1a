"""The watermarking pipeline's invisible, keyed channels and the distortion budget they share.

- :mod:`~lit_meshwm.watermark.budget`: the distortion budget (presets ``invisible`` / ``balanced`` /
  ``robust`` or an MRMS fraction of the bounding-box diagonal) and the distortion a mark costs, measured
  on the user's mesh in its own units (:func:`~lit_meshwm.watermark.budget.measure_distortion`).
- :mod:`~lit_meshwm.watermark.invariant`: the pose-invariant, keyed spectral channel
  (:class:`~lit_meshwm.watermark.invariant.InvariantChannel`): QIM of Laplacian spectral coefficients
  expressed in a canonical frame of the mesh's own spectrum, so that any rotation, translation, scale
  or vertex reordering reads the same bits, with carriers and dithers drawn from the key.

The user API (:mod:`lit_meshwm.watermark.watermarker`) runs these with the coordinate lattice (:mod:`lit_meshwm.watermark.lattice`);
the trained networks are the ``robust`` budget's channel.
"""
from lit_meshwm.watermark.budget import BUDGETS, Budget, measure_distortion, resolve_budget
from lit_meshwm.watermark.invariant import InvariantChannel, InvariantRead

__all__ = ["BUDGETS", "Budget", "InvariantChannel", "InvariantRead", "measure_distortion", "resolve_budget"]
