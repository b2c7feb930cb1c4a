"""The charge solve: collocation of P s = 1 at the triangle barycentres.

Unknowns are the surface densities ``s (L,)`` in units of 4 pi eps0 V [V/m], so that the potential is
``sum_l s_l I_l(x)`` [V] with the object at 1 V, the triangle charges are ``q_l = s_l A_l`` and the
capacitance is ``C / (4 pi eps0) = sum_l q_l`` [m] (unit sphere: 1).

Up to ``SolveParams.direct_max`` triangles the dense system, self terms in closed form, is solved by LU
(float32 factors refined against the float64 matrix, as LAPACK's ``dsgesv``): exact to rounding, where
the paper used a least-squares pseudo-inverse. Beyond it,
GMRES with a Jacobi preconditioner works on an operator that is the closed form for the near pairs
(a sparse matrix) plus point charges for the far pairs, computed on the fly: O(L) memory.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .._blas import blas_threads
from ..errors import SolverError
from . import _kernels as K
from .geometry import TriangleGeometry
from .params import SolveParams

__all__ = ["ChargeSolution", "assemble_matrix", "solve_density"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ChargeSolution:
    """Result of the charge solve.

    ``density (L,)`` [V/m, units of 4 pi eps0]; ``residual`` = |P s - 1|_2 / |1|_2 of the operator that
    was solved; ``method`` "direct" or "iterative"; ``iterations`` (GMRES inner iterations, 0 for LU);
    ``seconds`` wall time of assembly and solve.
    """

    density: np.ndarray
    residual: float
    method: str
    iterations: int
    seconds: float


def _near2(geom: TriangleGeometry, factor: float) -> np.ndarray:
    return (factor * geom.diameter) ** 2


#: Assembly uses the closed form within this many triangle diameters, a 7-point rule beyond
#: (worst relative error of an entry, measured over random triangles: 1.2e-7).
ASSEMBLY_NEAR_FACTOR = 3.0


def assemble_matrix(geom: TriangleGeometry, *, exact: bool = False) -> np.ndarray:
    """Collocation matrix P (L, L) at the barycentres [m]; ``exact`` uses the closed form everywhere."""
    if exact:
        return K.assemble(geom.centroid, *geom.kernel_args)
    from ._flux import _B, _W

    pts = np.einsum("kj,ljd->kld", _B, geom.verts)  # (7, L, 3) quadrature points
    qw = np.ascontiguousarray(_W[:, None] * geom.area[None, :])
    near2 = _near2(geom, ASSEMBLY_NEAR_FACTOR)
    buckets = K.build_near_buckets(geom.centroid, near2)
    return K.assemble_split(geom.centroid, *geom.kernel_args, *(np.ascontiguousarray(pts[..., i]) for i in range(3)),
                            qw, geom.centroid, near2, *buckets)


#: BLAS threads of the charge solve: one, so that its result is the same bits on any core count (the assembly, in
#: numba, is parallel and exact: each matrix entry is computed alone). On 2 cores a second thread saved < 0.5 s
#: of a 5120-triangle solve.
SOLVE_BLAS_THREADS = 1


def solve_density(geom: TriangleGeometry, params: SolveParams = SolveParams()) -> ChargeSolution:
    """Solve P s = 1 for the densities of ``geom``; raises :class:`SolverError` if it cannot."""
    n = len(geom)
    method = params.method
    if method == "auto":
        method = "direct" if n <= params.direct_max else "iterative"
    t0 = time.perf_counter()
    # A threaded LU (or GMRES's BLAS) sums in an order that depends on the thread count: the densities would differ
    # in their last bits between machines, and the planning and simulation downstream amplify that (a report from
    # charges solved on two threads differed from the one-thread report by one or two trials of ten).
    with blas_threads(SOLVE_BLAS_THREADS):
        if method == "direct":
            sol = _solve_direct(geom)
        else:
            sol = _solve_iterative(geom, params)
    density, residual, iterations = sol
    seconds = time.perf_counter() - t0
    if not np.isfinite(density).all():
        raise SolverError(f"charge solve ({method}) produced non-finite densities for {n} triangles")
    log.info("charge solve: %d triangles, %s, residual %.2e, %d iterations, %.2f s", n, method, residual,
             iterations, seconds)
    return ChargeSolution(density, residual, method, iterations, seconds)


#: Iterative refinement of the float32 LU stops when the float64 residual falls below this (relative).
REFINE_RTOL = 1e-14
#: ... or after this many steps; it then falls back to a float64 LU (the float32 one was too coarse).
REFINE_MAXSTEPS = 12


def _solve_direct(geom: TriangleGeometry) -> tuple[np.ndarray, float, int]:
    """Dense LU with mixed-precision iterative refinement (the scheme of LAPACK's dsgesv).

    A float32 LU costs a third of a float64 one; refining against the float64 matrix recovers a
    float64-accurate solution in a few matrix-vector products, unless the system is too ill-conditioned
    for float32, in which case we factorise in float64.
    """
    p = assemble_matrix(geom)
    n = len(geom)
    ones = np.ones(n)
    if not np.isfinite(p).all():
        raise SolverError(f"collocation matrix of {n} triangles has non-finite entries; check the mesh")
    try:
        lu32 = scipy.linalg.lu_factor(p.astype(np.float32), check_finite=False, overwrite_a=True)
        x = scipy.linalg.lu_solve(lu32, ones.astype(np.float32), check_finite=False).astype(np.float64)
        steps = 0
        res = ones - p @ x
        prev = np.inf
        while steps < REFINE_MAXSTEPS:
            rel = np.linalg.norm(res) / np.sqrt(n)
            if rel < REFINE_RTOL or not rel < 0.5 * prev:
                break
            prev = rel
            x += scipy.linalg.lu_solve(lu32, res.astype(np.float32), check_finite=False)
            res = ones - p @ x
            steps += 1
        rel = float(np.linalg.norm(res) / np.sqrt(n))
        if not rel < REFINE_FALLBACK:
            log.info("float32 LU refinement stalled at residual %.1e; factorising in float64", rel)
            x = scipy.linalg.lu_solve(scipy.linalg.lu_factor(p, check_finite=False), ones, check_finite=False)
            rel = float(np.linalg.norm(ones - p @ x) / np.sqrt(n))
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise SolverError(f"collocation matrix of {n} triangles cannot be factorised: {exc}") from exc
    return x, rel, 0


#: A refined solution with a residual above this goes to the float64 LU.
REFINE_FALLBACK = 1e-12


class NearFarOperator(scipy.sparse.linalg.LinearOperator):
    """The collocation operator at the barycentres as near closed form + far point charges."""

    def __init__(self, geom: TriangleGeometry, near_factor: float) -> None:
        n = len(geom)
        super().__init__(dtype=np.float64, shape=(n, n))
        self.geom = geom
        self.near2 = _near2(geom, near_factor)
        c = geom.centroid
        self.cx, self.cy, self.cz = (np.ascontiguousarray(c[:, i]) for i in range(3))
        counts = K.near_pairs_count(c, self.cx, self.cy, self.cz, self.near2)
        indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        cols, vals = K.near_matrix(c, *geom.kernel_args, self.cx, self.cy, self.cz, self.near2, indptr)
        self.near = scipy.sparse.csr_matrix((vals, cols, indptr), shape=(n, n))
        self.diagonal = self.near.diagonal()

    def _matvec(self, s: np.ndarray) -> np.ndarray:
        s = np.ascontiguousarray(s, dtype=np.float64).ravel()
        far = K.far_matvec(self.geom.centroid, self.cx, self.cy, self.cz, s * self.geom.area, self.near2)
        return self.near @ s + far


def _solve_iterative(geom: TriangleGeometry, params: SolveParams) -> tuple[np.ndarray, float, int]:
    op = NearFarOperator(geom, params.near_factor)
    n = len(geom)
    ones = np.ones(n)
    inv_diag = 1.0 / op.diagonal
    precond = scipy.sparse.linalg.LinearOperator((n, n), matvec=lambda r: inv_diag * r, dtype=np.float64)
    count = [0]

    def callback(_):
        count[0] += 1

    x0 = inv_diag.copy()
    density, info = scipy.sparse.linalg.gmres(op, ones, x0=x0, rtol=params.gmres_rtol, atol=0.0,
                                              restart=params.gmres_restart, maxiter=params.gmres_maxiter,
                                              M=precond, callback=callback, callback_type="pr_norm")
    residual = float(np.linalg.norm(op @ density - ones) / np.sqrt(n))
    if info != 0:
        raise SolverError(f"GMRES did not reach rtol {params.gmres_rtol:g} for {n} triangles after "
                          f"{count[0]} iterations (residual {residual:.2e}); raise gmres_maxiter or "
                          "use method='direct'")
    return density, residual, count[0]
