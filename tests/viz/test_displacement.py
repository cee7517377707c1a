"""Displacement colormaps: numbers, colours, the PNG, the PLY, renderer fallbacks and the callback."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from matplotlib import colormaps

from lit_meshwm.viz.displacement import (
    DisplacementError,
    displacement_colors,
    displacement_figure,
    show_meshes,
    vertex_displacement,
    write_displacement_ply,
)
from lit_meshwm.viz.render import Camera, MeshView, RendererError, probe_renderer, render_meshes, renderer_order

HIDDEN_VULKAN = {"VK_ICD_FILENAMES": "/nonexistent/icd.json", "VK_DRIVER_FILES": "/nonexistent/icd.json"}


@pytest.fixture
def sphere():
    m = trimesh.creation.icosphere(2)  # 162 vertices, radius 1
    return np.asarray(m.vertices), np.asarray(m.faces)


@pytest.fixture
def bumped(sphere):
    """The sphere pushed out along +x: displacement 0 on the -x side, 0.02 at the +x pole."""
    verts, faces = sphere
    amount = 0.01 * (1 + verts[:, 0])  # (V,) in [0, 0.02]
    return verts, faces, verts + amount[:, None] * verts, amount


@pytest.fixture
def mpl(monkeypatch):
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "matplotlib")


def test_vertex_displacement_is_the_per_vertex_l2_distance():
    a = np.zeros((3, 3))
    b = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [1.0, 2.0, 2.0]])
    np.testing.assert_allclose(vertex_displacement(a, b), [5.0, 0.0, 3.0])


def test_different_vertex_counts_are_refused_naming_both_meshes():
    with pytest.raises(DisplacementError, match=r"wm\.obj: has 2 vertices but orig\.obj has 3"):
        vertex_displacement(np.zeros((3, 3)), np.zeros((2, 3)), names=("orig.obj", "wm.obj"))


def test_colours_run_from_the_bottom_to_the_top_of_the_colormap(bumped):
    *_, amount = bumped
    rgb = displacement_colors(amount)
    np.testing.assert_allclose(rgb[amount.argmin()], colormaps["viridis"](0.0)[:3], atol=1e-6)
    np.testing.assert_allclose(rgb[amount.argmax()], colormaps["viridis"](1.0)[:3], atol=1e-6)
    # a fixed vmax puts the largest displacement half-way up
    half = displacement_colors(amount, vmax=2 * amount.max())
    np.testing.assert_allclose(half[amount.argmax()], colormaps["viridis"](0.5)[:3], atol=1e-6)


def test_zero_displacement_still_gets_a_colour_scale():
    rgb = displacement_colors(np.zeros(4))
    assert np.isfinite(rgb).all()


def test_figure_shows_the_mesh_in_colormap_colours_and_a_colour_bar_in_mesh_units(tmp_path, bumped, mpl):
    verts, faces, verts_w, amount = bumped
    res = displacement_figure(verts, faces, verts_w, out=tmp_path / "fig.png", width=320, height=240, azimuth=90,
                              elevation=0)
    assert res.renderer == "matplotlib" and res.png.is_file()
    np.testing.assert_allclose(res.displacement, amount * 1.0, rtol=1e-9)  # |amount * v|, |v| = 1
    assert res.vmax == pytest.approx(amount.max())
    img = res.image.astype(float) / 255
    yellow = np.array(colormaps["viridis"](1.0)[:3])  # +x pole faces the camera at azimuth 90
    purple = np.array(colormaps["viridis"](0.0)[:3])  # the colour bar's bottom
    assert (np.abs(img - yellow).max(-1) < 0.12).sum() > 200
    assert (np.abs(img - purple).max(-1) < 0.05).sum() > 100
    grey = np.abs(img - 0.72).max(-1) < 0.1  # the watermarked panel
    assert grey.sum() > 2000
    import matplotlib.image

    assert matplotlib.image.imread(res.png).shape[:2] == res.image.shape[:2]


def test_attacked_copy_with_another_topology_gets_its_own_panel(bumped, mpl):
    verts, faces, verts_w, _ = bumped
    small = trimesh.creation.icosphere(1)
    two = displacement_figure(verts, faces, verts_w, width=160, height=120)
    three = displacement_figure(verts, faces, verts_w, (small.vertices, small.faces), width=160, height=120)
    assert three.image.shape[1] > two.image.shape[1] * 1.3


def test_flat_view_gives_each_face_its_own_vertices_and_a_before_panel_is_drawn(sphere, bumped, mpl):
    verts, faces = sphere
    colours = np.random.default_rng(0).random((len(verts), 3))
    flat = MeshView(verts, faces, colours).flat()
    assert flat.faces.shape == faces.shape and len(flat.verts) == 3 * len(faces)
    np.testing.assert_array_equal(flat.verts[flat.faces], verts[faces])  # the same triangles
    np.testing.assert_array_equal(flat.colors[flat.faces], colours[faces])  # each corner keeps its colour
    v, f, verts_w, _ = bumped
    two = displacement_figure(v, f, verts_w, width=160, height=120, flat=True)
    three = displacement_figure(v, f, verts_w, width=160, height=120, flat=True, show_original=True)
    assert three.image.shape[1] > two.image.shape[1] * 1.3


def test_ply_keeps_the_vertices_and_stores_colours_and_the_displacement(tmp_path, bumped):
    verts, faces, verts_w, amount = bumped
    path = write_displacement_ply(tmp_path / "d.ply", verts, faces, amount)
    mesh = trimesh.load(path, process=False)
    np.testing.assert_allclose(mesh.vertices, verts, atol=1e-6)
    np.testing.assert_array_equal(mesh.faces, faces)
    expected = np.round(displacement_colors(amount) * 255)
    np.testing.assert_array_equal(mesh.visual.vertex_colors[:, :3], expected)
    header = path.read_bytes()[:400].decode("latin-1")
    assert "property float quality" in header and "property uchar red" in header
    import open3d as o3d

    assert o3d.io.read_triangle_mesh(str(path)).has_vertex_colors()


def test_renderer_order_follows_the_environment_and_rejects_unknown_names(monkeypatch):
    monkeypatch.delenv("LIT_MESHWM_RENDERER", raising=False)
    assert renderer_order() == ["offscreen", "legacy", "matplotlib"]
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "legacy")
    assert renderer_order() == ["legacy", "matplotlib"]
    assert renderer_order("matplotlib") == ["matplotlib"]
    monkeypatch.setenv("LIT_MESHWM_RENDERER", "vulkan")
    with pytest.raises(RendererError, match="LIT_MESHWM_RENDERER='vulkan'"):
        renderer_order()


def _quad():
    verts = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    return MeshView(verts, np.array([[0, 1, 2], [0, 2, 3]]), np.array([0.5, 0.25, 0.75])), \
        Camera((0.0, 0.0, 0.0), (0.0, 0.0, 5.0), (0.0, 1.0, 0.0), 30.0)


@pytest.mark.parametrize("name", ["offscreen", "legacy", "matplotlib"])
def test_every_working_renderer_draws_the_colour_it_was_given(name):
    view, cam = _quad()
    res = render_meshes([view], cam, 64, 48, renderer=name)  # falls back when ``name`` cannot render
    if res.renderer != name:
        pytest.skip(f"{name} cannot render here: {res.fallbacks[0]}")
    assert res.images[0].shape == (48, 64, 3)
    centre = res.images[0][24, 32].astype(float)
    np.testing.assert_allclose(centre, np.array([0.5, 0.25, 0.75]) * 255, atol=8)  # shade ~0.98 at the centre
    assert (res.images[0][0, 0] > 245).all()  # white background


def test_hidden_vulkan_driver_makes_the_offscreen_probe_fail_and_the_fallback_still_draws(monkeypatch):
    visible = probe_renderer("offscreen")
    for k, v in HIDDEN_VULKAN.items():
        monkeypatch.setenv(k, v)
    monkeypatch.delenv("LIT_MESHWM_RENDERER", raising=False)
    hidden = probe_renderer("offscreen", use_cache=False)
    assert not hidden.ok and hidden.reason
    view, cam = _quad()
    res = render_meshes([view], cam, 64, 48)
    assert res.renderer in ("legacy", "matplotlib")
    assert res.fallbacks and res.fallbacks[0].startswith("offscreen:")
    assert res.images[0].std() > 10
    if not visible.ok:
        pytest.skip(f"offscreen cannot render here even with the driver visible: {visible.reason}")


@pytest.mark.parametrize("display", [None, ":97"])
def test_show_is_skipped_without_a_reachable_display(monkeypatch, bumped, display):
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if display is None:
        monkeypatch.delenv("DISPLAY", raising=False)
    else:  # set but no X server: Open3D would fall back to EGL and wait for events forever
        if Path("/tmp/.X11-unix/X97").exists():
            pytest.skip("an X server runs on :97")
        monkeypatch.setenv("DISPLAY", display)
    verts, faces, *_ = bumped
    assert show_meshes([MeshView(verts, faces, np.array([0.5, 0.5, 0.5]))]) is False


# -- the training callback ---------------------------------------------------------------------------
class _FakeWandb:
    def __init__(self):
        self.calls = []

    def log_image(self, key, images, step=None, caption=None):
        self.calls.append((key, len(images), step, caption))


class _FakeTensorBoard:
    def __init__(self):
        self.calls = []
        self.experiment = SimpleNamespace(add_image=lambda tag, img, step, dataformats: self.calls.append(
            (tag, img.shape, step, dataformats)))


def test_snapshot_images_go_to_log_image_add_image_or_png_files(tmp_path):
    from lit_meshwm.viz.callback import DisplacementSnapshot

    cb = DisplacementSnapshot(every_n_epochs=1, num_meshes=2)
    wandb, tb = _FakeWandb(), _FakeTensorBoard()
    csv = SimpleNamespace(log_dir=str(tmp_path / "csv"))
    trainer = SimpleNamespace(loggers=[wandb, tb, csv], global_step=7, current_epoch=3, default_root_dir=str(tmp_path))
    images = [np.zeros((20, 30, 3), np.uint8), np.full((20, 30, 3), 200, np.uint8)]
    cb._log_images(trainer, images, ["a", "b"])
    assert wandb.calls == [("val/displacement", 2, 7, ["a", "b"])]
    assert tb.calls == [("val/displacement/0", (20, 30, 3), 7, "HWC"), ("val/displacement/1", (20, 30, 3), 7, "HWC")]
    assert [p.name for p in cb.last_paths] == ["epoch=003-mesh=0.png", "epoch=003-mesh=1.png"]
    assert all(p.parent == tmp_path / "csv" / "displacement" and p.is_file() for p in cb.last_paths)


@pytest.mark.filterwarnings("ignore:.*not possible to safely dump to YAML.*:UserWarning")
def test_snapshot_callback_logs_colormaps_during_a_tiny_fit(tmp_path, mpl):
    import lightning.pytorch as pl
    from lightning.pytorch.loggers import CSVLogger

    from lit_meshwm.data import SyntheticMeshDataModule
    from lit_meshwm.models import MeshEmbedder, MeshExtractor
    from lit_meshwm.training.system import LitMeshWatermark
    from lit_meshwm.viz.callback import DisplacementSnapshot

    model = LitMeshWatermark(MeshEmbedder(num_bits=8, hidden_channels=8, num_blocks=1, num_agg_blocks=1),
                             MeshExtractor(num_bits=8, hidden_channels=8, num_blocks=1))
    data = SyntheticMeshDataModule(subdivisions=1, num_train=4, num_val=2, num_test=2, batch_size=2)
    cb = DisplacementSnapshot(every_n_epochs=1, num_meshes=2, width=120, height=90)
    trainer = pl.Trainer(accelerator="cpu", max_epochs=1, limit_train_batches=1, limit_val_batches=1,
                         logger=CSVLogger(tmp_path), callbacks=[cb], enable_checkpointing=False,
                         enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0)
    trainer.fit(model, data)
    assert cb.last_renderer == "matplotlib"
    assert len(cb.last_paths) == 2 and all(Path(p).is_file() for p in cb.last_paths)
    assert Path(trainer.logger.log_dir) in cb.last_paths[0].parents
