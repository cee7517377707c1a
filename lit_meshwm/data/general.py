"""The DataModule of the general procedural corpus (:mod:`lit_meshwm.data.procedural.shapes`).

:class:`GeneralMeshDataModule` draws every split from its seeds with
:func:`~lit_meshwm.data.procedural.shapes.generate_split`, normalises and packs the meshes
(:func:`~lit_meshwm.data.datasets.pack_meshes`) with their family, genus and boundary loops, caches
them under ``<cache_dir>/processed/`` (default ``data/general``) and serves them as a non-template
set. Everything it serves is procedural (``data_source == "procedural"``), never real data.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Optional

import numpy as np
import torch

from lit_meshwm.data import remesh
from lit_meshwm.data.datamodules import SPLITS, MeshDataModule, default_data_dir
from lit_meshwm.data.datasets import PackedMeshDataset, cache_key, pack_meshes
from lit_meshwm.data.procedural import asiadragon, hand
from lit_meshwm.data.procedural.shapes import FAMILIES, VERSION, generate_split
from lit_meshwm.data.procedural.surface import surface_stats
from lit_meshwm.errors import DataError

log = logging.getLogger(__name__)


class GeneralMeshDataModule(MeshDataModule):
    """A diverse **procedural** corpus for a general watermarking model (:mod:`lit_meshwm.data.procedural.shapes`).

    Every mesh has its own topology (a non-template set, stored as a
    :class:`~lit_meshwm.data.datasets.PackedMeshDataset`), is normalised to the unit cube like the other
    datasets and has ``min_vertices`` to ``max_vertices`` vertices. The corpus is generated once (about
    1-2 minutes for the defaults on one core) and cached under ``<cache_dir>/processed/`` with a key of
    every parameter.

    Args:
        families (list of str, optional): which of :data:`FAMILIES` to use (default: all), assigned
            round-robin.
        num_train, num_val, num_test (int): split sizes (disjoint: every mesh its own seed).
        min_vertices, max_vertices (int): vertex-count range (targets drawn log-uniformly).
        cache_dir (str, optional): cache folder (default ``$LIT_MESHWM_DATA/general`` or ``data/general``).
    """

    name = "general"

    def __init__(
        self,
        families: Optional[list[str]] = None,
        num_train: int = 2000,
        num_val: int = 100,
        num_test: int = 100,
        min_vertices: int = 500,
        max_vertices: int = 5000,
        cache_dir: Optional[str] = None,
        batch_size: int = 16,
        num_workers: int = 0,
        seed: int = 0,
    ):
        super().__init__(batch_size, num_workers, seed)
        families = list(FAMILIES if families is None else families)
        unknown = [k for k in families if k not in FAMILIES]
        if unknown or not families:
            raise DataError(f"families must be a non-empty list of {', '.join(FAMILIES)}; got {families}")
        if not 100 <= min_vertices <= max_vertices < 2**15:
            raise DataError(f"need 100 <= min_vertices <= max_vertices < 32768, got {min_vertices}, {max_vertices}")
        if min(num_train, num_val, num_test) < 0 or num_train < 1:
            raise DataError(f"split sizes must be >= 0 (train >= 1), got {num_train}, {num_val}, {num_test}")
        self.families = families
        self.num_train, self.num_val, self.num_test = num_train, num_val, num_test
        self.min_vertices, self.max_vertices = min_vertices, max_vertices
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / self.name
        self.split_rule = ""
        self.packed: Optional[dict] = None

    def cache_params(self) -> dict:
        return {"kind": "general", "version": VERSION, "families": self.families, "seed": self.seed,
                "sizes": [self.num_train, self.num_val, self.num_test],
                "vertices": [self.min_vertices, self.max_vertices],
                "remesh": remesh.VERSION, "hand": getattr(hand, "VERSION", 1),
                "asiadragon": asiadragon.VERSION, "format": 1}

    def build_splits(self) -> dict:
        path = self.cache_dir / "processed" / f"general-{cache_key(self.cache_params())}.pt"
        sizes = dict(zip(SPLITS, (self.num_train, self.num_val, self.num_test)))

        def build() -> dict:
            t0 = time.perf_counter()
            meshes, names, seconds = [], [], {k: 0.0 for k in self.families}
            for s, split in enumerate(SPLITS):
                m, n, sec = generate_split(self.families, sizes[split], s, self.seed, self.min_vertices,
                                           self.max_vertices, label=f"{self.name} {split}")
                meshes += m
                names += n
                for k, x in sec.items():
                    seconds[k] += x
            stats = [surface_stats(f, len(v)) for v, f in meshes]
            packed = pack_meshes(meshes)
            family_id = {k: i for i, k in enumerate(self.families)}
            packed.update(
                split=torch.repeat_interleave(torch.arange(3), torch.tensor([sizes[k] for k in SPLITS])),
                family=torch.tensor([family_id[k] for k in names], dtype=torch.long),
                genus=torch.tensor([s["genus"] for s in stats], dtype=torch.long),
                boundary_loops=torch.tensor([s["boundary_loops"] for s in stats], dtype=torch.long),
                family_names=list(self.families),
                family_seconds=[float(seconds[k]) for k in self.families],
            )
            log.info("%s: generated %d meshes in %.1f s (%s)", self.name, len(meshes), time.perf_counter() - t0,
                     ", ".join(f"{k} {seconds[k]:.1f} s" for k in self.families))
            return packed

        obj = self._cached(path, build)
        self.packed = obj
        self.data_source, self.source_path = "procedural", None
        self.split_rule = ("procedural: mesh i of each split drawn from its own seed (seed, split, i), "
                           f"families round-robin ({len(self.families)} families)")
        split_start = np.searchsorted(obj["split"].numpy(), np.arange(3))  # meshes are stored split by split
        names = [f"{obj['family_names'][int(k)]}-{i - split_start[int(s)]}" for i, (k, s) in
                 enumerate(zip(obj["family"], obj["split"]))]
        counts = obj["num_nodes"]
        log.info("%s: %d PROCEDURAL meshes (%d families), %d..%d vertices", self.name, len(counts),
                 len(self.families), int(counts.min()), int(counts.max()))
        data = PackedMeshDataset(obj, names=names)
        return {k: data.subset(torch.nonzero(obj["split"] == i).view(-1)) for i, k in enumerate(SPLITS)}

    def sample_picks(self) -> list[tuple[str, int]]:
        """``(split, index)`` of the first training mesh of every family (for the describe PNG)."""
        return [("train", i) for i in range(min(len(self.families), self.num_train))]

    def family_table(self) -> list[dict]:
        """Per family: meshes per split, vertex counts (min / median / max), closed meshes, genera, boundary loops."""
        self.setup()
        p = self.packed
        assert p is not None  # set by build_splits (through setup)
        rows = []
        for i, name in enumerate(p["family_names"]):
            sel = p["family"] == i
            nodes = p["num_nodes"][sel].numpy()
            rows.append({
                "family": name,
                "counts": {k: int((sel & (p["split"] == s)).sum()) for s, k in enumerate(SPLITS)},
                "vertices": (int(nodes.min()), int(np.median(nodes)), int(nodes.max())) if len(nodes) else None,
                "closed": int((sel & (p["boundary_loops"] == 0)).sum()),
                "genus": sorted({int(g) for g in p["genus"][sel]}),
                "boundary_loops": sorted({int(b) for b in p["boundary_loops"][sel]}),
                "seconds": float(p["family_seconds"][i]),
            })
        return rows


__all__ = ["GeneralMeshDataModule"]
