"""The trained networks as a channel: built on first use, read in one pose or over a rotation search.

:class:`Networks` holds the embedder and extractor of a card (built only when the ``robust`` budget
needs them: the default pipeline never imports torch), the unit-cube frame they were trained in, and
the extractor's reads: one pose, the 53-pose rotation search (:meth:`Networks.rotation_scan`,
:func:`most_confident`) and the read-back of a watermarked mesh as extraction will see it.
"""
from __future__ import annotations

import itertools
import math
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Optional

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.watermark.prepare import PreparedMesh, unit_frame
from lit_meshwm.watermark.settings import FrameSettings

__all__ = ["Networks", "most_confident"]

SINGLE_THREAD_VERTICES = 20_000  # below this, a CPU network pass runs on one intra-op thread
ROTATION_COARSE_DEG = (-10.0, 0.0, 10.0)
ROTATION_FINE_DEG = (-4.0, 0.0, 4.0)
POSE_MARGIN = 1.2


def most_confident(poses: np.ndarray, margin: float = POSE_MARGIN) -> np.ndarray:
    """The pose extraction reads: of ``poses (K, L)`` logits (row 0: the mesh as given), the row with
    the largest mean ``|logit|`` if that is more than ``margin`` times row 0's, else row 0.

    Measured on 9 procedural test meshes (2 messages each, default model): rotation 15 deg 72.3 %
    of the bits as given, 89.1 % with the search; without the margin the most confident pose also
    wins under Gaussian noise sigma 0.03 where it should not (67.7 -> 63.4 %; 66.8 % with it).
    """
    conf = np.abs(poses).mean(1)  # (K,)
    best = int(np.argmax(conf))
    return poses[best] if conf[best] > margin * conf[0] else poses[0]


class Networks:
    """A card's embedder and extractor, made on first use.

    Args:
        build: ``() -> (embedder, extractor)``, or the pair itself.
        num_bits: The card's payload length (checked against the networks when they are built).
        name: The card's name (for messages).
        device: Torch device.
        frame: The unit-cube frame of the networks.
        strength: Vertex RMS displacement in the unit cube (``None``: the card's own).
    """

    def __init__(self, build: Any, num_bits: int, name: str, device: Any, frame: FrameSettings,
                 strength: Optional[float] = None):
        if callable(build) and not isinstance(build, tuple):
            self._build: Optional[Callable] = build
            self._nets: Optional[tuple] = None
        else:
            self._build, self._nets = None, tuple(build)
        self.num_bits, self.name, self.frame = int(num_bits), name, frame
        self._device_spec, self._device = device, None
        self._attacks: Optional[list] = None
        if self._nets is not None:
            self._nets = tuple(net.to(self.device).eval() for net in self._nets)
        if strength is not None:  # (builds the networks: the robust pipeline's setting)
            if getattr(self.embedder, "displacement_rms", None) is None:
                raise MeshWMError(f"strength: {name} was trained without a displacement budget, so it has no "
                                  "strength to set")
            if not (float(strength) > 0 and math.isfinite(float(strength))):
                raise MeshWMError(f"strength: expected a positive vertex RMS in the unit cube, got {strength!r} "
                                  f"({name}'s default is {float(self.embedder.displacement_rms):g})")
            self.embedder.displacement_rms = float(strength)

    @property
    def device(self):
        """Torch device of the networks."""
        if self._device is None:
            import torch

            self._device = torch.device(self._device_spec)
        return self._device

    def _pair(self) -> tuple:
        if self._nets is None:
            assert self._build is not None  # given a builder, not the pair
            embedder, extractor = self._build()
            if int(embedder.num_bits) != self.num_bits or int(extractor.num_bits) != self.num_bits:
                raise MeshWMError(f"{self.name}: the networks have {embedder.num_bits}/{extractor.num_bits} bits, "
                                  f"the card {self.num_bits}")
            self._nets = (embedder.to(self.device).eval(), extractor.to(self.device).eval())
        return self._nets

    @property
    def embedder(self):
        """The embedding network (tensor level: ``pos (N, 3)``, ``edge_index (2, E)``, message)."""
        return self._pair()[0]

    @property
    def extractor(self):
        """The extraction network."""
        return self._pair()[1]

    @property
    def attacks(self) -> list:
        """The paper's attack layers on the networks' device (informed embedding draws from them)."""
        if self._attacks is None:
            from lit_meshwm.attacks import paper_attacks

            self._attacks = [a.to(self.device) for a in paper_attacks()]
        return self._attacks

    def net_frame(self, pos):
        """Positions ``(..., n, 3)`` brought to the networks' frame (:mod:`lit_meshwm.watermark.refine`)."""
        from lit_meshwm.watermark.refine import bbox_frame, moments_frame

        if self.frame.normalization == "none":
            return pos
        return bbox_frame(pos) if self.frame.normalization == "bbox" else moments_frame(self.frame.moments_radius)(pos)

    @contextmanager
    def threads_for(self, num_vertices: int) -> Iterator[None]:
        """One intra-op thread for small CPU networks (the proxy): on a shared CPU, OpenMP threads of
        a 2000-vertex forward pass spin against other processes (measured 0.5-2.8 s instead of 30 ms
        on 2 busy cores); the previous setting is restored."""
        import torch

        if self.device.type != "cpu" or num_vertices > SINGLE_THREAD_VERTICES or torch.get_num_threads() == 1:
            yield
            return
        previous = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            yield
        finally:
            torch.set_num_threads(previous)

    def tensors(self, mesh: PreparedMesh):
        """``(pos (n, 3), face (3, m), edge_index (2, E))`` of the mesh the network reads."""
        import torch

        from lit_meshwm.geometry.edges import edges_from_faces

        assert mesh.faces is not None  # the proxy is built
        pos = torch.as_tensor(mesh.pos, dtype=torch.float32, device=self.device)  # (n, 3)
        face = torch.as_tensor(mesh.faces.T.copy(), dtype=torch.long, device=self.device)  # (3, m)
        return pos, face, edges_from_faces(face, pos.size(0))  # (2, E)

    def read(self, mesh: PreparedMesh, search: bool) -> np.ndarray:
        """Logits ``(K, L)`` of the prepared mesh (``K = 53`` with the rotation search, else 1)."""
        import torch

        assert mesh.pos is not None  # the proxy is built
        with self.threads_for(len(mesh.pos)), torch.inference_mode():
            pos, _, edge_index = self.tensors(mesh)
            logits = self.rotation_scan(pos, edge_index) if search else self.extractor(pos, edge_index)
        return logits.double().cpu().numpy().reshape(-1, self.num_bits)

    def read_back(self, mesh: PreparedMesh, out: np.ndarray, edge_index) -> np.ndarray:
        """Logits ``(L,)`` of the watermarked mesh ``out (V, 3)`` read as extraction reads it in one pose
        (its own frame; the merge and the proxy clusters of ``mesh``, which it shares)."""
        import torch

        assert mesh.referenced is not None and mesh.rep is not None  # set by prepare_mesh
        center, scale = unit_frame(out, mesh.referenced, self.frame)
        x = (out[mesh.rep] - center) / scale  # (P, 3) the network (merged) vertices
        pos = mesh.on_network(x)
        with torch.inference_mode():
            return self.extractor(torch.as_tensor(pos, dtype=torch.float32, device=self.device),
                                  edge_index).reshape(-1).double().cpu().numpy()

    def rotation_scan(self, pos, edge_index):
        """Logits ``(K, L)`` of the mesh turned about its centroid (row 0: not turned): a coarse grid of
        rotations (Euler angles in ``ROTATION_COARSE_DEG`` per axis), then a finer one
        (``ROTATION_FINE_DEG``) around the most confident coarse pose; ``K`` = 27 + 26. Attack
        rotations of up to ~15 degrees per axis then read like small ones.

        Each pose is brought back to the network frame on its own, as embedding frames the mesh it
        refines: a turned mesh has another bounding box, so without this the pose that undoes an attack
        rotation is read at another scale and centre. Measured on 8 procedural and 2 real meshes (2
        texts, 2 draws): rotation 15 deg 89.8 -> 93.9 % of the bits, exact texts 48 -> 55 %."""
        import torch

        from lit_meshwm.attacks import rotation_matrices

        def read(angles_deg: list) -> torch.Tensor:
            angles = torch.tensor(angles_deg, dtype=pos.dtype, device=pos.device) * (math.pi / 180)
            rot = rotation_matrices(angles)  # (k, 3, 3)
            c = pos.mean(0)
            k, n = len(angles_deg), pos.size(0)
            turned = self.net_frame(torch.einsum("kij,nj->kni", rot, pos - c) + c)  # (k, n, 3)
            offsets = torch.arange(k, device=pos.device).repeat_interleave(edge_index.size(1)) * n
            ei = edge_index.repeat(1, k) + offsets
            batch = torch.arange(k, device=pos.device).repeat_interleave(n)
            return self.extractor(turned.reshape(-1, 3), ei, batch, k)  # (k, L)

        coarse = [[0.0, 0.0, 0.0]] + [list(a) for a in itertools.product(ROTATION_COARSE_DEG, repeat=3) if any(a)]
        lo = read(coarse)  # row 0: the mesh as given
        best = coarse[int(lo.abs().mean(1).argmax())]
        fine = [[b + d for b, d in zip(best, delta)] for delta in itertools.product(ROTATION_FINE_DEG, repeat=3)
                if any(delta)]
        return torch.cat([lo, read(fine)])
