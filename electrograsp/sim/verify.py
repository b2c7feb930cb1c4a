"""Headless grasp verification in PyBullet: execute a plan, close, lift, hold, shake; did the object stay?

::

    from electrograsp import robots
    from electrograsp.sim import Obstacle, VerifyParams, verify_grasp

    model = robots.load("lwr4_sdh")
    result = verify_grasp(model, traj.q, 0.001, mesh, world_from_object, base_pose,
                          obstacles=[Obstacle.box((0.1, 0.1, 0.3), pose)], out_dir="out/run1")
    result.success, result.reason, result.displacement, result.epsilon, result.to_dict()

The protocol (``VerifyParams`` holds every number; the run is step-counted and deterministic, no
real-time sleeps; every pose is in the WORLD frame, z up, a table top at z = 0):

1. **World.** PyBullet DIRECT at a fixed step ``timestep`` (from the closing on, ``contact_timestep``) with
   gravity; a static table (a box whose top is z = 0, under the object) and a floor 0.75 m below it; the
   object at ``world_from_object`` with ``object_mass`` (uniform density, the mesh's exact inertia) and
   ``object_friction``; its collision shape the mesh's convex hull if the mesh is convex, else a V-HACD
   decomposition (see :mod:`._scene`; concavities such as the spray bottle's finger gap stay open); static
   obstacles; the robot at ``base_pose`` with its joints reset to ``q_plan[0]``. A robot with arm joints has a fixed
   base; a bare hand (every actuated joint a hand joint) floats, held at ``base_pose`` by a fixed
   constraint that later lifts it.
2. **Settle** ``settle_s``: the robot holds ``q_plan[0]``, the object comes to rest on the table.
3. **Approach.** The plan ``q_plan (N, n)`` sampled every ``dt_plan`` is linearly interpolated at the
   simulation steps and tracked by PyBullet's POSITION_CONTROL on every actuated joint (the couplings
   are gear constraints): the motor's target velocity is ``position_gain * (q_ref - q) / timestep +
   velocity_gain * (qd_ref - qd) + qd``, i.e. the plan's velocity plus a proportional correction, with
   the torque limited to the URDF efforts. Recorded: the tracking error, robot contacts with the table
   and obstacles (a collision: a normal force above ``obstacle_force`` or a penetration deeper than
   ``obstacle_penetration``), the smallest robot-obstacle distance, and whether the robot pushed the
   object (force above ``approach_object_force``, or the object moved ``approach_object_shift`` /
   turned ``approach_object_turn_deg``).
4. **Close.** The closing joints (below) are commanded to ``q_final + close_offset * direction``
   (within the joint limits) at ``close_velocity_scale`` times their rated velocity, the torque limited
   to ``close_force_scale`` times their effort (by default the hand's own grip torque, robot.yaml's
   ``grip_torque_scale``), until they stall (every closing joint slower than ``stall_velocity`` for
   ``stall_s``) or reach the target, at most ``close_s``. The arm and the other hand joints hold the
   plan's final posture. The object's pose relative to the palm (the grasp-centre link) is recorded. Then the
   grip (:func:`grip_mode`, from the contacts as tactile sensors read them): where some contact pushes the
   object down more steeply than ``wedge_slope`` (it is wedged against the table) the closing joints keep
   chasing, their target and force limit unchanged; otherwise they hold where they stalled, squeezing
   ``grip_squeeze`` further (a stiff grip: the object cannot drag force-limited fingers after it as it settles).
5. **Lift, hold, shake.** The grasp centre rises ``lift_height`` along world z on a minimum-jerk
   profile whose mean speed is ``lift_speed``, stays ``hold_s``, moves ``z = A (cos(2 pi f t) - 1)``
   (``shake_amplitude``, ``shake_frequency``) for ``shake_s``, and rests ``final_s``. With an arm,
   the arm joints follow a resolved-rate IK (damped least squares on :class:`Kinematics` Jacobians of
   three points on the palm, so the palm translates without turning; a joint at its limit leaves the step to
   the others), precomputed from the plan's final configuration; a bare hand's base constraint moves instead.
   The closing joints keep their grip's targets and force limit.
6. **Judge.** Success iff the object's centre of mass moved less than ``max_displacement`` and turned
   less than ``max_rotation_deg`` relative to the palm from the end of closing to the end, at least
   ``min_contact_links`` distinct robot links still touch it (a grasp that holds a body against
   gravity needs opposing contacts, so one link is never enough), it no longer touches the table, and
   (if ``fail_on_collision``) the approach did not collide. With ``stop_on_collision`` a run whose approach
   collided ends there (a batch need not simulate a grasp that has already failed); with
   ``stop_when_dropped`` so does a lift that has lost the object for good (no robot link touches it and it
   has moved more than ``max_displacement`` from the palm: nothing can bring it back), judged there.
   A failed grasp also gets a ``diagnosis`` from the contacts when the closing ended (recorded with the table's
   force on the object, which with the hand's balance the weight at rest): a hand that closed without touching,
   with one link only, or pressed the object onto the table with more than ``PRESSED_DOWN`` times its weight;
   and, if the object moved or turned too much, the phase that moved it most (``motion_by_phase``: its motion
   relative to the palm at the end of the lift, hold, shake and final rest).

Closing joints: the hand joints (``hand_joints``; by default the actuated joints that move links of the
hand, the subtree of its mount) except those that move the grasp-centre link itself (a wrist, such as
the Shadow hand's WRJ1/WRJ2). A closing joint's direction is the sign of its last motion in the plan:
going back from the final sample, the first sample that differs from the final value by more than
``CLOSE_DIRECTION_TOL`` gives ``sign(q_final - q_that)`` (so an opening followed by a closing closes);
a joint that never moves by that much is not closed. ``close_direction`` overrides the rule.

The force-closure epsilon of the final contacts uses :func:`electrograsp.grasp.epsilon` with the
contact normals pointing INTO the object (PyBullet's ``contactNormalOnB`` with the object as B points
out of the object, towards the robot, and is negated) and the friction coefficient PyBullet applies to
a robot-object contact: the product ``object_friction * finger_friction``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import math
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pybullet as pb
import trimesh

from .._blas import single_blas_thread
from .._cache import atomic_write_bytes
from ..errors import ConfigError, InvalidInputError
from ..kinematics.model import RobotModel
from . import _scene
from ._scene import (
    Contact,
    ObjectCollision,
    Obstacle,
    check_rigid,
    contacts_between,
    link_frame,
    net_force,
    pose_to_pb,
)
from ._video import Camera, FrameRecorder
from .bullet import bullet_client, capture_native_output, load_robot

__all__ = [
    "CLOSE_DIRECTION_TOL",
    "Camera",
    "CollisionReport",
    "Contact",
    "DEFAULT_CLOSE_FORCE_SCALE",
    "Obstacle",
    "VerifyParams",
    "VerifyResult",
    "closing_directions",
    "grip_mode",
    "hand_joint_indices",
    "verify_grasp",
]

log = logging.getLogger(__name__)

#: A closing joint's last motion in the plan must exceed this to set its closing direction [rad].
CLOSE_DIRECTION_TOL = 0.02
#: Tolerance of the joint-limit check of ``q_plan`` [rad].
LIMIT_TOL = 1e-6
#: Closing lasts at least this long before a stall can end it [s].
CLOSE_MIN_S = 0.1
#: A closed hand pushing the object down harder than this many times its weight is named in a failure's diagnosis.
PRESSED_DOWN = 1.0
#: A closing joint this close to its target has closed fully [rad].
CLOSED_TOL = 1e-3
#: Contact points with a normal force at or below this do not count [N] (PyBullet keeps separated points
#: of a contact manifold, with zero force, until they drift apart by its breaking threshold).
CONTACT_MIN_FORCE = 1e-6
#: Robot-obstacle distances are searched this far for the clearance report [m].
CLEARANCE_RANGE = 0.1
#: Largest force of the constraint that holds and lifts a bare hand [N] (a hand weighs ~2 kg).
BASE_MAX_FORCE = 2000.0
#: Points on the grasp-centre link that the lift IK moves (offsets from the grasp centre, link frame) [m].
IK_POINT_SPREAD = 0.05
#: Damping of the lift IK's least squares [m]; Newton iterations per step.
IK_DAMPING = 1e-3
IK_ITERATIONS = 2
#: A body farther than this from the origin, or non-finite, means the simulation blew up [m].
DIVERGED = 100.0
#: With stop_when_dropped, the lift checks for a lost object this often [s].
DROP_CHECK_S = 0.1
#: Height of the floor under the table [m] (a 75 cm table): an object that falls off lands there.
FLOOR_Z = -0.75
#: A lift IK residual above this fails the grasp: the arm cannot raise the palm as asked [m].
LIFT_IK_TOL = 0.005
#: Closing torque as a fraction of the URDF efforts, for a robot whose robot.yaml names no ``grip_torque_scale``.
DEFAULT_CLOSE_FORCE_SCALE = 0.5


@dataclass(frozen=True)
class VerifyParams:
    """Every number of the verification protocol (see the module docstring); validated on construction."""

    timestep: float = 1.0 / 240.0  # [s] fixed simulation step (PyBullet's default) of the settle and the approach
    contact_timestep: float | None = None  # [s] step of the closing, lift, hold and shake, where the hand holds the
    #   object; None: the robot's own (robot.yaml ``contact_timestep``: the Metamorphic's 1/480 s, where at 1/240 s
    #   the solver let its light finger links leave their joint limits under the grip), else ``timestep``
    gravity: float = -9.81  # [m/s^2] along world z
    solver_iterations: int = 150  # PyBullet constraint solver iterations per step (default 50; more: stiffer grasps)
    object_mass: float = 0.35  # [kg] (a full soda can)
    object_friction: float = 1.0  # Coulomb friction of the object (PyBullet multiplies the two bodies' values)
    finger_friction: float = 1.0  # Coulomb friction of every robot link (rubber pads)
    table_friction: float = 0.5  # Coulomb friction of the table top
    spinning_friction: float = 0.003  # [m] torsional friction of object and fingers (resists spinning in a pinch)
    rolling_friction: float = 0.001  # [m] rolling resistance arm of object and fingers (a plastic ball on wood: ~1 mm)
    object_collision: ObjectCollision = "auto"  # "auto": hull if convex, else V-HACD; or "hull" / "vhacd"
    table_half_extents: tuple[float, float, float] = (0.4, 0.4, 0.02)  # [m] the table box, centred under the object
    position_gain: float = 0.2  # POSITION_CONTROL position gain (fraction of the error corrected per step)
    velocity_gain: float = 1.0  # POSITION_CONTROL velocity gain (1: the plan's velocity is fed forward)
    settle_s: float = 0.25  # [s] the object settles on the table before the plan starts
    close_offset: float = 0.6  # [rad] how far beyond the plan's final posture the closing joints are commanded: well
    #   past the touch (the plan ends 1 cm short), as a hand's grip command closes until its force limit stops it;
    #   0.3 left SDH fingers that met the bottle's neck with their proximal links short of wrapping it
    close_force_scale: float | None = None  # closing torque limit as a fraction of each joint's URDF effort; None:
    #   the robot's own grip (robot.yaml ``grip_torque_scale``), else DEFAULT_CLOSE_FORCE_SCALE (0.5)
    close_velocity_scale: float = 1.0  # closing speed as a fraction of each joint's rated velocity
    close_s: float = 1.5  # [s] longest closing phase
    grip_squeeze: float | None = 0.05  # [rad] a grip that does not wedge the object (below) holds stiffly: the closing
    #   joints are commanded to where they stalled plus this much further, so the object cannot drag the fingers
    #   after it once the table no longer carries it (a position-controlled hand's grip). None: every grip keeps
    #   chasing (the closing's target and force limit stay through lift and shake)
    wedge_slope: float = 0.3  # a closed contact whose force on the object points down by more than this (its unit
    #   normal's z below -wedge_slope, 17 deg below horizontal) wedges the object against the table: that grip keeps
    #   chasing, its fingers following the object into the wedge as the lift takes the table away. On the bundled
    #   experiments 0.3 and 0.35 choose alike, 0.2 and 0.4 lose a trial each (the SDH's finger on the bottle's
    #   shoulder: 0.39-0.52; the can's contacts: <= 0.24)
    stall_velocity: float = 0.02  # [rad/s] a closing joint slower than this has stalled
    stall_s: float = 0.1  # [s] every closing joint stalled this long ends the closing phase
    lift_height: float = 0.15  # [m] rise of the grasp centre
    lift_speed: float = 0.1  # [m/s] mean lift speed (minimum-jerk profile, peak 1.875 times this)
    hold_s: float = 1.0  # [s] still at the top
    shake_amplitude: float = 0.02  # [m] A in z = A (cos(2 pi f t) - 1): down 2 A and back, peak accel. A (2 pi f)^2
    shake_frequency: float = 2.0  # [Hz]
    shake_s: float = 1.0  # [s] duration of the shake (0: none); whole periods end at rest
    final_s: float = 0.25  # [s] still after the shake, before the final measurement
    max_displacement: float = 0.02  # [m] largest motion of the object's centre of mass relative to the palm
    max_rotation_deg: float = 20.0  # [deg] largest rotation of the object relative to the palm
    min_contact_links: int = 2  # fewest distinct robot links touching the object at the end
    obstacle_force: float = 0.5  # [N] a robot-obstacle (or table) contact force above this in the approach: a collision
    obstacle_penetration: float = 0.001  # [m] a robot-obstacle penetration deeper than this is a collision
    approach_object_force: float = 50.0  # [N] a robot-object force above this in the approach is a collision (a plan
    #   that ends in contact presses with up to effort / lever, ~20 N for the SDH; an arm link hitting it far more)
    approach_object_shift: float = 0.01  # [m] the object pushed this far during the approach is a collision
    approach_object_turn_deg: float = 10.0  # [deg] the object turned this much during the approach is a collision
    fail_on_collision: bool = True  # a collision during the approach fails the grasp
    stop_on_collision: bool = False  # end the run there when it does (batch runs: the grasp has failed either way;
    #   closing, lift and shake are not simulated and their numbers are NaN)
    stop_when_dropped: bool = False  # end the lift once the object is lost for good (see the module docstring)
    render: bool = False  # write PNG frames to out_dir/frames
    video: bool = False  # write out_dir/video.mp4
    fps: float = 24.0  # [1/s] rendered frames per simulated second (rounded to whole steps)
    png_stride: int = 24  # every png_stride-th rendered frame (and the last) becomes a PNG
    camera: Camera = Camera()  # the fixed camera of the frames and video

    def __post_init__(self) -> None:
        positive = ("timestep", "object_mass", "lift_speed", "fps", "stall_velocity", "close_s",
                    "shake_frequency", "close_velocity_scale")
        nonneg = ("object_friction", "finger_friction", "table_friction", "spinning_friction", "rolling_friction",
                  "position_gain", "velocity_gain", "settle_s", "close_offset", "stall_s", "lift_height", "hold_s",
                  "shake_amplitude", "shake_s", "final_s", "max_displacement", "max_rotation_deg", "obstacle_force",
                  "obstacle_penetration", "approach_object_force", "approach_object_shift",
                  "approach_object_turn_deg")
        for name in positive + nonneg:
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or v < 0 or (v == 0 and name in positive):
                need = "a positive" if name in positive else "a non-negative"
                raise ConfigError(f"VerifyParams.{name} must be {need} finite number, got {v!r}")
        if self.grip_squeeze is not None and not (math.isfinite(self.grip_squeeze) and self.grip_squeeze >= 0):
            raise ConfigError(f"VerifyParams.grip_squeeze must be None or a finite angle >= 0 [rad], got "
                              f"{self.grip_squeeze!r}")
        if not 0 <= self.wedge_slope <= 1:
            raise ConfigError(f"VerifyParams.wedge_slope must be in [0, 1] (a unit normal's -z), got "
                              f"{self.wedge_slope!r}")
        if self.close_force_scale is not None and not 0 < self.close_force_scale <= 10:
            raise ConfigError(f"VerifyParams.close_force_scale must be None (the robot's grip) or in (0, 10], got "
                              f"{self.close_force_scale!r}")
        if not math.isfinite(self.gravity):
            raise ConfigError(f"VerifyParams.gravity must be finite, got {self.gravity!r}")
        if self.contact_timestep is not None and not (isinstance(self.contact_timestep, int | float)
                                                      and math.isfinite(self.contact_timestep)
                                                      and self.contact_timestep > 0):
            raise ConfigError(f"VerifyParams.contact_timestep must be None or a positive finite step [s], got "
                              f"{self.contact_timestep!r}")
        for name in ("solver_iterations", "min_contact_links", "png_stride"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"VerifyParams.{name} must be an integer >= 1, got {v!r}")
        if self.object_collision not in ("auto", "hull", "vhacd"):
            raise ConfigError(f"VerifyParams.object_collision must be 'auto', 'hull' or 'vhacd', "
                              f"got {self.object_collision!r}")
        he = np.asarray(self.table_half_extents, dtype=float)
        if he.shape != (3,) or not np.isfinite(he).all() or (he <= 0).any():
            raise ConfigError(f"VerifyParams.table_half_extents must be three positive numbers [m], "
                              f"got {self.table_half_extents!r}")
        if not isinstance(self.camera, Camera):
            raise ConfigError(f"VerifyParams.camera must be a Camera, got {type(self.camera).__name__}")

    @classmethod
    def from_dict(cls, data: dict) -> VerifyParams:
        """From a plain mapping (e.g. YAML); ``camera`` may be a mapping too. Unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ConfigError(f"unknown VerifyParams keys {unknown}; valid: {sorted(names)}")
        data = dict(data)
        if isinstance(data.get("camera"), dict):
            data["camera"] = Camera(**data["camera"])
        if "table_half_extents" in data:
            data["table_half_extents"] = tuple(float(v) for v in data["table_half_extents"])
        return cls(**data)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CollisionReport:
    """What the robot touched during the approach (the plan's execution, before closing)."""

    collided: bool  # a collision with the table, an obstacle or (pushing) the object
    hits: tuple[str, ...]  # what was hit: "table", obstacle names, "object"
    links: tuple[str, ...]  # robot links involved in those collisions
    min_distance: float  # [m] smallest signed robot-obstacle/table distance (negative: penetration; inf: none in range)
    min_distance_link: str  # robot link at that distance ("" if none)
    max_force: float  # [N] largest robot-obstacle/table contact force
    first_time: float | None  # [s] after the start of the approach, of the first collision
    object_force: float  # [N] largest robot-object contact force during the approach
    object_shift: float  # [m] how far the object moved during the approach
    object_turn_deg: float  # [deg] how much it turned
    start_penetration: float  # [m] deepest robot penetration of the object, table or an obstacle at q_plan[0] (0: none)

    def to_dict(self) -> dict:
        return _jsonable(dataclasses.asdict(self))


@dataclass(frozen=True)
class VerifyResult:
    """Outcome of :func:`verify_grasp`; :meth:`to_dict` is JSON-serialisable (non-finite numbers become None)."""

    success: bool
    reason: str  # "ok" or every failed criterion, separated by "; "
    displacement: float  # [m] motion of the object's centre of mass relative to the palm, end of closing to the end
    rotation_deg: float  # [deg] rotation of the object relative to the palm over the same interval
    contacts_kept: bool  # at least min_contact_links robot links touch the object at the end
    contacts: tuple[Contact, ...]  # final robot-object contacts (normals into the object)
    contact_links: tuple[str, ...]  # distinct robot links among them
    epsilon: float  # Ferrari-Canny epsilon of the final contacts (nan with fewer than two)
    mu: float  # friction coefficient of a robot-object contact (used for epsilon)
    on_table: bool  # the object still touches the table at the end
    object_lift: float  # [m] rise of the object's centre of mass from the settled start to the end
    collision: CollisionReport
    tracking_error_max: float  # [rad] largest |q - q_plan| of any actuated joint during the approach
    tracking_error_rms: float  # [rad] RMS over joints and steps
    tracking_error_final: float  # [rad] largest |q - q_plan[-1]| at the end of the approach
    tracking_error_joint: str  # the joint of tracking_error_max
    closing_joints: tuple[str, ...]  # joints closed beyond the plan
    closing_time: float  # [s] length of the closing phase
    closing_stalled: bool  # the closing ended by a stall (the object blocks the fingers)
    closed_links: tuple[str, ...]  # robot links touching the object when the closing ended (before the lift)
    grip: str  # how the closed hand held through lift and shake: "stiff" (grip_squeeze), "chase" (a wedging contact,
    #   or grip_squeeze None), "" (not reached)
    lift_ik_error: float  # [m] largest residual of the lift IK (0 for a bare hand)
    object_collision: str  # collision shape of the object: "hull" or "vhacd"
    steps: int  # simulation steps
    sim_time: float  # [s] simulated
    wall_time: float  # [s] elapsed
    frames: tuple[str, ...] = ()  # PNG paths
    video: str | None = None  # MP4 path
    params: dict = field(default_factory=dict, repr=False)  # the VerifyParams used
    closed_contacts: tuple[Contact, ...] = ()  # robot-object contacts when the closing ended (before the lift)
    closed_table_force: np.ndarray = field(default_factory=lambda: np.full(3, math.nan))  # [N] (3,) the table's
    #   force on the object then (world frame); with net_force(closed_contacts) and the weight it balances at rest
    diagnosis: str = ""  # for a failed grasp, what the closing did that explains it and, if the object moved too
    #   much, the phase that moved it most ("" if nothing stands out)
    motion_by_phase: dict = field(default_factory=dict)  # {"lift" | "hold" | "shake" | "final": {"displacement": [m],
    #   "rotation_deg": [deg]}}: the object's motion relative to the palm from the end of closing to the end of each
    #   phase reached (a grasp that shifts as the table's support goes, against one that slips in the shake)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["contacts"] = [c.to_dict() for c in self.contacts]
        d["closed_contacts"] = [c.to_dict() for c in self.closed_contacts]
        d["collision"] = self.collision.to_dict()
        return _jsonable(d)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


# ------------------------------------------------------------------------------------------ joint roles
def _subtree(model: RobotModel, root: str) -> set[str]:
    children: dict[str, list[str]] = {}
    for j in model.urdf.joints.values():
        children.setdefault(j.parent, []).append(j.child)
    out, stack = set(), [root]
    while stack:
        ln = stack.pop()
        out.add(ln)
        stack.extend(children.get(ln, []))
    return out


def _hand_root(model: RobotModel) -> str | None:
    """The hand's mount link: the child of the arm's ``compose.parent_link`` for an arm + hand, the URDF
    root for a bare hand (a root named ``*_mount``, robots/README.md), else None."""
    comp = model.config.get("compose")
    if isinstance(comp, dict) and comp.get("parent_link"):
        kids = [j.child for j in model.urdf.joints.values() if j.parent == comp["parent_link"]]
        if len(kids) == 1:
            return kids[0]
        return None
    if model.urdf.root.endswith("_mount"):
        return model.urdf.root
    return None


def hand_joint_indices(model: RobotModel, hand_joints: Sequence[int | str] | None = None) -> tuple[int, ...]:
    """Indices into ``model.actuated`` of the hand's joints: ``hand_joints`` (indices or names) if given,
    else the actuated joints whose child link lies in the subtree of the hand's mount (for an arm + hand
    the link attached to ``compose.parent_link``; for a bare hand, whose root is ``<prefix>_mount``,
    every joint). Raises :class:`InvalidInputError` when the hand cannot be found or the list is bad."""
    n = model.dof
    if hand_joints is not None:
        out = []
        for h in hand_joints:
            if isinstance(h, str):
                if h not in model.actuated:
                    raise InvalidInputError(f"hand joint {h!r} is not an actuated joint of {model.name}; "
                                            f"valid: {list(model.actuated)}")
                out.append(model.actuated.index(h))
            elif isinstance(h, int | np.integer) and 0 <= int(h) < n:
                out.append(int(h))
            else:
                raise InvalidInputError(f"hand joint {h!r} must be a name or an index in [0, {n}) of {model.name}")
        if not out or len(set(out)) != len(out):
            raise InvalidInputError(f"hand_joints must be non-empty without repeats, got {list(hand_joints)}")
        return tuple(sorted(out))
    root = _hand_root(model)
    if root is None:
        raise InvalidInputError(f"cannot tell the hand of {model.name} (no compose.parent_link and a root "
                                f"{model.urdf.root!r} not named *_mount); pass hand_joints explicitly")
    sub = _subtree(model, root)
    out = tuple(i for i, a in enumerate(model.actuated) if model.urdf.joints[a].child in sub)
    if not out:
        raise InvalidInputError(f"{model.name} has no actuated joints below its hand mount {root!r}; "
                                f"pass hand_joints explicitly")
    return out


def _grasp_link(model: RobotModel) -> tuple[str, np.ndarray]:
    gc = model.config.get("grasp_center") or {}
    link = gc.get("link") or _hand_root(model) or model.link_names[-1]
    return link, np.asarray(gc.get("offset", (0.0, 0.0, 0.0)), dtype=float)


def closing_directions(model: RobotModel, q_plan: np.ndarray, hand: Sequence[int]) -> np.ndarray:
    """Closing direction (n,) in {-1, 0, +1} of every actuated joint for ``q_plan (N, n)`` (module docstring):
    0 for joints outside ``hand``, for joints that move the grasp-centre link, and for joints that never move
    more than :data:`CLOSE_DIRECTION_TOL`; else the sign of the joint's last motion into its final value."""
    q = np.asarray(q_plan, dtype=float)
    link, _ = _grasp_link(model)
    out = np.zeros(model.dof)
    for i in hand:
        if link in _subtree(model, model.urdf.joints[model.actuated[i]].child):
            continue  # a wrist joint: moves the palm itself
        dev = q[-1, i] - q[:, i]
        far = np.flatnonzero(np.abs(dev) > CLOSE_DIRECTION_TOL)
        if far.size:
            out[i] = np.sign(dev[far[-1]])
    return out


# ------------------------------------------------------------------------------------------ validation
def _check_plan(model: RobotModel, q_plan, dt_plan) -> tuple[np.ndarray, float]:
    try:
        q = np.array(q_plan, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"q_plan must be an (N, {model.dof}) array of joint values [rad]") from exc
    if q.ndim != 2 or q.shape[1] != model.dof or q.shape[0] < 2:
        raise InvalidInputError(f"q_plan must have shape (N >= 2, {model.dof}) for {model.name} "
                                f"(actuated joints {list(model.actuated)}), got {q.shape}")
    bad = ~np.isfinite(q)
    if bad.any():
        t, j = np.argwhere(bad)[0]
        raise InvalidInputError(f"q_plan[{t}, {j}] ({model.actuated[j]}) is {q[t, j]}; every value must be finite")
    model.check_limits(q, tol=LIMIT_TOL)
    if not isinstance(dt_plan, int | float | np.floating) or not math.isfinite(dt_plan) or dt_plan <= 0:
        raise InvalidInputError(f"dt_plan must be a positive time step [s], got {dt_plan!r}")
    return q, float(dt_plan)


def _check_mesh(mesh) -> trimesh.Trimesh:
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InvalidInputError(f"object_mesh must be a trimesh.Trimesh with faces [m], got {type(mesh).__name__}")
    v = np.asarray(mesh.vertices, dtype=float)
    if not np.isfinite(v).all():
        raise InvalidInputError("object_mesh has non-finite vertices")
    return mesh


def _angle_deg(rot: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(rot) - 1.0) / 2.0, -1.0, 1.0))))


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _rise_profile(p: VerifyParams, dt: float) -> tuple[np.ndarray, dict[str, int]]:
    """World-z offsets (K,) [m] of the grasp centre after each step ``dt`` [s] of lift, hold, shake and final
    rest."""
    n_lift = max(1, round(p.lift_height / p.lift_speed / dt)) if p.lift_height > 0 else 0
    n_hold, n_shake, n_final = round(p.hold_s / dt), round(p.shake_s / dt), round(p.final_s / dt)
    lift = p.lift_height * _min_jerk(np.arange(1, n_lift + 1) / n_lift) if n_lift else np.zeros(0)
    t = np.arange(1, n_shake + 1) * dt
    shake = p.lift_height + p.shake_amplitude * (np.cos(2 * np.pi * p.shake_frequency * t) - 1.0)
    z = np.concatenate([lift, np.full(n_hold, p.lift_height), shake, np.full(n_final, p.lift_height)])
    return z, {"lift": n_lift, "hold": n_hold, "shake": n_shake, "final": n_final}


# ------------------------------------------------------------------------------------------ simulation
class _Sim:
    """One verification world and its step loop."""

    def __init__(self, client, model: RobotModel, params: VerifyParams, has_arm: bool) -> None:
        self.c, self.model, self.p = client, model, params
        self.has_arm = has_arm
        self.steps = 0
        self.time = 0.0  # [s] simulated
        self.dt = params.timestep  # [s] the current step
        self.recorder: FrameRecorder | None = None
        self.render_every = 1  # steps per rendered frame
        self._since_frame = 0

    def step(self) -> None:
        self.c.stepSimulation()
        self.steps += 1
        self.time += self.dt
        if self.recorder is not None:
            self._since_frame += 1
            if self._since_frame >= self.render_every:
                self.recorder.capture()
                self._since_frame = 0

    def frame_stride(self, dt: float) -> int:
        """Steps of ``dt`` [s] per rendered frame (``fps`` frames per simulated second)."""
        return max(1, round(1.0 / (self.p.fps * dt)))

    def set_timestep(self, dt: float) -> None:
        """Step at ``dt`` [s] from now on (the frames keep their rate per simulated second)."""
        if dt != self.dt:
            self.c.setTimeStep(dt)
            self.dt = dt
            self.render_every = self.frame_stride(dt)

    def joint_q(self) -> tuple[np.ndarray, np.ndarray]:
        states = self.c.getJointStates(self.robot.body, list(self.robot.actuated))
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def command(self, idx, q, qd, force, max_velocity=None) -> None:
        body, joints, p = self.robot.body, self.robot.actuated, self.p
        for k, i in enumerate(idx):
            kw = {} if max_velocity is None else {"maxVelocity": float(max_velocity[k])}
            self.c.setJointMotorControl2(body, joints[i], pb.POSITION_CONTROL, targetPosition=float(q[k]),
                                         targetVelocity=float(qd[k]), force=float(force[k]),
                                         positionGain=p.position_gain, velocityGain=p.velocity_gain, **kw)

    def object_pose(self) -> np.ndarray:
        """World pose of the object's centre-of-mass frame."""
        return _scene.pose_from_pb(*self.c.getBasePositionAndOrientation(self.obj))

    def palm_pose(self) -> np.ndarray:
        return link_frame(self.c, self.robot.body, self.palm_index)

    def move_base(self, pose: np.ndarray) -> None:
        pos, quat = pose_to_pb(pose)
        self.c.changeConstraint(self.base_cid, jointChildPivot=pos, jointChildFrameOrientation=quat,
                                maxForce=BASE_MAX_FORCE)


def _build(sim: _Sim, mesh, world_from_object, base_pose, q0, obstacles, cache_dir: Path) -> None:
    c, p, model = sim.c, sim.p, sim.model
    c.setPhysicsEngineParameter(numSolverIterations=p.solver_iterations, deterministicOverlappingPairs=1)
    obj_xy = world_from_object[:2, 3]
    _scene.add_floor(c, FLOOR_Z)
    sim.table = _scene.add_table(c, obj_xy, p.table_half_extents, p.table_friction)
    sim.obj, sim.object_collision = _scene.add_object(
        c, mesh, world_from_object, mass=p.object_mass, friction=p.object_friction,
        spinning_friction=p.spinning_friction, rolling_friction=p.rolling_friction,
        collision=p.object_collision, cache_dir=cache_dir)
    sim.obstacles = [(o.name, _scene.add_obstacle(c, o, p.table_friction)) for o in obstacles]
    robot = load_robot(c, model, base_pose=base_pose, fixed_base=sim.has_arm)
    sim.robot = robot
    sim.link_names = {i: n for n, i in robot.link.items()}
    link, offset = _grasp_link(model)
    sim.palm_index, sim.palm_name, sim.grasp_offset = robot.link[link], link, offset
    qj = model.joint_values(q0)
    for row, jn in enumerate(model.joint_names):
        c.resetJointState(robot.body, robot.joint[jn], float(qj[row]))
    for li in [-1, *range(c.getNumJoints(robot.body))]:
        c.changeDynamics(robot.body, li, lateralFriction=p.finger_friction, spinningFriction=p.spinning_friction,
                         rollingFriction=p.rolling_friction)
    sim.base_cid = None
    if not sim.has_arm:
        info = c.getDynamicsInfo(robot.body, -1)
        com_from_link = np.linalg.inv(_scene.pose_from_pb(info[3], info[4]))
        ppos, pquat = pose_to_pb(com_from_link)
        cpos, cquat = pose_to_pb(base_pose)
        sim.base_cid = c.createConstraint(robot.body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], ppos, cpos,
                                          parentFrameOrientation=pquat, childFrameOrientation=cquat)
        c.changeConstraint(sim.base_cid, maxForce=BASE_MAX_FORCE)


def _lift_path(model: RobotModel, arm: np.ndarray, q_start: np.ndarray, base_pose: np.ndarray, link: str,
               offset: np.ndarray, rise: np.ndarray) -> tuple[np.ndarray, float]:
    """Arm joint targets (K, n) that translate the grasp-centre link by ``rise (K,)`` along world z, and the
    largest residual [m] (resolved-rate IK, damped least squares on three points of the link; a joint at a limit
    that the step would push beyond leaves the step, so the others take over its share: :func:`_limited_step`)."""
    from ..kinematics.fk import Kinematics

    kin = Kinematics(model)
    li = model.link_index(link)
    offs = offset + np.array([[0.0, 0.0, 0.0], [IK_POINT_SPREAD, 0.0, 0.0], [0.0, IK_POINT_SPREAD, 0.0]])
    links = np.full(3, li)
    up_base = base_pose[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    p0, _ = kin.attached(q_start, links, offs, jacobian=False)
    p0 = p0[0]
    q = q_start.astype(float).copy()
    out = np.empty((len(rise), model.dof))
    worst = 0.0
    lam2 = IK_DAMPING**2
    for k, dz in enumerate(rise):
        target = p0 + dz * up_base
        for _ in range(IK_ITERATIONS):
            pos, jac = kin.attached(q, links, offs)
            err = (target - pos[0]).reshape(-1)
            ja = jac[0].reshape(-1, model.dof)[:, arm]
            q[arm] = _limited_step(ja, err, q[arm], model.lower[arm], model.upper[arm], lam2)
        pos, _ = kin.attached(q, links, offs, jacobian=False)
        worst = max(worst, float(np.abs(target - pos[0]).max()))
        out[k] = q
    return out, worst


def _limited_step(jac: np.ndarray, err: np.ndarray, q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                  damping2: float) -> np.ndarray:
    """``q (m,)`` after one damped least-squares step towards ``err (e,)`` through ``jac (e, m)`` within
    [``lower``, ``upper``]: a joint at a limit that the step would push further out is taken out of the step and
    the step solved again without it (the LWR4's elbow at -120 deg under a folded lift: clipped instead, its share
    of every step would be lost and the lift fall centimetres short)."""
    free = np.ones(len(q), dtype=bool)
    eye = np.eye(len(err))
    for _ in range(len(q)):  # each pass frees the step of one or more blocked joints, or ends
        dq = np.zeros(len(q))
        j = jac[:, free]
        dq[free] = j.T @ np.linalg.solve(j @ j.T + damping2 * eye, err)
        blocked = free & (((q <= lower) & (dq < 0.0)) | ((q >= upper) & (dq > 0.0)))
        if not blocked.any():
            break
        free &= ~blocked
        if not free.any():
            return q.copy()
    return np.clip(q + dq, lower, upper)


@single_blas_thread
def verify_grasp(model: RobotModel, q_plan, dt_plan: float, object_mesh: trimesh.Trimesh, world_from_object,
                 base_pose, *, obstacles: Sequence[Obstacle] = (), params: VerifyParams | None = None,
                 hand_joints: Sequence[int | str] | None = None, close_direction=None,
                 out_dir: str | Path | None = None, cache_dir: str | Path | None = None) -> VerifyResult:
    """Execute ``q_plan`` in PyBullet, close, lift, hold and shake; judge the grasp (module docstring).

    Parameters
    ----------
    model : RobotModel
        The robot (arm + hand, or a bare hand).
    q_plan : (N, n) float
        Actuated joint values [rad] in ``model.actuated`` order, one row every ``dt_plan`` [s] (the
        smoothed plan, e.g. ``SmoothedTrajectory.q``); within the joint limits, N >= 2.
    object_mesh : trimesh.Trimesh
        The object [m] in its own frame; ``world_from_object (4, 4)`` places it (resting on z = 0).
    base_pose : (4, 4) float
        World pose of the robot's base link (a bare hand's mount).
    obstacles : static :class:`Obstacle` s in the world frame.
    params : :class:`VerifyParams` (default ``VerifyParams()``).
    hand_joints : indices into or names of ``model.actuated``; default :func:`hand_joint_indices`.
    close_direction : (n,) in {-1, 0, +1}, optional; default :func:`closing_directions`.
    out_dir : where frames, the video and ``result.json`` go (needed if ``params.render`` or ``video``).
    cache_dir : where V-HACD decompositions are cached (default: a folder in the system's temp dir).
    """
    p = params if params is not None else VerifyParams()
    if not isinstance(p, VerifyParams):
        raise InvalidInputError(f"params must be a VerifyParams, got {type(p).__name__}")
    if not isinstance(model, RobotModel):
        raise InvalidInputError(f"model must be a RobotModel (electrograsp.robots.load), got {type(model).__name__}")
    if p.close_force_scale is None:  # the hand's own grip torque; the result's params record the one used
        own = model.grip_torque_scale
        p = dataclasses.replace(p, close_force_scale=DEFAULT_CLOSE_FORCE_SCALE if own is None else own)
    if p.contact_timestep is None:  # the hand's own contact step, else the step throughout (recorded, as above)
        own = model.contact_timestep
        p = dataclasses.replace(p, contact_timestep=p.timestep if own is None else own)
    q_plan, dt_plan = _check_plan(model, q_plan, dt_plan)
    mesh = _check_mesh(object_mesh)
    world_from_object = check_rigid(world_from_object, "world_from_object")
    base_pose = check_rigid(base_pose, "base_pose")
    obstacles = tuple(obstacles)
    for o in obstacles:
        if not isinstance(o, Obstacle):
            raise InvalidInputError(f"obstacles must be electrograsp.sim.Obstacle, got {type(o).__name__}")
    if (p.render or p.video) and out_dir is None:
        raise InvalidInputError("params.render / params.video need an out_dir for the frames and the video")
    hand = hand_joint_indices(model, hand_joints)
    arm = np.array([i for i in range(model.dof) if i not in hand], dtype=int)
    if close_direction is None:
        direction = closing_directions(model, q_plan, hand)
    else:
        direction = model.joint_signs(close_direction, "close_direction")
    cache = Path(cache_dir) if cache_dir is not None else Path(tempfile.gettempdir()) / "electrograsp-vhacd"
    out = Path(out_dir) if out_dir is not None else None
    log.info("verify_grasp %s: %d plan samples at %.4g s, params %s", model.name, len(q_plan), dt_plan, p.to_dict())

    t_wall = time.perf_counter()
    with contextlib.ExitStack() as stack:
        with capture_native_output() as native:
            client = stack.enter_context(bullet_client(gravity=p.gravity, timestep=p.timestep))
            sim = _Sim(client, model, p, has_arm=arm.size > 0)
            _build(sim, mesh, world_from_object, base_pose, q_plan[0], obstacles, cache)
        text = "".join(native).strip()
        if text:
            log.debug("PyBullet output while building the world:\n%s", text)
        if p.render or p.video:
            sim.render_every = sim.frame_stride(p.timestep)
            target = sim.object_pose()[:3, 3] + [0.0, 0.0, p.lift_height / 2]  # the object, halfway up
            sim.recorder = FrameRecorder(client, p.camera, target, out, fps=1.0 / (sim.render_every * p.timestep),
                                         png=p.render, video=p.video, png_stride=p.png_stride)
        ok = False
        try:
            result = _run(sim, q_plan, dt_plan, base_pose, hand, arm, direction)
            ok = True
        finally:
            frames, video = sim.recorder.close(keep=ok) if sim.recorder is not None else ([], None)
    result = dataclasses.replace(result, wall_time=time.perf_counter() - t_wall, frames=tuple(frames), video=video,
                                 params=p.to_dict())
    if out is not None:
        atomic_write_bytes(out / "result.json", json.dumps(result.to_dict(), indent=1).encode())
    log.info("verify_grasp %s: %s (%s), displacement %.4f m, rotation %.1f deg, %d steps in %.2f s", model.name,
             "success" if result.success else "failure", result.reason, result.displacement, result.rotation_deg,
             result.steps, result.wall_time)
    return result


def _collision_reason(collision: CollisionReport) -> str:
    return (f"collision during the approach with {', '.join(collision.hits)}"
            + (f" (links {', '.join(collision.links)})" if collision.links else ""))


def _run(sim: _Sim, q_plan: np.ndarray, dt_plan: float, base_pose: np.ndarray, hand: tuple[int, ...],
         arm: np.ndarray, direction: np.ndarray) -> VerifyResult:
    c, p, model, dt = sim.c, sim.p, sim.model, sim.dt
    n = model.dof
    every = np.arange(n)
    effort = model.effort
    q0, qf = q_plan[0], q_plan[-1]
    zeros = np.zeros(n)

    # the start posture: the robot must not begin inside the object, the table or an obstacle
    hits: set[str] = set()
    hit_links: set[str] = set()
    first = None
    walls = [("table", sim.table), *sim.obstacles]
    start_pen = 0.0
    for name, body in [*walls, ("object", sim.obj)]:
        for cp in c.getClosestPoints(sim.robot.body, body, 0.0):
            start_pen = max(start_pen, -float(cp[8]))
            if cp[8] < -p.obstacle_penetration:
                hits.add(name)
                hit_links.add(sim.link_names.get(cp[3], str(cp[3])))
                first = 0.0

    # 2. settle
    sim.command(every, q0, zeros, effort)
    for _ in range(round(p.settle_s / dt)):
        sim.step()
    obj_start = sim.object_pose()

    # 3. approach
    t_plan = (len(q_plan) - 1) * dt_plan
    n_app = max(1, math.ceil(t_plan / dt - 1e-9))
    tk = np.minimum(np.arange(1, n_app + 1) * dt, t_plan)
    grid = np.arange(len(q_plan)) * dt_plan
    qref = np.stack([np.interp(tk, grid, q_plan[:, j]) for j in range(n)], axis=1)
    qd_plan = np.gradient(q_plan, dt_plan, axis=0)
    qdref = np.stack([np.interp(tk, grid, qd_plan[:, j]) for j in range(n)], axis=1)
    min_dist, min_link, max_force = math.inf, "", 0.0
    obj_force = 0.0
    obj_links: set[str] = set()
    err_max, err_sq, err_joint = 0.0, 0.0, 0
    for k in range(n_app):
        sim.command(every, qref[k], qdref[k], effort)
        sim.step()
        q, _ = sim.joint_q()
        e = np.abs(q - qref[k])
        if e.max() > err_max:
            err_max, err_joint = float(e.max()), int(e.argmax())
        err_sq += float(e @ e)
        for name, body in walls:
            for cp in c.getClosestPoints(sim.robot.body, body, CLEARANCE_RANGE):
                if cp[8] < min_dist:
                    min_dist, min_link = float(cp[8]), sim.link_names.get(cp[3], str(cp[3]))
            for cp in c.getContactPoints(bodyA=sim.robot.body, bodyB=body):
                max_force = max(max_force, float(cp[9]))
                if cp[9] > p.obstacle_force or cp[8] < -p.obstacle_penetration:
                    hits.add(name)
                    hit_links.add(sim.link_names.get(cp[3], str(cp[3])))
                    first = k * dt + dt if first is None else first
        for cp in contacts_between(c, sim.robot.body, sim.obj, sim.link_names):
            obj_force = max(obj_force, cp.force)
            if cp.force > p.approach_object_force:
                obj_links.add(cp.link)
                first = k * dt + dt if first is None else first
    q_end, _ = sim.joint_q()
    obj_app = sim.object_pose()
    shift = float(np.linalg.norm(obj_app[:3, 3] - obj_start[:3, 3]))
    turn = _angle_deg(obj_start[:3, :3].T @ obj_app[:3, :3])
    pushed = bool(obj_links) or shift > p.approach_object_shift or turn > p.approach_object_turn_deg
    if pushed:
        hits.add("object")
        hit_links |= obj_links
    collision = CollisionReport(bool(hits), tuple(sorted(hits)), tuple(sorted(hit_links)), min_dist, min_link,
                                max_force, first, obj_force, shift, turn, start_pen)
    err_final = float(np.abs(q_end - qf).max())
    if collision.collided and p.fail_on_collision and p.stop_on_collision:
        nan = math.nan
        return VerifyResult(
            success=False, reason=_collision_reason(collision) + "; the run stopped there (stop_on_collision)",
            displacement=nan, rotation_deg=nan, contacts_kept=False, contacts=(), contact_links=(), epsilon=nan,
            mu=min(p.object_friction * p.finger_friction, 10.0), on_table=True, object_lift=nan, collision=collision,
            tracking_error_max=err_max, tracking_error_rms=math.sqrt(err_sq / (n_app * n)),
            tracking_error_final=err_final, tracking_error_joint=model.actuated[err_joint], closing_joints=(),
            closing_time=0.0, closing_stalled=False, closed_links=(), grip="", lift_ik_error=nan,
            object_collision=sim.object_collision, steps=sim.steps, sim_time=sim.time, wall_time=0.0)

    # 4. close (from here on the hand holds the object: the contact step, resolved by verify_grasp)
    sim.set_timestep(p.contact_timestep)
    dt = sim.dt
    closing = np.flatnonzero(direction != 0)
    close_target = qf.copy()
    close_target[closing] = np.clip(qf[closing] + p.close_offset * direction[closing], model.lower[closing],
                                    model.upper[closing])
    force = effort.copy()
    force[closing] = p.close_force_scale * effort[closing]
    holding = np.setdiff1d(every, closing)
    sim.command(holding, qf[holding], zeros[holding], effort[holding])
    sim.command(closing, close_target[closing], zeros[closing], force[closing],
                p.close_velocity_scale * model.velocity[closing])
    n_close_max, n_close_min, n_stall = round(p.close_s / dt), round(CLOSE_MIN_S / dt), max(1, round(p.stall_s / dt))
    still, stalled, k = 0, False, 0
    for k in range(1, n_close_max + 1):
        sim.step()
        if closing.size == 0:
            if k >= n_close_min:
                break
            continue
        q, qd = sim.joint_q()
        still = still + 1 if np.abs(qd[closing]).max() < p.stall_velocity else 0
        if np.abs(q[closing] - close_target[closing]).max() < CLOSED_TOL and k >= n_close_min:
            break
        if still >= n_stall and k >= n_close_min:
            stalled = True
            break
    closing_time = k * dt
    rel_close = np.linalg.inv(sim.palm_pose()) @ sim.object_pose()
    closed_contacts = tuple(contacts_between(c, sim.robot.body, sim.obj, sim.link_names, min_force=CONTACT_MIN_FORCE))
    closed_links = tuple(sorted({ct.link for ct in closed_contacts}))
    grip = grip_mode(closed_contacts, p)
    if grip == "stiff" and closing.size:
        q, _ = sim.joint_q()
        held = np.clip(q[closing] + p.grip_squeeze * direction[closing], model.lower[closing], model.upper[closing])
        sim.command(closing, held, zeros[closing], force[closing], p.close_velocity_scale * model.velocity[closing])
    closed_table_force = net_force(contacts_between(c, sim.table, sim.obj))

    # 5. lift, hold, shake
    rise, phases = _rise_profile(p, dt)
    drop_every = max(1, round(DROP_CHECK_S / dt))
    ik_err = 0.0

    def dropped(k: int) -> bool:
        if not p.stop_when_dropped or k % drop_every:
            return False
        rel = np.linalg.inv(sim.palm_pose()) @ sim.object_pose()
        return (np.linalg.norm(rel[:3, 3] - rel_close[:3, 3]) > p.max_displacement
                and not contacts_between(c, sim.robot.body, sim.obj, sim.link_names, min_force=CONTACT_MIN_FORCE))

    # The object's pose relative to the palm at the end of each phase (lift, hold, shake, final rest) it reached.
    ends = dict(zip(np.cumsum(list(phases.values())).tolist(), phases, strict=True))
    at_phase_end: dict[str, np.ndarray] = {}

    def record(k: int) -> None:  # after step k of the lift profile (each k comes once)
        if k in ends:
            at_phase_end[ends[k]] = np.linalg.inv(sim.palm_pose()) @ sim.object_pose()

    stopped = False
    if arm.size:
        path, ik_err = _lift_path(model, arm, qf, base_pose, sim.palm_name, sim.grasp_offset, rise)
        vel = np.gradient(path, dt, axis=0) if len(path) > 1 else np.zeros_like(path)
        for k in range(len(rise)):
            sim.command(arm, path[k, arm], vel[k, arm], effort[arm])
            sim.step()
            record(k + 1)
            if dropped(k + 1):
                stopped = True
                break
    else:
        for k, dz in enumerate(rise):
            moved = base_pose.copy()
            moved[2, 3] += dz
            sim.move_base(moved)
            sim.step()
            record(k + 1)
            if dropped(k + 1):
                stopped = True
                break

    # 6. judge
    obj_end = sim.object_pose()
    rel_end = np.linalg.inv(sim.palm_pose()) @ obj_end
    diverged = not np.isfinite(obj_end).all() or np.abs(obj_end[:3, 3]).max() > DIVERGED
    disp = float(np.linalg.norm(rel_end[:3, 3] - rel_close[:3, 3]))
    rot = _angle_deg(rel_close[:3, :3].T @ rel_end[:3, :3])
    motion = {name: {"displacement": float(np.linalg.norm(rel[:3, 3] - rel_close[:3, 3])),
                     "rotation_deg": _angle_deg(rel_close[:3, :3].T @ rel[:3, :3])}
              for name, rel in at_phase_end.items()}
    contacts = tuple(contacts_between(c, sim.robot.body, sim.obj, sim.link_names, min_force=CONTACT_MIN_FORCE))
    links = tuple(sorted({ct.link for ct in contacts}))
    on_table = bool(contacts_between(c, sim.obj, sim.table, min_force=CONTACT_MIN_FORCE))
    mu = min(p.object_friction * p.finger_friction, 10.0)  # Bullet clamps the combined friction at 10
    eps = math.nan
    if len(contacts) >= 2:
        from ..grasp import epsilon

        try:
            eps = float(epsilon(np.array([ct.position for ct in contacts]),
                                np.array([ct.normal for ct in contacts]), mu))
        except (InvalidInputError, ValueError) as exc:
            log.debug("epsilon of the final contacts failed: %s", exc)
    kept = len(links) >= p.min_contact_links
    reasons = []
    if diverged:
        reasons.append("the simulation diverged")
    if disp > p.max_displacement:
        reasons.append(f"object moved {disp * 100:.1f} cm relative to the palm "
                       f"(limit {p.max_displacement * 100:.1f} cm)")
    if rot > p.max_rotation_deg:
        reasons.append(f"object turned {rot:.1f} deg relative to the palm (limit {p.max_rotation_deg:.1f} deg)")
    if not kept:
        reasons.append(f"{len(links)} robot link(s) touch the object at the end (need {p.min_contact_links}; "
                       f"{len(closed_links)} did when the hand had closed)")
    if on_table:
        reasons.append("object still touches the table")
    if stopped:
        reasons.append("the lift stopped where the object was lost (stop_when_dropped)")
    if ik_err > LIFT_IK_TOL:
        reasons.append(f"the arm cannot lift the palm as asked (IK residual {ik_err * 1000:.1f} mm)")
    if collision.collided and p.fail_on_collision:
        reasons.append(_collision_reason(collision))
    diagnosis = ""
    if reasons:
        # where the hand held it with two links or more: which phase moved it out of the grasp
        moved = len(closed_links) >= 2 and (disp > p.max_displacement or rot > p.max_rotation_deg)
        diagnosis = "; ".join(d for d in (_diagnose(closed_contacts, closed_links, p),
                                          _phase_of_motion(motion, p) if moved else "") if d)
    return VerifyResult(
        success=not reasons, reason="; ".join(reasons) or "ok", displacement=disp, rotation_deg=rot,
        contacts_kept=kept, contacts=contacts, contact_links=links, epsilon=eps, mu=mu, on_table=on_table,
        object_lift=float(obj_end[2, 3] - obj_start[2, 3]), collision=collision, tracking_error_max=err_max,
        tracking_error_rms=math.sqrt(err_sq / (n_app * n)), tracking_error_final=err_final,
        tracking_error_joint=model.actuated[err_joint], closing_joints=tuple(model.actuated[i] for i in closing),
        closing_time=closing_time, closing_stalled=stalled, closed_links=closed_links, grip=grip,
        lift_ik_error=ik_err,
        object_collision=sim.object_collision, steps=sim.steps, sim_time=sim.time, wall_time=0.0,
        closed_contacts=closed_contacts, closed_table_force=closed_table_force, diagnosis=diagnosis,
        motion_by_phase=motion)


def grip_mode(closed: Sequence[Contact], params: VerifyParams) -> str:
    """How a closed hand holds the object through lift and shake, from its contacts when the closing ended
    (``closed``, normals into the object, as a hand's tactile sensors read them): "chase" (the closing's target and
    force limit stay, the fingers follow the object) if ``params.grip_squeeze`` is None or some contact pushes the
    object down more steeply than ``params.wedge_slope``; else "stiff" (the fingers hold where they stalled, squeezing
    ``grip_squeeze`` further).

    Why two: a grip that wedges the object against the table (a finger on a bottle's shoulder) must keep pushing
    as the lift takes the table's support away, or the object slides out beneath the held fingers; a grip that
    does not is steadier held still (force-limited fingers that chase let the object drag them as it settles)."""
    if params.grip_squeeze is None or any(ct.normal[2] < -params.wedge_slope for ct in closed):
        return "chase"
    return "stiff"


def _phase_of_motion(motion: dict[str, dict[str, float]], p: VerifyParams) -> str:
    """Which phase of lift, hold, shake and final rest moved the object most relative to the palm (``motion`` as
    ``VerifyResult.motion_by_phase``, counted from the end of closing; each phase's growth of the displacement and
    the rotation compared as fractions of their limits): "" without a reached phase."""
    if not motion:
        return ""
    limits = (max(p.max_displacement, LIMIT_TOL), max(p.max_rotation_deg, LIMIT_TOL))
    prev, steps = (0.0, 0.0), []
    for name, m in motion.items():
        d, r = m["displacement"], m["rotation_deg"]
        steps.append((max(d - prev[0], 0.0) / limits[0] + max(r - prev[1], 0.0) / limits[1], name,
                      d - prev[0], r - prev[1]))
        prev = (d, r)
    _, name, dd, dr = max(steps)
    when = {"lift": "during the lift", "hold": "while held still at the top",
            "shake": "in the shake", "final": "at rest after the shake"}[name]
    return f"it moved most {when}: {dd * 100:+.1f} cm, {dr:+.1f} deg relative to the palm"


def _diagnose(closed: tuple[Contact, ...], links: tuple[str, ...], p: VerifyParams) -> str:
    """What the closing did that explains a failed grasp (its contacts ``closed`` on the distinct ``links``): no
    contact, one link only, or a hand that pressed the object down onto the table harder than its weight (the
    lift must then first overcome that push)."""
    if not closed:
        return "the hand closed without touching the object"
    if len(links) == 1:
        return f"the hand closed with one link on the object ({links[0]})"
    weight = p.object_mass * abs(p.gravity)
    push = net_force(closed)
    if -push[2] > PRESSED_DOWN * weight:
        down = min(closed, key=lambda ct: ct.total[2])
        return (f"the closed hand pressed the object down onto the table with {-push[2]:.1f} N net ({weight:.1f} N "
                f"its weight; most through {down.link}, {-down.total[2]:.1f} N)")
    return ""
