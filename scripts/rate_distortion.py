"""Robustness at equal distortion: the API's budgeted channels and the network against Bin, L-M and Laplacian.

Every method embeds the same random 64 bits into the same meshes at several strengths; each
watermarked mesh goes through the same attacks (the mesh watermarking benchmark's grid at the strengths
of issue 22, rotations of any angle); the table and the plots give the raw bit accuracy (the 64 channel
bits, no error correction, so the methods compare alike) against the distortion the strength cost,
measured in each mesh's own units (:func:`lit_meshwm.watermark.measure_distortion`: the normal
component's area-weighted RMS over the bounding-box diagonal, the first-order METRO MRMS).

- ``ours``: ``lit_meshwm.load(budget=B)``, ``embed_bits`` / ``extract_logits`` with a key, for budgets B;
- ``network``: the shipped network alone, ``load(budget="robust", spectral_step=0, lattice=False,
  refine=0, strength=S)`` (the networks' pose handling kept), at vertex RMS S in the unit cube;
- ``bin`` (Cho 2007) and ``lm`` (Bors & Luo 2013) at several ``alpha``; ``laplacian`` (Cayre 2003, PCA
  aligned so rotation can be read) at several ``strength`` (``lit_meshwm.baselines``).

Usage::

    python scripts/rate_distortion.py --out docs/rate_distortion   # table.md, results.csv, results.json, PNGs

Meshes: the real meshes of ``--meshes`` (default ``../shared/meshes``, files up to ``--max_vertices``)
and ``--procedural`` meshes of the general corpus, labelled as such in the outputs.
"""
from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path
from typing import Optional

import numpy as np

import lit_meshwm
from lit_meshwm.baselines import BaselineInputError, build_baseline
from lit_meshwm.errors import MeshWMError
from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays, load_mesh_files, procedural_meshes
from lit_meshwm.watermark import measure_distortion

ATTACKS = [("identity", None), ("similarity", 45.0), ("similarity", 90.0), ("similarity", 180.0), ("rotation", 30.0),
           ("reordering", 1.0), ("uniform_noise", 0.003), ("quantization", 8.0), ("iterated_smoothing", 10.0),
           ("simplification", 0.5), ("benchmark_crop", 0.7), ("subdivision_loop", 1.0), ("subdivision_midpoint", 1.0)]
SETTINGS = {
    "ours": [("budget", b) for b in (1e-4, 2.7e-4, 5e-4, 1e-3, 2e-3)],
    "network": [("strength", s) for s in (0.004, 0.01, 0.03)],
    "bin": [("alpha", a) for a in (0.02, 0.05, 0.1, 0.2)],
    "lm": [("alpha", a) for a in (0.05, 0.1, 0.2)],
    "laplacian": [("strength", s) for s in (0.1, 0.3, 1.0)],
}
KEY = "rate-distortion"


class _Ours:
    """The API's budgeted channels behind the baselines' ``embed`` / ``extract_bits``; ``network``: the
    shipped network alone (the robust pipeline without its spectral channel, lattice and informed
    embedding), its vertex RMS in the unit cube set to ``strength`` (0.03: the card's own)."""

    def __init__(self, budget: float = 2.7e-4, strength: Optional[float] = None):
        if strength is None:
            self.wm = lit_meshwm.load(budget=budget)
        else:
            self.wm = lit_meshwm.load(budget="robust", spectral_step=0, lattice=False, refine=0, strength=strength)

    def embed(self, v, f, bits):
        return self.wm.embed_bits(v, f, bits, key=KEY)

    def extract_bits(self, v, f):
        return (self.wm.extract_logits(v, f, key=KEY) > 0).astype(np.uint8)


def build(method: str, name: str, value: float):
    if method == "ours":
        return _Ours(value)
    if method == "network":
        return _Ours(strength=value)
    extra = {"pca_align": True} if method == "laplacian" else {}
    return build_baseline(method, 64, **{name: value}, **extra)


def key(family, strength) -> str:
    return family if strength is None else f"{family}={strength:g}"


def plot(rows: list[dict], out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [key(f, s) for f, s in ATTACKS]
    cols = 4
    fig, axes = plt.subplots(-(-len(names) // cols), cols, figsize=(4 * cols, 3 * -(-len(names) // cols)),
                             squeeze=False)
    for ax, name in zip(axes.ravel(), names):
        for method in SETTINGS:
            pts = sorted((r["mrms_diag"], r[name]) for r in rows if r["method"] == method)
            if pts:
                ax.plot(*zip(*pts), marker="o", label=method)
        ax.axvline(3e-4, color="grey", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_ylim(0.4, 1.02)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("MRMS / diagonal", fontsize=8)
        ax.set_ylabel("bit accuracy", fontsize=8)
    for ax in axes.ravel()[len(names):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Bit accuracy against distortion (mean over meshes); dashed: MRMS 3e-4", fontsize=10)
    fig.tight_layout()
    path = out / "rate_distortion.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--meshes", default=str(Path(__file__).resolve().parents[2] / "shared" / "meshes"))
    p.add_argument("--max_vertices", type=int, default=20000, help="real files above this are left out (time)")
    p.add_argument("--procedural", type=int, default=4)
    p.add_argument("--methods", default=",".join(SETTINGS))
    p.add_argument("--out", default="results/rate_distortion")
    args = p.parse_args()
    t0 = time.perf_counter()
    real = load_mesh_files([args.meshes]) if Path(args.meshes).is_dir() else []
    real = [m for m in real if len(m.vertices) <= args.max_vertices]
    meshes = real + procedural_meshes(args.procedural)
    bits = np.random.default_rng(0).integers(0, 2, 64).astype(np.uint8)
    rows = []
    for method in args.methods.split(","):
        for name, value in SETTINGS[method]:
            wm = build(method, name, value)
            per_mesh = []
            for mesh in meshes:
                v, f = mesh.vertices, mesh.faces
                try:
                    w = wm.embed(v, f, bits)
                except (MeshWMError, BaselineInputError, ValueError) as exc:
                    print(f"{method} {name}={value} {mesh.name}: {exc}", flush=True)
                    continue
                d = measure_distortion(v, w, f)
                accs = {}
                for i, (family, strength) in enumerate(ATTACKS):
                    va, fa = (w, f) if family == "identity" else attack_arrays(w, f, AttackSpec(family, strength), i)
                    try:
                        accs[key(family, strength)] = float((wm.extract_bits(va, fa) == bits).mean())
                    except (MeshWMError, BaselineInputError, ValueError):
                        accs[key(family, strength)] = 0.5  # the method cannot read the attacked mesh at all
                per_mesh.append({"mesh": mesh.name, "group": mesh.group, **d, **accs})
            if not per_mesh:
                continue
            row = {"method": method, "setting": f"{name}={value:g}", "meshes": len(per_mesh)}
            for k in per_mesh[0]:
                if k not in ("mesh", "group"):
                    row[k] = float(np.mean([r[k] for r in per_mesh]))
            row["per_mesh"] = per_mesh
            rows.append(row)
            print(f"{method} {name}={value:g}: MRMS {row['mrms_diag']:.2e}, normal p99 {row['ndev_p99']:.2f} deg, "
                  f"bits {np.mean([row[key(*a)] for a in ATTACKS]):.3f} ({time.perf_counter() - t0:.0f} s)", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [key(f, s) for f, s in ATTACKS]
    head = ["method", "setting", "mrms_diag", "ndev_mean", "ndev_p99", "flipped"] + names
    with open(out / "results.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(head)
        for r in rows:
            writer.writerow([r[h] if isinstance(r[h], str) else f"{r[h]:.4g}" for h in head])
    (out / "results.json").write_text(json.dumps({"meshes": [{"name": m.name, "group": m.group,
                                                             "vertices": len(m.vertices)} for m in meshes],
                                                  "attacks": names, "rows": rows}, indent=1) + "\n")
    lines = [f"{len(real)} real + {len(meshes) - len(real)} procedural meshes; raw bit accuracy of 64 bits, mean over "
             "meshes; MRMS over the diagonal and normal change (p99, deg) of the embedding.", "",
             "| method | setting | MRMS | normal p99 | folded | " + " | ".join(names) + " |",
             "|" + "---|" * (5 + len(names))]
    for r in rows:
        lines.append(f"| {r['method']} | {r['setting']} | {r['mrms_diag']:.1e} | {r['ndev_p99']:.1f} | "
                     f"{r['flipped']:.1f} | "
                     + " | ".join(f"{100 * r[n]:.0f}" for n in names) + " |")
    table = "\n".join(lines) + "\n"
    (out / "table.md").write_text(table)
    print(table)
    print(f"wrote {out / 'table.md'}, results.csv, results.json and {plot(rows, out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
