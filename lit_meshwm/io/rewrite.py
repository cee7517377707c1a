"""Faithful same-format rewrites: only what the watermark changes is rewritten, byte for byte.

OBJ and ASCII OFF are rewritten line by line (``v`` coordinates replaced, ``vn`` normals recomputed,
every other line byte-identical); a PLY whose vertex element comes first with scalar properties is
rewritten in place (x/y/z and nx/ny/nz replaced, every other property and element byte-identical,
ASCII or binary as given). Each function returns the new file's bytes, or ``None`` when the layout is
one it does not handle (the caller then exports through trimesh).
"""
from __future__ import annotations

import gc
import logging
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from lit_meshwm.geometry.mesh import merge_by_position, vertex_normals_np

logger = logging.getLogger(__name__)

__all__ = ["off_counts", "ply_header", "rewrite_obj", "rewrite_off", "rewrite_ply", "warn_missing_materials"]

_FLOAT_TYPES = {"float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_PLY_TYPES = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
              "int8": "i1", "uint8": "u1", "int16": "i2", "uint16": "u2", "int32": "i4", "uint32": "u4",
              **_FLOAT_TYPES}


def _fmt(x: float) -> bytes:
    return b"%.10g" % x


@contextmanager
def _no_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector while millions of small objects are made (line rewrites)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def rewrite_obj(raw: bytes, mesh_vertices: np.ndarray, vertices_w: np.ndarray) -> bytes:
    """The OBJ text with every ``v`` line moved by the displacement of the vertex at its position.

    ``mesh_vertices``/``vertices_w`` are trimesh's (seam-split) vertices before/after; file ``v``
    lines are matched to them by exact position, so UV seams and unreferenced vertices are handled.
    ``vn`` lines are recomputed as the area-weighted mean normal of the faces that use them.
    """
    with _no_gc():
        return __rewrite_obj_lines(raw, mesh_vertices, vertices_w)


def __rewrite_obj_lines(raw: bytes, mesh_vertices: np.ndarray, vertices_w: np.ndarray) -> bytes:
    lines = raw.splitlines(keepends=True)
    v_rows = [i for i, line in enumerate(lines) if line.startswith((b"v ", b"v\t"))]
    flat = b" ".join([lines[i][2:] for i in v_rows]).split()
    simple = len(flat) == 3 * len(v_rows)  # every v line is "v x y z": parse and write in bulk
    if simple:
        file_pos = np.array(flat, dtype=np.float64).reshape(-1, 3)
        tails = None
    else:  # w or colour columns: keep them
        tokens = [lines[i].split() for i in v_rows]
        file_pos = np.array([[float(t) for t in tok[1:4]] for tok in tokens], dtype=np.float64).reshape(-1, 3)
        tails = [tok[4:] for tok in tokens]
    mesh_vertices = np.asarray(mesh_vertices, dtype=np.float64)
    disp = np.asarray(vertices_w, dtype=np.float64) - mesh_vertices
    if file_pos.shape == mesh_vertices.shape and np.array_equal(file_pos, mesh_vertices):
        new_pos = file_pos + disp  # no seams, nothing dropped: same order
    else:
        both, inverse = merge_by_position(np.concatenate([mesh_vertices, file_pos]))
        by_position = np.zeros((len(both), 3))
        by_position[inverse[: len(mesh_vertices)]] = disp
        new_pos = file_pos + by_position[inverse[len(mesh_vertices):]]
    for j, (row, p) in enumerate(zip(v_rows, new_pos.tolist())):
        line = lines[row]
        ending = b"\n" if line.endswith(b"\n") and not line.endswith(b"\r\n") else line[len(line.rstrip(b"\r\n")):]
        if tails is None or not tails[j]:
            lines[row] = b"v %.10g %.10g %.10g%s" % (p[0], p[1], p[2], ending)
        else:
            lines[row] = b"v %.10g %.10g %.10g %s%s" % (p[0], p[1], p[2], b" ".join(tails[j]), ending)
    vn_rows = [i for i, line in enumerate(lines) if line[:3] == b"vn " or line[:3] == b"vn\t"]
    if vn_rows:
        normals = _obj_vn_normals(lines, new_pos, len(vn_rows))
        for j, row in enumerate(vn_rows):
            n = normals[j]
            norm = float(np.linalg.norm(n))
            if norm > 0:
                line = lines[row]
                ending = line[len(line.rstrip(b"\r\n")):]
                lines[row] = b"vn " + b" ".join(b"%.6f" % c for c in n / norm) + ending
    return b"".join(lines)


def _obj_vn_normals(lines: list, pos: np.ndarray, num_vn: int) -> np.ndarray:
    """Sum of (area-weighted, Newell) normals of the faces referencing each ``vn`` index."""
    acc = np.zeros((num_vn, 3))
    nv = nvn = 0
    for line in lines:
        head = line[:3]
        if head[:2] in (b"v ", b"v\t"):
            nv += 1
        elif head in (b"vn ", b"vn\t"):
            nvn += 1
        elif head[:2] in (b"f ", b"f\t"):
            vi, ni = [], []
            for corner in line.split()[1:]:
                parts = corner.split(b"/")
                a = int(parts[0])
                vi.append(a - 1 if a > 0 else nv + a)
                if len(parts) > 2 and parts[2]:
                    b = int(parts[2])
                    ni.append(b - 1 if b > 0 else nvn + b)
            if len(vi) < 3 or not ni:
                continue
            p = pos[vi]
            normal = 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(0)  # Newell: area-weighted
            for b in ni:
                if 0 <= b < num_vn:
                    acc[b] += normal
    return acc


def warn_missing_materials(raw: bytes, src: Path, out: Path) -> None:
    if src.resolve().parent == out.resolve().parent:
        return
    for line in raw.splitlines():
        if line.startswith(b"mtllib"):
            for name in line.split()[1:]:
                target = out.parent / name.decode("utf-8", "replace")
                if not target.exists():
                    logger.warning("%s references material file %s, which is not next to the output: copy it "
                                   "from %s", out, target.name, src.parent)


def _off_content_lines(raw: bytes) -> Iterator[tuple[int, list]]:
    """``(line index, tokens)`` of the non-empty, non-comment lines."""
    for i, line in enumerate(raw.splitlines(keepends=True)):
        toks = line.split(b"#", 1)[0].split()
        if toks:
            yield i, toks


def _off_layout(raw: bytes):
    """``(header tokens, counts, first vertex line index)`` of an ASCII OFF, or ``None``."""
    it = _off_content_lines(raw)
    try:
        i, toks = next(it)
    except StopIteration:
        return None
    head = toks[0].upper()
    if not head.endswith(b"OFF") or b"BINARY" in b" ".join(toks).upper() or head[:-3].strip(b"CNST") != b"":
        return None
    rest = toks[1:]
    if len(rest) < 2:
        try:
            i, rest = next(it)
        except StopIteration:
            return None
    try:
        counts = (int(rest[0]), int(rest[1]))
    except (ValueError, IndexError):
        return None
    return head, counts, it


def off_counts(raw: bytes) -> Optional[tuple[int, int]]:
    layout = _off_layout(raw)
    return None if layout is None else layout[1]


def rewrite_off(raw: bytes, vertices_w: np.ndarray) -> Optional[bytes]:
    """ASCII OFF with the vertex lines' coordinates replaced (normals for NOFF recomputed from nothing: kept)."""
    layout = _off_layout(raw)
    if layout is None or layout[1][0] != len(vertices_w):
        return None
    _, (nv, _), it = layout
    lines = raw.splitlines(keepends=True)
    for j in range(nv):
        try:
            i, toks = next(it)
        except StopIteration:
            return None
        line = lines[i]
        ending = line[len(line.rstrip(b"\r\n")):]
        comment = b"#" + line.split(b"#", 1)[1].rstrip(b"\r\n") if b"#" in line else b""
        p = vertices_w[j]
        lines[i] = (b" ".join([_fmt(p[0]), _fmt(p[1]), _fmt(p[2])] + toks[3:])
                    + (b" " + comment if comment else b"") + ending)
    return b"".join(lines)


def ply_header(raw: bytes) -> Optional[dict]:
    end = raw.find(b"end_header")
    if not raw.startswith(b"ply") or end < 0:
        return None
    nl = raw.find(b"\n", end)
    if nl < 0:
        return None
    fmt: Optional[str] = None
    elements: list[tuple[str, int, list[list[str]]]] = []  # (name, count, properties)
    for line in raw[:end].splitlines():
        toks = line.split()
        if not toks:
            continue
        if toks[0] == b"format" and len(toks) > 1:
            fmt = toks[1].decode()
        elif toks[0] == b"element" and len(toks) >= 3:
            elements.append((toks[1].decode(), int(toks[2]), []))
        elif toks[0] == b"property" and elements:
            elements[-1][2].append([t.decode() for t in toks[1:]])
    return {"format": fmt, "elements": elements, "data_start": nl + 1}


def rewrite_ply(raw: bytes, vertices_w: np.ndarray, faces: np.ndarray) -> Optional[bytes]:
    """PLY with x/y/z (and nx/ny/nz) of the first element ``vertex`` replaced; ``None`` if unsupported."""
    header = ply_header(raw)
    if header is None or not header["elements"] or header["elements"][0][0] != "vertex":
        return None
    _, count, props = header["elements"][0]
    if count != len(vertices_w) or any(p[0] == "list" for p in props):
        return None
    names = [p[1] for p in props]
    if not {"x", "y", "z"} <= set(names) or any(_PLY_TYPES.get(p[0]) not in ("f4", "f8")
                                                for p in props if p[1] in ("x", "y", "z")):
        return None
    has_normals = {"nx", "ny", "nz"} <= set(names)
    normals = vertex_normals_np(vertices_w, faces) if has_normals else None
    fmt, start = header["format"], header["data_start"]
    if fmt in ("binary_little_endian", "binary_big_endian"):
        order = "<" if fmt == "binary_little_endian" else ">"
        try:
            dtype = np.dtype([(n, order + _PLY_TYPES[p[0]]) for n, p in zip(names, props)])
        except KeyError:
            return None
        block = np.frombuffer(raw, dtype=dtype, count=count, offset=start).copy()
        for c, axis in enumerate("xyz"):
            block[axis] = vertices_w[:, c]
            if normals is not None:
                block["n" + axis] = normals[:, c]
        return raw[:start] + block.tobytes() + raw[start + count * dtype.itemsize:]
    if fmt != "ascii":
        return None
    body = raw[start:].splitlines(keepends=True)
    col = {n: i for i, n in enumerate(names)}
    out, j = [], 0
    for line in body:
        if j < count and line.strip():
            toks = line.split()
            if len(toks) < len(names):
                return None
            for c, axis in enumerate("xyz"):
                toks[col[axis]] = _fmt(vertices_w[j, c])
                if normals is not None:
                    toks[col["n" + axis]] = b"%.6f" % normals[j, c]
            ending = line[len(line.rstrip(b"\r\n")):]
            out.append(b" ".join(toks) + ending)
            j += 1
        else:
            out.append(line)
    return raw[:start] + b"".join(out) if j == count else None
