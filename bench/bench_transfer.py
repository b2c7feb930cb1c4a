"""The whole transfer plan of the bundled spray-bottle session, per hand, as the demo plans it (T = 40).

``plan_transfer`` for each robot: AICO over the encoded demonstration, the grasp-posture solve, the executed
approach and ruckig smoothing (the demo's settings: the paper profile, T = 40, 25 sweeps at most). Each robot is
planned once untimed (numba compile or cache load, first look-ups), then timed with the caller's BLAS at one
thread and at two: the planners hold BLAS at one thread themselves (``electrograsp._blas``), so both plans must
have the same bits, and the two times tell what a caller's threaded BLAS still costs.

No target in the issue; the demo's 10 minutes on 2 cores is made of ~80 of these plans plus their verification.
"""

from __future__ import annotations

import hashlib
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import Context

NAME = "transfer"
log = logging.getLogger("bench.transfer")

SESSION = Path(__file__).resolve().parents[1] / "eg" / "data" / "sessions" / "spray_bottle"
ROBOTS = ("lwr4_sdh", "lwr4_shadow", "lwr4_metamorphic")
STEPS_T = 40  # AICO steps, as the demo
MAX_SWEEPS = 25  # AICO sweeps at most, as the demo
RESOLUTION = 64  # bake grid nodes per axis (the demo's); 32 in a quick run
CALLER_THREADS = (1, 2)  # the caller's BLAS threads around each timed plan


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha1()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def run(ctx: Context) -> dict[str, Any]:
    from capture.session import load_session
    from electrograsp._blas import blas_threads
    from electrograsp.electrostatics import BakeParams, charge
    from electrograsp.transfer import encode_demonstration, plan_transfer, profile

    session = load_session(SESSION)
    demo = session.demonstration()
    prof = profile("paper", T=STEPS_T, max_iterations=MAX_SWEEPS)
    t0 = time.perf_counter()
    field = charge(session.object_mesh).bake(params=BakeParams(resolution=32 if ctx.quick else RESOLUTION),
                                              cache=ctx.cache_dir)
    bake_s = time.perf_counter() - t0
    human, _ = encode_demonstration(demo, field, prof.T + 1)
    robots = ROBOTS[:1] if ctx.quick else ROBOTS
    cases: dict[str, Any] = {}
    highlights = []
    for robot in robots:
        def plan(robot: str = robot):
            return plan_transfer(demo, robot, field, prof, object_mesh=session.object_mesh, human=human)

        t0 = time.perf_counter()
        plan()  # untimed warm-up
        first = time.perf_counter() - t0
        runs = {}
        for threads in CALLER_THREADS:
            with blas_threads(threads):
                t0 = time.perf_counter()
                p = plan()
                seconds = time.perf_counter() - t0
            runs[threads] = {"seconds": seconds, "digest": _digest(p.q, p.smooth_q),
                             "final_uv_error_median_rad": float(np.median(p.uv_error()[-1])),
                             "aico_sweeps": int(p.aico["iterations"]), "grasp_pose_s": p.aico["grasp_pose"]["seconds"],
                             "aico_s": p.aico["seconds"]}
        same = len({r["digest"] for r in runs.values()}) == 1
        cases[robot] = {"first_s": first, "runs": {str(k): v for k, v in runs.items()}, "same_bits": same}
        times = ", ".join(f"{v['seconds']:.2f} s" for v in runs.values())
        highlights.append((robot, f"{times} (caller BLAS {'/'.join(map(str, CALLER_THREADS))} threads; same bits: "
                                  f"{same}); uv error {runs[1]['final_uv_error_median_rad']:.3f} rad"))
    return {"parameters": {"T": STEPS_T, "max_sweeps": MAX_SWEEPS, "resolution": int(field.shape[0]),
                           "robots": list(robots), "caller_threads": list(CALLER_THREADS)},
            "results": {"bake_s": bake_s, "cases": cases},
            "highlights": highlights,
            "notes": ["nominal object pose (no perturbation); the warm-up plan is not timed"],
            "targets": []}
