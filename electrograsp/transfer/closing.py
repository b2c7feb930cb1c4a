"""Which fingers squeeze when a planned grasp closes: the ones the human grasped with, none resting on top.

The kinematic closing (:func:`.baselines.closing_direction`) flexes every finger. Two kinds of finger
hold their planned posture instead:

- a finger whose human partner did not touch the object at the end of the demonstration (its fingertip's
  potential below :data:`CONTACT_POTENTIAL`: the conductor is at 1 V, and the potential falls off within
  millimetres of the surface). The grasp transferred is the human's contact set, not a fist: a ring finger
  curled 1 cm over a bottle's shoulder would only close onto it.
- a finger whose tip lies on an upward-facing part of the object (:func:`resting_tips`: the shoulder of a
  bottle under a neck grasp, the top of a sphere under a hand from above). Flexing, it can only push the
  object down: onto the table while it stands, and into a swing or a slip once the lift takes the table
  away.

Every other finger closes, the way that brings its tip to the object: a finger whose tip is off the object
(:data:`AIM_GAP` to :data:`AIM_REACH` from it) and which its own joints' closing would move away from it (a
thumb wrapped past a thin neck, whose flexing swings its tip out behind the neck) closes the other way,
extending onto the object, where that way comes nearer it; without it nothing opposes the fingers, and the
grasp holds with one link or none. A closing finger whose tip would go down (its closing motion within
:data:`RESTING_ANGLE_DEG` of straight down: a thumb whose flexion plane stands upright beside a bottle's head)
would press the object onto the table, the way a finger resting on top does, and tip it over as it slides: it
closes only the part of its own joints that moves its tip most into the object without going down that steeply
(a Metamorphic thumb's palm fold, not its flexion), and holds where no such part brings the tip nearer.

The first rule reads the demonstration's electric coordinates (unchanged when the
grasp moves to another object), the second the robot's grasp posture and the object: both serve the
electrostatic transfer and the baselines alike.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import trimesh

from ..errors import InvalidInputError
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel
from ._joints import fingertips
from .baselines import closing_direction
from .correspondence import PointPair
from .encode import Encoding

log = logging.getLogger(__name__)

__all__ = ["AIM_GAP", "AIM_REACH", "CONTACT_POTENTIAL", "MAX_OWN_JOINTS", "RESTING_ANGLE_DEG", "grasp_closing",
           "human_touches", "resting_tips"]

#: A tip whose nearest surface faces up within this angle rests on top of the object [deg]: 45 deg is where
#: the push along the inward normal has as much downward as sideways component.
RESTING_ANGLE_DEG = 45.0
#: A human fingertip at this potential or above touches the object [V]: the conductor is at 1 V; on the
#: bundled sessions touching pads (<= 5 mm off the surface) read 0.945-1.0 V, the fingers curled past the
#: object 0.45-0.85 V.
CONTACT_POTENTIAL = 0.9
#: Beyond this distance from the surface the outward direction is the tip's own offset from its closest point
#: (robust at edges and rims); nearer, the closest face's normal [m].
NORMAL_FROM_OFFSET = 0.002
#: A joint moves a tip when the tip's Jacobian column is longer than this [m/rad].
MOVES_TIP = 1e-6
#: A tip farther than this from the surface is off the object [m]: its closing must bring it there. Nearer, it is
#: at a contact of the plan: the potential targets put the tips where the human's pads were, and their points lie
#: up to 5 mm off the surface (the bundled sessions' touching pads: 0.1-5 mm); there a tip's motion runs along
#: the surface as its finger wraps its links on, and says nothing about which way closes.
AIM_GAP = 0.006
#: ... and a tip farther than this [m] is out of the closing's reach: the nearest surface does not say where its
#: closing goes (it wraps the finger round, or misses), so its closing stays as it is.
AIM_REACH = 0.03
#: How far each way [rad] and in how many steps the closing's path is followed to see which way the tip comes
#: nearest the object (the verification commands 0.6 rad past the plan) ...
AIM_RANGE, AIM_STEPS = 0.5, 10
#: ... and by how much nearer [m] the other way must come for the finger to turn.
AIM_MARGIN = 0.001
#: A finger with more own joints than this is not searched for the part of them that closes without going down
#: (2^k - 1 parts; a hand finger has 2-4).
MAX_OWN_JOINTS = 6


def human_touches(human: Encoding, pair: PointPair) -> bool:
    """Whether ``pair``'s human point touches the object at the end of the demonstration ``human``: its
    potential at the last slice at least :data:`CONTACT_POTENTIAL`."""
    if pair.human not in human.point_names:
        raise InvalidInputError(f"pair {pair.human}->{pair.robot}: the encoding has no point {pair.human!r} "
                                f"(it has {list(human.point_names)})")
    return not human.uvp[-1, human.point_names.index(pair.human), 2] < CONTACT_POTENTIAL


def resting_tips(model: RobotModel, q: np.ndarray, object_mesh: trimesh.Trimesh, object_from_base: np.ndarray,
                 *, up=(0.0, 0.0, 1.0), kinematics: Kinematics | None = None) -> dict[str, bool]:
    """{tip point name: rests on top} for ``model``'s fingertips (roles ``*_tip``) at ``q (n,)`` [rad].

    ``object_mesh`` the object [m] in its frame, ``object_from_base (4, 4)`` the robot base in that frame,
    ``up (3,)`` the table's normal in the object frame (objects stand on their z = min, z up).
    """
    up = _checked(model, q, up)
    tips, outward, _ = _tip_normals(model, q, object_mesh, object_from_base, kinematics)
    return _resting(tips, outward, up)


def _checked(model: RobotModel, q: np.ndarray, up) -> np.ndarray:
    """``up`` as a unit vector, after checking it and ``q``."""
    q = np.asarray(q, dtype=float)
    if q.shape != (model.dof,) or not np.isfinite(q).all():
        raise InvalidInputError(f"q must be {model.dof} finite joint values [rad] of {model.name}, got shape "
                                f"{q.shape}")
    up = np.asarray(up, dtype=float)
    if up.shape != (3,) or not np.linalg.norm(up) > 0:
        raise InvalidInputError(f"up must be a non-zero 3-vector (object frame), got {up!r}")
    return up / np.linalg.norm(up)


def _resting(tips: list[str], outward: np.ndarray, up: np.ndarray) -> dict[str, bool]:
    cos_limit = np.cos(np.radians(RESTING_ANGLE_DEG))
    return {name: bool(o @ up > cos_limit) for name, o in zip(tips, outward, strict=True)}


def _tip_normals(model: RobotModel, q: np.ndarray, object_mesh: trimesh.Trimesh, object_from_base: np.ndarray,
                 kinematics: Kinematics | None = None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The fingertips' names and, per tip, the outward direction (object frame) of the surface nearest it (the
    closest face's normal within NORMAL_FROM_OFFSET of it or inside, the tip's own offset beyond) and its signed
    distance to the surface [m] (negative inside)."""
    tips = [p.name for p in fingertips(model)]
    if not tips:
        return [], np.zeros((0, 3)), np.zeros(0)
    kin = kinematics if kinematics is not None else Kinematics(model)
    pts = kin.points(np.asarray(q, dtype=float))[0][[model.point_index(n) for n in tips]]
    base = np.asarray(object_from_base, dtype=float)
    pts = pts @ base[:3, :3].T + base[:3, 3]
    # brute force over the triangles: a handful of tips (trimesh's tree search would need rtree)
    closest, dist, tri = trimesh.proximity.closest_point_naive(object_mesh, pts)
    outward = np.array(object_mesh.face_normals[tri], dtype=float)
    off = pts - closest
    inside = np.einsum("ij,ij->i", off, outward) < 0.0
    far = (dist > NORMAL_FROM_OFFSET) & ~inside
    outward[far] = off[far] / dist[far, None]
    return tips, outward, np.where(inside, -dist, dist)


def _nearest_along(model: RobotModel, kin: Kinematics, q: np.ndarray, step: np.ndarray,
                   object_mesh: trimesh.Trimesh, object_from_base: np.ndarray, point: int) -> float:
    """The least distance [m] of interaction point ``point`` to the object along q + s ``step``, s in (0,
    AIM_RANGE] [rad] (within the joint limits)."""
    s = np.linspace(0.0, AIM_RANGE, AIM_STEPS + 1)[1:, None]
    qs = np.clip(q + s * step, model.lower, model.upper)
    base = np.asarray(object_from_base, dtype=float)
    pts = kin.points(qs)[:, point] @ base[:3, :3].T + base[:3, 3]
    return float(trimesh.proximity.closest_point_naive(object_mesh, pts)[1].min())


def grasp_closing(model: RobotModel, q: np.ndarray, object_mesh: trimesh.Trimesh, object_from_base: np.ndarray,
                  *, human: Encoding | None = None, pairs: Sequence[PointPair] = (), up=(0.0, 0.0, 1.0),
                  kinematics: Kinematics | None = None) -> np.ndarray:
    """Closing direction (n,) in {-1, 0, +1} for the grasp posture ``q (n,)`` [rad] (module docstring): the
    kinematic one (:func:`.baselines.closing_direction`) with 0 on every joint that moves only fingertips
    that hold: resting on top of the object (:func:`resting_tips`; the other arguments as there) or, with
    the demonstration's encoding ``human`` and the point correspondence ``pairs``, whose human partner's tip
    ends below :data:`CONTACT_POTENTIAL`. A joint that also moves a closing tip (a palm joint) still closes;
    robot tips without a partner in ``pairs`` are judged by the first rule alone. Where the rules would hold
    every finger, all close (a grasp that closes nothing cannot hold), with a warning. A closing finger whose
    tip is :data:`AIM_GAP` to :data:`AIM_REACH` off the object has its own joints (the ones that move no other
    tip) reversed (-1 for +1) where, followed :data:`AIM_RANGE` each way, the other way brings the tip nearer
    the object than its start and than the closing's own way, by :data:`AIM_MARGIN`. A closing finger within
    :data:`AIM_REACH` of the object whose tip the closing carries within :data:`RESTING_ANGLE_DEG` of straight
    down closes only the part of its own joints that moves the tip most into the object without going down that
    steeply (0 on the rest of them; on all of them where no part approaches the object)."""
    kin = kinematics if kinematics is not None else Kinematics(model)
    up = _checked(model, q, up)
    q = np.asarray(q, dtype=float)
    direction = closing_direction(model)
    tips, outward, gap = _tip_normals(model, q, object_mesh, object_from_base, kin)
    holds = _resting(tips, outward, up)
    if human is not None:
        for p in pairs:
            if p.kind == "tip" and p.robot in holds and not human_touches(human, p):
                holds[p.robot] = True
    names = list(holds)
    if not names:
        return direction
    idx = [model.point_index(n) for n in names]
    _, jac = kin.attached(q, kin.point_links[idx], kin.point_offsets[idx])
    moved = np.linalg.norm(jac[0], axis=1) > MOVES_TIP  # (tips, n): which tips each joint moves
    hold = np.array([holds[n] for n in names])
    out = direction.copy()
    for j in np.flatnonzero(direction):
        if moved[:, j].any() and hold[moved[:, j]].all():
            out[j] = 0.0
    held = [n for n in names if holds[n]]
    if not out.any():  # a grasp that closes nothing cannot hold: then every finger closes, as without the rules
        log.warning("grasp_closing %s: every finger would hold (%s); closing them all", model.name, held)
        return direction
    turned = []
    for k, name in enumerate(names):
        own = _own_joints(out, moved, k)
        if hold[k] or not own or not AIM_GAP < gap[k] < AIM_REACH:
            continue
        step = np.zeros(model.dof)
        step[own] = out[own]
        ahead = _nearest_along(model, kin, q, step, object_mesh, object_from_base, idx[k])
        back = _nearest_along(model, kin, q, -step, object_mesh, object_from_base, idx[k])
        if back + AIM_MARGIN < min(ahead, gap[k]):  # the closing leaves the object; the other way reaches it
            out[own] = -out[own]
            turned.append(name)
    rot = np.asarray(object_from_base, dtype=float)[:3, :3]  # the Jacobians are in the base frame
    kept = _not_down(model, out, names, hold, moved, np.einsum("ab,kbn->kan", rot, jac[0]), outward, gap, up)
    log.debug("grasp_closing %s: tips holding %s, closing the other way %s, closing part of their joints %s",
              model.name, held, turned, kept)
    if not out.any():  # every closing finger would only press the object down: say so (the grasp cannot hold)
        log.warning("grasp_closing %s: every closing finger's tip would go steeply down (%s); nothing closes",
                    model.name, sorted(kept))
    return out


def _own_joints(out: np.ndarray, moved: np.ndarray, k: int) -> list[int]:
    """The closing joints (``out`` non-zero) that move tip ``k`` and no other (``moved (tips, n)``): its finger's
    own, as against a palm fold it shares."""
    return [j for j in np.flatnonzero(out) if moved[k, j] and moved[:, j].sum() == 1]


def _not_down(model: RobotModel, out: np.ndarray, names: list[str], hold: np.ndarray, moved: np.ndarray,
              jac: np.ndarray, outward: np.ndarray, gap: np.ndarray, up: np.ndarray) -> dict[str, list[str]]:
    """The down rule (module docstring), in place on ``out``: each closing fingertip within AIM_REACH of the
    object whose closing motion ``jac out`` (``jac (tips, 3, n)`` in the object frame, like ``outward (tips, 3)``
    and ``up (3,)``) points within RESTING_ANGLE_DEG of down closes the part of its own joints (those that move
    no other tip) whose motion, with the closing joints it shares, goes most into the object without going down
    that steeply; with no part that approaches the object, its own joints hold. Returns {tip: the joints it
    closes} for the tips it changed."""
    cos_limit = np.cos(np.radians(RESTING_ANGLE_DEG))

    def steeply_down(v: np.ndarray) -> bool:
        return bool(v @ up < -cos_limit * np.linalg.norm(v))

    kept = {}
    for k, name in enumerate(names):
        own = _own_joints(out, moved, k)
        if (hold[k] or not own or not gap[k] < AIM_REACH or len(own) > MAX_OWN_JOINTS
                or not steeply_down(jac[k] @ out)):
            continue
        shared = jac[k] @ out - jac[k][:, own] @ out[own]  # the closing joints it shares (a palm fold) move on
        best, best_into = [], 0.0
        for mask in range(1, 2 ** len(own)):
            part = [j for b, j in enumerate(own) if mask >> b & 1]
            v = shared + jac[k][:, part] @ out[part]
            speed = float(np.linalg.norm(v))
            if not speed > MOVES_TIP or steeply_down(v):
                continue
            into = -float(v @ outward[k]) / speed
            if into > best_into:
                best, best_into = part, into
        out[[j for j in own if j not in best]] = 0.0
        kept[name] = [model.actuated[j] for j in best]
    return kept
