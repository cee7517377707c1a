"""Ship a trained checkpoint as a model card in the package (``lit_meshwm/cards/<name>.{pt,yaml}``).

The card records the ``evaluate`` metrics of the held-out test split (from ``metrics.json``), how the
model was trained, and the inference settings of the API; ``lit_meshwm.load(name)`` then finds it.

    python scripts/ship_card.py runs/hand_v2/.../best-epoch=..-step=...ckpt meshwm_hand_64 \
        --metrics results/hand_v2/metrics.json --command "python -m lit_meshwm fit ..." \
        --time "55 min (5123 steps of 16 meshes)" --data "procedural Hand stand-in ..." \
        --description "..." [--inference normalization=moments --inference moments_radius=0.34] \
        [--csv runs/.../metrics.csv --csv_out docs/runs/meshwm_hand_64_metrics.csv]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
from pathlib import Path

import yaml

from lit_meshwm.cards.hub import export_card
from lit_meshwm.watermark.settings import Settings

CARDS = Path(__file__).resolve().parents[1] / "lit_meshwm" / "cards"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("ckpt")
    p.add_argument("name")
    p.add_argument("--metrics", required=True, help="metrics.json written by python -m lit_meshwm evaluate")
    p.add_argument("--command", required=True, help="the exact training command")
    p.add_argument("--time", required=True, help="training time and steps")
    p.add_argument("--data", required=True, help="training data")
    p.add_argument("--hardware", default="2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), no GPU")
    p.add_argument("--description", required=True)
    p.add_argument("--inference", action="append", default=[], metavar="KEY=VALUE", help="API settings (YAML values)")
    p.add_argument("--csv", default=None, help="the run's per-epoch metrics.csv, copied to --csv_out")
    p.add_argument("--csv_out", default=None)
    p.add_argument("--out_dir", default=str(CARDS))
    args = p.parse_args()
    m = json.loads(Path(args.metrics).read_text())
    keys = ("hd", "hd_vertex", "mrms", "l_cur", "snr_db", "bit_acc")
    metrics = {k: m[k] for k in keys if k in m}
    metrics["evaluated_on"] = (f"{m['config']} test split ({m['num_meshes']} {m['data_source']} meshes), "
                               f"python -m lit_meshwm evaluate, seed {m['seed']}")
    training = {"command": args.command, "data": args.data, "time": args.time, "hardware": args.hardware}
    if args.csv:
        shutil.copyfile(args.csv, args.csv_out)
        training["per_epoch_metrics"] = args.csv_out
    overrides = {}
    for item in args.inference:
        key, _, value = item.partition("=")
        overrides[key] = yaml.safe_load(value)
    # every setting written out, so the card leaves nothing to a default that may change (tests/test_settings.py)
    codec = {"ecc_symbols": None, "alphabet": None}  # the message code's defaults (the card's message section)
    inference = {k: v for k, v in Settings.from_flat(**overrides).flat().items() if k not in codec}
    inference["budget"] = inference["budget"].name
    inference["refine"] = dataclasses.asdict(inference["refine"])
    print(export_card(args.ckpt, args.name, args.out_dir, metrics=metrics, training=training, inference=inference,
                      message=codec, description=args.description))


if __name__ == "__main__":
    main()
