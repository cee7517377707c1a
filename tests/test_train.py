"""End-to-end fits through the CLI (fast_dev_run / a few steps on CPU)."""
from pathlib import Path

import trimesh

from lit_meshwm.cli import main
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.training.config import lightning_main

ROOT = Path(__file__).resolve().parents[1]
FAST = ["--trainer.accelerator=cpu", "--trainer.devices=1", "--trainer.logger=false"]


def test_fit_fast_dev_run_on_debug_config(tmp_path):
    cli = lightning_main(["fit", "--config", str(ROOT / "conf/debug.yaml"), *FAST, "--trainer.fast_dev_run=true",
                          f"--trainer.default_root_dir={tmp_path}"])
    assert cli.trainer.state.finished


def test_fit_then_checkpoint_reloads(tmp_path):
    cli = lightning_main(["fit", "--config", str(ROOT / "conf/debug.yaml"), *FAST, "--trainer.max_epochs=1",
                          f"--trainer.default_root_dir={tmp_path}"])
    ckpt = cli.trainer.checkpoint_callback.best_model_path
    assert ckpt and Path(ckpt).is_file()
    from lit_meshwm.training.system import LitMeshWatermark

    model = LitMeshWatermark.load_from_checkpoint(ckpt)
    assert model.num_bits == 16
    assert "val/bit_acc/Cropping" in cli.trainer.callback_metrics


def _norm_stats(system) -> list:
    import torch

    return [b.clone() for m in system.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)
            for b in (m.running_mean, m.running_var)]


def test_freeze_norm_stats_keeps_batchnorm_statistics_through_training_and_validation(tmp_path):
    import torch

    stats = {}
    for freeze in (False, True):  # two epochs: Lightning restores every submodule's mode after validation
        torch.manual_seed(0)
        cli = lightning_main(["--config", str(ROOT / "conf/debug.yaml"), *FAST, "--trainer.max_epochs=2",
                              "--trainer.limit_train_batches=2", "--trainer.limit_val_batches=1",
                              f"--model.init_args.freeze_norm_stats={str(freeze).lower()}",
                              f"--trainer.default_root_dir={tmp_path / str(freeze)}"], run=False)
        before = _norm_stats(cli.model)
        assert before, "conf/debug.yaml has BatchNorm layers"
        cli.trainer.fit(cli.model, cli.datamodule)
        assert cli.trainer.global_step == 4
        stats[freeze] = [torch.equal(a, b) for a, b in zip(before, _norm_stats(cli.model))]
    assert all(stats[True])
    assert not any(stats[False])


def _write_folder(root: Path, n: int, mixed_at: int = -1):
    verts, faces = synthetic.icosphere(2)
    frames = synthetic.smooth_deformations(verts, n, seed=1)
    root.mkdir()
    for i in range(n):
        f = faces if i != mixed_at else faces[::-1][:-2]
        trimesh.Trimesh(frames[i], f, process=False).export(root / f"mesh_{i:03d}.obj")


def test_hand_config_trains_on_a_real_folder(tmp_path):
    _write_folder(tmp_path / "hands", 12)
    cli = lightning_main(["fit", "--config", str(ROOT / "conf/hand.yaml"), *FAST, "--trainer.fast_dev_run=true",
                          "--data.init_args.root", str(tmp_path / "hands"), "--data.init_args.batch_size=4",
                          "--data.init_args.cache_dir", str(tmp_path / "cache"),
                          f"--trainer.default_root_dir={tmp_path}"])
    assert cli.datamodule.data_source == "real"
    assert len(cli.datamodule.splits["test"]) >= 1


def test_mixed_topology_folder_is_refused_with_one_line_naming_the_file(tmp_path, capsys):
    _write_folder(tmp_path / "hands", 6, mixed_at=3)
    code = main(["fit", "--config", str(ROOT / "conf/hand.yaml"), *FAST, "--trainer.fast_dev_run=true",
                 "--data.init_args.root", str(tmp_path / "hands"), "--data.init_args.cache_dir", str(tmp_path / "c"),
                 f"--trainer.default_root_dir={tmp_path}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "mesh_003.obj" in err[0] and "topology" in err[0]
