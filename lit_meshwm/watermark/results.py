"""What the pipeline returns: every statistic, channel and timing comes back in these objects.

- :class:`Embedding`: the watermarked vertices, the distortion they cost and a report of the stages.
- :class:`Reading`: channel logits of each pose read, the channel that read them and a report.
- :class:`Extraction`, :class:`Detection`: the user-level answers of ``extract`` and ``detect``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

__all__ = ["Detection", "Embedding", "Extraction", "Reading"]


@dataclass(frozen=True, eq=False)
class Embedding:
    """What :meth:`lit_meshwm.watermark.pipeline.Pipeline.embed` wrote.

    Attributes:
        vertices: ``(V, 3)`` float64 watermarked vertices, in the input's order and units.
        distortion: :func:`lit_meshwm.watermark.budget.measure_distortion` of the mark (MRMS and
            Hausdorff over the bounding-box diagonal, face-normal change, folded faces).
        report: The stages' record: ``mode`` (``"budgeted"``, ``"direct"`` or ``"proxy"``), ``budget``,
            which channels carry the mark (``invariant_channel``, ``lattice_channel``, ``radial_channel``,
            ``spectral_channel``), ``network_vertices``, ``refine_rounds`` and seconds per stage.
        mesh: The watermarked mesh in the caller's type (set by :meth:`MeshWatermarker.watermark`).
    """

    vertices: np.ndarray
    distortion: dict
    report: dict
    mesh: object = None


@dataclass(frozen=True, eq=False)
class Reading:
    """What :meth:`lit_meshwm.watermark.pipeline.Pipeline.read` found.

    Attributes:
        logits: ``(K, L)`` channel logits (``> 0``: bit 1), one row per pose read (``K = 1`` unless the
            network's rotation search ran; row 0 is the mesh as given).
        logit: ``(L,)`` the pose extraction keeps (:func:`lit_meshwm.watermark.network.most_confident`).
        channel: The channel(s) that read, joined by ``+``: ``"lattice"``, ``"radial"``, ``"invariant"``
            (e.g. ``"lattice+invariant"``), ``"spectral"``, ``"network"``, or ``None`` (no keyed channel
            is present).
        report: ``mode``, ``poses``, the channels' reliabilities (``lattice_coherence``,
            ``radial_coherence``, ``coherence``, ``invariant_pvalue``), ``network_vertices`` and seconds
            per stage.
    """

    logits: np.ndarray
    logit: np.ndarray
    channel: Optional[str]
    report: dict


@dataclass(frozen=True, eq=False)
class Extraction:
    """What :meth:`MeshWatermarker.extract` read.

    Attributes:
        message: The decoded text (``kind="text"``), integer (``"int"``) or payload bits (``"bits"``);
            ``None`` when no code word decoded cleanly.
        ok: A code word was found within the code's correction radius (see
            :class:`lit_meshwm.watermark.codec.DecodeResult`: beyond the radius a wrong word can still be
            found; use :meth:`MeshWatermarker.detect` to decide whether a mark is present).
        bits: Hard payload bits after key removal, shape ``(L,)`` uint8 (raw, uncorrected).
        confidence: Per-bit confidence ``|2 sigmoid(logit) - 1| = |tanh(logit / 2)|`` in ``[0, 1)``,
            shape ``(L,)``: 0 = a coin flip, near 1 = the extractor is sure.
        logits: Payload-domain logits (key removed: ``> 0`` means payload bit 1), shape ``(L,)``.
        num_bit_errors: Bits the decoder corrected (0 when not ``ok``).
        value: The packed integer of the code word (texts are packed integers too), or ``None``.
        chance: When ``ok``, how often random bits decode to *some* code word within that many bit
            corrections (:meth:`~lit_meshwm.watermark.codec.MessageCodec.blind_pvalue`): 1.5e-5 with none,
            1e-3 with one, 0.03 with two, for the default code. A large value means the text may be
            chance; :meth:`MeshWatermarker.detect` with the expected message is the ownership test
            (measured: 15-20 % of unmarked meshes decode to some text, none is detected).
        channel: What read the mesh: ``"lattice"`` (the coordinate lattice), ``"spectral"`` or
            ``"network"`` (``robust`` budget); ``"lattice"``, ``"radial"``, ``"invariant"`` or those that
            read together, joined by ``+`` (the others); ``None``: no keyed channel was found (no
            watermark, ``message`` is ``None``).
        report: What the read found and cost (:attr:`Reading.report`: coherences, p-values, seconds
            per stage).
    """

    message: Union[str, int, np.ndarray, None]
    ok: bool
    bits: np.ndarray
    confidence: np.ndarray
    logits: np.ndarray
    num_bit_errors: int = 0
    value: Optional[int] = None
    chance: Optional[float] = None
    channel: Optional[str] = None
    report: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        """JSON-ready dict (bits as a 0/1 string)."""
        msg = self.message
        if isinstance(msg, np.ndarray):
            msg = "".join(map(str, msg.tolist()))
        return {
            "message": msg,
            "ok": bool(self.ok),
            "value": self.value,
            "num_bit_errors": int(self.num_bit_errors),
            "chance": self.chance,
            "channel": self.channel,
            "bits": "".join(map(str, self.bits.tolist())),
            "mean_confidence": float(self.confidence.mean()),
            "confidence": [round(float(c), 4) for c in self.confidence],
        }


@dataclass(frozen=True)
class Detection:
    """What :meth:`MeshWatermarker.detect` decided (``bool(detection)`` is ``detected``).

    Attributes:
        detected: ``pvalue <= fpr``.
        pvalue: Probability under H0 (unmarked mesh or another key) of a match at least this good:
            binomial tail with a message, union bound over all code words when blind.
        num_matching: Bits agreeing with the expected (or decoded) code word.
        threshold: Matching bits needed at ``fpr``.
        num_bits: ``L``.
        fpr: The false-positive rate the test ran at.
        blind: No message was given.
        message: The expected message, or (blind) the decoded text when a code word was found.
        poses: Poses the extractor read (the rotation search); ``pvalue`` and ``threshold`` are
            corrected for trying them all (union bound: ``pvalue = poses * tail``).
        channel: The channel(s) read (as :attr:`Extraction.channel`).
        report: What the read found and cost (:attr:`Reading.report`).
    """

    detected: bool
    pvalue: float
    num_matching: int
    threshold: int
    num_bits: int
    fpr: float
    blind: bool
    message: Union[str, int, None] = None
    poses: int = 1
    channel: Optional[str] = None
    report: dict = field(default_factory=dict, repr=False)

    def __bool__(self) -> bool:
        return bool(self.detected)

    def to_dict(self) -> dict:
        return {
            "detected": bool(self.detected), "pvalue": float(self.pvalue), "num_matching": int(self.num_matching),
            "threshold": int(self.threshold), "num_bits": int(self.num_bits), "fpr": float(self.fpr),
            "blind": bool(self.blind), "poses": int(self.poses),
            "message": self.message if not isinstance(self.message, np.ndarray) else "".join(map(str, self.message)),
        }
