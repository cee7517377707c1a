"""Where a card's one-pass displacement lives, by frequency band, against noise and the shape itself.

For every mesh file (default ``../shared/meshes``, each in its unit cube as ``evaluate --meshes`` reads it)
and ``--messages`` random messages, the card's embedder gives a displacement ``d``. For each band
``S^a - S^b`` (``S``: the neighbour mean, the extractor's ``band_coordinates``) the vertex RMS of the band
is printed for ``d`` (the watermark), for white Gaussian noise of ``--sigma`` per coordinate (the paper's
noise layer at its strongest) and for the mesh's own coordinates (the host, which a blind reader cannot
subtract). The ``(0, 1)`` band is the uniform Laplacian coordinates that ``correlate="laplacian"`` reads.

A second table splits ``d`` into its smooth part ``S^k d`` and the rest ``d - S^k d`` and reads each
with the card's extractor (no attack): bit accuracy, vertex RMS and l_cur of the rest alone, and of twice it.

Usage::

    python scripts/band_probe.py --ckpt_path meshwm_general_64 --out results/band_probe_general_64.json
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from lit_meshwm.cards.hub import load_card
from lit_meshwm.evaluation.cases import load_mesh_files
from lit_meshwm.geometry import mean_adjacency
from lit_meshwm.io.load import mesh_to_data
from lit_meshwm.losses.curvature import curvature_consistency
from lit_meshwm.models.extractor import band_coordinates

BANDS = [(0, 1), (1, 2), (1, 4), (2, 8), (4, 16)]


def rms(x: torch.Tensor) -> float:
    """Vertex RMS of ``(N, 3)`` vectors."""
    return float(x.norm(dim=-1).pow(2).mean().sqrt())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ckpt_path", default="meshwm_general_64")
    p.add_argument("--meshes", default="../shared/meshes")
    p.add_argument("--messages", type=int, default=4)
    p.add_argument("--sigma", type=float, default=0.03)
    p.add_argument("--smooth_steps", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("results/band_probe.json"))
    args = p.parse_args()
    torch.set_num_threads(1)
    embedder, extractor = load_card(args.ckpt_path).build()
    embedder.eval(), extractor.eval()
    g = torch.Generator().manual_seed(args.seed)
    rows = []
    for case in load_mesh_files([args.meshes]):
        m = mesh_to_data(case.vertices, case.faces)
        ei, k = m.edge_index, args.smooth_steps
        adj = mean_adjacency(ei, m.num_nodes)  # the neighbour mean S, built once per mesh
        acc: dict[str, list[float]] = {}
        band = {"watermark": [0.0] * len(BANDS), "noise": [0.0] * len(BANDS)}
        with torch.no_grad():
            host = [rms(band_coordinates(m.pos, ei, [b], adj)) for b in BANDS]
            for _ in range(args.messages):
                msg = torch.randint(0, 2, (1, embedder.num_bits), generator=g).float()
                d = embedder(m.pos, ei, msg, face=m.face) - m.pos
                noise = torch.randn(d.shape, generator=g) * args.sigma
                for i, b in enumerate(BANDS):
                    band["watermark"][i] += rms(band_coordinates(d, ei, [b], adj)) / args.messages
                    band["noise"][i] += rms(band_coordinates(noise, ei, [b], adj)) / args.messages
                rest = band_coordinates(d, ei, [(0, k)], adj)  # d - S^k d
                for name, delta in (("full", d), ("rest", rest), ("2 rest", 2 * rest)):
                    pos_w = m.pos + delta
                    bits = float(((extractor(pos_w, ei) > 0).float() == msg).float().mean())
                    l_cur = float(curvature_consistency(m.pos, pos_w, m.face, ei))
                    for key, v in (("acc", bits), ("rms", rms(delta)), ("l_cur", l_cur)):
                        acc.setdefault(f"{name} {key}", []).append(v)
        row = {"file": case.name, "vertices": len(case.vertices), "host": host, **band,
               **{key: sum(v) / len(v) for key, v in acc.items()}}
        rows.append(row)
    print(f"Band RMS ({args.ckpt_path}, {args.messages} messages; noise sigma {args.sigma}): watermark / noise / host")
    print("| file | vertices | " + " | ".join(f"S{a}-S{b}" for a, b in BANDS) + " |")
    print("|---|---|" + "---|" * len(BANDS))
    for r in rows:
        cells = [f"{w:.4f} / {n:.4f} / {h:.4f}" for w, n, h in zip(r["watermark"], r["noise"], r["host"])]
        print(f"| {r['file']} | {r['vertices']} | " + " | ".join(cells) + " |")
    print(f"\nThe displacement without its smooth part S^{args.smooth_steps} d, read with no attack: "
          "bit accuracy, vertex RMS, l_cur")
    print("| file | full d | d - S^k d | 2 (d - S^k d) |")
    print("|---|---|---|---|")
    for r in rows:
        cells = [f"{r[n + ' acc']:.3f}, {r[n + ' rms']:.4f}, {r[n + ' l_cur']:.4f}" for n in ("full", "rest", "2 rest")]
        print(f"| {r['file']} | " + " | ".join(cells) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"ckpt_path": args.ckpt_path, "messages": args.messages, "sigma": args.sigma,
                                    "smooth_steps": args.smooth_steps, "bands": BANDS, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
