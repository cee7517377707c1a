"""The radial channel's presence statistic on meshes without the mark: is it ~N(0, 1), as its threshold assumes?

For every mesh (the real files of ``--meshes``, default ``../shared/meshes``, and ``--procedural`` meshes of
the general corpus), every salt of ``--salts`` and every step exponent the reader tries, the statistic
``z`` of :class:`lit_meshwm.watermark.radial.RadialChannel` is computed with its gates off (no coherence
threshold, no balance check, no order check), and the order ``|mean exp(4 pi i t)|`` the reader requires
to be at least ``min_order`` is recorded.

Usage::

    python scripts/radial_null.py --out results/radial_null.json
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from lit_meshwm.evaluation.cases import load_mesh_files, procedural_meshes
from lit_meshwm.watermark.radial import RadialChannel, _frame


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", default="../shared/meshes")
    p.add_argument("--procedural", type=int, default=20)
    p.add_argument("--salts", type=int, default=40)
    p.add_argument("--out", type=Path, default=Path("results/radial_null.json"))
    args = p.parse_args()
    real = load_mesh_files([args.meshes]) if Path(args.meshes).is_dir() else []
    meshes = real + procedural_meshes(args.procedural)
    gated = RadialChannel()
    ungated = RadialChannel(min_coherence=-np.inf, min_each=0, min_order=0.0)
    zs, orders = [], []
    for mesh in meshes:
        v, f = mesh.vertices, mesh.faces
        c, radius = _frame(v)
        j0 = ungated.exponent(radius, v, f)
        for salt in range(args.salts):
            index, names = ungated.carriers(f, len(v), salt)
            if len(index) < ungated.num_bits or j0 is None:
                continue
            r = np.linalg.norm(v[index] - c, axis=1)
            for j in range(j0 - ungated.search, j0 + ungated.search + 1):
                t = r / (radius * 2.0**-j)
                orders.append(float(abs(np.exp(4j * np.pi * t).mean())))
                found = ungated._read_at(t, names, salt, j)
                if found is not None:
                    zs.append(found.coherence)
    z = np.array(zs)
    res = {"meshes": len(meshes), "real": len(real), "reads": len(z), "z_mean": float(z.mean()),
           "z_sd": float(z.std()), "z_max": float(z.max()), "z_at_threshold": int((z >= gated.min_coherence).sum()),
           "order_max": float(max(orders)), "order_at_gate": int((np.array(orders) >= gated.min_order).sum())}
    print(f"{res['meshes']} meshes ({res['real']} real), {res['reads']} ungated reads: z mean {res['z_mean']:.2f}, "
          f"sd {res['z_sd']:.2f}, max {res['z_max']:.2f}, {res['z_at_threshold']} at >= {gated.min_coherence:g}; "
          f"order max {res['order_max']:.3f}, {res['order_at_gate']} at >= {gated.min_order:g}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
