"""A sweep's results: per-run metrics, the comparison table (``table.md``, ``results.csv``), robustness
and loss curves, and the wandb summary; :func:`write_report` writes them all for
:mod:`lit_meshwm.evaluation.sweep`.
"""
from __future__ import annotations

import csv
import json
import logging
import math
import re
import shlex
import statistics
from pathlib import Path
from typing import Any, Optional, Sequence

from lit_meshwm.evaluation.sweep import LOSS_KEYS, Sweep, Variant, _as_list

log = logging.getLogger(__name__)

__all__ = ["collect", "plot_curves", "plot_loss_curves", "run_metrics", "table_md", "wandb_config", "write_report",
           "write_results_csv"]


def _point(curve: list, strength: float) -> float:
    for s, a in curve:
        if math.isclose(float(s), float(strength), rel_tol=1e-6, abs_tol=1e-9):
            return float(a)
    return math.nan


def run_metrics(sweep: Sweep, variant: Variant, seed: int) -> Optional[dict]:
    """The flat metrics of one finished run (``None`` if it has no ``done.json``)."""
    run = sweep.run_dir(variant, seed)
    if not (run / "done.json").is_file() or not (run / "eval" / "metrics.json").is_file():
        return None
    done = json.loads((run / "done.json").read_text())
    m = json.loads((run / "eval" / "metrics.json").read_text())
    row: dict[str, Any] = {f"bit_acc_{k}": float(v) for k, v in m["bit_acc"].items()}
    for family, strengths in (variant.evaluate.get("points") or {}).items():
        for s in _as_list(strengths, sweep.path, "points"):
            row[f"bit_acc_{family}@{s:g}"] = _point(m["curves"].get(family, []), s)
    row.update({k: float(m[k]) for k in ("hd", "mrms", "l_cur")})
    row.update(train_time_s=float(done["train_time_s"]), steps=float(done["steps"]))
    row["_curves"] = m["curves"]
    row["_eval"] = {k: m.get(k) for k in ("dataset", "data_source", "num_meshes", "num_bits", "config")}
    return row


def _mean_std(values: list[float]) -> tuple[float, float]:
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return math.nan, math.nan
    return statistics.fmean(values), (statistics.stdev(values) if len(values) > 1 else math.nan)


def collect(sweep: Sweep) -> list[dict]:
    """One summary per variant: ``metrics`` (name -> (mean, std) over seeds), ``curves`` (mean), status."""
    rows = []
    for v in sweep.variants:
        runs = [r for r in (run_metrics(sweep, v, s) for s in sweep.seeds) if r is not None]
        keys = [k for k in (runs[0] if runs else {}) if not k.startswith("_")]
        metrics = {k: _mean_std([r.get(k, math.nan) for r in runs]) for k in keys}
        curves: dict[str, list[list[float]]] = {}
        for family in (runs[0]["_curves"] if runs else {}):
            pts = runs[0]["_curves"][family]
            curves[family] = [[s, _mean_std([_point(r["_curves"].get(family, []), s) for r in runs])[0]]
                              for s, _ in pts]
        status = "ok" if len(runs) == len(sweep.seeds) else ("missing" if not runs else
                                                              f"{len(runs)}/{len(sweep.seeds)} seeds")
        failures = []
        for s in sweep.seeds:
            f = sweep.run_dir(v, s) / "failed.json"
            if f.is_file():
                err = json.loads(f.read_text())
                failures.append(f"seed {s}: {err['stage']} failed ({err['reason']})")
        if failures:
            status = "; ".join(failures)
        rows.append({"variant": v, "n": len(runs), "status": status, "metrics": metrics, "curves": curves,
                     "eval": runs[0]["_eval"] if runs else {}})
    return rows


def _fmt(mean: float, std: float, pct: bool, digits: int) -> str:
    if math.isnan(mean):
        return "n/a"
    scale = 100.0 if pct else 1.0
    s = f"{scale * mean:.{digits}f}"
    return s if math.isnan(std) else f"{s} ± {scale * std:.{digits}f}"


def write_results_csv(path: Path, rows: list[dict]) -> None:
    """``results.csv``: one row per variant, each metric's mean and std over seeds (fractions, not %)."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r["metrics"] if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "label", "group", "n_seeds", "status", *keys, *(f"{k}_std" for k in keys)])
        for r in rows:
            m = r["metrics"]
            vals = [m.get(k, (math.nan, math.nan)) for k in keys]
            w.writerow([r["variant"].name, r["variant"].label, r["variant"].group, r["n"], r["status"],
                        *("" if math.isnan(a) else f"{a:.6g}" for a, _ in vals),
                        *("" if math.isnan(b) else f"{b:.6g}" for _, b in vals)])


def table_md(sweep: Sweep, rows: list[dict], images: Sequence[str]) -> str:
    """The comparison table (accuracy in %, mean ± std over seeds) with the sweep's settings."""
    acc_keys: list[str] = []
    for r in rows:
        acc_keys += [k for k in r["metrics"] if k.startswith("bit_acc_") and k not in acc_keys]
    ev: dict = next((r["eval"] for r in rows if r["eval"]), {})
    budget = ", ".join(f"{k} {v}" for k, v in sweep.budget.items())
    lines = [f"# Sweep `{sweep.name}` ({sweep.path})", ""]
    if sweep.description:
        lines += [sweep.description.strip(), ""]
    lines += [
        f"- Budget per run (the same for every variant): {budget}; seeds: {sweep.seeds}.",
        f"- Evaluated on: {', '.join(sorted({Path(v.evaluate['config']).name for v in sweep.variants}))} "
        f"({ev.get('data_source', '?')} data, {ev.get('num_meshes', '?')} test meshes, L = {ev.get('num_bits', '?')}); "
        "accuracy = bit accuracy (%), `attack_layers` = mean over the five training attack layers at strengths "
        "drawn from their ranges, a family name = that attack at its training strength, `family@s` = at strength s.",
        "- HD: symmetric surface Hausdorff; MRMS: max one-sided RMS surface distance (unit cube); l_cur: curvature "
        "consistency; train time: the Timer's training time (max_time budgets) or the fit's wall time.",
        "",
    ]
    with_group = any(r["variant"].group for r in rows)
    with_expect = any(r["variant"].expect for r in rows)
    with_paper = any(r["variant"].paper for r in rows)
    head = (["group"] if with_group else []) + ["variant"] + [k[len("bit_acc_"):] for k in acc_keys] + \
        ["HD", "MRMS", "l_cur", "train time (s)", "steps", "seeds"] + (["paper"] if with_paper else []) + \
        (["paper's direction"] if with_expect else [])
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        v = r["variant"]
        m: dict[str, tuple[float, float]] = r["metrics"]  # name -> (mean, std), see collect()
        nan2 = (math.nan, math.nan)
        cells = ([v.group] if with_group else []) + [v.label if v.label == v.name else f"{v.label} (`{v.name}`)"]
        cells += [_fmt(*m.get(k, nan2), pct=True, digits=2) for k in acc_keys]
        cells += [_fmt(*m.get("hd", nan2), pct=False, digits=4), _fmt(*m.get("mrms", nan2), pct=False, digits=4),
                  _fmt(*m.get("l_cur", nan2), pct=False, digits=5), _fmt(*m.get("train_time_s", nan2), False, 0),
                  _fmt(*m.get("steps", nan2), pct=False, digits=0), f"{r['n']}/{len(sweep.seeds)}"]
        if with_paper:
            cells.append(", ".join(f"{k} {val}" for k, val in v.paper.items()))
        if with_expect:
            cells.append(v.expect)
        lines.append("| " + " | ".join(cells) + " |")
    problems = [r for r in rows if r["status"] != "ok"]
    if problems:
        lines += ["", "Not (fully) finished: " + "; ".join(f"`{r['variant'].name}`: {r['status']}" for r in problems)]
    lines += ["", "Variants:", ""]
    for v in sweep.variants:
        parts = [f"configs {' + '.join(Path(c).name for c in v.base + v.overlays)}"]
        own = v.common + v.overrides
        if own:
            parts.append("overrides " + " ".join(f"`{o}`" for o in own))
        parts.append(f"evaluated on {Path(v.evaluate['config']).name}")
        lines.append(f"- `{v.name}`: " + "; ".join(parts))
    if images:
        lines += ["", "Plots: " + ", ".join(f"[{i}]({i})" for i in images)]
    lines += ["", f"Command: `python -m lit_meshwm sweep {shlex.join(sweep.command())}`", ""]
    return "\n".join(lines)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_curves(out: Path, rows: list[dict]) -> list[str]:
    """One PNG per attack family (per group when variants have groups), one line per variant."""
    from lit_meshwm.attacks import default_grid

    plt = _plt()
    grid = {e.family: e for e in default_grid()}
    families: list[str] = []
    for r in rows:
        families += [f for f in r["curves"] if f not in families]
    groups = sorted({r["variant"].group for r in rows})
    names = []
    for group in groups:
        for family in families:
            fig, ax = plt.subplots(figsize=(5.5, 3.8))
            for r in rows:
                if r["variant"].group != group or family not in r["curves"]:
                    continue
                pts = r["curves"][family]
                xs = list(range(len(pts))) if len(pts) == 1 else [p[0] for p in pts]
                ax.plot(xs, [100 * p[1] for p in pts], marker="o", ms=3, label=r["variant"].label)
            entry = grid.get(family)
            if entry is not None and entry.training_strength is not None:
                ax.axvline(entry.training_strength, color="grey", ls=":", lw=1, label="training strength")
            ax.axhline(50, color="k", ls="--", lw=0.8, label="chance")
            ax.set_xlabel(entry.label if entry is not None else family)
            ax.set_ylabel("bit accuracy (%)")
            ax.set_ylim(30, 102)
            ax.set_title(f"{group + ': ' if group else ''}{family}")
            ax.legend(fontsize=7)
            fig.tight_layout()
            name = f"curve_{group + '_' if group else ''}{family}.png"
            fig.savefig(out / re.sub(r"[^A-Za-z0-9._-]", "_", name), dpi=110)
            plt.close(fig)
            names.append(re.sub(r"[^A-Za-z0-9._-]", "_", name))
    return names


def read_loss_curve(run: Path) -> tuple[str, list[tuple[int, float]]]:
    """``(key, [(step, loss)])`` from every CSV segment of a run (later segments win on repeated steps)."""
    logs = run / "logs"
    files = sorted(logs.glob("metrics.seg*.csv")) + ([logs / "metrics.csv"] if (logs / "metrics.csv").is_file() else [])
    rows: list[dict] = []
    for f in files:
        with open(f, newline="") as fh:
            rows += list(csv.DictReader(fh))
    for key in LOSS_KEYS:
        points: dict[int, float] = {}
        for r in rows:
            if r.get(key) not in (None, "") and r.get("step") not in (None, ""):
                points[int(float(r["step"]))] = float(r[key])
        if points:
            return key, sorted(points.items())
    return "", []


def _train_dir(run: Path) -> Path:
    """Where a run's training logs are (another sweep's run when it was reused)."""
    done = run / "done.json"
    if done.is_file():
        reused = json.loads(done.read_text()).get("reused_from")
        if reused:
            return Path(reused)
    return run


def plot_loss_curves(out: Path, sweep: Sweep, rows: list[dict]) -> Optional[str]:
    """``loss_curves.png``: training loss vs step and vs (approximate) training time, one line per variant."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    used_key, drawn = "", 0
    for i, r in enumerate(rows):
        v = r["variant"]
        per_seed = [read_loss_curve(_train_dir(sweep.run_dir(v, s))) for s in sweep.seeds]
        per_seed = [(k, c) for k, c in per_seed if c]
        if not per_seed:
            continue
        used_key = per_seed[0][0]
        common = set.intersection(*(set(s for s, _ in c) for _, c in per_seed))
        steps = sorted(common)
        if not steps:
            continue
        by_seed = [dict(c) for _, c in per_seed]
        loss = [statistics.fmean(d[s] for d in by_seed) for s in steps]
        win = max(1, len(loss) // 25)
        smooth = [statistics.fmean(loss[max(0, j - win + 1): j + 1]) for j in range(len(loss))]
        color = f"C{i % 10}"
        t_step = r["metrics"].get("train_time_s", (math.nan,))[0] / max(1.0, r["metrics"].get("steps", (1.0,))[0])
        for ax, xs in ((axes[0], steps), (axes[1], [s * t_step for s in steps])):
            ax.plot(xs, loss, color=color, alpha=0.25, lw=0.8)
            ax.plot(xs, smooth, color=color, lw=1.6, label=v.label)
        drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    for ax in axes:
        ax.set_ylabel(f"{used_key} (mean over seeds)")
        if all(line.get_ydata().min() > 0 for line in ax.get_lines()):
            ax.set_yscale("log")
        ax.legend(fontsize=7)
    axes[0].set_xlabel("optimizer step")
    axes[1].set_xlabel("training time (s, steps x mean step time)")
    fig.suptitle(f"{sweep.name}: training loss (faint: per step; bold: moving average)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "loss_curves.png", dpi=110)
    plt.close(fig)
    return "loss_curves.png"


def write_report(sweep: Sweep) -> list[dict]:
    """``table.md``, ``results.csv`` and the plots from whatever runs have finished."""
    rows = collect(sweep)
    sweep.out.mkdir(parents=True, exist_ok=True)
    write_results_csv(sweep.out / "results.csv", rows)
    images = plot_curves(sweep.out, rows)
    loss = plot_loss_curves(sweep.out, sweep, rows)
    images = ([loss] if loss else []) + images
    (sweep.out / "table.md").write_text(table_md(sweep, rows, images))
    return rows


def wandb_config(sweep: Sweep, out: Optional[Path] = None) -> dict:
    """An equivalent W&B sweep (``method: grid`` over ``variant`` x ``seed``): each agent run calls this
    command for one cell (``--variant=NAME --seed=K``) and logs its metrics to W&B."""
    return {
        "name": sweep.name,
        "program": "lit_meshwm/__main__.py",
        "method": "grid",
        "metric": {"name": "bit_acc_attack_layers", "goal": "maximize"},
        "parameters": {"variant": {"values": [v.name for v in sweep.variants]},
                       "seed": {"values": list(sweep.seeds)}},
        "command": ["${env}", "${interpreter}", "-m", "lit_meshwm", "sweep", *sweep.command(),
                    "--out", str(out or sweep.out), "--wandb_log", "${args}"],
        "description": (f"lit_meshwm sweep {sweep.path}: " + "; ".join(
            f"{v.name} = {' + '.join(Path(c).name for c in v.base + v.overlays)}"
            + (f" {' '.join(v.common + v.overrides)}" if v.common + v.overrides else "")
            for v in sweep.variants))[:2000],
    }


def _wandb_log(sweep: Sweep, variant: Variant, seed: int) -> None:
    import wandb

    row = run_metrics(sweep, variant, seed)
    if row is None:
        return
    run = wandb.init(name=f"{sweep.name}-{variant.name}-seed{seed}", group=sweep.name,
                     config={"variant": variant.name, "seed": seed, "budget": sweep.budget,
                             "configs": variant.base + variant.overlays,
                             "overrides": variant.common + variant.overrides})
    run.log({k: v for k, v in row.items() if not k.startswith("_")})
    run.finish()
