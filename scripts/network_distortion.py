"""What a card's one network pass (the paper's protocol) does to the surface: normal change and folded faces.

For every mesh file of a folder (default ``../shared/meshes``, real meshes), each in its unit cube as
``evaluate --meshes`` reads it, the card embeds one random message in one pass (``--strength``: the vertex RMS,
``--curvature_null K``: the curvature-null projection's steps, 0 = off), and ``distortion_table.py``'s
measures compare the two meshes: MRMS and HD over the diagonal, the face-normal change (mean, p99) and the
faces turned by more than 90 degrees; ``l_cur`` as ``evaluate`` computes it. ``--render`` also writes
``meshwm viz displacement`` PNGs of each file to the output folder.

Usage::

    python scripts/network_distortion.py --ckpt_path meshwm_general_64_dense --strength 0.035 --curvature_null 4 \
        --out results/network_distortion_dense_null4/distortion.json

Prints a Markdown table and writes the JSON.
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import torch
import trimesh
from distortion_table import surface_distortion  # scripts/ is on sys.path when this file is run

from lit_meshwm.cli import main as meshwm_cli
from lit_meshwm.evaluation.evaluate import load_mesh_files
from lit_meshwm.evaluation.methods import build_method
from lit_meshwm.losses import curvature_consistency


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ckpt_path", default="meshwm_general_64_dense")
    p.add_argument("--meshes", default=str(Path(__file__).resolve().parents[2] / "shared" / "meshes"))
    p.add_argument("--strength", type=float, default=None, help="vertex RMS (default: the card's)")
    p.add_argument("--curvature_null", type=int, default=None, help="projection steps (default: the card's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--render", action="store_true", help="meshwm viz displacement PNGs next to --out")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    torch.set_num_threads(1)
    method = build_method("model", args.ckpt_path)
    embedder = method.watermarker.embedder
    if args.strength is not None:
        embedder.displacement_rms = args.strength
    if args.curvature_null is not None:
        embedder.curvature_null = args.curvature_null
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    msg = torch.randint(0, 2, (1, method.num_bits), generator=torch.Generator().manual_seed(args.seed)).float()
    meshes, records = load_mesh_files(args.meshes)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for mesh, record in zip(meshes, records):
            name = Path(record["file"]).stem
            marked = method.embed(mesh, msg)
            faces = mesh.face.t().numpy()
            orig_file, wm_file = Path(tmp) / f"{name}.obj", Path(tmp) / f"{name}_wm.obj"
            trimesh.Trimesh(mesh.pos.double().numpy(), faces, process=False).export(orig_file)
            trimesh.Trimesh(marked.double().numpy(), faces, process=False).export(wm_file)
            row = {"mesh": Path(record["file"]).name, "data": "real" if "shared" in record["file"] else "user folder",
                   "faces": int(faces.shape[0]), **surface_distortion(orig_file, wm_file),
                   "l_cur": float(curvature_consistency(mesh.pos.double(), marked.double(), mesh.face,
                                                        mesh.edge_index))}
            row["flipped_fraction"] = row["flipped"] / row["faces"]
            rows.append(row)
            if args.render:
                title = (f"{args.ckpt_path}, strength {embedder.displacement_rms}, "
                         f"curvature_null {embedder.curvature_null}")
                meshwm_cli(["viz", "displacement", str(orig_file), str(wm_file), "--out",
                            str(out.parent / f"{name}.png"), "--flat", "--size", "1000x450", "--title", title])
    settings = {"ckpt_path": args.ckpt_path, "strength": embedder.displacement_rms,
                "curvature_null": embedder.curvature_null, "seed": args.seed, "unit_cube": True}
    out.write_text(json.dumps({"settings": settings, "rows": rows}, indent=2))
    print(f"`{args.ckpt_path}`, strength {embedder.displacement_rms}, curvature_null {embedder.curvature_null}, "
          "one message, unit cube\n")
    print("| mesh | faces | MRMS / diag | HD / diag | l_cur | normal change mean / p99 (deg) | folded faces |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['mesh']} | {r['faces']} | {r['mrms_diag']:.4f} | {r['hd_diag']:.4f} | {r['l_cur']:.4f} | "
              f"{r['ndev_mean']:.1f} / {r['ndev_p99']:.1f} | {r['flipped']} ({100 * r['flipped_fraction']:.2f} %) |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
