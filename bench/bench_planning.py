"""AICO reach and grasp of the spray bottle with electrostatic tasks, T = 100.

Each robot starts at its home pose with its grasp centre 25 cm from the bottle's neck. Targets at the
last step: the fingertips' potential and (u, v) of three points 1.5 cm outside the neck (thumb
opposite two fingers), coverage of the proxy surface; at every step: collision of the arm and palm
(links no hand joint moves: the fingers are meant to touch) with the bottle (fcl, reciprocal distance)
and joint limits. Synthetic targets: the transfer pipeline (step 5) supplies human ones.

Targets (issue): converged in at most 1 s for lwr4_sdh (14 DOF), 3 s for lwr4_shadow (27 planning
variables: 31 joints, 4 coupled). The crocoddyl comparison is ``bench_planning_peer.py``.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from _common import Context, charged, target

NAME = "planning"
log = logging.getLogger("bench.planning")

T = 100
STANDOFF_M = 0.25  # start: grasp centre this far from the neck axis [m]
CONTACT_OFFSET_M = 0.015  # target points this far outside the neck surface [m]
NECK_RADIUS_M = 0.014  # spray_bottle's neck (electrograsp.objects.spray_bottle)
NECK = np.array([0.0, 0.0, 0.20])  # on the neck axis, below the trigger head [m]
COVERAGE_TARGET = 0.03  # coverage asked for at the end: about what a fingertip grasp of the neck encloses (synthetic)
# robot: (time target [s], {tip: angle about the neck [rad]}): the trigger is at +x, in front; the thumb
# at +y, two fingers at -y a little in front and behind.
CASES = {
    "lwr4_sdh": (1.0, {"thumb_tip": np.pi / 2, "finger1_tip": -np.pi / 2 + 0.4, "finger2_tip": -np.pi / 2 - 0.4}),
    "lwr4_shadow": (3.0, {"thumb_tip": np.pi / 2, "index_tip": -np.pi / 2 + 0.4, "middle_tip": -np.pi / 2 - 0.4}),
}


def _case(ctx: Context, b, mesh, robot: str, angles: dict[str, float]) -> dict[str, Any]:
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics, obstacle_from_mesh
    from electrograsp.planning import Aico, AicoParams, Task
    from electrograsp.planning.maps import CollisionMap, CoordinateMap, CoverageMap, JointLimitMap, PotentialMap

    model = robots.load(robot)
    kin = Kinematics(model)
    gc = model.config["grasp_center"]
    centre = kin.attached(model.home, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    base = np.eye(4)
    base[:3, 3] = NECK + np.array([STANDOFF_M, 0.0, 0.0]) - centre
    tips = list(angles)
    radius = NECK_RADIUS_M + CONTACT_OFFSET_M
    goal_pts = np.array([NECK + radius * np.array([np.cos(a), np.sin(a), 0.0]) for a in angles.values()])
    uvp = b.coordinates(goal_pts)
    pot = PotentialMap(model, b, tips, base_pose=base)
    uv = CoordinateMap(model, b, tips, base_pose=base)
    cov = CoverageMap(model, b, base_pose=base)
    local = mesh.copy()
    local.apply_transform(np.linalg.inv(base))  # the bottle in the robot's base frame
    arm_joints = set(robots.load("kuka_lwr4").joint_names)
    hand_cols = [j for j, name in enumerate(model.joint_names) if name not in arm_joints]
    moved = kin.ancestors[:, hand_cols].any(axis=1)
    rigid = [name for name, m in zip(model.link_names, moved, strict=True) if not m]
    coll = CollisionMap(model, [obstacle_from_mesh(local)], safe_distance=0.02, links=rigid)
    tasks = [Task(pot, rho=1e4, target=uvp[:, 2], final_only=True, name="potential"),
             Task(uv, rho=1e2, target=uvp[:, :2].ravel(), final_only=True, name="uv"),
             Task(cov, rho=1e3, target=np.array([COVERAGE_TARGET]), final_only=True, name="coverage"),
             Task(coll, rho=1e-2, target=np.zeros(coll.dim), name="collision"),
             Task(JointLimitMap(model), rho=1e4, target=np.zeros(model.dof), name="limits")]
    params = AicoParams(T=T, max_iterations=30 if ctx.quick else 200)
    w = np.eye(model.dof) * 50.0
    planner = Aico(params, model.home, W=w, tasks=tasks)
    planner.solve()  # warm-up: numba compile or cache load, fcl and look-up first calls
    t0 = time.perf_counter()
    res = Aico(params, model.home, W=w, tasks=tasks).solve()
    seconds = time.perf_counter() - t0
    end = pot.evaluate(res.q[-1])[0][0]
    end_uv = uv.evaluate(res.q[-1])[0][0]
    duv = uv.residual(end_uv[None], uvp[:, :2].ravel()[None])[0]
    converged = res.stop_reason in ("ftol", "xtol")
    return {"robot": robot, "dof": model.dof, "seconds": seconds, "iterations": res.iterations,
            "stop_reason": res.stop_reason, "converged": converged, "final_damping": res.damping,
            "cost_start": float(res.cost_history[0]), "cost_end": float(res.cost),
            "final_potential": end.tolist(), "target_potential": uvp[:, 2].tolist(),
            "final_potential_error_max": float(np.abs(end - uvp[:, 2]).max()),
            "final_uv_error_rad": float(np.abs(duv).max()),
            "final_coverage": float(cov.evaluate(res.q[-1])[0][0, 0]), "target_coverage": COVERAGE_TARGET,
            "min_collision_distance_m": float(coll.cm.obstacle_distances_batch(
                res.q, coll.obstacles, gradient=False, prims=coll.prims).distance.min()),
            "task_costs_final_step": {k: float(v[-1]) for k, v in res.task_costs.items()},
            "seconds_per_sweep": seconds / max(res.iterations, 1)}


def run(ctx: Context) -> dict[str, Any]:
    from electrograsp.electrostatics import BakeParams

    f = charged(ctx, "spray_bottle")
    t0 = time.perf_counter()
    # The reach starts outside the default box; there the look-ups use the multipole expansion.
    b = f.bake(params=BakeParams(resolution=32 if ctx.quick else 64), cache=ctx.cache_dir)
    bake_s = time.perf_counter() - t0
    cases = {robot: _case(ctx, b, f.mesh, robot, angles) for robot, (_, angles) in CASES.items()}
    targets = []
    highlights = []
    for robot, r in cases.items():
        limit = CASES[robot][0]
        # Only a converged plan counts: a run stopped by backtracks or the sweep cap misses the target.
        value = r["seconds"] if r["converged"] else None
        targets.append(target(f"{robot} reach and grasp, T = {T}, converged", value, limit, "s",
                              note=None if r["converged"] else f"stopped by {r['stop_reason']}"))
        highlights.append((robot, f"{r['seconds']:.2f} s, {r['iterations']} sweeps ({r['stop_reason']}), cost "
                                  f"{r['cost_start']:.3g} -> {r['cost_end']:.3g}, uv error "
                                  f"{r['final_uv_error_rad']:.3f} rad, potential error "
                                  f"{r['final_potential_error_max']:.1e} V"))
    return {"parameters": {"T": T, "standoff_m": STANDOFF_M, "contact_offset_m": CONTACT_OFFSET_M,
                           "resolution": int(b.shape[0])},
            "results": {"bake_s": bake_s, "cases": cases},
            "highlights": highlights,
            "notes": ["synthetic targets (the transfer pipeline supplies human ones); timings exclude one warm-up "
                      "solve; crocoddyl side by side: bench_planning_peer.py"],
            "targets": targets}
