"""`meshwm_hand_64_fold`: trained with the fold term, its one pass folds fewer faces than the card it started from.

The paper's curvature does not see a vertex slide across a triangle; `meshwm_hand_64_null`, trained through the
curvature-null projection, learned to fold faces over, and `meshwm_hand_64_fold` is that card fine-tuned with
`WatermarkLoss(w_fold=4)`. Both cards at their own settings (network alone, one pass, 8 projection steps).
"""
import os
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh

from lit_meshwm.data.procedural.shapes import make_mesh
from lit_meshwm.evaluation.evaluate import load_mesh_files
from lit_meshwm.evaluation.methods import build_method
from lit_meshwm.metrics import bit_accuracy
from lit_meshwm.watermark import measure_distortion

ROOT = Path(__file__).resolve().parents[1]
MESHES = Path(os.environ.get("MESHWM_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))
CARDS = ("meshwm_hand_64_null", "meshwm_hand_64_fold")


@pytest.fixture(scope="module")
def methods():
    return {name: build_method("model", name) for name in CARDS}


def _one_pass(method, mesh) -> tuple[int, float]:
    """(faces turned past 90 degrees, bit accuracy with no attack) of one random message."""
    msg = torch.randint(0, 2, (1, method.num_bits), generator=torch.Generator().manual_seed(0)).float()
    marked = method.embed(mesh, msg)
    folded = measure_distortion(mesh.pos.double().numpy(), marked.double().numpy(), mesh.face.t().numpy())["flipped"]
    return folded, float(bit_accuracy(method.extract(mesh.clone().update({"pos": marked})), msg))


def test_fold_card_folds_fewer_procedural_hand_faces(methods, tmp_path):
    for seed in (0, 3):  # procedural hands: the stand-in's 778-vertex connectivity and a remeshed one
        v, f = make_mesh("hand", np.random.default_rng(seed), 500, 1500)
        trimesh.Trimesh(v, f, process=False).export(tmp_path / f"hand{seed}.obj")
    meshes, _ = load_mesh_files(str(tmp_path))  # in the unit cube, as `evaluate --meshes` reads them
    folds = {name: [] for name in CARDS}
    for mesh in meshes:
        for name, method in methods.items():
            folded, acc = _one_pass(method, mesh)
            folds[name].append(folded)
            assert acc >= 0.75, (name, acc)  # 64 bits: chance is 0.5 +- 0.06
    assert sum(folds["meshwm_hand_64_fold"]) <= 0.7 * sum(folds["meshwm_hand_64_null"]), folds


@pytest.mark.skipif(not (MESHES / "smpl_hand_lowres.obj").is_file(), reason="../shared/meshes is absent")
def test_fold_card_on_the_real_hand(methods):
    (mesh,), _ = load_mesh_files(str(MESHES / "smpl_hand_lowres.obj"))
    faces = mesh.face.size(1)
    null, _ = _one_pass(methods["meshwm_hand_64_null"], mesh)
    fold, acc = _one_pass(methods["meshwm_hand_64_fold"], mesh)
    assert null > 0.03 * faces and fold < 0.02 * faces, (null, fold, faces)
    assert acc >= 0.9
