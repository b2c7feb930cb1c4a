"""AICO side by side with crocoddyl FDDP on the same kinematic reach of kuka_lwr4 (same URDF, same costs).

The problem (the contract's kinematic AICO cost), q_0 = home fixed, T = 100 steps (quick: 50):

    sum_{t=1..T} (q_t - q_{t-1})^T W (q_t - q_{t-1}) + rho |p(q_T) - y|^2,

p the flange position [m] in the base frame, y = p(home + GOAL_OFFSET_RAD) (0.75 m from the start),
W = W_SCALE I, rho = RHO. crocoddyl (``crocoddyl==3.2.1`` on ``pin==4.0.0``; pinocchio builds the model
from the same URDF) solves it as a shooting problem with x_{t+1} = x_t + u_t, u_t = q_{t+1} - q_t, in
three formulations, all started from q_0 held (u = 0) as AICO is:

- ``lqr``: C++ ``ActionModelLQR`` running nodes (A = B = I, cost 1/2 u^T (2W) u) and a Python terminal
  node (pinocchio frame placement and Jacobian, Gauss-Newton Hessian 2 rho J^T J as AICO's);
- ``builtin``: no Python at all: the state is pinocchio's (q, v) (nx = 14, v stays 0), LQR running nodes
  and a terminal ``IntegratedActionModelEuler(DifferentialActionModelFreeFwdDynamics, 0)`` with a
  ``ResidualModelFrameTranslation`` cost of weight 2 rho (crocoddyl's costs are 1/2 w |r|^2);
- ``python``: every node a Python ``ActionModelAbstract``.

Every solver's trajectory is re-scored by one cost function written here (our kinematics; pinocchio's
agrees to ~1e-16 m, checked), so the costs compared are the same numbers. AICO "reaches" crocoddyl's
cost when its cost <= c_croc (1 + COST_RTOL); its time to get there is the time of a solve capped at the
fewest sweeps that do it (the sweeps are deterministic, so that run is a prefix of the full one).

Target (issue): AICO's time to crocoddyl's final cost / crocoddyl's FDDP time (its fastest formulation
here) <= 1, no slower.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from _common import Context, repeat, target

from electrograsp.planning import Task, TaskMap

NAME = "planning_peer"
log = logging.getLogger("bench.planning_peer")

ROBOT = "kuka_lwr4"
EE_LINK = "lwr4_flange_link"  # the reaching point: the flange frame's origin
T = 100
T_QUICK = 50
W_SCALE = 1.0  # control cost W = W_SCALE I [1/rad^2]
RHO = 1e3  # precision of the final-step position task [1/m^2]
GOAL_OFFSET_RAD = np.array([0.9, -0.4, 0.5, 0.6, -0.4, 0.5, 0.3])  # target = p(home + this) [rad]
#: AICO reaches crocoddyl's cost at cost <= c_croc (1 + COST_RTOL): far above both solvers' convergence
#: noise (~1e-9 relative at their default tolerances), far below any visible change of the trajectory.
COST_RTOL = 1e-6
COST_RTOL_LOOSE = 1e-3  # also reported: time to within 0.1 % of crocoddyl's cost
MAX_SWEEPS = 500  # AICO's cap (it stops on ftol long before)
FDDP_MAXITER = 500  # crocoddyl's cap (it stops on its th_stop long before)
FDDP_INIT_REG = 1e-9  # crocoddyl's default initial regularisation
REPEATS = 100
REPEATS_QUICK = 10
BUDGET_S = 20.0  # per timed case (at least 3 repeats)
TARGET_RATIO = 1.0
FK_CHECK_RANDOM = 5  # random configurations (plus home, goal and both solutions) for the FK check


# ---------------------------------------------------------------------- the problem, on our side
class FlangePositionMap(TaskMap):
    """p(q) [m] of the flange origin in the base frame: phi (k, 3), J (k, 3, n) [m/rad]."""

    name = "flange_position"
    dim = 3

    def __init__(self, kin, link_index: int) -> None:
        self.kin = kin
        self.links = np.array([link_index])
        self.offsets = np.zeros((1, 3))

    def evaluate(self, q):
        pos, jac = self.kin.attached(np.atleast_2d(q), self.links, self.offsets)
        return pos[:, 0], jac[:, 0]


def _cost(q: np.ndarray, ee, w: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """The one cost every trajectory ``q (T+1, n)`` is scored with: total, control part, end error [m]."""
    d = np.diff(q, axis=0)
    control = float(np.einsum("ti,ij,tj->", d, w, d))
    err = ee.evaluate(q[-1])[0][0] - y
    return control + RHO * float(err @ err), control, float(np.linalg.norm(err))


# ---------------------------------------------------------------------- crocoddyl
def _peer_modules():
    """(crocoddyl, pinocchio) or the reason they are not importable."""
    try:
        import pinocchio as pin
    except Exception as exc:  # noqa: BLE001 - a broken install is as unavailable as a missing one
        return None, f"import pinocchio failed: {type(exc).__name__}: {exc}; pip install 'pin==4.0.0'"
    try:
        import crocoddyl
    except Exception as exc:  # noqa: BLE001
        return None, f"import crocoddyl failed: {type(exc).__name__}: {exc}; pip install 'crocoddyl==3.2.1'"
    return (crocoddyl, pin), None


def _crocoddyl_problems(crocoddyl, pin, urdf: str, q0: np.ndarray, w: np.ndarray, y: np.ndarray, steps: int):
    """{variant: (ShootingProblem, x0)} of the same reach; and pinocchio's model, data and frame id."""
    pm = pin.buildModelFromUrdf(urdf)
    fid = pm.getFrameId(EE_LINK)
    n = len(q0)
    if pm.nq != n or pm.nv != n:
        raise RuntimeError(f"pinocchio's {ROBOT} has nq={pm.nq}, nv={pm.nv}; expected {n} revolute joints")
    local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    class Terminal(crocoddyl.ActionModelAbstract):
        """rho |p(x) - y|^2 with the Gauss-Newton Hessian; x = q."""

        def __init__(self):
            crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(n), 0, 3)
            self.pd = pm.createData()

        def calc(self, data, x, u=None):
            pin.framesForwardKinematics(pm, self.pd, x)
            e = self.pd.oMf[fid].translation - y
            data.cost = RHO * float(e @ e)
            data.xnext[:] = x

        def calcDiff(self, data, x, u=None):  # noqa: N802 - crocoddyl's name
            pin.computeJointJacobians(pm, self.pd, x)
            pin.updateFramePlacements(pm, self.pd)
            e = self.pd.oMf[fid].translation - y
            jac = pin.getFrameJacobian(pm, self.pd, fid, local)[:3]
            data.Lx[:] = 2.0 * RHO * (jac.T @ e)
            data.Lxx[:, :] = 2.0 * RHO * (jac.T @ jac)

    class Running(crocoddyl.ActionModelAbstract):
        """x' = x + u, cost u^T W u; x = q."""

        def __init__(self):
            crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(n), n, n)
            self.eye = np.eye(n)

        def calc(self, data, x, u=None):
            if u is None:
                data.xnext[:] = x
                data.cost = 0.0
                return
            data.xnext[:] = x + u
            data.cost = float(u @ w @ u)

        def calcDiff(self, data, x, u=None):  # noqa: N802
            data.Fx[:, :] = self.eye
            if u is None:
                return
            data.Fu[:, :] = self.eye
            data.Lu[:] = 2.0 * (w @ u)
            data.Luu[:, :] = 2.0 * w

    zn, zz = np.zeros(n), np.zeros((n, n))
    lqr = crocoddyl.ActionModelLQR(np.eye(n), np.eye(n), zz, 2.0 * w, zz, zn, zn, zn)
    problems = {"lqr": (crocoddyl.ShootingProblem(q0.copy(), [lqr] * steps, Terminal()), q0.copy())}
    # All built in: pinocchio's state (q, v), v held at 0 by the LQR dynamics.
    state = crocoddyl.StateMultibody(pm)
    a = np.zeros((2 * n, 2 * n))
    a[:n, :n] = np.eye(n)
    b = np.zeros((2 * n, n))
    b[:n] = np.eye(n)
    lqr2 = crocoddyl.ActionModelLQR(a, b, np.zeros((2 * n, 2 * n)), 2.0 * w, np.zeros((2 * n, n)),
                                    np.zeros(2 * n), np.zeros(2 * n), zn)
    costs = crocoddyl.CostModelSum(state, n)
    costs.addCost("reach", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelFrameTranslation(
        state, fid, y, n)), 2.0 * RHO)
    dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, crocoddyl.ActuationModelFull(state), costs)
    x0 = np.concatenate([q0, zn])
    problems["builtin"] = (crocoddyl.ShootingProblem(x0, [lqr2] * steps,
                                                     crocoddyl.IntegratedActionModelEuler(dam, 0.0)), x0)
    problems["python"] = (crocoddyl.ShootingProblem(q0.copy(), [Running() for _ in range(steps)], Terminal()),
                          q0.copy())
    return problems, (pm, fid)


def _run_crocoddyl(crocoddyl, problem, x0: np.ndarray, n: int, steps: int, repeats: int) -> dict[str, Any]:
    solver = crocoddyl.SolverFDDP(problem)
    xs0 = [x0.copy() for _ in range(steps + 1)]
    us0 = [np.zeros(n) for _ in range(steps)]

    def solve():
        return solver.solve(xs0, us0, FDDP_MAXITER, True, FDDP_INIT_REG)

    timing = repeat(solve, repeats=repeats, budget=BUDGET_S)
    converged = bool(solve())
    return {"timing": timing, "converged": converged, "iterations": int(solver.iter), "cost": float(solver.cost),
            "stop": float(solver.stop), "q": np.array(solver.xs)[:, :n]}


def _fk_check(pin, pm, fid, ee, configurations: np.ndarray) -> dict[str, float]:
    """Max |p_ours - p_pinocchio| [m] and |J_ours - J_pinocchio| [m/rad] over the configurations."""
    pd = pm.createData()
    dp = dj = 0.0
    p, jac = ee.evaluate(configurations)
    for k, q in enumerate(configurations):
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        dp = max(dp, float(np.abs(p[k] - pd.oMf[fid].translation).max()))
        jp = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        dj = max(dj, float(np.abs(jac[k] - jp).max()))
    return {"max_position_difference_m": dp, "max_jacobian_difference": dj, "configurations": len(configurations)}


# ---------------------------------------------------------------------- AICO
def _aico(q0, w, task, steps: int, sweeps: int):
    from electrograsp.planning import Aico, AicoParams

    return Aico(AicoParams(T=steps, max_iterations=sweeps), q0, W=w, tasks=[task])


def _sweeps_to(q0, w, task, steps: int, full, threshold: float) -> tuple[int | None, Any]:
    """Fewest sweeps whose capped solve has cost <= threshold (bisection on the deterministic prefix)."""
    if full.cost > threshold:
        return None, None
    lo, hi, best = 1, full.iterations, full
    while lo < hi:
        mid = (lo + hi) // 2
        res = _aico(q0, w, task, steps, mid).solve()
        if res.cost <= threshold:
            hi, best = mid, res
        else:
            lo = mid + 1
    return hi, best


# ---------------------------------------------------------------------- the benchmark
def run(ctx: Context) -> dict[str, Any]:
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics

    steps = T_QUICK if ctx.quick else T
    repeats = REPEATS_QUICK if ctx.quick else REPEATS
    model = robots.load(ROBOT)
    n = model.dof
    kin = Kinematics(model)
    ee = FlangePositionMap(kin, model.link_index(EE_LINK))
    q0 = np.asarray(model.home, dtype=float)
    goal_q = q0 + GOAL_OFFSET_RAD
    y = ee.evaluate(goal_q)[0][0]
    start_p = ee.evaluate(q0)[0][0]
    w = W_SCALE * np.eye(n)
    task = Task(ee, RHO, y, final_only=True, name="reach")
    params = {"robot": ROBOT, "urdf": str(model.urdf_path), "end_effector": EE_LINK, "T": steps, "dof": n,
              "W": f"{W_SCALE:g} I [1/rad^2]", "rho": RHO, "target_m": y.tolist(),
              "start_distance_m": float(np.linalg.norm(y - start_p)), "cost_rtol": COST_RTOL,
              "init": "q0 held (AICO default; crocoddyl u = 0)"}

    # AICO to its own convergence (the warm-up call compiles or loads the numba kernels).
    solver = _aico(q0, w, task, steps, MAX_SWEEPS)
    full_t = repeat(solver.solve, repeats=repeats, budget=BUDGET_S)
    full = solver.solve()
    a_cost, a_control, a_err = _cost(full.q, ee, w, y)
    ours = {"full_solve_s": full_t["median_s"], "full_solve_min_s": full_t["min_s"], "first_call_s": full_t["first_s"],
            "sweeps": full.iterations, "stop_reason": full.stop_reason, "cost": a_cost, "reported_cost": full.cost,
            "control_cost": a_control, "end_error_m": a_err,
            "cost_history": [float(c) for c in full.cost_history]}
    results: dict[str, Any] = {"aico": ours}
    notes = ["one cost function (this file, our kinematics) scores every trajectory; 'reported_cost' is the "
             "solver's own number, which must agree with it",
             "both solvers run serially: the crocoddyl 3.2.1 wheel is built without multithreading (setting "
             "ShootingProblem.nthreads only warns so)"]

    mods, reason = _peer_modules()
    if mods is None:
        log.warning("planning_peer: crocoddyl not available: %s", reason)
        results["peer"] = {"available": False, "reason": reason}
        return {"parameters": params, "results": results, "notes": notes,
                "highlights": [("AICO", f"{ours['full_solve_s'] * 1e3:.1f} ms, {full.iterations} sweeps; "
                                        f"crocoddyl unavailable")],
                "targets": [target("AICO time to crocoddyl's final cost / crocoddyl time", None, TARGET_RATIO,
                                   "ratio", note=reason)]}
    crocoddyl, pin = mods
    problems, (pm, fid) = _crocoddyl_problems(crocoddyl, pin, str(model.urdf_path), q0, w, y, steps)
    variants: dict[str, Any] = {}
    for name, (problem, x0) in problems.items():
        r = _run_crocoddyl(crocoddyl, problem, x0, n, steps, repeats)
        c_cost, c_control, c_err = _cost(r["q"], ee, w, y)
        variants[name] = {"solve_s": r["timing"]["median_s"], "solve_min_s": r["timing"]["min_s"],
                          "first_call_s": r["timing"]["first_s"], "repeats": r["timing"]["n"],
                          "iterations": r["iterations"], "converged": r["converged"], "stopping_criterion": r["stop"],
                          "cost": c_cost, "reported_cost": r["cost"], "control_cost": c_control, "end_error_m": c_err,
                          "max_joint_difference_to_aico_rad": float(np.abs(r["q"] - full.q).max()), "q": r["q"]}
    ref_name = min(variants, key=lambda k: variants[k]["solve_s"])
    ref = variants[ref_name]
    rng = ctx.rng(41)
    configs = np.vstack([q0, goal_q, full.q[-1], ref["q"][-1],
                         model.lower + (model.upper - model.lower) * rng.uniform(0.0, 1.0, (FK_CHECK_RANDOM, n))])
    fk = _fk_check(pin, pm, fid, ee, configs)
    for v in variants.values():
        del v["q"]

    reach: dict[str, Any] = {}
    for label, rtol in (("rtol_1e-6", COST_RTOL), ("rtol_1e-3", COST_RTOL_LOOSE)):
        threshold = ref["cost"] * (1.0 + rtol)
        k, res = _sweeps_to(q0, w, task, steps, full, threshold)
        if k is None:
            reach[label] = {"reached": False, "threshold": threshold, "aico_best_cost": a_cost}
            continue
        capped = _aico(q0, w, task, steps, k)
        tk = repeat(capped.solve, repeats=repeats, budget=BUDGET_S)
        reach[label] = {"reached": True, "threshold": threshold, "sweeps": k, "seconds": tk["median_s"],
                        "seconds_min": tk["min_s"], "cost": _cost(res.q, ee, w, y)[0],
                        "ratio_to_crocoddyl": tk["median_s"] / ref["solve_s"]}
    main = reach["rtol_1e-6"]
    ratio = main.get("ratio_to_crocoddyl")
    results.update(
        peer={"available": True, "name": "crocoddyl FDDP", "crocoddyl": crocoddyl.__version__,
              "pinocchio": pin.__version__, "reference_variant": ref_name, "variants": variants},
        time_to_crocoddyl_cost=reach, fk_vs_pinocchio=fk,
        cost_relative_difference_aico_vs_crocoddyl=(a_cost - ref["cost"]) / ref["cost"],
        cost_definition_mismatch=max(abs(v["reported_cost"] - v["cost"]) / v["cost"]
                                     for v in [*variants.values(), ours]))
    if not main.get("reached"):
        notes.append(f"AICO stopped ({full.stop_reason}) at cost {a_cost:.10g}, above crocoddyl's "
                     f"{ref['cost']:.10g} (1 + {COST_RTOL:g}): time to it not defined")
    highlights = [
        ("crocoddyl", ", ".join(f"{k} {v['solve_s'] * 1e3:.2f} ms / {v['iterations']} it" for k, v in variants.items())
         + f"; cost {ref['cost']:.10g}, end error {ref['end_error_m'] * 1e3:.3f} mm"),
        ("AICO", f"full {ours['full_solve_s'] * 1e3:.2f} ms / {full.iterations} sweeps ({full.stop_reason}); cost "
                 f"{a_cost:.10g}, end error {a_err * 1e3:.3f} mm"),
        ("AICO to crocoddyl's cost", "; ".join(
            f"{lab}: {r['sweeps']} sweeps {r['seconds'] * 1e3:.2f} ms = {r['ratio_to_crocoddyl']:.2f}x"
            if r["reached"] else f"{lab}: not reached" for lab, r in reach.items())),
        ("FK vs pinocchio", f"max |dp| {fk['max_position_difference_m']:.1e} m, max |dJ| "
                            f"{fk['max_jacobian_difference']:.1e}")]
    return {"parameters": params, "results": results, "notes": notes, "highlights": highlights,
            "targets": [target("AICO time to crocoddyl's final cost / crocoddyl time", ratio, TARGET_RATIO, "ratio",
                               note=f"against crocoddyl's fastest formulation here ({ref_name}); cost within "
                                    f"{COST_RTOL:g} relative")]}
