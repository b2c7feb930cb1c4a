"""The inside test of a closed mesh (ray parity, three rays): each ray's candidates from a grid against the scan
over every triangle, microseconds per point, for a small batch (a hand's interaction points, as the capture's
grasp solve and the planner's penetration task ask) and a large one (grid nodes, render samples).

No issue target: reported for information, with the two methods' answers compared (they must agree exactly).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from _common import Context, charged, repeat, timed

NAME = "inside"
log = logging.getLogger("bench.inside")

OBJECTS = ("spray_bottle", "sphere")
#: Points per call: a hand's interaction points, and a batch of grid nodes.
SMALL, LARGE = 34, 20000
#: Timed calls (at most) and the seconds after which fewer suffice.
REPEATS, REPEATS_QUICK = 200, 20
BUDGET_S, BUDGET_S_QUICK = 3.0, 0.5
#: The points are drawn in the mesh's bounding box widened by this fraction on each side.
BOX_MARGIN = 0.2


def _points(f, n: int, rng) -> np.ndarray:
    lo, hi = f.mesh.bounds
    return rng.uniform(lo - BOX_MARGIN * (hi - lo), hi + BOX_MARGIN * (hi - lo), size=(n, 3))


def run(ctx: Context) -> dict[str, Any]:
    from electrograsp.electrostatics import _kernels
    from electrograsp.electrostatics.charged import _RAY_DIRECTIONS

    repeats = REPEATS_QUICK if ctx.quick else REPEATS
    budget = BUDGET_S_QUICK if ctx.quick else BUDGET_S
    rng = ctx.rng(11)
    results: dict[str, Any] = {}
    highlights = []
    for name in OBJECTS:
        f = charged(ctx, name)
        build_s, _ = timed(lambda f=f: f._ray_grid)
        row: dict[str, Any] = {"triangles": len(f.geometry.verts), "grid_build_s": build_s,
                               "grid_cells_per_axis": int(f._ray_grid.shape[0])}
        for label, n in (("small", SMALL), ("large", LARGE)):
            p = _points(f, n, rng)
            grid = repeat(lambda f=f, p=p: f.inside(p), repeats=repeats, budget=budget)
            scan = repeat(lambda f=f, p=p: _kernels.ray_parity_inside(p, f.geometry.verts, _RAY_DIRECTIONS),
                          repeats=max(repeats // 10, 3), budget=budget)
            same = bool(np.array_equal(f.inside(p), _kernels.ray_parity_inside(p, f.geometry.verts, _RAY_DIRECTIONS)))
            row[label] = {"points": n, "grid_us_per_point": grid["median_s"] * 1e6 / n,
                          "scan_us_per_point": scan["median_s"] * 1e6 / n,
                          "speedup": scan["median_s"] / grid["median_s"], "answers_identical": same}
            highlights.append((f"{name} ({row['triangles']} triangles), {n} points",
                               f"grid {row[label]['grid_us_per_point']:.2f} us/point, scan "
                               f"{row[label]['scan_us_per_point']:.1f} us/point (x{row[label]['speedup']:.0f}), "
                               f"identical {same}"))
        results[name] = row
        log.info("inside %s: %s", name, row)
    params = {"objects": list(OBJECTS), "points_per_call": [SMALL, LARGE], "max_repeats": repeats,
              "budget_s": budget, "box_margin": BOX_MARGIN}
    return {"parameters": params, "results": results, "targets": [], "highlights": highlights}
