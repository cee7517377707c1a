"""User-facing errors: the CLI turns these into one line on stderr and exit code 2."""
from __future__ import annotations


class MeshWMError(ValueError):
    """Base class of errors caused by bad input (files, messages, models, configs)."""


class DataError(MeshWMError):
    """A dataset that cannot be used (wrong layout, shapes or topology)."""


class MeshInputError(MeshWMError):
    """A mesh object (arrays, Trimesh, Data) that cannot be watermarked; one line naming the problem."""
