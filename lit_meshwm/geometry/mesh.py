"""Mesh preparation in numpy: merging seams, compacting, clustering, carrying a field between meshes.

These run on ``(vertices (V, 3), faces (F, 3))`` numpy arrays, the layout of mesh files, before a mesh
becomes a PyG ``Data`` and after a displacement comes back from the networks; each is linear or
``n log n`` in the number of vertices. The watermarking pipeline (:mod:`lit_meshwm.watermark`), the
procedural data and the evaluation harness share them (one copy each).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from lit_meshwm.geometry.coarsen import cluster_faces, cluster_mean, splitmix64_finalize

__all__ = [
    "cluster_vertices",
    "compact",
    "compact_faces",
    "count_problems",
    "cross3",
    "drop_degenerate",
    "face_corners",
    "merge_by_position",
    "merge_seams",
    "shepard_weights",
    "smooth_field",
    "transfer_displacement",
    "vertex_normals_np",
]

TRANSFER_NEIGHBOURS = 4  # proxy vertices a displacement is interpolated from
MAX_SMOOTH_ITERATIONS = 20
_CHUNK = 1 << 16


def merge_by_position(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices with bit-identical coordinates (UV seams, STL triangle soups).

    Args:
        vertices: ``(V, 3)`` float.

    Returns:
        ``(unique (U, 3) float64, inverse (V,) int64)`` with ``unique[inverse] == vertices``;
        unique vertices are in order of first occurrence.
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64) + 0.0  # -0.0 -> 0.0
    words = v.view(np.uint64).reshape(-1, 3)
    with np.errstate(over="ignore"):
        h = splitmix64_finalize(words[:, 0] ^ splitmix64_finalize(words[:, 1] ^ splitmix64_finalize(words[:, 2])))
    if len(np.unique(h)) == len(h):  # no two positions alike (no seam): a sort of words, not of 24-byte keys
        return v, np.arange(len(v))
    key = v.view(np.dtype((np.void, 24))).ravel()
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return v[first[order]], rank[inverse.ravel()]


def merge_seams(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`merge_by_position` of the copies of a vertex along a UV seam (or in a triangle soup) only.

    Such copies never share an edge, and their neighbours along the seam are copies too. Vertices that an
    attack snapped together (quantisation: two vertices in one grid cell) are usually joined by an edge,
    or alone with no coincident neighbour: they stay apart, so the network's graph, and the proxy's
    clusters (:mod:`lit_meshwm.geometry.coarsen`), are those of the mesh before the attack.

    Returns:
        ``(unique (U, 3) float64, inverse (V,) int64)``, unique vertices in order of first occurrence.
    """
    merged, inverse = merge_by_position(vertices)
    if len(merged) == len(vertices) or len(faces) == 0:
        return merged, inverse
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])  # (6F, 2) both directions
    ga, gb = inverse[e[:, 0]], inverse[e[:, 1]]
    multi = np.bincount(inverse, minlength=len(merged)) > 1  # (U,) groups of several copies
    seam = np.zeros(len(merged), dtype=bool)
    seam[ga[multi[gb] & (ga != gb)]] = True  # a neighbour is a copied vertex too
    seam[ga[(ga == gb) & (e[:, 0] != e[:, 1])]] = False  # an edge inside the group: snapped neighbours
    if seam[multi].all():
        return merged, inverse
    key = np.where(seam[inverse], inverse, len(merged) + np.arange(len(vertices)))
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    v = np.ascontiguousarray(vertices, dtype=np.float64) + 0.0
    return v[first[order]], rank[inv.ravel()]


def drop_degenerate(faces: np.ndarray) -> np.ndarray:
    """Faces with three distinct indices."""
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return faces[keep]


def compact(pos: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drop vertices no face references: ``(pos', faces', new_id (N,) with -1 for dropped)``."""
    used = np.zeros(len(pos), dtype=bool)
    used[faces.ravel()] = True
    new_id = np.full(len(pos), -1, dtype=np.int64)
    new_id[used] = np.arange(int(used.sum()))
    return pos[used], new_id[faces], new_id


def compact_faces(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop degenerate faces, then unreferenced vertices: ``(vertices', faces')``."""
    v, f, _ = compact(vertices, drop_degenerate(np.asarray(faces)))
    return v, f


def face_corners(x: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces' corner positions ``(3 components, 3 corners, F)`` of ``x (V, 3)``, component-major (by
    ``np.take`` on the transposed arrays: several times faster than ``x[faces]``)."""
    xt = np.ascontiguousarray(np.asarray(x, dtype=np.float64).T)  # (3, V)
    return np.take(xt, np.ascontiguousarray(np.asarray(faces, dtype=np.int64).T), axis=1)


def cross3(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(a x b (3, F), |a x b| (F,))`` of component-major ``a, b (3, F)`` (``np.cross`` is slower)."""
    n = np.empty_like(a)
    n[0] = a[1] * b[2] - a[2] * b[1]
    n[1] = a[2] * b[0] - a[0] * b[2]
    n[2] = a[0] * b[1] - a[1] * b[0]
    return n, np.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])


def count_problems(pos: np.ndarray, faces: np.ndarray) -> tuple[int, int]:
    """``(zero-area faces, non-manifold edges)`` of a merged mesh."""
    import scipy.sparse as sp

    corners = face_corners(pos, faces)
    _, norm = cross3(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    scale = max(float(np.ptp(pos, axis=0).max()), 1e-300)
    zero_area = int((norm <= 1e-12 * scale**2).sum())
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()  # every face's three edges
    n = int(faces.max()) + 1
    uses = sp.coo_matrix((np.ones(len(a), dtype=np.int32), (np.minimum(a, b), np.maximum(a, b))), shape=(n, n)).tocsr()
    uses.sum_duplicates()  # the faces at each edge (a sparse matrix's counting sort: no sort of all the edges)
    return zero_area, int((uses.data > 2).sum())


def cluster_vertices(
    pos: np.ndarray, faces: np.ndarray, target: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Uniform vertex clustering: one vertex (the mean) per occupied grid cell.

    The cell size is set from the surface area so that about ``target`` cells are occupied. Linear
    in the mesh size; merges UV-seam duplicates on the way.

    Args:
        pos: ``(V, 3)`` float, faces ``(F, 3)`` int.
        target: Wanted number of clusters.

    Returns:
        ``(cluster_pos (C, 3), cluster_faces (F', 3), inverse (V,))``; degenerate and duplicate faces removed.
    """
    rng = np.random.default_rng(seed)
    sample = faces if len(faces) <= 20000 else faces[rng.integers(0, len(faces), 20000)]
    a, b, c = pos[sample[:, 0]], pos[sample[:, 1]], pos[sample[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).mean() * len(faces)  # estimate
    h = math.sqrt(max(area, 1e-300) / max(target, 1))
    cell = np.floor((pos - pos.min(0)) / h).astype(np.int64)  # (V, 3)
    dims = cell.max(0) + 1
    key = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
    _, inverse = np.unique(key, return_inverse=True)
    inverse = inverse.ravel()
    cpos = cluster_mean(np.asarray(pos, dtype=np.float64), inverse)
    return cpos, cluster_faces(faces, inverse, len(cpos)), inverse


def shepard_weights(dist: np.ndarray) -> np.ndarray:
    """Modified Shepard weights over ``K + 1`` neighbour distances ``(Q, K + 1) -> (Q, K + 1)``, rows summing to 1.

    ``w_i = ((R - d_i)_+ / (R d_i))^2`` with ``R`` the largest of the ``K + 1`` distances (whose own
    weight is 0): a weight fades to 0 as its neighbour leaves the set, so the interpolant is
    continuous, and a query on a proxy vertex takes that vertex's value.
    """
    d = np.maximum(dist, 1e-12)  # (Q, K + 1)
    r = d.max(axis=1, keepdims=True)  # (Q, 1)
    w = np.square((r - d) / (r * d))  # (Q, K + 1)
    total = w.sum(axis=1, keepdims=True)
    flat = total[:, 0] <= 0
    if flat.any():  # every candidate at the same distance: plain average
        w[flat] = 1.0
        total[flat] = w.shape[1]
    w /= total
    return w


def smooth_field(field: np.ndarray, faces: np.ndarray, iterations: int, lam: float = 0.5) -> np.ndarray:
    """``iterations`` (at most ``MAX_SMOOTH_ITERATIONS``) steps of ``f <- (1 - lam) f + lam mean_nbrs(f)``
    of a per-vertex field ``(P, C)`` over the mesh ``faces (F, 3)``.

    A displacement carried from a proxy by Shepard interpolation has kinks at the proxy's spacing, and
    a dense mesh shows them as dents: with the default model on armadillo_remeshed (14.6k vertices, 2k
    proxy) l_cur reads 1.0 without smoothing and 0.015 after 20 steps. It costs bits: the proxy that
    extraction rebuilds sees some of what is smoothed away (``docs/embedding.md`` has the table).
    """
    import torch  # torch only here: the robust budget's path (the default one never imports it)

    from lit_meshwm.geometry.adjacency import mean_adjacency
    from lit_meshwm.geometry.edges import edges_from_faces

    iterations = int(min(max(iterations, 0), MAX_SMOOTH_ITERATIONS))
    if iterations == 0 or len(faces) == 0:
        return field
    n = len(field)
    edge_index = edges_from_faces(torch.as_tensor(np.asarray(faces, dtype=np.int64).T.copy()), n)
    mean = mean_adjacency(edge_index, n, dtype=torch.float64)  # (n, n) CSR, rows average the neighbours
    keep = torch.bincount(edge_index[0], minlength=n).gt(0).unsqueeze(1)  # (n, 1): vertices with neighbours
    out = torch.as_tensor(np.asarray(field, dtype=np.float64))
    for _ in range(iterations):
        out = torch.where(keep, (1.0 - lam) * out + lam * (mean @ out), out)
    return out.numpy()


def transfer_displacement(
    points: np.ndarray,
    proxy_pos: np.ndarray,
    proxy_disp: np.ndarray,
    k: int = TRANSFER_NEIGHBOURS,
    anchors: Optional[np.ndarray] = None,
    anchor_of: Optional[np.ndarray] = None,
) -> np.ndarray:
    """Carry a per-proxy-vertex displacement field to arbitrary points (Shepard interpolation).

    Args:
        points: ``(Q, 3)`` where the field is wanted.
        proxy_pos: ``(n, 3)`` proxy vertices; ``proxy_disp`` ``(n, 3)`` their displacements.
        k: Neighbours interpolated (``k + 1`` are looked up).
        anchors: Optional ``(C, 3)`` cluster centres: neighbour sets are looked up once per anchor
            and shared by the points with ``anchor_of (Q,)`` (the weights still use each point's own
            distances), so a million points cost one tree query per cluster.

    Returns:
        ``(Q, 3)`` float64 displacements (computed in float32).
    """
    from scipy.spatial import cKDTree  # (0.3 s to import: not at start-up, e.g. for --help)

    kk = min(k + 1, len(proxy_pos))
    tree = cKDTree(proxy_pos)
    proxy32 = np.asarray(proxy_pos, dtype=np.float32)
    disp32 = np.asarray(proxy_disp, dtype=np.float32)
    if anchors is None:
        _, lookup = tree.query(points, k=kk, workers=-1)  # (Q, k + 1)
        rows = None
    else:
        _, lookup = tree.query(anchors, k=kk, workers=-1)  # (C, k + 1), shared by each anchor's points
        rows = np.asarray(anchor_of)
    lookup = lookup.reshape(-1, kk).astype(np.int32)
    out = np.empty((len(points), 3), dtype=np.float64)
    for s in range(0, len(points), _CHUNK):  # chunks keep the temporaries in cache (2x faster at 1M)
        e = min(s + _CHUNK, len(points))
        idx = lookup[s:e] if rows is None else lookup[rows[s:e]]  # (q, k + 1)
        if kk == 1:
            out[s:e] = disp32[idx[:, 0]]
            continue
        diff = proxy32[idx] - np.asarray(points[s:e], dtype=np.float32)[:, None, :]  # (q, k + 1, 3)
        dist = np.sqrt(np.einsum("qkc,qkc->qk", diff, diff))  # (q, k + 1)
        out[s:e] = np.einsum("qk,qkc->qc", shepard_weights(dist), disp32[idx])  # (q, 3)
    return out


def vertex_normals_np(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals ``(V, 3)`` (0 for vertices without faces)."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # (F, 3), twice the area
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
