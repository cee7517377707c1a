"""Embed -> attack -> extract as one plain ``nn.Module`` (HiDDeN's encoder-noiser-decoder pipeline)."""
from __future__ import annotations

from typing import Optional, Union

import torch
from torch import Tensor, nn
from torch_geometric.data import Data

from lit_meshwm.attacks import Attack, RandomAttack, graph_ids, replace
from lit_meshwm.geometry import unit_cube_frame
from lit_meshwm.models.embedder import MeshEmbedder
from lit_meshwm.models.extractor import MeshExtractor


class Watermarker(nn.Module):
    """The differentiable pipeline, testable without a Trainer.

    Args:
        embedder (MeshEmbedder): the embedding sub-network.
        extractor (MeshExtractor): the extracting sub-network.
        attack (RandomAttack | Attack, optional): attack layer(s) applied between them in :meth:`forward`.
        share_features (bool): make the extractor use the embedder's feature module ``F``. The paper
            says the extractor uses "the same feature learning module F"; we read this as the same
            *architecture* and default to separate weights: the figure draws two sub-networks, the
            extractor must read attacked meshes whose statistics (and BatchNorm moments) differ from
            the clean inputs of the embedder, and separate weights train faster here. ``True`` ties
            them for the literal reading. (default: ``False``)
        reframe_attacked (bool): bring every attacked mesh to its own unit cube (bounding box) before
            extraction, as the user API reads a mesh; without it the extractor reads an attacked mesh in
            the frame of the original (a crop keeps its place and scale), which a blind reader cannot
            know. (default: ``False``, the paper)
    """

    def __init__(
        self,
        embedder: MeshEmbedder,
        extractor: MeshExtractor,
        attack: Optional[Union[RandomAttack, Attack]] = None,
        share_features: bool = False,
        reframe_attacked: bool = False,
    ):
        super().__init__()
        if embedder.num_bits != extractor.num_bits:
            raise ValueError(
                f"embedder.num_bits={embedder.num_bits} differs from extractor.num_bits={extractor.num_bits}"
            )
        self.embedder, self.extractor, self.attack = embedder, extractor, attack
        self.share_features = share_features
        if share_features:
            self.extractor.features = self.embedder.features
        self.num_bits = embedder.num_bits
        self.reframe_attacked = bool(reframe_attacked)

    def reframe(self, mesh: Data) -> Data:
        """``mesh`` in its own unit cube when ``reframe_attacked``, else ``mesh`` itself."""
        if not self.reframe_attacked:
            return mesh
        batch, num_graphs = graph_ids(mesh)
        return replace(mesh, pos=unit_cube_frame(mesh.pos, batch, num_graphs))

    def embed(self, mesh: Data, msg: Tensor) -> Tensor:
        """``pos_w (N, 3)`` of ``mesh`` carrying ``msg (B, L)``."""
        batch, _ = graph_ids(mesh)
        return self.embedder(mesh.pos, mesh.edge_index, msg, batch, adj=getattr(mesh, "adj", None),
                             face=getattr(mesh, "face", None))

    def extract(self, mesh: Data) -> Tensor:
        """``msg_logits (B, L)`` of a (possibly attacked) mesh."""
        batch, num_graphs = graph_ids(mesh)
        return self.extractor(mesh.pos, mesh.edge_index, batch, num_graphs, adj=getattr(mesh, "adj", None))

    def forward(
        self,
        mesh: Data,
        msg: Tensor,
        attack: Union[RandomAttack, Attack, None, str] = "configured",
        strength: Optional[float] = None,
        generator: Optional[torch.Generator] = None,
    ) -> dict:
        """Embed ``msg``, attack (``"configured"``: the module's own; ``None``: no attack), extract.

        Returns a dict:
            ``pos`` (N, 3) cover, ``pos_w`` (N, 3) watermarked, ``delta`` (N, 3), ``mesh_atk`` (the
            attacked mesh, N' vertices), ``msg`` (B, L), ``msg_logits`` (B, L), ``attack`` (name).
        """
        if isinstance(attack, str):
            attack = self.attack
        pos_w = self.embed(mesh, msg)  # (N, 3)
        mesh_w = replace(mesh, pos=pos_w)
        if attack is None:
            mesh_atk, name = mesh_w, "Identity"
        elif isinstance(attack, RandomAttack):
            mesh_atk, name = attack(mesh_w, generator=generator)
        else:
            mesh_atk, name = attack(mesh_w, strength=strength, generator=generator), attack.name
        if hasattr(mesh_atk, "adj") and mesh_atk.pos.size(0) != mesh.pos.size(0):
            mesh_atk.adj = None  # a cached adjacency is stale after a topology change
        if attack is not None:
            mesh_atk = self.reframe(mesh_atk)
        msg_logits = self.extract(mesh_atk)  # (B, L)
        return {
            "pos": mesh.pos,
            "pos_w": pos_w,
            "delta": pos_w - mesh.pos,
            "mesh_atk": mesh_atk,
            "msg": msg,
            "msg_logits": msg_logits,
            "attack": name,
        }
