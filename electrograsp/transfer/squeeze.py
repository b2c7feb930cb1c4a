"""Which way a closing finger pushes: its tip's closing motion against the object's surface, as a task.

The force-closure task (:mod:`..planning.force_closure`) asks for contacts, the fingertips' projections onto
the surface, that can resist any wrench; it does not ask that the hand, closing, press on them. A finger
whose flexion runs along the surface at its contact slides when the hand closes: it drags the object or
pushes it down onto the table, and the grasp that force closure promised is not the one that holds.
:class:`SqueezeMap` measures, at each touching fingertip, how much of the tip's closing motion goes into
the object,

    s = -(v / |v|) . (E / |E|),   v = J_tip(q) d,

``d`` the finger's own closing joints (:func:`finger_closing`: the kinematic closing,
:func:`.baselines.closing_direction`, of the joints that move no other fingertip), ``E`` the object's field
at the tip (outward: normal to the surface near it, and smooth across edges and rims where a mesh's face
normals jump). Its value is the hinge max(0, cos(limit) - s): zero while the tip closes within ``limit`` of
straight in. The grasp-posture solve (:mod:`.grasp_pose`) weights it at the last slice (the "stable"
profile's ``squeeze``). The Jacobian is by central differences in q: ``s`` depends on how the flexion turns
with the posture (the Jacobian's own derivative), which the kinematics does not give.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel
from ..planning.maps import _PointMap
from ._joints import fingertips
from .baselines import closing_direction
from .closing import MOVES_TIP

__all__ = ["SQUEEZE_LIMIT_DEG", "SqueezeMap", "finger_closing"]

#: A tip closing within this angle of the inward normal squeezes at no cost [deg]: at 45 deg as much of the
#: push goes into the object as along it, which a friction of 1 still holds without sliding.
SQUEEZE_LIMIT_DEG = 45.0
#: Step of the central differences [rad].
DIFF_STEP = 1e-4
#: Below this field strength [V/m] or tip speed [m/rad] the direction is undefined: no cost there.
DEGENERATE = 1e-9


def finger_closing(model: RobotModel, tips: list[str], kinematics: Kinematics | None = None) -> np.ndarray:
    """(len(tips), n): per fingertip point, the kinematic closing direction on the joints that move it and no
    other fingertip (at home), zero elsewhere (a palm joint that moves two fingers is no one finger's own)."""
    kin = kinematics if kinematics is not None else Kinematics(model)
    every = [p.name for p in fingertips(model)]
    unknown = [t for t in tips if t not in every]
    if unknown:
        raise InvalidInputError(f"{model.name}: {unknown} are not fingertip points (those are {every})")
    if not tips:
        return np.zeros((0, model.dof))
    idx = [model.point_index(n) for n in every]
    _, jac = kin.attached(model.home, kin.point_links[idx], kin.point_offsets[idx])
    moved = np.linalg.norm(jac[0], axis=1) > MOVES_TIP  # (tips, n)
    own = moved & (moved.sum(axis=0) == 1)[None, :]
    direction = closing_direction(model)
    return np.stack([np.where(own[every.index(t)], direction, 0.0) for t in tips])


class SqueezeMap(_PointMap):
    """max(0, cos(limit) - s) per chosen fingertip (module docstring): s the cosine between the tip's closing
    motion (its finger's own joints along ``directions (m, n)``, default :func:`finger_closing`) and the
    inward field direction at the tip; ``limit_deg`` the angle from straight in that costs nothing."""

    name = "squeeze"

    def __init__(self, model: RobotModel, field, tips: list[str], *, directions: np.ndarray | None = None,
                 limit_deg: float = SQUEEZE_LIMIT_DEG, kinematics: Kinematics | None = None,
                 base_pose: np.ndarray | None = None) -> None:
        super().__init__(model, field, list(tips), kinematics=kinematics, base_pose=base_pose)
        if not 0.0 <= limit_deg < 180.0:
            raise InvalidInputError(f"SqueezeMap limit_deg must be in [0, 180), got {limit_deg!r}")
        d = finger_closing(model, list(tips), self.kin) if directions is None else np.asarray(directions, float)
        if d.shape != (len(self.idx), model.dof):
            raise InvalidInputError(f"SqueezeMap directions must be ({len(self.idx)}, {model.dof}), got {d.shape}")
        self.directions = d
        self.cos_limit = float(np.cos(np.radians(limit_deg)))

    @property
    def dim(self) -> int:
        return len(self.idx)

    def inward(self, q) -> np.ndarray:
        """(k, m): s, the cosine of each tip's closing motion with the inward field direction at ``q (k, n)``
        (0 where either vanishes)."""
        q = np.atleast_2d(np.asarray(q, float))
        pos, jac = self._points(q)  # (k, m, 3), (k, m, 3, n), field frame
        k, m = pos.shape[:2]
        v = np.einsum("kmxn,mn->kmx", jac, self.directions)
        _, e = self.field.potential_and_field(pos.reshape(-1, 3), exact_near=self.exact_near)
        e = e.reshape(k, m, 3)
        nv, ne = np.linalg.norm(v, axis=-1), np.linalg.norm(e, axis=-1)
        ok = (nv > DEGENERATE) & (ne > DEGENERATE)
        return np.where(ok, -(v * e).sum(axis=-1) / np.where(ok, nv * ne, 1.0), 0.0)

    def evaluate(self, q):
        q = np.atleast_2d(np.asarray(q, float))
        k, n = q.shape
        step = DIFF_STEP * np.eye(n)
        batch = np.concatenate([q, (q[:, None, :] + step[None]).reshape(-1, n),
                                (q[:, None, :] - step[None]).reshape(-1, n)])
        value = np.maximum(0.0, self.cos_limit - self.inward(batch))
        m = value.shape[1]
        plus, minus = value[k:k + k * n].reshape(k, n, m), value[k + k * n:].reshape(k, n, m)
        return value[:k], np.transpose(plus - minus, (0, 2, 1)) / (2.0 * DIFF_STEP)
