"""The ``robust`` budget's pipeline: the networks with informed embedding, the spectral channel, the lattice.

Embedding, in order: prepare the mesh (merge, proxy) -> the spectral mark -> the embedder's
displacement kept off the spectral band -> informed embedding against the extractor (and read-back
retries) -> carry the field to every vertex (Shepard interpolation, curvature repair) -> the coordinate
lattice. Reading: the lattice first, then the spectral channel when its coherence says the
connectivity is the embedding's, else the network (with the rotation search).
"""
from __future__ import annotations

import dataclasses
import hashlib
import logging
from typing import Any, Optional

import numpy as np

from lit_meshwm.errors import MeshInputError
from lit_meshwm.geometry.mesh import cluster_vertices, smooth_field, transfer_displacement
from lit_meshwm.watermark.lattice import LatticeChannel
from lit_meshwm.watermark.messages import Key
from lit_meshwm.watermark.network import Networks, most_confident
from lit_meshwm.watermark.prepare import FEW_VERTICES, PreparedMesh, Stages, prepare_mesh, stages_for, with_proxy
from lit_meshwm.watermark.results import Reading
from lit_meshwm.watermark.settings import Settings
from lit_meshwm.watermark.spectral import SpectralChannel

logger = logging.getLogger(__name__)

__all__ = ["ATTACK_VIEWS", "RobustPipeline"]

# attacks that informed embedding also reads through extraction's own pipeline (``attack_views``):
# (family, strength, side) of lit_meshwm.attacks' Cropping / Simplification
ATTACK_VIEWS = (("crop", 0.8, False), ("crop", 0.8, True), ("simplification", 0.1, False),
                ("simplification", 0.3, False))


class RobustPipeline:
    """Embed and read with the networks, the spectral channel and the lattice (see the module docstring)."""

    def __init__(self, networks: Networks, settings: Settings, lattice: Optional[LatticeChannel]):
        self.networks, self.settings, self.lattice = networks, settings, lattice
        self.num_bits = networks.num_bits
        step = settings.spectral.step
        self.spectral = SpectralChannel(self.num_bits, float(step)) if float(step) > 0 else None
        self._basis_cache: Optional[tuple[bytes, Any]] = None

    def prepare(self, v: np.ndarray, f: np.ndarray, stages: Stages, **kwargs) -> PreparedMesh:
        return prepare_mesh(v, f, self.settings.frame, self.settings.proxy, stages, **kwargs)

    # ---- embedding ------------------------------------------------------------------------------

    def embed(self, v: np.ndarray, f: np.ndarray, bits: np.ndarray, key: Key,
              progress: Optional[bool], warn: bool = True) -> tuple[np.ndarray, dict]:
        """``(watermarked vertices (V, 3), report)``."""
        import torch

        from lit_meshwm.watermark.refine import refine_displacement

        nets, refine = self.networks, self.settings.network.refine
        retries = self.settings.network.refine_retries
        stages = stages_for(len(v), progress, 8, f"embed {len(v)} vertices")
        try:
            mesh = self.prepare(v, f, stages, warn=warn)
            assert mesh.pos is not None  # the proxy is built
            if warn and mesh.num_merged < FEW_VERTICES:
                logger.warning("mesh has only %d distinct vertices: %d bits may not read back (the text came back "
                               "on a 162-vertex sphere, not on a 42-vertex one)", mesh.num_merged, self.num_bits)
            msg = torch.as_tensor(bits, dtype=torch.float32, device=nets.device).view(1, -1)  # (1, L)
            with nets.threads_for(len(mesh.pos)):
                pos, face, edge_index = nets.tensors(mesh)
                with torch.no_grad():
                    disp_t = nets.embedder(pos, edge_index, msg, face=face) - pos  # (n, 3)
                stages.step("network")
                budget = float(disp_t.pow(2).sum(-1).mean().sqrt())
                views = self.attack_views(mesh) if refine.steps else []
                spectral = self.spectral_basis(mesh)
                mark, project, base = None, None, pos
                if spectral is not None:
                    points, basis = spectral
                    assert self.spectral is not None  # a basis means the channel is on
                    mark = self.spectral.embed(points, basis, bits)  # (P, 3); None: a degenerate frame
                if mark is not None:  # the spectral channel first; the network's part is kept off its band
                    band = basis.vectors  # (P, K)
                    net_band = band if mesh.mode == "direct" else np.linalg.qr(mesh.on_network(band))[0]
                    band_t = torch.as_tensor(net_band, dtype=pos.dtype, device=nets.device)  # (n, K) orthonormal
                    project = lambda d: d - band_t @ (band_t.T @ d)  # noqa: E731
                    disp_t = project(disp_t)
                    net_mark = mesh.on_network(mark)
                    base = pos + torch.as_tensor(net_mark, dtype=pos.dtype, device=nets.device)
                stages.step("spectral")
                rounds = 0
                while True:
                    if refine.steps:
                        config = dataclasses.replace(refine, seed=refine.seed + rounds)
                        disp_t = refine_displacement(nets.extractor, base, face, edge_index, msg, disp_t,
                                                     nets.attacks, config, frame=nets.net_frame,
                                                     budget=budget, views=views, project=project, reference=pos)
                        stages.step("refine")
                    field = self.carry(mesh, disp_t.double().cpu().numpy(), mark)  # (P, 3) merged vertices
                    if mark is not None:
                        field = mark + field - band @ (band.T @ field)
                    out = v + mesh.to_full(field) * mesh.scale  # (V, 3) input's units
                    stages.step("transfer")
                    if not refine.steps or rounds >= retries:
                        break
                    wrong = int(((nets.read_back(mesh, out, edge_index) > 0) != bits.astype(bool)).sum())
                    if wrong == 0:
                        break
                    rounds += 1
                on_lattice = self.lattice is not None and self.lattice.write(mesh, out, bits, key)
                stages.step("lattice")
        finally:
            stages.close()
        report = {**stages.timings, "mode": mesh.mode, "network_vertices": len(mesh.pos),
                  "refine_rounds": rounds + 1 if refine.steps else 0,
                  "spectral_channel": mark is not None, "lattice_channel": on_lattice, "budget": "robust"}
        return out, report

    def attack_views(self, mesh: PreparedMesh) -> list:
        """:class:`lit_meshwm.watermark.refine.LinearView` of each ``ATTACK_VIEWS`` attack (``attack_views``).

        The attack acts on the merged full mesh (unit cube, unwatermarked); :meth:`prepare` then builds
        what extraction reads of the result (its own frame, merge and proxy). A view position moves
        with the mean displacement of the input vertices it was made of: an attacked vertex with those
        kept or collapsed into it, a proxy vertex with its cluster's, a full vertex with its proxy
        cluster's (the carried field, to first order)."""
        import scipy.sparse as sp
        import torch

        from lit_meshwm.attacks.crop import crop_mask
        from lit_meshwm.attacks.topology import simplify_with_map
        from lit_meshwm.geometry.edges import edges_from_faces
        from lit_meshwm.watermark.refine import LinearView

        if not self.settings.network.attack_views or mesh.clustered:
            return []
        device = self.networks.device
        proxy = mesh.mode == "proxy"
        x, fx = (mesh.points, mesh.point_faces) if proxy else (mesh.pos, mesh.faces)  # (P, 3), (F, 3)
        assert x is not None and fx is not None and mesh.pos is not None  # the proxy is built
        x = np.round(x, 6)  # the same views in any frame: ties in the crop and the collapses break alike
        n_x, n = len(x), len(mesh.pos)

        def averaging(rows: np.ndarray, cols: np.ndarray, shape: tuple) -> "sp.csr_matrix":
            """Row-normalised 0/1 matrix: each row the mean of its columns."""
            counts = np.bincount(rows, minlength=shape[0]).clip(min=1)
            return sp.csr_matrix((1.0 / counts[rows], (rows, cols)), shape=shape)

        net_of = mesh.labels if proxy else np.arange(n_x)  # (P,) network vertex of each merged vertex
        assert net_of is not None  # the proxy is built
        to_net = averaging(np.arange(n_x), net_of, (n_x, n))  # (P, n)
        pos = torch.as_tensor(mesh.pos, dtype=torch.float32, device=device)
        views = []
        for family, strength, side in ATTACK_VIEWS:
            if family == "crop":
                keep = crop_mask(torch.as_tensor(x), strength, side).numpy()
                new_id = np.cumsum(keep) - 1
                xa, fa = x[keep], new_id[fx[keep[fx].all(1)]]
                made_of = averaging(np.arange(len(xa)), np.flatnonzero(keep), (len(xa), n_x))
            else:
                xa, fa, mapping = simplify_with_map(x, fx, strength)
                assert mapping is not None  # with_map
                if len(xa) < 4 or (mapping < 0).any():  # a mesh too small or too broken to simplify
                    continue
                made_of = averaging(mapping, np.arange(n_x), (len(xa), n_x))
            try:  # quiet: its mesh warnings are the input's, already given
                read = self.prepare(xa, fa, Stages(0, False, ""), warn=False)
            except MeshInputError:
                continue
            assert read.inverse is not None and read.pos is not None and read.faces is not None  # proxy built
            used = np.flatnonzero(read.inverse >= 0)  # attacked vertices in a face
            member = read.inverse[used]
            if read.mode == "proxy":
                assert read.labels is not None  # the proxy is built
                member = read.labels[member]
            jac = averaging(member, used, (len(read.pos), len(xa))) @ made_of @ to_net / read.scale  # (M, n)
            jac = jac.tocoo()
            views.append(LinearView(
                pos, torch.as_tensor(read.pos, dtype=torch.float32, device=device),
                torch.sparse_coo_tensor(torch.as_tensor(np.vstack([jac.row, jac.col])), jac.data, jac.shape,
                                        dtype=torch.float32, device=device, check_invariants=False).coalesce(),
                edges_from_faces(torch.as_tensor(read.faces.T.copy(), device=device), len(read.pos))))
        return views

    def carry(self, mesh: PreparedMesh, disp: np.ndarray, offset: Optional[np.ndarray] = None) -> np.ndarray:
        """The network mesh's displacement ``(n, 3)`` carried to the merged vertices ``(P, 3)`` (the
        network mesh itself when direct, ``points`` on the proxy path); :meth:`PreparedMesh.to_full`
        takes it on to every input vertex. ``offset (P, 3)``: the spectral mark, whose curvature change
        the repair also offsets."""
        proxy = self.settings.proxy
        if mesh.mode == "direct":
            return disp
        assert mesh.points is not None and mesh.point_faces is not None and mesh.pos is not None  # proxy built
        if not mesh.clustered:
            field = transfer_displacement(mesh.points, mesh.pos, disp)  # (P, 3) at the merged vertices
            if proxy.curvature_repair:
                return self.repair(mesh.points, mesh.point_faces, field, offset)
            return smooth_field(field, mesh.point_faces, round(proxy.smoothing * len(mesh.points) / len(mesh.pos)))
        if mesh.look_ups is None:  # neighbour sets looked up once per grid cluster of ~12 x proxy vertices
            target = min(12 * proxy.vertices, max(len(mesh.points) // 4, proxy.vertices))
            anchors, _, anchor_of = cluster_vertices(mesh.points, mesh.point_faces, target)
            mesh.look_ups = (anchors, anchor_of)
        return transfer_displacement(mesh.points, mesh.pos, disp, anchors=mesh.look_ups[0],
                                     anchor_of=mesh.look_ups[1])

    def repair(self, points: np.ndarray, faces: np.ndarray, field: np.ndarray,
               offset: Optional[np.ndarray] = None) -> np.ndarray:
        """:func:`lit_meshwm.watermark.refine.repair_curvature` of a field ``(P, 3)`` on ``(points, faces)``."""
        import torch

        from lit_meshwm.geometry.edges import edges_from_faces
        from lit_meshwm.watermark.refine import repair_curvature

        device = self.networks.device
        pos = torch.as_tensor(np.asarray(points, dtype=np.float64), device=device)
        face = torch.as_tensor(np.asarray(faces, dtype=np.int64).T.copy(), device=device)
        with self.networks.threads_for(len(points)):
            out = repair_curvature(pos, face, edges_from_faces(face, len(points)),
                                   torch.as_tensor(field, dtype=torch.float64, device=device),
                                   steps=self.settings.proxy.curvature_repair,
                                   offset=None if offset is None else torch.as_tensor(offset, dtype=torch.float64,
                                                                                      device=device))
        return out.cpu().numpy()

    # ---- the spectral channel -------------------------------------------------------------------

    def spectral_mesh(self, mesh: PreparedMesh) -> Optional[tuple[np.ndarray, np.ndarray]]:
        """``(vertices (P, 3), faces)`` the spectral channel works on: the merged mesh in the network
        frame, or ``None`` (channel off, or more than ``SpectralSettings.max_vertices`` vertices)."""
        if self.spectral is None:
            return None
        x, f = (mesh.pos, mesh.faces) if mesh.mode == "direct" else (mesh.points, mesh.point_faces)
        assert x is not None and f is not None  # prepare_mesh sets the merged mesh of either mode
        return (x, f) if len(x) <= self.settings.spectral.max_vertices else None

    def laplacian_basis(self, faces: np.ndarray, num_vertices: int):
        """The spectral basis of a connectivity, remembered for the last one (extract then detect, or a
        mesh read after attacks that move vertices only, solve once)."""
        key = hashlib.sha1(np.ascontiguousarray(faces, dtype=np.int64).tobytes() + str(num_vertices).encode()).digest()
        if self._basis_cache is None or self._basis_cache[0] != key:
            assert self.spectral is not None  # only called with the channel on
            self._basis_cache = (key, self.spectral.basis(faces, num_vertices))
        return self._basis_cache[1]

    def spectral_basis(self, mesh: PreparedMesh):
        """``(vertices (P, 3), basis)`` of the mesh the spectral channel writes into, or ``None`` (off, too
        large, or a spectrum without a usable layout)."""
        sm = self.spectral_mesh(mesh)
        if sm is None:
            return None
        basis = self.laplacian_basis(sm[1], len(sm[0]))
        assert self.spectral is not None  # spectral_mesh is None with the channel off
        return (sm[0], basis) if self.spectral.layout(basis) is not None else None

    def spectral_read(self, mesh: PreparedMesh) -> Optional[tuple[np.ndarray, float]]:
        """``(logits (L,), coherence)`` of the spectral channel, or ``None`` (off, too large, no layout)."""
        sm = self.spectral_mesh(mesh)
        if sm is None:
            return None
        assert self.spectral is not None  # spectral_mesh is None with the channel off
        return self.spectral.read(sm[0], self.laplacian_basis(sm[1], len(sm[0])))

    # ---- reading --------------------------------------------------------------------------------

    def read(self, v: np.ndarray, f: np.ndarray, key: Key, progress: Optional[bool], search: bool) -> Reading:
        """The lattice if present, else the spectral channel if coherent, else the network."""
        stages = stages_for(len(v), progress, 6, f"extract {len(v)} vertices")
        try:
            # the proxy only if needed
            mesh = self.prepare(v, f, stages, build_proxy=False, doing="reading", inspect=False)
            lattice = None if self.lattice is None else self.lattice.read_mesh(mesh, v, key)
            stages.step("lattice")
            spectral = coherence = None
            if lattice is None:  # the eigensolve only if the lattice is not there
                spectral = self.spectral_read(mesh)
                coherence = None if spectral is None else spectral[1]
                stages.step("spectral")
            if lattice is not None:
                arr, channel = lattice.logits[None, :], "lattice"
            elif spectral is not None and coherence is not None and coherence >= self.settings.spectral.min_coherence:
                arr, channel = spectral[0][None, :], "spectral"
            else:
                with_proxy(mesh, self.settings.proxy, stages)
                arr, channel = self.networks.read(mesh, search), "network"  # (K, L)
                stages.step("network")
        finally:
            stages.close()
        report = {**stages.timings, "mode": mesh.mode,
                  "network_vertices": None if mesh.pos is None else len(mesh.pos),  # None: did not run
                  "poses": len(arr), "channel": channel, "coherence": coherence,
                  "lattice_coherence": None if lattice is None else lattice.coherence}
        return Reading(arr, most_confident(arr), channel, report)
