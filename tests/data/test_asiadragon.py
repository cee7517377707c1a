"""The Asiadragon DataModule: the procedural stand-in, the real-data layouts and their bad-data errors
(the default FEM source: tests/data/test_fem.py)."""
import logging
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from lit_meshwm.data import MeshFileError
from lit_meshwm.data.datamodules import AsiadragonDataModule
from lit_meshwm.data.procedural import asiadragon as standin
from lit_meshwm.data.procedural.asiadragon_body import _pinched_vertices, _tet_quality
from lit_meshwm.data.tet import boundary_faces, signed_volumes, tet_edge_index, write_veg
from lit_meshwm.errors import DataError

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(num_train=12, num_val=3, num_test=5, batch_size=4)


def test_standin_template_is_a_959_vertex_tet_mesh_with_a_closed_manifold_boundary():
    tpl = standin.dragon_template()
    assert tpl.vertices.shape == (959, 3) and tpl.tets.shape == (2659, 4)
    assert len(np.unique(tpl.tets)) == 959  # every vertex is in a tet
    assert (signed_volumes(tpl.vertices, tpl.tets) > 0).all()
    assert _tet_quality(tpl.vertices, tpl.tets).min() > 0.05  # no slivers
    surface = trimesh.Trimesh(tpl.vertices, boundary_faces(tpl.tets), process=False)
    assert surface.is_watertight and surface.is_winding_consistent and surface.euler_number == 2
    assert len(_pinched_vertices(surface.faces)) == 0
    assert surface.volume > 0 and np.isclose(surface.volume, signed_volumes(tpl.vertices, tpl.tets).sum())


def test_standin_frames_are_deterministic_prefixes_and_deform_smoothly_without_inverting_tets():
    tpl = standin.dragon_template()
    frames = standin.generate_dragons(100, seed=3)
    assert frames.shape == (100, 959, 3) and frames.dtype == np.float32
    np.testing.assert_array_equal(frames[:20], standin.generate_dragons(20, seed=3))
    assert not np.array_equal(frames[:20], standin.generate_dragons(20, seed=4))
    assert (signed_volumes(frames.astype(np.float64), tpl.tets) > 0).all()
    e = tpl.tets[:, [0, 0, 0, 1, 1, 2]].ravel(), tpl.tets[:, [1, 2, 3, 2, 3, 3]].ravel()
    strain = np.linalg.norm(frames[:, e[0]] - frames[:, e[1]], axis=-1) / np.linalg.norm(
        tpl.vertices[e[0]] - tpl.vertices[e[1]], axis=-1)
    assert 0.88 < np.percentile(strain, 0.1) and np.percentile(strain, 99.9) < 1.12  # smooth, near-isometric
    moved = np.linalg.norm(frames - tpl.vertices[None], axis=-1).max(1)
    assert np.median(moved) > 0.1  # visibly bent (the body is about 2.5 long)


def test_standin_datamodule_is_logged_cached_and_uses_tet_connectivity(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="lit_meshwm")
    dm = AsiadragonDataModule(cache_dir=str(tmp_path), source="standin", **SMALL)
    dm.setup()
    assert dm.data_source == "stand-in" and "Asiadragon STAND-IN" in caplog.text
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 12, "val": 3, "test": 5}
    d = dm.splits["train"][0]
    tets = standin.dragon_template().tets
    assert d.pos.shape == (959, 3) and d.face.shape == (3, 4 * len(tets))
    assert torch.equal(d.edge_index, tet_edge_index(tets, 959))
    assert abs(float((d.pos.max(0).values - d.pos.min(0).values).max()) - 1.0) < 1e-5  # unit cube
    assert dm.cache_info[0]["built"] and Path(dm.cache_info[0]["path"]).parent == tmp_path / "processed"
    again = AsiadragonDataModule(cache_dir=str(tmp_path), source="standin", **SMALL)
    again.setup()
    assert not again.cache_info[0]["built"]
    torch.testing.assert_close(again.splits["test"][4].pos, dm.splits["test"][4].pos)
    other = AsiadragonDataModule(cache_dir=str(tmp_path), seed=1, source="standin", **SMALL)
    other.setup()
    assert other.cache_info[0]["built"]  # another seed is another dataset


def _dragon_files(root: Path, n: int = 30):
    """A small real-looking dataset: the stand-in template as a .veg and some frames."""
    tpl = standin.dragon_template()
    root.mkdir(parents=True, exist_ok=True)
    write_veg(root / "sample.veg", tpl.vertices, tpl.tets)
    return tpl, standin.generate_dragons(n, seed=7)


def test_zhou_layout_uses_its_train_test_eval_arrays_and_the_veg_tets(tmp_path):
    tpl, frames = _dragon_files(tmp_path / "zhou")
    np.save(tmp_path / "zhou/train.npy", frames[:20])
    np.save(tmp_path / "zhou/test.npy", frames[20:26])
    np.save(tmp_path / "zhou/eval.npy", frames[26:])
    dm = AsiadragonDataModule(root=str(tmp_path / "zhou"), cache_dir=str(tmp_path / "c"), batch_size=4)
    dm.setup()
    assert dm.data_source == "real" and "sample.veg" in dm.source_path
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 20, "val": 4, "test": 6}
    assert torch.equal(dm.splits["val"][0].edge_index, tet_edge_index(tpl.tets, 959))
    np.testing.assert_array_equal(dm.tets, tpl.tets)


def test_veg_template_with_one_frame_array_is_split_by_ratio(tmp_path):
    _, frames = _dragon_files(tmp_path / "d")
    np.save(tmp_path / "d/frames.npy", frames)
    dm = AsiadragonDataModule(root=str(tmp_path / "d"), cache_dir=str(tmp_path / "c"))
    dm.setup()
    # 30 frames < 10 x 500: test = 10 % (3), val = 10 % of the rest (2)
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 25, "val": 2, "test": 3}
    assert "10 %" in dm.split_rule


def test_veg_template_with_a_folder_of_meshes_keeps_interior_vertices(tmp_path):
    tpl, frames = _dragon_files(tmp_path / "d", n=6)
    surface = boundary_faces(tpl.tets)  # the OBJ frames only have surface faces: interior vertices unreferenced
    for i, f in enumerate(frames):
        trimesh.Trimesh(f, surface, process=False).export(tmp_path / f"d/frame_{i:02d}.obj")
    dm = AsiadragonDataModule(root=str(tmp_path / "d"), cache_dir=str(tmp_path / "c"))
    dm.setup()
    assert sum(len(v) for v in dm.splits.values()) == 6
    assert dm.splits["train"][0].face.shape == (3, 4 * len(tpl.tets))


def test_folder_of_triangle_meshes_sharing_one_topology_is_a_template_set(tmp_path):
    from lit_meshwm.data.procedural import synthetic

    verts, faces = synthetic.icosphere(1)
    (tmp_path / "m").mkdir()
    for i, v in enumerate(synthetic.smooth_deformations(verts, 10, seed=2)):
        trimesh.Trimesh(v, faces, process=False).export(tmp_path / f"m/shape_{i}.ply")
    dm = AsiadragonDataModule(root=str(tmp_path / "m"), cache_dir=str(tmp_path / "c"))
    dm.setup()
    assert dm.tets is None and dm.splits["test"].template and len(dm.splits["test"]) == 1


@pytest.mark.parametrize("case,problem", [
    ("wrong_shape", "frames.npy: frame array has shape (30, 2877), expected (frames, vertices, 3)"),
    ("vertex_mismatch", "frames.npy: frames have 958 vertices but the template has 959"),
    ("truncated_npy", "frames.npy: truncated or corrupt .npy file"),
    ("truncated_veg", "sample.veg: truncated: *ELEMENTS TET declares 2659 entries, found 1000"),
    ("no_template", "need a template mesh"),
    ("nan", "frames.npy: frame 4 has NaN"),
])
def test_bad_real_data_is_refused_with_one_line_naming_the_file(tmp_path, case, problem):
    tpl, frames = _dragon_files(tmp_path / "d")
    path = tmp_path / "d/frames.npy"
    if case == "wrong_shape":
        np.save(path, frames.reshape(30, -1))
    elif case == "vertex_mismatch":
        np.save(path, frames[:, :958])
    elif case == "truncated_npy":
        np.save(path, frames)
        path.write_bytes(path.read_bytes()[:-1000])
    elif case == "truncated_veg":
        np.save(path, frames)
        veg = tmp_path / "d/sample.veg"
        lines = veg.read_text().splitlines()
        veg.write_text("\n".join(lines[: lines.index("TET") + 2 + 1000]) + "\n")
    elif case == "no_template":
        np.save(path, frames)
        (tmp_path / "d/sample.veg").unlink()
    elif case == "nan":
        frames[4, 10, 1] = np.nan
        np.save(path, frames)
    dm = AsiadragonDataModule(root=str(tmp_path / "d"), cache_dir=str(tmp_path / "c"))
    with pytest.raises((DataError, MeshFileError)) as info:
        dm.setup()
    assert problem in str(info.value) and "\n" not in str(info.value)


def test_fit_fast_dev_run_on_the_asiadragon_config(tmp_path):
    from lit_meshwm.training.config import lightning_main

    cli = lightning_main([
        "fit", "--config", str(ROOT / "conf/asiadragon.yaml"), "--trainer.fast_dev_run=true",
        "--data.init_args.batch_size=4", "--trainer.logger=false", "--trainer.accelerator=cpu",
        "--trainer.devices=1", f"--data.init_args.cache_dir={tmp_path / 'cache'}", "--data.init_args.num_train=4",
        "--data.init_args.num_val=2", "--data.init_args.num_test=2", f"--trainer.default_root_dir={tmp_path}",
    ])
    # the default data source: FEM frames of the real mesh
    assert cli.trainer.state.finished and cli.datamodule.data_source == "fem"
    assert cli.datamodule.batch_size == 4 and cli.model.num_bits == 64
