"""``python -m lit_meshwm data describe``: the report and the sample PNG."""
from pathlib import Path

import numpy as np

from lit_meshwm.cli import main
from lit_meshwm.cli.describe import describe, format_report
from lit_meshwm.data.datamodules import HandDataModule
from lit_meshwm.data.procedural import synthetic

ROOT = Path(__file__).resolve().parents[2]


def small(tmp_path, train=6, val=2, test=2):
    return [f"--data.init_args.cache_dir={tmp_path / 'cache'}", f"--data.init_args.num_train={train}",
            f"--data.init_args.num_val={val}", f"--data.init_args.num_test={test}"]


def test_describe_asiadragon_reports_the_standin_its_counts_and_writes_a_png(tmp_path, capsys):
    png = tmp_path / "asiadragon.png"
    code = main(["data", "describe", "--config", str(ROOT / "conf/asiadragon.yaml"), "--out", str(png),
                 "--data.init_args.source=standin", *small(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    assert "STAND-IN" in out and "train 6, val 2, test 2 (total 10)" in out
    assert "vertices  959\n" in out and "a tet mesh: 2659 tets" in out and "faces     10636\n" in out
    assert "cache     built" in out
    assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size < 300_000


def test_describe_remeshed_hand_reports_a_non_template_set(tmp_path, capsys):
    code = main(["data", "describe", "--config", str(ROOT / "conf/hand_remeshed.yaml"), "--no-png",
                 *small(tmp_path, train=4, val=1, test=1)])
    out = capsys.readouterr().out
    assert code == 0 and "no: every mesh has its own topology (4 distinct face sets" in out
    assert "vertices  1024\n" in out and "hand_remeshed" in out


def test_report_of_real_data_names_its_path(tmp_path):
    verts, faces = synthetic.icosphere(1)
    root = tmp_path / "hands"
    root.mkdir()
    np.save(root / "hands.npy", synthetic.smooth_deformations(verts, 12, seed=0))
    import trimesh

    trimesh.Trimesh(verts, faces, process=False).export(root / "template.obj")
    dm = HandDataModule(root=str(root), cache_dir=str(tmp_path / "c"))
    dm.setup()
    info = describe(dm)
    assert info["source"] == "real" and info["template"] and info["counts"] == {"train": 10, "val": 1, "test": 1}
    report = format_report(info, 0.1)
    assert f"real: {root}" in report and "hands.npy" in report and "yes: all meshes share one topology" in report
