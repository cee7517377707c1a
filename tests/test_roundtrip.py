"""The round-trip benchmark harness (``python -m lit_meshwm roundtrip``): structure, false-positive
checks, and that its in-memory attack is the one ``meshwm attack`` applies to a file.

Seconds: one small procedural mesh, two or three attacks, one text; the shipped model and an
"oracle" extractor that always reads the embedded text (so the identity row must be perfect and
the unmarked check must report a detection: it really goes through the extractor).
"""
import json

import numpy as np
import pytest
import trimesh
from helpers import OracleExtractor

import lit_meshwm
from lit_meshwm.attacks.files import apply_attack_file
from lit_meshwm.cli import main as cli_main
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.evaluation import roundtrip as rt
from lit_meshwm.evaluation.cases import mixed_cases
from lit_meshwm.watermark.watermarker import MeshWatermarker

KEY = "test-key"


@pytest.fixture(scope="module")
def wm():
    return lit_meshwm.load(budget="robust")


@pytest.fixture
def mesh():
    v, f = synthetic.torus(20, 10)  # 200 vertices, in some units away from the origin
    return rt.MeshCase("torus", "procedural", "synthetic.torus(20, 10)", 3.0 * v + np.array([10.0, -2.0, 5.0]),
                       np.asarray(f, dtype=np.int64))


def _check_rates(d: dict, metrics):
    for m in metrics:
        assert 0.0 <= d[m] <= 1.0, (m, d[m])


def test_structure_and_false_positives(wm, mesh):
    attacks = rt.parse_attacks("identity,gaussian_noise")
    assert [a.key for a in attacks] == ["identity", "gaussian_noise=0.03"]
    assert attacks[1].source == "paper: training strength"
    res = rt.run_roundtrip(wm, [mesh], attacks, num_messages=1, key=KEY, num_wrong_keys=2)
    json.dumps(res)  # JSON-ready
    (m,) = res["meshes"]
    assert set(m["attacks"]) == {"identity", "gaussian_noise=0.03"}
    assert len(m["cases"]) == 2 and all("error" not in c for c in m["cases"])
    from lit_meshwm.watermark.messages import remove_key

    payload = remove_key(wm.encode_message(m["messages"][0], KEY), KEY)
    for c in m["cases"]:  # the payload logits: their signs are the bits that bit_acc scored
        assert len(c["logits"]) == wm.num_bits
        assert np.isclose(np.mean((np.asarray(c["logits"]) > 0) == payload), c["bit_acc"])
    assert len(m["messages"]) == 1 and 1 <= len(m["messages"][0]) <= wm.codec().text_capacity
    d = m["distortion"]  # what the watermark costs, in the unit cube of the original
    assert 0 < d["rms"] < 0.1 and d["l_cur"] >= 0
    for r in m["attacks"].values():
        assert r["n"] == 1
        _check_rates(r, rt.METRICS)
    fp = m["false_positives"]
    assert fp["unmarked"]["n"] == 1 and fp["wrong_key"]["n"] == 2
    assert fp["unmarked"]["detected"] == 0 and fp["unmarked"]["detected_blind"] == 0
    assert fp["wrong_key"]["detected"] == 0 and fp["wrong_key"]["decodes_embedded"] == 0
    summ = res["summary"]
    assert set(summ) == {"procedural", "all"}
    assert summ["all"]["exact"]["cases"] == 2
    _check_rates(summ["procedural"]["attacks"]["identity"], rt.METRICS)
    assert "| identity |" in rt.table_md(res)
    assert "extract_logits" not in vars(wm)  # the memo is undone


def test_oracle_identity_is_perfect_and_checks_go_through_the_extractor(wm, mesh):
    text = rt.make_messages(wm.codec(KEY), 1, 0, mesh.name)[0]
    channel = wm.encode_message(text, KEY)
    oracle = MeshWatermarker(wm.embedder, OracleExtractor(np.where(channel > 0, 4.0, -4.0)), name="oracle",
                             budget="robust")
    res = rt.run_roundtrip(oracle, [mesh], rt.parse_attacks("identity,reordering,crop=0.8"), num_messages=1,
                           key=KEY, num_wrong_keys=3)
    (m,) = res["meshes"]
    for key in ("identity", "reordering=1", "crop=0.8"):
        r = m["attacks"][key]
        assert (r["exact"], r["bit_acc"], r["ok"], r["detected"], r["detected_blind"]) == (1, 1, 1, 1, 1), key
    assert res["summary"]["all"]["exact"]["met"]
    assert m["false_positives"]["unmarked"]["detected"] == 1  # the oracle "finds" the text in the original
    assert m["false_positives"]["wrong_key"]["detected"] == 0
    assert m["false_positives"]["wrong_key"]["decodes_embedded"] == 0


@pytest.mark.parametrize("spec", ["gaussian_noise=0.03", "crop=0.8"])
def test_attack_arrays_is_meshwm_attack(tmp_path, mesh, spec):
    src = tmp_path / "in.obj"
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(src)
    (attack,) = rt.parse_attacks(spec)
    apply_attack_file(src, tmp_path / "out.obj", attack.family, attack.strength, seed=7)
    ref = trimesh.load(tmp_path / "out.obj", process=False)
    loaded = trimesh.load(src, process=False)
    v, f = rt.attack_arrays(np.asarray(loaded.vertices), np.asarray(loaded.faces), attack, seed=7)
    assert v.shape == ref.vertices.shape and np.array_equal(f, ref.faces)
    np.testing.assert_allclose(v, ref.vertices, atol=1e-5)


def test_mixed_cases_labels_every_mesh_and_caps_the_real_ones(monkeypatch, tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    for name, subdivisions in (("small", 1), ("large", 3)):  # 42 and 642 vertices
        trimesh.Trimesh(*synthetic.icosphere(subdivisions), process=False).export(folder / f"{name}.obj")
    monkeypatch.setattr("lit_meshwm.evaluation.cases.default_shared_meshes", lambda: folder)
    cases = mixed_cases(procedural=2, hands=1, max_vertices=100)
    assert [c.group for c in cases] == ["procedural", "procedural", "procedural", "real"]
    assert cases[2].name.startswith("hand_standin") and cases[3].name == "small"
    assert len(mixed_cases(procedural=0, hands=0)) == 2  # no cap: both real meshes


def test_cli_end_to_end(tmp_path, mesh):
    src = tmp_path / "torus.obj"
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(src)
    out = tmp_path / "out"
    code = cli_main(["roundtrip", "--meshes", str(src), "--procedural", "0", "--hands", "0", "--messages", "1",
                     "--attacks", "identity,quantization=10", "--wrong_keys", "1", "--out", str(out),
                     "--refine", "3", "--set", "proxy_smoothing=2", "--set", 'refine={"steps": 4, "w_curvature": 1}'])
    assert code == 0
    res = json.loads((out / "roundtrip.json").read_text())
    assert res["model"]["proxy_smoothing"] == 2.0  # --set wins over --refine
    assert res["model"]["refine"]["steps"] == 4 and res["model"]["refine"]["w_curvature"] == 1
    assert [m["group"] for m in res["meshes"]] == ["real"]
    assert [a["key"] for a in res["attacks"]] == ["identity", "quantization=10"]
    assert res["summary"]["real"]["false_positives"]["unmarked"]["detected"] == 0
    assert "quantization" in (out / "table.md").read_text()
