"""Checks and repairs of triangle surfaces for the procedural corpus (numpy on ``(V, 3)`` / ``(F, 3)``).

:func:`mesh_problems` says what keeps a mesh out of the corpus (non-manifold, inconsistently oriented,
degenerate, disconnected, out of the vertex bounds), :func:`surface_stats` counts its edges, boundary
loops, Euler characteristic and genus; the private helpers keep the largest component, remove the
bow-ties a cut leaves and orient triangles along a given outward direction.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from lit_meshwm.geometry.mesh import compact_faces, drop_degenerate

Mesh = tuple[np.ndarray, np.ndarray]


def _sides(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directed sides ``(3F,)`` start and end vertices of every triangle (side k: corner k -> k+1)."""
    return faces.reshape(-1), faces[:, [1, 2, 0]].reshape(-1)


def surface_stats(faces: np.ndarray, num_vertices: Optional[int] = None) -> dict:
    """Edges, boundary loops, Euler characteristic and genus of a connected manifold triangle mesh."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = int(num_vertices if num_vertices is not None else faces.max() + 1)
    a, b = _sides(faces.astype(np.int64))
    keys, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)
    bkeys = keys[counts == 1]
    loops = 0
    if len(bkeys):
        u, w = bkeys // n, bkeys % n
        g = sp.coo_matrix((np.ones(len(u)), (u, w)), shape=(n, n))
        k, lab = connected_components(g, directed=False)
        loops = len(np.unique(lab[np.concatenate([u, w])]))
    chi = n - len(keys) + len(faces)
    return {"edges": len(keys), "boundary_loops": loops, "euler": chi, "genus": (2 - chi - loops) // 2,
            "closed": loops == 0}


def mesh_problems(vertices: np.ndarray, faces: np.ndarray, min_vertices: Optional[int] = None,
                  max_vertices: Optional[int] = None) -> list[str]:
    """What is wrong with a mesh for the corpus (empty list: nothing).

    Checked: finite positions, a non-flat bounding box, face indices in range, every vertex used,
    no degenerate (repeated-index or zero-area) or duplicated triangles, every edge in at most two
    triangles, consistent orientation (no directed edge twice), every vertex manifold (its
    triangles form one fan), one connected component, vertex count within the bounds.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    n = len(v)
    out = []
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or not len(f):
        return [f"bad shapes {v.shape} / {f.shape}"]
    if min_vertices is not None and n < min_vertices:
        out.append(f"{n} vertices < {min_vertices}")
    if max_vertices is not None and n > max_vertices:
        out.append(f"{n} vertices > {max_vertices}")
    if not np.isfinite(v).all():
        return out + ["non-finite positions"]
    extent = v.max(0) - v.min(0)
    if not extent.max() > 0:
        return out + ["zero-size bounding box"]
    if f.min() < 0 or f.max() >= n:
        return out + ["face index out of range"]
    if len(np.unique(f)) != n:
        out.append(f"{n - len(np.unique(f))} unreferenced vertices")
    if len(drop_degenerate(f)) < len(f):
        return out + ["degenerate triangles (repeated vertex)"]
    area2 = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    if (area2 <= 1e-12 * float(extent.max()) ** 2).any():
        out.append(f"{int((area2 <= 1e-12 * float(extent.max()) ** 2).sum())} zero-area triangles")
    s = np.sort(f, axis=1)
    if len(np.unique((s[:, 0] * n + s[:, 1]) * n + s[:, 2])) != len(f):
        out.append("duplicated triangles")
    a, b = _sides(f)
    ukey = np.minimum(a, b) * n + np.maximum(a, b)
    _, inverse, counts = np.unique(ukey, return_inverse=True, return_counts=True)
    if (counts > 2).any():
        return out + [f"{int((counts > 2).sum())} edges in more than two triangles"]
    if len(np.unique(a * n + b)) != len(a):
        out.append("inconsistent orientation (a directed edge twice)")
    # vertex manifoldness: corners (face, k) of one vertex joined across shared edges form one fan
    order = np.argsort(inverse, kind="stable")
    paired = counts[inverse[order]] == 2
    first, second = order[paired][0::2], order[paired][1::2]  # sides (3F index) sharing an edge
    fa, ka = first // 3, first % 3
    fb, kb = second // 3, second % 3
    same = f[fb, kb] == f[fa, ka]  # second side runs the same way (only if orientation is inconsistent)
    ua, wa = fa * 3 + ka, fa * 3 + (ka + 1) % 3  # corners of the side's start / end vertex in face a
    ub = np.where(same, fb * 3 + kb, fb * 3 + (kb + 1) % 3)
    wb = np.where(same, fb * 3 + (kb + 1) % 3, fb * 3 + kb)
    m = 3 * len(f)
    g = sp.coo_matrix((np.ones(2 * len(ua)), (np.concatenate([ua, wa]), np.concatenate([ub, wb]))), shape=(m, m))
    fans = connected_components(g, directed=False)[0]
    if fans != len(np.unique(f)):
        out.append(f"{fans - len(np.unique(f))} non-manifold vertices (more than one fan)")
    g = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    parts = connected_components(g, directed=False)[0]
    if parts != 1:
        out.append(f"{parts} connected components")
    return out


def _largest_component(v: np.ndarray, f: np.ndarray) -> Mesh:
    """The connected component with the most triangles (compacted)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = len(v)
    a, b = _sides(f)
    k, lab = connected_components(sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    if k > 1:
        fl = lab[f[:, 0]]
        f = f[fl == np.bincount(fl).argmax()]
    return compact_faces(v, f)


def _remove_bowties(v: np.ndarray, f: np.ndarray, rounds: int = 6) -> Mesh:
    """Remove the triangles around vertices with more than two boundary edges (bow-ties left by cuts)."""
    for _ in range(rounds):
        n = len(v)
        a, b = _sides(f)
        _, inv, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_inverse=True, return_counts=True)
        bnd = counts[inv] == 1
        per_vertex = np.bincount(np.concatenate([a[bnd], b[bnd]]), minlength=n)
        bad = per_vertex > 2
        if not bad.any():
            break
        f = f[~bad[f].any(1)]
        v, f = _largest_component(v, f)
    return v, f


def _orient(v: np.ndarray, f: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Flip the triangles whose normal points against ``outward`` ``(F, 3)``."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    flip = (n * outward).sum(1) < 0
    f = f.copy()
    f[flip] = f[flip][:, [0, 2, 1]]
    return f
