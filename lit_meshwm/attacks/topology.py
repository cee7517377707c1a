"""Topology-changing attacks of the benchmark: quadric simplification and subdivision.

They run per mesh in numpy (``fast_simplification``, ``trimesh.remesh``) and return new meshes:
``pos`` in the input's dtype and device, new ``face``, ``edge_index`` rebuilt with
:func:`lit_meshwm.geometry.edges_from_faces` (sorted by row), and, for a PyG ``Batch``, rebuilt
``batch``, ``ptr`` and slice bookkeeping (so ``to_data_list()`` still splits the meshes). Both are
deterministic; the ``generator`` is unused. Subdivision is **not differentiable** (``differentiable =
False``: evaluation only); simplification passes a straight-through gradient (each kept vertex moves
with the mean of the input vertices collapsed into it), enough for informed embedding to aim at it.
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence, Union

import numpy as np
import torch
from torch import Tensor
from torch_geometric.data import Data

from lit_meshwm.attacks.base import Attack, graph_ids, rebuild_slices, replace
from lit_meshwm.attacks.quantize import check_integer_strength, sample_integers
from lit_meshwm.geometry import edges_from_faces

MeshArrays = tuple[np.ndarray, np.ndarray]


def split_meshes(mesh: Data) -> list[MeshArrays]:
    """The meshes of a ``Data`` / ``Batch`` as numpy ``(V, 3)`` float64 vertices and ``(F, 3)`` int64
    faces with local indices (graphs must be contiguous in ``batch``, as PyG builds them)."""
    batch, num_graphs = graph_ids(mesh)
    pos = mesh.pos.detach().cpu().double().numpy()
    face = mesh.face.detach().cpu()
    batch = batch.cpu()
    counts = torch.bincount(batch, minlength=num_graphs)
    ptr = torch.cat([counts.new_zeros(1), torch.cumsum(counts, 0)]).tolist()
    face_graph = batch[face[0]] if face.numel() else face.new_zeros(0)
    order = torch.argsort(face_graph, stable=True)
    face_counts = torch.bincount(face_graph, minlength=num_graphs).tolist()
    faces = torch.split(face[:, order], face_counts, dim=1)
    return [
        (pos[ptr[g] : ptr[g + 1]], (faces[g] - ptr[g]).t().numpy().astype(np.int64))
        for g in range(num_graphs)
    ]


def merge_meshes(mesh: Data, parts: Sequence[MeshArrays]) -> Data:
    """A shallow copy of ``mesh`` whose geometry is replaced by ``parts`` (one ``(V, 3), (F, 3)``
    pair per graph, local indices): ``pos``, ``face``, ``edge_index`` and, for a batch, ``batch``,
    ``ptr`` and the slices that ``to_data_list()`` uses. Other attributes are kept; a cached ``adj``
    is dropped."""
    ref = mesh.pos
    sizes = [len(v) for v, _ in parts]
    offsets = np.cumsum([0] + sizes)
    pos = torch.as_tensor(np.concatenate([v for v, _ in parts]).reshape(-1, 3)).to(ref.device, ref.dtype)  # (N', 3)
    faces = [  # (3, F_g) each, global indices
        torch.as_tensor(np.asarray(f, dtype=np.int64).reshape(-1, 3)).t() + int(o) for (_, f), o in zip(parts, offsets)
    ]
    face = torch.cat(faces, 1).to(ref.device) if faces else torch.zeros(3, 0, dtype=torch.long, device=ref.device)
    n = int(offsets[-1])
    edge_index = edges_from_faces(face, n)  # (2, E') sorted by row
    attrs = dict(pos=pos, face=face, edge_index=edge_index)
    if getattr(mesh, "adj", None) is not None:
        attrs["adj"] = None
    is_batch = getattr(mesh, "batch", None) is not None
    if is_batch:
        counts = torch.tensor(sizes, dtype=torch.long, device=ref.device)
        attrs["batch"] = torch.repeat_interleave(torch.arange(len(parts), device=ref.device), counts)  # (N',)
        attrs["ptr"] = torch.cat([counts.new_zeros(1), torch.cumsum(counts, 0)])  # (B + 1,)
    out = replace(mesh, **attrs)
    out.num_nodes = n
    if is_batch:
        rebuild_slices(out, mesh, len(parts))
    return out


def map_meshes(mesh: Data, fn: Callable[[np.ndarray, np.ndarray, float], MeshArrays], strength: Tensor) -> Data:
    """Apply ``fn(verts, faces, strength_g)`` to every mesh and merge the results."""
    parts = [fn(v, f, float(s)) for (v, f), s in zip(split_meshes(mesh), strength.tolist())]
    return merge_meshes(mesh, parts)


class Simplification(Attack):
    r"""Quadric edge-collapse simplification removing a fraction ``ratio`` of each mesh's faces
    (``fast_simplification.simplify(points, triangles, target_reduction=ratio)``; the benchmark grid
    is 10, 30, 50, 70, 90 %). The collapse reaches the target up to a few faces (each collapse of an
    interior edge removes two). ``ratio = 0`` is the identity. The output positions are
    ``fast_simplification``'s; when ``pos`` requires a gradient, each output vertex also carries
    ``mean(pos_i - pos_i.detach())`` over the input vertices ``i`` collapsed into it (the collapse map
    of :func:`simplify_with_map`): a straight-through estimate, so that informed embedding can aim at it.

    Args:
        ratio (tuple[float, float]): range of the removed face fraction, in ``[0, 1)``.
            (default: ``(0, 0.9)``)
        agg (float): ``fast_simplification``'s aggressiveness. (default: ``7.0``)
    """

    changes_topology = True
    strength_name = "ratio"

    def __init__(self, ratio: tuple[float, float] = (0.0, 0.9), agg: float = 7.0):
        super().__init__(ratio)
        if not 0.0 <= self.range[0] <= self.range[1] < 1.0:
            raise ValueError(f"Simplification: ratio must lie in [0, 1), got {self.range}")
        self.agg = float(agg)

    def _simplify(self, verts: np.ndarray, faces: np.ndarray, ratio: float) -> MeshArrays:
        points, tris, _ = simplify_with_map(verts, faces, ratio, self.agg, with_map=False)
        return points, tris

    def apply(self, mesh, strength, batch, num_graphs, generator):
        if not mesh.pos.requires_grad:
            return map_meshes(mesh, self._simplify, strength)
        results = [simplify_with_map(v, f, float(r), self.agg)
                   for (v, f), r in zip(split_meshes(mesh), strength.tolist())]
        out = merge_meshes(mesh, [(p, t) for p, t, _ in results])
        offsets = np.cumsum([0] + [len(p) for p, _, _ in results])
        index = torch.as_tensor(np.concatenate([m + o for (_, _, m), o in zip(results, offsets)]),
                                device=mesh.pos.device)  # (N,) input vertex -> output vertex
        delta = mesh.pos - mesh.pos.detach()  # (N, 3): zero, with the gradient
        total = torch.zeros_like(out.pos).index_add(0, index, delta)
        count = torch.zeros(out.pos.size(0), dtype=delta.dtype, device=delta.device)
        count = count.index_add(0, index, torch.ones_like(index, dtype=delta.dtype)).clamp(min=1)
        out.pos = out.pos + total / count[:, None]
        return out

    def extra_repr(self) -> str:
        return f"ratio={self.range}"


def simplify_with_map(verts: np.ndarray, faces: np.ndarray, ratio: float, agg: float = 7.0,
                      with_map: bool = True) -> tuple[np.ndarray, np.ndarray, Optional[np.ndarray]]:
    """``(points (V', 3), triangles (F', 3), collapse map (V,) or None)`` of the quadric simplification
    removing ``ratio`` of the faces: ``map[i]`` is the output vertex that input vertex ``i`` was
    collapsed into (``fast_simplification.replay_simplification``; ``with_map=False`` skips it)."""
    if not 0.0 <= ratio < 1.0:
        raise ValueError(f"Simplification: ratio must lie in [0, 1), got {ratio}")
    verts = np.asarray(verts, dtype=np.float64)
    if ratio == 0.0 or len(faces) == 0:
        return verts, np.asarray(faces, dtype=np.int64), np.arange(len(verts)) if with_map else None
    import fast_simplification

    if not with_map:
        points, tris = fast_simplification.simplify(verts, faces, target_reduction=ratio, agg=agg)
        return np.asarray(points, dtype=np.float64), np.asarray(tris, dtype=np.int64), None
    _, _, collapses = fast_simplification.simplify(verts, faces, target_reduction=ratio, agg=agg,
                                                   return_collapses=True)
    points, tris, mapping = fast_simplification.replay_simplification(verts, faces, collapses)
    return (np.asarray(points, dtype=np.float64), np.asarray(tris, dtype=np.int64),
            np.asarray(mapping, dtype=np.int64))


SCHEMES = ("midpoint", "loop")


class Subdivision(Attack):
    r"""One or more subdivision iterations (the benchmark: Loop and midpoint, one iteration).

    ``"midpoint"`` splits every triangle into four at its edge midpoints
    (``trimesh.remesh.subdivide``: the original vertices come first and keep their positions);
    ``"loop"`` is Loop subdivision (``trimesh.remesh.subdivide_loop``, which also moves the original
    vertices). The strength is the integer number of iterations; ``0`` is the identity. Each
    iteration multiplies the face count by four. Not differentiable.

    Args:
        scheme (str): ``"midpoint"`` or ``"loop"``. (default: ``"midpoint"``)
        iterations (int or tuple[int, int]): iterations, or their range. (default: ``1``)
    """

    differentiable = False
    changes_topology = True
    strength_name = "iterations"

    def __init__(self, scheme: str = "midpoint", iterations: Union[int, tuple[int, int]] = 1):
        rng = (iterations, iterations) if isinstance(iterations, (int, float)) else tuple(iterations)
        super().__init__(rng)
        if scheme not in SCHEMES:
            raise ValueError(f"Subdivision: scheme must be one of {SCHEMES}, got {scheme!r}")
        lo, hi = self.range
        if lo != round(lo) or hi != round(hi) or lo < 0:
            raise ValueError(f"Subdivision: iterations must be integers >= 0, got {self.range}")
        self.scheme = scheme

    def sample_strength(self, num_graphs: int, generator: Optional[torch.Generator] = None) -> Tensor:
        return sample_integers(self.range, num_graphs, generator)

    def _subdivide(self, verts: np.ndarray, faces: np.ndarray, iterations: float) -> MeshArrays:
        from trimesh import remesh

        for _ in range(int(round(iterations))):
            if len(faces) == 0:
                break
            if self.scheme == "midpoint":
                verts, faces = remesh.subdivide(verts, faces)
            else:
                verts, faces = remesh.subdivide_loop(verts, faces, iterations=1)
        return np.asarray(verts), np.asarray(faces, dtype=np.int64)

    def apply(self, mesh, strength, batch, num_graphs, generator):
        check_integer_strength(self.name, strength)
        if bool((strength < 0).any()):
            raise ValueError(f"Subdivision: iterations must be >= 0, got {float(strength.min())}")
        return map_meshes(mesh, self._subdivide, strength)

    def extra_repr(self) -> str:
        lo, hi = int(self.range[0]), int(self.range[1])
        its = str(lo) if lo == hi else f"({lo}, {hi})"
        return f"scheme={self.scheme!r}, iterations={its}"


__all__ = ["Simplification", "Subdivision", "map_meshes", "merge_meshes", "split_meshes"]
