"""Geometric distortion between an original mesh and a watermarked (or attacked) one.

All functions take vertices ``(N, 3)`` and faces ``(F, 3)`` in trimesh layout, as numpy arrays
or torch tensors (moved to CPU, converted to float64 / int64). PyG's ``face`` is ``(3, F)``:
transpose it before calling.

Conventions (the first argument is the original mesh ``a``, the second the distorted ``b``):

* **Vertex Hausdorff** (:func:`vertex_hausdorff`): symmetric Hausdorff distance between the two
  vertex *sets*, ``max(max_a min_b |a - b|, max_b min_a |a - b|)``. Needs no faces and no
  correspondence.
* **Paired max displacement** (:func:`paired_max_displacement`): ``max_i |a_i - b_i|`` for two
  meshes whose vertices correspond one to one (same count, same order).
* **Surface Hausdorff** (:func:`surface_hausdorff`, METRO-style): each surface is sampled with
  ``num_samples`` area-uniform points (``trimesh.sample.sample_surface``, seeded) *plus* all of
  its referenced vertices; for every sample the exact distance to the other *surface*
  (closest point on any triangle, not closest vertex) is computed, and the result is the max
  over both directions. Sampling gives a lower bound of the true surface Hausdorff distance
  that converges as ``num_samples`` grows.
* **MRMS** (:func:`mrms`, METRO's "maximum RMS"): the one-sided RMS distance
  ``sqrt(mean_p d(p, S_other)^2)`` is estimated over the area-uniform samples only (vertices
  are left out so the mean is an unbiased estimate of the area-weighted integral METRO
  computes), and MRMS is the max of the two one-sided values. ``relative=False`` (default)
  returns it in mesh units: the seed paper's Table 1 reports such absolute values on meshes
  normalised to a unit cube. ``relative=True`` divides by the bounding-box diagonal of ``a``:
  the convention of the mesh-watermarking benchmark and of METRO's relative output.
* **Chamfer** (:func:`chamfer_distance`): on vertex sets, with *squared* distances, mean over
  each set, both directions *summed*: ``mean_a min_b |a-b|^2 + mean_b min_a |a-b|^2``
  (pytorch3d's ``chamfer_distance`` default reduction).
* **SNR** (:func:`snr_db`): ``10 log10(sum_i |v_i - c|^2 / sum_i |w_i - v_i|^2)`` with ``c``
  the mean of the original vertices; paired (same count and order); ``inf`` for identical
  vertices.

Face and vertex order never change any value: the surface is canonicalised before sampling
(each face cyclically rotated to start at its lexicographically smallest vertex, faces sorted
by centroid), so ``metric(permuted(a), b) == metric(a, b)`` exactly, not only statistically.

Point-to-surface distances are exact (closest point on any triangle, to rounding), found with
KD-trees over triangle centroids and a bounding-sphere bound (see :meth:`_Surface.distance`);
tests check them against a brute-force oracle. ``trimesh.proximity.closest_point`` is not used:
it takes about 0.36 s per 20k points on a 1280-face mesh here, and in trimesh 5.2 it returns a
slightly farther neighbouring triangle for some points near edges (its tie test compares
*squared* distances with ``tol.merge = 1e-8``): 0.16-0.3 % of the points, by up to 4e-5, for
points on and around a unit-cube hand mesh.

How vertex and surface Hausdorff relate: neither bounds the other in general (moving a vertex
inside a flat region changes the vertex sets, not the surface; flipping an edge of a bent quad
changes the surface, not the vertices). What holds is ``|HD_surface - HD_vertex| <=
max(cov(A), cov(B))``, with ``cov(M)`` the largest distance from a point of ``M``'s surface to
its nearest vertex (at most the largest triangle circumradius); and for meshes that share
connectivity ``HD_surface <= paired_max_displacement``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import cKDTree

logger = logging.getLogger(__name__)

__all__ = [
    "DistortionReport",
    "MeshMetricInputError",
    "chamfer_distance",
    "distortion",
    "mrms",
    "paired_max_displacement",
    "point_to_surface_distance",
    "snr_db",
    "surface_hausdorff",
    "vertex_hausdorff",
]

# nearest-centroid triangles that give the first upper bound of a point's distance
_NUM_CANDIDATES = 1
# neighbours fetched by the first KD query of the exact stage (x4 for points that need more)
_NUM_NEIGHBOURS = 24
# query points handled at once, bounds the memory of the candidate arrays
_CHUNK_POINTS = 8192
# point-triangle pairs per block of the exact distance
_BLOCK_PAIRS = 16384


class MeshMetricInputError(ValueError):
    """A distortion metric got an array with the wrong shape, dtype or values."""


# --------------------------------------------------------------------------- input checks


def _to_numpy(x: Any, name: str) -> np.ndarray:
    """Convert a numpy array / torch tensor / nested sequence to a numpy array."""
    if hasattr(x, "detach"):  # torch.Tensor, without importing torch
        x = x.detach().cpu().numpy()
    try:
        return np.asarray(x)
    except (TypeError, ValueError) as err:
        raise MeshMetricInputError(f"{name}: cannot convert {type(x).__name__} to an array ({err})") from err


def _check_verts(x: Any, name: str) -> np.ndarray:
    """Return ``x`` as a finite float64 ``(N, 3)`` array with ``N >= 1``."""
    v = _to_numpy(x, name)
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshMetricInputError(f"{name}: expected vertices of shape (N, 3), got {v.shape}")
    if v.shape[0] == 0:
        raise MeshMetricInputError(f"{name}: has no vertices")
    if not np.issubdtype(v.dtype, np.number) or np.iscomplexobj(v):
        raise MeshMetricInputError(f"{name}: expected real numbers, got dtype {v.dtype}")
    v = v.astype(np.float64, copy=False)
    if not np.isfinite(v).all():
        raise MeshMetricInputError(f"{name}: contains NaN or inf coordinates")
    return v


def _check_faces(x: Any, num_verts: int, name: str) -> np.ndarray:
    """Return ``x`` as an int64 ``(F, 3)`` array of valid vertex indices with ``F >= 1``."""
    f = _to_numpy(x, name)
    if f.ndim == 2 and f.shape[0] == 3 and f.shape[1] != 3:
        raise MeshMetricInputError(
            f"{name}: got shape {f.shape}, which looks like PyG's (3, F) layout; pass faces.T (F, 3)"
        )
    if f.ndim != 2 or f.shape[1] != 3:
        raise MeshMetricInputError(f"{name}: expected faces of shape (F, 3), got {f.shape}")
    if f.shape[0] == 0:
        raise MeshMetricInputError(f"{name}: has no faces, a surface metric needs at least one")
    if not np.issubdtype(f.dtype, np.integer):
        raise MeshMetricInputError(f"{name}: expected integer vertex indices, got dtype {f.dtype}")
    f = f.astype(np.int64, copy=False)
    if f.min() < 0 or f.max() >= num_verts:
        raise MeshMetricInputError(
            f"{name}: vertex index out of range [0, {num_verts}) (min {f.min()}, max {f.max()})"
        )
    return f


def _check_paired(a: np.ndarray, b: np.ndarray, a_name: str, b_name: str) -> None:
    if a.shape != b.shape:
        raise MeshMetricInputError(
            f"{b_name}: paired metric needs the same vertex count as {a_name}, "
            f"got {b.shape[0]} vs {a.shape[0]}"
        )


# --------------------------------------------------------------------------- vertex metrics


def _nn_distances(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest-neighbour distances ``a -> b`` ``(Na,)`` and ``b -> a`` ``(Nb,)``."""
    d_ab = cKDTree(b).query(a, k=1)[0]  # (Na,)
    d_ba = cKDTree(a).query(b, k=1)[0]  # (Nb,)
    return d_ab, d_ba


def vertex_hausdorff(a_verts: Any, b_verts: Any) -> float:
    """Symmetric Hausdorff distance between two vertex sets.

    Args:
        a_verts: ``(Na, 3)`` vertices of the original mesh.
        b_verts: ``(Nb, 3)`` vertices of the other mesh; ``Nb`` may differ from ``Na``.

    Returns:
        ``max(max_a min_b |a - b|, max_b min_a |a - b|)`` in mesh units.
    """
    a = _check_verts(a_verts, "a_verts")
    b = _check_verts(b_verts, "b_verts")
    d_ab, d_ba = _nn_distances(a, b)
    return float(max(d_ab.max(), d_ba.max()))


def paired_max_displacement(a_verts: Any, b_verts: Any) -> float:
    """Largest displacement of a vertex between two same-ordered meshes.

    For meshes that share connectivity this bounds the surface Hausdorff distance:
    a surface point with barycentric weights ``l`` moves by at most ``sum_j l_j |a_j - b_j|``.

    Args:
        a_verts: ``(N, 3)`` original vertices.
        b_verts: ``(N, 3)`` displaced vertices, in the same order.

    Returns:
        ``max_i |a_i - b_i|`` in mesh units.
    """
    a = _check_verts(a_verts, "a_verts")
    b = _check_verts(b_verts, "b_verts")
    _check_paired(a, b, "a_verts", "b_verts")
    return float(np.linalg.norm(a - b, axis=1).max())


def chamfer_distance(a_verts: Any, b_verts: Any) -> float:
    """Chamfer distance between two vertex sets (squared distances, means summed).

    Args:
        a_verts: ``(Na, 3)`` vertices.
        b_verts: ``(Nb, 3)`` vertices; ``Nb`` may differ from ``Na``.

    Returns:
        ``mean_a min_b |a - b|^2 + mean_b min_a |a - b|^2`` in squared mesh units.
    """
    a = _check_verts(a_verts, "a_verts")
    b = _check_verts(b_verts, "b_verts")
    d_ab, d_ba = _nn_distances(a, b)
    return float(np.mean(d_ab**2) + np.mean(d_ba**2))


def _snr_db(a: np.ndarray, b: np.ndarray) -> float:
    signal = float(np.sum((a - a.mean(axis=0)) ** 2))
    noise = float(np.sum((b - a) ** 2))
    if noise == 0.0:
        return math.inf
    if signal == 0.0:
        return -math.inf
    return 10.0 * math.log10(signal / noise)


def snr_db(orig_verts: Any, wm_verts: Any) -> float:
    """Signal-to-noise ratio of a vertex displacement, in decibels.

    Args:
        orig_verts: ``(N, 3)`` original vertices ``v``.
        wm_verts: ``(N, 3)`` watermarked vertices ``w``, in the same order.

    Returns:
        ``10 log10(sum_i |v_i - c|^2 / sum_i |w_i - v_i|^2)``, ``c`` the centroid (vertex mean) of
        ``v``; ``inf`` when ``w == v``. Invariant to translating both meshes together and to a
        common uniform scale.
    """
    a = _check_verts(orig_verts, "orig_verts")
    b = _check_verts(wm_verts, "wm_verts")
    _check_paired(a, b, "orig_verts", "wm_verts")
    return _snr_db(a, b)


# --------------------------------------------------------------------------- surfaces


def _canonical_triangles(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Triangles ``(F, 3, 3)`` in an order that depends on geometry only.

    Each face is rotated cyclically (orientation kept) to start at its lexicographically
    smallest vertex, then faces are sorted by centroid, so relabelling vertices or
    reordering faces gives bit-identical output.
    """
    tri = verts[faces]  # (F, 3, 3)
    # rank of each corner by (x, y, z): lexsort over the 3 corners of every face at once
    flat = tri.reshape(-1, 3)  # (3F, 3)
    order = np.lexsort((flat[:, 2], flat[:, 1], flat[:, 0]))  # (3F,)
    rank = np.empty(len(flat), dtype=np.int64)
    rank[order] = np.arange(len(flat))
    first = rank.reshape(-1, 3).argmin(axis=1)  # (F,) corner that starts the face
    roll = (first[:, None] + np.arange(3)[None, :]) % 3  # (F, 3)
    tri = np.take_along_axis(tri, roll[:, :, None], axis=1)  # (F, 3, 3)
    cen = (tri[:, 0] + tri[:, 1] + tri[:, 2]) / 3.0  # (F, 3)
    face_order = np.lexsort((tri[:, 2, 2], tri[:, 2, 1], tri[:, 2, 0], tri[:, 1, 2], tri[:, 1, 1],
                             tri[:, 1, 0], cen[:, 2], cen[:, 1], cen[:, 0]))  # (F,)
    return np.ascontiguousarray(tri[face_order])


def _rowdot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Row-wise dot product of ``(P, 3)`` arrays, ``(P,)``."""
    return np.einsum("ij,ij->i", x, y)


class _TriangleTerms:
    """Per-triangle quantities of the exact point-triangle distance, computed once.

    Attributes (``F`` triangles ``(a, b, c)``): ``a``, ``ab``, ``ac``, ``bc`` ``(F, 3)``; the Gram
    entries ``d00 = |ab|^2``, ``d01 = ab.ac``, ``d11 = |ac|^2``, ``ee_bc = |bc|^2`` ``(F,)``;
    ``inv`` ``(F,)`` the inverse Gram determinant, 0 for degenerate (zero-area) triangles.
    """

    def __init__(self, tri: np.ndarray) -> None:
        self.a = np.ascontiguousarray(tri[:, 0])  # (F, 3)
        self.ab = tri[:, 1] - tri[:, 0]  # (F, 3)
        self.ac = tri[:, 2] - tri[:, 0]  # (F, 3)
        self.bc = tri[:, 2] - tri[:, 1]  # (F, 3)
        self.d00 = _rowdot(self.ab, self.ab)  # (F,)
        self.d01 = _rowdot(self.ab, self.ac)
        self.d11 = _rowdot(self.ac, self.ac)
        self.ee_bc = _rowdot(self.bc, self.bc)
        denom = self.d00 * self.d11 - self.d01 * self.d01  # (F,) = |ab x ac|^2
        ok = denom > 1e-24 * self.d00 * self.d11
        self.inv = np.where(ok, 1.0, 0.0) / np.where(ok, denom, 1.0)  # (F,)

    def sqdist(self, p: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """Exact squared distance ``(P,)`` from ``p[i]`` ``(P, 3)`` to triangle ``ids[i]`` ``(P,)``.

        The closest point is the orthogonal projection when it falls inside the triangle,
        else the nearest point of one of the three edges. Degenerate triangles use their
        edges alone. Runs in blocks: cache-sized temporaries make it ~1.8x faster here.
        """
        if len(p) <= _BLOCK_PAIRS:
            return self._sqdist(p, ids)
        out = np.empty(len(p), dtype=np.float64)
        for start in range(0, len(p), _BLOCK_PAIRS):
            block = slice(start, start + _BLOCK_PAIRS)
            out[block] = self._sqdist(p[block], ids[block])
        return out

    def _sqdist(self, p: np.ndarray, ids: np.ndarray) -> np.ndarray:
        ab, ac = self.ab[ids], self.ac[ids]  # (P, 3)
        ap = p - self.a[ids]  # (P, 3)
        d00, d01, d11, inv = self.d00[ids], self.d01[ids], self.d11[ids], self.inv[ids]  # (P,)
        d20, d21 = _rowdot(ap, ab), _rowdot(ap, ac)  # (P,)
        v = (d11 * d20 - d01 * d21) * inv  # (P,) barycentric weight of b
        w = (d00 * d21 - d01 * d20) * inv  # (P,) barycentric weight of c
        inside = (inv > 0.0) & (v >= 0.0) & (w >= 0.0) & (v + w <= 1.0)  # (P,)
        out = np.empty(len(p), dtype=np.float64)
        i = np.flatnonzero(inside)
        r = ap[i] - v[i, None] * ab[i] - w[i, None] * ac[i]  # (Pi, 3) point minus its projection
        out[i] = _rowdot(r, r)
        o = np.flatnonzero(~inside)
        if len(o):
            ap, ab, ac, d20, d21, d00, d11 = ap[o], ab[o], ac[o], d20[o], d21[o], d00[o], d11[o]
            bc, ee_bc = self.bc[ids[o]], self.ee_bc[ids[o]]  # (Po, 3), (Po,)
            bp = ap - ab  # (Po, 3)
            edges = np.minimum(_segment_sqdist(ap, ab, d20, d00), _segment_sqdist(ap, ac, d21, d11))
            out[o] = np.minimum(edges, _segment_sqdist(bp, bc, _rowdot(bp, bc), ee_bc))
        return out


def _segment_sqdist(q: np.ndarray, e: np.ndarray, qe: np.ndarray, ee: np.ndarray) -> np.ndarray:
    """Squared distance ``(P,)`` from offsets ``q`` ``(P, 3)`` (point minus segment start) to
    segments with direction ``e`` ``(P, 3)``, given ``qe = q.e`` and ``ee = e.e`` ``(P,)``."""
    t = np.clip(qe / np.where(ee > 0.0, ee, 1.0), 0.0, 1.0)  # (P,)
    r = q - t[:, None] * e  # (P, 3)
    return _rowdot(r, r)


class _Surface:
    """A triangle surface prepared for exact point-to-surface queries and sampling."""

    def __init__(self, verts: np.ndarray, faces: np.ndarray) -> None:
        self.tri = _canonical_triangles(verts, faces)  # (F, 3, 3)
        self.centroids = self.tri.mean(axis=1)  # (F, 3)
        # bounding-sphere radius of every triangle around its centroid
        self.radius = np.linalg.norm(self.tri - self.centroids[:, None], axis=2).max(axis=1)  # (F,)
        self.terms = _TriangleTerms(self.tri)
        self.tree = cKDTree(self.centroids)
        # triangles grouped by radius in factors of 2 above the median, so that a few huge
        # triangles do not slow the search among the others
        r_ref = max(float(np.median(self.radius)), 1e-300)
        group = np.floor(np.log2(np.maximum(self.radius, r_ref) / r_ref)).astype(np.int64)  # (F,)
        self.groups = [np.flatnonzero(group == g) for g in np.unique(group)]  # triangle ids
        self.vertices = verts[np.unique(faces)]  # (R, 3) referenced vertices only
        self._mesh: trimesh.Trimesh | None = None

    @property
    def mesh(self) -> trimesh.Trimesh:
        """Triangle-soup trimesh in canonical order (built lazily, no vertex merging)."""
        if self._mesh is None:
            num_faces = len(self.tri)
            self._mesh = trimesh.Trimesh(
                vertices=self.tri.reshape(-1, 3),
                faces=np.arange(3 * num_faces).reshape(num_faces, 3),
                process=False,
                validate=False,
            )
        return self._mesh

    def sample(self, num_samples: int, seed: int) -> np.ndarray:
        """``(num_samples, 3)`` area-uniform samples, a pure function of geometry and seed."""
        points, _ = trimesh.sample.sample_surface(self.mesh, num_samples, seed=seed)
        return np.asarray(points, dtype=np.float64)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Exact distance ``(M,)`` from each of ``points`` ``(M, 3)`` to this surface.

        Stage 1: the triangles with the nearest centroids give an upper bound ``u`` of each
        point's distance. Stage 2: the closest point of a triangle ``T`` closer than ``u`` lies
        in its bounding sphere (centre ``c_T``, radius ``r_T``), so ``|p - c_T| <= u + r_T``;
        every such triangle is tested exactly, so the result is exact. Stage 2 finds them with
        one KD query: for points with ``u <= U`` and ``R = max r_T``, lifting each centroid to
        ``(c_T, sqrt((U + R)^2 - (U + r_T)^2))`` in 4D turns ``|p - c_T| <= U + r_T`` into
        ``|(p, 0) - lifted_T| <= U + R``, one radius for every triangle.
        """
        p = points
        m = len(p)
        k = min(_NUM_CANDIDATES, len(self.tri))
        best = np.empty(m, dtype=np.float64)  # (m,) squared distance found so far
        for start in range(0, m, _CHUNK_POINTS):
            chunk = slice(start, start + _CHUNK_POINTS)
            _, cidx = self.tree.query(p[chunk], k=k)  # (c, k)
            sq = self.terms.sqdist(np.repeat(p[chunk], k, axis=0), cidx.reshape(-1))  # (c * k,)
            best[chunk] = sq.reshape(-1, k).min(axis=1)
        upper = np.sqrt(best) * (1.0 + 1e-9) + 1e-12  # (m,) upper bound, slack against rounding
        for ids in self.groups:
            radius, centroids = self.radius[ids], self.centroids[ids]  # (Fg,), (Fg, 3)
            r_max = max(float(radius.max()), 1e-300)
            # points binned by upper bound in factors of 2 (all below r_max / 8 together)
            level = np.floor(np.log2(np.maximum(upper, r_max / 16.0) / (r_max / 16.0)))  # (m,)
            level = np.minimum(level, 60.0)
            for lv in np.unique(level):
                sel = np.flatnonzero(level == lv)  # (s,)
                u_bin = float(upper[sel].max())
                reach = u_bin + r_max
                lift = np.sqrt(np.maximum(reach**2 - (u_bin + radius) ** 2, 0.0))  # (Fg,)
                tree = cKDTree(np.column_stack([centroids, lift]))  # (Fg, 4)
                for start in range(0, len(sel), _CHUNK_POINTS):
                    part = sel[start : start + _CHUNK_POINTS]  # (c,)
                    query = np.column_stack([p[part], np.zeros(len(part))])  # (c, 4)
                    self._lifted_candidates(p, part, query, tree, ids, lift, reach * (1.0 + 1e-12), upper, best)
        return np.sqrt(best)

    def _lifted_candidates(
        self,
        p: np.ndarray,
        sel: np.ndarray,
        query: np.ndarray,
        tree: cKDTree,
        ids: np.ndarray,
        lift: np.ndarray,
        reach: float,
        upper: np.ndarray,
        best: np.ndarray,
    ) -> None:
        """Test every triangle within ``reach`` of the lifted queries exactly; update ``best``."""
        num = len(ids)
        k = min(_NUM_NEIGHBOURS, num)
        todo = np.arange(len(sel))  # rows of sel still to search
        while len(todo):
            dist, nbr = tree.query(query[todo], k=k, distance_upper_bound=reach)  # (t, k)
            dist, nbr = dist.reshape(len(todo), k), nbr.reshape(len(todo), k)
            found = np.isfinite(dist)  # (t, k); a missing neighbour has index num
            rows, cols = np.nonzero(found)  # (P,) each, the pairs within reach
            local = nbr[rows, cols]  # (P,)
            pt = sel[todo[rows]]  # (P,)
            # back to 3D: |p - c_T|^2 = dist^2 - lift^2; keep |p - c_T| <= u_p + r_T (own bound),
            # in squares with an absolute slack above the rounding of the subtraction
            planar_sq = dist[rows, cols] ** 2 - lift[local] ** 2  # (P,)
            pt_bound = upper[pt] + self.radius[ids[local]]  # (P,)
            keep = planar_sq <= pt_bound**2 * (1.0 + 1e-9) + 1e-11 * reach**2  # (P,)
            if keep.any():
                pt = pt[keep]
                np.minimum.at(best, pt, self.terms.sqdist(p[pt], ids[local[keep]]))
            if k == num:
                break
            todo = todo[found[:, -1]]  # every slot used within reach: there may be more
            if len(todo):
                logger.debug("point_to_surface: %d points have more than %d candidates", len(todo), k)
            k = min(4 * k, num)


def point_to_surface_distance(points: Any, verts: Any, faces: Any) -> np.ndarray:
    """Exact Euclidean distance from points to a triangle surface.

    Args:
        points: ``(M, 3)`` query points.
        verts: ``(N, 3)`` mesh vertices.
        faces: ``(F, 3)`` triangle vertex indices.

    Returns:
        ``(M,)`` float64 distances to the closest point on any triangle.
    """
    p = _check_verts(points, "points")
    v = _check_verts(verts, "verts")
    f = _check_faces(faces, len(v), "faces")
    return _Surface(v, f).distance(p)


@dataclasses.dataclass(frozen=True)
class _OneSided:
    """Distances from one surface's samples to the other surface."""

    samples: np.ndarray  # (S,) from area-uniform samples
    vertices: np.ndarray  # (R,) from referenced vertices

    @property
    def max(self) -> float:
        return float(max(self.samples.max(), self.vertices.max()))

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.samples**2)))


def _one_sided(src: _Surface, dst: _Surface, num_samples: int, seed: int) -> _OneSided:
    points = src.sample(num_samples, seed)  # (S, 3)
    both = dst.distance(np.concatenate([points, src.vertices]))  # (S + R,)
    return _OneSided(samples=both[:num_samples], vertices=both[num_samples:])


def _prepare(
    a_verts: Any, a_faces: Any, b_verts: Any, b_faces: Any, num_samples: int, seed: int
) -> tuple[np.ndarray, np.ndarray, _Surface, _Surface]:
    if isinstance(num_samples, bool) or not isinstance(num_samples, (int, np.integer)) or num_samples < 1:
        raise MeshMetricInputError(f"num_samples: expected a positive integer, got {num_samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise MeshMetricInputError(f"seed: expected a non-negative integer, got {seed!r}")
    a = _check_verts(a_verts, "a_verts")
    fa = _check_faces(a_faces, len(a), "a_faces")
    b = _check_verts(b_verts, "b_verts")
    fb = _check_faces(b_faces, len(b), "b_faces")
    return a, b, _Surface(a, fa), _Surface(b, fb)


def _bbox_diagonal(verts: np.ndarray) -> float:
    return float(np.linalg.norm(verts.max(axis=0) - verts.min(axis=0)))


def surface_hausdorff(
    a_verts: Any, a_faces: Any, b_verts: Any, b_faces: Any, num_samples: int = 20000, seed: int = 0
) -> float:
    """Symmetric Hausdorff distance between two triangle surfaces (METRO-style sampling).

    Args:
        a_verts: ``(Na, 3)`` vertices of the original mesh.
        a_faces: ``(Fa, 3)`` faces of the original mesh.
        b_verts: ``(Nb, 3)`` vertices of the other mesh (any count).
        b_faces: ``(Fb, 3)`` faces of the other mesh (any connectivity).
        num_samples: area-uniform samples per surface, on top of its vertices.
        seed: seed of the sampling; equal seeds give equal results.

    Returns:
        ``max(max_{p in A} d(p, B), max_{q in B} d(q, A))`` over the samples, with ``d`` the
        exact point-to-surface distance, in mesh units.
    """
    _, _, sa, sb = _prepare(a_verts, a_faces, b_verts, b_faces, num_samples, seed)
    return max(_one_sided(sa, sb, num_samples, seed).max, _one_sided(sb, sa, num_samples, seed).max)


def mrms(
    a_verts: Any,
    a_faces: Any,
    b_verts: Any,
    b_faces: Any,
    num_samples: int = 20000,
    seed: int = 0,
    relative: bool = False,
) -> float:
    """Maximum of the two one-sided RMS surface distances (METRO's MRMS).

    Args:
        a_verts: ``(Na, 3)`` vertices of the original mesh.
        a_faces: ``(Fa, 3)`` faces of the original mesh.
        b_verts: ``(Nb, 3)`` vertices of the other mesh (any count).
        b_faces: ``(Fb, 3)`` faces of the other mesh (any connectivity).
        num_samples: area-uniform samples per surface (the RMS uses these only).
        seed: seed of the sampling.
        relative: ``False`` returns mesh units (the seed paper's Table 1, on meshes normalised
            to a unit cube); ``True`` divides by the bounding-box diagonal of ``a`` (the
            benchmark's and METRO's relative convention).

    Returns:
        ``max(sqrt(mean_{p ~ A} d(p, B)^2), sqrt(mean_{q ~ B} d(q, A)^2))``.
    """
    a, _, sa, sb = _prepare(a_verts, a_faces, b_verts, b_faces, num_samples, seed)
    value = max(_one_sided(sa, sb, num_samples, seed).rms, _one_sided(sb, sa, num_samples, seed).rms)
    if relative:
        diag = _bbox_diagonal(a)
        if diag == 0.0:
            raise MeshMetricInputError("a_verts: bounding-box diagonal is 0, relative MRMS is undefined")
        value /= diag
    return value


@dataclasses.dataclass(frozen=True)
class DistortionReport:
    """All distortion metrics between an original mesh ``a`` and a distorted mesh ``b``.

    Attributes:
        hd_vertex: symmetric Hausdorff distance between the vertex sets.
        hd_surface: symmetric sampled surface Hausdorff distance (METRO-style).
        mrms: max of the two one-sided RMS surface distances, mesh units.
        mrms_relative: ``mrms`` divided by the bounding-box diagonal of ``a`` (``nan`` if it is 0).
        chamfer: vertex-set Chamfer distance (squared, means summed).
        snr_db: vertex SNR in dB; ``nan`` when the vertex counts differ, ``inf`` when ``b == a``.
        max_displacement: ``max_i |a_i - b_i|``; ``nan`` when the vertex counts differ.
        bbox_diagonal: bounding-box diagonal of ``a``.
    """

    hd_vertex: float
    hd_surface: float
    mrms: float
    mrms_relative: float
    chamfer: float
    snr_db: float
    max_displacement: float
    bbox_diagonal: float

    def as_dict(self) -> dict[str, float]:
        """Metric name to value, e.g. for ``LightningModule.log_dict``."""
        return dataclasses.asdict(self)


def distortion(
    a_verts: Any, a_faces: Any, b_verts: Any, b_faces: Any, num_samples: int = 20000, seed: int = 0
) -> DistortionReport:
    """Compute every distortion metric at once, sharing the trees and the samples.

    Paired metrics (``snr_db``, ``max_displacement``) need vertex correspondence; they are
    ``nan`` when ``b`` has a different vertex count from ``a`` (simplification, subdivision,
    cropping). With equal counts they assume the same vertex order.

    Args:
        a_verts: ``(Na, 3)`` vertices of the original mesh.
        a_faces: ``(Fa, 3)`` faces of the original mesh.
        b_verts: ``(Nb, 3)`` vertices of the watermarked / attacked mesh.
        b_faces: ``(Fb, 3)`` faces of the watermarked / attacked mesh.
        num_samples: area-uniform samples per surface.
        seed: seed of the sampling.

    Returns:
        A :class:`DistortionReport` with the same values the single functions return.
    """
    a, b, sa, sb = _prepare(a_verts, a_faces, b_verts, b_faces, num_samples, seed)
    d_ab, d_ba = _nn_distances(a, b)
    ab = _one_sided(sa, sb, num_samples, seed)
    ba = _one_sided(sb, sa, num_samples, seed)
    value_mrms = max(ab.rms, ba.rms)
    diag = _bbox_diagonal(a)
    paired = a.shape == b.shape
    return DistortionReport(
        hd_vertex=float(max(d_ab.max(), d_ba.max())),
        hd_surface=max(ab.max, ba.max),
        mrms=value_mrms,
        mrms_relative=value_mrms / diag if diag > 0.0 else math.nan,
        chamfer=float(np.mean(d_ab**2) + np.mean(d_ba**2)),
        snr_db=_snr_db(a, b) if paired else math.nan,
        max_displacement=float(np.linalg.norm(a - b, axis=1).max()) if paired else math.nan,
        bbox_diagonal=diag,
    )
