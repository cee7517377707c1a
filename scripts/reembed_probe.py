"""How often an owner's mark survives a second embedding under another key, on one mesh file.

Each case embeds ``OWN-r`` with the owner's key, embeds ``EVIL-r`` over it with another key, and asks
``detect`` for the owner's text (the default settings, as ``scripts/security_checks.py`` does for
``--reembeds`` texts). Prints the cases detected and the matching bits of each (of 64; the threshold is
what ``detect`` needs at its false-positive rate). To compare two versions, run both (a git worktree of
the other commit on ``PYTHONPATH``, from that worktree's folder).

Usage::

    OMP_NUM_THREADS=1 python scripts/reembed_probe.py ../shared/meshes/skull.obj --cases 24
"""
from __future__ import annotations

import argparse

import numpy as np
import trimesh

import lit_meshwm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh")
    parser.add_argument("--cases", type=int, default=24)
    args = parser.parse_args()
    mesh = trimesh.load(args.mesh, process=False)  # the file's own vertices and faces
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    wm = lit_meshwm.load()
    found = []
    for r in range(args.cases):
        marked, _ = wm.embed((v, f), f"OWN-{r}", key="owner-key")
        wiped, _ = wm.embed((marked, f), f"EVIL-{r:04d}", key=f"other-key-{r}")
        found.append(wm.detect((wiped, f), key="owner-key", message=f"OWN-{r}"))
    matching = [d.num_matching for d in found]
    detected = sum(d.detected for d in found)
    print(f"{args.mesh}: owner's mark detected after a second embedding in {detected} / {len(found)} cases; "
          f"matching bits {matching} (mean {np.mean(matching):.1f}, threshold {found[0].threshold})")


if __name__ == "__main__":
    main()
