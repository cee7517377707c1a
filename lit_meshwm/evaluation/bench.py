"""``python -m lit_meshwm bench``: speed of the paper network on this machine, all figures from one run.

    python -m lit_meshwm bench --out bench.json [--quick] [--baselines] [--sizes 10000,100000,1000000]
        [--api_sizes 100000,1000000]

Measures: single-mesh embed / extract latency on the 778-vertex Hand stand-in (median over ``--repeats``
runs after warm-up) for the sparse CSR fast path and for PyG's gather/scatter message passing (the
reference) in the same process; training throughput (forward + backward + Adam step, batch 32);
graph building from faces; large procedural meshes (torus grids) embedded and extracted in one
subprocess per size (wall time and peak resident memory). Timings are medians; the thread count is recorded.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np


def _median_ms(fn: Callable[[], object], repeats: int, warmup: int = 10) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000 * statistics.median(times)


def _hand_batch(num: int):
    from torch_geometric.data import Batch

    from lit_meshwm.data import mesh_to_data
    from lit_meshwm.data.procedural import hand

    faces = hand.hand_template().faces
    meshes = [mesh_to_data(v, faces) for v in hand.generate_hands(num, seed=123)]
    return meshes, Batch.from_data_list(meshes)


def _nets(sparse: bool, seed: int = 0):
    import torch

    from lit_meshwm.models import MeshEmbedder, MeshExtractor

    torch.manual_seed(seed)
    return MeshEmbedder(sparse=sparse), MeshExtractor(sparse=sparse)


def bench_latency(repeats: int) -> dict:
    import torch

    meshes, _ = _hand_batch(1)
    mesh = meshes[0]
    msg = torch.randint(0, 2, (1, 64)).float()
    out: dict[str, float] = {"num_vertices": int(mesh.num_nodes)}
    for label, sparse in (("csr", True), ("gather_scatter", False)):
        emb, ext = (m.eval() for m in _nets(sparse))
        with torch.inference_mode():
            out[f"embed_ms_{label}"] = _median_ms(lambda: emb(mesh.pos, mesh.edge_index, msg), repeats)
            out[f"extract_ms_{label}"] = _median_ms(lambda: ext(mesh.pos, mesh.edge_index), repeats)
    out["embed_speedup"] = out["embed_ms_gather_scatter"] / out["embed_ms_csr"]
    out["extract_speedup"] = out["extract_ms_gather_scatter"] / out["extract_ms_csr"]
    return out


def bench_training(batch_size: int, steps: int) -> dict:
    import torch

    from lit_meshwm.attacks import RandomAttack, paper_attacks
    from lit_meshwm.losses import WatermarkLoss
    from lit_meshwm.models import Watermarker

    _, batch = _hand_batch(batch_size)
    out: dict[str, float] = {"batch_size": batch_size}
    for label, sparse in (("csr", True), ("gather_scatter", False)):
        emb, ext = _nets(sparse)
        wm = Watermarker(emb, ext, RandomAttack(paper_attacks()))
        loss_fn = WatermarkLoss()
        opt = torch.optim.Adam(wm.parameters(), lr=1e-4)
        gen = torch.Generator().manual_seed(0)

        def step():
            msg = torch.randint(0, 2, (batch_size, 64), generator=gen).float()
            res = wm(batch, msg, generator=gen)
            loss = loss_fn(res["msg_logits"], msg, batch.pos, res["pos_w"], batch.face, batch.edge_index)["loss"]
            opt.zero_grad()
            loss.backward()
            opt.step()

        sec = _median_ms(step, steps, warmup=2) / 1000
        out[f"step_s_{label}"] = sec
        out[f"meshes_per_s_{label}"] = batch_size / sec
    return out


def bench_graph_building(repeats: int) -> dict:
    import torch

    from lit_meshwm.data.procedural import hand
    from lit_meshwm.geometry import edges_from_faces, mean_adjacency

    face = torch.tensor(np.asarray(hand.hand_template().faces), dtype=torch.long).t().contiguous()
    edges = edges_from_faces(face, 778)
    return {
        "edges_from_faces_ms": _median_ms(lambda: edges_from_faces(face, 778), repeats),
        "csr_from_edges_ms": _median_ms(lambda: mean_adjacency(edges, 778), repeats),
    }


def torus_grid(num_vertices: int):
    """A ``n x m`` torus grid with about ``num_vertices`` vertices (numpy verts, faces)."""
    from lit_meshwm.data.procedural.synthetic import torus

    m = max(8, int(round((num_vertices / 4) ** 0.5)))
    n = max(8, num_vertices // m)
    return torus(n, m)


def irregular_ellipsoid(num_vertices: int, seed: int = 0, axes=(1.0, 0.62, 0.38)):
    """A procedural mesh with irregular connectivity like a scanned asset: the convex hull of
    ``num_vertices`` points spread evenly over an ellipsoid with three different axes, with smooth bumps.

    (A sphere or a regular grid would not do: their connectivity spectra are degenerate, and the
    pose-invariant channel declines such meshes, see ``docs/invisible.md``.)"""
    from scipy.spatial import ConvexHull

    rng, a = np.random.default_rng(seed), np.asarray(axes, dtype=np.float64)
    pts: list[np.ndarray] = []
    while sum(map(len, pts)) < num_vertices:  # area-uniform: accept by the area scale of sphere -> ellipsoid
        d = rng.standard_normal((2 * num_vertices, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        w = np.linalg.norm(d / a, axis=1)
        pts.append(d[rng.random(len(d)) < w / w.max()])
    d = np.concatenate(pts)[:num_vertices]
    faces = ConvexHull(d * a).simplices.astype(np.int64)
    p0, p1, p2 = d[faces[:, 0]], d[faces[:, 1]], d[faces[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), p0) < 0
    faces[inward] = faces[inward][:, [0, 2, 1]]  # outward normals
    k = rng.standard_normal((6, 3))
    bumps = sum(np.sin(d @ k[i] * (1.5 + i) + i) for i in range(len(k))) / len(k)
    return d * a * (1.0 + 0.08 * bumps[:, None]), faces


def _rotation(axis, angle: float) -> np.ndarray:
    """The ``(3, 3)`` rotation by ``angle`` (radians) about ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * cross + (1.0 - math.cos(angle)) * cross @ cross


def _default_child(num_vertices: int) -> dict:
    """Runs in its own process: the default settings (invisible budget, key) on an irregular ellipsoid."""
    import lit_meshwm

    verts, faces = irregular_ellipsoid(num_vertices)
    row: dict[str, Any] = {"num_vertices": int(len(verts))}
    t0 = time.perf_counter()
    wm = lit_meshwm.load()
    row["load_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    result = wm.watermark((verts, faces), "ACME-0042", key="k")
    marked = result.mesh
    row["embed_s"] = time.perf_counter() - t0
    row["embed_stages"] = _stage_seconds(result.report)
    row["invariant_channel"] = bool(result.report.get("invariant_channel"))
    row["mrms_diag"] = result.distortion["mrms_diag"]
    t0 = time.perf_counter()
    res = wm.extract(marked, key="k")
    row["extract_s"] = time.perf_counter() - t0
    row["read_back"] = res.message == "ACME-0042"
    row["extract_channel"] = res.channel
    # a copy moved by a similarity (46 deg about an oblique axis, scaled by 1.7, translated), read as a new
    # process would (nothing cached)
    from lit_meshwm.geometry.cache import ConnectivityCache

    ConnectivityCache.clear_all()
    turned = marked[0] @ (1.7 * _rotation((1.0, 2.0, 3.0), 0.8)).T + np.array([3.0, -2.0, 5.0]), marked[1]
    t0 = time.perf_counter()
    res = wm.extract(turned, key="k")
    row["extract_turned_s"] = time.perf_counter() - t0
    row["read_turned"] = res.message == "ACME-0042"
    row["torch_imported"] = "torch" in sys.modules
    row["peak_rss_mb"] = _peak_rss_mb()
    return row


def _peak_rss_mb() -> float:
    """Peak resident memory of this process (``VmHWM``; ``ru_maxrss`` survives ``exec`` on Linux and
    would report the parent's peak)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _large_child(num_vertices: int) -> dict:
    """Runs in its own process: embed and extract one large mesh; peak RSS of this process."""
    import torch

    from lit_meshwm.data import mesh_to_data

    base_rss = _peak_rss_mb()
    verts, faces = torus_grid(num_vertices)
    t0 = time.perf_counter()
    mesh = mesh_to_data(verts, faces)
    t_graph = time.perf_counter() - t0
    emb, ext = (m.eval() for m in _nets(True))
    msg = torch.randint(0, 2, (1, 64)).float()
    with torch.inference_mode():
        emb(mesh.pos[:100], mesh.edge_index[:, :0], msg)  # warm-up of the kernels
        t0 = time.perf_counter()
        pos_w = emb(mesh.pos, mesh.edge_index, msg)
        t_embed = time.perf_counter() - t0
        t0 = time.perf_counter()
        ext(pos_w, mesh.edge_index)
        t_extract = time.perf_counter() - t0
    return {
        "num_vertices": int(mesh.num_nodes),
        "num_faces": int(mesh.face.size(1)),
        "graph_s": t_graph,
        "embed_s": t_embed,
        "extract_s": t_extract,
        "peak_rss_mb": _peak_rss_mb(),
        "rss_after_imports_mb": base_rss,
    }


def _stage_seconds(timings: dict) -> dict:
    """The per-stage seconds and counts of a result's ``report`` (JSON-safe)."""
    return {k: float(v) if isinstance(v, float) else v for k, v in timings.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}


def _api_child(num_vertices: int) -> dict:
    """Runs in its own process: the user API (the default shipped model) on one large torus: the
    default (invisible) budget, and the robust budget with its informed embedding and with ``refine=0``
    (one network pass)."""
    import lit_meshwm

    verts, faces = torus_grid(num_vertices)
    row: dict[str, Any] = {"num_vertices": int(len(verts))}
    wm = lit_meshwm.load()
    t0 = time.perf_counter()
    result = wm.watermark((verts, faces), "ACME-0042", key="k")
    row["embed_s_invisible"] = time.perf_counter() - t0
    row["invisible_channel"] = bool(result.report.get("invariant_channel"))
    t0 = time.perf_counter()
    res = wm.extract(result.mesh, key="k")
    row["extract_s_invisible"] = time.perf_counter() - t0
    row["extract_channel_invisible"] = res.channel
    for label, refine in (("refine", None), ("refine0", 0)):
        wm = lit_meshwm.load(budget="robust", **({} if refine is None else {"refine": refine}))
        t0 = time.perf_counter()
        result = wm.watermark((verts, faces), "ACME-0042")
        marked = result.mesh
        row[f"embed_s_{label}"] = time.perf_counter() - t0
        if refine is None:
            row["refine_steps"] = wm.settings.network.refine.steps
            row["network_vertices"] = int(result.report["network_vertices"])
            row["embed_stages"] = _stage_seconds(result.report)
            t0 = time.perf_counter()
            res = wm.extract(marked)
            row["extract_s"] = time.perf_counter() - t0
            row["extract_channel"] = res.channel
            row["extract_stages"] = _stage_seconds(res.report)
            no_lattice = lit_meshwm.load(budget="robust", lattice=False)  # as a mesh the lattice does not read
            t0 = time.perf_counter()
            res = no_lattice.extract(marked)
            row["extract_s_no_lattice"] = time.perf_counter() - t0
            row["extract_channel_no_lattice"] = res.channel  # network above 60k
    row["peak_rss_mb"] = _peak_rss_mb()
    return row


def bench_large(size: int, threads: Optional[int], flag: str = "--_large") -> dict:
    cmd = [sys.executable, "-m", "lit_meshwm", "bench", flag, str(size)]
    if threads:
        cmd += ["--threads", str(threads)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"num_vertices": size, "error": proc.stderr.strip().splitlines()[-1] if proc.stderr else "failed"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _cli_wall(args: list[str], env: Optional[dict] = None) -> tuple[float, int]:
    """Wall seconds and exit code of one ``python -m lit_meshwm ...`` process (one torch thread)."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "lit_meshwm", *args], capture_output=True, text=True,
                          env={**os.environ, "OMP_NUM_THREADS": "1", **(env or {})})
    return time.perf_counter() - t0, proc.returncode


def procedural_folder(folder: Path, num: int, min_vertices: int = 500, max_vertices: int = 3000) -> list[Path]:
    """``num`` meshes of the procedural general corpus (its 11 families in turn) as OBJ files."""
    import trimesh

    from lit_meshwm.data.procedural.shapes import FAMILIES, make_mesh
    from lit_meshwm.data.procedural.surface import mesh_problems

    folder.mkdir(parents=True, exist_ok=True)
    rng, i = np.random.default_rng(7), 0
    paths: list[Path] = []
    while len(paths) < num:
        family = FAMILIES[i % len(FAMILIES)]
        i += 1
        v, f = make_mesh(family, rng, min_vertices, max_vertices)
        if len(f) and not mesh_problems(v, f):
            path = folder / f"{len(paths):04d}_{family}.obj"
            trimesh.Trimesh(v, f, process=False).export(path)
            paths.append(path)
    return paths


def bench_cli(num_files: int) -> dict:
    """The command line as a user meets it: ``--help``, one 1k-vertex ``embed`` from a cold start, and
    a folder of ``num_files`` procedural meshes with ``--jobs 1`` and ``--jobs 2`` (whole-command wall)."""
    import tempfile

    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="meshwm_bench_cli_") as tmp_name:
        tmp = Path(tmp_name)
        out["help_s"], _ = _cli_wall(["embed", "--help"])
        import trimesh

        v, f = irregular_ellipsoid(1000)
        trimesh.Trimesh(v, f, process=False).export(tmp / "ellipsoid_1k.obj")
        out["embed_1k_wall_s"], code = _cli_wall(["embed", str(tmp / "ellipsoid_1k.obj"), str(tmp / "w.obj"),
                                                  "-m", "ACME-0042", "--key", "k", "-q"])
        out["embed_1k_exit"] = code
        if num_files:
            paths = procedural_folder(tmp / "in", num_files)
            sizes = []
            for p in paths:
                loaded = trimesh.load(p, process=False)
                assert isinstance(loaded, trimesh.Trimesh)  # an OBJ of one mesh loads as that mesh
                sizes.append(len(loaded.vertices))
            batch = {"files": len(paths), "vertices_min": min(sizes), "vertices_max": max(sizes),
                     "vertices_mean": float(np.mean(sizes))}
            for jobs in (1, 2):
                batch[f"jobs{jobs}_s"], batch[f"jobs{jobs}_exit"] = _cli_wall(
                    ["embed", str(tmp / "in"), str(tmp / f"out{jobs}"), "-m", "ACME-0042", "--key", "k", "-q",
                     "--jobs", str(jobs)])
            batch["speedup"] = batch["jobs1_s"] / batch["jobs2_s"]
            same = all((tmp / "out1" / p.name).read_bytes() == (tmp / "out2" / p.name).read_bytes()
                       for p in paths if (tmp / "out1" / p.name).exists())
            batch["same_bytes"] = bool(same)
            out["batch"] = batch
    return out


def bench_baselines(repeats: int) -> dict:
    from lit_meshwm.baselines import BASELINES, build_baseline

    meshes, _ = _hand_batch(1)
    verts, faces = meshes[0].pos.double().numpy(), meshes[0].face.t().numpy()
    bits = np.random.default_rng(0).integers(0, 2, 64)
    out = {}
    for name in BASELINES:
        wm = build_baseline(name)
        n = 3 if name == "lm" else repeats
        vw = wm.embed(verts, faces, bits)
        out[f"{name}_embed_ms"] = _median_ms(lambda: wm.embed(verts, faces, bits), n, warmup=1)
        out[f"{name}_extract_ms"] = _median_ms(lambda: wm.extract(vw, faces), n, warmup=1)
    return out


def print_table(res: dict) -> None:
    lat, tr = res["latency_778"], res["training"]
    rows = [
        ("embed, 778 vertices (ms)", lat["embed_ms_csr"], lat["embed_ms_gather_scatter"], lat["embed_speedup"]),
        ("extract, 778 vertices (ms)", lat["extract_ms_csr"], lat["extract_ms_gather_scatter"], lat["extract_speedup"]),
        (f"train step, batch {tr['batch_size']} (s)", tr["step_s_csr"], tr["step_s_gather_scatter"],
         tr["step_s_gather_scatter"] / tr["step_s_csr"]),
        ("training throughput (meshes/s)", tr["meshes_per_s_csr"], tr["meshes_per_s_gather_scatter"],
         tr["meshes_per_s_csr"] / tr["meshes_per_s_gather_scatter"]),
    ]
    print(f"lit_meshwm bench — {res['machine']['threads']} threads, torch {res['machine']['torch']}")
    print(f"{'':34s} {'CSR (ours)':>12s} {'gather/scatter':>15s} {'ratio':>7s}")
    for name, a, b, r in rows:
        print(f"{name:34s} {a:12.3f} {b:15.3f} {r:7.2f}x")
    g = res["graph_building"]
    print(f"graph from faces (778 v): edges {g['edges_from_faces_ms']:.3f} ms, CSR {g['csr_from_edges_ms']:.3f} ms")
    if res["large"]:
        print(f"{'large mesh':>12s} {'embed s':>9s} {'extract s':>10s} {'graph s':>8s} {'peak RSS MB':>12s}")
    for row in res["large"]:
        if "error" in row:
            print(f"{row['num_vertices']:12d} error: {row['error']}")
        else:
            print(f"{row['num_vertices']:12d} {row['embed_s']:9.3f} {row['extract_s']:10.3f} {row['graph_s']:8.3f} "
                  f"{row['peak_rss_mb']:12.0f}")
    if res.get("api"):
        print(f"{'user API':>12s} {'embed s':>9s} {'(refine 0)':>10s} {'extract s':>10s} {'no lattice':>10s} "
              f"{'peak RSS MB':>12s}")
    for row in res.get("api", []):
        if "error" in row:
            print(f"{row['num_vertices']:12d} error: {row['error']}")
        else:
            print(f"{row['num_vertices']:12d} {row['embed_s_refine']:9.3f} {row['embed_s_refine0']:10.3f} "
                  f"{row['extract_s']:10.3f} {row.get('extract_s_no_lattice', float('nan')):10.3f} "
                  f"{row['peak_rss_mb']:12.0f}")
    for key, value in res.get("baselines", {}).items():
        print(f"baseline {key}: {value:.2f}")


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m lit_meshwm bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="bench.json")
    p.add_argument("--repeats", type=int, default=100, help="timed runs per latency figure (after warm-up)")
    p.add_argument("--train_steps", type=int, default=10)
    p.add_argument("--batch_size", type=int, default=32)
    p.add_argument("--sizes", default="10000,100000,1000000", help="large-mesh vertex counts ('' to skip)")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--quick", action="store_true", help="few repeats, small sizes (a smoke run)")
    p.add_argument("--baselines", action="store_true", help="also time the classical baselines")
    p.add_argument("--api_sizes", default="100000,1000000",
                   help="vertex counts for the user-API timings, embed with and without refinement ('' to skip)")
    p.add_argument("--default_sizes", default=None, metavar="N,N,...",
                   help="only the default settings (invisible budget, a key) on irregular ellipsoids of these "
                        "vertex counts, one process each: embed, extract, peak memory")
    p.add_argument("--_default", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--cli", type=int, default=None, metavar="N",
                   help="only the command line: --help, a cold 1k-vertex embed, and a folder of N procedural "
                        "meshes with --jobs 1 and --jobs 2 (0: no folder)")
    p.add_argument("--_large", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--_api", type=int, default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args._default is not None:  # before torch: the default settings run without it
        print(json.dumps(_default_child(args._default)))
        return 0
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    if args._large is not None:
        print(json.dumps(_large_child(args._large)))
        return 0
    if args._api is not None:
        print(json.dumps(_api_child(args._api)))
        return 0
    if args.default_sizes:
        rows = [bench_large(int(n), args.threads, "--_default") for n in args.default_sizes.split(",") if n]
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"default": rows}, indent=2) + "\n")
        print(f"{'vertices':>9s} {'load s':>7s} {'embed s':>8s} {'extract s':>9s} {'read':>5s} {'turned s':>9s} "
              f"{'read':>5s} {'MRMS/diag':>10s} {'peak MB':>8s}  torch")
        for r in rows:
            if "error" in r:
                print(f"{r['num_vertices']:9d} error: {r['error']}")
                continue
            print(f"{r['num_vertices']:9d} {r['load_s']:7.2f} {r['embed_s']:8.2f} {r['extract_s']:9.3f} "
                  f"{'yes' if r['read_back'] else 'no':>5s} {r['extract_turned_s']:9.3f} "
                  f"{'yes' if r['read_turned'] else 'no':>5s} {r['mrms_diag']:10.2e} {r['peak_rss_mb']:8.0f}  "
                  f"{'imported' if r['torch_imported'] else 'not imported'}")
        print(f"wrote {args.out}")
        return 0
    if args.cli is not None:
        from lit_meshwm.watermark.batch import default_jobs

        res: dict[str, Any] = {"machine": {"cores": default_jobs(), "python": platform.python_version()},
                               "cli": bench_cli(args.cli)}
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
        c = res["cli"]
        print(f"meshwm embed --help: {c['help_s']:.2f} s; "
              f"one 1k-vertex embed, whole command: {c['embed_1k_wall_s']:.2f} s")
        if "batch" in c:
            b = c["batch"]
            print(f"folder of {b['files']} procedural meshes ({b['vertices_min']}-{b['vertices_max']} vertices): "
                  f"--jobs 1 {b['jobs1_s']:.1f} s, --jobs 2 {b['jobs2_s']:.1f} s, speed-up {b['speedup']:.2f}x, "
                  f"same bytes: {b['same_bytes']}")
        print(f"wrote {args.out}")
        return 0
    if args.quick:
        args.repeats, args.train_steps, args.batch_size, args.sizes, args.api_sizes = 5, 2, 4, "2000", "6000"
    res = {
        "machine": {"threads": torch.get_num_threads(), "torch": torch.__version__, "python": platform.python_version(),
                    "processor": platform.processor() or platform.machine()},
        "latency_778": bench_latency(args.repeats),
        "training": bench_training(args.batch_size, args.train_steps),
        "graph_building": bench_graph_building(args.repeats),
        "large": [bench_large(int(s), args.threads) for s in args.sizes.split(",") if s],
        "api": [bench_large(int(s), args.threads, "--_api") for s in args.api_sizes.split(",") if s],
    }
    if args.baselines:
        res["baselines"] = bench_baselines(max(3, args.repeats // 10))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
    print_table(res)
    print(f"wrote {args.out}")
    return 0
