"""Which of a composed robot's joints are the arm's and which the hand's.

The arm's joints are those that move the link the hand is mounted on (``compose.parent_link`` in the robot's
``robot.yaml``: the LWR4's flange); every other actuated joint is the hand's (for the Shadow hand that
includes its wrist). A bare hand (no ``compose`` section) has no arm joints.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Kinematics
from ..kinematics.model import InteractionPoint, RobotModel

__all__ = ["arm_joints", "finger_links", "fingertips", "hand_joints", "hand_links", "moving_links", "rigid_links"]


def arm_joints(model: RobotModel, kinematics: Kinematics | None = None) -> np.ndarray:
    """Indices into ``model.actuated`` of the arm's joints: those moving the hand's mount link."""
    mount = (model.config.get("compose") or {}).get("parent_link")
    if mount is None:
        return np.zeros(0, dtype=int)
    kin = kinematics if kinematics is not None else Kinematics(model)
    moves_mount = kin.ancestors[model.link_index(mount)]
    return np.array([j for j, name in enumerate(model.actuated) if moves_mount[model.joint_names.index(name)]],
                    dtype=int)


def hand_joints(model: RobotModel, kinematics: Kinematics | None = None) -> np.ndarray:
    """Indices into ``model.actuated`` of the hand's joints (every actuated joint not the arm's)."""
    return np.setdiff1d(np.arange(model.dof), arm_joints(model, kinematics))


def hand_links(model: RobotModel, kinematics: Kinematics | None = None) -> list[str]:
    """Names of the links every arm joint moves: the hand's, its mount, and the arm's last link (every link
    of a bare hand)."""
    kin = kinematics if kinematics is not None else Kinematics(model)
    cols = [model.joint_names.index(model.actuated[j]) for j in arm_joints(model, kin)]
    moved = kin.ancestors[:, cols].all(axis=1) if cols else np.ones(len(model.link_names), bool)
    return [name for name, m in zip(model.link_names, moved, strict=True) if m]


def fingertips(model: RobotModel) -> list[InteractionPoint]:
    """The robot's fingertip interaction points (role ``*_tip``), in ``robot.yaml`` order."""
    return [p for p in model.points if p.role.endswith("_tip")]


def finger_links(model: RobotModel, kinematics: Kinematics | None = None) -> list[str]:
    """Names of the links a closing joint moves (:func:`.baselines.closing_direction` non-zero): the finger
    segments, as against the palm (which the arm, a wrist or a spreading joint moves)."""
    from .baselines import closing_direction

    closing = closing_direction(model)
    return _links(model, kinematics, [model.actuated[j] for j in np.flatnonzero(closing)])


def rigid_links(model: RobotModel) -> list[str]:
    """Links no hand joint moves: the arm and the palm (collision with the object applies to them)."""
    arm = {model.actuated[j] for j in arm_joints(model)}
    return _links(model, None, [name for name in model.joint_names if name not in arm], moved=False)


def moving_links(model: RobotModel, kinematics: Kinematics | None = None) -> list[str]:
    """Links some actuated joint moves: all but the base and what is fixed to it (an arm's base link stands on
    the table by construction: a distance of it is a constant no plan can change)."""
    return _links(model, kinematics, model.actuated)


def _links(model: RobotModel, kinematics: Kinematics | None, joints, *, moved: bool = True) -> list[str]:
    """Names of the links some of ``joints`` (joint names) move (``moved=False``: the links none of them moves)."""
    kin = kinematics if kinematics is not None else Kinematics(model)
    cols = [model.joint_names.index(n) for n in joints]
    hit = kin.ancestors[:, cols].any(axis=1) if cols else np.zeros(len(model.link_names), bool)
    return [name for name, m in zip(model.link_names, hit, strict=True) if m == moved]
