"""Every config in conf/ parses and instantiates (model, data, trainer)."""
from pathlib import Path

import pytest

from lit_meshwm.cli import lightning_main

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p for p in (ROOT / "conf").rglob("*.yaml") if "ablations" not in p.parts and "recipes" not in p.parts
                 and "sweeps" not in p.parts and p.name != "demo.yaml")


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: str(p.relative_to(ROOT / "conf")))
def test_config_instantiates(config, tmp_path):
    cli = lightning_main(["--config", str(config), "--trainer.logger=false",
                          f"--trainer.default_root_dir={tmp_path}"], run=False)
    assert cli.model.num_bits > 0
    assert cli.datamodule is not None


def test_demo_overlay_composes_with_hand(tmp_path):
    cli = lightning_main(["--config", str(ROOT / "conf/hand.yaml"), "--config", str(ROOT / "conf/demo.yaml"),
                          "--trainer.logger=false", f"--trainer.default_root_dir={tmp_path}"], run=False)
    assert cli.datamodule.batch_size == 16
    assert any(type(c).__name__ == 'Timer' for c in cli.trainer.callbacks)
