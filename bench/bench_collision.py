"""Robot-obstacle distance queries as the approach planner makes them: the full batch against the least
distance by branch and bound.

Case: the LWR4 + SDH around the spray bottle (a closed mesh, 5 cm in front of the palm) and a box, at 200
postures drawn around home (seeded, +-0.3 rad per joint; about 40 % of them touch or penetrate). Timed:
``obstacle_distances_batch(..., gradient=False).distance.min(axis=1)`` (every pair within the cutoff through
fcl, witness points read), the same with ``witness=False``, and ``obstacle_min_distance_batch`` (branch and
bound, no witness points), at the approach's cutoff (5 cm) and without one. Reported: milliseconds per posture,
the speed-ups, the pairs the full batch sends to fcl, and the largest difference of the minima (0 up to
fcl's round-off).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from _common import Context, repeat

NAME = "collision"
log = logging.getLogger("bench.collision")

POSTURES, POSTURES_QUICK = 200, 40
JOINT_SPREAD_RAD = 0.3
BOTTLE_OFFSET_M = (0.05, 0.0, -0.2)  # bottle origin (its base) from the palm centre at home [m]
CUTOFFS_M = {"approach_5cm": 0.05, "none": float("inf")}


def run(ctx: Context) -> dict[str, Any]:
    from electrograsp import robots
    from electrograsp.kinematics import CollisionModel, Kinematics, obstacle_box, obstacle_from_mesh
    from electrograsp.objects import spray_bottle

    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model)
    palm = Kinematics(model).points(model.home)[0][model.point_index("palm_center")]
    bottle = spray_bottle()
    bottle.apply_translation(palm + np.array(BOTTLE_OFFSET_M))
    box = np.eye(4)
    box[:3, 3] = palm + np.array([0.0, 0.0, -0.12])
    scene = [obstacle_from_mesh(bottle), obstacle_box([0.05, 0.3, 0.02], box)]
    n = POSTURES_QUICK if ctx.quick else POSTURES
    qs = np.clip(model.home + ctx.rng(11).uniform(-JOINT_SPREAD_RAD, JOINT_SPREAD_RAD, (n, model.dof)), model.lower,
                 model.upper)
    cases: dict[str, Any] = {}
    highlights = []
    for label, cutoff in CUTOFFS_M.items():
        full = cm.obstacle_distances_batch(qs, scene, gradient=False, cutoff=cutoff)
        least = cm.obstacle_min_distance_batch(qs, scene, cutoff=cutoff)
        reps = 3 if ctx.quick else 5
        t_full = repeat(lambda c=cutoff: cm.obstacle_distances_batch(qs, scene, gradient=False, cutoff=c),
                        repeats=reps)["median_s"]
        t_nowit = repeat(lambda c=cutoff: cm.obstacle_distances_batch(qs, scene, gradient=False, cutoff=c,
                                                                      witness=False), repeats=reps)["median_s"]
        t_bb = repeat(lambda c=cutoff: cm.obstacle_min_distance_batch(qs, scene, cutoff=c), repeats=reps)["median_s"]
        diff = float(np.abs(least - full.distance.min(axis=1)).max())
        r = {"cutoff_m": cutoff, "postures": n, "pairs": int(full.distance.shape[1]),
             "fcl_pairs_full": int(full.checked.sum()), "penetrating_postures": int((least < 0).sum()),
             "full_ms_per_posture": 1e3 * t_full / n, "no_witness_ms_per_posture": 1e3 * t_nowit / n,
             "branch_and_bound_ms_per_posture": 1e3 * t_bb / n, "speedup": t_full / t_bb,
             "max_min_difference_m": diff}
        cases[label] = r
        highlights.append((f"least distance, cutoff {label}",
                           f"full {r['full_ms_per_posture']:.3f} ms, "
                           f"no witness {r['no_witness_ms_per_posture']:.3f} ms, "
                           f"branch and bound {r['branch_and_bound_ms_per_posture']:.3f} ms per posture "
                           f"(x{r['speedup']:.1f}); minima differ by {diff:.1e} m"))
        log.info("%s", highlights[-1][1])
    return {"parameters": {"robot": model.name, "joint_spread_rad": JOINT_SPREAD_RAD, "postures": n},
            "results": {"cases": cases}, "highlights": highlights,
            "notes": ["the approach's pre-shape search, closing path and line-room checks use the branch and bound"],
            "targets": []}
