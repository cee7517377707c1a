"""Every config in conf/ parses and instantiates (model, data, trainer)."""
from pathlib import Path

import pytest

from lit_meshwm.training.callbacks import ModelCheckpoint
from lit_meshwm.training.config import lightning_main

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p for p in (ROOT / "conf").rglob("*.yaml") if "ablations" not in p.parts and "recipes" not in p.parts
                 and "sweeps" not in p.parts and p.name != "demo.yaml")


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: str(p.relative_to(ROOT / "conf")))
def test_config_instantiates(config, tmp_path):
    cli = lightning_main(["--config", str(config), "--trainer.logger=false",
                          f"--trainer.default_root_dir={tmp_path}"], run=False)
    assert cli.model.num_bits > 0
    assert cli.datamodule is not None
    # last.ckpt must be the latest state (lit_meshwm.training.callbacks.ModelCheckpoint), not a copy of the best
    ckpts = [c for c in cli.trainer.callbacks if type(c).__name__ == "ModelCheckpoint"]
    assert ckpts and all(isinstance(c, ModelCheckpoint) and c.save_last for c in ckpts)


def test_demo_overlay_composes_with_hand(tmp_path):
    cli = lightning_main(["--config", str(ROOT / "conf/hand.yaml"), "--config", str(ROOT / "conf/demo.yaml"),
                          "--trainer.logger=false", f"--trainer.default_root_dir={tmp_path}"], run=False)
    assert cli.datamodule.batch_size == 16
    assert cli.trainer.max_steps == 1200  # a fixed step budget: the same model on any machine
    assert any(type(c).__name__ == 'StepBudget' for c in cli.trainer.callbacks)
    assert not any(type(c).__name__ == 'Timer' for c in cli.trainer.callbacks)


@pytest.mark.parametrize("overlay", ["principal_frame.yaml", "hand_curvature.yaml", "reframe.yaml",
                                     "band_readout.yaml", "matched_readout.yaml", "local_frame.yaml",
                                     "band_inputs.yaml"])
def test_recipe_overlays_compose_after_the_fast_recipe(overlay, tmp_path):
    cli = lightning_main(["--config", str(ROOT / "conf/hand.yaml"),
                          "--config", str(ROOT / "conf/recipes/hand_fast.yaml"),
                          "--config", str(ROOT / "conf/recipes" / overlay), "--trainer.logger=false",
                          f"--trainer.default_root_dir={tmp_path}"], run=False)
    model = cli.model
    assert model.embedder.message_mode == "carrier"  # the recipe kept
    assert model.extractor.readout == ("matched" if overlay == "matched_readout.yaml" else "correlation")
    if overlay == "hand_curvature.yaml":
        assert model.loss.w_curvature == 20.0 and model.loss.curvature_budget == 0.002
        assert model.warmup_steps == 0
    elif overlay == "reframe.yaml":
        assert model.watermarker.reframe_attacked
    elif overlay == "matched_readout.yaml":
        assert model.extractor.correlate == "laplacian" and model.embedder.displacement_rms == 0.03
    elif overlay == "local_frame.yaml":
        assert model.embedder.frame == model.extractor.frame == "local"
        assert model.embedder.input_features == model.extractor.input_features == "invariant"
    elif overlay == "band_readout.yaml":
        assert model.extractor.correlate == "laplacian+band" and model.extractor.band_steps == ((1, 4), (4, 16))
    elif overlay == "band_inputs.yaml":
        assert model.embedder.input_features == model.extractor.input_features == "laplacian+bands"
        assert model.embedder.frame == model.extractor.frame == "world"
    else:
        assert model.embedder.frame == model.extractor.frame == "principal"


def test_hand_connectivity_overlay_serves_remeshed_hand_standins_from_the_general_corpus(tmp_path):
    cli = lightning_main(["--config", str(ROOT / "conf/general.yaml"),
                          "--config", str(ROOT / "conf/recipes/hand_fast.yaml"),
                          "--config", str(ROOT / "conf/recipes/matched_readout.yaml"),
                          "--config", str(ROOT / "conf/recipes/hand_connectivity.yaml"),
                          "--model.init_args.freeze_norm_stats=true", "--trainer.logger=false",
                          f"--trainer.default_root_dir={tmp_path}"], run=False)
    dm = cli.datamodule
    assert dm.families == ["hand"] and (dm.min_vertices, dm.max_vertices) == (500, 3000)
    assert cli.model.freeze_norm_stats and cli.model.extractor.readout == "matched"


@pytest.mark.parametrize("config", ["debug.yaml", "hand.yaml"])  # a CSV and a wandb logger
def test_a_root_dir_on_the_command_line_moves_the_logs_and_checkpoints(config, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cli = lightning_main(["--config", str(ROOT / "conf" / config), f"--trainer.default_root_dir={tmp_path / 'mine'}"],
                         run=False)
    assert Path(cli.trainer.logger.save_dir) == tmp_path / "mine"
    assert not (tmp_path / "runs").exists()
    explicit = tmp_path / "logs_here"
    cli = lightning_main(["--config", str(ROOT / "conf" / config), f"--trainer.default_root_dir={tmp_path / 'mine'}",
                          f"--trainer.logger.init_args.save_dir={explicit}"], run=False)
    assert Path(cli.trainer.logger.save_dir) == explicit  # an explicit save_dir still wins
