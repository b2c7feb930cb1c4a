"""Look-ups in a baked field: potential, electric coordinates and their Jacobians for a batch of 32
points, microseconds per call.

Target (issue): <= 50 us per call for 32 points at typical hand distances (1-10 cm from the surface,
inside the grid box, not in near-surface cells). A second set with a quarter of its points in
near-surface cells (exact fallback) is timed for information, and a third outside the grid box in
planning mode (``exact_near=False``): the far-field shells against the per-point multipole evaluation
they replace, with the shells' one-off build time.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from _common import Context, baked, charged, repeat, target
from bench_bake import sample_away

from electrograsp.electrostatics._shells import SHELL_LEVELS

NAME = "lookup"
log = logging.getLogger("bench.lookup")

OBJECT = "spray_bottle"
RESOLUTION = 64
RESOLUTION_QUICK = 32
N_POINTS = 32
#: Typical hand distances from the surface [m].
HAND_MIN_M = 0.01
HAND_MAX_M = 0.10
#: Points of the mixed set that lie in near-surface cells.
N_NEAR = 8
#: Timed calls per method (at most) and the seconds after which fewer suffice.
REPEATS = 2000
REPEATS_QUICK = 200
BUDGET_S = 3.0
BUDGET_S_QUICK = 0.5
TARGET_US = 50.0
TARGET_METHODS = ("potential", "coordinates", "potential_jacobian", "coordinates_jacobian")
EXTRA_METHODS = ("potential_and_field", "field_jacobian", "project")
#: Planning look-ups outside the grid box: points this many grid-box sizes from its centre (a reach's start).
OUTSIDE_BOXES = (0.6, 2.0)


def _outside_points(b, n: int, rng) -> np.ndarray:
    """``n`` random points outside the grid box, within OUTSIDE_BOXES[1] box sizes of its centre."""
    lo, hi = b.bounds
    centre = 0.5 * (lo + hi)
    p = centre + rng.uniform(-1.0, 1.0, (200 * n, 3)) * OUTSIDE_BOXES[1] * (hi - lo)
    far = np.abs(p - centre) / (hi - lo)
    return p[(b.lookup_status(p) == 2) & (far.max(axis=1) > OUTSIDE_BOXES[0])][:n]


def _outside(b, p: np.ndarray, repeats: int, budget: float) -> dict[str, Any]:
    """Planning look-ups with Jacobians outside the box: shells (built first, timed) against none."""
    shells = []
    for level in range(1, SHELL_LEVELS + 1):
        t0 = time.perf_counter()
        b._shell(level)
        shells.append(time.perf_counter() - t0)
    out: dict[str, Any] = {"shell_build_s": shells, "points": len(p)}
    for label, levels in (("shells", None), ("per_point", 0)):
        kw = {} if levels is None else {"shells": levels}
        r = repeat(lambda kw=kw: b._query(p, True, exact_near=False, **kw), repeats=repeats, budget=budget)
        out[label] = {"us_per_call_median": r["median_s"] * 1e6, "us_per_call_min": r["min_s"] * 1e6,
                      "calls": r["n"]}
    return out


def _near_points(f, b, n: int, rng) -> np.ndarray:
    """``n`` random points outside the object in near-surface cells (the look-up falls back to exact)."""
    lo, hi = b.bounds
    got = np.zeros((0, 3))
    for _ in range(200):
        p = rng.uniform(lo, hi, size=(4096, 3))
        c = np.clip(np.floor((p - b.origin) / b.spacing).astype(np.int64), 0, b.shape - 2)
        p = p[b.near[c[:, 0], c[:, 1], c[:, 2]]]
        p = p[~f.inside(p)]
        got = np.concatenate([got, p])
        if len(got) >= n:
            break
    return got[:n]


def _in_near_cell(b, p: np.ndarray) -> np.ndarray:
    c = np.clip(np.floor((p - b.origin) / b.spacing).astype(np.int64), 0, b.shape - 2)
    return b.near[c[:, 0], c[:, 1], c[:, 2]]


def _time_methods(b, p: np.ndarray, methods, repeats: int, budget: float) -> dict[str, Any]:
    out = {}
    for m in methods:
        fn = getattr(b, m)
        r = repeat(lambda fn=fn: fn(p), repeats=repeats, budget=budget)
        out[m] = {"us_per_call_median": r["median_s"] * 1e6, "us_per_call_min": r["min_s"] * 1e6,
                  "us_per_call_p90": r["p90_s"] * 1e6, "first_call_us": r["first_s"] * 1e6, "calls": r["n"],
                  "us_per_point_median": r["median_s"] * 1e6 / len(p)}
    return out


def run(ctx: Context) -> dict[str, Any]:
    quick = ctx.quick
    res = RESOLUTION_QUICK if quick else RESOLUTION
    repeats = REPEATS_QUICK if quick else REPEATS
    budget = BUDGET_S_QUICK if quick else BUDGET_S
    f = charged(ctx, OBJECT)
    from_run = f"baked:{OBJECT}:{res}" in ctx.shared
    b = baked(ctx, OBJECT, res)
    rng = ctx.rng(7)
    typical = sample_away(f, b, N_POINTS, rng, min_dist=HAND_MIN_M, max_dist=HAND_MAX_M)
    near = _near_points(f, b, N_NEAR, rng)
    mixed = np.concatenate([typical[: N_POINTS - len(near)], near])
    d_typ = f.closest(typical)[2]
    d_mix = f.closest(mixed)[2]
    params = {"object": OBJECT, "resolution": res, "points_per_call": N_POINTS, "max_repeats": repeats,
              "budget_s_per_method": budget, "hand_distance_m": [HAND_MIN_M, HAND_MAX_M],
              "near_points_in_mixed_set": len(near), "grid_spacing_m": b.spacing,
              "baked_field": "this run's bake benchmark" if from_run else f"baked or read from {ctx.cache_dir}"}
    log.info("lookup: typical set, %d points at %.3f-%.3f m", len(typical), d_typ.min(), d_typ.max())
    results: dict[str, Any] = {
        "typical": {"points": len(typical), "distance_m": [float(d_typ.min()), float(d_typ.max())],
                    "in_near_cells": int(_in_near_cell(b, typical).sum()),
                    "methods": _time_methods(b, typical, TARGET_METHODS + EXTRA_METHODS, repeats, budget)},
        "single_point": _time_methods(b, typical[:1], ("potential", "coordinates_jacobian"), repeats, budget),
    }
    log.info("lookup: mixed set, %d of %d points in near-surface cells", int(_in_near_cell(b, mixed).sum()),
             len(mixed))
    results["with_near_surface"] = {
        "points": len(mixed), "distance_m": [float(d_mix.min()), float(d_mix.max())],
        "in_near_cells": int(_in_near_cell(b, mixed).sum()),
        "methods": _time_methods(b, mixed, TARGET_METHODS + EXTRA_METHODS, max(repeats // 10, 5), budget)}
    outside = _outside_points(b, N_POINTS, rng)
    log.info("lookup: outside set, %d points outside the grid box (planning mode)", len(outside))
    results["outside_planning"] = _outside(b, outside, max(repeats // 10, 5), budget)
    note = f"quick run on a {res}^3 bake (look-up cost hardly depends on the resolution)" if quick else None
    targets = [target(f"{m}, 32 typical points", results["typical"]["methods"][m]["us_per_call_median"], TARGET_US,
                      "us", note=note) for m in TARGET_METHODS]
    highlights = []
    for key in ("typical", "with_near_surface"):
        r = results[key]
        ms = ", ".join(f"{m} {v['us_per_call_median']:.0f}/{v['us_per_call_min']:.0f}" for m, v in r["methods"].items())
        highlights.append((f"{key} ({r['in_near_cells']} near)", f"us/call median/min: {ms}"))
    o = results["outside_planning"]
    highlights.append(("outside the box, planning (32 points, with Jacobians)",
                       f"us/call shells {o['shells']['us_per_call_median']:.0f}, per point "
                       f"{o['per_point']['us_per_call_median']:.0f}; shells built in "
                       + " + ".join(f"{t:.2f}" for t in o["shell_build_s"]) + " s"))
    notes = ["near-surface points fall back to exact evaluation with numba-parallel kernels on a handful of "
             "points: on a shared 2-core machine a busy core stalls such calls by milliseconds, so their "
             "median swings with the load average (see load_average_at_*); the min is the unloaded cost"]
    return {"parameters": params, "results": results, "targets": targets, "notes": notes, "highlights": highlights}
