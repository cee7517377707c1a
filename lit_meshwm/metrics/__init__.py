"""Metrics: plain functions. Bit accuracy on logits; distortion between meshes (numpy, see :mod:`.distance`)."""
from lit_meshwm.metrics.bits import bit_accuracy, bit_accuracy_per_mesh
from lit_meshwm.metrics.distance import (
    DistortionReport,
    chamfer_distance,
    distortion,
    mrms,
    paired_max_displacement,
    point_to_surface_distance,
    snr_db,
    surface_hausdorff,
    vertex_hausdorff,
)

__all__ = [
    "DistortionReport",
    "bit_accuracy",
    "bit_accuracy_per_mesh",
    "chamfer_distance",
    "distortion",
    "mrms",
    "paired_max_displacement",
    "point_to_surface_distance",
    "snr_db",
    "surface_hausdorff",
    "vertex_hausdorff",
]
