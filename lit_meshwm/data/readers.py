"""Readers for real datasets in the layouts they are published in.

Template sets (every mesh shares one topology: Hand, Asiadragon) come as

* a folder of OBJ/PLY/OFF meshes (optionally ``train/`` and ``test/`` subfolders);
* ``.npy`` frame arrays of shape ``(frames, V, 3)`` plus one template mesh that gives the
  faces: a single ``*.npy``, or Zhou et al.'s ``train.npy`` / ``test.npy`` / ``eval.npy``
  (``eval`` is used as the validation split);
* for tet meshes, a Vega ``.veg`` template (``sample.veg``) with frames as ``.npy`` or as a
  folder of meshes with the same vertices.

:func:`scan_template_layout` finds which (cheap: no mesh is read) and gives the files a cache
key depends on; :func:`load_template_layout` reads them into a :class:`TemplateSet`. An optional
split file (:func:`read_split_file`) lists which frames are train / val / test.
Every problem is a one-line :class:`~lit_meshwm.errors.DataError` or
:class:`~lit_meshwm.io.MeshFileError` naming the file.
"""
from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path
from typing import Optional

import numpy as np

from lit_meshwm.data.tet import read_veg, tet_faces
from lit_meshwm.errors import DataError
from lit_meshwm.io import MESH_SUFFIXES, MeshFileError, PathLike, load_trimesh

log = logging.getLogger(__name__)

#: Template file names looked for next to the frames, in this order (a ``.veg`` gives tets).
TEMPLATE_NAMES = (
    "sample.veg", "template.veg", "sample_tet.veg", "sample_tet.obj", "sample_tet.ply",
    "template.obj", "template.ply", "template.off",
)
#: Zhou et al.'s frame files and the split each one feeds.
SPLIT_ARRAYS = (("train.npy", "train"), ("test.npy", "test"), ("eval.npy", "val"), ("val.npy", "val"))
SPLITS = ("train", "val", "test")


def list_mesh_files(root: PathLike, exclude: tuple[Path, ...] = ()) -> list[Path]:
    """Mesh files directly in ``root`` (sorted by name), without those in ``exclude``."""
    root = Path(root)
    if not root.is_dir():
        raise MeshFileError(root, "no such directory")
    skip = {p.resolve() for p in exclude}
    files = sorted(
        p for p in root.iterdir()
        if p.is_file() and p.suffix.lower() in MESH_SUFFIXES and p.resolve() not in skip
    )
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
    for i, path in enumerate(files[1:], 2):
        mesh = load_trimesh(path)
        f = np.asarray(mesh.faces, dtype=np.int64)
        if len(mesh.vertices) != len(frames[0]) or f.shape != faces.shape or not np.array_equal(f, faces):
            raise MeshFileError(
                path,
                f"topology differs from {files[0].name} ({len(mesh.vertices)} vertices / {len(f)} faces vs "
                f"{len(frames[0])} / {len(faces)}, or other faces): a template set needs one shared topology",
            )
        frames.append(np.asarray(mesh.vertices, dtype=np.float32))
        if i % 1000 == 0:
            log.info("read %d / %d meshes", i, len(files))
    return np.stack(frames), faces


def read_frames_npy(path: PathLike, num_vertices: Optional[int] = None) -> np.ndarray:
    """Read a ``(frames, V, 3)`` ``.npy`` array of vertex positions.

    Args:
        num_vertices: if given, ``V`` must equal it (the template's vertex count).

    Returns:
        ``(T, V, 3)`` float32.

    Raises:
        DataError: missing, truncated or corrupt file, wrong shape, vertex count other than
            ``num_vertices``, NaN/inf values.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    try:
        arr = np.load(path, allow_pickle=False)
    except Exception as exc:  # truncated data raises ValueError, a bad header ValueError/EOFError/...
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DataError(f"{path}: truncated or corrupt .npy file ({msg})") from None
    if not isinstance(arr, np.ndarray) or arr.ndim != 3 or arr.shape[-1] != 3 or arr.shape[0] == 0:
        raise DataError(f"{path}: frame array has shape {getattr(arr, 'shape', None)}, expected (frames, vertices, 3)")
    if not np.issubdtype(arr.dtype, np.number):
        raise DataError(f"{path}: frame array has dtype {arr.dtype}, expected floats")
    if num_vertices is not None and arr.shape[1] != num_vertices:
        raise DataError(f"{path}: frames have {arr.shape[1]} vertices but the template has {num_vertices}")
    arr = arr.astype(np.float32, copy=False)
    bad = ~np.isfinite(arr).all(axis=(1, 2))
    if bad.any():
        raise DataError(f"{path}: frame {int(np.flatnonzero(bad)[0])} has NaN or infinite coordinates")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class Template:
    """A template mesh: ``vertices (V, 3)`` float64, ``faces (F, 3)`` int64, ``tets (T, 4)`` int64 or None.

    For a tet template the faces are the 4 triangles of every tet (see :mod:`lit_meshwm.data.tet`).
    """

    path: Path
    vertices: np.ndarray
    faces: np.ndarray
    tets: Optional[np.ndarray] = None


def read_obj_raw(path: PathLike) -> tuple[np.ndarray, list[list[int]]]:
    """Every ``v`` line of an OBJ (unreferenced vertices included, unlike trimesh) and its ``f``
    polygons as 0-based vertex lists (``a/b/c`` and negative indices resolved).

    Raises:
        MeshFileError: missing file, no vertices, malformed lines, indices out of range.
    """
    path = Path(path)
    if not path.is_file():
        raise MeshFileError(path, "no such file")
    verts, polys = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            if line.startswith("v "):
                fields = line.split()[1:4]
                try:
                    verts.append([float(x) for x in fields])
                except ValueError:
                    raise MeshFileError(path, f"line {number}: malformed vertex {line.strip()!r}") from None
                if len(fields) != 3:
                    raise MeshFileError(path, f"line {number}: a vertex needs 3 coordinates")
            elif line.startswith("f "):
                try:
                    idx = [int(f.split("/")[0]) for f in line.split()[1:]]
                except ValueError:
                    raise MeshFileError(path, f"line {number}: malformed face {line.strip()!r}") from None
                polys.append([i - 1 if i > 0 else len(verts) + i for i in idx])
    if not verts:
        raise MeshFileError(path, "no vertices")
    v = np.asarray(verts, dtype=np.float64)
    if not np.isfinite(v).all():
        raise MeshFileError(path, "NaN or infinite vertex coordinates")
    if polys and (min(min(p) for p in polys) < 0 or max(max(p) for p in polys) >= len(v)):
        raise MeshFileError(path, "face indices out of range")
    return v, polys


def read_vertices(path: PathLike) -> np.ndarray:
    """The ``(V, 3)`` vertex positions of a mesh file, unreferenced ones included (OBJ read raw)."""
    path = Path(path)
    if path.suffix.lower() == ".obj":
        return read_obj_raw(path)[0]
    return np.asarray(load_trimesh(path).vertices, dtype=np.float64)


def read_template(path: PathLike) -> Template:
    """Read a template mesh: a Vega ``.veg`` tet mesh or a triangle mesh (OBJ/PLY/OFF/...).

    An OBJ is read line by line so that every vertex is kept, in file order (a tet mesh's interior
    vertices belong to no surface face); one named ``*tet*`` whose ``f`` lines all have 4 indices
    is read as tets (a common way of storing a tet mesh in OBJ), otherwise polygons are split into
    triangles (fans).
    """
    path = Path(path)
    if path.suffix.lower() == ".veg":
        tet = read_veg(path)
        return Template(path, tet.vertices, tet.faces(), tet.tets)
    if path.suffix.lower() == ".obj":
        verts, polys = read_obj_raw(path)
        if not polys:
            raise MeshFileError(path, "no faces (a template needs the connectivity)")
        if "tet" in path.stem.lower() and all(len(p) == 4 for p in polys):
            tets = np.asarray(polys, dtype=np.int64)
            log.info("%s: read as a tet mesh (%d tets of 4 vertices each)", path, len(tets))
            return Template(path, verts, tet_faces(tets), tets)
        tris = [(p[0], p[k], p[k + 1]) for p in polys for k in range(1, len(p) - 1)]
        if not tris:
            raise MeshFileError(path, "no faces with 3 or more vertices")
        return Template(path, verts, np.asarray(tris, dtype=np.int64))
    mesh = load_trimesh(path)
    return Template(path, np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64))


def find_template(root: Path, names: tuple[str, ...] = TEMPLATE_NAMES) -> Optional[Path]:
    """The first of ``names`` in ``root``, else the only ``*.veg`` there, else None."""
    for name in names:
        if (root / name).is_file():
            return root / name
    vegs = sorted(root.glob("*.veg"))
    return vegs[0] if len(vegs) == 1 else None


def read_split_file(path: PathLike) -> dict[str, list[str]]:
    """Read a split file listing which frames/meshes are ``train``, ``val`` (optional) and ``test``.

    Formats (by content):

    * JSON: ``{"train": ["a.obj", "b", 3, ...], "test": [...], "val": [...]}`` (``"eval"`` is
      accepted for ``"val"``);
    * text: one ``<split> <name>`` pair per line (``#`` starts a comment).

    A name matches a mesh by its file name or stem (``hand_0001.obj`` or ``hand_0001``), a frame
    of a ``.npy`` array by its index (``17``) or ``<array stem>:<index>`` (``train:17``).

    Returns:
        ``{split: [names]}``.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such split file")
    text = path.read_text(encoding="utf-8", errors="replace")
    out: dict[str, list[str]] = {}
    if text.lstrip().startswith("{"):
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise DataError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        for key, names in obj.items():
            split = "val" if key == "eval" else key
            if split not in SPLITS or not isinstance(names, list):
                raise DataError(f"{path}: expected keys train/val/test with lists of names, got {key!r}")
            out.setdefault(split, []).extend(str(n) for n in names)
    else:
        for number, raw in enumerate(text.splitlines(), 1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            fields = line.replace(":", " ").split(None, 1)
            split = "val" if fields[0].lower() == "eval" else fields[0].lower()
            if len(fields) != 2 or split not in SPLITS:
                raise DataError(f"{path}: line {number}: expected '<train|val|test> <name>', got {line!r}")
            out.setdefault(split, []).append(fields[1].strip())
    if not out.get("train") or not out.get("test"):
        raise DataError(f"{path}: a split file must list both train and test names")
    return out


def apply_split_file(path: PathLike, names: list[str]) -> dict[str, np.ndarray]:
    """Indices of ``names`` in each split of the split file ``path`` (:func:`read_split_file`).

    Raises:
        DataError: a listed name that is not in the data, or a name listed in two splits.
    """
    lists = read_split_file(path)
    lookup: dict[str, int] = {}
    for pos, name in enumerate(names):
        for key in {name, Path(name).stem, name.rsplit(":", 1)[-1] if ":" in name else name}:
            lookup.setdefault(key, pos)
    seen: dict[int, str] = {}
    out = {}
    for split, entries in lists.items():
        idx = []
        for entry in entries:
            i = lookup.get(entry, lookup.get(Path(entry).stem))
            if i is None:
                raise DataError(f"{path}: {split} entry {entry!r} is not in the data ({len(names)} items)")
            if i in seen and seen[i] != split:
                raise DataError(f"{path}: {entry!r} is listed in both {seen[i]} and {split}")
            seen[i] = split
            idx.append(i)
        out[split] = np.asarray(idx, dtype=np.int64)
    unlisted = len(names) - len(seen)
    if unlisted:
        log.info("%s: %d of %d items are in no split and are not used", path, unlisted, len(names))
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class TemplateLayout:
    """What a template dataset consists of, found without reading meshes.

    Attributes:
        root: the folder (or ``.npy`` file) the user gave.
        kind: ``"npy"`` (one array), ``"npy_splits"`` (train/test/eval arrays), ``"folder"`` or
            ``"folder_splits"`` (``train/`` and ``test/`` subfolders).
        template: template file (required for ``.npy`` layouts; a ``.veg`` gives tets).
        arrays: ``{split or "all": .npy path}``.
        meshes: ``{split or "all": [mesh files]}``.
        split_file: optional split file.
    """

    root: Path
    kind: str
    template: Optional[Path]
    arrays: dict
    meshes: dict
    split_file: Optional[Path] = None

    def files(self) -> list[Path]:
        """Every input file, for cache keys."""
        out = [p for p in self.arrays.values()] + [p for files in self.meshes.values() for p in files]
        return out + [p for p in (self.template, self.split_file) if p is not None]

    def signature(self) -> dict:
        """A JSON-able description that changes when any input file changes (path, size, mtime)."""
        return {
            "kind": self.kind,
            "files": [(str(p.resolve()), p.stat().st_size, p.stat().st_mtime_ns) for p in self.files()],
        }

    def describe(self) -> str:
        n = sum(len(f) for f in self.meshes.values())
        what = f"{n} mesh files" if n else ", ".join(p.name for p in self.arrays.values())
        return f"{self.root} ({what}{', template ' + self.template.name if self.template else ''})"


def scan_template_layout(
    root: PathLike, template: Optional[PathLike] = None, split_file: Optional[PathLike] = None
) -> TemplateLayout:
    """Find the layout of a template dataset (see the module docstring) without reading meshes.

    Raises:
        DataError: ``root`` missing, no frames found, several unnamed ``.npy`` arrays, or a
            ``.npy`` layout without a template.
    """
    root = Path(root)
    tpl = Path(template) if template else None
    if tpl is not None and not tpl.is_file():
        raise DataError(f"{tpl}: no such template file")
    split = Path(split_file) if split_file else None
    if split is not None and not split.is_file():
        raise DataError(f"{split}: no such split file")
    meshes: dict
    if root.is_file():
        if root.suffix.lower() != ".npy":
            raise DataError(f"{root}: expected a folder or a .npy frame array")
        tpl = tpl or find_template(root.parent)
        arrays, meshes, kind = {"all": root}, {}, "npy"
    elif root.is_dir():
        tpl = tpl or find_template(root)
        arrays = {split_: root / name for name, split_ in SPLIT_ARRAYS if (root / name).is_file()}
        meshes = {}
        if arrays:
            if "train" not in arrays or "test" not in arrays:
                raise DataError(f"{root}: has {', '.join(p.name for p in arrays.values())} but needs both "
                                "train.npy and test.npy")
            kind = "npy_splits"
        else:
            npys = sorted(root.glob("*.npy"))
            if len(npys) > 1:
                raise DataError(f"{root}: {len(npys)} .npy files ({', '.join(p.name for p in npys[:4])}...): "
                                "name them train.npy / test.npy (/ eval.npy) or point root at one of them")
            if npys:
                arrays, kind = {"all": npys[0]}, "npy"
            elif (root / "train").is_dir() and (root / "test").is_dir():
                exclude = (tpl,) if tpl else ()
                meshes = {"train": list_mesh_files(root / "train", exclude),
                          "test": list_mesh_files(root / "test", exclude)}
                kind = "folder_splits"
            else:
                meshes = {"all": list_mesh_files(root, exclude=(tpl,) if tpl else ())}
                kind = "folder"
    else:
        raise DataError(f"{root}: no such file or directory")
    if arrays and tpl is None:
        raise DataError(
            f"{root}: .npy frames need a template mesh for the faces (pass template=..., or put "
            f"{' / '.join(TEMPLATE_NAMES[:4])} or template.obj next to them)"
        )
    return TemplateLayout(root, kind, tpl, arrays, meshes, split)


@dataclasses.dataclass(frozen=True, eq=False)
class TemplateSet:
    """Frames of one topology, as read.

    Attributes:
        frames: ``(T, V, 3)`` float32, in the files' units.
        faces: ``(F, 3)`` int64 (for tets: the 4 triangles of every tet).
        tets: ``(K, 4)`` int64 or None.
        names: ``T`` names (file names, or ``<array>:<index>`` for ``.npy`` frames).
        parts: predefined splits ``{"train"/"val"/"test": indices}`` (empty when the layout has none).
    """

    frames: np.ndarray
    faces: np.ndarray
    tets: Optional[np.ndarray]
    names: list
    parts: dict


def load_template_layout(layout: TemplateLayout) -> TemplateSet:
    """Read the files of ``layout`` and check that frames, template and split file agree.

    Raises:
        DataError / MeshFileError: wrong frame shapes, a template whose vertex count differs from
            the frames', meshes with another topology, truncated files, bad split-file names.
    """
    tpl = read_template(layout.template) if layout.template else None
    nv = len(tpl.vertices) if tpl is not None else None
    chunks: list[np.ndarray] = []
    names: list[str] = []
    parts: dict[str, np.ndarray] = {}
    if layout.arrays:
        for split, path in layout.arrays.items():
            frames = read_frames_npy(path, nv)
            parts[split] = np.arange(len(frames)) + sum(len(c) for c in chunks)
            names += ([f"{path.stem}:{i}" for i in range(len(frames))] if split != "all"
                      else [str(i) for i in range(len(frames))])
            chunks.append(frames)
        assert tpl is not None  # scan_template_layout requires a template for .npy frames
        faces = tpl.faces
    elif tpl is not None and tpl.tets is not None:  # a tet template with meshes as frames: their vertices
        for split, files in layout.meshes.items():
            verts = []
            for path in files:
                v = read_vertices(path)
                if len(v) != nv:
                    raise DataError(f"{path}: {len(v)} vertices but the tet template {layout.template} has {nv}")
                verts.append(v.astype(np.float32))
            parts[split] = np.arange(len(verts)) + sum(len(c) for c in chunks)
            names += [p.name for p in files]
            chunks.append(np.stack(verts))
        faces = tpl.faces
    else:
        for split, files in layout.meshes.items():
            start = sum(len(c) for c in chunks)
            frames, faces_ = read_template_folder(files)
            if chunks and (faces_.shape != faces.shape or not np.array_equal(faces_, faces)):
                raise MeshFileError(files[0], f"topology differs from the {next(iter(layout.meshes))} meshes")
            faces = faces_
            if nv is not None and frames.shape[1] != nv:
                raise DataError(f"{files[0]}: meshes have {frames.shape[1]} vertices but the template "
                                f"{layout.template} has {nv}")
            parts[split] = np.arange(len(frames)) + start
            names += [p.name for p in files]
            chunks.append(frames)
    parts.pop("all", None)
    frames = np.concatenate(chunks) if len(chunks) > 1 else chunks[0]
    if layout.split_file is not None:
        parts = apply_split_file(layout.split_file, names)
    return TemplateSet(frames, np.asarray(faces, dtype=np.int64), tpl.tets if tpl is not None else None, names, parts)


__all__ = [
    "Template", "TemplateLayout", "TemplateSet", "apply_split_file", "find_template", "list_mesh_files",
    "load_template_layout", "read_frames_npy", "read_obj_raw", "read_split_file", "read_template",
    "read_template_folder", "read_vertices", "scan_template_layout",
]
