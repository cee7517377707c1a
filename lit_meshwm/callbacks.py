"""Lightning callbacks: the end-of-fit summary (per-attack validation accuracy, where outputs are)."""
from __future__ import annotations

import logging

import lightning.pytorch as pl
from lightning.pytorch.utilities import rank_zero_only

log = logging.getLogger("lit_meshwm")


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
