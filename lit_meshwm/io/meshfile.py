"""A mesh file as read, and its watermarked copy written back in the same format.

:func:`read_mesh_file` reads OBJ / PLY / OFF / STL / GLB / GLTF without processing (vertex order, UV-seam
copies and faces as stored) and checks what the header declares against what was read;
:class:`MeshFile` keeps the raw bytes, so :meth:`MeshFile.write` rewrites only the coordinates
(:mod:`lit_meshwm.io.rewrite`) through an atomic write (:mod:`lit_meshwm.io.atomic`).
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.io.atomic import atomic_write, default_permissions
from lit_meshwm.io.load import MeshFileError, load_trimesh
from lit_meshwm.io.rewrite import off_counts, ply_header, rewrite_obj, rewrite_off, rewrite_ply, warn_missing_materials

logger = logging.getLogger(__name__)

__all__ = ["MeshFile", "export_mesh", "read_mesh_file", "scene_parts"]

PathLike = Union[str, os.PathLike]


@dataclass
class MeshFile:
    """A mesh file read for watermarking, with what is needed to write it back faithfully.

    Attributes:
        path: The file.
        mesh: The triangle mesh (``trimesh.load(path, process=False)``; a GLB scene concatenated
            in world coordinates, first instance of each geometry).
        scene: For GLB/GLTF: the scene; ``parts`` holds ``(geometry name, 4x4 transform, start, stop)``
            vertex slices of ``mesh``.
    """

    path: Path
    mesh: Any
    scene: Any = None
    parts: list = field(default_factory=list)
    raw: Optional[bytes] = None
    is_file: bool = True

    @property
    def suffix(self) -> str:
        return self.path.suffix.lower()

    @property
    def file_vertex_count(self) -> int:
        """Vertices as the file stores them (an OBJ's ``v`` lines; trimesh splits UV seams apart)."""
        if self.suffix == ".obj" and self.raw is not None:
            return sum(1 for line in self.raw.splitlines() if line.startswith((b"v ", b"v\t")))
        return len(self.mesh.vertices)

    def with_vertices(self, vertices_w: np.ndarray):
        """A copy of :attr:`mesh` with new vertices (visual kept)."""
        out = self.mesh.copy()
        out.vertices = vertices_w
        return out

    def write(self, vertices_w: np.ndarray, out: PathLike, expect: Any = "any") -> Path:
        """Write the mesh with ``vertices_w (V, 3)`` (in :attr:`mesh` order) to ``out``, atomically.

        ``expect``: ``out``'s :func:`~lit_meshwm.io.file_identity` when the work began (``"any"``:
        no check); a file another writer put there since then is not overwritten.
        """

        out = Path(out)
        same = out.suffix.lower() == self.suffix
        data: Optional[bytes]
        try:
            if same and self.suffix == ".obj" and self.raw is not None:
                data = rewrite_obj(self.raw, self.mesh.vertices, vertices_w)
                atomic_write(out, data, expect=expect)
                warn_missing_materials(self.raw, self.path, out)
            elif same and self.suffix == ".off" and self.raw is not None and (
                    data := rewrite_off(self.raw, vertices_w)) is not None:
                atomic_write(out, data, expect=expect)
            elif same and self.suffix == ".ply" and self.raw is not None and (
                    data := rewrite_ply(self.raw, vertices_w, self.mesh.faces)) is not None:
                atomic_write(out, data, expect=expect)
            elif self.scene is not None and out.suffix.lower() in (".glb", ".gltf"):
                data = _scene_bytes(self.scene_with(vertices_w), out.suffix.lower())
                atomic_write(out, data, expect=expect)
            elif same and self.suffix == ".stl":
                mesh = self.with_vertices(vertices_w)
                ascii_ = self.raw is not None and _stl_is_ascii(self.raw)
                atomic_write(out, mesh.export(file_type="stl_ascii" if ascii_ else "stl"), expect=expect)
            else:
                export_mesh(self.with_vertices(vertices_w), out, expect=expect)
                return out
        except MeshWMError:
            raise
        except Exception as exc:
            raise MeshFileError(out, f"cannot write ({type(exc).__name__}: {str(exc)[:120]})") from None
        default_permissions(out)
        return out

    def scene_with(self, vertices_w: np.ndarray):
        """A copy of :attr:`scene` whose geometries carry ``vertices_w`` (world -> local per part)."""
        scene = self.scene.copy()
        for name, transform, start, stop in self.parts:
            local = vertices_w[start:stop]
            inv = np.linalg.inv(transform)
            local = local @ inv[:3, :3].T + inv[:3, 3]
            geom = scene.geometry[name]
            geom.vertices = local
        return scene


def export_mesh(mesh, out: PathLike, expect: Any = "any") -> Path:
    """Write a ``trimesh.Trimesh`` to ``out`` through trimesh (atomic; format from the suffix)."""

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".obj", ".ply", ".off", ".stl", ".glb", ".gltf"):
        raise MeshFileError(out, f"unsupported output format {out.suffix!r} (use .obj, .ply, .off, .stl or .glb)")
    if suffix == ".obj":
        from trimesh.exchange.obj import export_obj

        text, extras = export_obj(mesh, include_texture=True, return_texture=True, mtl_name=f"{out.stem}.mtl")
        for name, data in (extras or {}).items():  # material and texture files next to the OBJ
            atomic_write(out.parent / name, data)
        atomic_write(out, text, expect=expect)
    elif suffix in (".glb", ".gltf"):
        import trimesh

        data = _scene_bytes(trimesh.Scene(mesh), suffix)
        atomic_write(out, data, expect=expect)
    else:
        atomic_write(out, mesh.export(file_type=suffix[1:]), expect=expect)
    default_permissions(out)
    return out


def _scene_bytes(scene, suffix: str) -> bytes:
    """A scene as one GLB, or as one self-contained glTF (buffers embedded as data URIs)."""
    if suffix == ".glb":
        return scene.export(file_type="glb")
    from trimesh.exchange.gltf import export_gltf

    files = export_gltf(scene, embed_buffers=True)
    name = next(k for k in files if k.endswith(".gltf"))
    return files[name]


def _stl_is_ascii(raw: bytes) -> bool:
    if len(raw) >= 84:
        count = int.from_bytes(raw[80:84], "little")
        if 84 + 50 * count == len(raw):
            return False
    return raw[:5].lower() == b"solid"


def _check_declared_counts(path: Path, raw: bytes, mesh) -> None:
    """Catch truncated files that trimesh reads silently (counts declared in the header)."""

    suffix = path.suffix.lower()
    nv, nf = len(mesh.vertices), len(mesh.faces)
    if suffix == ".ply":
        header = ply_header(raw)
        if header is not None:
            declared = {name: count for name, count, _ in header["elements"]}
            if "face" in declared and declared["face"] > nf:
                raise MeshFileError(path, f"truncated file (header declares {declared['face']} faces, found {nf})")
            if "vertex" in declared and declared["vertex"] != nv:
                raise MeshFileError(path, f"truncated file (header declares {declared['vertex']} vertices, found {nv})")
    elif suffix == ".off":
        counts = off_counts(raw)
        if counts is not None and (counts[0] != nv or counts[1] > nf):
            raise MeshFileError(path, f"truncated file (header declares {counts[0]} vertices and {counts[1]} faces, "
                                      f"found {nv} and {nf})")
    elif suffix == ".obj":
        tail = raw.rstrip(b"\r\n").rsplit(b"\n", 1)[-1].split()
        if tail and ((tail[0] == b"f" and len(tail) < 4) or (tail[0] == b"v" and len(tail) < 4)):
            raise MeshFileError(path, "truncated file (the last line is an incomplete 'v' or 'f' statement)")


def read_mesh_file(path: PathLike) -> MeshFile:
    """Read and validate a mesh file (see :func:`lit_meshwm.io.load_trimesh`).

    Raises:
        MeshFileError: missing, empty, truncated or unreadable file, not a mesh, a point cloud, NaN or
            infinite coordinates, fewer than 4 vertices, face indices out of range.
    """
    import trimesh

    path = Path(path)
    if path.is_file() and path.stat().st_size > 50e6:
        logger.info("reading %s (%.0f MB)", path, path.stat().st_size / 1e6)
    if path.suffix.lower() == ".stl" and path.is_file() and path.stat().st_size >= 84:
        with open(path, "rb") as f:
            head = f.read(84)
        count = int.from_bytes(head[80:84], "little")
        if head[:5].lower() != b"solid" and 84 + 50 * count != path.stat().st_size:
            raise MeshFileError(path, f"truncated or corrupt binary STL (header declares {count} triangles: "
                                      f"{84 + 50 * count} bytes, file has {path.stat().st_size})")
    mesh = load_trimesh(path)
    raw = path.read_bytes() if path.suffix.lower() in (".obj", ".off", ".ply", ".stl") else None
    if raw is not None:
        _check_declared_counts(path, raw, mesh)
    if path.suffix.lower() not in (".glb", ".gltf"):
        return MeshFile(path, mesh, raw=raw)
    try:
        scene = trimesh.load(path, process=False, force="scene")
    except Exception as exc:
        raise MeshFileError(path, f"not a readable scene ({type(exc).__name__})") from None
    parts = scene_parts(scene)
    if parts is None:
        raise MeshFileError(path, "no triangle mesh in the scene")
    return MeshFile(path, parts[0], scene=scene, parts=parts[1])


def scene_parts(scene) -> Optional[tuple[Any, list]]:
    """``(world-space concatenated Trimesh, parts)`` of a scene; ``None`` without triangle meshes.

    Only the first instance of each geometry takes part (a geometry's vertices can hold one
    displacement); point clouds and paths are left as they are.
    """
    import trimesh

    parts, pieces, start, seen = [], [], 0, set()
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geom = scene.geometry.get(name)
        if name in seen or not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        seen.add(name)
        transform = np.asarray(transform, dtype=np.float64)
        world = geom.copy()
        world.apply_transform(transform)
        pieces.append(world)
        parts.append((name, transform, start, start + len(geom.vertices)))
        start += len(geom.vertices)
    if not pieces:
        return None
    return (pieces[0] if len(pieces) == 1 else trimesh.util.concatenate(pieces)), parts
