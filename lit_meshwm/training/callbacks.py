"""Lightning callbacks: checkpoints whose ``last.ckpt`` is the latest state, the end-of-fit summary
(per-attack validation accuracy, where outputs are) and a fixed step budget with threads and an ETA."""
from __future__ import annotations

import logging
from typing import Optional

import lightning.pytorch as pl
from lightning.pytorch.callbacks import ModelCheckpoint as _ModelCheckpoint
from lightning.pytorch.utilities import rank_zero_only

from lit_meshwm.watermark.batch import default_jobs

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
        if isinstance(ckpt, _ModelCheckpoint):
            lines.append(f"Best checkpoint: {ckpt.best_model_path or '(none)'}")
            if getattr(ckpt, "last_model_path", ""):
                lines.append(f"Last checkpoint: {ckpt.last_model_path}")
        for logger in trainer.loggers:
            log_dir = logger.log_dir if hasattr(logger, 'log_dir') and logger.log_dir else logger.save_dir
            lines.append(f"Logs ({type(logger).__name__}): {log_dir}")
        print("\n".join(lines), flush=True)


def idle_cores(sample_s: float = 0.5) -> int:
    """Cores not busy with other work now (>= 1): this process's CPUs minus those busy over ``sample_s``
    seconds (``/proc/stat``; elsewhere the 1-minute load average, which lags)."""
    import os
    import time

    n = default_jobs()

    def ticks():
        with open("/proc/stat") as fh:
            fields = [int(x) for x in fh.readline().split()[1:]]
        return sum(fields), fields[3] + (fields[4] if len(fields) > 4 else 0)  # total, idle + iowait

    try:
        t0, i0 = ticks()
        time.sleep(sample_s)
        t1, i1 = ticks()
        busy = (os.cpu_count() or n) * (1 - (i1 - i0) / max(t1 - t0, 1))
    except (OSError, ValueError, IndexError):
        try:
            busy = os.getloadavg()[0]
        except (AttributeError, OSError):
            return n
    return max(1, min(n, n - int(busy + 0.5)))


class StepBudget(pl.Callback):
    """A fixed number of optimizer steps (``trainer.max_steps``) with a progress line and an ETA.

    With ``threads="auto"`` torch uses as many threads as there are idle cores when fitting starts:
    on a shared machine, two threads on one free core run several times slower than one.

    Args:
        threads: ``"auto"``, a number, or ``None`` to leave torch's setting alone.
        every_n_steps: How often to print ``step s/S (p %), r steps/s, ETA ...``.
    """

    def __init__(self, threads: int | str | None = "auto", every_n_steps: int = 100):
        super().__init__()
        if not (threads is None or threads == "auto" or (isinstance(threads, int) and threads >= 1)):
            raise ValueError(f"StepBudget: threads must be 'auto', a positive int or None, got {threads!r}")
        self.threads, self.every_n_steps = threads, int(every_n_steps)
        self._t0: Optional[float] = None
        self._s0: Optional[int] = None

    def on_fit_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        import torch

        if trainer.max_steps is None or trainer.max_steps < 1:
            raise ValueError("StepBudget: set trainer.max_steps (the fixed step budget)")
        if self.threads is not None and pl_module.device.type == "cpu":
            torch.set_num_threads(idle_cores() if self.threads == "auto" else int(self.threads))
        self._report(f"{trainer.max_steps} optimizer steps on {torch.get_num_threads()} torch thread(s)")

    def on_train_start(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        import time

        self._t0, self._s0 = time.perf_counter(), trainer.global_step

    def on_train_batch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule, outputs, batch, batch_idx) -> None:
        import time

        step = trainer.global_step
        if self._t0 is None or self._s0 is None or step == self._s0 or step % self.every_n_steps:
            return
        rate = (step - self._s0) / max(time.perf_counter() - self._t0, 1e-9)
        left = (trainer.max_steps - step) / rate
        self._report(f"step {step}/{trainer.max_steps} ({100 * step / trainer.max_steps:.0f} %), "
                     f"{rate:.2f} steps/s, ETA {int(left // 60)} min {int(left % 60):02d} s (training only)")

    @rank_zero_only
    def _report(self, text: str) -> None:
        print(f"[lit_meshwm] {text}", flush=True)
