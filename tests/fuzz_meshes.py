"""Malformed mesh files for the fault suite: seeds in every format, then truncations, byte flips,
huge header counts and deep or cyclic scene graphs (deterministic for a given seed)."""
from __future__ import annotations

import json
import struct

import numpy as np
import trimesh

FORMATS = ("obj", "ply", "ply_binary", "off", "stl", "stl_ascii", "glb")


def seed_files() -> dict[str, bytes]:
    """One small valid mesh per format: ``{"name.ext": bytes}``."""
    mesh = trimesh.creation.icosphere(subdivisions=1)
    out = {}
    for fmt in FORMATS:
        ext = fmt.split("_")[0]
        kind = {"ply_binary": "ply", "stl_ascii": "stl_ascii"}.get(fmt, ext)
        if fmt == "ply":
            data = trimesh.exchange.ply.export_ply(mesh, encoding="ascii")
        elif fmt == "ply_binary":
            data = trimesh.exchange.ply.export_ply(mesh, encoding="binary")
        elif fmt == "glb":
            scene = trimesh.Scene()
            scene.add_geometry(mesh, node_name="a", geom_name="ball")
            scene.add_geometry(mesh.copy().apply_translation([2.0, 0, 0]), node_name="b", geom_name="ball2")
            data = scene.export(file_type="glb")
        else:
            data = mesh.export(file_type=kind)
        out[f"seed_{fmt}.{ext}"] = data if isinstance(data, bytes) else data.encode()
    return out


def _glb(doc: dict, binary: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def _glb_parts(glb: bytes) -> tuple[dict, bytes]:
    n = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20:20 + n])
    m = struct.unpack_from("<I", glb, 20 + n)[0]
    return doc, glb[28 + n:28 + n + m]


def crafted_files(seeds: dict[str, bytes]) -> dict[str, bytes]:
    """Headers that lie (huge or negative counts), index overflows and hostile scene graphs."""
    out = {
        "huge_ply_vertices.ply": b"ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n"
                                 b"property float y\nproperty float z\nelement face 1\n"
                                 b"property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "huge_ply_faces_binary.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                     b"property float y\nproperty float z\nelement face 999999999999\n"
                                     b"property list uchar int vertex_indices\nend_header\n" + b"\0" * 60,
        "negative_ply_count.ply": b"ply\nformat ascii 1.0\nelement vertex -5\nproperty float x\nend_header\n",
        "huge_off_counts.off": b"OFF\n999999999999 999999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "huge_stl_count.stl": b"\0" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 100,
        "obj_index_overflow.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 99999999999999999999\nf 1 2 3\n",
        "obj_negative_index.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf -9 -8 -7\n",
        "obj_huge_float.obj": b"v 1e400 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n",
        "obj_binary_junk.obj": bytes(range(256)) * 8,
        "ply_no_end_header.ply": b"ply\nformat ascii 1.0\nelement vertex 3\n" * 200,
    }
    doc, binary = _glb_parts(seeds["seed_glb.glb"])
    deep = json.loads(json.dumps(doc))  # a chain of 20000 nested nodes above the meshes
    base = len(deep["nodes"])
    deep["nodes"] += [{"children": [base + i + 1]} for i in range(19999)] + [{"children": list(range(base))}]
    deep["scenes"][0]["nodes"] = [base]
    out["deep_scene_graph.glb"] = _glb(deep, binary)
    cyclic = json.loads(json.dumps(doc))  # a node that is its own grandchild
    n = len(cyclic["nodes"])
    cyclic["nodes"] += [{"children": [n + 1]}, {"children": [n]}]
    cyclic["scenes"][0]["nodes"].append(n)
    out["cyclic_scene_graph.glb"] = _glb(cyclic, binary)
    huge = json.loads(json.dumps(doc))
    for acc in huge["accessors"]:
        acc["count"] = 2 ** 40
    out["huge_accessor_count.glb"] = _glb(huge, binary)
    wide = json.loads(json.dumps(doc))  # a node listed 5000 times: 5000 instances of one mesh
    wide["scenes"][0]["nodes"] = wide["scenes"][0]["nodes"] * 2500
    out["many_instances.glb"] = _glb(wide, binary)
    return out


def mutated_files(seeds: dict[str, bytes], n: int, seed: int = 0) -> dict[str, bytes]:
    """``n`` random truncations and byte flips of the seeds."""
    rng = np.random.default_rng(seed)
    names = sorted(seeds)
    out = {}
    for i in range(n):
        name = names[i % len(names)]
        data = bytearray(seeds[name])
        stem, ext = name.rsplit(".", 1)
        if rng.random() < 0.4:
            data = data[: int(rng.integers(1, len(data)))]
            kind = "trunc"
        else:
            for _ in range(int(rng.integers(1, 9))):
                j = int(rng.integers(0, len(data)))
                data[j] = int(rng.integers(0, 256)) if rng.random() < 0.5 else data[j] ^ (1 << int(rng.integers(0, 8)))
            kind = "flip"
        out[f"{stem}_{kind}{i:04d}.{ext}"] = bytes(data)
    return out
