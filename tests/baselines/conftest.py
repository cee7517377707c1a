"""Session fixtures: the procedural meshes of ``_meshes.py``."""

from __future__ import annotations

import pytest

from ._meshes import (
    Mesh,
    make_banana,
    make_blob,
    make_bumpy_sphere,
    make_mirror_symmetric_blob,
    make_torus,
)


@pytest.fixture(scope="session")
def blob() -> Mesh:
    return make_blob(500)


@pytest.fixture(scope="session")
def banana() -> Mesh:
    return make_banana(800)


@pytest.fixture(scope="session")
def bumpy_sphere() -> Mesh:
    return make_bumpy_sphere(3)


@pytest.fixture(scope="session")
def bumpy_sphere_fine() -> Mesh:
    return make_bumpy_sphere(4)


@pytest.fixture(scope="session")
def torus() -> Mesh:
    return make_torus()


@pytest.fixture(scope="session")
def mirror_blob() -> Mesh:
    return make_mirror_symmetric_blob()
