"""The command line, in one place: ``python -m lit_meshwm`` / ``meshwm``.

This module dispatches: ``fit | validate | test | predict`` go to :class:`MeshWMCLI` (LightningCLI,
configs in ``conf/``); the other subcommands (listed in :data:`COMMANDS`) to their own modules,
imported only when used, so that ``--help`` and argument errors answer at once:

- :mod:`~lit_meshwm.cli.meshwm`: ``embed``, ``extract``, ``detect``, ``attack`` (files, folders, globs);
- :mod:`~lit_meshwm.cli.viz`: ``viz displacement | spectrum``;
- :mod:`~lit_meshwm.cli.describe`: ``data describe``;
- ``evaluate``, ``roundtrip``, ``bench``, ``sweep``: the harness (:mod:`lit_meshwm.evaluation`).
"""
from __future__ import annotations

import importlib
import logging
import os
import sys
from typing import Optional

from lit_meshwm.errors import MeshWMError
from lit_meshwm.training.config import lightning_main

LIGHTNING_COMMANDS = ("fit", "validate", "test", "predict")
# subcommand -> (module, function(argv) -> exit code, one-line help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "evaluate": ("lit_meshwm.evaluation.evaluate", "main",
                 "robustness curves and the paper's Table 1 for a model or baseline"),
    "bench": ("lit_meshwm.evaluation.bench", "main", "latency, throughput and large-mesh timings (writes bench.json)"),
    "roundtrip": ("lit_meshwm.evaluation.roundtrip", "main",
                  "does a text survive embed, attack, extract? (roundtrip.json)"),
    "embed": ("lit_meshwm.cli.meshwm", "embed_main", "watermark a mesh file with a text, integer or bits"),
    "extract": ("lit_meshwm.cli.meshwm", "extract_main", "read the message back from a mesh file"),
    "detect": ("lit_meshwm.cli.meshwm", "detect_main", "is a mesh watermarked? (p-value, exit 1 if not)"),
    "attack": ("lit_meshwm.cli.meshwm", "attack_main", "apply an evaluation attack to a mesh file"),
    "viz": ("lit_meshwm.cli.viz", "main", "displacement colormaps and Laplace-Beltrami spectra"),
    "data": ("lit_meshwm.cli.describe", "main", "describe a dataset config (counts, sizes, sample PNG)"),
    "sweep": ("lit_meshwm.cli.sweep", "main", "run an ablation sweep and write its comparison table"),
}


class _StderrHandler(logging.StreamHandler):
    """Writes to the *current* ``sys.stderr`` (which tests and notebooks replace)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def _setup_logging() -> None:
    logger = logging.getLogger("lit_meshwm")
    if not logger.handlers:
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("[lit_meshwm] %(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False


def _prog() -> str:
    """How the user called us: ``meshwm`` (the console script) or ``python -m lit_meshwm``."""
    return "meshwm" if os.path.basename(sys.argv[0] or "").startswith("meshwm") else "python -m lit_meshwm"


def usage() -> str:
    lines = [f"usage: {_prog()} {{fit,validate,test,predict," + ",".join(COMMANDS) + "} ...", ""]
    lines.append("  fit/validate/test/predict   train or evaluate a model (LightningCLI; --help for options)")
    for name, (_, _, help_) in COMMANDS.items():
        lines.append(f"  {name:<27s} {help_}")
    return "\n".join(lines)


def main(argv: Optional[list[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    _setup_logging()
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2

    cmd = argv[0]
    try:
        if cmd in LIGHTNING_COMMANDS:
            lightning_main(argv)
            return 0
        if cmd in COMMANDS:
            module, func, _ = COMMANDS[cmd]
            return int(getattr(importlib.import_module(module), func)(argv[1:]) or 0)
    except MeshWMError as exc:
        print(f"meshwm: error: {exc}", file=sys.stderr)
        return 2
    print(f"meshwm: unknown command {cmd!r}\n\n{usage()}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
