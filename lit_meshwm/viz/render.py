"""Headless mesh rendering with a subprocess probe and fallbacks that never crash the caller.

Three renderers, tried in this order unless told otherwise:

1. ``"offscreen"``: Open3D's Filament ``OffscreenRenderer`` (needs a Vulkan driver such as Mesa's
   ``llvmpipe`` from ``mesa-vulkan-drivers``). Post-processing is switched off (14-16 s per frame
   otherwise).
2. ``"legacy"``: Open3D's legacy ``Visualizer(visible=False)``, which renders through EGL without
   Vulkan.
3. ``"matplotlib"``: an in-process painter's-algorithm rasteriser (one flat colour per face); always
   available, slower on big meshes and without smooth colour interpolation.

All three draw the same picture: a two-sided Lambert head-light shade is baked into the vertex
colours (:func:`shaded_colors`) and the meshes are drawn unlit, so a surface facing the camera
shows exactly its colour-bar colour whichever renderer ran.

Open3D aborts the whole process in C++ when its Vulkan driver is missing (not a Python exception),
and a second ``OffscreenRenderer`` in one process can render 20-50x slower or hang, so both Open3D
renderers run in a short-lived worker subprocess (``python -m lit_meshwm.viz.render --worker``).
The first successful (or failed) worker run is the probe: its outcome is cached per process and per
rendering environment, and a failing renderer is skipped with a logged warning naming the reason.
:func:`probe_renderer` runs that probe on a tiny scene explicitly.

Environment:
    ``LIT_MESHWM_RENDERER``: ``offscreen | legacy | matplotlib`` (or ``auto``): the renderer to try
    first; the ones after it in the order above remain fallbacks.
    ``LIT_MESHWM_RENDER_TIMEOUT``: seconds a worker may take (default 120).
    ``VK_ICD_FILENAMES=/nonexistent`` (and ``VK_DRIVER_FILES``) hides the Vulkan driver from the
    workers: the way to check the fallback on a machine that has one.
"""
from __future__ import annotations

import logging
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.geometry.mesh import vertex_normals_np

log = logging.getLogger(__name__)

RENDERERS: tuple[str, ...] = ("offscreen", "legacy", "matplotlib")
RENDERER_LABELS = {
    "offscreen": "Open3D OffscreenRenderer (Filament, post-processing off)",
    "legacy": "Open3D legacy Visualizer (EGL)",
    "matplotlib": "matplotlib (painter's algorithm)",
}
ENV_RENDERER = "LIT_MESHWM_RENDERER"
ENV_TIMEOUT = "LIT_MESHWM_RENDER_TIMEOUT"
# Variables that change what a worker can do: the probe cache is keyed on them.
_ENV_KEYS = ("VK_ICD_FILENAMES", "VK_DRIVER_FILES", "DISPLAY", "WAYLAND_DISPLAY", "EGL_PLATFORM",
             "LIBGL_ALWAYS_SOFTWARE", "MESA_LOADER_DRIVER_OVERRIDE", "XDG_RUNTIME_DIR")
_PROBES: dict[tuple, "ProbeResult"] = {}


class RendererError(MeshWMError):
    """An unknown renderer name or bad render arguments."""


@dataclass(frozen=True)
class Camera:
    """A perspective look-at camera.

    Args:
        center: ``(3,)`` point looked at.
        eye: ``(3,)`` camera position.
        up: ``(3,)`` up direction.
        fov_deg: vertical field of view in degrees.
    """

    center: tuple[float, float, float]
    eye: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_deg: float = 30.0

    def as_array(self) -> np.ndarray:
        """``(10,)`` float64: center, eye, up, fov (the worker's wire format)."""
        return np.array([*self.center, *self.eye, *self.up, self.fov_deg], dtype=np.float64)

    @staticmethod
    def from_array(a: np.ndarray) -> "Camera":
        a = np.asarray(a, dtype=np.float64)
        return Camera(tuple(a[0:3]), tuple(a[3:6]), tuple(a[6:9]), float(a[9]))

    def world_to_camera(self) -> np.ndarray:
        """``(4, 4)`` extrinsic in Open3D's pinhole convention (x right, y down, z forward)."""
        c, e, u = (np.asarray(v, dtype=np.float64) for v in (self.center, self.eye, self.up))
        fwd = c - e
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, u)
        if np.linalg.norm(right) < 1e-9:  # looking along ``up``: pick any perpendicular
            right = np.cross(fwd, [1.0, 0.0, 0.0] if abs(fwd[0]) < 0.9 else [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(fwd, right)
        rot = np.stack([right, down, fwd])  # (3, 3) rows = camera axes in world coordinates
        ext = np.eye(4)
        ext[:3, :3] = rot
        ext[:3, 3] = -rot @ e
        return ext

    def focal_px(self, height: int) -> float:
        """Focal length in pixels for an image ``height`` pixels tall."""
        return 0.5 * height / math.tan(math.radians(self.fov_deg) / 2)


def camera_for(
    verts: Union[np.ndarray, Sequence[np.ndarray]],
    azimuth: float = 30.0,
    elevation: float = 20.0,
    fov_deg: float = 30.0,
    up_axis: int = 1,
    margin: float = 1.08,
    aspect: float = 4 / 3,
) -> Camera:
    """A camera that frames the bounding sphere of ``verts`` (one ``(V, 3)`` array or several).

    Args:
        verts: ``(V, 3)`` vertices, or a list of them (framed together, same camera for all).
        azimuth: degrees around the up axis (0 = looking from +z for y-up).
        elevation: degrees above the horizontal plane.
        fov_deg: vertical field of view.
        up_axis: 0, 1 or 2: the world axis drawn upwards.
        margin: > 1 leaves room around the mesh.
        aspect: image width / height (a narrow image needs the camera further away).
    """
    pts = np.concatenate([np.asarray(v, dtype=np.float64).reshape(-1, 3) for v in
                          (verts if isinstance(verts, (list, tuple)) else [verts])])
    lo, hi = pts.min(0), pts.max(0)
    center = (lo + hi) / 2
    radius = float(np.linalg.norm(pts - center, axis=1).max()) or 1.0
    half = math.radians(fov_deg) / 2
    half = min(half, math.atan(math.tan(half) * aspect))  # the narrower of the two fields of view
    dist = margin * radius / math.sin(half)
    az, el = math.radians(azimuth), math.radians(elevation)
    up: np.ndarray = np.zeros(3)
    up[up_axis] = 1.0
    # (azimuth-0 direction, azimuth-90 direction) in the plane perpendicular to ``up``
    front, side = {0: ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]), 1: ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
                   2: ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0])}[up_axis]
    d = math.cos(el) * (math.cos(az) * np.array(front) + math.sin(az) * np.array(side)) + math.sin(el) * up
    eye = center + dist * d
    return Camera(tuple(center), tuple(eye), tuple(up), fov_deg)


@dataclass
class MeshView:
    """One mesh to draw: ``verts (V, 3)``, ``faces (F, 3)`` and per-vertex ``colors (V, 3)`` in [0, 1]."""

    verts: np.ndarray
    faces: np.ndarray
    colors: np.ndarray

    def __post_init__(self):
        self.verts = np.ascontiguousarray(self.verts, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)
        colors = np.asarray(self.colors, dtype=np.float64)
        if colors.ndim == 1:
            colors = np.broadcast_to(colors[:3], self.verts.shape)
        self.colors = np.ascontiguousarray(np.clip(colors[:, :3], 0.0, 1.0))
        if len(self.colors) != len(self.verts):
            raise RendererError(f"colors has {len(self.colors)} rows, verts {len(self.verts)}")

    def flat(self) -> "MeshView":
        """The same mesh with three vertices of its own per face, so every face is shaded by its own
        normal (flat shading: dents and folds show; colours stay per original vertex)."""
        corners = self.faces.reshape(-1)
        return MeshView(self.verts[corners], np.arange(len(corners)).reshape(-1, 3), self.colors[corners])


@dataclass
class ProbeResult:
    """Outcome of running a renderer's worker: ``ok``, a one-line ``reason`` when not, and seconds."""

    renderer: str
    ok: bool
    reason: str = ""
    seconds: float = 0.0


@dataclass
class RenderResult:
    """Rendered frames and how they were made.

    Attributes:
        images: one ``(H, W, 3)`` uint8 array per view.
        renderer: the renderer that produced them (``"offscreen" | "legacy" | "matplotlib"``).
        frame_seconds: seconds per frame inside the renderer (without start-up).
        total_seconds: wall time including the worker's start-up and any failed attempts.
        fallbacks: ``"name: reason"`` for each renderer tried before and failed.
    """

    images: list
    renderer: str
    frame_seconds: list = field(default_factory=list)
    total_seconds: float = 0.0
    fallbacks: list = field(default_factory=list)

    @property
    def label(self) -> str:
        return RENDERER_LABELS[self.renderer]


def _env_key() -> tuple:
    return tuple(os.environ.get(k) for k in _ENV_KEYS)


def renderer_order(preferred: Optional[str] = None) -> list[str]:
    """Renderers to try, in order: ``preferred`` (or ``$LIT_MESHWM_RENDERER``) first, then the
    later ones in :data:`RENDERERS` as fallbacks (``"matplotlib"`` is always last).

    Raises:
        RendererError: an unknown name.
    """
    name = preferred if preferred is not None else os.environ.get(ENV_RENDERER, "auto")
    name = (name or "auto").strip().lower()
    if name == "auto":
        return list(RENDERERS)
    if name not in RENDERERS:
        source = "renderer" if preferred is not None else f"${ENV_RENDERER}"
        raise RendererError(f"{source}={name!r}: unknown renderer (expected auto, {', '.join(RENDERERS)})")
    return list(RENDERERS[RENDERERS.index(name):])


def _timeout() -> float:
    try:
        return float(os.environ.get(ENV_TIMEOUT, "120"))
    except ValueError:
        raise RendererError(f"${ENV_TIMEOUT}={os.environ[ENV_TIMEOUT]!r}: not a number of seconds") from None


def _last_line(text: str) -> str:
    """The most informative line of a worker's output (Open3D prints a lot)."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    for key in ("reason:", "Error", "error", "what():", "failed", "Failed"):
        hits = [ln for ln in lines if key in ln]
        if hits:
            return hits[-1][:200]
    return lines[-1][:200] if lines else "no output"


def _worker_env() -> dict:
    """The caller's environment, with this package importable (a source checkout need not be installed)."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _run_worker(renderer: str, views: Sequence[MeshView], cameras: Sequence[Camera], width: int, height: int,
                timeout: float) -> tuple[Optional[list], list, str]:
    """Render in a subprocess; returns ``(images or None, frame_seconds, reason)``."""
    with tempfile.TemporaryDirectory(prefix="lit_meshwm_render_") as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        arrays: dict[str, Any] = {"size": np.array([width, height])}
        for i, (v, cam) in enumerate(zip(views, cameras)):
            arrays.update({f"v{i}": v.verts, f"f{i}": v.faces, f"c{i}": shaded_colors(v, cam),
                           f"cam{i}": cam.as_array()})
        np.savez(src, n=np.array(len(views)), **arrays)
        cmd = [sys.executable, "-m", "lit_meshwm.viz.render", "--worker", renderer, str(src), str(dst)]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=_worker_env())
        except subprocess.TimeoutExpired:
            return None, [], f"timed out after {timeout:.0f} s"
        if proc.returncode != 0 or not dst.is_file():
            how = f"signal {-proc.returncode}" if proc.returncode < 0 else f"exit {proc.returncode}"
            return None, [], f"worker {how}: {_last_line(proc.stdout + proc.stderr)}"
        with np.load(dst) as out:
            images = [out[f"img{i}"] for i in range(len(views))]
            frame_seconds = [float(t) for t in out["seconds"]]
    if all(img.size == 0 or int(img.max()) - int(img.min()) < 8 for img in images):  # a broken context
        return None, [], "blank frames (all pixels one colour)"
    return images, frame_seconds, ""


def _tiny_scene() -> tuple[MeshView, Camera]:
    verts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    view = MeshView(verts, faces, np.array([[0.8, 0.2, 0.2], [0.2, 0.8, 0.2], [0.2, 0.2, 0.8], [0.8, 0.8, 0.2]]))
    return view, camera_for(verts, aspect=64 / 48)


def probe_renderer(renderer: str, timeout: Optional[float] = None, use_cache: bool = True) -> ProbeResult:
    """Can ``renderer`` draw here? Runs its worker on a tetrahedron at 64x48 in a subprocess.

    The answer is cached for this process and the current rendering environment variables
    (``VK_ICD_FILENAMES``, ``DISPLAY``, ...); ``use_cache=False`` probes again.
    """
    if renderer not in RENDERERS:
        raise RendererError(f"renderer={renderer!r}: unknown renderer (expected one of {', '.join(RENDERERS)})")
    key = (renderer, _env_key())
    if use_cache and key in _PROBES:
        return _PROBES[key]
    t0 = time.perf_counter()
    if renderer == "matplotlib":
        result = ProbeResult(renderer, True, "", 0.0)
    else:
        view, cam = _tiny_scene()
        images, _, reason = _run_worker(renderer, [view], [cam], 64, 48, timeout or _timeout())
        result = ProbeResult(renderer, images is not None, reason, time.perf_counter() - t0)
    _PROBES[key] = result
    log.debug("probe %s: %s", renderer, "ok" if result.ok else result.reason)
    return result


def available_renderers() -> dict[str, ProbeResult]:
    """Probe every renderer (cached): ``{name: ProbeResult}``."""
    return {name: probe_renderer(name) for name in RENDERERS}


def clear_probe_cache() -> None:
    """Forget cached probe outcomes (e.g. after changing the environment of a long-lived process)."""
    _PROBES.clear()


def render_meshes(
    views: Sequence[MeshView],
    cameras: Union[Camera, Sequence[Camera]],
    width: int = 800,
    height: int = 600,
    renderer: Optional[str] = None,
    timeout: Optional[float] = None,
) -> RenderResult:
    """Render each view to an image with the first renderer that works (see the module docstring).

    Args:
        views: the meshes, one image each.
        cameras: one camera for all views or one per view.
        width, height: image size in pixels.
        renderer: ``"offscreen" | "legacy" | "matplotlib" | "auto"``; ``None`` reads
            ``$LIT_MESHWM_RENDERER`` (default ``auto``). Renderers after it remain fallbacks.
        timeout: seconds a worker may take (default ``$LIT_MESHWM_RENDER_TIMEOUT`` or 120).

    Returns:
        RenderResult: images ``(height, width, 3)`` uint8, the renderer used and timings.
    """
    views = list(views)
    cams = [cameras] * len(views) if isinstance(cameras, Camera) else list(cameras)
    if len(cams) != len(views):
        raise RendererError(f"{len(views)} views but {len(cams)} cameras")
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise RendererError(f"image size {width}x{height}: each side must be 16..8192 pixels")
    timeout = timeout or _timeout()
    t0 = time.perf_counter()
    fallbacks: list[str] = []
    images: Optional[list[np.ndarray]]
    for name in renderer_order(renderer):
        key = (name, _env_key())
        cached = _PROBES.get(key)
        if cached is not None and not cached.ok:
            fallbacks.append(f"{name}: {cached.reason}")
            continue
        if name == "matplotlib":
            t1 = time.perf_counter()
            images, secs = [], []
            for v, cam in zip(views, cams):
                ts = time.perf_counter()
                images.append(render_matplotlib(v, cam, width, height))
                secs.append(time.perf_counter() - ts)
            reason = ""
        else:
            t1 = time.perf_counter()
            images, secs, reason = _run_worker(name, views, cams, width, height, timeout)
        _PROBES[key] = ProbeResult(name, images is not None, reason, time.perf_counter() - t1)
        if images is None:
            log.warning("renderer %s unavailable (%s); falling back", name, reason)
            fallbacks.append(f"{name}: {reason}")
            continue
        result = RenderResult(images, name, secs, time.perf_counter() - t0, fallbacks)
        log.info("rendered %d frame(s) %dx%d with %s: %.3f s per frame (%.1f s in all)", len(images), width,
                 height, RENDERER_LABELS[name], float(np.mean(secs)) if secs else 0.0, result.total_seconds)
        return result
    raise RendererError("no renderer worked: " + "; ".join(fallbacks))  # unreachable: matplotlib is last


# -- shading (computed here, identical for every renderer) --------------------------------------------
LIGHT_AMBIENT = 0.4  # shade = ambient + (1 - ambient) * |n . l|, l = towards the camera (head light)


def shaded_colors(view: MeshView, camera: Camera) -> np.ndarray:
    """Per-vertex colours ``(V, 3)`` times a two-sided Lambert head-light shade.

    Baking the shading into the colours (and drawing them unlit) makes the three renderers agree,
    and a surface facing the camera shows exactly the colour-bar colour.
    """
    normal = vertex_normals_np(view.verts, view.faces)  # (V, 3)
    to_eye = np.asarray(camera.eye, dtype=np.float64) - view.verts  # (V, 3)
    to_eye /= np.maximum(np.linalg.norm(to_eye, axis=1, keepdims=True), 1e-30)
    shade = LIGHT_AMBIENT + (1 - LIGHT_AMBIENT) * np.abs((normal * to_eye).sum(1))  # (V,)
    return np.clip(view.colors * shade[:, None], 0.0, 1.0)


# -- matplotlib ----------------------------------------------------------------------------------------
def project(verts: np.ndarray, camera: Camera, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection: ``(V, 3)`` world -> ``(V, 2)`` pixel coordinates (x right, y down) and
    ``(V,)`` depth along the viewing direction."""
    ext = camera.world_to_camera()
    cam = verts @ ext[:3, :3].T + ext[:3, 3]  # (V, 3) camera coordinates
    z = np.maximum(cam[:, 2], 1e-9)  # (V,)
    f = camera.focal_px(height)
    px = np.stack([f * cam[:, 0] / z + width / 2, f * cam[:, 1] / z + height / 2], -1)  # (V, 2)
    return px, cam[:, 2]


def render_matplotlib(view: MeshView, camera: Camera, width: int = 800, height: int = 600) -> np.ndarray:
    """Draw ``view`` with matplotlib (Agg): faces sorted back to front (painter's algorithm), each
    filled with the mean of its vertices' :func:`shaded_colors`. Returns ``(height, width, 3)`` uint8."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    px, depth = project(view.verts, camera, width, height)
    tri = view.faces  # (F, 3)
    colour = shaded_colors(view, camera)[tri].mean(1)  # (F, 3) flat colour per face
    order = np.argsort(-depth[tri].mean(1), kind="stable")  # far faces first
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_axis_off()
    keep = order[depth[tri[order]].min(1) > 0]  # drop faces behind the camera
    coll = PolyCollection(px[tri[keep]], facecolors=np.clip(colour[keep], 0, 1), edgecolors=np.clip(colour[keep], 0, 1),
                          linewidths=0.25, antialiaseds=False)
    ax.add_collection(coll)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


# -- Open3D workers (run in a subprocess) ------------------------------------------------------------
def _o3d_mesh(o3d, verts, faces, colors):
    """A legacy ``TriangleMesh`` with vertex normals and colours (for the legacy Visualizer)."""
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(verts),
                                     o3d.utility.Vector3iVector(faces.astype(np.int32)))
    mesh.compute_vertex_normals()
    mesh.vertex_colors = o3d.utility.Vector3dVector(colors)
    return mesh


def _o3d_tensor_mesh(o3d, verts, faces, colors):
    """A tensor ``t.geometry.TriangleMesh`` for the Filament scene.

    Measured here (Mesa llvmpipe): the legacy-mesh upload path rendered some frames 20-100x slower
    (up to 80 s at 800x600) depending on unrelated allocations made before it, and meshes without
    colours always did; the tensor path with explicit normals and colours stayed at ~1 s.
    """
    legacy = _o3d_mesh(o3d, verts, faces, colors)
    mesh = o3d.t.geometry.TriangleMesh()
    mesh.vertex.positions = o3d.core.Tensor(np.ascontiguousarray(verts, dtype=np.float32))
    mesh.triangle.indices = o3d.core.Tensor(np.ascontiguousarray(faces, dtype=np.int32))
    mesh.vertex.normals = o3d.core.Tensor(np.asarray(legacy.vertex_normals, dtype=np.float32))
    mesh.vertex.colors = o3d.core.Tensor(np.ascontiguousarray(colors, dtype=np.float32))
    return mesh


def _worker_offscreen(o3d, views, cams, width, height):
    rendering = o3d.visualization.rendering
    r = rendering.OffscreenRenderer(width, height)
    r.scene.view.set_post_processing(False)
    r.scene.set_background([1.0, 1.0, 1.0, 1.0])
    mat = rendering.MaterialRecord()
    mat.shader = "defaultUnlit"  # shading is baked into the colours (see shaded_colors)
    images, secs = [], []
    for i, ((verts, faces, colors), cam) in enumerate(zip(views, cams)):
        r.scene.clear_geometry()
        r.scene.add_geometry(f"mesh{i}", _o3d_tensor_mesh(o3d, verts, faces, colors), mat)
        r.setup_camera(float(cam.fov_deg), list(cam.center), list(cam.eye), list(cam.up))
        t = time.perf_counter()
        images.append(np.asarray(r.render_to_image())[..., :3].copy())
        secs.append(time.perf_counter() - t)
    return images, secs


def _worker_legacy(o3d, views, cams, width, height):
    vis = o3d.visualization.Visualizer()
    if not vis.create_window(width=width, height=height, visible=False):
        raise RuntimeError("legacy Visualizer.create_window failed (no EGL/GL context)")
    opt = vis.get_render_option()
    opt.background_color = np.array([1.0, 1.0, 1.0])
    opt.mesh_show_back_face = True
    opt.light_on = False  # shading is baked into the colours (see shaded_colors)
    images, secs = [], []
    for (verts, faces, colors), cam in zip(views, cams):
        vis.clear_geometries()
        vis.add_geometry(_o3d_mesh(o3d, verts, faces, colors), reset_bounding_box=True)
        params = o3d.camera.PinholeCameraParameters()
        f = cam.focal_px(height)
        params.intrinsic = o3d.camera.PinholeCameraIntrinsic(width, height, f, f, width / 2 - 0.5, height / 2 - 0.5)
        params.extrinsic = cam.world_to_camera()
        vis.get_view_control().convert_from_pinhole_camera_parameters(params, allow_arbitrary=True)
        t = time.perf_counter()
        vis.poll_events()
        vis.update_renderer()
        img = np.asarray(vis.capture_screen_float_buffer(do_render=True))
        images.append((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)[..., :3])
        secs.append(time.perf_counter() - t)
    vis.destroy_window()
    return images, secs


def _worker_show(o3d, views, cams, width, height):
    """Interactive window (blocks until closed): the views side by side along x."""
    meshes, offset = [], 0.0
    for verts, faces, colors in views:
        lo, hi = verts.min(0), verts.max(0)
        mesh = _o3d_mesh(o3d, verts + np.array([offset - lo[0], 0.0, 0.0]), faces, colors)
        meshes.append(mesh)
        offset += (hi[0] - lo[0]) * 1.15
    o3d.visualization.draw_geometries(meshes, window_name="lit_meshwm", width=width, height=height,
                                      mesh_show_back_face=True)
    return [], []


def show_interactive(views: Sequence[MeshView], width: int = 1280, height: int = 720) -> bool:
    """Open an interactive Open3D window on the views (side by side) in a subprocess, so that a
    window system that fails in C++ cannot take the caller down. Blocks until the window is closed;
    returns whether it worked (a failure is logged)."""
    with tempfile.TemporaryDirectory(prefix="lit_meshwm_show_") as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        arrays: dict[str, Any] = {"size": np.array([width, height])}
        for i, v in enumerate(views):
            arrays.update({f"v{i}": v.verts, f"f{i}": v.faces, f"c{i}": v.colors,
                           f"cam{i}": camera_for(v.verts).as_array()})
        np.savez(src, n=np.array(len(views)), **arrays)
        proc = subprocess.run([sys.executable, "-m", "lit_meshwm.viz.render", "--worker", "show", str(src), str(dst)],
                              capture_output=True, text=True, env=_worker_env())
    if proc.returncode != 0:
        log.warning("interactive window failed (exit %s): %s", proc.returncode, _last_line(proc.stdout + proc.stderr))
        return False
    return True


def _worker_main(argv: list[str]) -> int:
    renderer, src, dst = argv
    import open3d as o3d

    with np.load(src) as data:
        n = int(data["n"])
        width, height = (int(x) for x in data["size"])
        views = [(data[f"v{i}"], data[f"f{i}"], data[f"c{i}"]) for i in range(n)]
        cams = [Camera.from_array(data[f"cam{i}"]) for i in range(n)]
    fn = {"offscreen": _worker_offscreen, "legacy": _worker_legacy, "show": _worker_show}[renderer]
    images, secs = fn(o3d, views, cams, width, height)
    np.savez(dst, seconds=np.array(secs), **{f"img{i}": img for i, img in enumerate(images)})
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 5 and sys.argv[1] == "--worker":
        sys.exit(_worker_main(sys.argv[2:]))
    sys.exit("usage: python -m lit_meshwm.viz.render --worker {offscreen,legacy,show} IN.npz OUT.npz")
