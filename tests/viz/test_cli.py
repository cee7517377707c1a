"""``python -m lit_meshwm viz ...``: files in, PNG/PLY/JSON out, one-line errors with exit code 2."""
from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from lit_meshwm.cli import main as meshwm_main
from lit_meshwm.cli.viz import main


@pytest.fixture
def files(tmp_path):
    m = trimesh.creation.icosphere(2)
    verts = np.asarray(m.vertices)
    wm = verts + 0.01 * (1 + verts[:, 0])[:, None] * verts
    paths = {}
    for name, v, f in [("orig", verts, m.faces), ("wm", wm, m.faces), ("atk", wm * 1.02, m.faces),
                       ("other", *(lambda s: (s.vertices, s.faces))(trimesh.creation.icosphere(1)))]:
        paths[name] = tmp_path / f"{name}.obj"
        trimesh.Trimesh(v, f, process=False).export(paths[name])
    return paths


def _one_error_line(capsys):
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip() and not ln.startswith("[")]
    assert len(err) == 1, err
    return err[0]


def test_displacement_writes_png_and_ply_and_says_which_renderer(files, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "matplotlib")
    code = main(["displacement", str(files["orig"]), str(files["wm"]), "--out", str(tmp_path / "fig.png"),
                 "--ply", str(tmp_path / "fig.ply"), "--attacked", str(files["atk"]), "--size", "200x150"])
    out = capsys.readouterr().out
    assert code == 0
    assert (tmp_path / "fig.png").stat().st_size > 5_000 and (tmp_path / "fig.ply").is_file()
    assert "renderer: matplotlib" in out and "max 0.02" in out
    ply = trimesh.load(tmp_path / "fig.ply", process=False)
    assert len(ply.vertices) == 162 and ply.visual.kind == "vertex"


def test_displacement_with_the_vulkan_driver_hidden_still_makes_a_picture(files, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("LIT_MESHWM_RENDERER", raising=False)
    monkeypatch.setenv("VK_ICD_FILENAMES", "/nonexistent/icd.json")
    monkeypatch.setenv("VK_DRIVER_FILES", "/nonexistent/icd.json")
    code = main(["displacement", str(files["orig"]), str(files["wm"]), "--out", str(tmp_path / "fig.png"),
                 "--size", "160x120", "--no-watermarked"])
    out = capsys.readouterr().out
    assert code == 0 and (tmp_path / "fig.png").is_file()
    assert "after offscreen failed" in out
    assert "renderer: legacy" in out or "renderer: matplotlib" in out


def test_spectrum_writes_the_plot_and_json(files, tmp_path, capsys):
    code = main(["spectrum", str(files["orig"]), "--watermarked", str(files["wm"]), "--out",
                 str(tmp_path / "spec.png"), "--k", "20", "--json", str(tmp_path / "spec.json")])
    assert code == 0 and (tmp_path / "spec.png").is_file()
    data = json.loads((tmp_path / "spec.json").read_text())
    assert data["k"] == 20 and len(data["original"]) == 20 and len(data["residual"]) == 20
    assert "residual power in the lowest 10%" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, match",
    [
        (["displacement", "{orig}", "{other}", "--out", "{tmp}/x.png"], "has 42 vertices but"),
        (["displacement", "{tmp}/missing.obj", "{wm}"], "missing.obj: no such file"),
        (["displacement", "{orig}", "{wm}", "--out", "{tmp}/x.jpg"], "must end in .png"),
        (["displacement", "{orig}", "{wm}", "--size", "big"], "expected WIDTHxHEIGHT"),
        (["displacement", "{orig}", "{wm}", "--cmap", "nope", "--out", "{tmp}/x.png"], "not a matplotlib colormap"),
        (["displacement", "{orig}"], "required: watermarked"),
        (["spectrum", "{other}", "--out", "{tmp}/s.png", "--k", "100"], "fewer than k=100"),
        (["spectrum", "{orig}", "{other}", "-w", "{wm}", "--out", "{tmp}/s.png"], "1 files for 2 originals"),
        (["spectrum", "{orig}", "--out", "{tmp}/s.png", "--k", "0"], "must be >= 1"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, match, files, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "matplotlib")
    argv = [a.format(tmp=tmp_path, **files) for a in argv]
    assert main(argv) == 2
    assert match in _one_error_line(capsys)


def test_help_explains_both_commands(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "displacement" in text and "spectrum" in text and "LIT_MESHWM_RENDERER" in text
    assert main(["displacement", "--help"]) == 0
    text = capsys.readouterr().out
    assert "--attacked" in text and "--ply" in text and "--show" in text and "units" in text


def test_the_top_level_cli_dispatches_viz(files, tmp_path, monkeypatch):
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "matplotlib")
    assert meshwm_main(["viz", "spectrum", str(files["orig"]), "--out", str(tmp_path / "s.png"), "--k", "8"]) == 0
    assert (tmp_path / "s.png").is_file()


def test_show_without_a_display_still_writes_the_png(files, tmp_path, monkeypatch):
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "matplotlib")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code = main(["displacement", str(files["orig"]), str(files["wm"]), "--out", str(tmp_path / "f.png"),
                 "--size", "120x90", "--show"])
    assert code == 0 and (tmp_path / "f.png").is_file()
