"""Metrics: plain functions (bit accuracy here; distortion metrics in :mod:`.distance`)."""
from lit_meshwm.metrics.bits import bit_accuracy, bit_accuracy_per_mesh

__all__ = ["bit_accuracy", "bit_accuracy_per_mesh"]
