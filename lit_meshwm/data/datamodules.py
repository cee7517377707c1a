"""Lightning DataModules for the Hand set, procedural debug meshes, and their stand-ins."""
from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Literal, Optional

import lightning.pytorch as pl
import numpy as np
import torch
from torch_geometric.loader import DataLoader

from lit_meshwm.data.datasets import MeshListDataset, TemplateMeshDataset, cache_key, cached
from lit_meshwm.errors import DataError
from lit_meshwm.data.readers import list_mesh_files, read_template_folder

log = logging.getLogger(__name__)


def default_data_dir() -> Path:
    """Where processed datasets are cached: ``$LIT_MESHWM_DATA`` or ``./data``."""
    return Path(os.environ.get("LIT_MESHWM_DATA", "data"))


class MeshDataModule(pl.LightningDataModule):
    """Base DataModule: subclasses implement :meth:`build_splits`; batches are PyG ``Batch`` objects.

    Under DDP, Lightning wraps the training loader in a ``DistributedSampler`` (``batch_size`` is then
    per device).

    Args:
        batch_size (int): meshes per batch (per device).
        num_workers (int): DataLoader workers.
        seed (int): seed of the split / the procedural data.
    """

    name: str = "meshes"

    def __init__(self, batch_size: int = 32, num_workers: int = 0, seed: int = 0):
        super().__init__()
        self.batch_size, self.num_workers, self.seed = batch_size, num_workers, seed
        self.data_source: str = "unknown"  # "real" or "stand-in", set by build_splits
        self.splits: Optional[dict] = None

    def build_splits(self) -> dict:
        """Return ``{"train": Dataset, "val": Dataset, "test": Dataset}``."""
        raise NotImplementedError

    def setup(self, stage: Optional[str] = None) -> None:
        if self.splits is None:
            self.splits = self.build_splits()
            sizes = ", ".join(f"{k} {len(v)}" for k, v in self.splits.items())
            log.info("%s (%s): %s meshes", self.name, self.data_source, sizes)

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        self.setup()
        return DataLoader(
            self.splits[split], batch_size=self.batch_size, shuffle=shuffle, num_workers=self.num_workers,
            persistent_workers=self.num_workers > 0, drop_last=shuffle and len(self.splits[split]) > self.batch_size,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", shuffle=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", shuffle=False)


class SyntheticMeshDataModule(MeshDataModule):
    """Smooth random deformations of a procedural shape: the debug data (trains in seconds).

    Args:
        shape (str): ``"icosphere"`` or ``"torus"``.
        subdivisions (int): icosphere subdivisions (2 -> 162 vertices).
        num_train, num_val, num_test (int): split sizes.
    """

    name = "synthetic"

    def __init__(
        self,
        shape: Literal["icosphere", "torus"] = "icosphere",
        subdivisions: int = 2,
        num_train: int = 64,
        num_val: int = 16,
        num_test: int = 16,
        batch_size: int = 8,
        num_workers: int = 0,
        seed: int = 0,
    ):
        super().__init__(batch_size, num_workers, seed)
        self.shape, self.subdivisions = shape, subdivisions
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test

    def build_splits(self) -> dict:
        from lit_meshwm.data import synthetic

        verts, faces = synthetic.icosphere(self.subdivisions) if self.shape == "icosphere" else synthetic.torus()
        n = self.num_train + self.num_val + self.num_test
        frames = torch.from_numpy(synthetic.smooth_deformations(verts, n, seed=self.seed))
        data = TemplateMeshDataset(frames, torch.from_numpy(faces).t())
        self.data_source = "stand-in"
        idx = torch.arange(n)
        a, b = self.num_train, self.num_train + self.num_val
        return {"train": data.subset(idx[:a]), "val": data.subset(idx[a:b]), "test": data.subset(idx[b:])}


class HandDataModule(MeshDataModule):
    """The Hand dataset (MANO topology: 778 vertices, 1538 faces), real or stand-in.

    With ``root`` pointing at a folder of OBJ/PLY/OFF meshes sharing one topology, those are used
    (``root/train`` and ``root/test`` subfolders if present, else the last ``num_test`` files by name
    are the test split); validation is the last ``num_val`` training meshes. A folder whose meshes do
    not share the first mesh's topology, or holding an unreadable file, is refused with an error that
    names the file.

    Without ``root``, the procedural stand-in (:mod:`lit_meshwm.data.hand_standin`: same counts and
    open wrist boundary, posed hands) is generated once, cached under ``cache_dir`` and used — with
    ``num_train`` / ``num_val`` / ``num_test`` meshes of disjoint random poses (paper: 1554 / - / 50).

    Args:
        root (str, optional): folder of real Hand meshes.
        cache_dir (str, optional): cache folder (default: ``$LIT_MESHWM_DATA/hand`` or ``data/hand``).
    """

    name = "hand"

    def __init__(
        self,
        root: Optional[str] = None,
        cache_dir: Optional[str] = None,
        num_train: int = 1554,
        num_val: int = 50,
        num_test: int = 50,
        batch_size: int = 32,
        num_workers: int = 0,
        seed: int = 0,
    ):
        super().__init__(batch_size, num_workers, seed)
        self.root = root
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / "hand"
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test

    def build_splits(self) -> dict:
        if self.root:
            return self._real_splits(Path(self.root))
        from lit_meshwm.data import hand_standin

        n = self.num_train + self.num_val + self.num_test
        params = {"kind": "hand_standin", "version": getattr(hand_standin, "VERSION", 1), "n": n, "seed": self.seed}
        path = self.cache_dir / "processed" / f"standin-{cache_key(params)}.pt"
        obj = cached(path, lambda: {
            "frames": torch.from_numpy(hand_standin.generate_hands(n, self.seed)),
            "faces": torch.tensor(np.asarray(hand_standin.hand_template().faces), dtype=torch.long),
        })
        log.info("hand: using the procedural Hand STAND-IN (no real data configured; cached at %s)", path)
        self.data_source = "stand-in"
        data = TemplateMeshDataset(obj["frames"], obj["faces"].t())
        idx = torch.arange(n)
        a, b = self.num_train, self.num_train + self.num_val
        return {"train": data.subset(idx[:a]), "val": data.subset(idx[a:b]), "test": data.subset(idx[b:])}

    def _real_splits(self, root: Path) -> dict:
        if (root / "train").is_dir() and (root / "test").is_dir():
            train_files, test_files = list_mesh_files(root / "train"), list_mesh_files(root / "test")
        else:
            files = list_mesh_files(root)
            if len(files) < 3:
                raise DataError(f"{root}: need at least 3 meshes for train/val/test, found {len(files)}")
            n_test = min(self.num_test, max(1, len(files) // 10))
            train_files, test_files = files[:-n_test], files[-n_test:]
        files = train_files + test_files
        params = {"kind": "hand_folder", "files": [(str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in files]}
        path = self.cache_dir / "processed" / f"folder-{cache_key(params)}.pt"

        def build():
            frames, faces = read_template_folder(files)
            return {"frames": torch.from_numpy(frames), "faces": torch.from_numpy(faces)}

        obj = cached(path, build)
        log.info("hand: using REAL meshes from %s (%d files)", root, len(files))
        self.data_source = "real"
        names = [p.name for p in files]
        data = TemplateMeshDataset(obj["frames"], obj["faces"].t(), names=names)
        n_tr = len(train_files)
        n_val = min(self.num_val, max(1, n_tr // 10))
        idx = torch.arange(len(files))
        return {
            "train": data.subset(idx[: n_tr - n_val]),
            "val": data.subset(idx[n_tr - n_val : n_tr]),
            "test": data.subset(idx[n_tr:]),
        }


__all__ = ["HandDataModule", "MeshDataModule", "MeshListDataset", "SyntheticMeshDataModule", "TemplateMeshDataset"]
