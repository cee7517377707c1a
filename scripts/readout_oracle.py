"""Which half of a card's matched readout an attack breaks: the learned weights or the signal they read.

The matched readout (``readout="matched"``, ``correlate="laplacian"``) reads bit ``k`` as the mean over
vertices of ``<w_k(v), r(v)>``: per-vertex weights ``w_k`` from the features of the mesh it is given, and
the signal ``r``, the mesh's uniform Laplacian coordinates. After an attack both come from the attacked
mesh. This diagnostic reads every attacked mesh five ways, through ``evaluate``'s own loop (the paper's
attack layers and grid, the same draws):

- ``card``: as ``evaluate`` does (both from the attacked mesh);
- ``clean weights``: the weights from the clean watermarked mesh, the signal from the attacked one;
- ``clean signal``: the weights from the attacked mesh, the signal from the clean watermarked one;
- ``clean xyz input`` and ``clean Laplacian input``: the weights from the features of a mixed input, one
  of its two parts (the coordinates, or the Laplacian coordinates ``"xyz+laplacian"`` adds) from the clean
  mesh and the other from the attacked one; the signal from the attacked mesh. They say which input
  channel the features lose an attack through (cards with ``input_features="xyz+laplacian"`` only).

The two oracles need the attacked mesh's vertices in the clean mesh's order: rotation, noise and smoothing
keep them; a crop does not, and is read as ``card`` in every column. An oracle is not a reader (it knows the
clean mesh); it only says where the accuracy goes.

Usage::

    python scripts/readout_oracle.py --ckpt_path meshwm_hand_64_conn --meshes ../shared/meshes/smpl_hand_lowres.obj \\
        --messages 10 --out results/readout_oracle_hand_64_conn.json
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional

import torch
from torch import Tensor
from torch_geometric.data import Data

from lit_meshwm.attacks import paper_grid
from lit_meshwm.cards.hub import load_card
from lit_meshwm.evaluation.evaluate import evaluate_method, load_mesh_files
from lit_meshwm.evaluation.methods import WatermarkMethod
from lit_meshwm.geometry.adjacency import neighbour_mean
from lit_meshwm.models.features import LAPLACIAN_SCALE

READERS = ("card", "clean weights", "clean signal", "clean xyz input", "clean Laplacian input")


class OracleReader(WatermarkMethod):
    """The card's one pass; :meth:`extract` reads with ``reader``'s mix of clean and attacked coordinates."""

    def __init__(self, embedder, extractor, reader: str):
        self.embedder, self.extractor, self.reader = embedder, extractor, reader
        self.name, self.num_bits = reader, embedder.num_bits
        self.clean: Tensor = torch.empty(0)

    @torch.no_grad()
    def embed(self, mesh: Data, msg: Tensor) -> Tensor:
        self.clean = self.embedder(mesh.pos, mesh.edge_index, msg, face=mesh.face)
        if self.reader != "card":  # the oracle's own arithmetic reproduces the card's logits
            assert torch.allclose(self.read(self.clean, self.clean, mesh.edge_index),
                                  self.extractor(self.clean, mesh.edge_index), atol=1e-5)
        return self.clean

    @torch.no_grad()
    def extract(self, mesh: Data) -> Tensor:
        if self.reader == "card" or mesh.pos.shape != self.clean.shape:
            return self.extractor(mesh.pos, mesh.edge_index)
        clean, attacked = self.clean, mesh.pos
        xyz, lap, signal = {"clean weights": (clean, clean, attacked), "clean signal": (attacked, attacked, clean),
                            "clean xyz input": (clean, attacked, attacked),
                            "clean Laplacian input": (attacked, clean, attacked)}[self.reader]
        return self.read(xyz, signal, mesh.edge_index, lap)

    def read(self, weights_pos: Tensor, signal_pos: Tensor, edge_index: Tensor,
             laplacian_pos: Optional[Tensor] = None) -> Tensor:
        """The matched readout with its weights from ``weights_pos`` and its signal from ``signal_pos``;
        ``laplacian_pos``: the features' Laplacian input from these coordinates instead (``"xyz+laplacian"``)."""
        ext = self.extractor
        adj = ext.adjacency(edge_index, weights_pos.size(0), weights_pos.dtype)
        if laplacian_pos is None or laplacian_pos is weights_pos:
            feat = ext.vertex_features(weights_pos, edge_index, adj)
        else:
            lap = laplacian_pos - neighbour_mean(laplacian_pos, edge_index, adj)
            feat = ext.features(torch.cat([weights_pos, LAPLACIAN_SCALE * lap], dim=-1), adj)
        signal = LAPLACIAN_SCALE * (signal_pos - neighbour_mean(signal_pos, edge_index, adj))
        batch = torch.zeros(weights_pos.size(0), dtype=torch.long)
        return ext._normalise(ext._correlate(ext.probe, feat, signal, batch, 1), ext.corr_norm)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ckpt_path", default="meshwm_hand_64_conn")
    p.add_argument("--meshes", default="../shared/meshes/smpl_hand_lowres.obj")
    p.add_argument("--messages", type=int, default=10)
    p.add_argument("--out", type=Path, default=Path("results/readout_oracle.json"))
    args = p.parse_args()
    torch.set_num_threads(1)
    embedder, extractor = load_card(args.ckpt_path).build()
    if (extractor.readout, extractor.correlate, extractor.frame) != ("matched", "laplacian", "world"):
        print(f"{args.ckpt_path}: needs a matched Laplacian readout in world coordinates", file=sys.stderr)
        return 2
    readers = READERS if extractor.input_features == "xyz+laplacian" else READERS[:3]
    meshes, records = load_mesh_files(args.meshes)
    meshes = [m for m in meshes for _ in range(args.messages)]
    grid = paper_grid()
    results = {r: evaluate_method(OracleReader(embedder, extractor, r), meshes, grid, progress=False) for r in readers}
    families = list(results["card"]["bit_acc"])
    print(f"{args.ckpt_path}, {len(records)} file(s) x {args.messages} messages; bit accuracy (%), one pass")
    print("| reader | " + " | ".join(families) + " | noise 0.01 / 0.02 | rotation 5 / 10 |")
    print("|---|" + "---|" * (len(families) + 2))
    for r, res in results.items():
        curve = {fam: dict((s, a) for s, a in pts) for fam, pts in res["curves"].items()}
        cells = [f"{100 * res['bit_acc'][f]:.2f}" for f in families]
        noise = f"{100 * curve['gaussian_noise'][0.01]:.1f} / {100 * curve['gaussian_noise'][0.02]:.1f}"
        rot = f"{100 * curve['rotation'][5.0]:.1f} / {100 * curve['rotation'][10.0]:.1f}"
        print(f"| {r} | " + " | ".join(cells) + f" | {noise} | {rot} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"ckpt_path": args.ckpt_path, "files": records, "messages": args.messages,
                                    "readers": {r: {"bit_acc": res["bit_acc"], "curves": res["curves"],
                                                    "l_cur": res["l_cur"], "mrms": res["mrms"]}
                                                for r, res in results.items()}}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
