"""Headless PyBullet worlds for verifying grasps."""

from ._scene import net_force
from .bullet import LoadedRobot, bullet_client, capture_native_output, gear_ratio, load_robot
from .verify import (
    Camera,
    CollisionReport,
    Contact,
    Obstacle,
    VerifyParams,
    VerifyResult,
    closing_directions,
    grip_mode,
    hand_joint_indices,
    verify_grasp,
)

__all__ = [
    "Camera",
    "CollisionReport",
    "Contact",
    "LoadedRobot",
    "Obstacle",
    "VerifyParams",
    "VerifyResult",
    "bullet_client",
    "capture_native_output",
    "closing_directions",
    "gear_ratio",
    "grip_mode",
    "hand_joint_indices",
    "load_robot",
    "net_force",
    "verify_grasp",
]
