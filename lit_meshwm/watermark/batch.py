"""Many mesh files at once: ``meshwm embed | extract | detect`` on a folder, a glob or a list file.

The inputs (:func:`collect_inputs`) become :class:`Task` s that :func:`run_task` does one by one in a
worker: each worker process loads the watermarker once (:func:`_watermarker`) and answers every file
with a row (a dict) of the report, an error included; one bad file never stops the batch.
:func:`run_batch` runs the tasks in this process (``jobs=1``), in ``jobs`` local worker processes, or
on a Dask cluster (``scheduler=``, the ``cluster`` extra, see ``docs/distributed.md``), and returns
the rows in input order. The workers read and write the files by path: on a cluster every worker
must see the same file system.
"""
from __future__ import annotations

import csv
import dataclasses
import glob
import io
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Sequence

from lit_meshwm.errors import MeshWMError
from lit_meshwm.io import MESH_SUFFIXES, MeshFileError, atomic_write
from lit_meshwm.watermark.loading import load
from lit_meshwm.watermark.messages import MessageError

__all__ = ["Task", "collect_inputs", "default_jobs", "is_batch_input", "run_batch", "run_task", "write_report"]

REPORT_FIELDS = ("input", "output", "status", "error", "message", "detected", "pvalue", "seconds", "mrms_diag",
                 "hd_diag", "ndev_p99", "flipped", "invariant", "lattice", "radial", "notes")


def default_jobs() -> int:
    """All cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def is_batch_input(spec: str) -> bool:
    """A folder, an ``@list`` file, or a glob pattern that is not itself a file."""
    if spec.startswith("@"):
        return True
    p = Path(spec)
    return p.is_dir() or (not p.exists() and any(c in spec for c in "*?["))


def _is_mesh(p: Path) -> bool:
    return p.is_file() and p.suffix.lower() in MESH_SUFFIXES and not p.name.startswith(".")


def collect_inputs(spec: str) -> list[tuple[Path, Path]]:
    """``[(file, path relative to the batch root)]`` in sorted order.

    ``spec``: a folder (its mesh files, recursively), ``@FILE`` (one path per line; ``#`` comments)
    or a glob (``"scans/**/*.ply"``, recursive).

    Raises:
        MeshFileError: a missing list file or folder, or no mesh file found.
    """
    if spec.startswith("@"):
        listing = Path(spec[1:])
        if not listing.is_file():
            raise MeshFileError(listing, "no such list file")
        lines = [ln.strip() for ln in listing.read_text(encoding="utf-8", errors="replace").splitlines()]
        files = [Path(ln) for ln in lines if ln and not ln.startswith("#")]
        root = Path(os.path.commonpath([str(f.resolve().parent) for f in files])) if files else listing.parent
        pairs = [(f, Path(os.path.relpath(f.resolve(), root))) for f in files]  # missing files: reported per row
    else:
        p = Path(spec)
        if p.is_dir():
            pairs = [(f, f.relative_to(p)) for f in sorted(p.rglob("*")) if _is_mesh(f)]
        else:
            files = [Path(f) for f in sorted(glob.glob(spec, recursive=True)) if _is_mesh(Path(f))]
            root = Path(os.path.commonpath([str(f.parent) for f in files])) if files else Path(".")
            pairs = [(f, f.relative_to(root)) for f in files]
    if not pairs:
        raise MeshFileError(spec, f"no mesh files ({', '.join(s[1:].upper() for s in MESH_SUFFIXES)})")
    return pairs


@dataclasses.dataclass(frozen=True)
class Task:
    """One file of a batch: what to do with it and with which watermarker settings."""

    kind: str  # "embed" | "extract" | "detect"
    input: str
    output: Optional[str] = None
    message: Any = None
    key: Optional[str] = None
    model: Optional[str] = None
    settings: tuple = ()  # load() keyword arguments as sorted (name, value) pairs
    fpr: Optional[float] = None


_WATERMARKERS: dict = {}


def _watermarker(model: Optional[str], settings: tuple):
    """One watermarker per worker process and settings (the model loads once, not once per file)."""
    if (model, settings) not in _WATERMARKERS:
        _WATERMARKERS[(model, settings)] = load(model, **dict(settings))
    return _WATERMARKERS[(model, settings)]


def run_task(task: Task) -> dict:
    """Do one task; every outcome, failures included, is a report row (never raises for a bad file)."""
    row: dict = {"input": task.input, "output": task.output or ""}
    t0 = time.perf_counter()
    notes = _Notes()
    log = logging.getLogger("lit_meshwm")
    handlers, propagate = log.handlers[:], log.propagate
    log.handlers, log.propagate = [notes], False  # a file's warnings go to its row, not across the progress bar
    try:
        wm = _watermarker(task.model, task.settings)
        if task.kind == "embed":
            result = wm.watermark(task.input, task.message, task.key, out=task.output)
            d = result.distortion
            row.update(status="written", **{k: d.get(k) for k in ("mrms_diag", "hd_diag", "ndev_p99", "flipped")},
                       invariant=bool(result.report.get("invariant_channel")),
                       lattice=bool(result.report.get("lattice_channel")),
                       radial=bool(result.report.get("radial_channel")))
        elif task.kind == "extract":
            res = wm.extract(task.input, task.key)
            status = "decoded" if res.ok else ("no watermark" if res.channel is None else "not decoded")
            row.update(status=status, message=res.message if res.ok else None)
        elif task.kind == "detect":
            det = wm.detect(task.input, task.key, message=task.message, fpr=task.fpr)
            row.update(status="detected" if det.detected else "not detected", detected=bool(det.detected),
                       pvalue=float(det.pvalue), message=det.message if det.blind and det.detected else None)
        else:
            raise ValueError(f"unknown task kind {task.kind!r}")
    except (MeshWMError, MessageError) as exc:
        row.update(status="error", error=str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__)
    except Exception as exc:  # noqa: BLE001 - a batch reports what went wrong and goes on
        row.update(status="error", error=f"{task.input}: {type(exc).__name__}: {str(exc)[:200]}")
    finally:
        log.handlers, log.propagate = handlers, propagate
    row["seconds"] = round(time.perf_counter() - t0, 3)
    if notes.messages:
        row["notes"] = "; ".join(dict.fromkeys(notes.messages))
    return row


class _Notes(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def _one_thread() -> None:
    """Worker start-up: one torch thread per process (the processes share the cores)."""
    os.environ["OMP_NUM_THREADS"] = "1"
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def run_batch(tasks: Sequence[Task], jobs: int = 1, scheduler: Optional[str] = None,
              progress: bool = True, on_row: Optional[Callable[[dict], None]] = None) -> list[dict]:
    """Run ``tasks`` and return their rows in the order given.

    Args:
        jobs: Local worker processes (1: in this process). Ignored with ``scheduler``.
        scheduler: A Dask distributed scheduler address (``tcp://host:8786``), or a ``Client``.
        progress: One tqdm bar on stderr.
        on_row: Called with each row as it completes (for example to log errors).
    """
    from tqdm.auto import tqdm

    rows: list = [None] * len(tasks)
    bar = tqdm(total=len(tasks), unit="mesh", file=sys.stderr, disable=not progress, dynamic_ncols=True)

    def done(i: int, row: dict) -> None:
        rows[i] = row
        bar.update(1)
        if on_row is not None:
            on_row(row)

    try:
        if scheduler is not None:
            _run_dask(tasks, scheduler, done)
        elif jobs <= 1 or len(tasks) <= 1:
            for i, task in enumerate(tasks):
                done(i, run_task(task))
        else:
            import concurrent.futures as cf
            import multiprocessing as mp

            # fork: the workers start at once (the parent has not started torch's threads); spawn elsewhere
            ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
            with cf.ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx,
                                        initializer=_one_thread) as pool:
                futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
                for fut in cf.as_completed(futures):
                    i = futures[fut]
                    try:
                        done(i, fut.result())
                    except Exception as exc:  # noqa: BLE001 - a worker that died (out of memory, a signal)
                        done(i, {"input": tasks[i].input, "output": tasks[i].output or "", "status": "error",
                                 "error": f"{tasks[i].input}: worker failed ({type(exc).__name__})"})
    finally:
        bar.close()
    return rows


def _run_dask(tasks: Sequence[Task], scheduler: Any, done: Callable[[int, dict], None]) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise MeshWMError("--scheduler needs Dask distributed: pip install 'lit_meshwm[cluster]'") from None
    own = not hasattr(scheduler, "submit")
    try:
        client = Client(scheduler, timeout=30) if own else scheduler
    except OSError as exc:
        raise MeshWMError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None
    try:
        futures = client.map(run_task, list(tasks), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            i = index[fut.key]
            try:
                done(i, fut.result())
            except Exception as exc:  # noqa: BLE001 - a worker lost with its task
                done(i, {"input": tasks[i].input, "output": tasks[i].output or "", "status": "error",
                         "error": f"{tasks[i].input}: cluster task failed ({type(exc).__name__})"})
    finally:
        if own:
            client.close()


def write_report(rows: Iterable[dict], path: os.PathLike) -> Path:
    """The rows as CSV (``.csv``) or JSON (any other suffix), written atomically."""
    rows = list(rows)
    path = Path(path)
    if path.suffix.lower() == ".csv":
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=REPORT_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in REPORT_FIELDS})
        return atomic_write(path, buf.getvalue())
    return atomic_write(path, json.dumps(rows, indent=1, default=str) + "\n")
