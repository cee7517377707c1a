"""``meshwm embed | extract | detect | attack``: exit codes, one-line errors, no output on bad input."""
import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh
from helpers import irregular_sphere
from test_hub import fit_tiny_checkpoint

from lit_meshwm import cli
from lit_meshwm.cards.hub import export_card
from lit_meshwm.cli.meshwm import attack_main, detect_main, embed_main, extract_main

ROOT = Path(__file__).resolve().parents[1]
MESHES = Path(os.environ.get("MESHWM_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli_model")
    ckpt = fit_tiny_checkpoint(tmp / "fit")
    card = export_card(ckpt, "tiny_cli", tmp / "cards")
    return {"card": str(card), "ckpt": ckpt}


@pytest.fixture
def ball(tmp_path):
    path = tmp_path / "ball.obj"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    return path


def one_line_error(capsys, code: int, expected: str) -> str:
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and expected in err, err
    return err


def test_embed_extract_detect_round_trip_exit_codes(model, ball, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    out = tmp_path / "ball_w.obj"
    assert embed_main([str(ball), str(out), "--message", "ACME-0042", "--key", "k", *robust]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out
    code = extract_main([str(out), "--key", "k", *robust, "--json"])
    res = json.loads(capsys.readouterr().out)
    assert code == (0 if res["ok"] else 1) and len(res["bits"]) == 64 and len(res["confidence"]) == 64
    code = detect_main([str(ball), "--key", "k", "--message", "ACME-0042", *robust, "--json"])
    det = json.loads(capsys.readouterr().out)
    assert code == 1 and not det["detected"] and det["fpr"] == 1e-6  # unmarked
    assert det["poses"] == 53 and det["threshold"] == 54  # 51 of 64 at 1e-6, union bound over the poses
    code = detect_main([str(ball), "--key", "k", "--message", "ACME-0042", *robust, "--json", "--no-search"])
    det = json.loads(capsys.readouterr().out)
    assert code == 1 and det["poses"] == 1 and det["threshold"] == 51
    code = detect_main([str(ball), "--key", "k", *robust])
    text = capsys.readouterr().out
    assert code == 1 and text.startswith("detected: no") and "blind" in text and "1.5e-05" in text


def test_the_spectral_channel_through_the_cli(model, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    src = tmp_path / "lumpy.ply"
    trimesh.Trimesh(*irregular_sphere(), process=False).export(src)
    for step, channel in (("1.0", "spectral"), ("0", "network")):
        out = tmp_path / f"lumpy_w{step}.ply"
        assert embed_main([str(src), str(out), "--message", "ACME-0042", "--key", "k", *robust, "--spectral-step", step,
                           "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["spectral"] is (channel == "spectral")
        noisy = tmp_path / f"noisy{step}.ply"
        assert attack_main([str(out), str(noisy), "--attack", "gaussian_noise", "--strength", "0.03", "-q"]) == 0
        capsys.readouterr()
        code = extract_main([str(noisy), "--key", "k", *robust, "--json"])
        res = json.loads(capsys.readouterr().out)
        assert res["channel"] == channel
        if channel == "spectral":  # the tiny model reads nothing through this noise; the channel does
            assert code == 0 and res["message"] == "ACME-0042"


def test_the_lattice_channel_through_the_cli(model, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    src = tmp_path / "lumpy.obj"
    trimesh.Trimesh(*irregular_sphere(), process=False).export(src)
    for flag, on in (([], True), (["--no-lattice"], False)):
        out = tmp_path / f"lumpy_{on}.obj"
        assert embed_main([str(src), str(out), "--message", "ACME-0042", "--key", "k", *robust, "--json", *flag]) == 0
        assert json.loads(capsys.readouterr().out)["lattice"] is on
        cropped = tmp_path / f"cropped_{on}.ply"  # through an OBJ and a PLY file
        assert attack_main([str(out), str(cropped), "--attack", "crop", "--strength", "0.8", "-q"]) == 0
        capsys.readouterr()
        code = extract_main([str(cropped), "--key", "k", *robust, "--json"])
        res = json.loads(capsys.readouterr().out)
        assert res["channel"] == ("lattice" if on else "network")
        assert (res["coherence"]["lattice"] is not None) is on  # read first ...
        assert (res["coherence"]["spectral"] is None) is on  # ... so no eigensolve when it reads
        if on:  # the tiny model reads nothing of a crop; the lattice does
            assert code == 0 and res["message"] == "ACME-0042"


def test_int_and_bits_messages_and_a_key_file(model, ball, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    keyfile = tmp_path / "key.txt"
    keyfile.write_text("my secret\n")
    assert embed_main([str(ball), str(tmp_path / "a.ply"), "--int", "123456", "--key-file", str(keyfile),
                       *robust, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["message"] == 123456 and info["key"] is True and info["refine_steps"] == 100
    bits = "01" * 32
    assert embed_main([str(ball), str(tmp_path / "b.off"), "--bits", bits, *robust]) == 0
    capsys.readouterr()
    assert extract_main([str(tmp_path / "b.off"), "--raw", *robust]) == 0
    assert len(capsys.readouterr().out.strip()) == 64


def test_refine_steps_are_passed_and_bad_values_refused(model, ball, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    plain, refined = tmp_path / "plain.obj", tmp_path / "refined.obj"
    assert embed_main([str(ball), str(plain), "-m", "HI", *robust, "--refine", "0", "-q"]) == 0
    assert embed_main([str(ball), str(refined), "-m", "HI", *robust, "--refine", "5", "-q"]) == 0
    assert not np.array_equal(trimesh.load(plain, process=False).vertices,
                              trimesh.load(refined, process=False).vertices)
    capsys.readouterr()
    bad = tmp_path / "bad.obj"
    code = embed_main([str(ball), str(bad), "-m", "HI", *robust, "--refine", "-1"])
    one_line_error(capsys, code, "refine")
    assert not bad.exists()


def test_the_subcommands_are_dispatched_by_the_main_cli(model, ball, tmp_path, capsys):
    out = tmp_path / "w.stl"
    assert cli.main(["embed", str(ball), str(out), "-m", "HI", "--model", model["ckpt"], "-q"]) == 0
    assert out.is_file()


@pytest.mark.parametrize("main", [embed_main, extract_main, detect_main, attack_main])
def test_help_texts_explain_with_examples(main, capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "examples:" in out and "meshwm" in out


# ---- bad input: exit 2, one line on stderr, no output file -----------------------------------

TETRA_NAN = "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
POINT_CLOUD = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
               "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n")


def _truncated_ply(tmp_path):
    full = tmp_path / "full.ply"
    trimesh.creation.icosphere(subdivisions=2).export(full, encoding="ascii")
    data = full.read_bytes()
    return data[: int(len(data) * 0.97)]


@pytest.mark.parametrize("name, content, expected", [
    ("empty.obj", b"", "empty file"),
    ("text.obj", b"hello, this is not a mesh\n", "no faces"),
    ("cloud.ply", POINT_CLOUD.encode(), "no faces"),
    ("nan.obj", TETRA_NAN.encode(), "NaN"),
    ("tri.obj", TRIANGLE.encode(), "only 3 vertices"),
    ("garbage.glb", bytes(range(256)) * 4, "not a readable mesh"),
    ("garbage.stl", b"\x00" * 80 + (1000).to_bytes(4, "little") + b"\x01" * 300, "truncated or corrupt binary STL"),
    ("cut.ply", None, "truncated file"),
    ("mesh.xyz", b"0 0 0\n", "unsupported format"),
])
def test_bad_mesh_files_exit_2_with_one_line_and_no_output(model, tmp_path, capsys, name, content, expected):
    bad = tmp_path / name
    bad.write_bytes(_truncated_ply(tmp_path) if content is None else content)
    out = tmp_path / "out.obj"
    code = embed_main([str(bad), str(out), "--message", "HI", "--model", model["card"], "--budget", "robust"])
    one_line_error(capsys, code, expected)
    assert not out.exists() and not list(tmp_path.glob(".out.obj*"))
    assert extract_main([str(bad), "--model", model["card"], "--budget", "robust"]) == 2
    one_line_error(capsys, 2, expected)


def test_missing_input_is_reported(model, tmp_path, capsys):
    code = detect_main([str(tmp_path / "nope.obj"), "--model", model["card"], "--budget", "robust"])
    one_line_error(capsys, code, "no such file")


def test_a_message_too_long_for_the_payload_exits_2_before_writing(model, ball, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    out = tmp_path / "out.obj"
    one_line_error(capsys, embed_main([str(ball), str(out), "-m", "ACME-00420", *robust]), "capacity is 9")
    one_line_error(capsys, embed_main([str(ball), str(out), "--int", str(2**48), *robust]), "out of range")
    one_line_error(capsys, embed_main([str(ball), str(out), "--bits", "0101", *robust]), "shape (64,)")
    one_line_error(capsys, embed_main([str(ball), str(out), "-m", "lower", *robust]), "upper case")
    assert not out.exists()


def test_unknown_model_names_exit_2_and_list_what_exists(ball, tmp_path, capsys):
    code = embed_main([str(ball), str(tmp_path / "o.obj"), "-m", "HI", "--model", "no_such_model"])
    one_line_error(capsys, code, "'no_such_model'")
    assert not (tmp_path / "o.obj").exists()


@pytest.mark.parametrize("kind", ["corrupt", "foreign", "not_torch"])
def test_corrupt_or_foreign_checkpoints_exit_2(model, ball, tmp_path, capsys, kind):
    bad = tmp_path / "bad.ckpt"
    if kind == "corrupt":
        bad.write_bytes(Path(model["ckpt"]).read_bytes()[:5000])
    elif kind == "foreign":
        torch.save({"state_dict": {}, "module": torch.nn.Linear(1, 1)}, bad)
    else:
        bad.write_bytes(b"GIF89a" + bytes(100))
    out = tmp_path / "o.obj"
    one_line_error(capsys, embed_main([str(ball), str(out), "-m", "HI", "--model", str(bad)]), str(bad))
    assert not out.exists()


def test_the_input_is_never_overwritten_without_force(model, ball, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    before = ball.read_bytes()
    one_line_error(capsys, embed_main([str(ball), str(ball), "-m", "HI", *robust]), "--force")
    assert ball.read_bytes() == before
    assert embed_main([str(ball), str(ball), "-m", "HI", *robust, "--force"]) == 0
    assert ball.read_bytes() != before


def test_usage_errors_are_one_line_too(capsys):
    one_line_error(capsys, embed_main(["only_one_arg.obj"]), "see --help")
    one_line_error(capsys, detect_main(["x.obj", "--fpr", "abc"]), "--fpr")


def test_blind_fpr_below_the_floor_is_refused(model, ball, capsys):
    one_line_error(capsys, detect_main([str(ball), "--fpr", "1e-9", "--model", model["card"], "--budget", "robust"]),
                   "blind detection cannot reach")


def test_degenerate_faces_warn_and_still_embed(model, tmp_path, caplog):
    m = trimesh.creation.icosphere(subdivisions=2)
    faces = np.concatenate([m.faces, [[0, 0, 1], [2, 3, 3]]])
    src = tmp_path / "degenerate.obj"
    trimesh.Trimesh(m.vertices, faces, process=False).export(src)
    out = tmp_path / "out.obj"
    assert embed_main([str(src), str(out), "-m", "HI", "--model", model["card"], "--budget", "robust"]) == 0
    assert out.is_file() and "degenerate faces" in caplog.text


# ---- attack ---------------------------------------------------------------------------------


def test_attack_list_names_every_evaluation_attack(capsys):
    assert attack_main(["--list"]) == 0
    out = capsys.readouterr().out
    for family in ("rotation", "gaussian_noise", "smoothing", "crop", "quantization", "simplification",
                   "subdivision_loop", "similarity", "reordering"):
        assert family in out


def test_geometric_attacks_keep_faces_and_uvs(tmp_path, capsys):
    m = trimesh.creation.icosphere(subdivisions=2)
    uv = np.random.default_rng(0).random((len(m.vertices), 2))
    src = tmp_path / "in.obj"
    src.write_text("\n".join([*(f"v {x} {y} {z}" for x, y, z in m.vertices), *(f"vt {a} {b}" for a, b in uv),
                              *(f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in m.faces)]) + "\n")
    out = tmp_path / "noisy.obj"
    assert attack_main([str(src), str(out), "--attack", "gaussian_noise", "--strength", "0.01", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["strength"] == 0.01 and info["vertices_out"] == info["vertices_in"]
    a, b = trimesh.load(src, process=False), trimesh.load(out, process=False)
    assert np.array_equal(a.faces, b.faces) and np.array_equal(a.visual.uv, b.visual.uv)
    assert 0 < np.abs(a.vertices - b.vertices).max() < 0.2


def test_topology_attacks_write_a_plain_mesh(ball, tmp_path):
    out = tmp_path / "simple.ply"
    assert attack_main([str(ball), str(out), "-a", "simplification", "-s", "0.5", "-q"]) == 0
    assert len(trimesh.load(out, process=False).faces) < 320
    assert attack_main([str(ball), str(tmp_path / "sub.obj"), "-a", "subdivision_loop"]) == 0


def test_attack_bad_input_exits_2(ball, tmp_path, capsys):
    out = tmp_path / "o.obj"
    one_line_error(capsys, attack_main([str(ball), str(out), "-a", "nope"]), "unknown attack 'nope'")
    one_line_error(capsys, attack_main([str(ball), str(out)]), "--attack")
    one_line_error(capsys, attack_main([str(ball), str(out), "-a", "quantization", "-s", "2.5"]), "quantization")
    assert not out.exists()


@pytest.mark.real_data
@pytest.mark.skipif(not (MESHES / "spot.obj").is_file(), reason="../shared/meshes is absent")
def test_spot_through_the_cli_keeps_its_file_structure(model, tmp_path, capsys):
    robust = ("--model", model["card"], "--budget", "robust")
    src, out = MESHES / "spot.obj", tmp_path / "spot_w.obj"
    assert embed_main([str(src), str(out), "-m", "ACME-0042", "--key", "k", *robust]) == 0
    a, b = src.read_bytes().splitlines(), out.read_bytes().splitlines()
    assert [x for x in a if not x.startswith(b"v ")] == [y for y in b if not y.startswith(b"v ")]
    assert sum(x.startswith(b"v ") for x in b) == 2930
    assert detect_main([str(out), "--key", "k", "-m", "ACME-0042", *robust]) in (0, 1)


def test_extract_says_how_likely_a_clean_decode_is_by_chance(tmp_path, capsys, monkeypatch):
    import trimesh

    from lit_meshwm.cli import meshwm as user_cli

    src, out = tmp_path / "ico.obj", tmp_path / "ico_wm.obj"
    trimesh.creation.icosphere(subdivisions=3).export(src)
    assert embed_main([str(src), str(out), "--message", "HI", "--key", "k", "-q"]) == 0  # the shipped default model
    capsys.readouterr()
    assert extract_main([str(out), "--key", "k", "--json", "-q"]) == 0
    res = json.loads(capsys.readouterr().out)
    from lit_meshwm.watermark.codec import MessageCodec

    assert res["message"] == "HI" and res["chance"] == MessageCodec(key="k").blind_pvalue(res["num_bit_errors"])
    monkeypatch.setattr(user_cli, "CHANCE_WARNING", -1.0)  # every decode "could be chance" now
    assert extract_main([str(out), "--key", "k", "-q"]) == 0
    captured = capsys.readouterr()
    assert "message: 'HI'" in captured.out and "probability" in captured.out
    assert "could be chance" in captured.err and "meshwm detect" in captured.err


# ---- inputs and faults at the default (invisible) budget ----------------------------------------


@pytest.fixture
def tet_file(tmp_path):
    path = tmp_path / "tet.obj"
    trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]], [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
                    process=False).export(path)
    return path


def test_a_mesh_the_mark_cannot_live_on_is_refused(tet_file, tmp_path, capsys):
    out = tmp_path / "tet_wm.obj"
    before = tet_file.read_bytes()
    code = embed_main([str(tet_file), str(out), "-m", "HI", "--key", "k", "-q"])
    one_line_error(capsys, code, "does not read back")
    assert not out.exists() and tet_file.read_bytes() == before


def test_empty_key_and_empty_message_are_refused(ball, tmp_path, capsys):
    out = tmp_path / "b.obj"
    one_line_error(capsys, embed_main([str(ball), str(out), "-m", "HI", "--key", ""]), "empty key")
    one_line_error(capsys, embed_main([str(ball), str(out), "-m", "", "--key", "k"]), "empty")
    assert not out.exists()


def test_a_closed_pipe_is_a_quiet_exit(ball, tmp_path):
    import subprocess
    import sys

    out = tmp_path / "b.obj"
    assert embed_main([str(ball), str(out), "-m", "HI", "--key", "k", "-q"]) == 0
    # `true` exits without reading: every write of the extraction meets a closed pipe
    cmd = f"set -o pipefail; {sys.executable} -m lit_meshwm extract {out} --key k --json | true"
    proc = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_console_script_help_names_itself():
    import shutil
    import subprocess
    import sys

    script = Path(sys.executable).with_name("meshwm")
    script = script if script.exists() else shutil.which("meshwm")
    if not script:
        pytest.skip("the meshwm console script is not installed")
    proc = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.startswith("usage: meshwm ")


def test_extract_says_reading_not_watermarking(tmp_path, caplog):
    import logging

    from lit_meshwm import watermark as api

    m = trimesh.creation.icosphere(subdivisions=2)
    faces = np.vstack([m.faces, [[0, 0, 1]]])  # one degenerate face
    with caplog.at_level(logging.WARNING, logger="lit_meshwm"):
        api.load().extract((np.asarray(m.vertices), faces), key="k")
    text = " ".join(r.getMessage() for r in caplog.records)
    assert "reading anyway" in text and "watermarking anyway" not in text


def test_a_bad_strength_names_the_real_default(ball, tmp_path, capsys):
    out = tmp_path / "b.obj"
    for bad in ("-1", "nan"):
        code = embed_main([str(ball), str(out), "-m", "HI", "--budget", "robust", "--strength", bad, "-q"])
        one_line_error(capsys, code, "default is 0.03")
    assert not out.exists()


def test_a_tiny_non_manifold_mesh_gets_one_line(tmp_path, capsys):
    path, out = tmp_path / "fin.obj", tmp_path / "fin_wm.obj"
    trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1.0]],
                    [[0, 1, 2], [0, 1, 3], [0, 1, 4]], process=False).export(path)  # 3 triangles on one edge
    one_line_error(capsys, embed_main([str(path), str(out), "-m", "HI", "--key", "k", "-q"]), "does not read back")
    assert not out.exists()


def test_two_writers_of_one_output_cannot_both_claim_it(ball, tmp_path, capsys, monkeypatch):
    from lit_meshwm.watermark.pipeline import Pipeline

    out = tmp_path / "b_wm.obj"
    real = Pipeline.embed

    def meanwhile(self, *args, **kwargs):  # a second `meshwm embed` finishes OUT while this one works
        out.write_text("the other writer's file")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Pipeline, "embed", meanwhile)
    code = embed_main([str(ball), str(out), "-m", "HI", "--key", "k", "-q"])
    err = capsys.readouterr().err.strip().splitlines()  # (a small ball also warns of its invariant channel)
    assert code == 2 and "another process" in err[-1] and "Traceback" not in "".join(err), err
    assert out.read_text() == "the other writer's file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b_wm.obj", "ball.obj"]


def test_sigterm_during_a_write_leaves_no_temporary_file(ball, tmp_path, capsys, monkeypatch):
    import signal

    from lit_meshwm.io import atomic as io

    out = tmp_path / "b_wm.obj"
    real = io.os.replace

    def killed(src, dst):  # the signal arrives just before the rename
        os.kill(os.getpid(), signal.SIGTERM)
        return real(src, dst)

    monkeypatch.setattr(io.os, "replace", killed)
    code = embed_main([str(ball), str(out), "-m", "HI", "--key", "k", "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 128 + signal.SIGTERM and "terminated" in err[-1] and "Traceback" not in "".join(err), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ball.obj"]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the command restores the handler


def test_a_uv_seam_split_obj_is_counted_as_the_file_stores_it(tmp_path):
    from lit_meshwm.attacks.files import apply_attack_file
    from lit_meshwm.viz.displacement import displacement_from_files

    box = trimesh.creation.box()
    lines = [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in box.vertices]
    lines += [f"vt {u} {v}" for u, v in [(0, 0), (1, 0), (0, 1)]]
    # every face its own UV triangle: trimesh splits each vertex into one copy per distinct UV
    lines += [f"f {a + 1}/1 {b + 1}/2 {c + 1}/3" if i % 2 else f"f {a + 1}/3 {b + 1}/1 {c + 1}/2"
              for i, (a, b, c) in enumerate(box.faces)]
    src = tmp_path / "box.obj"
    src.write_text("\n".join(lines) + "\n")
    assert len(trimesh.load(src, process=False).vertices) > 8  # the split the counts must not report
    info = apply_attack_file(src, tmp_path / "box_n.obj", "gaussian_noise", 0.001)
    assert info["vertices_in"] == info["vertices_out"] == 8
    res = displacement_from_files(src, tmp_path / "box_n.obj", out=tmp_path / "d.png", renderer="matplotlib")
    assert len(res.displacement) == 8


def test_a_mesh_of_zero_area_faces_is_refused(tmp_path, capsys):
    path, out = tmp_path / "line.obj", tmp_path / "line_wm.obj"
    path.write_text("".join(f"v {i} 0 0\n" for i in range(8))
                    + "".join(f"f {i + 1} {i + 2} {i + 3}\n" for i in range(6)))
    before = path.read_bytes()
    code = embed_main([str(path), str(out), "-m", "HI", "--key", "k", "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "nothing written" in err[-1] and "Traceback" not in "".join(err), err
    assert not out.exists() and path.read_bytes() == before
