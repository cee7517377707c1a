"""Watermarking methods behind one interface, so evaluation treats the model and baselines alike.

A method embeds ``msg (1, L)`` bits into a single normalised mesh ``Data`` and returns ``pos_w (N, 3)``;
it extracts ``(1, L)`` logits (``> 0`` = bit 1) from a possibly attacked mesh, blind.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import torch
from torch import Tensor
from torch_geometric.data import Data

from lit_meshwm.baselines import BASELINES, build_baseline
from lit_meshwm.baselines.base import BaselineInputError
from lit_meshwm.cards.hub import load_card
from lit_meshwm.errors import MeshWMError
from lit_meshwm.models import Watermarker
from lit_meshwm.watermark.settings import Settings
from lit_meshwm.watermark.watermarker import MeshWatermarker


class WatermarkMethod:
    """Base class: ``name``, ``num_bits``, :meth:`embed`, :meth:`extract`."""

    name: str = "method"
    num_bits: int = 64

    def embed(self, mesh: Data, msg: Tensor) -> Tensor:
        raise NotImplementedError

    def extract(self, mesh: Data) -> Tensor:
        raise NotImplementedError


class ModelMethod(WatermarkMethod):
    """A trained :class:`~lit_meshwm.models.Watermarker` (eval mode), embedding through the user API's
    pipeline at the paper's protocol (:meth:`lit_meshwm.watermark.settings.Settings.paper_protocol`:
    the networks alone on the mesh as given, one pass or informed), so that ``evaluate`` measures
    the pipeline users run.

    Args:
        watermarker: The model.
        name: Its name in tables.
        refine: Informed embedding (:class:`~lit_meshwm.watermark.settings.RefineConfig`, what the
            robust budget does by default): the embedder's displacement is refined against the unchanged
            extractor through the training attack layers. ``None`` or 0 steps: the paper's one network
            pass. Extraction reads the mesh as it is (no re-normalisation), as evaluation does, so the
            refinement uses the same frame.
    """

    def __init__(self, watermarker, name: str = "model", refine=None):
        self.watermarker = watermarker.eval()
        self.name, self.num_bits = name, watermarker.num_bits
        self.refine = refine if refine is not None and refine.steps else None
        self.api = MeshWatermarker(watermarker.embedder, watermarker.extractor, Settings.paper_protocol(self.refine),
                                   name=name)

    def embed(self, mesh: Data, msg: Tensor) -> Tensor:
        verts, faces = mesh.pos.detach().cpu().double().numpy(), mesh.face.t().cpu().numpy()
        bits = msg.view(-1).cpu().numpy().astype(np.uint8)
        out = self.api.pipeline.embed(verts, faces, bits, warn=False).vertices
        return torch.as_tensor(out, dtype=mesh.pos.dtype, device=mesh.pos.device)

    @torch.inference_mode()
    def extract(self, mesh: Data) -> Tensor:
        return self.watermarker.extract(mesh)


class BaselineMethod(WatermarkMethod):
    """A classical watermarker from :mod:`lit_meshwm.baselines`, run on the normalised mesh."""

    def __init__(self, baseline):
        self.baseline = baseline
        self.name, self.num_bits = baseline.name, baseline.num_bits

    def embed(self, mesh: Data, msg: Tensor) -> Tensor:
        verts, faces = mesh.pos.double().numpy(), mesh.face.t().numpy()
        bits = msg.view(-1).numpy().astype(np.uint8)
        return torch.from_numpy(np.asarray(self.baseline.embed(verts, faces, bits))).to(mesh.pos.dtype)

    def extract(self, mesh: Data) -> Tensor:
        """Scores ``(1, L)``; a mesh the method cannot read (e.g. too few vertices left after a crop)
        gives zeros, i.e. no information (chance-level accuracy)."""
        verts, faces = mesh.pos.double().numpy(), mesh.face.t().numpy()
        try:
            scores = self.baseline.extract(verts, faces)
        except BaselineInputError:
            return torch.zeros(1, self.num_bits)
        return torch.from_numpy(np.asarray(scores)).float().view(1, -1)


def load_system(ckpt_path: str):
    """A ``LitMeshWatermark`` from a Lightning checkpoint written by ``fit`` (CPU)."""
    from lit_meshwm.training.system import LitMeshWatermark

    try:
        return LitMeshWatermark.load_from_checkpoint(ckpt_path, map_location="cpu", weights_only=False)
    except FileNotFoundError:
        raise MeshWMError(f"{ckpt_path}: no such checkpoint") from None
    except Exception as exc:
        raise MeshWMError(f"{ckpt_path}: not a lit_meshwm checkpoint ({type(exc).__name__}: {exc})"[:300]) from None


def build_method(name: str, ckpt_path: Optional[str] = None, system=None, num_bits: int = 64,
                 refine=None) -> WatermarkMethod:
    """``"model"`` (from ``ckpt_path`` or a given ``system``; ``refine``: a
    :class:`~lit_meshwm.watermark.refine.RefineConfig` for informed embedding), or a baseline name (``bin``, ``lm``,
    ``laplacian``)."""
    if name == "model":
        if system is None:
            if not ckpt_path:
                raise MeshWMError("method 'model' needs --ckpt_path (or --random_init for an untrained model)")
            if not str(ckpt_path).endswith(".ckpt"):  # a shipped model card: name, .yaml or .pt
                embedder, extractor = load_card(ckpt_path).build()
                return ModelMethod(Watermarker(embedder, extractor), name="model", refine=refine)
            system = load_system(ckpt_path)
        return ModelMethod(system.watermarker, refine=refine)

    if name not in BASELINES:
        raise MeshWMError(f"unknown method {name!r} (choose from model, {', '.join(BASELINES)})")
    # Bin / L-M: leave the 5 % most extreme vertex norms out of the bins: the sparse fingertip norms of
    # hands would make the outer (equal-population) bins wide, and a vertex moves by a fraction of its bin.
    kwargs = {"trim": 0.05} if name in ("bin", "lm") else {}
    return BaselineMethod(build_baseline(name, num_bits=num_bits, **kwargs))
