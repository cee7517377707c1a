"""Where the default embedding's time goes: cProfile of one ``load().watermark`` of a procedural mesh.

The mesh is ``irregular_ellipsoid(N)`` of :mod:`lit_meshwm.evaluation.bench` (**procedural**, the bench's
mesh); the stages are the functions named in the table, cumulative seconds (a solve or ARPACK's own work is
its own time). Run it with one thread; to compare two versions, run both in the same conditions (a git
worktree of the other commit on ``PYTHONPATH``, from that worktree's folder).

Usage::

    OMP_NUM_THREADS=1 python scripts/profile_embed.py --vertices 100000
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import lit_meshwm
from lit_meshwm.evaluation.bench import irregular_ellipsoid

# (label, function (or the tuple of names it had), file it is in or None, "cum": the function of that name with
# its callees / "own": the own time of every function whose name contains it, built-ins included)
STAGES = (
    ("eigsh (ARPACK, with its factorisation where it makes one)", "eigsh", "arpack", "cum"),
    ("  shift-invert solves", "'solve' of 'SuperLU'", None, "own"),
    ("  ARPACK's own work (dsaupd + dseupd)", "_wrap", None, "own"),
    ("factorisation (splu)", "splu", "linsolve", "cum"),
    ("two-level start of the coarse basis (from ~37k vertices)", "_two_level_start", "spectral", "cum"),
    ("laplacian_basis", "laplacian_basis", "spectral", "cum"),
    ("layout (basis, signs, smoothing matrix)", "_layout", "invariant", "cum"),
    ("placements along the surface", ("surface_placements", "surface_placement"), "invariant", "cum"),  # (before 28)
    ("step search", "_largest_step", "invariant", "cum"),
    ("read-back", "read", "invisible", "cum"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000)
    args = parser.parse_args()
    verts, faces = irregular_ellipsoid(args.vertices)
    wm = lit_meshwm.load()
    profile = cProfile.Profile()
    profile.enable()
    t0 = time.perf_counter()
    wm.watermark((verts, faces), "ACME-0042", key="k")
    total = time.perf_counter() - t0
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    print(f"{'whole embedding':60s} {total:7.2f} s")
    for label, name, where, kind in STAGES:
        cum = kind == "cum"
        names = name if isinstance(name, tuple) else (name,)
        seconds = sum(row[3 if cum else 2] for (path, _, func), row in stats.items()
                      if (func in names if cum else name in func) and (where is None or where in path))
        print(f"{label:60s} {seconds:7.2f} s")


if __name__ == "__main__":
    main()
