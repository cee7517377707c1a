"""L-M: Cho's norm-histogram watermark with displacements optimised for surface fidelity.

Bors and Luo, "Optimized 3D watermarking for minimal surface distortion", IEEE Trans. Image
Processing 22(5), 2013. The bins, bit statistics and blind extraction are those of Cho et al.
(:mod:`lit_meshwm.baselines.bin`); instead of the radial power map, each bin's vertices get the 3D
displacements that keep them closest to the original surface while the bin statistic reaches its
target, found by Levenberg-Marquardt (:func:`scipy.optimize.least_squares`). Smoke-run: see
``tests/baselines/test_lm.py``.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
from scipy.optimize import least_squares

from lit_meshwm.baselines.base import BaselineInputError
from lit_meshwm.baselines.bin import _EDGE_EPS, BinWatermarker, _BinLayout
from lit_meshwm.watermark.budget import face_normals_np

logger = logging.getLogger(__name__)

__all__ = ["LMWatermarker"]

_SOLVERS = ("auto", "lm", "trf")
_AUTO_LM_MAX_VARS = 600  # "auto": dense MINPACK LM up to this many unknowns, sparse TRF above
_BOUND_MARGIN = 0.01  # normalised distance to the bin edges that the bound penalty keeps
_MULTIPLIER_STEPS = 4  # re-solves with a shifted target (method of multipliers)
_TARGET_TOL = 1e-3  # stop when the bin statistic is this close to target, relative to alpha


class LMWatermarker(BinWatermarker):
    r"""Bors and Luo's optimised norm-histogram watermark ("L-M"), blind, ``L`` bits in ``L`` bins.

    From Bors, Luo, `"Optimized 3D watermarking for minimal surface distortion"
    <https://doi.org/10.1109/TIP.2012.2236345>`_ (IEEE TIP 2013). Bins, targets and extraction are
    Cho's (:class:`~lit_meshwm.baselines.bin.BinWatermarker`). For each bin whose statistic misses
    its target, the displacements :math:`d_i` of its vertices (in units of the bin width) minimise

    .. math::
        \sum_i \Big[ \frac{1}{|F_i|} \sum_{f \in F_i} (n_f^\top d_i)^2 + \lambda \|d_i\|^2 \Big]
        + \mu \, (s(d) - s^\star)^2 + \beta \sum_i h(\tilde\rho_i(d))^2

    where :math:`n_f` are the original unit normals of the faces :math:`F_i` around vertex
    :math:`i` (so the first term is the squared distance of the moved vertex to the original
    tangent planes: sliding within the surface is free), :math:`\lambda` bounds the size of the
    displacement, :math:`s` is the bin mean (or variance) with target :math:`s^\star`, and
    :math:`h` keeps each vertex inside its bin. Bins are solved independently, starting from the
    closed-form solution of the linearised problem; any bin that still misses its margin is
    finished with Cho's power map. The surface-distance term replaces the paper's two one-sided
    surface distances (original-to-watermarked and back) by the tangent-plane approximation.

    Args:
        num_bits: message length ``L`` = number of bins (default: ``64``).
        alpha: margin of the bin statistic, as in Bin (default: ``0.1``).
        method: ``"mean"`` (Method I) or ``"variance"`` (Method II) (default: ``"mean"``).
        trim: fraction of vertices at each end of the norm range left out (default: ``0.0``).
        bins: ``"equal_count"`` (edges at order statistics of the norms, no empty bin) or
            ``"uniform"`` (Cho's equal-width bins), as in Bin (default: ``"equal_count"``). The
            default makes the clean round trip exact: the L-M displacements keep every moved
            vertex strictly inside its bin and never move the edge-defining vertices, so the
            extractor recomputes the same order statistics.
        displacement_weight: :math:`\lambda`, penalty on the displacement size relative to the
            tangent-plane distance (default: ``0.1``).
        constraint_weight: :math:`\mu`, penalty on missing the bin target (default: ``1e4``).
        bound_weight: :math:`\beta`, penalty on leaving the bin (default: ``1e2``).
        solver: ``"lm"`` (MINPACK Levenberg-Marquardt, dense Jacobian), ``"trf"`` (sparse
            Jacobian, LSMR) or ``"auto"`` (``"lm"`` for bins up to 200 vertices) (default:
            ``"auto"``).
        max_nfev: evaluation budget of each bin's solve (default: ``100``).
        bisection_steps: bisection steps of the power-map fallback (default: ``40``).
        max_passes: embedding passes, the first plus repairs (default: ``10``).

    Shapes:
        - verts ``(N, 3)``, faces ``(F, 3)``, bits ``(L,)`` -> ``(N, 3)``
        - extract: ``(L,)`` signed margins, as in Bin
    """

    name = "lm"

    def __init__(
        self,
        num_bits: int = 64,
        alpha: float = 0.1,
        method: str = "mean",
        trim: float = 0.0,
        bins: str = "equal_count",
        displacement_weight: float = 0.1,
        constraint_weight: float = 1e4,
        bound_weight: float = 1e2,
        solver: str = "auto",
        max_nfev: int = 100,
        bisection_steps: int = 40,
        max_passes: int = 10,
    ) -> None:
        super().__init__(
            num_bits, alpha, method, trim, bins=bins, bisection_steps=bisection_steps,
            max_passes=max_passes,
        )
        if solver not in _SOLVERS:
            raise BaselineInputError(f"solver: expected one of {_SOLVERS}, got {solver!r}")
        if displacement_weight <= 0 or constraint_weight <= 0 or bound_weight <= 0:
            raise BaselineInputError(
                "displacement_weight, constraint_weight and bound_weight must be > 0"
            )
        self.displacement_weight = float(displacement_weight)
        self.constraint_weight = float(constraint_weight)
        self.bound_weight = float(bound_weight)
        self.solver = solver
        self.max_nfev = int(max_nfev)

    def _repr_args(self) -> dict[str, object]:
        return {
            **super()._repr_args(),
            "displacement_weight": self.displacement_weight,
            "solver": self.solver,
        }

    def _modify(
        self,
        verts: np.ndarray,
        faces: np.ndarray,
        layout: _BinLayout,
        bits: np.ndarray,
        active: np.ndarray,
    ) -> np.ndarray:
        """Solve each ``active`` bin's displacement problem; power-map what still misses."""
        metric_chol = _surface_metric_cholesky(verts, faces, self.displacement_weight)  # (N, 3, 3)
        targets = self._targets(bits)  # (L,)
        editable = layout.editable
        fixed = (layout.bin_id >= 0) & ~editable
        fixed_vals = self._g(layout.x[fixed])
        fixed_sums = np.bincount(layout.bin_id[fixed], weights=fixed_vals, minlength=self.num_bits)
        verts_w = verts.copy()
        for b in np.flatnonzero(active):
            members = np.flatnonzero(editable & (layout.bin_id == b))  # (n,)
            verts_w[members] = self._solve_bin(
                verts[members], metric_chol[members], layout, int(b), float(targets[b]),
                float(fixed_sums[b]), int(layout.counts[b]),
            )
        # Same centre, and every moved vertex kept inside its bin: the bins are unchanged.
        layout_w = self._layout(verts_w, layout.center)
        missed = active & self._needs_change(layout_w, bits)
        if missed.any():
            logger.debug("%s: power-map fallback on %d bins", self.name, int(missed.sum()))
            verts_w = super()._modify(verts_w, faces, layout_w, bits, missed)
        return verts_w

    def _g(self, x: np.ndarray) -> np.ndarray:
        """Per-vertex term of the bin statistic."""
        return x if self.method == "mean" else (2.0 * x - 1.0) ** 2

    def _dg(self, x: np.ndarray) -> np.ndarray:
        return np.ones_like(x) if self.method == "mean" else 4.0 * (2.0 * x - 1.0)

    def _solve_bin(
        self,
        verts_b: np.ndarray,
        chol_b: np.ndarray,
        layout: _BinLayout,
        b: int,
        target: float,
        fixed_sum: float,
        count: int,
    ) -> np.ndarray:
        """Return the moved positions ``(n, 3)`` of the ``n`` editable vertices of bin ``b``."""
        n = verts_b.shape[0]
        width = float(layout.widths[b])
        offset0 = verts_b - layout.center  # (n, 3)
        bin_lo = float(layout.edges[b])
        sqrt_con = np.sqrt(self.constraint_weight)
        sqrt_bnd = np.sqrt(self.bound_weight)
        lo_x, hi_x = _BOUND_MARGIN, 1.0 - _BOUND_MARGIN
        solver = self.solver
        if solver == "auto":
            solver = "lm" if 3 * n <= _AUTO_LM_MAX_VARS else "trf"

        def geometry(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            disp = z.reshape(n, 3)  # (n, 3), in bin widths
            p = offset0 + width * disp  # (n, 3)
            rho = np.linalg.norm(p, axis=1)  # (n,)
            return disp, p / rho[:, None], (rho - bin_lo) / width

        def fun(z: np.ndarray, aim: float) -> np.ndarray:
            disp, _, x = geometry(z)
            r_surf = np.einsum("nij,nj->ni", chol_b, disp).ravel()  # (3n,)
            stat = (self._g(x).sum() + fixed_sum) / count
            r_con = np.array([sqrt_con * (stat - aim)])  # (1,)
            r_bnd = sqrt_bnd * (np.maximum(x - hi_x, 0.0) + np.maximum(lo_x - x, 0.0))  # (n,)
            return np.concatenate([r_surf, r_con, r_bnd])

        rows_surf = np.repeat(np.arange(3 * n), 3)
        # Block-diagonal surface rows: entry (i, r, c) sits at row 3i + r, column 3i + c.
        cols_surf = np.broadcast_to(
            3 * np.arange(n)[:, None, None] + np.arange(3)[None, None, :], (n, 3, 3)
        ).ravel()

        def jac(z: np.ndarray, aim: float) -> np.ndarray | sp.csr_matrix:
            _, unit, x = geometry(z)
            d_con = sqrt_con * (self._dg(x) / count)[:, None] * unit  # (n, 3)
            side = (x > hi_x).astype(float) - (x < lo_x).astype(float)  # (n,)
            d_bnd = sqrt_bnd * side[:, None] * unit  # (n, 3)
            vals = np.concatenate([chol_b.ravel(), d_con.ravel(), d_bnd.ravel()])
            rows_bnd = 3 * n + 1 + np.repeat(np.arange(n), 3)
            rows = np.concatenate([rows_surf, np.full(3 * n, 3 * n), rows_bnd])
            cols = np.concatenate([cols_surf, np.arange(3 * n), np.arange(3 * n)])
            j = sp.csr_matrix((vals, (rows, cols)), shape=(4 * n + 1, 3 * n))
            return j.toarray() if solver == "lm" else j

        z = self._linearised_start(offset0, chol_b, layout, b, target, fixed_sum, count)
        kwargs = {"tr_solver": "lsmr"} if solver == "trf" else {}
        # Method of multipliers on the target: a finite penalty stops short of the target by an
        # amount proportional to the pull of the surface term; shift the aim and re-solve.
        aim = target
        for _ in range(_MULTIPLIER_STEPS):
            result = least_squares(
                fun, z, jac=jac, method=solver, max_nfev=self.max_nfev, xtol=1e-10, ftol=1e-10,
                gtol=1e-10, args=(aim,), **kwargs,
            )
            z = result.x
            stat = (self._g(geometry(z)[2]).sum() + fixed_sum) / count
            if abs(stat - target) <= _TARGET_TOL * self.alpha:
                break
            aim += target - stat
        _, unit, x = geometry(z)
        # Hard guarantee that nobody leaves the bin: clamp the norm along the moved ray.
        x_safe = np.clip(x, _EDGE_EPS, 1.0 - _EDGE_EPS)
        return layout.center + unit * (bin_lo + x_safe * width)[:, None]

    def _linearised_start(
        self,
        offset0: np.ndarray,
        chol_b: np.ndarray,
        layout: _BinLayout,
        b: int,
        target: float,
        fixed_sum: float,
        count: int,
    ) -> np.ndarray:
        """Minimum-cost displacement of the linearised problem: ``d_i = mu M_i^-1 g'_i u_i``."""
        rho = np.linalg.norm(offset0, axis=1)  # (n,)
        unit = offset0 / rho[:, None]  # (n, 3)
        x = (rho - layout.edges[b]) / layout.widths[b]  # (n,)
        stat = (self._g(x).sum() + fixed_sum) / count
        grad = self._dg(x)[:, None] * unit / count  # (n, 3): d stat / d d_i
        metric = np.einsum("nki,nkj->nij", chol_b, chol_b)  # (n, 3, 3) M_i = R_i^T R_i
        m_inv_grad = np.linalg.solve(metric, grad[..., None])[..., 0]  # (n, 3)
        denom = float(np.sum(grad * m_inv_grad))
        if denom <= 0:
            return np.zeros(offset0.size)
        return ((target - stat) / denom * m_inv_grad).ravel()


def _surface_metric_cholesky(
    verts: np.ndarray, faces: np.ndarray, displacement_weight: float
) -> np.ndarray:
    """Per-vertex ``R_i`` (``(N, 3, 3)``) with ``R_i^T R_i = mean_f n_f n_f^T + lambda I``.

    ``|R_i d|^2`` is then the mean squared distance of ``v_i + d`` to the planes of the original
    faces around ``v_i``, plus ``lambda |d|^2``.
    """
    normals, _ = face_normals_np(verts, faces)  # (F, 3)
    outer = normals[:, :, None] * normals[:, None, :]  # (F, 3, 3)
    metric = np.zeros((verts.shape[0], 3, 3))
    for corner in range(3):
        np.add.at(metric, faces[:, corner], outer)
    valence = np.bincount(faces.ravel(), minlength=verts.shape[0])  # (N,)
    metric /= np.maximum(valence, 1)[:, None, None]
    metric += displacement_weight * np.eye(3)
    return np.transpose(np.linalg.cholesky(metric), (0, 2, 1))  # (N, 3, 3), upper R_i
