"""The human-hand fit to 60 s of Liberty markers (14,400 frames of 6 sensors at 240 Hz).

Markers come from the synthetic capture's scripted reach and grasp of the spray bottle, stretched to
60 s (a slow reach, then holding), with the Liberty's noise and dropouts (:mod:`capture.synth`); making
them is not timed. Timed: :func:`capture.hand.fit_hand` with the hand length estimated (the default),
one warm-up run first (numba compile or cache load). Reported besides: the residuals and the error of the
estimated hand length and of the joints against the script.

Target (issue): fit 60 s of markers in at most 10 s.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from _common import Context, target

NAME = "capture_hand"
log = logging.getLogger("bench.capture_hand")

TARGET_S = 10.0
DURATION_S = 60.0
DURATION_S_QUICK = 10.0
HOLD_FRACTION = 0.25  # the last quarter of the capture holds the grasp


def run(ctx: Context) -> dict[str, Any]:
    from capture.hand import MarkerFrames, fit_hand, matrix_to_quat
    from capture.synth import SynthParams, _markers, grasp_motion

    duration = DURATION_S_QUICK if ctx.quick else DURATION_S
    params = SynthParams(grasp="spray_bottle", reach_s=duration * (1 - HOLD_FRACTION),
                         hold_s=duration * HOLD_FRACTION - 1.0 / 240.0, seed=ctx.seed)
    t, q, _ = grasp_motion(params)
    specs, pos, rot, valid = _markers(params, q, ctx.rng(1))
    frames = MarkerFrames(tuple(m.station for m in specs), t, pos, matrix_to_quat(rot), valid)
    short = MarkerFrames(frames.stations, t[:480], pos[:480], frames.quaternion[:480], valid[:480])
    fit_hand(short)  # warm-up: compile or load the kernels
    t0 = time.perf_counter()
    fit = fit_hand(frames)
    seconds = time.perf_counter() - t0
    s = fit.summary()
    joint_err = np.abs(fit.q - q)
    results = {"frames": int(len(t)), "seconds": seconds, "frames_per_s": len(t) / seconds, **s,
               "hand_length_true_m": params.hand_length,
               "hand_length_error_rel": abs(fit.hand_length - params.hand_length) / params.hand_length,
               "wrist_translation_error_median_m": float(np.median(joint_err[:, :3])),
               "hand_joint_error_median_rad": float(np.median(joint_err[:, 6:])),
               "invalid_samples": int((~valid).sum())}
    return {"parameters": {"duration_s": duration, "stations": len(specs), "grasp": params.grasp},
            "results": results,
            "highlights": [("fit", f"{len(t)} frames in {seconds:.2f} s, residual median "
                                   f"{1000 * s['position_residual_median_m']:.2f} mm, hand length "
                                   f"{fit.hand_length:.4f} m (true {params.hand_length})")],
            "targets": [target(f"fit the hand to {duration:.0f} s of markers", seconds, TARGET_S, "s",
                               applies=not ctx.quick)]}
