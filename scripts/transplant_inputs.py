"""Start a ``"laplacian+bands"`` model from a ``"xyz+laplacian"`` card: a card of the new architecture whose
weights are the old card's, except where the input changed.

``input_features="laplacian+bands"`` (``lit_meshwm.models.features.band_scalars``) drops the coordinates
from both networks' input and adds 12 rotation-invariant band scalars. Everything past the first layers
has the old card's shapes and is copied. In the first residual block of ``F`` (both networks) the
Laplacian channels keep their weights and the band scalars' columns start at ``--init_scale`` times a
random normal; the coordinates' columns are dropped. The embedder's aggregation also read the
coordinates: those columns are dropped and the input's columns start the same way. The copy then
reads at chance (the coordinates were where the card's carriers came from, measured:
``docs/training.md``), but its deeper layers start trained. Pass the card it writes to ``fit
--model.init_args.init_from``.

    python scripts/transplant_inputs.py --ckpt_path meshwm_general_64_fold --out runs/bands_init/bands_init.yaml
"""
from __future__ import annotations

import argparse
import copy
from pathlib import Path

import torch
import yaml

from lit_meshwm.cards.hub import WEIGHTS_FORMAT, load_card, sha256_file
from lit_meshwm.io.atomic import atomic_write
from lit_meshwm.models.features import INPUT_FEATURES

FIRST = ("conv1.lin_rel.weight", "conv1.lin_root.weight", "shortcut.weight")


def transplant(old: torch.Tensor, keep: slice, new_in: int, into: slice, scale: float, gen: torch.Generator
               ) -> torch.Tensor:
    """``(out, new_in)``: ``old[:, keep]`` at columns ``into``, the rest ``scale`` times a random normal."""
    w = scale * torch.randn(old.size(0), new_in, generator=gen) / new_in**0.5
    w[:, into] = old[:, keep]
    return w


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ckpt_path", default="meshwm_general_64_fold")
    p.add_argument("--out", type=Path, default=Path("runs/bands_init/bands_init.yaml"))
    p.add_argument("--init_scale", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    card = load_card(args.ckpt_path)
    if card.model["embedder"]["init_args"].get("input_features") != "xyz+laplacian":
        raise SystemExit(f"{args.ckpt_path}: needs input_features xyz+laplacian")
    sd = card.state_dict()
    gen = torch.Generator().manual_seed(args.seed)
    n_in = INPUT_FEATURES["laplacian+bands"]
    new = dict(sd)
    for net in ("embedder", "extractor"):
        for name in FIRST:
            key = f"{net}.features.blocks.0.{name}"
            new[key] = transplant(sd[key], slice(3, 6), n_in, slice(0, 3), args.init_scale, gen)
        if net == "embedder":
            for name in FIRST:
                key = f"{net}.aggregation.0.{name}"
                old = sd[key]
                w = transplant(old, slice(3, old.size(1)), n_in + old.size(1) - 3, slice(n_in, None),
                               args.init_scale, gen)
                new[key] = w
    model = copy.deepcopy(card.model)
    for net in ("embedder", "extractor"):
        model[net]["init_args"]["input_features"] = "laplacian+bands"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    weights = args.out.with_suffix(".pt")
    atomic_write(weights, lambda tmp: torch.save({"format": WEIGHTS_FORMAT, "state_dict": new}, tmp))
    text = {"name": args.out.stem, "description": f"{args.ckpt_path} with laplacian+bands inputs (transplanted)",
            "checkpoint": weights.name, "sha256": sha256_file(weights), "num_bits": card.num_bits,
            "model": model, "message": {}, "inference": {}, "training": {"from": str(args.ckpt_path)}}
    atomic_write(args.out, lambda tmp: Path(tmp).write_text(yaml.safe_dump(text, sort_keys=False)))
    embedder, extractor = load_card(args.out).build()
    print(f"wrote {args.out} ({sum(v.numel() for v in new.values())} numbers)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
