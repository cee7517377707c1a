"""The user API: mesh types in and out, faithful files, keys and detection, proxies for large meshes.

A tiny debug model (a few optimizer steps) exercises the plumbing; the message / key / detection
logic is checked exactly with an "oracle" extractor that returns chosen logits.
"""
import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh
from helpers import OracleExtractor, irregular_sphere
from test_hub import fit_tiny_checkpoint
from torch_geometric.data import Data

from lit_meshwm import watermark as api
from lit_meshwm.cards.hub import export_card
from lit_meshwm.errors import MeshInputError, MeshWMError
from lit_meshwm.geometry import mesh as mesh_np
from lit_meshwm.io import MeshFileError
from lit_meshwm.watermark import Detection, Extraction, MeshWatermarker
from lit_meshwm.watermark.messages import MessageError, MessageTooLongError
from lit_meshwm.watermark.prepare import Stages, unit_frame
from lit_meshwm.watermark.robust import ATTACK_VIEWS
from lit_meshwm.watermark.settings import ProxySettings


def RobustWatermarker(*args, **kwargs) -> MeshWatermarker:
    """The ``robust`` budget's pipeline (network, spectral channel, lattice), which most tests here check."""
    return MeshWatermarker(*args, budget="robust", **kwargs)

ROOT = Path(__file__).resolve().parents[1]
MESHES = Path(os.environ.get("MESHWM_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))


@pytest.fixture(scope="module")
def card(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("api_model")
    return export_card(fit_tiny_checkpoint(tmp / "fit"), "tiny_api", tmp / "cards")


@pytest.fixture(scope="module")
def wm(card):
    return api.load(card, budget="robust")


def oracle(wm, channel_bits, margin=4.0):
    """A watermarker whose extractor 'reads' ``channel_bits`` (logits +-margin, a few weak bits)."""
    logits = np.where(np.asarray(channel_bits) > 0, margin, -margin).astype(np.float64)
    logits[::7] *= 0.25
    return RobustWatermarker(wm.embedder, OracleExtractor(logits), name="oracle")


def ico(subdivisions=2):
    return trimesh.creation.icosphere(subdivisions=subdivisions)


# ---- types ----------------------------------------------------------------------------------


def test_trimesh_in_gives_a_new_trimesh_with_the_same_faces_and_visual(wm):
    m = ico()
    uv = np.random.default_rng(0).random((len(m.vertices), 2))
    m.visual = trimesh.visual.TextureVisuals(uv=uv)
    before = m.vertices.copy()
    out = wm.embed(m, "ACME-0042", key="k")
    assert isinstance(out, trimesh.Trimesh) and out is not m
    assert np.array_equal(out.faces, m.faces) and out.vertices.shape == m.vertices.shape
    assert np.array_equal(out.visual.uv, uv)
    assert np.array_equal(m.vertices, before)  # input untouched
    assert 0 < np.abs(out.vertices - before).max() < 0.1


def test_vertex_colours_survive_embedding(wm):
    m = ico()
    colours = np.random.default_rng(1).integers(0, 255, (len(m.vertices), 4), dtype=np.uint8)
    m.visual = trimesh.visual.ColorVisuals(m, vertex_colors=colours)
    out = wm.embed(m, 7)
    assert np.array_equal(out.visual.vertex_colors, colours)


def test_arrays_in_give_arrays_out_with_the_input_dtype(wm):
    m = ico()
    v32 = m.vertices.astype(np.float32)
    v_w, f_w = wm.embed((v32, m.faces), 12345)
    assert v_w.dtype == np.float32 and v_w.shape == v32.shape and f_w is m.faces
    v_w64, _ = wm.embed((m.vertices, m.faces), 12345)
    assert v_w64.dtype == np.float64


def test_data_in_gives_data_out(wm):
    m = ico()
    data = Data(pos=torch.tensor(m.vertices, dtype=torch.float32), face=torch.tensor(m.faces.T.copy()))
    out = wm.embed(data, "HI")
    assert isinstance(out, Data) and out.pos.shape == data.pos.shape and out.pos.dtype == torch.float32
    assert torch.equal(out.face, data.face) and not torch.equal(out.pos, data.pos)


def test_scene_in_gives_scene_out(wm):
    a, b = ico(), trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(a, geom_name="a")
    scene.add_geometry(b, geom_name="b", transform=trimesh.transformations.translation_matrix([3, 0, 0]))
    out = wm.embed(scene, "HI")
    assert isinstance(out, trimesh.Scene)
    assert out.geometry["a"].vertices.shape == a.vertices.shape
    assert np.array_equal(out.geometry["b"].faces, b.faces)
    assert np.abs(out.geometry["b"].vertices - b.vertices).max() < 0.5  # back in local coordinates


def test_path_in_gives_a_trimesh_or_writes_out(wm, tmp_path):
    src = tmp_path / "in.ply"
    ico().export(src)
    assert isinstance(wm.embed(src, "HI"), trimesh.Trimesh)
    out = wm.embed(src, "HI", out=tmp_path / "out.ply")
    assert out == tmp_path / "out.ply" and out.is_file()


def test_extract_returns_message_bits_confidence_and_logits(wm):
    res = wm.extract(wm.embed(ico(), "ACME-0042", key="k"), key="k")
    assert isinstance(res, Extraction) and isinstance(res.ok, bool)
    assert res.bits.shape == (64,) and res.bits.dtype == np.uint8 and set(np.unique(res.bits)) <= {0, 1}
    assert res.logits.shape == (64,) and res.confidence.shape == (64,)
    assert np.all((res.confidence >= 0) & (res.confidence < 1))
    assert np.allclose(res.confidence, np.abs(2 / (1 + np.exp(-res.logits)) - 1))
    assert np.array_equal(res.bits, (res.logits > 0).astype(np.uint8))
    assert res.message is None or isinstance(res.message, str)
    json.dumps(res.to_dict())


def test_detect_returns_a_detection_with_a_pvalue(wm, card):
    from lit_meshwm.watermark.messages import detection_pvalue

    det = wm.detect(ico(), message="ACME-0042")
    assert isinstance(det, Detection) and 0 <= det.pvalue <= 1 and det.fpr == 1e-6
    assert det.poses == 53 and det.threshold == 54  # 51 of 64 at 1e-6 / 53: the union bound over the poses
    assert det.pvalue == pytest.approx(min(1.0, 53 * detection_pvalue(det.num_matching, 64)))
    assert not det.detected  # an unmarked mesh
    json.dumps(det.to_dict())
    one = api.load(card, budget="robust", rotation_search=False).detect(ico(), message="ACME-0042")
    assert one.poses == 1 and one.threshold == 51


def test_the_rotation_search_reads_a_turned_mesh():
    """With the shipped default model: a mesh turned by up to 15 degrees per axis reads nearly as well
    as the mesh itself once extraction searches the poses, and clearly worse without."""
    from lit_meshwm.attacks import rotation_matrices

    wm_default = api.load(budget="robust")
    m = ico(3)
    x = m.vertices  # a lumpy ellipsoid: no symmetry for the poses to hide in
    v = x * [1.0, 0.7, 0.55] * (1 + 0.25 * np.sin(2 * x[:, :1] + 1) * np.cos(3 * x[:, 1:2]) + 0.2 * x[:, 2:3] ** 2)
    bits = wm_default.encode_message("ACME-0042")
    v_w = wm_default.embed_bits(v, m.faces, bits)
    rot = rotation_matrices(torch.tensor([[13.0, -11.0, 8.0]]) * np.pi / 180)[0].double().numpy()
    turned = (v_w - v_w.mean(0)) @ rot.T + v_w.mean(0)
    acc = {s: float(((wm_default.extract_logits(turned, m.faces, search=s) > 0) == bits).mean()) for s in (False, True)}
    assert wm_default.read((turned, m.faces)).report["poses"] == 53
    itself = {s: float(((wm_default.extract_logits(v_w, m.faces, search=s) > 0) == bits).mean()) for s in (False, True)}
    assert acc[True] >= acc[False] + 0.1 and acc[True] >= itself[False] - 0.15  # 467-min card: 0.86 -> 1.0
    assert itself[True] == itself[False]  # the mesh as given: no other pose is clearly more confident
    assert wm_default.extract_logits(turned, m.faces, poses=True).shape == (53, 64)


@pytest.mark.parametrize("normalization", ["bbox", "moments"])
def test_every_searched_pose_is_framed_on_its_own(card, normalization):
    wm_n = api.load(card, budget="robust", normalization=normalization, moments_radius=0.3)
    pts = torch.randn(4, 50, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    pts = pts * torch.tensor([1.0, 2.0, 3.0, 0.5]).view(4, 1, 1).double() + 5.0  # other scales and centres
    framed = wm_n.networks.net_frame(pts)
    if normalization == "bbox":
        lo, hi = framed.min(1).values, framed.max(1).values
        assert torch.allclose((lo + hi) / 2, torch.zeros(4, 3, dtype=torch.float64), atol=1e-12)
        assert torch.allclose((hi - lo).max(-1).values, torch.ones(4, dtype=torch.float64))
    else:
        assert torch.allclose(framed.mean(1), torch.zeros(4, 3, dtype=torch.float64), atol=1e-12)
        assert torch.allclose(framed.pow(2).sum(-1).mean(1).sqrt(), torch.full((4,), 0.3, dtype=torch.float64))
    assert torch.allclose(wm_n.networks.net_frame(framed), framed)  # a framed pose stays as it is


def test_embedding_is_deterministic(wm):
    m = ico()
    assert np.array_equal(wm.embed(m, "HI", key=3).vertices, wm.embed(m, "HI", key=3).vertices)


def test_embedding_follows_the_input_scale_and_position(card, wm):
    m = ico()
    moved = m.copy()
    moved.vertices = m.vertices * 250.0 + np.array([1000.0, -20.0, 3.0])
    no_lattice = api.load(card, budget="robust", lattice=False)
    d = no_lattice.embed(m, "HI").vertices - m.vertices
    d_moved = no_lattice.embed(moved, "HI").vertices - moved.vertices
    assert np.allclose(d_moved, 250.0 * d, atol=1e-4 * 250)
    # the coordinate lattice is in the mesh's own units: one step (< 1/4096 of the size) more each
    d_lattice = wm.embed(moved, "HI").vertices - moved.vertices
    assert 0 < np.abs(d_lattice - d_moved).max() <= np.ptp(moved.vertices, axis=0).max() / 4096


def test_moments_normalization_is_a_similarity_frame_that_the_watermark_barely_moves(card):
    moments = api.load(card, budget="robust", normalization="moments", moments_radius=0.25)
    assert moments.settings.frame.normalization == "moments" and "normalization='moments'" in repr(moments)
    m = trimesh.creation.capsule(height=1.0, radius=0.3)
    v = np.asarray(m.vertices) * np.array([1.0, 0.6, 0.8])  # no symmetric bounding box to hide behind
    used = np.ones(len(v), dtype=bool)
    center, scale = unit_frame(v, used, moments.settings.frame)
    x = (v - center) / scale
    assert np.allclose(x.mean(0), 0, atol=1e-12) and np.sqrt((x**2).sum(1).mean()) == pytest.approx(0.25)
    c2, s2 = unit_frame(3.0 * v + 7.0, used, moments.settings.frame)  # follows scale and position
    assert np.allclose(c2, 3.0 * center + 7.0) and s2 == pytest.approx(3.0 * scale)
    d = np.zeros_like(v)
    # the extreme vertex of the longest side moves: the bounding box follows it, moments hardly
    d[np.argmax(v[:, 2])] = [0, 0, 0.05]
    bbox = api.load(card, budget="robust").settings.frame
    _, s_bbox = unit_frame(v + d, used, bbox)
    _, s_bbox0 = unit_frame(v, used, bbox)
    _, s_mom = unit_frame(v + d, used, moments.settings.frame)
    assert abs(s_mom / scale - 1) < 0.1 * abs(s_bbox / s_bbox0 - 1)
    with pytest.raises(MeshWMError, match="normalization"):
        api.load(card, budget="robust", normalization="pca")


def test_strength_sets_the_displacement_budget_of_models_that_have_one(wm):
    from lit_meshwm.models import MeshEmbedder

    torch.manual_seed(0)
    emb = MeshEmbedder(num_bits=wm.num_bits, hidden_channels=8, num_blocks=1, num_agg_blocks=1,
                       message_mode="carrier", displacement_rms=0.03)
    m = ico()
    scale = float(np.ptp(m.vertices, axis=0).max())
    for strength in (0.01, 0.02):
        out = RobustWatermarker(emb, wm.extractor, strength=strength, refine_retries=0).embed(m, "HI").vertices
        rms = np.sqrt(((out - m.vertices) ** 2).sum(1).mean()) / scale  # unit-cube units
        assert rms == pytest.approx(strength, rel=1e-3)
        retried = RobustWatermarker(emb, wm.extractor, strength=strength)  # this untrained pair never reads right
        result = retried.watermark(m, "HI")
        out = result.mesh.vertices
        assert result.report["refine_rounds"] == 3  # so every retry ran, within the same budget
        assert np.sqrt(((out - m.vertices) ** 2).sum(1).mean()) / scale <= strength * (1 + 1e-3)
    with pytest.raises(MeshWMError, match="strength"):
        RobustWatermarker(wm.embedder, wm.extractor, strength=0.01)  # trained without a budget


def test_refine_zero_is_the_embedder_alone_and_refinement_is_read_better(card):
    """``refine=0`` is one embedder pass; with steps the output moves, within the same budget, and reads
    at least as many of the bits (how much better: tests/test_refine.py, with the shipped model)."""
    m = ico(3)
    plain, refined = (api.load(card, budget="robust", lattice=False, **kw)
                      for kw in (dict(refine=0), dict(refine=dict(steps=40))))
    assert plain.settings.network.refine.steps == 0 and refined.settings.network.refine.steps == 40
    bits = plain.encode_message("ACME-0042")
    out_plain = plain.embed_bits(m.vertices, m.faces, bits)
    out = refined.embed_bits(m.vertices, m.faces, bits)
    prepared = plain.pipeline.stages.prepare(np.asarray(m.vertices), np.asarray(m.faces), Stages(1, False, ""))
    pos, _, edge_index = plain.networks.tensors(prepared)
    with torch.no_grad():
        direct = plain.embedder(pos, edge_index, torch.as_tensor(bits, dtype=torch.float32).view(1, -1)) - pos
    scale = float(np.ptp(m.vertices, axis=0).max())
    assert np.allclose((out_plain - m.vertices) / scale, direct.numpy(), atol=1e-5)  # one pass, nothing else
    acc = [float(((w.extract_logits(o, m.faces) > 0) == bits).mean()) for w, o in ((plain, out_plain), (refined, out))]
    assert acc[1] >= acc[0] and not np.allclose(out, out_plain)
    rms = [np.sqrt(((o - m.vertices) ** 2).sum(1).mean()) for o in (out_plain, out)]
    assert rms[1] <= rms[0] * (1 + 1e-4)  # the same budget
    for bad in (-1, "many", dict(steps=3, speed=2)):
        with pytest.raises(MeshWMError, match="refine"):
            api.load(card, budget="robust", refine=bad)


# ---- messages, keys, detection (oracle extractor) -------------------------------------------


def test_refinement_retries_until_the_mesh_reads_back_right():
    wm_k = api.load(budget="robust", refine=20, rotation_search=False)  # the shipped default model, short rounds
    rounds = []
    for text in ("HI", "ACME-0042", "ZZ-TOP 9"):
        bits = wm_k.encode_message(text, key="k")
        result = wm_k.pipeline.embed(ico(3).vertices, ico(3).faces, bits)
        v_w = result.vertices
        rounds.append(result.report["refine_rounds"])
        right = bool(((wm_k.extract_logits(v_w, ico(3).faces) > 0) == bits).all())
        assert right or rounds[-1] == 1 + wm_k.settings.network.refine_retries  # it stops only when the read is right
    assert api.load(budget="robust", refine=20, refine_retries=0).settings.network.refine_retries == 0
    for bad in (-1, 1.5, True):
        with pytest.raises(MeshWMError, match="refine_retries"):
            api.load(budget="robust", refine_retries=bad)


def test_the_spectral_channel_reads_gaussian_noise_and_the_lattice_reads_a_crop(card, wm):
    """The tiny model reads next to nothing; the spectral channel carries the text through noise of the
    training strength, the coordinate lattice through a crop (another connectivity, the same
    coordinates), and what neither reads goes to the network."""
    from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays

    v, f = irregular_sphere()
    v = 3.0 * v + 7.0  # its own units: the channel does not care
    marked = wm.embed((v, f), "ACME-0042", key="k")[0]
    res = wm.extract((marked, f), key="k")
    assert res.message == "ACME-0042" and res.channel == "lattice"  # read first: no eigensolve
    assert res.to_dict()["channel"] == "lattice"
    assert res.report["coherence"] is None
    off = api.load(card, budget="robust", lattice=False)
    res = off.extract((marked, f), key="k")
    assert res.message == "ACME-0042" and res.channel == "spectral"
    assert res.report["coherence"] == pytest.approx(np.sqrt(128), rel=1e-4)  # every carrier on its lattice
    noisy = attack_arrays(marked, f, AttackSpec("gaussian_noise", 0.03, ""), seed=1)
    res = wm.extract(noisy, key="k")
    assert res.message == "ACME-0042" and res.channel == "spectral"
    assert wm.extract(noisy, key="k", kind="bits").channel == "spectral"
    det = wm.detect(noisy, key="k", message="ACME-0042")
    assert det.detected and det.poses == 1  # one read: no union bound over poses
    assert not wm.detect(noisy, key="other", message="ACME-0042").detected
    assert not wm.detect(noisy, key="other").detected
    cropped = attack_arrays(marked, f, AttackSpec("crop", 0.8, ""), seed=1)
    res = wm.extract(cropped, key="k")
    assert res.message == "ACME-0042"
    assert res.channel == "lattice" and res.report["lattice_coherence"] > 50
    simplified = attack_arrays(marked, f, AttackSpec("simplification", 0.3, ""), seed=1)
    res = wm.extract(simplified, key="k")
    assert res.message == "ACME-0042" and res.channel == "lattice"
    assert wm.detect(simplified, key="k", message="ACME-0042").detected
    assert not wm.detect(simplified, key="other", message="ACME-0042").detected
    turned = attack_arrays(cropped[0], cropped[1], AttackSpec("rotation", 15.0, ""), seed=1)
    res = wm.extract(turned, key="k")
    assert res.channel == "network" and res.report["lattice_coherence"] is None
    assert res.report["coherence"] < 4
    assert wm.extract((v, f), key="k").channel == "network"  # unmarked
    assert off.pipeline.lattice is None
    result = off.watermark((v, f), "ACME-0042", key="k")
    plain = result.mesh[0]
    assert result.report["lattice_channel"] is False
    step = np.abs(marked - plain).max() / np.ptp(v, axis=0).max()
    assert 0 < step < 1 / 4096  # the lattice's change: at most a step, below a 1/4096 of the size
    assert off.extract(attack_arrays(plain, f, AttackSpec("crop", 0.8, ""), seed=1), key="k").channel == "network"


def test_the_spectral_basis_is_solved_once_per_connectivity(card, monkeypatch):
    from lit_meshwm.watermark.spectral import SpectralChannel

    calls = []
    solve = SpectralChannel.basis
    monkeypatch.setattr(SpectralChannel, "basis", lambda self, f, n: calls.append(n) or solve(self, f, n))
    wm_c = api.load(card, budget="robust", refine=0)
    v, f = irregular_sphere()
    marked = wm_c.embed((v, f), "ACME-0042", key="k")[0]
    wm_c.extract((marked, f), key="k")
    wm_c.detect((marked + 0.001, f), key="k", message="ACME-0042")  # moved vertices, same connectivity
    assert len(calls) == 1
    wm_c.extract(ico(3), key="k")
    assert len(calls) == 2


def test_spectral_step_zero_is_the_network_alone(card, wm):
    v, f = irregular_sphere()
    off = api.load(card, budget="robust", spectral_step=0)
    assert off.pipeline.stages.spectral is None
    plain = off.embed((v, f), "ACME-0042", key="k")[0]
    both = wm.embed((v, f), "ACME-0042", key="k")[0]
    extra = np.sqrt(((both - plain) ** 2).sum(1).mean()) / np.ptp(v, axis=0).max()  # unit cube
    assert 0.003 < extra < 0.06  # the channel's smooth displacement (0.045 here), on top of the network's
    res = off.extract((both, f), key="k")
    assert res.channel == "lattice" and res.report["coherence"] is None
    neither = api.load(card, budget="robust", spectral_step=0, lattice=False)
    assert neither.extract((both, f), key="k").channel == "network"
    for bad in (-1.0, float("nan")):
        with pytest.raises(MeshWMError, match="spectral_step"):
            api.load(card, budget="robust", spectral_step=bad)


def test_text_int_and_raw_bits_come_back_through_the_codec(wm):
    for message, kind in (("ACME-0042", "text"), (2**40 + 5, "int")):
        bits = wm.encode_message(message, key="secret")
        res = oracle(wm, bits).extract(ico(), key="secret", kind=kind)
        assert res.ok and res.message == message
    raw = np.random.default_rng(0).integers(0, 2, 64)
    res = oracle(wm, wm.encode_message(raw, key=5)).extract(ico(), key=5, kind="bits")
    assert np.array_equal(res.message, raw) and np.array_equal(res.bits, raw)


def test_a_few_flipped_low_confidence_bits_are_corrected(wm):
    bits = wm.encode_message("ACME-0042", key="k")
    logits = np.where(bits > 0, 4.0, -4.0)
    logits[[3, 40]] = -0.3 * logits[[3, 40]]  # two wrong bits, read with little confidence
    res = RobustWatermarker(wm.embedder, OracleExtractor(logits)).extract(ico(), key="k")
    assert res.ok and res.message == "ACME-0042" and res.num_bit_errors == 2


def test_the_right_key_is_detected_and_a_wrong_key_is_not(wm):
    marked = oracle(wm, wm.encode_message("ACME-0042", key="right"))
    det = marked.detect(ico(), key="right", message="ACME-0042")
    assert det.detected and det.pvalue < 1e-6 and det.num_matching == 64
    wrong = marked.detect(ico(), key="wrong", message="ACME-0042")
    assert not wrong.detected and wrong.num_matching < 51
    assert not marked.extract(ico(), key="wrong").message == "ACME-0042"


def test_blind_detection_runs_at_the_code_floor_and_reports_the_message(wm):
    marked = oracle(wm, wm.encode_message("ACME-0042", key="k"))
    det = marked.detect(ico(), key="k")
    floor = wm.codec().blind_pvalue(0)
    assert det.blind and det.detected and det.fpr == floor and det.message == "ACME-0042"
    assert abs(floor - 2.0**-16) < 1e-12
    assert not marked.detect(ico(), key="other").detected
    with pytest.raises(MessageError, match="blind detection cannot reach fpr=1e-06"):
        marked.detect(ico(), key="k", fpr=1e-6)


def test_messages_that_do_not_fit_are_refused_before_any_mesh_work(wm):
    with pytest.raises(MessageTooLongError, match="capacity is 9"):
        wm.embed("/nonexistent/file.obj", "ACME-00420")
    with pytest.raises(MessageTooLongError):
        wm.embed(ico(), 2**48)
    with pytest.raises(MessageError, match="upper case"):
        wm.embed(ico(), "acme")
    with pytest.raises(MessageError, match="shape"):
        wm.embed(ico(), np.zeros(10, dtype=int))
    with pytest.raises(MessageError):
        wm.embed(ico(), 1.5)


# ---- bad meshes -----------------------------------------------------------------------------


@pytest.mark.parametrize("vertices, faces, problem", [
    (np.zeros((3, 3)), np.array([[0, 1, 2]]), "only 3 vertices"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [np.nan, 0, 1]]), np.array([[0, 1, 2], [0, 2, 3]]), "NaN"),
    (np.random.default_rng(0).random((10, 3)), np.zeros((0, 3), dtype=int), "no faces"),
    (np.random.default_rng(0).random((10, 2)), np.array([[0, 1, 2]]), r"shape \(V, 3\)"),
    (np.random.default_rng(0).random((10, 3)), np.array([[0, 1, 2, 3]]), "triangles"),
    (np.random.default_rng(0).random((10, 3)), np.array([[0, 1, 20]]), "out of range"),
    (np.ones((10, 3)), np.array([[0, 1, 2], [2, 3, 4]]), "coincide|degenerate"),
])
def test_unusable_arrays_raise_one_line_errors(wm, vertices, faces, problem):
    with pytest.raises(MeshInputError, match=problem) as info:
        wm.embed((vertices, faces), "HI")
    assert "\n" not in str(info.value)


def test_unsupported_objects_are_refused(wm):
    with pytest.raises(MeshInputError, match="expected a file path"):
        wm.embed(42, "HI")


def test_a_tiny_mesh_warns_that_the_bits_may_not_read_back(wm, caplog):
    with caplog.at_level(logging.WARNING, logger="lit_meshwm"):
        wm.embed(trimesh.creation.box(), "HI")
    assert "only 8 distinct vertices" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="lit_meshwm"):
        wm.embed(ico(2), "HI")
    assert "distinct vertices" not in caplog.text


def test_degenerate_and_non_manifold_faces_warn_and_continue(wm, caplog):
    m = ico()
    faces = np.concatenate([m.faces, [[0, 0, 1], m.faces[0], [m.faces[0][0], m.faces[0][1], 5]]])
    with caplog.at_level(logging.WARNING, logger="lit_meshwm"):
        v_w, _ = wm.embed((m.vertices, faces), "HI")
    assert "degenerate faces" in caplog.text and "non-manifold" in caplog.text
    assert np.isfinite(v_w).all() and v_w.shape == m.vertices.shape


def test_output_may_not_overwrite_the_input_unless_asked(wm, tmp_path):
    src = tmp_path / "in.obj"
    ico().export(src)
    before = src.read_bytes()
    with pytest.raises(MeshInputError, match="refusing to overwrite the input"):
        wm.embed(src, "HI", out=src)
    assert src.read_bytes() == before
    wm.embed(src, "HI", out=src, overwrite=True)
    assert src.read_bytes() != before


# ---- seams, proxies, large meshes -----------------------------------------------------------


def test_merge_by_position_keeps_first_occurrence_order():
    v = np.array([[1.0, 0, 0], [0, 0, 0], [1.0, 0, 0], [-0.0, 0, 0], [2, 2, 2]])
    unique, inverse = mesh_np.merge_by_position(v)
    assert np.array_equal(unique, [[1, 0, 0], [0, 0, 0], [2, 2, 2]]) and np.array_equal(inverse, [0, 1, 0, 1, 2])


def _split_seam(m):
    """Split the vertices shared by two halves of the faces (a UV seam), as OBJ loading with process=False does."""
    v, f = m.vertices.copy(), m.faces.copy()
    half = len(f) // 2
    seam = np.intersect1d(f[:half], f[half:])
    new_id = np.arange(len(v))
    new_id[seam] = len(v) + np.arange(len(seam))
    f[:half] = new_id[f[:half]]
    return np.concatenate([v, v[seam]]), f, seam


def test_merge_seams_closes_seams_and_soups_but_not_vertices_an_attack_snapped_together():
    m = ico(3)
    v, f, seam = _split_seam(m)
    merged, inverse = mesh_np.merge_seams(v, f)
    assert len(merged) == len(m.vertices) and np.array_equal(inverse[len(m.vertices):], seam)
    soup = m.vertices[m.faces].reshape(-1, 3)  # a triangle soup (STL): every corner its own vertex
    assert len(mesh_np.merge_seams(soup, np.arange(len(soup)).reshape(-1, 3))[0]) == len(m.vertices)
    snapped = m.vertices.copy()
    a, b = m.faces[0, :2]  # two neighbours in one quantisation cell
    snapped[b] = snapped[a]
    assert len(mesh_np.merge_seams(snapped, m.faces)[0]) == len(m.vertices)  # joined by an edge: kept apart
    c = np.setdiff1d(np.arange(len(snapped)), m.faces[np.isin(m.faces, a).any(1)].ravel())[0]  # not a neighbour of a
    lone = m.vertices.copy()
    lone[c] = lone[a]  # coincident, not neighbours, no coincident neighbour: kept apart too
    assert len(mesh_np.merge_seams(lone, m.faces)[0]) == len(m.vertices)
    assert len(mesh_np.merge_by_position(lone)[0]) == len(m.vertices) - 1


def test_extraction_rebuilds_the_embedding_proxy_and_reads_the_text(card):
    from lit_meshwm.evaluation.cases import AttackSpec, attack_arrays

    wm_k = api.load(budget="robust", proxy_threshold=1000, proxy_vertices=600, refine=20, rotation_search=False)
    m = ico(4)  # 2562 vertices through a 600-vertex proxy, with the shipped default model
    v_w, _ = wm_k.embed((m.vertices, m.faces), "ACME-0042", key="k")

    def net(vertices):
        return wm_k.pipeline.stages.prepare(vertices, np.asarray(m.faces), Stages(4, False, "test"))

    before = net(np.asarray(m.vertices))
    snapped = v_w.copy()
    snapped[m.faces[::500, 1]] = snapped[m.faces[::500, 0]]  # neighbours snapped together, as quantisation may
    for attacked in (v_w, attack_arrays(v_w, m.faces, AttackSpec("quantization", 8.0), seed=0)[0], snapped):
        after = net(attacked)
        assert np.array_equal(after.faces, before.faces) and len(after.pos) == len(before.pos) == 600
    assert np.abs(net(v_w).pos - before.pos).max() < 0.2  # the same clusters, moved by the mark
    res = wm_k.extract((v_w, m.faces), key="k")
    assert res.ok and res.message == "ACME-0042"


@pytest.mark.parametrize("proxy", [False, True], ids=["direct", "proxy"])
def test_attack_views_read_the_attacked_mesh_as_extraction_builds_it(card, proxy):
    from lit_meshwm.attacks.crop import crop_mask

    wm_v = api.load(card, budget="robust", proxy_threshold=300 if proxy else 5000, proxy_vertices=150)
    m = ico(3)  # 642 vertices
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    net = wm_v.pipeline.stages.prepare(v, f, Stages(4, False, "test"))
    views = wm_v.pipeline.stages.attack_views(net)
    assert len(views) == len(ATTACK_VIEWS) == 4
    pos = torch.as_tensor(net.pos, dtype=torch.float32)
    x = np.round((v - net.center) / net.scale, 6)  # the unit cube, where the attacks act (as in `roundtrip`)
    for (family, strength, side), view in zip(ATTACK_VIEWS, views):
        if family == "crop":
            keep = crop_mask(torch.as_tensor(x), strength, side).numpy()
            attacked, faces = x[keep], (np.cumsum(keep) - 1)[f[keep[f].all(1)]]
        else:
            from lit_meshwm.attacks.topology import simplify_with_map

            attacked, faces, _ = simplify_with_map(x, f, strength)
        read = wm_v.pipeline.stages.prepare(attacked, faces, Stages(4, False, "test"))
        base, edge_index = view(pos)
        assert torch.allclose(base, torch.as_tensor(read.pos, dtype=torch.float32), atol=1e-6)
        assert edge_index.shape[0] == 2 and int(edge_index.max()) == len(read.pos) - 1
        # a shift of the whole network mesh moves every view vertex by it, in the view's frame
        moved, _ = view(pos + torch.tensor([0.01, 0.0, 0.0]))
        shift = torch.tensor([0.01 / read.scale, 0.0, 0.0])
        assert torch.allclose(moved - base, shift.expand_as(base), atol=1e-5)
    assert api.load(card, budget="robust", attack_views=False).pipeline.stages.attack_views(net) == []


def test_uv_seam_copies_move_together(wm):
    v, f, seam = _split_seam(ico(3))
    result = wm.watermark((v, f), "HI")
    v_w, _ = result.mesh
    n = len(v) - len(seam)
    assert np.array_equal(v_w[seam], v_w[n:])  # every copy of a seam vertex got the same displacement
    assert result.report["network_vertices"] == n  # the network saw the closed surface


def test_meshes_above_the_threshold_go_through_a_proxy(card):
    wm_small = api.load(card, budget="robust", proxy_threshold=300, proxy_vertices=120)
    m = ico(3)  # 642 vertices
    result = wm_small.watermark((m.vertices, m.faces), "HI")
    v_w, _ = result.mesh
    assert result.report["mode"] == "proxy" and 100 <= result.report["network_vertices"] <= 140
    disp = np.linalg.norm(v_w - m.vertices, axis=1)
    assert np.isfinite(v_w).all() and (disp > 0).mean() > 0.99
    res = wm_small.extract((v_w, m.faces))
    assert res.report["mode"] == "proxy" and res.bits.shape == (64,)
    assert res.channel == "lattice" and res.report["network_vertices"] is None
    assert "proxy" not in res.report  # the lattice read: no proxy built
    turned = v_w @ trimesh.transformations.rotation_matrix(0.3, [1, 1, 0])[:3, :3].T
    res = wm_small.extract((turned, m.faces))
    assert res.channel == "network" and 100 <= res.report["network_vertices"] <= 140


def test_smooth_field_keeps_constant_fields_and_damps_kinks():
    m = ico(3)
    faces = np.asarray(m.faces)
    const = np.tile([0.1, -0.2, 0.3], (len(m.vertices), 1))
    assert np.allclose(mesh_np.smooth_field(const, faces, 10), const)
    rough = np.random.default_rng(0).normal(size=(len(m.vertices), 3))
    assert mesh_np.smooth_field(rough, faces, 0) is rough
    assert mesh_np.smooth_field(rough, faces, 5).std() < 0.5 * rough.std()
    assert np.array_equal(mesh_np.smooth_field(rough, faces, 10**6),
                          mesh_np.smooth_field(rough, faces, mesh_np.MAX_SMOOTH_ITERATIONS))


def test_proxy_smoothing_lowers_the_curvature_change_of_the_full_mesh(card):
    from lit_meshwm.evaluation.roundtrip import mesh_distortion

    m = ico(4)  # 2562 vertices through a 160-vertex proxy
    lcur = {}
    for k in (0.0, 3.0):
        wm_k = api.load(card, budget="robust", proxy_threshold=300, proxy_vertices=160, proxy_smoothing=k,
                        curvature_repair=0, refine=0, lattice=False)  # the field's kinks alone
        v_w, _ = wm_k.embed((m.vertices, m.faces), "HI")
        lcur[k] = mesh_distortion(m.vertices, v_w, m.faces)["l_cur"]
    assert lcur[3.0] < 0.5 * lcur[0.0]
    with pytest.raises(MeshWMError, match="proxy_smoothing"):
        api.load(card, budget="robust", proxy_smoothing=-1)


def test_curvature_repair_removes_the_dents_of_the_carried_displacement():
    from lit_meshwm.evaluation.roundtrip import mesh_distortion

    m = ico(4)  # 2562 vertices through a 600-vertex proxy, with the shipped default model
    settings = {"raw": {"curvature_repair": 0, "proxy_smoothing": 0}, "smoothed": {"curvature_repair": 0},
                "repaired": {}}  # the default repairs (and smoothing does not run then)
    l_cur, rms, bits = {}, {}, {}
    for name, kwargs in settings.items():
        wm_k = api.load(budget="robust", proxy_threshold=1000, proxy_vertices=600, refine=20, rotation_search=False,
                        **kwargs)
        assert wm_k.settings.proxy.curvature_repair == (50 if name == "repaired" else 0)
        runs = []
        for text in ("HI", "ACME-0042"):
            v_w, _ = wm_k.embed((m.vertices, m.faces), text, key="k")
            read = wm_k.extract_logits(v_w, m.faces) > 0
            runs.append((mesh_distortion(m.vertices, v_w, m.faces),
                         np.mean(read == wm_k.encode_message(text, key="k"))))
        l_cur[name] = np.mean([d["l_cur"] for d, _ in runs])
        rms[name] = np.mean([d["rms"] for d, _ in runs])
        bits[name] = np.mean([b for _, b in runs])
    assert l_cur["repaired"] < 0.1 * l_cur["raw"] and l_cur["repaired"] < l_cur["smoothed"]
    assert rms["repaired"] <= rms["raw"] * (1 + 1e-9)  # never above the carried field's budget
    assert bits["repaired"] >= bits["smoothed"] - 0.05 and bits["repaired"] > 0.6  # reads like the smoothed mark
    for bad in (-1, 2.5, True):
        with pytest.raises(MeshWMError, match="curvature_repair"):
            api.load(budget="robust", curvature_repair=bad)


def test_repair_curvature_keeps_a_smooth_field_and_its_budget():
    import torch

    from lit_meshwm.geometry import edges_from_faces
    from lit_meshwm.losses.curvature import curvature_consistency
    from lit_meshwm.watermark.refine import repair_curvature

    m = ico(3)
    pos = torch.as_tensor(np.asarray(m.vertices))
    face = torch.as_tensor(np.asarray(m.faces).T.copy())
    ei = edges_from_faces(face, len(pos))
    shift = torch.tensor([[0.01, -0.02, 0.03]], dtype=pos.dtype).expand_as(pos)  # a translation: no l_cur
    assert torch.allclose(repair_curvature(pos, face, ei, shift), shift, atol=1e-6)
    rough = 0.01 * torch.randn(pos.shape, generator=torch.Generator().manual_seed(0), dtype=pos.dtype)
    fixed = repair_curvature(pos, face, ei, rough)
    assert curvature_consistency(pos, pos + fixed, face, ei) < 0.5 * curvature_consistency(pos, pos + rough, face, ei)
    assert fixed.pow(2).sum(1).mean() <= rough.pow(2).sum(1).mean() * (1 + 1e-9)
    assert torch.equal(repair_curvature(pos, face, ei, rough, steps=0), rough)
    # with an offset (another channel's mark) the repair offsets the mark's curvature change too
    mark = 0.02 * torch.randn(pos.shape, generator=torch.Generator().manual_seed(1), dtype=pos.dtype)
    both = repair_curvature(pos, face, ei, rough, offset=mark)
    assert curvature_consistency(pos, pos + mark + both, face, ei) < \
        0.5 * curvature_consistency(pos, pos + mark + fixed, face, ei)


def test_very_large_meshes_share_the_transfer_look_ups_per_grid_cluster(card, monkeypatch):
    from lit_meshwm.watermark import robust

    calls = []
    cluster = mesh_np.cluster_vertices
    monkeypatch.setattr(robust, "cluster_vertices", lambda *a, **k: calls.append(len(a[0])) or cluster(*a, **k))
    wm_small = api.load(card, budget="robust", proxy_threshold=300, proxy_vertices=100, lattice=False,
                        cluster_threshold=1000)  # the network reads
    m = ico(4)  # 2562 vertices
    result = wm_small.watermark((m.vertices, m.faces), "HI")
    v_w, _ = result.mesh
    assert calls == [2562] and result.report["mode"] == "proxy"
    assert np.isfinite(v_w).all() and np.linalg.norm(v_w - m.vertices, axis=1).max() < 0.2
    soup = v_w[m.faces].reshape(-1, 3)  # a triangle soup of 7680 vertices: merged, so the same proxy
    res = wm_small.extract((soup, np.arange(len(soup)).reshape(-1, 3)))
    assert calls == [2562] and res.report["network_vertices"] == 100  # extraction needs no look-ups


def test_transferred_displacement_is_exact_at_proxy_vertices_and_bounded_between():
    rng = np.random.default_rng(0)
    proxy = rng.random((50, 3))
    disp = rng.normal(size=(50, 3))
    assert np.allclose(mesh_np.transfer_displacement(proxy, proxy, disp), disp, atol=1e-5)
    points = rng.random((500, 3))
    out = mesh_np.transfer_displacement(points, proxy, disp)
    assert np.all(out.min(0) >= disp.min(0) - 1e-6) and np.all(out.max(0) <= disp.max(0) + 1e-6)
    # neighbour sets looked up per anchor: with every point its own anchor, the same field
    out2 = mesh_np.transfer_displacement(points, proxy, disp, anchors=points, anchor_of=np.arange(500))
    assert np.allclose(out, out2, atol=1e-5)


def test_unreferenced_vertices_do_not_move(wm):
    m = ico()
    v = np.concatenate([m.vertices, [[5.0, 5.0, 5.0]]])
    v_w, _ = wm.embed((v, m.faces), "HI")
    assert np.array_equal(v_w[-1], v[-1])


# ---- files ----------------------------------------------------------------------------------


def _textured_obj_text(m, uv):
    from trimesh.exchange.obj import export_obj

    textured = m.copy()
    textured.visual = trimesh.visual.TextureVisuals(uv=uv)
    text = export_obj(textured, include_normals=True, include_texture=False)
    lines = text.splitlines()
    vt = [f"vt {a:.6f} {b:.6f}" for a, b in uv]
    faces = [f"f {a + 1}/{a + 1}/{a + 1} {b + 1}/{b + 1}/{b + 1} {c + 1}/{c + 1}/{c + 1}" for a, b, c in m.faces]
    body = [ln for ln in lines if ln.startswith(("v ", "vn "))]
    return "\n".join(["# made by a test", "mtllib shapes.mtl", "o ball", *body, *vt, "g shell", "usemtl skin",
                      "s 1", *faces]) + "\n"


def test_obj_rewrite_changes_only_v_and_vn_lines(wm, tmp_path):
    m = ico()
    src = tmp_path / "ball.obj"
    src.write_text(_textured_obj_text(m, np.random.default_rng(0).random((len(m.vertices), 2))))
    out = wm.embed(src, "HI", out=tmp_path / "ball_w.obj")
    a, b = src.read_text().splitlines(), out.read_text().splitlines()
    assert len(a) == len(b)
    changed = {x.split()[0] for x, y in zip(a, b) if x != y}
    assert changed == {"v", "vn"}
    back = trimesh.load(out, process=False)
    assert np.array_equal(back.faces, m.faces) and len(back.vertices) == len(m.vertices)
    normals = np.array([[float(t) for t in ln.split()[1:]] for ln in b if ln.startswith("vn ")])
    assert np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
    assert np.all((normals * trimesh.Trimesh(back.vertices, back.faces).vertex_normals).sum(1) > 0.9)


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_ply_keeps_colours_extra_properties_and_encoding(wm, tmp_path, encoding):
    m = ico()
    n = len(m.vertices)
    header = (f"ply\nformat {encoding}{'_little_endian' if encoding == 'binary' else ''} 1.0\n"
              f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float quality\n"
              f"element face {len(m.faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    rng = np.random.default_rng(0)
    colours = rng.integers(0, 255, (n, 3))
    quality = rng.random(n).astype(np.float32)
    if encoding == "ascii":
        rows = [f"{x} {y} {z} {r} {g} {b} {q}" for (x, y, z), (r, g, b), q in zip(m.vertices, colours, quality)]
        faces = [f"3 {a} {b} {c}" for a, b, c in m.faces]
        data = header.encode() + ("\n".join(rows + faces) + "\n").encode()
    else:
        vt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1"),
                       ("quality", "<f4")])
        block = np.zeros(n, vt)
        for i, k in enumerate("xyz"):
            block[k] = m.vertices[:, i]
        block["red"], block["green"], block["blue"], block["quality"] = *colours.T, quality
        ft = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
        fblock = np.zeros(len(m.faces), ft)
        fblock["n"], fblock["i"] = 3, m.faces
        data = header.encode() + block.tobytes() + fblock.tobytes()
    src = tmp_path / "in.ply"
    src.write_bytes(data)
    out = wm.embed(src, "HI", out=tmp_path / "out.ply")
    raw = out.read_bytes()
    assert raw.startswith(header.encode())
    back = trimesh.load(out, process=False)
    assert np.array_equal(back.faces, m.faces)
    assert np.array_equal(back.visual.vertex_colors[:, :3], colours)
    assert 0 < np.abs(back.vertices - m.vertices).max() < 0.1
    if encoding == "binary":
        assert len(raw) == len(data)
        assert np.array_equal(np.frombuffer(raw, vt, n, len(header))["quality"], quality)
    else:
        assert [ln.split()[3:] for ln in raw.decode().splitlines()[13:13 + n]] == \
               [ln.split()[3:] for ln in data.decode().splitlines()[13:13 + n]]


def test_off_keeps_vertex_colour_columns(wm, tmp_path):
    m = ico()
    rows = [f"{x} {y} {z} 0.5 0.25 1.0 1.0" for x, y, z in m.vertices]
    src = tmp_path / "in.off"
    src.write_text("COFF\n# comment\n" + f"{len(m.vertices)} {len(m.faces)} 0\n" + "\n".join(rows) + "\n" +
                   "\n".join(f"3 {a} {b} {c}" for a, b, c in m.faces) + "\n")
    out = wm.embed(src, "HI", out=tmp_path / "out.off")
    lines = out.read_text().splitlines()
    assert lines[:3] == ["COFF", "# comment", f"{len(m.vertices)} {len(m.faces)} 0"]
    assert all(ln.split()[3:] == ["0.5", "0.25", "1.0", "1.0"] for ln in lines[3:3 + len(m.vertices)])
    assert lines[3 + len(m.vertices):] == src.read_text().splitlines()[3 + len(m.vertices):]


@pytest.mark.parametrize("file_type", ["stl", "stl_ascii"])
def test_stl_keeps_its_encoding_and_triangle_order(wm, tmp_path, file_type):
    m = ico()
    src = tmp_path / "in.stl"
    m.export(src, file_type=file_type)
    out = wm.embed(src, "HI", out=tmp_path / "out.stl")
    assert out.read_bytes()[:5].lower().startswith(b"solid") == (file_type == "stl_ascii")
    a, b = trimesh.load(src, process=False), trimesh.load(out, process=False)
    assert a.vertices.shape == b.vertices.shape and 0 < np.abs(a.vertices - b.vertices).max() < 0.1
    # every triangle soup corner of the same vertex moved the same way (merged for the network)
    merged, inverse = mesh_np.merge_by_position(a.vertices)
    moved = b.vertices - a.vertices
    assert np.allclose(moved, (np.zeros_like(merged) + moved[np.unique(inverse, return_index=True)[1]])[inverse],
                       atol=1e-6)


def test_glb_keeps_uvs_and_scene_transforms(wm, tmp_path):
    m = ico()
    uv = np.random.default_rng(0).random((len(m.vertices), 2))
    m.visual = trimesh.visual.TextureVisuals(uv=uv)
    scene = trimesh.Scene()
    scene.add_geometry(m, geom_name="ball", transform=trimesh.transformations.translation_matrix([10, 0, 0]))
    src = tmp_path / "in.glb"
    scene.export(src)
    out = wm.embed(src, "HI", out=tmp_path / "out.glb")
    back = trimesh.load(out, process=False, force="scene")
    geom = back.geometry["ball"]
    assert np.array_equal(geom.faces, m.faces) and np.allclose(geom.visual.uv, uv, atol=1e-6)
    assert 0 < np.abs(geom.vertices - m.vertices).max() < 0.1  # local coordinates, not world
    assert np.allclose(back.graph["ball"][0], scene.graph["ball"][0])


def test_other_suffix_converts(wm, tmp_path):
    src = tmp_path / "in.obj"
    ico().export(src)
    out = wm.embed(src, "HI", out=tmp_path / "out.ply")
    assert trimesh.load(out, process=False).vertices.shape == (162, 3)
    with pytest.raises(MeshFileError, match="unsupported output format"):
        wm.embed(src, "HI", out=tmp_path / "out.xyz")


@pytest.mark.real_data
@pytest.mark.skipif(not (MESHES / "spot.obj").is_file(), reason="../shared/meshes is absent")
def test_spot_round_trip_keeps_faces_uvs_and_vertex_order(wm, tmp_path):
    src = MESHES / "spot.obj"
    result = wm.watermark(src, "ACME-0042", key="k", out=tmp_path / "spot_w.obj")
    out = result.mesh
    a_lines, b_lines = src.read_bytes().splitlines(), out.read_bytes().splitlines()
    assert len(a_lines) == len(b_lines)
    assert [x for x in a_lines if not x.startswith(b"v ")] == [y for y in b_lines if not y.startswith(b"v ")]
    a, b = trimesh.load(src, process=False), trimesh.load(out, process=False)
    assert len(a.vertices) == len(b.vertices) == 3225  # UV seams split 2930 positions
    assert np.array_equal(a.faces, b.faces) and np.array_equal(a.visual.uv, b.visual.uv)
    disp = b.vertices - a.vertices
    assert 0 < np.abs(disp).max() < 0.05 * np.ptp(a.vertices, axis=0).max()
    _, inverse = mesh_np.merge_by_position(a.vertices)
    first = np.unique(inverse, return_index=True)[1]
    assert np.allclose(disp, disp[first][inverse], atol=1e-8)  # seams stay closed
    assert result.report["network_vertices"] == 2930
    res = wm.extract(out, key="k")
    assert res.bits.shape == (64,)


@pytest.mark.real_data
@pytest.mark.skipif(not (MESHES / "armadillo_remeshed.obj").is_file(), reason="../shared/meshes is absent")
def test_a_real_mesh_above_the_threshold_uses_the_proxy(wm, tmp_path):
    result = wm.watermark(MESHES / "armadillo_remeshed.obj", "HI", out=tmp_path / "arma.obj")
    out = result.mesh
    assert result.report["mode"] == "proxy" and result.report["network_vertices"] <= 1.05 * ProxySettings().vertices
    assert trimesh.load(out, process=False).vertices.shape == (14587, 3)


def test_importing_the_api_does_not_import_lightning():
    code = "import sys, lit_meshwm.watermark.watermarker, lit_meshwm.cards.hub; print('lightning' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"
