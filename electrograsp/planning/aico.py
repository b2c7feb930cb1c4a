"""Approximate Inference Control (Toussaint, ICML 2009) over q (kinematic) or x = (q, qdot) (dynamic).

The trajectory posterior is a chain of Gaussians: the motion prior links consecutive states, each
task contributes a Gauss-Newton message at its linearisation point,

    R_t = sum_tasks rho_t J^T J,   r_t = sum_tasks rho_t J^T (J qhat_t - (phi(qhat_t) - y_t)),

acting on the q block. One sweep passes forward messages from t = 0 (moment form) and backward
messages from t = T (information form, so that a rank-deficient task, a 3-D target at the last step
only on a 7-DOF arm, needs no inverse of a singular matrix); beliefs combine both with the task
message and a damping lambda I. The new trajectory is the belief means, each step capped, and the
task messages are re-linearised there for the next sweep. Sweeps are accepted or rejected on the true
nonlinear cost, Levenberg-Marquardt style (lambda /5 on acceptance, x10 on rejection).

Cost (the contract's), with q_0 fixed and, in the dynamic case, q_dot_0 = 0:

- kinematic: sum_{t=1..T} (q_t - q_{t-1})^T W (q_t - q_{t-1}) + sum_t sum_tasks rho_t |phi(q_t) - y_t|^2
- dynamic: sum_{t=0..T-1} u_t^T H u_t + task terms, with q_{t+1} = q_t + tau qd_t + tau^2/2 u_t,
  qd_{t+1} = qd_t + tau u_t (unit mass). The prior's transition covariance B H^-1 B^T has rank n; the
  messages never invert it (see :meth:`Aico._sweep`), so no process noise is needed (optional:
  ``AicoParams.process_noise``).

For linear task maps the first sweep lands on the LQR optimum (the tests check this against an
independent least-squares solve).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from .._blas import single_blas_thread
from ..errors import InvalidInputError, SolverError
from . import _sweep_kernel
from .task import Task

__all__ = ["Aico", "AicoParams", "AicoResult", "StopReason"]

log = logging.getLogger(__name__)

StopReason = Literal["ftol", "xtol", "backtracks", "max_iterations"]


@dataclass(frozen=True)
class AicoParams:
    """Parameters of :class:`Aico` (defaults suit reach-and-grasp with T ~ 100)."""

    T: int = 100  # number of steps (the trajectory has T + 1 time slices, q_0 fixed)
    tau: float = 0.01  # step duration [s] (dynamic case)
    dynamic: bool = False  # plan x = (q, qdot) with control cost H, else kinematic with W
    max_iterations: int = 100  # sweeps at most (stop "max_iterations")
    ftol: float = 1e-7  # stop "ftol" when an accepted sweep lowers the cost by less than ftol * cost
    xtol: float = 1e-7  # stop "xtol" when no joint moves more than this in an accepted sweep [rad]
    max_backtracks: int = 8  # stop "backtracks" after this many rejected sweeps in a row
    damping: float = 1e-3  # initial Levenberg-Marquardt damping lambda (relative to the prior's scale)
    damping_up: float = 10.0  # factor on lambda after a rejected sweep
    damping_down: float = 5.0  # divisor of lambda after an accepted sweep
    damping_min: float = 0.0  # lambda never drops below this (0 allowed: the first sweep is exact LQR)
    max_step: float = 0.5  # cap on any joint's change in one sweep [rad]
    process_noise: float = 0.0  # dynamic case: optional transition noise, relative to B H^-1 B^T's scale
    precision_floor: float = 1e-12  # added to every belief precision's diagonal (relative), keeps it PD

    def __post_init__(self) -> None:
        from ..errors import ConfigError

        if not isinstance(self.T, int) or self.T < 1:
            raise ConfigError(f"AicoParams.T must be an integer >= 1, got {self.T!r}")
        for name in ("tau", "max_iterations", "damping_up", "damping_down", "max_step"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"AicoParams.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("ftol", "xtol", "damping", "damping_min", "precision_floor", "max_backtracks",
                     "process_noise"):
            if getattr(self, name) < 0:
                raise ConfigError(f"AicoParams.{name} must be >= 0, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class AicoResult:
    """``q (T+1, n)`` trajectory (``q[0] == q0``); ``qd (T+1, n)`` velocities (dynamic; finite differences
    otherwise); ``cost`` final cost; ``cost_history (iterations+1,)`` accepted costs; ``task_costs``
    {name: (T+1,)} per time step; ``control_cost``; ``iterations`` sweeps run; ``stop_reason``;
    ``seconds``; ``damping`` final lambda."""

    q: np.ndarray
    qd: np.ndarray
    cost: float
    cost_history: np.ndarray
    task_costs: dict[str, np.ndarray]
    control_cost: float
    iterations: int
    stop_reason: StopReason
    seconds: float
    damping: float = field(default=0.0)


#: A system whose pivot ratio (smallest over largest |pivot|) falls below this is refused (SolverError).
RCOND_MIN = 1e-14


class Aico:
    """Plan with AICO from ``q0 (n,)`` under ``tasks``; ``W`` (kinematic) or ``H`` (dynamic) (n, n) or (n,).

    ``init (T+1, n)`` initialises the trajectory (the transferred motion); default: q0 held (or the
    linear interpolation to ``goal`` if given).
    """

    def __init__(self, params: AicoParams, q0, *, W=None, H=None, tasks: list[Task] = (),
                 init: np.ndarray | None = None, goal: np.ndarray | None = None) -> None:
        self.params = params
        self.q0 = np.asarray(q0, dtype=float).ravel()
        n = len(self.q0)
        if not np.isfinite(self.q0).all():
            raise InvalidInputError("AICO: q0 contains NaN or inf")
        prior = W if W is not None else H
        if prior is None:
            raise InvalidInputError("AICO needs the motion prior: W (kinematic) or H (dynamic)")
        prior = np.asarray(prior, dtype=float)
        prior = np.diag(prior) if prior.ndim == 1 else prior
        if prior.shape != (n, n) or not np.allclose(prior, prior.T) or np.linalg.eigvalsh(prior).min() <= 0:
            raise InvalidInputError(f"AICO: W/H must be symmetric positive definite ({n}, {n}), got {prior.shape}")
        self.prior = prior
        self.tasks = list(tasks)
        steps = params.T + 1
        self._sched = [t.schedule(steps) for t in self.tasks]
        if init is not None:
            init = np.asarray(init, dtype=float)
            if init.shape != (steps, n) or not np.isfinite(init).all():
                raise InvalidInputError(f"AICO: init must be a finite ({steps}, {n}) trajectory, got {init.shape}")
            self.init = init.copy()
            self.init[0] = self.q0
        elif goal is not None:
            s = np.linspace(0.0, 1.0, steps)[:, None]
            self.init = (1 - s) * self.q0 + s * np.asarray(goal, dtype=float)
        else:
            self.init = np.tile(self.q0, (steps, 1))
        self._setup_prior()

    # ------------------------------------------------------------------ the motion prior
    def _setup_prior(self) -> None:
        n = len(self.q0)
        p = self.params
        if not p.dynamic:
            self.dim = n
            self.a = np.eye(n)
            self.cov = np.linalg.inv(self.prior)  # transition covariance: cost d^T W d
        else:
            # Internal state x = (q, tau qd): both halves in radians, so the messages stay balanced.
            tau = p.tau
            self.dim = 2 * n
            self.a = np.block([[np.eye(n), np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
            self.bm = tau**2 * np.vstack([0.5 * np.eye(n), np.eye(n)])
            cov = self.bm @ np.linalg.solve(self.prior, self.bm.T)  # rank n: exact, no inverse needed
            self.cov = cov + p.process_noise * np.trace(cov) / (2 * n) * np.eye(2 * n)
        self.cov = 0.5 * (self.cov + self.cov.T)
        # Scale of the prior's precision, for the damping and the precision floor.
        self.scale = float(np.trace(self.prior) / n) / (p.tau**4 if p.dynamic else 1.0)

    # ------------------------------------------------------------------ costs and task messages
    def _task_terms(self, q: np.ndarray):
        """Per task: rho (T+1,), residual (T+1, m), J (T+1, m, n) at trajectory ``q``."""
        out = []
        steps, n = q.shape
        for task, (rho, y) in zip(self.tasks, self._sched, strict=True):
            # Maps are evaluated only where the task has weight: a final-step task costs one evaluation.
            active = np.flatnonzero(rho > 0)
            m = y.shape[1]
            res = np.zeros((steps, m))
            jac = np.zeros((steps, m, n))
            if len(active):
                phi, jj = task.map.evaluate(q[active])
                phi = np.asarray(phi, dtype=float).reshape(len(active), m)
                jj = np.asarray(jj, dtype=float).reshape(len(active), m, n)
                res[active] = task.residual(phi, y[active])
                jac[active] = jj
            if not (np.isfinite(res).all() and np.isfinite(jac).all()):
                raise SolverError(f"AICO: task {task.label} returned NaN or inf")
            out.append((rho, res, jac))
        return out

    def _controls(self, x: np.ndarray) -> np.ndarray:
        """Least-squares controls (T, n) of a state trajectory (dynamic case)."""
        d = x[1:] - x[:-1] @ self.a.T
        return np.linalg.lstsq(self.bm, d.T, rcond=None)[0].T

    def _cost(self, x: np.ndarray, terms=None) -> tuple[float, float, list[np.ndarray]]:
        """The objective: sum d^T W d (kinematic) or sum u^T H u of the least-squares controls (dynamic;
        the sweeps' beliefs satisfy the dynamics, since the prior has no noise off the control space)."""
        n = len(self.q0)
        if terms is None:
            terms = self._task_terms(x[:, :n])
        if self.params.dynamic:
            u = self._controls(x)
            control = float(np.einsum("ti,ij,tj->", u, self.prior, u))
        else:
            d = np.diff(x, axis=0)
            control = float(((d @ self.prior) * d).sum())
        per_task = [rho * (res**2).sum(axis=1) for rho, res, _ in terms]
        return control + float(sum(c.sum() for c in per_task)), control, per_task

    def _messages(self, x: np.ndarray, terms) -> tuple[np.ndarray, np.ndarray]:
        """Task precisions R (T+1, d, d) and vectors r (T+1, d) linearised at ``x``."""
        steps = len(x)
        n = len(self.q0)
        r_mat = np.zeros((steps, self.dim, self.dim))
        r_vec = np.zeros((steps, self.dim))
        q = x[:, :n]
        for rho, res, jac in terms:
            on = np.flatnonzero(rho > 0)  # steps without weight add nothing (a final-step task: one)
            if not len(on):
                continue
            jo, ro = jac[on], rho[on]
            jt = np.swapaxes(jo, 1, 2)
            r_mat[on, :n, :n] += ro[:, None, None] * (jt @ jo)
            # rho J^T (J qhat - residual)
            r_vec[on, :n] += ro[:, None] * (jt @ ((jo @ q[on][..., None])[..., 0] - res[on])[..., None])[..., 0]
        return r_mat, r_vec

    # ------------------------------------------------------------------ one sweep
    def _sweep(self, x: np.ndarray, r_mat: np.ndarray, r_vec: np.ndarray, lam: float) -> np.ndarray:
        """Forward and backward messages with the task messages fixed; returns the belief means.

        Forward messages in moment form (m_t, P_t): from the fixed x_0, P_1 is the transition
        covariance; task messages enter as Kalman updates. Backward messages in information form
        (v_t, V_t), passed through the transition without inverting its covariance Sigma:
        V_t = A^T L (I + Sigma L)^-1 A, v_t = A^T (I + L Sigma)^-1 h with (L, h) the message at t + 1
        times its task message. Beliefs: mu_t = (I + P_t M)^-1 (m_t + P_t h_t), M = V_t + R_t + lambda I.
        Every matrix inverted has the form I + (PSD)(PSD): invertible, whatever the ranks of the
        tasks (a rank-deficient final-step task) or of Sigma (the dynamic prior).
        """
        damp = lam * self.scale + self.params.precision_floor * self.scale
        out, status, stage, t = _sweep_kernel.sweep(np.ascontiguousarray(x), np.ascontiguousarray(r_mat),
                                                    np.ascontiguousarray(r_vec), np.ascontiguousarray(self.a),
                                                    np.ascontiguousarray(self.cov), lam * self.scale, damp,
                                                    RCOND_MIN, not self.params.dynamic)
        if status != _sweep_kernel.OK:
            what = "singular to working precision; raise the damping or the precision floor" \
                if status == _sweep_kernel.SINGULAR else "not finite"
            raise SolverError(f"AICO: the {_sweep_kernel.STAGES[stage]} at t={t} is {what}")
        return out

    # ------------------------------------------------------------------ the loop
    @single_blas_thread
    def solve(self) -> AicoResult:
        """Run sweeps until a stopping rule fires; never returns NaN (SolverError instead)."""
        p = self.params
        t0 = time.perf_counter()
        n = len(self.q0)
        x = self.init.copy()
        if p.dynamic:
            qd = np.gradient(x, p.tau, axis=0)
            qd[0] = 0.0
            x = np.hstack([x, p.tau * qd])
        terms = self._task_terms(x[:, :n])
        cost, _, _ = self._cost(x, terms)
        history = [cost]
        lam = p.damping
        backtracks = 0
        stop: StopReason = "max_iterations"
        it = 0
        for it in range(1, p.max_iterations + 1):  # noqa: B007 - the count is reported after the loop
            r_mat, r_vec = self._messages(x, terms)
            new = self._sweep(x, r_mat, r_vec, lam)
            step = new - x
            big = np.abs(step[:, :n]).max()
            if big > p.max_step:
                step *= p.max_step / big
            cand = x + step
            cand_terms = self._task_terms(cand[:, :n])
            cand_cost, _, _ = self._cost(cand, cand_terms)
            if not np.isfinite(cand_cost):
                raise SolverError("AICO: the cost became non-finite")
            if cand_cost <= cost:
                moved = float(np.abs(step[:, :n]).max())
                gain = cost - cand_cost
                x, terms, cost = cand, cand_terms, cand_cost
                history.append(cost)
                lam = max(lam / p.damping_down, p.damping_min)
                backtracks = 0
                if gain <= p.ftol * max(cost, 1e-300):
                    stop = "ftol"
                    break
                if moved <= p.xtol:
                    stop = "xtol"
                    break
            else:
                lam = max(lam, 1e-6) * p.damping_up
                backtracks += 1
                if backtracks >= p.max_backtracks:
                    stop = "backtracks"
                    break
        cost, control, per_task = self._cost(x, terms)
        q = x[:, :n]
        qd = x[:, n:] / p.tau if p.dynamic else np.gradient(q, p.tau, axis=0)
        seconds = time.perf_counter() - t0
        log.info("AICO: %d sweeps, cost %.6g, stop %s, %.3f s", it, cost, stop, seconds)
        names = [t.label for t in self.tasks]
        return AicoResult(q.copy(), qd.copy(), cost, np.array(history), dict(zip(names, per_task, strict=True)),
                          control, it, stop, seconds, lam)
