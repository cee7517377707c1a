"""Model cards: where a ready-to-use watermarking model comes from (audioseal's ``loader.py``).

A card is ``lit_meshwm/cards/<name>.yaml`` next to a small weights file ``lit_meshwm/cards/<name>.pt``;
both ship inside the package (nothing downloads at run time) and are found relative to this file,
never the working directory. A card holds::

    name: meshwm_general_64
    checkpoint: meshwm_general_64.pt        # file name, next to the card
    sha256: 3f5a...                         # of the weights file, checked on every load
    num_bits: 64
    model:
      embedder: {class_path: lit_meshwm.models.MeshEmbedder, init_args: {...}}
      extractor: {class_path: lit_meshwm.models.MeshExtractor, init_args: {...}}
      share_features: false
    message: {ecc_symbols: 4}               # MessageCodec settings (optional)
    inference: {proxy_threshold: 5000, proxy_vertices: 2000}   # optional
    training: {config: ..., data: ..., time: ..., hardware: ...}
    metrics: {...}
    source: {checkpoint: ..., epoch: ..., global_step: ...}

The weights file is ``{"format": "lit_meshwm.weights/v1", "state_dict": {"embedder.<k>": ...,
"extractor.<k>": ...}}`` with float32 tensors, readable with ``torch.load(..., weights_only=True)``:
loading never runs pickled code. :func:`export_card` writes both files from a Lightning checkpoint;
:func:`load_card` reads a card by name or path (or a plain Lightning ``.ckpt``, also read with
``weights_only=True``) and :meth:`ModelCard.build` returns the networks. Every failure is a
:class:`ModelLoadError` with a one-line message that says what to do.
"""
from __future__ import annotations

import hashlib
import importlib
import logging
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Union

from lit_meshwm.errors import MeshWMError
from lit_meshwm.io import atomic_write
from lit_meshwm.io.atomic import default_permissions

logger = logging.getLogger(__name__)

__all__ = [
    "CARDS_DIR",
    "DEFAULT_MODEL",
    "WEIGHTS_FORMAT",
    "ModelCard",
    "ModelLoadError",
    "available_cards",
    "export_card",
    "load_card",
]

# The default card. Until the general model of the training issue ships, this is the model trained on the
# Hand stand-in (its card says so).
DEFAULT_MODEL = "meshwm_general_64"
"""The card :func:`lit_meshwm.load` uses when no name is given."""

CARDS_DIR = Path(__file__).parent  # the shipped cards sit next to this module
WEIGHTS_FORMAT = "lit_meshwm.weights/v1"
CARD_SUFFIXES = (".yaml", ".yml")
CKPT_SUFFIXES = (".ckpt",)
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_PREFIXES = {"embedder": "watermarker.embedder.", "extractor": "watermarker.extractor."}

PathLike = Union[str, os.PathLike]


class ModelLoadError(MeshWMError):
    """A model that cannot be loaded: unknown name, missing, corrupt or foreign file, sha256 mismatch."""


@dataclass
class ModelCard:
    """A parsed model card (or a Lightning checkpoint read as one).

    Attributes:
        name: Card name (the file stem for a checkpoint).
        num_bits: Payload length ``L`` of the networks.
        model: ``{"embedder": {class_path, init_args}, "extractor": {...}, "share_features": bool}``.
        checkpoint: Weights file (``.pt``), or the ``.ckpt`` itself.
        sha256: Expected hex digest of ``checkpoint`` (``None`` for a plain ``.ckpt``: nothing to verify).
        message: :class:`~lit_meshwm.watermark.codec.MessageCodec` settings (e.g. ``{"ecc_symbols": 4}``).
        inference: :class:`~lit_meshwm.watermark.watermarker.MeshWatermarker` settings (``proxy_threshold``, ...).
        training: How the model was trained (config, data, time, hardware), free-form.
        metrics: Measured metrics, free-form.
        source: Where the weights came from (original checkpoint, epoch, step).
        path: The card file (``None`` for a ``.ckpt``).
    """

    name: str
    num_bits: int
    model: dict
    checkpoint: Path
    sha256: Optional[str] = None
    message: dict = field(default_factory=dict)
    inference: dict = field(default_factory=dict)
    training: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)
    path: Optional[Path] = None
    _state_dict: Optional[dict] = field(default=None, repr=False)

    def state_dict(self) -> dict:
        """The ``{"embedder.<k>": tensor, "extractor.<k>": tensor}`` weights, loaded with ``weights_only=True``."""
        if self._state_dict is None:
            self._state_dict = _read_weights(self.checkpoint)
        return self._state_dict

    def build(self, device: Any = "cpu"):
        """Instantiate the embedder and extractor from ``model`` and load the weights (eval mode).

        Returns:
            ``(embedder, extractor)``; with ``share_features`` the extractor uses the embedder's ``F``.

        Raises:
            ModelLoadError: a class outside ``lit_meshwm``, bad init args, or weights that do not fit.
        """
        sd = self.state_dict()
        nets = {}
        for part in ("embedder", "extractor"):
            spec = self.model.get(part)
            nets[part] = _instantiate(spec, f"{self._where()}: model.{part}")
            sub = {k[len(part) + 1:]: v for k, v in sd.items() if k.startswith(part + ".")}
            result = nets[part].load_state_dict(sub, strict=False)
            if result.missing_keys or result.unexpected_keys:
                missing = ", ".join(result.missing_keys[:3]) or "-"
                unexpected = ", ".join(result.unexpected_keys[:3]) or "-"
                raise ModelLoadError(
                    f"{self.checkpoint}: weights do not fit the card's {part} (missing: {missing}; "
                    f"unexpected: {unexpected}); re-export the card with lit_meshwm.cards.hub.export_card"
                )
        embedder, extractor = nets["embedder"], nets["extractor"]
        if getattr(embedder, "num_bits", None) != getattr(extractor, "num_bits", None):
            raise ModelLoadError(f"{self._where()}: embedder and extractor disagree on num_bits")
        if int(embedder.num_bits) != int(self.num_bits):
            raise ModelLoadError(
                f"{self._where()}: card says num_bits={self.num_bits} but the embedder has {embedder.num_bits}"
            )
        if self.model.get("share_features"):
            extractor.features = embedder.features
        return embedder.to(device).eval(), extractor.to(device).eval()

    def _where(self) -> str:
        return str(self.path or self.checkpoint)


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------


def sha256_file(path: PathLike, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(chunk), b""):
            h.update(block)
    return h.hexdigest()


def _torch_load(path: Path) -> Any:
    """``torch.load(weights_only=True)`` with every failure turned into a one-line ModelLoadError."""
    import pickle
    import zipfile

    import torch

    if not path.is_file():
        raise ModelLoadError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ModelLoadError(f"{path}: empty file (a corrupt or unfinished download or export)")
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic != b"PK\x03\x04":  # torch.save writes zip archives since torch 1.6
        raise ModelLoadError(f"{path}: not a PyTorch file (expected a torch.save zip archive)")
    if not zipfile.is_zipfile(path):
        raise ModelLoadError(f"{path}: corrupt or truncated PyTorch file (broken zip archive)")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise ModelLoadError(
            f"{path}: refuses to load with weights_only=True (it holds pickled objects, not just "
            f"weights): not a lit_meshwm model; export one with lit_meshwm.cards.hub.export_card"
        ) from None
    except Exception as exc:  # zip / EOF / runtime errors of a truncated or foreign file
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelLoadError(
            f"{path}: corrupt or truncated PyTorch file ({type(exc).__name__}: {first[:100]})") from None


def _read_weights(path: Path) -> dict:
    """The state dict of a weights file written by :func:`export_card`, or of a Lightning ``.ckpt``."""
    import torch

    obj = _torch_load(path)
    if isinstance(obj, Mapping) and obj.get("format") == WEIGHTS_FORMAT and isinstance(obj.get("state_dict"), Mapping):
        sd = dict(obj["state_dict"])
    elif isinstance(obj, Mapping) and isinstance(obj.get("state_dict"), Mapping):
        sd = _split_lightning_state_dict(obj["state_dict"], path)
    else:
        raise ModelLoadError(f"{path}: not a lit_meshwm weights file (no 'state_dict' inside)")
    if not sd or not all(isinstance(v, torch.Tensor) for v in sd.values()):
        raise ModelLoadError(f"{path}: not a lit_meshwm weights file (state_dict holds no tensors)")
    return sd


def _split_lightning_state_dict(sd: Mapping, path: Path) -> dict:
    """``watermarker.embedder.*`` / ``watermarker.extractor.*`` -> ``embedder.*`` / ``extractor.*``."""
    out = {}
    for part, prefix in _PREFIXES.items():
        for k, v in sd.items():
            if k.startswith(prefix):
                out[f"{part}.{k[len(prefix):]}"] = v
    if not any(k.startswith("embedder.") for k in out) or not any(k.startswith("extractor.") for k in out):
        raise ModelLoadError(
            f"{path}: not a lit_meshwm checkpoint (no watermarker.embedder / watermarker.extractor weights)"
        )
    return out


def _instantiate(spec: Any, where: str):
    """Build ``{class_path, init_args}``; only classes inside ``lit_meshwm`` (a card is data, not code)."""
    import torch

    if not isinstance(spec, Mapping) or not isinstance(spec.get("class_path"), str):
        raise ModelLoadError(f"{where}: expected a mapping with class_path and init_args")
    class_path = spec["class_path"]
    init_args = dict(spec.get("init_args") or {})
    if not class_path.startswith("lit_meshwm.") or "." not in class_path:
        raise ModelLoadError(f"{where}: class_path {class_path!r} is outside lit_meshwm (refused)")
    module_name, _, cls_name = class_path.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module_name), cls_name)
    except (ImportError, AttributeError):
        raise ModelLoadError(
            f"{where}: unknown class {class_path!r} (card made by another lit_meshwm version?)") from None
    if not (isinstance(cls, type) and issubclass(cls, torch.nn.Module)):
        raise ModelLoadError(f"{where}: {class_path!r} is not a torch.nn.Module")
    try:
        return cls(**init_args)
    except TypeError as exc:
        raise ModelLoadError(f"{where}: bad init_args for {class_path} ({exc})") from None


def _model_spec(hparams: Mapping, path: Path) -> dict:
    """``model:`` section from a checkpoint's ``hyper_parameters`` (written by LightningCLI)."""
    spec: dict[str, Any] = {}
    for part in ("embedder", "extractor"):
        value = hparams.get(part)
        if not isinstance(value, Mapping) or "class_path" not in value:
            raise ModelLoadError(
                f"{path}: checkpoint has no {part} config in hyper_parameters (train it with "
                f"`python -m lit_meshwm fit --config ...`, whose checkpoints record the model config)"
            )
        spec[part] = {"class_path": str(value["class_path"]), "init_args": _plain(value.get("init_args") or {})}
    spec["share_features"] = bool(hparams.get("share_features", False))
    return spec


def _plain(obj: Any) -> Any:
    """YAML-safe copy: mappings -> dict, sequences -> list, scalars unchanged."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return str(obj)


def _num_bits(spec: dict, path: Path) -> int:
    try:
        return int(spec["embedder"]["init_args"].get("num_bits", 64))
    except (KeyError, TypeError, ValueError):
        raise ModelLoadError(f"{path}: cannot tell num_bits from the model config") from None


def _card_from_checkpoint(path: Path) -> ModelCard:
    """A Lightning ``.ckpt`` read as a card (weights_only=True; config from ``hyper_parameters``)."""
    obj = _torch_load(path)
    if not isinstance(obj, Mapping) or not isinstance(obj.get("state_dict"), Mapping):
        raise ModelLoadError(f"{path}: not a Lightning checkpoint (no 'state_dict')")
    hparams = obj.get("hyper_parameters")
    if not isinstance(hparams, Mapping):
        raise ModelLoadError(f"{path}: checkpoint has no hyper_parameters (model config unknown)")
    spec = _model_spec(hparams, path)
    sd = _split_lightning_state_dict(obj["state_dict"], path)
    source = {"checkpoint": str(path), "epoch": obj.get("epoch"), "global_step": obj.get("global_step"),
              "lightning_version": obj.get("pytorch-lightning_version")}
    return ModelCard(name=path.stem, num_bits=_num_bits(spec, path), model=spec, checkpoint=path,
                     source=_plain(source), _state_dict=sd)


# --------------------------------------------------------------------------------------------
# Public functions
# --------------------------------------------------------------------------------------------


def available_cards(cards_dir: Optional[PathLike] = None) -> list[str]:
    """Names of the cards shipped in ``cards_dir`` (default: the package's ``cards/``), sorted."""
    folder = Path(cards_dir) if cards_dir is not None else CARDS_DIR
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.iterdir() if p.suffix in CARD_SUFFIXES and p.is_file())


def _unknown_name(name: str) -> ModelLoadError:
    names = available_cards()
    hint = "pass a card .yaml or a Lightning .ckpt path"
    if not names:
        what = "the default model" if name == DEFAULT_MODEL else "model"
        return ModelLoadError(
            f"{what} {name!r} is not installed (no model cards in {CARDS_DIR} yet): {hint}"
        )
    return ModelLoadError(f"unknown model {name!r} (available: {', '.join(names)}; or {hint})")


def _read_card_file(path: Path) -> ModelCard:
    import yaml

    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelLoadError(f"{path}: not a readable model card ({first[:120]})") from None
    if not isinstance(raw, Mapping):
        raise ModelLoadError(f"{path}: not a model card (expected a YAML mapping)")
    missing = [k for k in ("name", "checkpoint", "sha256", "model") if k not in raw]
    if missing:
        raise ModelLoadError(f"{path}: model card lacks {', '.join(missing)}")
    checkpoint = Path(str(raw["checkpoint"]))
    if checkpoint.is_absolute() or ".." in checkpoint.parts or "://" in str(raw["checkpoint"]):
        raise ModelLoadError(f"{path}: checkpoint must be a file name next to the card, got {raw['checkpoint']!r}")
    spec = raw["model"]
    if not isinstance(spec, Mapping):
        raise ModelLoadError(f"{path}: model must be a mapping with embedder and extractor")
    num_bits = raw.get("num_bits", None)
    try:
        num_bits = int(num_bits) if num_bits is not None else _num_bits(dict(spec), path)
    except (TypeError, ValueError):
        raise ModelLoadError(f"{path}: num_bits must be an integer, got {raw.get('num_bits')!r}") from None
    return ModelCard(
        name=str(raw["name"]),
        num_bits=num_bits,
        model=dict(spec),
        checkpoint=path.parent / checkpoint,
        sha256=str(raw["sha256"]).lower(),
        message=dict(raw.get("message") or {}),
        inference=dict(raw.get("inference") or {}),
        training=dict(raw.get("training") or {}),
        metrics=dict(raw.get("metrics") or {}),
        source=dict(raw.get("source") or {}),
        path=path,
    )


def load_card(name_or_path: Optional[PathLike] = None, verify: bool = True) -> ModelCard:
    """Resolve a model card.

    Args:
        name_or_path: A card name shipped in ``lit_meshwm/cards/`` (default :data:`DEFAULT_MODEL`),
            a card ``.yaml`` path, a weights ``.pt`` path with its card next to it, or a Lightning
            ``.ckpt`` written by ``python -m lit_meshwm fit``.
        verify: Check the weights file against the card's sha256 (always on for users; the check
            reads the file once).

    Returns:
        A :class:`ModelCard`; call :meth:`ModelCard.build` for the networks.

    Raises:
        ModelLoadError: unknown name (the message lists the available cards), missing, empty,
            corrupt or foreign file (everything is read with ``weights_only=True``), sha256 mismatch.
    """
    target = DEFAULT_MODEL if name_or_path is None else name_or_path
    text = os.fspath(target)
    path = Path(text).expanduser()
    looks_like_path = isinstance(target, os.PathLike) or os.sep in text or path.suffix.lower() in (
        CARD_SUFFIXES + CKPT_SUFFIXES + (".pt", ".pth"))
    if not looks_like_path and not path.exists():
        if not _NAME_RE.match(text):
            raise ModelLoadError(f"{text!r} is neither a model name nor an existing file")
        card_path = next((CARDS_DIR / f"{text}{s}" for s in CARD_SUFFIXES
                          if (CARDS_DIR / f"{text}{s}").is_file()), None)
        if card_path is None:
            raise _unknown_name(text)
        path = card_path
    if not path.exists():
        raise ModelLoadError(f"{path}: no such file (pass a card name, a card .yaml or a Lightning .ckpt)")
    if path.is_dir():
        raise ModelLoadError(f"{path}: is a directory (pass a card .yaml or a Lightning .ckpt)")
    suffix = path.suffix.lower()
    if suffix in (".pt", ".pth"):
        sibling = next((path.with_suffix(s) for s in CARD_SUFFIXES if path.with_suffix(s).is_file()), None)
        if sibling is None:
            raise ModelLoadError(f"{path}: a weights file needs its card ({path.with_suffix('.yaml').name}) next to it")
        path, suffix = sibling, sibling.suffix.lower()
    if suffix not in CARD_SUFFIXES:  # .ckpt or anything else: try it as a Lightning checkpoint
        card = _card_from_checkpoint(path)
        logger.info("loaded Lightning checkpoint %s (%d bits, no card: nothing to verify)", path, card.num_bits)
        return card
    card = _read_card_file(path)
    if not card.checkpoint.is_file():
        raise ModelLoadError(f"{path}: its weights file {card.checkpoint} is missing (reinstall or re-export)")
    if verify:
        digest = sha256_file(card.checkpoint)
        assert card.sha256 is not None  # a card file always names it
        if digest != card.sha256:
            raise ModelLoadError(
                f"{card.checkpoint}: sha256 mismatch (card says {card.sha256[:12]}..., file is "
                f"{digest[:12]}...): the weights are corrupt or were replaced; re-export with export_card"
            )
    return card


def export_card(
    ckpt_path: PathLike,
    name: str,
    out_dir: PathLike,
    metrics: Optional[Mapping] = None,
    training: Optional[Mapping] = None,
    message: Optional[Mapping] = None,
    inference: Optional[Mapping] = None,
    description: Optional[str] = None,
) -> Path:
    """Turn a Lightning checkpoint into a shippable card: ``<out_dir>/<name>.pt`` + ``<name>.yaml``.

    The weights file holds only the embedder and extractor (float32; no optimiser state, no
    pickled objects), so it loads with ``torch.load(..., weights_only=True)``; the card records
    its sha256, the architecture (from the checkpoint's ``hyper_parameters``), ``num_bits`` and
    the given ``training`` / ``metrics`` sections.

    Args:
        ckpt_path: A checkpoint written by ``python -m lit_meshwm fit`` (read with ``weights_only=True``).
        name: Card name, e.g. ``"meshwm_general_64"`` (letters, digits, ``_ . -``).
        out_dir: Where to write (``lit_meshwm/cards`` to ship it in the package).
        metrics: Measured metrics to record (e.g. the evaluation's bit accuracies).
        training: How it was trained (config, data, time, hardware).
        message: MessageCodec settings to record (default: none, i.e. the codec defaults for ``num_bits``).
        inference: MeshWatermarker settings (``proxy_threshold``, ``proxy_vertices``).
        description: One line for humans.

    Returns:
        The card path. Both files are written atomically (temporary file, then rename).
    """
    import torch
    import yaml

    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ModelLoadError(f"export_card: bad card name {name!r} (letters, digits, '_', '.', '-')")
    ckpt_path = Path(ckpt_path)
    src = _card_from_checkpoint(ckpt_path)
    sd = {k: (v.detach().float() if v.is_floating_point() else v.detach()).contiguous().clone()
          for k, v in src.state_dict().items()}
    out_dir = Path(out_dir)
    weights_path = out_dir / f"{name}.pt"
    card_path = out_dir / f"{name}.yaml"
    atomic_write(weights_path, lambda tmp: torch.save({"format": WEIGHTS_FORMAT, "state_dict": sd}, tmp))
    card = {
        "name": name,
        "description": description or f"lit_meshwm watermarking model ({src.num_bits} bits)",
        "checkpoint": weights_path.name,
        "sha256": sha256_file(weights_path),
        "num_bits": src.num_bits,
        "model": src.model,
        "message": _plain(dict(message or {})),
        "inference": _plain(dict(inference or {})),
        "training": _plain(dict(training or {})),
        "metrics": _plain(dict(metrics or {})),
        "source": {**src.source, "checkpoint": ckpt_path.name},
    }
    text = yaml.safe_dump(card, sort_keys=False, default_flow_style=False)
    atomic_write(card_path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    for written in (weights_path, card_path):  # mkstemp creates 0600 files; cards are package data
        default_permissions(written)
    size = weights_path.stat().st_size
    logger.info("exported %s -> %s (%.1f kB weights, sha256 %s)", ckpt_path, card_path, size / 1e3, card["sha256"][:12])
    return card_path
