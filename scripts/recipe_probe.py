"""Quick recipe comparison on the (procedural) Hand stand-in: a plain training loop for a fixed number of steps,
then per-attack validation bit accuracy. Exploration aid for docs/training.md, not a benchmark.

    python scripts/recipe_probe.py --steps 300 --batch 16 --lr 1e-3 --residual --msg-loss bce
"""
from __future__ import annotations

import argparse
import json
import time

import torch
from torch_geometric.loader import DataLoader

from lit_meshwm.attacks import RandomAttack, paper_attacks
from lit_meshwm.data import HandDataModule
from lit_meshwm.data.general import GeneralMeshDataModule
from lit_meshwm.losses import WatermarkLoss
from lit_meshwm.metrics import bit_accuracy
from lit_meshwm.models import MeshEmbedder, MeshExtractor, Watermarker


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--residual", action="store_true")
    p.add_argument("--offset-scale", type=float, default=1.0)
    p.add_argument("--msg-loss", default="mse")
    p.add_argument("--w-vertex", type=float, default=5.0)
    p.add_argument("--w-curvature", type=float, default=1.0)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--message-mode", default="concat", choices=["concat", "carrier"])
    p.add_argument("--input-features", default="xyz", choices=["xyz", "xyz+laplacian", "invariant", "laplacian+bands"])
    p.add_argument("--readout", default="mean", choices=["mean", "correlation", "matched"])
    p.add_argument("--correlate", default="laplacian", choices=["laplacian", "laplacian+xyz"])
    p.add_argument("--displacement-rms", type=float, default=None)
    p.add_argument("--frame", default="world", choices=["world", "principal", "local"],
                   help="local: also --input-features invariant")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--warmup", type=int, default=0, help="steps without attacks")
    p.add_argument("--no-attacks", action="store_true")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--data", default="hand", choices=["hand", "hand-connectivity"],
                   help="hand: the Hand stand-in (one connectivity, canonical pose); hand-connectivity: the data "
                        "of conf/recipes/hand_connectivity.yaml (random poses and orientations, mostly remeshed)")
    p.add_argument("--out", default=None)
    args = p.parse_args()
    torch.manual_seed(args.seed)
    if args.data == "hand":
        dm = HandDataModule(num_train=1554, batch_size=args.batch)
    else:
        dm = GeneralMeshDataModule(families=["hand"], num_train=2000, num_val=50, num_test=100, min_vertices=500,
                                   max_vertices=3000, batch_size=args.batch)
    dm.setup()
    train = DataLoader(dm.splits["train"], batch_size=args.batch, shuffle=True, drop_last=True)
    val = DataLoader(dm.splits["val"], batch_size=50)
    if args.threads:
        torch.set_num_threads(args.threads)
    emb = MeshEmbedder(hidden_channels=args.hidden, residual=args.residual, offset_scale=args.offset_scale,
                       message_mode=args.message_mode, input_features=args.input_features,
                       displacement_rms=args.displacement_rms, frame=args.frame)
    ext = MeshExtractor(hidden_channels=args.hidden, input_features=args.input_features, readout=args.readout,
                        correlate=args.correlate, frame=args.frame)
    attacks = RandomAttack(paper_attacks())
    wm = Watermarker(emb, ext, None if args.no_attacks else attacks)
    loss_fn = WatermarkLoss(w_vertex=args.w_vertex, w_curvature=args.w_curvature, msg_loss=args.msg_loss)
    opt = torch.optim.Adam(wm.parameters(), lr=args.lr)
    step, t0 = 0, time.time()
    while step < args.steps:
        for batch in train:
            msg = torch.randint(0, 2, (batch.num_graphs, 64)).float()
            out = wm(batch, msg, attack=None if step < args.warmup else "configured")
            losses = loss_fn(out["msg_logits"], msg, batch.pos, out["pos_w"], batch.face, batch.edge_index)
            opt.zero_grad()
            losses["loss"].backward()
            opt.step()
            step += 1
            if step % 50 == 0:
                acc = float(bit_accuracy(out["msg_logits"].detach(), msg))
                print(f"step {step} loss {float(losses['loss']):.4f} acc {acc:.3f}"
                      f" l_m {float(losses['loss_vertex']):.5f} {time.time() - t0:.0f}s", flush=True)
            if step >= args.steps:
                break
    wm.eval()
    res = {}
    with torch.no_grad():
        batch = next(iter(val))
        g = torch.Generator().manual_seed(0)
        msg = torch.randint(0, 2, (batch.num_graphs, 64), generator=g).float()
        pos_w = wm.embed(batch, msg)
        mesh_w = batch.clone()
        mesh_w.pos = pos_w
        for a in paper_attacks():
            res[a.name] = float(bit_accuracy(wm.extract(a(mesh_w, generator=g)), msg))
        res["disp_rms"] = float((pos_w - batch.pos).pow(2).sum(-1).mean().sqrt())
    res["mix"] = sum(res[a.name] for a in paper_attacks()) / 5
    res["train_s"] = time.time() - t0
    print(json.dumps({"args": vars(args), **res}))
    if args.out:
        with open(args.out, "a") as f:
            f.write(json.dumps({"args": vars(args), **res}) + "\n")


if __name__ == "__main__":
    main()
