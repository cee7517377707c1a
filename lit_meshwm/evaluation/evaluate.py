"""``python -m lit_meshwm evaluate``: the paper's Table 1 and robustness curves for models and baselines.

    python -m lit_meshwm evaluate --config conf/hand.yaml --ckpt_path CKPT --out results/hand
    python -m lit_meshwm evaluate --config conf/hand.yaml --methods model,bin,lm,laplacian --ckpt_path CKPT --out DIR
    python -m lit_meshwm evaluate --config conf/asiadragon.yaml --ckpt_path meshwm_asiadragon_64_lcur --refine 100
        --out DIR
    python -m lit_meshwm evaluate --meshes ../shared/meshes --ckpt_path meshwm_general_64 --attacks paper --out DIR

Every method sees the same test meshes, messages and attack randomness (seeded per mesh, attack and
strength). As in the paper, attacks act on the normalised watermarked mesh and the extractor reads the
result without re-normalising it (re-normalising by the bounding box, which the watermark itself
moves, costs the demo model ~5 points: measured 60.6 % -> 55.8 % identity on 10 meshes).
Meshes are evaluated one at a time (batch of one), in their unit-cube normalisation, so
distortion numbers are comparable with the paper's Table 1. Outputs: ``metrics.json`` (one method) or
``metrics.json`` with ``methods`` (several) plus ``<method>/metrics.json``, ``curves.csv``, one PNG per
attack family and ``table.md``. Two runs give identical JSON except for the timing fields.

``--refine STEPS`` evaluates the model with informed embedding (:mod:`lit_meshwm.watermark.refine`, the user API's
default): per mesh, the embedder's displacement is refined against the fixed extractor through the
training attack layers (seeded draws, independent of the evaluation's attack draws), with the ``l_cur``
penalty and the vertex-RMS budget; extraction is unchanged and blind. Embed times then include it.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import logging
import math
import statistics
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np
import torch
from torch_geometric.data import Data

from lit_meshwm.attacks import EvalAttack, build_grid, paper_attacks, replace
from lit_meshwm.errors import MeshWMError
from lit_meshwm.evaluation.methods import ModelMethod, WatermarkMethod, build_method
from lit_meshwm.geometry.mesh import drop_degenerate, merge_by_position
from lit_meshwm.io import load_trimesh, mesh_to_data
from lit_meshwm.losses import curvature_consistency
from lit_meshwm.metrics import bit_accuracy
from lit_meshwm.metrics.distance import distortion
from lit_meshwm.training.config import lightning_main
from lit_meshwm.watermark.batch import collect_inputs
from lit_meshwm.watermark.refine import RefineConfig

log = logging.getLogger(__name__)

# The seed paper's Table 1 (bit accuracy under the attack layers, %), for table.md.
PAPER_TABLE1 = {
    "hand": {"bin": (0.003, 0.0, 0.0, 71.84, 0.327, 0.013), "lm": (0.006, 0.0, 0.0, 70.09, 1040, 0.013),
             "laplacian": (0.021, 0.006, 0.028, 91.22, 0.523, 0.347),
             "model": (0.113, 0.018, 0.003, 92.06, 0.022, 0.012)},
    "asiadragon": {"bin": (0.003, 0.0, 0.0, 74.47, 0.406, 0.015), "lm": (0.003, 0.0, 0.0, 76.62, 2547, 0.015),
                   "laplacian": (0.032, 0.012, 0.030, 94.34, 0.725, 0.566),
                   "model": (0.050, 0.014, 0.001, 95.22, 0.032, 0.016)},
}


def _generator(seed: int, *parts) -> torch.Generator:
    h = hashlib.sha256(repr((seed,) + parts).encode()).digest()
    return torch.Generator().manual_seed(int.from_bytes(h[:8], "little") & ((1 << 63) - 1))


def _single(mesh: Data) -> Data:
    """A clean single-mesh ``Data`` (no batch vector) with just the geometry."""
    return Data(pos=mesh.pos, face=mesh.face, edge_index=mesh.edge_index)


def evaluate_method(
    method: WatermarkMethod,
    meshes: Sequence[Data],
    grid: Sequence[EvalAttack],
    seed: int = 0,
    num_samples: int = 20000,
    progress: bool = True,
) -> dict:
    """Embed a random message into every mesh, measure distortion and timing, and sweep the grid.

    Returns a dict with ``hd``, ``hd_vertex``, ``mrms``, ``mrms_relative``, ``l_cur``, ``snr_db``,
    ``bit_acc`` (``attack_layers``, ``identity`` and per family at its training strength), ``curves``,
    ``embed_s``, ``extract_s`` (medians, batch of one) and ``per_sample`` (``attack_layers``, ``identity``,
    ``mrms`` and ``l_cur`` of each mesh, in order).
    """
    from tqdm.auto import tqdm

    layers = paper_attacks()
    dist, l_cur, t_embed, t_extract, acc_layers, acc_id = [], [], [], [], [], []
    curve_acc: dict[tuple[str, float], list[float]] = {}
    for i, mesh in enumerate(tqdm(meshes, desc=f"evaluate {method.name}", disable=not progress)):
        mesh = _single(mesh)
        g = _generator(seed, "msg", i)
        msg = torch.randint(0, 2, (1, method.num_bits), generator=g).float()
        t0 = time.perf_counter()
        pos_w = method.embed(mesh, msg)
        t_embed.append(time.perf_counter() - t0)
        mesh_w = replace(mesh, pos=pos_w.detach().float())
        t0 = time.perf_counter()
        logits = method.extract(mesh_w)
        t_extract.append(time.perf_counter() - t0)
        acc_id.append(float(bit_accuracy(logits, msg)))
        faces = mesh.face.t().numpy()
        dist.append(distortion(mesh.pos.double().numpy(), faces, mesh_w.pos.double().numpy(), faces,
                               num_samples=num_samples, seed=seed))
        l_cur.append(float(curvature_consistency(mesh.pos.double(), mesh_w.pos.double(), mesh.face, mesh.edge_index)))
        accs = []
        for layer in layers:  # the training mix: each attack layer at a strength drawn from its range
            atk = layer(mesh_w, generator=_generator(seed, "layers", i, layer.name))
            accs.append(float(bit_accuracy(method.extract(atk), msg)))
        acc_layers.append(sum(accs) / len(accs))
        for entry in grid:
            for s in entry.strengths:
                atk = entry.attack(mesh_w, strength=s, generator=_generator(seed, entry.family, s, i))
                curve_acc.setdefault((entry.family, s), []).append(float(bit_accuracy(method.extract(atk), msg)))

    def mean(values):
        values = [v for v in values if not math.isnan(v)]
        return float(np.mean(values)) if values else math.nan

    per_sample = [{"attack_layers": a, "identity": b, "mrms": d.mrms, "l_cur": c}
                  for a, b, d, c in zip(acc_layers, acc_id, dist, l_cur)]
    curves = {e.family: [[s, mean(curve_acc[(e.family, s)])] for s in e.strengths] for e in grid}
    bit_acc = {"attack_layers": mean(acc_layers), "identity": mean(acc_id)}
    for e in grid:
        if e.training_strength is not None:
            bit_acc[e.family] = mean(curve_acc[(e.family, e.training_strength)])
    return {
        "method": method.name,
        "num_bits": method.num_bits,
        "hd": mean(d.hd_surface for d in dist),
        "hd_vertex": mean(d.hd_vertex for d in dist),
        "mrms": mean(d.mrms for d in dist),
        "mrms_relative": mean(d.mrms_relative for d in dist),
        "l_cur": mean(l_cur),
        "snr_db": mean(d.snr_db for d in dist if math.isfinite(d.snr_db)),
        "bit_acc": bit_acc,
        "curves": curves,
        "embed_s": statistics.median(t_embed),
        "extract_s": statistics.median(t_extract),
        "per_sample": per_sample,
    }


def per_file(samples: list[dict], records: list[dict], messages: int) -> list[dict]:
    """The means of ``evaluate_method``'s ``per_sample`` over each file's ``messages`` consecutive samples."""
    rows = []
    for j, rec in enumerate(records):
        chunk = samples[j * messages:(j + 1) * messages]
        rows.append({"file": rec["file"], "vertices": rec["vertices"],
                     **{k: float(np.mean([c[k] for c in chunk])) for k in chunk[0]}})
    return rows


def write_outputs(out: Path, results: list[dict], grid: Sequence[EvalAttack], common: dict) -> None:
    """``metrics.json`` (+ ``<method>/metrics.json`` when several), ``curves.csv``, PNGs, ``table.md``."""
    out.mkdir(parents=True, exist_ok=True)
    full = [{**common, **r} for r in results]
    if len(full) == 1:
        (out / "metrics.json").write_text(json.dumps(full[0], indent=2) + "\n")
    else:
        (out / "metrics.json").write_text(json.dumps({**common, "methods": full}, indent=2) + "\n")
        for r in full:
            (out / r["method"]).mkdir(exist_ok=True)
            (out / r["method"] / "metrics.json").write_text(json.dumps(r, indent=2) + "\n")
    with open(out / "curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "attack", "strength", "bit_acc"])
        for r in full:
            for family, points in r["curves"].items():
                for s, a in points:
                    w.writerow([r["method"], family, s, f"{a:.6f}"])
    plot_curves(out, full, grid)
    (out / "table.md").write_text(table_md(full, common))


def plot_curves(out: Path, results: list[dict], grid: Sequence[EvalAttack]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for entry in grid:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for r in results:
            pts = r["curves"][entry.family]
            xs = list(range(len(pts))) if len(pts) == 1 else [p[0] for p in pts]
            ax.plot(xs, [100 * p[1] for p in pts], marker="o", label=r["method"])
        if entry.training_strength is not None:
            ax.axvline(entry.training_strength, color="grey", ls=":", lw=1, label="training strength")
        ax.axhline(50, color="k", ls="--", lw=0.8, label="chance")
        ax.set_xlabel(entry.label)
        ax.set_ylabel("bit accuracy (%)")
        ax.set_ylim(30, 102)
        ax.set_title(f"{results[0].get('dataset', '')}: {entry.family}")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / f"curve_{entry.family}.png", dpi=110)
        plt.close(fig)


def table_md(results: list[dict], common: dict) -> str:
    """A Markdown table laid out like the paper's Table 1, with the paper's rows for reference."""
    k = common.get("messages_per_mesh", 1)
    messages = f" x {k} messages" if k > 1 else ""
    lines = [
        f"# {common['dataset']} ({common['data_source']}, {common['num_meshes']} test meshes{messages}, "
        f"L = {common['num_bits']})",
        "",
        "HD: symmetric surface Hausdorff (METRO-style, sampled); MRMS: max one-sided RMS surface distance; both on",
        "unit-cube meshes. Accuracy: mean over the five attack layers at strengths drawn from their training ranges.",
        "",
        *([f"Embedding of the model: informed, {common['refine']['steps']} steps "
           f"(lr {common['refine']['lr']:g}, margin {common['refine']['margin']:g}, "
           f"w_curvature {common['refine']['w_curvature']:g}): its displacement refined against its extractor; "
           "embed time includes it.", ""] if common.get("refine") else []),
        "| method | HD | MRMS | l_cur | accuracy (%) | embed (s) | extract (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r['method']} | {r['hd']:.4f} | {r['mrms']:.4f} | {r['l_cur']:.5f} | "
            f"{100 * r['bit_acc']['attack_layers']:.2f} | {r['embed_s']:.4f} | {r['extract_s']:.4f} |"
        )
    paper = PAPER_TABLE1.get(common["dataset"])
    if paper:
        lines += ["", f"Paper (Wang et al., Table 1, real {common['dataset']} data, Xeon Gold 5218):", "",
                  "| method | HD | MRMS | l_cur | accuracy (%) | embed (s) | extract (s) |",
                  "|---|---|---|---|---|---|---|"]
        for name, (hd, mrms, lc, acc, te, tx) in paper.items():
            lines.append(f"| {name} (paper) | {hd} | {mrms} | {lc} | {acc} | {te} | {tx} |")
    lines += ["", "Per attack at its training strength (bit accuracy, %):", "",
              "| method | " + " | ".join(k for k in results[0]["bit_acc"]) + " |",
              "|---|" + "---|" * len(results[0]["bit_acc"])]
    for r in results:
        lines.append(f"| {r['method']} | " + " | ".join(f"{100 * v:.2f}" for v in r["bit_acc"].values()) + " |")
    if results[0].get("per_file"):
        lines += ["", "Per file (bit accuracy, %; MRMS and l_cur on its unit-cube mesh):", "",
                  "| method | file | vertices | attack layers | identity | MRMS | l_cur |",
                  "|---|---|---|---|---|---|---|"]
        for r in results:
            lines += [f"| {r['method']} | {Path(f['file']).name} | {f['vertices']} | {100 * f['attack_layers']:.2f} | "
                      f"{100 * f['identity']:.2f} | {f['mrms']:.4f} | {f['l_cur']:.5f} |" for f in r["per_file"]]
    return "\n".join(lines) + "\n"


def load_test_meshes(config: str, extra: Sequence[str] = ()) -> tuple[list[Data], Any]:
    """The test split of the DataModule a config describes (and the DataModule)."""
    cli = lightning_main(["--config", config, "--trainer.logger=false", *extra], run=False)
    dm = cli.datamodule
    dm.setup("test")
    return [dm.splits["test"][i] for i in range(len(dm.splits["test"]))], dm


def load_mesh_files(spec: str) -> tuple[list[Data], list[dict]]:
    """The meshes of a folder, glob or ``@list`` (see :func:`lit_meshwm.watermark.batch.collect_inputs`) as
    single-mesh ``Data`` in the paper's unit-cube normalisation, UV-seam copies merged; and a
    ``{"file", "vertices"}`` record of each. Unreadable files are skipped with a warning.

    Raises:
        MeshWMError: no readable mesh.
    """
    meshes, records = [], []
    for path, _ in collect_inputs(spec):
        try:
            mesh = load_trimesh(path)
        except MeshWMError as exc:
            log.warning("skipped: %s", exc)
            continue
        verts, inverse = merge_by_position(np.asarray(mesh.vertices, dtype=np.float64))
        faces = drop_degenerate(inverse[np.asarray(mesh.faces, dtype=np.int64)])
        meshes.append(mesh_to_data(verts, faces))
        records.append({"file": str(path), "vertices": int(len(verts)), "faces": int(len(faces))})
    if not meshes:
        raise MeshWMError(f"{spec}: no readable mesh")
    return meshes, records


def refine_config(steps: int, settings: Sequence[str] = ()):
    """The :class:`~lit_meshwm.watermark.refine.RefineConfig` of ``--refine STEPS --refine_set KEY=VALUE ...``
    (``None`` for 0 steps: one network pass)."""
    if steps < 0:
        raise MeshWMError(f"--refine: expected a number of steps >= 0, got {steps}")
    if steps == 0:
        if settings:
            raise MeshWMError("--refine_set needs --refine STEPS (> 0)")
        return None
    fields = {f.name for f in dataclasses.fields(RefineConfig)}
    kwargs: dict[str, Any] = {}  # seed: int, the other settings: float
    for item in settings:
        key, sep, value = item.partition("=")
        if not sep or key not in fields or key == "steps":
            raise MeshWMError(f"--refine_set: expected KEY=VALUE with KEY in "
                              f"{', '.join(sorted(fields - {'steps'}))}, got {item!r}")
        try:
            kwargs[key] = int(value) if key == "seed" else float(value)
        except ValueError:
            raise MeshWMError(f"--refine_set {key}: expected a number, got {value!r}") from None
    try:
        return RefineConfig(steps=steps, **kwargs)
    except ValueError as exc:
        raise MeshWMError(f"--refine: {exc}") from None


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m lit_meshwm evaluate", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=None, help="dataset config (its test split is evaluated)")
    p.add_argument("--meshes", default=None, metavar="DIR|GLOB|@LIST",
                   help="evaluate these mesh files instead of a config's test split (any topologies, each "
                        "normalised to the unit cube as in the paper; e.g. a folder of real meshes)")
    p.add_argument("--ckpt_path", help="checkpoint of a trained model (for the method 'model')")
    p.add_argument("--method", default=None, help="one method: model, bin, lm or laplacian (default: model)")
    p.add_argument("--methods", default=None, help="comma-separated methods evaluated side by side")
    p.add_argument("--random_init", action="store_true", help="evaluate the config's model untrained (sanity check)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--attacks", default="all", help="grid families or groups (paper, benchmark, all), comma-separated")
    p.add_argument("--limit", type=int, default=None, help="evaluate only the first N test meshes")
    p.add_argument("--messages", type=int, default=1, metavar="K",
                   help="messages per mesh, each with its own attack draws (default 1, as in the paper; "
                        "more give a tighter figure on a few meshes)")
    p.add_argument("--strength", type=float, default=None,
                   help="embed at this vertex RMS displacement instead of the model's (models trained with "
                        "displacement_rms: trades imperceptibility for robustness without retraining)")
    p.add_argument("--curvature_null", type=int, default=None, metavar="STEPS",
                   help="project the model's displacement onto the displacements that keep every vertex curvature "
                        "(STEPS Gauss-Newton steps of lit_meshwm.nn.curvature_null; 0: off; default: the model's)")
    p.add_argument("--refine", type=int, default=0, metavar="STEPS",
                   help="informed embedding (what `meshwm embed` does): refine the model's displacement for "
                        "STEPS Adam steps against its extractor (default 0: the paper's one network pass)")
    p.add_argument("--refine_set", action="append", default=[], metavar="KEY=VALUE",
                   help="a RefineConfig setting for --refine (lr, margin, w_curvature, seed), repeatable")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num_samples", type=int, default=20000, help="surface samples for HD / MRMS")
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads (default 1: batch-of-one inference on ~1k vertices is fastest single-threaded)")
    p.add_argument("--data", action="append", default=[], metavar="KEY=VALUE",
                   help="a config override, repeatable, e.g. --data data.init_args.root=DIR")
    p.add_argument("--no_progress", action="store_true")
    args = p.parse_args(argv)
    if (args.config is None) == (args.meshes is None):
        raise MeshWMError("evaluate: give --config (its test split) or --meshes DIR, one of the two")
    if args.random_init and args.config is None:
        raise MeshWMError("--random_init needs --config (the model to initialise)")
    if args.threads:
        torch.set_num_threads(args.threads)
    names = (args.methods or args.method or "model").split(",")
    grid = build_grid(args.attacks.split(","))
    args.data = [d if d.startswith("--") else f"--{d}" for d in args.data]
    system = None
    if "model" in names and args.random_init:
        torch.manual_seed(args.seed)
        system = lightning_main(["--config", args.config, "--trainer.logger=false", *args.data], run=False).model
    names = [n.strip() for n in names]
    refine = refine_config(args.refine, args.refine_set)
    model = build_method("model", ckpt_path=args.ckpt_path, system=system, refine=refine) if "model" in names else None
    assert model is None or isinstance(model, ModelMethod)  # build_method("model") builds a ModelMethod
    if args.strength is not None:
        embedder = model.watermarker.embedder if model is not None else None
        if embedder is None or getattr(embedder, "displacement_rms", None) is None or not args.strength > 0:
            raise MeshWMError("--strength needs a positive value and a model trained with displacement_rms")
        embedder.displacement_rms = args.strength
    if args.curvature_null is not None:
        embedder = model.watermarker.embedder if model is not None else None
        if embedder is None or not hasattr(embedder, "curvature_null") or args.curvature_null < 0:
            raise MeshWMError("--curvature_null needs a step count >= 0 and a model with a MeshEmbedder")
        if args.curvature_null and not (embedder.residual or embedder.message_mode == "carrier"):
            raise MeshWMError("--curvature_null: this model outputs coordinates, not a displacement to project")
        embedder.curvature_null = args.curvature_null
    num_bits = model.num_bits if model is not None else 64  # baselines carry as many bits as the model
    methods: list[WatermarkMethod] = []
    for n in names:
        if n == "model":
            assert model is not None  # built above: "model" is in names
            methods.append(model)
        else:
            methods.append(build_method(n, num_bits=num_bits))
    records = None
    if args.meshes is not None:
        meshes, records = load_mesh_files(args.meshes)
        dataset, data_source = "meshes", f"files ({args.meshes})"
    else:
        meshes, dm = load_test_meshes(args.config, args.data)
        dataset, data_source = getattr(dm, "name", "meshes"), dm.data_source
    if args.limit:
        meshes, records = meshes[: args.limit], None if records is None else records[: args.limit]
    if not meshes:
        raise MeshWMError(f"{args.config}: the test split is empty")
    if args.messages < 1:
        raise MeshWMError(f"--messages: expected a count >= 1, got {args.messages}")
    # K messages per mesh: each mesh K times in a row, so that evaluation index i * K + k seeds message k
    # of mesh i and its attack draws (K = 1 keeps the seeds of one message per mesh)
    meshes = [m for m in meshes for _ in range(args.messages)]
    torch.manual_seed(args.seed)
    results = [evaluate_method(m, meshes, grid, args.seed, args.num_samples, not args.no_progress) for m in methods]
    for r in results:  # one row per file for --meshes; a config's test split keeps only the means
        samples = r.pop("per_sample")
        if records is not None:
            r["per_file"] = per_file(samples, records, args.messages)
    common = {
        "dataset": dataset,
        "data_source": data_source,
        "config": args.config,
        "meshes": records,
        "ckpt_path": args.ckpt_path,
        "num_meshes": len(meshes) // args.messages,
        "messages_per_mesh": args.messages,
        "num_bits": results[0]["num_bits"],
        "threads": torch.get_num_threads(),
        "seed": args.seed,
        "num_samples": args.num_samples,
        "strength": args.strength,
        "curvature_null": None if model is None else getattr(model.watermarker.embedder, "curvature_null", None),
        "refine": dataclasses.asdict(refine) if refine is not None and "model" in names else None,
    }
    write_outputs(Path(args.out), results, grid, common)
    for r in results:
        log.info("%s: attack-layer accuracy %.2f %%, identity %.2f %%, MRMS %.4f, l_cur %.4f -> %s",
                 r["method"], 100 * r["bit_acc"]["attack_layers"], 100 * r["bit_acc"]["identity"], r["mrms"],
                 r["l_cur"], args.out)
    print((Path(args.out) / "table.md").read_text())
    return 0
