"""Looking at the watermark: displacement colormaps, Laplace-Beltrami spectra, a training callback.

Submodules are imported lazily (Open3D, matplotlib and Lightning stay out of ``import lit_meshwm``):

- :mod:`.displacement`: per-vertex displacement colormaps (PNG, vertex-coloured PLY, interactive).
- :mod:`.render`: headless rendering with a subprocess probe and fallbacks
  (Open3D offscreen -> Open3D legacy EGL -> matplotlib).
- :mod:`.spectrum`: cotangent Laplace-Beltrami eigenbasis, mean and residual power spectra.
- :mod:`.callback`: :class:`DisplacementSnapshot`, a Lightning callback.
(``python -m lit_meshwm viz {displacement,spectrum}`` is :mod:`lit_meshwm.cli.viz`.)
"""
from __future__ import annotations

import importlib

_LAZY = {
    "vertex_displacement": "lit_meshwm.viz.displacement",
    "displacement_colors": "lit_meshwm.viz.displacement",
    "displacement_figure": "lit_meshwm.viz.displacement",
    "displacement_from_files": "lit_meshwm.viz.displacement",
    "write_displacement_ply": "lit_meshwm.viz.displacement",
    "show_meshes": "lit_meshwm.viz.displacement",
    "DisplacementResult": "lit_meshwm.viz.displacement",
    "render_meshes": "lit_meshwm.viz.render",
    "probe_renderer": "lit_meshwm.viz.render",
    "available_renderers": "lit_meshwm.viz.render",
    "camera_for": "lit_meshwm.viz.render",
    "MeshView": "lit_meshwm.viz.render",
    "cotangent_laplacian": "lit_meshwm.viz.spectrum",
    "laplace_beltrami_basis": "lit_meshwm.viz.spectrum",
    "power_spectrum": "lit_meshwm.viz.spectrum",
    "compute_spectra": "lit_meshwm.viz.spectrum",
    "plot_spectra": "lit_meshwm.viz.spectrum",
    "SpectrumResult": "lit_meshwm.viz.spectrum",
    "DisplacementSnapshot": "lit_meshwm.viz.callback",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'lit_meshwm.viz' has no attribute {name!r}")


__all__ = sorted(_LAZY)
