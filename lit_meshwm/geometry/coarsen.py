"""A proxy of a large mesh that extraction can rebuild exactly: coarsening by connectivity alone.

A network trained on ~1k-vertex meshes reads a large mesh through a proxy of a few thousand vertices.
The proxy must be one that extraction, given only the watermarked (and maybe attacked) mesh, builds
again. A quadric decimation does not: the watermark moves the vertices by about the proxy's spacing, the
decimator collapses other edges, and the proxy extraction reads is another tessellation of the surface
than the one the message was embedded on (measured through the API on three real meshes of 7k-50k
vertices: 0-2 % of the texts back without any attack, 72-85 % of the bits).

:func:`coarsen_mesh` clusters the vertices by **connectivity only**: repeated, size-balanced matching of
neighbouring clusters (locally dominant edges, as in multilevel graph partitioners), each proxy vertex the
mean of its cluster. The clusters depend on the faces and on vertex names, never on the positions, so the
watermarked mesh, and any attack that moves vertices without re-meshing (noise, smoothing, rotation,
similarity, quantisation), has the same proxy, whose vertices moved by the mean of their clusters'
displacements. The names are Weisfeiler-Lehman colours of the vertices (:func:`vertex_names`: hashes of
the connectivity around each vertex, which a reordering of the vertices does not change; ties, as on a
regular grid or a mirror-symmetric mesh, are broken by vertex order). A handful of vertices merged by an
attack (quantisation snaps close vertices together) changes the clusters near them only.

Everything is numpy and linear in the mesh size apart from a few sorts (1M vertices in about 2 s).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from lit_meshwm.geometry.cache import ConnectivityCache

__all__ = ["cluster_faces", "cluster_mean", "coarsen_labels", "coarsen_mesh", "vertex_names"]

_HASH_BITS = 40  # integer hashes below 2^40: sums over a vertex's neighbours stay exact in float64
_NAME_ROUNDS = 8  # Weisfeiler-Lehman rounds (measured: 93-100 % of the vertices of the real meshes are named
# uniquely after 6 rounds, except mirror-symmetric ones)
_NAMES = ConnectivityCache(2)  # the last connectivities' names: the spectral basis and the radial channel share them


def splitmix64_finalize(x: np.ndarray) -> np.ndarray:
    """The splitmix64 finaliser of ``uint64`` words (wrapping arithmetic); also the coordinate lattice's
    cell hash (:mod:`lit_meshwm.watermark.lattice`)."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 of ``uint64`` keys: the golden-ratio increment, then the finaliser."""
    return splitmix64_finalize(x.astype(np.uint64) + np.uint64(0x9E3779B97F4A7C15))


def _hash_int(x: np.ndarray) -> np.ndarray:
    """Keys -> int64 hashes in ``[0, 2^40)``."""
    return (_mix(x) >> np.uint64(64 - _HASH_BITS)).astype(np.int64)


def _hash01(x: np.ndarray) -> np.ndarray:
    """Keys -> floats in ``[0, 1)``."""
    return (_mix(x) >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))


def _sorted_unique(k: np.ndarray) -> np.ndarray:
    """``np.unique`` of int64 keys by one sort (numpy's hash-based unique is 10x slower on 3M keys)."""
    k = np.sort(k)
    return k[np.concatenate([[True], k[1:] != k[:-1]])] if len(k) else k


def _unique_edges(faces: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges of ``faces (F, 3)``: ``(u, v)`` with ``u < v``, each once, sorted."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]).astype(np.int64)
    a, b = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    k = _sorted_unique(a[a != b] * n + b[a != b])
    return k // n, k % n


def vertex_names(faces: np.ndarray, num_vertices: int, rounds: int = _NAME_ROUNDS, edges=None) -> np.ndarray:
    """Weisfeiler-Lehman colours ``(N,)`` int64 of the vertices of ``faces (F, 3)``: the degree, then
    ``rounds`` times a hash of the own colour and the sum of the neighbours' hashed colours (exact integer
    sums, so the same for any vertex order). ``edges``: ``(u, v)`` of :func:`_unique_edges` if known;
    without them the names are cached (read-only: the basis and the radial channel of one mesh share them)."""
    if edges is None:
        return _NAMES.get(faces, num_vertices, int(rounds), lambda: _read_only(
            vertex_names(faces, num_vertices, rounds, _unique_edges(np.asarray(faces), int(num_vertices)))))
    n = int(num_vertices)
    u, v = edges
    col = np.bincount(np.concatenate([u, v]), minlength=n).astype(np.int64)
    for _ in range(int(rounds)):
        h = _hash_int(col).astype(np.float64)  # (N,) < 2^40
        s = np.bincount(u, weights=h[v], minlength=n) + np.bincount(v, weights=h[u], minlength=n)  # exact
        col = _hash_int(_mix(col) ^ s.astype(np.uint64))
    return col


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def coarsen_labels(
    faces: np.ndarray,
    num_vertices: int,
    target: int,
    names: Optional[np.ndarray] = None,
    order: Optional[np.ndarray] = None,
    passes: int = 4,
) -> np.ndarray:
    """Cluster labels ``(N,)`` in ``0 .. C-1`` with ``C = target`` clusters (more when the mesh has more
    connected components than ``target``; ``C = N`` when ``N <= target``), from connectivity only.

    Each level matches neighbouring clusters along locally dominant edges (``passes`` passes) and merges
    each matched pair; an edge's weight prefers the pair of smallest total size (balanced clusters), then a
    hash of the two clusters' names (the smallest name of their vertices). The last level stops at
    ``target`` clusters.

    Args:
        faces: ``(F, 3)`` int vertex indices.
        num_vertices: ``N``.
        target: Wanted number of clusters.
        names: ``(N,)`` int64 vertex names (default: :func:`vertex_names`).
        order: ``(N,)`` distinct int64 keys that break ties between equal names (default: the vertex
            index; the API passes each vertex's index in the file, which merging a few vertices does not
            shift).
    """
    n = int(num_vertices)
    u, v = _unique_edges(np.asarray(faces), n)
    names = vertex_names(faces, n, edges=(u, v)) if names is None else np.asarray(names, dtype=np.int64)
    order = np.arange(n, dtype=np.int64) if order is None else np.asarray(order, dtype=np.int64)  # min per cluster
    labels = np.arange(n)
    size: np.ndarray = np.ones(n)
    cur = n
    while cur > target and len(u):
        lo, hi = np.minimum(names[u], names[v]), np.maximum(names[u], names[v])
        tie = _hash01(_mix(np.minimum(order[u], order[v])) ^ np.maximum(order[u], order[v]).astype(np.uint64))
        w = -(size[u] + size[v]) + 0.5 * _hash01(_mix(lo) ^ hi.astype(np.uint64)) + 1e-9 * tie  # (E,)
        matched = np.zeros(cur, dtype=bool)
        partner = np.arange(cur)
        need, done = cur - int(target), 0
        for _ in range(int(passes)):
            idx = np.nonzero(~matched[u] & ~matched[v])[0]
            if len(idx) == 0 or done >= need:
                break
            best = np.full(cur, -np.inf)
            np.maximum.at(best, u[idx], w[idx])
            np.maximum.at(best, v[idx], w[idx])
            dom = idx[(w[idx] == best[u[idx]]) & (w[idx] == best[v[idx]])]
            ends = np.bincount(np.concatenate([u[dom], v[dom]]), minlength=cur)
            dom = dom[(ends[u[dom]] == 1) & (ends[v[dom]] == 1)]  # an exact tie never matches a cluster twice
            if len(dom) > need - done:
                dom = dom[np.argsort(-w[dom], kind="stable")[: need - done]]
            matched[u[dom]] = matched[v[dom]] = True
            partner[v[dom]] = u[dom]
            done += len(dom)
        if done == 0:
            break
        roots = partner == np.arange(cur)
        f = (np.cumsum(roots) - 1)[partner]  # (cur,) old cluster -> new cluster
        c = int(roots.sum())
        labels = f[labels]
        size = np.bincount(f, weights=size, minlength=c)
        new_names = np.full(c, np.iinfo(np.int64).max)
        np.minimum.at(new_names, f, names)
        new_order = np.full(c, np.iinfo(np.int64).max)
        np.minimum.at(new_order, f, order)
        names, order = new_names, new_order
        fu, fv = f[u], f[v]
        keep = fu != fv
        k = _sorted_unique(np.minimum(fu[keep], fv[keep]) * c + np.maximum(fu[keep], fv[keep]))
        u, v, cur = k // c, k % c, c
    return labels


def coarsen_mesh(
    pos: np.ndarray, faces: np.ndarray, target: int, order: Optional[np.ndarray] = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coarse mesh of :func:`coarsen_labels`: each cluster's mean position, the faces whose three
    vertices fall in three clusters (each once).

    Args:
        pos: ``(N, 3)`` float vertices; faces ``(F, 3)`` int.
        target: Wanted number of proxy vertices.
        order: Tie-break keys, see :func:`coarsen_labels`.

    Returns:
        ``(proxy_pos (C, 3) float64, proxy_faces (F', 3) int64, labels (N,) int64)``; the proxy is a
        linear function of ``pos`` for fixed faces: ``proxy_pos = cluster_mean(pos, labels)``.
    """
    faces = np.asarray(faces, dtype=np.int64)
    labels = coarsen_labels(faces, len(pos), target, order=order)
    cpos = cluster_mean(np.asarray(pos, dtype=np.float64), labels)
    return cpos, cluster_faces(faces, labels, len(cpos)), labels


def cluster_faces(faces: np.ndarray, labels: np.ndarray, num_clusters: int) -> np.ndarray:
    """The faces ``(F, 3)`` mapped to clusters: those whose three vertices fall in three clusters, each
    once (in order of first appearance) -> ``(F', 3)`` int64."""
    c = int(num_clusters)
    cf = labels[faces]
    cf = cf[(cf[:, 0] != cf[:, 1]) & (cf[:, 1] != cf[:, 2]) & (cf[:, 0] != cf[:, 2])]
    s = np.sort(cf, axis=1)
    _, keep = np.unique((s[:, 0] * c + s[:, 1]) * c + s[:, 2], return_index=True)
    return cf[np.sort(keep)]


def cluster_mean(values: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``(N, D)`` per-vertex values -> ``(C, D)`` per-cluster means."""
    c = int(labels.max()) + 1
    count = np.bincount(labels, minlength=c).astype(np.float64)
    return np.stack([np.bincount(labels, weights=values[:, i], minlength=c) for i in range(values.shape[1])],
                    1) / count[:, None]

