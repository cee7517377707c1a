"""``python -m lit_meshwm roundtrip``: does a text survive embed -> attack -> extract through the user API?

    python -m lit_meshwm roundtrip --out results/roundtrip                    # defaults (a few minutes, 1 core)
    python -m lit_meshwm roundtrip --model runs/x/best.ckpt --messages 5 --out DIR
    python -m lit_meshwm roundtrip --meshes a.obj dir/ --procedural 0 --hands 0 --attacks identity,rotation=15
    python -m lit_meshwm roundtrip --limit 1 --messages 1 --out /tmp/rt           # a smoke run

Issue #8's acceptance check: "embed a text, apply each of the paper's attacks at its training strength
and the benchmark's milder ones, extract: the text comes back exactly in >= 95 % of cases;
unwatermarked meshes and wrong keys are reported as not detected". This is a benchmark, not a test:
it prints tables, writes ``roundtrip.json`` (everything, per mesh and per case, with each read's
payload logits, so that decoders can be compared offline) and ``table.md``, and exits 0 whatever the
numbers are.

**Meshes.** ``--meshes`` files and folders (default: every mesh in ``../shared/meshes`` next to the
repository, if that folder exists; smallest file first), the *real* group; plus the *procedural*
group: the first ``--procedural`` meshes of :class:`lit_meshwm.data.GeneralMeshDataModule`'s test
split (same seeds, so the same meshes; families round-robin, 500-5000 vertices, never trained on)
and the first ``--hands`` meshes of the Hand stand-in's test split (``conf/hand.yaml``: frames
1604.. of ``sample_hand_params(1654, seed 0)``, the shipped Hand model's own domain). ``--limit N``
keeps at most N meshes per group.

**One case** = one mesh, one text, one attack. A text: ``--messages`` K texts per mesh, seeded by
the mesh name, 4 to ``codec().text_capacity`` characters of the codec alphabet (9 for the 64-bit
default code). The mesh is watermarked with ``wm.embed((vertices, faces), text, key)`` in its own
units (a file is read as a user's would be: ``process=False``, UV seams split), attacked, and read
with ``wm.extract`` and ``wm.detect`` exactly as a user would. Per case: exact text (``ok`` and the
same text), bit accuracy (raw payload bits against the embedded ones), decoded cleanly (``ok``),
wrong text (``ok`` with another text: a silent failure), detected (``wm.detect`` with the expected
message: binomial test at FPR 1e-6), detected blind (``wm.detect`` without it: FPR 1.5e-5 with
the default code) and which channel extraction read (``spectral``, with its lattice ``coherence``;
``lattice``, the coordinate lattice, with ``lattice_coherence``; else the network). A failing attack or
API call counts as a failed case (``error`` in the JSON).

**Attacks** (``--attacks``; ``identity`` = no attack) are applied the way ``meshwm attack`` applies
them to a file (:func:`attack_arrays` mirrors :func:`lit_meshwm.attacks.files.apply_attack_file`; with
``--files`` the real function is used on real files): the watermarked mesh is merged by position,
normalised to the unit cube (bounding-box centre, longest side 1: the frame of the training data,
where the training attacks acted, so Gaussian sigma 0.03 and the other strengths mean what they
meant in training), attacked in those units, and put back in the mesh's own units; the API then
brings the attacked mesh to its own network frame before reading it (``evaluate`` does not
re-normalise, see its docstring; the model's ``normalization`` is recorded in the JSON). Default: the paper's
four attack layers at their training strengths (rotation 15 deg per axis, Gaussian noise sigma 0.03,
Laplacian smoothing alpha 0.2, cropping keep 0.8) and the milder end of the SMI 2010 benchmark
(uniform noise 0.05 % / 0.1 %, quantisation 11 / 10 bits, similarity transform without rotation,
vertex and face reordering, 5 Laplacian iterations, simplification 10 % / 30 %). Every case has its
own attack seed (from ``--seed``, mesh, text and attack).

**False positives**: every unwatermarked original read with the key (and the embedded text as the
expected message), and every watermarked mesh (no attack) read with ``--wrong_keys`` other keys:
detected / detected blind / decodes a text / decodes the embedded text; all should be 0.

**Embedding settings**: the model's defaults (informed embedding, :mod:`lit_meshwm.watermark.refine`), or
``--refine STEPS`` and ``--set KEY=JSON`` for any :func:`lit_meshwm.load` setting (``proxy_smoothing=0``,
``refine='{"w_curvature": 3}'``). **Distortion** per mesh: the vertex RMS displacement and the paper's
``l_cur``, both in the unit cube of the original (:func:`mesh_distortion`, mean over its texts).

The pipeline remembers its last readings by mesh content (the network does not depend on the key
or the message), so detection and the wrong-key checks cost no extra network passes; decoding and
detection are the API's own code. ``embed_s`` / ``extract_s`` are wall times of one
``wm.embed`` / ``wm.extract`` call (medians per mesh; extract on meshes not yet seen).
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

import lit_meshwm
from lit_meshwm.errors import MeshWMError
from lit_meshwm.evaluation.cases import (
    GROUPS,
    AttackSpec,
    MeshCase,
    attack_arrays,
    default_attacks,
    default_shared_meshes,
    hand_meshes,
    load_mesh_files,
    parse_attacks,
    procedural_meshes,
)
from lit_meshwm.geometry import edges_from_faces
from lit_meshwm.io import export_mesh
from lit_meshwm.watermark import measure_distortion
from lit_meshwm.watermark.messages import remove_key

__all__ = ["main", "make_messages", "run_roundtrip", "table_md"]

DISTORTION_KEYS = ("rms", "l_cur", "mrms_diag", "hd_diag", "ndev_mean", "ndev_p99", "flipped")
METRICS = ("exact", "bit_acc", "ok", "wrong_text", "detected", "detected_blind", "spectral", "lattice", "radial",
           "invariant")
FP_METRICS = ("detected", "detected_blind", "decodes", "decodes_embedded")
TARGET = 0.95
# conf/hand.yaml's HandDataModule: 1554 train + 50 val + 50 test stand-in frames, seed 0
# --------------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------------


def _seed(*parts: Any) -> int:
    return int.from_bytes(hashlib.sha256(repr(parts).encode()).digest()[:8], "little") & ((1 << 63) - 1)


def make_messages(codec, num: int, seed: int, name: str) -> list[str]:
    """``num`` texts for mesh ``name``: 4 (or fewer, if the capacity is smaller) to ``text_capacity``
    characters of the codec alphabet, seeded by ``(seed, name)``."""
    cap = int(codec.text_capacity)
    if cap < 1:
        raise MeshWMError(f"the model's code holds no text (text capacity {cap})")
    rng = np.random.default_rng(_seed("messages", seed, name))
    alphabet = codec.alphabet
    out = []
    for _ in range(num):
        length = int(rng.integers(min(4, cap), cap + 1))
        out.append("".join(alphabet[int(i)] for i in rng.integers(0, len(alphabet), length)))
    return out


# --------------------------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------------------------


def _read(wm, mesh, key, text: str) -> dict:
    """One read of a (possibly attacked) mesh: extract, detect with the text, detect blind."""
    t0 = time.perf_counter()
    ext = wm.extract(mesh, key=key)
    t_extract = time.perf_counter() - t0
    channel = ext.channel
    coherence = ext.report.get("coherence")  # the spectral (or invariant) channel's coherence (None: not read)
    lattice_z = ext.report.get("lattice_coherence")  # the coordinate lattice's (None: not read or absent)
    payload = remove_key(wm.encode_message(text, key), key)  # (L,) payload bits of the embedded text
    det = wm.detect(mesh, key=key, message=text)
    blind = wm.detect(mesh, key=key)
    return {
        "exact": bool(ext.ok and ext.message == text),
        "bit_acc": float(np.mean(ext.bits == payload)),
        "ok": bool(ext.ok),
        "wrong_text": bool(ext.ok and ext.message != text),
        "detected": bool(det.detected),
        "detected_blind": bool(blind.detected),
        "spectral": channel == "spectral",  # read through the spectral channel
        "lattice": channel is not None and "lattice" in channel,  # the coordinate lattice took part
        "radial": channel is not None and "radial" in channel,  # the radial channel took part
        "invariant": channel is not None and "invariant" in channel,  # the pose-invariant channel took part
        "coherence": None if coherence is None else round(float(coherence), 3),
        "lattice_coherence": None if lattice_z is None else round(float(lattice_z), 3),
        "decoded": ext.message,
        "num_matching": int(det.num_matching),
        "pvalue": float(det.pvalue),
        "mean_confidence": float(ext.confidence.mean()),
        "logits": [round(float(x), 4) for x in ext.logits],  # payload domain: decoders can be compared offline
        "extract_s": t_extract,
    }


def _settings_record(settings) -> dict:
    """The settings a run used, JSON-ready (the fields earlier runs recorded, by their flat names)."""
    flat = settings.flat()
    return {"proxy_threshold": flat["proxy_threshold"], "normalization": flat["normalization"],
            "proxy_vertices": flat["proxy_vertices"], "proxy_smoothing": flat["proxy_smoothing"],
            "curvature_repair": flat["curvature_repair"], "refine": dataclasses.asdict(flat["refine"]),
            "budget": dataclasses.asdict(flat["budget"])}


def _failed(exc: BaseException) -> dict:
    return {**{m: (0.0 if m == "bit_acc" else False) for m in METRICS}, "decoded": None,
            "error": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:200]}


def _rates(rows: list[dict], metrics: Sequence[str]) -> dict:
    out: dict[str, Any] = {"n": len(rows), "errors": sum("error" in r for r in rows)}
    for m in metrics:
        out[m] = float(np.mean([float(r[m]) for r in rows])) if rows else None
    return out


def _write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    import trimesh

    return export_mesh(trimesh.Trimesh(vertices, faces, process=False), path)


def run_mesh(wm, mesh: MeshCase, attacks: Sequence[AttackSpec], num_messages: int, key, wrong_keys: Sequence,
             seed: int = 0, files_dir: Optional[Path] = None) -> dict:
    """All cases of one mesh (see the module docstring); the pipeline reads each attacked mesh once for
    its extract and two detects (it remembers its last reads)."""
    from lit_meshwm.attacks.files import apply_attack_file

    texts = make_messages(wm.codec(key), num_messages, seed, mesh.name)
    cases: list[dict] = []
    unmarked: list[dict] = []
    wrong: list[dict] = []
    embed_s, distortion, modes = [], [], set()
    work = None
    if files_dir is not None:  # the user's file path end to end
        work = Path(files_dir) / mesh.name
        work.mkdir(parents=True, exist_ok=True)
        original = mesh.path if mesh.path is not None else _write_obj(work / "original.obj", mesh.vertices, mesh.faces)
        suffix = original.suffix.lower()
    for m, text in enumerate(texts):
        t0 = time.perf_counter()
        try:
            if work is None:
                result = wm.watermark((mesh.vertices, mesh.faces), text, key=key)
            else:
                result = wm.watermark(original, text, key=key, out=work / f"marked{suffix}", overwrite=True)
            marked = result.mesh
        except (MeshWMError, ValueError, RuntimeError) as exc:
            for spec in attacks:
                cases.append({"message": m, "attack": spec.key, **_failed(exc)})
            continue
        embed_s.append(time.perf_counter() - t0)
        if work is None:
            distortion.append(mesh_distortion(mesh.vertices, marked[0], mesh.faces))
        modes.add((result.report.get("mode"), int(result.report.get("network_vertices", 0))))
        for spec in attacks:
            case_seed = _seed("attack", seed, mesh.name, m, spec.key)
            t0 = time.perf_counter()
            try:
                if spec.family == "identity":
                    attacked = marked
                elif work is None:
                    attacked = attack_arrays(marked[0], marked[1], spec, case_seed)
                else:
                    target = work / f"attacked{suffix}"
                    apply_attack_file(marked, target, spec.family, spec.strength, case_seed)
                    attacked = target
                t_attack = time.perf_counter() - t0
                row = _read(wm, attacked, key, text)
                row["attack_s"] = t_attack
            except (MeshWMError, ValueError, RuntimeError) as exc:
                row = _failed(exc)
            cases.append({"message": m, "attack": spec.key, **row})
        # false positives: the unmarked original with the key, the marked mesh with other keys
        reads = [(unmarked, (mesh.vertices, mesh.faces) if work is None else original, key)]
        reads += [(wrong, marked, wk) for wk in wrong_keys]
        for rows, subject, read_key in reads:
            try:
                rows.append(_fp_row(wm, subject, read_key, text, m, key))
            except (MeshWMError, ValueError, RuntimeError) as exc:
                rows.append({"message": m, **{k: False for k in FP_METRICS}, "error": str(exc).split("\n")[0][:200]})
    by_attack = {spec.key: _rates([c for c in cases if c["attack"] == spec.key], METRICS) for spec in attacks}
    extract_times = [c["extract_s"] for c in cases if "extract_s" in c]
    mode = sorted(modes)[0] if modes else (None, 0)
    return {
        "name": mesh.name, "group": mesh.group, "source": mesh.source,
        "vertices": int(len(mesh.vertices)), "faces": int(len(mesh.faces)),
        "mode": mode[0], "network_vertices": mode[1],
        "embed_s": statistics.median(embed_s) if embed_s else None,
        "extract_s": statistics.median(extract_times) if extract_times else None,
        "messages": texts,
        "distortion": {k: float(np.mean([d[k] for d in distortion])) for k in DISTORTION_KEYS} if distortion else None,
        "attacks": by_attack,
        "all_attacks": _rates(cases, METRICS),
        "false_positives": {"unmarked": _rates(unmarked, FP_METRICS), "wrong_key": _rates(wrong, FP_METRICS)},
        "cases": cases,
        "false_positive_cases": {"unmarked": unmarked, "wrong_key": wrong},
    }


def mesh_distortion(vertices: np.ndarray, marked: np.ndarray, faces: np.ndarray) -> dict:
    """What the watermark costs, in the unit cube of the original (longest bounding-box side 1):
    ``rms`` = vertex RMS displacement, ``l_cur`` = the curvature-consistency term of the training
    loss between the original and the watermarked mesh (the paper's l_cur metric); and in the mesh's own
    units (:func:`lit_meshwm.watermark.measure_distortion`): ``mrms_diag``, ``hd_diag``, ``ndev_mean``,
    ``ndev_p99``, ``flipped``."""
    import torch

    from lit_meshwm.losses.curvature import curvature_consistency

    v = np.asarray(vertices, dtype=np.float64)
    scale = float(np.ptp(v, axis=0).max())
    pos, pos_w = torch.as_tensor(v / scale), torch.as_tensor(np.asarray(marked, dtype=np.float64) / scale)
    face = torch.as_tensor(np.asarray(faces, dtype=np.int64).T.copy())
    l_cur = curvature_consistency(pos, pos_w, face, edges_from_faces(face, len(v)))
    return {"rms": float((pos_w - pos).pow(2).sum(1).mean().sqrt()), "l_cur": float(l_cur),
            **measure_distortion(v, marked, faces)}


def _fp_row(wm, mesh, read_key, text: str, m: int, key) -> dict:
    """A read that should find nothing (unmarked mesh, or another key): what did it find?"""
    ext = wm.extract(mesh, key=read_key)
    det = wm.detect(mesh, key=read_key, message=text)
    blind = wm.detect(mesh, key=read_key)
    return {"message": m, "wrong_key": read_key != key, "detected": bool(det.detected),
            "detected_blind": bool(blind.detected), "decodes": bool(ext.ok),
            "decodes_embedded": bool(ext.ok and ext.message == text), "num_matching": int(det.num_matching),
            "pvalue": float(det.pvalue)}


def summarise(meshes: list[dict], attacks: Sequence[AttackSpec]) -> dict:
    """Per group (and ``"all"``): per attack the mean over meshes of the per-mesh rates, plus pooled case counts."""
    out: dict[str, Any] = {}
    groups = [g for g in GROUPS if any(m["group"] == g for m in meshes)]
    groups += sorted({m["group"] for m in meshes} - set(groups))
    for g in groups + ["all"]:
        ms = [m for m in meshes if g == "all" or m["group"] == g]
        if not ms:
            continue
        per_attack = {}
        for spec in attacks:
            rows = [m["attacks"][spec.key] for m in ms]
            per_attack[spec.key] = {"meshes": len(rows), "cases": sum(r["n"] for r in rows),
                                    "exact_cases": int(round(sum(r["exact"] * r["n"] for r in rows if r["n"]))),
                                    **{k: float(np.mean([r[k] for r in rows if r["n"]])) if any(r["n"] for r in rows)
                                       else None for k in METRICS}}
        cases = [c for m in ms for c in m["cases"]]
        paper = [c for c in cases if c["attack"] in {a.key for a in attacks if a.source.startswith("paper")}]
        bench = [c for c in cases if c["attack"] in {a.key for a in attacks if a.source.startswith("benchmark")}]
        fps = {kind: _rates([r for m in ms for r in m["false_positive_cases"][kind]], FP_METRICS)
               for kind in ("unmarked", "wrong_key")}
        out[g] = {
            "meshes": len(ms), "attacks": per_attack, "false_positives": fps,
            "exact": _pooled(cases), "exact_paper_attacks": _pooled(paper), "exact_benchmark_attacks": _pooled(bench),
        }
    return out


def _pooled(cases: list[dict]) -> dict:
    n, k = len(cases), sum(bool(c["exact"]) for c in cases)
    return {"cases": n, "exact_cases": k, "rate": k / n if n else None, "target": TARGET,
            "met": bool(n and k / n >= TARGET)}


def run_roundtrip(wm, meshes: Sequence[MeshCase], attacks: Optional[Sequence[AttackSpec]] = None,
                  num_messages: int = 3, key: Any = "meshwm-roundtrip", num_wrong_keys: int = 4, seed: int = 0,
                  files: bool = False, log=None) -> dict:
    """The whole benchmark on ``meshes`` with watermarker ``wm``; returns the JSON-ready result dict."""
    attacks = list(default_attacks() if attacks is None else attacks)
    wrong_keys = [f"{key}/wrong-{j}" for j in range(num_wrong_keys)]
    codec = wm.codec(key)
    t_start = time.perf_counter()
    results = []
    with tempfile.TemporaryDirectory(prefix="meshwm_roundtrip_") as tmp:
        for i, mesh in enumerate(meshes):
            res = run_mesh(wm, mesh, attacks, num_messages, key, wrong_keys, seed, Path(tmp) if files else None)
            results.append(res)
            if log is not None:
                a, fp = res["all_attacks"], res["false_positives"]
                log(f"[{i + 1}/{len(meshes)}] {mesh.group} {mesh.name}: {res['vertices']} v ({res['mode']}), "
                    f"embed {_fmt_s(res['embed_s'])}, extract {_fmt_s(res['extract_s'])}; exact {_pct(a['exact'])} %, "
                    f"bits {_pct1(a['bit_acc'])} %, detected {_pct(a['detected'])} % of {a['n']} cases; "
                    f"unmarked detected "
                    f"{_pct(fp['unmarked']['detected'])} %, wrong key detected {_pct(fp['wrong_key']['detected'])} %")
    return {
        "model": {"name": wm.name, "num_bits": wm.num_bits, "ecc_symbols": wm.ecc_symbols,
                  "text_capacity": int(codec.text_capacity), **_settings_record(wm.settings)},
        "settings": {"messages_per_mesh": num_messages, "key": key if isinstance(key, (str, int)) else repr(key),
                     "wrong_keys": num_wrong_keys, "seed": seed, "files": bool(files), "target": TARGET,
                     "detect_fpr": 1e-6, "detect_blind_fpr": max(1e-6, codec.blind_pvalue(0))},
        "attacks": [{"key": a.key, "family": a.family, "strength": a.strength, "source": a.source, "label": a.label()}
                    for a in attacks],
        "summary": summarise(results, attacks),
        "meshes": results,
        "elapsed_s": time.perf_counter() - t_start,
    }


# --------------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------------


def _pct(x: Optional[float]) -> str:
    return "-" if x is None else f"{100 * x:.0f}"


def _pct1(x: Optional[float]) -> str:
    return "-" if x is None else f"{100 * x:.1f}"


def _fmt_s(x: Optional[float]) -> str:
    return "-" if x is None else f"{x:.3f} s"


def _distortion(mesh: dict, name: str) -> str:
    d = mesh.get("distortion")
    return "-" if not d or name not in d else f"{d[name]:.4f}" if name in ("rms", "l_cur") else f"{d[name]:.3g}"


def table_md(res: dict) -> str:
    """The markdown report: headline, attack table (rows = attacks, columns = groups), false positives, timings."""
    summ, model, st = res["summary"], res["model"], res["settings"]
    groups = [g for g in summ if g != "all"]
    lines = [f"# Round trips through the user API: {model['name']}", ""]
    counts = ", ".join(f"{summ[g]['meshes']} {g}" for g in groups)
    lines.append(f"{len(res['meshes'])} meshes ({counts}), "
                 f"{st['messages_per_mesh']} texts per mesh (up to {model['text_capacity']} characters), "
                 f"{len(res['attacks'])} attacks, key {'set' if st['key'] is not None else 'none'}, seed {st['seed']}"
                 f"{', through files' if st['files'] else ''}; {res.get('elapsed_s', 0):.0f} s.")
    refine, budget = model.get("refine"), model.get("budget")
    if budget is not None and budget.get("mrms") is not None:
        lines.append(f"Embedding: budget {budget['name']} (MRMS {budget['mrms']:g} of the diagonal, normal change "
                     f"<= {budget['max_normal_deg']:g} deg at the 99th percentile and "
                     f"<= {budget.get('max_mean_normal_deg', float('nan')):g} deg on average): keyed "
                     "pose-invariant spectral channel, keyed coordinate lattice and keyed radial channel, no network.")
    elif refine is not None:
        lines.append("Embedding: " + (f"informed, {refine['steps']} steps (lr {refine['lr']:g}, margin "
                                      f"{refine['margin']:g}, w_curvature {refine['w_curvature']:g})"
                                      if refine["steps"] else "one network pass (refine 0)")
                     + (f"; proxy: curvature repair, {model['curvature_repair']} steps."
                        if model.get("curvature_repair") else f"; proxy smoothing {model.get('proxy_smoothing')}."))
    if res.get("command"):
        lines.append("Command: `" + " ".join(res["command"]) + "`")
    lines.append("")
    for g in groups + ["all"]:
        e, p, b = summ[g]["exact"], summ[g]["exact_paper_attacks"], summ[g]["exact_benchmark_attacks"]
        verdict = "met" if e["met"] else "NOT met"
        lines.append(f"- **{g}**: exact text in {e['exact_cases']} / {e['cases']} cases ({_pct1(e['rate'])} %; "
                     f"paper attacks {_pct1(p['rate'])} %, benchmark attacks {_pct1(b['rate'])} %): "
                     f"target >= {100 * TARGET:.0f} % {verdict}")
    lines += ["", "Per attack, mean over meshes of the per-mesh rates (%): exact = the text back exactly; bits = "
              "raw bit accuracy; clean = a code word decoded (ok); det = detected with the expected text "
              f"(FPR {st['detect_fpr']:g}); blind = detected without it (FPR {st['detect_blind_fpr']:.2g}); "
              "spec = read through the connectivity's spectral channel, lat = the coordinate lattice took part, "
              "rad = the radial channel took part, inv = the pose-invariant channel took part (none of them: "
              "the network).", ""]
    head = "| attack | strength | from |" + "".join(
        f" {g}: exact | bits | clean | det | blind | spec | lat | rad | inv |" for g in groups)
    lines += [head, "|" + "---|" * (3 + 9 * len(groups))]
    for a in res["attacks"]:
        strength = "-" if a["strength"] is None else f"{a['strength']:g}"
        row = f"| {a['family']} | {strength} ({a['label']}) | {a['source']} |"
        for g in groups:
            r = summ[g]["attacks"][a["key"]]
            row += f" {_pct(r['exact'])} | {_pct1(r['bit_acc'])} | {_pct(r['ok'])} | {_pct(r['detected'])} | " \
                   f"{_pct(r['detected_blind'])} | {_pct(r.get('spectral'))} | {_pct(r.get('lattice'))} | " \
                   f"{_pct(r.get('radial'))} | {_pct(r.get('invariant'))} |"
        lines.append(row)
    lines += ["", "False positives (% of reads; all should be 0): unmarked = each original read with the key and "
              f"each embedded text as the expected message; wrong key = each watermarked mesh read with "
              f"{st['wrong_keys']} other keys.", "",
              "| check | group | reads | detected | detected blind | decodes a text | decodes the embedded text |",
              "|---|---|---|---|---|---|---|"]
    for kind in ("unmarked", "wrong_key"):
        for g in groups:
            r = summ[g]["false_positives"][kind]
            lines.append(f"| {kind.replace('_', ' ')} | {g} | {r['n']} | {_pct1(r['detected'])} | "
                         f"{_pct1(r['detected_blind'])} | {_pct1(r['decodes'])} | {_pct1(r['decodes_embedded'])} |")
    lines += ["", "Per mesh (exact / bits / det over all its cases, %; times: median wall time of one call; vertex RMS "
              "displacement and l_cur in the unit cube of the original, mean over its texts):", "",
              "| mesh | group | vertices | faces | network sees | embed | extract | vertex RMS | l_cur | MRMS / diag "
              "| normal change mean / p99 (deg) | folded | exact | bits | det |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in res["meshes"]:
        a = m["all_attacks"]
        lines.append(f"| {m['name']} | {m['group']} | {m['vertices']} | {m['faces']} | {m['mode']} "
                     f"{m['network_vertices']} v | {_fmt_s(m['embed_s'])} | {_fmt_s(m['extract_s'])} | "
                     f"{_distortion(m, 'rms')} | {_distortion(m, 'l_cur')} | {_distortion(m, 'mrms_diag')} | "
                     f"{_distortion(m, 'ndev_mean')} / {_distortion(m, 'ndev_p99')} | {_distortion(m, 'flipped')} | "
                     f"{_pct(a['exact'])} | {_pct1(a['bit_acc'])} | {_pct(a['detected'])} |")
    return "\n".join(lines) + "\n"


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m lit_meshwm roundtrip", description=__doc__.split("\n\n")[0],
                                epilog="See the module docstring (lit_meshwm/evaluation/roundtrip.py) "
                                       "for what is measured.")
    p.add_argument("--model", default=None, help="card name, card .yaml or .ckpt (default: the package default)")
    p.add_argument("--meshes", nargs="*", default=None,
                   help=f"real mesh files and folders (default: {default_shared_meshes()} if it exists)")
    p.add_argument("--procedural", type=int, default=11,
                   help="meshes of the general corpus test split (default 11: one per family; 0: none)")
    p.add_argument("--hands", type=int, default=2, help="Hand stand-in test meshes (default 2; 0: none)")
    p.add_argument("--messages", type=int, default=3, help="texts per mesh (default 3)")
    p.add_argument("--key", default="meshwm-roundtrip", help="the secret key ('' for none: the public whitening)")
    p.add_argument("--wrong_keys", type=int, default=4, help="other keys tried on every watermarked mesh (default 4)")
    p.add_argument("--attacks", default=None,
                   help="comma list of identity, FAMILY or FAMILY=STRENGTH (meshwm attack --list), or 'default'")
    p.add_argument("--limit", type=int, default=None, help="at most N meshes per group (a quick run)")
    p.add_argument("--files", action="store_true",
                   help="go through files: wm.embed(path, out=...), apply_attack_file, wm.extract(path)")
    p.add_argument("--seed", type=int, default=0, help="seed of the texts and attacks (default 0)")
    p.add_argument("--refine", type=int, default=None, metavar="STEPS",
                   help="informed-embedding steps (default: the model's; 0: the embedder's output alone)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON", dest="settings",
                   help="a lit_meshwm.load() setting, e.g. proxy_smoothing=0 or refine='{\"w_curvature\": 3}' "
                        "(repeatable)")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    p.add_argument("--out", default="results/roundtrip", help="folder for roundtrip.json and table.md")
    argv = list(sys.argv[1:] if argv is None else argv)
    args = p.parse_args(argv)
    if args.messages < 1 or args.procedural < 0 or args.hands < 0 or args.wrong_keys < 0:
        p.error("--messages must be >= 1 and --procedural, --hands, --wrong_keys >= 0")
    import torch

    if args.threads:
        torch.set_num_threads(args.threads)
    attacks = parse_attacks(args.attacks)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    settings = {} if args.refine is None else {"refine": args.refine}
    for item in args.settings:
        name, sep, value = item.partition("=")
        if not sep:
            p.error(f"--set {item!r}: expected KEY=JSON")
        try:
            settings[name] = json.loads(value)
        except json.JSONDecodeError:
            settings[name] = value  # a bare string
    wm = lit_meshwm.load(args.model, **settings)
    if args.meshes is None:
        shared = default_shared_meshes()
        real = load_mesh_files([str(shared)], args.limit) if shared.is_dir() else []
        if not real:
            log(f"no real meshes ({shared} not found): procedural meshes only")
    else:
        real = load_mesh_files(args.meshes, args.limit)
    n_proc = args.procedural if args.limit is None else min(args.procedural, args.limit)
    procedural = procedural_meshes(n_proc, args.seed)
    n_hand = args.hands if args.limit is None else min(args.hands, max(0, args.limit - len(procedural)))
    procedural += hand_meshes(n_hand, 0)
    meshes = real + procedural
    if not meshes:
        raise MeshWMError("no meshes to run on (give --meshes, --procedural or --hands)")
    log(f"roundtrip: {wm.name}, {len(real)} real + {len(procedural)} procedural meshes, {len(attacks)} attacks, "
        f"{args.messages} texts per mesh (setup {time.perf_counter() - t0:.1f} s)")
    key = args.key if args.key != "" else None
    res = run_roundtrip(wm, meshes, attacks, args.messages, key, args.wrong_keys, args.seed, args.files, log=log)
    res["command"] = ["python", "-m", "lit_meshwm", "roundtrip", *argv]
    res["machine"] = {"threads": torch.get_num_threads(), "torch": torch.__version__,
                      "python": platform.python_version(), "processor": platform.processor() or platform.machine()}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "roundtrip.json").write_text(json.dumps(res, indent=1, default=_json_default) + "\n")
    table = table_md(res)
    (out / "table.md").write_text(table)
    print(table)
    print(f"wrote {out / 'roundtrip.json'} and {out / 'table.md'}")
    return 0


def _json_default(x: Any):
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


if __name__ == "__main__":
    sys.exit(main())
