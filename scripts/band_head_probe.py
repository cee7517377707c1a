"""What a band-pass matched filter adds to a trained card's readout, with everything else frozen.

The card's embedder and extractor are fixed. An extractor with ``correlate="laplacian+band"`` is built
from the card (its band weights start as the card's Laplacian ones, at zero gain, as ``init_from`` starts
them), and only the band filter (its weights and normalisation) is trained, with Adam, BCE and the paper's
attack layers, on the **procedural** general corpus's train split (``conf/general.yaml``; attacked meshes are
read where they lie, as ``evaluate`` reads them). Both readouts are then read on the same
embeddings and attack draws of the mesh files (default: the **real** meshes of ``../shared/meshes``), each
attack layer at its training range's end and the attack-layer mix at strengths drawn from the ranges. The
embedder is not retrained, so this measures the readout alone: what the band can read of the displacement
the card already makes.

Usage::

    python scripts/band_head_probe.py --ckpt_path meshwm_general_64 --steps 600 --out results/band_head_probe.json
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F

from lit_meshwm.attacks import Cropping, RandomAttack, paper_attacks
from lit_meshwm.attacks.base import graph_ids, replace
from lit_meshwm.cards.hub import load_card
from lit_meshwm.data.general import GeneralMeshDataModule
from lit_meshwm.evaluation.cases import load_mesh_files
from lit_meshwm.io.load import mesh_to_data
from lit_meshwm.models import MeshExtractor


def build(card_name: str):
    """The card's networks, and its extractor with a band filter (default bands) started as ``init_from`` starts it."""
    card = load_card(card_name)
    embedder, extractor = card.build()
    band = MeshExtractor(**{**card.model["extractor"]["init_args"], "correlate": "laplacian+band"})
    band.load_state_dict(extractor.state_dict(), strict=False)
    band.band_from_laplacian()
    for module in (embedder, extractor, band):
        module.eval().requires_grad_(False)
    for module in (band.band_probe, band.band_norm):
        module.requires_grad_(True)
    return embedder, extractor, band


def read(extractor: MeshExtractor, mesh) -> torch.Tensor:
    """Logits of an attacked mesh read where it lies, as ``evaluate`` reads it."""
    batch, num_graphs = graph_ids(mesh)
    return extractor(mesh.pos, mesh.edge_index, batch, num_graphs)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ckpt_path", default="meshwm_general_64")
    p.add_argument("--meshes", default="../shared/meshes")
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--batch_size", type=int, default=16)
    p.add_argument("--lr", type=float, default=1e-2)
    p.add_argument("--messages", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("results/band_head_probe.json"))
    args = p.parse_args()
    torch.manual_seed(args.seed)
    embedder, extractor, band = build(args.ckpt_path)
    dm = GeneralMeshDataModule(num_train=2000, num_val=100, num_test=100, batch_size=args.batch_size, seed=0)
    dm.setup("fit")
    layers = RandomAttack(paper_attacks())
    opt = torch.optim.Adam([*band.band_probe.parameters(), *band.band_norm.parameters()], lr=args.lr)
    step, t0 = 0, time.time()
    band.band_norm.train()
    while step < args.steps:
        for batch in dm.train_dataloader():
            msg = torch.randint(0, 2, (batch.num_graphs, embedder.num_bits)).float()
            with torch.no_grad():
                marked = embedder(batch.pos, batch.edge_index, msg, batch.batch, face=batch.face)
                attacked, _ = layers(replace(batch, pos=marked))
            loss = F.binary_cross_entropy_with_logits(read(band, attacked), msg)
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            if step % 50 == 0:
                print(f"step {step}: BCE {loss.item():.3f}, band gain {band.band_norm.weight.abs().mean().item():.3f}, "
                      f"{time.time() - t0:.0f} s", flush=True)
            if step >= args.steps:
                break
    band.band_norm.eval()
    settings = [("attack_layers", None)] + [(a.name, a) for a in paper_attacks()]
    g = torch.Generator().manual_seed(args.seed)
    rows = []
    for case in load_mesh_files([args.meshes]):
        mesh = mesh_to_data(case.vertices, case.faces)
        acc = {name: {"card": 0.0, "card+band": 0.0} for name, _ in settings}
        with torch.no_grad():
            for _ in range(args.messages):
                msg = torch.randint(0, 2, (1, embedder.num_bits), generator=g).float()
                marked = replace(mesh, pos=embedder(mesh.pos, mesh.edge_index, msg, face=mesh.face))
                for name, attack in settings:
                    if attack is None:
                        attacked, _ = layers(marked, generator=g)
                    else:
                        hardest = attack.range[0] if isinstance(attack, Cropping) else attack.range[1]
                        attacked = attack(marked, strength=hardest, generator=g)
                    for key, ext in (("card", extractor), ("card+band", band)):
                        bits = ((read(ext, attacked) > 0).float() == msg).float().mean()
                        acc[name][key] += float(bits) / args.messages
        rows.append({"file": case.name, "vertices": len(case.vertices), **acc})
    names = [n for n, _ in settings]
    print(f"\n{args.ckpt_path} frozen, band filter trained {args.steps} steps; {args.messages} messages per file; "
          "bit accuracy card / card + band")
    print("| file | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for r in rows + [{"file": "mean", **{n: {k: sum(x[n][k] for x in rows) / len(rows) for k in ("card", "card+band")}
                                          for n in names}}]:
        print(f"| {r['file']} | " + " | ".join(f"{r[n]['card']:.3f} / {r[n]['card+band']:.3f}" for n in names) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"ckpt_path": args.ckpt_path, "steps": args.steps, "lr": args.lr,
                                    "band_steps": band.band_steps, "messages": args.messages,
                                    "band_gain": band.band_norm.weight.abs().mean().item(), "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
