"""What the default embedding costs on real mesh files, measured the way the benchmark measures it.

For every mesh file of a folder (default ``../shared/meshes``, real meshes), ``lit_meshwm.load(budget=B)``
embeds a text into the file (a faithful same-format rewrite, as ``meshwm embed``), then both files are read
back with trimesh (``process=False``) and compared in the original's own units:

- ``mrms_diag`` / ``hd_diag``: METRO-style surface distances, 20k points sampled on each surface (seed 0)
  and their closest points on the other, the larger of the two one-sided RMS / max, over the original's
  bounding-box diagonal;
- ``ndev_mean`` / ``ndev_p99`` / ``flipped``: the angle between each face's normal before and after
  (faces of zero area left out), and the faces turned by more than 90 degrees;
- ``read``: whether the text comes back from the written file (``extract`` with the key).

Usage::

    python scripts/distortion_table.py --out results/distortion_invisible/distortion.json
    python scripts/distortion_table.py --budget balanced --meshes DIR --out ...

Prints a Markdown table and writes the JSON.
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

import lit_meshwm

SUFFIXES = (".obj", ".ply", ".off", ".stl", ".glb")
GOAL = {"mrms_diag": 3e-4, "ndev_mean": 1.0, "ndev_p99": 5.0, "flipped": 0}


def _one_sided(a: trimesh.Trimesh, b: trimesh.Trimesh, n: int) -> tuple[float, float]:
    points, _ = trimesh.sample.sample_surface(a, n, seed=0)
    _, dist, _ = trimesh.proximity.closest_point(b, points)
    return float(np.sqrt((dist**2).mean())), float(dist.max())


def surface_distortion(original: Path, marked: Path, samples: int = 20000) -> dict:
    a = trimesh.load(original, force="mesh", process=False)
    b = trimesh.load(marked, force="mesh", process=False)
    diag = float(np.linalg.norm(a.bounds[1] - a.bounds[0]))
    r1, h1 = _one_sided(b, a, samples)
    r2, h2 = _one_sided(a, b, samples)
    out = {"mrms_diag": max(r1, r2) / diag, "hd_diag": max(h1, h2) / diag}
    if np.array_equal(np.asarray(a.faces), np.asarray(b.faces)):
        na, nb = a.face_normals, b.face_normals
        ok = (np.linalg.norm(na, axis=1) > 0.5) & (np.linalg.norm(nb, axis=1) > 0.5)
        angle = np.degrees(np.arccos(np.clip((na[ok] * nb[ok]).sum(1), -1.0, 1.0)))
        out.update(ndev_mean=float(angle.mean()), ndev_p99=float(np.percentile(angle, 99)),
                   flipped=int((angle > 90).sum()))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--meshes", default=str(Path(__file__).resolve().parents[2] / "shared" / "meshes"))
    p.add_argument("--budget", default="invisible", help="budget preset or MRMS fraction (default invisible)")
    p.add_argument("--message", default="ACME-0042")
    p.add_argument("--key", default="distortion-table")
    p.add_argument("--out", default="results/distortion_invisible/distortion.json")
    args = p.parse_args()
    files = sorted(f for f in Path(args.meshes).iterdir() if f.suffix.lower() in SUFFIXES)
    if not files:
        p.error(f"no mesh files in {args.meshes}")
    wm = lit_meshwm.load(budget=args.budget)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            out = Path(tmp) / f"{f.stem}_wm{f.suffix}"
            t0 = time.perf_counter()
            estimate = dict(wm.watermark(f, args.message, args.key, out=out).distortion)
            seconds = time.perf_counter() - t0
            read = wm.extract(out, args.key)
            row = {"mesh": f.name, "data": "real" if "shared" in str(f.parent) else "user folder",
                   "vertices": int(len(trimesh.load(f, force="mesh", process=False).vertices)),
                   "embed_s": seconds, "read": bool(read.ok and read.message == args.message),
                   "channel": read.channel, "estimate": estimate, **surface_distortion(f, out)}
            row["meets_goal"] = all(row.get(k) is not None and row[k] <= v for k, v in GOAL.items())
            rows.append(row)
            print(f"{f.name}: {json.dumps({k: row[k] for k in ('mrms_diag', 'ndev_mean', 'ndev_p99', 'flipped')})}",
                  flush=True)
    lines = [f"Budget {wm.budget.name} (MRMS {wm.budget.mrms}), model {wm.name}; goal: MRMS <= 3e-4 of the diagonal, "
             "normal change <= 1 deg mean and <= 5 deg at the 99th percentile, no face over 90 deg.", "",
             "| mesh | data | vertices | MRMS / diag | Hausdorff / diag | normal change mean / p99 (deg) | folded "
             "| text read back | embed (s) | meets goal |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['mesh']} | {r['data']} | {r['vertices']} | {r['mrms_diag']:.2e} | {r['hd_diag']:.2e} | "
                     f"{r['ndev_mean']:.2f} / {r['ndev_p99']:.2f} | {r['flipped']} | {'yes' if r['read'] else 'no'} | "
                     f"{r['embed_s']:.2f} | {'yes' if r['meets_goal'] else 'no'} |")
    table = "\n".join(lines) + "\n"
    print(table)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"budget": wm.budget.name, "budget_mrms": wm.budget.mrms, "model": wm.name,
                               "goal": GOAL, "rows": rows}, indent=1) + "\n")
    out.with_suffix(".md").write_text(table)
    print(f"wrote {out} and {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
