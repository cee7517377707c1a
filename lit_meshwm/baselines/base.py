"""The interface shared by the classical (non-learned) mesh watermarkers, plus small numpy helpers.

A classical watermarker takes numpy vertices ``(N, 3)`` and faces ``(F, 3)`` and a bit string
``(L,)`` and returns moved vertices with the same order and topology; extraction is blind (it sees
only the watermarked mesh). Everything here is numpy/scipy; the lead wraps these classes behind the
learned model's ``embed``/``extract`` interface. The checks live in ``tests/baselines/``.
"""

from __future__ import annotations

import abc
import logging

import numpy as np
import scipy.sparse as sp

logger = logging.getLogger(__name__)

__all__ = ["BaselineInputError", "ClassicalWatermarker"]


class BaselineInputError(ValueError):
    """Raised when a classical watermarker gets a mesh or message it cannot work with."""


class ClassicalWatermarker(abc.ABC):
    """Base class of the classical blind mesh watermarkers (Bin, L-M, Laplacian).

    Subclasses implement :meth:`_embed` and :meth:`_extract` on validated float64 inputs; the public
    :meth:`embed` / :meth:`extract` / :meth:`extract_bits` check shapes and values first.

    Args:
        num_bits: message length ``L`` (default: ``64``).

    Shapes:
        - verts: ``(N, 3)`` float, faces: ``(F, 3)`` int in ``[0, N)``, bits: ``(L,)`` in {0, 1}
        - embed output: ``(N, 3)`` in the input's float dtype (float64 for non-float input)
        - extract output: ``(L,)`` float64 scores, ``> 0`` means bit 1
    """

    name: str = "classical"

    def __init__(self, num_bits: int = 64) -> None:
        if int(num_bits) != num_bits or num_bits < 1:
            raise BaselineInputError(f"num_bits: expected a positive integer, got {num_bits!r}")
        self.num_bits = int(num_bits)

    def embed(self, verts: np.ndarray, faces: np.ndarray, bits: np.ndarray) -> np.ndarray:
        """Hide ``bits`` in the vertex positions.

        Args:
            verts: ``(N, 3)`` vertex positions.
            faces: ``(F, 3)`` triangle vertex indices.
            bits: ``(L,)`` message bits in {0, 1} (bool, int or float).

        Returns:
            ``(N, 3)`` watermarked vertices, same order and topology as ``verts``.
        """
        v, f = _check_mesh(verts, faces)
        b = self._check_bits(bits)
        v_w = self._embed(v, f, b)  # (N, 3) float64
        return v_w.astype(_out_dtype(verts), copy=False)

    def extract(self, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """Read the message scores from a (possibly attacked) mesh, without the original.

        Args:
            verts: ``(N, 3)`` vertex positions.
            faces: ``(F, 3)`` triangle vertex indices.

        Returns:
            ``(L,)`` float64 scores; ``> 0`` means bit 1, ``0`` means no information.
        """
        v, f = _check_mesh(verts, faces)
        return self._extract(v, f).astype(np.float64, copy=False)

    def extract_bits(self, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """Hard decisions of :meth:`extract`: ``(L,)`` uint8, 1 where the score is ``> 0``."""
        return (self.extract(verts, faces) > 0).astype(np.uint8)

    @abc.abstractmethod
    def _embed(self, verts: np.ndarray, faces: np.ndarray, bits: np.ndarray) -> np.ndarray:
        """Embed on validated inputs: float64 ``(N, 3)``, int64 ``(F, 3)``, uint8 ``(L,)``."""

    @abc.abstractmethod
    def _extract(self, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
        """Extract ``(L,)`` scores from validated inputs."""

    def _check_bits(self, bits: np.ndarray) -> np.ndarray:
        b = np.asarray(bits)
        if b.ndim != 1 or b.shape[0] != self.num_bits:
            raise BaselineInputError(
                f"bits: expected shape ({self.num_bits},) for num_bits={self.num_bits}, "
                f"got {b.shape}"
            )
        if not np.all((b == 0) | (b == 1)):
            raise BaselineInputError("bits: values must be 0 or 1")
        return b.astype(np.uint8)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._repr_args().items())
        return f"{type(self).__name__}({args})"

    def _repr_args(self) -> dict[str, object]:
        return {"num_bits": self.num_bits}


def _out_dtype(verts: np.ndarray) -> np.dtype:
    dtype = np.asarray(verts).dtype
    return dtype if np.issubdtype(dtype, np.floating) else np.dtype(np.float64)


def _check_mesh(verts: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate and convert a mesh: float64 ``(N, 3)`` finite vertices, int64 ``(F, 3)`` faces."""
    v = np.asarray(verts)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise BaselineInputError(f"verts: expected shape (N, 3) with N > 0, got {v.shape}")
    if not np.issubdtype(v.dtype, np.number) or not np.all(np.isfinite(v)):
        raise BaselineInputError("verts: values must be finite numbers")
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0:
        raise BaselineInputError(f"faces: expected shape (F, 3) with F > 0, got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        if not np.issubdtype(f.dtype, np.floating) or not np.all(f == np.round(f)):
            raise BaselineInputError(f"faces: expected integer indices, got dtype {f.dtype}")
    f = f.astype(np.int64)
    if f.min() < 0 or f.max() >= v.shape[0]:
        raise BaselineInputError(
            f"faces: indices must lie in [0, {v.shape[0]}), got [{f.min()}, {f.max()}]"
        )
    return v.astype(np.float64), f


def _adjacency(faces: np.ndarray, num_verts: int) -> sp.csr_matrix:
    """Symmetric 0/1 vertex adjacency ``(N, N)`` of the mesh edges (no self loops)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])  # (3F, 2)
    e = e[e[:, 0] != e[:, 1]]
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    adj = sp.csr_matrix((np.ones(rows.shape[0]), (rows, cols)), shape=(num_verts, num_verts))
    adj.data[:] = 1.0  # duplicates were summed
    return adj
