"""``python -m lit_meshwm sweep``: run an ablation sweep (:mod:`lit_meshwm.evaluation.sweep`) and write its
report (:mod:`lit_meshwm.evaluation.sweep_report`)."""
from __future__ import annotations

import argparse
import logging
import shlex
import signal
import threading
from pathlib import Path
from typing import Optional

from lit_meshwm.evaluation import sweep as harness
from lit_meshwm.evaluation.sweep import (
    SweepFileError,
    _is_main_node,
    _last_checkpoint,
    evaluate_argv,
    fit_command,
    load_sweep,
    run_one,
)
from lit_meshwm.evaluation.sweep_report import _wandb_log, wandb_config, write_report

log = logging.getLogger("lit_meshwm.evaluation.sweep")


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m lit_meshwm sweep", description=harness.__doc__.split("\n\n")[0])
    p.add_argument("sweep_file", help="sweep YAML (e.g. conf/sweeps/ablations.yaml)")
    p.add_argument("--out", default=None, help="output folder (default: the file's 'out', else runs/sweeps/<name>)")
    p.add_argument("--dry_run", action="store_true", help="print each run's state and fit command, run nothing")
    p.add_argument("--export_wandb", metavar="FILE", help="write an equivalent W&B sweep config and exit")
    p.add_argument("--variant", default=None, help="run only these variants (comma-separated)")
    p.add_argument("--seed", type=int, default=None, help="run only this seed")
    p.add_argument("--report_only", action="store_true", help="rewrite table.md / results.csv / plots, run nothing")
    p.add_argument("--wandb_log", action="store_true", help="log each finished run's metrics to W&B (for agents)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="PATH=VALUE",
                   help="edit the sweep file on the fly, repeatable, in order: PATH is a dotted key path, VALUE is "
                        "YAML; PATH+=VALUE appends to a list. E.g. --set budget.max_steps=3, "
                        "--set 'budget={max_steps: 3}' (replaces the whole budget), --set evaluate.limit=2, "
                        "--set overrides+=data.init_args.num_train=24 (one more training override for every variant), "
                        "--set variants.paper.overrides+=KEY=VALUE (see docs/ablations.md)")
    args = p.parse_args(argv)
    sweep = load_sweep(args.sweep_file, out=args.out, check_paths=not (args.dry_run or args.export_wandb),
                       sets=args.sets)
    if args.export_wandb:
        import yaml

        Path(args.export_wandb).parent.mkdir(parents=True, exist_ok=True)
        Path(args.export_wandb).write_text(yaml.safe_dump(wandb_config(sweep), sort_keys=False))
        log.info("W&B sweep config -> %s (wandb sweep %s; then wandb agent <id>)", args.export_wandb,
                 args.export_wandb)
        return 0
    variants = sweep.variants
    if args.variant:
        wanted = args.variant.split(",")
        unknown = [w for w in wanted if w not in {v.name for v in variants}]
        if unknown:
            raise SweepFileError(sweep.path, f"--variant {unknown}: not in the sweep "
                                             f"(variants: {[v.name for v in variants]})")
        variants = [v for v in variants if v.name in wanted]
    seeds = [args.seed] if args.seed is not None else sweep.seeds
    cells = [(v, s) for v in variants for s in seeds]
    if args.dry_run:
        for i, (v, s) in enumerate(cells, 1):
            run = sweep.run_dir(v, s)
            last = _last_checkpoint(run) if run.is_dir() else None
            state = "done" if (run / "done.json").is_file() else (f"resume {last}" if last else "new")
            missing = [c for c in v.base + v.overlays + [v.evaluate["config"]] if not Path(c).is_file()]
            print(f"[{i}/{len(cells)}] {v.name} seed {s}: {state}" + (f"  MISSING {missing}" if missing else ""))
            print("  " + shlex.join(fit_command(sweep, v, s, resume=last)))
            print("  evaluate " + shlex.join(evaluate_argv(v, "<best checkpoint>", run / "eval")))
        return 0
    if args.report_only:
        write_report(sweep)
        log.info("report -> %s", sweep.out / "table.md")
        return 0
    sweep.out.mkdir(parents=True, exist_ok=True)
    previous_sigterm = None
    if threading.current_thread() is threading.main_thread():
        previous_sigterm = signal.signal(signal.SIGTERM, _raise_on_sigterm)
    handler = logging.FileHandler(sweep.out / "sweep.log")
    handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
    logging.getLogger("lit_meshwm").addHandler(handler)
    if logging.getLogger("lit_meshwm").getEffectiveLevel() > logging.INFO:
        logging.getLogger("lit_meshwm").setLevel(logging.INFO)
    try:
        log.info("sweep %s: %d variants x %d seeds = %d runs -> %s", sweep.name, len(variants), len(seeds),
                 len(cells), sweep.out)
        failed = []
        for i, (v, s) in enumerate(cells, 1):
            record = run_one(sweep, v, s, tag=f"[{i}/{len(cells)}]")
            if record is None and _is_main_node():
                failed.append(f"{v.name}/seed{s}")
            elif record is not None and args.wandb_log:
                _wandb_log(sweep, v, s)
        if _is_main_node():
            write_report(sweep)
            log.info("sweep %s: table -> %s%s", sweep.name, sweep.out / "table.md",
                     f"; failed: {', '.join(failed)} (rerun the same command to retry)" if failed else "")
        return 1 if failed else 0
    finally:
        logging.getLogger("lit_meshwm").removeHandler(handler)
        handler.close()
        if previous_sigterm is not None:
            signal.signal(signal.SIGTERM, previous_sigterm)


def _raise_on_sigterm(signum, frame) -> None:
    raise SystemExit(128 + signum)
