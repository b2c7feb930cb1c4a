"""The two baselines of the paper's section II-B, and the naive transfer that initialises the planner.

- :func:`fingertip_mapping`: the robot's fingertips follow the human's fingertip positions (the points of
  the finger correspondence) and its grasp centre the human's, by damped least squares per time step.
  Also the planner's initial trajectory (the "naive transfer").
- :func:`joint_mapping`: each robot finger joint copies the human joint that plays its part
  (:data:`JOINT_MAPS`), the sign set so that human flexion closes the robot finger (the direction that
  brings the fingertip towards the grasp centre at home); the arm brings the grasp centre and the palm's
  normal where the human's were.

Both know nothing of the object's shape: they are what the electrostatic transfer is compared with.
"""

from __future__ import annotations

import numpy as np

from .._blas import single_blas_thread
from ..errors import InvalidInputError
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel
from ._ik import track
from ._joints import fingertips, hand_joints
from .correspondence import PointPair
from .encode import Encoding

__all__ = ["JOINT_MAPS", "closing_direction", "closing_signs", "fingertip_mapping", "joint_mapping", "naive_transfer"]

#: A hand joint whose motion changes the fingertips' distance to the grasp centre by less than this
#: fraction of how far it moves them is a spreading joint (knuckle, abduction): it does not close.
SPREAD_RATIO = 0.3

#: Weight of the grasp centre against a fingertip in the tracking [-].
CENTRE_WEIGHT = 0.5
#: Weight of the palm centre (held where the carry put it) in the naive transfer's grasp.
PALM_WEIGHT = 1.0
#: The palm normal enters as a point this far from the grasp centre along it [m].
NORMAL_LEVER = 0.05

#: Robot hand joint -> the human joint it copies (the right human hand of robots/human_hand). Joints
#: without a human counterpart (the SDH knuckle, the Shadow wrist and little-finger arch) keep their home.
JOINT_MAPS: dict[str, dict[str, str]] = {
    "schunk_sdh": {"sdh_finger1_proximal_joint": "hh_index_mcp_joint",
                   "sdh_finger1_distal_joint": "hh_index_pip_joint",
                   "sdh_finger2_proximal_joint": "hh_middle_mcp_joint",
                   "sdh_finger2_distal_joint": "hh_middle_pip_joint",
                   "sdh_thumb_proximal_joint": "hh_thumb_cmc_flex_joint",
                   "sdh_thumb_distal_joint": "hh_thumb_mcp_joint"},
    "shadow_hand": {"rh_FFJ4": "hh_index_mcp_abd_joint", "rh_FFJ3": "hh_index_mcp_joint",
                    "rh_FFJ2": "hh_index_pip_joint",
                    "rh_MFJ4": "hh_middle_mcp_abd_joint", "rh_MFJ3": "hh_middle_mcp_joint",
                    "rh_MFJ2": "hh_middle_pip_joint", "rh_RFJ4": "hh_ring_mcp_abd_joint",
                    "rh_RFJ3": "hh_ring_mcp_joint",
                    "rh_RFJ2": "hh_ring_pip_joint", "rh_LFJ4": "hh_little_mcp_abd_joint",
                    "rh_LFJ3": "hh_little_mcp_joint", "rh_LFJ2": "hh_little_pip_joint",
                    "rh_THJ5": "hh_thumb_cmc_abd_joint", "rh_THJ4": "hh_thumb_cmc_flex_joint",
                    "rh_THJ2": "hh_thumb_mcp_joint", "rh_THJ1": "hh_thumb_ip_joint"},
    "kcl_metamorphic": {"mh_index_mcp_joint": "hh_index_mcp_joint", "mh_index_pip_joint": "hh_index_pip_joint",
                        "mh_middle_mcp_joint": "hh_middle_mcp_joint", "mh_middle_pip_joint": "hh_middle_pip_joint",
                        "mh_ring_mcp_joint": "hh_ring_mcp_joint", "mh_ring_pip_joint": "hh_ring_pip_joint",
                        "mh_little_mcp_joint": "hh_little_mcp_joint", "mh_little_pip_joint": "hh_little_pip_joint",
                        "mh_thumb_cmc_joint": "hh_thumb_cmc_abd_joint", "mh_thumb_mcp_joint": "hh_thumb_mcp_joint",
                        "mh_thumb_ip_joint": "hh_thumb_ip_joint"},
}


def _hand_map(robot: RobotModel) -> dict[str, str]:
    maps: dict[str, str] = {}
    for joints in JOINT_MAPS.values():
        maps.update({r: h for r, h in joints.items() if r in robot.actuated})
    if not maps:
        raise InvalidInputError(f"no joint map for the hand of {robot.name}; known hands: {sorted(JOINT_MAPS)}")
    return maps


def _grasp_centre(robot: RobotModel) -> tuple[int, np.ndarray]:
    gc = robot.config.get("grasp_center")
    if not gc:
        raise InvalidInputError(f"{robot.name} has no grasp_center in its robot.yaml")
    return robot.link_index(gc["link"]), np.asarray(gc["offset"], dtype=float)


@single_blas_thread
def fingertip_mapping(human: Encoding, pairs: tuple[PointPair, ...], robot: RobotModel, base_pose: np.ndarray,
                      q0: np.ndarray | None = None) -> np.ndarray:
    """Joints (S, n): the robot's points of ``pairs`` at the human's positions, per time slice of ``human``."""
    kin = Kinematics(robot)
    gl, go = _grasp_centre(robot)
    links = np.array([kin.point_links[robot.point_index(p.robot)] for p in pairs] + [gl])
    offsets = np.vstack([kin.point_offsets[robot.point_index(p.robot)] for p in pairs] + [go])
    idx = [human.point_names.index(p.human) for p in pairs]
    targets = np.concatenate([human.points[:, idx], human.grasp_centre[:, None]], axis=1)
    weights = np.r_[np.ones(len(pairs)), CENTRE_WEIGHT]
    return track(robot, kin, links, offsets, targets, weights, robot.home if q0 is None else q0, base_pose=base_pose)


def closing_signs(robot: RobotModel, joints: list[str]) -> np.ndarray:
    """+1 where increasing the joint brings its finger's tip towards the grasp centre at home, else -1."""
    kin = Kinematics(robot)
    gl, go = _grasp_centre(robot)
    centre = kin.attached(robot.home, [gl], [go], jacobian=False)[0][0, 0]
    tips = fingertips(robot)
    pos, jac = kin.attached(robot.home, kin.point_links[[robot.point_index(p.name) for p in tips]],
                            kin.point_offsets[[robot.point_index(p.name) for p in tips]])
    signs = np.ones(len(joints))
    for k, name in enumerate(joints):
        j = robot.actuated.index(name)
        moving = np.abs(jac[0, :, :, j]).sum(axis=1) > 1e-9
        if not moving.any():
            continue
        d = pos[0][moving] - centre
        rate = np.einsum("pi,pi->p", d, jac[0][moving][:, :, j]).sum()  # d/dq of sum |tip - centre|^2 / 2
        signs[k] = -1.0 if rate > 0 else 1.0
    return signs


def carry_targets(robot: RobotModel, kin: Kinematics, human: Encoding) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(links (2,), offsets (2, 3), targets (S, 2, 3)): the robot's grasp centre on the human's, and its palm
    centre behind it along the human's palm normal (palm centre to grasp centre) at the robot's own depth."""
    gl, go = _grasp_centre(robot)
    palm = robot.point_index("palm_center")
    pl, po = kin.point_links[palm], kin.point_offsets[palm]
    gc_h = human.grasp_centre
    n_h = gc_h - human.points[:, human.point_names.index("palm_center")]
    n_h = n_h / np.linalg.norm(n_h, axis=1, keepdims=True)
    c_r = kin.attached(robot.home, [gl, pl], [go, po], jacobian=False)[0][0]
    depth = float(np.linalg.norm(c_r[0] - c_r[1]))
    return np.array([gl, pl]), np.vstack([go, po]), np.stack([gc_h, gc_h - depth * n_h], axis=1)


def naive_transfer(robot: RobotModel, human: Encoding, pairs: tuple[PointPair, ...],
                   base_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(carry (S, n), grasp (n,)): the arm carries the grasp centre and the palm's normal along the human's
    (:func:`carry_targets`) with the hand at home (open), from home; the grasp is the fingertip mapping's at
    the human's last slice, started from the carry's end."""
    kin = Kinematics(robot)
    links, offsets, targets = carry_targets(robot, kin, human)
    fixed = np.full((len(targets), robot.dof), np.nan)
    hand = hand_joints(robot, kin)
    fixed[:, hand] = robot.home[hand]
    carry = track(robot, kin, links, offsets, targets, np.array([1.0, 1.0]), robot.home, base_pose=base_pose,
                  fixed=fixed)
    # The fingertips onto the human's, the palm held where the carry brought it: fingertips alone (a few cm
    # apart in a pinch) leave the hand's orientation free, and it swings the palm under them.
    last = human.slices(slice(-1, None))
    gl, go = _grasp_centre(robot)
    t_links = np.r_[[kin.point_links[robot.point_index(p.robot)] for p in pairs], links]
    t_offsets = np.vstack([[kin.point_offsets[robot.point_index(p.robot)] for p in pairs], offsets])
    tips = last.points[:, [human.point_names.index(p.human) for p in pairs]]
    t_targets = np.concatenate([tips, targets[-1:]], axis=1)
    weights = np.r_[np.ones(len(pairs)), CENTRE_WEIGHT, PALM_WEIGHT]
    grasp = track(robot, kin, t_links, t_offsets, t_targets, weights, carry[-1], base_pose=base_pose)[0]
    return carry, grasp


def closing_direction(robot: RobotModel, joints: list[str] | None = None) -> np.ndarray:
    """(n,) in {-1, 0, +1}: the way each hand joint closes the hand (its fingertips towards the grasp
    centre, at home); 0 for arm joints and spreading joints (see SPREAD_RATIO)."""
    kin = Kinematics(robot)
    gl, go = _grasp_centre(robot)
    cpos, cjac = kin.attached(robot.home, [gl], [go])
    centre = cpos[0, 0]
    moves_palm = np.abs(cjac[0, 0]).sum(axis=0) > 1e-9  # wrist and arm joints move the grasp centre itself
    tips = fingertips(robot)
    idx = [robot.point_index(p.name) for p in tips]
    pos, jac = kin.attached(robot.home, kin.point_links[idx], kin.point_offsets[idx])
    d = pos[0] - centre
    unit = d / np.linalg.norm(d, axis=1, keepdims=True)
    names = joints if joints is not None else [robot.actuated[j] for j in hand_joints(robot)]
    out = np.zeros(robot.dof)
    for name in names:
        j = robot.actuated.index(name)
        if moves_palm[j]:
            continue
        col = jac[0][:, :, j]  # (tips, 3)
        radial = np.einsum("pi,pi->p", unit, col)
        moved = np.linalg.norm(col, axis=1).sum()
        if moved < 1e-9 or abs(radial.sum()) < SPREAD_RATIO * moved:
            continue
        out[j] = -np.sign(radial.sum())
    return out


@single_blas_thread
def joint_mapping(human: Encoding, human_q: np.ndarray, human_model: RobotModel, robot: RobotModel,
                  base_pose: np.ndarray, q0: np.ndarray | None = None) -> np.ndarray:
    """Joints (S, n): hand joints copied from ``human_q (S, 26)`` (:data:`JOINT_MAPS`), the arm tracking the
    human's grasp centre and palm normal."""
    hmap = _hand_map(robot)
    rj = list(hmap)
    signs = closing_signs(robot, rj)
    hsigns = closing_signs(human_model, list(hmap.values()))
    fixed = np.full((len(human_q), robot.dof), np.nan)
    for k, name in enumerate(rj):
        j = robot.actuated.index(name)
        h = human_model.actuated.index(hmap[name])
        value = robot.home[j] + signs[k] * hsigns[k] * (human_q[:, h] - human_model.home[h])
        fixed[:, j] = np.clip(value, robot.lower[j], robot.upper[j])
    for j in hand_joints(robot):  # unmapped hand joints keep their home
        if robot.actuated[j] not in hmap:
            fixed[:, j] = robot.home[j]
    kin = Kinematics(robot)
    links, offsets, targets = carry_targets(robot, kin, human)
    return track(robot, kin, links, offsets, targets, np.array([1.0, 1.0]), robot.home if q0 is None else q0,
                 base_pose=base_pose, fixed=fixed)
