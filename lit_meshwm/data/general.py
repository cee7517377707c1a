"""The DataModule of the general procedural corpus (:mod:`lit_meshwm.data.procedural.shapes`).

:class:`GeneralMeshDataModule` draws every split from its seeds with
:func:`~lit_meshwm.data.procedural.shapes.generate_split`, normalises and packs the meshes
(:func:`~lit_meshwm.data.datasets.pack_meshes`) with their family, genus and boundary loops, caches
them under ``<cache_dir>/processed/`` (default ``data/general``) and serves them as a non-template
set. Everything it serves is procedural (``data_source == "procedural"``) unless ``real_root`` names a folder
of real mesh files: their remeshed, turned copies then join the training split alone (``"procedural+real"``;
validation and test stay procedural).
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
from lit_meshwm.data.procedural.surface import mesh_problems, surface_stats
from lit_meshwm.data.readers import list_mesh_files
from lit_meshwm.errors import DataError
from lit_meshwm.geometry.mesh import compact_faces
from lit_meshwm.io.load import load_trimesh

log = logging.getLogger(__name__)

#: Bumped when :func:`real_copies` makes other meshes from the same files (2: broken decimations redone).
REAL_COPIES_VERSION = 2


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
        real_root (str, optional): a folder of **real** mesh files (a user's; none ship) whose copies join
            the training split: see :func:`real_copies`. Validation and test stay procedural.
        num_real (int): how many such copies (default ``0``; needs ``real_root``).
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
        real_root: Optional[str] = None,
        num_real: int = 0,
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
        if (real_root is None) != (num_real == 0) or num_real < 0:
            raise DataError(f"real_root and num_real > 0 go together, got real_root={real_root!r}, num_real={num_real}")
        self.real_files = list_mesh_files(real_root) if real_root else []
        self.num_real = num_real
        self.cache_dir = Path(cache_dir) if cache_dir else default_data_dir() / self.name
        self.split_rule = ""
        self.packed: Optional[dict] = None

    def cache_params(self) -> dict:
        return {"kind": "general", "version": VERSION, "families": self.families, "seed": self.seed,
                "sizes": [self.num_train, self.num_val, self.num_test],
                "vertices": [self.min_vertices, self.max_vertices],
                "remesh": remesh.VERSION, "hand": getattr(hand, "VERSION", 1),
                "asiadragon": asiadragon.VERSION, "format": 1,
                **({"real": [[p.name, p.stat().st_size] for p in self.real_files], "num_real": self.num_real,
                    "real_copies": REAL_COPIES_VERSION} if self.num_real else {})}

    def build_splits(self) -> dict:
        path = self.cache_dir / "processed" / f"general-{cache_key(self.cache_params())}.pt"
        sizes = dict(zip(SPLITS, (self.num_train, self.num_val, self.num_test)))  # procedural meshes
        stored = {**sizes, "train": self.num_train + self.num_real}  # the real copies follow the procedural train
        family_names = self.families + (["real"] if self.num_real else [])

        def build() -> dict:
            t0 = time.perf_counter()
            meshes, names, seconds = [], [], {k: 0.0 for k in family_names}
            for s, split in enumerate(SPLITS):
                m, n, sec = generate_split(self.families, sizes[split], s, self.seed, self.min_vertices,
                                           self.max_vertices, label=f"{self.name} {split}")
                meshes += m
                names += n
                for k, x in sec.items():
                    seconds[k] += x
                if split == "train" and self.num_real:
                    t1 = time.perf_counter()
                    meshes += real_copies(self.real_files, self.num_real, self.seed, self.min_vertices,
                                          self.max_vertices)
                    names += ["real"] * self.num_real
                    seconds["real"] = time.perf_counter() - t1
            stats = [surface_stats(f, len(v)) for v, f in meshes]
            packed = pack_meshes(meshes)
            family_id = {k: i for i, k in enumerate(family_names)}
            packed.update(
                split=torch.repeat_interleave(torch.arange(3), torch.tensor([stored[k] for k in SPLITS])),
                family=torch.tensor([family_id[k] for k in names], dtype=torch.long),
                genus=torch.tensor([s["genus"] for s in stats], dtype=torch.long),
                boundary_loops=torch.tensor([s["boundary_loops"] for s in stats], dtype=torch.long),
                family_names=family_names,
                family_seconds=[float(seconds[k]) for k in family_names],
            )
            log.info("%s: generated %d meshes in %.1f s (%s)", self.name, len(meshes), time.perf_counter() - t0,
                     ", ".join(f"{k} {seconds[k]:.1f} s" for k in family_names))
            return packed

        obj = self._cached(path, build)
        self.packed = obj
        self.data_source, self.source_path = "procedural", None
        self.split_rule = ("procedural: mesh i of each split drawn from its own seed (seed, split, i), "
                           f"families round-robin ({len(self.families)} families)")
        if self.num_real:
            self.data_source, self.source_path = "procedural+real", str(self.real_files[0].parent)
            self.split_rule += (f"; train also {self.num_real} copies of the {len(self.real_files)} REAL files in "
                                f"{self.source_path}")
        split_start = np.searchsorted(obj["split"].numpy(), np.arange(3))  # meshes are stored split by split
        names = [f"{obj['family_names'][int(k)]}-{i - split_start[int(s)]}" for i, (k, s) in
                 enumerate(zip(obj["family"], obj["split"]))]
        counts = obj["num_nodes"]
        log.info("%s: %d meshes (%s; %d families), %d..%d vertices", self.name, len(counts), self.data_source.upper(),
                 len(family_names), int(counts.min()), int(counts.max()))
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


def real_copies(files: list[Path], count: int, seed: int, min_vertices: int, max_vertices: int
                ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` training meshes from **real** mesh files, round-robin: copy ``i`` of a file has its
    duplicate (seam) vertices merged, is decimated to a vertex count drawn log-uniformly from
    ``[min_vertices, max_vertices]`` (when the file has more), and is turned by a uniform random rotation, all
    drawn from ``(seed, i)``: the connectivity and the pose vary, the shape is the file's.

    Quadric decimation breaks some real surfaces (measured: the 12-genus boot into 18 pieces with 42
    non-manifold edges at 2000 vertices); a decimation that adds a kind of problem the file did not have
    (:func:`~lit_meshwm.data.procedural.surface.mesh_problems`: pieces, non-manifold edges or vertices,
    duplicated triangles...) is redone with the other aggressiveness values and then other vertex counts, and
    a file none of them decimates cleanly gives its copy to the next file.

    Raises:
        MeshFileError: a file that does not read as a triangle mesh.
        DataError: no file decimates cleanly.
    """
    from scipy.spatial.transform import Rotation

    sources = []
    for path in files:
        mesh = load_trimesh(path)
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
        v, f = compact_faces(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64))
        sources.append((v, f, _problem_kinds(v, f)))
    out, used = [], np.zeros(len(sources), dtype=int)
    for i in range(count):
        rng = np.random.default_rng([seed, 3, i])
        for k in range(len(sources)):
            mesh = _clean_copy(*sources[(i + k) % len(sources)], rng, min_vertices, max_vertices)
            if mesh is not None:
                used[(i + k) % len(sources)] += 1
                break
        else:
            raise DataError(f"no real mesh in {files[0].parent} decimates to {min_vertices}-{max_vertices} vertices "
                            "without breaking its surface")
        rot = Rotation.random(random_state=rng).as_matrix()
        out.append((mesh[0] @ rot.T, mesh[1]))
    log.info("real copies per file: %s", ", ".join(f"{p.name} {n}" for p, n in zip(files, used)))
    return out


def _problem_kinds(v: np.ndarray, f: np.ndarray) -> set[str]:
    """:func:`mesh_problems` without their counts."""
    return {"".join(c for c in p if not c.isdigit()).strip() for p in mesh_problems(v, f)}


def _clean_copy(v: np.ndarray, f: np.ndarray, kinds: set[str], rng: np.random.Generator, min_vertices: int,
                max_vertices: int, targets: int = 3) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """``(v, f)`` decimated to a drawn vertex count without a new kind of problem, or ``None``."""
    for _ in range(targets):
        target = int(round(np.exp(rng.uniform(np.log(min_vertices), np.log(max_vertices)))))
        if len(v) <= target:
            return v, f
        for agg in remesh.AGGRESSIVENESS:
            dv, df = remesh.decimate_to_vertices(v, f, target, agg=agg)
            if _problem_kinds(dv, df) <= kinds:
                return dv, df
    return None


__all__ = ["GeneralMeshDataModule", "real_copies"]
