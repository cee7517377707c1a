"""``DisplacementSnapshot``: displacement colormaps of a few validation meshes, logged during training."""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Any, Optional

import lightning.pytorch as pl
import numpy as np
import torch
from lightning.pytorch.utilities import rank_zero_only

from lit_meshwm.io import atomic_write, data_to_arrays, normalization_of
from lit_meshwm.viz.displacement import displacement_figure

log = logging.getLogger(__name__)


class DisplacementSnapshot(pl.Callback):
    """Every ``every_n_epochs`` validation epochs, embed random messages into the first
    ``num_meshes`` validation meshes and log their displacement colormaps.

    The meshes are drawn in the dataset's own units (denormalised with each mesh's ``center`` and
    ``scale`` when present), rendered headless as :func:`lit_meshwm.viz.displacement_figure` does.
    Where the image goes depends on the logger:

    - ``WandbLogger`` (or any logger with ``log_image``): ``log_image(key, images, step, caption)``.
    - ``TensorBoardLogger`` (a logger whose ``experiment`` has ``add_image``): one image per mesh,
      tag ``<key>/<i>``, HWC.
    - anything else (``CSVLogger``, no logger): PNG files
      ``<log_dir>/displacement/epoch=<E>-mesh=<i>.png``.

    Args:
        every_n_epochs (int): log after validation epochs ``n - 1, 2n - 1, ...`` (0-based). (default: 10)
        num_meshes (int): how many validation meshes (the first ones). (default: 3)
        seed (int): seed of the random messages (the same every time). (default: 0)
        width, height (int): pixels per panel. (default: 400, 300)
        renderer (str, optional): ``offscreen | legacy | matplotlib | auto`` (default:
            ``$LIT_MESHWM_RENDERER`` or auto).
        key (str): the image key / tag prefix. (default: ``"val/displacement"``)
    """

    def __init__(
        self,
        every_n_epochs: int = 10,
        num_meshes: int = 3,
        seed: int = 0,
        width: int = 400,
        height: int = 300,
        renderer: Optional[str] = None,
        key: str = "val/displacement",
    ):
        super().__init__()
        if every_n_epochs < 1:
            raise ValueError(f"DisplacementSnapshot: every_n_epochs must be >= 1, got {every_n_epochs}")
        if num_meshes < 1:
            raise ValueError(f"DisplacementSnapshot: num_meshes must be >= 1, got {num_meshes}")
        self.every_n_epochs, self.num_meshes, self.seed = every_n_epochs, num_meshes, seed
        self.width, self.height, self.renderer, self.key = width, height, renderer, key
        self.last_renderer: Optional[str] = None
        self.last_paths: list[Path] = []

    # -- hooks ------------------------------------------------------------------------------------
    @rank_zero_only
    def on_validation_epoch_end(self, trainer: pl.Trainer, pl_module: pl.LightningModule) -> None:
        if trainer.sanity_checking or (trainer.current_epoch + 1) % self.every_n_epochs != 0:
            return
        meshes = self._validation_meshes(trainer)
        if not meshes:
            log.warning("DisplacementSnapshot: no validation meshes; nothing to log")
            return
        if not hasattr(pl_module, "watermarker"):
            log.warning("DisplacementSnapshot: %s has no .watermarker; nothing to log", type(pl_module).__name__)
            return
        try:
            images, captions = self.render(pl_module, meshes, trainer.current_epoch)
        except Exception as exc:  # a picture must never stop a training run
            log.warning("DisplacementSnapshot: rendering failed (%s: %s); skipped", type(exc).__name__, exc)
            return
        self._log_images(trainer, images, captions)

    # -- work -------------------------------------------------------------------------------------
    def _validation_meshes(self, trainer: pl.Trainer) -> list:
        loaders = trainer.val_dataloaders
        if loaders is None:
            return []
        loader = loaders[0] if isinstance(loaders, (list, tuple)) else loaders
        dataset = getattr(loader, "dataset", None)
        if dataset is None:
            return []
        return [dataset[i] for i in range(min(self.num_meshes, len(dataset)))]

    @torch.no_grad()
    def render(self, pl_module: pl.LightningModule, meshes: list, epoch: int) -> tuple[list, list]:
        """Embed, then draw each mesh: ``(images (H, W, 3) uint8, captions)``."""
        gen = torch.Generator().manual_seed(self.seed)
        watermarker: Any = pl_module.watermarker  # the system's Watermarker (nn.Module attributes type as Module)
        num_bits = int(getattr(pl_module, "num_bits", watermarker.num_bits))
        images, captions = [], []
        was_training = pl_module.training
        pl_module.eval()
        try:
            for i, mesh in enumerate(meshes):
                msg = torch.randint(0, 2, (1, num_bits), generator=gen).float().to(pl_module.device)  # (1, L)
                pos_w = watermarker.embed(mesh.clone().to(pl_module.device), msg).detach().cpu()  # (N, 3)
                verts, faces = data_to_arrays(mesh)
                if getattr(mesh, "scale", None) is not None and getattr(mesh, "center", None) is not None:
                    verts_w = normalization_of(mesh).denormalize(pos_w).double().numpy()
                else:
                    verts_w = pos_w.double().numpy()
                res = displacement_figure(
                    verts, faces, verts_w, width=self.width, height=self.height, renderer=self.renderer,
                    title=f"epoch {epoch}, validation mesh {i}: displacement max "
                          f"{float(np.linalg.norm(verts_w - verts, axis=1).max()):.3g} (dataset units)",
                    units="dataset units",
                )
                self.last_renderer = res.renderer
                images.append(res.image)
                captions.append(f"epoch {epoch} mesh {i} ({res.renderer})")
        finally:
            pl_module.train(was_training)
        return images, captions

    def _log_images(self, trainer: pl.Trainer, images: list, captions: list) -> None:
        self.last_paths = []
        step = trainer.global_step
        wrote_png = False
        for logger in trainer.loggers:
            log_image = getattr(logger, "log_image", None)
            if callable(log_image):  # WandbLogger
                log_image(key=self.key, images=images, step=step, caption=captions)
                continue
            add_image = getattr(getattr(logger, "experiment", None), "add_image", None)
            if callable(add_image):  # TensorBoardLogger
                for i, img in enumerate(images):
                    add_image(f"{self.key}/{i}", img, step, dataformats="HWC")
                continue
            if not wrote_png:
                self._write_pngs(Path(getattr(logger, "log_dir", None) or trainer.default_root_dir), trainer, images)
                wrote_png = True
        if not trainer.loggers:
            self._write_pngs(Path(trainer.default_root_dir), trainer, images)
        log.info("DisplacementSnapshot: logged %d colormap(s) at epoch %d (renderer: %s)", len(images),
                 trainer.current_epoch, self.last_renderer)

    def _write_pngs(self, root: Path, trainer: pl.Trainer, images: list) -> None:
        import matplotlib.image

        folder = root / "displacement"
        for i, img in enumerate(images):
            path = folder / f"epoch={trainer.current_epoch:03d}-mesh={i}.png"

            def write(tmp: str, img=img) -> None:
                matplotlib.image.imsave(tmp, img, format="png")

            atomic_write(path, write, suffix=".png")
            self.last_paths.append(path)
