"""Mesh files <-> PyG ``Data``: the only place where trimesh's ``(F, 3)`` faces become PyG's ``(3, F)``.

A mesh inside lit_meshwm is ``Data(pos (N, 3) float32, face (3, F) long, edge_index (2, E) long)``,
normalised to the unit cube, with ``center (1, 3)`` and ``scale (1,)`` to undo the normalisation.
"""
from __future__ import annotations

import os
import secrets
import socket
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Union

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


_TMP_TAG = ".meshwm-tmp"
_swept: set = set()


def _host() -> str:
    return "".join(c for c in socket.gethostname() if c.isalnum())[:32] or "host"


def file_identity(path: PathLike) -> Optional[tuple]:
    """What ``path`` is now (device, inode, size, mtime), or ``None`` when it does not exist."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns


def _sweep_stale_temps(parent: Path) -> None:
    """Remove temporary files of this host's writers that died (SIGKILL) in ``parent``; once per process."""
    if parent in _swept:
        return
    _swept.add(parent)
    host = _host()
    try:
        entries = [e.name for e in os.scandir(parent) if e.name.startswith(".") and _TMP_TAG in e.name]
    except OSError:
        return
    for name in entries:
        owner = name[:name.index(_TMP_TAG)].rsplit(".", 1)[-1]  # HOST-PID-RANDOM
        h, _, rest = owner.rpartition("-")[0].rpartition("-")
        if h != host or not rest.isdigit():
            continue
        try:
            os.kill(int(rest), 0)
        except ProcessLookupError:  # the writer is gone: its file can never be completed
            try:
                os.unlink(parent / name)
            except OSError:
                pass
        except OSError:  # alive (another user's process): leave it
            pass


def atomic_write(path: PathLike, write: Union[bytes, str, Callable[[str], Any]], suffix: Optional[str] = None,
                 expect: Any = "any") -> Path:
    """Write ``path`` whole or not at all; ``write`` is the content, or ``write(tmp_path)`` writes it.

    The content goes to a hidden temporary file beside ``path`` (``.NAME.HOST-PID-RANDOM.meshwm-tmp``)
    that is renamed onto ``path``. It is removed on any exception (``SIGTERM`` / ``SIGINT`` reach it as
    exceptions in the CLI); one left by a killed process is removed by the next write to that folder.
    Content given as bytes is ready before the temporary file is made, so a kill never leaves it empty
    while the content is being computed.

    ``expect`` (``"any"``: replace whatever is there; or a :func:`file_identity` taken when the work
    began, ``None`` for no file) makes the rename conditional:
    under an exclusive lock on the folder, ``path`` must still be what it was then, or nothing is
    written and :class:`MeshFileError` says another writer got there first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale_temps(path.parent)
    tag = f"{_host()}-{os.getpid()}-{secrets.token_hex(3)}"
    tmp = str(path.parent / f".{path.name}.{tag}{_TMP_TAG}{suffix or path.suffix}")
    try:
        if callable(write):
            open(tmp, "xb").close()
            write(tmp)
        else:
            data = write.encode("utf-8") if isinstance(write, str) else bytes(write)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(fd, view):]
            finally:
                os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        _commit(tmp, path, expect)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _commit(tmp: str, path: Path, expect: Any) -> None:
    if isinstance(expect, str):  # "any"
        os.replace(tmp, path)
        return
    try:
        import fcntl
    except ImportError:  # no advisory locks (Windows): the identity check alone
        fcntl = None
    dfd = os.open(path.parent, os.O_RDONLY)
    try:
        if fcntl is not None:
            fcntl.flock(dfd, fcntl.LOCK_EX)
        if file_identity(path) != expect:
            raise MeshFileError(path, "was written by another process while this one worked; "
                                      "not overwritten (run again to replace it)")
        os.replace(tmp, path)
    finally:
        os.close(dfd)  # releases the lock
