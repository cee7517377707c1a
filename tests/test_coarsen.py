"""The connectivity-only proxy (lit_meshwm.geometry.coarsen): what extraction rebuilds must be what embedding used."""
import numpy as np
import trimesh

from lit_meshwm.geometry.coarsen import cluster_mean, coarsen_labels, coarsen_mesh, vertex_names


def irregular_sphere(faces=3000, seed=0):
    """An icosphere decimated with jittered vertices: irregular connectivity (distinct WL names)."""
    import fast_simplification

    m = trimesh.creation.icosphere(subdivisions=5)
    v = m.vertices * (1 + 0.05 * np.random.default_rng(seed).normal(size=(len(m.vertices), 1)))
    v, f = fast_simplification.simplify(v, m.faces, target_count=faces)
    return np.asarray(v), np.asarray(f, dtype=np.int64)


def same_partition(a, b):
    """Fraction of the clusters of labelling ``a`` that are, vertex for vertex, clusters of ``b``."""
    pairs = np.unique(np.stack([a, b], 1), axis=0)  # (cluster in a, cluster in b) that share vertices
    per_a = np.bincount(pairs[:, 0], minlength=a.max() + 1)
    per_b = np.bincount(pairs[:, 1], minlength=b.max() + 1)
    return float(((per_a[pairs[:, 0]] == 1) & (per_b[pairs[:, 1]] == 1)).sum()) / (a.max() + 1)


def test_target_number_of_connected_balanced_clusters():
    v, f = irregular_sphere()
    pos, faces, labels = coarsen_mesh(v, f, 200)
    assert len(pos) == 200 and labels.shape == (len(v),) and set(np.unique(labels)) == set(range(200))
    sizes = np.bincount(labels)
    assert sizes.max() <= 4 * sizes.min()  # size-balanced matching
    assert np.allclose(pos, cluster_mean(v, labels))
    for c in range(0, 200, 37):  # every cluster is connected in the mesh
        members = np.nonzero(labels == c)[0]
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        inside = e[np.isin(e, members).all(1)]
        comps = trimesh.graph.connected_components(inside, nodes=members, min_len=1)
        assert len(members) == 1 or len(comps) == 1
    assert len(faces) > 300 and faces.max() < 200 and (np.sort(faces, 1)[:, :-1] != np.sort(faces, 1)[:, 1:]).all()


def test_labels_do_not_depend_on_positions():
    v, f = irregular_sphere()
    moved = v + 0.05 * np.random.default_rng(1).normal(size=v.shape)
    p0, f0, l0 = coarsen_mesh(v, f, 150)
    p1, f1, l1 = coarsen_mesh(moved, f, 150)
    assert np.array_equal(l0, l1) and np.array_equal(f0, f1)
    assert np.allclose(p1 - p0, cluster_mean(moved - v, l0))  # the proxy moves by the clusters' mean motion


def test_names_and_partition_survive_a_reordering():
    v, f = irregular_sphere()
    perm = np.random.default_rng(2).permutation(len(v))
    inv = np.argsort(perm)  # new vertex i is old vertex perm[i]
    names = vertex_names(f, len(v))
    assert np.array_equal(vertex_names(inv[f], len(v)), names[perm])
    assert len(np.unique(names)) > 0.9 * len(v)
    a = coarsen_labels(f, len(v), 150)
    b = coarsen_labels(inv[f][::-1], len(v), 150)[inv]  # faces reordered too
    assert same_partition(a, b) > 0.95


def test_small_meshes_and_many_components():
    v, f = irregular_sphere(faces=400)
    labels = coarsen_labels(f, len(v), 10**6)
    assert np.array_equal(labels, np.arange(len(v)))  # nothing to coarsen
    two = np.concatenate([f, f + len(v)])  # two disjoint spheres: clusters never cross components
    labels = coarsen_labels(two, 2 * len(v), 40)
    assert len(np.unique(labels)) == 40 and not set(labels[: len(v)]) & set(labels[len(v):])


def test_names_are_cached_read_only_and_cleared_with_every_cache():
    from lit_meshwm.geometry.cache import ConnectivityCache
    from lit_meshwm.geometry.coarsen import _NAMES, _unique_edges

    v, f = irregular_sphere()
    ConnectivityCache.clear_all()
    names = vertex_names(f, len(v))
    assert vertex_names(f.copy(), len(v)) is names  # the same connectivity: the cached array
    assert np.array_equal(names, vertex_names(f, len(v), edges=_unique_edges(f, len(v))))  # what it computes
    assert not names.flags.writeable
    assert not np.array_equal(vertex_names(f, len(v), rounds=2), names)  # the rounds are part of the key
    ConnectivityCache.clear_all()
    assert len(_NAMES._items) == 0 and vertex_names(f, len(v)) is not names
