"""The general procedural corpus (lit_meshwm.data.procedural.shapes, served by lit_meshwm.data.general): valid
meshes of every family, bounds, determinism, disjoint splits, caching, batching, describe and a 2-step fit."""
from pathlib import Path

import numpy as np
import pytest
import torch
from torch_geometric.loader import DataLoader

from lit_meshwm.data import GeneralMeshDataModule
from lit_meshwm.data.procedural.sdf import marching_tets
from lit_meshwm.data.procedural.shapes import FAMILIES
from lit_meshwm.data.procedural.surface import mesh_problems, surface_stats
from lit_meshwm.errors import DataError
from lit_meshwm.geometry import edges_from_faces

ROOT = Path(__file__).resolve().parents[2]
LO, HI = 400, 1500  # small meshes: fast tests
SMALL = {"num_train": 12, "num_val": 3, "num_test": 3, "min_vertices": LO, "max_vertices": HI}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    dm = GeneralMeshDataModule(cache_dir=str(tmp_path_factory.mktemp("general")), batch_size=4, **SMALL)
    dm.setup()
    return dm


def _meshes(dm, split):
    ds = dm.splits[split]
    return [(ds.names[i], ds[i]) for i in range(len(ds))]


def _family(name):
    return name.rsplit("-", 1)[0]


def test_every_family_yields_valid_unit_cube_meshes_within_the_vertex_bounds(corpus):
    assert corpus.data_source == "procedural" and corpus.source_path is None
    assert {k: len(v) for k, v in corpus.splits.items()} == {"train": 12, "val": 3, "test": 3}
    meshes = [m for k in ("train", "val", "test") for m in _meshes(corpus, k)]
    assert {_family(n) for n, _ in meshes[:12]} == set(FAMILIES)  # round-robin: 12 training meshes cover all 11
    for name, d in meshes:
        n = d.pos.shape[0]
        assert d.pos.dtype == torch.float32 and torch.isfinite(d.pos).all(), name
        assert LO <= n <= HI, (name, n)
        extent = d.pos.max(0).values - d.pos.min(0).values
        centre = (d.pos.max(0).values + d.pos.min(0).values) / 2
        assert abs(float(extent.max()) - 1) < 1e-5 and float(centre.abs().max()) < 1e-5, name  # the unit cube
        assert d.face.dtype == torch.long and d.face.shape[0] == 3 and 0 <= int(d.face.min()) and int(d.face.max()) < n
        # edges as the other datasets give them: both directions, unique, sorted by (row, col), no self-loops
        ei = d.edge_index
        assert torch.equal(ei, edges_from_faces(d.face, n)), name
        key = ei[0] * n + ei[1]
        assert bool((key[1:] > key[:-1]).all()) and bool((ei[0] != ei[1]).all())
        assert torch.equal(torch.sort(ei[1] * n + ei[0]).values, key)  # symmetric
        faces = d.face.t().numpy()
        assert mesh_problems(d.pos.numpy(), faces, LO, HI) == [], name
        directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)  # consistent orientation, checked directly
        assert len(np.unique(directed[:, 0] * n + directed[:, 1])) == len(directed), name
        assert d.center.shape == (1, 3) and d.scale.shape == (1,) and float(d.scale) > 0  # to undo the normalisation


def test_families_have_the_topology_they_promise(corpus):
    stats = {}
    for name, d in _meshes(corpus, "train"):
        stats[_family(name)] = surface_stats(d.face.t().numpy(), d.pos.shape[0])
    for closed in ("blob", "ellipsoid", "superquadric", "torus", "genus", "creature", "asiadragon"):
        assert stats[closed]["closed"], closed
    for name, d in _meshes(corpus, "train"):  # closed surfaces face outwards, as real meshes do
        if stats[_family(name)]["closed"]:
            v, f = d.pos.double().numpy(), d.face.t().numpy()
            assert np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() > 0, name
    for open_ in ("terrain", "cap", "tube", "hand"):
        assert stats[open_]["boundary_loops"] >= 1, open_
    assert stats["torus"]["genus"] == 1 and stats["genus"]["genus"] >= 1 and stats["blob"]["genus"] == 0
    rows = {r["family"]: r for r in corpus.family_table()}
    assert set(rows) == set(FAMILIES) and sum(sum(r["counts"].values()) for r in rows.values()) == 18
    assert rows["torus"]["genus"] == [1] and rows["terrain"]["closed"] == 0


def test_generation_is_seeded_splits_are_disjoint_and_meshes_do_not_depend_on_split_sizes(corpus, tmp_path):
    def key(d):
        return d.pos.numpy().tobytes() + d.face.numpy().tobytes()

    keys = {k: [key(d) for _, d in _meshes(corpus, k)] for k in ("train", "val", "test")}
    every = sum(keys.values(), [])
    assert len(set(every)) == len(every)  # no mesh twice, within or across splits
    fewer = GeneralMeshDataModule(cache_dir=str(tmp_path / "a"), **{**SMALL, "num_train": 11})
    fewer.setup()
    assert [key(d) for _, d in _meshes(fewer, "train")] == keys["train"][:11]  # same seed: same meshes
    assert [key(d) for _, d in _meshes(fewer, "val")] == keys["val"]
    other = GeneralMeshDataModule(cache_dir=str(tmp_path / "b"), seed=1, families=["torus", "terrain"],
                                  **{**SMALL, "num_train": 4, "num_val": 1, "num_test": 1})
    other.setup()
    names = [n for k in ("train", "val", "test") for n, _ in _meshes(other, k)]
    assert {_family(n) for n in names} == {"torus", "terrain"}
    assert not {key(d) for k in ("train", "val", "test") for _, d in _meshes(other, k)} & set(every)


def test_the_corpus_is_cached_and_reloaded(corpus):
    assert [c["built"] for c in corpus.cache_info] == [True]
    path = Path(corpus.cache_info[0]["path"])
    assert path.parent.name == "processed" and path.name.startswith("general-")
    again = GeneralMeshDataModule(cache_dir=str(path.parent.parent), **SMALL)
    again.setup()
    assert [c["built"] for c in again.cache_info] == [False]
    torch.testing.assert_close(again.splits["test"][2].pos, corpus.splits["test"][2].pos)
    assert again.splits["val"].names == corpus.splits["val"].names


def test_meshes_of_different_topologies_batch(corpus):
    batch = next(iter(DataLoader(corpus.splits["train"], batch_size=5, shuffle=False)))
    assert batch.num_graphs == 5 and batch.pos.shape[0] == int(batch.ptr[-1])
    assert int(batch.edge_index.max()) < batch.num_nodes and int(batch.face.max()) < batch.num_nodes
    assert bool((batch.edge_index[0][1:] >= batch.edge_index[0][:-1]).all())  # still sorted by row
    loader = corpus.train_dataloader()
    assert sum(b.num_graphs for b in loader) == 12  # drop_last with 12 meshes, batch 4: 3 full batches


def test_bad_arguments_are_refused():
    with pytest.raises(DataError, match="families"):
        GeneralMeshDataModule(families=["teapot"])
    with pytest.raises(DataError, match="max_vertices"):
        GeneralMeshDataModule(min_vertices=600, max_vertices=500)


def test_marching_tets_meshes_a_sphere_as_a_closed_genus_0_surface():
    x = np.linspace(-1.3, 1.3, 24)
    grid = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1)
    v, f = marching_tets(np.linalg.norm(grid, axis=-1) - 1, np.full(3, -1.3), x[1] - x[0])
    assert mesh_problems(v, f) == []
    assert surface_stats(f, len(v))["euler"] == 2 and np.allclose(np.linalg.norm(v, axis=1), 1, atol=0.02)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert ((n * v[f].mean(1)).sum(1) > 0).all()  # outward


def test_mesh_problems_names_what_is_wrong():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [5, 5, 5]], dtype=float)
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert mesh_problems(v[:4], f) == []
    assert any("unreferenced" in p for p in mesh_problems(v, f))
    flipped = f.copy()
    flipped[0] = flipped[0, [0, 2, 1]]
    assert any("orientation" in p for p in mesh_problems(v[:4], flipped))
    assert any("duplicated" in p for p in mesh_problems(v[:4], np.concatenate([f, f[:1, [1, 2, 0]]])))
    assert any("vertices < 10" in p for p in mesh_problems(v[:4], f, min_vertices=10))


def test_describe_reports_families_and_vertex_range(tmp_path, capsys):
    from lit_meshwm.cli import main

    code = main(["data", "describe", "--config", str(ROOT / "conf/general.yaml"), "--no-png",
                 f"--data.init_args.cache_dir={tmp_path}", "--data.init_args.num_train=11",
                 "--data.init_args.num_val=1", "--data.init_args.num_test=1", f"--data.init_args.min_vertices={LO}",
                 f"--data.init_args.max_vertices={HI}"])
    out = capsys.readouterr().out
    assert code == 0 and "PROCEDURAL corpus" in out and "train 11, val 1, test 1 (total 13)" in out
    assert "no: every mesh has its own topology" in out
    for family in FAMILIES:
        assert f"family    {family} " in out
    assert "family    torus        train 1, val 0, test 0; vertices" in out and "closed, genus 1;" in out


def test_fit_two_steps_on_the_general_corpus(tmp_path):
    from lit_meshwm.training.config import lightning_main

    tiny = {"num_bits": 8, "hidden_channels": 8, "num_blocks": 1}
    args = ["fit", "--config", str(ROOT / "conf/general.yaml"), "--trainer.accelerator=cpu", "--trainer.devices=1",
            "--trainer.logger=false", "--trainer.max_steps=2", "--trainer.limit_val_batches=1",
            "--trainer.num_sanity_val_steps=0", "--trainer.enable_checkpointing=false", "--trainer.callbacks=[]",
            f"--trainer.default_root_dir={tmp_path}", f"--data.init_args.cache_dir={tmp_path / 'cache'}",
            "--data.init_args.num_train=11", "--data.init_args.num_val=2", "--data.init_args.num_test=1",
            f"--data.init_args.min_vertices={LO}", f"--data.init_args.max_vertices={HI}",
            "--data.init_args.batch_size=4", "--model.init_args.embedder.init_args.num_agg_blocks=1"]
    for module in ("embedder", "extractor"):
        args += [f"--model.init_args.{module}.init_args.{k}={v}" for k, v in tiny.items()]
    cli = lightning_main(args)
    assert cli.trainer.state.finished and cli.trainer.global_step == 2
    assert cli.datamodule.data_source == "procedural" and cli.model.num_bits == 8


def _seamed_sphere(path, subdivisions=3):
    """An icosphere written with every face's corners as their own vertices (the seams of a UV-mapped OBJ)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    corners = sphere.vertices[sphere.faces].reshape(-1, 3)
    trimesh.Trimesh(corners, np.arange(len(corners)).reshape(-1, 3), process=False).export(path)


def test_real_files_join_the_training_split_alone_remeshed_and_turned(corpus, tmp_path):
    import trimesh

    real = tmp_path / "real"
    real.mkdir()
    _seamed_sphere(real / "sphere.obj")  # 642 vertices once its seams are merged
    trimesh.creation.torus(0.4, 0.15, major_sections=48, minor_sections=24).export(real / "torus.ply")  # 1152
    dm = GeneralMeshDataModule(cache_dir=str(tmp_path / "cache"), batch_size=4, real_root=str(real), num_real=4,
                               **SMALL)
    dm.setup()
    assert dm.data_source == "procedural+real" and dm.source_path == str(real)
    assert {k: len(v) for k, v in dm.splits.items()} == {"train": 16, "val": 3, "test": 3}
    for split in ("val", "test"):  # validation and test stay the procedural meshes they were
        for (n0, a), (n1, b) in zip(_meshes(corpus, split), _meshes(dm, split)):
            assert n0 == n1 and torch.equal(a.pos, b.pos)
    copies = [d for n, d in _meshes(dm, "train") if _family(n) == "real"]
    assert len(copies) == 4
    for i, d in enumerate(copies):
        n = d.pos.shape[0]
        source = 642 if i % 2 == 0 else 1152  # round-robin over the files sorted by name: sphere, torus
        assert LO <= n <= min(source, HI), (i, n)
        extent = d.pos.max(0).values - d.pos.min(0).values
        assert abs(float(extent.max()) - 1) < 1e-5  # the unit cube, as every other mesh
        faces = d.face.t().numpy()
        edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        assert (np.unique(edges[:, 0] * n + edges[:, 1], return_counts=True)[1] == 2).all()  # closed: seams merged
        assert mesh_problems(d.pos.numpy(), faces) == []  # decimation kept the surface whole and manifold
    # each copy is its file's shape: the sphere's vertices stay on a sphere; the torus's axis (its covariance's
    # least direction, z in the file) is turned away from z
    pos = copies[0].pos.double().numpy()
    radius = np.linalg.norm(pos - pos.mean(0), axis=1)
    assert radius.std() < 0.02 * radius.mean()
    axes = []
    for d in copies[1::2]:
        pos = d.pos.double().numpy()
        axis = np.linalg.eigh(np.cov(pos.T))[1][:, 0]
        axes.append(axis)
        assert abs(axis[2]) < 0.99
    assert abs(float(axes[0] @ axes[1])) < 0.99  # two copies, two poses
    from lit_meshwm.cli.describe import describe, format_report

    report = format_report(describe(dm), 0.0)
    assert f"PROCEDURAL corpus + copies of the REAL meshes in {real}" in report and "STAND-IN" not in report
    with pytest.raises(DataError, match="real_root and num_real"):
        GeneralMeshDataModule(real_root=str(real), **SMALL)
    with pytest.raises(Exception, match="no mesh files"):
        GeneralMeshDataModule(real_root=str(tmp_path / "cache"), num_real=2, **SMALL)
