"""Mesh files at the I/O edge: reading, faithful rewriting and atomic writing.

- :mod:`~lit_meshwm.io.load`: mesh files <-> PyG ``Data`` (the only place where ``(F, 3)`` faces become
  ``(3, F)``) and :class:`MeshFileError`, the one-line error naming a file and its problem.
- :mod:`~lit_meshwm.io.meshfile`: :func:`read_mesh_file` / :class:`MeshFile`, a file as read (raw bytes,
  vertex order, UV-seam copies) and written back with only its coordinates changed.
- :mod:`~lit_meshwm.io.rewrite`: the byte-level OBJ / OFF / PLY rewriters behind it.
- :mod:`~lit_meshwm.io.atomic`: atomic, race-checked writes (:func:`atomic_write`, :func:`file_identity`).

None of these import torch at module level: reading and writing a file stays light.
"""
from lit_meshwm.io.atomic import atomic_write, default_permissions, file_identity
from lit_meshwm.io.load import (
    MESH_SUFFIXES,
    MeshFileError,
    PathLike,
    data_to_arrays,
    load_trimesh,
    mesh_to_data,
    normalization_of,
    read_mesh,
)
from lit_meshwm.io.meshfile import MeshFile, export_mesh, read_mesh_file

__all__ = [
    "MESH_SUFFIXES",
    "MeshFile",
    "PathLike",
    "MeshFileError",
    "atomic_write",
    "data_to_arrays",
    "default_permissions",
    "export_mesh",
    "file_identity",
    "load_trimesh",
    "mesh_to_data",
    "normalization_of",
    "read_mesh",
    "read_mesh_file",
]
