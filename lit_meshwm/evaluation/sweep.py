"""``python -m lit_meshwm sweep``: ablation and transfer sweeps, resumable, with one comparison table.

    python -m lit_meshwm sweep conf/sweeps/ablations.yaml                 # run (or resume) every cell
    python -m lit_meshwm sweep conf/sweeps/ablations.yaml --dry_run       # print the commands only
    python -m lit_meshwm sweep conf/sweeps/ablations.yaml --export_wandb sweep_wandb.yaml
    python -m lit_meshwm sweep conf/sweeps/ablations.yaml --set 'budget={max_steps: 100}' \
        --set evaluate.limit=5 --set overrides+=data.init_args.num_train=64    # the file, edited on the fly

A sweep file is YAML::

    name: ablations                       # optional (default: the file's stem)
    out: runs/sweeps/ablations            # optional (default: runs/sweeps/<name>; --out wins)
    base: [conf/hand.yaml]                # LightningCLI configs, in order
    overrides: [data.init_args.batch_size=32]   # key=value for every variant (after base)
    seeds: [0, 1]                         # seed_everything of each run (default [0])
    budget: {max_time: "00:00:10:00"}     # and/or max_steps / max_epochs: the same for every variant;
                                          # the fields left out are unlimited
    trainer: {accelerator: gpu, devices: 2, strategy: ddp}   # extra --trainer.* keys (optional)
    evaluate: {config: conf/hand.yaml, attacks: [paper], limit: null, num_samples: 20000, seed: 0,
               points: {rotation: [30], smoothing: [0.8]}, data: [data.init_args.root=DIR]}
                                          # (config default: the first base config; training overrides
                                          # are not applied to evaluation: 'data' is one override for it)
    variants:
      paper: {}
      no_curvature:
        overlays: [conf/ablations/no_curvature.yaml]   # more --config files, after base
        overrides: [model.init_args.warmup_steps=0]    # key=value, after the overlays
        base: [conf/other.yaml]            # optional: replaces the top-level base
        evaluate: {config: conf/other.yaml}   # optional: merged over the top-level evaluate
        label: "no l_cur"                  # optional display name; group: optional table section
        expect: "visible artifacts"        # optional: the paper's direction, shown in the table
        paper: {HD: 0.112, acc: 91.78}     # optional: the paper's numbers for this row, shown as given
        reuse: runs/sweeps/other/paper     # optional: evaluate that sweep's finished run (same recipe)
                                           # instead of training again
    grid:                                  # optional: cartesian product, crossed with the variants
      model.init_args.optimizer.init_args.lr: [1.0e-4, 1.0e-3]

Each variant x seed is one run in ``<out>/<variant>/seed<k>``: ``fit`` in a subprocess (a CSVLogger
in ``<run>/logs``, checkpoints in ``<run>/logs/checkpoints``, its output in ``<run>/fit.log``), then
``evaluate`` of the best checkpoint into ``<run>/eval/``, then ``<run>/done.json``. A run with
``done.json`` is skipped; a run with a ``last.ckpt`` but no ``done.json`` resumes from it. At the end:
``table.md``, ``results.csv`` (one row per variant, mean and std over seeds), ``curve_<family>.png``
(robustness curves, one line per variant) and ``loss_curves.png``; progress lines go to the log and
to ``<out>/sweep.log``.

``--set PATH=VALUE`` (repeatable, applied in order before the file is validated) edits the sweep file's
mapping without touching it: ``PATH`` is a dotted path of keys (``budget.max_steps``, ``evaluate.limit``,
``variants.paper.overrides``; after ``grid.`` the rest is one config key, e.g. ``grid.data.init_args.batch_size``),
``VALUE`` is YAML (``3``, ``null``, ``[rotation, crop]``, ``{max_steps: 3}`` replaces a whole mapping).
``PATH+=VALUE`` appends to a list (a list value extends it), e.g. ``overrides+=data.init_args.num_train=24``.
Missing mappings on the way are created, except a variant: ``variants.NAME.KEY`` needs ``NAME`` in the file
(``--set 'variants.NAME={...}'`` adds one). The edits are kept in the table's command line and the W&B export.
"""
from __future__ import annotations

import datetime as _dt
import itertools
import json
import logging
import os
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

from lit_meshwm.errors import MeshWMError

log = logging.getLogger(__name__)

SWEEP_KEYS = {"name", "out", "base", "overrides", "seeds", "budget", "trainer", "evaluate", "variants", "grid",
              "description"}
VARIANT_KEYS = {"base", "overlays", "overrides", "evaluate", "label", "group", "expect", "paper", "reuse"}
BUDGET_KEYS = ("max_time", "max_steps", "max_epochs")
EVALUATE_KEYS = {"config", "attacks", "limit", "num_samples", "seed", "points", "data", "threads"}
# Keys the sweep sets itself (equal budget, isolated runs): a variant may not override them.
MANAGED = ("trainer.max_time", "trainer.max_steps", "trainer.max_epochs", "trainer.default_root_dir",
           "trainer.logger", "seed_everything", "ckpt_path")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._+=-]*$")
_TIME_RE = re.compile(r"^\d{2}:\d{2}:\d{2}:\d{2}$")
LOSS_KEYS = ("train/loss_step", "train/loss_epoch", "train/loss")
DEFAULT_EVALUATE: dict[str, Any] = {"attacks": ["paper"], "limit": None, "num_samples": 20000, "seed": 0,
                                    "points": {}, "data": []}


class SweepFileError(MeshWMError):
    """A sweep file that cannot be used: ``path: problem`` on one line."""

    def __init__(self, path: Any, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path, self.problem = str(path), problem


@dataclass
class Variant:
    """One row of the comparison: which configs and overrides train it, how it is evaluated.

    Attributes:
        name (str): folder name of its runs (letters, digits, ``._+=-``).
        base (list[str]): the dataset / model configs, resolved paths.
        overlays (list[str]): more configs after ``base`` (e.g. ``conf/ablations/*.yaml``).
        common (list[str]): the sweep-wide ``--key=value`` overrides (after ``base``, before the overlays).
        overrides (list[str]): the variant's own ``--key=value`` overrides (after the overlays).
        evaluate (dict): evaluation settings (config, attacks, limit, num_samples, seed, points, data).
        label, group, expect (str): display name, table section, the paper's expected direction.
        paper (dict): the paper's numbers for this row, if it reports them (shown as given).
        reuse (str): a variant folder of another sweep (e.g. ``runs/sweeps/ablations/paper``) trained with
            the same recipe: where its ``seed<k>/done.json`` exists, its checkpoint is evaluated instead of
            training again; otherwise this variant trains as usual.
    """

    name: str
    base: list[str]
    overlays: list[str] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)
    common: list[str] = field(default_factory=list)
    evaluate: dict = field(default_factory=dict)
    label: str = ""
    group: str = ""
    expect: str = ""
    paper: dict = field(default_factory=dict)
    reuse: str = ""


@dataclass
class Sweep:
    """A parsed sweep file (see the module docstring for the format)."""

    path: Path
    name: str
    out: Path
    variants: list[Variant]
    seeds: list[int]
    budget: dict
    trainer: dict
    description: str = ""
    sets: list[str] = field(default_factory=list)

    def command(self) -> list[str]:
        """``sweep <file> [--set ...]``: the arguments that load this sweep again."""
        return [str(self.path), *(a for s in self.sets for a in ("--set", s))]

    def run_dir(self, variant: Variant, seed: int) -> Path:
        return self.out / variant.name / f"seed{seed}"


# -- parsing ------------------------------------------------------------------------------------------
def _as_list(value: Any, path: Path, what: str) -> list:
    if value is None:
        return []
    if isinstance(value, (str, int, float)):
        return [value]
    if not isinstance(value, list):
        raise SweepFileError(path, f"{what} must be a list, got {type(value).__name__}")
    return value


def _resolve(config: str, sweep_path: Path, check: bool) -> str:
    """A config path as given (relative to the working directory), else relative to the sweep file or
    one of its parent folders (so ``conf/hand.yaml`` works from ``conf/sweeps/x.yaml`` anywhere)."""
    p = Path(config)
    if p.is_absolute():
        candidates = [p]
    else:
        candidates = [Path.cwd() / p, sweep_path.parent / p, *(d / p for d in sweep_path.resolve().parents)]
    for c in candidates:
        if c.is_file():
            return str(c.resolve())
    if check:
        raise SweepFileError(sweep_path, f"config {config!r} not found (relative to {Path.cwd()} or the sweep file)")
    return str(candidates[0])


def _override(item: Any, path: Path, where: str) -> str:
    """``key=value`` -> ``--key=value`` (a leading ``--`` is accepted)."""
    if not isinstance(item, str) or "=" not in item:
        raise SweepFileError(path, f"{where}: override {item!r} is not key=value")
    key = item.lstrip("-").split("=", 1)[0]
    if key in MANAGED:
        raise SweepFileError(path, f"{where}: {key} is set by the sweep (budget, run folder, logger, seed); "
                                   "put the budget under 'budget:'")
    return "--" + item.lstrip("-")


def _value_str(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    if value is None:
        return "null"
    return str(value)


def expand_grid(grid: dict, path: Path = Path("<grid>")) -> list[tuple[str, list[str]]]:
    """The cartesian product of ``{key: [values]}`` as ``(name, ["key=value", ...])``.

    Names use the last component of each key (two when two keys share it), e.g. ``lr=0.001+batch_size=16``.
    """
    if not isinstance(grid, dict) or not grid:
        raise SweepFileError(path, "grid must be a mapping of key -> list of values")
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], list) or not grid[k]:
            raise SweepFileError(path, f"grid: {k} must have a non-empty list of values")
    short = [k.split(".")[-1] for k in keys]
    short = [".".join(k.split(".")[-2:]) if short.count(s) > 1 else s for k, s in zip(keys, short)]
    points = []
    for values in itertools.product(*(grid[k] for k in keys)):
        name = "+".join(f"{s}={_value_str(v)}" for s, v in zip(short, values))
        name = re.sub(r"[^A-Za-z0-9._+=-]", "_", name)
        points.append((name, [f"{k}={_value_str(v)}" for k, v in zip(keys, values)]))
    return points


def apply_sets(spec: dict, sets: Sequence[str], path: Path = Path("<sweep>")) -> dict:
    """``spec`` (a parsed sweep file) with the ``--set PATH=VALUE`` / ``PATH+=VALUE`` edits applied, in order.

    ``PATH`` is a dotted key path (after ``grid`` the rest is one key); ``VALUE`` is parsed as YAML.
    ``=`` replaces (a mapping wholesale too), ``+=`` appends to a list (a list value extends it).

    Raises:
        SweepFileError: not ``PATH=VALUE``, bad YAML, a path through a non-mapping or an unknown variant.
    """
    import copy

    import yaml

    spec = copy.deepcopy(spec)
    for item in sets:
        key, eq, text = str(item).partition("=")
        append = key.endswith("+")
        key = key[:-1] if append else key
        parts = key.strip().split(".")
        if not eq or not all(p.strip() for p in parts):
            raise SweepFileError(path, f"--set {item!r}: expected PATH=VALUE or PATH+=VALUE "
                                       "(e.g. budget.max_steps=3, overrides+=data.init_args.num_train=24)")
        parts = [p.strip() for p in parts]
        if parts[0] == "grid" and len(parts) > 2:
            parts = ["grid", ".".join(parts[1:])]  # grid keys are config keys (dotted themselves)
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise SweepFileError(path,
                                 f"--set {item!r}: value is not valid YAML ({str(exc).splitlines()[0]})") from None
        node = spec
        for i, part in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if node.get(part) is None:
                if i == 1 and parts[0] == "variants" and part not in node:  # ('paper:' with no value is one)
                    raise SweepFileError(path, f"--set {item!r}: no variant {part!r} in the sweep (variants: "
                                               f"{list(node)}; --set 'variants.{part}={{...}}' adds one)")
                node[part] = {}
            if not isinstance(node[part], dict):
                raise SweepFileError(path, f"--set {item!r}: {where} is a {type(node[part]).__name__}, not a mapping")
            node = node[part]
        leaf = parts[-1]
        if append:
            current = node.get(leaf)
            current = [] if current is None else current if isinstance(current, list) else [current]
            node[leaf] = current + (value if isinstance(value, list) else [value])
        else:
            node[leaf] = value
    return spec


def load_sweep(path: str | os.PathLike, out: Optional[str] = None, check_paths: bool = True,
               sets: Sequence[str] = ()) -> Sweep:
    """Parse and validate a sweep file.

    Args:
        path: the YAML file.
        out: output folder (default: the file's ``out`` key, else ``runs/sweeps/<name>``).
        check_paths: fail on a config file that does not exist (off for ``--dry_run``).
        sets: ``--set`` edits (:func:`apply_sets`), applied before validation.

    Raises:
        SweepFileError: unreadable file, unknown key, bad value, bad ``--set`` (one line naming the file).
    """
    import yaml

    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise SweepFileError(path, "no such sweep file") from None
    except yaml.YAMLError as exc:
        raise SweepFileError(path, f"not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(spec, dict):
        raise SweepFileError(path, "a sweep file is a mapping (base, variants, seeds, budget, evaluate, ...)")
    spec = apply_sets(spec, sets, path)
    unknown = set(spec) - SWEEP_KEYS
    if unknown:
        raise SweepFileError(path, f"unknown key(s) {sorted(unknown)} (known: {sorted(SWEEP_KEYS)})")
    name = str(spec.get("name") or path.stem)
    base = [_resolve(c, path, check_paths) for c in _as_list(spec.get("base"), path, "base")]
    common = [_override(o, path, "overrides") for o in _as_list(spec.get("overrides"), path, "overrides")]
    seeds = _as_list(spec.get("seeds", [0]), path, "seeds")
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
        raise SweepFileError(path, f"seeds must be a non-empty list of integers, got {seeds!r}")
    budget = spec.get("budget") or {}
    if not isinstance(budget, dict) or not budget or set(budget) - set(BUDGET_KEYS):
        raise SweepFileError(path, f"budget must set some of {list(BUDGET_KEYS)} (the same for every variant)")
    if "max_time" in budget and not _TIME_RE.match(str(budget["max_time"])):
        raise SweepFileError(path, f"budget.max_time {budget['max_time']!r} is not DD:HH:MM:SS")
    for k in ("max_steps", "max_epochs"):
        if k in budget and (not isinstance(budget[k], int) or budget[k] <= 0):
            raise SweepFileError(path, f"budget.{k} must be a positive integer, got {budget[k]!r}")
    trainer = spec.get("trainer") or {}
    if not isinstance(trainer, dict):
        raise SweepFileError(path, "trainer must be a mapping of trainer keys (accelerator, devices, ...)")
    for k in trainer:
        if f"trainer.{k}" in MANAGED:
            raise SweepFileError(path, f"trainer.{k} is set by the sweep; put the budget under 'budget:'")
    evaluate = _evaluate_spec(spec.get("evaluate"), path, "evaluate", check_paths)

    raw = spec.get("variants")
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise SweepFileError(path, "variants must be a mapping name -> {overlays, overrides, ...}")
    variants: list[Variant] = []
    for vname, v in raw.items():
        v = v or {}
        where = f"variants.{vname}"
        if not isinstance(v, dict):
            raise SweepFileError(path, f"{where} must be a mapping (overlays, overrides, base, evaluate, ...)")
        if set(v) - VARIANT_KEYS:
            raise SweepFileError(path, f"{where}: unknown key(s) {sorted(set(v) - VARIANT_KEYS)} "
                                       f"(known: {sorted(VARIANT_KEYS)})")
        vbase = [_resolve(c, path, check_paths) for c in _as_list(v.get("base"), path, f"{where}.base")] or base
        variants.append(Variant(
            name=str(vname),
            base=vbase,
            overlays=[_resolve(c, path, check_paths) for c in _as_list(v.get("overlays"), path, f"{where}.overlays")],
            overrides=[_override(o, path, where) for o in _as_list(v.get("overrides"), path, where)], common=common,
            evaluate={**evaluate, **_evaluate_spec(v.get("evaluate"), path, f"{where}.evaluate", check_paths,
                                                   defaults=False)},
            label=str(v.get("label") or vname), group=str(v.get("group") or ""), expect=str(v.get("expect") or ""),
            paper=dict(v.get("paper") or {}), reuse=str(Path(v["reuse"]).resolve()) if v.get("reuse") else "",
        ))
    if spec.get("grid") is not None:
        points = expand_grid(spec["grid"], path)
        parents = variants or [Variant(name="", base=base, common=common, evaluate=dict(evaluate))]
        variants = [
            Variant(name=f"{p.name}+{g}" if p.name else g, base=p.base, overlays=p.overlays,
                    overrides=p.overrides + [_override(o, path, "grid") for o in g_over], common=p.common,
                    evaluate=dict(p.evaluate),
                    label=f"{p.label} {g}" if p.name else g, group=p.group, expect=p.expect, paper=p.paper,
                    reuse="")
            for p in parents for g, g_over in points
        ]
    if not variants:
        variants = [Variant(name="base", base=base, common=common, evaluate=dict(evaluate), label="base")]
    seen = set()
    for v in variants:
        if not _NAME_RE.match(v.name):
            raise SweepFileError(path, f"variant name {v.name!r}: use letters, digits and ._+=- only")
        if v.name in seen:
            raise SweepFileError(path, f"variant {v.name!r} is listed twice")
        seen.add(v.name)
        if not v.base:
            raise SweepFileError(path, f"variant {v.name!r} has no base config (set 'base:')")
        if "config" not in v.evaluate:
            v.evaluate["config"] = v.base[0]
    out_dir = Path(out or spec.get("out") or Path("runs/sweeps") / name)
    return Sweep(path=path, name=name, out=out_dir.resolve(), variants=variants, seeds=[int(s) for s in seeds],
                 budget=dict(budget), trainer=dict(trainer), description=str(spec.get("description") or ""),
                 sets=[str(x) for x in sets])


def _evaluate_spec(raw: Any, path: Path, where: str, check_paths: bool, defaults: bool = True) -> dict:
    raw = raw or {}
    if not isinstance(raw, dict):
        raise SweepFileError(path, f"{where} must be a mapping ({sorted(EVALUATE_KEYS)})")
    if set(raw) - EVALUATE_KEYS:
        raise SweepFileError(path, f"{where}: unknown key(s) {sorted(set(raw) - EVALUATE_KEYS)} "
                                   f"(known: {sorted(EVALUATE_KEYS)})")
    out = dict(DEFAULT_EVALUATE) if defaults else {}
    out.update(raw)
    if "config" in raw:
        out["config"] = _resolve(raw["config"], path, check_paths)
    if "attacks" in raw:
        out["attacks"] = [str(a) for a in _as_list(raw["attacks"], path, f"{where}.attacks")]
        from lit_meshwm.attacks import build_grid

        try:
            build_grid(out["attacks"])
        except ValueError as exc:
            raise SweepFileError(path, f"{where}.attacks: {exc}") from None
    if "data" in raw:
        out["data"] = [str(d) for d in _as_list(raw["data"], path, f"{where}.data")]
        if len(out["data"]) > 1:
            raise SweepFileError(path, f"{where}.data: evaluate takes one data override (got {len(out['data'])})")
    if "points" in raw:
        points = raw["points"] or {}
        if not isinstance(points, dict) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool)
                for values in points.values() for x in _as_list(values, path, f"{where}.points")):
            raise SweepFileError(path, f"{where}.points must map an attack family to a list of strengths")
        out["points"] = {str(k): [float(x) for x in _as_list(v, path, where)] for k, v in points.items()}
    return out


# -- one run --------------------------------------------------------------------------------------------
def fit_command(sweep: Sweep, variant: Variant, seed: int, resume: Optional[Path] = None) -> list[str]:
    """The ``python -m lit_meshwm fit ...`` command of one run (sweep-managed keys last, so they win)."""
    run = sweep.run_dir(variant, seed)
    cmd = [sys.executable, "-m", "lit_meshwm", "fit"]
    for c in variant.base:
        cmd += ["--config", c]
    cmd += variant.common  # sweep-wide overrides first, so an overlay or the variant's own override wins
    for c in variant.overlays:
        cmd += ["--config", c]
    cmd += variant.overrides
    cmd += [f"--trainer.{k}={_value_str(v)}" for k, v in sweep.trainer.items()]
    budget = sweep.budget
    cmd += [f"--trainer.max_time={budget['max_time']}"] if "max_time" in budget else []
    cmd += [f"--trainer.max_steps={budget.get('max_steps', -1)}",
            f"--trainer.max_epochs={budget.get('max_epochs', -1)}"]
    logger = {"class_path": "lightning.pytorch.loggers.CSVLogger",
              "init_args": {"save_dir": str(run), "name": "", "version": "logs"}}
    cmd += [f"--seed_everything={seed}", f"--trainer.default_root_dir={run}", f"--trainer.logger={json.dumps(logger)}",
            "--trainer.enable_progress_bar=false"]
    if resume is not None:
        cmd += ["--ckpt_path", str(resume)]
    return cmd


def _last_checkpoint(run: Path) -> Optional[Path]:
    found = sorted((p for p in run.rglob("last*.ckpt") if p.is_file()), key=lambda p: p.stat().st_mtime)
    return found[-1] if found else None


def checkpoint_info(last: Path) -> dict:
    """Best checkpoint path, steps and training time from a ``last.ckpt`` written by ``fit``.

    ``best`` is the ``ModelCheckpoint``'s best model (monitor ``val/bit_acc``) when it exists, else
    ``last`` itself (e.g. no validation ran); ``train_time_s`` is the Timer's (``max_time``) elapsed time.
    """
    import torch

    ckpt = torch.load(last, map_location="cpu", weights_only=False)
    best, score, train_time = None, None, None
    for key, state in (ckpt.get("callbacks") or {}).items():
        if key.startswith("ModelCheckpoint") and isinstance(state, dict) and state.get("best_model_path"):
            p = Path(state["best_model_path"])
            if not p.is_file():  # the sweep folder was moved: same file name next to last.ckpt
                p = last.parent / p.name
            monitored = "'monitor': None" not in key
            if p.is_file() and (best is None or monitored):
                best = p
                s = state.get("best_model_score")
                score = float(s) if s is not None else None
        if key == "Timer" and isinstance(state, dict):
            train_time = float((state.get("time_elapsed") or {}).get("train", 0.0)) or None
    return {"best": str(best or last), "best_model_score": score, "last": str(last),
            "steps": int(ckpt.get("global_step", 0)), "epochs": int(ckpt.get("epoch", 0)) + 1,
            "train_time_s": train_time}


def _rotate_metrics(run: Path) -> None:
    """Keep the metrics of earlier fit segments: Lightning's CSVLogger deletes an existing metrics.csv."""
    current = run / "logs" / "metrics.csv"
    if current.is_file():
        k = len(list(current.parent.glob("metrics.seg*.csv")))
        current.rename(current.parent / f"metrics.seg{k:03d}.csv")


def _is_main_node() -> bool:
    """Node 0 (or a single node): only it evaluates and writes results; other nodes only join the fits."""
    return os.environ.get("NODE_RANK", "0") in ("", "0")


def evaluate_argv(variant: Variant, ckpt: str, out: Path) -> list[str]:
    """Arguments of ``lit_meshwm.evaluation.evaluate.main`` for one run."""
    e = variant.evaluate
    argv = ["--config", e["config"], "--ckpt_path", ckpt, "--out", str(out), "--attacks", ",".join(e["attacks"]),
            "--seed", str(e.get("seed", 0)), "--num_samples", str(e.get("num_samples", 20000)), "--no_progress"]
    if e.get("limit"):
        argv += ["--limit", str(e["limit"])]
    if e.get("threads"):
        argv += ["--threads", str(e["threads"])]
    argv += [f"--data=--{d.lstrip('-')}" for d in e.get("data") or []]
    return argv


def run_one(sweep: Sweep, variant: Variant, seed: int, tag: str = "") -> Optional[dict]:
    """Fit (new or resumed), evaluate and mark one run done; ``None`` if it failed (logged)."""
    run = sweep.run_dir(variant, seed)
    done = run / "done.json"
    if done.is_file():
        log.info("%s %s seed %d: done, skipped (%s)", tag, variant.name, seed, done)
        return json.loads(done.read_text())
    run.mkdir(parents=True, exist_ok=True)
    (run / "failed.json").unlink(missing_ok=True)  # a retry
    source = Path(variant.reuse) / f"seed{seed}" if variant.reuse else None
    if source is not None and (source / "done.json").is_file():
        return _evaluate_run(sweep, variant, seed, tag, reused=source)
    if source is not None:
        log.info("%s %s seed %d: %s is not finished; training here instead", tag, variant.name, seed, source)
    last = _last_checkpoint(run)
    if last is not None:
        _rotate_metrics(run)
    cmd = fit_command(sweep, variant, seed, resume=last)
    log.info("%s %s seed %d: fit (%s) -> %s", tag, variant.name, seed,
             f"resuming from {last}" if last else "new run", run / "fit.log")
    t0 = time.perf_counter()
    with open(run / "fit.log", "a") as f:
        f.write(f"\n### {_dt.datetime.now().isoformat(timespec='seconds')}\n### {shlex.join(cmd)}\n")
        f.flush()
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, cwd=os.getcwd())
        try:
            rc = proc.wait()
        except BaseException:  # Ctrl-C / SIGTERM of the sweep: stop the fit too (it resumes next time)
            proc.terminate()
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
    wall = time.perf_counter() - t0
    segments = json.loads((run / "segments.json").read_text()) if (run / "segments.json").is_file() else []
    segments.append({"wall_s": wall, "returncode": rc, "resumed_from": str(last) if last else None})
    (run / "segments.json").write_text(json.dumps(segments, indent=2) + "\n")
    if rc != 0:
        tail = (run / "fit.log").read_text().splitlines()[-15:]
        log.error("%s %s seed %d: fit failed (exit %d) after %.0f s; last lines of %s:\n%s", tag, variant.name, seed,
                  rc, wall, run / "fit.log", "\n".join(tail))
        _mark_failed(run, "fit", f"exit code {rc}, see fit.log")
        return None
    if not _is_main_node():
        log.info("%s %s seed %d: fit finished on node %s (node 0 evaluates)", tag, variant.name, seed,
                 os.environ.get("NODE_RANK"))
        return None
    log.info("%s %s seed %d: fit finished in %.0f s", tag, variant.name, seed, wall)
    return _evaluate_run(sweep, variant, seed, tag)


def _mark_failed(run: Path, stage: str, reason: str) -> None:
    """``failed.json``: shown in the table's status; removed when the run is retried."""
    first = reason.splitlines()[0] if reason else ""
    (run / "failed.json").write_text(json.dumps({"stage": stage, "reason": first[:300]}, indent=2) + "\n")


def _evaluate_run(sweep: Sweep, variant: Variant, seed: int, tag: str, reused: Optional[Path] = None) -> Optional[dict]:
    """Evaluate a run's best checkpoint (its own, or the ``reused`` run's) and write ``done.json``."""
    run = sweep.run_dir(variant, seed)
    done = run / "done.json"
    if reused is not None:
        src = json.loads((reused / "done.json").read_text())
        info = {k: src.get(k) for k in ("best", "best_model_score", "last", "steps", "epochs", "train_time_s")}
        extra = {"reused_from": str(reused.resolve()), "fit_wall_s": src.get("fit_wall_s"), "segments": 0,
                 "fit_command": src.get("fit_command")}
        log.info("%s %s seed %d: reusing the finished run %s", tag, variant.name, seed, reused)
    else:
        last = _last_checkpoint(run)
        if last is None:
            log.error("%s %s seed %d: fit wrote no last.ckpt under %s (does the config's ModelCheckpoint set "
                      "save_last: true?)", tag, variant.name, seed, run)
            _mark_failed(run, "fit", "no last.ckpt (ModelCheckpoint save_last: true is needed)")
            return None
        info = checkpoint_info(last)
        segments = json.loads((run / "segments.json").read_text())
        fit_wall = sum(s["wall_s"] for s in segments if s["returncode"] == 0)
        if info["train_time_s"] is None:
            info["train_time_s"] = fit_wall
        extra = {"fit_wall_s": fit_wall, "segments": len(segments),
                 "fit_command": shlex.join(fit_command(sweep, variant, seed))}
    log.info("%s %s seed %d: %d steps; evaluating %s", tag, variant.name, seed, info["steps"], info["best"])
    from lit_meshwm.evaluation import evaluate  # torch: planning and parsing a sweep do not need it

    argv = evaluate_argv(variant, info["best"], run / "eval")
    try:
        evaluate.main(argv)
    except Exception as exc:  # noqa: BLE001 - one broken model (e.g. NaN weights) must not stop the sweep
        log.exception("%s %s seed %d: evaluate failed: %s", tag, variant.name, seed, exc)
        _mark_failed(run, "evaluate", f"{type(exc).__name__}: {exc}")
        return None
    metrics = json.loads((run / "eval" / "metrics.json").read_text())
    record = {
        "variant": variant.name, "seed": seed, **info, **extra, "evaluate_argv": argv,
        "finished": _dt.datetime.now().isoformat(timespec="seconds"),
        "bit_acc_attack_layers": metrics["bit_acc"]["attack_layers"],
    }
    tmp = done.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    os.replace(tmp, done)
    log.info("%s %s seed %d: attack-layer accuracy %.2f %%, identity %.2f %%, MRMS %.4f -> %s", tag, variant.name,
             seed, 100 * metrics["bit_acc"]["attack_layers"], 100 * metrics["bit_acc"]["identity"], metrics["mrms"],
             done)
    return record
