"""Configs to objects: ``conf/*.yaml`` through LightningCLI (:func:`lightning_main`), as ``fit`` runs them and
as the harness instantiates a config's model and DataModule (Lightning is imported when it is called)."""
from __future__ import annotations

import os
import sys
from typing import Optional

__all__ = ["follow_root_dir", "lightning_main"]


def lightning_main(args: Optional[list[str]] = None, run: bool = True):
    """Run LightningCLI (``args`` like ``["fit", "--config", "conf/hand.yaml"]``); returns the CLI."""
    import warnings

    warnings.filterwarnings("ignore", message=r".*isinstance\(treespec, LeafSpec\)", category=FutureWarning)
    os.environ.setdefault("WANDB_MODE", "offline")
    os.environ.setdefault("WANDB_SILENT", "true")
    from lightning.pytorch.cli import LightningCLI

    from lit_meshwm.training.system import LitMeshWatermark

    argv0 = sys.argv
    if args is not None:
        # The arguments become the command line: LightningCLI parses it, and Lightning's DDP launcher
        # re-executes it in the other ranks.
        sys.argv = [sys.argv[0], *args]
    class MeshWMCLI(LightningCLI):
        """LightningCLI where ``--trainer.default_root_dir`` on the command line moves the logs too."""

        def parse_arguments(self, parser, args) -> None:
            self._argv = list(sys.argv[1:] if args is None else args) if not isinstance(args, dict) else []
            super().parse_arguments(parser, args)

        def before_instantiate_classes(self) -> None:
            follow_root_dir(self.config[self.subcommand] if self.subcommand else self.config, self._argv)

    try:
        return MeshWMCLI(
            LitMeshWatermark,
            subclass_mode_model=True,
            subclass_mode_data=True,
            run=run,
            save_config_kwargs={"overwrite": True},
        )
    finally:
        sys.argv = argv0


def follow_root_dir(config, argv: list[str]) -> None:
    """Point the loggers' ``save_dir`` at ``--trainer.default_root_dir`` when that is given on the command line.

    The configs name a ``save_dir`` equal to their ``default_root_dir``; without this, a root given on
    the command line would move nothing, since a logger's ``save_dir`` decides where its logs and the
    checkpoints go. A ``save_dir`` given on the command line as well is kept.
    """
    given = {a.split("=", 1)[0] for a in argv if a.startswith("--")}
    trainer = config.get("trainer")
    if trainer is None or "--trainer.default_root_dir" not in given or not trainer.get("default_root_dir"):
        return
    if any("save_dir" in g for g in given if g.startswith("--trainer.logger")):
        return
    loggers = trainer.get("logger")
    for logger in loggers if isinstance(loggers, list) else [loggers]:
        init = getattr(logger, "init_args", None)
        if init is not None and "save_dir" in init:
            init.save_dir = trainer.default_root_dir
