"""Does a text survive embed -> attack -> extract through every file format the API writes?

    python scripts/formats_roundtrip.py [--meshes a.obj b.obj ...]

Each mesh (default: three of ../shared/meshes) is moved to other units and position (x 37.5, offset),
written as PLY, STL, OFF, GLB and OBJ, watermarked file to file (``wm.embed(path, out=...)``),
attacked file to file (``meshwm attack``'s ``apply_attack_file``, same format) and read back
(``wm.extract(path)``). Prints one row per mesh and format: the text back or not, and which channel
read it (spe = spectral, lat = coordinate lattice, net = network). Exploration aid, not a benchmark.
"""
from __future__ import annotations

import argparse
import logging
import tempfile
from pathlib import Path

import numpy as np
import trimesh

import lit_meshwm
from lit_meshwm.attacks.files import apply_attack_file
from lit_meshwm.evaluation.cases import default_shared_meshes

FORMATS = ("ply", "stl", "off", "glb", "obj")
ATTACKS = [("identity", None), ("crop", 0.8), ("simplification", 0.3), ("simplification", 0.1),
           ("gaussian_noise", 0.03), ("rotation", 15.0)]


def main() -> None:
    p = argparse.ArgumentParser()
    shared = default_shared_meshes()
    p.add_argument("--meshes", nargs="*", default=[str(shared / n) for n in
                                                   ("smpl_hand_lowres.obj", "spot.obj", "armadillo_remeshed.obj")])
    args = p.parse_args()
    logging.getLogger("lit_meshwm").setLevel(logging.ERROR)
    wm = lit_meshwm.load()
    tmp = Path(tempfile.mkdtemp(prefix="meshwm_formats_"))
    ok = total = 0
    for src in map(Path, args.meshes):
        mesh = trimesh.load(src, process=False, force="mesh")
        mesh.vertices = np.asarray(mesh.vertices) * 37.5 + np.array([250.0, -80.0, 12.0])
        for ext in FORMATS:
            inp, out = tmp / f"{src.stem}.{ext}", tmp / f"{src.stem}_wm.{ext}"
            mesh.export(inp)
            wm.embed(inp, "ACME-0042", key="k", out=out, overwrite=True)
            row = []
            for attack, strength in ATTACKS:
                target = out
                if attack != "identity":
                    target = tmp / f"{src.stem}_{attack}.{ext}"
                    apply_attack_file(out, target, attack, strength, seed=1)
                read = wm.extract(target, key="k")
                good = read.message == "ACME-0042"
                ok, total = ok + good, total + 1
                row.append(f"{attack}{'' if strength is None else f'={strength:g}'}: "
                           f"{'ok' if good else 'FAIL'} ({(read.channel or '-')[:3]})")
            print(f"{src.stem:24s} {ext:4s} " + ", ".join(row), flush=True)
    print(f"{ok} of {total} texts back")


if __name__ == "__main__":
    main()
