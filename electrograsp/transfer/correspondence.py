"""Which robot interaction point stands for which human one: the finger map of ``robot.yaml``.

A robot's ``finger_map`` says which of its fingers (role prefixes) play each human finger; points pair up
by role: human ``<finger>_<kind>`` with robot ``<robot finger>_<kind>`` for the kinds asked (``tip``,
``pip``, ...). When several human fingers map to one robot finger (the SDH's finger 2 plays the middle,
ring and little fingers) the first in the map's order (the hand's primary one) is taken, so each robot
point has exactly one human partner. The thumb is the thumb on every hand. The palm's centre pairs with the
palm's centre (:func:`palm_pair`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import InvalidInputError
from ..kinematics.model import RobotModel

__all__ = ["PALM_ROLE", "PointPair", "palm_pair", "point_pairs"]

#: Human fingers in the order that decides ties (a robot finger serving several human ones).
HUMAN_FINGERS = ("thumb", "index", "middle", "ring", "little")
#: The role of the point on the palm's face that pairs with the human's whatever the fingers (every hand has one).
PALM_ROLE = "palm_center"


@dataclass(frozen=True)
class PointPair:
    """A human interaction point (name) and the robot point (name) that takes its targets."""

    human: str
    robot: str
    finger: str  # the human finger
    kind: str  # tip, dip, pip, ...


def point_pairs(human: RobotModel, robot: RobotModel, kinds: Sequence[str] = ("tip",)) -> tuple[PointPair, ...]:
    """The point correspondence for ``kinds`` (see the module docstring); refuses a robot without a finger map."""
    if not robot.finger_map:
        raise InvalidInputError(f"robot {robot.name} has no finger_map in its robot.yaml: the transfer cannot tell "
                                "which of its fingers plays which human finger")
    human_roles = {p.role: p.name for p in human.points}
    robot_roles = {p.role: p.name for p in robot.points}
    taken: set[str] = set()
    pairs = []
    for finger in HUMAN_FINGERS:
        for rfinger in robot.finger_map.get(finger, ()):
            for kind in kinds:
                h, r = human_roles.get(f"{finger}_{kind}"), robot_roles.get(f"{rfinger}_{kind}")
                if h is None or r is None or r in taken:
                    continue
                taken.add(r)
                pairs.append(PointPair(h, r, finger, kind))
    if not pairs:
        raise InvalidInputError(f"no interaction points of {robot.name} correspond to {human.name}'s for kinds "
                                f"{list(kinds)} (robot roles: {sorted(robot_roles)})")
    return tuple(pairs)


def palm_pair(human: RobotModel, robot: RobotModel) -> PointPair | None:
    """The human's palm centre and the robot's (their PALM_ROLE points; finger "palm"), or None if either hand has
    none."""
    h = next((p.name for p in human.points if p.role == PALM_ROLE), None)
    r = next((p.name for p in robot.points if p.role == PALM_ROLE), None)
    return None if h is None or r is None else PointPair(h, r, "palm", PALM_ROLE)
