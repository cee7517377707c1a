"""Finite-element frames of the real Asiadragon tet mesh (Vega FEM's ``asianDragon.veg``).

The paper's Asiadragon set (Zhou et al. 2020) is deformed frames of Vega FEM's ``asianDragon``
tet mesh; the frames themselves are not published, the mesh and Vega's simulation settings for it
are (shipped in ``lit_meshwm/data/assets/asiandragon/`` with their licence). This module simulates
new frames the way Vega's interactive simulator does when a user drags the dragon:

* **Model.** Corotational linear tetrahedra (the small-strain limit of Vega's StVK material,
  with the rotation of every tet factored out by a polar decomposition, so large bends and
  twists stay cheap and stable): Young's modulus 1e7, Poisson ratio 0.4, density 1000 (the
  ``*MATERIAL BODY`` line of the ``.veg``), lumped mass, the three fixed vertices of
  ``asianDragon.bou`` (1-based 51, 127, 178) held at rest. Vega itself runs InvertibleFEM
  with StVK; this is not a bit-exact port (see ``docs/asiadragon.md``).
* **Time stepping.** Implicit backward Euler with Vega's time step 0.01 and Rayleigh damping
  (mass 0, stiffness 0.01), one linearisation per step (Baraff-Witkin):
  ``(M + (dt b + dt^2) K(R)) dv = dt (f_ext - f_el(x) - (b + dt) K(R) v)``, ``K(R)`` the
  corotated stiffness. The sparse system is solved by conjugate gradients preconditioned by a
  sparse LU factor of an earlier step's matrix, refactorised only when CG needs many iterations.
* **Forces.** As Vega's mouse drag: a force on a picked vertex and on its neighbours up to
  :data:`FORCE_RINGS` rings away with Vega's linear fall-off (ring ``j`` gets ``(N - j) / N`` of
  the force, ``N`` = 5). The picks are random vertices (one drag, or two at once, which twist
  and stretch the body between them), the directions uniform on the sphere, and the
  magnitude is set so that the static response would move the picked vertex by a random
  fraction (:data:`DRAG_RANGE`) of the dragon's length. Drags change every 30-90 steps, ramping
  linearly over 25 steps; sometimes the dragon is released and swings back.
* **Frames.** A few long trajectories (:data:`FRAMES_PER_TRAJECTORY` frames each, one every
  :data:`STRIDE` steps after a warm-up), each seeded by ``(seed, stream, trajectory)``; so frame
  ``i`` of a stream depends only on the seed and its trajectory, and a shorter run is a prefix
  of a longer one. A step that would bring any tet below :data:`MIN_VOLUME_RATIO` of its rest
  volume (an inversion) is rejected: the state goes back to the last recorded frame and the
  next drag is drawn. Every recorded frame has all tets positively oriented.

numpy / scipy only; one core generates the paper's 8103 frames in a few minutes (measured in
``docs/asiadragon.md``).
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lit_meshwm.data.tet import TetMesh, boundary_faces, read_veg, signed_volumes
from lit_meshwm.io import MeshFileError, PathLike

log = logging.getLogger(__name__)

VERSION = 2  # bump when the model, the forces or the sampling change (invalidates caches)
ASSET_DIR = Path(__file__).resolve().parent / "assets" / "asiandragon"
NUM_VERTICES, NUM_TETS = 959, 2591

FORCE_RINGS = 5  # Vega's forceNeighborhoodSize
DRAG_RANGE = (0.02, 0.12)  # static displacement of the picked vertex, fraction of the dragon's length
HOLD_STEPS = (30, 90)  # steps between drag changes
RAMP_STEPS = 25  # a new drag fades in over this many steps
RELEASE_PROB = 0.15  # chance that a drag change releases the dragon
TWO_DRAGS_PROB = 0.4  # chance of two simultaneous drags
STRIDE = 2  # steps between recorded frames
WARMUP_STEPS = 30  # steps before the first recorded frame of a trajectory
FRAMES_PER_TRAJECTORY = 500
MIN_VOLUME_RATIO = 0.2  # a step leaving a tet below this fraction of its rest volume is rejected


@dataclasses.dataclass(frozen=True)
class Material:
    """Vega's settings for the asianDragon example (``asianDragon.config`` and the ``.veg``)."""

    density: float = 1000.0
    youngs_modulus: float = 1e7
    poisson_ratio: float = 0.4
    timestep: float = 0.01
    damping_mass: float = 0.0
    damping_stiffness: float = 0.01

    @property
    def lame(self) -> tuple[float, float]:
        e, nu = self.youngs_modulus, self.poisson_ratio
        return e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))


def read_bou(path: PathLike) -> np.ndarray:
    """Vega ``.bou`` fixed vertices (1-based, separated by commas, spaces or lines) -> 0-based int64."""
    path = Path(path)
    if not path.is_file():
        raise MeshFileError(path, "no such file")
    fields = path.read_text(encoding="utf-8").replace(",", " ").split()
    try:
        idx = np.array([int(f) for f in fields if not f.startswith("#")], dtype=np.int64)
    except ValueError:
        raise MeshFileError(path, "a .bou file must list 1-based vertex indices") from None
    if len(idx) == 0 or idx.min() < 1:
        raise MeshFileError(path, "a .bou file must list 1-based vertex indices (>= 1)")
    return idx - 1


@functools.lru_cache(maxsize=1)
def asiandragon_template() -> TetMesh:
    """The shipped ``asianDragon.veg`` (959 vertices, 2591 tets), read by :func:`~lit_meshwm.data.tet.read_veg`."""
    return read_veg(ASSET_DIR / "asianDragon.veg")


def fixed_vertices() -> np.ndarray:
    """The shipped ``asianDragon.bou`` as 0-based indices (50, 126, 177)."""
    return read_bou(ASSET_DIR / "asianDragon.bou")


def template_sha256() -> str:
    import hashlib

    return hashlib.sha256((ASSET_DIR / "asianDragon.veg").read_bytes()).hexdigest()


def _polar_rotations(f: np.ndarray) -> np.ndarray:
    """Rotation part of ``(T, 3, 3)`` deformation gradients (proper rotations, det +1)."""
    u, _, vt = np.linalg.svd(f)
    r = u @ vt
    neg = np.linalg.det(r) < 0
    if neg.any():
        u = u.copy()
        u[neg, :, 2] *= -1
        r[neg] = u[neg] @ vt[neg]
    return r


class CorotationalFEM:
    """Corotational linear tetrahedra with lumped mass, fixed vertices and backward Euler steps.

    Args:
        vertices: ``(V, 3)`` rest positions.
        tets: ``(T, 4)`` positively oriented tets.
        fixed: 0-based indices of the vertices held at rest.
        material: :class:`Material`.
    """

    def __init__(self, vertices: np.ndarray, tets: np.ndarray, fixed: np.ndarray,
                 material: Material = Material()):
        self.rest = np.asarray(vertices, dtype=np.float64)
        self.tets = np.asarray(tets, dtype=np.int64)
        self.material = material
        nv, nt = len(self.rest), len(self.tets)
        vol = signed_volumes(self.rest, self.tets)
        if (vol <= 0).any():
            raise ValueError(f"{int((vol <= 0).sum())} tets are not positively oriented")
        self.rest_volume = vol
        p = self.rest[self.tets]  # (T, 4, 3)
        dm = np.transpose(p[:, 1:] - p[:, :1], (0, 2, 1))  # columns x1-x0, x2-x0, x3-x0
        self.dm_inv = np.linalg.inv(dm)  # (T, 3, 3)
        g = np.empty((nt, 4, 3))
        g[:, 1:] = self.dm_inv  # grad N_a = row a-1 of Dm^-1
        g[:, 0] = -g[:, 1:].sum(1)
        lam, mu = material.lame
        eye = np.eye(3)
        # K_ab,ij = V (lam g_ai g_bj + mu g_aj g_bi + mu d_ij g_a.g_b)
        ke = (lam * np.einsum("tai,tbj->taibj", g, g) + mu * np.einsum("taj,tbi->taibj", g, g)
              + mu * np.einsum("tab,ij->taibj", np.einsum("tak,tbk->tab", g, g), eye))
        self.ke = ke * vol[:, None, None, None, None]  # (T, 4, 3, 4, 3)
        self._ke_k = np.ascontiguousarray(self.ke.transpose(0, 2, 1, 3, 4)).reshape(nt, 3, 48)  # (t, k, (a, b, l))
        kx = np.matmul(self.ke.reshape(nt, 12, 12), p.reshape(nt, 12, 1))  # K_e X_e
        self._ke_rest = kx.reshape(nt, 4, 1, 3)
        self._tets_flat = self.tets.ravel()
        mass = np.zeros(nv)
        np.add.at(mass, self.tets.ravel(), np.repeat(material.density * vol / 4, 4))
        self.mass = mass
        self.fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        free = np.ones(nv, dtype=bool)
        free[self.fixed] = False
        self.free_dof = np.repeat(free, 3)
        # sparse pattern of the free-dof system, and where every element entry lands in it
        dof = (3 * self.tets[:, :, None] + np.arange(3)).reshape(nt, 12)  # (T, 12)
        rows = np.broadcast_to(dof[:, :, None], (nt, 12, 12)).ravel()
        cols = np.broadcast_to(dof[:, None, :], (nt, 12, 12)).ravel()
        newid = np.full(3 * nv, -1)
        newid[self.free_dof] = np.arange(int(self.free_dof.sum()))
        keep = (newid[rows] >= 0) & (newid[cols] >= 0)
        self._entry_keep = keep
        r, c = newid[rows[keep]], newid[cols[keep]]
        n = int(self.free_dof.sum())
        key = r * n + c
        ukey, pos = np.unique(key, return_inverse=True)  # sorted by (row, col): CSR order
        urow, ucol = ukey // n, ukey % n
        self._indices = ucol.astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(urow, minlength=n))]).astype(np.int32)
        self._entry_pos = pos.reshape(-1)
        self.num_free = n
        self._mass_free = np.repeat(mass, 3)[self.free_dof]
        self._diag_pos = np.searchsorted(ukey, np.arange(n) * n + np.arange(n))
        self._factor: Optional[Any] = None  # scipy SuperLU factor of the last system (CG preconditioner)
        self.stats = {"steps": 0, "factorisations": 0, "cg_iterations": 0}
        # adjacency for the force neighbourhoods
        e = self.tets[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2)
        adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(nv, nv))
        self.adjacency = ((adj + adj.T) > 0).tocsr()
        self._static: Optional[Any] = None  # scipy SuperLU factor of the rest stiffness

    # -- assembly ------------------------------------------------------------------------
    def rotations(self, x: np.ndarray) -> np.ndarray:
        p = x[self.tets]
        ds = np.transpose(p[:, 1:] - p[:, :1], (0, 2, 1))
        return _polar_rotations(ds @ self.dm_inv)

    def rotated_stiffness(self, rot: np.ndarray) -> np.ndarray:
        """``R K_e R^T`` of every tet, ``(T, 12, 12)`` (every 3 x 3 block ``R K_ab R^T``)."""
        nt = len(self.tets)
        left = np.matmul(rot, self._ke_k).reshape(nt, 3, 4, 4, 3)  # (t, i, a, b, l)
        both = np.matmul(left, np.transpose(rot, (0, 2, 1))[:, None, None])  # (t, i, a, b, j)
        return both.transpose(0, 2, 1, 3, 4).reshape(nt, 12, 12)

    def elastic_force(self, x: np.ndarray, rot: np.ndarray, ke_rot: Optional[np.ndarray] = None) -> np.ndarray:
        """Corotational elastic force ``-R K_e (R^T x_e - X_e)`` (``= -(R K_e R^T x_e - R K_e X_e)``), ``(V, 3)``."""
        ke_rot = self.rotated_stiffness(rot) if ke_rot is None else ke_rot
        nt = len(self.tets)
        fe = np.matmul(ke_rot, x[self.tets].reshape(nt, 12, 1)).reshape(nt, 4, 3)
        fe -= np.matmul(self._ke_rest, rot.transpose(0, 2, 1)[:, None]).reshape(nt, 4, 3)  # row vectors: (R kX)^T
        return -self._scatter(fe)

    def _scatter(self, fe: np.ndarray) -> np.ndarray:
        out = np.empty((len(self.rest), 3))
        for c in range(3):
            out[:, c] = np.bincount(self._tets_flat, weights=fe[:, :, c].ravel(), minlength=len(self.rest))
        return out

    def assemble(self, ke: np.ndarray, alpha: float) -> sp.csr_matrix:
        """``M + alpha K`` on the free dofs from element stiffnesses ``(T, 12, 12)``."""
        data: np.ndarray = np.bincount(self._entry_pos, weights=ke.ravel()[self._entry_keep],
                                       minlength=len(self._indices))
        data = data * alpha
        data[self._diag_pos] += self._mass_free
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.num_free, self.num_free))

    def _solve(self, a: sp.csr_matrix, b: np.ndarray, tol: float = 1e-8, max_iter: int = 40) -> np.ndarray:
        """PCG with the stored LU factor as preconditioner; refactorise ``a`` when CG struggles."""
        if self._factor is not None:
            x = np.zeros_like(b)
            r = b.copy()
            z = self._factor.solve(r)
            p = z.copy()
            rz = r @ z
            bnorm = np.linalg.norm(b) + 1e-300
            for it in range(1, max_iter + 1):
                ap = a @ p
                step = rz / (p @ ap)
                x += step * p
                r -= step * ap
                if np.linalg.norm(r) <= tol * bnorm:
                    self.stats["cg_iterations"] += it
                    if it > max_iter // 2:  # getting slow: refresh the preconditioner next time
                        self._factor = None
                    return x
                z = self._factor.solve(r)
                rz_new = r @ z
                p = z + (rz_new / rz) * p
                rz = rz_new
            self.stats["cg_iterations"] += max_iter
        self._factor = spla.splu(a.tocsc(), permc_spec="COLAMD")
        self.stats["factorisations"] += 1
        return self._factor.solve(b)

    # -- time stepping ---------------------------------------------------------------------
    def step(self, x: np.ndarray, v: np.ndarray, f_ext: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One backward Euler step (one linearisation), ``(V, 3)`` positions, velocities, forces."""
        m = self.material
        dt, beta = m.timestep, m.damping_stiffness
        rot = self.rotations(x)
        ke = self.rotated_stiffness(rot)
        a = self.assemble(ke, dt * beta + dt * dt)
        f = f_ext + self.elastic_force(x, rot, ke) - m.damping_mass * self.mass[:, None] * v
        kv = self._element_matvec(ke, v)
        rhs = (dt * f - dt * (beta + dt) * kv).ravel()[self.free_dof]
        dv = np.zeros(3 * len(x))
        dv[self.free_dof] = self._solve(a, rhs)
        v_new = v + dv.reshape(-1, 3)
        v_new[self.fixed] = 0.0
        x_new = x + dt * v_new
        x_new[self.fixed] = self.rest[self.fixed]
        self.stats["steps"] += 1
        return x_new, v_new

    def _element_matvec(self, ke: np.ndarray, v: np.ndarray) -> np.ndarray:
        nt = len(self.tets)
        return self._scatter(np.matmul(ke, v[self.tets].reshape(nt, 12, 1)).reshape(nt, 4, 3))

    # -- forces ----------------------------------------------------------------------------
    def neighbourhood_weights(self, vertex: int, rings: int = FORCE_RINGS) -> np.ndarray:
        """Vega's drag kernel: ``(V,)`` weights, ring ``j < rings`` of ``vertex`` gets ``(rings - j) / rings``."""
        w = np.zeros(len(self.rest))
        seen = np.zeros(len(self.rest), dtype=bool)
        front = np.array([vertex])
        seen[front] = True
        for j in range(rings):
            w[front] = (rings - j) / rings
            nxt = np.unique(self.adjacency[front].indices)
            front = nxt[~seen[nxt]]
            seen[front] = True
        return w

    def static_displacement(self, force: np.ndarray) -> np.ndarray:
        """Linear static response ``K0^-1 f`` (``(V, 3)``) at rest, for scaling the drags."""
        if self._static is None:
            k0 = self.assemble(self.ke.reshape(len(self.tets), 12, 12), 1.0)
            k0 = k0 - sp.diags(self._mass_free)  # pure stiffness
            self._static = spla.splu(k0.tocsc(), permc_spec="COLAMD")
        u = np.zeros(3 * len(self.rest))
        u[self.free_dof] = self._static.solve(force.ravel()[self.free_dof])
        return u.reshape(-1, 3)


@functools.lru_cache(maxsize=1)
def dragon_model() -> CorotationalFEM:
    """The FEM model of the shipped asianDragon with Vega's material and fixed vertices."""
    tpl = asiandragon_template()
    return CorotationalFEM(tpl.vertices, tpl.tets, fixed_vertices(), Material())


def _random_drag(model: CorotationalFEM, rng: np.random.Generator, length: float) -> np.ndarray:
    """A random drag force field ``(V, 3)`` (one or two picked neighbourhoods, or none)."""
    f = np.zeros_like(model.rest)
    if rng.random() < RELEASE_PROB:
        return f
    candidates = np.setdiff1d(np.arange(len(model.rest)), model.fixed)
    for _ in range(2 if rng.random() < TWO_DRAGS_PROB else 1):
        vertex = int(rng.choice(candidates))
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        unit = model.neighbourhood_weights(vertex)[:, None] * direction
        u = model.static_displacement(unit)
        target = rng.uniform(*DRAG_RANGE) * length
        f += unit * (target / max(float(np.linalg.norm(u[vertex])), 1e-12))
    return f


def simulate_trajectory(num_frames: int, seed: int, model: Optional[CorotationalFEM] = None,
                        stride: int = STRIDE) -> tuple[np.ndarray, dict]:
    """One trajectory: ``(num_frames, V, 3)`` float32 frames and stats (min volume ratio, rejected steps)."""
    model = model or dragon_model()
    model._factor = None  # the CG preconditioner must not carry over: a trajectory depends on its seed only
    rng = np.random.default_rng(seed)
    length = float(np.ptp(model.rest, axis=0).max())
    x, v = model.rest.copy(), np.zeros_like(model.rest)
    saved = (x.copy(), v.copy())
    f_old = np.zeros_like(x)
    f_new = _random_drag(model, rng, length)
    hold, since = int(rng.integers(*HOLD_STEPS)), 0
    frames = np.empty((num_frames, *x.shape), dtype=np.float32)
    min_ratio, rejected, step, k, streak = np.inf, 0, 0, 0, 0
    while k < num_frames:
        ramp = min(1.0, (since + 1) / RAMP_STEPS)
        x1, v1 = model.step(x, v, (1 - ramp) * f_old + ramp * f_new)
        ratio = float((signed_volumes(x1, model.tets) / model.rest_volume).min())
        since += 1
        if not np.isfinite(ratio) or ratio < MIN_VOLUME_RATIO:  # would invert: back to the last frame
            rejected += 1
            streak += 1
            if streak > 3:  # the last frame keeps heading into an inversion: restart at rest
                saved = (model.rest.copy(), np.zeros_like(model.rest))
            x, v = saved[0].copy(), saved[1].copy()
            f_old, f_new = np.zeros_like(x), _random_drag(model, rng, length)
            hold, since = int(rng.integers(*HOLD_STEPS)), 0
            continue
        x, v = x1, v1
        step += 1
        if since >= hold:
            f_old, f_new = (1 - ramp) * f_old + ramp * f_new, _random_drag(model, rng, length)
            hold, since = int(rng.integers(*HOLD_STEPS)), 0
        if step >= WARMUP_STEPS and (step - WARMUP_STEPS) % stride == 0:
            frames[k] = x
            k += 1
            min_ratio = min(min_ratio, ratio)
            saved, streak = (x.copy(), v.copy()), 0
    return frames, {"min_volume_ratio": min_ratio, "rejected_steps": rejected, "steps": step}


def generate_dragon_frames(n: int, seed: int = 0, stream: int = 0,
                           frames_per_trajectory: int = FRAMES_PER_TRAJECTORY) -> tuple[np.ndarray, dict]:
    """``n`` FEM frames ``(n, 959, 3)`` float32 of the asianDragon, from ``ceil(n / frames_per_trajectory)``
    trajectories seeded by ``(seed, stream, trajectory)``; and stats (seconds, minimum signed volume, ...)."""
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    model = dragon_model()
    t0 = time.perf_counter()
    out: list[np.ndarray] = []
    stats: dict[str, Any] = {"min_volume_ratio": np.inf, "rejected_steps": 0, "steps": 0, "trajectories": 0}
    done = 0
    while done < n:
        m = min(frames_per_trajectory, n - done)
        frames, s = simulate_trajectory(m, int(np.random.SeedSequence([seed, stream, stats["trajectories"]])
                                               .generate_state(1)[0]), model)
        out.append(frames)
        stats["min_signed_volume"] = min(stats.get("min_signed_volume", np.inf),  # per trajectory: bounded memory
                                         float(signed_volumes(frames, model.tets).min()))
        for key in ("rejected_steps", "steps"):
            stats[key] += s[key]
        stats["min_volume_ratio"] = min(stats["min_volume_ratio"], s["min_volume_ratio"])
        stats["trajectories"] += 1
        done += m
    frames = np.concatenate(out) if out else np.empty((0, NUM_VERTICES, 3), dtype=np.float32)
    stats["min_signed_volume"] = float(stats.get("min_signed_volume", float("nan")))
    stats["rest_min_signed_volume"] = float(model.rest_volume.min())
    stats["seconds"] = time.perf_counter() - t0
    log.info("asiadragon FEM: %d frames (%d trajectories, %d steps, %d rejected) in %.1f s; min signed volume %.3g "
             "(rest %.3g), min volume ratio %.3f", n, stats["trajectories"], stats["steps"], stats["rejected_steps"],
             stats["seconds"], stats["min_signed_volume"], stats["rest_min_signed_volume"], stats["min_volume_ratio"])
    return frames, stats


__all__ = [
    "ASSET_DIR", "CorotationalFEM", "Material", "asiandragon_template", "dragon_model", "fixed_vertices",
    "generate_dragon_frames", "read_bou", "render_gallery", "simulate_trajectory",
]


def render_gallery(frames: np.ndarray, path: PathLike, picks: Optional[list[int]] = None, count: int = 4,
                   dpi: int = 90) -> tuple[Path, list[int]]:
    """A PNG of ``count`` frames (boundary surface, Lambert-shaded; the rest pose as a grey outline,
    the fixed vertices in red). Without ``picks``, the most deformed frame and then the frames
    farthest (in vertex displacement) from those already picked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    model = dragon_model()
    frames = np.asarray(frames, dtype=np.float64)
    disp = (frames - model.rest[None]).reshape(len(frames), -1)
    if picks is None:
        picks = [int(np.argmax(np.linalg.norm(disp, axis=1)))]
        while len(picks) < min(count, len(frames)):
            d = np.min([np.linalg.norm(disp - disp[p], axis=1) for p in picks], axis=0)
            picks.append(int(np.argmax(d)))
    faces = boundary_faces(model.tets)
    light = np.array([0.3, -0.6, 0.75])
    light /= np.linalg.norm(light)
    lo = np.minimum(frames[picks].min((0, 1)), model.rest.min(0))
    hi = np.maximum(frames[picks].max((0, 1)), model.rest.max(0))
    cols = 2
    rows = int(np.ceil(len(picks) / cols))
    fig = plt.figure(figsize=(6.0 * cols, 4.4 * rows))
    for k, i in enumerate(picks):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        tri = frames[i][faces]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-12
        shade = 0.35 + 0.65 * np.abs(normal @ light)
        ax.add_collection3d(Poly3DCollection(model.rest[faces], facecolors=(0.6, 0.6, 0.6, 0.08), edgecolor="none"))
        ax.add_collection3d(Poly3DCollection(tri, facecolors=plt.cm.copper(shade), edgecolor=(0, 0, 0, 0.15),
                                             linewidth=0.1))
        f = frames[i][model.fixed]
        ax.scatter(f[:, 0], f[:, 1], f[:, 2], color="red", s=18, depthshade=False)
        for axis, a, b in zip("xyz", lo, hi):
            getattr(ax, f"set_{axis}lim")(a, b)
        ax.set_box_aspect(tuple(hi - lo), zoom=1.15)
        ax.view_init(elev=15, azim=-70)
        ax.set_axis_off()
        ratio = (signed_volumes(frames[i], model.tets) / model.rest_volume).min()
        move = np.linalg.norm(frames[i] - model.rest, axis=1).max()
        ax.set_title(f"frame {i}: max displacement {move:.2f}, min tet volume ratio {ratio:.2f}", fontsize=9)
    fig.suptitle("asianDragon.veg, FEM frames (grey: rest pose, red: fixed vertices)", fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.92, wspace=0, hspace=0.05)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path, picks


def main(argv: Optional[list[str]] = None) -> int:
    """``python -m lit_meshwm.data.fem --out PNG [--frames N] [--seed S]``: simulate ``N`` frames (stream 0 of
    ``seed``: the start of the default training split) and draw 4."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m lit_meshwm.data.fem", description=main.__doc__)
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--frames", type=int, default=500,
                        help="frames to simulate (default 500: the first training trajectory of the default dataset)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    frames, stats = generate_dragon_frames(args.frames, args.seed)
    path, picks = render_gallery(frames, args.out)
    print(f"wrote {path} (frames {picks} of {args.frames}, seed {args.seed}); generated in {stats['seconds']:.1f} s, "
          f"min signed volume {stats['min_signed_volume']:.3g} (rest {stats['rest_min_signed_volume']:.3g}), "
          f"min volume ratio {stats['min_volume_ratio']:.3f}, {stats['rejected_steps']} rejected steps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
