"""``lit_meshwm.training.callbacks.ModelCheckpoint``: ``last.ckpt`` is the latest state, not a copy of the best."""
from __future__ import annotations

import os

import lightning.pytorch as pl
import pytest
import torch
from torch.utils.data import DataLoader, TensorDataset

from lit_meshwm.training.callbacks import ModelCheckpoint


class _Worsening(pl.LightningModule):
    """A tiny regression whose monitored metric is best at the first validation and worse after."""

    def __init__(self):
        super().__init__()
        self.layer = torch.nn.Linear(2, 1)

    def training_step(self, batch, batch_idx):
        (x,) = batch
        return self.layer(x).pow(2).mean()

    def validation_step(self, batch, batch_idx):
        self.log("val/bit_acc", 1.0 / (1 + self.current_epoch))  # falls every epoch

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.01)


def _loader():
    return DataLoader(TensorDataset(torch.randn(8, 2)), batch_size=2)  # 4 steps per epoch


def _fit(tmp_path, save_last=True, **trainer_kwargs):
    ckpt = ModelCheckpoint(dirpath=tmp_path, monitor="val/bit_acc", mode="max", save_last=save_last,
                           filename="best-{epoch}-{step}")
    trainer = pl.Trainer(default_root_dir=tmp_path, callbacks=[ckpt], logger=False, enable_progress_bar=False,
                         enable_model_summary=False, num_sanity_val_steps=0, **trainer_kwargs)
    trainer.fit(_Worsening(), _loader(), _loader())
    return trainer, ckpt


def _step(path) -> int:
    return torch.load(path, map_location="cpu", weights_only=False)["global_step"]


def test_last_checkpoint_follows_the_latest_epoch_not_the_best(tmp_path):
    trainer, ckpt = _fit(tmp_path, max_epochs=3)
    assert _step(ckpt.best_model_path) == 4  # the first epoch stays the best
    assert _step(tmp_path / "last.ckpt") == trainer.global_step == 12


def test_last_checkpoint_keeps_the_final_step_of_a_run_stopped_mid_epoch(tmp_path):
    trainer, _ = _fit(tmp_path, max_steps=6)  # stops inside the second epoch, before its validation
    assert trainer.global_step == 6
    assert _step(tmp_path / "last.ckpt") == 6


def test_no_last_checkpoint_unless_asked(tmp_path):
    _fit(tmp_path, save_last=False, max_epochs=2)
    assert not (tmp_path / "last.ckpt").exists()


def test_step_budget_sets_threads_and_reports_an_eta(capsys):
    import torch

    from lit_meshwm.training.callbacks import StepBudget, idle_cores

    assert 1 <= idle_cores(0.05) <= (os.cpu_count() or 1)
    with pytest.raises(ValueError, match="threads"):
        StepBudget(threads=0)

    class Trainer:
        max_steps, global_step = 10, 0

    class Module:
        device = torch.device("cpu")

    before = torch.get_num_threads()
    cb, trainer = StepBudget(threads=1, every_n_steps=5), Trainer()
    try:
        cb.on_fit_start(trainer, Module())
        assert torch.get_num_threads() == 1
        cb.on_train_start(trainer, Module())
        trainer.global_step = 5
        cb.on_train_batch_end(trainer, Module(), None, None, 0)
    finally:
        torch.set_num_threads(before)
    out = capsys.readouterr().out
    assert "10 optimizer steps on 1 torch thread" in out and "step 5/10 (50 %)" in out and "ETA" in out
    trainer.max_steps = -1
    with pytest.raises(ValueError, match="max_steps"):
        cb.on_fit_start(trainer, Module())
