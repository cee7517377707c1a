"""The evaluation grid as data: which attack, at which exact strengths, under which axis label.

Two grids: :func:`paper_grid` (the curves of Wang et al.'s figures: the four training attacks far
beyond their training ranges) and :func:`benchmark_grid` (the mesh-watermarking benchmark of
Wang, Lavoue, Denis, Baskurt, He, SMI 2010). :func:`default_grid` is both; :func:`build_grid`
selects families by name. An evaluator loops ``for entry in grid: for s in entry.strengths:
entry.attack(mesh, strength=s, generator=g)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

from lit_meshwm.attacks.base import Attack
from lit_meshwm.attacks.benchmark import IteratedLaplacianSmoothing, UniformNoise
from lit_meshwm.attacks.crop import Cropping
from lit_meshwm.attacks.geometric import Rotation
from lit_meshwm.attacks.noise import GaussianNoise
from lit_meshwm.attacks.quantize import Quantization
from lit_meshwm.attacks.reorder import VertexReorder
from lit_meshwm.attacks.similarity import SimilarityTransform
from lit_meshwm.attacks.smoothing import LaplacianSmoothing
from lit_meshwm.attacks.topology import Simplification, Subdivision


@dataclass
class EvalAttack:
    """One curve of the evaluation grid.

    Attributes:
        family (str): unique name of the curve (``"rotation"``, ``"quantization"``, ...).
        attack (Attack): the layer, called with ``strength=s`` for each ``s`` in ``strengths``.
        strengths (list[float]): the exact strengths, in plotting order.
        label (str): the x-axis label of the curve.
        training_strength (float, optional): the largest strength seen in training (the paper's
            attack layers), drawn as a marker on the curve; ``None`` for evaluation-only attacks.
    """

    family: str
    attack: Attack
    strengths: list[float]
    label: str
    training_strength: Optional[float] = None

    def key(self, strength: float) -> str:
        """A log key for one grid point, e.g. ``"rotation=15"``."""
        return f"{self.family}={strength:g}"


def paper_grid() -> list[EvalAttack]:
    """The seed paper's robustness curves (its figures), with its training strengths marked.

    Rotation uses :class:`Rotation` at exactly ``s`` degrees about each axis (random signs).
    """
    return [
        EvalAttack("rotation", Rotation((0.0, 15.0)), [0.0, 5.0, 10.0, 15.0, 20.0, 30.0, 45.0, 90.0, 180.0],
                   "rotation (deg per axis)", 15.0),
        EvalAttack("gaussian_noise", GaussianNoise((0.0, 0.03)), [0.0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05],
                   "Gaussian noise sigma (unit cube)", 0.03),
        EvalAttack("smoothing", LaplacianSmoothing((0.0, 0.2)), [round(0.1 * i, 1) for i in range(9)],
                   "Laplacian smoothing alpha", 0.2),
        EvalAttack("crop", Cropping((0.8, 1.0)), [round(1.0 - 0.1 * i, 1) for i in range(8)],
                   "cropping: kept vertex ratio", 0.8),
    ]


def benchmark_grid() -> list[EvalAttack]:
    """The SMI 2010 benchmark's attacks and strengths (evaluation only).

    Cropping "10, 30, 50 %" removes that fraction: :class:`Cropping` at keep ``0.9, 0.7, 0.5``. The
    similarity transform (random in the benchmark) is drawn at rotation angles 0, 45, 90, 180 deg,
    each with a random axis, scale in [0.5, 2] and translation of length <= 0.5. Reordering and
    subdivision are single points (strength = one permutation / one iteration).
    """
    return [
        EvalAttack("uniform_noise", UniformNoise(), [0.0005, 0.001, 0.003, 0.005],
                   "uniform noise (x mean distance to centroid)"),
        EvalAttack("iterated_smoothing", IteratedLaplacianSmoothing(lam=0.1), [5.0, 10.0, 30.0, 50.0],
                   "Laplacian smoothing iterations (lambda 0.1)"),
        EvalAttack("quantization", Quantization(), [11.0, 10.0, 9.0, 8.0, 7.0], "quantisation (bits per axis)"),
        EvalAttack("simplification", Simplification(), [0.1, 0.3, 0.5, 0.7, 0.9],
                   "simplification (fraction of faces removed)"),
        EvalAttack("subdivision_midpoint", Subdivision("midpoint"), [1.0], "midpoint subdivision (iterations)"),
        EvalAttack("subdivision_loop", Subdivision("loop"), [1.0], "Loop subdivision (iterations)"),
        EvalAttack("similarity", SimilarityTransform(), [0.0, 45.0, 90.0, 180.0],
                   "similarity transform: rotation (deg) + random scale and translation"),
        EvalAttack("reordering", VertexReorder(shuffle_faces=True), [1.0], "vertex and face reordering"),
        EvalAttack("benchmark_crop", Cropping((0.5, 1.0)), [0.9, 0.7, 0.5],
                   "cropping: kept vertex ratio (10 / 30 / 50 % removed)"),
    ]


def default_grid() -> list[EvalAttack]:
    """:func:`paper_grid` followed by :func:`benchmark_grid`."""
    return paper_grid() + benchmark_grid()


GROUPS = {"paper": paper_grid, "benchmark": benchmark_grid, "all": default_grid}


def build_grid(names: Optional[Sequence[str]] = None) -> list[EvalAttack]:
    """The grid entries named in ``names`` (family names, or the groups ``"paper"``,
    ``"benchmark"``, ``"all"``), in the order given, without duplicates; ``None`` = :func:`default_grid`.

    Raises:
        ValueError: an unknown name (the message lists the known ones).
    """
    if names is None:
        return default_grid()
    if isinstance(names, str):
        names = [names]
    available = {e.family: e for e in default_grid()}
    out: dict[str, EvalAttack] = {}
    for name in names:
        if name in GROUPS:
            entries = GROUPS[name]()
        elif name in available:
            entries = [available[name]]
        else:
            known = ", ".join(list(GROUPS) + list(available))
            raise ValueError(f"build_grid: unknown attack family {name!r} (known: {known})")
        for e in entries:
            out.setdefault(e.family, e)
    return list(out.values())


__all__ = ["EvalAttack", "benchmark_grid", "build_grid", "default_grid", "paper_grid"]
