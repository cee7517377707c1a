"""`sweep conf/sweeps/ablations.yaml` end to end with a tiny budget (two variants, 3 steps), resuming, and the
ablation overlays."""
import csv
import json
import shutil
import time
from pathlib import Path

import matplotlib.image
import pytest
import yaml

from lit_meshwm.cli import main
from lit_meshwm.cli import sweep as sweep_cli
from lit_meshwm.evaluation import sweep as sweep_mod
from lit_meshwm.evaluation import sweep_report
from lit_meshwm.training.config import lightning_main

ROOT = Path(__file__).resolve().parents[1]
ABLATIONS = ROOT / "conf/sweeps/ablations.yaml"
HAND = str(ROOT / "conf/hand.yaml")
# The real ablation sweep, shrunk from the command line: 3 optimizer steps (12 Hand meshes / batch 4 = one
# epoch, so one validation and a best checkpoint), evaluated on 2 test meshes under two attack families.
TINY = [str(ABLATIONS), "--variant", "paper,no_curvature",
        "--set", "budget={max_steps: 3}",  # replaces the file's max_time budget
        "--set", "trainer.num_sanity_val_steps=0",  # the file has no trainer: mapping; created
        "--set", "overrides+=data.init_args.batch_size=4",  # after the file's batch_size=32, so it wins
        "--set", "overrides+=[data.init_args.num_train=12, data.init_args.num_val=2, data.init_args.num_test=2]",
        "--set", "evaluate.limit=2", "--set", "evaluate.num_samples=500",
        "--set", "evaluate.attacks=[rotation, gaussian_noise]", "--set", "evaluate.points={rotation: [30]}"]


@pytest.fixture(scope="module")
def tiny_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "ablations"
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(ROOT)
        assert sweep_cli.main([*TINY, "--out", str(out)]) == 0
    return out


def _results(out):
    with open(out / "results.csv", newline="") as f:
        return {r["variant"]: r for r in csv.DictReader(f)}


def test_sweep_trains_and_evaluates_every_variant_and_writes_the_table(tiny_out):
    rows = _results(tiny_out)
    assert list(rows) == ["paper", "no_attack_layers", "no_curvature", "no_degree_norm", "no_batchnorm"]
    for name in ("no_attack_layers", "no_degree_norm", "no_batchnorm"):  # not selected by --variant: in the
        assert rows.pop(name)["status"] == "missing"                     # sweep's table, not run
        assert not (tiny_out / name).exists()
    for name, r in rows.items():
        assert r["status"] == "ok" and r["n_seeds"] == "1"
        assert float(r["steps"]) == 3 and float(r["train_time_s"]) > 0
        for key in ("bit_acc_attack_layers", "bit_acc_identity", "bit_acc_rotation", "bit_acc_rotation@30", "hd",
                    "mrms", "l_cur"):
            assert r[key] != "", (name, key)
        done = json.loads((tiny_out / name / "seed0/done.json").read_text())
        assert Path(done["best"]).name == "best-epoch=0-step=3.ckpt"  # the validated best, not last.ckpt
        assert "--data.init_args.num_train=12" in done["fit_command"]
        assert (tiny_out / name / "seed0/eval/metrics.json").is_file()
    table = (tiny_out / "table.md").read_text()
    assert "| paper recipe (`paper`) |" in table and "| no l_cur (`no_curvature`) |" in table
    assert "same for every variant): max_steps 3;" in table  # --set replaced the max_time budget wholesale
    assert "--set evaluate.limit=2 " in table  # the command line that reproduces the table
    for png in ("loss_curves.png", "curve_rotation.png", "curve_gaussian_noise.png"):
        img = matplotlib.image.imread(tiny_out / png)
        assert img.shape[0] > 100 and img.shape[1] > 100


def test_a_second_invocation_skips_finished_runs(tiny_out, monkeypatch):
    monkeypatch.chdir(ROOT)
    t0 = time.perf_counter()
    assert sweep_cli.main([*TINY, "--out", str(tiny_out)]) == 0
    assert time.perf_counter() - t0 < 15  # no fit subprocess (each costs more than that)
    assert (tiny_out / "sweep.log").read_text().count("done, skipped") == 2
    assert len(json.loads((tiny_out / "paper/seed0/segments.json").read_text())) == 1


def test_an_interrupted_run_resumes_from_its_last_checkpoint(tiny_out, tmp_path, monkeypatch):
    out = tmp_path / "ablations"
    shutil.copytree(tiny_out, out)
    run = out / "paper/seed0"
    (run / "done.json").unlink()  # interrupted after its last checkpoint
    shutil.rmtree(run / "eval")
    monkeypatch.chdir(ROOT)
    longer = [*TINY, "--set", "budget.max_steps=5"]  # later --set wins: the resumed segment continues at step 3
    assert sweep_cli.main([*longer, "--out", str(out), "--variant", "paper"]) == 0
    segments = json.loads((run / "segments.json").read_text())
    assert len(segments) == 2 and segments[1]["resumed_from"].endswith("last.ckpt")
    assert "Restoring states from the checkpoint path" in (run / "fit.log").read_text()
    assert json.loads((run / "done.json").read_text())["steps"] == 5
    with open(run / "logs/metrics.csv", newline="") as f:  # the new segment logged its two steps only
        steps = {int(r["step"]) for r in csv.DictReader(f) if r.get("train/loss_step")}
    assert len(steps) == 2 and min(steps) > 2  # (Lightning's logging step skips one after a resume)
    assert (run / "logs/metrics.seg000.csv").is_file()  # the first segment's log is kept for the plot
    key, curve = sweep_report.read_loss_curve(run)
    assert key == "train/loss_step" and [s for s, _ in curve][:3] == [0, 1, 2] and len(curve) == 5


def _instantiate(*overlays, tmp):
    args = ["--config", HAND]
    for o in overlays:
        args += ["--config", str(ROOT / "conf/ablations" / o)]
    return lightning_main([*args, "--trainer.logger=false", f"--trainer.default_root_dir={tmp}"], run=False).model


def _has_batchnorm(module):
    import torch

    return any(isinstance(m, torch.nn.BatchNorm1d) for m in module.modules())


def test_ablation_overlays_change_only_their_setting_on_top_of_hand(tmp_path):
    paper = _instantiate(tmp=tmp_path)
    assert paper.attack_layers is not None and paper.loss.w_curvature == 1.0
    assert paper.embedder.degree_norm and paper.extractor.degree_norm and _has_batchnorm(paper.embedder)

    m = _instantiate("no_attack_layers.yaml", tmp=tmp_path)
    assert m.attack_layers is None  # trains without attack layers ...
    assert [a.name for a in m.val_attacks] == [a.name for a in paper.val_attacks]  # ... validates under all
    m = _instantiate("no_curvature.yaml", tmp=tmp_path)
    assert m.loss.w_curvature == 0.0 and m.loss.w_vertex == 5.0 and m.loss.msg_loss == "mse"  # merged, not replaced
    m = _instantiate("no_degree_norm.yaml", tmp=tmp_path)
    assert not m.embedder.degree_norm and not m.extractor.degree_norm and _has_batchnorm(m.embedder)
    assert m.num_bits == 64 and len(m.embedder.features.blocks) == len(paper.embedder.features.blocks)
    m = _instantiate("no_batchnorm.yaml", tmp=tmp_path)
    assert not _has_batchnorm(m.embedder) and not _has_batchnorm(m.extractor) and m.embedder.degree_norm
    assert m.attack_layers is not None


def test_export_wandb_writes_a_grid_sweep_over_variants_and_seeds(tmp_path):
    f = tmp_path / "wandb.yaml"
    assert main(["sweep", str(ABLATIONS), "--set", "seeds=[0, 1]", "--set", "budget={max_steps: 3}",
                 "--export_wandb", str(f)]) == 0
    cfg = yaml.safe_load(f.read_text())
    assert cfg["method"] == "grid"
    assert cfg["parameters"] == {"variant": {"values": ["paper", "no_attack_layers", "no_curvature", "no_degree_norm",
                                                        "no_batchnorm"]}, "seed": {"values": [0, 1]}}
    assert cfg["command"][-1] == "${args}" and "sweep" in cfg["command"] and "--wandb_log" in cfg["command"]
    i = cfg["command"].index(str(ABLATIONS))  # each agent loads the same edited sweep
    assert cfg["command"][i + 1:i + 5] == ["--set", "seeds=[0, 1]", "--set", "budget={max_steps: 3}"]


def test_set_edits_the_sweep_file_in_order_and_appends_with_plus_equals():
    sw = sweep_mod.load_sweep(ABLATIONS, check_paths=False, sets=[
        "budget.max_steps=7", "overrides+=data.init_args.num_train=24", "variants.paper.overrides+=[a.b=1, c=2]",
        "evaluate.points.crop=[0.5]", "trainer.accelerator=cpu", "grid.model.init_args.optimizer.init_args.lr=[0.1]"])
    assert sw.budget == {"max_time": "00:00:10:00", "max_steps": 7}  # '.' edits one key; '={...}' replaces
    paper = sw.variants[0]
    assert paper.name == "paper+lr=0.1" and paper.overrides == ["--a.b=1", "--c=2",
                                                                "--model.init_args.optimizer.init_args.lr=0.1"]
    assert paper.common == ["--data.init_args.batch_size=32", "--data.init_args.num_train=24"]
    assert paper.evaluate["points"] == {"rotation": [30.0], "smoothing": [0.8], "crop": [0.5]}
    assert sw.trainer == {"accelerator": "cpu"} and sw.sets[0] == "budget.max_steps=7"
    assert yaml.safe_load(ABLATIONS.read_text())["budget"] == {"max_time": "00:00:10:00"}  # the file is untouched


@pytest.mark.parametrize("bad, words", [
    ("budgt.max_steps=3", ["unknown key", "budgt"]),
    ("evaluate.limt=2", ["evaluate", "limt"]),
    ("variants.papr.label=x", ["no variant 'papr'"]),
    ("seeds.first=1", ["seeds is a list"]),
    ("budget={max_steps: 3", ["not valid YAML"]),
    ("budget", ["PATH=VALUE"]),
    ("budget={max_steps: 0}", ["max_steps must be a positive integer"]),
])
def test_a_bad_set_is_one_line_naming_the_sweep_file(bad, words, capsys):
    assert main(["sweep", str(ABLATIONS), "--dry_run", "--set", bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ablations.yaml" in err[0] and all(w in err[0] for w in words), err


def test_grid_is_the_cartesian_product_crossed_with_the_variants(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    spec = {"base": ["conf/debug.yaml"], "budget": {"max_steps": 1}, "variants": {"a": {}, "b": {}},
            "grid": {"model.init_args.optimizer.init_args.lr": [0.001, 0.01], "data.init_args.batch_size": [4, 8]}}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    sw = sweep_mod.load_sweep(tmp_path / "g.yaml")
    names = [v.name for v in sw.variants]
    assert len(names) == 8 and names[0] == "a+lr=0.001+batch_size=4" and names[-1] == "b+lr=0.01+batch_size=8"
    cmd = sweep_mod.fit_command(sw, sw.variants[0], 0)
    assert "--model.init_args.optimizer.init_args.lr=0.001" in cmd and "--trainer.max_steps=1" in cmd


def test_committed_sweep_files_parse_with_equal_budgets():
    abl = sweep_mod.load_sweep(ROOT / "conf/sweeps/ablations.yaml", check_paths=False)
    assert [v.name for v in abl.variants] == ["paper", "no_attack_layers", "no_curvature", "no_degree_norm",
                                              "no_batchnorm"]
    assert abl.budget == {"max_time": "00:00:10:00"}
    assert all(v.evaluate["config"].endswith("conf/hand.yaml") for v in abl.variants)
    tr = sweep_mod.load_sweep(ROOT / "conf/sweeps/transfer.yaml", check_paths=False)
    assert len(tr.variants) == 8 and {v.group for v in tr.variants} == {"Hand", "Asiadragon"}
    assert all(v.evaluate["config"].endswith("_remeshed.yaml") for v in tr.variants)
    assert sum(v.base[0].endswith("_remeshed.yaml") for v in tr.variants) == 4  # Model, Model† per dataset


def test_a_variant_may_not_change_the_budget(tmp_path, capsys):
    spec = {"base": [HAND], "budget": {"max_steps": 1}, "variants": {"a": {"overrides": ["trainer.max_steps=9"]}}}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(spec))
    assert main(["sweep", str(tmp_path / "bad.yaml"), "--dry_run"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.yaml" in err[0] and "trainer.max_steps" in err[0]
