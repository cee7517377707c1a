"""Readers for real datasets in the layouts they are published in."""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from lit_meshwm.data.io import MESH_SUFFIXES, MeshFileError, PathLike, load_trimesh

log = logging.getLogger(__name__)


def list_mesh_files(root: PathLike) -> list[Path]:
    """Mesh files directly in ``root``, sorted by name."""
    root = Path(root)
    if not root.is_dir():
        raise MeshFileError(root, "no such directory")
    files = sorted(p for p in root.iterdir() if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise MeshFileError(root, f"no mesh files ({', '.join(MESH_SUFFIXES)}) in this directory")
    return files


def read_template_folder(files: list[Path]) -> tuple[np.ndarray, np.ndarray]:
    """Read meshes that must share the first one's topology.

    Returns:
        ``frames (T, V, 3)`` float32 and ``faces (F, 3)`` int64.

    Raises:
        MeshFileError: naming the first unreadable file or the first whose faces differ from the
            first file's.
    """
    first = load_trimesh(files[0])
    faces = np.asarray(first.faces, dtype=np.int64)
    frames = [np.asarray(first.vertices, dtype=np.float32)]
    for path in files[1:]:
        mesh = load_trimesh(path)
        f = np.asarray(mesh.faces, dtype=np.int64)
        if len(mesh.vertices) != len(frames[0]) or f.shape != faces.shape or not np.array_equal(f, faces):
            raise MeshFileError(
                path,
                f"topology differs from {files[0].name} ({len(mesh.vertices)} vertices / {len(f)} faces vs "
                f"{len(frames[0])} / {len(faces)}, or other faces): a template set needs one shared topology",
            )
        frames.append(np.asarray(mesh.vertices, dtype=np.float32))
    return np.stack(frames), faces
