"""PyBullet plumbing: a client as a context manager, robots loaded with their couplings as gear
constraints (PyBullet ignores URDF ``<mimic>``), and joint/link index maps by name.

PyBullet quaternions are (x, y, z, w); this module returns poses as 4x4 matrices to avoid confusion.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from ..kinematics.model import RobotModel
from ._quiet import flush_native_stdio

__all__ = ["LoadedRobot", "bullet_client", "capture_native_output", "gear_ratio", "load_robot"]

#: PyBullet DIRECT's default step [s] (reference: 1/240 s).
DEFAULT_TIMESTEP = 1.0 / 240.0
#: Force the gear constraints may apply [N m]: large enough to hold any finger of our hands.
GEAR_MAX_FORCE = 1e3
#: Error reduction of the gear constraints: without it they act on velocities only and a coupled
#: Shadow J1 drifts 0.07 rad from J2 in 1 s under gravity; with 0.5 it stays within 0.003 rad.
GEAR_ERP = 0.5


@contextlib.contextmanager
def bullet_client(*, gravity: float = -9.81, timestep: float = DEFAULT_TIMESTEP) -> Iterator[BulletClient]:
    """A headless PyBullet client (DIRECT) with gravity set [m/s^2]; disconnected on every path."""
    with capture_native_output():  # pybullet prints its build banner at every connect
        client = BulletClient(connection_mode=pb.DIRECT)
    try:
        client.setGravity(0.0, 0.0, gravity)
        client.setTimeStep(timestep)
        yield client
    finally:
        client.disconnect()


@contextlib.contextmanager
def capture_native_output() -> Iterator[list[str]]:
    """Capture what C code (PyBullet) writes to the process's stdout/stderr file descriptors.

    Yields a list that holds the captured text once the block exits.
    """
    out: list[str] = []
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield out
        finally:
            flush_native_stdio()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


def gear_ratio(multiplier: float) -> float:
    """PyBullet's JOINT_GEAR enforces q_parent + ratio * q_child = 0; for q_child = m * q_parent the
    ratio is -1 / m (measured: ratio 1 drives the child to -q_parent, ratio 2 to -q_parent / 2)."""
    return -1.0 / multiplier


@dataclass(frozen=True)
class LoadedRobot:
    """A robot body in a PyBullet client: ``joint[name]`` and ``link[name]`` indices, ``actuated``
    indices of the planning variables, ``gears`` constraint ids of the couplings."""

    body: int
    joint: dict[str, int]
    link: dict[str, int]
    actuated: tuple[int, ...]
    gears: tuple[int, ...]


def load_robot(client: BulletClient, model: RobotModel, *, base_pose: np.ndarray | None = None,
               fixed_base: bool = True) -> LoadedRobot:
    """Load ``model``'s URDF with its inertias, couplings as gear constraints, at ``base_pose (4, 4)``."""
    pose = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
    from scipy.spatial.transform import Rotation

    quat_xyzw = Rotation.from_matrix(pose[:3, :3]).as_quat()  # scipy is (x, y, z, w) like PyBullet
    body = client.loadURDF(str(model.urdf_path), pose[:3, 3].tolist(), quat_xyzw.tolist(), useFixedBase=fixed_base,
                           flags=pb.URDF_USE_INERTIA_FROM_FILE)
    joint, link = {}, {model.urdf.root: -1}
    for i in range(client.getNumJoints(body)):
        info = client.getJointInfo(body, i)
        joint[info[1].decode()] = i
        link[info[12].decode()] = i
    gears = []
    for row, name in enumerate(model.joint_names):
        col = np.flatnonzero(model.coupling[row])
        master = model.actuated[col[0]]
        if master == name:
            continue
        mult = float(model.coupling[row, col[0]])
        jm, jc = joint[master], joint[name]
        client.setJointMotorControl2(body, jc, pb.VELOCITY_CONTROL, force=0.0)
        cid = client.createConstraint(body, jm, body, jc, pb.JOINT_GEAR, [0, 0, 1], [0, 0, 0], [0, 0, 0])
        client.changeConstraint(cid, gearRatio=gear_ratio(mult), maxForce=GEAR_MAX_FORCE, erp=GEAR_ERP)
        gears.append(cid)
    return LoadedRobot(body, joint, link, tuple(joint[a] for a in model.actuated), tuple(gears))
