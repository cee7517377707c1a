"""Watermark your own meshes in three lines (audioseal / videoseal style).

    import lit_meshwm
    wm = lit_meshwm.load()                                    # shipped card, card name, .yaml or .ckpt
    mesh_w = wm.embed(mesh, "ACME-0042", key="my secret")     # same type out as in
    print(wm.extract(mesh_w, key="my secret").message)        # 'ACME-0042'
    print(wm.detect(mesh_w, key="my secret", message="ACME-0042"))

**Budgets.** By default (``budget="invisible"``) the mark is written by the keyed, pose-invariant
spectral channel, the keyed coordinate lattice and, on one vertex in eight of meshes of 4k vertices or
more, the keyed radial channel (distances from the centroid: a moved, turned or rescaled copy reads in
linear time) within an MRMS of 2.7e-4 of the bounding-box diagonal (:mod:`lit_meshwm.watermark`), and
read back only from those; the network sections below (proxy, informed embedding, rotation search)
describe ``budget="robust"``.

**Mesh types.** ``embed`` takes and returns:

* a ``trimesh.Trimesh`` -> a new ``Trimesh`` (copy; ``visual``: UVs, colours, materials kept; only
  ``vertices`` change);
* ``(vertices (V, 3), faces (F, 3))`` numpy -> ``(vertices_w (V, 3), faces)`` (same dtype, faces untouched);
* a ``trimesh.Scene`` -> a new ``Scene`` (every Trimesh geometry watermarked as one surface);
* a PyG ``Data`` with ``pos (N, 3)`` and ``face (3, F)`` -> a shallow copy with new ``pos``;
* a file path (OBJ, PLY, OFF, STL, GLB/GLTF) -> with ``out=`` the watermarked file is written there
  (atomically, faithfully: see below) and ``Path(out)`` returned; without ``out`` the watermarked
  ``trimesh.Trimesh`` is returned (a GLB scene is returned concatenated).

**Faithful output.** Vertex order, faces and the input's scale and position are kept (the network
runs in the unit cube; only the displacement is scaled back and added to the original float64
coordinates). Same-format writes change only what the watermark changes: OBJ and ASCII OFF are
rewritten line by line (``v`` coordinates replaced, ``vn`` normals recomputed, every other line,
UVs, colours, groups and material references byte-identical); PLY whose vertex element comes first
with scalar properties is rewritten in place (x/y/z and nx/ny/nz replaced, all other properties and
elements byte-identical, ASCII or binary as given); STL keeps its encoding (face normals
recomputed); GLB keeps the scene, materials and UVs. Other formats or format changes go through
``trimesh`` export.

**UV seams.** Files load with ``process=False``, so a vertex split along a UV seam appears several
times. The network sees the surface merged by position (seams closed;
:func:`lit_meshwm.geometry.mesh.merge_seams`, which keeps apart coincident vertices that share an edge,
as quantisation makes them) and every copy of a vertex gets the same displacement, so seams never open.

**Any size** (linear cost). Up to ``proxy_threshold`` (default 5000;
:class:`~lit_meshwm.watermark.settings.ProxySettings`) distinct vertices the network runs on the mesh
itself. Above it, it runs on a proxy of ``proxy_vertices`` (default 5000) vertices made by
:func:`lit_meshwm.geometry.coarsen.coarsen_mesh`: clusters of vertices chosen from the connectivity
alone (never the positions), each proxy vertex its cluster's mean. Extraction builds the proxy of the
(attacked) mesh the same way, so for every attack that moves vertices without re-meshing it reads the
very clusters the message was embedded on (a quadric decimation, used before, re-decimated the
watermarked mesh differently and read 0-2 % of the texts back without any attack on real meshes of
7k-50k vertices; ``docs/embedding.md``). The proxy's displacement field is carried to every vertex by
Shepard interpolation over its ``k`` nearest proxy vertices (``scipy.spatial.cKDTree``) and, below
``ProxySettings.cluster_threshold`` (200k) vertices, its kinks are taken out by the curvature repair
(:func:`lit_meshwm.watermark.refine.repair_curvature`); above it a uniform vertex clustering (grid cells for ~12 x
``proxy_vertices`` clusters) only shares the neighbour look-ups of the interpolation (cost).

**Informed embedding and the rotation search.** ``embed`` refines the embedder's displacement against
the extractor for ``refine`` steps (:mod:`lit_meshwm.watermark.refine`; ``refine=0``: one network pass, the
paper's), reads the watermarked mesh back as extraction will, and refines again while a bit reads wrong
(``refine_retries`` more rounds at most). ``extract`` and ``detect`` with a message also read the mesh
in 52 slightly turned poses (``rotation_search``; :func:`lit_meshwm.watermark.network.most_confident`
picks the pose). ``docs/embedding.md`` has the measurements.

**Three channels.** Up to ``SpectralSettings.max_vertices`` merged vertices, the same channel bits are also
quantised into the mesh's smooth Laplacian spectral coefficients (:mod:`lit_meshwm.watermark.spectral`,
``spectral_step``), which read through the attacks that keep the connectivity (Gaussian noise of the
training strength above all); the network's displacement is refined on top, kept off that band. Last,
the vertex coordinates themselves are put on a fine lattice that carries the same bits
(:mod:`lit_meshwm.watermark.lattice`, ``lattice``; a step below a 1/4096 of the diagonal and a 1/64 of a short
edge): it reads through the attacks that leave most vertices where they were (a crop, a
simplification). Extraction reads the coordinate lattice first, when it is present (its own coherence
test); else the spectral channel, when its key-free lattice coherence is at least
``SpectralSettings.min_coherence``; else the network (a turned, re-meshed or smoothed-and-cropped mesh).

**Messages** go through :class:`lit_meshwm.watermark.codec.MessageCodec` (extended Reed-Solomon over
GF(16); for 64 bits: 9 characters of ``A-Z 0-9 space - _ .`` or an integer below 2^48, 2 symbol
errors corrected; raw bits for research use), whitened and permuted by ``key``.

**Detection** (:meth:`MeshWatermarker.detect`). With the expected ``message``: a binomial test on
matching bits, default ``fpr=1e-6`` (51 of 64 bits must match in one pose; with the rotation search,
54 in the best of its 53 poses, the p-value being multiplied by 53). Without it (blind, one pose): the extracted
bits are decoded to the nearest code word and the p-value is the union bound over all code words
(:meth:`MessageCodec.blind_pvalue`), which can never go below ``2^(D - L)`` (1.5e-5 with the
default code: 48 data bits in 64). The blind test therefore runs at ``fpr = max(1e-6, floor)``
unless told otherwise, i.e. **FPR <= 1.5e-5** with the default code, and then detects only an exact
code word; an explicit ``fpr`` below the floor is an error. Pass the message for FPR <= 1e-6.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np

from lit_meshwm.errors import MeshInputError, MeshWMError
from lit_meshwm.io.atomic import file_identity
from lit_meshwm.io.load import MESH_SUFFIXES, MeshFileError
from lit_meshwm.io.meshfile import MeshFile, read_mesh_file, scene_parts
from lit_meshwm.watermark.codec import MessageCodec, symbol_layout
from lit_meshwm.watermark.messages import Key, MessageError, remove_key
from lit_meshwm.watermark.messages import detect as binomial_detect
from lit_meshwm.watermark.network import Networks
from lit_meshwm.watermark.pipeline import Pipeline
from lit_meshwm.watermark.results import Detection, Embedding, Extraction, Reading
from lit_meshwm.watermark.settings import Settings

__all__ = ["DEFAULT_FPR", "MAX_CORRECTED_BITS", "MeshWatermarker", "default_ecc_symbols"]

DEFAULT_FPR = 1e-6
MAX_CORRECTED_BITS = 2  # budgeted extraction reports a message only within this many corrected bits

PathLike = Union[str, os.PathLike]
Message = Union[str, int, np.ndarray, Sequence[int]]


def default_ecc_symbols(num_bits: int) -> int:
    """The codec's parity symbols for ``num_bits``: 4 (the 64-bit default) or fewer for short payloads."""
    _, n, _ = symbol_layout(int(num_bits))
    return max(0, min(4, n - 2))


def _is_path(x: Any) -> bool:
    return isinstance(x, (str, os.PathLike))


def mesh_arrays(mesh: Any) -> tuple[np.ndarray, np.ndarray, Any]:
    """``(vertices, faces, source)`` of any supported mesh object (files are read here)."""
    if _is_path(mesh):
        src = read_mesh_file(mesh)
        return np.asarray(src.mesh.vertices), np.asarray(src.mesh.faces), src
    if isinstance(mesh, tuple) and len(mesh) == 2:  # arrays: no trimesh import (a third of a second)
        return mesh[0], mesh[1], mesh
    import trimesh

    if isinstance(mesh, trimesh.Trimesh):
        return np.asarray(mesh.vertices), np.asarray(mesh.faces), mesh
    if isinstance(mesh, trimesh.Scene):
        parts = scene_parts(mesh)
        if parts is None:
            raise MeshInputError("scene: no triangle mesh in the scene")
        src = MeshFile(Path("<scene>"), parts[0], scene=mesh, parts=parts[1], is_file=False)
        return np.asarray(src.mesh.vertices), np.asarray(src.mesh.faces), src
    if hasattr(mesh, "pos") and hasattr(mesh, "face"):
        pos = mesh.pos.detach().cpu().double().numpy()
        return pos, mesh.face.detach().cpu().numpy().T, mesh
    raise MeshInputError(
        f"mesh: expected a file path, trimesh.Trimesh/Scene, (vertices, faces) or Data, got {type(mesh).__name__}"
    )


def _like(src: Any, vertices_w: np.ndarray):
    """The watermarked vertices in the type the caller gave (not files: :meth:`MeshWatermarker.watermark`)."""
    if isinstance(src, MeshFile):
        return src.scene_with(vertices_w) if not src.is_file else src.with_vertices(vertices_w)
    trimesh = sys.modules.get("trimesh")  # loaded when the input was a Trimesh
    if trimesh is not None and isinstance(src, trimesh.Trimesh):
        copy = src.copy()
        copy.vertices = vertices_w
        return copy
    torch = sys.modules.get("torch")  # a tensor input means torch is loaded already; arrays need no torch
    if isinstance(src, tuple):
        v_in = src[0]
        if torch is not None and isinstance(v_in, torch.Tensor):
            dtype = v_in.dtype if v_in.is_floating_point() else torch.float64
            return torch.as_tensor(vertices_w, dtype=dtype, device=v_in.device), src[1]
        dtype = np.asarray(v_in).dtype
        return vertices_w.astype(dtype if np.issubdtype(dtype, np.floating) else np.float64), src[1]
    from lit_meshwm.attacks import replace

    assert torch is not None  # a PyG Data input: torch is loaded
    return replace(src, pos=torch.as_tensor(vertices_w, dtype=src.pos.dtype, device=src.pos.device))


class MeshWatermarker:
    """A card's networks and settings behind a mesh-level API (see the module docstring).

    Args:
        embedder: The embedding network (:class:`lit_meshwm.models.MeshEmbedder`), or a callable that
            builds ``(embedder, extractor)`` on first use (then ``extractor`` is the card's ``num_bits``).
        extractor: The extraction network, or ``num_bits``.
        settings: The stages' :class:`~lit_meshwm.watermark.settings.Settings` (default: the defaults).
        name: The card's name.
        device: Torch device of the networks.
        **overrides: Settings by their flat names (:attr:`Settings.FLAT`: ``budget``, ``lattice``,
            ``spectral_step``, ``refine``, ``proxy_vertices``, ...), applied over ``settings``.

    Attributes:
        settings: The :class:`Settings` in force; ``budget`` is ``settings.budget``.
        pipeline: The :class:`~lit_meshwm.watermark.pipeline.Pipeline` that runs them.
        num_bits: Payload length ``L``.
    """

    def __init__(self, embedder: Any, extractor: Any, settings: Optional[Settings] = None, *,
                 name: str = "model", device: Any = "cpu", **overrides: Any):
        if callable(embedder) and not hasattr(embedder, "num_bits"):  # load(): the networks are built on first use
            if extractor is None or isinstance(extractor, bool) or not isinstance(extractor, (int, np.integer)):
                raise MeshWMError("a network builder needs num_bits as the second argument")
            build, num_bits = embedder, int(extractor)
        else:
            if int(embedder.num_bits) != int(extractor.num_bits):
                raise MeshWMError(f"embedder has {embedder.num_bits} bits, extractor {extractor.num_bits}")
            build, num_bits = (embedder, extractor), int(embedder.num_bits)
        self.settings = Settings.from_flat(settings, **overrides)
        self.name, self.num_bits = name, num_bits
        self.networks = Networks(build, num_bits, name, device, self.settings.frame, self.settings.network.strength)
        self.pipeline = Pipeline(self.networks, self.settings)
        codec = self.settings.codec
        self.ecc_symbols = default_ecc_symbols(num_bits) if codec.ecc_symbols is None else int(codec.ecc_symbols)
        self.alphabet = codec.alphabet
        self.codec()  # validate the codec settings now

    @property
    def budget(self):
        """The distortion budget (:class:`lit_meshwm.watermark.budget.Budget`)."""
        return self.settings.budget

    @property
    def embedder(self):
        """The embedding network (tensor level: ``pos (N, 3)``, ``edge_index (2, E)``, message)."""
        return self.networks.embedder

    @property
    def extractor(self):
        """The extraction network."""
        return self.networks.extractor

    @property
    def device(self):
        return self.networks.device

    def __repr__(self) -> str:
        return f"MeshWatermarker(name={self.name!r}, num_bits={self.num_bits}, settings={self.settings})"

    # ---- messages -------------------------------------------------------------------------

    def codec(self, key: Key = None) -> MessageCodec:
        """The :class:`MessageCodec` for this model's payload and ``key``."""
        kwargs: dict[str, Any] = {} if self.alphabet is None else {"alphabet": self.alphabet}
        return MessageCodec(num_bits=self.num_bits, ecc_symbols=self.ecc_symbols, key=key, **kwargs)

    def encode_message(self, message: Message, key: Key = None) -> np.ndarray:
        """Channel bits ``(L,)`` uint8 for a text, an integer or raw payload bits.

        Raises:
            MessageTooLongError: the text or integer does not fit (the message names the capacity).
            MessageError: characters outside the alphabet, bits of the wrong length, other types.
        """
        codec = self.codec(key)
        if isinstance(message, (bool, np.bool_)):
            raise MessageError("message: expected a text, an integer or 0/1 bits, got bool")
        if isinstance(message, (str, int, np.integer)):
            return codec.encode(message)
        if hasattr(message, "detach"):  # a torch tensor
            message = message.detach().cpu().numpy()
        if isinstance(message, (list, tuple, np.ndarray)):
            return codec.encode_bits(np.asarray(message).reshape(-1))
        raise MessageError(f"message: expected a text, an integer or 0/1 bits, got {type(message).__name__}")

    # ---- arrays and channel bits ------------------------------------------------------------

    def embed_bits(self, vertices: Any, faces: Any, bits: Any, progress: Optional[bool] = None, *,
                   key: Key = None) -> np.ndarray:
        """Embed channel bits (no codec) into ``(V, 3)`` vertices of any scale and position; returns the
        watermarked ``(V, 3)`` float64 (``pipeline.embed`` returns them with their distortion and report)."""
        return self.pipeline.embed(vertices, faces, bits, key, progress).vertices

    def extract_logits(self, vertices: Any, faces: Any, progress: Optional[bool] = None, *,
                       search: Optional[bool] = None, poses: bool = False, key: Key = None,
                       gated: bool = True) -> np.ndarray:
        """Channel logits ``(L,)`` float64 (``> 0`` = bit 1; no codec) of a mesh read with ``key``, or every
        pose's ``(K, L)`` with ``poses=True``; :meth:`read` returns them with the channel and its report
        (see :meth:`lit_meshwm.watermark.pipeline.Pipeline.read` for ``search`` and ``gated``)."""
        reading = self.pipeline.read(vertices, faces, key, progress, search, gated)
        return reading.logits if poses else reading.logit

    # ---- mesh objects -------------------------------------------------------------------------

    def watermark(self, mesh: Any, message: Message, key: Key = None, *, out: Optional[PathLike] = None,
                  overwrite: bool = False, progress: Optional[bool] = None) -> Embedding:
        """:meth:`embed` that also returns what it cost: an :class:`Embedding` whose ``mesh`` is what
        :meth:`embed` returns (``report`` has ``read`` / ``write`` seconds too)."""
        bits = self.encode_message(message, key)  # fail on the message before reading a large file
        before: Any = "any"
        if out is not None:
            if not _is_path(mesh):
                raise MeshInputError("out= is only for file inputs (write the returned mesh yourself)")
            if Path(out).suffix.lower() not in MESH_SUFFIXES:
                raise MeshFileError(out, f"unsupported output format {Path(out).suffix!r} "
                                         "(use .obj, .ply, .off, .stl or .glb)")
            if not overwrite and Path(out).exists() and Path(out).resolve() == Path(mesh).resolve():
                raise MeshInputError(f"{out}: refusing to overwrite the input file (pass overwrite=True; CLI: --force)")
            before = file_identity(out)  # what OUT is now: another writer's file appearing meanwhile is not replaced
        t0 = time.perf_counter()
        vertices, faces, src = mesh_arrays(mesh)
        t_read = time.perf_counter() - t0
        what = str(src.path) if isinstance(src, MeshFile) and src.is_file else "mesh"
        try:
            result = self.pipeline.embed(vertices, faces, bits, key, progress)
        except MeshInputError as exc:
            raise MeshInputError(f"{what}: {str(exc).removeprefix('mesh: ')}") from None
        report = {**result.report, "read": t_read}
        if isinstance(src, MeshFile) and src.is_file and out is not None:
            t0 = time.perf_counter()
            written = src.write(result.vertices, out, expect=before)
            report["write"] = time.perf_counter() - t0
            return dataclasses.replace(result, report=report, mesh=written)
        return dataclasses.replace(result, report=report, mesh=_like(src, result.vertices))

    def embed(self, mesh: Any, message: Message, key: Key = None, *, out: Optional[PathLike] = None,
              overwrite: bool = False, progress: Optional[bool] = None):
        """Watermark ``mesh`` with ``message``.

        Args:
            mesh: A file path, ``trimesh.Trimesh``, ``trimesh.Scene``, ``(vertices (V, 3), faces (F, 3))``
                or PyG ``Data``; meshes of any scale, position and size.
            message: A text (up to ``codec().text_capacity`` characters of the alphabet, error
                corrected), an integer (``0 .. codec().max_int``, error corrected) or ``L`` raw 0/1 bits.
            key: Secret key (str, int or bytes); ``None`` uses a public whitening.
            out: For a path input: write the watermarked file here (same format: faithful rewrite;
                other suffix: converted) and return ``Path(out)``.
            overwrite: Allow ``out`` to be the input file itself.
            progress: tqdm on stderr (default: for meshes of 200k+ vertices).

        Returns:
            The watermarked mesh, same type as ``mesh`` (a path without ``out`` gives a ``trimesh.Trimesh``).
            :meth:`watermark` returns it with its distortion and report.

        Raises:
            MeshWMError: unusable mesh or file (one line); MessageError: message too long or invalid.
        """
        return self.watermark(mesh, message, key, out=out, overwrite=overwrite, progress=progress).mesh

    def read(self, mesh: Any, key: Key = None, *, progress: Optional[bool] = None, **kwargs: Any) -> Reading:
        """:meth:`extract_logits` of any mesh object (a file's problems name the file)."""
        vertices, faces, src = mesh_arrays(mesh)
        what = str(src.path) if isinstance(src, MeshFile) and src.is_file else "mesh"
        try:
            return self.pipeline.read(vertices, faces, key, progress, **kwargs)
        except MeshInputError as exc:
            raise MeshInputError(f"{what}: {str(exc).removeprefix('mesh: ')}") from None

    def extract(self, mesh: Any, key: Key = None, *, kind: Literal["text", "int", "bits"] = "text",
                progress: Optional[bool] = None) -> Extraction:
        """Read the message of a (possibly attacked) mesh, blind.

        Args:
            mesh: Any type :meth:`embed` takes.
            key: The key used at embedding.
            kind: How to decode: ``"text"`` (default), ``"int"`` or ``"bits"`` (raw payload, no correction).

        Returns:
            An :class:`Extraction` (``message``, ``ok``, ``bits``, ``confidence``, ``logits``, ``channel``,
            ``report``).
        """
        if kind not in ("text", "int", "bits"):
            raise MessageError(f"kind: expected 'text', 'int' or 'bits', got {kind!r}")
        reading = self.read(mesh, key, progress=progress)
        logits, channel, report = reading.logit, reading.channel, reading.report
        codec = self.codec(key)
        payload = remove_key(logits, key)  # (L,) payload domain
        confidence = np.abs(np.tanh(payload / 2.0))  # |2 sigmoid(z) - 1|
        if channel is None and self.budget.invisible_channels:  # no keyed channel is there: no watermark found
            hard = (payload > 0).astype(np.uint8)
            return Extraction(None, False, hard, confidence, payload, channel=None, report=report)
        if kind == "bits":
            res = codec.decode_bits(logits)
            assert res.bits is not None  # decoding always gives the hard decisions
            return Extraction(res.bits.copy(), True, res.bits, confidence, payload, channel=channel, report=report)
        res = codec.decode_text(logits) if kind == "text" else codec.decode_int(logits)
        if res.ok and self.budget.invisible_channels and res.num_bit_errors > MAX_CORRECTED_BITS:
            # a mark is there (a keyed channel is present) but so damaged that the decoder had to reach far:
            # the nearest code word may be another message (measured after a second key's mark: 3-4 bits)
            res = dataclasses.replace(res, ok=False)
        message = (res.text if kind == "text" else res.value) if res.ok else None
        assert res.bits is not None  # decoding always gives the hard decisions
        return Extraction(message, bool(res.ok), res.bits, confidence, payload,
                          num_bit_errors=res.num_bit_errors if res.ok else 0, value=res.value if res.ok else None,
                          chance=codec.blind_pvalue(res.num_bit_errors) if res.ok else None, channel=channel,
                          report=report)

    def detect(self, mesh: Any, key: Key = None, message: Optional[Message] = None, fpr: Optional[float] = None,
               *, progress: Optional[bool] = None) -> Detection:
        """Is ``mesh`` watermarked by this model with ``key``?

        Args:
            mesh: Any type :meth:`embed` takes.
            key: The key used at embedding.
            message: The expected message: binomial test on the ``L`` bits of the best-matching pose,
                corrected for the number of poses (FPR ``fpr``, default 1e-6: 54 of 64 bits with the
                rotation search's 53 poses, 51 with one). ``None``: blind test on one pose (decode, then
                the union bound over all code words), whose p-value cannot go below ``2^(D - L)``
                (1.5e-5 with the default code).
            fpr: Target false-positive rate; default 1e-6 with a message and ``max(1e-6, floor)``
                blind. A blind ``fpr`` below the floor raises :class:`MessageError`.

        Returns:
            A :class:`Detection` (truthy when detected).
        """
        codec = self.codec(key)
        if message is not None:
            expected = self.encode_message(message, key)
            fpr = DEFAULT_FPR if fpr is None else float(fpr)
            reading = self.read(mesh, key, progress=progress, gated=False)  # (K, L): union bound over K
            res = binomial_detect(reading.logits, expected, fpr)
            shown = message if isinstance(message, (str, int)) else None
            return Detection(res.detected, res.pvalue, res.num_matching, res.threshold, self.num_bits, fpr, False,
                             shown, len(reading.logits), channel=reading.channel, report=reading.report)
        floor = codec.blind_pvalue(0)
        fpr = max(DEFAULT_FPR, floor) if fpr is None else float(fpr)
        codec.blind_threshold(fpr)  # raises (before any work) when fpr is below the floor
        reading = self.read(mesh, key, progress=progress, search=False)  # one pose: the floor stays the code's
        if self.budget.invisible_channels and reading.channel is None:
            return Detection(False, 1.0, 0, codec.blind_threshold(fpr), self.num_bits, fpr, True, None,
                             report=reading.report)
        hard = (reading.logit > 0).astype(np.uint8)  # blind detection decodes hard bits
        res = codec.detect(hard, None, fpr)
        decoded = None
        if res.detected:  # the exact (or nearly exact) code word: show what it says
            text = codec.decode_text(hard)
            decoded = text.text if text.ok else codec.decode_int(hard).value
        return Detection(res.detected, res.pvalue, res.num_matching, res.threshold, self.num_bits, fpr, True, decoded,
                         channel=reading.channel, report=reading.report)
