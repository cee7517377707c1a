"""Lightning DataModules: Hand, Asiadragon, their remeshed variants, procedural debug meshes, stand-ins.

Real data is read in the layouts it is published in (:mod:`lit_meshwm.data.readers`); without it,
procedural stand-ins (:mod:`lit_meshwm.data.procedural`) are used and logged as such (``data_source ==
"stand-in"``; Asiadragon's default is instead finite-element frames of the real template,
``data_source == "fem"``). Processed
datasets are cached under ``<cache_dir>/processed/`` (default ``data/<name>/processed/``, or
``$LIT_MESHWM_DATA/<name>/processed/``) with a key of everything that determines them (input files'
paths, sizes and modification times, or the stand-in's version, size and seed; the remeshing
parameters), so a change of source or parameters rebuilds and anything else reuses the cache.
"""
from __future__ import annotations

import logging
import os
import time
from pathlib import Path
from typing import Callable, Literal, Optional

import lightning.pytorch as pl
import numpy as np
import torch
from torch_geometric.loader import DataLoader

from lit_meshwm.data import fem, remesh
from lit_meshwm.data.datasets import PackedMeshDataset, TemplateMeshDataset, cache_key, cached, pack_meshes
from lit_meshwm.data.procedural import asiadragon, hand, synthetic
from lit_meshwm.data.readers import load_template_layout, scan_template_layout
from lit_meshwm.data.tet import boundary_faces, orient_tets, tet_edge_index, tet_faces
from lit_meshwm.errors import DataError
from lit_meshwm.geometry import edges_from_faces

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
        self.source_path: Optional[str] = None  # what the real data was read from, set by build_splits
        self.cache_info: list[dict] = []  # {"path", "built", "seconds"} of every cache used by build_splits
        self.splits: Optional[dict] = None

    def build_splits(self) -> dict:
        """Return ``{"train": Dataset, "val": Dataset, "test": Dataset}``."""
        raise NotImplementedError

    def setup(self, stage: Optional[str] = None) -> None:
        if self.splits is None:
            self.splits = self.build_splits()
            sizes = ", ".join(f"{k} {len(v)}" for k, v in self.splits.items())
            log.info("%s (%s): %s meshes", self.name, self.data_source, sizes)

    def _cached(self, path: Path, build: Callable[[], dict]) -> dict:
        """:func:`~lit_meshwm.data.datasets.cached` that records whether it built and how long it took."""
        built = not path.is_file()
        t0 = time.perf_counter()
        obj = cached(path, build)
        seconds = time.perf_counter() - t0
        self.cache_info.append({"path": str(path), "built": built, "seconds": seconds})
        log.info("%s: %s %s in %.2f s", self.name, "built and cached" if built else "loaded cache", path, seconds)
        return obj

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        self.setup()
        assert self.splits is not None  # built by setup()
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
        verts, faces = synthetic.icosphere(self.subdivisions) if self.shape == "icosphere" else synthetic.torus()
        n = self.num_train + self.num_val + self.num_test
        frames = torch.from_numpy(synthetic.smooth_deformations(verts, n, seed=self.seed))
        data = TemplateMeshDataset(frames, torch.from_numpy(faces).t())
        self.data_source = "stand-in"
        idx = torch.arange(n)
        a, b = self.num_train, self.num_train + self.num_val
        return {"train": data.subset(idx[:a]), "val": data.subset(idx[a:b]), "test": data.subset(idx[b:])}


READER_VERSION = 1  # bump when the readers' processed output changes (invalidates real-data caches)
SPLITS = ("train", "val", "test")
ASIADRAGON_SOURCES = ("fem", "standin")


def split_indices(n: int, parts: dict, num_train: int, num_val: int, num_test: int,
                  where: str = "dataset") -> tuple[dict[str, np.ndarray], str]:
    """Train / val / test indices of ``n`` frames, and a sentence saying how they were chosen.

    * With predefined ``parts`` (``train`` and ``test`` at least: subfolders, Zhou et al.'s
      arrays, a split file) those are used, the first ``num_train`` / ``num_test`` of each; the
      validation split is ``parts["val"]`` (first ``num_val``) if given, else carved from the end
      of the training split (``min(num_val, max(1, train // 10))`` frames).
    * Otherwise the last ``min(num_test, max(1, n // 10))`` frames are the test split — the
      paper's ``num_test`` when there are at least ten times as many frames, else 10 % — the
      first ``num_train`` of the others the training split, and validation is carved from its
      end as above.

    Raises:
        DataError: fewer than 3 frames, or an empty training split.
    """
    def carve(train: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = min(num_val, max(1, len(train) // 10))
        return train[: len(train) - k], train[len(train) - k:]

    if parts.get("train") is not None and parts.get("test") is not None and len(parts["train"]) and len(parts["test"]):
        train, test = np.asarray(parts["train"])[:num_train], np.asarray(parts["test"])[:num_test]
        if parts.get("val") is not None and len(parts["val"]):
            val = np.asarray(parts["val"])[:num_val]
            how = "given train / val / test"
        else:
            train, val = carve(train)
            how = "given train / test; val = the last training frames"
    else:
        if n < 3:
            raise DataError(f"{where}: need at least 3 meshes for train/val/test, found {n}")
        k = min(num_test, max(1, n // 10))
        test = np.arange(n - k, n)
        train, val = carve(np.arange(n - k)[:num_train])
        rule = f"the paper's {num_test}" if k == num_test else "10 %, fewer frames than 10 x num_test"
        how = f"test = the last {k} frames ({rule}); val = the last training frames"
    if not len(train):
        raise DataError(f"{where}: the training split is empty")
    return {"train": train, "val": val, "test": test}, how


def _edge_index(faces: np.ndarray, tets: Optional[np.ndarray], num_vertices: int) -> torch.Tensor:
    """Graph edges of a template: every tet edge for tet meshes, else every triangle edge."""
    if tets is not None:
        return tet_edge_index(tets, num_vertices)
    return edges_from_faces(torch.as_tensor(faces, dtype=torch.long).t(), num_vertices)


class TemplateDataModule(MeshDataModule):
    """Base of the template sets (Hand, Asiadragon): real layouts via :mod:`~lit_meshwm.data.readers`,
    else the subclass's procedural stand-in.

    Attributes set by :meth:`build_splits`: ``data_source``, ``source_path``, ``source_key`` (a key
    of the exact frames used, for derived caches), ``tets`` (``(K, 4)`` numpy for tet meshes, else
    None), ``split_rule`` (how the splits were chosen).
    """

    name = "template"

    def __init__(self, root: Optional[str] = None, template: Optional[str] = None, split_file: Optional[str] = None,
                 cache_dir: Optional[str] = None, num_train: int = 1, num_val: int = 1, num_test: int = 1,
                 batch_size: int = 32, num_workers: int = 0, seed: int = 0):
        super().__init__(batch_size, num_workers, seed)
        self.root, self.template, self.split_file = root, template, split_file
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / self.name
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test
        self.source_key: Optional[str] = None
        self.tets: Optional[np.ndarray] = None
        self.split_rule: str = ""

    def build_splits(self) -> dict:
        if self.root:
            return self._real_splits()
        if self.template or self.split_file:
            raise DataError(f"{self.name}: template / split_file need root (the frames) to be set")
        return self._standin_splits()

    def _standin(self, n: int) -> dict:
        """``{"frames" (n, V, 3), "faces" (F, 3), "tets" (K, 4) or absent}`` tensors of the stand-in."""
        raise NotImplementedError

    standin_version: int = 1

    def _standin_splits(self) -> dict:
        n = self.num_train + self.num_val + self.num_test
        params = {"kind": f"{self.name}_standin", "version": self.standin_version, "n": n, "seed": self.seed,
                  "format": 2}
        self.source_key = cache_key(params)
        path = self.cache_dir / "processed" / f"standin-{self.source_key}.pt"

        def build() -> dict:
            obj = self._standin(n)
            tets = obj["tets"].numpy() if "tets" in obj else None
            obj["edge_index"] = _edge_index(obj["faces"].numpy(), tets, obj["frames"].shape[1])
            return obj

        obj = self._cached(path, build)
        log.info("%s: using the procedural %s STAND-IN (no real data configured: set data.init_args.root; "
                 "cached at %s)", self.name, self.name.capitalize(), path)
        self.data_source, self.source_path = "stand-in", None
        self.tets = obj["tets"].numpy() if "tets" in obj else None
        data = TemplateMeshDataset(obj["frames"], obj["faces"].t(), obj["edge_index"])
        a, b = self.num_train, self.num_train + self.num_val
        idx = np.arange(n)
        self.split_rule = f"stand-in frames 0-{a - 1} train, {a}-{b - 1} val, {b}-{n - 1} test"
        return self._subsets(data, {"train": idx[:a], "val": idx[a:b], "test": idx[b:]})

    def _real_splits(self) -> dict:
        assert self.root is not None  # build_splits reads real data only when root is set
        layout = scan_template_layout(self.root, self.template, self.split_file)
        params = {"kind": f"{self.name}_real", "version": READER_VERSION, **layout.signature()}
        key = cache_key(params)
        path = self.cache_dir / "processed" / f"real-{key}.pt"

        def build() -> dict:
            ts = load_template_layout(layout)
            out = {
                "frames": torch.from_numpy(np.ascontiguousarray(ts.frames)),
                "faces": torch.tensor(ts.faces, dtype=torch.long),
                "edge_index": _edge_index(ts.faces, ts.tets, ts.frames.shape[1]),
                "names": list(ts.names),
                "parts": {k: torch.as_tensor(v, dtype=torch.long) for k, v in ts.parts.items()},
            }
            if ts.tets is not None:
                out["tets"] = torch.tensor(ts.tets, dtype=torch.long)
            return out

        obj = self._cached(path, build)
        self.data_source, self.source_path = "real", layout.describe()
        self.tets = obj["tets"].numpy() if "tets" in obj else None
        parts = {k: v.numpy() for k, v in obj["parts"].items()}
        idx, self.split_rule = split_indices(len(obj["frames"]), parts, self.num_train, self.num_val, self.num_test,
                                             where=str(self.root))
        self.source_key = cache_key({"files": key, "splits": {k: v.tolist() for k, v in idx.items()}})
        used = sum(len(v) for v in idx.values())
        log.info("%s: using REAL data from %s: %d of %d frames (%s)", self.name, layout.describe(), used,
                 len(obj["frames"]), self.split_rule)
        data = TemplateMeshDataset(obj["frames"], obj["faces"].t(), obj["edge_index"], names=obj["names"])
        return self._subsets(data, idx)

    @staticmethod
    def _subsets(data: TemplateMeshDataset, idx: dict) -> dict:
        return {k: data.subset(torch.as_tensor(idx[k], dtype=torch.long)) for k in SPLITS}


class HandDataModule(TemplateDataModule):
    """The Hand dataset (MANO topology: 778 vertices, 1538 faces), real or stand-in.

    ``root`` may be (see :mod:`lit_meshwm.data.readers`):

    * a folder of OBJ/PLY/OFF meshes sharing one topology (``root/train`` and ``root/test``
      subfolders if present);
    * a ``.npy`` array ``(N, 778, 3)`` (or a folder holding one, or ``train.npy`` / ``test.npy``)
      with one template mesh for the faces: ``template``, or ``template.obj`` next to it.

    ``split_file`` (JSON or text, :func:`~lit_meshwm.data.readers.read_split_file`) optionally
    lists which meshes are train / (val) / test. Otherwise :func:`split_indices` applies: the last
    ``num_test`` meshes (by name) are the test split and validation is the last ``num_val``
    training meshes. A folder whose meshes do not share the first mesh's topology, or holding an
    unreadable file, is refused with an error that names the file.

    Without ``root``, the procedural stand-in (:mod:`lit_meshwm.data.procedural.hand`: same counts and
    open wrist boundary, posed hands) is generated once, cached under ``cache_dir`` and used — with
    ``num_train`` / ``num_val`` / ``num_test`` meshes of disjoint random poses (paper: 1554 / - / 50).

    Args:
        root (str, optional): real Hand data (folder or ``.npy``).
        template (str, optional): template mesh for ``.npy`` frames.
        split_file (str, optional): JSON / text file listing the train / test names.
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
        template: Optional[str] = None,
        split_file: Optional[str] = None,
    ):
        super().__init__(root, template, split_file, cache_dir, num_train, num_val, num_test, batch_size,
                         num_workers, seed)

    @property
    def standin_version(self) -> int:  # type: ignore[override]
        return getattr(hand, "VERSION", 1)

    def _standin(self, n: int) -> dict:
        return {
            "frames": torch.from_numpy(hand.generate_hands(n, self.seed)),
            "faces": torch.tensor(np.asarray(hand.hand_template().faces), dtype=torch.long),
        }


class AsiadragonDataModule(TemplateDataModule):
    """The Asiadragon dataset: FEM deformations of one tet mesh (959 vertices, 2591 tets), real or stand-in.

    A tet mesh enters the network with every tet edge as a graph edge and the 4 triangles of
    every tet as its faces (the paper's 10364 faces; see :mod:`lit_meshwm.data.tet`). ``root``
    may be (see :mod:`lit_meshwm.data.readers`):

    * Zhou et al.'s layout: ``train.npy`` / ``test.npy`` (/ ``eval.npy``, used as validation) of
      shape ``(frames, 959, 3)`` with a template ``sample.veg`` / ``sample_tet.obj`` /
      ``sample_tet.ply`` (a ``.veg`` gives the tets; an OBJ/PLY its triangles);
    * a Vega ``.veg`` template (``template`` or found in ``root``) with the frames as one ``.npy``
      or as a folder of meshes with its vertices;
    * a folder of OBJ/PLY meshes sharing one topology.

    Splits: :func:`split_indices` (the paper's 7503 / 500 when there are that many frames, else
    10 % test; validation carved from the end of the training split), or ``split_file``.

    Without ``root``, ``source`` picks the frames:

    * ``"fem"`` (default): the real template, Vega FEM's ``asianDragon.veg`` (959 vertices, 2591
      tets; shipped in ``lit_meshwm/data/assets/asiandragon/``), deformed by the finite-element
      simulation of :mod:`lit_meshwm.data.fem` (Vega's material and fixed vertices, random drags);
      the train / val / test frames come from separate trajectories (streams 0 / 1 / 2 of the
      seed). Generated once (minutes on one core) and cached under ``cache_dir``;
      ``data_source == "fem"``. These are new simulated frames, not Zhou et al.'s.
    * ``"standin"``: the procedural stand-in (:mod:`lit_meshwm.data.procedural.asiadragon`: a
      959-vertex dragon-like tet mesh, 2659 tets, deformed by spine skinning);
      ``data_source == "stand-in"``.

    Both use ``num_train`` / ``num_val`` / ``num_test`` frames (default 7503 / 100 / 500, the
    paper's train and test counts plus a validation split).

    Args:
        root (str, optional): real Asiadragon data (folder or ``.npy``).
        template (str, optional): template (``.veg``, OBJ, PLY) for ``.npy`` frames.
        split_file (str, optional): JSON / text file listing the train / test names.
        cache_dir (str, optional): cache folder (default: ``$LIT_MESHWM_DATA/asiadragon`` or
            ``data/asiadragon``).
        source (str): without ``root``: ``"fem"`` (simulated frames of the real mesh) or
            ``"standin"`` (the procedural stand-in).
    """

    name = "asiadragon"

    def __init__(
        self,
        root: Optional[str] = None,
        template: Optional[str] = None,
        split_file: Optional[str] = None,
        cache_dir: Optional[str] = None,
        num_train: int = 7503,
        num_val: int = 100,
        num_test: int = 500,
        batch_size: int = 400,
        num_workers: int = 0,
        seed: int = 0,
        source: Literal["fem", "standin"] = "fem",
    ):
        super().__init__(root, template, split_file, cache_dir, num_train, num_val, num_test, batch_size,
                         num_workers, seed)
        if source not in ASIADRAGON_SOURCES:
            raise DataError(f"asiadragon: source must be one of {', '.join(ASIADRAGON_SOURCES)}, got {source!r}")
        self.source = source
        self.fem_stats: Optional[dict] = None

    def build_splits(self) -> dict:
        if not self.root and not (self.template or self.split_file) and self.source == "fem":
            return self._fem_splits()
        return super().build_splits()

    def _fem_splits(self) -> dict:
        sizes = {"train": self.num_train, "val": self.num_val, "test": self.num_test}
        params = {"kind": "asiadragon_fem", "version": fem.VERSION, "template": fem.template_sha256(),
                  "sizes": sizes, "seed": self.seed, "format": 1}
        self.source_key = cache_key(params)
        path = self.cache_dir / "processed" / f"fem-{self.source_key}.pt"

        def build() -> dict:
            tpl = fem.asiandragon_template()
            parts, stats = [], []
            for stream, k in enumerate(SPLITS):
                frames, st = fem.generate_dragon_frames(sizes[k], self.seed, stream=stream)
                parts.append(frames)
                stats.append(st)
            numeric = [st for k, st in zip(SPLITS, stats) if sizes[k] > 0]
            summary = {
                "seconds": float(sum(s["seconds"] for s in stats)),
                "steps": int(sum(s["steps"] for s in stats)),
                "rejected_steps": int(sum(s["rejected_steps"] for s in stats)),
                "trajectories": int(sum(s["trajectories"] for s in stats)),
                "min_signed_volume": float(min(s["min_signed_volume"] for s in numeric)),
                "min_volume_ratio": float(min(s["min_volume_ratio"] for s in numeric)),
                "rest_min_signed_volume": float(stats[0]["rest_min_signed_volume"]),
            }
            return {
                "frames": torch.from_numpy(np.concatenate(parts)),
                "faces": torch.from_numpy(tet_faces(tpl.tets)),
                "tets": torch.from_numpy(tpl.tets.copy()),
                "edge_index": _edge_index(tet_faces(tpl.tets), tpl.tets, tpl.num_vertices),
                "fem_stats": summary,
            }

        obj = self._cached(path, build)
        self.fem_stats = dict(obj["fem_stats"])
        self.data_source, self.source_path = "fem", str(fem.ASSET_DIR / "asianDragon.veg")
        self.tets = obj["tets"].numpy()
        st = self.fem_stats
        log.info("%s: using FEM frames of the real asianDragon.veg (simulated here, not Zhou et al.'s; cached at %s; "
                 "generated in %.1f s, min signed volume %.3g)", self.name, path, st["seconds"],
                 st["min_signed_volume"])
        data = TemplateMeshDataset(obj["frames"], obj["faces"].t(), obj["edge_index"])
        a, b = self.num_train, self.num_train + self.num_val
        idx = np.arange(b + self.num_test)
        self.split_rule = (f"FEM trajectories per split (seed {self.seed}, streams 0/1/2): frames 0-{a - 1} train, "
                           f"{a}-{b - 1} val, {b}-{len(idx) - 1} test")
        return self._subsets(data, {"train": idx[:a], "val": idx[a:b], "test": idx[b:]})

    @property
    def standin_version(self) -> int:  # type: ignore[override]
        return asiadragon.VERSION

    def _standin(self, n: int) -> dict:
        tpl = asiadragon.dragon_template()
        return {
            "frames": torch.from_numpy(asiadragon.generate_dragons(n, self.seed)),
            "faces": torch.from_numpy(tet_faces(tpl.tets)),
            "tets": torch.from_numpy(tpl.tets.copy()),
        }


class RemeshedDataModule(MeshDataModule):
    """The remeshed variants (non-template): every shape of Hand or Asiadragon remeshed independently
    to ``target_vertices`` vertices (paper: 1024), so every shape has its own connectivity.

    The source is :class:`HandDataModule` or :class:`AsiadragonDataModule` with the same ``root``,
    ``template``, ``split_file`` and ``num_*`` (``None``: the source's defaults), real or stand-in;
    its train / val / test shapes stay in the same splits. Each shape is remeshed by
    :mod:`lit_meshwm.data.remesh` (midpoint subdivision, then quadric decimation to exactly
    ``target_vertices``; tet meshes through their boundary surface), normalised to the unit cube
    and cached with its edges under ``<cache_dir>/processed/`` (default ``data/<source>_remeshed``;
    the source's own cache stays at ``data/<source>``, or ``<cache_dir>/source`` when ``cache_dir``
    is given). Graph edges are the remeshed triangles' edges.

    Args:
        source (str): ``"hand"`` or ``"asiadragon"``.
        target_vertices (int): vertices per remeshed shape.
        source_frames (str): Asiadragon without ``root``: ``"fem"`` (default) or ``"standin"``
            (see :class:`AsiadragonDataModule`); ignored for Hand.
    """

    name = "remeshed"

    def __init__(
        self,
        source: Literal["hand", "asiadragon"] = "hand",
        target_vertices: int = 1024,
        root: Optional[str] = None,
        template: Optional[str] = None,
        split_file: Optional[str] = None,
        cache_dir: Optional[str] = None,
        num_train: Optional[int] = None,
        num_val: Optional[int] = None,
        num_test: Optional[int] = None,
        batch_size: int = 32,
        num_workers: int = 0,
        seed: int = 0,
        source_frames: Literal["fem", "standin"] = "fem",
    ):
        super().__init__(batch_size, num_workers, seed)
        if source not in ("hand", "asiadragon"):
            raise DataError(f"source must be 'hand' or 'asiadragon', got {source!r}")
        if target_vertices < 4:
            raise DataError(f"target_vertices must be at least 4, got {target_vertices}")
        if source_frames not in ASIADRAGON_SOURCES:
            raise DataError(f"source_frames must be one of {', '.join(ASIADRAGON_SOURCES)}, got {source_frames!r}")
        self.source, self.target_vertices, self.source_frames = source, target_vertices, source_frames
        self.name = f"{source}_remeshed"
        self.root, self.template, self.split_file = root, template, split_file
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / self.name
        self.source_cache_dir = self.cache_dir / "source" if cache_dir else default_data_dir() / source
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test
        self.split_rule = ""

    def source_datamodule(self) -> TemplateDataModule:
        """The template DataModule whose shapes are remeshed."""
        cls = HandDataModule if self.source == "hand" else AsiadragonDataModule
        kwargs = {k: getattr(self, k) for k in ("num_train", "num_val", "num_test") if getattr(self, k) is not None}
        if cls is AsiadragonDataModule:
            kwargs["source"] = self.source_frames
        return cls(root=self.root, template=self.template, split_file=self.split_file,
                   cache_dir=str(self.source_cache_dir), seed=self.seed, **kwargs)

    def build_splits(self) -> dict:
        src = self.source_datamodule()
        params = {"kind": "remeshed", "version": remesh.VERSION, "target": self.target_vertices, "format": 1}
        source_splits = src.build_splits()  # (from its own cache) gives the key of the exact source frames
        self.cache_info.extend(src.cache_info)
        self.data_source, self.source_path = src.data_source, src.source_path
        self.fem_stats = getattr(src, "fem_stats", None)
        self.split_rule = f"as the {src.name} source: {src.split_rule}"
        sizes = {k: len(source_splits[k]) for k in SPLITS}
        params.update(source=src.source_key, source_name=src.name, sizes=sizes)
        path = self.cache_dir / "processed" / f"remeshed-{cache_key(params)}.pt"

        def build() -> dict:
            frames = torch.cat([source_splits[k].frames * source_splits[k].scale[:, None, None]
                                + source_splits[k].center[:, None] for k in SPLITS]).numpy()  # file units
            faces = source_splits["train"].face.t().numpy()
            if src.tets is not None:  # a tet mesh: remesh its boundary surface
                faces = boundary_faces(orient_tets(frames[0], src.tets))
            meshes = remesh.remesh_frames(frames, faces, self.target_vertices, label=self.name)
            packed = pack_meshes(meshes)
            packed["split"] = torch.repeat_interleave(torch.arange(3), torch.tensor([sizes[k] for k in SPLITS]))
            return packed

        obj = self._cached(path, build)
        counts = obj["num_nodes"]
        log.info("%s: %d %s shapes remeshed to %d..%d vertices (target %d), %d..%d faces", self.name,
                 len(counts), src.data_source, int(counts.min()), int(counts.max()), self.target_vertices,
                 int(obj["num_faces"].min()), int(obj["num_faces"].max()))
        data = PackedMeshDataset(obj)
        return {k: data.subset(torch.nonzero(obj["split"] == i).view(-1)) for i, k in enumerate(SPLITS)}


__all__ = [
    "AsiadragonDataModule", "HandDataModule", "MeshDataModule", "RemeshedDataModule", "SyntheticMeshDataModule",
    "TemplateDataModule", "default_data_dir", "split_indices",
]
