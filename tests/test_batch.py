"""``meshwm embed | extract | detect`` on many files: folders, globs, list files, worker processes, a
report per file, skipped outputs, bad files reported and skipped, and a local Dask cluster."""
import csv
import json

import pytest
import trimesh
from helpers import irregular_sphere

from lit_meshwm.cli.meshwm import detect_main, embed_main, extract_main
from lit_meshwm.watermark.batch import collect_inputs, is_batch_input


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch_in")
    (root / "sub").mkdir()
    for i in range(4):
        v, f = irregular_sphere(seed=i, n=400)
        trimesh.Trimesh(v, f, process=False).export(root / ("sub" if i % 2 else ".") / f"m{i}.obj")
    (root / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    (root / "notes.txt").write_text("not a mesh")
    return root


def _report(path):
    with open(path, newline="") as fh:
        return {r["input"].rsplit("/", 1)[-1]: r for r in csv.DictReader(fh)}


def test_inputs_from_a_folder_a_glob_and_a_list(folder, tmp_path):
    names = [str(rel) for _, rel in collect_inputs(str(folder))]
    assert names == ["broken.obj", "m0.obj", "m2.obj", "sub/m1.obj", "sub/m3.obj"]
    assert [str(r) for _, r in collect_inputs(str(folder / "sub" / "*.obj"))] == ["m1.obj", "m3.obj"]
    listing = tmp_path / "list.txt"
    listing.write_text(f"# two files\n{folder / 'm0.obj'}\n\n{folder / 'sub' / 'm1.obj'}\n")
    assert [str(r) for _, r in collect_inputs(f"@{listing}")] == ["m0.obj", "sub/m1.obj"]
    assert is_batch_input(str(folder)) and is_batch_input("x/*.ply") and not is_batch_input(str(folder / "m0.obj"))


def test_a_folder_is_embedded_in_parallel_bad_files_skipped_and_resumed(folder, tmp_path, capsys):
    out = tmp_path / "out"
    code = embed_main([str(folder), str(out), "-m", "HI", "--key", "k", "--jobs", "2", "-q"])
    err = capsys.readouterr().err
    assert code == 2  # one file was refused; the others are written
    assert err.count("meshwm embed: error:") == 1 and "broken.obj" in err and "Traceback" not in err
    rows = _report(out / "meshwm_report.csv")
    assert {k: r["status"] for k, r in rows.items()} == {"broken.obj": "error", "m0.obj": "written",
                                                         "m2.obj": "written", "m1.obj": "written",
                                                         "m3.obj": "written"}
    assert (out / "sub" / "m1.obj").is_file() and not (out / "broken.obj").exists()
    first = (out / "m0.obj").read_bytes()
    # again: finished outputs are skipped, only the bad file is tried
    code = embed_main([str(folder), str(out), "-m", "HI", "--key", "k", "--jobs", "2", "-q"])
    assert code == 2 and "4 skipped" in capsys.readouterr().err
    assert (out / "m0.obj").read_bytes() == first
    # the outputs read back, file by file and as a batch with a JSON report
    code = extract_main([str(out), "--key", "k", "-q", "--jobs", "1", "--report", str(tmp_path / "r.json")])
    rows = json.loads((tmp_path / "r.json").read_text())
    assert code == 0 and [r["message"] for r in rows] == ["HI"] * 4
    assert detect_main([str(out / "*" / "*.obj"), "--key", "k", "-m", "HI", "-q"]) == 0
    assert "detected" in capsys.readouterr().out
    assert extract_main([str(out), "--key", "other", "-q", "--jobs", "1"]) == 1  # another key: negative
    assert "no watermark" in capsys.readouterr().out


def test_one_and_two_workers_write_the_same_bytes(folder, tmp_path):
    for jobs in ("1", "2"):
        embed_main([str(folder / "sub"), str(tmp_path / jobs), "-m", "HI", "--key", "k", "--jobs", jobs, "-q"])
    for name in ("m1.obj", "m3.obj"):
        assert (tmp_path / "1" / name).read_bytes() == (tmp_path / "2" / name).read_bytes()


def test_batch_usage_errors_are_one_line(folder, tmp_path, capsys):
    for argv, expected in [([str(folder), str(tmp_path / "o.obj"), "-m", "HI"], "must be a folder"),
                           ([str(tmp_path / "none" / "*.obj"), str(tmp_path / "o"), "-m", "HI"], "no mesh files"),
                           ([str(folder), str(tmp_path / "o"), "-m", "HI", "--jobs", "0"], "--jobs")]:
        assert embed_main(argv + ["-q"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0], err


def test_a_local_dask_cluster_gives_the_same_outputs_and_report(folder, tmp_path):
    distributed = pytest.importorskip("distributed")
    local = tmp_path / "local"
    embed_main([str(folder), str(local), "-m", "HI", "--key", "k", "--jobs", "1", "-q"])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        remote = tmp_path / "cluster"
        code = embed_main([str(folder), str(remote), "-m", "HI", "--key", "k", "--scheduler", cluster.scheduler_address,
                           "-q"])
    assert code == 2
    for name in ("m0.obj", "m2.obj", "sub/m1.obj", "sub/m3.obj"):
        assert (local / name).read_bytes() == (remote / name).read_bytes(), name
    a, b = _report(local / "meshwm_report.csv"), _report(remote / "meshwm_report.csv")
    strip = ("seconds", "output")
    assert {k: {f: v for f, v in r.items() if f not in strip} for k, r in a.items()} == \
           {k: {f: v for f, v in r.items() if f not in strip} for k, r in b.items()}
