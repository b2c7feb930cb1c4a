"""Transfer a demonstration onto a robot: targets in the object's electrostatic spaces, AICO, ruckig.

1. The demonstration (human joints over time, the object's pose) is resampled to T + 1 slices and
   encoded (:mod:`.encode`): electric coordinates of the interaction points and the proxy's coverage.
2. The robot's base is placed (:func:`.placement.place_base`) on the table plane, facing the object from
   behind the human's approach, where the naive grasp is comfortable for the arm (off its limits and the table).
3. The robot's points take the targets of their human partners (:mod:`.correspondence`); weights from a
   :class:`~.profiles.TransferProfile`; the naive transfer (fingertips at the human's fingertip positions,
   :func:`~.baselines.fingertip_mapping`) initialises AICO.
4. The grasp posture is solved on its own (:mod:`.grasp_pose`) from AICO's end and the naive one; on another
   object also from the located start, the robot's points where the targets' field lines meet its surface.
5. The plan is time-parametrised by ruckig within the robot's limits.

Onto another object: the same encoding (the coordinates, not the positions) is planned in the other
object's field, unchanged: that is what makes the transfer object-independent.
"""

from __future__ import annotations

import io
import json
import logging
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import trimesh

from .. import robots
from .._blas import single_blas_thread
from .._cache import atomic_write_bytes
from ..errors import InvalidInputError
from ..kinematics import CollisionModel, Kinematics, obstacle_from_mesh
from ..kinematics.model import RobotModel
from ..planning import Aico, AicoParams, Limits, Task, smooth
from ..planning.force_closure import ForceClosureMap
from ..planning.maps import CollisionMap, CoordinateMap, CoverageMap, JointLimitMap, PotentialMap
from ._ik import track
from ._joints import finger_links, hand_joints, hand_links, moving_links, rigid_links
from .approach import ApproachParams, _smoothstep, execute_grasp, smooth_execution
from .baselines import naive_transfer
from .closing import grasp_closing, human_touches
from .correspondence import PALM_ROLE, PointPair, palm_pair, point_pairs
from .encode import Encoding, encode, resample
from .grasp_pose import (
    AttachedPotentialMap,
    DepthMap,
    GraspPose,
    GraspPoseParams,
    PenetrationMap,
    blend_into,
    link_samples,
    solve_grasp_pose,
)
from .placement import place_base
from .profiles import TransferProfile
from .scene import TABLE_EXTENTS, _table_pose, planning_scene, scene_obstacle, table_box, table_obstacle  # noqa: F401 - re-exported
from .squeeze import SqueezeMap

__all__ = ["Demonstration", "TransferPlan", "demonstrated_closing", "encode_demonstration", "executed_trajectory",
           "load_plan", "plan_transfer", "rigid_links", "scene_obstacle", "smooth_trajectory", "table_box",
           "table_obstacle"]

log = logging.getLogger(__name__)

#: Speed of the smoothed plan: this fraction of the rated velocity, acceleration and jerk (the plan's
#: limits; the HIL safety layer and the KRC check the same rated limits).
SMOOTH_SPEED = 1.0
#: Sampling period of the smoothed plan [s] (the FRI cycle; the hands are sampled from it).
SMOOTH_CYCLE = 0.001
#: Steps at most of the start posture's way out of the table and obstacles ...
START_STEPS = 30
#: ... each asking this much more than the clearance [m] (a step lands short where the distance curves) ...
START_OVERSHOOT = 0.002
#: ... damped by this [m^2] (lambda^2 of the least squares) ...
START_DAMPING = 1e-4
#: ... and the motion returns to the naive transfer's by this fraction of its slices.
START_FADE = 0.3
#: Knots of the smoothed plan (AICO slices kept, evenly spaced, the last always).
SMOOTH_KNOTS = 20


@dataclass(frozen=True)
class Demonstration:
    """A captured human motion, as the core needs it: ``t (F,)`` [s]; ``q (F, n)`` joints of ``hand``
    (``human_hand`` at ``hand_length`` [m]) in the world frame; the object at ``world_from_object (4, 4)``;
    the table top at world z = ``table_z`` [m]."""

    t: np.ndarray
    q: np.ndarray
    hand_length: float
    world_from_object: np.ndarray
    object_name: str = "object"
    hand: str = "human_hand"
    table_z: float = 0.0

    def model(self) -> RobotModel:
        return robots.load(self.hand, hand_length=self.hand_length)

    def object_from_world(self) -> np.ndarray:
        return np.linalg.inv(self.world_from_object)


def encode_demonstration(demo: Demonstration, field_, steps: int) -> tuple[Encoding, np.ndarray]:
    """The demonstration resampled to ``steps`` slices and encoded in ``field_``; returns (encoding, q)."""
    ts, qs = resample(demo.t, demo.q, steps)
    return encode(field_, demo.model(), qs, ts, object_from_base=demo.object_from_world()), qs


def demonstrated_closing(demo: Demonstration, model: RobotModel, q_grasp: np.ndarray, object_mesh: trimesh.Trimesh,
                         object_from_base: np.ndarray, human: Encoding, *,
                         kinematics: Kinematics | None = None) -> np.ndarray:
    """How the grasp posture ``q_grasp (n,)`` [rad] closes (n,) in {-1, 0, +1}, by the demonstration: the fingers the
    human grasped with close, none resting on top (:func:`.closing.grasp_closing` with the fingertip
    correspondence of ``demo``'s hand to ``model``; ``human`` is ``demo`` encoded, in the object's frame). The
    plan and the baselines close by this one rule, so that their verification compares the postures alone."""
    pairs = point_pairs(demo.model(), model, ("tip",))
    return grasp_closing(model, q_grasp, object_mesh, object_from_base, human=human, pairs=pairs,
                         kinematics=kinematics)


def _naive_init(model: RobotModel, human: Encoding, pairs, base: np.ndarray, profile: TransferProfile) -> np.ndarray:
    """The initial trajectory: the naive transfer (:func:`.baselines.naive_transfer`), the hand blended from
    open into the fingertip mapping's grasp over the end of the motion."""
    carry, grasp = naive_transfer(model, human, pairs, base)
    s = np.linspace(0.0, 1.0, len(carry))
    start = max(0.0, profile.finger_free_after - 0.25)
    blend = _smoothstep((s - start) / max(1.0 - start, 1e-9))[:, None]
    return carry + blend * (grasp - carry[-1])


def _clear_start(model: RobotModel, q0: np.ndarray, scene: list, clearance: float) -> np.ndarray:
    """``q0 (n,)`` moved (damped least squares on the signed distances and their gradients, START_STEPS at most)
    until every link is ``clearance`` [m] off the ``scene`` obstacles (base frame); unchanged if it already is."""
    if not scene:
        return np.asarray(q0, float)
    cm = CollisionModel(model)
    prims = cm.prims_of(moving_links(model, cm.kin))  # the arm's base on the table cannot leave it
    q = np.asarray(q0, float).copy()
    for _ in range(START_STEPS):
        ds = cm.obstacle_distances_batch(q[None], scene, cutoff=clearance, prims=prims)
        short = ds.distance[0] < clearance
        if not short.any():
            break
        g, e = ds.gradient[0][short], clearance + START_OVERSHOOT - ds.distance[0][short]
        q = np.clip(q + g.T @ np.linalg.solve(g @ g.T + START_DAMPING * np.eye(len(e)), e), model.lower, model.upper)
    else:
        log.warning("the start posture stays within %.1f mm of the table or an obstacle", 1e3 * clearance)
    return q


@single_blas_thread
def executed_trajectory(model: RobotModel, q: np.ndarray, mesh: trimesh.Trimesh, object_from_base: np.ndarray,
                        table_z: float, obstacles: list[trimesh.Trimesh] = (),
                        params: ApproachParams = ApproachParams(),  # noqa: B008 - frozen
                        *, world_from_object: np.ndarray | None = None, close_direction: np.ndarray | None = None):
    """The ruckig trajectory that executes the grasp ``q (S, n)`` ends in (:func:`.approach.execute_grasp`:
    reach a pre-grasp around the table and ``obstacles``, approach along the palm normal, close to just short
    of ``mesh``; meshes in the object frame), within the robot's limits times SMOOTH_SPEED, sampled every
    SMOOTH_CYCLE; returns (trajectory, execution). ``world_from_object`` places the table as the
    verification does (:func:`_table_pose`); ``close_direction`` the grasp's closing (its reversed fingers
    pre-shape the other way)."""
    inv = np.linalg.inv(object_from_base)
    scene = planning_scene(obstacles, inv, table_z, world_from_object)
    obj = obstacle_from_mesh(mesh, inv)
    ex = execute_grasp(model, q, obj, base_pose=object_from_base, table_z=table_z, scene=scene, params=params,
                       close_direction=close_direction)
    return smooth_execution(model, ex, [obj, *scene], Limits.from_model(model, scale=SMOOTH_SPEED), SMOOTH_CYCLE,
                            params)


def smooth_trajectory(model: RobotModel, q: np.ndarray):
    """The ruckig time-parametrisation of a planned trajectory ``q (S, n)`` within the robot's limits (times
    SMOOTH_SPEED), sampled every SMOOTH_CYCLE: through every few slices (SMOOTH_KNOTS of them and the last),
    since ruckig through every slice stops at each small reversal of a joint, and the slices are a few mm
    apart."""
    steps = len(q)
    stride = max(1, (steps - 1) // SMOOTH_KNOTS)
    keep = np.unique(np.r_[np.arange(0, steps, stride), steps - 1])
    return smooth(q[keep], Limits.from_model(model, scale=SMOOTH_SPEED), cycle=SMOOTH_CYCLE)


def _schedule(profile: TransferProfile, steps: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, steps)
    return profile.floor + (1.0 - profile.floor) * s**profile.ramp


def uv_weights(profile: TransferProfile, steps: int) -> np.ndarray:
    """(steps,) rho of the (u, v) targets per slice: ``profile.uv`` times the schedule, or (``uv_final_only``, the
    precision style) all of the schedule's weight at the last slice: with the last step's own weight alone (1 /
    sum of the schedule, ~1/11 at T = 40) the style hardly pulled against force closure."""
    w = _schedule(profile, steps)
    return profile.uv * (w.sum() * np.eye(1, steps, steps - 1)[0] if profile.uv_final_only else w)


@dataclass(frozen=True)
class TransferPlan:
    """A planned transfer: ``q (T+1, n)`` [rad] at the demonstration's resampled times ``t (T+1,)`` [s]; the
    naive transfer ``init``; ``object_from_base (4, 4)``; the human's and the plan's encodings (the
    robot's points of ``pairs``); AICO's summary; the smoothed trajectory (``smooth_t``, ``smooth_q``)."""

    robot: str
    profile: str
    object_name: str
    t: np.ndarray
    q: np.ndarray
    init: np.ndarray
    object_from_base: np.ndarray
    pairs: tuple[PointPair, ...]
    human: Encoding
    planned: Encoding
    aico: dict
    smooth_t: np.ndarray | None = None
    smooth_q: np.ndarray | None = None
    info: dict = field(default_factory=dict)
    target: str = ""  # the grasped object's name (a library name, or the demonstration's own object)
    object_mesh: trimesh.Trimesh | None = None  # the grasped object [m], object frame
    world_from_object: np.ndarray | None = None  # where it stands (the demonstration's table)
    close_direction: np.ndarray | None = None  # (n,) in {-1, 0, +1}: how each joint closes the grasp
    #   (:func:`.closing.grasp_closing`); None in plans written before it was stored

    def uv_error(self, which: str = "planned") -> np.ndarray:
        """Angular distance [rad] between the far directions of each robot point and its human partner,
        per slice (S, P): the (u, v) error without the poles' distortion."""
        enc = self.planned if which == "planned" else which
        h = self.human.select([p.human for p in self.pairs]).uvp
        return _angle(enc.uvp, h)

    def base_in_world(self) -> np.ndarray | None:
        """The robot base's pose (4, 4) in the world (where the object stands at ``world_from_object``)."""
        return None if self.world_from_object is None else self.world_from_object @ self.object_from_base

    def summary(self) -> dict:
        err = self.uv_error()
        h = self.human.select([p.human for p in self.pairs])
        return {"robot": self.robot, "profile": self.profile, "object": self.object_name, "target": self.target,
                "pairs": [f"{p.human}->{p.robot}" for p in self.pairs],
                "final_uv_error_rad": err[-1].tolist(), "final_uv_error_median_rad": float(np.median(err[-1])),
                "final_potential_error_V": (self.planned.uvp[-1, :, 2] - h.uvp[-1, :, 2]).tolist(),
                "final_coverage": float(self.planned.coverage[-1]), "human_final_coverage": float(h.coverage[-1]),
                "duration_s": float(self.smooth_t[-1]) if self.smooth_t is not None else None,
                "aico": self.aico}

    def save(self, path) -> None:
        """Write the plan as one ``.npz`` (atomic)."""
        arrays = {"t": self.t, "q": self.q, "init": self.init, "object_from_base": self.object_from_base,
                  "human_uvp": self.human.uvp, "human_points": self.human.points,
                  "human_coverage": self.human.coverage, "human_centre": self.human.grasp_centre,
                  "human_flagged": self.human.flagged, "planned_uvp": self.planned.uvp,
                  "planned_points": self.planned.points, "planned_coverage": self.planned.coverage,
                  "planned_centre": self.planned.grasp_centre, "planned_flagged": self.planned.flagged}
        if self.smooth_t is not None:
            arrays["smooth_t"], arrays["smooth_q"] = self.smooth_t, self.smooth_q
        meta = {"robot": self.robot, "profile": self.profile, "object": self.object_name,
                "pairs": [asdict(p) for p in self.pairs], "human_points": list(self.human.point_names),
                "planned_points": list(self.planned.point_names), "aico": self.aico, "info": self.info}
        meta["target"] = self.target
        if self.object_mesh is not None:
            arrays["object_ply"] = np.frombuffer(self.object_mesh.export(file_type="ply", encoding="binary"),
                                                 dtype=np.uint8)
        if self.world_from_object is not None:
            arrays["world_from_object"] = self.world_from_object
        if self.close_direction is not None:
            arrays["close_direction"] = self.close_direction
        arrays["meta"] = np.frombuffer(json.dumps(meta, default=float).encode(), dtype=np.uint8)
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        atomic_write_bytes(path, buf.getvalue())


def load_plan(path) -> TransferPlan:
    """Read a plan written by :meth:`TransferPlan.save`."""
    try:
        with np.load(path) as z:
            a = {k: z[k] for k in z.files}
        meta = json.loads(a.pop("meta").tobytes().decode())
    except (OSError, ValueError, KeyError) as exc:
        raise InvalidInputError(f"{path} is not a transfer plan (.npz written by electrograsp transfer): "
                                f"{exc}") from exc
    human = Encoding(a["t"], tuple(meta["human_points"]), a["human_uvp"], a["human_points"], a["human_coverage"],
                     a["human_centre"], a["human_flagged"])
    planned = Encoding(a["t"], tuple(meta["planned_points"]), a["planned_uvp"], a["planned_points"],
                       a["planned_coverage"], a["planned_centre"], a["planned_flagged"])
    mesh = None
    if "object_ply" in a:
        mesh = trimesh.load(io.BytesIO(a["object_ply"].tobytes()), file_type="ply", process=False)
    return TransferPlan(meta["robot"], meta["profile"], meta["object"], a["t"], a["q"], a["init"],
                        a["object_from_base"], tuple(PointPair(**p) for p in meta["pairs"]), human, planned,
                        meta["aico"], a.get("smooth_t"), a.get("smooth_q"), meta.get("info", {}),
                        meta.get("target", ""), mesh, a.get("world_from_object"), a.get("close_direction"))


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    def unit(uvp):
        u, v = uvp[..., 0], uvp[..., 1]
        return np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)], axis=-1)

    return np.arccos(np.clip(np.einsum("...i,...i->...", unit(a), unit(b)), -1.0, 1.0))


#: The grasp-posture solve's starts, in order: AICO's last slice, the naive transfer's, the located one (on another
#: object than the demonstrated one, :func:`_located_start`), and (when all end stuck) the best one's arm posture
#: with the hand open.
GRASP_STARTS = ("aico", "naive", "located", "open hand")
#: The located start is solved when the human's own points, in the target object's field, miss their targets'
#: (u, v) by more than this (median) [rad], the tolerance the transfer is held to: on the demonstrated object they
#: have them by definition (the targets are their coordinates), so the naive transfer starts there already; on
#: another object they do not.
LOCATED_APART = 0.1


def _located_start(model: RobotModel, kin: Kinematics, surface: np.ndarray, points: list[str], base: np.ndarray,
                   q0: np.ndarray) -> np.ndarray:
    """The posture (n,) [rad] nearest ``q0`` that puts the robot's ``points`` at ``surface (P, 3)`` [m] (object
    frame: where the field lines of their targets end, ``ChargedObject.from_coordinates``), by the naive transfer's
    damped least squares.

    On another object the naive transfer puts the fingertips where the human's were, which is nowhere near where
    the targets are (a can for a bottle), and the solve from there and from AICO's end (held near the naive one
    by the smoothness prior) can settle with the fingers through the object (the can's perturbed pose 0: (u, v)
    off by 0.51 and 0.35 rad). From the located points the fingers close onto the targets from outside."""
    idx = [model.point_index(n) for n in points]
    return track(model, kin, kin.point_links[idx], kin.point_offsets[idx], np.asarray(surface, float)[None],
                 np.ones(len(idx)), q0, base_pose=base)[0]


def _restart_open(pose: GraspPose, tasks: list[Task], model: RobotModel, kin: Kinematics, steps: int,
                  params: GraspPoseParams) -> GraspPose:
    """``pose`` solved again from its own arm posture with the hand open (home), the better of the two kept.

    A solve that ends above ``params.restart_cost`` is stuck, typically with a finger closed through the
    object: its hinges push the finger out sideways, and the targets pull it back in. Opened, the fingers
    close onto the targets from outside (the KCL Metamorphic's perturbed pose 2: cost 66 -> 4.8)."""
    opened = pose.q.copy()
    hand = hand_joints(model, kin)
    opened[hand] = np.clip(model.home[hand], model.lower[hand], model.upper[hand])
    again = solve_grasp_pose(tasks, [opened], model.lower, model.upper, steps, params)
    log.debug("grasp posture of cost %.3g solved again with the hand open: %.3g", pose.cost, again.cost)
    costs, seconds = pose.start_costs + again.start_costs, pose.seconds + again.seconds
    best = replace(again, start=len(pose.start_costs)) if again.cost < pose.cost else pose
    return replace(best, start_costs=costs, seconds=seconds)


@single_blas_thread
def plan_transfer(demo: Demonstration, robot: str | RobotModel, field_,
                  profile: TransferProfile = TransferProfile(),  # noqa: B008 - frozen
                  *, object_mesh: trimesh.Trimesh | None = None, obstacles: list[trimesh.Trimesh] = (),
                  object_from_base: np.ndarray | None = None, human: Encoding | None = None,
                  smooth_plan: bool = True, target: str | None = None, world_from_object: np.ndarray | None = None,
                  approach: ApproachParams = ApproachParams(),  # noqa: B008 - frozen
                  grasp: GraspPoseParams = GraspPoseParams()) -> TransferPlan:  # noqa: B008 - frozen
    """Plan ``demo`` for ``robot`` in ``field_`` (a baked field of the target object, object frame).

    ``object_mesh`` the target object (for collision; default the field's mesh); ``obstacles`` meshes in the
    object frame (a ``trimesh.primitives.Box`` collides as an exact box, see :func:`scene_obstacle`);
    ``object_from_base`` the robot's base (default :func:`place_base`); ``human`` a ready encoding (to
    transfer one demonstration onto another object: encode once in the demonstrated object's field, plan in
    the new one's: its positions moved into the new object's frame by :meth:`.Encoding.moved` and
    :func:`.encode.standing_frame`); ``world_from_object`` where the grasped object stands (default the
    demonstrated object's pose); ``target`` the grasped object's name for the record.
    ``approach`` how the smoothed trajectory executes the planned grasp (:mod:`.approach`); ``grasp`` the solve
    of the grasp posture that AICO's motion is blended into (:mod:`.grasp_pose`).
    """
    t0 = time.perf_counter()
    model = robots.load(robot) if isinstance(robot, str) else robot
    steps = profile.T + 1
    if human is None:
        human, _ = encode_demonstration(demo, field_, steps)
    elif len(human.t) != steps:
        raise InvalidInputError(f"the given encoding has {len(human.t)} slices, the profile plans {steps}")
    hand = demo.model()  # the demonstrated hand (its points pair with the robot's)
    pairs = point_pairs(hand, model, profile.kinds)
    charged = getattr(field_, "obj", field_)  # a BakedField's ChargedObject, or the ChargedObject itself
    mesh = object_mesh if object_mesh is not None else charged.mesh
    # The grasped object stands on the table: its lowest point is the table top (object frame).
    table = float(np.asarray(mesh.bounds)[0, 2])
    world = demo.world_from_object if world_from_object is None else np.asarray(world_from_object, float)
    if object_from_base is None:
        base = place_base(model, human, table, pairs,
                          scene_at=lambda b: planning_scene(obstacles, np.linalg.inv(b), table, world))
    else:
        base = np.asarray(object_from_base, float)
    init = _naive_init(model, human, pairs, base, profile)
    # The motion starts where the naive transfer puts the robot: out of the table and obstacles first (the robot
    # cannot start inside them, and AICO holds the first slice fixed).
    inv = np.linalg.inv(base)
    scene = planning_scene(obstacles, inv, table, world)  # the table and obstacles, base frame
    start = _clear_start(model, init[0], scene, approach.scene_clearance)
    fade = 1.0 - _smoothstep(np.linspace(0.0, 1.0, steps) / START_FADE)[:, None]
    init = np.clip(init + fade * (start - init[0]), model.lower, model.upper)
    kin = Kinematics(model)
    robot_points = [p.robot for p in pairs]
    goal = human.select([p.human for p in pairs])  # the human partners' encoding: the targets
    w = _schedule(profile, steps)
    tasks = [Task(PotentialMap(model, field_, robot_points, kinematics=kin, base_pose=base), rho=profile.potential * w,
                  target=goal.uvp[:, :, 2], name="potential")]
    uv_rho = uv_weights(profile, steps)
    tasks.append(Task(CoordinateMap(model, field_, robot_points, kinematics=kin, base_pose=base), rho=uv_rho,
                      target=goal.uvp[:, :, :2].reshape(steps, -1), name="uv"))
    if profile.palm_uv > 0:  # which side of the object the palm faces, and how it turns about it
        palm = palm_pair(hand, model)
        if palm is None:
            log.warning("profile %s asks for a palm (u, v) target, but %s or the demonstrated hand has no %s point: "
                        "none set", profile.name, model.name, PALM_ROLE)
        else:
            tasks.append(Task(CoordinateMap(model, field_, [palm.robot], kinematics=kin, base_pose=base),
                              rho=profile.palm_uv * w, target=human.select([palm.human]).uvp[:, 0, :2],
                              name="palm_uv"))
    if profile.coverage > 0 and len(model.proxy):
        parts = None
        if profile.coverage_parts is not None:
            present = set(model.proxy.part)
            parts = {k: v for k, v in profile.coverage_parts.items() if k in present}
        cov = CoverageMap(model, field_, weights=parts, kinematics=kin, base_pose=base)
        tasks.append(Task(cov, rho=profile.coverage * w, target=(profile.coverage_scale * goal.coverage)[:, None],
                          name="coverage"))

    if profile.collision > 0:
        rigid = rigid_links(model)
        obj_obstacle = obstacle_from_mesh(mesh, inv)
        # The hinge turns linear at half its distance: a deep penetration of the initial trajectory (the naive
        # transfer onto another object) costs ~1e3, not ~1e11, and does not drown the other tasks.
        obj = CollisionMap(model, [obj_obstacle], safe_distance=profile.safe_distance,
                           min_distance=0.5 * profile.safe_distance, links=rigid)
        tasks.append(Task(obj, rho=profile.collision, target=np.zeros(obj.dim), name="collision_object"))
        # The fingers keep off the object during the reach and may touch it once the grasp closes.
        fingers = [n for n in model.link_names if n not in rigid]
        if fingers:
            fmap = CollisionMap(model, [obj_obstacle], safe_distance=profile.finger_safe_distance,
                                min_distance=0.5 * profile.finger_safe_distance, links=fingers, collision=obj.cm)
            early = profile.collision * (np.linspace(0.0, 1.0, steps) < profile.finger_free_after)
            tasks.append(Task(fmap, rho=early, target=np.zeros(fmap.dim), name="collision_fingers"))
        # The table the object stands on (as the verification's: TABLE_EXTENTS, centred under the object): scene.
        # Links no joint moves (the arm's base on the table) are left out: a constant cost only blunts the solvers'
        # relative stopping tests (scipy's ftol), and nothing can lower it.
        movable = moving_links(model, kin)
        obs = CollisionMap(model, scene, safe_distance=profile.finger_safe_distance,
                           min_distance=0.5 * profile.finger_safe_distance, collision=obj.cm, links=movable)
        tasks.append(Task(obs, rho=profile.collision, target=np.zeros(obs.dim), name="collision_obstacles"))
    if profile.force_closure > 0:
        fc = ForceClosureMap(model, field_, robot_points, mu=profile.mu, kinematics=kin, base_pose=base)
        tasks.append(Task(fc, rho=profile.force_closure, target=np.array([profile.force_closure_target]),
                          final_only=True, name="force_closure"))
    grasp_tasks = list(tasks)  # the grasp posture's: the same targets and hinges, the limits as bounds
    if profile.collision > 0 and fingers and grasp.scene_clearance > 0:
        room = CollisionMap(model, scene, safe_distance=grasp.scene_clearance, min_distance=0.5 * grasp.scene_clearance,
                            collision=obj.cm, links=movable)
        grasp_tasks.append(Task(room, rho=profile.collision, target=np.zeros(room.dim), final_only=True,
                                name="fingers_room"))
    if profile.collision > 0 and grasp.penetration > 0:  # the palm's surface, the fingers' cores
        # robot.yaml's palm_links: moved by a closing joint but part of the palm (the Shadow's metacarpal).
        palm_extra = set(model.config.get("palm_links") or [])
        segments = [n for n in finger_links(model, kin) if n not in palm_extra]
        palm_links = [n for n in hand_links(model, kin) if n not in set(segments)]
        la, oa = link_samples(obj.cm, palm_links)
        lb, ob = link_samples(obj.cm, segments, surface=False)
        links_, offsets_ = np.concatenate([la, lb]), np.vstack([oa, ob])
        sink = PenetrationMap(AttachedPotentialMap(kin, field_, links_, offsets_, base), grasp.penetration_allowance)
        grasp_tasks.append(Task(sink, rho=grasp.penetration, target=np.zeros(sink.dim), final_only=True,
                                name="penetration"))
    if profile.collision > 0 and fingers and grasp.finger_depth > 0:  # and how deep the finger links are in
        ld, od = link_samples(obj.cm, fingers)
        depth = DepthMap(kin, field_, ld, od, base, grasp.penetration_allowance)
        grasp_tasks.append(Task(depth, rho=grasp.finger_depth, target=np.zeros(depth.dim), final_only=True,
                                name="finger_depth"))
    if profile.squeeze > 0:  # the fingertips that touch (their human partners' do) close into the object
        touching = [p.robot for p in point_pairs(hand, model, ("tip",)) if human_touches(human, p)]
        if touching:
            squeeze = SqueezeMap(model, field_, touching, kinematics=kin, base_pose=base)
            grasp_tasks.append(Task(squeeze, rho=profile.squeeze, target=np.zeros(squeeze.dim), final_only=True,
                                    name="squeeze"))
    tasks.append(Task(JointLimitMap(model), rho=profile.limits, target=np.zeros(model.dof), name="limits"))
    params = AicoParams(T=profile.T, max_iterations=profile.max_iterations)
    res = Aico(params, init[0], W=np.eye(model.dof) * profile.prior, tasks=tasks, init=init).solve()
    q = np.clip(res.q, model.lower, model.upper)
    # AICO's last slice is held back by the smoothness prior: the grasp is solved on its own, from AICO's end and
    # the naive one (and, on another object, the located one), and the motion blended into it (the executed reach
    # is re-planned around it anyway).
    starts, names = [q[-1], init[-1]], list(GRASP_STARTS[:2])
    apart = float(np.median(_angle(field_.coordinates(goal.points[-1]), goal.uvp[-1])))
    if apart > LOCATED_APART:
        surface = charged.from_coordinates(goal.uvp[-1, :, :2])  # the coordinates inverted in this field
        starts.append(_located_start(model, kin, surface, robot_points, base, q[-1]))
        names.append("located")
    pose = solve_grasp_pose(grasp_tasks, starts, model.lower, model.upper, steps, grasp)
    if grasp.restart_cost is not None and pose.cost > grasp.restart_cost:
        pose = _restart_open(pose, grasp_tasks, model, kin, steps, grasp)
        names.append("open hand")
    q = np.clip(blend_into(q, pose.q, grasp.blend_from), model.lower, model.upper)
    planned = encode(field_, model, q, human.t, object_from_base=base, points=robot_points)
    aico = {"cost_start": float(res.cost_history[0]), "cost": float(res.cost), "iterations": int(res.iterations),
            "stop_reason": res.stop_reason, "seconds": float(res.seconds),
            "task_costs_final": {k: float(v[-1]) for k, v in res.task_costs.items()},
            "grasp_pose": {"cost": pose.cost, "start": names[pose.start], "located_apart_rad": apart,
                           "start_costs": list(pose.start_costs), "task_costs": pose.task_costs,
                           "seconds": pose.seconds}}
    closing = demonstrated_closing(demo, model, q[-1], mesh, base, human, kinematics=kin)
    st = sq = None
    if smooth_plan:
        traj, ex = executed_trajectory(model, q, mesh, base, table, obstacles, approach, world_from_object=world,
                                       close_direction=closing)
        st, sq = np.asarray(traj.t), np.asarray(traj.q)
        aico["execution"] = {"finger_clearance_m": ex.finger_clearance, "knots": len(ex.q)}
    info = {"planning_s": time.perf_counter() - t0, "profile": asdict(profile)}
    log.info("transfer %s -> %s (%s): %d sweeps (%s), final uv error median %.3f rad", demo.object_name, model.name,
             profile.name, res.iterations, res.stop_reason,
             float(np.median(_angle(planned.uvp[-1], goal.uvp[-1]))))
    target_name = target or getattr(getattr(field_, "obj", None), "name", None) or demo.object_name
    return TransferPlan(model.name, profile.name, demo.object_name, human.t, q, init, base, pairs, human, planned,
                        aico, st, sq, info, target_name, mesh,
                        None if world is None else np.asarray(world, float), closing)
