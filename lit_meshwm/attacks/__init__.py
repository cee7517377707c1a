"""Attack layers: ``(mesh, strength=None, generator=None) -> mesh`` (see :mod:`.base`); the benchmark grid
(:mod:`.grid`) and the grid applied to mesh files (:mod:`.files`)."""
from lit_meshwm.attacks.base import Attack, graph_ids, keep_vertices, replace
from lit_meshwm.attacks.benchmark import IteratedLaplacianSmoothing, UniformNoise
from lit_meshwm.attacks.crop import Cropping
from lit_meshwm.attacks.geometric import Identity, Rotation, rotation_matrices
from lit_meshwm.attacks.grid import EvalAttack, benchmark_grid, build_grid, default_grid, paper_grid  # noqa: E402
from lit_meshwm.attacks.noise import GaussianNoise
from lit_meshwm.attacks.quantize import Quantization
from lit_meshwm.attacks.random import RandomAttack
from lit_meshwm.attacks.reorder import FaceReorder, VertexReorder
from lit_meshwm.attacks.similarity import RandomAxisRotation, SimilarityTransform, Translation, UniformScaling
from lit_meshwm.attacks.smoothing import LaplacianSmoothing
from lit_meshwm.attacks.topology import Simplification, Subdivision

__all__ = [
    "Attack",
    "Cropping",
    "EvalAttack",
    "FaceReorder",
    "GaussianNoise",
    "Identity",
    "IteratedLaplacianSmoothing",
    "LaplacianSmoothing",
    "Quantization",
    "RandomAttack",
    "RandomAxisRotation",
    "Rotation",
    "SimilarityTransform",
    "Simplification",
    "Subdivision",
    "Translation",
    "UniformNoise",
    "UniformScaling",
    "VertexReorder",
    "benchmark_grid",
    "build_grid",
    "default_grid",
    "paper_grid",
    "graph_ids",
    "keep_vertices",
    "replace",
    "rotation_matrices",
]


def paper_attacks() -> list[Attack]:
    """The paper's five attack layers at their training ranges."""
    return [Identity(), Rotation((0.0, 15.0)), GaussianNoise((0.0, 0.03)), LaplacianSmoothing((0.0, 0.2)),
            Cropping((0.8, 1.0))]
