"""Per-vertex displacement colormaps: where did the watermark move the surface, and by how much?

The picture of the paper's Fig. "Colormaps of per vertex Euclidean modification": the original mesh
coloured by ``||v_w - v||_2`` (same vertex order in both meshes), with a colour bar in the mesh's own
units (the files' units; nothing is normalised), optionally next to the watermarked and an attacked
copy drawn in neutral grey. Outputs a PNG (rendered headless, see :mod:`lit_meshwm.viz.render`), a
vertex-coloured PLY (colours plus the displacement as the vertex property ``quality``, which
MeshLab shows as a scalar field), and an interactive Open3D window.
"""
from __future__ import annotations

import logging
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.geometry.mesh import merge_by_position
from lit_meshwm.io import atomic_write, load_trimesh
from lit_meshwm.viz.render import RENDERER_LABELS, MeshView, camera_for, render_meshes, show_interactive

log = logging.getLogger(__name__)

PathLike = Union[str, os.PathLike]
GREY = (0.72, 0.72, 0.72)
DEFAULT_CMAP = "viridis"


class DisplacementError(MeshWMError):
    """Meshes that cannot be compared vertex by vertex (different vertex counts, bad arrays)."""


@dataclass
class DisplacementResult:
    """What :func:`displacement_figure` made.

    Attributes:
        displacement: ``(V,)`` per-vertex l2 displacement in the mesh's units.
        image: ``(H, W, 3)`` uint8 composed figure (panels + colour bar).
        renderer: ``"offscreen" | "legacy" | "matplotlib"``: what drew the meshes.
        frame_seconds: render time per panel (seconds, without the renderer's start-up).
        render_seconds: wall time of the rendering step including start-up and fallbacks.
        fallbacks: ``"renderer: reason"`` for each renderer that failed before ``renderer``.
        png, ply: the files written (``None`` when not asked for).
        vmax: the top of the colour scale.
    """

    displacement: np.ndarray
    image: np.ndarray
    renderer: str
    frame_seconds: list = field(default_factory=list)
    render_seconds: float = 0.0
    fallbacks: list = field(default_factory=list)
    png: Optional[Path] = None
    ply: Optional[Path] = None
    vmax: float = 0.0

    @property
    def stats(self) -> dict:
        """``max``, ``mean`` and ``rms`` of the displacement, in the mesh's units."""
        d = self.displacement
        return {"max": float(d.max()), "mean": float(d.mean()), "rms": float(np.sqrt((d ** 2).mean()))}


def _as_verts(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise DisplacementError(f"{name}: expected (V, 3) vertices, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise DisplacementError(f"{name}: NaN or infinite coordinates")
    return a


def vertex_displacement(original: np.ndarray, watermarked: np.ndarray,
                        names: tuple[str, str] = ("original", "watermarked")) -> np.ndarray:
    """Per-vertex l2 displacement ``||watermarked_i - original_i||`` ``(V,)``.

    Args:
        original: ``(V, 3)`` vertices.
        watermarked: ``(V, 3)`` vertices in the same order.
        names: how to call the two meshes in error messages (e.g. their file names).

    Raises:
        DisplacementError: different vertex counts (the watermark keeps the connectivity, so a
            different count means another mesh or a topology-changing attack), or bad arrays.
    """
    a, b = _as_verts(original, names[0]), _as_verts(watermarked, names[1])
    if len(a) != len(b):
        raise DisplacementError(
            f"{names[1]}: has {len(b)} vertices but {names[0]} has {len(a)}; the displacement needs the "
            "same vertices in the same order (was the file re-meshed or re-ordered?)")
    return np.linalg.norm(b - a, axis=1)


def displacement_colors(displacement: np.ndarray, vmax: Optional[float] = None, cmap: str = DEFAULT_CMAP,
                        vmin: float = 0.0) -> np.ndarray:
    """Map ``(V,)`` displacements to ``(V, 3)`` RGB in [0, 1] on ``[vmin, vmax]`` (``vmax`` default:
    the largest displacement)."""
    from matplotlib import colormaps

    norm = _norm(displacement, vmax, vmin)
    return colormaps[cmap](norm(np.asarray(displacement, dtype=np.float64)))[:, :3]


def _norm(displacement, vmax, vmin=0.0):
    from matplotlib.colors import Normalize

    top = float(np.max(displacement)) if vmax is None else float(vmax)
    if not top > vmin:  # an all-zero displacement still needs a scale
        top = vmin + 1.0 if top == vmin == 0.0 else max(top, vmin) * (1 + 1e-6) + 1e-12
    return Normalize(vmin=vmin, vmax=top, clip=True)


def write_displacement_ply(path: PathLike, verts: np.ndarray, faces: np.ndarray, displacement: np.ndarray,
                           vmax: Optional[float] = None, cmap: str = DEFAULT_CMAP) -> Path:
    """Write the original mesh with displacement colours as a binary PLY (atomic).

    Vertices keep the files' coordinates and order; colours are ``uchar red, green, blue, alpha``
    and the raw displacement is the float vertex property ``quality``.
    """
    import trimesh

    rgb = displacement_colors(displacement, vmax, cmap)
    rgba = np.concatenate([np.round(rgb * 255), np.full((len(rgb), 1), 255)], 1).astype(np.uint8)
    mesh = trimesh.Trimesh(np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64),
                           vertex_colors=rgba, process=False)
    mesh.vertex_attributes["quality"] = np.asarray(displacement, dtype=np.float32)
    data = mesh.export(file_type="ply", include_attributes=True)
    assert isinstance(data, bytes)  # a binary PLY
    return atomic_write(path, lambda tmp: Path(tmp).write_bytes(data), suffix=".ply")


def crop_to_content(images: Sequence[np.ndarray], pad: int = 12, background: int = 250) -> list:
    """Crop every image to the union of their non-background boxes (the same crop for all, so the
    panels keep a common scale)."""
    masks = [(img < background).any(-1) for img in images]  # (H, W) each
    union = np.logical_or.reduce(masks) if len({m.shape for m in masks}) == 1 else None
    if union is None or not union.any():
        return list(images)
    rows, cols = np.flatnonzero(union.any(1)), np.flatnonzero(union.any(0))
    r0, r1 = max(rows[0] - pad, 0), min(rows[-1] + pad + 1, union.shape[0])
    c0, c1 = max(cols[0] - pad, 0), min(cols[-1] + pad + 1, union.shape[1])
    return [img[r0:r1, c0:c1] for img in images]


def compose_figure(
    images: Sequence[np.ndarray],
    titles: Sequence[str],
    displacement: np.ndarray,
    vmax: Optional[float] = None,
    cmap: str = DEFAULT_CMAP,
    units: str = "mesh units",
    title: Optional[str] = None,
    footer: Optional[str] = None,
    dpi: int = 100,
):
    """Lay rendered panels side by side with a colour bar (matplotlib); returns the Figure.

    The colour bar is on the right, labelled with the displacement in ``units``; ``vmax`` fixes the
    top of the scale (to compare figures), otherwise it is the largest displacement.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.figure import Figure
    from matplotlib.ticker import ScalarFormatter

    widths = [max(img.shape[1], 200) for img in images]  # narrow crops still leave room for the title
    height = max(max(img.shape[0] for img in images), 220)
    title_lines = 0 if not title else 1 + len(title) // max(30, int((sum(widths) + 140) / 9))
    fig = Figure(figsize=(sum(widths) / dpi + 1.4, height / dpi + 0.75 + 0.22 * title_lines), dpi=dpi,
                 facecolor="white", layout="constrained")
    axes = fig.subplots(1, len(images) + 1, width_ratios=[*widths, 0.045 * sum(widths) / len(widths)])
    for ax, img, name in zip(axes[:-1], images, titles):
        ax.imshow(img, interpolation="antialiased")
        ax.set_axis_off()
        ax.set_title(name, fontsize=10)
    sm = ScalarMappable(norm=_norm(displacement, vmax), cmap=cmap)
    cbar = fig.colorbar(sm, cax=axes[-1])
    cbar.set_label(f"displacement ‖v_w − v‖₂ ({units})", fontsize=9)
    assert isinstance(cbar.formatter, ScalarFormatter)  # a linear Normalize gets matplotlib's ScalarFormatter
    cbar.formatter.set_powerlimits((-2, 3))
    cbar.ax.tick_params(labelsize=8)
    cbar.update_ticks()
    if title:
        import textwrap

        fig.suptitle(textwrap.fill(title, width=max(30, int(fig.get_figwidth() * dpi / 9))), fontsize=10.5)
    if footer:
        fig.supxlabel(footer, fontsize=7, color="0.4", x=0.01, ha="left")
    return fig


def figure_to_array(fig) -> np.ndarray:
    """``(H, W, 3)`` uint8 pixels of a matplotlib Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def displacement_figure(
    verts: np.ndarray,
    faces: np.ndarray,
    verts_w: np.ndarray,
    attacked: Optional[tuple[np.ndarray, np.ndarray]] = None,
    out: Optional[PathLike] = None,
    ply: Optional[PathLike] = None,
    *,
    show_watermarked: bool = True,
    show_original: bool = False,
    title: Optional[str] = None,
    attacked_title: str = "attacked",
    cmap: str = DEFAULT_CMAP,
    vmax: Optional[float] = None,
    units: str = "mesh units",
    width: int = 800,
    height: int = 600,
    renderer: Optional[str] = None,
    azimuth: float = 30.0,
    elevation: float = 20.0,
    up_axis: int = 1,
    names: tuple[str, str] = ("original", "watermarked"),
    flat: bool = False,
) -> DisplacementResult:
    """The displacement colormap of a watermarked mesh, rendered headless.

    Args:
        verts: ``(V, 3)`` original vertices (the files' units).
        faces: ``(F, 3)`` faces of the original mesh.
        verts_w: ``(V, 3)`` watermarked vertices, same order.
        attacked: optional ``(verts (V', 3), faces (F', 3))`` of an attacked copy (any topology),
            drawn in grey as a third panel.
        out: PNG path to write (atomic); ``None`` = only return the image.
        ply: vertex-coloured PLY path to write (see :func:`write_displacement_ply`).
        show_watermarked: draw the watermarked mesh (grey) next to the coloured original.
        show_original: also draw the original in grey before it (a before / after pair).
        title: figure title (default: the displacement statistics).
        cmap: a matplotlib colormap name.
        vmax: top of the colour scale (default: the largest displacement).
        units: the unit name on the colour bar.
        width, height: pixels per panel (keep it modest: software rendering).
        renderer: ``"offscreen" | "legacy" | "matplotlib" | "auto"`` (default ``$LIT_MESHWM_RENDERER``
            or auto; see :mod:`lit_meshwm.viz.render`).
        azimuth, elevation, up_axis: the view (same camera for every panel).
        names: the two meshes' names for error messages.
        flat: shade every face by its own normal (:meth:`MeshView.flat`) instead of smoothly.

    Returns:
        DisplacementResult: the displacement, the image, which renderer drew it and timings.
    """
    disp = vertex_displacement(verts, verts_w, names)  # (V,)
    faces = np.asarray(faces, dtype=np.int64)
    verts, verts_w = np.asarray(verts, dtype=np.float64), np.asarray(verts_w, dtype=np.float64)
    if faces.ndim != 2 or faces.shape[1] != 3 or (faces.size and (faces.min() < 0 or faces.max() >= len(verts))):
        raise DisplacementError(f"{names[0]}: faces must be (F, 3) indices into its {len(verts)} vertices")
    if cmap not in _colormap_names():
        raise DisplacementError(f"cmap={cmap!r}: not a matplotlib colormap (try viridis, magma, turbo)")
    views = [MeshView(verts, faces, displacement_colors(disp, vmax, cmap))]
    titles = ["original: displacement"]
    frame = [verts]
    if show_original:
        views.append(MeshView(verts, faces, np.array(GREY)))
        titles.append("original")
    if show_watermarked:
        views.append(MeshView(verts_w, faces, np.array(GREY)))
        titles.append("watermarked")
        frame.append(verts_w)
    if attacked is not None:
        va = _as_verts(attacked[0], attacked_title)
        views.append(MeshView(va, np.asarray(attacked[1], dtype=np.int64), np.array(GREY)))
        titles.append(attacked_title)
        frame.append(va)
    cam = camera_for(frame, azimuth=azimuth, elevation=elevation, up_axis=up_axis, aspect=width / height)
    rendered = render_meshes([v.flat() for v in views] if flat else views, cam, width, height, renderer=renderer)
    stats = {"max": disp.max(), "mean": disp.mean(), "rms": np.sqrt((disp ** 2).mean())}
    if title is None:
        title = (f"Per-vertex displacement ({units}): max {stats['max']:.3g}, mean {stats['mean']:.3g}, "
                 f"RMS {stats['rms']:.3g}; {len(verts)} vertices")
    footer = f"rendered with {RENDERER_LABELS[rendered.renderer]}"
    if rendered.fallbacks:
        footer += " (fallback: " + "; ".join(f.split(":")[0] + " unavailable" for f in rendered.fallbacks) + ")"
    fig = compose_figure(crop_to_content(rendered.images), titles, disp, vmax, cmap, units, title, footer)
    image = figure_to_array(fig)
    result = DisplacementResult(disp, image, rendered.renderer, rendered.frame_seconds, rendered.total_seconds,
                                rendered.fallbacks, vmax=float(_norm(disp, vmax).vmax))
    if out is not None:
        result.png = atomic_write(out, lambda tmp: fig.savefig(tmp, format="png", dpi=fig.dpi), suffix=".png")
        log.info("wrote %s (%s)", result.png, footer)
    if ply is not None:
        result.ply = write_displacement_ply(ply, verts, faces, disp, vmax, cmap)
        log.info("wrote %s (vertex colours + 'quality' = displacement)", result.ply)
    return result


def _colormap_names() -> set:
    from matplotlib import colormaps

    return set(colormaps)


def has_display() -> bool:
    """Is there a reachable window system (an X server socket for ``$DISPLAY`` or a Wayland socket)?

    Checked before opening a window because Open3D, given an unreachable ``$DISPLAY``, falls back to
    headless EGL and then waits for window events forever.
    """
    if not sys.platform.startswith("linux"):
        return True
    wayland = os.environ.get("WAYLAND_DISPLAY")
    if wayland:
        runtime = Path(os.environ.get("XDG_RUNTIME_DIR", "/nonexistent"))
        sock = Path(wayland) if os.path.isabs(wayland) else runtime / wayland
        if sock.exists():
            return True
    display = os.environ.get("DISPLAY", "")
    if ":" not in display:
        return False
    host, _, rest = display.rpartition(":")
    try:
        number = int(rest.split(".")[0])
    except ValueError:
        return False
    if host in ("", "unix"):
        return Path(f"/tmp/.X11-unix/X{number}").exists()
    import socket

    try:
        socket.create_connection((host, 6000 + number), timeout=1.0).close()
        return True
    except OSError:
        return False


def show_meshes(views: Sequence[MeshView], width: int = 1280, height: int = 720) -> bool:
    """Open an interactive Open3D window with the views side by side (left to right).

    Returns ``False`` (with a logged warning) instead of opening anything when there is no display,
    or when the window fails (it runs in a subprocess: see :func:`lit_meshwm.viz.render.show_interactive`);
    blocks until the window is closed otherwise.
    """
    if not has_display():
        log.warning("--show: no reachable display ($DISPLAY / $WAYLAND_DISPLAY); skipping the interactive window")
        return False

    return show_interactive(views, width, height)


def load_vertices_faces(path: PathLike) -> tuple[np.ndarray, np.ndarray]:
    """``(V, 3)`` vertices (file units, file order) and ``(F, 3)`` faces of a mesh file (validated)."""
    mesh = load_trimesh(path)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def _close_seams(verts: np.ndarray, verts_w: np.ndarray, faces: np.ndarray):
    """Merge the copies trimesh makes of a vertex at a UV seam (same position in the original).

    A file vertex then counts once in the statistics and the title, as in the file.
    """
    merged, inverse = merge_by_position(verts)
    if len(merged) == len(verts):
        return verts, verts_w, faces
    first = np.full(len(merged), -1, dtype=np.int64)
    first[inverse[::-1]] = np.arange(len(verts))[::-1]  # each position's first copy
    return merged, verts_w[first], inverse[faces]


def displacement_from_files(
    original: PathLike,
    watermarked: PathLike,
    out: Optional[PathLike] = None,
    attacked: Optional[PathLike] = None,
    ply: Optional[PathLike] = None,
    show: bool = False,
    **kwargs,
) -> DisplacementResult:
    """:func:`displacement_figure` on mesh files (vertex order as stored; see ``load_trimesh``).

    ``show=True`` also opens the interactive window (skipped with a warning when headless).
    Other keyword arguments go to :func:`displacement_figure`.
    """
    t0 = time.perf_counter()
    verts, faces = load_vertices_faces(original)
    verts_w, faces_w = load_vertices_faces(watermarked)
    names = (str(original), str(watermarked))
    vertex_displacement(verts, verts_w, names)  # fail early with the file names
    if faces_w.shape != faces.shape or not np.array_equal(faces_w, faces):
        log.warning("%s: faces differ from %s; drawing both with the original's faces", watermarked, original)
    verts, verts_w, faces = _close_seams(verts, verts_w, faces)
    atk = None
    if attacked is not None:
        atk = load_vertices_faces(attacked)
        kwargs.setdefault("attacked_title", f"attacked ({Path(attacked).name})")
    result = displacement_figure(verts, faces, verts_w, atk, out=out, ply=ply, names=names, **kwargs)
    log.debug("displacement_from_files took %.2f s", time.perf_counter() - t0)
    if show:
        views = [MeshView(verts, faces, displacement_colors(result.displacement, kwargs.get("vmax"),
                                                            kwargs.get("cmap", DEFAULT_CMAP))),
                 MeshView(verts_w, faces, np.array(GREY))]
        if atk is not None:
            views.append(MeshView(atk[0], atk[1], np.array(GREY)))
        show_meshes(views)
    return result


__all__ = [
    "DisplacementError",
    "DisplacementResult",
    "compose_figure",
    "displacement_colors",
    "displacement_figure",
    "displacement_from_files",
    "figure_to_array",
    "has_display",
    "load_vertices_faces",
    "show_meshes",
    "vertex_displacement",
    "write_displacement_ply",
]
