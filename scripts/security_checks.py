"""What an attacker with the code but without the key can do to the default (invisible) watermark.

For every mesh (real files of ``--meshes``, default ``../shared/meshes``; procedural meshes of the general
corpus; Hand stand-ins), a text is embedded with the owner's key, then:

- **raw read**: ``extract(kind="bits")`` without the key; how many payload bits agree with the owner's;
- **copy (forgery)**: those raw bits embedded, without a key, into the next mesh of the list; is the copy
  detected with the owner's key and text, or does ``extract`` with the owner's key give the text?
- **re-embedding**: another text embedded under another key over the marked mesh; is the owner's mark
  still detected (``--reembeds`` texts on each real mesh, one on the others)?
- **false positives**: ``extract``, ``detect`` with the text and blind ``detect`` on each unmarked mesh
  and its variants (noise 0.1 %, coordinates rounded to 1e-4 of the diagonal, float16 and float32 copies,
  10-bit quantisation, a random similarity, Loop and midpoint subdivision) read with the owner's key and
  ``--keys`` others, on each marked mesh (as is and noisy) read with other keys, and on large unmarked
  torus grids (``--large``, as is and rounded, five keys). A false positive is any detection, and any text
  ``extract`` reports.

Usage::

    python scripts/security_checks.py --out results/security/security.json

Prints a Markdown summary and writes the JSON (per-check counts).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import lit_meshwm
from lit_meshwm.errors import MeshWMError
from lit_meshwm.evaluation.bench import torus_grid
from lit_meshwm.evaluation.cases import (
    AttackSpec,
    MeshCase,
    attack_arrays,
    hand_meshes,
    load_mesh_files,
    procedural_meshes,
)
from lit_meshwm.watermark.messages import remove_key


def variants(mesh: MeshCase, seed: int) -> dict:
    """Unmarked copies a careless detector could mistake for marked ones."""
    v, f = mesh.vertices, mesh.faces
    diag = float(np.linalg.norm(v.max(0) - v.min(0)))
    step = 1e-4 * diag
    return {
        "as is": (v, f),
        "noise 0.1 %": attack_arrays(v, f, AttackSpec("uniform_noise", 0.001), seed),
        "rounded 1e-4": (np.round(v / step) * step, f),
        "float16": (v.astype(np.float16).astype(np.float64), f),
        "float32": (v.astype(np.float32).astype(np.float64), f),
        "quantised 10 bits": attack_arrays(v, f, AttackSpec("quantization", 10.0), seed),
        "similarity": attack_arrays(v, f, AttackSpec("similarity", 90.0), seed),
        # a subdivided mesh is read again on the mesh it came from: a second try, which must stay quiet too
        "Loop subdivision": attack_arrays(v, f, AttackSpec("subdivision_loop", 1.0), seed),
        "midpoint subdivision": attack_arrays(v, f, AttackSpec("subdivision_midpoint", 1.0), seed),
    }


def false_claims(wm, mesh, key, text) -> dict:
    """One read: did anything claim a mark?"""
    ext = wm.extract(mesh, key=key)
    det = wm.detect(mesh, key=key, message=text)
    blind = wm.detect(mesh, key=key)
    return {"text": ext.message is not None, "detected": bool(det.detected), "detected_blind": bool(blind.detected)}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--meshes", default=str(Path(__file__).resolve().parents[2] / "shared" / "meshes"))
    p.add_argument("--procedural", type=int, default=20)
    p.add_argument("--hands", type=int, default=4)
    p.add_argument("--keys", type=int, default=9, help="other keys each unmarked variant is read with")
    p.add_argument("--wrong_keys", type=int, default=20, help="other keys each marked mesh is read with")
    p.add_argument("--reembeds", type=int, default=4,
                   help="texts per real mesh for the re-embedding check (each: mark, re-mark under another key)")
    p.add_argument("--large", default="1000000", help="vertex counts of unmarked torus grids read too ('' for none)")
    p.add_argument("--out", default="results/security/security.json")
    args = p.parse_args()
    t0 = time.perf_counter()
    real = load_mesh_files([args.meshes]) if Path(args.meshes).is_dir() else []
    meshes = real + procedural_meshes(args.procedural) + hand_meshes(args.hands)
    wm = lit_meshwm.load()
    owner = "owner-key"
    rows, fp = [], []
    marked = []
    for i, mesh in enumerate(meshes):
        text = f"ACME-{i:04d}"
        try:
            w, _ = wm.embed((mesh.vertices, mesh.faces), text, key=owner)
        except MeshWMError as exc:
            rows.append({"mesh": mesh.name, "group": mesh.group, "error": str(exc)})
            continue
        marked.append((mesh, w, text))
    for i, (mesh, w, text) in enumerate(marked):
        f = mesh.faces
        payload = remove_key(wm.encode_message(text, owner), owner)
        raw = wm.extract((w, f), key=None, kind="bits")
        row = {"mesh": mesh.name, "group": mesh.group, "vertices": int(len(mesh.vertices)),
               "owner_reads": bool(wm.extract((w, f), key=owner).message == text),
               "raw_agreement": int((raw.bits == payload).sum())}
        other, _, _ = marked[(i + 1) % len(marked)]
        forged, _ = wm.embed((other.vertices, other.faces), raw.bits, key=None)
        row["forgery_detected"] = bool(wm.detect((forged, other.faces), key=owner, message=text).detected)
        row["forgery_text"] = wm.extract((forged, other.faces), key=owner).message == text
        tries = [(w, text)] + ([(wm.embed((mesh.vertices, f), f"OWN-{i}-{r}", key=owner)[0], f"OWN-{i}-{r}")
                                for r in range(1, args.reembeds)] if mesh.group == "real" else [])
        detected = 0
        for r, (marked_w, marked_text) in enumerate(tries):
            wiped, _ = wm.embed((marked_w, f), f"EVIL-{r:04d}", key=f"other-key-{r}")
            detected += bool(wm.detect((wiped, f), key=owner, message=marked_text).detected)
        row["reembedded_owner_detected"] = detected
        row["reembedded_cases"] = len(tries)
        rows.append(row)
        for name, variant in variants(mesh, i).items():
            for k in [owner] + [f"guess-{i}-{j}" for j in range(args.keys)]:
                fp.append({"mesh": mesh.name, "group": mesh.group, "what": f"unmarked, {name}",
                           **false_claims(wm, variant, k, text)})
        noisy = attack_arrays(w, f, AttackSpec("uniform_noise", 0.001), i)
        for j in range(args.wrong_keys):
            target = (w, f) if j % 2 == 0 else noisy
            fp.append({"mesh": mesh.name, "group": mesh.group, "what": "marked, wrong key",
                       **false_claims(wm, target, f"wrong-{i}-{j}", text)})
        print(f"[{i + 1}/{len(marked)}] {mesh.name}: {json.dumps(row)}", flush=True)
    for size in [int(n) for n in args.large.split(",") if n]:
        v, f = torus_grid(size)
        large = MeshCase(f"torus grid {len(v)}", "procedural", "lit_meshwm.evaluation.bench.torus_grid", v, f)
        step = 1e-4 * float(np.linalg.norm(v.max(0) - v.min(0)))
        for name, variant in (("as is", (v, f)), ("rounded 1e-4", (np.round(v / step) * step, f))):
            for k in [owner] + [f"large-{j}" for j in range(4)]:
                fp.append({"mesh": large.name, "group": large.group, "what": f"unmarked large, {name}",
                           **false_claims(wm, variant, k, "ACME-0000")})
        print(f"{large.name}: read {2 * 5} times", flush=True)
    ok = [r for r in rows if "error" not in r]
    summary = {
        "meshes": len(ok), "skipped": [r for r in rows if "error" in r],
        "owner_reads": sum(r["owner_reads"] for r in ok),
        "raw_agreement_mean": float(np.mean([r["raw_agreement"] for r in ok])),
        "forgery_detected": sum(r["forgery_detected"] for r in ok),
        "forgery_text": sum(r["forgery_text"] for r in ok),
        "reembedded_owner_detected": sum(r["reembedded_owner_detected"] for r in ok),
        "reembedded_cases": sum(r["reembedded_cases"] for r in ok),
        "reembedded_real": [sum(r["reembedded_owner_detected"] for r in ok if r["group"] == "real"),
                            sum(r["reembedded_cases"] for r in ok if r["group"] == "real")],
        "false_positive_reads": len(fp), "false_texts": sum(r["text"] for r in fp),
        "false_detections": sum(r["detected"] for r in fp),
        "false_blind_detections": sum(r["detected_blind"] for r in fp),
        "seconds": time.perf_counter() - t0,
    }
    n = summary["false_positive_reads"]
    claims = summary["false_texts"] + summary["false_detections"] + summary["false_blind_detections"]
    summary["false_positive_rate_upper_95"] = (3.0 / n if claims == 0 else None)  # the rule of three
    lines = [f"{summary['meshes']} meshes ({len(real)} real), default budget, model {wm.name}; "
             f"{summary['seconds']:.0f} s.", "",
             "| check | result |", "|---|---|",
             f"| owner's key reads the text | {summary['owner_reads']} / {len(ok)} |",
             f"| raw read without the key: payload bits agreeing, mean | {summary['raw_agreement_mean']:.1f} / 64 |",
             f"| copy of the raw read onto another mesh: detected with the owner's key | "
             f"{summary['forgery_detected']} / {len(ok)} |",
             f"| ... gives the owner's text | {summary['forgery_text']} / {len(ok)} |",
             f"| re-embedded under another key: owner's mark still detected, real meshes | "
             f"{summary['reembedded_real'][0]} / {summary['reembedded_real'][1]} |",
             f"| ... all meshes | {summary['reembedded_owner_detected']} / {summary['reembedded_cases']} |",
             f"| false-positive reads (unmarked variants x keys, marked x wrong keys) | {n} |",
             f"| ... texts reported / detections / blind detections | {summary['false_texts']} / "
             f"{summary['false_detections']} / {summary['false_blind_detections']} |"]
    if summary["false_positive_rate_upper_95"] is not None:
        lines.append(f"| false-positive rate, 95 % upper bound (none in {n}) | "
                     f"{summary['false_positive_rate_upper_95']:.1e} |")
    table = "\n".join(lines) + "\n"
    print(table)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"summary": summary, "meshes": rows, "false_positive_reads": fp}, indent=1) + "\n")
    out.with_suffix(".md").write_text(table)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
