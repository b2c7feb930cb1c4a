"""A smooth grasp quality for the planner: a smoothed L1 Q-distance whose sign is that of epsilon.

What is smoothed
----------------
With ``h(d) = max_a d . w_a`` the support function of the wrench hull ``K = conv(w_a)``, the signed
epsilon is ``min_{|d|_2 = 1} h(d)`` (the inscribed radius when the origin is inside, minus the distance
to ``K`` when it is outside). Minimising over the Euclidean sphere S^5 is not convex and a fixed sample
of S^5 is far too coarse to get the sign right near the boundary (a cap of separating directions of
angular radius ``|eps| / |w|`` is easily missed). Because ``h`` is positively homogeneous, its sign on any
star-shaped surface around the origin is the same, and on the unit L-infinity sphere (the 12 faces
``d_k = ±1``, ``|d_j| <= 1``) the minimisation splits into 12 convex problems::

    Q_inf = min_{|d|_inf = 1} h(d)

This is Zhu and Wang's Q-distance (2003) with Q the unit L1 ball of R^6 (the cross-polytope): the
L1 inscribed radius of ``K`` when force closure (``eps <= Q_inf <= sqrt(6) eps``), minus the L1 distance
to ``K`` otherwise (``Q_inf <= eps < 0``). It has exactly the sign of epsilon. The L1 ball is not
rotation invariant, so forces and torques are expressed in the grasp frame of
:mod:`~electrograsp.grasp.wrenches` (``[R^T f; R^T tau]``), which moves with the grasp: ``Q`` is
invariant under rigid motions, like epsilon.

The smoothing (temperature ``T``, ``N`` wrenches)::

    V_f = min_{y in R^5} T log(mean_a exp(w_a . d_f(y) / T)) + kappa sum_j relu(|y_j| - 1)^2 + r |y|^2 / 2
    Q   = -T log sum_f exp(-V_f / T) - 5 r / 2

with ``d_f(y)`` the face's fixed coordinate ``±1`` and free coordinates ``y``: a log-mean-exp for the max
over wrenches (between ``max - T log N`` and ``max``), a quadratic penalty ``kappa`` for leaving the face's
box instead of a hard box (when force closure the minimum over the whole hyperplane ``d_k = ±1`` is
never below ``Q_inf``, so the penalty costs nothing there; when not, it keeps the problem bounded), a
ridge ``r = 1e-3 T`` that makes each problem strictly convex when the wrenches do not span R^6, and a
soft-min over the 12 faces. Each ``V_f`` is the value of a strictly convex problem, hence ``C^1`` in the
wrenches (``C^inf`` away from the kinks of the penalty, whose second derivative jumps), and so is ``Q``.

Guarantees (proved from the bounds above; tested):

- not force closure  =>  ``Q < 0`` and ``Q <= eps``;
- force closure      =>  ``eps - T (log(12 N) + 5e-3 / 2) <= Q <= sqrt(6) eps``.

So ``Q > 0`` implies force closure, and the sign disagrees with epsilon's only for force-closure grasps
with ``eps < T log(12 N)`` (6e-4 for the default ``T = 1e-4`` and 32 wrenches). A planner that wants a
smoother landscape raises ``T``: the measure stays conservative, its band grows linearly with ``T``.

Solver and gradient
-------------------
The 12 problems are solved together by damped Newton steps (5 x 5 systems) with a continuation of the
temperature from 0.01 down to ``T`` (factors of 10), to machine precision. The gradient is analytic with respect to the
wrenches (envelope theorem: ``dQ/dw_a = sum_f sigma_f pi_fa d_f``, the face soft-min weights times the
wrench soft-max weights times the minimising direction) and is chained to the points by central
differences of the closed-form wrench map :func:`~electrograsp.grasp.wrench_basis` (no optimisation in
the differences; it covers the default centre, the default torque scale and the grasp frame alike).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InvalidInputError
from . import _validate
from .wrenches import _reference, _wrenches

__all__ = ["DEFAULT_TEMPERATURE", "SmoothQuality", "smooth_quality", "smooth_quality_and_gradient",
           "smooth_quality_warm"]

#: Default temperature ``T`` of the soft max and min (wrench units: dimensionless).
DEFAULT_TEMPERATURE = 1e-4
#: ``kappa``: weight of the quadratic penalty for leaving a face of the L-infinity sphere.
BOX_PENALTY = 10.0
#: ``r / T``: the ridge that keeps each face problem strictly convex, relative to the temperature.
RIDGE_FRACTION = 1e-3
#: First temperature of the continuation, and the factor between successive temperatures.
CONTINUATION_START = 0.01
CONTINUATION_FACTOR = 10.0
#: Newton stops when half the squared Newton decrement (~ the gap to the minimum) is below this, times
#: the stage's temperature on intermediate stages; the final stage uses FINAL_NEWTON_TOL.
STAGE_NEWTON_TOL = 1e-6
FINAL_NEWTON_TOL = 1e-15
#: Newton iterations per stage, and step halvings per line search (Armijo constant ARMIJO).
NEWTON_MAX_ITER = 100
LINE_SEARCH_MAX = 30
ARMIJO = 0.25
#: Largest Newton step in a face's coordinates (the box is [-1, 1]^5).
MAX_STEP = 0.5
#: Relative round-off of a face objective, forgiven by the line search.
ROUNDOFF = 1e-15
#: Central-difference step through the wrench map, relative to the torque scale ``rho``.
FD_STEP = 1e-6

_DIM = 6
#: The 12 faces of the L-infinity sphere: (fixed coordinate, its sign).
_FACES = [(k, s) for k in range(_DIM) for s in (1.0, -1.0)]


class SmoothQuality(NamedTuple):
    """The smooth quality and its gradient with respect to the contact points."""

    value: float
    #: (k, 3) float: dQ / dp_i [1/m].
    gradient: np.ndarray


def smooth_quality(points, normals, mu, edges=8, center=None, torque_scale=None,
                   temperature=DEFAULT_TEMPERATURE) -> float:
    """The smoothed L1 Q-distance ``Q`` of the module docstring: positive only if force closure.

    Arguments are those of :func:`electrograsp.grasp.epsilon` plus ``temperature`` ``T > 0`` (the
    width of the soft max and min, in the dimensionless wrench units).
    """
    w, _ = _prepare(points, normals, mu, edges, center, torque_scale, temperature)
    return _solve(w, float(temperature))[0]


def smooth_quality_warm(points, normals, mu, edges=8, center=None, torque_scale=None,
                        temperature=DEFAULT_TEMPERATURE, start: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """:func:`smooth_quality` and the 12 face minimisers ``(12, 5)``, solved from ``start`` (the minimisers
    of a nearby grasp, as in finite differences) at the final temperature without the continuation.

    Each face problem is strictly convex, so its minimiser is unique and Newton from any start reaches it to
    the same tolerance: the value equals :func:`smooth_quality`'s to round-off (tested); only the work
    differs (a few iterations from a close start instead of a continuation from zero).
    """
    w, _ = _prepare(points, normals, mu, edges, center, torque_scale, temperature)
    if start is not None:
        start = np.asarray(start, dtype=float)
        if start.shape != (len(_FACES), _DIM - 1) or not np.isfinite(start).all():
            raise InvalidInputError(f"start must be the finite ({len(_FACES)}, {_DIM - 1}) face minimisers of a "
                                    f"previous solve, got shape {start.shape}")
    value, _, y = _solve(w, float(temperature), start)
    return value, y


def smooth_quality_and_gradient(points, normals, mu, edges=8, center=None, torque_scale=None,
                                temperature=DEFAULT_TEMPERATURE) -> SmoothQuality:
    """``Q`` and ``dQ/dpoints`` ``(k, 3)`` [1/m], the normals held fixed (a default ``center`` and
    ``torque_scale`` move with the points, given ones do not).

    The gradient is analytic in the wrenches (envelope theorem) and chained to the points by central
    differences of the closed-form wrench map, step FD_STEP * rho (see the module docstring); it matches
    central differences of :func:`smooth_quality` itself to ~1e-6 relative.
    """
    w, args = _prepare(points, normals, mu, edges, center, torque_scale, temperature)
    value, grad_w, _ = _solve(w, float(temperature))
    p, n, mu_, m, c, rho_arg = args
    h = FD_STEP * _reference(p, c, rho_arg)[1]
    grad = np.empty_like(p)
    for i in range(p.shape[0]):
        for x in range(3):
            plus, minus = p.copy(), p.copy()
            plus[i, x] += h
            minus[i, x] -= h
            dw = (_wrenches(plus, n, mu_, m, c, rho_arg, in_grasp_frame=True)
                  - _wrenches(minus, n, mu_, m, c, rho_arg, in_grasp_frame=True))
            grad[i, x] = np.sum(grad_w * dw) / (2.0 * h)
    return SmoothQuality(value, grad)


def _prepare(points, normals, mu, edges, center, torque_scale, temperature):
    p, n = _validate.contacts(points, normals, dim=3)
    args = (p, n, _validate.friction(mu), _validate.edges(edges), _validate.center(center, 3),
            _validate.positive("torque_scale", torque_scale))
    _validate.positive("temperature", temperature, allow_none=False)
    return _wrenches(*args, in_grasp_frame=True), args


def _solve(w: np.ndarray, temp: float, start: np.ndarray | None = None):
    """``(Q, dQ/dW, y)`` for the ``(N, 6)`` wrenches ``w``, ``y (12, 5)`` the face minimisers; from ``start`` at
    the final temperature only, else by the continuation from zero."""
    n_w = w.shape[0]
    ridge = RIDGE_FRACTION * temp
    fixed = np.array([k for k, _ in _FACES])
    sign = np.array([s for _, s in _FACES])
    free = np.array([[j for j in range(_DIM) if j != k] for k in fixed])   # (12, 5)
    b = sign[:, None] * w[:, fixed].T                                       # (12, N)
    a = np.transpose(w[:, free], (1, 0, 2))                                 # (12, N, 5)
    y = np.zeros((len(_FACES), _DIM - 1)) if start is None else start.copy()

    temps = []
    t = max(CONTINUATION_START, temp)
    while start is None and t > temp * (1.0 + 1e-9):
        temps.append(t)
        t /= CONTINUATION_FACTOR
    temps.append(temp)
    for stage, t in enumerate(temps):
        final = stage == len(temps) - 1
        y = _newton(a, b, y, t, RIDGE_FRACTION * t, FINAL_NEWTON_TOL if final else STAGE_NEWTON_TOL * t)

    values, _, _, pi = _objective(a, b, y, temp, ridge, n_w, derivatives=True)
    z = -values / temp
    sigma = np.exp(z - z.max())
    q = float(-temp * (z.max() + np.log(sigma.sum())) - 0.5 * (_DIM - 1) * ridge)
    sigma /= sigma.sum()
    d = np.empty((len(_FACES), _DIM))
    d[np.arange(len(_FACES)), fixed] = sign
    np.put_along_axis(d, free, y, axis=1)
    grad_w = np.einsum("f,fn,fj->nj", sigma, pi, d)
    return q, grad_w, y


def _objective(a, b, y, temp, ridge, n_w, derivatives=False):
    """Face objectives ``F_f(y_f)`` (12,), and with ``derivatives`` also their gradients (12, 5),
    Hessians (12, 5, 5) and the wrench soft-max weights ``pi`` (12, N)."""
    zs = (b + np.matmul(a, y[:, :, None])[:, :, 0]) / temp
    top = zs.max(axis=1)
    e = np.exp(zs - top[:, None])
    total = e.sum(axis=1)
    excess = np.maximum(np.abs(y) - 1.0, 0.0)
    f = temp * (top + np.log(total) - np.log(n_w)) + BOX_PENALTY * np.sum(excess**2, axis=1) \
        + 0.5 * ridge * np.sum(y**2, axis=1)
    if not derivatives:
        return f
    pi = e / total[:, None]
    mean_a = np.matmul(pi[:, None, :], a)[:, 0, :]
    g = mean_a + 2.0 * BOX_PENALTY * excess * np.sign(y) + ridge * y
    hess = (np.matmul(np.swapaxes(a * pi[:, :, None], 1, 2), a) - mean_a[:, :, None] * mean_a[:, None, :]) / temp
    diag = 2.0 * BOX_PENALTY * (excess > 0.0) + ridge
    hess[:, np.arange(_DIM - 1), np.arange(_DIM - 1)] += diag
    return f, g, hess, pi


def _newton(a, b, y, temp, ridge, tol):
    """Damped Newton on the 12 face problems at once (Armijo backtracking per face)."""
    n_w = b.shape[1]
    active = np.ones(len(y), dtype=bool)
    for _ in range(NEWTON_MAX_ITER):
        f, g, hess, _ = _objective(a, b, y, temp, ridge, n_w, derivatives=True)
        step = -np.linalg.solve(hess, g[:, :, None])[:, :, 0]
        decrement = -np.sum(g * step, axis=1)
        active &= 0.5 * decrement > tol
        if not active.any():
            break
        # Where the soft max is nearly linear (one dominant wrench) the Hessian is tiny and the Newton
        # step huge: cap it (a trust region in the face's coordinates) before the line search.
        length = np.max(np.abs(step), axis=1)
        cap = np.minimum(1.0, MAX_STEP / np.maximum(length, MAX_STEP))
        step *= cap[:, None]
        decrement *= cap
        size = np.where(active, 1.0, 0.0)
        slack = ROUNDOFF * (1.0 + np.abs(f))          # a rise at round-off level is no rise
        for _ in range(LINE_SEARCH_MAX):
            trial = _objective(a, b, y + size[:, None] * step, temp, ridge, n_w)
            short = active & (trial > f - ARMIJO * size * decrement + slack)
            if not short.any():
                break
            size[short] *= 0.5
        else:
            active &= ~short                        # no decrease at round-off level: converged
            size[short] = 0.0
        y = y + size[:, None] * step
    return y
