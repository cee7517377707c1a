"""The procedural Hand stand-in has MANO's counts and topology, and poses like a hand."""
from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from lit_meshwm.data.procedural import hand as hs


@pytest.fixture(scope="module")
def tpl() -> hs.HandTemplate:
    return hs.hand_template()


@pytest.fixture(scope="module")
def frames() -> np.ndarray:
    return hs.generate_hands(48, seed=11)  # (48, 778, 3)


def _edge_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0, return_counts=True)


def _count_self_intersections(verts: np.ndarray, faces: np.ndarray) -> int:
    """Pairs of triangles that share no vertex and cross (an edge of one pierces the other)."""
    tri = verts[faces].astype(np.float64)  # (F, 3, 3)
    cen = tri.mean(1)
    reach = np.linalg.norm(tri - cen[:, None], axis=-1).max()
    pairs = cKDTree(cen).query_pairs(2 * reach, output_type="ndarray")  # (P, 2)
    pairs = pairs[~(faces[pairs[:, 0], :, None] == faces[pairs[:, 1], None, :]).any((1, 2))]
    lo, hi = tri.min(1), tri.max(1)
    pairs = pairs[((lo[pairs[:, 0]] <= hi[pairs[:, 1]]) & (lo[pairs[:, 1]] <= hi[pairs[:, 0]])).all(1)]

    def pierces(T: np.ndarray, S: np.ndarray) -> np.ndarray:  # edges of S through triangle T
        hit = np.zeros(len(T), dtype=bool)
        e1, e2 = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]
        for a, b in ((0, 1), (1, 2), (2, 0)):
            d = S[:, b] - S[:, a]
            p = np.cross(d, e2)
            det = (e1 * p).sum(-1)
            ok = np.abs(det) > 1e-20
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            s = S[:, a] - T[:, 0]
            u = (s * p).sum(-1) * inv
            q = np.cross(s, e1)
            v = (d * q).sum(-1) * inv
            t = (e2 * q).sum(-1) * inv
            hit |= ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
        return hit

    A, B = tri[pairs[:, 0]], tri[pairs[:, 1]]
    return int((pierces(A, B) | pierces(B, A)).sum())


def _fingertips(tpl: hs.HandTemplate) -> np.ndarray:
    """Vertex id farthest along each finger (index, middle, ring, little, thumb)."""
    return tpl.chain_coord.argmax(1)


def test_template_has_mano_counts(tpl):
    assert (hs.NUM_VERTICES, hs.NUM_FACES, hs.NUM_BOUNDARY_EDGES) == (778, 1538, 16)
    assert tpl.vertices.shape == (778, 3) and tpl.vertices.dtype == np.float64
    assert tpl.faces.shape == (1538, 3) and tpl.faces.dtype == np.int64
    assert tpl.faces.min() == 0 and tpl.faces.max() == 777
    assert tpl.joints.shape == (16, 3) and tpl.parents.shape == (16,)
    assert tpl.skin_weights.shape == (778, 16)
    assert tpl.wrist_boundary.shape == (16,) and tpl.wrist_boundary.dtype == np.int64


def test_template_is_built_once_and_read_only(tpl):
    assert hs.hand_template() is tpl
    with pytest.raises(ValueError):
        tpl.vertices[0, 0] = 1.0


def test_template_is_an_edge_manifold_disk_with_one_16_edge_wrist_loop(tpl):
    edges, counts = _edge_counts(tpl.faces)
    assert set(counts.tolist()) == {1, 2}  # edge-manifold, open
    boundary = edges[counts == 1]
    assert len(boundary) == 16
    V, E, F = len(tpl.vertices), len(edges), len(tpl.faces)
    assert V - E + F == 1  # a disk
    assert F == 2 * V - 2 - len(boundary)
    # the boundary is exactly the wrist loop, walked in order
    loop = tpl.wrist_boundary
    assert len(set(loop.tolist())) == 16
    walked = {tuple(sorted(e)) for e in zip(loop, np.roll(loop, -1))}
    assert walked == {tuple(e) for e in boundary.tolist()}
    mesh = trimesh.Trimesh(tpl.vertices, tpl.faces, process=False)
    assert len(trimesh.graph.connected_components(mesh.face_adjacency)) == 1


def test_template_faces_are_consistently_oriented_outwards(tpl):
    mesh = trimesh.Trimesh(tpl.vertices, tpl.faces, process=False)
    assert mesh.is_winding_consistent
    # cap the wrist with a fan following the loop's orientation: closed, so the volume's sign
    # says whether the normals point out
    loop = tpl.wrist_boundary
    directed = {(int(a), int(b)) for f in tpl.faces for a, b in zip(f, np.roll(f, -1))}
    if (int(loop[0]), int(loop[1])) in directed:
        loop = loop[::-1]
    c = len(tpl.vertices)
    cap = np.stack([loop, np.roll(loop, -1), np.full(16, c)], 1)
    closed = trimesh.Trimesh(np.vstack([tpl.vertices, tpl.vertices[loop].mean(0)]), np.vstack([tpl.faces, cap]),
                             process=False)  # fmt: skip
    assert closed.is_watertight and closed.is_winding_consistent
    assert closed.volume > 0


def test_template_has_no_duplicate_or_degenerate_faces_and_no_self_intersection(tpl):
    assert len(np.unique(np.sort(tpl.faces, 1), axis=0)) == 1538
    assert (np.sort(tpl.faces, 1)[:, :-1] != np.sort(tpl.faces, 1)[:, 1:]).all()
    mesh = trimesh.Trimesh(tpl.vertices, tpl.faces, process=False)
    assert mesh.area_faces.min() > 1e-6  # m^2, i.e. > 1 mm^2
    assert _count_self_intersections(tpl.vertices, tpl.faces) == 0


def test_template_is_hand_sized_right_hand(tpl):
    extent = tpl.vertices.max(0) - tpl.vertices.min(0)
    assert 0.17 < extent[1] < 0.23  # wrist to middle fingertip, metres
    assert 0.08 < extent[0] < 0.14
    tips = tpl.vertices[_fingertips(tpl)]  # index, middle, ring, little, thumb
    assert tips[1, 1] == pytest.approx(tpl.vertices[:, 1].max())  # the middle finger is longest
    # right hand, palm towards -z: thumb, index .. little run along +x
    assert tips[4, 0] < tips[0, 0] < tips[1, 0] < tips[2, 0] < tips[3, 0]
    assert tips[4, 1] < tips[3, 1]  # the thumb is set off low on the side


def test_finger_cross_sections_are_round(tpl):
    # the middle finger's middle phalanx: its rings of vertices lie on a circle
    k = 1
    t = tpl.chain_coord[k] * 1e3  # mm along the middle finger from its knuckle
    ring = tpl.vertices[(t > 54) & (t < 67) & (tpl.skin_weights[:, 5] > 0.99)]
    assert len(ring) >= 8
    xz = ring[:, [0, 2]] - ring[:, [0, 2]].mean(0)
    r = np.linalg.norm(xz, axis=1)
    assert r.std() / r.mean() < 0.12


def test_skin_weights_are_a_partition_of_unity(tpl):
    assert (tpl.skin_weights >= 0).all()
    np.testing.assert_allclose(tpl.skin_weights.sum(1), 1.0, atol=1e-9)
    assert (tpl.skin_weights.max(0) > 0.99).all()  # every joint drives some vertex fully
    assert tpl.parents[0] == -1 and (tpl.parents[1:] < np.arange(1, 16)).all()


def test_rest_params_reproduce_the_template(tpl):
    np.testing.assert_allclose(hs.pose_hand(hs.rest_params()), tpl.vertices, atol=1e-6)


def test_sampling_is_deterministic_under_a_seed():
    np.testing.assert_array_equal(hs.sample_hand_params(16, 3), hs.sample_hand_params(16, 3))
    np.testing.assert_array_equal(hs.generate_hands(6, 3), hs.generate_hands(6, 3))


def test_different_seeds_give_different_poses_with_the_same_faces(tpl):
    a, b = hs.generate_hands(8, 0), hs.generate_hands(8, 1)
    assert a.shape == b.shape == (8, 778, 3) and a.dtype == np.float32
    assert np.abs(a - b).max(axis=(1, 2)).min() > 0.01  # every pair differs by > 1 cm somewhere
    for x in (a[0], b[0]):  # the faces are the template's for every frame
        mesh = trimesh.Trimesh(x, tpl.faces, process=False)
        assert mesh.is_winding_consistent and len(mesh.faces) == 1538


def test_sampled_params_stay_in_their_documented_ranges():
    p = hs.sample_hand_params(2000, 5)
    assert p.shape == (2000, hs.NUM_PARAMS) and p.dtype == np.float32
    deg = np.rad2deg(p)
    assert deg[:, 0:4].min() >= -10.01 and deg[:, 0:4].max() <= 70.01  # MCP
    assert deg[:, 4:8].min() >= 0 and deg[:, 4:8].max() <= 85.01  # PIP
    assert deg[:, 8:12].min() >= 0 and deg[:, 8:12].max() <= 50.01  # DIP
    assert deg[:, 4:8].max() > 80 and deg[:, 4:8].min() < 5  # the range is used, flat to curled
    assert p[:, 20:25].min() >= 0.9 and p[:, 20:25].max() <= 1.1  # finger lengths
    assert p[:, 27].min() >= 0.9 and p[:, 27].max() <= 1.1  # overall scale
    assert p[:, 27].min() < 0.91 and p[:, 27].max() > 1.09


def test_posed_hands_have_no_degenerate_faces(tpl, frames):
    assert np.isfinite(frames).all()
    tri = frames[:, tpl.faces].astype(np.float64)  # (T, F, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, :, 1] - tri[:, :, 0], tri[:, :, 2] - tri[:, :, 0]), axis=-1)
    assert area.min() > 1e-7  # m^2, i.e. > 0.1 mm^2


def test_posed_hands_do_not_pass_through_themselves(tpl, frames):
    counts = [_count_self_intersections(x, tpl.faces) for x in frames[:24]]
    assert counts == [0] * 24


def test_flexion_moves_fingertips_a_lot_and_the_wrist_little(tpl):
    fist = hs.rest_params()
    fist[0:4], fist[4:8], fist[8:12] = np.deg2rad(70), np.deg2rad(85), np.deg2rad(50)
    posed = hs.pose_hand(fist)
    move = np.linalg.norm(posed - tpl.vertices, axis=1)
    tips = _fingertips(tpl)[:4]
    assert move[tips].min() > 0.08  # metres
    assert move[tpl.wrist_boundary].max() < 1e-6
    assert (posed[tips, 2] < tpl.vertices[tips, 2] - 0.04).all()  # fingers curl towards the palm (-z)
    assert _count_self_intersections(posed, tpl.faces) == 0


def test_dataset_varies_at_the_fingertips_far_more_than_at_the_wrist(tpl, frames):
    spread = frames.std(0).sum(-1)  # (778,) per-vertex spread over the frames
    assert spread[_fingertips(tpl)[:4]].min() > 5 * spread[tpl.wrist_boundary].max()


def test_thumb_flexes_about_its_own_axis(tpl):
    p = hs.rest_params()
    p[18], p[19] = np.deg2rad(40), np.deg2rad(50)  # thumb MCP and IP
    move = np.linalg.norm(hs.pose_hand(p) - tpl.vertices, axis=1)
    thumb_tip, index_tip = _fingertips(tpl)[4], _fingertips(tpl)[0]
    assert move[thumb_tip] > 0.03 and move[index_tip] < 1e-6
    assert not np.allclose(tpl.flex_axes[14], tpl.flex_axes[1])


def test_bad_params_raise_a_clear_value_error():
    with pytest.raises(hs.HandParamsError, match="shape"):
        hs.pose_hand(np.zeros(5))
    with pytest.raises(ValueError, match="non-finite"):
        hs.pose_hands(np.full((2, hs.NUM_PARAMS), np.nan))
    with pytest.raises(ValueError, match="num"):
        hs.sample_hand_params(-1, 0)


def test_generating_the_full_split_is_fast():
    start = time.perf_counter()
    x = hs.generate_hands(1604, seed=0)  # 1554 train + 50 test
    elapsed = time.perf_counter() - start
    assert x.shape == (1604, 778, 3)
    assert elapsed < 10.0


def test_self_intersection_check_flags_crossing_surfaces():
    # the checker the pose tests rely on: two overlapping spheres cross, one sphere does not
    a = trimesh.creation.icosphere(subdivisions=2)
    b = a.copy()
    b.apply_translation([0.5, 0.0, 0.0])
    both = trimesh.util.concatenate([a, b])
    assert _count_self_intersections(np.asarray(a.vertices), np.asarray(a.faces)) == 0
    assert _count_self_intersections(np.asarray(both.vertices), np.asarray(both.faces)) > 0
