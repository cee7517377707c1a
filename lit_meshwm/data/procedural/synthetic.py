"""Procedural meshes: tiny shapes for tests and smooth random deformations for the debug config."""
from __future__ import annotations

import numpy as np


def icosphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere (``subdivisions=1`` -> 42 vertices, 2 -> 162, 3 -> 642)."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices), np.asarray(m.faces)


def torus(major: int = 24, minor: int = 12, r_major: float = 1.0, r_minor: float = 0.35):
    """A genus-1 torus on a ``major x minor`` grid."""
    u, v = np.meshgrid(np.arange(major), np.arange(minor), indexing="ij")
    a, b = 2 * np.pi * u / major, 2 * np.pi * v / minor
    verts = np.stack(
        [(r_major + r_minor * np.cos(b)) * np.cos(a), (r_major + r_minor * np.cos(b)) * np.sin(a), r_minor * np.sin(b)],
        -1,
    ).reshape(-1, 3)
    i, j = u.ravel(), v.ravel()
    p00 = i * minor + j
    p10 = ((i + 1) % major) * minor + j
    p01 = i * minor + (j + 1) % minor
    p11 = ((i + 1) % major) * minor + (j + 1) % minor
    faces = np.concatenate([np.stack([p00, p10, p11], -1), np.stack([p00, p11, p01], -1)])
    return verts, faces


def grid_patch(n: int = 8, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """An open, flat ``n x n``-vertex square patch in the z = 0 plane (it has a boundary)."""
    u, v = np.meshgrid(np.linspace(0, size, n), np.linspace(0, size, n), indexing="ij")
    verts = np.stack([u.ravel(), v.ravel(), np.zeros(n * n)], -1)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    p = (i * n + j).ravel()
    faces = np.concatenate([np.stack([p, p + n, p + n + 1], -1), np.stack([p, p + n + 1, p + 1], -1)])
    return verts, faces


def smooth_deformations(verts: np.ndarray, num: int, seed: int = 0, amplitude: float = 0.15, num_waves: int = 6):
    """``num`` smooth random deformations of ``verts`` ``(V, 3) -> (num, V, 3)`` float32: a sum of random
    low-frequency sinusoidal displacement fields plus a random anisotropic scaling."""
    rng = np.random.default_rng(seed)
    v = verts / np.abs(verts).max()
    freq = rng.normal(0.0, 1.5, size=(num, num_waves, 3))  # (T, K, 3)
    phase = rng.uniform(0, 2 * np.pi, size=(num, num_waves, 1))
    direction = rng.normal(size=(num, num_waves, 3))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    arg = np.einsum("tkc,vc->tkv", freq, v) + phase  # (T, K, V)
    disp = np.einsum("tkv,tkc->tvc", np.sin(arg), direction) * amplitude / np.sqrt(num_waves)
    scale = rng.uniform(0.85, 1.15, size=(num, 1, 3))
    return ((v[None] + disp) * scale).astype(np.float32)
