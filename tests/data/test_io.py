import os
import signal
import subprocess
import sys

import numpy as np
import pytest
import torch
import trimesh
from torch_geometric.loader import DataLoader

from lit_meshwm.data import MeshFileError, data_to_arrays, read_mesh
from lit_meshwm.data.procedural import synthetic
from lit_meshwm.io import atomic_write, file_identity


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off", ".stl"])
def test_read_formats_to_normalised_data_and_back(tmp_path, suffix):
    verts, faces = synthetic.torus(12, 6)
    verts = verts * 3.0 + np.array([5.0, -2.0, 1.0])
    path = tmp_path / f"t{suffix}"
    trimesh.Trimesh(verts, faces, process=False).export(path)
    data = read_mesh(path)
    assert data.pos.dtype == torch.float32 and data.face.shape[0] == 3 and data.edge_index.shape[0] == 2
    extent = data.pos.max(0).values - data.pos.min(0).values
    assert abs(float(extent.max()) - 1.0) < 1e-6 and float(data.pos.abs().max()) <= 0.5 + 1e-6
    back, f = data_to_arrays(data)
    if suffix != ".stl":  # STL stores triangle soups: trimesh merges vertices on load
        np.testing.assert_allclose(back, verts, atol=1e-4)
        np.testing.assert_array_equal(f, faces)


def test_edges_are_both_directions_without_duplicates_or_loops(torus):
    ei = torus.edge_index
    assert (ei[0] != ei[1]).all()
    assert ei.size(1) == 2 * 3 * 128  # a closed torus: E = 3V undirected edges
    assert ei.size(1) == torch.unique(ei[0] * 1000 + ei[1]).numel()


def test_dataloader_batches_meshes(icosphere, torus):
    loader = DataLoader([icosphere, torus], batch_size=2)
    batch = next(iter(loader))
    assert batch.num_graphs == 2 and batch.center.shape == (2, 3) and batch.scale.shape == (2,)
    assert batch.face.max() < batch.num_nodes and batch.edge_index.max() < batch.num_nodes


@pytest.mark.parametrize(
    "content,problem",
    [(b"", "empty file"), (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n", "no faces"), (b"\x00\x01garbage", "")],
)
def test_bad_files_raise_one_line_errors_naming_the_file(tmp_path, content, problem):
    path = tmp_path / "bad.obj"
    path.write_bytes(content)
    with pytest.raises(MeshFileError) as info:
        read_mesh(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value) and problem in str(info.value)


def test_nan_coordinates_and_missing_file_are_refused(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(MeshFileError, match="NaN"):
        read_mesh(path)
    with pytest.raises(MeshFileError, match="no such file"):
        read_mesh(tmp_path / "missing.obj")


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.obj"

    def fail(tmp):
        open(tmp, "w").write("partial")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        atomic_write(target, fail)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_of_bytes_and_text_sets_the_usual_permissions(tmp_path):
    atomic_write(tmp_path / "a.obj", b"v 0 0 0\n")
    atomic_write(tmp_path / "b.obj", "v 1 0 0\n")
    assert (tmp_path / "a.obj").read_bytes() == b"v 0 0 0\n" and (tmp_path / "b.obj").read_text() == "v 1 0 0\n"
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a.obj").stat().st_mode & 0o777 == 0o666 & ~umask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.obj", "b.obj"]


def test_a_file_written_meanwhile_by_another_writer_is_not_replaced(tmp_path):
    target = tmp_path / "out.obj"
    before = file_identity(target)  # absent when "our" work began
    target.write_text("the other writer's mesh")
    with pytest.raises(MeshFileError, match="another process"):
        atomic_write(target, b"ours", expect=before)
    assert target.read_text() == "the other writer's mesh" and list(tmp_path.iterdir()) == [target]
    atomic_write(target, b"ours", expect=file_identity(target))  # unchanged since: replaced
    assert target.read_bytes() == b"ours"


def test_a_killed_writers_temporary_file_is_removed_by_the_next_write(tmp_path):
    code = ("import sys, time; from lit_meshwm.io import atomic_write\n"
            "def slow(tmp):\n    open(tmp, 'w').close(); print('writing', flush=True); time.sleep(60)\n"
            "atomic_write(sys.argv[1], slow)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "out.obj")], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".out.obj.") and ".meshwm-tmp" in left[0]  # SIGKILL: no clean-up
    atomic_write(tmp_path / "other.obj", b"v 0 0 0\n")  # the next write to the folder removes it
    assert [p.name for p in tmp_path.iterdir()] == ["other.obj"]


def test_a_live_writers_temporary_file_is_left_alone(tmp_path):
    from lit_meshwm.io.atomic import _TMP_TAG, _host

    live = tmp_path / f".x.obj.{_host()}-{os.getpid()}-abc123{_TMP_TAG}.obj"
    foreign = tmp_path / f".x.obj.otherhost-1-abc123{_TMP_TAG}.obj"
    live.write_bytes(b"")
    foreign.write_bytes(b"")
    atomic_write(tmp_path / "y.obj", b"v\n")
    assert live.exists() and foreign.exists()
