"""Preparing a mesh for the channels: checked arrays, the unit-cube frame, seams merged, the proxy.

Every channel reads and writes the same :class:`PreparedMesh`: the input's vertices merged along UV
seams (:func:`lit_meshwm.geometry.mesh.merge_seams`), degenerate faces dropped, and for meshes above
the proxy threshold the connectivity-only proxy the network runs on. :class:`Stages` times the stages
(and shows a progress bar on long work).
"""
from __future__ import annotations

import logging
import math
import sys
import time
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from lit_meshwm.errors import MeshInputError
from lit_meshwm.geometry.coarsen import cluster_mean, coarsen_mesh
from lit_meshwm.geometry.mesh import compact, count_problems, drop_degenerate, merge_seams
from lit_meshwm.watermark.settings import FrameSettings, ProxySettings

logger = logging.getLogger(__name__)

__all__ = ["PreparedMesh", "Stages", "check_arrays", "prepare_mesh", "unit_frame", "with_proxy"]

PROGRESS_THRESHOLD = 200_000  # a progress bar by default from this many vertices
FEW_VERTICES = 100  # embed warns below this many merged vertices: 64 bits need more (an 8-vertex box reads none)


@dataclass
class PreparedMesh:
    """The mesh the network sees, and how to carry its displacement back to the full mesh.

    ``pos`` is in the full mesh's unit-cube frame (``(x - center) / scale``). ``mode == "direct"``:
    full vertex ``i`` is network vertex ``inverse[i]`` (-1: referenced by no face). ``"proxy"``:
    ``pos`` is the coarsened proxy; the field is interpolated at ``points`` (the merged vertices, faces
    ``point_faces``) and ``inverse`` maps full vertices to ``points``; ``clustered``: above
    ``ProxySettings.cluster_threshold`` vertices (no curvature repair, shared neighbour look-ups). On the proxy path
    ``pos``, ``faces`` and ``labels`` are ``None`` until the proxy is built (extraction builds it only
    when the network reads).
    """

    pos: Optional[np.ndarray]
    faces: Optional[np.ndarray]
    center: np.ndarray
    scale: float
    mode: str
    inverse: Optional[np.ndarray] = None
    points: Optional[np.ndarray] = None
    clustered: bool = False
    referenced: Optional[np.ndarray] = None
    point_faces: Optional[np.ndarray] = None
    rep: Optional[np.ndarray] = None
    labels: Optional[np.ndarray] = None
    look_ups: Optional[tuple] = None  # (anchors, anchor_of) of the clustered transfer, made once


    @property
    def merged_faces(self) -> np.ndarray:
        """Faces ``(F, 3)`` of the merged vertices (``vertices[mesh.rep]``)."""
        faces = self.faces if self.mode == "direct" else self.point_faces
        assert faces is not None  # prepare_mesh sets the merged faces of either mode
        return faces

    @property
    def num_merged(self) -> int:
        merged = self.pos if self.mode == "direct" else self.points
        assert merged is not None  # prepare_mesh sets the merged vertices of either mode
        return len(merged)

    def on_network(self, field: np.ndarray) -> np.ndarray:
        """A field on the merged vertices ``(P, ...)`` on the network mesh: itself when direct, else the
        mean over each proxy cluster (the proxy must be built)."""
        if self.mode == "direct":
            return field
        assert self.labels is not None  # the proxy is built
        return cluster_mean(field, self.labels)

    def to_full(self, field: np.ndarray) -> np.ndarray:
        """A field on the merged vertices ``(P, 3)`` at every input vertex ``(V, 3)`` (0 where in no face)."""
        assert self.inverse is not None and self.referenced is not None  # set by prepare_mesh
        full = np.where((self.inverse >= 0)[:, None], field[np.maximum(self.inverse, 0)], 0.0)  # (V, 3)
        full[~self.referenced] = 0.0
        return full

    def place(self, out: np.ndarray, merged: np.ndarray) -> None:
        """Write merged-vertex positions ``(P, 3)`` into ``out (V, 3)`` (in place): every seam copy of a
        vertex gets its one position; vertices in no face keep theirs."""
        assert self.inverse is not None  # set by prepare_mesh
        inside = self.inverse >= 0
        out[inside] = merged[self.inverse[inside]]


class Stages:
    """A tqdm bar over named stages on stderr (only for long work), and stage timings."""

    def __init__(self, total: int, enabled: bool, desc: str):
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()
        self._bar = None
        if enabled:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False,
                             bar_format="{desc}: {n_fmt}/{total_fmt} {postfix} [{elapsed}]")

    def step(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = self.timings.get(name, 0.0) + now - self._t  # a repeated stage adds up
        self._t = now
        if self._bar is not None and self._bar.n < self._bar.total:
            self._bar.set_postfix_str(name, refresh=False)
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def stages_for(num_vertices: int, progress: Optional[bool], total: int, desc: str) -> Stages:
    enabled = progress if progress is not None else num_vertices >= PROGRESS_THRESHOLD
    return Stages(total, bool(enabled), desc)


def check_arrays(vertices: Any, faces: Any, what: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (V, 3) float64, faces (F, 3) int64)``, or one :class:`MeshInputError` line."""
    try:
        v = np.asarray(vertices, dtype=np.float64)
        f = np.asarray(faces)
    except (TypeError, ValueError):
        raise MeshInputError(f"{what}: vertices and faces must be numeric arrays") from None
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshInputError(f"{what}: vertices must have shape (V, 3), got {v.shape}")
    if f.size == 0:
        raise MeshInputError(f"{what}: no faces (a point cloud cannot be watermarked as a mesh)")
    if f.ndim != 2 or f.shape[1] != 3:
        raise MeshInputError(f"{what}: faces must be triangles of shape (F, 3), got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        if not np.all(np.mod(f, 1) == 0):
            raise MeshInputError(f"{what}: faces must be integer vertex indices")
    f = f.astype(np.int64)
    if len(v) < 4:
        raise MeshInputError(f"{what}: only {len(v)} vertices (need at least 4)")
    if not np.isfinite(v).all():
        raise MeshInputError(f"{what}: NaN or infinite vertex coordinates")
    if f.min() < 0 or f.max() >= len(v):
        raise MeshInputError(f"{what}: face indices out of range 0..{len(v) - 1}")
    return v, f


def unit_frame(vertices: np.ndarray, referenced: np.ndarray, frame: FrameSettings) -> tuple[np.ndarray, float]:
    """``(center, scale)``: the networks see ``(vertices - center) / scale``."""
    used = vertices[referenced]
    if frame.normalization == "none":
        return np.zeros(3), 1.0
    if frame.normalization == "moments":
        center = used.mean(0)
        scale = float(np.sqrt(((used - center) ** 2).sum(1).mean())) / frame.moments_radius
    else:
        lo, hi = used.min(0), used.max(0)
        center, scale = (lo + hi) / 2, float((hi - lo).max())
    if not scale > 0 or not math.isfinite(scale):
        raise MeshInputError("mesh: all vertices coincide (zero-size bounding box)")
    return center, scale


def prepare_mesh(vertices: np.ndarray, faces: np.ndarray, frame: FrameSettings, proxy: ProxySettings,
                 stages: Stages, warn: bool = True, build_proxy: bool = True, doing: str = "watermarking",
                 notes: Optional[list] = None, inspect: bool = True) -> PreparedMesh:
    """What the channels read of a mesh (see :class:`PreparedMesh`). ``build_proxy=False``: above the
    proxy threshold, leave ``pos`` / ``faces`` / ``labels`` unset until :func:`with_proxy` (the other
    channels read the merged mesh only). Mesh problems are logged (or appended to ``notes``);
    ``inspect=False`` (reading) leaves out the zero-area faces and non-manifold edges, which cost a
    sort of every edge (0.1 s at 100k vertices) and matter to an embedding only."""
    referenced = np.zeros(len(vertices), dtype=bool)
    referenced[faces.ravel()] = True
    center, scale = unit_frame(vertices, referenced, frame)
    x = (vertices - center) / scale  # (V, 3) unit cube
    merged, inverse = merge_seams(x, faces)
    mfaces = inverse[faces]
    good = drop_degenerate(mfaces)
    if len(good) == 0:
        raise MeshInputError("mesh: every face is degenerate (repeated vertices)")
    clustered = len(merged) > proxy.cluster_threshold
    zero_area, non_manifold = count_problems(merged, good) if inspect and not clustered else (0, 0)
    num_bad = len(mfaces) - len(good) + zero_area
    if warn and (num_bad or non_manifold):
        note = (f"mesh has {num_bad} degenerate faces and {non_manifold} non-manifold edges: {doing} anyway "
                "(degenerate faces are ignored; robustness may suffer)")
        if notes is None:
            logger.warning(note)
        else:
            notes.append(note)
    pos, mfaces, new_id = compact(merged, good)
    if len(pos) < 4:
        raise MeshInputError(f"mesh: only {len(pos)} distinct vertices in faces (need at least 4)")
    first = np.full(len(merged), np.iinfo(np.int64).max)
    np.minimum.at(first, inverse, np.arange(len(inverse)))  # each merged vertex's index in the input
    inverse = new_id[inverse]  # full vertex -> compacted merged vertex (-1: in no face)
    stages.step("merge")
    rep = first[new_id >= 0]  # a full vertex of each network (merged) vertex
    if len(pos) <= proxy.threshold:
        return PreparedMesh(pos, mfaces, center, scale, "direct", inverse=inverse, referenced=referenced, rep=rep)
    mesh = PreparedMesh(None, None, center, scale, "proxy", inverse=inverse, points=pos, referenced=referenced,
                        point_faces=mfaces, clustered=clustered, rep=rep)
    return with_proxy(mesh, proxy, stages) if build_proxy else mesh


def with_proxy(mesh: PreparedMesh, proxy: ProxySettings, stages: Stages) -> PreparedMesh:
    """``mesh`` with its proxy built (:func:`lit_meshwm.geometry.coarsen.coarsen_mesh`), when it has none yet."""
    if mesh.mode == "proxy" and mesh.pos is None:
        assert mesh.points is not None and mesh.point_faces is not None  # the proxy path's merged mesh
        mesh.pos, mesh.faces, mesh.labels = coarsen_mesh(mesh.points, mesh.point_faces, proxy.vertices,
                                                          order=mesh.rep)
        stages.step("proxy")
    return mesh
