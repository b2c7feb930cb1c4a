"""Where the robot's base stands: on the table plane, behind the hand along the human's approach, at the
distance and bearing where the naive transfer's grasp is comfortable for the arm.

A base too close to the grasp folds the elbow to its limit and drops the wrist into the table (an LWR4
with its base at table height needs about 0.6 m for a level side grasp 0.18 m over the table: shoulder at
0.31 m, A4's 120 deg limit keeps the wrist 0.39 m from the shoulder); one too far stretches the arm. So
:func:`place_base` tries bases on a grid of distances and bearings around the human's approach and keeps
the one whose naive grasp (:func:`.baselines.naive_transfer`) reaches the human's fingertips with the arm's
joints farthest inside their limits and its rigid links off the table and obstacles, at the grasp and at
home. The margins leave room for the object's pose to vary around the one placed for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import robots
from ..kinematics import Kinematics
from ..kinematics.collision import CollisionModel, Obstacle
from ..kinematics.model import RobotModel
from ._joints import arm_joints, rigid_links
from .baselines import naive_transfer
from .correspondence import PointPair, point_pairs
from .encode import Encoding

__all__ = ["BasePlacement", "place_base", "placement_cost"]


@dataclass(frozen=True)
class BasePlacement:
    """The search of :func:`place_base`."""

    reaches: tuple[float, ...] = (0.5, 0.55, 0.6, 0.65, 0.7, 0.75)  # base to final grasp centre, horizontal [m]
    bearings_deg: tuple[float, ...] = (0.0, -20.0, 20.0, -40.0, 40.0)  # about the grasp centre, from the approach
    min_distance: float = 0.5  # never closer to the object's axis [m] (beside the table, not on it)
    preferred_reach: float = 0.55  # the tie-break's distance [m]
    limit_margin: float = 0.35  # an arm joint closer to a limit than this [rad] costs (> the 15 deg pose spread)
    clearance: float = 0.04  # a rigid link closer to the table or an obstacle than this [m] costs
    reach_tolerance: float = 0.01  # fingertip miss [m] that costs as much as a joint at its limit
    preference: float = 0.01  # weight of the tie-break (distance from preferred_reach and the approach)


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _facing(home_centre: np.ndarray, towards: np.ndarray, xy: np.ndarray, table_height: float) -> np.ndarray:
    """``object_from_base (4, 4)`` at ``xy`` on the table plane, turned so that the home grasp centre
    (``home_centre (3,)``, base frame) lies from the base along ``towards (2,)`` (unit, object frame)."""
    e = home_centre[:2] / max(np.linalg.norm(home_centre[:2]), 1e-12)
    base = np.eye(4)
    base[:3, :3] = _rot_z(np.arctan2(towards[1], towards[0]) - np.arctan2(e[1], e[0]))
    base[:3, 3] = [xy[0], xy[1], table_height]
    return base


def _hinge(short: np.ndarray, scale: float) -> float:
    return float(np.sum((np.maximum(short, 0.0) / scale) ** 2))


def placement_cost(robot: RobotModel, human: Encoding, pairs: tuple[PointPair, ...], object_from_base: np.ndarray,
                   scene: list[Obstacle], params: BasePlacement = BasePlacement(), *,  # noqa: B008 - frozen
                   collision: CollisionModel | None = None) -> dict:
    """What a base costs (dimensionless; ``total`` the sum): the naive grasp's fingertip miss (``reach``), its arm
    joints inside ``limit_margin`` (``limits``), and the rigid links (no hand joint moves them) inside
    ``clearance`` of ``scene`` (obstacles in the base frame) at the grasp and at home (``clearance``)."""
    kin = Kinematics(robot)
    cm = collision if collision is not None else CollisionModel(robot, kin)
    carry, grasp = naive_transfer(robot, human, pairs, object_from_base)
    idx = [robot.point_index(p.robot) for p in pairs]
    tips = kin.attached(grasp, kin.point_links[idx], kin.point_offsets[idx], jacobian=False)[0][0]
    tips = tips @ object_from_base[:3, :3].T + object_from_base[:3, 3]
    miss = np.linalg.norm(tips - human.select([p.human for p in pairs]).points[-1], axis=1)
    arm = arm_joints(robot)
    margin = np.minimum(grasp[arm] - robot.lower[arm], robot.upper[arm] - grasp[arm])
    # The arm's moving links and the palm: the links below the first joint stand where the base does.
    moving = [n for n in rigid_links(robot) if kin.ancestors[robot.link_index(n)].any()]
    prims = cm.prims_of(moving)
    near = 0.0
    if len(scene) and len(prims):
        for q in (grasp, carry[0]):
            d = cm.obstacle_distances_batch(q[None], scene, gradient=False, prims=prims, witness=False).at(0).distance
            near += _hinge(params.clearance - d, params.clearance)
    cost = {"reach": _hinge(miss.mean(), params.reach_tolerance),
            "limits": _hinge(params.limit_margin - margin, params.limit_margin), "clearance": near}
    cost["total"] = sum(cost.values())
    return cost


def place_base(robot: RobotModel, human: Encoding, table_height: float, pairs: tuple[PointPair, ...] | None = None,
               *, scene: list[Obstacle] | None = None, scene_at=None,
               params: BasePlacement = BasePlacement()) -> np.ndarray:  # noqa: B008 - frozen
    """``object_from_base (4, 4)``: the base on the table plane (object-frame z = ``table_height``), yawed so
    that its home grasp centre lies towards the object, at the reach and bearing (``params``, about the
    human's final grasp centre from the direction the human came from) of least :func:`placement_cost`,
    never closer than ``min_distance`` to the object's axis.

    ``pairs`` the point correspondence (default the robot's finger map against the human hand's);
    ``scene_at(object_from_base) -> list[Obstacle]`` the table and obstacles in a candidate's base frame
    (``scene`` fixed obstacles instead; default none: then only reach and limits decide).
    """
    if pairs is None:
        pairs = point_pairs(robots.load("human_hand"), robot)
    kin = Kinematics(robot)
    cm = CollisionModel(robot, kin)
    gc = robot.config["grasp_center"]
    home = kin.attached(robot.home, [robot.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    start, end = human.grasp_centre[0], human.grasp_centre[-1]
    back = (start - end)[:2]
    if np.linalg.norm(back) < 1e-6:  # no approach to speak of: come from the start's side of the axis
        back = start[:2]
    back = back / max(np.linalg.norm(back), 1e-12)
    best, best_cost = None, np.inf
    for bearing in params.bearings_deg:
        way = _rot_z(np.radians(bearing))[:2, :2] @ back
        for reach in params.reaches:
            xy = end[:2] + reach * way
            if np.linalg.norm(xy) < params.min_distance:
                continue
            base = _facing(home, -way, xy, table_height)
            obstacles = scene_at(base) if scene_at is not None else (scene or [])
            cost = placement_cost(robot, human, pairs, base, obstacles, params, collision=cm)["total"]
            cost += params.preference * (((reach - params.preferred_reach) / 0.1) ** 2 + (bearing / 40.0) ** 2)
            if cost < best_cost:
                best, best_cost = base, cost
    if best is None:  # every candidate inside min_distance: the nearest bearing pushed out to it
        xy = back * params.min_distance
        best = _facing(home, -back, xy, table_height)
    return best
