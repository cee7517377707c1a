"""`evaluate` end to end on the debug config (tiny model, few meshes, a few grid families)."""
import json
from pathlib import Path

import matplotlib.image
import pytest

from lit_meshwm.cli import main
from lit_meshwm.training.config import lightning_main

ROOT = Path(__file__).resolve().parents[1]
DEBUG = str(ROOT / "conf/debug.yaml")
ATTACKS = "rotation,crop,simplification,reordering,quantization"
FIELDS = {"method", "dataset", "data_source", "num_meshes", "num_bits", "hd", "mrms", "l_cur", "bit_acc", "curves",
          "embed_s", "extract_s", "threads", "seed"}


@pytest.fixture(scope="module")
def debug_ckpt(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fit")
    cli = lightning_main(["fit", "--config", DEBUG, "--trainer.logger=false", "--trainer.max_epochs=2",
                          "--trainer.enable_progress_bar=false", f"--trainer.default_root_dir={tmp}"])
    return cli.trainer.checkpoint_callback.best_model_path


def _run(out, *extra):
    return main(["evaluate", "--config", DEBUG, "--out", str(out), "--limit", "3", "--attacks", ATTACKS,
                 "--num_samples", "2000", "--no_progress", *extra])


def test_evaluate_writes_every_output_and_is_deterministic(debug_ckpt, tmp_path):
    assert _run(tmp_path / "a", "--ckpt_path", debug_ckpt) == 0
    assert _run(tmp_path / "b", "--ckpt_path", debug_ckpt) == 0
    a = json.loads((tmp_path / "a/metrics.json").read_text())
    b = json.loads((tmp_path / "b/metrics.json").read_text())
    assert FIELDS <= set(a)
    assert a["data_source"] == "stand-in" and a["num_meshes"] == 3 and a["num_bits"] == 16
    assert {"attack_layers", "identity", "rotation", "crop"} <= set(a["bit_acc"])
    assert set(a["curves"]) == set(ATTACKS.split(","))
    assert a["curves"]["rotation"][0][0] == 0.0 and len(a["curves"]["rotation"]) == 9
    for key in ("embed_s", "extract_s"):
        a.pop(key), b.pop(key)
    assert a == b
    for family in ATTACKS.split(","):
        img = matplotlib.image.imread(tmp_path / "a" / f"curve_{family}.png")
        assert img.shape[0] > 100 and img.shape[1] > 100
    assert "| model |" in (tmp_path / "a/table.md").read_text()
    assert (tmp_path / "a/curves.csv").read_text().startswith("method,attack,strength,bit_acc")


def test_random_model_sits_near_chance(tmp_path):
    assert main(["evaluate", "--config", DEBUG, "--out", str(tmp_path), "--random_init", "--limit", "8",
                 "--attacks", "rotation,gaussian_noise", "--num_samples", "500", "--no_progress"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    accs = [a for pts in m["curves"].values() for _, a in pts]
    assert 0.35 < sum(accs) / len(accs) < 0.65


def test_methods_side_by_side_share_one_table(debug_ckpt, tmp_path):
    assert _run(tmp_path, "--ckpt_path", debug_ckpt, "--methods", "model,bin") == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert [r["method"] for r in m["methods"]] == ["model", "bin"]
    assert (tmp_path / "bin/metrics.json").is_file()
    assert m["methods"][1]["bit_acc"]["identity"] == 1.0  # Bin extracts its own 16 bits exactly
    assert "| bin |" in (tmp_path / "table.md").read_text()


def test_missing_checkpoint_is_one_line_and_exit_2(tmp_path, capsys):
    assert _run(tmp_path, "--ckpt_path", str(tmp_path / "nope.ckpt")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope.ckpt" in err[0]


def test_evaluate_accepts_a_shipped_card(debug_ckpt, tmp_path):
    from lit_meshwm.cards.hub import export_card

    card = export_card(debug_ckpt, "debug_card", tmp_path / "cards")
    assert _run(tmp_path / "a", "--ckpt_path", str(card)) == 0
    assert _run(tmp_path / "b", "--ckpt_path", debug_ckpt) == 0
    a = json.loads((tmp_path / "a/metrics.json").read_text())
    b = json.loads((tmp_path / "b/metrics.json").read_text())
    assert a["bit_acc"] == b["bit_acc"] and a["curves"] == b["curves"]


def test_strength_needs_a_model_with_a_displacement_budget(debug_ckpt, tmp_path, capsys):
    assert _run(tmp_path, "--ckpt_path", debug_ckpt, "--strength", "0.01") == 2  # the debug model has none
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "displacement_rms" in err[0]


def test_informed_embedding_reads_more_bits_and_is_recorded(tmp_path):
    def run(out, *extra):  # the shipped Hand model on 2 test meshes
        return main(["evaluate", "--config", str(ROOT / "conf/hand.yaml"), "--ckpt_path", "meshwm_hand_64_lcur",
                     "--out", str(tmp_path / out), "--limit", "2", "--attacks", "rotation", "--num_samples", "1000",
                     "--no_progress", *extra])

    assert run("plain") == 0
    for out in ("a", "b"):
        assert run(out, "--refine", "20", "--refine_set", "w_curvature=5") == 0
    plain, a, b = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in ("plain", "a", "b"))
    assert plain["refine"] is None
    assert a["refine"] == {"steps": 20, "lr": 0.002, "margin": 3.0, "w_curvature": 5.0, "seed": 0}
    assert a["bit_acc"]["attack_layers"] > plain["bit_acc"]["attack_layers"]
    assert a["bit_acc"]["identity"] == 1.0
    assert a["mrms"] <= plain["mrms"] * 1.05  # projected back to the network's vertex-RMS budget
    a.pop("embed_s"), a.pop("extract_s"), b.pop("embed_s"), b.pop("extract_s")
    assert a == b  # the refinement's attack draws are seeded
    assert "informed, 20 steps" in (tmp_path / "a/table.md").read_text()


def test_curvature_null_keeps_the_curvature_and_is_recorded(tmp_path):
    def run(out, *extra):  # the shipped Hand model on 2 test meshes
        return main(["evaluate", "--config", str(ROOT / "conf/hand.yaml"), "--ckpt_path", "meshwm_hand_64_lcur",
                     "--out", str(tmp_path / out), "--limit", "2", "--attacks", "rotation", "--num_samples", "1000",
                     "--no_progress", *extra])

    assert run("plain") == 0 and run("null", "--curvature_null", "3") == 0
    plain, null = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in ("plain", "null"))
    assert plain["curvature_null"] == 0 and null["curvature_null"] == 3
    assert null["l_cur"] < 0.1 * plain["l_cur"]
    assert null["bit_acc"]["identity"] > 0.6


def test_curvature_null_needs_a_displacement(tmp_path, capsys):
    args = ["evaluate", "--config", str(ROOT / "conf/hand.yaml"), "--random_init", "--out", str(tmp_path),
            "--limit", "1", "--no_progress", "--curvature_null", "2"]
    assert main(args) == 2  # the paper's embedder outputs coordinates, not a displacement
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--curvature_null" in err[0]
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize("setting", ["steps=3", "margin", "lr=fast", "speed=2", "lr=-1"])
def test_bad_refine_setting_is_one_line_and_exit_2(debug_ckpt, tmp_path, capsys, setting):
    assert _run(tmp_path, "--ckpt_path", debug_ckpt, "--refine", "5", "--refine_set", setting) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "refine" in err[0]
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize("args", [["--refine", "-3"], ["--refine_set", "lr=0.01"]])
def test_refine_settings_need_steps(debug_ckpt, tmp_path, capsys, args):
    assert _run(tmp_path, "--ckpt_path", debug_ckpt, *args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--refine" in err[0]


def test_evaluate_on_a_folder_of_mesh_files(debug_ckpt, tmp_path, capsys):
    import numpy as np
    import trimesh
    from helpers import irregular_sphere

    folder = tmp_path / "meshes"
    folder.mkdir()
    for i, n in enumerate((300, 500)):  # two topologies
        v, f = irregular_sphere(seed=i, n=n)
        trimesh.Trimesh(v * (i + 1) + np.array([3.0, 0, 0]), f, process=False).export(folder / f"m{i}.obj")
    (folder / "broken.ply").write_text("ply\nnot really\n")
    code = main(["evaluate", "--meshes", str(folder), "--ckpt_path", debug_ckpt, "--out", str(tmp_path / "out"),
                 "--attacks", "rotation", "--num_samples", "2000", "--no_progress"])
    assert code == 0
    res = json.loads((tmp_path / "out/metrics.json").read_text())
    assert res["num_meshes"] == 2 and res["data_source"] == f"files ({folder})"
    assert [m["file"].rsplit("/", 1)[-1] for m in res["meshes"]] == ["m0.obj", "m1.obj"]
    err = capsys.readouterr().err
    assert "skipped" in err and "broken.ply" in err
    assert 0.0 <= res["bit_acc"]["attack_layers"] <= 1.0 and res["mrms"] > 0


def test_messages_per_mesh_are_the_mesh_listed_k_times(debug_ckpt, tmp_path, capsys):
    import trimesh
    from helpers import irregular_sphere

    v, f = irregular_sphere(seed=0, n=300)
    trimesh.Trimesh(v, f, process=False).export(tmp_path / "m.obj")
    (tmp_path / "twice.txt").write_text(f"{tmp_path / 'm.obj'}\n{tmp_path / 'm.obj'}\n")
    common = ["--ckpt_path", debug_ckpt, "--attacks", "rotation", "--num_samples", "500", "--no_progress"]
    assert main(["evaluate", "--meshes", str(tmp_path / "m.obj"), "--messages", "2", "--out", str(tmp_path / "k2"),
                 *common]) == 0
    assert main(["evaluate", "--meshes", f"@{tmp_path / 'twice.txt'}", "--out", str(tmp_path / "list"), *common]) == 0
    assert main(["evaluate", "--meshes", str(tmp_path / "m.obj"), "--out", str(tmp_path / "k1"), *common]) == 0
    k2, listed, k1 = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in ("k2", "list", "k1"))
    assert (k2["num_meshes"], k2["messages_per_mesh"], listed["num_meshes"]) == (1, 2, 2)
    same = ("bit_acc", "curves", "mrms", "l_cur")
    assert [k2[k] for k in same] == [listed[k] for k in same]
    assert k1["mrms"] != k2["mrms"]  # the mean over a second message
    assert "1 test meshes x 2 messages" in (tmp_path / "k2/table.md").read_text()
    (row,) = k2["per_file"]  # one row per file, the mean over its messages
    n = k2["meshes"][0]["vertices"]
    assert row["file"].endswith("m.obj") and row["vertices"] == n
    assert row["mrms"] == pytest.approx(k2["mrms"])
    assert row["attack_layers"] == pytest.approx(k2["bit_acc"]["attack_layers"])
    assert len(listed["per_file"]) == 2 and f"| model | m.obj | {n} |" in (tmp_path / "k2/table.md").read_text()
    assert main(["evaluate", "--meshes", str(tmp_path / "m.obj"), "--messages", "0", "--out", str(tmp_path / "z"),
                 *common]) == 2
    assert "--messages" in capsys.readouterr().err


def test_evaluate_needs_a_config_or_meshes_not_both(tmp_path, capsys):
    assert main(["evaluate", "--out", str(tmp_path)]) == 2
    assert main(["evaluate", "--config", DEBUG, "--meshes", str(tmp_path), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("--config" in line and "--meshes" in line for line in err)


@pytest.mark.parametrize("steps", [0, 12])
def test_evaluate_embeds_through_the_pipeline_users_run(steps):
    """`evaluate` (one pass, or `--refine STEPS`) writes exactly what the API writes with the paper's
    protocol settings, for the same mesh, message and seed: one pipeline, not two."""
    import numpy as np
    import torch
    import trimesh

    import lit_meshwm
    from lit_meshwm.evaluation.evaluate import refine_config
    from lit_meshwm.evaluation.methods import build_method
    from lit_meshwm.io import mesh_to_data

    sphere = trimesh.creation.icosphere(3)
    v = np.asarray(sphere.vertices) * [1.0, 0.8, 0.6]
    mesh = mesh_to_data(v, sphere.faces)  # the unit cube, as evaluate frames every mesh
    bits = torch.randint(0, 2, (1, 64), generator=torch.Generator().manual_seed(3)).float()
    refine = refine_config(steps, ["seed=5"] if steps else [])
    method = build_method("model", ckpt_path="meshwm_general_64", refine=refine)
    ours = method.embed(mesh, bits).double().numpy()
    api = lit_meshwm.load("meshwm_general_64", budget="robust", normalization="none", spectral_step=0,
                          lattice=False, attack_views=False, rotation_search=False, refine_retries=0,
                          refine={"steps": steps, "seed": 5} if steps else 0, proxy_threshold=10**9)
    theirs = api.embed_bits(mesh.pos.double().numpy(), sphere.faces, bits.view(-1).numpy())
    assert np.array_equal(ours, theirs.astype(np.float32).astype(np.float64))
    assert np.abs(ours - mesh.pos.double().numpy()).max() > 1e-3  # a mark was written
