"""lit_meshwm: deep, blind, robust 3D mesh watermarking (Lightning + PyTorch Geometric).

The front door; ``import lit_meshwm`` stays light (no torch, Lightning, Open3D or wandb)::

    wm = lit_meshwm.load()                      # the default shipped model card
    mesh_w = wm.embed("in.obj", "ACME-0042", key="secret", out="out.obj")
    print(wm.extract("out.obj", key="secret").message)

:func:`load`, :class:`MeshWatermarker` and the result types come from :mod:`lit_meshwm.watermark`
(imported on first use); the errors every command and call raises are :mod:`lit_meshwm.errors`.
The packages: ``watermark`` (the pipeline), ``io`` (mesh files), ``geometry`` (mesh maths),
``nn`` / ``models`` / ``attacks`` / ``losses`` / ``metrics`` (the paper's network and training
parts), ``data`` (datasets), ``training``, ``evaluation`` (the harness), ``baselines``, ``viz``,
``cards`` (shipped models), ``cli`` (the command line).
"""
from lit_meshwm.errors import DataError, MeshInputError, MeshWMError

__version__ = "0.1.0"

_FRONT = ("load", "MeshWatermarker", "Settings", "Embedding", "Reading", "Extraction", "Detection")


def __getattr__(name: str):
    if name in _FRONT:
        from lit_meshwm import watermark

        return getattr(watermark, name)
    raise AttributeError(f"module 'lit_meshwm' has no attribute {name!r}")


__all__ = ["DataError", "MeshInputError", "MeshWMError", "__version__", *_FRONT]
