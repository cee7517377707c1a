"""Reading mesh files, and mesh files <-> PyG ``Data``: the only place where trimesh's ``(F, 3)`` faces
become PyG's ``(3, F)``.

A mesh inside lit_meshwm is ``Data(pos (N, 3) float32, face (3, F) long, edge_index (2, E) long)``,
normalised to the unit cube, with ``center (1, 3)`` and ``scale (1,)`` to undo the normalisation.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Union

import numpy as np

from lit_meshwm.errors import MeshWMError

if TYPE_CHECKING:  # torch and PyG load only where a Data is made: reading and writing files stays light
    from torch_geometric.data import Data

    from lit_meshwm.geometry import Normalization

MESH_SUFFIXES = (".obj", ".ply", ".off", ".stl", ".glb", ".gltf")
PathLike = Union[str, os.PathLike]


class MeshFileError(MeshWMError):
    """A mesh file that cannot be used; the message is one line naming the file and the problem."""

    def __init__(self, path: PathLike, problem: str):
        self.path, self.problem = str(path), problem
        super().__init__(f"{path}: {problem}")


def load_trimesh(path: PathLike, min_vertices: int = 4):
    """Read a mesh file with trimesh, keeping the file's vertex order (``process=False``).

    Raises:
        MeshFileError: missing, empty or unreadable file, a point cloud without faces, NaN/inf
            coordinates, fewer than ``min_vertices`` vertices, or face indices out of range.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise MeshFileError(path, "no such file")
    if path.stat().st_size == 0:
        raise MeshFileError(path, "empty file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshFileError(path, f"unsupported format {path.suffix!r} (expected one of {', '.join(MESH_SUFFIXES)})")
    if path.suffix.lower() in (".glb", ".gltf"):
        _check_gltf_graph(path)
    try:
        mesh = trimesh.load(path, process=False, force="mesh")
    except Exception as exc:  # trimesh raises many types for corrupt files
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise MeshFileError(path, f"not a readable mesh ({msg})") from None
    if not isinstance(mesh, trimesh.Trimesh):
        raise MeshFileError(path, "not a triangle mesh")
    verts, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    if len(faces) == 0:
        raise MeshFileError(path, "no faces (a point cloud cannot be watermarked as a mesh)")
    if len(verts) < min_vertices:
        raise MeshFileError(path, f"only {len(verts)} vertices (need at least {min_vertices})")
    if not np.isfinite(verts).all():
        raise MeshFileError(path, "NaN or infinite vertex coordinates")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise MeshFileError(path, "face indices out of range")
    return mesh


MAX_SCENE_NODES, MAX_SCENE_DEPTH = 100_000, 256


def _check_gltf_graph(path: Path) -> None:
    """Refuse a glTF/GLB scene graph that is cyclic, nested deeper than MAX_SCENE_DEPTH or larger than
    MAX_SCENE_NODES before trimesh walks it (a 20000-deep chain takes it ~20 s; a cycle never ends)."""
    import json
    import struct

    raw = path.read_bytes()
    try:
        if path.suffix.lower() == ".glb":
            if raw[:4] != b"glTF" or len(raw) < 20:
                raise MeshFileError(path, "not a readable mesh (no GLB header)")
            n, kind = struct.unpack_from("<I4s", raw, 12)
            if kind != b"JSON" or 20 + n > len(raw):
                raise MeshFileError(path, "not a readable mesh (truncated GLB: its JSON chunk is cut short)")
            doc = json.loads(raw[20:20 + n])
        else:
            doc = json.loads(raw)
        nodes = doc.get("nodes", []) if isinstance(doc, dict) else None
        if not isinstance(nodes, list):
            raise MeshFileError(path, "not a readable mesh (a glTF document without a node list)")
        if len(nodes) > MAX_SCENE_NODES:
            raise MeshFileError(path, f"scene graph of {len(nodes)} nodes (at most {MAX_SCENE_NODES} are read)")
        children = [n.get("children", []) if isinstance(n, dict) else [] for n in nodes]
    except MeshFileError:
        raise
    except (ValueError, UnicodeDecodeError, struct.error, AttributeError) as exc:
        raise MeshFileError(path, f"not a readable mesh (glTF: {type(exc).__name__})") from None
    state = [0] * len(nodes)  # depth-first from every node; 0 new, 1 on the current path, 2 done
    for root in range(len(nodes)):
        if state[root]:
            continue
        stack = [(root, 0)]
        while stack:
            node, i = stack.pop()
            kids = children[node] if isinstance(children[node], list) else []
            if i == 0:
                state[node] = 1
            if i < len(kids):
                stack.append((node, i + 1))
                kid = kids[i]
                if not isinstance(kid, int) or not 0 <= kid < len(nodes):
                    raise MeshFileError(path, f"scene graph node {node} has a child {kid!r} that does not exist")
                if state[kid] == 1:
                    raise MeshFileError(path, f"scene graph has a cycle (node {kid} is its own descendant)")
                if state[kid] == 0:
                    stack.append((kid, 0))
                if len(stack) > MAX_SCENE_DEPTH:
                    raise MeshFileError(path, f"scene graph nested more than {MAX_SCENE_DEPTH} deep")
            else:
                state[node] = 2


def mesh_to_data(verts, faces, normalize: bool = True) -> Data:
    """``(V, 3)`` vertices and ``(F, 3)`` faces (numpy or torch) -> ``Data`` (see module docstring)."""
    import torch
    from torch_geometric.data import Data

    from lit_meshwm.geometry import Normalization, edges_from_faces, normalize_unit_cube

    pos = torch.tensor(np.asarray(verts), dtype=torch.float32)  # (N, 3), a copy: inputs may be read-only
    face = torch.tensor(np.asarray(faces), dtype=torch.long).t().contiguous()  # (3, F)
    if normalize:
        pos, norm = normalize_unit_cube(pos)
    else:
        norm = Normalization((0.0, 0.0, 0.0), 1.0)
    return Data(
        pos=pos,
        face=face,
        edge_index=edges_from_faces(face, pos.size(0)),
        center=torch.tensor([norm.center], dtype=torch.float32),  # (1, 3)
        scale=torch.tensor([norm.scale], dtype=torch.float32),  # (1,)
    )


def read_mesh(path: PathLike, normalize: bool = True) -> Data:
    """Read an OBJ/PLY/OFF/STL/GLB file into a normalised ``Data``."""
    mesh = load_trimesh(path)
    return mesh_to_data(mesh.vertices, mesh.faces, normalize=normalize)


def normalization_of(data: Data) -> Normalization:
    """The :class:`Normalization` stored in a single-mesh ``Data``."""
    from lit_meshwm.geometry import Normalization

    return Normalization(tuple(float(c) for c in data.center.view(-1)), float(data.scale.view(-1)[0]))


def data_to_arrays(data: Data, denormalize: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Single-mesh ``Data`` -> ``(V, 3)`` float64 vertices (in the file's units) and ``(F, 3)`` faces."""
    pos = data.pos.detach().cpu()
    if denormalize and getattr(data, "scale", None) is not None:
        pos = normalization_of(data).denormalize(pos)
    return pos.double().numpy(), data.face.t().cpu().numpy()
