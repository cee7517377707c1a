"""Can a card's extractor learn weights that turn with the mesh, with its embedder frozen?

``scripts/readout_oracle.py`` found that rotation is lost in the matched readout's weights: read with the
weights of the unrotated mesh, a 15-degree rotation costs almost nothing. This probe fine-tunes a copy of
the card's extractor (every parameter; BatchNorm statistics frozen, so the readout stays the card's
function of its features) with the card's embedder fixed, on the **procedural** general corpus's train
split (``conf/general.yaml``), with Adam and

    BCE(logits of the attacked mesh) + ``--w_equivariance`` * |w(R x) - R w_card(x)|^2 / |w_card(x)|^2

where ``x`` is the watermarked mesh, ``R`` a rotation with per-axis angles ~U[-``--degrees``, ``--degrees``],
``w`` the copy's per-vertex weights and ``w_card`` the frozen card's (the teacher). The card and the copy
are then read on the same embeddings and attack draws of the mesh files (default: the **real** meshes of
``../shared/meshes``) through ``evaluate``'s own loop (the paper's attack layers and grid).

Usage::

    python scripts/equivariant_weights_probe.py --ckpt_path meshwm_general_64_dense --steps 600 \\
        --out results/equivariant_weights_probe.json
"""
from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import Tensor

from lit_meshwm.attacks import RandomAttack, paper_attacks, paper_grid
from lit_meshwm.attacks.base import graph_ids, replace
from lit_meshwm.attacks.geometric import DEG, rotation_matrices
from lit_meshwm.cards.hub import load_card
from lit_meshwm.data.general import GeneralMeshDataModule
from lit_meshwm.evaluation.evaluate import evaluate_method, load_mesh_files
from lit_meshwm.evaluation.methods import WatermarkMethod
from lit_meshwm.models import MeshExtractor


def vertex_weights(extractor: MeshExtractor, pos: Tensor, edge_index: Tensor) -> Tensor:
    """The matched readout's per-vertex weights ``(N, L, 3)``, as its forward computes them."""
    adj = extractor.adjacency(edge_index, pos.size(0), pos.dtype)
    return extractor.probe(extractor.vertex_features(pos, edge_index, adj)).view(-1, extractor.num_bits, 3)


class Frozen(WatermarkMethod):
    """The card's embedder, read by ``extractor``."""

    def __init__(self, embedder, extractor, name: str):
        self.embedder, self.extractor, self.name, self.num_bits = embedder, extractor, name, embedder.num_bits

    @torch.no_grad()
    def embed(self, mesh, msg):
        return self.embedder(mesh.pos, mesh.edge_index, msg, face=mesh.face)

    @torch.no_grad()
    def extract(self, mesh):
        batch, num_graphs = graph_ids(mesh)
        return self.extractor(mesh.pos, mesh.edge_index, batch, num_graphs)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ckpt_path", default="meshwm_general_64_dense")
    p.add_argument("--meshes", default="../shared/meshes")
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--batch_size", type=int, default=16)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--w_equivariance", type=float, default=1.0)
    p.add_argument("--degrees", type=float, default=15.0)
    p.add_argument("--messages", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("results/equivariant_weights_probe.json"))
    args = p.parse_args()
    torch.manual_seed(args.seed)
    embedder, card = load_card(args.ckpt_path).build()
    if (card.readout, card.correlate, card.frame) != ("matched", "laplacian", "world"):
        raise SystemExit(f"{args.ckpt_path}: needs a matched Laplacian readout in world coordinates")
    for module in (embedder, card):
        module.eval().requires_grad_(False)
    student = copy.deepcopy(card).requires_grad_(True)  # eval mode: BatchNorm statistics stay the card's
    dm = GeneralMeshDataModule(num_train=2000, num_val=100, num_test=100, batch_size=args.batch_size, seed=0)
    dm.setup("fit")
    layers = RandomAttack(paper_attacks())
    opt = torch.optim.Adam(student.parameters(), lr=args.lr)
    step, t0, log = 0, time.time(), []
    while step < args.steps:
        for batch in dm.train_dataloader():
            msg = torch.randint(0, 2, (batch.num_graphs, embedder.num_bits)).float()
            with torch.no_grad():
                marked = replace(batch, pos=embedder(batch.pos, batch.edge_index, msg, batch.batch, face=batch.face))
                attacked, _ = layers(marked)
                angles = (2 * torch.rand(batch.num_graphs, 3) - 1) * args.degrees * DEG
                rot = rotation_matrices(angles)[batch.batch]  # (N, 3, 3)
                turned = torch.einsum("nij,nj->ni", rot, marked.pos)
                target = torch.einsum("nij,nlj->nli", rot, vertex_weights(card, marked.pos, batch.edge_index))
            b, g = graph_ids(attacked)
            bce = F.binary_cross_entropy_with_logits(student(attacked.pos, attacked.edge_index, b, g), msg)
            equi = (vertex_weights(student, turned, batch.edge_index) - target).pow(2).mean() / target.pow(2).mean()
            loss = bce + args.w_equivariance * equi
            opt.zero_grad()
            loss.backward()
            opt.step()
            step += 1
            if step % 25 == 0:
                log.append({"step": step, "bce": bce.item(), "equivariance": equi.item(), "s": time.time() - t0})
                print(f"step {step}: BCE {bce.item():.3f}, equivariance {equi.item():.3f}, {time.time() - t0:.0f} s",
                      flush=True)
            if step >= args.steps:
                break
    meshes, records = load_mesh_files(args.meshes)
    meshes = [m for m in meshes for _ in range(args.messages)]
    results = {name: evaluate_method(Frozen(embedder, ext, name), meshes, paper_grid(), progress=False)
               for name, ext in (("card", card), ("fine-tuned", student))}
    families = list(results["card"]["bit_acc"])
    print(f"\n{args.ckpt_path}, embedder frozen, extractor fine-tuned {args.steps} steps (w_equivariance "
          f"{args.w_equivariance}); {len(records)} file(s) x {args.messages} messages; bit accuracy (%)")
    print("| extractor | " + " | ".join(families) + " | rotation 5 / 10 / 30 |")
    print("|---|" + "---|" * (len(families) + 1))
    for name, res in results.items():
        curve = {float(s): float(a) for s, a in res["curves"]["rotation"]}
        print(f"| {name} | " + " | ".join(f"{100 * res['bit_acc'][f]:.2f}" for f in families)
              + f" | {100 * curve[5.0]:.1f} / {100 * curve[10.0]:.1f} / {100 * curve[30.0]:.1f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()}, "files": records, "log": log,
                                    "results": {n: {"bit_acc": r["bit_acc"], "curves": r["curves"]}
                                                for n, r in results.items()}}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
