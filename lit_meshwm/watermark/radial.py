"""Another carrier of the same code word: QIM of a few vertices' distances from the centroid, read at any pose.

The coordinate lattice (:mod:`lit_meshwm.watermark.lattice`) is written in the file's own axes and
units, so that a crop or a simplification, which leave most vertices where they were, still reads it.
For the same reason any rotation, scaling or translation takes it away, and a turned copy is read by the
pose-invariant spectral channel alone, whose eigensolve is most of a read (over a second at 100k
vertices). Yet a copy that was only moved, turned or rescaled (an asset placed in a scene, converted
to other units, re-exported) still has every vertex where the mark put it, relative to the others.
This channel reads such a copy in linear time:

- **carriers**: one vertex in ``every`` carries this channel instead of the lattice, chosen by a keyed
  hash of its connectivity name (:func:`lit_meshwm.geometry.coarsen.vertex_names`, Weisfeiler-Lehman
  colours: the same for any pose and vertex order); written when there are at least ``min_carriers``
  of them (about 4k vertices) and at most ``max_share`` of the vertices;
- **frame**: the centroid ``c`` of the merged vertices and their RMS distance ``R`` from it, both
  similarity-covariant; the step is ``s = R 2^-j``, ``j`` the smallest integer with ``s`` below both
  ``R / radius_steps`` and the 10th-percentile edge length over ``edge_steps`` (about the lattice's step,
  so the carriers cost no more than they would on the lattice);
- **bits**: a carrier's distance ``t = |x - c| / s`` goes to the nearest point of ``j + b / 2`` in its
  cell (``[cell m + 1/4, cell (m + 1) + 1/4)``), along its own direction from ``c``; the cell, the name
  and a salt from the key pick the bit and a sign, as on the lattice. The frame is computed again from
  the marked vertices and the carriers placed again (``FRAME_ROUNDS``), so that the reader's frame is
  the writer's;
- **reading** (blind): the votes ``sign cos(2 pi t)`` of the carriers with the same cell and name are
  one vote (a mirror-symmetric mesh has pairs of equal names at equal distances, whose votes would
  agree on any mesh); the logits and the key-free presence statistic ``z`` are the lattice's, over
  those votes, at the exponents around the reader's estimate of ``j``.

It is fragile to anything that moves vertices relative to each other (noise, smoothing, quantisation,
a crop, which moves the centroid): those are read by the other channels. numpy only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

from lit_meshwm.geometry.coarsen import splitmix64_finalize as _mix
from lit_meshwm.geometry.coarsen import vertex_names
from lit_meshwm.watermark.lattice import coherent_votes, short_edge
from lit_meshwm.watermark.messages import Key, key_seed

if TYPE_CHECKING:
    from lit_meshwm.watermark.prepare import PreparedMesh

__all__ = ["RadialChannel", "RadialRead"]

FRAME_ROUNDS = 2  # placements of the carriers, each in the frame the round before left (measured: the reader
# then finds the carriers within 8e-4 of a half step of the lattice, 4e-3 after one round)


@dataclass(frozen=True)
class RadialRead:
    """What :meth:`RadialChannel.read` found: ``logits (L,)``, coherence ``z`` and the step exponent ``j``."""

    logits: np.ndarray
    coherence: float
    exponent: int


def _frame(x: np.ndarray) -> tuple[np.ndarray, float]:
    """Centroid ``(3,)`` and RMS distance from it of the vertices ``x (N, 3)``."""
    c = x.mean(0)
    return c, float(np.sqrt(((x - c) ** 2).sum(1).mean()))


@dataclass(frozen=True)
class RadialChannel:
    """QIM of ``num_bits`` bits on the distances of one vertex in ``every`` from the centroid (see the
    module docstring).

    Args:
        num_bits: ``L``, the channel bits.
        radius_steps: The step is at most the RMS distance from the centroid over this.
        edge_steps: ... and at most the 10th-percentile edge length over this.
        cell: Length of a cell in steps (at least 2: both bits' points in it).
        every: One vertex (by its connectivity name) in this many carries the channel.
        min_carriers: Fewest carriers the channel is written on (a few votes a bit at least).
        max_share: Largest fraction of the vertices the carriers may be (a regular grid's vertices share
            one name: all of them or none would carry it).
        search: Exponents tried on either side of the reader's estimate.
        min_coherence: ``z`` needed to read the channel.
        min_each: Fewest bits of each sign a read must have.
        min_order: Smallest ``|mean exp(4 pi i t)|`` of the carriers (1: all on the half-step lattice).
        name_rounds: Weisfeiler-Lehman rounds of the names (measured: after 3 rounds a key's carriers were
            6-41 % of the real remeshed armadillo, after 8 rounds 12-13 %).
    """

    num_bits: int = 64
    radius_steps: float = 1024.0
    edge_steps: float = 64.0
    cell: int = 2
    every: int = 8
    min_carriers: int = 512
    max_share: float = 0.25
    search: int = 2
    min_coherence: float = 7.0
    min_each: int = 12
    min_order: float = 0.5
    name_rounds: int = 8

    def __post_init__(self):
        if int(self.cell) < 2 or int(self.every) < 1 or not min(float(self.radius_steps), float(self.edge_steps)) > 0:
            raise ValueError(f"RadialChannel: need cell >= 2, every >= 1 and positive step divisors, got {self}")

    def carriers(self, faces: np.ndarray, num_vertices: int, salt: int) -> tuple[np.ndarray, np.ndarray]:
        """``(indices (C,) of the carrying vertices, their names (C,) as uint64)`` of a mesh's connectivity."""
        names = vertex_names(faces, num_vertices, rounds=int(self.name_rounds)).view(np.uint64)
        with np.errstate(over="ignore"):
            chosen = _mix(names ^ np.uint64(salt)) % np.uint64(self.every) == 0
        index = np.flatnonzero(chosen)
        return index, names[index]

    def exponent(self, radius: float, x: np.ndarray, faces: np.ndarray) -> Optional[int]:
        """``j``, the step ``s = radius 2^-j``, for the mesh ``x (N, 3)``, ``faces (F, 3)``."""
        edge = short_edge(x, faces)
        if not radius > 0 or edge is None:
            return None
        size = min(radius / float(self.radius_steps), edge / float(self.edge_steps))
        return int(math.ceil(math.log2(radius / size))) if size > 0 and np.isfinite(size) else None

    def _cells_and_bits(self, t: np.ndarray, names: np.ndarray, salt: int
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(interval start, group word, bit index, sign)``, each ``(C,)``, of distances ``t`` in steps."""
        c = int(self.cell)
        cells = np.floor((t - 0.25) / c).astype(np.int64)
        with np.errstate(over="ignore"):
            group = _mix(_mix(cells.view(np.uint64) + np.uint64(0x632BE59BD9B4E019)) ^ names ^ np.uint64(salt))
        index = (group % np.uint64(self.num_bits)).astype(np.int64)
        sign = np.where((group >> np.uint64(32)) & np.uint64(1), -1.0, 1.0)
        return cells * c + 0.25, group, index, sign

    def embed(self, x: np.ndarray, start: np.ndarray, faces: np.ndarray, bits: np.ndarray, salt: int = 0
              ) -> Optional[np.ndarray]:
        """The vertices ``x (N, 3)`` with the carriers moved from ``start (N, 3)`` (where they would be
        without this channel) onto the distances of ``bits (L,)``, or ``None`` (too few carriers, no step)."""
        index, names = self.carriers(faces, len(x), salt)
        if not int(self.min_carriers) <= len(index) <= float(self.max_share) * len(x):
            return None
        y = np.array(x, dtype=np.float64)
        y[index] = start[index]
        p = np.asarray(start, dtype=np.float64)[index]
        bits = np.asarray(bits, dtype=np.int64).reshape(-1)
        j = self.exponent(_frame(y)[1], y, faces)  # the reader's estimate may be off by one: it searches
        if j is None:
            return None
        for _ in range(FRAME_ROUNDS):  # the carriers move the frame a little: place them again in the new one
            c, radius = _frame(y)
            step = radius * 2.0**-j
            d = p - c
            r = np.sqrt((d * d).sum(1))
            if not (r > 0).all():
                return None
            t = r / step
            lo, _, idx, sign = self._cells_and_bits(t, names, salt)
            half = (bits[idx] ^ (sign < 0)) / 2.0
            q = np.round(t - half) + half
            q = np.where(q < lo, q + 1.0, q)
            q = np.where(q >= lo + int(self.cell), q - 1.0, q)
            y[index] = c + d * (q / t)[:, None]
        return y

    def read(self, x: np.ndarray, faces: np.ndarray, salt: int = 0) -> Optional[RadialRead]:
        """The channel's logits in the vertices ``x (N, 3)`` (distinct positions), or ``None`` when no
        exponent near the reader's estimate shows the mark."""
        x = np.asarray(x, dtype=np.float64)
        index, names = self.carriers(faces, len(x), salt)
        if len(index) < int(self.num_bits):
            return None
        c, radius = _frame(x)
        j0 = self.exponent(radius, x, faces)
        if j0 is None:
            return None
        d = x[index] - c
        r = np.sqrt((d * d).sum(1))
        best = None
        for j in range(j0 - int(self.search), j0 + int(self.search) + 1):
            found = self._read_at(r / (radius * 2.0**-j), names, salt, j)
            if found is not None and (best is None or found.coherence > best.coherence):
                best = found
        return best

    def _read_at(self, t: np.ndarray, names: np.ndarray, salt: int, j: int) -> Optional[RadialRead]:
        if abs(np.exp(4j * np.pi * t).mean()) < float(self.min_order):
            return None
        _, group, idx, sign = self._cells_and_bits(t, names, salt)
        _, first, inverse = np.unique(group, return_index=True, return_inverse=True)
        v = np.bincount(inverse, np.cos(2.0 * np.pi * t) * sign) / np.bincount(inverse)  # one vote a group
        found = coherent_votes(idx[first], v, int(self.num_bits), float(self.min_coherence), int(self.min_each))
        return None if found is None else RadialRead(found[0], found[1], j)

    # ---- the pipeline's interface: a prepared mesh and a key ------------------------------------

    def write(self, mesh: PreparedMesh, out: np.ndarray, start: np.ndarray, bits: np.ndarray, key: Key) -> bool:
        """Move the carriers of ``out (V, 3)`` (in place) from their positions in ``start (V, 3)``;
        whether the channel was written."""
        moved = self.embed(out[mesh.rep], start[mesh.rep], mesh.merged_faces, bits, key_seed(key, "radial"))
        if moved is None:
            return False
        mesh.place(out, moved)
        return True

    def read_mesh(self, mesh: PreparedMesh, vertices: np.ndarray, key: Key) -> Optional[RadialRead]:
        """:meth:`read` of the merged vertices of ``vertices (V, 3)`` under ``key``."""
        return self.read(vertices[mesh.rep], mesh.merged_faces, key_seed(key, "radial"))
