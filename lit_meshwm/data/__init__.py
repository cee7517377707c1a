"""Data: mesh I/O, datasets, DataModules (imported lazily: they need Lightning) and procedural meshes."""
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
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'lit_meshwm.data' has no attribute {name!r}")


__all__ = ["MeshFileError", "data_to_arrays", "load_trimesh", "mesh_to_data", "read_mesh", *_LAZY]
