"""``LitMeshWatermark``: the training system (losses, attack sampling, logging, optimisers).

Networks are injected (Lightning's "systems vs models"): the pipeline itself is the plain
:class:`lit_meshwm.models.Watermarker`.
"""
from __future__ import annotations

import logging
import warnings
from typing import Optional, Sequence

import lightning.pytorch as pl
import torch
from lightning.pytorch.cli import LRSchedulerCallable, OptimizerCallable
from torch import Tensor
from torchmetrics import MaxMetric

from lit_meshwm.attacks import Attack, RandomAttack, paper_attacks
from lit_meshwm.cards.hub import load_card
from lit_meshwm.errors import MeshWMError
from lit_meshwm.losses import WatermarkLoss, vertex_curvature
from lit_meshwm.metrics import bit_accuracy
from lit_meshwm.models import MeshEmbedder, MeshExtractor, Watermarker

log = logging.getLogger(__name__)


class LitMeshWatermark(pl.LightningModule):
    """Deep mesh watermarking system.

    Args:
        embedder (MeshEmbedder): the embedding sub-network.
        extractor (MeshExtractor): the extracting sub-network.
        attacks (list[Attack], optional): attack layers; one is drawn per training mini-batch with
            ``attack_weights``. Empty list = no attack layers (the paper's ablation, marked †).
            (default: the paper's five)
        attack_weights (list[float], optional): sampling weights. (default: uniform)
        loss (WatermarkLoss): the weighted objective (default: paper's 1, 1, 5 with MSE).
        optimizer (OptimizerCallable): (default: Adam; the paper config sets lr 1e-4)
        lr_scheduler (LRSchedulerCallable, optional): stepped every epoch (or per step when
            ``scheduler_interval="step"``).
        share_features (bool): tie the extractor's feature module to the embedder's (see
            :class:`~lit_meshwm.models.Watermarker`).
        warmup_steps (int): optimizer steps trained without attacks before the attack layers start
            (a recipe option; 0 = the paper).
        val_seed (int): seed of validation messages and attack strengths (identical every epoch).
        reframe_attacked (bool): extract every attacked mesh in its own unit cube, as the user API
            does (see :class:`~lit_meshwm.models.Watermarker`), in training and validation.
        init_from (str, optional): start from the embedder and extractor weights of a card name, card
            ``.yaml`` or Lightning ``.ckpt`` of the same architecture (fine-tuning on other data; unlike
            ``fit --ckpt_path`` it restores no optimiser state, step or epoch).
        freeze_norm_stats (bool): keep every BatchNorm in inference mode while training: normalise with
            the running statistics and never update them (for fine-tuning a card on narrower data, whose
            batch statistics would replace the ones its weights were trained with; measured in
            ``docs/training.md``, "A Hand card from the general one").
    """

    def __init__(
        self,
        embedder: MeshEmbedder,
        extractor: MeshExtractor,
        attacks: Optional[Sequence[Attack]] = None,
        attack_weights: Optional[Sequence[float]] = None,
        loss: Optional[WatermarkLoss] = None,
        optimizer: OptimizerCallable = torch.optim.Adam,
        lr_scheduler: Optional[LRSchedulerCallable] = None,
        scheduler_interval: str = "epoch",
        share_features: bool = False,
        warmup_steps: int = 0,
        val_seed: int = 0,
        init_from: Optional[str] = None,
        reframe_attacked: bool = False,
        freeze_norm_stats: bool = False,
    ):
        super().__init__()
        # Under LightningCLI the hyper-parameters saved are the config of every injected module, so
        # ``load_from_checkpoint`` can rebuild the system (Lightning PR #18105). In plain Python use the
        # modules themselves land here; Lightning's warning about that is expected and silenced.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`.*")
            self.save_hyperparameters()
        attacks = list(paper_attacks() if attacks is None else attacks)
        self.attack_layers = RandomAttack(attacks, attack_weights) if attacks else None
        self.watermarker = Watermarker(embedder, extractor, self.attack_layers, share_features=share_features,
                                       reframe_attacked=reframe_attacked)
        self.loss = loss if loss is not None else WatermarkLoss()
        self.optimizer, self.lr_scheduler = optimizer, lr_scheduler
        self.scheduler_interval = scheduler_interval
        self.warmup_steps, self.val_seed = warmup_steps, val_seed
        self.num_bits = embedder.num_bits
        self.val_attacks = attacks if attacks else paper_attacks()
        self.val_acc_best = MaxMetric()
        self.freeze_norm_stats = bool(freeze_norm_stats)
        if init_from:
            self._init_from(init_from)

    def on_train_batch_start(self, batch, batch_idx: int) -> None:
        """With ``freeze_norm_stats``, every BatchNorm back in inference mode before each step (Lightning
        restores each submodule's own mode after validation, so this is set per batch, not once)."""
        if self.freeze_norm_stats:
            for module in self.modules():
                if isinstance(module, torch.nn.modules.batchnorm._BatchNorm):
                    module.eval()

    def _init_from(self, source: str) -> None:
        embedder, extractor = load_card(source).build()
        try:
            self.embedder.load_state_dict(embedder.state_dict())
            keys = self.extractor.load_state_dict(extractor.state_dict(), strict=False)
        except RuntimeError as exc:
            raise MeshWMError(f"init_from {source}: a different architecture ({str(exc).splitlines()[0]})") from None
        fresh = [k for k in keys.missing_keys if k.startswith(MeshExtractor.NEUTRAL_AT_INIT)]
        other = [k for k in keys.missing_keys if k not in fresh] + list(keys.unexpected_keys)
        if other:
            raise MeshWMError(f"init_from {source}: a different architecture (keys {', '.join(other[:4])})")
        if fresh:
            self.extractor.band_from_laplacian()
        log.info("initialised the embedder and extractor from %s%s", source,
                 " (the band filter starts from the Laplacian one's weights, at zero gain)" if fresh else "")

    @property
    def embedder(self) -> MeshEmbedder:
        return self.watermarker.embedder

    @property
    def extractor(self) -> MeshExtractor:
        return self.watermarker.extractor

    def forward(self, batch, msg: Tensor) -> Tensor:
        """Inference: the watermarked positions ``(N, 3)``."""
        return self.watermarker.embed(batch, msg)

    def random_msg(self, num_graphs: int, generator: Optional[torch.Generator] = None) -> Tensor:
        """i.i.d. uniform bits ``(B, L)`` (never constant messages: they inflate accuracy)."""
        return torch.randint(0, 2, (num_graphs, self.num_bits), generator=generator).float().to(self.device)

    # -- training ---------------------------------------------------------------------------------
    def on_train_start(self) -> None:
        self.val_acc_best.reset()  # forget the sanity-check epoch

    def training_step(self, batch, batch_idx: int) -> Tensor:
        bsz = batch.num_graphs
        msg = self.random_msg(bsz)
        attack = None if self.global_step < self.warmup_steps else self.attack_layers
        out = self.watermarker(batch, msg, attack=attack)
        losses = self.loss(out["msg_logits"], msg, batch.pos, out["pos_w"], batch.face, batch.edge_index)
        acc = bit_accuracy(out["msg_logits"].detach(), msg)
        self.log_dict({f"train/{k}": v for k, v in losses.items() if k != "loss"}, batch_size=bsz, on_step=True,
                      on_epoch=True)
        self.log("train/loss", losses["loss"], batch_size=bsz, prog_bar=True, on_step=True, on_epoch=True)
        self.log("train/bit_acc", acc, batch_size=bsz, prog_bar=True, on_step=True, on_epoch=True)
        self.log(f"train/bit_acc/{out['attack']}", acc, batch_size=bsz, on_step=False, on_epoch=True)
        if self.global_step == 0:
            world = self.trainer.world_size if self.trainer is not None else 1
            self.log("train/global_batch_size", float(bsz * world), batch_size=bsz, on_step=True, on_epoch=False,
                     rank_zero_only=True)
        return losses["loss"]

    def on_train_end(self) -> None:
        # Every rank reports (not only rank zero): under DDP this shows that each process trained.
        world = self.trainer.world_size
        datamodule = getattr(self.trainer, "datamodule", None)  # set by Lightning at run time (not declared)
        seen = self.trainer.num_training_batches * datamodule.batch_size if datamodule else 0
        log.info("rank %d/%d: trained %d optimizer steps (per-device batch %s, global batch %s, ~%d meshes per epoch "
                 "on this rank)", self.global_rank, world, self.global_step,
                 getattr(datamodule, "batch_size", "?"),
                 getattr(datamodule, "batch_size", 0) * world, seen)

    # -- validation -------------------------------------------------------------------------------
    @torch.no_grad()
    def _eval_step(self, batch, batch_idx: int, stage: str) -> None:
        bsz = batch.num_graphs
        gen = torch.Generator().manual_seed(self.val_seed * 100003 + batch_idx)
        msg = self.random_msg(bsz, gen)
        pos_w = self.watermarker.embed(batch, msg)
        mesh_w = batch.clone()
        mesh_w.pos = pos_w
        losses = self.loss(self.watermarker.extract(mesh_w), msg, batch.pos, pos_w, batch.face, batch.edge_index)
        accs = []
        for attack in self.val_attacks:
            logits = self.watermarker.extract(self.watermarker.reframe(attack(mesh_w, generator=gen)))
            acc = bit_accuracy(logits, msg)
            accs.append(acc)
            self.log(f"{stage}/bit_acc/{attack.name}", acc, batch_size=bsz, on_epoch=True, sync_dist=True)
        disp = (pos_w - batch.pos).norm(dim=-1)
        cur0 = vertex_curvature(batch.pos, batch.face, batch.edge_index)
        cur1 = vertex_curvature(pos_w, batch.face, batch.edge_index)
        self.log_dict(
            {
                f"{stage}/bit_acc": torch.stack(accs).mean(),
                f"{stage}/loss": losses["loss"],
                f"{stage}/loss_msg": losses["loss_msg"],
                f"{stage}/vertex_mse": losses["loss_vertex"],
                f"{stage}/l_cur": (cur0 - cur1).pow(2).mean(),
                f"{stage}/disp_rms": disp.pow(2).mean().sqrt(),
                f"{stage}/disp_max": disp.max(),
            },
            batch_size=bsz, on_epoch=True, sync_dist=True, prog_bar=False,
        )

    def validation_step(self, batch, batch_idx: int) -> None:
        self._eval_step(batch, batch_idx, "val")

    def on_validation_epoch_end(self) -> None:
        acc = self.trainer.callback_metrics.get("val/bit_acc")
        if acc is not None:
            self.val_acc_best(acc)
            self.log("val/bit_acc_best", self.val_acc_best.compute(), prog_bar=True, sync_dist=True)

    def test_step(self, batch, batch_idx: int) -> None:
        self._eval_step(batch, batch_idx, "test")

    # -- optimisation -----------------------------------------------------------------------------
    def configure_optimizers(self):
        optimizer = self.optimizer(self.parameters())
        if self.lr_scheduler is None:
            return optimizer
        scheduler = self.lr_scheduler(optimizer)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": self.scheduler_interval}}

