"""Settings of the watermarking pipeline: one frozen dataclass per stage, grouped in :class:`Settings`.

The defaults here are those of a card without an ``inference`` section; a model card's ``message`` and
``inference`` sections override them (:func:`lit_meshwm.watermark.load`), and so do keyword arguments
of ``load`` (flat names such as ``proxy_vertices`` or ``spectral_step``, see :meth:`Settings.from_flat`).
Each dataclass checks its values when it is made, so a bad setting is one :class:`MeshWMError` line
before any work. No torch here: the default (invisible) pipeline never imports it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.watermark.budget import Budget, resolve_budget

__all__ = [
    "CodecSettings",
    "FrameSettings",
    "NetworkSettings",
    "ProxySettings",
    "RefineConfig",
    "Settings",
    "SpectralSettings",
]


def _steps(value: Any, name: str, what: str = "a number of steps") -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise MeshWMError(f"{name} must be {what} >= 0, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class CodecSettings:
    """The message code (:class:`lit_meshwm.watermark.codec.MessageCodec`): ``ecc_symbols`` Reed-Solomon
    parity symbols (``None``: 4, or fewer for short payloads) and the text ``alphabet`` (``None``: the
    codec's 40 characters)."""

    ecc_symbols: Optional[int] = None
    alphabet: Optional[str] = None


@dataclass(frozen=True)
class FrameSettings:
    """How a mesh is brought to the networks' unit-cube frame, at embedding and extraction alike:
    ``"bbox"`` (bounding-box centre and longest side, as the training data), ``"moments"`` (vertex
    centroid and RMS radius, scaled so the RMS radius is ``moments_radius``) or ``"none"`` (the mesh as
    given, already in the unit cube: the paper's evaluation protocol)."""

    normalization: str = "bbox"
    moments_radius: float = 0.3

    def __post_init__(self):
        if self.normalization not in ("bbox", "moments", "none") or not float(self.moments_radius) > 0:
            raise MeshWMError(f"normalization must be 'bbox', 'moments' or 'none' (moments_radius > 0), "
                              f"got {self.normalization!r}")


@dataclass(frozen=True)
class ProxySettings:
    """Meshes of more than ``threshold`` merged vertices are read by the network through a proxy of
    ``vertices`` vertices (:func:`lit_meshwm.geometry.coarsen.coarsen_mesh`); the carried displacement
    is repaired with ``curvature_repair`` Adam steps, or (0) smoothed for ``round(smoothing * V / n)``
    steps; above ``cluster_threshold`` vertices neither runs and neighbour look-ups are shared (cost)."""

    threshold: int = 5000
    vertices: int = 5000
    smoothing: float = 1.0
    curvature_repair: int = 50
    cluster_threshold: int = 200_000

    def __post_init__(self):
        if int(self.vertices) < 4 or int(self.threshold) < int(self.vertices):
            raise MeshWMError(f"need 4 <= proxy_vertices <= proxy_threshold, got {self.vertices}, {self.threshold}")
        if not float(self.smoothing) >= 0:
            raise MeshWMError(f"proxy_smoothing must be >= 0, got {self.smoothing}")
        _steps(self.curvature_repair, "curvature_repair")


@dataclass(frozen=True)
class RefineConfig:
    """Informed embedding (:func:`lit_meshwm.watermark.refine.refine_displacement`).

    Args:
        steps: Adam steps (0: the embedder's output unchanged, the paper's pipeline).
        lr: Adam learning rate, in unit-cube units per step (the displacement budget is ~0.03).
        margin: Target logit margin: the loss is ``softplus(margin - s_k * logit_k)`` with ``s_k = +-1``.
        w_curvature: Weight of the curvature-consistency penalty ``l_cur(original, watermarked)``
            (10 keeps l_cur near the paper's 0.003 on the meshes we measured; 3 reads ~2 points more
            of the bits at a few times the l_cur).
        seed: Seed of the attack draws (same mesh and message -> same output).
    """

    steps: int = 100
    lr: float = 2e-3
    margin: float = 3.0
    w_curvature: float = 10.0
    seed: int = 0

    def __post_init__(self):
        if int(self.steps) < 0 or not float(self.lr) > 0 or not float(self.w_curvature) >= 0:
            raise ValueError(f"refine: need steps >= 0, lr > 0, w_curvature >= 0, got {self}")


def _refine_config(value: Any) -> RefineConfig:
    try:
        if isinstance(value, RefineConfig):
            return value
        if isinstance(value, dict):
            return RefineConfig(**value)
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            if int(value) < 0:
                raise ValueError(f"refine: need steps >= 0, got {value}")
            return RefineConfig(steps=int(value))
        raise ValueError(f"refine: expected steps (int), a dict or a RefineConfig, got {value!r}")
    except (TypeError, ValueError) as exc:
        text = str(exc)
        raise MeshWMError(text if text.startswith("refine") else f"refine: {text}") from None


@dataclass(frozen=True)
class NetworkSettings:
    """The trained networks (the ``robust`` budget's channel).

    Args:
        strength: Vertex RMS displacement in the unit cube for models trained with a displacement budget
            (``None``: the one they were trained with). Higher is more robust and more visible.
        refine: Informed embedding: steps, a dict of :class:`RefineConfig` fields or a ``RefineConfig``.
        refine_retries: After refinement the mesh is read back as extraction reads it; while a bit reads
            wrong, up to this many more rounds run (new attack draws, the same budget).
        rotation_search: Extraction reads 53 slightly turned poses and keeps the most confident one
            (:func:`lit_meshwm.watermark.network.most_confident`); ``False``: one pose.
        attack_views: Informed embedding also reads the mesh as extraction would after each of
            :data:`lit_meshwm.watermark.robust.ATTACK_VIEWS` (crops, simplifications).
    """

    strength: Optional[float] = None
    refine: RefineConfig = field(default_factory=RefineConfig)
    refine_retries: int = 2
    rotation_search: bool = True
    attack_views: bool = True

    def __post_init__(self):
        object.__setattr__(self, "refine", _refine_config(self.refine))
        _steps(self.refine_retries, "refine_retries", "a number of rounds")
        object.__setattr__(self, "rotation_search", bool(self.rotation_search))
        object.__setattr__(self, "attack_views", bool(self.attack_views))


@dataclass(frozen=True)
class SpectralSettings:
    """The robust budget's spectral channel (:mod:`lit_meshwm.watermark.spectral`): quantisation ``step``
    (0: off), written on merged meshes of up to ``max_vertices`` vertices, read when its key-free lattice
    coherence is at least ``min_coherence``."""

    step: float = 1.0
    max_vertices: int = 60_000
    min_coherence: float = 4.0

    def __post_init__(self):
        if not float(self.step) >= 0:
            raise MeshWMError(f"spectral_step must be >= 0 (0: off), got {self.step!r}")


@dataclass(frozen=True)
class Settings:
    """Everything a :class:`~lit_meshwm.watermark.MeshWatermarker` is set by, one dataclass per stage.

    ``budget``: the distortion budget (:mod:`lit_meshwm.watermark.budget`); ``"invisible"`` (default)
    and ``"balanced"`` or an MRMS fraction write the keyed pose-invariant channel and the keyed lattice,
    ``"robust"`` the networks, the spectral channel and the lattice. ``lattice``: the coordinate lattice
    (:mod:`lit_meshwm.watermark.lattice`) on or off.
    """

    budget: Budget = field(default_factory=lambda: resolve_budget("invisible"))
    codec: CodecSettings = field(default_factory=CodecSettings)
    frame: FrameSettings = field(default_factory=FrameSettings)
    proxy: ProxySettings = field(default_factory=ProxySettings)
    network: NetworkSettings = field(default_factory=NetworkSettings)
    spectral: SpectralSettings = field(default_factory=SpectralSettings)
    lattice: bool = True

    # flat names (card ``inference`` keys and ``load`` keywords) -> (stage, field)
    FLAT = {
        "ecc_symbols": ("codec", "ecc_symbols"), "alphabet": ("codec", "alphabet"),
        "normalization": ("frame", "normalization"), "moments_radius": ("frame", "moments_radius"),
        "proxy_threshold": ("proxy", "threshold"), "proxy_vertices": ("proxy", "vertices"),
        "proxy_smoothing": ("proxy", "smoothing"), "curvature_repair": ("proxy", "curvature_repair"),
        "cluster_threshold": ("proxy", "cluster_threshold"),
        "strength": ("network", "strength"), "refine": ("network", "refine"),
        "refine_retries": ("network", "refine_retries"), "rotation_search": ("network", "rotation_search"),
        "attack_views": ("network", "attack_views"), "spectral_step": ("spectral", "step"),
        "lattice": (None, "lattice"), "budget": (None, "budget"),
    }

    def __post_init__(self):
        try:
            object.__setattr__(self, "budget", resolve_budget(self.budget))
        except ValueError as exc:
            raise MeshWMError(str(exc)) from None
        object.__setattr__(self, "lattice", bool(self.lattice))

    @classmethod
    def from_flat(cls, base: Optional[Settings] = None, **values: Any) -> Settings:
        """``base`` (default: the defaults) with flat-named values replaced (see :attr:`FLAT`).

        Raises:
            MeshWMError: an unknown name, or a value its stage refuses.
        """
        unknown = sorted(set(values) - set(cls.FLAT))
        if unknown:
            raise MeshWMError(f"unknown setting(s) {', '.join(unknown)}; known: {', '.join(sorted(cls.FLAT))}")
        settings = cls() if base is None else base
        stages: dict[str, dict] = {}
        top: dict[str, Any] = {}
        for name, value in values.items():
            stage, attr = cls.FLAT[name]
            if stage is None:
                top[attr] = value
            else:
                stages.setdefault(stage, {})[attr] = value
        if "curvature_repair" in values:  # checked before the dataclass sees a non-integer
            _steps(values["curvature_repair"], "curvature_repair")
        replaced = {stage: dataclasses.replace(getattr(settings, stage), **kw) for stage, kw in stages.items()}
        return dataclasses.replace(settings, **replaced, **top)

    @classmethod
    def paper_protocol(cls, refine: Optional[RefineConfig] = None) -> Settings:
        """The paper's evaluation protocol (``evaluate``): the networks alone, on a mesh already in the unit
        cube and read as given (no spectral channel, lattice, proxy, attack views, read-back retries or
        rotation search), in one pass or with ``refine`` steps of informed embedding."""
        return cls.from_flat(budget="robust", normalization="none", spectral_step=0, lattice=False,
                             attack_views=False, rotation_search=False, refine_retries=0,
                             refine=0 if refine is None else refine, proxy_threshold=2**62,
                             cluster_threshold=2**62)

    def flat(self) -> dict[str, Any]:
        """The settings under their flat names (a card's ``inference`` section)."""
        return {name: getattr(self if stage is None else getattr(self, stage), attr)
                for name, (stage, attr) in self.FLAT.items()}

