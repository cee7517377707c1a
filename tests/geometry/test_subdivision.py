"""Undoing one step of midpoint or Loop subdivision (numpy; tiny hand-made meshes)."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh
from trimesh import remesh

from lit_meshwm.geometry.subdivision import coarse_connectivity, unsubdivide


def _bumpy_sphere():
    """Closed, irregular valences (an icosphere's connectivity would itself be a subdivision)."""
    rng = np.random.default_rng(0)
    p = rng.standard_normal((300, 3))
    hull = trimesh.convex.convex_hull(p / np.linalg.norm(p, axis=1, keepdims=True))
    return np.asarray(hull.vertices) * [1.5, 1.0, 0.7], np.asarray(hull.faces, dtype=np.int64)


def _patch():
    """An open mesh (a boundary loop): a bumpy square grid cut into triangles."""
    n = 9
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    v = np.stack([i.ravel(), j.ravel(), 0.3 * np.sin(i.ravel() * 1.3) * np.cos(j.ravel())], 1).astype(float)
    q = (i[:-1, :-1] * n + j[:-1, :-1]).ravel()
    f = np.concatenate([np.stack([q, q + n, q + 1], 1), np.stack([q + 1, q + n, q + n + 1], 1)])
    return v, f


def _shuffled(v, f, seed):
    perm = np.random.default_rng(seed).permutation(len(v))
    return v[perm], np.argsort(perm)[f]


def _same_mesh(a_v, a_f, b_v, b_f, atol):
    """Same vertices (up to order, within atol) and the same oriented faces."""
    order_a, order_b = np.lexsort(np.round(a_v, 6).T), np.lexsort(np.round(b_v, 6).T)
    np.testing.assert_allclose(a_v[order_a], b_v[order_b], atol=atol)
    rank_a, rank_b = np.argsort(order_a), np.argsort(order_b)

    def canon(f):  # each face rotated to start at its smallest index: orientation kept
        r = np.argmin(f, axis=1)
        return {tuple(row) for row in np.take_along_axis(f, (r[:, None] + np.arange(3)) % 3, axis=1)}

    assert canon(rank_a[a_f]) == canon(rank_b[b_f])


@pytest.mark.parametrize("make", [_bumpy_sphere, _patch])
@pytest.mark.parametrize("scheme", ["midpoint", "loop"])
def test_a_subdivided_mesh_gives_back_its_coarse_mesh(make, scheme):
    v, f = make()
    sv, sf = remesh.subdivide(v, f) if scheme == "midpoint" else remesh.subdivide_loop(v, f, iterations=1)
    coarse = unsubdivide(*_shuffled(np.asarray(sv), np.asarray(sf), 1))
    assert coarse is not None and coarse.scheme == scheme and coarse.residual < 1e-8
    _same_mesh(coarse.vertices, coarse.faces, v, f, atol=1e-8)


def test_meshes_that_are_no_subdivision_are_left_alone():
    v, f = _bumpy_sphere()
    assert unsubdivide(v, f) is None
    assert coarse_connectivity(f[:-4], len(v)) is None  # F a multiple of 4 is not enough
    sv, sf = remesh.subdivide(v, f)
    sf = np.asarray(sf).copy()
    sf[[0, 1]] = sf[[0, 1]][:, ::-1]  # two faces flipped: the structure still holds
    assert unsubdivide(sv, sf) is not None
    assert unsubdivide(sv, sf[4:]) is not None  # one coarse face's four children gone: a smaller coarse mesh
    assert unsubdivide(sv, np.delete(sf, [1, 2, 3, 4], axis=0)) is None  # parts of two: no 1-to-4 split
