"""In-memory mesh datasets returning PyG ``Data``.

Template sets (every mesh shares one topology, e.g. Hand, Asiadragon) store the frames as one
``(T, V, 3)`` tensor and the faces/edges once; non-template sets store a list of meshes.
"""
from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path
from typing import Callable, Optional, Sequence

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
        self.meshes = list(meshes)
        self.names = list(names) if names is not None else None

    @property
    def template(self) -> bool:
        return False

    def __len__(self) -> int:
        return len(self.meshes)

    def __getitem__(self, i: int) -> Data:
        return self.meshes[i]

    def subset(self, index) -> "MeshListDataset":
        idx = [int(i) for i in index]
        return MeshListDataset([self.meshes[i] for i in idx], [self.names[i] for i in idx] if self.names else None)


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
