"""``python -m lit_meshwm data describe --config conf/<name>.yaml [--out PNG]``: what a dataset config gives.

Instantiates the config's DataModule (through the same LightningCLI as ``fit``, so overrides such
as ``--data.init_args.root DIR`` work), builds or loads its splits and prints: the source (real
path or stand-in), the number of train / val / test meshes, vertices / faces / edges per mesh
(min / median / max), whether it is a template set, how the split was chosen, for a mixed corpus
(:class:`~lit_meshwm.data.general.GeneralMeshDataModule`) one line per family (meshes per split,
vertex range, closed / open, genus) and the caches used (built or loaded, seconds); then writes a
PNG with a few sample meshes.
"""
from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from lit_meshwm.training.config import lightning_main

log = logging.getLogger(__name__)

SPLITS = ("train", "val", "test")


def mesh_sizes(dataset) -> dict[str, np.ndarray]:
    """Vertices, faces and (directed) edges per mesh of a dataset, ``{"vertices", "faces", "edges"}`` of ``(N,)``."""
    n = len(dataset)
    if hasattr(dataset, "frames") and hasattr(dataset, "face"):  # TemplateMeshDataset: one topology
        return {
            "vertices": np.full(n, dataset.frames.shape[1]),
            "faces": np.full(n, dataset.face.shape[1]),
            "edges": np.full(n, dataset.edge_index.shape[1]),
        }
    if hasattr(dataset, "packed"):  # PackedMeshDataset
        idx = dataset.index
        p = dataset.packed
        return {"vertices": p["num_nodes"][idx].numpy(), "faces": p["num_faces"][idx].numpy(),
                "edges": 2 * p["num_edges"][idx].numpy()}
    items = [dataset[i] for i in range(n)]
    return {
        "vertices": np.array([d.pos.shape[0] for d in items]),
        "faces": np.array([d.face.shape[1] for d in items]),
        "edges": np.array([d.edge_index.shape[1] for d in items]),
    }


def _stat(values: np.ndarray) -> str:
    if not len(values):
        return "-"
    lo, med, hi = int(values.min()), float(np.median(values)), int(values.max())
    med_s = f"{med:.0f}" if med == int(med) else f"{med:.1f}"
    return f"{lo}" if lo == hi else f"min {lo} / median {med_s} / max {hi}"


def describe(dm) -> dict:
    """Stats of a set-up DataModule (``dm.splits`` built): counts, sizes, source, template flag."""
    sizes = {k: mesh_sizes(dm.splits[k]) for k in SPLITS}
    allsizes = {key: np.concatenate([sizes[k][key] for k in SPLITS]) for key in ("vertices", "faces", "edges")}
    train = dm.splits["train"]
    distinct = None
    if not getattr(train, "template", True) and len(train) > 1:  # do the shapes really differ in topology?
        sample = [train[i].face for i in range(min(len(train), 20))]
        distinct = len({(f.shape[1], f.numpy().tobytes()) for f in sample})
    return {
        "name": dm.name,
        "class": f"{type(dm).__module__}.{type(dm).__name__}",
        "source": dm.data_source,
        "source_path": getattr(dm, "source_path", None),
        "template": bool(getattr(train, "template", False)),
        "tets": None if getattr(dm, "tets", None) is None else len(dm.tets),
        "counts": {k: len(dm.splits[k]) for k in SPLITS},
        "sizes": allsizes,
        "distinct_topologies_in_20": distinct,
        "split_rule": getattr(dm, "split_rule", ""),
        "caches": list(getattr(dm, "cache_info", [])),
        "fem": getattr(dm, "fem_stats", None),
        "families": dm.family_table() if hasattr(dm, "family_table") else None,  # mixed corpora (GeneralMeshDataModule)
    }


def _range(values: list) -> str:
    return "-" if not values else str(values[0]) if len(values) == 1 else f"{values[0]}-{values[-1]}"


def format_report(info: dict, setup_seconds: float) -> str:
    c = info["counts"]
    if info["source"] == "real":
        source = f"real: {info['source_path']}"
    elif info["source"] == "fem":
        source = (f"FEM: the real Vega asianDragon tet mesh ({info['source_path']}) deformed by lit_meshwm.data.fem "
                  "(simulated here; not Zhou et al.'s frames)")
    elif info["source"] == "procedural":
        source = "PROCEDURAL corpus (synthetic shapes generated from seeds; no real meshes)"
    elif info["source"] == "procedural+real":
        source = (f"PROCEDURAL corpus + copies of the REAL meshes in {info['source_path']} (training split only; "
                  "validation and test procedural)")
    else:
        source = "STAND-IN (procedural; point data.init_args.root at the real data to use it)"
    if info["template"]:
        template = "yes: all meshes share one topology"
        if info["tets"]:
            template += f" (a tet mesh: {info['tets']} tets; faces = 4 triangles per tet)"
    else:
        template = "no: every mesh has its own topology"
        if info["distinct_topologies_in_20"] is not None:
            template += f" ({info['distinct_topologies_in_20']} distinct face sets among the first 20 train meshes)"
    lines = [
        f"dataset   {info['name']} ({info['class']})",
        f"source    {source}",
        f"meshes    train {c['train']}, val {c['val']}, test {c['test']} (total {sum(c.values())})",
    ]
    if info["split_rule"]:
        lines.append(f"split     {info['split_rule']}")
    s = info["sizes"]
    lines += [
        f"template  {template}",
        f"vertices  {_stat(s['vertices'])}",
        f"faces     {_stat(s['faces'])}",
        f"edges     {_stat(s['edges'])} (directed, both directions)",
    ]
    if info.get("fem"):
        f = info["fem"]
        lines.append(f"fem       {f['trajectories']} trajectories, {f['steps']} steps "
                     f"({f['rejected_steps']} rejected), "
                     f"generated in {f['seconds']:.1f} s; min signed volume {f['min_signed_volume']:.3g} "
                     f"(rest {f['rest_min_signed_volume']:.3g}), min volume ratio {f['min_volume_ratio']:.3f}")
    for row in info.get("families") or []:
        n, v = row["counts"], row["vertices"]
        closed = row["closed"]
        total = sum(n.values())
        surface = "closed" if closed == total else "open" if not closed else f"{closed} of {total} closed"
        loops = "" if row["boundary_loops"] == [0] else f", boundary loops {_range(row['boundary_loops'])}"
        lines.append(f"family    {row['family']:<12} train {n['train']}, val {n['val']}, test {n['test']}; vertices "
                     + (f"{v[0]}..{v[2]} (median {v[1]})" if v else "-")
                     + f"; {surface}, genus {_range(row['genus'])}{loops}; generated in {row['seconds']:.1f} s")
    for cache in info["caches"]:
        lines.append(f"cache     {'built' if cache['built'] else 'loaded'} {cache['path']} in {cache['seconds']:.2f} s")
    lines.append(f"setup     {setup_seconds:.2f} s")
    return "\n".join(lines)


def _surface(dm, split: str, i: int) -> tuple[np.ndarray, np.ndarray, str]:
    """Vertices ``(V, 3)``, the faces to draw ``(F, 3)`` (a tet mesh's boundary) and a caption."""
    from lit_meshwm.data.tet import boundary_faces

    d = dm.splits[split][i]
    pos, faces = d.pos.numpy(), d.face.t().numpy()
    names = getattr(dm.splits[split], "names", None)
    caption = f"{split} #{i}{f' ({names[i]})' if names else ''}: {len(pos)} v, {len(faces)} f"
    if getattr(dm, "tets", None) is not None and getattr(dm.splits[split], "template", False):
        faces = boundary_faces(dm.tets)
        caption += f" ({len(faces)} on the surface)"
    return pos, faces, caption


def _view(pos: np.ndarray) -> tuple[float, float]:
    """Camera elevation / azimuth (degrees) looking along the mesh's thinnest principal axis, turned
    25 degrees for a three-quarter view (a dragon from the side, a hand from its back)."""
    centred = pos - pos.mean(0)
    direction = np.linalg.eigh(centred.T @ centred)[1][:, 0]  # smallest-variance axis
    if direction[2] < 0:
        direction = -direction
    elev = float(np.clip(np.degrees(np.arcsin(np.clip(direction[2], -1, 1))), 10, 70))
    return elev, float(np.degrees(np.arctan2(direction[1], direction[0]))) + 25.0


def render_samples(dm, path: Path, per_split: Sequence[tuple[str, int]] = (("train", 3), ("val", 1), ("test", 2)),
                   dpi: int = 80, picks: Optional[Sequence[tuple[str, int]]] = None) -> Path:
    """Write a PNG with a few meshes of each split (Lambert-shaded, matplotlib Agg), or the given
    ``(split, index)`` picks (default: ``dm.sample_picks()`` where the DataModule has it, e.g. one
    mesh per family of a mixed corpus)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if picks is None and hasattr(dm, "sample_picks"):
        picks = dm.sample_picks()
    picks = list(picks or [])
    for split, k in per_split if not picks else ():
        n = len(dm.splits[split])
        picks += [(split, int(j)) for j in np.unique(np.linspace(0, n - 1, min(k, n)).round().astype(int))] if n else []
    cols = 3
    rows = max(1, int(np.ceil(len(picks) / cols)))
    elev, azim = _view(dm.splits[picks[0][0]][picks[0][1]].pos.numpy()) if picks else (20.0, -60.0)
    fig = plt.figure(figsize=(4.2 * cols, 3.6 * rows))
    light = np.array([0.3, -0.6, 0.75])
    light /= np.linalg.norm(light)
    for k, (split, i) in enumerate(picks):
        pos, faces, caption = _surface(dm, split, i)
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        tri = pos[faces]  # (F, 3, 3)
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-12
        shade = 0.35 + 0.65 * np.abs(normal @ light)
        edge = (0, 0, 0, 0.25) if len(faces) < 4000 else (0, 0, 0, 0.0)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=plt.cm.copper(shade), edgecolor=edge, linewidth=0.15))
        lo, hi = pos.min(0), pos.max(0)
        pad = 0.02 * (hi - lo).max()
        for axis, a, b in zip("xyz", lo - pad, hi + pad):
            getattr(ax, f"set_{axis}lim")(a, b)
        ax.set_box_aspect(tuple(hi - lo + 2 * pad), zoom=1.1)  # equal scale on all axes, box fits the mesh
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
        ax.set_title(caption, fontsize=9)
    fig.suptitle(f"{dm.name} ({dm.data_source})", fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92, wspace=0, hspace=0.05)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _datamodule(config: list[str], overrides: list[str]):
    args = [a for c in config for a in ("--config", c)] + ["--trainer.logger=false", *overrides]
    return lightning_main(args, run=False).datamodule


def main(argv: Optional[list[str]] = None) -> int:
    """``data describe --config CFG [--config OVERLAY] [--out PNG] [--no-png] [--data.init_args.x=y ...]``."""
    argv = list(argv or [])
    if argv and argv[0] == "describe":
        argv = argv[1:]
    parser = argparse.ArgumentParser(
        prog="python -m lit_meshwm data describe",
        description="Describe the dataset of a config: source, split sizes, mesh sizes, caches; write sample PNG. "
                    "Other arguments (e.g. --data.init_args.root DIR) are passed to the config.",
    )
    parser.add_argument("--config", action="append", required=True, help="config file (repeatable, like fit)")
    parser.add_argument("--out", type=Path, default=None, help="sample PNG (default: <cache_dir>/describe.png)")
    parser.add_argument("--no-png", action="store_true", help="do not render the samples")
    args, overrides = parser.parse_known_args(argv)
    dm = _datamodule(args.config, overrides)
    t0 = time.perf_counter()
    dm.setup()
    info = describe(dm)
    print(format_report(info, time.perf_counter() - t0))
    if not args.no_png:
        out = args.out or Path(getattr(dm, "cache_dir", Path("data") / dm.name)) / "describe.png"
        print(f"png       {render_samples(dm, out)}")
    return 0


__all__ = ["describe", "format_report", "main", "mesh_sizes", "render_samples"]
