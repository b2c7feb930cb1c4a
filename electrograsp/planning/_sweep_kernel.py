"""One AICO sweep compiled with numba: forward, backward and belief messages (see ``Aico._sweep``).

The matrices are small (n or 2n, at most ~60) and there are three solves per time step, so the cost is
call overhead, not flops: through LAPACK each solve costs 20 us unloaded and, on a loaded machine, up
to milliseconds while OpenBLAS threads wait for a core. A compiled LU with partial pivoting has
neither problem. Every solve checks its pivots and the finiteness of its result; a failure returns a
status and the time step instead of raising inside compiled code.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Status codes of :func:`sweep`: no failure, a singular system, a non-finite input or result.
OK, SINGULAR, NONFINITE = 0, 1, 2
#: Stages of a failure: forward message, backward message, belief.
STAGES = ("forward message", "backward message", "belief")

_JIT = {"cache": True, "nogil": True, "fastmath": False}


@njit(**_JIT)
def _lu_solve(k: np.ndarray, b: np.ndarray, rcond_min: float) -> tuple[np.ndarray, int]:
    """Solve k x = b (b (d, c)) by Gaussian elimination with partial pivoting; (x, status). Leaves k, b as they are."""
    x = b.copy()
    return x, _lu_inplace(k.copy(), x, rcond_min)


@njit(**_JIT)
def _lu_inplace(lu: np.ndarray, x: np.ndarray, rcond_min: float) -> int:
    """Solve lu x = b in place by Gaussian elimination with partial pivoting: ``lu`` (the matrix) is
    overwritten by its factors, ``x`` (the right-hand sides (d, c)) by the solution; returns the status
    (a pivot ratio below ``rcond_min`` is SINGULAR, a non-finite input or result NONFINITE)."""
    d = lu.shape[0]
    c = x.shape[1]
    for i in range(d):
        for j in range(d):
            if not np.isfinite(lu[i, j]):
                return NONFINITE
    big = 0.0
    small = np.inf
    for col in range(d):
        piv = col
        best = abs(lu[col, col])
        for r in range(col + 1, d):
            v = abs(lu[r, col])
            if v > best:
                best = v
                piv = r
        if piv != col:
            for j in range(d):
                tmp = lu[col, j]
                lu[col, j] = lu[piv, j]
                lu[piv, j] = tmp
            for j in range(c):
                tmp = x[col, j]
                x[col, j] = x[piv, j]
                x[piv, j] = tmp
        big = max(big, best)
        small = min(small, best)
        if best == 0.0:
            return SINGULAR
        inv = 1.0 / lu[col, col]
        for r in range(col + 1, d):
            f = lu[r, col] * inv
            if f != 0.0:
                lu[r, col] = f
                for j in range(col + 1, d):
                    lu[r, j] -= f * lu[col, j]
                for j in range(c):
                    x[r, j] -= f * x[col, j]
    if small <= rcond_min * big:
        return SINGULAR
    for col in range(d - 1, -1, -1):
        inv = 1.0 / lu[col, col]
        for j in range(c):
            acc = x[col, j]
            for r in range(col + 1, d):
                acc -= lu[col, r] * x[r, j]
            x[col, j] = acc * inv
    for i in range(d):
        for j in range(c):
            if not np.isfinite(x[i, j]):
                return NONFINITE
    return OK


@njit(**_JIT)
def _eye_plus_mm(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = I + a @ b (square), by loops into a preallocated buffer."""
    n, k = a.shape
    m = b.shape[1]
    for i in range(n):
        for j in range(m):
            out[i, j] = 1.0 if i == j else 0.0
        for p in range(k):
            aip = a[i, p]
            if aip != 0.0:
                for j in range(m):
                    out[i, j] += aip * b[p, j]


@njit(**_JIT)
def _mm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b by loops: for these small matrices faster than a BLAS call (its overhead is ~1 us)."""
    n, k = a.shape
    m = b.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            aip = a[i, p]
            if aip != 0.0:
                for j in range(m):
                    out[i, j] += aip * b[p, j]
    return out


@njit(**_JIT)
def _mv(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    n, k = a.shape
    out = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for p in range(k):
            acc += a[i, p] * v[p]
        out[i] = acc
    return out


@njit(**_JIT)
def _sym(m: np.ndarray) -> np.ndarray:
    return 0.5 * (m + m.T)


@njit(**_JIT)
def sweep(x: np.ndarray, r_mat: np.ndarray, r_vec: np.ndarray, a: np.ndarray, cov: np.ndarray,
          lam_scaled: float, damp: float, rcond_min: float, identity_a: bool) -> tuple[np.ndarray, int, int, int]:
    """Belief means (T+1, d) of one sweep, and (status, stage, t) of the first failure (status 0: none).

    ``x`` the linearisation trajectory, ``r_mat (T+1, d, d)`` / ``r_vec (T+1, d)`` the task messages,
    ``a`` the transition, ``cov`` its covariance, ``lam_scaled`` the damping times the prior's scale
    (pull towards ``x``), ``damp`` the total diagonal added to the beliefs' precision; ``identity_a``
    skips the products with ``a`` (the kinematic prior, a = I). A step without a task message passes the
    forward message on without a solve (a final-step task leaves T - 1 such steps).
    """
    steps, d = x.shape
    at = np.ascontiguousarray(a.T)
    active = np.zeros(steps, dtype=np.bool_)
    for t in range(steps):
        for i in range(d):
            if r_vec[t, i] != 0.0:
                active[t] = True
            for j in range(d):
                if r_mat[t, i, j] != 0.0:
                    active[t] = True
    m = np.zeros((steps, d))
    pm = np.zeros((steps, d, d))
    m[1] = _mv(a, x[0])
    pm[1] = cov
    rhs = np.empty((d, d + 1))
    work = np.empty((d, d))
    for t in range(1, steps - 1):
        if active[t]:
            rhs[:, 0] = m[t] + _mv(pm[t], r_vec[t])
            rhs[:, 1:] = pm[t]
            _eye_plus_mm(pm[t], r_mat[t], work)
            status = _lu_inplace(work, rhs, rcond_min)
            if status != OK:
                return x, status, 0, t
            mu = np.ascontiguousarray(rhs[:, 0])
            pp = np.ascontiguousarray(rhs[:, 1:])
        else:
            mu = m[t]
            pp = pm[t]
        if identity_a:
            m[t + 1] = mu
            nxt = pp + cov
        else:
            m[t + 1] = _mv(a, mu)
            nxt = _mm(_mm(a, pp), at) + cov
        pm[t + 1] = _sym(nxt)
    v = np.zeros((steps, d))
    vm = np.zeros((steps, d, d))
    rhs2 = np.empty((d, d + 1))
    lm = np.empty((d, d))
    for t in range(steps - 1, 1, -1):
        for i in range(d):
            for j in range(d):
                lm[i, j] = vm[t, i, j] + r_mat[t, i, j]
            rhs2[i, d] = v[t, i] + r_vec[t, i]
        rhs2[:, :d] = lm
        _eye_plus_mm(lm, cov, work)
        status = _lu_inplace(work, rhs2, rcond_min)
        sol = rhs2
        if status != OK:
            return x, status, 1, t
        if identity_a:
            nxt = np.ascontiguousarray(sol[:, :d])
            v[t - 1] = sol[:, d]
        else:
            nxt = _mm(_mm(at, np.ascontiguousarray(sol[:, :d])), a)
            v[t - 1] = _mv(at, np.ascontiguousarray(sol[:, d]))
        vm[t - 1] = _sym(nxt)
    out = x.copy()
    rhs3 = np.empty((d, 1))
    mm = np.empty((d, d))
    hv = np.empty(d)
    for t in range(1, steps):
        for i in range(d):
            for j in range(d):
                mm[i, j] = vm[t, i, j] + r_mat[t, i, j]
            mm[i, i] += damp
            hv[i] = v[t, i] + r_vec[t, i] + lam_scaled * x[t, i]
        rhs3[:, 0] = m[t] + _mv(pm[t], hv)
        _eye_plus_mm(pm[t], mm, work)
        status = _lu_inplace(work, rhs3, rcond_min)
        if status != OK:
            return x, status, 2, t
        out[t] = rhs3[:, 0]
    return out, OK, 0, 0
