"""The force-closure task map's value and Jacobian (ForceClosureMap.evaluate): warm-started against cold solves.

The map's Jacobian is by central differences of the smooth quality in the interaction points (6 P + 1 solves
per configuration). With ``warm_start`` the 6 P perturbed solves start from the unperturbed solve's face
minimisers instead of a temperature continuation from zero. Case: the LWR4 + SDH with its three fingertips
projected onto the spray bottle, at configurations drawn around its home posture (seeded), planning
temperature. Reported: seconds per evaluate (median over the draws) both ways, the speed-up, and the largest
difference of the values and Jacobians between the two (the same minimisers: round-off).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from _common import Context, charged, repeat

NAME = "force_closure"
log = logging.getLogger("bench.force_closure")

DRAWS, DRAWS_QUICK = 20, 4
JOINT_SPREAD_RAD = 0.3  # configurations: home plus uniform noise of this half-width per joint [rad]
NECK = np.array([0.0, 0.0, 0.20])  # the robot's grasp centre is placed here, 25 cm out [m]
STANDOFF_M = 0.25
TIPS = ("thumb_tip", "finger1_tip", "finger2_tip")


def run(ctx: Context) -> dict[str, Any]:
    from electrograsp import robots
    from electrograsp.electrostatics import BakeParams
    from electrograsp.kinematics import Kinematics
    from electrograsp.planning.force_closure import ForceClosureMap

    f = charged(ctx, "spray_bottle")
    b = f.bake(params=BakeParams(resolution=32 if ctx.quick else 64), cache=ctx.cache_dir)
    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    gc = model.config["grasp_center"]
    centre = kin.attached(model.home, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    base = np.eye(4)
    base[:3, 3] = NECK + np.array([STANDOFF_M, 0.0, 0.0]) - centre
    rng = ctx.rng(7)
    qs = model.home + rng.uniform(-JOINT_SPREAD_RAD, JOINT_SPREAD_RAD, size=(DRAWS_QUICK if ctx.quick else DRAWS,
                                                                              model.dof))
    qs = np.clip(qs, model.lower, model.upper)
    maps = {warm: ForceClosureMap(model, b, list(TIPS), kinematics=kin, base_pose=base, warm_start=warm)
            for warm in (True, False)}
    out: dict[bool, Any] = {}
    for warm, m in maps.items():
        out[warm] = {"timing": repeat(lambda m=m: [m.evaluate(q) for q in qs], repeats=3 if ctx.quick else 5),
                     "values": [m.evaluate(q) for q in qs]}
    dv = max(float(np.abs(a[0] - c[0]).max()) for a, c in zip(out[True]["values"], out[False]["values"], strict=True))
    dj = max(float(np.abs(a[1] - c[1]).max() / max(np.abs(c[1]).max(), 1e-300))
             for a, c in zip(out[True]["values"], out[False]["values"], strict=True))
    per = {warm: out[warm]["timing"]["median_s"] / len(qs) for warm in out}
    speedup = per[False] / per[True]
    log.info("ForceClosureMap.evaluate: warm %.1f ms, cold %.1f ms (x%.1f)", 1e3 * per[True], 1e3 * per[False],
             speedup)
    return {"parameters": {"robot": model.name, "points": list(TIPS), "draws": len(qs),
                           "joint_spread_rad": JOINT_SPREAD_RAD, "temperature": maps[True].temperature},
            "results": {"warm_s_per_evaluate": per[True], "cold_s_per_evaluate": per[False], "speedup": speedup,
                        "max_value_difference": dv, "max_jacobian_relative_difference": dj,
                        "timing_warm": out[True]["timing"], "timing_cold": out[False]["timing"]},
            "highlights": [("evaluate (value + Jacobian)", f"warm {1e3 * per[True]:.1f} ms, cold {1e3 * per[False]:.1f}"
                                                           f" ms per configuration: x{speedup:.1f}; values differ by "
                                                           f"{dv:.1e}, Jacobians by {dj:.1e} relative")],
            "notes": ["the same minimisers either way (each face problem is strictly convex): differences are "
                      "round-off"],
            "targets": []}
