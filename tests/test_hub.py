"""Model cards: export from a Lightning checkpoint, sha256-verified loading, one actionable error type."""
from pathlib import Path

import pytest
import torch
import yaml

from lit_meshwm.cards import hub
from lit_meshwm.cards.hub import DEFAULT_MODEL, ModelLoadError, export_card, load_card
from lit_meshwm.training.config import lightning_main

ROOT = Path(__file__).resolve().parents[1]
DEBUG = str(ROOT / "conf/debug.yaml")


def fit_tiny_checkpoint(tmp: Path, num_bits: int = 64) -> str:
    """A few optimizer steps of conf/debug.yaml (seconds): a real checkpoint written by the CLI.

    ``offset_scale=0.01`` keeps the untrained displacements at watermark size (~1 % of the mesh).
    """
    cli = lightning_main([
        "fit", "--config", DEBUG, "--trainer.logger=false", "--trainer.max_epochs=1",
        "--trainer.limit_train_batches=2", "--trainer.limit_val_batches=1", "--trainer.enable_progress_bar=false",
        "--trainer.enable_model_summary=false", f"--trainer.default_root_dir={tmp}",
        f"--model.init_args.embedder.init_args.num_bits={num_bits}",
        f"--model.init_args.extractor.init_args.num_bits={num_bits}",
        "--model.init_args.embedder.init_args.offset_scale=0.01",
    ])
    return cli.trainer.checkpoint_callback.best_model_path


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    return fit_tiny_checkpoint(tmp_path_factory.mktemp("fit"))


@pytest.fixture
def card(ckpt, tmp_path):
    return export_card(ckpt, "tiny", tmp_path / "cards", metrics={"bit_acc": 0.5},
                       training={"config": "conf/debug.yaml", "time": "seconds"})


@pytest.fixture
def no_cards(tmp_path, monkeypatch):
    empty = tmp_path / "empty_cards"
    empty.mkdir()
    monkeypatch.setattr(hub, "CARDS_DIR", empty)
    return empty


def test_default_model_name_is_a_shipped_64_bit_card():
    assert DEFAULT_MODEL in hub.available_cards()
    assert load_card().num_bits == 64
    assert hub.CARDS_DIR == Path(hub.__file__).parent


def test_export_card_writes_small_float32_weights_and_a_card_with_their_sha256(card, ckpt):
    meta = yaml.safe_load(card.read_text())
    weights = card.parent / meta["checkpoint"]
    assert meta["name"] == "tiny" and meta["num_bits"] == 64 and weights.name == "tiny.pt"
    assert meta["sha256"] == hub.sha256_file(weights)
    assert meta["model"]["embedder"]["class_path"] == "lit_meshwm.models.MeshEmbedder"
    assert meta["model"]["extractor"]["init_args"]["num_bits"] == 64
    assert meta["metrics"] == {"bit_acc": 0.5} and meta["training"]["config"] == "conf/debug.yaml"
    obj = torch.load(weights, weights_only=True)  # no pickled code
    assert obj["format"] == hub.WEIGHTS_FORMAT
    sd = obj["state_dict"]
    assert sd and all(k.split(".")[0] in ("embedder", "extractor") for k in sd)
    assert all(v.dtype == torch.float32 for v in sd.values() if v.is_floating_point())
    assert weights.stat().st_size < Path(ckpt).stat().st_size  # no optimizer state
    assert card.stat().st_mode & 0o044  # readable by others, like any package data


def test_loaded_card_rebuilds_the_checkpoint_networks(card, ckpt):
    embedder, extractor = load_card(card).build()
    full = torch.load(ckpt, weights_only=True)["state_dict"]
    for name, value in embedder.state_dict().items():
        assert torch.equal(value, full[f"watermarker.embedder.{name}"].to(value.dtype))
    for name, value in extractor.state_dict().items():
        assert torch.equal(value, full[f"watermarker.extractor.{name}"].to(value.dtype))
    assert not embedder.training and not extractor.training


def test_a_plain_lightning_checkpoint_loads_as_a_card(ckpt):
    c = load_card(ckpt)
    assert c.num_bits == 64 and c.sha256 is None and c.path is None
    embedder, extractor = c.build()
    assert embedder.num_bits == extractor.num_bits == 64


def test_weights_path_with_its_card_next_to_it_loads(card):
    assert load_card(card.with_suffix(".pt")).name == "tiny"


def test_card_names_resolve_in_the_package_folder_not_the_working_directory(card, tmp_path, monkeypatch):
    monkeypatch.setattr(hub, "CARDS_DIR", card.parent)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert load_card("tiny").path == card
    assert hub.available_cards() == ["tiny"]


def test_missing_default_model_says_how_to_get_one(no_cards):
    with pytest.raises(ModelLoadError, match=f"default model '{DEFAULT_MODEL}' is not installed") as info:
        load_card()
    assert ".ckpt" in str(info.value) and "\n" not in str(info.value)


def test_unknown_name_lists_the_available_cards(card, monkeypatch):
    monkeypatch.setattr(hub, "CARDS_DIR", card.parent)
    with pytest.raises(ModelLoadError, match=r"unknown model 'nope' \(available: tiny"):
        load_card("nope")


def test_missing_file_is_reported(tmp_path):
    with pytest.raises(ModelLoadError, match="no such file"):
        load_card(tmp_path / "missing.ckpt")


def test_sha256_mismatch_is_refused(card):
    weights = card.with_suffix(".pt")
    data = bytearray(weights.read_bytes())
    data[-30] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(ModelLoadError, match="sha256 mismatch"):
        load_card(card)


def test_card_whose_weights_file_is_gone_is_reported(card):
    card.with_suffix(".pt").unlink()
    with pytest.raises(ModelLoadError, match="weights file .* is missing"):
        load_card(card)


@pytest.mark.parametrize("content, problem", [
    (b"", "empty file"),
    (b"not a torch file at all", "not a PyTorch file"),
    (None, "corrupt or truncated"),
])
def test_empty_foreign_or_truncated_checkpoints_are_refused(ckpt, tmp_path, content, problem):
    bad = tmp_path / "bad.ckpt"
    bad.write_bytes(Path(ckpt).read_bytes()[:4096] if content is None else content)
    with pytest.raises(ModelLoadError, match=problem):
        load_card(bad)


def test_pickled_objects_are_not_loaded(tmp_path):
    foreign = tmp_path / "foreign.ckpt"
    torch.save({"state_dict": {}, "model": torch.nn.Linear(2, 2)}, foreign)
    with pytest.raises(ModelLoadError, match="weights_only=True"):
        load_card(foreign)


def test_a_torch_file_without_watermarker_weights_is_foreign(tmp_path):
    other = tmp_path / "other.ckpt"
    torch.save({"state_dict": {"encoder.weight": torch.zeros(2)}, "hyper_parameters": {}}, other)
    with pytest.raises(ModelLoadError, match="no embedder config|not a lit_meshwm checkpoint"):
        load_card(other)


def _edit_card(card: Path, edit) -> None:
    meta = yaml.safe_load(card.read_text())
    edit(meta)
    card.write_text(yaml.safe_dump(meta, sort_keys=False))


def test_a_card_naming_a_class_outside_the_package_is_refused(card):
    _edit_card(card, lambda m: m["model"]["embedder"].update(class_path="os.system"))
    with pytest.raises(ModelLoadError, match="outside lit_meshwm"):
        load_card(card).build()


def test_weights_that_do_not_fit_the_card_architecture_are_refused(card):
    _edit_card(card, lambda m: m["model"]["embedder"]["init_args"].update(num_blocks=3))
    with pytest.raises(ModelLoadError, match="weights do not fit the card's embedder"):
        load_card(card).build()


def test_export_card_rejects_bad_names(ckpt, tmp_path):
    with pytest.raises(ModelLoadError, match="bad card name"):
        export_card(ckpt, "../escape", tmp_path)


def test_init_from_starts_a_system_from_a_card_or_checkpoint_and_refuses_other_architectures(card, ckpt):
    import torch

    from lit_meshwm.errors import MeshWMError
    from lit_meshwm.models import MeshEmbedder, MeshExtractor
    from lit_meshwm.training.system import LitMeshWatermark

    emb, ext = load_card(card).build()
    cfg = load_card(card).model
    for source in (str(card), ckpt):
        system = LitMeshWatermark(MeshEmbedder(**cfg["embedder"]["init_args"]),
                                  MeshExtractor(**cfg["extractor"]["init_args"]), init_from=source)
        for a, b in zip(system.embedder.state_dict().values(), emb.state_dict().values()):
            assert torch.equal(a, b)
        for a, b in zip(system.extractor.state_dict().values(), ext.state_dict().values()):
            assert torch.equal(a, b)
    with pytest.raises(MeshWMError, match="different architecture"):
        LitMeshWatermark(MeshEmbedder(num_bits=64, hidden_channels=16, num_blocks=1, num_agg_blocks=1),
                         MeshExtractor(num_bits=64, hidden_channels=16, num_blocks=1), init_from=str(card))


def test_init_from_a_card_without_the_band_filter_starts_it_fresh_and_reads_as_the_card(icosphere):
    import torch

    from lit_meshwm.errors import MeshWMError
    from lit_meshwm.models import MeshEmbedder, MeshExtractor
    from lit_meshwm.training.system import LitMeshWatermark

    card = load_card("meshwm_general_64")
    _, ext = card.build()
    args = {**card.model["extractor"]["init_args"], "correlate": "laplacian+band"}
    system = LitMeshWatermark(MeshEmbedder(**card.model["embedder"]["init_args"]), MeshExtractor(**args),
                              init_from="meshwm_general_64").eval()
    assert torch.count_nonzero(system.extractor.band_norm.weight) == 0
    with torch.no_grad():
        torch.testing.assert_close(system.extractor(icosphere.pos, icosphere.edge_index),
                                   ext.eval()(icosphere.pos, icosphere.edge_index))
    with pytest.raises(MeshWMError, match="different architecture"):  # missing blocks are not a fresh filter
        LitMeshWatermark(MeshEmbedder(**card.model["embedder"]["init_args"]),
                         MeshExtractor(**{**args, "num_blocks": 4}), init_from="meshwm_general_64")


@pytest.mark.parametrize("name", hub.available_cards())
def test_every_shipped_card_is_small_verified_and_documented(name):
    card = load_card(name)  # verifies the weights' sha256
    raw = yaml.safe_load((hub.CARDS_DIR / f"{name}.yaml").read_text())
    assert (hub.CARDS_DIR / raw["checkpoint"]).stat().st_size <= 5 * 2**20
    for key in ("command", "data", "time", "hardware", "per_epoch_metrics"):
        assert raw["training"].get(key), f"{name}: training.{key} missing"
    assert (ROOT / raw["training"]["per_epoch_metrics"]).is_file()
    assert 0.5 < raw["metrics"]["bit_acc"]["attack_layers"] <= 1 and raw["metrics"]["mrms"] > 0
    real = raw["metrics"].get("real_meshes")  # issue 23: every card says how it reads real meshes, with the command
    assert isinstance(real, dict), f"{name}: metrics.real_meshes missing"
    runs = [real] + [v for v in real.values() if isinstance(v, dict)]
    runs = [r for r in runs if "command" in r]
    assert runs, f"{name}: metrics.real_meshes has no run"
    for run in runs:
        assert "evaluate --meshes ../shared/meshes" in run["command"] and f"--ckpt_path {name}" in run["command"]
        assert 0 <= run["bit_acc"]["attack_layers"] <= 1 and run["l_cur"] >= 0
    embedder, extractor = card.build()
    assert embedder.num_bits == extractor.num_bits == card.num_bits == 64
