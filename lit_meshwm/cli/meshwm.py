"""The user commands ``meshwm embed | extract | detect | attack`` (``python -m lit_meshwm ...``).

Each ``*_main(argv) -> int`` parses its own arguments (argparse) and returns the exit code:
0 success (``detect``: watermark detected; ``extract``: a code word decoded cleanly), 1 not
detected / not decoded, 2 bad input (one line on stderr, no output file).
"""
from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, NoReturn, Optional, Sequence

from lit_meshwm.errors import MeshWMError

logger = logging.getLogger(__name__)

__all__ = ["attack_main", "detect_main", "embed_main", "extract_main"]

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2
CHANCE_WARNING = 1e-3  # extract: say that a text decoded this close to a random word may be chance
_FORMATS = "OBJ, PLY, OFF, STL, GLB"


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (``meshwm embed: error: ... (see --help)``) and no sys.exit."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: error: {message} (see --help)")


class _UsageError(Exception):
    pass


def _fail(prog: str, exc: BaseException) -> int:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    print(f"{prog}: error: {text}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _run(prog: str, parser: argparse.ArgumentParser, argv: Sequence[str],
         body: Callable[[argparse.Namespace], int]) -> int:
    """Parse, run, and turn every expected failure into one stderr line and exit code 2."""
    from lit_meshwm.watermark.messages import MessageError

    try:
        args = parser.parse_args(list(argv))
    except _UsageError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    _quiet_trimesh()
    restore = _signals_raise()
    try:
        return body(args)
    except (MeshWMError, MessageError) as exc:
        return _fail(prog, exc)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except _Terminated as exc:
        print(f"{prog}: terminated (signal {exc.signum}); no partial output is left", file=sys.stderr)
        return 128 + exc.signum
    except BrokenPipeError:  # `meshwm extract ... | head`: the reader left; nothing more to say
        try:  # so that the interpreter's final flush does not fail too
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (AttributeError, OSError, ValueError):  # a stdout without a descriptor (a test's capture)
            pass
        return EXIT_OK
    finally:
        restore()


def _quiet_trimesh() -> None:
    """trimesh logs parse failures with tracebacks (through logging's last-resort handler, on stderr);
    our own one-line error says what went wrong with the file."""
    log = logging.getLogger("trimesh")
    if not any(isinstance(h, logging.NullHandler) for h in log.handlers):
        log.addHandler(logging.NullHandler())
    log.propagate = False


class _Terminated(BaseException):
    """SIGTERM / SIGHUP as an exception, so that ``finally`` and temporary-file clean-up run."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _signals_raise() -> Callable[[], None]:
    """Turn SIGTERM and SIGHUP into :class:`_Terminated` while a command runs; returns the undo."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, frame):
        raise _Terminated(signum)

    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    old = {n: signal.signal(getattr(signal, n), handler) for n in names}

    def restore() -> None:
        for n, h in old.items():
            signal.signal(getattr(signal, n), h)

    return restore


def _add_model(p: argparse.ArgumentParser) -> None:
    from lit_meshwm.cards.hub import DEFAULT_MODEL

    p.add_argument("--model", default=None, metavar="NAME|PATH",
                   help=f"model card name, card .yaml or Lightning .ckpt (default: {DEFAULT_MODEL})")
    p.add_argument("--budget", default=None, metavar="NAME|MRMS",
                   help="distortion budget: invisible (default, MRMS 2.7e-4 of the bounding-box diagonal), "
                        "balanced (1e-3), an MRMS fraction such as 5e-4, or robust (the network pipeline: "
                        "survives cropping and remeshing, visibly; its network and spectral channels are not "
                        "keyed, so their raw read can be copied onto another mesh, and a read can decode a "
                        "text that is not there: only detect --message is an ownership test there). Read with "
                        "the budget family you embedded with (robust, or any of the others)")


def _add_key(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--key", default=None, help="secret key (a string); without it a public whitening is used")
    g.add_argument("--key-file", default=None, metavar="FILE",
                   help="read the key from the first line of FILE (keeps it out of shell history)")


def _add_message(p: argparse.ArgumentParser, required: bool) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--message", "-m", default=None, metavar="TEXT",
                   help="text of up to 9 characters of A-Z 0-9 space - _ . (64-bit model), error corrected")
    g.add_argument("--int", dest="int_message", default=None, type=int, metavar="N",
                   help="integer ID 0 .. 2^48-1 (64-bit model), error corrected")
    g.add_argument("--bits", default=None, metavar="0101...",
                   help="raw payload bits, exactly num_bits of them (no error correction; research use)")


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar and no log lines")


def _key(args: argparse.Namespace) -> Optional[str]:
    if getattr(args, "key_file", None):
        path = Path(args.key_file)
        try:
            text = path.read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as exc:
            raise MeshWMError(f"{path}: cannot read the key file ({type(exc).__name__})") from None
        if not text or not text[0].strip():
            raise MeshWMError(f"{path}: the key file is empty")
        return text[0].strip()
    if args.key is not None and not args.key.strip():
        raise MeshWMError("--key: an empty key is no secret (omit --key for the public whitening)")
    return args.key


def _message(args: argparse.Namespace) -> Any:
    import numpy as np

    from lit_meshwm.watermark.messages import MessageError

    if args.message is not None:
        if not args.message.strip():
            raise MessageError("--message: the text is empty (nothing to prove ownership with)")
        return args.message
    if args.int_message is not None:
        return int(args.int_message)
    if args.bits is not None:
        text = args.bits.replace(" ", "").replace("_", "")
        if not text or set(text) - {"0", "1"}:
            raise MessageError(f"--bits: expected a string of 0 and 1, got {args.bits!r}")
        return np.array([int(c) for c in text], dtype=np.uint8)
    return None


def _load_kwargs(args: argparse.Namespace) -> dict:
    kwargs = {name: getattr(args, name) for name in ("strength", "refine", "spectral_step", "budget")
              if getattr(args, name, None) is not None}
    if getattr(args, "rotation_search", True) is False:
        kwargs["rotation_search"] = False
    if getattr(args, "lattice", True) is False:
        kwargs["lattice"] = False
    return kwargs


def _load(args: argparse.Namespace):
    from lit_meshwm.watermark.batch import _watermarker

    return _watermarker(args.model, tuple(sorted(_load_kwargs(args).items())))


def _add_batch(p: argparse.ArgumentParser, writes: bool) -> None:
    g = p.add_argument_group("many files (IN a folder, a glob such as 'scans/**/*.ply', or @list.txt)")
    g.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                   help="worker processes (default: all cores); each loads the model once")
    g.add_argument("--report", default=None, metavar="FILE",
                   help="per-file report, CSV (.csv) or JSON" + (" (default: OUT/meshwm_report.csv)" if writes else ""))
    g.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="spread the files over a Dask cluster (tcp://host:8786; pip install 'lit_meshwm[cluster]'); "
                        "every worker must see the same file system")
    if writes:
        g.add_argument("--redo", action="store_true", help="embed again files whose output exists (default: skip them)")


def _batch(kind: str, args: argparse.Namespace, message: Any = None) -> int:
    """Folder / glob / list mode of embed, extract and detect: one row per file, bad files skipped."""
    from lit_meshwm.io import MESH_SUFFIXES, MeshFileError
    from lit_meshwm.watermark import batch

    if args.jobs is not None and args.jobs < 1:
        raise MeshWMError(f"--jobs: expected at least 1, got {args.jobs}")
    jobs = args.jobs or batch.default_jobs()
    key = _key(args)
    settings = tuple(sorted(_load_kwargs(args).items()))
    wm = batch._watermarker(args.model, settings)  # fail on the model here; forked workers inherit it
    pairs = batch.collect_inputs(args.input)
    outdir = None
    if kind == "embed":
        outdir = Path(args.output)
        if outdir.suffix.lower() in MESH_SUFFIXES or (outdir.exists() and not outdir.is_dir()):
            raise MeshFileError(outdir, "with many inputs OUT must be a folder")
        wm.encode_message(message, key)  # a message that does not fit fails before any file
        inside = outdir.resolve()
        pairs = [(f, r) for f, r in pairs if inside not in f.resolve().parents]  # not our own outputs
    rows: list = [None] * len(pairs)
    tasks, where = [], []
    for i, (f, rel) in enumerate(pairs):
        out = None if outdir is None else outdir / rel
        if out is not None and out.exists() and not args.redo:
            rows[i] = {"input": str(f), "output": str(out), "status": "skipped", "notes": "output exists (--redo)"}
            continue
        tasks.append(batch.Task(kind, str(f), None if out is None else str(out), message, key, args.model, settings,
                                getattr(args, "fpr", None)))
        where.append(i)
    prog = f"meshwm {kind}"

    def on_row(row: dict) -> None:
        if row["status"] == "error":
            print(f"{prog}: error: {row['error']}", file=sys.stderr)

    t0 = time.perf_counter()
    for i, row in zip(where, batch.run_batch(tasks, jobs=jobs, scheduler=args.scheduler,
                                             progress=not args.quiet, on_row=on_row)):
        rows[i] = row
    seconds = time.perf_counter() - t0
    report = args.report or (str(outdir / "meshwm_report.csv") if outdir is not None else None)
    if report:
        batch.write_report(rows, Path(report))
    counts: dict = {}
    for row in rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    if getattr(args, "json", False):
        print(json.dumps(rows, default=str))
    elif outdir is None:
        for row in rows:
            what = row.get("error") if row["status"] == "error" else row.get("message")
            print(f"{row['input']}\t{row['status']}" + (f"\t{what}" if what else ""))
    where_ = f"; report {report}" if report else ""
    on = "a Dask cluster" if args.scheduler else f"{jobs} worker process(es)"
    print(f"{prog}: {len(rows)} files in {seconds:.1f} s on {on}: "
          + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + where_, file=sys.stderr)
    if counts.get("error"):
        return EXIT_BAD_INPUT
    negative = {"embed": (), "extract": ("no watermark", "not decoded"), "detect": ("not detected",)}[kind]
    return EXIT_NEGATIVE if any(counts.get(k) for k in negative) else EXIT_OK


def _quiet(args: argparse.Namespace) -> Optional[bool]:
    if args.quiet:
        logging.getLogger("lit_meshwm").setLevel(logging.WARNING)
        return False
    return None  # auto: a progress bar for meshes of 200k+ vertices


def _is_batch(spec: str) -> bool:
    from lit_meshwm.watermark.batch import is_batch_input

    return is_batch_input(spec)


def _check_input(path: str) -> Path:
    from lit_meshwm.io import MeshFileError

    p = Path(path)
    if not p.exists():
        raise MeshFileError(p, "no such file")
    if p.is_dir():
        raise MeshFileError(p, "is a directory, not a mesh file")
    return p


def _check_output(inp: Path, out: str, force: bool) -> Path:
    from lit_meshwm.io import MESH_SUFFIXES, MeshFileError

    o = Path(out)
    if o.suffix.lower() not in MESH_SUFFIXES:
        raise MeshFileError(o, f"unsupported output format {o.suffix!r} (use .obj, .ply, .off, .stl or .glb)")
    if o.exists() and o.resolve() == inp.resolve() and not force:
        raise MeshFileError(o, "refusing to overwrite the input file (pass --force)")
    if o.is_dir():
        raise MeshFileError(o, "is a directory")
    return o


def _short(message: Any) -> str:
    if hasattr(message, "tolist"):
        return "bits " + "".join(map(str, message.tolist()))
    return repr(message)


# --------------------------------------------------------------------------------------------
# embed
# --------------------------------------------------------------------------------------------

EMBED_HELP = f"""\
Watermark a mesh file ({_FORMATS}) with a short text, an integer ID or raw bits.

The output keeps the input's vertex order, faces, scale and position, UVs and colours; only vertex
positions move. At the default budget (invisible) the surface moves by an RMS of at most 2.7e-4 of the
bounding-box diagonal, face normals turn by at most 5 degrees at the 99th percentile and 1 degree on
average, and no face folds; the mark then survives any rotation, scaling, translation and reordering,
moderate noise, quantisation and smoothing, Loop and midpoint subdivision (keyed spectral channel), and
cropping and simplification up to about half the faces (keyed coordinate lattice); docs/invisible.md
has the measurements. \
What it cost is printed (MRMS and Hausdorff over the diagonal, normal change).
--strength, --refine and --spectral-step tune the robust budget only. Same-format output is a faithful
rewrite of the input file; another suffix converts. The input is never overwritten unless --force.

examples:
  meshwm embed bunny.obj bunny_wm.obj --message "ACME-0042"
  meshwm embed scan.ply scan_wm.ply --int 1234567 --key-file secret.txt
  meshwm embed part.stl part_wm.stl --message "LOT 7" --key "my secret" --model meshwm_hand_64
  meshwm embed assets/ marked/ --message "ACME-0042" --key-file secret.txt --jobs 2
"""


def embed_main(argv: list[str]) -> int:
    """``meshwm embed IN OUT --message TEXT | --int N | --bits B [--key K] [--model M] [--force]``."""
    p = _Parser(prog="meshwm embed", description=EMBED_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="IN",
                   help=f"mesh file to watermark ({_FORMATS}), or many: a folder, a glob or @list.txt")
    p.add_argument("output", metavar="OUT", help="where to write the watermarked mesh (format from the suffix); "
                                                 "a folder when IN is many files (their layout is kept)")
    _add_message(p, required=True)
    _add_key(p)
    _add_model(p)
    p.add_argument("--strength", type=float, default=None, metavar="S",
                   help="vertex RMS displacement in unit-cube units (default: the model's training budget; "
                        "higher is more robust and more visible)")
    p.add_argument("--refine", type=int, default=None, metavar="STEPS",
                   help="steps of informed embedding against the extractor under the attack layers "
                        "(default: the model's, 100; 0: one forward pass, the paper's pipeline)")
    p.add_argument("--spectral-step", dest="spectral_step", type=float, default=None, metavar="S",
                   help="quantisation step of the second, spectral channel that reads through noise "
                        "(default 1.0; 0: off, the network alone, a smaller displacement)")
    p.add_argument("--no-lattice", dest="lattice", action="store_false",
                   help="leave the coordinates off the third channel's lattice (it reads through cropping "
                        "and simplification; it moves each coordinate by at most 3/4 of a step, "
                        "below 1/4096 of the diagonal)")
    p.add_argument("--force", action="store_true", help="allow OUT to be IN (overwrite the input)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of a sentence")
    _add_common(p)
    _add_batch(p, writes=True)

    def body(args: argparse.Namespace) -> int:
        progress = _quiet(args)
        if _is_batch(args.input):
            return _batch("embed", args, _message(args))
        inp = _check_input(args.input)
        out = _check_output(inp, args.output, args.force)
        message, key = _message(args), _key(args)
        wm = _load(args)
        wm.encode_message(message, key)  # a message that does not fit fails before any mesh work
        t0 = time.perf_counter()
        result = wm.watermark(inp, message, key, out=out, overwrite=args.force, progress=progress)
        seconds = time.perf_counter() - t0
        report, d = result.report, result.distortion
        info = {"input": str(inp), "output": str(out), "model": wm.name, "num_bits": wm.num_bits,
                "message": message if not hasattr(message, "tolist") else "".join(map(str, message.tolist())),
                "key": key is not None, "mode": report.get("mode"),
                "network_vertices": report.get("network_vertices"),
                "refine_steps": wm.settings.network.refine.steps,
                "spectral": report.get("spectral_channel", False),
                "lattice": report.get("lattice_channel", False), "radial": report.get("radial_channel", False),
                "invariant": report.get("invariant_channel", False), "budget": wm.budget.name,
                "budget_mrms": wm.budget.mrms, "distortion": d, "seconds": round(seconds, 3)}
        if args.json:
            print(json.dumps(info))
        else:
            print(f"wrote {out} (message {_short(message)}, {'with' if key is not None else 'without'} key, "
                  f"budget {wm.budget.name}, {seconds:.2f} s; MRMS {d['mrms_diag']:.2g} and Hausdorff <= "
                  f"{d['hd_diag']:.2g} of the diagonal, normal change {d['ndev_mean']:.2f} deg mean, "
                  f"{d['ndev_p99']:.2f} deg 99th pct, {d['flipped']} faces folded)")
        return EXIT_OK

    return _run("meshwm embed", p, argv, body)


# --------------------------------------------------------------------------------------------
# extract
# --------------------------------------------------------------------------------------------

EXTRACT_HELP = """\
Read the watermark message of a mesh file (blind: the original is not needed).

Exit code 0 when a code word decoded cleanly, 1 when not (no watermark, wrong key or model, or too
much damage; `meshwm detect` gives a p-value), 2 on bad input.

examples:
  meshwm extract bunny_wm.obj
  meshwm extract scan_wm.ply --key-file secret.txt --int --json
  meshwm extract 'marked/**/*.obj' --key-file secret.txt --report found.csv
"""


def extract_main(argv: list[str]) -> int:
    """``meshwm extract IN [--key K] [--model M] [--int | --raw] [--json]``."""
    p = _Parser(prog="meshwm extract", description=EXTRACT_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="IN", help=f"mesh file ({_FORMATS}), or many: a folder, a glob or @list.txt")
    _add_key(p)
    _add_model(p)
    p.add_argument("--no-search", dest="rotation_search", action="store_false",
                   help="read the mesh only as given (default: also in 52 slightly turned poses, see the README)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--int", dest="as_int", action="store_true", help="decode the payload as an integer ID")
    g.add_argument("--raw", action="store_true", help="print the raw payload bits (no error correction)")
    p.add_argument("--json", action="store_true", help="print JSON (message, ok, bits, per-bit confidence)")
    _add_common(p)
    _add_batch(p, writes=False)

    def body(args: argparse.Namespace) -> int:
        progress = _quiet(args)
        if _is_batch(args.input):
            if args.raw or args.as_int:
                raise MeshWMError("--int and --raw read one file at a time")
            return _batch("extract", args)
        inp = _check_input(args.input)
        key = _key(args)
        wm = _load(args)
        kind = "bits" if args.raw else "int" if args.as_int else "text"
        res = wm.extract(inp, key, kind=kind, progress=progress)
        if args.json:
            print(json.dumps({"input": str(inp), "model": wm.name, "kind": kind,
                              "coherence": {"lattice": res.report.get("lattice_coherence"),
                                            "radial": res.report.get("radial_coherence"),
                                            ("invariant" if wm.budget.invisible_channels else "spectral"):
                                                res.report.get("coherence")},
                              "invariant_pvalue": res.report.get("invariant_pvalue"), **res.to_dict()}))
        elif kind == "bits":
            print("".join(map(str, res.bits.tolist())))
        elif res.ok:
            print(f"message: {res.message!r} (decoded cleanly, {res.num_bit_errors} bit(s) corrected, "
                  f"mean confidence {res.confidence.mean():.2f}; random bits decode this close with "
                  f"probability {res.chance:.2g})")
            if res.chance > CHANCE_WARNING:
                print(f"note: that could be chance; `meshwm detect {args.input} --message TEXT` tests "
                      "whether this mark is yours", file=sys.stderr)
        elif res.channel is None and wm.budget.invisible_channels:
            print("no watermark found: no channel of this key is present (not watermarked, another key, "
                  "another budget family, or too damaged)")
        elif wm.budget.invisible_channels:
            print(f"a watermark of this key is present ({res.channel}), but its message is too damaged to "
                  f"decode; `meshwm detect {args.input} --message TEXT` tests a text you expect")
        else:
            print(f"no message: the extracted bits are not a code word (mean confidence "
                  f"{res.confidence.mean():.2f}); not watermarked, another key or model, or too damaged")
        return EXIT_OK if res.ok else EXIT_NEGATIVE

    return _run("meshwm extract", p, argv, body)


# --------------------------------------------------------------------------------------------
# detect
# --------------------------------------------------------------------------------------------

DETECT_HELP = """\
Is a mesh watermarked? Prints a p-value; exit code 0 = detected, 1 = not detected, 2 = bad input.

With the expected message (--message/--int/--bits) the test is binomial on all bits: at the default
--fpr 1e-6 a 64-bit model needs 51 matching bits. Without it the test is blind: the bits are decoded
to the nearest code word and the p-value bounds the chance that any of the 2^48 code words comes
that close; it cannot go below 2^-16 = 1.5e-5 (default 64-bit code), so blind detection runs at
FPR 1.5e-5 and needs an exact code word. Pass the message for FPR 1e-6.

examples:
  meshwm detect suspect.obj --key-file secret.txt --message "ACME-0042"
  meshwm detect suspect.obj --key "my secret"
  meshwm detect suspect.ply --int 1234567 --fpr 1e-9 --json
"""


def detect_main(argv: list[str]) -> int:
    """``meshwm detect IN [--key K] [--message M | --int N | --bits B] [--fpr F] [--json]``."""
    p = _Parser(prog="meshwm detect", description=DETECT_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="IN", help=f"mesh file ({_FORMATS}), or many: a folder, a glob or @list.txt")
    _add_key(p)
    _add_message(p, required=False)
    p.add_argument("--fpr", type=float, default=None,
                   help="false-positive rate (default 1e-6 with a message; blind: the code's floor, 1.5e-5)")
    _add_model(p)
    p.add_argument("--no-search", dest="rotation_search", action="store_false",
                   help="read the mesh only as given (default: also in 52 slightly turned poses, see the README)")
    p.add_argument("--json", action="store_true", help="print JSON")
    _add_common(p)
    _add_batch(p, writes=False)

    def body(args: argparse.Namespace) -> int:
        progress = _quiet(args)
        if args.fpr is not None and not 0 < args.fpr <= 1:
            raise MeshWMError(f"--fpr: expected 0 < fpr <= 1, got {args.fpr}")
        if _is_batch(args.input):
            return _batch("detect", args, _message(args))
        inp = _check_input(args.input)
        message, key = _message(args), _key(args)
        wm = _load(args)
        det = wm.detect(inp, key, message=message, fpr=args.fpr, progress=progress)
        if args.json:
            print(json.dumps({"input": str(inp), "model": wm.name, **det.to_dict()}))
        else:
            how = (f"blind test, FPR {det.fpr:.2g}; pass --message for FPR 1e-6" if det.blind
                   else f"threshold {det.threshold} at FPR {det.fpr:.2g}")
            found = f", message {det.message!r}" if det.blind and det.detected and det.message is not None else ""
            poses = f" in the best of {det.poses} poses" if det.poses > 1 else ""
            print(f"detected: {'yes' if det.detected else 'no'}  p-value {det.pvalue:.3g} "
                  f"({det.num_matching}/{det.num_bits} bits match{poses}; {how}){found}")
        return EXIT_OK if det.detected else EXIT_NEGATIVE

    return _run("meshwm detect", p, argv, body)


# --------------------------------------------------------------------------------------------
# attack
# --------------------------------------------------------------------------------------------

ATTACK_HELP = """\
Apply one of the evaluation attacks to a mesh file, to try robustness by hand.

Strengths are in the evaluation's units, on the mesh normalised to the unit cube (e.g. Gaussian
noise sigma 0.01 = 1 % of the bounding box); `--list` shows every attack, its unit, the evaluation
grid and the training strength (the default). Attacks that keep the connectivity write a faithful
copy of the input (UVs and colours kept); cropping, simplification, subdivision and reordering write
a plain mesh.

examples:
  meshwm attack --list
  meshwm attack bunny_wm.obj noisy.obj --attack gaussian_noise --strength 0.01
  meshwm attack bunny_wm.obj simple.obj --attack simplification --strength 0.5 --seed 3
"""


def _attack_table() -> str:
    from lit_meshwm.attacks import default_grid
    from lit_meshwm.attacks.files import default_strength

    lines = [f"{'attack':<22s} {'strength (unit)':<58s} {'grid':<30s} default"]
    for e in default_grid():
        grid = ", ".join(f"{s:g}" for s in e.strengths)
        lines.append(f"{e.family:<22s} {e.label:<58s} {grid:<30s} {default_strength(e):g}")
    return "\n".join(lines)


def attack_main(argv: list[str]) -> int:
    """``meshwm attack IN OUT --attack NAME [--strength S] [--seed N] [--force]`` (``--list`` lists them)."""
    p = _Parser(prog="meshwm attack", description=ATTACK_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="IN", nargs="?", help=f"mesh file ({_FORMATS})")
    p.add_argument("output", metavar="OUT", nargs="?", help="where to write the attacked mesh")
    p.add_argument("--attack", "-a", default=None, metavar="NAME", help="attack family (see --list)")
    p.add_argument("--strength", "-s", type=float, default=None,
                   help="strength in the attack's unit (default: its training strength or mid-grid value)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the attack (default 0)")
    p.add_argument("--force", action="store_true", help="allow OUT to be IN")
    p.add_argument("--list", action="store_true", help="list the attacks and exit")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    _add_common(p)

    def body(args: argparse.Namespace) -> int:
        if args.list:
            print(_attack_table())
            return EXIT_OK
        if not args.input or not args.output or not args.attack:
            raise _UsageError("meshwm attack: error: IN, OUT and --attack are required (see --help or --list)")
        _quiet(args)
        inp = _check_input(args.input)
        out = _check_output(inp, args.output, args.force)
        from lit_meshwm.attacks.files import apply_attack_file

        info = apply_attack_file(inp, out, args.attack, args.strength, args.seed)
        if args.json:
            print(json.dumps(info))
        else:
            print(f"wrote {out} ({info['attack']} at strength {info['strength']:g}, "
                  f"{info['vertices_in']} -> {info['vertices_out']} vertices)")
        return EXIT_OK

    def guarded(args: argparse.Namespace) -> int:
        try:
            return body(args)
        except _UsageError as exc:
            print(str(exc), file=sys.stderr)
            return EXIT_BAD_INPUT

    return _run("meshwm attack", p, argv, guarded)


