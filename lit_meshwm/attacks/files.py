"""The evaluation attacks applied to a mesh file (``meshwm attack``, the round trip through files).

:func:`apply_attack_file` reads a file, applies one attack of the grid (:mod:`lit_meshwm.attacks.grid`)
in the unit cube, and writes the result: faithfully (only coordinates change) when the attack keeps the
connectivity, as a plain mesh otherwise.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import torch

from lit_meshwm.attacks.grid import build_grid
from lit_meshwm.errors import MeshWMError
from lit_meshwm.geometry.mesh import drop_degenerate, merge_by_position
from lit_meshwm.io import export_mesh, mesh_to_data, normalization_of, read_mesh_file

__all__ = ["apply_attack_file", "default_strength"]


def default_strength(entry) -> float:
    """An attack's default strength: its training strength, else the middle of its grid."""
    if entry.training_strength is not None:
        return float(entry.training_strength)
    return float(entry.strengths[len(entry.strengths) // 2])


def apply_attack_file(inp: Path, out: Path, name: str, strength: Optional[float] = None, seed: int = 0) -> dict:
    """Read ``inp``, apply the evaluation attack ``name`` at ``strength`` in the unit cube, write ``out``.

    The attack sees the mesh merged by position (UV seams closed). When it keeps the vertices and
    faces, the file is rewritten faithfully (every seam copy moves with its vertex); otherwise a
    plain mesh is written.

    Returns:
        A summary dict (attack, strength, vertex counts).
    """
    import trimesh

    try:
        entry = build_grid([name])[0]
    except ValueError as exc:
        raise MeshWMError(str(exc).replace("build_grid: unknown attack family", "unknown attack")) from None
    s = default_strength(entry) if strength is None else float(strength)
    src = read_mesh_file(inp)
    vertices = np.asarray(src.mesh.vertices, dtype=np.float64)
    faces = np.asarray(src.mesh.faces, dtype=np.int64)
    merged, inverse = merge_by_position(vertices)
    try:
        data = mesh_to_data(merged, drop_degenerate(inverse[faces]))
    except ValueError as exc:
        raise MeshWMError(f"{inp}: {exc}") from None
    gen = torch.Generator().manual_seed(int(seed))
    try:
        attacked = entry.attack(data, strength=s, generator=gen)
    except (ValueError, RuntimeError) as exc:
        raise MeshWMError(f"attack {entry.family} at strength {s:g}: {exc}") from None
    norm = normalization_of(data)
    pos = norm.denormalize(attacked.pos.detach().double()).numpy()  # (N', 3) in the file's units
    face = attacked.face.t().cpu().numpy()
    same_topology = (pos.shape[0] == merged.shape[0] and face.shape == data.face.t().shape
                     and bool(torch.equal(attacked.face, data.face)))
    if same_topology and not getattr(entry.attack, "changes_topology", False):
        vertices_w = vertices + (pos - merged)[inverse]  # seam copies move together
        src.write(vertices_w, out)
        n_out = src.file_vertex_count  # the same file structure
    else:
        export_mesh(trimesh.Trimesh(pos, face, process=False), out)
        n_out = len(pos)
    return {"input": str(inp), "output": str(out), "attack": entry.family, "strength": s, "seed": int(seed),
            "vertices_in": int(src.file_vertex_count), "vertices_out": int(n_out)}
