"""Power spectra in the Laplace-Beltrami eigenbasis: which frequencies does the watermark change?

The paper's "original power spectrum (left) and residual power spectrum (right)" figure, after
Cayre et al. 2003 ("Application of spectral decomposition to compression and watermarking of 3D
triangle mesh geometry"), here with the cotangent Laplace-Beltrami operator:

- The generalised eigenproblem ``L phi = lambda M phi`` with the cotangent stiffness matrix ``L``
  (symmetric positive semi-definite) and the lumped (barycentric) mass matrix ``M``, scaled so that
  the total surface area is 1. The ``k`` smallest eigenpairs come from
  ``scipy.sparse.linalg.eigsh`` in shift-invert mode (dense ``eigh`` for tiny meshes).
- Eigenvectors are ``M``-orthonormal, so the spectral coefficients of the coordinates are
  ``C = Phi^T M X`` ``(k, 3)`` and, with unit total area, they carry the mesh's length units.
- The power of coefficient ``i`` is ``|C_i|^2 = C_ix^2 + C_iy^2 + C_iz^2`` (mesh units squared);
  Parseval: over all ``V`` coefficients the powers sum to the area-weighted mean of ``|x|^2``.
- The mean power spectrum averages that over a set of meshes; the residual power spectrum is the
  power of ``X_w - X`` in the original mesh's basis, averaged over (original, watermarked) pairs.
  Coefficients are ordered by eigenvalue (index 0 = the constant eigenvector, the centroid).
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Optional, Sequence, Union

import numpy as np

from lit_meshwm.errors import MeshWMError
from lit_meshwm.io import atomic_write
from lit_meshwm.viz.displacement import load_vertices_faces

log = logging.getLogger(__name__)

PathLike = Union[str, os.PathLike]
DENSE_MAX_VERTICES = 600  # below this (or when k >= V - 1) use dense eigh


class SpectrumError(MeshWMError):
    """A spectrum that cannot be computed: bad k, mismatched meshes, a failing eigensolver."""


def cotangent_laplacian(verts: np.ndarray, faces: np.ndarray):
    """Cotangent stiffness matrix and lumped mass of a triangle mesh.

    Args:
        verts: ``(V, 3)`` vertices.
        faces: ``(F, 3)`` vertex indices.

    Returns:
        ``(L, mass)``: ``L`` ``(V, V)`` scipy CSR, symmetric PSD, rows summing to 0, with
        ``L_ij = -(cot a_ij + cot b_ij) / 2`` for an edge ``ij`` (``a, b`` the angles opposite it);
        ``mass`` ``(V,)`` a third of the area of the faces around each vertex.
    """
    import scipy.sparse as sp

    verts = np.asarray(verts, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    n = len(verts)
    weights, rows, cols = [], [], []
    a, b, c = (verts[faces[:, i]] for i in range(3))  # (F, 3) each
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)  # (F,)
    for k in range(3):  # the corner k and the edge (i, j) opposite it
        i, j, o = faces[:, (k + 1) % 3], faces[:, (k + 2) % 3], faces[:, k]
        u, w = verts[i] - verts[o], verts[j] - verts[o]  # (F, 3) edges leaving the corner
        sin = np.linalg.norm(np.cross(u, w), axis=1)  # (F,) |u||w| sin(angle)
        scale = np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1)  # (F,)
        cot = (u * w).sum(1) / np.maximum(sin, 1e-12 * scale + 1e-300)  # (F,) degenerate faces: clamped
        weights.append(0.5 * cot)
        rows.append(i)
        cols.append(j)
    wgt, r, c = np.concatenate(weights), np.concatenate(rows), np.concatenate(cols)
    off = sp.coo_matrix((-wgt, (r, c)), shape=(n, n))
    off = (off + off.T).tocsr()  # symmetric off-diagonal part (both half-edges of an edge add up)
    lap = off - sp.diags(np.asarray(off.sum(1)).ravel())
    mass = np.zeros(n)
    for k in range(3):
        np.add.at(mass, faces[:, k], area / 3)
    return lap.tocsr(), mass


@dataclass
class LaplaceBasis:
    """``k`` eigenpairs of the cotangent Laplace-Beltrami operator (unit total area).

    Attributes:
        eigenvalues: ``(k,)`` ascending (the first is ~0).
        eigenvectors: ``(V, k)``, ``M``-orthonormal.
        mass: ``(V,)`` lumped mass, summing to 1.
        area: the surface area before scaling (mesh units squared).
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    mass: np.ndarray
    area: float

    @property
    def k(self) -> int:
        return len(self.eigenvalues)

    def coefficients(self, signal: np.ndarray) -> np.ndarray:
        """Spectral coefficients ``Phi^T M signal``: ``(V, C) -> (k, C)``."""
        signal = np.asarray(signal, dtype=np.float64).reshape(len(self.mass), -1)  # (V, C)
        return self.eigenvectors.T @ (self.mass[:, None] * signal)  # (k, C)

    def power(self, signal: np.ndarray) -> np.ndarray:
        """Power per coefficient ``sum_c C_ic^2``: ``(V, 3) -> (k,)``."""
        return (self.coefficients(signal) ** 2).sum(1)


def laplace_beltrami_basis(verts: np.ndarray, faces: np.ndarray, k: int = 100, name: str = "mesh") -> LaplaceBasis:
    """The ``k`` lowest-frequency eigenpairs of ``L phi = lambda M phi`` (see module docstring).

    Args:
        verts: ``(V, 3)``; faces: ``(F, 3)``.
        k: number of eigenvectors (``1 <= k <= V``).
        name: the mesh's name for error messages.

    Raises:
        SpectrumError: ``k`` out of range, a mesh without area, or no convergence.
    """
    import scipy.linalg
    import scipy.sparse as sp
    from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, eigsh

    verts = np.asarray(verts, dtype=np.float64)
    n = len(verts)
    if not 1 <= int(k) <= n:
        raise SpectrumError(f"{name}: k={k} eigenvectors requested but the mesh has {n} vertices (need 1 <= k <= {n})")
    k = int(k)
    lap, mass = cotangent_laplacian(verts, faces)
    area = float(mass.sum())
    if not area > 0:
        raise SpectrumError(f"{name}: the faces have zero total area")
    mass = mass / area
    floor = 1e-8 * mass[mass > 0].min() if (mass > 0).any() else 1e-12
    mass = np.maximum(mass, floor)  # unreferenced vertices: tiny mass keeps M positive definite
    if n <= DENSE_MAX_VERTICES or k >= n - 1:
        vals, vecs = scipy.linalg.eigh(lap.toarray(), np.diag(mass), subset_by_index=(0, k - 1))
    else:
        # A few extra eigenpairs and a wide Krylov space: Lanczos otherwise misses copies of repeated
        # eigenvalues (exact on symmetric meshes: on an icosphere k=16 lost one of the l=3 harmonics).
        kk = min(k + max(8, k // 10), n - 2)
        try:
            vals, vecs = eigsh(lap, k=kk, M=sp.diags(mass).tocsc(), sigma=-1e-2, which="LM", tol=1e-10,
                               ncv=min(n - 1, max(2 * kk + 1, 20)))
        except (ArpackNoConvergence, ArpackError, RuntimeError) as exc:
            raise SpectrumError(f"{name}: the eigensolver failed for k={k} ({str(exc).splitlines()[0]})") from None
    order = np.argsort(vals)[:k]
    vals, vecs = vals[order], vecs[:, order]
    # fix each eigenvector's sign (largest |entry| positive) so spectra of equal meshes agree exactly
    idx = np.abs(vecs).argmax(0)
    vecs = vecs * np.sign(vecs[idx, np.arange(k)])
    return LaplaceBasis(np.maximum(vals, 0.0), vecs, mass, area)


def power_spectrum(verts: np.ndarray, faces: np.ndarray, k: int = 100) -> np.ndarray:
    """Power of the coordinates per eigenvector ``(k,)``, ordered by eigenvalue (mesh units^2)."""
    return laplace_beltrami_basis(verts, faces, k).power(verts)


@dataclass
class SpectrumResult:
    """Mean spectra of a set of meshes.

    Attributes:
        k: coefficients per spectrum.
        original: ``(k,)`` mean power spectrum of the original meshes.
        residual: ``(k,)`` mean power spectrum of ``X_w - X`` (``None`` without watermarked meshes).
        eigenvalues: ``(k,)`` mean eigenvalues (unit-area scaling), for reference.
        num_meshes: how many meshes were averaged.
        names: the meshes' names (file paths or indices).
    """

    k: int
    original: np.ndarray
    residual: Optional[np.ndarray]
    eigenvalues: np.ndarray
    num_meshes: int
    names: list

    def low_frequency_share(self, fraction: float = 0.1, which: str = "residual") -> float:
        """Share of the total power held by the lowest ``fraction`` of the ``k`` coefficients."""
        spec = self.residual if which == "residual" else self.original
        if spec is None:
            raise SpectrumError("no residual spectrum: no watermarked meshes were given")
        m = max(1, int(round(fraction * self.k)))
        return float(spec[:m].sum() / max(spec.sum(), 1e-300))

    def to_dict(self) -> dict:
        return {
            "k": self.k, "num_meshes": self.num_meshes, "names": self.names,
            "eigenvalues": self.eigenvalues.tolist(), "original": self.original.tolist(),
            "residual": None if self.residual is None else self.residual.tolist(),
        }


def compute_spectra(
    originals: Sequence[tuple[np.ndarray, np.ndarray]],
    watermarked: Optional[Sequence[np.ndarray]] = None,
    k: int = 100,
    names: Optional[Sequence[str]] = None,
) -> SpectrumResult:
    """Mean power spectrum of ``originals`` and the residual spectrum of ``watermarked`` against them.

    Args:
        originals: ``(verts (V_i, 3), faces (F_i, 3))`` per mesh (any topologies).
        watermarked: ``(V_i, 3)`` watermarked vertices per original, same order; ``None`` = no residual.
        k: eigenvectors per mesh (every mesh needs at least ``k`` vertices).
        names: names for error messages (default ``mesh 0``, ``mesh 1``...).

    Raises:
        SpectrumError: empty input, count or vertex-count mismatches, bad ``k``.
    """
    originals = list(originals)
    if not originals:
        raise SpectrumError("no meshes given")
    names = [str(n) for n in names] if names is not None else [f"mesh {i}" for i in range(len(originals))]
    if watermarked is not None:
        watermarked = list(watermarked)
        if len(watermarked) != len(originals):
            raise SpectrumError(f"{len(watermarked)} watermarked meshes for {len(originals)} originals "
                                "(pair them one to one)")
    if not isinstance(k, (int, np.integer)) or k < 1:
        raise SpectrumError(f"k={k!r}: must be a positive integer")
    small = [(nm, len(v)) for nm, (v, _) in zip(names, originals) if len(v) < k]
    if small:
        raise SpectrumError(f"{small[0][0]}: has {small[0][1]} vertices, fewer than k={k} (lower --k)")
    powers, residuals, eigs = [], [], []
    for i, (verts, faces) in enumerate(originals):
        basis = laplace_beltrami_basis(verts, faces, k, names[i])
        powers.append(basis.power(verts))
        eigs.append(basis.eigenvalues)
        if watermarked is not None:
            vw = np.asarray(watermarked[i], dtype=np.float64)
            if vw.shape != np.shape(verts):
                raise SpectrumError(f"watermarked {names[i]}: shape {vw.shape} differs from the original's "
                                    f"{np.shape(verts)} (same vertices in the same order needed)")
            residuals.append(basis.power(vw - verts))
    res = SpectrumResult(k, np.mean(powers, 0), np.mean(residuals, 0) if residuals else None, np.mean(eigs, 0),
                         len(originals), names)
    log.info("spectra of %d mesh(es), k=%d%s", res.num_meshes, k,
             "" if res.residual is None else f"; residual power in the lowest 10%: {res.low_frequency_share():.1%}")
    return res


def plot_spectra(result: SpectrumResult, out: Optional[PathLike] = None, title: Optional[str] = None,
                 units: str = "mesh units"):
    """Plot the mean (left) and residual (right) power spectra on log axes; returns the Figure.

    Writes a PNG when ``out`` is given (atomic).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    panels = 1 if result.residual is None else 2
    fig = Figure(figsize=(5.2 * panels, 3.9), dpi=110, facecolor="white")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, panels, squeeze=False)[0]
    idx = np.arange(result.k)
    series = [("original meshes: mean power spectrum", result.original, "tab:blue")]
    if result.residual is not None:
        series.append(("residual (watermarked − original)", result.residual, "tab:red"))
    for ax, (name, spec, colour) in zip(axes, series):
        positive = np.where(spec > 0, spec, np.nan)
        ax.plot(idx, positive, color=colour, lw=1.2, marker="o", ms=2.2)
        ax.set_yscale("log")
        if np.isfinite(positive).any():  # hide round-off (~1e-30) below 1e-12 of the peak
            top = np.nanmax(positive)
            ax.set_ylim(bottom=max(np.nanmin(positive), top * 1e-12) / 2, top=top * 2)
        ax.set_xlabel("spectral coefficient index (ordered by Laplace-Beltrami eigenvalue)", fontsize=8.5)
        ax.set_ylabel(f"power |c_i|² ({units}²)", fontsize=9)
        ax.set_title(name, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.tick_params(labelsize=8)
    n = result.num_meshes
    default = f"Cotangent Laplace-Beltrami power spectra: mean of {n} mesh{'es' if n != 1 else ''}, k = {result.k}"
    fig.suptitle(title or default, fontsize=10.5)
    fig.tight_layout()
    if out is not None:
        path = atomic_write(out, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")
        log.info("wrote %s", path)
    return fig


def spectrum_from_files(
    originals: Sequence[PathLike],
    watermarked: Optional[Sequence[PathLike]] = None,
    out: Optional[PathLike] = None,
    k: int = 100,
    title: Optional[str] = None,
) -> SpectrumResult:
    """:func:`compute_spectra` + :func:`plot_spectra` on mesh files (watermarked paired by position)."""
    meshes = [load_vertices_faces(p) for p in originals]
    wm = None
    if watermarked:
        if len(watermarked) != len(originals):
            raise SpectrumError(f"--watermarked: {len(watermarked)} files for {len(originals)} originals "
                                "(give one watermarked file per original, in the same order)")
        wm = []
        for p, q, (v, _) in zip(originals, watermarked, meshes):
            vw, _ = load_vertices_faces(q)
            if len(vw) != len(v):
                raise SpectrumError(f"{q}: has {len(vw)} vertices but {p} has {len(v)} (same vertex order needed)")
            wm.append(vw)
    result = compute_spectra(meshes, wm, k, names=[str(p) for p in originals])
    if out is not None:
        plot_spectra(result, out, title)
    return result


__all__ = [
    "LaplaceBasis",
    "SpectrumError",
    "SpectrumResult",
    "compute_spectra",
    "cotangent_laplacian",
    "laplace_beltrami_basis",
    "plot_spectra",
    "power_spectrum",
    "spectrum_from_files",
]
