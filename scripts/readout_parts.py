"""What each term of a correlation-readout card decides, per mesh file, with no attack.

``readout="correlation"`` sums two terms per bit: the MLP on the pooled features and the batch-normalised
matched filter (per-bit shift and scale, fixed at inference). For every mesh file (default: the **real**
meshes of ``../shared/meshes``, in their unit cube as ``evaluate --meshes`` reads them) and ``--messages``
random messages, the card embeds in one pass and this prints the bit accuracy of the MLP term alone, the
normalised correlation alone, their sum (the card's logits), the raw correlation's sign (what
``readout="matched"`` reads) and the raw correlation's standard deviation over the bits, which shrinks on
dense meshes while the shift does not.

Usage::

    python scripts/readout_parts.py --ckpt_path meshwm_general_64 --out results/readout_parts.json
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torch_geometric.nn import global_mean_pool

from lit_meshwm.cards.hub import load_card
from lit_meshwm.evaluation.cases import load_mesh_files
from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.geometry.mesh import drop_degenerate, merge_by_position
from lit_meshwm.io.load import mesh_to_data
from lit_meshwm.models.features import LAPLACIAN_SCALE

TERMS = ("mlp", "normalised correlation", "card (sum)", "raw correlation")


def parts(ext, pos: torch.Tensor, edge_index: torch.Tensor) -> dict[str, torch.Tensor]:
    """The terms of ``ext``'s correlation readout ``(1, L)`` for one mesh (Laplacian signal only)."""
    adj = ext.adjacency(edge_index, pos.size(0), pos.dtype)
    batch = pos.new_zeros(pos.size(0), dtype=torch.long)
    feat = ext.vertex_features(pos, edge_index, adj)
    mlp = ext.mlp(global_mean_pool(feat, batch, size=1))
    signal = LAPLACIAN_SCALE * (pos - neighbour_mean(pos, edge_index, adj))
    raw = ext._correlate(ext.probe, feat, signal, batch, 1)
    corr = ext.corr_norm(raw)
    return dict(zip(TERMS, (mlp, corr, mlp + corr, raw)))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("meshes", nargs="*", default=["../shared/meshes"])
    p.add_argument("--ckpt_path", default="meshwm_general_64")
    p.add_argument("--messages", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("results/readout_parts.json"))
    args = p.parse_args()
    torch.set_num_threads(1)
    embedder, extractor = load_card(args.ckpt_path).build()
    embedder.eval(), extractor.eval()
    if extractor.readout != "correlation" or extractor.correlate != "laplacian":
        raise SystemExit(f"{args.ckpt_path}: needs readout='correlation', correlate='laplacian'")
    g = torch.Generator().manual_seed(args.seed)
    rows = []
    for case in load_mesh_files(args.meshes):
        merged, inverse = merge_by_position(case.vertices)  # one vertex per position, as evaluate reads it
        m = mesh_to_data(merged, drop_degenerate(inverse[case.faces]))
        acc = {t: 0.0 for t in TERMS}
        raw_std = 0.0
        with torch.no_grad():
            for _ in range(args.messages):
                msg = torch.randint(0, 2, (1, embedder.num_bits), generator=g).float()
                terms = parts(extractor, embedder(m.pos, m.edge_index, msg, face=m.face), m.edge_index)
                for t, v in terms.items():
                    acc[t] += float(((v > 0).float() == msg).float().mean()) / args.messages
                raw_std += float(terms["raw correlation"].std()) / args.messages
        rows.append({"file": case.name, "vertices": m.num_nodes, "accuracy": acc, "raw_std": raw_std})
    bn = extractor.corr_norm
    shift = float((bn.bias * (bn.running_var + bn.eps).sqrt() / bn.weight - bn.running_mean).abs().mean())
    print(f"Bit accuracy per readout term, no attack ({args.ckpt_path}, {args.messages} messages per file)")
    print("| file | vertices | " + " | ".join(TERMS) + " | raw correlation std |")
    print("|---|---|" + "---|" * (len(TERMS) + 1))
    for r in rows:
        cells = " | ".join(f"{100 * r['accuracy'][t]:.2f}" for t in TERMS)
        print(f"| {r['file']} | {r['vertices']} | {cells} | {r['raw_std']:.4f} |")
    print(f"\nThe normalisation's shift in raw-correlation units, mean over bits of |bias sigma / gain - mean|: "
          f"{shift:.4f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"ckpt_path": args.ckpt_path, "messages": args.messages, "rows": rows,
                                    "shift": shift}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
