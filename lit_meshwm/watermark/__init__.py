"""The watermarking pipeline: the front door, the stages in one order, one module per channel.

Front door (what ``lit_meshwm`` exports)::

    wm = lit_meshwm.load()                          # a shipped card, a card .yaml or a .ckpt
    wm.embed(mesh, "ACME-0042", key="secret")       # -> the watermarked mesh, same type
    wm.extract(mesh_w, key="secret").message        # -> "ACME-0042"
    wm.detect(mesh_w, key="secret", message="ACME-0042")

- :mod:`~lit_meshwm.watermark.loading`: :func:`load` (card -> :class:`MeshWatermarker`).
- :mod:`~lit_meshwm.watermark.watermarker`: :class:`MeshWatermarker`: mesh types in and out, messages,
  ``embed`` / ``watermark`` / ``extract`` / ``detect``.
- :mod:`~lit_meshwm.watermark.results`: :class:`Embedding`, :class:`Reading`, :class:`Extraction`,
  :class:`Detection`: every statistic, channel and timing comes back in these.
- :mod:`~lit_meshwm.watermark.settings`: one dataclass per stage (:class:`Settings`).
- :mod:`~lit_meshwm.watermark.pipeline`: :class:`~lit_meshwm.watermark.pipeline.Pipeline`, the stage order.
- :mod:`~lit_meshwm.watermark.prepare`: checked arrays, unit-cube frame, merged seams, the proxy.
- :mod:`~lit_meshwm.watermark.invisible`: the budgeted stages (default): invariant channel + lattice +
  radial channel.
- :mod:`~lit_meshwm.watermark.robust`: the ``robust`` stages: networks + spectral channel + lattice.
- channels, each ``embed`` (bits into a mesh, with a key, within a budget) and ``read`` (soft bits and
  a reliability): :mod:`~lit_meshwm.watermark.invariant` (keyed, pose-invariant spectral QIM),
  :mod:`~lit_meshwm.watermark.lattice` (keyed coordinate lattice), :mod:`~lit_meshwm.watermark.radial`
  (keyed distances from the centroid, for moved copies), :mod:`~lit_meshwm.watermark.spectral`
  (Laplacian spectral QIM), :mod:`~lit_meshwm.watermark.network` (the trained networks, rotation search)
  with :mod:`~lit_meshwm.watermark.refine` (informed embedding).
- :mod:`~lit_meshwm.watermark.budget`: distortion budgets and the distortion a mark costs.
- the message: :mod:`~lit_meshwm.watermark.codec` (text and integers in a code word, soft decoding) on
  :mod:`~lit_meshwm.watermark.reedsolomon` (the extended Reed-Solomon code), and
  :mod:`~lit_meshwm.watermark.messages` (keys, detection statistics).
- :mod:`~lit_meshwm.watermark.batch`: many files, worker processes or a Dask cluster.

The default (invisible) pipeline is numpy and scipy only; torch is imported when the networks run.
The pipeline never imports the training code (:mod:`lit_meshwm.training`) or the data modules.
"""
from lit_meshwm.watermark.budget import BUDGETS, Budget, measure_distortion, resolve_budget
from lit_meshwm.watermark.loading import load
from lit_meshwm.watermark.results import Detection, Embedding, Extraction, Reading
from lit_meshwm.watermark.settings import Settings
from lit_meshwm.watermark.watermarker import MeshWatermarker

__all__ = [
    "BUDGETS",
    "Budget",
    "Detection",
    "Embedding",
    "Extraction",
    "MeshWatermarker",
    "Reading",
    "Settings",
    "load",
    "measure_distortion",
    "resolve_budget",
]
