"""ruckig time-parametrisation of an AICO-like plan: 100 knots of lwr4_sdh (14 DOF), sampled at 1 ms.

The knots are a smooth random path (seeded) within the joint limits, as a planner returns; timed: the
whole :func:`electrograsp.planning.smooth` (chained state-to-state segments, position-extrema checks,
sampling at the FRI cycle), after one untimed call.

Target (issue): at most 50 ms.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from _common import Context, repeat, target

NAME = "smooth"
KNOTS = 100
TARGET_S = 0.05


def run(ctx: Context) -> dict[str, Any]:
    from electrograsp import robots
    from electrograsp.planning import Limits, smooth

    model = robots.load("lwr4_sdh")
    rng = ctx.rng(5)
    s = np.linspace(0.0, 1.0, KNOTS)[:, None]
    span = 0.3 * (model.upper - model.lower)
    phase = rng.uniform(0, 2 * np.pi, model.dof)
    knots = model.home + 0.5 * span * np.sin(2 * np.pi * s * rng.uniform(0.5, 1.5, model.dof) + phase) * s
    knots = np.clip(knots, model.lower, model.upper)
    limits = Limits.from_model(model)
    t = repeat(lambda: smooth(knots, limits, cycle=0.001), repeats=3 if ctx.quick else 20, budget=20.0)
    traj = smooth(knots, limits, cycle=0.001)
    return {"parameters": {"knots": KNOTS, "dof": model.dof, "cycle_s": 0.001},
            "results": {"timing": t, "duration_s": float(traj.t[-1]), "samples": int(len(traj.t))},
            "highlights": [("smooth", f"{KNOTS} knots x {model.dof} DOF in {t['median_s'] * 1e3:.1f} ms (median), "
                                      f"{traj.t[-1]:.2f} s of motion")],
            "targets": [target(f"ruckig smoothing of a {KNOTS}-knot {model.dof}-DOF plan", t["median_s"], TARGET_S,
                               "s")]}
