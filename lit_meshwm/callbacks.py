"""Lightning callbacks: checkpoints whose ``last.ckpt`` is the latest state, and the end-of-fit summary
(per-attack validation accuracy, where outputs are)."""
from __future__ import annotations

import logging

import lightning.pytorch as pl
from lightning.pytorch.callbacks import ModelCheckpoint as _ModelCheckpoint
from lightning.pytorch.utilities import rank_zero_only

log = logging.getLogger("lit_meshwm")


class ModelCheckpoint(_ModelCheckpoint):
    """Lightning's ``ModelCheckpoint`` with ``save_last`` meaning the latest state again.

    Since Lightning 2.6, ``save_last=True`` writes ``last.ckpt`` only at a step where a top-k checkpoint
    was written, so with a monitor and ``save_top_k=1`` it is a copy of the best checkpoint: a run
    interrupted after its best epoch resumed from the best, and a run stopped by ``max_time`` kept no
    checkpoint of its final weights. Here ``last.ckpt`` is also written after every validation that
    wrote no top-k checkpoint, and once more at the end of training if the final step is not saved yet.
    """

    def _save_last_if_behind(self, trainer: pl.Trainer) -> None:
        if self.save_last and not self._should_skip_saving_checkpoint(trainer):
            self._save_last_checkpoint(trainer, self._monitor_candidates(trainer))

    def on_validation_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        super().on_validation_end(trainer, pl_module)
        if not self._should_save_on_train_epoch_end(trainer):
            self._save_last_if_behind(trainer)

    def on_train_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        super().on_train_epoch_end(trainer, pl_module)
        if self._should_save_on_train_epoch_end(trainer):
            self._save_last_if_behind(trainer)

    def on_train_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        super().on_train_end(trainer, pl_module)
        self._save_last_if_behind(trainer)


class FitSummary(pl.Callback):
    """After ``fit``: print the last validation bit accuracy overall and under each attack layer, the
    distortion, and where the checkpoints and logs are."""

    @rank_zero_only
    def on_fit_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        m = {k: float(v) for k, v in trainer.callback_metrics.items() if k.startswith("val/")}
        lines = ["", "Validation bit accuracy (logit > 0 decodes to 1; chance = 0.5):"]
        for key in sorted(k for k in m if k.startswith("val/bit_acc/")):
            lines.append(f"  {key.split('/')[-1]:<20s} {m[key]:.4f}")
        if "val/bit_acc" in m:
            lines.append(f"  {'attack-layer mix':<20s} {m['val/bit_acc']:.4f}")
        for key in ("val/disp_rms", "val/l_cur"):
            if key in m:
                lines.append(f"  {key.split('/')[-1]:<20s} {m[key]:.5f}")
        ckpt = trainer.checkpoint_callback
        if ckpt is not None:
            lines.append(f"Best checkpoint: {ckpt.best_model_path or '(none)'}")
            if getattr(ckpt, "last_model_path", ""):
                lines.append(f"Last checkpoint: {ckpt.last_model_path}")
        for logger in trainer.loggers:
            lines.append(f"Logs ({type(logger).__name__}): {logger.log_dir if hasattr(logger, 'log_dir') and logger.log_dir else logger.save_dir}")
        print("\n".join(lines), flush=True)
