"""The spectral channel on its own (no network): bits read back after each attack, the lattice coherence
that extraction uses to choose it, and the displacement it adds. Exploration aid for docs/embedding.md,
not a benchmark.

    python scripts/spectral_probe.py --steps 1.0 0.7 --out results/spectral_probe.json

Meshes: the 13 procedural round-trip meshes and the real ones in ../shared/meshes (when present), merged
and in the unit cube, each with random bits; attacks as ``meshwm attack`` applies them.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays, mixed_cases
from lit_meshwm.geometry.mesh import compact, drop_degenerate, merge_seams
from lit_meshwm.watermark.settings import SpectralSettings
from lit_meshwm.watermark.spectral import SpectralChannel

SPECTRAL_MIN_COHERENCE = SpectralSettings().min_coherence

ATTACKS = ["identity", "gaussian_noise=0.03", "smoothing=0.2", "iterated_smoothing=5", "quantization=10",
           "reordering=1", "similarity=0", "rotation=15", "crop=0.8", "simplification=0.1", "simplification=0.3"]


def merged(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = vertices.min(0), vertices.max(0)
    x = (vertices - (lo + hi) / 2) / (hi - lo).max()
    m, inverse = merge_seams(x, faces)
    pos, f, _ = compact(m, drop_degenerate(inverse[faces]))
    return pos, f


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=float, nargs="+", default=[1.0])
    p.add_argument("--max-vertices", type=int, default=20000, help="skip larger real meshes (eigensolve cost)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    meshes = mixed_cases(max_vertices=args.max_vertices)
    rng = np.random.default_rng(0)
    report = {}
    for step in args.steps:
        ch = SpectralChannel(step=step)
        rows = {a: [] for a in ATTACKS}
        rms, skipped = [], []
        for mesh in meshes:
            pos, f = merged(mesh.vertices, mesh.faces)
            bits = rng.integers(0, 2, 64)
            disp = ch.embed(pos, ch.basis(f, len(pos)), bits)
            if disp is None:
                skipped.append(mesh.name)
                continue
            rms.append((mesh.name, len(pos), float(np.sqrt((disp ** 2).sum(1).mean()))))
            for name in ATTACKS:
                family, _, strength = name.partition("=")
                spec = AttackSpec(family, float(strength) if strength else None, "")
                va, fa = attack_arrays(pos + disp, f, spec, seed=1)
                pa, ga = merged(va, fa)
                read = ch.read(pa, ch.basis(ga, len(pa)))
                acc, z = (float(((read[0] > 0) == bits).mean()), read[1]) if read else (float("nan"), float("nan"))
                rows[name].append((acc, z))
        table = {a: {"bits": float(np.nanmean([r[0] for r in v])),
                     "all_bits_right": float(np.mean([r[0] == 1.0 for r in v])),
                     "chosen": float(np.mean([r[1] >= SPECTRAL_MIN_COHERENCE for r in v])),
                     "coherence_min": float(np.nanmin([r[1] for r in v])),
                     "coherence_max": float(np.nanmax([r[1] for r in v]))} for a, v in rows.items()}
        report[str(step)] = {"attacks": table, "rms": rms, "no_layout": skipped}
        print(f"step {step}: {len(rms)} meshes ({len(skipped)} without a layout: {', '.join(skipped) or '-'}); "
              f"added vertex RMS {min(r[2] for r in rms):.4f}-{max(r[2] for r in rms):.4f} (unit cube)")
        print(f"| attack | bits % | all bits right % | coherence >= {SPECTRAL_MIN_COHERENCE:g} (read) % "
              "| coherence min-max |")
        print("|---|---|---|---|---|")
        for a, t in table.items():
            print(f"| {a} | {100 * t['bits']:.1f} | {100 * t['all_bits_right']:.0f} | {100 * t['chosen']:.0f} | "
                  f"{t['coherence_min']:.1f} - {t['coherence_max']:.1f} |")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
