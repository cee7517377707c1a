"""In-memory mesh datasets returning PyG ``Data``, and the cache of processed datasets.

Template sets (every mesh shares one topology, e.g. Hand, Asiadragon) store the frames as one
``(T, V, 3)`` tensor and the faces/edges once (:class:`TemplateMeshDataset`); non-template sets store a
list of meshes (:class:`MeshListDataset`) or, for thousands of them, one packed tensor per attribute
(:class:`PackedMeshDataset`, built by :func:`pack_meshes`). :func:`cached` loads or builds a processed
dataset under a :func:`cache_key` of everything that determines it.
"""
from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np
import torch
from torch import Tensor
from torch.utils.data import Dataset
from torch_geometric.data import Data

from lit_meshwm.geometry import edges_from_faces

log = logging.getLogger(__name__)


def normalize_frames(frames: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Normalise every frame ``(T, V, 3)`` to the unit cube; returns frames, centres ``(T, 3)``, scales ``(T,)``."""
    lo, hi = frames.min(1).values, frames.max(1).values  # (T, 3)
    center = (lo + hi) / 2
    scale = (hi - lo).max(-1).values.clamp(min=1e-12)  # (T,)
    return (frames - center[:, None]) / scale[:, None, None], center, scale


class TemplateMeshDataset(Dataset):
    """Meshes sharing one topology.

    Args:
        frames: ``(T, V, 3)`` vertex positions (normalised to the unit cube unless ``normalize``).
        face: ``(3, F)`` long faces shared by all frames.
        edge_index: ``(2, E)`` shared edges (default: from ``face``; tet meshes pass their tet edges).
        normalize: normalise each frame to the unit cube here.
        names: optional per-frame names.
    """

    def __init__(
        self,
        frames: Tensor,
        face: Tensor,
        edge_index: Optional[Tensor] = None,
        normalize: bool = True,
        names: Optional[Sequence[str]] = None,
        center: Optional[Tensor] = None,
        scale: Optional[Tensor] = None,
    ):
        frames = torch.as_tensor(frames, dtype=torch.float32)
        if frames.dim() != 3 or frames.size(-1) != 3:
            raise ValueError(f"frames must have shape (T, V, 3), got {tuple(frames.shape)}")
        if normalize:
            frames, center, scale = normalize_frames(frames)
        self.frames = frames
        self.center = center if center is not None else torch.zeros(frames.size(0), 3)
        self.scale = scale if scale is not None else torch.ones(frames.size(0))
        self.face = face.long()
        self.edge_index = edge_index if edge_index is not None else edges_from_faces(self.face, frames.size(1))
        self.names = list(names) if names is not None else None

    @property
    def template(self) -> bool:
        return True

    def __len__(self) -> int:
        return self.frames.size(0)

    def __getitem__(self, i: int) -> Data:
        return Data(
            pos=self.frames[i],
            face=self.face,
            edge_index=self.edge_index,
            center=self.center[i : i + 1],
            scale=self.scale[i : i + 1],
        )

    def subset(self, index: Tensor) -> "TemplateMeshDataset":
        names = [self.names[int(i)] for i in index] if self.names else None
        return TemplateMeshDataset(
            self.frames[index], self.face, self.edge_index, normalize=False, names=names,
            center=self.center[index], scale=self.scale[index],
        )


class MeshListDataset(Dataset):
    """Meshes with their own topologies (non-template sets such as the remeshed variants)."""

    def __init__(self, meshes: Sequence[Data], names: Optional[Sequence[str]] = None):
        self._meshes = list(meshes)
        self._names = list(names) if names is not None else None

    @property
    def meshes(self) -> list:
        return self._meshes

    @property
    def names(self) -> Optional[list]:
        return self._names

    @property
    def template(self) -> bool:
        return False

    def __len__(self) -> int:
        return len(self._meshes)

    def __getitem__(self, i: int) -> Data:
        return self._meshes[i]

    def subset(self, index) -> "MeshListDataset":
        idx = [int(i) for i in index]
        return MeshListDataset([self.meshes[i] for i in idx], [self.names[i] for i in idx] if self.names else None)


def _both_directions(upper: np.ndarray, num_nodes: int) -> torch.Tensor:
    """``(2, E/2)`` edges with row < col -> ``(2, E)`` long, both directions, sorted by (row, col) (as
    :func:`lit_meshwm.geometry.edges_from_faces` returns them). Numpy: per-item torch ops are slow
    when the CPU is busy."""
    row = np.concatenate([upper[0], upper[1]]).astype(np.int64)
    col = np.concatenate([upper[1], upper[0]]).astype(np.int64)
    key = np.sort(row * num_nodes + col)
    return torch.from_numpy(np.stack([key // num_nodes, key % num_nodes]))


class PackedMeshDataset(MeshListDataset):
    """Meshes with their own topologies, stored packed (one tensor per attribute) for fast caching.

    Vertex positions are float32, faces and one direction of the edges int16 (the remeshed sets
    have 1024 vertices per mesh): 8103 remeshed dragons take about 300 MB instead of 1.2 GB with
    int64. ``__getitem__`` returns a ``Data(pos, face, edge_index, center, scale)`` with long indices
    and edges in both directions, sorted by row (what the network and
    :func:`lit_meshwm.geometry.mean_adjacency` expect).

    Args:
        packed: ``{"pos" (ΣV, 3), "face" (3, ΣF), "edge" (2, ΣE/2), "num_nodes" (M,), "num_faces" (M,),
            "num_edges" (M,), "center" (M, 3), "scale" (M,)}``.
        index: which of the M meshes this dataset holds (default: all).
        names: optional names of the M meshes.
    """

    def __init__(self, packed: dict, index: Optional[torch.Tensor] = None, names: Optional[list] = None):
        self.packed = packed
        self.numpy = {k: packed[k].numpy() for k in ("pos", "face", "edge", "center", "scale")}  # shared memory
        m = len(packed["num_nodes"])
        self.index = torch.arange(m) if index is None else torch.as_tensor(index, dtype=torch.long)
        self.all_names = names
        self._node_ptr, self._face_ptr, self._edge_ptr = (
            np.concatenate([[0], np.cumsum(packed[k].numpy().astype(np.int64))])
            for k in ("num_nodes", "num_faces", "num_edges")
        )

    @property
    def names(self) -> Optional[list]:
        return [self.all_names[int(i)] for i in self.index] if self.all_names else None

    @property
    def meshes(self) -> list:
        return [self[i] for i in range(len(self))]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int) -> Data:
        j = int(self.index[i])
        n0, n1 = int(self._node_ptr[j]), int(self._node_ptr[j + 1])
        f0, f1 = int(self._face_ptr[j]), int(self._face_ptr[j + 1])
        e0, e1 = int(self._edge_ptr[j]), int(self._edge_ptr[j + 1])
        p = self.numpy
        return Data(
            pos=torch.from_numpy(p["pos"][n0:n1]),
            face=torch.from_numpy(p["face"][:, f0:f1].astype(np.int64)),
            edge_index=_both_directions(p["edge"][:, e0:e1], n1 - n0),
            center=torch.from_numpy(p["center"][j : j + 1]),
            scale=torch.from_numpy(p["scale"][j : j + 1]),
        )

    def subset(self, index) -> "PackedMeshDataset":
        return PackedMeshDataset(self.packed, self.index[torch.as_tensor(index, dtype=torch.long)], self.all_names)


def upper_edges(faces: np.ndarray) -> np.ndarray:
    """Distinct undirected edges of ``(F, 3)`` triangles as ``(2, E/2)`` pairs with row < col, sorted
    (numpy; one direction of :func:`lit_meshwm.geometry.edges_from_faces`)."""
    e = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    e = e[e[:, 0] != e[:, 1]]
    n = int(faces.max()) + 1 if faces.size else 1
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.stack([key // n, key % n])


def pack_meshes(meshes: list[tuple[np.ndarray, np.ndarray]]) -> dict:
    """Normalise ``(vertices (V, 3), faces (F, 3))`` pairs to the unit cube and pack them with their
    edges for :class:`PackedMeshDataset` (indices must fit int16: fewer than 32768 vertices).

    Numpy throughout: thousands of small torch ops are slow on a busy CPU.
    """
    pos, face, edge, nn, nf, ne, center, scale = [], [], [], [], [], [], [], []
    for v, f in meshes:
        if len(v) >= 2**15:
            raise ValueError(f"pack_meshes stores int16 indices: a mesh has {len(v)} vertices")
        lo, hi = v.min(0), v.max(0)
        c, sc = (lo + hi) / 2, max(float((hi - lo).max()), 1e-12)  # as lit_meshwm.geometry.normalize_unit_cube
        upper = upper_edges(f)
        pos.append(((v - c) / sc).astype(np.float32))
        face.append(f.T.astype(np.int16))
        edge.append(upper.astype(np.int16))
        nn.append(len(v))
        nf.append(len(f))
        ne.append(upper.shape[1])
        center.append(c)
        scale.append(sc)
    return {
        "pos": torch.from_numpy(np.concatenate(pos)), "face": torch.from_numpy(np.concatenate(face, 1)),
        "edge": torch.from_numpy(np.concatenate(edge, 1)),
        "num_nodes": torch.tensor(nn, dtype=torch.int32), "num_faces": torch.tensor(nf, dtype=torch.int32),
        "num_edges": torch.tensor(ne, dtype=torch.int32),
        "center": torch.from_numpy(np.asarray(center, dtype=np.float32)),
        "scale": torch.tensor(scale, dtype=torch.float32),
    }


def cache_key(params: dict) -> str:
    """A short stable hash of the parameters that determine a processed dataset."""
    return hashlib.sha256(json.dumps(params, sort_keys=True, default=str).encode()).hexdigest()[:12]


def cached(path: Path, build: Callable[[], dict]) -> dict:
    """Load ``path`` (a ``torch.save`` dict of tensors) or build, save atomically and return it."""
    if path.is_file():
        try:
            return torch.load(path, weights_only=True)
        except Exception as exc:  # a corrupt cache is rebuilt, not fatal
            log.warning("%s: unreadable cache (%s), rebuilding", path, exc)
    obj = build()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)
    return obj
