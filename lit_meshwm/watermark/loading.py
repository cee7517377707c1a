"""``load``: a model card (or a training checkpoint) as a ready :class:`MeshWatermarker`."""
from __future__ import annotations

from typing import Any, Optional

from lit_meshwm.cards.hub import load_card
from lit_meshwm.errors import MeshWMError
from lit_meshwm.watermark.settings import Settings
from lit_meshwm.watermark.watermarker import MeshWatermarker, PathLike

__all__ = ["load"]


def load(name_or_path: Optional[PathLike] = None, device: Any = "cpu", **overrides: Any) -> MeshWatermarker:
    """Load a watermarking model.

    Args:
        name_or_path: A card name (default :data:`lit_meshwm.cards.hub.DEFAULT_MODEL`), a card ``.yaml``,
            or a Lightning ``.ckpt`` written by ``python -m lit_meshwm fit``.
        device: Torch device (the networks are built on first use).
        **overrides: Settings by their flat names (:attr:`lit_meshwm.watermark.settings.Settings.FLAT`:
            ``budget``, ``lattice``, ``spectral_step``, ``refine``, ``refine_retries``, ``rotation_search``,
            ``attack_views``, ``proxy_threshold``, ``proxy_vertices``, ``proxy_smoothing``,
            ``curvature_repair``, ``normalization``, ``moments_radius``, ``strength``, ``ecc_symbols``,
            ``alphabet``); the card's ``message`` and ``inference`` sections are the defaults.

    Raises:
        ModelLoadError: unknown name (the message lists the available cards), missing, corrupt or
            foreign file, sha256 mismatch. MeshWMError: an unknown or invalid setting.
    """
    card = load_card(name_or_path)
    card_settings = {k: v for k, v in card.message.items() if k in ("ecc_symbols", "alphabet")}
    card_settings.update({k: v for k, v in card.inference.items() if k in Settings.FLAT})
    unknown = sorted(set(overrides) - set(Settings.FLAT))
    if unknown:
        raise MeshWMError(f"load: unknown setting(s) {', '.join(unknown)}; known: {', '.join(sorted(Settings.FLAT))}")
    settings = Settings.from_flat(**card_settings)
    return MeshWatermarker(lambda: card.build(device), card.num_bits, settings, name=card.name, device=device,
                           **overrides)
