"""Damped least-squares tracking of point targets over a trajectory (the naive transfers and baselines).

Each step solves min sum_i w_i |p_i(q) - y_i|^2 + lambda |q - q_prev|^2 by a few Levenberg-Marquardt
iterations warm-started from the previous step's solution, joints clamped to their limits.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Kinematics
from ..kinematics.model import RobotModel

__all__ = ["track"]

#: LM damping relative to the mean diagonal of J^T W J, and its bounds.
DAMPING = 1e-2
#: Iterations at the first step (from far) and at later steps (warm-started).
FIRST_ITERATIONS, ITERATIONS = 60, 8
#: Weight of staying near the previous step (smoothness), per joint [m^2/rad^2].
STAY = 1e-4


def track(model: RobotModel, kin: Kinematics, links: np.ndarray, offsets: np.ndarray, targets: np.ndarray,
          weights: np.ndarray, q0: np.ndarray, *, base_pose: np.ndarray | None = None,
          fixed: np.ndarray | None = None) -> np.ndarray:
    """Joints (S, n) whose points (``links (P,)``, ``offsets (P, 3)``) follow ``targets (S, P, 3)`` [m] in the
    frame where the robot base sits at ``base_pose``; ``weights (P,)``; ``fixed (S, n)`` with NaN for free
    joints and values for joints held (e.g. the hand in the joint-to-joint baseline)."""
    pose = np.eye(4) if base_pose is None else base_pose
    rot, trans = pose[:3, :3], pose[:3, 3]
    s_n, p_n = targets.shape[:2]
    n = model.dof
    w = np.repeat(np.sqrt(np.asarray(weights, dtype=float)), 3)
    q = np.clip(np.asarray(q0, dtype=float).copy(), model.lower, model.upper)
    out = np.empty((s_n, n))
    for s in range(s_n):
        free = np.ones(n, dtype=bool)
        if fixed is not None:
            hold = np.isfinite(fixed[s])
            q[hold] = fixed[s][hold]
            free = ~hold
        prev = q.copy()
        for _ in range(FIRST_ITERATIONS if s == 0 else ITERATIONS):
            pos, jac = kin.attached(q, links, offsets)
            pos = pos[0] @ rot.T + trans
            jac = np.einsum("ab,mbn->man", rot, jac[0]).reshape(-1, n)[:, free]
            r = (pos - targets[s]).ravel() * w
            jw = jac * w[:, None]
            a = jw.T @ jw
            lam = DAMPING * max(np.trace(a) / max(free.sum(), 1), 1e-12)
            a[np.diag_indices_from(a)] += lam + STAY
            g = jw.T @ r + STAY * (q[free] - prev[free])
            q[free] = np.clip(q[free] - np.linalg.solve(a, g), model.lower[free], model.upper[free])
        out[s] = q
    return out
