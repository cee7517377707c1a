"""The budgeted pipeline (``invisible``, ``balanced`` or a numeric MRMS budget), the default.

Embedding, in order: prepare the mesh (merge seams; no proxy) -> the keyed pose-invariant spectral
channel within the budget less the lattice's share -> the keyed coordinate lattice, on all vertices but
one in eight, whose distances from the centroid carry the keyed radial channel instead
(:mod:`lit_meshwm.watermark.radial`) -> the distortion of all measured against the budget (smaller
shares while it is exceeded) -> the mark read back as extraction will read it (refused, nothing written,
if a bit reads wrong). Reading: the lattice; the radial channel unless the lattice reads nearly intact
(``LATTICE_ALONE``); the invariant channel unless either reads nearly intact (``RADIAL_ALONE``: a copy
only moved, turned or rescaled); the logits of those present are summed. When none is there and the
mesh (up to 400k vertices) is one step of midpoint or Loop subdivision of another
(:func:`lit_meshwm.geometry.subdivision.unsubdivide`), all are read again on that coarser mesh (a second
try: the invariant channel's p-value doubles). numpy and scipy only.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import time
from typing import Optional

import numpy as np

from lit_meshwm.errors import MeshInputError
from lit_meshwm.geometry.mesh import compact, drop_degenerate
from lit_meshwm.geometry.subdivision import unsubdivide
from lit_meshwm.watermark.budget import DistortionMeter
from lit_meshwm.watermark.invariant import InvariantChannel, InvariantRead
from lit_meshwm.watermark.lattice import QUICK_SAMPLE, LatticeChannel, LatticeRead
from lit_meshwm.watermark.messages import Key
from lit_meshwm.watermark.prepare import FEW_VERTICES, PreparedMesh, Stages, prepare_mesh, stages_for
from lit_meshwm.watermark.radial import RadialChannel, RadialRead
from lit_meshwm.watermark.results import Reading
from lit_meshwm.watermark.settings import Settings

logger = logging.getLogger(__name__)

__all__ = ["INVARIANT_FPR", "InvisiblePipeline"]

BUDGET_TRIES = 4  # rounds of 10 % smaller MRMS and normal-change shares for the invariant channel when both exceed
# Budgeted extraction claims a mark when a keyed channel is present: the lattice at coherence >= 6 (a
# ~N(0, 1) statistic over 7 step exponents: <= 7e-9 a try, at most two tries: the mesh and the one it was
# subdivided from), the radial channel at coherence >= 7 (5 exponents: <= 7e-12 a try) or the invariant
# channel at a family-wise p-value <= INVARIANT_FPR (over every try), so that together they stay within
# the detector's 1e-6 per read.
INVARIANT_FPR = 0.98e-6
FUSED_RMS = 4.0  # each budgeted channel's logits are scaled to this RMS before they are summed
# A lattice read at this coherence or more is the mark's coordinates nearly as written (measured: every read at
# >= 50, after cropping 30 % or midpoint subdivision down to z = 54, gave the exact text on its own; 50 %
# simplification leaves z = 6-40): the invariant channel, whose eigensolve is most of a read, is not read then.
LATTICE_ALONE = 50.0
# The radial channel at this coherence or more: a copy only moved, turned or rescaled, read without the
# invariant channel (and above 2 QUICK_SAMPLE vertices without the lattice's full search) as well.
RADIAL_ALONE = 30.0
# Meshes of more merged vertices are not checked for a subdivision: the mesh it came from would have more
# than the invariant channel's 100k vertices, and the check and its least squares grow with the mesh.
SUBDIVISION_MAX_VERTICES = 400_000


def _intact(lattice: Optional[LatticeRead], radial: Optional[RadialRead]) -> bool:
    """Whether the lattice or the radial channel reads nearly intact (the invariant channel is not read)."""
    return ((lattice is not None and lattice.coherence >= LATTICE_ALONE)
            or (radial is not None and radial.coherence >= RADIAL_ALONE))


def best_of_two(a: Optional[InvariantRead], b: Optional[InvariantRead]) -> Optional[InvariantRead]:
    """The more significant of two invariant reads, its p-value doubled (two tries, Bonferroni)."""
    found = [r for r in (a, b) if r is not None]
    if not found:
        return None
    best = min(found, key=lambda r: r.pvalue)
    return dataclasses.replace(best, pvalue=min(1.0, 2.0 * best.pvalue))


class InvisiblePipeline:
    """Embed and read with the keyed pose-invariant channel and the keyed lattice, within a budget."""

    def __init__(self, num_bits: int, settings: Settings, lattice: Optional[LatticeChannel]):
        import scipy.sparse.linalg  # noqa: F401  (the channels' solvers, 0.3 s: imported with the model, not
        # with the package (--help stays instant) nor on the first mesh)

        self.num_bits, self.settings, self.lattice = int(num_bits), settings, lattice
        self.budget = settings.budget
        self.invariant = InvariantChannel(self.num_bits)
        self.radial = None if lattice is None else RadialChannel(self.num_bits)  # the lattice's pose-free carriers

    def prepare(self, v: np.ndarray, f: np.ndarray, stages: Stages, **kwargs) -> PreparedMesh:
        return prepare_mesh(v, f, self.settings.frame, self.settings.proxy, stages, build_proxy=False, **kwargs)

    def embed(self, v: np.ndarray, f: np.ndarray, bits: np.ndarray, key: Key,
              progress: Optional[bool], warn: bool = True) -> tuple[np.ndarray, dict]:
        """``(watermarked vertices (V, 3), report)``; raises :class:`MeshInputError` (nothing written)
        when no channel can carry the mark or it does not read back."""
        stages = stages_for(len(v), progress, 2, f"embed {len(v)} vertices")
        try:
            notes: list = []  # warnings, logged once the mark is known to read back (a refusal is one line)
            mesh = self.prepare(v, f, stages, notes=notes)
            x, faces = v[mesh.rep], mesh.merged_faces  # merged vertices, the input's units
            diag = float(np.linalg.norm(x.max(0) - x.min(0)))
            if len(x) < FEW_VERTICES:
                notes.append(f"mesh has only {len(x)} distinct vertices: {self.num_bits} bits may not read back")
            assert self.budget.mrms is not None  # the budgeted pipeline has an MRMS budget
            share = float(self.budget.mrms)
            k = None if self.lattice is None else self.lattice.exponent(x, faces)
            if k is not None:  # the lattice's RMS (a uniform error of one step at most) comes off the budget
                share = math.sqrt(max(share**2 - (2.0**k / math.sqrt(12.0) / diag) ** 2, (share / 2) ** 2))
            cap, mean_cap = float(self.budget.max_normal_deg), float(self.budget.max_mean_normal_deg)
            meter = DistortionMeter(x, faces, diag)
            fit = self.invariant.embedder(x, faces, diag, meter)
            for _ in range(BUDGET_TRIES):  # both channels together must fit: smaller shares if they do not
                part = dataclasses.replace(self.budget, mrms=share, max_normal_deg=cap, max_mean_normal_deg=mean_cap)
                found = None if fit is None else fit(bits, key, part)
                out = v.copy()
                if found is not None:
                    mesh.place(out, x + found[0])
                placed = out.copy()
                on_lattice = self.lattice is not None and self.lattice.write(mesh, out, bits, key)
                on_radial = self.radial is not None and self.radial.write(mesh, out, placed, bits, key)
                if on_lattice or on_radial:  # the rounding folded a sliver: its vertices go back where the
                    mesh.place(out, meter.unfold(out[mesh.rep], placed[mesh.rep]))  # invariant channel put them
                total = meter(out[mesh.rep])
                if found is None or self.budget.admits(total):
                    break
                share, cap, mean_cap = 0.9 * share, 0.9 * cap, 0.9 * mean_cap
            stages.step("channels")
            if found is None:
                notes.append("mesh: the pose-invariant channel could not be written (too few vertices or more than "
                             "100k, a spectrum without a stable frame, or no step within the budget): only the "
                             "coordinate lattice carries the mark, and it does not survive rotation or noise")
        finally:
            stages.close()
        report = {**stages.timings, "mode": "budgeted", "budget": self.budget.name,
                  "invariant_channel": found is not None,
                  "invariant_step": None if found is None else found[1], "lattice_channel": on_lattice,
                  "radial_channel": on_radial}
        if found is None and not on_lattice and not on_radial:
            raise MeshInputError("mesh: no channel can carry the mark within the budget (too few distinct "
                                 "vertices, or a degenerate spectrum): nothing written")
        t0 = time.perf_counter()
        back = self.read(out, f, key, False, warn=False).logit  # as extraction will (the layout is cached)
        report["read_back"] = time.perf_counter() - t0
        wrong = int(((back > 0) != bits.astype(bool)).sum())
        if wrong:
            raise MeshInputError(f"mesh: the mark does not read back from the watermarked mesh ({wrong} of "
                                 f"{self.num_bits} bits wrong: too few distinct vertices, or degenerate faces): "
                                 "nothing written")
        for note in notes if warn else ():
            logger.warning(note)
        return out, report

    def read_invariant(self, mesh: PreparedMesh, v: np.ndarray, f: np.ndarray, key: Key) -> Optional[InvariantRead]:
        """The invariant channel's read of the merged mesh, and (when merging joined vertices and that read
        is not significant) of the unmerged one too: the better of the two, its p-value doubled."""
        assert mesh.referenced is not None  # set by prepare_mesh
        x, faces = v[mesh.rep], mesh.merged_faces
        invariant = self.invariant.read(x, faces, key)
        if len(x) < int(mesh.referenced.sum()) and (invariant is None or invariant.pvalue > INVARIANT_FPR):
            # merging joined vertices: seam copies, or vertices an attack snapped together (quantisation);
            # the embedding's connectivity may be the unmerged one: read that too (two tries: p x 2)
            raw_x, raw_faces, _ = compact(v, drop_degenerate(f))
            invariant = best_of_two(invariant, self.invariant.read(raw_x, raw_faces, key))
        return invariant

    def read(self, v: np.ndarray, f: np.ndarray, key: Key, progress: Optional[bool], gated: bool = True,
             warn: bool = True) -> Reading:
        """Fused logits of the keyed channels present (``channel`` names them; ``None`` and zero logits:
        neither is there). ``gated=False`` (detection with a message, whose binomial test bounds the false
        positives itself): when neither is present, the invariant channel's logits all the same."""
        stages = stages_for(len(v), progress, 4, f"extract {len(v)} vertices")
        subdivided = None
        try:
            mesh = self.prepare(v, f, stages, doing="reading", warn=warn, inspect=False)
            lattice, radial, invariant = self.read_channels(mesh, v, f, key, stages)
            if (lattice is None and radial is None and (invariant is None or invariant.pvalue > INVARIANT_FPR)
                    and mesh.num_merged <= SUBDIVISION_MAX_VERTICES):
                coarse = unsubdivide(v[mesh.rep], mesh.merged_faces)
                if coarse is not None:  # a subdivided mesh: read the mesh it came from too
                    subdivided = coarse.scheme
                    lattice, radial, invariant = self.read_coarse(coarse.vertices, coarse.faces, key, invariant)
                stages.step("subdivision")
        finally:
            stages.close()
        found = []
        if lattice is not None:
            found.append(("lattice", lattice.logits))
        if radial is not None:
            found.append(("radial", radial.logits))
        if invariant is not None and invariant.pvalue <= INVARIANT_FPR:
            found.append(("invariant", invariant.logits))
        logits = np.zeros(self.num_bits)
        # ungated and nothing present: the invariant read is the only evidence, for the binomial test to weigh
        summed = found if gated or found or invariant is None else [("", invariant.logits)]
        for _, part in summed:
            rms = float(np.sqrt(np.mean(part**2)))
            logits += part * (FUSED_RMS / rms) if rms > 0 else 0.0
        channel = "+".join(name for name, _ in found) or None
        report = {**stages.timings, "mode": "budgeted", "poses": 1, "channel": channel,
                  "lattice_coherence": None if lattice is None else lattice.coherence,
                  "radial_coherence": None if radial is None else radial.coherence,
                  "coherence": None if invariant is None else invariant.coherence,
                  "invariant_pvalue": None if invariant is None else invariant.pvalue,
                  "invariant_smoothing": None if invariant is None else invariant.smoothing,
                  "subdivided": subdivided}
        return Reading(logits[None, :], logits, channel, report)

    def read_channels(self, mesh: PreparedMesh, v: np.ndarray, f: np.ndarray, key: Key, stages: Stages
                      ) -> tuple[Optional[LatticeRead], Optional[RadialRead], Optional[InvariantRead]]:
        """The lattice's read, then the radial channel's unless the lattice reads nearly intact, then the
        invariant channel's unless either reads nearly intact. Above ``2 QUICK_SAMPLE`` vertices the
        lattice's full step search waits until the radial channel is not intact (a moved copy)."""
        lattice = None if self.lattice is None else self.lattice.read_mesh(mesh, v, key, "quick")
        radial = None
        if not _intact(lattice, None):
            radial = None if self.radial is None else self.radial.read_mesh(mesh, v, key)
            if lattice is None and not _intact(None, radial) and mesh.num_merged > 2 * QUICK_SAMPLE:
                lattice = None if self.lattice is None else self.lattice.read_mesh(mesh, v, key, "full")
        stages.step("lattice")
        if _intact(lattice, radial):
            return lattice, radial, None
        invariant = self.read_invariant(mesh, v, f, key)
        stages.step("invariant")
        return lattice, radial, invariant

    def read_coarse(self, x: np.ndarray, faces: np.ndarray, key: Key, fine: Optional[InvariantRead]
                    ) -> tuple[Optional[LatticeRead], Optional[RadialRead], Optional[InvariantRead]]:
        """The channels' reads of the mesh a subdivided mesh came from, ``x (V0, 3)``, ``faces (F0, 3)``;
        the invariant channel's p-value is the better of this read and the fine one's, doubled (two tries)."""
        quiet = Stages(0, False, "")
        mesh = self.prepare(x, faces, quiet, doing="reading", warn=False, inspect=False)
        lattice, radial, invariant = self.read_channels(mesh, x, faces, key, quiet)
        if _intact(lattice, radial):  # the invariant channel was not read
            return lattice, radial, fine
        return lattice, radial, best_of_two(fine, invariant)
