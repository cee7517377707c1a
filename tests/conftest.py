"""Tiny procedural meshes (no downloads) and CPU-forcing helpers shared by the suite."""
from __future__ import annotations

import os

import numpy as np
import pytest
import torch
from torch_geometric.data import Batch

from lit_meshwm.data import mesh_to_data
from lit_meshwm.data.procedural import synthetic

os.environ.setdefault("WANDB_MODE", "offline")
torch.set_num_threads(1)


@pytest.fixture
def tetrahedron():
    verts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    faces = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    return mesh_to_data(verts, faces, normalize=False)


@pytest.fixture
def icosphere():
    return mesh_to_data(*synthetic.icosphere(2))  # 162 vertices


@pytest.fixture
def torus():
    return mesh_to_data(*synthetic.torus(16, 8))  # 128 vertices, genus 1


@pytest.fixture
def grid():
    return mesh_to_data(*synthetic.grid_patch(6))  # open patch, 36 vertices


@pytest.fixture
def two_mesh_batch():
    a = mesh_to_data(*synthetic.icosphere(1))  # 42 vertices
    b = mesh_to_data(*synthetic.torus(10, 6))  # 60 vertices
    return Batch.from_data_list([a, b])


@pytest.fixture(autouse=True)
def _plain_argv(monkeypatch):
    """LightningCLI warns when both ``args`` and pytest's own ``sys.argv`` are present."""
    monkeypatch.setattr("sys.argv", ["lit_meshwm"])
