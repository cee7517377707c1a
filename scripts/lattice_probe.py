"""The coordinate-lattice channel on its own (no network): bits read back after each attack, how often it
is read at all, what it adds to the mesh, and whether unmarked meshes are ever read. Exploration aid for
docs/embedding.md, not a benchmark.

    python scripts/lattice_probe.py --out results/lattice_probe/probe.json

Meshes: the 13 procedural round-trip meshes and the real ones in ../shared/meshes (when present), in their
own units, each with random bits; attacks as ``meshwm attack`` applies them (in the unit cube, put back in
the mesh's units). Unmarked: every mesh as it is, and moved by random similarity transforms.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays, mixed_cases
from lit_meshwm.evaluation.roundtrip import mesh_distortion
from lit_meshwm.watermark.lattice import LatticeChannel

ATTACKS = ["identity", "crop=0.8", "crop=0.5", "simplification=0.1", "simplification=0.3", "simplification=0.5",
           "subdivision_midpoint=1", "subdivision_loop=1", "reordering=1", "uniform_noise=0.0005", "quantization=11",
           "gaussian_noise=0.03", "smoothing=0.2", "rotation=15", "similarity=0"]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--out", default=None)
    p.add_argument("--similar", type=int, default=20, help="random similarity transforms of each unmarked mesh")
    args = p.parse_args()
    meshes = mixed_cases()
    ch = LatticeChannel()
    rng = np.random.default_rng(0)
    rows = {a: [] for a in ATTACKS}
    added, unmarked_reads, unmarked_tries = [], 0, 0
    for mesh in meshes:
        v, f = np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
        bits = rng.integers(0, 2, 64)
        w = ch.embed(v, f, bits)
        added.append({"mesh": mesh.name, "vertices": len(v), "exponent": ch.exponent(v, f),
                      **mesh_distortion(v, w, f)})
        for name in ATTACKS:
            family, _, strength = name.partition("=")
            va, fa = attack_arrays(w, f, AttackSpec(family, float(strength) if strength else None, ""), seed=1)
            read = ch.read(va, fa)
            rows[name].append(None if read is None else (float(((read.logits > 0) == bits).mean()), read.coherence))
        for i in range(1 + args.similar):  # unmarked: as it is, then turned, scaled and moved at random
            x = v
            if i:
                q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
                x = v @ q * rng.uniform(0.1, 10.0) + rng.uniform(-100, 100, 3)
            unmarked_tries += 1
            found = ch.read(x, f)
            unmarked_reads += found is not None
    table = {}
    for a, v in rows.items():
        got = [r for r in v if r is not None]
        table[a] = {"read": len(got) / len(v), "bits": float(np.mean([r[0] for r in got])) if got else None,
                    "all_bits_right": float(np.mean([r is not None and r[0] == 1.0 for r in v])),
                    "coherence_min": min((r[1] for r in got), default=None)}
    rms = [a["rms"] for a in added]
    lcur = [a["l_cur"] for a in added]
    print(f"{len(meshes)} meshes; added vertex RMS {min(rms):.2e}-{max(rms):.2e} and l_cur {min(lcur):.2e}-"
          f"{max(lcur):.2e} (unit cube of the original); unmarked meshes read: {unmarked_reads} of {unmarked_tries}")
    print("| attack | read % | bits % (when read) | all 64 right % | coherence min (when read) |")
    print("|---|---|---|---|---|")
    for a, t in table.items():
        bits = "-" if t["bits"] is None else f"{100 * t['bits']:.1f}"
        zmin = "-" if t["coherence_min"] is None else f"{t['coherence_min']:.0f}"
        print(f"| {a} | {100 * t['read']:.0f} | {bits} | {100 * t['all_bits_right']:.0f} | {zmin} |")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"attacks": table, "added": added, "unmarked_reads": unmarked_reads,
                                              "unmarked_tries": unmarked_tries}, indent=1))


if __name__ == "__main__":
    main()
