"""lit_meshwm: deep, blind, robust 3D mesh watermarking (Lightning + PyTorch Geometric).

``import lit_meshwm`` stays light (no Lightning, Open3D or wandb); :func:`load` imports lazily::

    wm = lit_meshwm.load()                      # the default shipped model card
    mesh_w = wm.embed("in.obj", "ACME-0042", out="out.obj")
    print(wm.extract("out.obj").message)
"""
__version__ = "0.1.0"


def load(name_or_path=None, **kwargs):
    """Load a watermarking model: a shipped card name, a card ``.yaml`` or a Lightning ``.ckpt``.

    See :func:`lit_meshwm.watermark.watermarker.load`.
    """
    from lit_meshwm.watermark.watermarker import load as _load

    return _load(name_or_path, **kwargs)


__all__ = ["__version__", "load"]
