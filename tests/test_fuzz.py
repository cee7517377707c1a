"""The fault-and-fuzz suite: >= 500 malformed mesh files through ``meshwm extract`` (and a share through
``meshwm embed``), each answered with exit 0/1/2, at most one line on stderr, no traceback, no output
file on failure and the input unchanged."""
import contextlib
import io
import time

import pytest
from fuzz_meshes import crafted_files, mutated_files, seed_files

from lit_meshwm.cli.meshwm import embed_main, extract_main

N_MUTATED = 520


@pytest.fixture(scope="module")
def corpus():
    seeds = seed_files()
    return {**crafted_files(seeds), **mutated_files(seeds, N_MUTATED, seed=0)}


def _run(main, argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)  # an uncaught exception fails the test with its traceback
    return code, err.getvalue()


def _check(name, code, err):
    lines = err.strip().splitlines()
    assert code in (0, 1, 2), (name, code, lines)
    assert len(lines) <= 1 and "Traceback" not in err, (name, lines[:4])
    if code == 2:
        assert lines and ": error: " in lines[0], (name, lines)


def test_malformed_files_get_one_line_and_a_documented_exit(corpus, tmp_path):
    assert len(corpus) >= 500
    t0, codes = time.perf_counter(), {}
    for i, (name, data) in enumerate(sorted(corpus.items())):
        path = tmp_path / name
        path.write_bytes(data)
        code, err = _run(extract_main, [str(path), "--key", "k", "-q"])
        _check(name, code, err)
        codes[code] = codes.get(code, 0) + 1
        if i % 10 == 0:  # a share through embed too: nothing written on failure
            out = tmp_path / f"wm_{name}"
            code, err = _run(embed_main, [str(path), str(out), "-m", "HI", "--key", "k", "-q"])
            _check(name, code, err)
            assert out.exists() == (code == 0), (name, code)
        assert path.read_bytes() == data, name  # the input is never touched
    left = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert not left, left  # no temporary files
    print(f"{len(corpus)} malformed files in {time.perf_counter() - t0:.1f} s: exit codes {codes}")
    assert codes.get(2, 0) > len(corpus) // 2  # most are refused as unreadable


@pytest.mark.parametrize("name", ["deep_scene_graph.glb", "cyclic_scene_graph.glb", "huge_ply_vertices.ply",
                                  "huge_off_counts.off", "huge_stl_count.stl", "obj_index_overflow.obj"])
def test_lying_headers_and_hostile_scene_graphs_are_refused_quickly(corpus, tmp_path, name):
    path = tmp_path / name
    path.write_bytes(corpus[name])
    t0 = time.perf_counter()
    code, err = _run(extract_main, [str(path), "--key", "k", "-q"])
    assert code == 2 and len(err.strip().splitlines()) == 1 and name in err, err
    assert time.perf_counter() - t0 < 5.0
