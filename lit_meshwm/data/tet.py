"""Tetrahedral meshes: the Vega FEM ``.veg`` format and the connectivity lit_meshwm uses for them.

A tet mesh enters the network as a graph over its vertices: every tet edge (6 per tet) is a graph
edge (:func:`lit_meshwm.geometry.edges_from_tets`), and its "faces" are the 4 triangles of every
tet (:func:`lit_meshwm.geometry.faces_from_tets`) — the convention behind the paper's count of
10364 faces for the 2591-tet Asiadragon. An interior triangle is then listed twice (once by each
of its two tets); the vertex normals of interior vertices cancel to about 0, which is expected.

The Vega ``.veg`` text format (as read here)::

    # comments start with '#'
    *VERTICES
    959 3 0 0            <- count line: number of vertices (the other fields are ignored)
    1 x y z              <- index (1-based, or 0-based when the first index is 0) and position
    ...
    *ELEMENTS
    TET
    2591 4 0             <- count line: number of tets
    1 a b c d            <- index and 4 vertex indices (same base as the vertices)
    ...
    *MATERIAL ...        <- material, region and section blocks are ignored

Fields may be separated by spaces, tabs or commas; ``*INCLUDE other.veg`` (relative to the file)
is followed.
"""
from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Optional

import numpy as np
import torch
from torch import Tensor

from lit_meshwm.geometry import edges_from_tets
from lit_meshwm.io import MeshFileError, PathLike, atomic_write

log = logging.getLogger(__name__)

VEG_SUFFIX = ".veg"


@dataclasses.dataclass(frozen=True, eq=False)
class TetMesh:
    """A tetrahedral mesh.

    Attributes:
        vertices: ``(V, 3)`` float64 positions.
        tets: ``(T, 4)`` int64 0-based vertex indices.
    """

    vertices: np.ndarray
    tets: np.ndarray

    @property
    def num_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def num_tets(self) -> int:
        return int(self.tets.shape[0])

    def faces(self) -> np.ndarray:
        """The 4 triangles of every tet, ``(4T, 3)`` int64 (see the module docstring)."""
        return tet_faces(self.tets)

    def edge_index(self) -> Tensor:
        """``(2, E)`` long graph edges: the 6 edges of every tet, both directions, sorted by row."""
        return tet_edge_index(self.tets, self.num_vertices)


#: The 4 triangles of a tet ``(a, b, c, d)``, as :func:`lit_meshwm.geometry.faces_from_tets` orders them.
TET_TRIANGLES = ((0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2))


def tet_faces(tets: np.ndarray) -> np.ndarray:
    """``(T, 4)`` tets -> ``(4T, 3)`` int64 triangles, outward for positively oriented tets.

    Row ``k * T + t`` is triangle ``k`` of tet ``t`` — the numpy twin of
    :func:`lit_meshwm.geometry.faces_from_tets` (same order).
    """
    tets = np.asarray(tets, dtype=np.int64)
    return np.concatenate([tets[:, list(tri)] for tri in TET_TRIANGLES])  # (4T, 3)


def tet_edge_index(tets: np.ndarray, num_vertices: Optional[int] = None) -> Tensor:
    """``(T, 4)`` tets -> ``(2, E)`` long edge index (every tet edge, both directions)."""
    return edges_from_tets(torch.from_numpy(np.asarray(tets, dtype=np.int64)).t(), num_vertices)


def signed_volumes(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volume of every tet, ``(..., V, 3)`` and ``(T, 4)`` -> ``(..., T)`` (> 0: positive orientation)."""
    p = np.asarray(vertices)[..., np.asarray(tets), :]  # (..., T, 4, 3)
    a, b, c = p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :], p[..., 3, :] - p[..., 0, :]
    return np.einsum("...i,...i->...", np.cross(a, b), c) / 6.0


def orient_tets(vertices: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Swap two vertices of every negatively oriented tet so that all have volume > 0 (``(T, 4)``)."""
    tets = np.array(tets, dtype=np.int64, copy=True)
    neg = signed_volumes(vertices, tets) < 0
    tets[neg, 1], tets[neg, 2] = tets[neg, 2].copy(), tets[neg, 1].copy()
    return tets


def boundary_faces(tets: np.ndarray) -> np.ndarray:
    """The boundary surface of a tet mesh: the tet triangles that belong to one tet only.

    With positively oriented tets (:func:`orient_tets`) the triangles face outwards.

    Returns:
        ``(F_b, 3)`` int64 triangles, indices into the tet mesh's vertices.
    """
    tri = tet_faces(tets)  # (4T, 3)
    key = np.sort(tri, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return tri[counts[inverse.reshape(-1)] == 1]


def _fields(line: str) -> list[str]:
    return line.replace(",", " ").split()


def _read_lines(path: Path, depth: int = 0) -> list[tuple[Path, int, str]]:
    """Non-empty, comment-free lines of ``path`` with ``*INCLUDE`` expanded: ``(file, line number, text)``."""
    if depth > 8:
        raise MeshFileError(path, "*INCLUDE nested more than 8 levels deep")
    if not path.is_file():
        raise MeshFileError(path, "no such file")
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        raise MeshFileError(path, "not a text .veg file (binary content)") from None
    out = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.upper().startswith("*INCLUDE"):
            name = line[len("*INCLUDE"):].strip()
            if not name:
                raise MeshFileError(path, f"line {number}: *INCLUDE without a file name")
            out.extend(_read_lines(path.parent / name, depth + 1))
            continue
        out.append((path, number, line))
    return out


def _count(path: Path, lines, i: int, block: str) -> int:
    if i >= len(lines):
        raise MeshFileError(path, f"truncated: {block} has no count line")
    fields = _fields(lines[i][2])
    try:
        n = int(fields[0])
    except ValueError:
        raise MeshFileError(lines[i][0],
                            f"line {lines[i][1]}: expected the {block} count, got {lines[i][2]!r}") from None
    if n <= 0:
        raise MeshFileError(lines[i][0], f"line {lines[i][1]}: {block} count must be positive, got {n}")
    return n


def _block(path: Path, lines, start: int, n: int, width: int, block: str, dtype) -> np.ndarray:
    """Parse ``n`` lines of ``1 + width`` numbers starting at ``start``; ``(n, 1 + width)``."""
    rows = []
    for k in range(n):
        i = start + k
        if i >= len(lines) or lines[i][2].startswith("*"):
            raise MeshFileError(path, f"truncated: {block} declares {n} entries, found {k}")
        fields = _fields(lines[i][2])
        if len(fields) < 1 + width:
            raise MeshFileError(
                lines[i][0], f"line {lines[i][1]}: {block} entry needs an index and {width} values, got {lines[i][2]!r}"
            )
        rows.append(fields[: 1 + width])
    try:
        return np.asarray(rows, dtype=np.float64).astype(dtype)
    except ValueError:
        raise MeshFileError(path, f"non-numeric value in the {block} block") from None


def read_veg(path: PathLike) -> TetMesh:
    """Read a Vega FEM ``.veg`` tet mesh (format: module docstring).

    Raises:
        MeshFileError: one line naming the file and the problem — missing file, no ``*VERTICES`` or
            ``*ELEMENTS`` block, non-``TET`` elements, a block with fewer entries than its count line
            declares (a truncated file), non-finite coordinates, repeated or out-of-range indices.
    """
    path = Path(path)
    lines = _read_lines(path)
    if not lines:
        raise MeshFileError(path, "empty .veg file")
    verts: Optional[np.ndarray] = None
    tets: Optional[np.ndarray] = None
    base = 1
    i = 0
    while i < len(lines):
        _, number, line = lines[i]
        head = line.upper()
        if head.startswith("*VERTICES"):
            n = _count(path, lines, i + 1, "*VERTICES")
            rows = _block(path, lines, i + 2, n, 3, "*VERTICES", np.float64)
            index = rows[:, 0].astype(np.int64)
            base = int(index[0]) if index[0] in (0, 1) else 1
            index = index - base
            if index.min() < 0 or index.max() >= n or len(np.unique(index)) != n:
                raise MeshFileError(path, f"*VERTICES indices must be {base}..{n - 1 + base} without repeats")
            verts = np.empty((n, 3), dtype=np.float64)
            verts[index] = rows[:, 1:]
            i += 2 + n
        elif head.startswith("*ELEMENTS"):
            if i + 1 >= len(lines):
                raise MeshFileError(path, "truncated: *ELEMENTS has no element type line")
            kind = lines[i + 1][2].split()[0].upper()
            if kind != "TET":
                raise MeshFileError(path, f"*ELEMENTS of type {kind!r}: only TET (tetrahedral) meshes are supported")
            n = _count(path, lines, i + 2, "*ELEMENTS TET")
            rows = _block(path, lines, i + 3, n, 4, "*ELEMENTS TET", np.int64)
            tets = rows[:, 1:]
            i += 3 + n
        else:  # *MATERIAL, *REGION, *SECTION, ... and their contents
            i += 1
    if verts is None:
        raise MeshFileError(path, "no *VERTICES block")
    if tets is None:
        raise MeshFileError(path, "no *ELEMENTS / TET block (a .veg template must be a tet mesh)")
    if not np.isfinite(verts).all():
        raise MeshFileError(path, "NaN or infinite vertex coordinates")
    tets = tets - base
    if tets.min() < 0 or tets.max() >= len(verts):
        raise MeshFileError(
            path, f"tet vertex indices out of range (expected {base}..{len(verts) - 1 + base}, "
                  f"found {tets.min() + base}..{tets.max() + base})"
        )
    if (np.sort(tets, axis=1)[:, 1:] == np.sort(tets, axis=1)[:, :-1]).any():
        raise MeshFileError(path, "a tet repeats a vertex (degenerate element)")
    log.debug("%s: %d vertices, %d tets", path, len(verts), len(tets))
    return TetMesh(verts, tets)


def write_veg(path: PathLike, vertices: np.ndarray, tets: np.ndarray) -> Path:
    """Write a Vega ``.veg`` file (1-based indices, no material block), atomically.

    Args:
        vertices: ``(V, 3)`` positions.
        tets: ``(T, 4)`` 0-based vertex indices.
    """
    vertices, tets = np.asarray(vertices, dtype=np.float64), np.asarray(tets, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {vertices.shape}")
    if tets.ndim != 2 or tets.shape[1] != 4:
        raise ValueError(f"tets must have shape (T, 4), got {tets.shape}")

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(f"# Vega mesh file.\n# {len(vertices)} vertices, {len(tets)} elements\n\n*VERTICES\n")
            fh.write(f"{len(vertices)} 3 0 0\n")
            np.savetxt(fh, np.column_stack([np.arange(1, len(vertices) + 1), vertices]), fmt=["%d"] + ["%.9g"] * 3)
            fh.write(f"\n*ELEMENTS\nTET\n{len(tets)} 4 0\n")
            np.savetxt(fh, np.column_stack([np.arange(1, len(tets) + 1), tets + 1]), fmt="%d")

    return atomic_write(path, write)


__all__ = [
    "TetMesh", "boundary_faces", "orient_tets", "read_veg", "signed_volumes", "tet_edge_index", "tet_faces",
    "write_veg",
]
