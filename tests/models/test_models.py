import pytest
import torch
from torch_geometric.data import Batch

from helpers import assert_close, permute_vertices
from lit_meshwm.attacks import paper_attacks, RandomAttack
from lit_meshwm.models import MeshEmbedder, MeshExtractor, Watermarker


def _nets(**kw):
    torch.manual_seed(0)
    emb = MeshEmbedder(num_bits=8, hidden_channels=16, num_blocks=2, num_agg_blocks=1, **kw).eval()
    ext_kw = {k: v for k, v in kw.items() if k in ("input_features", "sparse")}
    ext = MeshExtractor(num_bits=8, hidden_channels=16, num_blocks=2, **ext_kw).eval()
    return emb, ext


def test_paper_architecture_sizes():
    emb, ext = MeshEmbedder(), MeshExtractor()
    assert len(emb.features.blocks) == 5 and len(emb.aggregation) == 2 and len(ext.features.blocks) == 5
    assert emb.aggregation[0].in_channels == 3 + 64 + 64
    assert ext.mlp[-1].out_features == 64
    assert emb.to_xyz.out_channels == 3


RECIPES = [{}, {"input_features": "xyz+laplacian", "message_mode": "carrier", "offset_scale": 0.05}]


@pytest.mark.parametrize("recipe", RECIPES, ids=["paper", "carrier+laplacian"])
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


@pytest.mark.parametrize("recipe", RECIPES, ids=["paper", "carrier+laplacian"])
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
