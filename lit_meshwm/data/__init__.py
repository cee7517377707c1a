"""Data: mesh I/O, real-data readers, datasets, DataModules and procedural meshes.

Importing this package loads :mod:`lit_meshwm.io` only (mesh files, re-exported here for the
datasets' users); the DataModules and datasets below are exported lazily (they need torch and Lightning).

- :mod:`~lit_meshwm.data.readers`: real Hand / Asiadragon data in the layouts it is published in.
- :mod:`~lit_meshwm.data.tet`: tet meshes: Vega ``.veg`` files, tet faces and edges, orientation, boundary.
- :mod:`~lit_meshwm.data.fem`: finite-element frames of the real asianDragon tet mesh (``assets/asiandragon/``).
- :mod:`~lit_meshwm.data.remesh`: independent remeshing to a fixed vertex count (the remeshed variants).
- :mod:`~lit_meshwm.data.datasets`: template, list and packed mesh datasets; the processed-dataset cache.
- :mod:`~lit_meshwm.data.datamodules`: the Lightning DataModules: Hand, Asiadragon, remeshed, synthetic.
- :mod:`~lit_meshwm.data.general`: the DataModule of the general procedural corpus.
- :mod:`~lit_meshwm.data.procedural`: seeded generators standing in for data not shipped (labelled stand-ins).
"""
from importlib import import_module

from lit_meshwm.io import MeshFileError, data_to_arrays, load_trimesh, mesh_to_data, read_mesh

_LAZY = {
    "MeshDataModule": "lit_meshwm.data.datamodules",
    "HandDataModule": "lit_meshwm.data.datamodules",
    "SyntheticMeshDataModule": "lit_meshwm.data.datamodules",
    "AsiadragonDataModule": "lit_meshwm.data.datamodules",
    "RemeshedDataModule": "lit_meshwm.data.datamodules",
    "GeneralMeshDataModule": "lit_meshwm.data.general",
    "TemplateMeshDataset": "lit_meshwm.data.datasets",
    "MeshListDataset": "lit_meshwm.data.datasets",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'lit_meshwm.data' has no attribute {name!r}")


__all__ = ["MeshFileError", "data_to_arrays", "load_trimesh", "mesh_to_data", "read_mesh", *_LAZY]
