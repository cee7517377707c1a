"""What the round trip runs on: the attack grid (:class:`AttackSpec`) and the meshes (:class:`MeshCase`).

The attacks are the mesh watermarking benchmark's, as the user's files meet them (rotations of any
angle, noise, smoothing, quantisation, cropping, simplification, subdivision, remeshing), applied to
arrays in the mesh's own units by :func:`attack_arrays`. The meshes are files (real meshes:
``../shared/meshes`` by default), the general corpus's test split (procedural) and Hand stand-in
frames (stand-in), each labelled with its group.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from lit_meshwm.data.procedural import hand
from lit_meshwm.errors import MeshWMError
from lit_meshwm.geometry.mesh import drop_degenerate, merge_by_position
from lit_meshwm.io import MESH_SUFFIXES, mesh_to_data, normalization_of, read_mesh_file

__all__ = ["AttackSpec", "MeshCase", "attack_arrays", "default_attacks", "hand_meshes", "load_mesh_files",
           "mixed_cases", "parse_attacks", "procedural_meshes"]

GROUPS = ("real", "procedural")
HAND_SPLIT = (1554, 50, 50)


def default_shared_meshes() -> Path:
    """``../shared/meshes`` next to the repository (it may not exist)."""
    return Path(__file__).resolve().parents[3] / "shared" / "meshes"


@dataclass(frozen=True)
class AttackSpec:
    """One row of the table: an evaluation attack family (``lit_meshwm.attacks.build_grid``) at one strength.

    ``family == "identity"`` means no attack. ``source`` says where the strength comes from.
    """

    family: str
    strength: Optional[float] = None
    source: str = ""

    @property
    def key(self) -> str:
        return self.family if self.strength is None else f"{self.family}={self.strength:g}"

    def label(self) -> str:
        if self.family == "identity":
            return "no attack"
        from lit_meshwm.attacks import build_grid

        return build_grid([self.family])[0].label


def default_attacks() -> list[AttackSpec]:
    """Identity, the paper's training attacks at their training strengths, the benchmark's mild end."""
    from lit_meshwm.attacks import paper_grid

    paper = []
    for e in paper_grid():
        assert e.training_strength is not None  # every layer of the paper's grid has one
        paper.append(AttackSpec(e.family, float(e.training_strength), "paper: training strength"))
    bench = [(f, s) for f, ss in (("uniform_noise", (0.0005, 0.001)), ("quantization", (11.0, 10.0)),
                                  ("similarity", (0.0,)), ("reordering", (1.0,)), ("iterated_smoothing", (5.0,)),
                                  ("simplification", (0.1, 0.3))) for s in ss]
    return [AttackSpec("identity", None, "-")] + paper + [AttackSpec(f, s, "benchmark (SMI 2010)") for f, s in bench]


def parse_attacks(text: Optional[str]) -> list[AttackSpec]:
    """``"identity,rotation=15,quantization=10,smoothing"`` -> specs (a family alone: its training
    strength, else the middle of its grid, as ``meshwm attack``); ``None``, ``""`` or ``"default"``:
    :func:`default_attacks`."""
    from lit_meshwm.attacks import build_grid
    from lit_meshwm.attacks.files import default_strength

    if not text or text.strip() == "default":
        return default_attacks()
    out: list[AttackSpec] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item == "default":
            out += [a for a in default_attacks() if a not in out]
            continue
        if item == "identity":
            spec = AttackSpec("identity", None, "-")
        else:
            family, _, strength = item.partition("=")
            try:
                entry = build_grid([family.strip()])[0]
            except ValueError as exc:
                raise MeshWMError(str(exc).replace("build_grid: unknown attack family", "--attacks: unknown attack")
                                  ) from None
            try:
                s = float(strength) if strength else default_strength(entry)
            except ValueError:
                raise MeshWMError(f"--attacks: {item!r}: strength must be a number") from None
            if entry.training_strength is not None and s == entry.training_strength:
                source = "paper: training strength"
            elif entry.training_strength is not None:
                source = "paper layer"
            else:
                source = "benchmark (SMI 2010)"
            spec = AttackSpec(entry.family, s, source)
        if spec not in out:
            out.append(spec)
    if not out:
        raise MeshWMError("--attacks: no attack given")
    return out


def attack_arrays(vertices: np.ndarray, faces: np.ndarray, spec: AttackSpec, seed: int = 0
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Attack a mesh in its own units as ``meshwm attack`` does (mirrors ``apply_attack_file``, in memory).

    Merge by position, normalise to the unit cube, attack there with ``torch.Generator().manual_seed(seed)``,
    denormalise; when vertices and faces are kept, every (seam) copy of a vertex moves with it and the
    faces are the input's, otherwise the attacked merged mesh is returned.

    Returns:
        ``(vertices (V', 3) float64, faces (F', 3) int64)``.
    """
    import torch

    from lit_meshwm.attacks import build_grid
    from lit_meshwm.attacks.files import default_strength

    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if spec.family == "identity":
        return vertices, faces
    entry = build_grid([spec.family])[0]
    merged, inverse = merge_by_position(vertices)
    data = mesh_to_data(merged, drop_degenerate(inverse[faces]))
    strength = default_strength(entry) if spec.strength is None else float(spec.strength)  # as apply_attack_file
    attacked = entry.attack(data, strength=strength, generator=torch.Generator().manual_seed(int(seed)))
    pos = normalization_of(data).denormalize(attacked.pos.detach().double()).numpy()  # (N', 3) own units
    face = attacked.face.t().cpu().numpy()
    same_topology = (pos.shape[0] == merged.shape[0] and face.shape == data.face.t().shape
                     and bool(torch.equal(attacked.face, data.face)))
    if same_topology and not getattr(entry.attack, "changes_topology", False):
        return vertices + (pos - merged)[inverse], faces
    return pos, face.astype(np.int64)


@dataclass
class MeshCase:
    """A mesh of the benchmark: ``vertices (V, 3)`` float64 and ``faces (F, 3)`` int64 in its own units."""

    name: str
    group: str
    source: str
    vertices: np.ndarray = field(repr=False)
    faces: np.ndarray = field(repr=False)
    path: Optional[Path] = None


def load_mesh_files(paths: Sequence[str], limit: Optional[int] = None) -> list[MeshCase]:
    """Files and folders (every mesh file directly inside) -> real :class:`MeshCase`, smallest file
    first (at most ``limit``)."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files += sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in MESH_SUFFIXES)
        elif p.exists():
            files.append(p)
        else:
            raise MeshWMError(f"{p}: no such file or folder")
    seen: set[Path] = set()
    out: list[MeshCase] = []
    for f in sorted(files, key=lambda q: (q.stat().st_size, q.name)):
        if f.resolve() in seen or (limit is not None and len(out) >= limit):
            continue
        seen.add(f.resolve())
        src = read_mesh_file(f)
        out.append(MeshCase(f.stem, "real", str(f), np.asarray(src.mesh.vertices, dtype=np.float64),
                            np.asarray(src.mesh.faces, dtype=np.int64), f))
    return out


def procedural_meshes(num: int, seed: int = 0) -> list[MeshCase]:
    """The first ``num`` meshes of ``GeneralMeshDataModule(seed=seed)``'s test split (defaults: all
    families round-robin, 500-5000 vertices), named as the data module names them."""
    if num <= 0:
        return []
    from lit_meshwm.data.procedural.shapes import FAMILIES, generate_split

    meshes, names, _ = generate_split(FAMILIES, num, 2, seed, 500, 5000, label="roundtrip procedural")
    return [MeshCase(f"{fam}-{i}", "procedural", f"GeneralMeshDataModule test split, seed {seed}, mesh {i}",
                     np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64))
            for i, ((v, f), fam) in enumerate(zip(meshes, names))]


def hand_meshes(num: int, seed: int = 0) -> list[MeshCase]:
    """The first ``num`` meshes of the Hand stand-in's test split (``conf/hand.yaml``), in metres."""
    if num <= 0:
        return []
    total, start = sum(HAND_SPLIT), HAND_SPLIT[0] + HAND_SPLIT[1]
    num = min(num, HAND_SPLIT[2])
    params = hand.sample_hand_params(total, seed)[start:start + num]
    faces = np.asarray(hand.hand_template().faces, dtype=np.int64)
    return [MeshCase(f"hand_standin-test{i}", "procedural", f"Hand stand-in test split, seed {seed}, frame {start + i}",
                     np.asarray(v, dtype=np.float64), faces)
            for i, v in enumerate(hand.pose_hands(params))]


def mixed_cases(procedural: int = 11, hands: int = 2, max_vertices: Optional[int] = None) -> list[MeshCase]:
    """``procedural`` procedural meshes, ``hands`` Hand stand-in meshes, then the real meshes of
    :func:`default_shared_meshes` when that folder exists (those of at most ``max_vertices``)."""
    cases = procedural_meshes(procedural) + hand_meshes(hands)
    shared = default_shared_meshes()
    if shared.is_dir():
        cases += [m for m in load_mesh_files([str(shared)])
                  if max_vertices is None or len(m.vertices) <= max_vertices]
    return cases
