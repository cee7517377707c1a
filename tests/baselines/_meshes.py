"""Small procedural meshes and helpers for the classical-baseline tests (unit-cube normalised).

These stand in for ``lit_meshwm.data.procedural.synthetic`` so the baseline tests do not depend on torch.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

Mesh = tuple[np.ndarray, np.ndarray]


def unit_cube(verts: np.ndarray) -> np.ndarray:
    """Centre the bounding box at the origin and scale its longest side to 1."""
    verts = verts - (verts.min(axis=0) + verts.max(axis=0)) / 2
    return verts / (verts.max(axis=0) - verts.min(axis=0)).max()


def _hull_sphere(num_verts: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random unit directions ``(N, 3)`` and their convex hull, oriented outwards: an irregular
    (generic, symmetry-free) closed triangulation."""
    rng = np.random.default_rng(seed)
    dirs = rng.standard_normal((num_verts, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    faces = ConvexHull(dirs).simplices.astype(np.int64)
    tri = dirs[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    outward = np.einsum("fi,fi->f", normals, tri.mean(axis=1)) > 0
    faces[~outward] = faces[~outward][:, ::-1]
    return dirs, faces


def _blob_with_norms(num_verts: int, seed: int, profile) -> Mesh:
    """An ellipsoid-like closed blob whose vertex norms about the centroid are remapped by rank (along
    the rays from the centroid): ``profile(u, rho_max)`` gives the norm of the vertex of rank ``u`` in (0, 1)."""
    dirs, faces = _hull_sphere(num_verts, seed)
    verts = dirs * np.array([1.0, 0.6, 0.4])
    for _ in range(6):
        centre = verts.mean(axis=0)
        offset = verts - centre
        rho = np.linalg.norm(offset, axis=1)
        u = (np.argsort(np.argsort(rho)) + 0.5) / num_verts  # (N,) rank in (0, 1)
        target = profile(u, rho.max())
        verts = centre + offset / rho[:, None] * target[:, None]
    return unit_cube(verts), faces


def make_blob(num_verts: int = 500, seed: int = 0) -> Mesh:
    """Irregular closed mesh whose vertex norms about the centroid are evenly spread.

    A norm-histogram method needs every bin populated; this ellipsoid-like blob has its norms
    remapped (by rank, along the rays from the centroid) to a uniform spread.
    """
    return _blob_with_norms(num_verts, seed, lambda u, rho_max: rho_max * (0.4 + 0.6 * u))


def make_banana(num_verts: int = 800, seed: int = 0) -> Mesh:
    """Irregular, bent and tapered closed mesh: distinct principal axes, clear third moments."""
    dirs, faces = _hull_sphere(num_verts, seed)
    verts = dirs * np.array([1.0, 0.35, 0.25])
    verts *= (1.0 + 0.35 * verts[:, :1])  # taper: one end fatter
    verts[:, 1] += 0.5 * verts[:, 0] ** 2  # bend
    return unit_cube(verts), faces


def make_bumpy_sphere(subdivisions: int = 3, seed: int = 0) -> Mesh:
    """Icosphere (642 / 2562 vertices) with smooth bumps, anisotropic scale and slight jitter."""
    mesh = trimesh.creation.icosphere(subdivisions)
    d = np.asarray(mesh.vertices)
    rng = np.random.default_rng(seed)
    r = (
        1
        + 0.25 * np.sin(3 * d[:, 0] + 1) * np.cos(2 * d[:, 1] + 0.5)
        + 0.15 * np.sin(5 * d[:, 2] + 0.3)
        + 0.1 * d[:, 0] + 0.01 * rng.standard_normal(len(d))
    )
    verts = d * r[:, None] * np.array([1.0, 0.8, 0.6])
    return unit_cube(verts), np.asarray(mesh.faces, dtype=np.int64)


def make_mirror_symmetric_blob(subdivisions: int = 4) -> Mesh:
    """Icosphere with smooth bumps, symmetric under ``x -> -x`` (like spot the cow): the vertex
    norms about the centroid come in tied pairs, also at the bin edges (2562 vertices)."""
    mesh = trimesh.creation.icosphere(subdivisions)
    d = np.asarray(mesh.vertices)
    r = 1 + 0.25 * np.sin(3 * d[:, 1] + 1) * np.cos(2 * d[:, 2] + 0.5) + 0.2 * d[:, 0] ** 2
    verts = d * r[:, None] * np.array([1.0, 0.8, 0.6])
    verts[:, 0] = np.where(d[:, 0] < 0, -np.abs(verts[:, 0]), np.abs(verts[:, 0]))
    return unit_cube(verts), np.asarray(mesh.faces, dtype=np.int64)


def make_torus(seed: int = 0) -> Mesh:
    """Jittered, waved torus (1152 vertices, genus 1)."""
    mesh = trimesh.creation.torus(1.0, 0.35, major_sections=48, minor_sections=24)
    v = np.asarray(mesh.vertices)
    rng = np.random.default_rng(seed)
    v = v * (1 + 0.1 * np.sin(2 * v[:, [0]] + v[:, [2]])) + 0.01 * rng.standard_normal(v.shape)
    return unit_cube(v), np.asarray(mesh.faces, dtype=np.int64)


def random_bits(num_bits: int = 64, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 2, num_bits).astype(np.uint8)


def similarity(verts: np.ndarray, seed: int = 0) -> np.ndarray:
    """A random rotation, a uniform scale of 1.7 and a translation."""
    rot = Rotation.random(random_state=seed).as_matrix()
    return verts @ rot.T * 1.7 + np.array([0.3, -2.0, 1.0])


def permute_vertices(
    verts: np.ndarray, faces: np.ndarray, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Relabel the vertices by a random permutation; returns ``(verts[perm], faces', perm)``."""
    perm = np.random.default_rng(seed).permutation(verts.shape[0])
    inverse = np.argsort(perm)
    return verts[perm], inverse[faces], perm


def hausdorff_vertices(verts: np.ndarray, verts_w: np.ndarray) -> float:
    """Largest vertex displacement (the vertex Hausdorff distance for a fixed correspondence)."""
    return float(np.linalg.norm(verts_w - verts, axis=1).max())


def make_spiky_blob(num_verts: int = 500, num_spikes: int = 3, seed: int = 0) -> Mesh:
    """The blob of :func:`make_blob` with ``num_spikes`` vertices pulled out to about twice the
    radius: Cho's equal-width bins between ``rho_min`` and ``rho_max`` leave the bins between the
    blob and the spikes empty (with ``trim=0``)."""
    verts, faces = make_blob(num_verts, seed)
    centre = verts.mean(axis=0)
    rho = np.linalg.norm(verts - centre, axis=1)
    far = np.argsort(rho)[-num_spikes:]
    scale = np.linspace(1.7, 2.0, num_spikes)
    verts = verts.copy()
    verts[far] = centre + (verts[far] - centre) * scale[:, None]
    return unit_cube(verts), faces


def make_gapped_blob(num_verts: int = 600, seed: int = 0) -> Mesh:
    """An irregular closed mesh whose vertex norms about the centroid have a gap in the middle
    (an inner and an outer band, like a hand's palm and fingertips): equal-width bins leave the
    bins in the gap empty whatever the ``trim``."""
    # norms in [0.4, 0.6) and [0.82, 1.02)
    return _blob_with_norms(num_verts, seed, lambda u, rho_max: np.where(u < 0.5, 0.4 + 0.4 * u, 0.62 + 0.4 * u))


SHARED_MESHES = Path(
    os.environ.get(
        "MESHWM_SHARED_MESHES", Path(__file__).resolve().parents[2].parent / "shared" / "meshes"
    )
)


def shared_mesh_paths() -> list[Path]:
    """The real meshes of ``../shared/meshes`` (absent in a fresh clone: the tests skip)."""
    return sorted(SHARED_MESHES.glob("*.obj")) if SHARED_MESHES.is_dir() else []


@functools.lru_cache(maxsize=None)
def load_shared_mesh(path: Path) -> Mesh:
    """A real mesh, vertices merged by position (UV seams), in its unit cube, float32 values
    (cached: do not modify the arrays)."""
    mesh = trimesh.load(path, process=False, force="mesh")
    verts, index = np.unique(np.asarray(mesh.vertices), axis=0, return_inverse=True)
    faces = index.reshape(-1)[np.asarray(mesh.faces)]
    return unit_cube(verts).astype(np.float32).astype(np.float64), faces.astype(np.int64)
