"""The pipeline: one visible order of stages from checked arrays to watermarked vertices and back.

:class:`Pipeline` picks the stages for the budget and runs them; every statistic comes back in the
returned :class:`~lit_meshwm.watermark.results.Embedding` / :class:`~lit_meshwm.watermark.results.Reading`.

``embed``: check the arrays and bits -> the budget's stages (:class:`InvisiblePipeline`: invariant
channel, lattice, read-back; :class:`RobustPipeline`: spectral channel, networks with informed
embedding, lattice) -> the distortion measured on the input's own units.

``read``: check the arrays -> the budget's channels, each with its reliability (lattice coherence,
invariant p-value, spectral coherence, the network's pose search).
"""
from __future__ import annotations

import dataclasses
import hashlib
from collections import OrderedDict
from typing import Any, Optional

import numpy as np

from lit_meshwm.watermark.budget import measure_distortion
from lit_meshwm.watermark.invisible import InvisiblePipeline
from lit_meshwm.watermark.lattice import LatticeChannel
from lit_meshwm.watermark.messages import Key, MessageError
from lit_meshwm.watermark.network import Networks
from lit_meshwm.watermark.prepare import check_arrays
from lit_meshwm.watermark.results import Embedding, Reading
from lit_meshwm.watermark.robust import RobustPipeline
from lit_meshwm.watermark.settings import Settings

__all__ = ["Pipeline"]

READINGS_KEPT = 8  # reads remembered (a read is deterministic: the same mesh, key and settings read alike)


class Pipeline:
    """Embed channel bits into arrays and read them back, at a card's settings.

    Args:
        networks: The card's :class:`~lit_meshwm.watermark.network.Networks` (built only if the
            ``robust`` budget runs them).
        settings: The stages' :class:`~lit_meshwm.watermark.settings.Settings`.
    """

    def __init__(self, networks: Networks, settings: Settings):
        self.networks, self.settings = networks, settings
        self.num_bits = networks.num_bits
        self.lattice = LatticeChannel(self.num_bits) if settings.lattice else None
        self.stages: Any
        if settings.budget.invisible_channels:
            self.stages = InvisiblePipeline(self.num_bits, settings, self.lattice)
        else:
            self.stages = RobustPipeline(networks, settings, self.lattice)
        self._readings: OrderedDict = OrderedDict()  # the last reads, by mesh content and read settings

    def check_bits(self, bits: Any) -> np.ndarray:
        bits = np.asarray(bits).reshape(-1)
        if bits.shape != (self.num_bits,) or not np.isin(bits, (0, 1)).all():
            raise MessageError(f"bits: expected {self.num_bits} values in {{0, 1}}, got shape {bits.shape}")
        return bits

    def embed(self, vertices: Any, faces: Any, bits: Any, key: Key = None,
              progress: Optional[bool] = None, warn: bool = True) -> Embedding:
        """Write ``bits (L,)`` into ``vertices (V, 3)`` (any scale and position) with ``key``
        (``warn=False``: no warnings about the mesh, e.g. a tet mesh's interior faces)."""
        v, f = check_arrays(vertices, faces)
        bits = self.check_bits(bits)
        out, report = self.stages.embed(v, f, bits, key, progress, warn)
        return Embedding(out, measure_distortion(v, out, f), report)

    def read(self, vertices: Any, faces: Any, key: Key = None, progress: Optional[bool] = None,
             search: Optional[bool] = None, gated: bool = True) -> Reading:
        """Read the channel logits of a (possibly attacked) mesh with ``key``.

        ``search``: the network's rotation search (default: the settings'; robust budget only).
        ``gated=False``: budgeted marks give the invariant channel's logits even when no keyed
        channel is present (detection with a message weighs them with its own binomial test).
        """
        v, f = check_arrays(vertices, faces)
        search = self.settings.network.rotation_search if search is None else bool(search)
        digest = hashlib.sha1(v.tobytes() + f.tobytes()).digest()
        memo = (digest, repr(key), search, bool(gated))
        if memo not in self._readings:  # extract then detect, or a harness's several reads, read once
            if isinstance(self.stages, InvisiblePipeline):
                reading = self.stages.read(v, f, key, progress, gated)
            else:
                reading = self.stages.read(v, f, key, progress, search)
            self._readings[memo] = reading
            while len(self._readings) > READINGS_KEPT:
                self._readings.popitem(last=False)
        reading = self._readings[memo]
        return dataclasses.replace(reading, logits=reading.logits.copy(), logit=reading.logit.copy(),
                                   report=dict(reading.report))
