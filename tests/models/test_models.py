import pytest
import torch
from helpers import assert_close, permute_vertices

from lit_meshwm.attacks import RandomAttack, paper_attacks
from lit_meshwm.models import MeshEmbedder, MeshExtractor, Watermarker


def _nets(**kw):
    torch.manual_seed(0)
    ext_kw = {k: kw.pop(k) for k in ("readout", "correlate") if k in kw}
    ext_kw.update({k: v for k, v in kw.items() if k in ("input_features", "sparse", "frame")})
    emb = MeshEmbedder(num_bits=8, hidden_channels=16, num_blocks=2, num_agg_blocks=1, **kw).eval()
    ext = MeshExtractor(num_bits=8, hidden_channels=16, num_blocks=2, **ext_kw).eval()
    return emb, ext


def test_paper_architecture_sizes():
    emb, ext = MeshEmbedder(), MeshExtractor()
    assert len(emb.features.blocks) == 5 and len(emb.aggregation) == 2 and len(ext.features.blocks) == 5
    assert emb.aggregation[0].in_channels == 3 + 64 + 64
    assert ext.mlp[-1].out_features == 64
    assert emb.to_xyz.out_channels == 3


RECIPES = [
    {},
    {"input_features": "xyz+laplacian", "message_mode": "carrier", "offset_scale": 0.05},
    {"input_features": "xyz+laplacian", "message_mode": "carrier", "displacement_rms": 0.03, "readout": "correlation",
     "correlate": "laplacian+xyz"},
    {"input_features": "laplacian+bands", "message_mode": "carrier", "displacement_rms": 0.03, "readout": "matched"},
]
RECIPE_IDS = ["paper", "carrier+laplacian", "fast", "bands"]


@pytest.mark.parametrize("recipe", RECIPES, ids=RECIPE_IDS)
@pytest.mark.parametrize("seed", range(2))
def test_vertex_reordering_invariance_and_equivariance(seed, recipe, torus):
    emb, ext = _nets(**recipe)
    msg = torch.randint(0, 2, (1, 8)).float()
    perm = torch.randperm(torus.num_nodes, generator=torch.Generator().manual_seed(seed))
    other = permute_vertices(torus, perm)
    with torch.no_grad():
        d1 = emb(torus.pos, torus.edge_index, msg) - torus.pos
        d2 = emb(other.pos, other.edge_index, msg) - other.pos
        assert_close(d2, d1[perm], atol=1e-5)
        assert_close(ext(other.pos, other.edge_index), ext(torus.pos, torus.edge_index), atol=1e-5)


@pytest.mark.parametrize("recipe", RECIPES, ids=RECIPE_IDS)
def test_two_mesh_batch_equals_meshes_alone(recipe, two_mesh_batch):
    emb, ext = _nets(**recipe)
    msg = torch.randint(0, 2, (2, 8)).float()
    b = two_mesh_batch
    with torch.no_grad():
        pos_w = emb(b.pos, b.edge_index, msg, b.batch)
        logits = ext(pos_w, b.edge_index, b.batch, 2)
        for g, data in enumerate(b.to_data_list()):
            pw = emb(data.pos, data.edge_index, msg[g : g + 1])
            assert_close(pos_w[b.batch == g], pw, atol=1e-5)
            assert_close(logits[g : g + 1], ext(pw, data.edge_index), atol=1e-5)


def test_sparse_and_reference_paths_give_the_same_model_outputs(two_mesh_batch):
    emb, ext = _nets()
    emb_ref, ext_ref = _nets(sparse=False)
    b = two_mesh_batch
    msg = torch.randint(0, 2, (2, 8)).float()
    with torch.no_grad():
        assert_close(emb(b.pos, b.edge_index, msg, b.batch), emb_ref(b.pos, b.edge_index, msg, b.batch), atol=1e-5)
        assert_close(ext(b.pos, b.edge_index, b.batch, 2), ext_ref(b.pos, b.edge_index, b.batch, 2), atol=1e-5)


def test_residual_embedder_adds_a_scaled_displacement(icosphere):
    torch.manual_seed(0)
    emb = MeshEmbedder(num_bits=8, hidden_channels=8, num_blocks=1, num_agg_blocks=1, residual=True, offset_scale=0.0)
    msg = torch.ones(1, 8)
    assert torch.equal(emb(icosphere.pos, icosphere.edge_index, msg), icosphere.pos)
    emb.offset_scale = 0.01
    with torch.no_grad():
        delta = emb(icosphere.pos, icosphere.edge_index, msg) - icosphere.pos
    assert 0 < float(delta.abs().max()) < 0.1


def test_watermarker_pipeline_trains_end_to_end(two_mesh_batch):
    emb, ext = _nets()
    wm = Watermarker(emb.train(), ext.train(), RandomAttack(paper_attacks()))
    msg = torch.randint(0, 2, (2, 8)).float()
    out = wm(two_mesh_batch, msg, generator=torch.Generator().manual_seed(0))
    assert set(out) >= {"pos", "pos_w", "delta", "mesh_atk", "msg", "msg_logits", "attack"}
    assert out["msg_logits"].shape == (2, 8)
    out["msg_logits"].sum().backward()
    assert all(p.grad is not None for p in emb.features.parameters())


def test_reframe_attacked_reads_the_attacked_mesh_in_its_own_unit_cube(two_mesh_batch):
    from lit_meshwm.attacks import Cropping
    from lit_meshwm.geometry import unit_cube_frame

    emb, ext = MeshEmbedder(num_bits=8), MeshExtractor(num_bits=8)
    msg = torch.randint(0, 2, (2, 8), generator=torch.Generator().manual_seed(0)).float()
    seen = {}
    for reframe in (False, True):
        wm = Watermarker(emb.eval(), ext.eval(), Cropping((0.8, 0.8)), reframe_attacked=reframe)
        out = wm(two_mesh_batch, msg, generator=torch.Generator().manual_seed(1))
        seen[reframe] = out["mesh_atk"]
        assert torch.allclose(out["msg_logits"], wm.extract(out["mesh_atk"]))
    plain, framed = seen[False], seen[True]
    assert torch.allclose(framed.pos, unit_cube_frame(plain.pos, plain.batch, 2))
    assert not torch.allclose(framed.pos, plain.pos)
    assert Watermarker(emb, ext).reframe(plain) is plain  # off: the mesh itself


def test_shared_features_switch_ties_weights():
    emb, ext = _nets()
    wm = Watermarker(emb, ext, share_features=True)
    assert wm.extractor.features is wm.embedder.features
    with pytest.raises(ValueError):
        Watermarker(MeshEmbedder(num_bits=8), MeshExtractor(num_bits=16))


def test_carrier_displacement_is_linear_in_the_message_signs(icosphere):
    emb, _ = _nets(message_mode="carrier", offset_scale=0.1)
    emb.msg_encoder.weight.data.zero_()  # remove the message from the features: only the carrier sum is left
    emb.msg_encoder.bias.data.zero_()
    m = torch.randint(0, 2, (1, 8)).float()
    with torch.no_grad():
        d1 = emb(icosphere.pos, icosphere.edge_index, m) - icosphere.pos
        d2 = emb(icosphere.pos, icosphere.edge_index, 1 - m) - icosphere.pos
    assert_close(d1, -d2, atol=1e-6)


def test_displacement_rms_gives_every_mesh_exactly_that_budget(two_mesh_batch):
    emb, _ = _nets(message_mode="carrier", displacement_rms=0.02)
    b = two_mesh_batch
    with torch.no_grad():
        delta = emb(b.pos, b.edge_index, torch.randint(0, 2, (2, 8)).float(), b.batch) - b.pos
    for g in range(2):
        assert float(delta[b.batch == g].pow(2).sum(-1).mean().sqrt()) == pytest.approx(0.02, rel=1e-4)
    with pytest.raises(ValueError, match="displacement_rms"):
        MeshEmbedder(num_bits=8, displacement_rms=0.02)  # the paper's branch outputs coordinates, no displacement


def _bumped(grid):
    """An open patch with a bump: its mean Laplacian coordinates are far from 0 (on a closed surface
    they nearly cancel, and a correlation against constant weights would be ~0 whatever the readout)."""
    pos = grid.pos.clone()
    pos[:, 2] = 0.3 * pos[:, :2].pow(2).sum(-1)
    return pos


def test_correlation_readout_is_a_matched_filter_against_the_laplacian(grid):
    """With the MLP silenced and constant probe weights u_k, logit_k = mean_v <u_k, 20 (p_v - mean nbrs)>."""
    from lit_meshwm.geometry import neighbour_mean

    _, ext = _nets(readout="correlation")
    u = torch.randn(8, 3)
    with torch.no_grad():
        ext.mlp[-1].weight.zero_()
        ext.mlp[-1].bias.zero_()
        ext.probe.weight.zero_()
        ext.probe.bias.copy_(u.flatten())
        pos = _bumped(grid)
        lap = 20.0 * (pos - neighbour_mean(pos, grid.edge_index))
        expected = (lap @ u.T).mean(0, keepdim=True) / (1 + ext.corr_norm.eps) ** 0.5  # eval BN: mean 0, var 1
        assert expected.abs().max() > 5e-2  # not a vacuous comparison
        assert_close(ext(pos, grid.edge_index), expected, atol=1e-5)
    with pytest.raises(ValueError, match="readout"):
        MeshExtractor(num_bits=8, readout="max")


def test_matched_readout_is_the_correlation_alone_scaled_not_shifted(grid):
    """``"matched"`` loads a ``"correlation"`` extractor's weights and reads
    logit_k = w_k / sqrt(var_k + eps) mean_v <u_k, 20 (p_v - mean nbrs)>: no MLP term, no shift, so a
    weaker correlation (a denser mesh) gives smaller logits of the same signs."""
    from lit_meshwm.geometry import neighbour_mean

    _, corr = _nets(readout="correlation")
    _, matched = _nets(readout="matched")
    u = torch.randn(8, 3)
    with torch.no_grad():
        corr.probe.weight.zero_()
        corr.probe.bias.copy_(u.flatten())
        bn = corr.corr_norm
        bn.running_mean.uniform_(-1, 1), bn.running_var.uniform_(0.5, 2), bn.weight.uniform_(0.5, 2)
        bn.bias.uniform_(-1, 1)
        matched.load_state_dict(corr.state_dict())  # the same parameters and buffers
        pos = _bumped(grid)
        raw = (20.0 * (pos - neighbour_mean(pos, grid.edge_index)) @ u.T).mean(0, keepdim=True)  # (1, 8)
        assert raw.abs().max() > 5e-2
        scale = bn.weight / (bn.running_var + bn.eps).sqrt()
        assert_close(matched(pos, grid.edge_index), raw * scale, atol=1e-5)
        assert not torch.allclose(corr(pos, grid.edge_index), raw * scale, atol=1e-2)  # shifted, plus the MLP
    matched.train()  # training: the same function; the running variance follows the second moment
    var = matched.corr_norm.running_var.clone()
    ei2 = torch.cat([grid.edge_index, grid.edge_index + pos.size(0)], dim=1)
    batch = torch.arange(2).repeat_interleave(pos.size(0))
    raw2 = torch.cat([raw, 0.5 * raw])  # the second mesh at half size: Laplacian coordinates halve
    logits = matched(torch.cat([pos, 0.5 * pos]), ei2, batch, 2)
    new_var = 0.9 * var + 0.1 * raw2.pow(2).mean(0)
    assert_close(matched.corr_norm.running_var, new_var, atol=1e-6)
    assert_close(logits.detach(), raw2 * bn.weight / (new_var + bn.eps).sqrt(), atol=1e-5)


def _skewed(icosphere):
    mesh = icosphere.clone()
    p = icosphere.pos * torch.tensor([3.0, 2.0, 1.0])
    mesh.pos = p + 0.3 * p.pow(2)  # distinct principal variances and third moments: a well-defined frame
    return mesh


def test_principal_frame_makes_embedding_and_extraction_pose_invariant(icosphere):
    from scipy.spatial.transform import Rotation

    mesh = _skewed(icosphere)
    rot = torch.tensor(Rotation.from_euler("xyz", [40, -70, 25], degrees=True).as_matrix(), dtype=torch.float32)
    moved = mesh.clone()
    moved.pos = 2.5 * mesh.pos @ rot.T + torch.tensor([1.0, -2.0, 0.5])
    msg = torch.randint(0, 2, (1, 8)).float()
    for recipe in ({"message_mode": "carrier", "offset_scale": 0.05},
                   {"residual": True, "offset_scale": 0.05, "input_features": "xyz+laplacian",
                    "readout": "correlation", "correlate": "laplacian+xyz"}):
        emb, ext = _nets(frame="principal", **recipe)
        with torch.no_grad():
            d = emb(mesh.pos, mesh.edge_index, msg) - mesh.pos
            d_moved = emb(moved.pos, moved.edge_index, msg) - moved.pos
            assert_close(d_moved, 2.5 * d @ rot.T, atol=1e-4)  # equivariant to the similarity
            logits = ext(mesh.pos + d, mesh.edge_index)
            assert_close(ext(moved.pos + d_moved, moved.edge_index), logits, atol=1e-3)
    _, ext_world = _nets(message_mode="carrier")
    with torch.no_grad():
        assert not torch.allclose(ext_world(moved.pos, moved.edge_index), ext_world(mesh.pos, mesh.edge_index),
                                  atol=1e-3)


def test_band_coordinates_are_differences_of_neighbour_means(torus):
    from lit_meshwm.geometry.adjacency import neighbour_mean
    from lit_meshwm.models.extractor import band_coordinates

    pos, ei = torus.pos, torus.edge_index
    s1 = neighbour_mean(pos, ei)
    s3 = neighbour_mean(neighbour_mean(s1, ei), ei)
    assert_close(band_coordinates(pos, ei, [(0, 1), (1, 3)]), torch.cat([pos - s1, s1 - s3], dim=-1))
    assert_close(band_coordinates(torch.ones_like(pos), ei, [(1, 4)]), torch.zeros_like(pos))  # a constant: no band


def test_band_filter_starts_with_zero_gain_and_reads_once_trained(torus):
    _, plain = _nets(readout="correlation", input_features="xyz+laplacian")
    _, band = _nets(readout="correlation", correlate="laplacian+band", input_features="xyz+laplacian")
    missing = plain.load_state_dict(band.state_dict(), strict=False)
    assert sorted({k.split(".")[0] for k in missing.unexpected_keys}) == ["band_norm", "band_probe"]
    pos = torus.pos + 0.01 * torch.randn_like(torus.pos)
    with torch.no_grad():
        assert_close(band(pos, torus.edge_index), plain(pos, torus.edge_index))  # zero gain: the same logits
        band.band_norm.weight.fill_(1.0)
        logits = band(pos, torus.edge_index)
        assert not torch.allclose(logits, plain(pos, torus.edge_index), atol=1e-3)
        perm = torch.randperm(torus.num_nodes, generator=torch.Generator().manual_seed(0))
        other = permute_vertices(torus, perm)
        assert_close(band(pos[perm], other.edge_index), logits, atol=1e-5)  # still a symmetric readout


def test_band_readout_refuses_bad_settings():
    with pytest.raises(ValueError, match="needs a correlation readout"):
        MeshExtractor(correlate="laplacian+band")
    with pytest.raises(ValueError, match="band_steps"):
        MeshExtractor(readout="correlation", correlate="laplacian+band", band_steps=[(4, 2)])
    with pytest.raises(ValueError, match="correlate must be one of"):
        MeshExtractor(readout="correlation", correlate="band")


def test_band_filter_can_start_as_the_laplacian_filter(torus):
    from lit_meshwm.models.features import LAPLACIAN_SCALE

    _, ext = _nets(readout="correlation", correlate="laplacian+band", input_features="xyz+laplacian")
    ext.band_steps = ((0, 1), (0, 1))  # two copies of the Laplacian band itself
    ext.band_probe = torch.nn.Linear(16, 6 * 8)
    ext.band_from_laplacian()
    pos, ei = torus.pos, torus.edge_index
    batch = torch.zeros(pos.size(0), dtype=torch.long)
    with torch.no_grad():
        feat = ext.vertex_features(pos, ei, ext.adjacency(ei, pos.size(0), pos.dtype))
        from lit_meshwm.models.extractor import band_coordinates
        lap = LAPLACIAN_SCALE * band_coordinates(pos, ei, [(0, 1)])
        one = ext._correlate(ext.probe, feat, lap, batch, 1)
        both = ext._correlate(ext.band_probe, feat, torch.cat([lap, lap], dim=-1), batch, 1)
    assert_close(both, 2 * one, atol=1e-5)


def test_local_frame_makes_embedding_and_extraction_exactly_pose_invariant_even_on_a_sphere(icosphere):
    """The principal frame is ill-defined on a sphere; the local frame needs no global axes."""
    from scipy.spatial.transform import Rotation

    rot = torch.tensor(Rotation.from_euler("xyz", [140, -70, 25], degrees=True).as_matrix())  # float64: exact
    mesh = icosphere.clone()
    mesh.pos = icosphere.pos.double() * (1 + 0.1 * icosphere.pos[:, :1])  # no longer a sphere, still axis-free
    moved = mesh.clone()
    moved.pos = mesh.pos @ rot.T + torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64)
    msg = torch.randint(0, 2, (1, 8)).double()
    local = {"frame": "local", "input_features": "invariant"}
    for recipe in ({"message_mode": "carrier", "displacement_rms": 0.03, "readout": "matched"},
                   {"residual": True, "offset_scale": 0.05, "readout": "correlation", "correlate": "laplacian+xyz"},
                   {"message_mode": "carrier", "readout": "matched", "correlate": "laplacian+band"}):
        emb, ext = (net.double() for net in _nets(**local, **recipe))
        if ext.correlate == "laplacian+band":
            ext.band_from_laplacian()
            torch.nn.init.ones_(ext.band_norm.weight)  # the band filter on, so that it is checked too
        with torch.no_grad():
            d = emb(mesh.pos, mesh.edge_index, msg) - mesh.pos
            d_moved = emb(moved.pos, moved.edge_index, msg) - moved.pos
            assert d.abs().max() > 1e-3
            assert_close(d_moved, d @ rot.T, atol=1e-10)  # the displacement turns with the mesh
            logits = ext(mesh.pos + d, mesh.edge_index)
            scaled = 2.5 * (moved.pos + d_moved)  # and the extractor also ignores the scale
            assert_close(ext(scaled, moved.edge_index), logits, atol=1e-10)
            assert not torch.allclose(ext(mesh.pos, mesh.edge_index), logits, atol=1e-3)  # it reads the mark


def test_band_inputs_see_no_coordinates_only_invariant_scalars_and_the_turning_laplacian(icosphere):
    from scipy.spatial.transform import Rotation

    from lit_meshwm.models.features import LAPLACIAN_SCALE, band_scalars, band_vectors, vertex_features

    rot = torch.tensor(Rotation.from_euler("xyz", [140, -70, 25], degrees=True).as_matrix())  # float64: exact
    pos = icosphere.pos.double() * (1 + 0.1 * icosphere.pos[:, :1])
    ei = icosphere.edge_index
    feats = vertex_features(pos, ei, "laplacian+bands")
    assert feats.shape == (pos.size(0), 15)
    bands = band_vectors(pos, ei)
    assert_close(feats[:, :3], LAPLACIAN_SCALE * bands[0])
    assert_close(feats[:, 3:], band_scalars(bands))
    moved = vertex_features(2.5 * pos @ rot.T + torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64), ei,
                            "laplacian+bands")
    assert_close(moved[:, 3:], feats[:, 3:], atol=1e-10)  # rotation, translation and scale leave the scalars
    assert_close(moved[:, :3], 2.5 * feats[:, :3] @ rot.T, atol=1e-10)  # the Laplacian turns with the mesh
    gram = band_scalars(bands)[:, [0, 4, 7, 9]]  # the squared lengths: unit mean over the mesh
    assert_close(gram.mean(0), torch.ones(4, dtype=torch.float64), atol=1e-6)
    emb, ext = (net.double() for net in _nets(input_features="laplacian+bands", message_mode="carrier",
                                              displacement_rms=0.03, readout="matched"))
    shift = torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64)
    msg = torch.randint(0, 2, (1, 8)).double()
    with torch.no_grad():  # no coordinates in either network: translation changes nothing
        d = emb(pos, ei, msg) - pos
        assert_close(emb(pos + shift, ei, msg) - (pos + shift), d, atol=1e-10)
        assert_close(ext(pos + d + shift, ei), ext(pos + d, ei), atol=1e-10)
    assert emb.aggregation[0].in_channels == 15 + 2 * 16  # the aggregation sees the input in place of xyz


def test_local_frame_needs_invariant_inputs_and_a_displacement():
    with pytest.raises(ValueError, match="go together"):
        MeshExtractor(frame="local")
    with pytest.raises(ValueError, match="go together"):
        MeshExtractor(input_features="invariant")
    with pytest.raises(ValueError, match="displacement"):
        MeshEmbedder(frame="local", input_features="invariant")  # the paper's branch outputs coordinates
    emb = MeshEmbedder(num_bits=8, frame="local", input_features="invariant", message_mode="carrier")
    assert emb.aggregation[0].in_channels == 13 + 2 * 64 and emb.to_xyz.out_channels == 3 * 8
