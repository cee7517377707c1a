"""``python -m lit_meshwm viz {displacement,spectrum} ...``: look at a watermark from the shell.

Examples::

    python -m lit_meshwm viz displacement hand.obj hand_wm.obj --out fig.png --ply fig.ply
    python -m lit_meshwm viz displacement hand.obj hand_wm.obj --attacked hand_noisy.obj --out fig.png
    python -m lit_meshwm viz spectrum a.obj b.obj --watermarked a_wm.obj b_wm.obj --out spec.png --k 100
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Optional

from lit_meshwm.errors import MeshWMError

log = logging.getLogger(__name__)
PROG = "meshwm viz"


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments in one line (exit 2) instead of usage + error."""

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected WIDTHxHEIGHT, e.g. 800x600") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"{text!r}: each side must be 16..4096 pixels")
    return w, h


def _positive_int(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not an integer") from None
    if k < 1:
        raise argparse.ArgumentTypeError(f"{k}: must be >= 1")
    return k


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a number") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"{x}: must be > 0")
    return x


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Look at a watermark: displacement colormaps and Laplace-Beltrami power spectra.",
        epilog="Renderer: $LIT_MESHWM_RENDERER=offscreen|legacy|matplotlib|auto picks the first one tried "
               "(Open3D offscreen -> Open3D legacy EGL -> matplotlib); the figure's footer and the log say "
               "which one drew it.",
    )
    sub = parser.add_subparsers(dest="what", metavar="{displacement,spectrum}", parser_class=_Parser)

    d = sub.add_parser(
        "displacement",
        help="per-vertex displacement colormap of a watermarked mesh (PNG, PLY, window)",
        description="Colour the ORIGINAL mesh by the per-vertex l2 distance to WATERMARKED (same vertex "
                    "order; the colour bar is in the files' own units), optionally next to the watermarked "
                    "and an attacked copy. Writes a PNG and/or a vertex-coloured PLY.",
    )
    d.add_argument("original", type=Path, help="the original mesh file (OBJ/PLY/OFF/STL/GLB)")
    d.add_argument("watermarked", type=Path, help="the watermarked mesh file, same vertices in the same order")
    d.add_argument("--out", "-o", type=Path, help="PNG to write (default: ORIGINAL_STEM_displacement.png "
                                                  "next to WATERMARKED unless only --ply/--show is given)")
    d.add_argument("--attacked", type=Path, help="an attacked copy to draw as a third panel (any topology)")
    d.add_argument("--ply", type=Path, help="also write the original mesh with displacement vertex colours "
                                            "(and the displacement as vertex 'quality') as PLY")
    d.add_argument("--show", action="store_true", help="open an interactive Open3D window (skipped when headless)")
    d.add_argument("--no-watermarked", action="store_true", help="draw only the coloured original (and --attacked)")
    d.add_argument("--cmap", default="viridis", help="matplotlib colormap (default: viridis)")
    d.add_argument("--vmax", type=_positive_float, help="top of the colour scale in mesh units "
                                                         "(default: the largest displacement)")
    d.add_argument("--units", default="mesh units", help="unit name on the colour bar (default: 'mesh units')")
    d.add_argument("--size", type=_size, default=(800, 600), metavar="WxH", help="pixels per panel (default: 800x600)")
    d.add_argument("--view", type=float, nargs=2, default=(30.0, 20.0), metavar=("AZIMUTH", "ELEVATION"),
                   help="camera angles in degrees (default: 30 20)")
    d.add_argument("--up", choices=("x", "y", "z"), default="y", help="the axis drawn upwards (default: y)")
    d.add_argument("--renderer", choices=("auto", "offscreen", "legacy", "matplotlib"),
                   help="renderer to try first (default: $LIT_MESHWM_RENDERER or auto)")
    d.add_argument("--title", help="figure title (default: the displacement statistics)")
    d.add_argument("--before", action="store_true", help="also draw the original in grey, before the watermarked")
    d.add_argument("--flat", action="store_true", help="flat shading: each face lit by its own normal, so "
                   "dents, creases and folded faces show")

    s = sub.add_parser(
        "spectrum",
        help="mean and residual power spectra in the cotangent Laplace-Beltrami eigenbasis",
        description="Mean power spectrum of the ORIGINAL meshes in their Laplace-Beltrami eigenbases and, "
                    "with --watermarked, the residual spectrum of (watermarked - original), coefficients "
                    "ordered by eigenvalue (log scale).",
    )
    s.add_argument("originals", type=Path, nargs="+", metavar="ORIGINAL", help="original mesh files")
    s.add_argument("--watermarked", "-w", type=Path, nargs="+", metavar="WATERMARKED",
                   help="watermarked files, one per ORIGINAL in the same order")
    s.add_argument("--out", "-o", type=Path, required=True, help="PNG to write")
    s.add_argument("--k", type=_positive_int, default=100, help="eigenvectors per mesh (default: 100)")
    s.add_argument("--json", type=Path, help="also write the spectra as JSON")
    s.add_argument("--title", help="figure title")
    return parser


def _check_png(path: Path, flag: str) -> None:
    if path.suffix.lower() != ".png":
        raise MeshWMError(f"{flag} {path}: must end in .png")


def _displacement(args) -> int:
    from lit_meshwm.viz.displacement import displacement_from_files

    out = args.out
    if out is None and args.ply is None and not args.show:
        out = args.watermarked.with_name(f"{args.original.stem}_displacement.png")
    if out is not None:
        _check_png(out, "--out")
    if args.ply is not None and args.ply.suffix.lower() != ".ply":
        raise MeshWMError(f"--ply {args.ply}: must end in .ply")
    w, h = args.size
    res = displacement_from_files(
        args.original, args.watermarked, out=out, attacked=args.attacked, ply=args.ply, show=args.show,
        show_watermarked=not args.no_watermarked, cmap=args.cmap, vmax=args.vmax, units=args.units, width=w,
        height=h, renderer=args.renderer, azimuth=args.view[0], elevation=args.view[1],
        up_axis="xyz".index(args.up), title=args.title, flat=args.flat,
        show_original=args.before,
    )
    st = res.stats
    fb = f" after {', '.join(f.split(':')[0] for f in res.fallbacks)} failed" if res.fallbacks else ""
    print(f"displacement ({args.units}): max {st['max']:.4g}  mean {st['mean']:.4g}  RMS {st['rms']:.4g}")
    print(f"renderer: {res.renderer}{fb} ({sum(res.frame_seconds) / max(len(res.frame_seconds), 1):.3f} s per frame)")
    for p in (res.png, res.ply):
        if p is not None:
            print(f"wrote {p}")
    return 0


def _spectrum(args) -> int:
    from lit_meshwm.viz.spectrum import spectrum_from_files

    _check_png(args.out, "--out")
    res = spectrum_from_files(args.originals, args.watermarked, args.out, args.k, args.title)
    if args.json is not None:
        from lit_meshwm.io import atomic_write

        atomic_write(args.json, lambda tmp: Path(tmp).write_text(json.dumps(res.to_dict(), indent=1)), suffix=".json")
        print(f"wrote {args.json}")
    if res.residual is not None:
        print(f"residual power in the lowest 10% of {res.k} coefficients: {res.low_frequency_share():.1%}")
    print(f"wrote {args.out}")
    return 0


def main(argv: Optional[list[str]] = None) -> int:
    """Entry point of ``python -m lit_meshwm viz``; returns the exit code (2 = bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad argument (2, already reported in one line)
        return int(exc.code or 0)
    if args.what is None:
        parser.print_help()
        return 2
    try:
        return _displacement(args) if args.what == "displacement" else _spectrum(args)
    except MeshWMError as exc:
        print(f"{PROG} {args.what}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
