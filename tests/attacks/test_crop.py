import math

import numpy as np
import torch

from lit_meshwm.attacks import Cropping
from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic


def test_crop_keeps_the_requested_ratio_per_mesh(two_mesh_batch):
    out = Cropping()(two_mesh_batch, strength=0.5, generator=torch.Generator().manual_seed(0))
    counts = torch.bincount(out.batch, minlength=2)
    assert counts.tolist() == [math.ceil(0.5 * 42), math.ceil(0.5 * 60)]
    assert out.ptr.tolist() == [0, counts[0].item(), counts.sum().item()]
    assert out.num_graphs == 2


def test_crop_reindexes_faces_and_edges_consistently(icosphere):
    out = Cropping()(icosphere, strength=0.6, generator=torch.Generator().manual_seed(3))
    n = out.pos.size(0)
    assert out.face.max() < n and out.edge_index.max() < n
    # every kept face is an original face, found through the kept positions
    orig = {tuple(sorted(map(tuple, icosphere.pos[f].tolist()))) for f in icosphere.face.t()}
    for f in out.face.t():
        assert tuple(sorted(map(tuple, out.pos[f].tolist()))) in orig
    key = out.edge_index[0] * n + out.edge_index[1]
    assert (key[1:] > key[:-1]).all()  # still sorted (CSR fast path)


def test_crop_is_a_plane_cut():
    verts, faces = synthetic.icosphere(2)
    icosphere = mesh_to_data(synthetic.smooth_deformations(verts, 1, seed=4)[0], faces)  # no ties in norms
    out = Cropping()(icosphere, strength=0.5, generator=torch.Generator().manual_seed(0))
    kept = {tuple(p) for p in out.pos.tolist()}
    mask = torch.tensor([tuple(p) in kept for p in icosphere.pos.tolist()])
    # oracle: the documented construction, written out with numpy
    p = icosphere.pos.numpy()
    p = (p - (p.min(0) + p.max(0)) / 2) / (p.max(0) - p.min(0)).max()
    neg = [i for i in range(len(p)) if (p[i] < 0).all()]
    pos = [i for i in range(len(p)) if (p[i] > 0).all()]
    a = p[max(neg, key=lambda i: np.linalg.norm(p[i]))]
    b = p[max(pos, key=lambda i: np.linalg.norm(p[i]))]
    t = (p - a) @ (b - a)
    k = int(mask.sum())
    assert k == 81
    lowest, highest = set(np.argsort(t)[:k]), set(np.argsort(-t)[:k])
    assert set(np.flatnonzero(mask.numpy())) in (lowest, highest)


def test_cropped_batch_still_splits_into_its_meshes(two_mesh_batch):
    out = Cropping()(two_mesh_batch, strength=0.7, generator=torch.Generator().manual_seed(1))
    parts = out.to_data_list()
    assert [p.pos.size(0) for p in parts] == torch.bincount(out.batch).tolist()
    for p in parts:
        assert p.face.numel() == 0 or int(p.face.max()) < p.pos.size(0)
        assert int(p.edge_index.max()) < p.pos.size(0)
