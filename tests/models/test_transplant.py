import importlib.util
import sys
from pathlib import Path

import torch

from lit_meshwm.cards.hub import load_card

ROOT = Path(__file__).resolve().parents[2]


def test_transplant_keeps_the_cards_weights_except_where_the_input_changed(tmp_path, monkeypatch):
    spec = importlib.util.spec_from_file_location("transplant_inputs", ROOT / "scripts/transplant_inputs.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    out = tmp_path / "bands.yaml"
    argv = ["transplant_inputs.py", "--ckpt_path", "meshwm_general_64_fold", "--out", str(out)]
    monkeypatch.setattr(sys, "argv", argv)
    assert script.main() == 0
    old, new = load_card("meshwm_general_64_fold").state_dict(), load_card(out).state_dict()
    emb, ext = load_card(out).build()
    assert emb.input_features == ext.input_features == "laplacian+bands"
    for key, value in old.items():
        if key.endswith(tuple(f"blocks.0.{n}" for n in script.FIRST)):  # the Laplacian columns move to the front
            assert new[key].shape == (value.size(0), 15) and torch.equal(new[key][:, :3], value[:, 3:6])
        elif key.startswith("embedder.aggregation.0.") and key.endswith(script.FIRST):  # xyz out, the input in
            assert torch.equal(new[key][:, 15:], value[:, 3:])
        else:
            assert torch.equal(new[key], value), key
