"""The real Asiadragon template (shipped Vega asianDragon.veg) and its finite-element frames."""
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from lit_meshwm.data import MeshFileError, fem
from lit_meshwm.data.datamodules import AsiadragonDataModule, RemeshedDataModule
from lit_meshwm.data.tet import signed_volumes, tet_edge_index, tet_faces
from lit_meshwm.errors import DataError

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(num_train=6, num_val=2, num_test=3, batch_size=4)


def test_shipped_template_is_vegas_asiandragon_with_its_licence():
    tpl = fem.asiandragon_template()
    assert tpl.num_vertices == 959 and tpl.num_tets == 2591 and len(tet_faces(tpl.tets)) == 10364
    assert (signed_volumes(tpl.vertices, tpl.tets) > 0).all()
    assert fem.fixed_vertices().tolist() == [50, 126, 177]  # 51, 127, 178 in the 1-based .bou
    assert fem.template_sha256().startswith("082b6109") and fem.template_sha256().endswith("cd9a")
    for name in ("LICENSE.txt", "VegaFEM-LICENSE.txt", "README.md"):
        assert (fem.ASSET_DIR / name).is_file()
    assert "Stanford" in (fem.ASSET_DIR / "LICENSE.txt").read_text()


def test_bad_bou_file_is_one_clear_error(tmp_path):
    (tmp_path / "x.bou").write_text("51, twelve\n")
    with pytest.raises(MeshFileError) as info:
        fem.read_bou(tmp_path / "x.bou")
    assert "1-based vertex indices" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(MeshFileError, match="no such file"):
        fem.read_bou(tmp_path / "missing.bou")


def test_corotational_model_has_no_rigid_motion_forces_and_vegas_material():
    model = fem.dragon_model()
    assert model.material.youngs_modulus == 1e7 and model.material.poisson_ratio == 0.4
    assert model.material.density == 1000 and model.material.timestep == 0.01
    assert abs(model.mass.sum() - 1000 * model.rest_volume.sum()) < 1e-6 * model.mass.sum()
    t = 0.8
    rot = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
    x = model.rest @ rot.T + np.array([1.0, -2.0, 0.5])
    force = model.elastic_force(x, model.rotations(x))
    assert np.abs(force).max() < 1e-6 * np.abs(model.ke).max()
    w = model.neighbourhood_weights(300)
    assert w[300] == 1.0 and set(np.round(np.unique(w), 6)) == {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}  # 5 rings, linear


def test_frames_are_seeded_keep_fixed_vertices_fixed_and_never_invert():
    frames, stats = fem.generate_dragon_frames(10, seed=3, frames_per_trajectory=5)
    again, _ = fem.generate_dragon_frames(10, seed=3, frames_per_trajectory=5)
    np.testing.assert_array_equal(frames, again)  # same seed -> identical frames
    other, _ = fem.generate_dragon_frames(5, seed=4, frames_per_trajectory=5)
    assert not np.array_equal(frames[:5], other)
    np.testing.assert_array_equal(frames[:5], fem.generate_dragon_frames(5, seed=3, frames_per_trajectory=5)[0])
    tpl = fem.asiandragon_template()
    assert frames.shape == (10, 959, 3) and frames.dtype == np.float32 and stats["trajectories"] == 2
    fixed = fem.fixed_vertices()
    np.testing.assert_array_equal(frames[:, fixed], np.broadcast_to(tpl.vertices[fixed].astype(np.float32), (10, 3, 3)))
    vol = signed_volumes(frames.astype(np.float64), tpl.tets)
    assert (vol > 0).all() and stats["min_signed_volume"] > 0
    assert (vol / signed_volumes(tpl.vertices, tpl.tets)).min() >= fem.MIN_VOLUME_RATIO - 1e-3
    moved = np.linalg.norm(frames - tpl.vertices[None], axis=-1).max(1)
    assert moved.max() > 0.02 * np.ptp(tpl.vertices, axis=0).max()  # the drags really deform it


def test_datamodule_default_is_the_fem_source_of_the_real_mesh(tmp_path):
    dm = AsiadragonDataModule(cache_dir=str(tmp_path), **SMALL)
    assert dm.source == "fem"
    dm.setup()
    assert dm.data_source == "fem" and dm.source_path.endswith("asianDragon.veg")
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 6, "val": 2, "test": 3}
    tpl = fem.asiandragon_template()
    d = dm.splits["test"][2]
    assert d.pos.shape == (959, 3) and d.face.shape == (3, 10364) and len(dm.tets) == 2591
    assert torch.equal(d.edge_index, tet_edge_index(tpl.tets, 959))
    assert dm.fem_stats["min_signed_volume"] > 0 and dm.fem_stats["trajectories"] == 3  # one per split
    assert Path(dm.cache_info[0]["path"]).name.startswith("fem-") and dm.cache_info[0]["built"]
    again = AsiadragonDataModule(cache_dir=str(tmp_path), **SMALL)
    again.setup()
    assert not again.cache_info[0]["built"]
    torch.testing.assert_close(again.splits["train"][5].pos, dm.splits["train"][5].pos)
    standin = AsiadragonDataModule(cache_dir=str(tmp_path), source="standin", **SMALL)
    standin.setup()
    assert standin.data_source == "stand-in" and len(standin.tets) == 2659
    with pytest.raises(DataError) as info:
        AsiadragonDataModule(source="zhou")
    assert "fem, standin" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(DataError, match="source_frames"):
        RemeshedDataModule("asiadragon", source_frames="nope")


def test_configs_default_to_the_fem_source():
    for name, key in (("asiadragon", "source"), ("asiadragon_remeshed", "source_frames")):
        args = yaml.safe_load((ROOT / "conf" / f"{name}.yaml").read_text())["data"]["init_args"]
        assert args[key] == "fem" and (args["num_train"], args["num_val"], args["num_test"]) == (7503, 100, 500)


def test_describe_names_the_fem_source_and_the_real_counts(tmp_path, capsys):
    from lit_meshwm.cli import main

    code = main(["data", "describe", "--config", str(ROOT / "conf/asiadragon.yaml"), "--no-png",
                 f"--data.init_args.cache_dir={tmp_path}", "--data.init_args.num_train=4",
                 "--data.init_args.num_val=1", "--data.init_args.num_test=2"])
    out = capsys.readouterr().out
    assert code == 0 and "FEM: the real Vega asianDragon tet mesh" in out
    assert "train 4, val 1, test 2 (total 7)" in out and "a tet mesh: 2591 tets" in out
    assert "vertices  959\n" in out and "faces     10364\n" in out and "min signed volume" in out
