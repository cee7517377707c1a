"""Real-data layouts of the template sets (Hand here; the readers are shared with Asiadragon):
folders, .npy + template, Zhou et al.'s split arrays, split files, caching, bad data."""
import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from lit_meshwm.data import MeshFileError
from lit_meshwm.data.datamodules import HandDataModule, split_indices
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.data.readers import read_split_file, read_template, scan_template_layout
from lit_meshwm.errors import DataError
from lit_meshwm.geometry import edges_from_faces

VERTS, FACES = synthetic.icosphere(1)  # 42 vertices, 80 faces: stands in for a MANO hand


def frames(n: int, seed: int = 0) -> np.ndarray:
    return synthetic.smooth_deformations(VERTS, n, seed=seed) * 0.1  # (n, 42, 3) float32


def write_folder(root: Path, n: int, prefix: str = "hand") -> list[str]:
    root.mkdir(parents=True, exist_ok=True)
    names = []
    for i, v in enumerate(frames(n)):
        names.append(f"{prefix}_{i:03d}.obj")
        trimesh.Trimesh(v, FACES, process=False).export(root / names[-1])
    return names


def write_npy(root: Path, n: int, name: str = "hands.npy", template: str = "template.obj") -> Path:
    root.mkdir(parents=True, exist_ok=True)
    np.save(root / name, frames(n))
    if template:
        trimesh.Trimesh(VERTS, FACES, process=False).export(root / template)
    return root / name


def sizes(dm) -> dict:
    return {k: len(v) for k, v in dm.splits.items()}


def hand(root, tmp_path, **kw) -> HandDataModule:
    dm = HandDataModule(root=str(root), cache_dir=str(tmp_path / "cache"), **kw)
    dm.setup()
    return dm


def test_npy_frames_with_a_template_mesh_next_to_them(tmp_path):
    write_npy(tmp_path / "h", 20)
    dm = hand(tmp_path / "h", tmp_path)
    assert dm.data_source == "real" and sizes(dm) == {"train": 17, "val": 1, "test": 2}
    d = dm.splits["train"][0]
    assert d.pos.shape == (42, 3) and torch.equal(d.face, torch.from_numpy(FACES).t())
    assert torch.equal(d.edge_index, edges_from_faces(d.face, 42))


def test_npy_file_as_root_with_an_explicit_template(tmp_path):
    path = write_npy(tmp_path / "h", 12, template="")
    trimesh.Trimesh(VERTS, FACES, process=False).export(tmp_path / "mano.ply")
    dm = hand(path, tmp_path, template=str(tmp_path / "mano.ply"))
    assert sum(sizes(dm).values()) == 12


def test_train_and_test_arrays_keep_their_split(tmp_path):
    write_npy(tmp_path / "h", 15, name="train.npy")
    np.save(tmp_path / "h/test.npy", frames(4, seed=9))
    dm = hand(tmp_path / "h", tmp_path, num_val=2)
    assert sizes(dm) == {"train": 14, "val": 1, "test": 4}  # val: at most 10 % of train
    assert dm.splits["test"].names == [f"test:{i}" for i in range(4)]


def test_train_test_subfolders_still_work(tmp_path):
    write_folder(tmp_path / "h/train", 8)
    write_folder(tmp_path / "h/test", 3, prefix="t")
    dm = hand(tmp_path / "h", tmp_path)
    assert sizes(dm) == {"train": 7, "val": 1, "test": 3}


@pytest.mark.parametrize("fmt", ["json", "text"])
def test_split_file_lists_the_train_val_test_meshes(tmp_path, fmt):
    names = write_folder(tmp_path / "h", 10)
    split = {"train": names[:6], "val": [names[6][:-4]], "test": names[8:]}  # a stem matches too
    path = tmp_path / f"split.{fmt}"
    if fmt == "json":
        path.write_text(json.dumps(split))
    else:
        path.write_text("# split\n" + "".join(f"{k} {n}\n" for k, v in split.items() for n in v))
    dm = hand(tmp_path / "h", tmp_path, split_file=str(path))
    assert sizes(dm) == {"train": 6, "val": 1, "test": 2}
    assert dm.splits["test"].names == names[8:] and dm.splits["val"].names == [names[6]]


def test_split_file_for_npy_frames_uses_indices(tmp_path):
    write_npy(tmp_path / "h", 10)
    (tmp_path / "s.json").write_text(json.dumps({"train": list(range(7)), "test": [8, 9]}))
    dm = hand(tmp_path / "h", tmp_path, split_file=str(tmp_path / "s.json"))
    assert sizes(dm) == {"train": 6, "val": 1, "test": 2}


@pytest.mark.parametrize("content,problem", [
    ('{"train": ["hand_000.obj"], "test": ["nope.obj"]}', "test entry 'nope.obj' is not in the data"),
    ('{"train": ["hand_000.obj"], "test": ["hand_000"]}', "listed in both train and test"),
    ('{"train": ["hand_000.obj"]}', "must list both train and test"),
    ("train hand_000.obj\nholdout hand_001.obj\n", "line 2: expected '<train|val|test> <name>'"),
    ('{"train": [', "not valid JSON"),
])
def test_bad_split_files_are_refused_naming_the_file(tmp_path, content, problem):
    write_folder(tmp_path / "h", 4)
    (tmp_path / "split.txt").write_text(content)
    with pytest.raises(DataError) as info:
        hand(tmp_path / "h", tmp_path, split_file=str(tmp_path / "split.txt"))
    assert "split.txt" in str(info.value) and problem in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("case,problem", [
    ("wrong_shape", "hands.npy: frame array has shape (10, 42), expected (frames, vertices, 3)"),
    ("vertex_mismatch", "hands.npy: frames have 40 vertices but the template has 42"),
    ("truncated", "hands.npy: truncated or corrupt .npy file"),
    ("no_template", "need a template mesh for the faces"),
    ("two_arrays", "2 .npy files"),
    ("mixed_topology", "hand_002.obj: topology differs from hand_000.obj"),
])
def test_bad_hand_data_is_refused_with_one_line_naming_the_file(tmp_path, case, problem):
    root = tmp_path / "h"
    if case == "mixed_topology":
        write_folder(root, 4)
        trimesh.Trimesh(VERTS, FACES[::-1], process=False).export(root / "hand_002.obj")
    else:
        path = write_npy(root, 10, template="" if case == "no_template" else "template.obj")
        if case == "wrong_shape":
            np.save(path, frames(10)[:, :, 0])
        elif case == "vertex_mismatch":
            np.save(path, frames(10)[:, :40])
        elif case == "truncated":
            path.write_bytes(path.read_bytes()[:200])
        elif case == "two_arrays":
            np.save(root / "more.npy", frames(3))
    with pytest.raises((DataError, MeshFileError)) as info:
        hand(root, tmp_path)
    assert problem in str(info.value) and "\n" not in str(info.value)


def test_cache_is_reused_and_rebuilt_when_a_source_file_changes(tmp_path):
    path = write_npy(tmp_path / "h", 10)
    assert hand(tmp_path / "h", tmp_path).cache_info[0]["built"]
    assert not hand(tmp_path / "h", tmp_path).cache_info[0]["built"]
    np.save(path, frames(11))
    os.utime(path, ns=(0, 10**18))  # a changed file (size and modification time)
    dm = hand(tmp_path / "h", tmp_path)
    assert dm.cache_info[0]["built"] and sum(sizes(dm).values()) == 11
    assert len(list((tmp_path / "cache/processed").glob("real-*.pt"))) == 2


def test_tet_obj_template_is_read_as_tets_and_keeps_every_vertex(tmp_path):
    path = tmp_path / "sample_tet.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3 4\nf 2 3 4 5\n")
    tpl = read_template(path)
    np.testing.assert_array_equal(tpl.tets, [[0, 1, 2, 3], [1, 2, 3, 4]])
    assert tpl.faces.shape == (8, 3) and tpl.vertices.shape == (5, 3)
    surface = tmp_path / "surface.obj"  # vertex 5 is in no face: trimesh would drop it
    surface.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 9 9 9\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n")
    assert read_template(surface).vertices.shape == (5, 3) and read_template(surface).tets is None


def test_layout_detection_prefers_a_veg_template(tmp_path):
    write_npy(tmp_path / "z", 5, name="train.npy")
    np.save(tmp_path / "z/test.npy", frames(2))
    (tmp_path / "z/sample.veg").write_text("*VERTICES\n1 3 0 0\n1 0 0 0\n")
    layout = scan_template_layout(tmp_path / "z")
    assert layout.kind == "npy_splits" and layout.template.name == "sample.veg"
    assert set(layout.arrays) == {"train", "test"}


def test_split_indices_follow_the_paper_when_there_are_enough_frames():
    idx, how = split_indices(8003, {}, num_train=7503, num_val=100, num_test=500)
    assert [len(idx[k]) for k in ("train", "val", "test")] == [7403, 100, 500] and "paper" in how
    assert idx["test"][0] == 7503 and idx["val"][-1] == 7502  # val carved from the end of train
    idx, how = split_indices(100, {}, num_train=7503, num_val=100, num_test=500)
    assert [len(idx[k]) for k in ("train", "val", "test")] == [81, 9, 10] and "10 %" in how
    with pytest.raises(DataError, match="at least 3"):
        split_indices(2, {}, 1, 1, 1)


def test_read_split_file_accepts_eval_for_val(tmp_path):
    (tmp_path / "s.txt").write_text("train a\ntest b\neval c\n")
    assert read_split_file(tmp_path / "s.txt") == {"train": ["a"], "test": ["b"], "val": ["c"]}
