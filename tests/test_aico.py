"""AICO against the LQR optimum computed independently (dense least squares), and its robustness."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp.errors import InvalidInputError
from electrograsp.planning import Aico, AicoParams, LinearMap, Task, TaskMap

#: The optimum must be reached to this (relative to the trajectory's scale).
OPT_TOL = 1e-6


def _lstsq_kinematic(q0, w, tasks, steps):
    """argmin sum (q_t - q_{t-1})^T W (.) + sum rho_t |A q_t + b - y_t|^2 over q_1..q_T (q_0 fixed)."""
    n = len(q0)
    T = steps - 1
    rows, rhs = [], []
    lw = np.linalg.cholesky(w).T  # W = L^T L
    for t in range(1, steps):
        blk = np.zeros((n, T * n))
        blk[:, (t - 1) * n:t * n] = lw
        r = np.zeros(n)
        if t > 1:
            blk[:, (t - 2) * n:(t - 1) * n] = -lw
        else:
            r = lw @ q0
        rows.append(blk)
        rhs.append(r)
    for task in tasks:
        rho, y = task.schedule(steps)
        a, b = task.map.a, task.map.b
        for t in range(1, steps):
            blk = np.zeros((len(a), T * n))
            blk[:, (t - 1) * n:t * n] = np.sqrt(rho[t]) * a
            rows.append(blk)
            rhs.append(np.sqrt(rho[t]) * (y[t] - b))
    sol = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    return np.vstack([q0, sol.reshape(T, n)])


def _lstsq_dynamic(q0, h, tasks, steps, tau):
    """argmin sum u_t^T H u_t + tasks, q_{t+1} = q_t + tau qd_t + tau^2/2 u_t, qd_{t+1} = qd_t + tau u_t."""
    n = len(q0)
    T = steps - 1
    a = np.block([[np.eye(n), tau * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    bm = np.vstack([0.5 * tau**2 * np.eye(n), tau * np.eye(n)])
    x0 = np.concatenate([q0, np.zeros(n)])
    # x_t = A^t x0 + sum_s A^(t-1-s) B u_s: maps u (T n) -> q_t.
    maps = [np.zeros((2 * n, T * n))]
    offs = [x0]
    for t in range(1, steps):
        m = a @ maps[-1]
        m[:, (t - 1) * n:t * n] += bm
        maps.append(m)
        offs.append(a @ offs[-1])
    rows, rhs = [], []
    lh = np.linalg.cholesky(h).T
    for t in range(T):
        blk = np.zeros((n, T * n))
        blk[:, t * n:(t + 1) * n] = lh
        rows.append(blk)
        rhs.append(np.zeros(n))
    for task in tasks:
        rho, y = task.schedule(steps)
        am, b = task.map.a, task.map.b
        for t in range(1, steps):
            rows.append(np.sqrt(rho[t]) * am @ maps[t][:n])
            rhs.append(np.sqrt(rho[t]) * (y[t] - b - am @ offs[t][:n]))
    u = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    return np.array([(maps[t] @ u + offs[t])[:n] for t in range(steps)])


def _problem(n=7, m=3, T=40, seed=0, final_only=False):
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-1, 1, n)
    a = rng.normal(size=(m, n))
    target = rng.normal(size=(T + 1, m))
    tasks = [Task(LinearMap(a, rng.normal(size=m)), rho=1e2, target=target[-1] if final_only else target,
                  final_only=final_only),
             Task(LinearMap(np.eye(n)), rho=np.linspace(0.1, 1.0, T + 1), target=rng.uniform(-1, 1, n))]
    w = np.diag(rng.uniform(1.0, 3.0, n)) * 1e2
    return q0, w, tasks


@pytest.mark.parametrize("final_only", [False, True])
def test_kinematic_first_sweep_is_the_lqr_optimum(final_only):
    q0, w, tasks = _problem(final_only=final_only)
    T = 40
    res = Aico(AicoParams(T=T, damping=0.0, max_iterations=2, max_step=1e9), q0, W=w, tasks=tasks).solve()
    opt = _lstsq_kinematic(q0, w, tasks, T + 1)
    assert np.abs(res.q - opt).max() < OPT_TOL * max(1.0, np.abs(opt).max())
    assert np.array_equal(res.q[0], q0)


@pytest.mark.parametrize("final_only", [False, True])
def test_dynamic_first_sweep_is_the_lqr_optimum(final_only):
    q0, h, tasks = _problem(n=4, m=2, T=30, seed=1, final_only=final_only)
    T, tau = 30, 0.05
    params = AicoParams(T=T, tau=tau, dynamic=True, damping=0.0, max_iterations=2, max_step=1e9)
    res = Aico(params, q0, H=h * 1e-4, tasks=tasks).solve()
    opt = _lstsq_dynamic(q0, h * 1e-4, tasks, T + 1, tau)
    assert np.abs(res.q - opt).max() < OPT_TOL * max(1.0, np.abs(opt).max())
    assert np.allclose(res.qd[0], 0.0, atol=1e-6)


def test_default_damping_converges_to_the_optimum_in_a_few_sweeps():
    q0, w, tasks = _problem(seed=3)
    res = Aico(AicoParams(T=40), q0, W=w, tasks=tasks).solve()
    opt = _lstsq_kinematic(q0, w, tasks, 41)
    assert res.iterations <= 6
    assert np.abs(res.q - opt).max() < 1e-5
    assert res.stop_reason in ("ftol", "xtol")
    assert np.all(np.diff(res.cost_history) <= 1e-12 * res.cost_history[0])


class _Arm2(TaskMap):
    """Fingertip (x, y) of a planar 2-link arm with unit links: a nonlinear, bounded map."""

    dim = 2
    name = "tip"

    def evaluate(self, q):
        q = np.atleast_2d(q)
        c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
        c12, s12 = np.cos(q[:, 0] + q[:, 1]), np.sin(q[:, 0] + q[:, 1])
        phi = np.stack([c1 + c12, s1 + s12], axis=1)
        jac = np.stack([np.stack([-s1 - s12, -s12], axis=1), np.stack([c1 + c12, c12], axis=1)], axis=1)
        return phi, jac


def test_nonlinear_reach_converges_and_task_jacobian_matches_fd():
    arm = _Arm2()
    q = np.array([[0.3, 0.8], [1.0, -0.4]])
    _, jac = arm.evaluate(q)
    h = 1e-6
    fd = np.stack([(arm.evaluate(q + h * e)[0] - arm.evaluate(q - h * e)[0]) / (2 * h) for e in np.eye(2)], axis=-1)
    assert np.abs(fd - jac).max() < 1e-8
    target = np.array([0.5, 1.5])
    res = Aico(AicoParams(T=50), np.array([0.1, 0.2]), W=np.eye(2),
               tasks=[Task(arm, rho=1e4, target=target, final_only=True)]).solve()
    assert np.linalg.norm(arm.evaluate(res.q[-1])[0][0] - target) < 1e-3
    assert res.stop_reason in ("ftol", "xtol")


def test_zero_damping_never_nans():
    arm = _Arm2()
    params = AicoParams(T=30, damping=0.0, damping_min=0.0, max_iterations=30)
    res = Aico(params, np.zeros(2), W=np.eye(2) * 1e-3, tasks=[Task(arm, rho=1e3, target=[1.2, 1.0])]).solve()
    assert np.isfinite(res.q).all() and np.isfinite(res.cost)


def test_infeasible_target_stops_with_a_reason():
    """A target beyond the arm's reach (|y| = 3 > 2): the planner stretches towards it and stops."""
    arm = _Arm2()
    res = Aico(AicoParams(T=30, max_iterations=200), np.array([0.2, 0.3]), W=np.eye(2),
               tasks=[Task(arm, rho=1e3, target=[3.0, 0.0], final_only=True)]).solve()
    assert res.stop_reason in ("ftol", "xtol", "backtracks")
    assert res.iterations < 200
    tip = arm.evaluate(res.q[-1])[0][0]
    assert np.linalg.norm(tip) > 1.99  # fully stretched towards it
    assert np.isfinite(res.q).all()


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError, match="positive definite"):
        Aico(AicoParams(T=5), np.zeros(2), W=-np.eye(2)).solve()
    with pytest.raises(InvalidInputError, match="rho"):
        Aico(AicoParams(T=5), np.zeros(2), W=np.eye(2), tasks=[Task(LinearMap(np.eye(2)), rho=np.ones(3),
                                                                      target=np.zeros(2))])
    with pytest.raises(InvalidInputError, match="init"):
        Aico(AicoParams(T=5), np.zeros(2), W=np.eye(2), init=np.zeros((3, 2)))


class _DuckArm:
    """The contract's minimal task map: only ``evaluate`` (no TaskMap base, no dim, no residual)."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def evaluate(self, q):
        self.calls.append(len(np.atleast_2d(q)))
        return _Arm2().evaluate(q)


def test_a_duck_typed_map_plans_like_a_task_map_and_final_tasks_are_evaluated_once_per_call():
    duck, arm = _DuckArm(), _Arm2()
    target = np.array([0.5, 1.5])
    kw = {"W": np.eye(2)}
    a = Aico(AicoParams(T=30), np.array([0.1, 0.2]), tasks=[Task(duck, 1e4, target, final_only=True)], **kw).solve()
    b = Aico(AicoParams(T=30), np.array([0.1, 0.2]), tasks=[Task(arm, 1e4, target, final_only=True)], **kw).solve()
    assert np.array_equal(a.q, b.q)
    # Only the last time step has weight: every evaluation is of one configuration, not T + 1.
    assert set(duck.calls) == {1}


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(1, 5), st.integers(0, 2**32 - 1))
def test_compiled_lu_solve_matches_numpy(d, c, seed):
    from electrograsp.planning import _sweep_kernel as sk

    rng = np.random.default_rng(seed)
    k = rng.standard_normal((d, d)) + d * np.eye(d) * rng.choice([0.5, 1.0])
    b = rng.standard_normal((d, c))
    x, status = sk._lu_solve(k, b, 1e-14)
    assert status == sk.OK
    assert np.allclose(x, np.linalg.solve(k, b), rtol=1e-10, atol=1e-10)


def test_compiled_lu_solve_refuses_singular_and_nonfinite_systems():
    from electrograsp.planning import _sweep_kernel as sk

    k = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert sk._lu_solve(k, np.ones((2, 1)), 1e-14)[1] == sk.SINGULAR
    k[0, 0] = np.nan
    assert sk._lu_solve(k, np.ones((2, 1)), 1e-14)[1] == sk.NONFINITE
