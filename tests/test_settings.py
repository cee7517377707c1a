"""Settings: one dataclass per stage, their defaults written in every shipped card."""
import dataclasses

import pytest

import lit_meshwm
from lit_meshwm.cards.hub import available_cards, load_card
from lit_meshwm.errors import MeshWMError
from lit_meshwm.watermark.settings import RefineConfig, Settings

CODEC = {"ecc_symbols", "alphabet"}


@pytest.mark.parametrize("name", available_cards())
def test_every_shipped_card_states_every_setting(name):
    card = load_card(name)
    assert set(card.inference) == set(Settings.FLAT) - CODEC  # nothing left to a hidden default
    assert set(card.message) == CODEC
    wm = lit_meshwm.load(name)
    flat = wm.settings.flat()
    for key, value in card.inference.items():
        got = flat[key]
        if key == "budget":
            got = got.name
        elif key == "refine":
            got = dataclasses.asdict(got)
        assert got == value, key


def test_overrides_replace_one_field_of_one_stage():
    base = Settings()
    s = Settings.from_flat(base, proxy_vertices=600, proxy_threshold=1000, refine={"steps": 7}, budget="robust")
    assert (s.proxy.vertices, s.proxy.threshold, s.network.refine, s.budget.name) == (600, 1000, RefineConfig(7),
                                                                                      "robust")
    assert s.frame == base.frame and s.spectral == base.spectral and s.network.refine_retries == 2
    assert Settings.from_flat(s, spectral_step=0).spectral.step == 0 and s.spectral.step == 1.0  # frozen: a copy


@pytest.mark.parametrize("bad, match", [
    ({"proxy_vertices": 3}, "proxy_vertices"), ({"refine": -1}, "refine"), ({"refine_retries": 1.5}, "refine_retries"),
    ({"normalization": "pca"}, "normalization"), ({"spectral_step": -1}, "spectral_step"),
    ({"budget": "loud"}, "budget"), ({"curvature_repair": True}, "curvature_repair"), ({"speed": 2}, "unknown"),
])
def test_a_bad_setting_is_one_line_before_any_work(bad, match):
    with pytest.raises(MeshWMError, match=match):
        Settings.from_flat(**bad)
    with pytest.raises(MeshWMError, match=match):
        lit_meshwm.load(**bad)


def test_the_paper_protocol_is_the_networks_alone_on_the_mesh_as_given():
    s = Settings.paper_protocol(RefineConfig(steps=12))
    assert s.budget.name == "robust" and s.frame.normalization == "none" and not s.lattice
    assert s.spectral.step == 0 and not s.network.attack_views and not s.network.rotation_search
    assert s.network.refine_retries == 0 and s.network.refine.steps == 12
    assert Settings.paper_protocol().network.refine.steps == 0
