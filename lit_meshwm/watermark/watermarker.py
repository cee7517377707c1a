"""Watermark your own meshes in three lines (audioseal / videoseal style).

    import lit_meshwm
    wm = lit_meshwm.load()                                    # shipped card, card name, .yaml or .ckpt
    mesh_w = wm.embed(mesh, "ACME-0042", key="my secret")     # same type out as in
    print(wm.extract(mesh_w, key="my secret").message)        # 'ACME-0042'
    print(wm.detect(mesh_w, key="my secret", message="ACME-0042"))

**Budgets.** By default (``budget="invisible"``) the mark is written by the keyed, pose-invariant
spectral channel and the keyed coordinate lattice within an MRMS of 2.7e-4 of the bounding-box diagonal
(:mod:`lit_meshwm.watermark`), and read back only from those; the network sections below (proxy,
informed embedding, rotation search) describe ``budget="robust"``.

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
times. The network sees the surface merged by position (seams closed; :func:`merge_seams`, which keeps
apart coincident vertices that share an edge, as quantisation makes them) and every copy of a vertex
gets the same displacement, so seams never open.

**Any size** (linear cost). Up to ``proxy_threshold`` (default 5000) distinct vertices the network
runs on the mesh itself. Above it, it runs on a proxy of ``proxy_vertices`` (default 5000) vertices
made by :func:`lit_meshwm.geometry.coarsen.coarsen_mesh`: clusters of vertices chosen from the connectivity
alone (never the positions), each proxy vertex its cluster's mean. Extraction builds the proxy of the
(attacked) mesh the same way, so for every attack that moves vertices without re-meshing it reads the
very clusters the message was embedded on (a quadric decimation, used before, re-decimated the
watermarked mesh differently and read 0-2 % of the texts back without any attack on real meshes of
7k-50k vertices; ``docs/embedding.md``). The proxy's displacement field is carried to every vertex by
Shepard interpolation over its ``k`` nearest proxy vertices (``scipy.spatial.cKDTree``) and, below
``CLUSTER_THRESHOLD`` (200k) vertices, its kinks are taken out by the curvature repair
(:func:`lit_meshwm.watermark.refine.repair_curvature`); above it a uniform vertex clustering (grid cells for ~12 x
``proxy_vertices`` clusters) only shares the neighbour look-ups of the interpolation (cost).

**Informed embedding and the rotation search.** ``embed`` refines the embedder's displacement against
the extractor for ``refine`` steps (:mod:`lit_meshwm.watermark.refine`; ``refine=0``: one network pass, the
paper's), reads the watermarked mesh back as extraction will, and refines again while a bit reads wrong
(``refine_retries`` more rounds at most). ``extract`` and ``detect`` with a message also read the mesh in 52 slightly turned poses
(``rotation_search``; :func:`most_confident` picks the pose). ``docs/embedding.md`` has the measurements.

**Three channels.** Up to ``SPECTRAL_MAX_VERTICES`` merged vertices, the same channel bits are also
quantised into the mesh's smooth Laplacian spectral coefficients (:mod:`lit_meshwm.watermark.spectral`,
``spectral_step``), which read through the attacks that keep the connectivity (Gaussian noise of the
training strength above all); the network's displacement is refined on top, kept off that band. Last,
the vertex coordinates themselves are put on a fine lattice that carries the same bits
(:mod:`lit_meshwm.watermark.lattice`, ``lattice``; a step below a 1/4096 of the diagonal and a 1/64 of a short
edge): it reads through the attacks that leave most vertices where they were (a crop, a
simplification). Extraction reads the coordinate lattice first, when it is present (its own coherence
test); else the spectral channel, when its key-free lattice coherence is at least
``SPECTRAL_MIN_COHERENCE``; else the network (a turned, re-meshed or smoothed-and-cropped mesh).

**Messages** go through :class:`lit_meshwm.watermark.messages.MessageCodec` (extended Reed-Solomon over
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
import gc
import logging
import math
import os
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Literal, Optional, Sequence, Union

import numpy as np

from lit_meshwm.geometry.coarsen import cluster_mean, coarsen_mesh
from lit_meshwm.geometry.mesh import (
    MAX_SMOOTH_ITERATIONS,
    TRANSFER_NEIGHBOURS,
    cluster_vertices,
    compact,
    count_problems,
    drop_degenerate,
    merge_by_position,
    merge_seams,
    smooth_field,
    transfer_displacement,
    vertex_normals_np,
)
from lit_meshwm.errors import MeshWMError
from lit_meshwm.io.meshfile import MeshFile, export_mesh, read_mesh_file, scene_parts
from lit_meshwm.watermark.messages import Key, MessageCodec, MessageError, key_seed
from lit_meshwm.watermark import Budget, InvariantChannel, measure_distortion, resolve_budget

logger = logging.getLogger(__name__)

__all__ = [
    "CLUSTER_THRESHOLD",
    "DEFAULT_FPR",
    "DEFAULT_PROXY_THRESHOLD",
    "DEFAULT_PROXY_VERTICES",
    "Detection",
    "Extraction",
    "MeshInputError",
    "MeshWatermarker",
    "default_ecc_symbols",
    "load",
    "read_mesh_file",
]

DEFAULT_FPR = 1e-6
BUDGET_TRIES = 4  # rounds of 10 % smaller MRMS and normal-change shares for the invariant channel when both exceed
# Budgeted extraction claims a mark when either keyed channel is present: the lattice at coherence >= 6 (a
# ~N(0, 1) statistic over 7 step exponents: <= 7e-9) or the invariant channel at a family-wise p-value <=
# INVARIANT_FPR, so that together they stay within DEFAULT_FPR per read.
INVARIANT_FPR = 0.99e-6
MAX_CORRECTED_BITS = 2  # budgeted extraction reports a message only within this many corrected bits
FUSED_RMS = 4.0  # each budgeted channel's logits are scaled to this RMS before they are summed
DEFAULT_PROXY_THRESHOLD = 5000
DEFAULT_PROXY_VERTICES = 5000
DEFAULT_REFINE_STEPS = 100
DEFAULT_REFINE_RETRIES = 2
DEFAULT_PROXY_SMOOTHING = 1.0
DEFAULT_CURVATURE_REPAIR = 50
CLUSTER_THRESHOLD = 200_000
PROGRESS_THRESHOLD = 200_000
FEW_VERTICES = 100  # embed warns below this many merged vertices: 64 bits need more (an 8-vertex box reads none)
SINGLE_THREAD_VERTICES = 20_000
ROTATION_COARSE_DEG = (-10.0, 0.0, 10.0)
ROTATION_FINE_DEG = (-4.0, 0.0, 4.0)
POSE_MARGIN = 1.2
DEFAULT_SPECTRAL_STEP = 1.0
SPECTRAL_MAX_VERTICES = 60_000
SPECTRAL_MIN_COHERENCE = 4.0
# attacks that informed embedding also reads through extraction's own pipeline (``attack_views``):
# (family, strength, side) of lit_meshwm.attacks' Cropping / Simplification
ATTACK_VIEWS = (("crop", 0.8, False), ("crop", 0.8, True), ("simplification", 0.1, False),
                ("simplification", 0.3, False))

PathLike = Union[str, os.PathLike]
Message = Union[str, int, np.ndarray, Sequence[int]]


class MeshInputError(MeshWMError):
    """A mesh object (arrays, Trimesh, Data) that cannot be watermarked; one line naming the problem."""


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Extraction:
    """What :meth:`MeshWatermarker.extract` read.

    Attributes:
        message: The decoded text (``kind="text"``), integer (``"int"``) or payload bits (``"bits"``);
            ``None`` when no code word decoded cleanly.
        ok: A code word was found within the code's correction radius (see
            :class:`lit_meshwm.watermark.messages.DecodeResult`: beyond the radius a wrong word can still be
            found; use :meth:`MeshWatermarker.detect` to decide whether a mark is present).
        bits: Hard payload bits after key removal, shape ``(L,)`` uint8 (raw, uncorrected).
        confidence: Per-bit confidence ``|2 sigmoid(logit) - 1| = |tanh(logit / 2)|`` in ``[0, 1)``,
            shape ``(L,)``: 0 = a coin flip, near 1 = the extractor is sure.
        logits: Payload-domain logits (key removed: ``> 0`` means payload bit 1), shape ``(L,)``.
        num_bit_errors: Bits the decoder corrected (0 when not ``ok``).
        value: The packed integer of the code word (texts are packed integers too), or ``None``.
        chance: When ``ok``, how often random bits decode to *some* code word within that many bit
            corrections (:meth:`~lit_meshwm.watermark.messages.MessageCodec.blind_pvalue`): 1.5e-5 with none,
            1e-3 with one, 0.03 with two, for the default code. A large value means the text may be
            chance; :meth:`MeshWatermarker.detect` with the expected message is the ownership test
            (measured: 15-20 % of unmarked meshes decode to some text, none is detected).
        channel: What read the mesh: ``"lattice"`` (the coordinate lattice), ``"spectral"`` or
            ``"network"`` (``robust`` budget); ``"lattice"``, ``"invariant"`` or ``"lattice+invariant"``
            (the others); ``None``: no keyed channel was found (no watermark, ``message`` is ``None``).
    """

    message: Union[str, int, np.ndarray, None]
    ok: bool
    bits: np.ndarray
    confidence: np.ndarray
    logits: np.ndarray
    num_bit_errors: int = 0
    value: Optional[int] = None
    chance: Optional[float] = None
    channel: Optional[str] = None

    def to_dict(self) -> dict:
        """JSON-ready dict (bits as a 0/1 string)."""
        msg = self.message
        if isinstance(msg, np.ndarray):
            msg = "".join(map(str, msg.tolist()))
        return {
            "message": msg,
            "ok": bool(self.ok),
            "value": self.value,
            "num_bit_errors": int(self.num_bit_errors),
            "chance": self.chance,
            "channel": self.channel,
            "bits": "".join(map(str, self.bits.tolist())),
            "mean_confidence": float(self.confidence.mean()),
            "confidence": [round(float(c), 4) for c in self.confidence],
        }


@dataclass(frozen=True)
class Detection:
    """What :meth:`MeshWatermarker.detect` decided (``bool(detection)`` is ``detected``).

    Attributes:
        detected: ``pvalue <= fpr``.
        pvalue: Probability under H0 (unmarked mesh or another key) of a match at least this good:
            binomial tail with a message, union bound over all code words when blind.
        num_matching: Bits agreeing with the expected (or decoded) code word.
        threshold: Matching bits needed at ``fpr``.
        num_bits: ``L``.
        fpr: The false-positive rate the test ran at.
        blind: No message was given.
        message: The expected message, or (blind) the decoded text when a code word was found.
        poses: Poses the extractor read (the rotation search); ``pvalue`` and ``threshold`` are
            corrected for trying them all (union bound: ``pvalue = poses * tail``).
    """

    detected: bool
    pvalue: float
    num_matching: int
    threshold: int
    num_bits: int
    fpr: float
    blind: bool
    message: Union[str, int, None] = None
    poses: int = 1

    def __bool__(self) -> bool:
        return bool(self.detected)

    def to_dict(self) -> dict:
        return {
            "detected": bool(self.detected), "pvalue": float(self.pvalue), "num_matching": int(self.num_matching),
            "threshold": int(self.threshold), "num_bits": int(self.num_bits), "fpr": float(self.fpr),
            "blind": bool(self.blind), "poses": int(self.poses),
            "message": self.message if not isinstance(self.message, np.ndarray) else "".join(map(str, self.message)),
        }


# --------------------------------------------------------------------------------------------
# Geometry helpers (numpy; linear or n log n in the number of vertices)
# --------------------------------------------------------------------------------------------


@dataclass
class _NetMesh:
    """The mesh the network sees, and how to carry its displacement back to the full mesh.

    ``pos`` is in the full mesh's unit-cube frame (``(x - center) / scale``). ``mode == "direct"``:
    full vertex ``i`` is network vertex ``inverse[i]`` (-1: referenced by no face). ``"proxy"``:
    ``pos`` is the coarsened proxy; the field is interpolated at ``points`` (the merged vertices, faces
    ``point_faces``) and ``inverse`` maps full vertices to ``points``; ``clustered``: above
    ``CLUSTER_THRESHOLD`` vertices (no curvature repair, shared neighbour look-ups). On the proxy path
    ``pos``, ``faces`` and ``labels`` are ``None`` until the proxy is built (extraction builds it only
    when the network reads).
    """

    pos: Optional[np.ndarray]
    faces: Optional[np.ndarray]
    center: np.ndarray
    scale: float
    mode: str
    inverse: Optional[np.ndarray] = None
    points: Optional[np.ndarray] = None
    clustered: bool = False
    referenced: Optional[np.ndarray] = None
    point_faces: Optional[np.ndarray] = None
    rep: Optional[np.ndarray] = None
    labels: Optional[np.ndarray] = None
    look_ups: Optional[tuple] = None  # (anchors, anchor_of) of the clustered transfer, made once


class _Stages:
    """A tqdm bar over named stages on stderr (only for long work), and stage timings."""

    def __init__(self, total: int, enabled: bool, desc: str):
        self.timings: dict[str, float] = {}
        self._t = time.perf_counter()
        self._bar = None
        if enabled:
            from tqdm.auto import tqdm

            self._bar = tqdm(total=total, desc=desc, file=sys.stderr, leave=False,
                             bar_format="{desc}: {n_fmt}/{total_fmt} {postfix} [{elapsed}]")

    def step(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = self.timings.get(name, 0.0) + now - self._t  # a repeated stage adds up
        self._t = now
        if self._bar is not None and self._bar.n < self._bar.total:
            self._bar.set_postfix_str(name, refresh=False)
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


# --------------------------------------------------------------------------------------------
# Mesh files
# --------------------------------------------------------------------------------------------

# ---- OBJ: rewrite v / vn lines only -------------------------------------------------------

# ---- OFF: rewrite vertex lines -------------------------------------------------------------

# ---- PLY: rewrite the vertex element in place ----------------------------------------------

# --------------------------------------------------------------------------------------------
# The watermarker
# --------------------------------------------------------------------------------------------


def default_ecc_symbols(num_bits: int) -> int:
    """The codec's parity symbols for ``num_bits``: 4 (the 64-bit default) or fewer for short payloads."""
    from lit_meshwm.watermark.messages import _symbol_layout

    _, n, _ = _symbol_layout(int(num_bits))
    return max(0, min(4, n - 2))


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


def _lattice_salt(key: Key) -> int:
    """The coordinate lattice's salt for ``key`` (:func:`lit_meshwm.watermark.messages.key_seed`)."""
    return key_seed(key, "lattice")


def _is_path(x: Any) -> bool:
    return isinstance(x, (str, os.PathLike))


class MeshWatermarker:
    """A trained embedder/extractor pair behind a mesh-level API (see the module docstring).

    Args:
        embedder: :class:`lit_meshwm.models.MeshEmbedder` (eval mode is set here).
        extractor: :class:`lit_meshwm.models.MeshExtractor`.
        name: Model name (the card's).
        ecc_symbols: RS parity symbols of the codec (default: the card's, else
            :func:`default_ecc_symbols`).
        alphabet: Text alphabet (default: the codec's 40 characters).
        proxy_threshold: Above this many distinct vertices the network runs on a proxy.
        proxy_vertices: Proxy size (vertices).
        normalization: How a mesh is brought to the networks' unit-cube frame, at embedding and at
            extraction alike: ``"bbox"`` (bounding box centre and longest side, as the training data) or
            ``"moments"`` (vertex centroid and RMS radius, scaled so the RMS radius is
            ``moments_radius``): the moments barely move under the watermark itself, noise or rotation,
            while the bounding box follows the few extreme vertices.
        moments_radius: RMS radius of the network frame for ``"moments"`` (the card's: the mean over
            its training meshes).
        strength: Vertex RMS displacement in the network frame (unit cube) for models trained with a
            displacement budget (``displacement_rms``); default: the budget they were trained with.
            Higher is more robust and more visible.
        proxy_smoothing: On the proxy path, the carried displacement is smoothed over the full mesh for
            ``round(proxy_smoothing * vertices / proxy vertices)`` steps (at most 20; 0: off), see
            :func:`smooth_field`, when ``curvature_repair`` is 0. Less smoothing reads more bits after
            re-proxying and dents the surface more (measured in ``docs/embedding.md``).
        curvature_repair: On the proxy path (meshes of ``proxy_threshold`` to ``CLUSTER_THRESHOLD``
            vertices), this many Adam steps of :func:`lit_meshwm.watermark.refine.repair_curvature` on the full
            mesh take the kinks out of the carried displacement, in place of ``proxy_smoothing`` (0: off,
            smoothing instead). Above ``CLUSTER_THRESHOLD`` vertices neither runs (cost).
        refine: Informed embedding (:mod:`lit_meshwm.watermark.refine`): the embedder's displacement is refined
            against the extractor for this many Adam steps under the training attack layers, with the
            curvature penalty and the same vertex RMS budget; an ``int`` (steps; 0 = the embedder's
            output as is, the paper's pipeline), a ``dict`` of :class:`~lit_meshwm.watermark.refine.RefineConfig`
            fields or a ``RefineConfig``. Costs ``steps`` forward/backward passes of the extractor.
        refine_retries: After refinement, the watermarked mesh is read back as extraction reads it (one
            pose, same merge and proxy clusters); while a bit reads wrong, up to this many more rounds of
            ``refine`` steps run from where the last stopped (new attack draws, the same budget). Most
            meshes read right after the first round and pay one network pass.
        rotation_search: Extraction reads the mesh in 53 poses (rotations of up to ~14 degrees per
            axis about its centroid) and keeps the most confident one if it is clearly more confident
            than the mesh as given (:func:`most_confident`); detection with a message
            takes the best-matching pose and corrects its p-value for the 53 tries (union bound).
            Blind detection reads the mesh as given. ``False``: one pose (53x cheaper).
        attack_views: Informed embedding also reads the mesh, in turn with the attack layers, as
            extraction would read it after each attack of ``ATTACK_VIEWS`` (cropping to 80 % from
            either side, 10 and 30 % simplification): the unwatermarked mesh attacked, merged and (on
            the proxy path) re-coarsened from scratch, as :class:`lit_meshwm.watermark.refine.LinearView`\ s
            whose positions follow the displacement through the vertices each one was made of. Not
            above ``CLUSTER_THRESHOLD`` vertices (cost). ``False``: the attack layers alone.
        spectral_step: The second channel (:mod:`lit_meshwm.watermark.spectral`): the same channel bits are also
            written, by quantisation, into the mesh's smoothest Laplacian spectral coefficients, with this
            quantisation step (0: off). It reads through the attacks that keep the connectivity (Gaussian
            noise of the training strength above all, which the network does not read), costs one sparse
            eigensolve at embedding and at extraction, and adds a smooth displacement of vertex RMS about
            ``0.3 spectral_step sqrt(L / (12 N))`` in the unit cube on ``N`` merged vertices (measured
            0.007-0.045 at step 1 on 16 meshes of 550-15k vertices; more on small and round ones). Merged
            meshes of up to ``SPECTRAL_MAX_VERTICES`` vertices. Extraction reads it, when the coordinate
            lattice is not there, if its key-free lattice coherence is at least ``SPECTRAL_MIN_COHERENCE``.
        lattice: The third channel (:mod:`lit_meshwm.watermark.lattice`): the watermarked vertices' coordinates,
            in the mesh's units, are put on a lattice of step ``2^k`` (below a 1/4096 of the diagonal and
            a 1/64 of the 10th-percentile edge) whose half-step offsets carry the channel bits.
            It reads through cropping and simplification (the vertices they keep are where they were),
            adds a vertex RMS of about half a step (1.4e-4 in the unit cube and l_cur 3.5e-4 on the
            810-vertex hand, 2e-5 and 1.5e-4 on the 50k-vertex skull) and costs about 0.1 s per 100k
            vertices to write or read. Extraction reads it first; ``False``: off.
        budget: The distortion budget (:mod:`lit_meshwm.watermark.budget`): ``"invisible"`` (default,
            MRMS 2.7e-4 of the diagonal), ``"balanced"`` (1e-3) or an MRMS fraction write the mark with the
            keyed pose-invariant spectral channel (:mod:`lit_meshwm.watermark.invariant`) and the keyed
            lattice, within the budget, and read only those two; ``"robust"`` is the network pipeline
            above (network, spectral channel, lattice), robust to cropping and remeshing but visible.
            Extraction must use the budget family the mark was written with (invisible, balanced and
            numeric budgets read each other).
        device: Torch device of the networks (``"cpu"``, ``"cuda"``).

    Attributes:
        embedder, extractor: The networks, for tensor-level use (``pos (N, 3)``, ``edge_index (2, E)``).
        num_bits: Payload length ``L``.
        last_timings: Seconds per stage of the last embed / extract call.
    """

    def __init__(
        self,
        embedder,
        extractor,
        name: str = "model",
        ecc_symbols: Optional[int] = None,
        alphabet: Optional[str] = None,
        proxy_threshold: int = DEFAULT_PROXY_THRESHOLD,
        proxy_vertices: int = DEFAULT_PROXY_VERTICES,
        normalization: str = "bbox",
        moments_radius: float = 0.3,
        strength: Optional[float] = None,
        proxy_smoothing: float = DEFAULT_PROXY_SMOOTHING,
        curvature_repair: int = DEFAULT_CURVATURE_REPAIR,
        refine: Union[int, dict, "RefineConfig"] = DEFAULT_REFINE_STEPS,
        refine_retries: int = DEFAULT_REFINE_RETRIES,
        rotation_search: bool = True,
        attack_views: bool = True,
        spectral_step: float = DEFAULT_SPECTRAL_STEP,
        lattice: bool = True,
        budget: Union[str, float, Budget, None] = "invisible",
        device: Any = "cpu",
    ):
        if callable(embedder) and not hasattr(embedder, "num_bits"):  # load(): the networks are built on first use
            if extractor is None or isinstance(extractor, bool) or not isinstance(extractor, (int, np.integer)):
                raise MeshWMError("a network builder needs num_bits as the second argument")
            self._build, self._nets, self.num_bits = embedder, None, int(extractor)
        else:
            if int(embedder.num_bits) != int(extractor.num_bits):
                raise MeshWMError(f"embedder has {embedder.num_bits} bits, extractor {extractor.num_bits}")
            self._build, self._nets, self.num_bits = None, (embedder, extractor), int(embedder.num_bits)
        self._device_spec, self._device = device, None
        if self._nets is not None:
            self._nets = tuple(net.to(self.device).eval() for net in self._nets)
        self.name = name
        self.ecc_symbols = default_ecc_symbols(self.num_bits) if ecc_symbols is None else int(ecc_symbols)
        self.alphabet = alphabet
        if int(proxy_vertices) < 4 or int(proxy_threshold) < int(proxy_vertices):
            raise MeshWMError(f"need 4 <= proxy_vertices <= proxy_threshold, got {proxy_vertices}, {proxy_threshold}")
        self.proxy_threshold, self.proxy_vertices = int(proxy_threshold), int(proxy_vertices)
        if not float(proxy_smoothing) >= 0:
            raise MeshWMError(f"proxy_smoothing must be >= 0, got {proxy_smoothing}")
        self.proxy_smoothing = float(proxy_smoothing)
        if isinstance(curvature_repair, bool) or not isinstance(curvature_repair, (int, np.integer)) \
                or curvature_repair < 0:
            raise MeshWMError(f"curvature_repair must be a number of steps >= 0, got {curvature_repair!r}")
        self.curvature_repair = int(curvature_repair)
        if normalization not in ("bbox", "moments") or not float(moments_radius) > 0:
            raise MeshWMError(f"normalization must be 'bbox' or 'moments' (moments_radius > 0), got {normalization!r}")
        self.normalization, self.moments_radius = normalization, float(moments_radius)
        if strength is not None:  # (builds the networks: the robust pipeline's setting)
            if getattr(self.embedder, "displacement_rms", None) is None:
                raise MeshWMError(f"strength: {name} was trained without a displacement budget, so it has no "
                                  "strength to set")
            if not (float(strength) > 0 and math.isfinite(float(strength))):
                raise MeshWMError(f"strength: expected a positive vertex RMS in the unit cube, got {strength!r} "
                                  f"({name}'s default is {float(self.embedder.displacement_rms):g})")
            self.embedder.displacement_rms = float(strength)
        if isinstance(refine, (int, np.integer)) and not isinstance(refine, bool):
            if int(refine) < 0:
                raise MeshWMError(f"refine: need steps >= 0, got {refine}")
            self._refine: Any = int(refine)  # a RefineConfig on first use (it needs torch)
        else:
            self._refine = refine
            self.refine  # noqa: B018 - validate a dict or RefineConfig now
        if isinstance(refine_retries, bool) or not isinstance(refine_retries, (int, np.integer)) or refine_retries < 0:
            raise MeshWMError(f"refine_retries must be a number of rounds >= 0, got {refine_retries!r}")
        self.refine_retries = int(refine_retries)
        self.rotation_search = bool(rotation_search)
        self.attack_views = bool(attack_views)
        if not float(spectral_step) >= 0:
            raise MeshWMError(f"spectral_step must be >= 0 (0: off), got {spectral_step!r}")
        from lit_meshwm.watermark.spectral import SpectralChannel

        self.spectral = SpectralChannel(self.num_bits, float(spectral_step)) if float(spectral_step) > 0 else None
        from lit_meshwm.watermark.lattice import LatticeChannel

        self.lattice = LatticeChannel(self.num_bits) if bool(lattice) else None
        try:
            self.budget = resolve_budget(budget)
        except ValueError as exc:
            raise MeshWMError(str(exc)) from None
        self.invariant = InvariantChannel(self.num_bits)
        self.last_distortion: Optional[dict] = None
        self._basis_cache: Optional[tuple[bytes, Any]] = None
        self._attacks_on_device: Optional[list] = None
        self.last_timings: dict[str, float] = {}
        self.codec()  # validate the codec settings now

    # The robust pipeline's torch parts, made on first use: the budgeted (default) pipeline reads and
    # writes with numpy and scipy alone, so a command line that embeds invisibly never imports torch.
    @property
    def device(self):
        """Torch device of the networks."""
        if self._device is None:
            import torch

            self._device = torch.device(self._device_spec)
        return self._device

    def _networks(self) -> tuple:
        if self._nets is None:
            embedder, extractor = self._build()
            if int(embedder.num_bits) != self.num_bits or int(extractor.num_bits) != self.num_bits:
                raise MeshWMError(f"{self.name}: the networks have {embedder.num_bits}/{extractor.num_bits} bits, "
                                  f"the card {self.num_bits}")
            self._nets = (embedder.to(self.device).eval(), extractor.to(self.device).eval())
        return self._nets

    @property
    def embedder(self):
        """The embedding network (tensor level: ``pos (N, 3)``, ``edge_index (2, E)``, message)."""
        return self._networks()[0]

    @property
    def extractor(self):
        """The extraction network."""
        return self._networks()[1]

    @property
    def refine(self):
        """The informed-embedding settings (:class:`lit_meshwm.watermark.refine.RefineConfig`)."""
        from lit_meshwm.watermark.refine import RefineConfig

        if not isinstance(self._refine, RefineConfig):
            try:
                if isinstance(self._refine, dict):
                    self._refine = RefineConfig(**self._refine)
                elif isinstance(self._refine, int):
                    self._refine = RefineConfig(steps=self._refine)
                else:
                    raise ValueError(f"refine: expected steps (int), a dict or a RefineConfig, got {self._refine!r}")
            except (TypeError, ValueError) as exc:
                text = str(exc)
                raise MeshWMError(text if text.startswith("refine") else f"refine: {text}") from None
        return self._refine

    @property
    def refine_steps(self) -> int:
        """Informed-embedding steps (without building the settings object)."""
        return self._refine if isinstance(self._refine, int) else int(self.refine.steps)

    @property
    def _refine_attacks(self) -> list:
        if self._attacks_on_device is None:
            from lit_meshwm.attacks import paper_attacks

            self._attacks_on_device = [a.to(self.device) for a in paper_attacks()]
        return self._attacks_on_device

    def _net_frame(self, pos):
        from lit_meshwm.watermark.refine import bbox_frame, moments_frame

        return bbox_frame(pos) if self.normalization == "bbox" else moments_frame(self.moments_radius)(pos)

    def __repr__(self) -> str:
        return (f"MeshWatermarker(name={self.name!r}, num_bits={self.num_bits}, ecc_symbols={self.ecc_symbols}, "
                f"proxy_threshold={self.proxy_threshold}, proxy_vertices={self.proxy_vertices}, "
                f"proxy_smoothing={self.proxy_smoothing:g}, curvature_repair={self.curvature_repair}, "
                f"normalization={self.normalization!r}, "
                f"refine_steps={self.refine_steps}, refine_retries={self.refine_retries}, "
                f"rotation_search={self.rotation_search}, attack_views={self.attack_views}, device={self.device})")

    # ---- messages -------------------------------------------------------------------------

    def codec(self, key: Key = None) -> MessageCodec:
        """The :class:`MessageCodec` for this model's payload and ``key``."""
        kwargs = {} if self.alphabet is None else {"alphabet": self.alphabet}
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

    # ---- mesh normalisation -----------------------------------------------------------------

    @staticmethod
    def _check_arrays(vertices: Any, faces: Any, what: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
        try:
            v = np.asarray(vertices, dtype=np.float64)
            f = np.asarray(faces)
        except (TypeError, ValueError):
            raise MeshInputError(f"{what}: vertices and faces must be numeric arrays") from None
        if v.ndim != 2 or v.shape[1] != 3:
            raise MeshInputError(f"{what}: vertices must have shape (V, 3), got {v.shape}")
        if f.size == 0:
            raise MeshInputError(f"{what}: no faces (a point cloud cannot be watermarked as a mesh)")
        if f.ndim != 2 or f.shape[1] != 3:
            raise MeshInputError(f"{what}: faces must be triangles of shape (F, 3), got {f.shape}")
        if not np.issubdtype(f.dtype, np.integer):
            if not np.all(np.mod(f, 1) == 0):
                raise MeshInputError(f"{what}: faces must be integer vertex indices")
        f = f.astype(np.int64)
        if len(v) < 4:
            raise MeshInputError(f"{what}: only {len(v)} vertices (need at least 4)")
        if not np.isfinite(v).all():
            raise MeshInputError(f"{what}: NaN or infinite vertex coordinates")
        if f.min() < 0 or f.max() >= len(v):
            raise MeshInputError(f"{what}: face indices out of range 0..{len(v) - 1}")
        return v, f

    def _frame(self, vertices: np.ndarray, referenced: np.ndarray) -> tuple[np.ndarray, float]:
        """``(center, scale)``: the network sees ``(vertices - center) / scale``."""
        used = vertices[referenced]
        if self.normalization == "moments":
            center = used.mean(0)
            scale = float(np.sqrt(((used - center) ** 2).sum(1).mean())) / self.moments_radius
        else:
            lo, hi = used.min(0), used.max(0)
            center, scale = (lo + hi) / 2, float((hi - lo).max())
        if not scale > 0 or not math.isfinite(scale):
            raise MeshInputError("mesh: all vertices coincide (zero-size bounding box)")
        return center, scale

    def _net_mesh(self, vertices: np.ndarray, faces: np.ndarray, stages: _Stages, warn: bool = True,
                  proxy: bool = True, doing: str = "watermarking", notes: Optional[list] = None) -> _NetMesh:
        """What the network reads of a mesh (see :class:`_NetMesh`). ``proxy=False``: above the proxy
        threshold, leave ``pos`` / ``faces`` / ``labels`` unset until :meth:`_with_proxy` (the other
        channels read the merged mesh only)."""
        referenced = np.zeros(len(vertices), dtype=bool)
        referenced[faces.ravel()] = True
        center, scale = self._frame(vertices, referenced)
        x = (vertices - center) / scale  # (V, 3) unit cube
        merged, inverse = merge_seams(x, faces)
        mfaces = inverse[faces]
        good = drop_degenerate(mfaces)
        if len(good) == 0:
            raise MeshInputError("mesh: every face is degenerate (repeated vertices)")
        clustered = len(merged) > CLUSTER_THRESHOLD
        zero_area, non_manifold = (0, 0) if clustered else count_problems(merged, good)  # (cost above it)
        num_bad = len(mfaces) - len(good) + zero_area
        if warn and (num_bad or non_manifold):
            note = (f"mesh has {num_bad} degenerate faces and {non_manifold} non-manifold edges: {doing} anyway "
                    "(degenerate faces are ignored; robustness may suffer)")
            if notes is None:
                logger.warning(note)
            else:
                notes.append(note)
        pos, mfaces, new_id = compact(merged, good)
        if len(pos) < 4:
            raise MeshInputError(f"mesh: only {len(pos)} distinct vertices in faces (need at least 4)")
        first = np.full(len(merged), np.iinfo(np.int64).max)
        np.minimum.at(first, inverse, np.arange(len(inverse)))  # each merged vertex's index in the input
        inverse = new_id[inverse]  # full vertex -> compacted merged vertex (-1: in no face)
        stages.step("merge")
        rep = first[new_id >= 0]  # a full vertex of each network (merged) vertex
        if len(pos) <= self.proxy_threshold:
            return _NetMesh(pos, mfaces, center, scale, "direct", inverse=inverse, referenced=referenced, rep=rep)
        net = _NetMesh(None, None, center, scale, "proxy", inverse=inverse, points=pos, referenced=referenced,
                       point_faces=mfaces, clustered=clustered, rep=rep)
        return self._with_proxy(net, stages) if proxy else net

    def _with_proxy(self, net: _NetMesh, stages: _Stages) -> _NetMesh:
        """``net`` with its proxy built (:func:`lit_meshwm.geometry.coarsen.coarsen_mesh`), when it has none yet."""
        if net.mode == "proxy" and net.pos is None:
            net.pos, net.faces, net.labels = coarsen_mesh(net.points, net.point_faces, self.proxy_vertices,
                                                          order=net.rep)
            stages.step("proxy")
        return net

    @contextmanager
    def _threads_for(self, num_vertices: int) -> Iterator[None]:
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

    def _tensors(self, net: _NetMesh):
        import torch

        from lit_meshwm.geometry import edges_from_faces

        pos = torch.as_tensor(net.pos, dtype=torch.float32, device=self.device)  # (n, 3)
        face = torch.as_tensor(net.faces.T.copy(), dtype=torch.long, device=self.device)  # (3, m)
        return pos, face, edges_from_faces(face, pos.size(0))  # (2, E)

    def _stages(self, num_vertices: int, progress: Optional[bool], total: int, desc: str) -> _Stages:
        enabled = progress if progress is not None else num_vertices >= PROGRESS_THRESHOLD
        return _Stages(total, bool(enabled), desc)

    # ---- low level: arrays and channel bits -------------------------------------------------

    def embed_bits(self, vertices: Any, faces: Any, bits: Any, progress: Optional[bool] = None, *,
                   key: Key = None) -> np.ndarray:
        """Embed channel bits (no codec) into ``(V, 3)`` vertices; returns ``(V, 3)`` float64.

        Args:
            vertices: ``(V, 3)``, any scale and position; faces ``(F, 3)``.
            bits: ``(L,)`` 0/1 channel bits (e.g. from :meth:`encode_message`).
            progress: tqdm on stderr (default: for meshes of 200k+ vertices).
            key: The key the keyed channels draw their carriers from (``None``: public ones).

        The distortion of the result (:func:`lit_meshwm.watermark.measure_distortion`) is in
        ``last_distortion``.
        """
        v, f = self._check_arrays(vertices, faces)
        bits = np.asarray(bits).reshape(-1)
        if bits.shape != (self.num_bits,) or not np.isin(bits, (0, 1)).all():
            raise MessageError(f"bits: expected {self.num_bits} values in {{0, 1}}, got shape {bits.shape}")
        if self.budget.invisible_channels:
            out = self._embed_budgeted(v, f, bits, key, progress)
        else:
            out = self._embed_robust(v, f, bits, key, progress)
        self.last_distortion = measure_distortion(v, out, f)
        return out

    def _embed_budgeted(self, v: np.ndarray, f: np.ndarray, bits: np.ndarray, key: Key,
                        progress: Optional[bool]) -> np.ndarray:
        """The budgeted channels: the pose-invariant spectral channel within the budget less the
        lattice's share, then the lattice."""
        stages = self._stages(len(v), progress, 2, f"embed {len(v)} vertices")
        try:
            notes: list = []  # warnings, logged once the mark is known to read back (a refusal is one line)
            net = self._net_mesh(v, f, stages, proxy=False, notes=notes)
            x, faces = v[net.rep], self._merged_faces(net)  # merged vertices, the input's units
            diag = float(np.linalg.norm(x.max(0) - x.min(0)))
            if len(x) < FEW_VERTICES:
                notes.append(f"mesh has only {len(x)} distinct vertices: {self.num_bits} bits may not read back")
            share = float(self.budget.mrms)
            k = None if self.lattice is None else self.lattice.exponent(x, faces)
            if k is not None:  # the lattice's RMS (a uniform error of one step at most) comes off the budget
                share = math.sqrt(max(share**2 - (2.0**k / math.sqrt(12.0) / diag) ** 2, (share / 2) ** 2))
            cap = float(self.budget.max_normal_deg)
            for _ in range(BUDGET_TRIES):  # both channels together must fit: smaller shares if they do not
                part = dataclasses.replace(self.budget, mrms=share, max_normal_deg=cap)
                found = self.invariant.embed(x, faces, bits, key, part, diag)
                out = v.copy()
                if found is not None:
                    inside = net.inverse >= 0
                    out[inside] = (x + found[0])[net.inverse[inside]]
                on_lattice = self._lattice_embed(net, out, bits, key)
                total = measure_distortion(x, out[net.rep], faces, diag)
                if found is None or (total["mrms_diag"] <= self.budget.mrms and total["flipped"] == 0
                                     and total["ndev_p99"] <= self.budget.max_normal_deg):
                    break
                share, cap = 0.9 * share, 0.9 * cap
            stages.step("channels")
            if found is None:
                notes.append("mesh: the pose-invariant channel could not be written (too few vertices or more than "
                             "100k, a spectrum without a stable frame, or no step within the budget): only the "
                             "coordinate lattice carries the mark, and it does not survive rotation or noise")
        finally:
            stages.close()
        self.last_timings = {**stages.timings, "mode": "budgeted", "budget": self.budget.name,
                             "invariant_channel": found is not None,
                             "invariant_step": None if found is None else found[1], "lattice_channel": on_lattice}
        if found is None and not on_lattice:
            raise MeshInputError("mesh: no channel can carry the mark within the budget (too few distinct "
                                 "vertices, or a degenerate spectrum): nothing written")
        timings, t0 = self.last_timings, time.perf_counter()
        back = self._read_budgeted(out, f, key, False, warn=False)  # as extraction will (the layout is cached)
        self.last_timings = {**timings, "read_back": time.perf_counter() - t0}
        wrong = int(((back > 0) != bits.astype(bool)).sum())
        if wrong:
            raise MeshInputError(f"mesh: the mark does not read back from the watermarked mesh ({wrong} of "
                                 f"{self.num_bits} bits wrong: too few distinct vertices, or degenerate faces): "
                                 "nothing written")
        for note in notes:
            logger.warning(note)
        return out

    def _embed_robust(self, v: np.ndarray, f: np.ndarray, bits: np.ndarray, key: Key,
                      progress: Optional[bool]) -> np.ndarray:
        """The ``robust`` budget: network with informed embedding, spectral channel, lattice."""
        import torch

        from lit_meshwm.watermark.refine import refine_displacement

        stages = self._stages(len(v), progress, 8, f"embed {len(v)} vertices")
        try:
            net = self._net_mesh(v, f, stages)
            merged = len(net.pos) if net.mode == "direct" else len(net.points)
            if merged < FEW_VERTICES:
                logger.warning("mesh has only %d distinct vertices: %d bits may not read back (the text came back "
                               "on a 162-vertex sphere, not on a 42-vertex one)", merged, self.num_bits)
            msg = torch.as_tensor(bits, dtype=torch.float32, device=self.device).view(1, -1)  # (1, L)
            with self._threads_for(len(net.pos)):
                pos, face, edge_index = self._tensors(net)
                with torch.no_grad():
                    disp_t = self.embedder(pos, edge_index, msg) - pos  # (n, 3)
                stages.step("network")
                budget = float(disp_t.pow(2).sum(-1).mean().sqrt())
                views = self._attack_views(net) if self.refine.steps else []
                spectral = self._spectral_basis(net)
                mark, project, base = None, None, pos
                if spectral is not None:  # the spectral channel first; the network's part is kept off its band
                    points, basis = spectral
                    mark = self.spectral.embed(points, basis, bits)  # (P, 3)
                    band = basis.vectors  # (P, K)
                    net_band = band if net.mode == "direct" else np.linalg.qr(cluster_mean(band, net.labels))[0]
                    band_t = torch.as_tensor(net_band, dtype=pos.dtype, device=self.device)  # (n, K) orthonormal
                    project = lambda d: d - band_t @ (band_t.T @ d)  # noqa: E731
                    disp_t = project(disp_t)
                    net_mark = mark if net.mode == "direct" else cluster_mean(mark, net.labels)
                    base = pos + torch.as_tensor(net_mark, dtype=pos.dtype, device=self.device)
                stages.step("spectral")
                rounds = 0
                while True:
                    if self.refine.steps:
                        config = dataclasses.replace(self.refine, seed=self.refine.seed + rounds)
                        disp_t = refine_displacement(self.extractor, base, face, edge_index, msg, disp_t,
                                                     self._refine_attacks, config, frame=self._net_frame,
                                                     budget=budget, views=views, project=project, reference=pos)
                        stages.step("refine")
                    field = self._carry(net, disp_t.double().cpu().numpy(), mark)  # (P, 3) merged vertices
                    if mark is not None:
                        field = mark + field - band @ (band.T @ field)
                    out = v + self._to_full(net, field) * net.scale  # (V, 3) input's units
                    stages.step("transfer")
                    if not self.refine.steps or rounds >= self.refine_retries:
                        break
                    wrong = int(((self._read_back(net, out, edge_index) > 0) != bits.astype(bool)).sum())
                    if wrong == 0:
                        break
                    rounds += 1
                on_lattice = self._lattice_embed(net, out, bits, key)
                stages.step("lattice")
        finally:
            stages.close()
        self.last_timings = {**stages.timings, "mode": net.mode, "network_vertices": len(net.pos),
                             "refine_rounds": rounds + 1 if self.refine.steps else 0,
                             "spectral_channel": mark is not None, "lattice_channel": on_lattice, "budget": "robust"}
        return out

    @staticmethod
    def _merged_faces(net: _NetMesh) -> np.ndarray:
        """Faces ``(F, 3)`` of the merged vertices (``v[net.rep]``)."""
        return net.faces if net.mode == "direct" else net.point_faces

    def _lattice_embed(self, net: _NetMesh, out: np.ndarray, bits: np.ndarray, key: Key) -> bool:
        """Put the watermarked vertices ``out (V, 3)`` (in place, the input's units) on the coordinate
        lattice of ``bits`` under ``key``; whether it was written (off, or no usable step: not)."""
        if self.lattice is None:
            return False
        moved = self.lattice.embed(out[net.rep], self._merged_faces(net), bits, _lattice_salt(key))  # (P, 3)
        if moved is None:
            return False
        inside = net.inverse >= 0
        out[inside] = moved[net.inverse[inside]]  # seam copies: one merged vertex, one position
        return True

    def _attack_views(self, net: _NetMesh) -> list:
        """:class:`lit_meshwm.watermark.refine.LinearView` of each ``ATTACK_VIEWS`` attack (see ``attack_views``).

        The attack acts on the merged full mesh (unit cube, unwatermarked); :meth:`_net_mesh` then builds
        what extraction reads of the result (its own frame, merge and proxy). A view position moves
        with the mean displacement of the input vertices it was made of: an attacked vertex with those
        kept or collapsed into it, a proxy vertex with its cluster's, a full vertex with its proxy
        cluster's (the carried field, to first order)."""
        import scipy.sparse as sp
        import torch

        from lit_meshwm.attacks.crop import crop_mask
        from lit_meshwm.attacks.topology import simplify_with_map
        from lit_meshwm.geometry import edges_from_faces
        from lit_meshwm.watermark.refine import LinearView

        if not self.attack_views or net.clustered:
            return []
        proxy = net.mode == "proxy"
        x, fx = (net.points, net.point_faces) if proxy else (net.pos, net.faces)  # (P, 3), (F, 3)
        x = np.round(x, 6)  # the same views in any frame: ties in the crop and the collapses break alike
        n_x, n = len(x), len(net.pos)

        def averaging(rows: np.ndarray, cols: np.ndarray, shape: tuple) -> "sp.csr_matrix":
            """Row-normalised 0/1 matrix: each row the mean of its columns."""
            counts = np.bincount(rows, minlength=shape[0]).clip(min=1)
            return sp.csr_matrix((1.0 / counts[rows], (rows, cols)), shape=shape)

        to_net = averaging(np.arange(n_x), net.labels if proxy else np.arange(n_x), (n_x, n))  # (P, n)
        pos = torch.as_tensor(net.pos, dtype=torch.float32, device=self.device)
        views = []
        for family, strength, side in ATTACK_VIEWS:
            if family == "crop":
                keep = crop_mask(torch.as_tensor(x), strength, side).numpy()
                new_id = np.cumsum(keep) - 1
                xa, fa = x[keep], new_id[fx[keep[fx].all(1)]]
                made_of = averaging(np.arange(len(xa)), np.flatnonzero(keep), (len(xa), n_x))
            else:
                xa, fa, mapping = simplify_with_map(x, fx, strength)
                if len(xa) < 4 or (mapping < 0).any():  # a mesh too small or too broken to simplify
                    continue
                made_of = averaging(mapping, np.arange(n_x), (len(xa), n_x))
            try:  # quiet: its mesh warnings are the input's, already given
                read = self._net_mesh(xa, fa, _Stages(0, False, ""), warn=False)
            except MeshInputError:
                continue
            used = np.flatnonzero(read.inverse >= 0)  # attacked vertices in a face
            member = read.inverse[used]
            if read.mode == "proxy":
                member = read.labels[member]
            jac = averaging(member, used, (len(read.pos), len(xa))) @ made_of @ to_net / read.scale  # (M, n)
            jac = jac.tocoo()
            views.append(LinearView(
                pos, torch.as_tensor(read.pos, dtype=torch.float32, device=self.device),
                torch.sparse_coo_tensor(np.vstack([jac.row, jac.col]), jac.data, jac.shape,
                                        dtype=torch.float32, device=self.device, check_invariants=False).coalesce(),
                edges_from_faces(torch.as_tensor(read.faces.T.copy(), device=self.device), len(read.pos))))
        return views

    def _spectral_mesh(self, net: _NetMesh) -> Optional[tuple[np.ndarray, np.ndarray]]:
        """``(vertices (P, 3), faces)`` the spectral channel works on: the merged mesh in the network
        frame (direct: the network mesh; proxy: the full merged mesh), or ``None`` (channel off, or more
        than ``SPECTRAL_MAX_VERTICES`` vertices)."""
        if self.spectral is None:
            return None
        x, f = (net.pos, net.faces) if net.mode == "direct" else (net.points, net.point_faces)
        return (x, f) if len(x) <= SPECTRAL_MAX_VERTICES else None

    def _laplacian_basis(self, faces: np.ndarray, num_vertices: int):
        """The spectral basis of a connectivity, remembered for the last one (extract then detect, or a
        mesh read after attacks that move vertices only, solve once)."""
        import hashlib

        key = hashlib.sha1(np.ascontiguousarray(faces, dtype=np.int64).tobytes() + str(num_vertices).encode()).digest()
        if self._basis_cache is None or self._basis_cache[0] != key:
            self._basis_cache = (key, self.spectral.basis(faces, num_vertices))
        return self._basis_cache[1]

    def _spectral_basis(self, net: _NetMesh):
        """``(vertices (P, 3), basis)`` of the mesh the spectral channel writes into, or ``None`` (off, too
        large, or a spectrum without a usable layout)."""
        mesh = self._spectral_mesh(net)
        if mesh is None:
            return None
        basis = self._laplacian_basis(mesh[1], len(mesh[0]))
        return (mesh[0], basis) if self.spectral.layout(basis) is not None else None

    def _spectral_read(self, net: _NetMesh) -> Optional[tuple[np.ndarray, float]]:
        """``(logits (L,), coherence)`` of the spectral channel, or ``None`` (off, too large, no layout)."""
        mesh = self._spectral_mesh(net)
        if mesh is None:
            return None
        return self.spectral.read(mesh[0], self._laplacian_basis(mesh[1], len(mesh[0])))

    def _read_back(self, net: _NetMesh, out: np.ndarray, edge_index) -> np.ndarray:
        """Logits ``(L,)`` of the watermarked mesh ``out (V, 3)`` read as :meth:`extract_logits` reads it
        in one pose (its own frame; the merge and the proxy clusters of ``net``, which it shares)."""
        import torch

        center, scale = self._frame(out, net.referenced)
        x = (out[net.rep] - center) / scale  # (P, 3) the network (merged) vertices
        pos = x if net.mode == "direct" else cluster_mean(x, net.labels)
        with torch.inference_mode():
            return self.extractor(torch.as_tensor(pos, dtype=torch.float32, device=self.device),
                                  edge_index).reshape(-1).double().cpu().numpy()

    def _carry(self, net: _NetMesh, disp: np.ndarray, offset: Optional[np.ndarray] = None) -> np.ndarray:
        """The network mesh's displacement ``(n, 3)`` carried to the merged vertices ``(P, 3)`` (the
        network mesh itself when direct, ``points`` on the proxy path); :meth:`_to_full` takes it on to
        every input vertex. ``offset (P, 3)``: the spectral mark, whose curvature change the repair also
        offsets."""
        if net.mode == "direct":
            return disp
        if not net.clustered:
            field = transfer_displacement(net.points, net.pos, disp)  # (P, 3) at the merged vertices
            if self.curvature_repair:
                return self._repair(net.points, net.point_faces, field, offset)
            return smooth_field(field, net.point_faces, round(self.proxy_smoothing * len(net.points) / len(net.pos)))
        if net.look_ups is None:  # neighbour sets looked up once per grid cluster of ~12 x proxy_vertices
            target = min(12 * self.proxy_vertices, max(len(net.points) // 4, self.proxy_vertices))
            anchors, _, anchor_of = cluster_vertices(net.points, net.point_faces, target)
            net.look_ups = (anchors, anchor_of)
        return transfer_displacement(net.points, net.pos, disp, anchors=net.look_ups[0], anchor_of=net.look_ups[1])

    @staticmethod
    def _to_full(net: _NetMesh, field: np.ndarray) -> np.ndarray:
        """A field on the merged vertices ``(P, 3)`` at every input vertex ``(V, 3)`` (0 where in no face)."""
        full = np.where((net.inverse >= 0)[:, None], field[np.maximum(net.inverse, 0)], 0.0)  # (V, 3)
        full[~net.referenced] = 0.0
        return full

    def _repair(self, points: np.ndarray, faces: np.ndarray, field: np.ndarray,
                offset: Optional[np.ndarray] = None) -> np.ndarray:
        """:func:`lit_meshwm.watermark.refine.repair_curvature` of a field ``(P, 3)`` on the mesh ``(points, faces)``."""
        import torch

        from lit_meshwm.geometry import edges_from_faces
        from lit_meshwm.watermark.refine import repair_curvature

        pos = torch.as_tensor(np.asarray(points, dtype=np.float64), device=self.device)
        face = torch.as_tensor(np.asarray(faces, dtype=np.int64).T.copy(), device=self.device)
        with self._threads_for(len(points)):
            out = repair_curvature(pos, face, edges_from_faces(face, len(points)),
                                   torch.as_tensor(field, dtype=torch.float64, device=self.device),
                                   steps=self.curvature_repair,
                                   offset=None if offset is None else torch.as_tensor(offset, dtype=torch.float64,
                                                                                      device=self.device))
        return out.cpu().numpy()

    def extract_logits(self, vertices: Any, faces: Any, progress: Optional[bool] = None, *,
                       search: Optional[bool] = None, poses: bool = False, key: Key = None,
                       gated: bool = True) -> np.ndarray:
        """Channel logits ``(L,)`` float64 (``> 0`` = bit 1; no codec) of a mesh, read with ``key``.

        Budgeted marks (``budget`` other than ``"robust"``): the keyed coordinate lattice and the keyed
        pose-invariant channel are read, and the logits of those present (lattice coherence at least its
        ``min_coherence``; invariant channel at a family-wise p-value of at most ``INVARIANT_FPR``) are
        summed, each scaled to an RMS of ``FUSED_RMS``; ``last_timings["channel"]`` names them, and is
        ``None`` (zero logits) when neither is there. ``gated=False`` (what :meth:`detect` with a message
        uses, whose binomial test bounds the false positives itself): when neither is present, the
        invariant channel's logits are returned all the same (where the mesh has its layout).

        ``robust``: the coordinate lattice (``lattice``) is read first, and returned when present (most vertices
        where they were: no attack, a crop, a simplification; under noise it reads all or nothing,
        and it costs milliseconds). Otherwise the spectral channel (``spectral_step``): when its lattice coherence is
        at least ``SPECTRAL_MIN_COHERENCE`` (the connectivity is the embedding's) its logits are returned.
        Otherwise the network reads the mesh.

        Args:
            search: Read the mesh in the poses of the rotation search (default: ``rotation_search``)
                and return the one :func:`most_confident` picks.
            poses: Return every pose's logits ``(K, L)`` instead (``K = 1`` without the search, or from
                the coordinate lattice or the spectral channel).
        """
        v, f = self._check_arrays(vertices, faces)
        if self.budget.invisible_channels:
            arr = self._read_budgeted(v, f, key, progress, gated)[None, :]
            return arr if poses else arr[0]
        import torch

        search = self.rotation_search if search is None else bool(search)
        stages = self._stages(len(v), progress, 6, f"extract {len(v)} vertices")
        try:
            net = self._net_mesh(v, f, stages, proxy=False, doing="reading")  # the proxy only if the network reads
            lattice = None if self.lattice is None else self.lattice.read(v[net.rep], self._merged_faces(net),
                                                                          _lattice_salt(key))
            stages.step("lattice")
            spectral = coherence = None
            if lattice is None:  # the eigensolve only if the lattice is not there
                spectral = self._spectral_read(net)
                coherence = None if spectral is None else spectral[1]
                stages.step("spectral")
            if lattice is not None:
                arr, channel = lattice.logits[None, :], "lattice"
            elif coherence is not None and coherence >= SPECTRAL_MIN_COHERENCE:
                arr, channel = spectral[0][None, :], "spectral"
            else:
                self._with_proxy(net, stages)
                with self._threads_for(len(net.pos)), torch.inference_mode():
                    pos, _, edge_index = self._tensors(net)
                    logits = self._rotation_scan(pos, edge_index) if search else self.extractor(pos, edge_index)
                arr, channel = logits.double().cpu().numpy(), "network"  # (K, L)
                stages.step("network")
        finally:
            stages.close()
        self.last_timings = {**stages.timings, "mode": net.mode,
                             "network_vertices": None if net.pos is None else len(net.pos),  # None: did not run
                             "poses": len(arr), "channel": channel, "coherence": coherence,
                             "lattice_coherence": None if lattice is None else lattice.coherence}
        return arr if poses else most_confident(arr)

    def _read_budgeted(self, v: np.ndarray, f: np.ndarray, key: Key, progress: Optional[bool],
                       gated: bool = True, warn: bool = True) -> np.ndarray:
        """Fused logits ``(L,)`` of the keyed lattice and pose-invariant channel (see :meth:`extract_logits`)."""
        stages = self._stages(len(v), progress, 3, f"extract {len(v)} vertices")
        try:
            net = self._net_mesh(v, f, stages, proxy=False, doing="reading", warn=warn)
            x, faces = v[net.rep], self._merged_faces(net)
            lattice = None if self.lattice is None else self.lattice.read(x, faces, _lattice_salt(key))
            stages.step("lattice")
            invariant = self.invariant.read(x, faces, key)
            if len(x) < int(net.referenced.sum()) and (invariant is None or invariant.pvalue > INVARIANT_FPR):
                # merging joined vertices: seam copies, or vertices an attack snapped together (quantisation);
                # the embedding's connectivity may be the unmerged one: read that too (two tries: p x 2)
                raw_x, raw_faces, _ = compact(v, drop_degenerate(f))
                unmerged = self.invariant.read(raw_x, raw_faces, key)
                found = [r for r in (invariant, unmerged) if r is not None]
                invariant = None if not found else dataclasses.replace(
                    min(found, key=lambda r: r.pvalue), pvalue=min(1.0, 2.0 * min(r.pvalue for r in found)))
            stages.step("invariant")
        finally:
            stages.close()
        found = []
        if lattice is not None:
            found.append(("lattice", lattice.logits))
        present = invariant is not None and invariant.pvalue <= INVARIANT_FPR
        if present:
            found.append(("invariant", invariant.logits))
        logits = np.zeros(self.num_bits)
        # ungated and nothing present: the invariant read is the only evidence, for the binomial test to weigh
        summed = found if gated or found or invariant is None else [("", invariant.logits)]
        for _, part in summed:
            rms = float(np.sqrt(np.mean(part**2)))
            logits += part * (FUSED_RMS / rms) if rms > 0 else 0.0
        self.last_timings = {**stages.timings, "mode": "budgeted", "poses": 1,
                             "channel": "+".join(name for name, _ in found) or None,
                             "lattice_coherence": None if lattice is None else lattice.coherence,
                             "coherence": None if invariant is None else invariant.coherence,
                             "invariant_pvalue": None if invariant is None else invariant.pvalue,
                             "invariant_smoothing": None if invariant is None else invariant.smoothing}
        return logits

    def _pose_frame(self, turned):
        """Each pose ``(k, n, 3)`` brought back to the network frame on its own, as embedding frames the
        mesh it refines (:func:`lit_meshwm.watermark.refine.bbox_frame` / ``moments_frame``): a turned mesh has
        another bounding box, so without this the pose that undoes an attack rotation is read at
        another scale and centre. Measured on 8 procedural and 2 real meshes (2 texts, 2 draws):
        rotation 15 deg 89.8 -> 93.9 % of the bits, exact texts 48 -> 55 %; identity unchanged."""
        return self._net_frame(turned)

    def _rotation_scan(self, pos, edge_index):
        """Logits ``(K, L)`` of the mesh turned about its centroid (row 0: not turned): a coarse grid of
        rotations (Euler angles in ``ROTATION_COARSE_DEG`` per axis), then a finer one
        (``ROTATION_FINE_DEG``) around the most confident coarse pose; ``K`` = 27 + 26. Attack
        rotations of up to ~15 degrees per axis then read like small ones. Every pose is framed by
        :meth:`_pose_frame`."""
        import itertools

        import torch

        from lit_meshwm.attacks import rotation_matrices

        def read(angles_deg: list) -> torch.Tensor:
            angles = torch.tensor(angles_deg, dtype=pos.dtype, device=pos.device) * (math.pi / 180)
            rot = rotation_matrices(angles)  # (k, 3, 3)
            c = pos.mean(0)
            k, n = len(angles_deg), pos.size(0)
            turned = self._pose_frame(torch.einsum("kij,nj->kni", rot, pos - c) + c)  # (k, n, 3)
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

    # ---- mesh objects -------------------------------------------------------------------------

    def _arrays_of(self, mesh: Any) -> tuple[np.ndarray, np.ndarray, Any]:
        """``(vertices, faces, source)`` for any supported mesh object (files are read here)."""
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

    def embed(
        self,
        mesh: Any,
        message: Message,
        key: Key = None,
        *,
        out: Optional[PathLike] = None,
        overwrite: bool = False,
        progress: Optional[bool] = None,
    ):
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

        Raises:
            MeshWMError: unusable mesh or file (one line); MessageError: message too long or invalid.
        """
        bits = self.encode_message(message, key)  # fail on the message before reading a large file
        if out is not None and not _is_path(mesh):
            raise MeshInputError("out= is only for file inputs (write the returned mesh yourself)")
        if out is not None and Path(out).suffix.lower() not in (".obj", ".ply", ".off", ".stl", ".glb", ".gltf"):
            from lit_meshwm.io import MeshFileError

            raise MeshFileError(out, f"unsupported output format {Path(out).suffix!r} (use .obj, .ply, .off, .stl or .glb)")
        if out is not None and not overwrite and Path(out).exists() and Path(out).resolve() == Path(mesh).resolve():
            raise MeshInputError(f"{out}: refusing to overwrite the input file (pass overwrite=True; CLI: --force)")
        if out is not None:  # what OUT is now: another writer's file appearing meanwhile is not replaced
            from lit_meshwm.io import file_identity

            before = file_identity(out)
        t0 = time.perf_counter()
        vertices, faces, src = self._arrays_of(mesh)
        t_read = time.perf_counter() - t0
        what = str(src.path) if isinstance(src, MeshFile) and src.is_file else "mesh"
        try:
            vertices_w = self.embed_bits(vertices, faces, bits, progress=progress, key=key)
        except MeshInputError as exc:
            raise MeshInputError(f"{what}: {str(exc).removeprefix('mesh: ')}") from None
        self.last_timings["read"] = t_read
        if isinstance(src, MeshFile) and not src.is_file:
            return src.scene_with(vertices_w)
        if isinstance(src, MeshFile):
            if out is None:
                return src.with_vertices(vertices_w)
            t0 = time.perf_counter()
            path = src.write(vertices_w, out, expect=before)
            self.last_timings["write"] = time.perf_counter() - t0
            return path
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

        return replace(src, pos=torch.as_tensor(vertices_w, dtype=src.pos.dtype, device=src.pos.device))

    def _logits_of(self, mesh: Any, progress: Optional[bool], **kwargs) -> np.ndarray:
        vertices, faces, src = self._arrays_of(mesh)
        what = str(src.path) if isinstance(src, MeshFile) and src.is_file else "mesh"
        try:
            return self.extract_logits(vertices, faces, progress=progress, **kwargs)
        except MeshInputError as exc:
            raise MeshInputError(f"{what}: {str(exc).removeprefix('mesh: ')}") from None

    def extract(
        self,
        mesh: Any,
        key: Key = None,
        *,
        kind: Literal["text", "int", "bits"] = "text",
        progress: Optional[bool] = None,
    ) -> Extraction:
        """Read the message of a (possibly attacked) mesh, blind.

        Args:
            mesh: Any type :meth:`embed` takes.
            key: The key used at embedding.
            kind: How to decode: ``"text"`` (default), ``"int"`` or ``"bits"`` (raw payload, no correction).

        Returns:
            An :class:`Extraction` (``message``, ``ok``, ``bits``, ``confidence``, ``logits``).
        """
        if kind not in ("text", "int", "bits"):
            raise MessageError(f"kind: expected 'text', 'int' or 'bits', got {kind!r}")
        from lit_meshwm.watermark.messages import remove_key

        logits = self._logits_of(mesh, progress, key=key)  # (L,) channel domain
        channel = self.last_timings.get("channel")
        codec = self.codec(key)
        payload = remove_key(logits, key)  # (L,) payload domain
        confidence = np.abs(np.tanh(payload / 2.0))  # |2 sigmoid(z) - 1|
        if channel is None and self.budget.invisible_channels:  # no keyed channel is there: no watermark found
            hard = (payload > 0).astype(np.uint8)
            return Extraction(None, False, hard, confidence, payload, channel=None)
        if kind == "bits":
            res = codec.decode_bits(logits)
            return Extraction(res.bits.copy(), True, res.bits, confidence, payload, channel=channel)
        res = codec.decode_text(logits) if kind == "text" else codec.decode_int(logits)
        if res.ok and self.budget.invisible_channels and res.num_bit_errors > MAX_CORRECTED_BITS:
            # a mark is there (a keyed channel is present) but so damaged that the decoder had to reach far:
            # the nearest code word may be another message (measured after a second key's mark: 3-4 bits)
            res = dataclasses.replace(res, ok=False)
        message = (res.text if kind == "text" else res.value) if res.ok else None
        return Extraction(message, bool(res.ok), res.bits, confidence, payload,
                          num_bit_errors=res.num_bit_errors if res.ok else 0, value=res.value if res.ok else None,
                          chance=codec.blind_pvalue(res.num_bit_errors) if res.ok else None, channel=channel)

    def detect(
        self,
        mesh: Any,
        key: Key = None,
        message: Optional[Message] = None,
        fpr: Optional[float] = None,
        *,
        progress: Optional[bool] = None,
    ) -> Detection:
        """Is ``mesh`` watermarked by this model with ``key``?

        Args:
            mesh: Any type :meth:`embed` takes.
            key: The key used at embedding.
            message: The expected message: binomial test on the ``L`` bits of the best-matching pose,
                corrected for the number of poses (FPR ``fpr``, default 1e-6: 54 of 64 bits with the
                rotation search's 53 poses, 51 with one). ``None``: blind test on one pose (decode, then the union bound over all code
                words), whose p-value cannot go below ``2^(D - L)`` (1.5e-5 with the default code).
            fpr: Target false-positive rate; default 1e-6 with a message and ``max(1e-6, floor)``
                blind. A blind ``fpr`` below the floor raises :class:`MessageError`.

        Returns:
            A :class:`Detection` (truthy when detected).
        """
        codec = self.codec(key)
        if message is not None:
            expected = self.encode_message(message, key)
            fpr = DEFAULT_FPR if fpr is None else float(fpr)
            from lit_meshwm.watermark.messages import detect as binomial_detect

            poses = self._logits_of(mesh, progress, poses=True, key=key, gated=False)  # (K, L): union bound over K
            res = binomial_detect(poses, expected, fpr)
            shown = message if isinstance(message, (str, int)) else None
            return Detection(res.detected, res.pvalue, res.num_matching, res.threshold, self.num_bits, fpr, False,
                             shown, len(poses))
        floor = codec.blind_pvalue(0)
        fpr = max(DEFAULT_FPR, floor) if fpr is None else float(fpr)
        codec.blind_threshold(fpr)  # raises (before any work) when fpr is below the floor
        logits = self._logits_of(mesh, progress, search=False, key=key)  # one pose: the floor stays the code's
        if self.budget.invisible_channels and self.last_timings.get("channel") is None:
            return Detection(False, 1.0, 0, codec.blind_threshold(fpr), self.num_bits, fpr, True, None)
        hard = (logits > 0).astype(np.uint8)  # blind detection decodes hard bits
        res = codec.detect(hard, None, fpr)
        decoded = None
        if res.detected:  # the exact (or nearly exact) code word: show what it says
            text = codec.decode_text(hard)
            decoded = text.text if text.ok else codec.decode_int(hard).value
        return Detection(res.detected, res.pvalue, res.num_matching, res.threshold, self.num_bits, fpr, True, decoded)


def load(
    name_or_path: Optional[PathLike] = None,
    device: Any = "cpu",
    **kwargs: Any,
) -> MeshWatermarker:
    """Load a watermarking model.

    Args:
        name_or_path: A card name (default :data:`lit_meshwm.cards.hub.DEFAULT_MODEL`), a card ``.yaml``,
            or a Lightning ``.ckpt`` written by ``python -m lit_meshwm fit``.
        device: Torch device.
        **kwargs: Overrides of :class:`MeshWatermarker` settings (``proxy_threshold``, ``proxy_vertices``,
            ``proxy_smoothing``, ``curvature_repair``, ``normalization``, ``moments_radius``, ``strength``,
            ``refine``, ``refine_retries``, ``attack_views``, ``spectral_step``, ``lattice``, ``budget``, ``ecc_symbols``, ``alphabet``); the card's ``message`` and ``inference`` sections are the defaults.

    Raises:
        ModelLoadError: unknown name (the message lists the available cards), missing, corrupt or
            foreign file, sha256 mismatch.
    """
    from lit_meshwm.cards.hub import load_card

    card = load_card(name_or_path)
    settings = {}
    for key_ in ("ecc_symbols", "alphabet"):
        if key_ in card.message:
            settings[key_] = card.message[key_]
    for key_ in ("proxy_threshold", "proxy_vertices", "proxy_smoothing", "curvature_repair", "normalization",
                 "moments_radius", "strength", "refine", "refine_retries", "attack_views", "spectral_step",
                 "lattice", "budget"):
        if key_ in card.inference:
            settings[key_] = card.inference[key_]
    settings.update(kwargs)
    try:
        return MeshWatermarker(lambda: card.build(device), card.num_bits, name=card.name, device=device, **settings)
    except TypeError as exc:
        raise MeshWMError(f"load: {exc}") from None
