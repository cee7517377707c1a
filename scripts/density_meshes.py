"""The same shapes at other vertex densities: Loop subdivisions and quadric simplifications of mesh files.

For every input mesh (default: the **real** meshes of ``../shared/meshes``) this writes, into ``--out``
(a new folder; inputs are never overwritten), the mesh itself, ``--loop`` levels of Loop subdivision
(``{stem}_loop{k}.obj``: about 4x the vertices per level, the shape slightly smoothed) and a quadric
simplification to each ``--vertices`` target below its own count (``{stem}_{n}v.obj``). ``evaluate
--meshes OUT`` then reads one card on one shape at several densities, which separates what the vertex
count costs from what the shape costs.

Usage::

    python scripts/density_meshes.py --out results/density_meshes
    python -m lit_meshwm evaluate --meshes results/density_meshes --messages 4 --ckpt_path meshwm_general_64 \\
        --attacks paper --out results/density_general_64
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import trimesh

from lit_meshwm.attacks.topology import simplify_with_map
from lit_meshwm.evaluation.cases import load_mesh_files
from lit_meshwm.geometry.mesh import drop_degenerate, merge_by_position


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("meshes", nargs="*", default=["../shared/meshes"], help="mesh files or folders")
    p.add_argument("--out", type=Path, required=True, help="a folder to create (must not exist or be empty)")
    p.add_argument("--loop", type=int, default=2, help="Loop subdivision levels of meshes under --max_loop")
    p.add_argument("--max_loop", type=int, default=4000, help="subdivide only meshes with fewer vertices")
    p.add_argument("--vertices", type=int, nargs="*", default=[3000], help="simplification targets")
    args = p.parse_args()
    if args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())):
        print(f"{args.out}: exists and is not an empty folder; give a new folder", file=sys.stderr)
        return 2
    cases = load_mesh_files(args.meshes)
    args.out.mkdir(parents=True, exist_ok=True)
    for case in cases:
        v, inverse = merge_by_position(case.vertices)  # one vertex per position (UV seams), as evaluate reads it
        f = drop_degenerate(inverse[case.faces])
        outputs = {case.name: (v, f)}
        if len(v) < args.max_loop:
            for k in range(1, args.loop + 1):
                outputs[f"{case.name}_loop{k}"] = trimesh.remesh.subdivide_loop(v, f, iterations=k)
        for n in args.vertices:
            if n < len(v):
                sv, sf, _ = simplify_with_map(v, f, 1.0 - n / len(v), with_map=False)
                outputs[f"{case.name}_{n}v"] = (sv, sf)
        for name, (ov, of) in outputs.items():
            trimesh.Trimesh(np.asarray(ov), np.asarray(of), process=False).export(args.out / f"{name}.obj")
            print(f"{name}: {len(ov)} vertices")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
