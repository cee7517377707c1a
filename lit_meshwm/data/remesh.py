"""Independent remeshing of every shape to a fixed vertex count (the paper's remeshed variants).

The paper remeshes every Hand and Asiadragon shape "independently to 1024 vertices by the
Trimesh library", which turns the template sets into non-template sets: each shape has its own
connectivity. Here, per shape:

1. **Refine.** Midpoint subdivision (each triangle into 4, the trimesh ``subdivide`` scheme;
   the geometry is unchanged) until the mesh has at least twice the target vertex count. For a
   template set the subdivided topology is computed once and shared.
2. **Decimate.** Quadric edge-collapse decimation (``fast_simplification``, the backend of
   trimesh's ``simplify_quadric_decimation``) down to exactly ``target`` vertices. Each edge
   collapse removes one vertex, but the decimator stops on a *face* count, and how many faces
   a collapse removes depends on the boundary, so a face target alone misses the vertex count
   on open meshes such as the Hand. So the decimation is run once past the target with its
   collapse history recorded, the history is replayed up to the collapse that leaves
   ``target`` vertices to read the face count at that moment, and the decimation is run again
   to exactly that face count (it is deterministic, so it stops at the same collapse), which
   gives ``target`` vertices with the decimator's optimal vertex positions. A closed surface
   needs one pass: its face count fixes its vertex count (``F = 2 (V - chi)``). (A decimation call
   can stall early on flat regions; it is then restarted on its own output first.) A result
   with two triangles folded onto the same three vertices (about 1 shape in 300) is redone with
   another decimation aggressiveness.

The collapse order depends on the shape's geometry, so two poses of one template get different
connectivities. Tet meshes are remeshed through their boundary surface
(:func:`lit_meshwm.data.tet.boundary_faces`).
"""
from __future__ import annotations

import dataclasses
import logging
import time
from typing import Any, Optional

import numpy as np

from lit_meshwm.errors import DataError
from lit_meshwm.geometry.mesh import compact, compact_faces, drop_degenerate

log = logging.getLogger(__name__)

VERSION = 2  # bump when the remeshing changes (invalidates caches)
_MAX_STAGES = 8  # fresh decimation calls when one stalls before the target
AGGRESSIVENESS = (7.0, 6.0, 5.0, 8.0, 9.0)  # decimation retried with these until the surface is clean


@dataclasses.dataclass(frozen=True, eq=False)
class Subdivision:
    """A midpoint subdivision of a fixed topology, reusable for every frame of a template set.

    Attributes:
        faces: ``(4^k F, 3)`` int64 faces of the subdivided mesh (``k`` levels).
        weights: ``(V', V)`` scipy sparse matrix: subdivided positions = ``weights @ positions``
            (original vertices first, then edge midpoints, level by level).
    """

    faces: np.ndarray
    weights: Any  # scipy.sparse matrix

    @property
    def num_vertices(self) -> int:
        return int(self.weights.shape[0])

    def apply(self, vertices: np.ndarray) -> np.ndarray:
        """``(V, 3)`` positions -> ``(V', 3)`` positions of the subdivided mesh."""
        return np.asarray(self.weights @ vertices)


def _midpoint_subdivide(num_vertices: int, faces: np.ndarray):
    """One level: new faces ``(4F, 3)`` and the ``(V + E, V)`` sparse averaging matrix."""
    import scipy.sparse as sp

    e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)  # (3F, 2)
    edges, inverse = np.unique(e, axis=0, return_inverse=True)
    mid = num_vertices + inverse.reshape(-1, 3)  # (F, 3) midpoints of edges (ab, bc, ca)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    new_faces = np.concatenate([
        np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1), np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1),
    ])
    n_e = len(edges)
    rows = np.concatenate([np.arange(num_vertices), np.repeat(num_vertices + np.arange(n_e), 2)])
    cols = np.concatenate([np.arange(num_vertices), edges.reshape(-1)])
    vals = np.concatenate([np.ones(num_vertices), np.full(2 * n_e, 0.5)])
    weights = sp.csr_matrix((vals, (rows, cols)), shape=(num_vertices + n_e, num_vertices))
    return new_faces, weights


def subdivision(num_vertices: int, faces: np.ndarray, min_vertices: int, max_levels: int = 4) -> Subdivision:
    """Midpoint-subdivide a topology until it has at least ``min_vertices`` vertices (at most ``max_levels``)."""
    import scipy.sparse as sp

    faces = np.asarray(faces, dtype=np.int64)
    weights = sp.identity(num_vertices, format="csr")
    n = num_vertices
    for _ in range(max_levels):
        if n >= min_vertices:
            break
        faces, w = _midpoint_subdivide(n, faces)
        weights = (w @ weights).tocsr()
        n = w.shape[0]
    return Subdivision(faces, weights)


def _edge_keys(faces: np.ndarray, num_vertices: int) -> np.ndarray:
    """``(3F,)`` int64 keys ``min * V + max`` of every triangle side (1-D keys: fast ``np.unique``)."""
    a = faces[:, [0, 1, 2]].reshape(-1).astype(np.int64)
    b = faces[:, [1, 2, 0]].reshape(-1).astype(np.int64)
    return np.minimum(a, b) * num_vertices + np.maximum(a, b)


def _replay_face_count(num_vertices: int, faces: np.ndarray, collapses: np.ndarray) -> int:
    """Number of non-degenerate faces left after applying ``collapses`` ``(k, 2)`` (``i1`` merged into ``i0``)."""
    parent = np.arange(num_vertices)
    for i0, i1 in collapses[::-1]:  # in reverse, parent[i0] is already final when i1 joins it
        parent[i1] = parent[i0]
    return len(drop_degenerate(parent[faces]))


def decimate_to_vertices(vertices: np.ndarray, faces: np.ndarray, target: int,
                         agg: float = 7.0) -> tuple[np.ndarray, np.ndarray]:
    """Quadric decimation of ``(V, 3)`` / ``(F, 3)`` to exactly ``target`` vertices where possible.

    See the module docstring (two passes; a closed surface, whose face count fixes its vertex
    count through its Euler characteristic, usually needs one). A decimation call can stall early on flat regions; it
    is then restarted on its own output (up to 8 times) before the two passes. If the second
    pass does not land on ``target`` (a collapse that removes no face can make face counts tie),
    face targets next to it are tried and the closest vertex count is kept.

    Args:
        agg: the decimator's aggressiveness (``fast_simplification.simplify``'s ``agg``).

    Returns:
        ``(target, 3)`` float64 vertices and ``(F', 3)`` int64 faces.
    """
    import fast_simplification

    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    if len(vertices) <= target:
        raise ValueError(f"decimation needs more than {target} vertices, got {len(vertices)}")
    edge_counts = np.unique(_edge_keys(faces, len(vertices)), return_counts=True)[1]
    if (edge_counts == 2).all():  # closed manifold: F = 2 (V - chi), one pass gives the vertex count
        chi = len(vertices) - len(edge_counts) + len(faces)
        v, f = fast_simplification.simplify(vertices, faces, target_count=2 * (target - chi), agg=agg)
        v, f = compact_faces(v, np.asarray(f, dtype=np.int64))
        if len(v) == target:
            return v, f
    for _ in range(_MAX_STAGES):
        need = len(vertices) - target
        # pass 1: decimate well past the target (about 2 faces per removed vertex), recording collapses
        out_v, out_f, collapses = fast_simplification.simplify(
            vertices, faces, target_count=max(4, len(faces) - 2 * need - 64), agg=agg, return_collapses=True
        )
        if len(collapses) >= need:
            break
        # one call can stall on flat regions; a fresh call on its output goes on
        vertices, faces = compact_faces(np.asarray(out_v, dtype=np.float64), np.asarray(out_f, dtype=np.int64))
        if len(vertices) <= target:
            return vertices, faces
    else:
        raise DataError(f"decimation stalled at {len(vertices)} vertices, above the target {target}")
    face_target = _replay_face_count(len(vertices), faces, collapses[:need])
    best = None
    for delta in (0, 1, -1, 2, -2):
        v, f = fast_simplification.simplify(vertices, faces, target_count=face_target + delta, agg=agg)
        v, f = compact_faces(v, np.asarray(f, dtype=np.int64))
        if best is None or abs(len(v) - target) < abs(len(best[0]) - target):
            best = (v, f)
        if len(v) == target:
            break
    assert best is not None  # the loop above runs
    return best


def surface_defects(faces: np.ndarray) -> int:
    """Duplicated triangles (same three vertices) plus edges shared by more than two triangles."""
    n = int(faces.max()) + 1 if faces.size else 1
    tri = np.sort(faces, axis=1).astype(np.int64)
    duplicates = len(tri) - len(np.unique((tri[:, 0] * n + tri[:, 1]) * n + tri[:, 2]))
    over = int((np.unique(_edge_keys(faces, n), return_counts=True)[1] > 2).sum())
    return duplicates + over


def remesh_to_vertices(vertices: np.ndarray, faces: np.ndarray, target: int = 1024,
                       subdiv: Optional[Subdivision] = None) -> tuple[np.ndarray, np.ndarray]:
    """Remesh one triangle mesh to ``target`` vertices: subdivide (geometry kept), then decimate.

    Quadric decimation occasionally folds two triangles onto the same three vertices (about 1 in
    300 shapes here); such a result is redone with another decimation aggressiveness (``agg`` 6,
    5, 8, 9 after the default 7) and the first result without :func:`surface_defects` is kept.

    Args:
        vertices: ``(V, 3)`` positions.
        faces: ``(F, 3)`` triangles.
        target: vertex count of the result.
        subdiv: a precomputed :func:`subdivision` of this topology (template sets), else computed.

    Returns:
        ``(target, 3)`` float64 vertices (or the nearest count reached, see
        :func:`decimate_to_vertices`) and ``(F', 3)`` int64 faces.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    subdiv = subdiv or subdivision(len(vertices), faces, min_vertices=2 * target)
    fine = subdiv.apply(vertices)
    best, best_score = None, None
    for agg in AGGRESSIVENESS:
        v, f = decimate_to_vertices(fine, subdiv.faces, target, agg=agg)
        score = (surface_defects(f), abs(len(v) - target))
        if best_score is None or score < best_score:  # best and best_score are set together
            best, best_score = (v, f), score
        if score == (0, 0):
            break
    assert best is not None  # AGGRESSIVENESS is not empty
    return best


def remesh_frames(frames: np.ndarray, faces: np.ndarray, target: int = 1024, log_every: int = 500,
                  label: str = "remesh") -> list[tuple[np.ndarray, np.ndarray]]:
    """Remesh every frame ``(T, V, 3)`` of one topology ``(F, 3)`` independently, with a progress log.

    Only the vertices that ``faces`` uses are kept (for a tet mesh pass its boundary faces).

    Returns:
        ``T`` pairs ``(vertices (V_i, 3) float64, faces (F_i, 3) int64)``.
    """
    _, faces, new_id = compact(frames[0], np.asarray(faces, dtype=np.int64))
    used = np.flatnonzero(new_id >= 0)
    subdiv = subdivision(len(used), faces, min_vertices=2 * target)
    out = []
    t0 = time.perf_counter()
    for i in range(len(frames)):
        out.append(remesh_to_vertices(frames[i][used], faces, target, subdiv))
        if log_every and (i + 1) % log_every == 0 and i + 1 < len(frames):
            rate = (i + 1) / (time.perf_counter() - t0)
            log.info("%s: %d / %d shapes (%.0f / s, %.0f s left)", label, i + 1, len(frames), rate,
                     (len(frames) - i - 1) / rate)
    counts = np.array([len(v) for v, _ in out]) if out else np.zeros(0, dtype=int)
    if len(counts):
        defective = sum(surface_defects(f) > 0 for _, f in out)
        log.info("%s: %d shapes in %.1f s, vertices %d..%d (target %d), %d with duplicated or non-manifold "
                 "triangles", label, len(out), time.perf_counter() - t0, counts.min(), counts.max(), target, defective)
    return out


__all__ = ["Subdivision", "VERSION", "decimate_to_vertices", "remesh_frames", "remesh_to_vertices", "subdivision",
           "surface_defects"]
