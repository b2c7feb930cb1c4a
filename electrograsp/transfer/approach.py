"""How a planned grasp is executed: reach a pre-grasp, approach along the palm normal, close to just short.

A plan (the transfer's, or a baseline's) ends in a grasp posture ``q_T`` whose fingers touch the object.
Driven there directly, the fingers arrive sideways and push a light object over before any grip forms.
A robot grasp is therefore executed in stages, as real grasp pipelines do:

1. **Pre-grasp.** The palm backs off ``retreat`` along its normal (grasp centre minus palm centre at
   ``q_T``), turned upwards where that would run into the table; three points of the palm follow that
   straight line (damped least squares, warm-started from ``q_T``), so the palm does not turn.
2. **Pre-shape.** Each finger opens from ``q_T`` against its closing direction (the grasp's own where it turns
   a finger to extend onto the object, else the kinematic one), by the smallest opening of a searched range
   that has all its links clear the object by ``clearance`` and the table and obstacles by
   ``scene_clearance``, at the grasp and all along the line (an open finger wrapped behind the object
   sweeps through it as the palm comes in); the open hand is ``q_open``. If no opening clears that line,
   or the arm or an open finger would touch the table or an obstacle on it, the line is tilted halfway up,
   then straight up; if none of them clears, the same with shorter lines (``RETREAT_FRACTIONS`` of
   ``retreat``, down to ``min_retreat``: an obstacle behind the hand), and the best of them kept. If even
   the best leaves the open hand in (or within ``backoff_below`` of) the object, a link the opening does not
   move away is in it: the grasp backs off along the line by the shortfall to ``clearance`` (at most
   ``max_backoff``), and the closing makes up the gap.
3. **Reach.** The planned motion, shifted in joint space by a smooth blend so that it ends at the
   pre-grasp with the hand open, instead of at the grasp, then re-planned by AICO around the object and the
   scene; where its path between knots still comes too close, on 4x the knots, then from further back along
   the approach line (a detour). :func:`smooth_execution` splits the segments ruckig's time-synchronised
   path bends into the object.
4. **Approach** along the line, hand open; then **close** the fingers from ``q_open`` to ``contact_gap``
   short of the object: the force-limited closing of the verification (or the real hand's grip command)
   takes it from there.

The result is a sequence of knots with the slice each stage ends at; :func:`execution_knots` samples the
reach so that ruckig (which stops at every knot's small reversals) gets few knots where the motion is free
and every knot where it must be straight.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..kinematics import Kinematics
from ..kinematics.collision import CollisionModel, Obstacle
from ..kinematics.model import RobotModel
from ._ik import track
from ._joints import arm_joints, fingertips, hand_joints, moving_links
from .baselines import closing_direction

__all__ = ["ApproachParams", "Execution", "execute_grasp", "smooth_execution"]

log = logging.getLogger(__name__)

#: IK steps per knot of the approach line.
LINE_SUBSTEPS = 4
#: Pre-grasp distances tried, as fractions of ApproachParams.retreat (down to its min_retreat), longest first.
RETREAT_FRACTIONS = (1.0, 0.75, 0.5, 0.375)
#: Spread of the three palm points that hold the palm's orientation along the line [m].
PALM_SPREAD = 0.05
#: A fallback approach direction is tried only if it differs from those before by more than this [deg].
RETREAT_MIN_TURN = 15.0
#: Postures on the straight path from the pre-shape back to the grasp where the closing's stop is looked for.
CLOSE_PATH_SAMPLES = 25
#: Postures checked against the scene between a pre-shape and the grasp it closes to.
CLOSING_CHECKS = 4
#: Distances of the pre-shape search are exact up to this [m] (beyond: the bounding spheres' gap, a lower
#: bound): well past every clearance asked.
PRESHAPE_CUTOFF = 0.05
#: Pre-shape candidates checked along the approach line per batch (smallest openings first).
LINE_CHUNK = 16
#: Fraction of a detour reach's knots spent coming in along the approach line's extension.
DETOUR_TAIL = 0.3
#: Postures checked between two knots of the reach (straight in joint space).
REACH_CHECK_SUBSTEPS = 4
#: A reach whose path comes too close between its knots is solved again on this many times the knots ...
REACH_REFINE = 4
#: ... at most this many times.
REACH_REFINEMENTS = 1
#: The smoothed reach is checked every this many samples against the object and the scene ...
SMOOTH_CHECK_STRIDE = 25
#: ... and a segment split (a knot halfway) where it comes this much closer [m] than its straight line may ...
SMOOTH_TOL = 0.002
#: ... at most this many times.
SMOOTH_REFINEMENTS = 3
#: A grasp whose pre-shape cannot clear the object backs off along the approach line at most this many times (each
#: step searches the pre-shape again, the costly part of the execution for a five-finger hand),
#: each step aiming this far past the clearance [m] ...
BACKOFF_STEPS = 2
BACKOFF_MARGIN = 0.001
#: ... at the clearance gained per metre of the step before, at least this (a link met at a slant gains less
#: than the palm moves).
BACKOFF_MIN_RATE = 0.2
#: When no pre-shape clears everything, this many (the farthest from the object at the grasp) are compared
#: along the line.
FALLBACK_CANDIDATES = 32


@dataclass(frozen=True)
class ApproachParams:
    """Numbers of the staged execution (see the module docstring)."""

    clearance: float = 0.012  # [m] every finger link at least this far from the object in the pre-shape
    contact_gap: float = 0.010  # [m] the executed closing stops this far short of the object
    retreat: float = 0.08  # [m] the pre-grasp's palm backs off this far along its normal
    min_retreat: float = 0.03  # [m] ... or, where no approach line that long clears the table and obstacles (one
    #   behind the hand), as little as this (RETREAT_FRACTIONS of ``retreat``)
    open_span: float = 1.2  # [rad] largest opening of a closing joint searched (within its limits)
    open_samples: int = 13  # openings searched per joint group, evenly in [0, open_span] (0.1 rad apart)
    scene_clearance: float = 0.008  # [m] the pre-shaped fingers stay this far off the table and obstacles
    table_margin: float = 0.03  # [m] the pre-grasp's grasp centre stays this far above the table top
    shift_by: float = 0.5  # the reach is the plan shifted by the retreat in full from this fraction on
    preshape_by: float = 0.4  # the hand reaches its pre-shape by this fraction of the reach, then holds it
    reach_knots: int = 16  # knots of the reach (the planned motion, shifted, then re-planned)
    reach_safe_distance: float = 0.02  # [m] hinge distance of every link to the object and obstacles in the reach
    reach_collision: float = 1e-2  # rho of the reach's collision hinge (as the transfer's)
    reach_min_clearance: float = 0.008  # [m] every link at least this far off the object and obstacles in the reach
    detour: float = 0.12  # [m] a reach that cannot keep that clearance is tried again from this much further back
    #   along the approach line (the planned motion's way in cut through the object)
    reach_goal: float = 1e4  # rho of the pre-grasp posture at the reach's end [1/rad^2]
    reach_prior: float = 1e3  # W = reach_prior x I: smoothness of the reach
    reach_iterations: int = 15  # AICO sweeps of the reach at most
    max_backoff: float = 0.03  # [m] farthest the grasp backs off along the approach line when no pre-shape clears
    #   the object at the planned grasp (0: never; then the approach pushes the object)
    backoff_below: float = 0.003  # [m] ... which it does only when the pre-shape's clearance is below this (the
    #   simulated object is a convex decomposition of the mesh: an open hand this close may touch it): one that
    #   passes farther keeps the planned grasp (backing off SDH grasps of the sphere, bottle and can that passed
    #   3-7 mm off turned holds into slips; the Shadow's thumb, 0-3 mm off in the planner, hit the simulated bottle)
    approach_knots: int = 6  # knots of the straight approach
    close_knots: int = 3  # knots of the closing

    def __post_init__(self) -> None:
        for name in ("clearance", "retreat", "min_retreat", "open_span", "table_margin", "scene_clearance", "detour"):
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"ApproachParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.min_retreat > self.retreat:
            raise InvalidInputError(f"ApproachParams needs min_retreat <= retreat (the shortest approach line is "
                                    f"at most the full one), got {self.min_retreat!r} and {self.retreat!r}")
        if not 0 <= self.contact_gap < self.clearance:
            raise InvalidInputError("ApproachParams needs 0 <= contact_gap < clearance, got "
                                    f"{self.contact_gap!r} and {self.clearance!r}")
        if self.max_backoff < 0:
            raise InvalidInputError(f"ApproachParams.max_backoff must be >= 0, got {self.max_backoff!r}")
        for name in ("open_samples", "reach_knots", "approach_knots", "close_knots"):
            if getattr(self, name) < 2:
                raise InvalidInputError(f"ApproachParams.{name} must be >= 2, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class Execution:
    """Knots ``q (K, n)`` [rad] of the executed grasp and the stages: ``pre_grasp`` the knot index where the
    reach ends, ``contact`` where the approach ends (the hand open at the grasp); the last knot is the
    closed-to-``contact_gap`` posture. ``q_open`` the pre-shape (n,), ``q_grasp`` the planned grasp (n,),
    ``retreat_direction (3,)`` the approach line's direction (unit, object frame),
    ``finger_clearance`` the smallest finger-object distance of the pre-shape along the line [m]."""

    q: np.ndarray
    pre_grasp: int
    contact: int
    q_open: np.ndarray
    q_grasp: np.ndarray
    retreat_direction: np.ndarray
    finger_clearance: float


def _smoothstep(x: np.ndarray) -> np.ndarray:
    """The quintic 0 -> 1 over x in [0, 1] with zero slope and curvature at both ends (clamped outside)."""
    u = np.clip(x, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2)


def _fingers(model: RobotModel, kin: Kinematics, closing: np.ndarray) -> list[tuple[np.ndarray, list[str]]]:
    """(closing joint indices, link names) per finger: a tip's chain of closing joints and the links they move."""
    tips = fingertips(model)
    seen: set[int] = set()
    out = []
    act = [model.joint_names.index(n) for n in model.actuated]
    for tip in tips:
        link = kin.point_links[model.point_index(tip.name)]
        chain = [j for j in np.flatnonzero(closing) if kin.ancestors[link, act[j]] and j not in seen]
        if not chain:
            continue
        seen.update(chain)
        moved = kin.ancestors[:, [act[j] for j in chain]].any(axis=1)
        out.append((np.array(chain), [model.link_names[i] for i in np.flatnonzero(moved)]))
    return out


@dataclass(frozen=True)
class _FingerOpenings:
    """One finger's pre-shape candidates: its closing ``joints``, the collision primitives ``prims`` of the links
    they move, the candidate postures ``qs (G, n)``, their opening ``size (G,)`` [rad], and their finger-object
    and finger-scene distances at the grasp ``d0``, ``free0 (G,)`` [m], and the grasp's own finger-scene
    distance ``grasp_free``."""

    joints: np.ndarray
    prims: np.ndarray
    qs: np.ndarray
    size: np.ndarray
    d0: np.ndarray
    free0: np.ndarray
    grasp_free: float


def _openings(model, cm: CollisionModel, q_grasp, closing, fingers, obj: Obstacle, scene: list[Obstacle],
              p: ApproachParams) -> list[_FingerOpenings]:
    """Per finger, the openings searched (a grid: its first closing joint by one amount, the rest of its chain by
    another, since a finger beside the table may clear the object by opening its distal joints but not its
    proximal one), measured at the grasp (whatever the approach line)."""
    alphas = np.linspace(0.0, p.open_span, p.open_samples)
    out = []
    for joints, links in fingers:
        prims = cm.prims_of(links)
        first, rest = joints[:1], joints[1:]
        grid = [(a, b) for a in alphas for b in (alphas if len(rest) else alphas[:1])]
        qs = np.repeat(q_grasp[None, :], len(grid), axis=0)
        for k, (a, b) in enumerate(grid):
            qs[k, first] -= a * closing[first]
            qs[k, rest] -= b * closing[rest]
        qs = np.clip(qs, model.lower, model.upper)
        d0, free0 = _distances(cm, qs, obj, scene, prims)
        out.append(_FingerOpenings(joints, prims, qs, np.array([a + b for a, b in grid]), d0, free0, float(free0[0])))
    return out


def _closing_room(cm: CollisionModel, q_grasp: np.ndarray, cands: np.ndarray, obj: Obstacle, scene: list[Obstacle],
                  prims) -> np.ndarray:
    """(G,) the least scene distance [m] of the links ``prims`` while closing straight (in joint space) from each
    of the pre-shapes ``cands (G, n)`` to ``q_grasp``, over CLOSING_CHECKS postures on the way (the ends are
    measured already)."""
    t = np.linspace(0.0, 1.0, CLOSING_CHECKS + 2)[1:-1]
    way = q_grasp[None, None, :] + t[None, :, None] * (cands - q_grasp[None, :])[:, None, :]
    _, free = _distances(cm, way.reshape(-1, len(q_grasp)), obj, scene, prims, scene_only=True)
    return free.reshape(len(cands), len(t)).min(axis=1)


def _open_hand(model, cm: CollisionModel, q_grasp, openings: list[_FingerOpenings], obj: Obstacle,
               scene: list[Obstacle], p: ApproachParams, line_arm: np.ndarray | None = None):
    """(q_open, q_contact, clearance): per finger the least of its ``openings`` clearing the object by
    ``p.clearance`` with its links ``p.scene_clearance`` off the table and obstacles, at the grasp and at every
    posture of the approach line ``line_arm (L, n)`` (its arm joints; the open fingers travel the whole line,
    and a finger wrapped behind the object that clears it at the grasp can sweep through it on the way in);
    if none does both, the one farthest from the object among those clear of the scene, else the one farthest
    from the scene. ``q_contact``: the largest opening along the same path clearing the object only by
    ``p.contact_gap`` (at most the planned grasp), at the grasp. ``clearance`` is the smallest finger-object
    distance of the pre-shape over the line [m]."""
    q_open, q_contact = q_grasp.copy(), q_grasp.copy()
    arm = arm_joints(model, cm.kin)
    line_arm = q_grasp[None, :] if line_arm is None else np.asarray(line_arm, float)
    worst = np.inf
    for f in openings:
        room = min(p.scene_clearance, f.grasp_free)  # the closing ends at the grasp: no roomier than it
        def clearances(cands: np.ndarray, f=f):
            """(object, scene) distances of the candidates' finger links, the least over the line."""
            along = np.repeat(cands[None], len(line_arm), axis=0)
            along[:, :, arm] = line_arm[:, None, arm]
            d, free = _distances(cm, along.reshape(-1, model.dof), obj, scene, f.prims)
            return d.reshape(len(line_arm), -1).min(axis=0), free.reshape(len(line_arm), -1).min(axis=0)

        # the smallest openings that pass at the grasp, checked along the line in batches
        passing = np.flatnonzero((f.d0 >= p.clearance) & (f.free0 >= room))
        passing = passing[np.argsort(f.size[passing], kind="stable")]
        k_open, d_open = -1, -np.inf
        for chunk in np.array_split(passing, max(1, int(np.ceil(len(passing) / LINE_CHUNK)))):
            if not len(chunk):
                continue
            d, free = clearances(f.qs[chunk])
            free = np.minimum(free, _closing_room(cm, q_grasp, f.qs[chunk], obj, scene, f.prims))
            ok = np.flatnonzero((d >= p.clearance) & (free >= room))
            if len(ok):
                k_open, d_open = int(chunk[ok[0]]), float(d[ok[0]])
                break
        if k_open < 0:  # nothing clears everything: the farthest from the object of those clear of the scene
            cands = np.lexsort((-f.d0, f.free0 < room))[:FALLBACK_CANDIDATES]  # scene-free, farthest
            d, free = clearances(f.qs[cands])
            free = np.minimum(free, _closing_room(cm, q_grasp, f.qs[cands], obj, scene, f.prims))  # line, closing
            if (free >= room).any():
                j = int(np.argmax(np.where(free >= room, d, -np.inf)))
            else:
                j = int(np.argmax(free))
            k_open, d_open = int(cands[j]), float(d[j])
        # closing back along the straight path from the pre-shape to the grasp, to contact_gap short
        path = q_grasp[None, :] + np.linspace(1.0, 0.0, CLOSE_PATH_SAMPLES)[:, None] * (f.qs[k_open] - q_grasp)[None, :]
        path = np.clip(path, model.lower, model.upper)  # rounding must not step past a limit the ends sit on
        dp = cm.obstacle_min_distance_batch(path, [obj], prims=f.prims)
        far = np.flatnonzero(dp >= p.contact_gap)
        k_touch = int(far[-1]) if len(far) and far[0] == 0 else 0
        q_open[f.joints] = f.qs[k_open, f.joints]
        q_contact[f.joints] = path[k_touch, f.joints]
        worst = min(worst, d_open)
    return q_open, q_contact, worst


def _distances(cm: CollisionModel, qs: np.ndarray, obj: Obstacle, scene: list[Obstacle], prims, *,
               scene_only: bool = False):
    """(object, scene) distances [m] of the links ``prims`` at the postures ``qs (G, n)``: exact up to
    PRESHAPE_CUTOFF, lower bounds beyond (enough to tell a clearance); ``scene_only``: the object's is None."""
    d = None if scene_only else cm.obstacle_min_distance_batch(qs, [obj], prims=prims, cutoff=PRESHAPE_CUTOFF)
    free = (cm.obstacle_min_distance_batch(qs, list(scene), prims=prims, cutoff=PRESHAPE_CUTOFF) if scene
            else np.full(len(qs), np.inf))
    return d, free


def _retreat_directions(normal: np.ndarray, centre_z: float, table_z: float, p: ApproachParams) -> list[np.ndarray]:
    """Unit directions (object frame) the palm may back off along from the grasp, in order of preference: the
    palm's normal reversed (turned up where the grasp centre would sink below ``p.table_margin`` over the
    table), then halfway to straight up, then straight up (each only if it differs by RETREAT_MIN_TURN)."""
    up = np.array([0.0, 0.0, 1.0])
    back = -np.asarray(normal, float)
    if centre_z + p.retreat * back[2] < table_z + p.table_margin:  # would run into the table: go up
        back[2] = max(back[2], 0.0) + 1.0
        back /= np.linalg.norm(back)
    out = [back]
    for d in (back + up, up):
        if np.linalg.norm(d) < 1e-9:
            continue
        d = d / np.linalg.norm(d)
        if all(np.degrees(np.arccos(np.clip(d @ o, -1.0, 1.0))) > RETREAT_MIN_TURN for o in out):
            out.append(d)
    return out


def _refine(reach: np.ndarray, k: int) -> np.ndarray:
    """The reach with k - 1 knots evenly (straight, joint space) between each two: k times the segments."""
    t = np.linspace(0.0, 1.0, k + 1)[:-1]
    out = (reach[:-1, None, :] + t[None, :, None] * np.diff(reach, axis=0)[:, None, :]).reshape(-1, reach.shape[1])
    return np.vstack([out, reach[-1:]])


def _reach_clearance(cm: CollisionModel, reach: np.ndarray, obstacles: list[Obstacle], prims=None) -> np.ndarray:
    """(O,) the least distance [m] of the links ``prims`` to each of ``obstacles`` along the reach's knots and
    REACH_CHECK_SUBSTEPS postures (straight, joint space) between each two: the smoothed trajectory runs within
    each segment's box, close to that line, and a knot-only check misses a finger swept through the object
    between two."""
    return _per_obstacle(cm, _refine(reach, REACH_CHECK_SUBSTEPS), obstacles, prims).min(axis=0)


def _detour(start: np.ndarray, far: np.ndarray, q_pre: np.ndarray, knots: int, hand: np.ndarray,
            q_open: np.ndarray, p: ApproachParams) -> np.ndarray:
    """A reach's initialisation (knots, n) that keeps away from the object: from ``start`` to ``far`` (the pre-grasp
    backed off a further ``p.detour`` along the approach line, hand open) on a smooth joint-space blend, the
    hand pre-shaping by ``p.preshape_by`` of it, then straight in to the pre-grasp ``q_pre`` along the line's
    extension (DETOUR_TAIL of the knots)."""
    tail = max(2, int(round(DETOUR_TAIL * knots)))
    s = np.linspace(0.0, 1.0, knots - tail + 1)[:, None]
    out = start + _smoothstep(s) * (far - start)
    out[:, hand] = start[hand] + _smoothstep(s / p.preshape_by) * (q_open[hand] - start[hand])
    line = far + np.linspace(0.0, 1.0, tail + 1)[1:, None] * (q_pre - far)
    return np.vstack([out, line])


def _replan_reach(model: RobotModel, cm: CollisionModel, reach: np.ndarray, obstacles: list[Obstacle],
                  p: ApproachParams) -> np.ndarray:
    """AICO from ``reach[0]`` (fixed) to the pre-grasp ``reach[-1]`` (a final posture target) through the
    shifted plan ``reach`` (the initialisation), every link kept off the object and obstacles; the last knot
    is the pre-grasp itself. The collision task sees the knots only: where the path between them still comes
    closer to an obstacle than ``p.reach_min_clearance`` (or than the two fixed ends, if those are closer),
    the initialisation is refined (REACH_REFINE x the knots, the smoothness prior as many times stiffer so that
    the path's own cost stays) and solved again, up to REACH_REFINEMENTS times (a heavier collision weight on
    coarse knots only pushes the fingers across the object faster); the clearest is kept. Returns the knots
    (K, n), K >= len(reach), and how far [m] they fall short of the clearance asked (>= 0: not at all)."""
    from ..planning import Aico, AicoParams, Task
    from ..planning.maps import CollisionMap, JointLimitMap
    from ..planning.task import PostureMap

    n = model.dof
    moving = moving_links(model, cm.kin)  # the arm's base stands on the table: no plan moves it off
    prims = cm.prims_of(moving)
    col = CollisionMap(model, obstacles, safe_distance=p.reach_safe_distance,
                       min_distance=0.5 * p.reach_safe_distance, collision=cm, links=moving)
    need = np.minimum(p.reach_min_clearance, _per_obstacle(cm, reach[[0, -1]], obstacles, prims).min(axis=0))
    tasks = [Task(PostureMap(n), rho=p.reach_goal, target=reach[-1], final_only=True, name="pre_grasp"),
             Task(col, rho=p.reach_collision, target=np.zeros(col.dim), name="collision"),
             Task(JointLimitMap(model), rho=1e4, target=np.zeros(n), name="limits")]
    best = None
    for level in range(REACH_REFINEMENTS + 1):
        k = REACH_REFINE**level
        init = _refine(reach, k)
        res = Aico(AicoParams(T=len(init) - 1, max_iterations=p.reach_iterations), reach[0],
                   W=np.eye(n) * p.reach_prior * k, tasks=tasks, init=init).solve()
        out = np.clip(res.q, model.lower, model.upper)
        out[-1] = reach[-1]
        short = float((_reach_clearance(cm, out, obstacles, prims) - need).min())  # >= 0: clear of everything
        if best is None or short > best[0]:
            best = (short, out)
        if short >= 0:
            break
    return best[1], best[0]


def execute_grasp(model: RobotModel, q_plan: np.ndarray, obj: Obstacle, *, base_pose: np.ndarray,
                  table_z: float, scene: list[Obstacle] = (),
                  params: ApproachParams = ApproachParams(),  # noqa: B008 - frozen
                  close_direction: np.ndarray | None = None) -> Execution:
    """The staged execution of ``q_plan (S, n)`` (its last slice the grasp) for the object ``obj`` (an fcl
    obstacle in the robot's BASE frame), around ``scene`` (the table and obstacles, base frame);
    ``base_pose (4, 4)`` the base in the object frame, ``table_z`` the table top there [m].
    ``close_direction (n,)``: the grasp's closing (:func:`.closing.grasp_closing`); a joint it closes against the
    kinematic closing (a thumb that extends onto the object) pre-shapes the other way too, away from the object.
    None: the kinematic closing."""
    q_plan = np.asarray(q_plan, dtype=float)
    if q_plan.ndim != 2 or q_plan.shape[1] != model.dof or len(q_plan) < 2:
        raise InvalidInputError(f"execute_grasp needs q_plan of shape (S >= 2, {model.dof}), got {q_plan.shape}")
    kin = Kinematics(model)
    cm = CollisionModel(model, kin)
    closing = closing_direction(model)
    if close_direction is not None:
        close_direction = model.joint_signs(close_direction, "close_direction")
        reversed_ = close_direction * closing < 0
        closing[reversed_] = close_direction[reversed_]
    q_grasp = np.clip(q_plan[-1], model.lower, model.upper)
    fingers = _fingers(model, kin, closing)
    # The approach line: the palm's normal at the grasp, the base-frame points mapped to the object frame.
    gc = model.config["grasp_center"]
    gl = model.link_index(gc["link"])
    palm = model.point_index("palm_center")
    rot, trans = base_pose[:3, :3], base_pose[:3, 3]
    pts = kin.attached(q_grasp, [gl, kin.point_links[palm]], [gc["offset"], kin.point_offsets[palm]],
                       jacobian=False)[0][0] @ rot.T + trans
    normal = pts[0] - pts[1]
    normal /= max(np.linalg.norm(normal), 1e-12)
    # Three palm points (grasp centre and two off it) keep the palm's orientation along the line.
    links = np.array([gl, gl, gl])
    offs = np.asarray(gc["offset"], float) + PALM_SPREAD * np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ref = kin.attached(q_grasp, links, offs, jacobian=False)[0][0] @ rot.T + trans
    # Tracked in LINE_SUBSTEPS times finer steps than the knots: each warm-started step then converges.
    steps = np.linspace(0.0, 1.0, (params.approach_knots - 1) * LINE_SUBSTEPS + 1)
    hand = hand_joints(model, kin)
    fixed = np.full((len(steps), model.dof), np.nan)
    fixed[:, hand] = q_grasp[hand]  # the line moves the arm only: the palm's points do not depend on the fingers
    every = cm.prims_of(moving_links(model, kin))  # the arm's base stands on the table: it cannot leave it

    def approach_line(q_grasp: np.ndarray, ref: np.ndarray, directions: list[np.ndarray], retreats):
        """(score, back, line, q_open, q_contact, clear, retreat) of the best of ``directions`` and ``retreats``
        [m] for the grasp ``q_grasp`` (its palm points at ``ref``): the first that clears everything (every
        direction at the longest retreat first), else the least short of it."""
        openings = _openings(model, cm, q_grasp, closing, fingers, obj, list(scene), params)
        best = None
        for retreat in retreats:
            blocked = True  # every direction runs into the scene at this retreat (a shorter line may not)
            for back in directions:
                targets = ref[None] + (steps[:, None, None] * retreat) * back[None, None, :]
                line = track(model, kin, links, offs, targets, np.ones(3), q_grasp, base_pose=base_pose,
                             fixed=fixed)[::LINE_SUBSTEPS][::-1]
                q_open, q_contact, clear = _open_hand(model, cm, q_grasp, openings, obj, list(scene), params,
                                                      line_arm=line[::-1])
                line[:, hand] = q_open[hand]
                # the whole hand and arm against the scene (an open finger swept into an obstacle along the line
                # hits it as surely as the wrist does), asked for no more room than the open hand has at the grasp
                if scene:  # per obstacle: the table a finger grazes at the grasp does not excuse the wall behind
                    along = _per_obstacle(cm, line, list(scene), every)  # (L, O)
                    short_of_room = float((along.min(axis=0) - np.minimum(params.scene_clearance, along[-1])).min())
                else:
                    short_of_room = np.inf
                # how far the worse of the two falls short (>= 0: the line is clear for the open hand and the arm)
                score = min(clear - params.clearance, short_of_room)
                if best is None or score > best[0]:
                    best = (score, back, line, q_open, q_contact, clear, retreat)
                if score >= 0:
                    return best
                blocked = blocked and short_of_room < 0
            if not blocked:  # short of the object's clearance, not the scene's: a shorter line would not help
                break
        return best

    # Shorter pre-grasps only where no direction clears at the full retreat (an obstacle behind the hand).
    retreats = [params.retreat * f for f in RETREAT_FRACTIONS if params.retreat * f >= params.min_retreat - 1e-12]
    _, back, line, q_open, q_contact, clear, retreat = approach_line(
        q_grasp, ref, _retreat_directions(normal, pts[0][2], table_z, params), retreats)
    # No pre-shape keeps the open hand out of the object (a link the fingers' opening does not move away sits in
    # it): the grasp backs off along the approach line by the shortfall to the clearance, and the closing, which
    # goes on until the grip's force limit stops it, makes up the difference.
    backed, rate = 0.0, 1.0  # rate: clearance gained per metre backed off (a secant, from the last step)
    for _ in range(BACKOFF_STEPS if clear < params.backoff_below else 0):
        need = min((params.clearance + BACKOFF_MARGIN - clear) / rate, params.max_backoff - backed)
        if clear >= params.clearance or need <= 0:
            break
        shifted = ref + need * back  # ``ref``: where the palm's points are now (after any earlier step)
        q_back = track(model, kin, links, offs, shifted[None], np.ones(3), q_grasp, base_pose=base_pose,
                       fixed=fixed[:1])[0]
        cand = approach_line(q_back, shifted, [back], [retreat])
        if cand[5] <= clear:
            break
        rate = max((cand[5] - clear) / need, BACKOFF_MIN_RATE)
        backed += need
        ref = shifted
        _, back, line, q_open, q_contact, clear, retreat = cand
        log.debug("grasp backed off %.1f mm along the approach: pre-shape clearance %.1f mm", 1e3 * backed,
                  1e3 * clear)
    q_pre = line[0]
    # The reach: the plan shifted (smoothly, from nothing at the start) to end at the pre-grasp (``ref`` the palm's
    # points at the executed grasp from here on).
    idx = np.unique(np.linspace(0, len(q_plan) - 1, params.reach_knots).round().astype(int))
    s = idx / (len(q_plan) - 1)
    blend = _smoothstep(s / params.shift_by)[:, None]
    reach = np.clip(q_plan[idx] + blend * (q_pre - q_plan[-1]), model.lower, model.upper)
    # The hand pre-shapes early and holds it: fingers moving past the object knock light objects over.
    shape = _smoothstep(s / params.preshape_by)[:, None]
    reach[:, hand] = q_plan[0, hand] + shape * (q_open[hand] - q_plan[0, hand])
    reach, short = _replan_reach(model, cm, reach, [obj, *scene], params)
    if short < 0:  # the planned motion's way in cuts through the object: come in from further out along the line
        far = track(model, kin, links, offs, ref[None] + (retreat + params.detour) * back[None, None, :],
                    np.ones(3), q_pre, base_pose=base_pose, fixed=fixed[:1])[0]
        far[hand] = q_open[hand]
        detour, short_d = _replan_reach(model, cm, _detour(reach[0], far, q_pre, len(idx), hand, q_open, params),
                                        [obj, *scene], params)
        log.debug("reach short of its clearance by %.1f mm; the detour by %.1f mm", -1e3 * short, -1e3 * short_d)
        if short_d > short:
            reach = detour
    closing_knots = q_open + np.linspace(0.0, 1.0, params.close_knots)[1:, None] * (q_contact - q_open)
    q = np.clip(np.vstack([reach[:-1], line, closing_knots]), model.lower, model.upper)
    return Execution(q, len(reach) - 1, len(reach) - 1 + len(line) - 1, q_open, q_grasp, -back, clear)


def _per_obstacle(cm: CollisionModel, qs: np.ndarray, obstacles: list[Obstacle], prims=None) -> np.ndarray:
    """(len(qs), O) the least distance [m] of the links ``prims`` (default all) to each obstacle at each posture."""
    return np.stack([cm.obstacle_min_distance_batch(qs, [o], cutoff=PRESHAPE_CUTOFF, prims=prims) for o in obstacles],
                    axis=1)


def smooth_execution(model: RobotModel, ex: Execution, obstacles: list[Obstacle], limits, cycle: float,
                     params: ApproachParams = ApproachParams()):  # noqa: B008 - frozen
    """The ruckig trajectory through the execution's knots (``limits``, sampled every ``cycle`` [s]), and the
    execution with the knots it took. Ruckig synchronises the joints in time, not in phase: between two knots
    the path bends within their box instead of following the straight line the reach was checked on, and a
    finger that cleared the object on the line can cut into it. Each reach segment whose smoothed samples (every
    SMOOTH_CHECK_STRIDE) come more than SMOOTH_TOL closer to an obstacle (``obstacles``, base frame: the object
    and the scene) than ``params.reach_min_clearance`` or its straight line does, gets a knot halfway, and the
    whole is smoothed again, up to SMOOTH_REFINEMENTS times."""
    from ..planning import smooth

    cm = CollisionModel(model)
    prims = cm.prims_of(moving_links(model, cm.kin))
    q, pre, contact = np.asarray(ex.q, float), ex.pre_grasp, ex.contact
    t = np.linspace(0.0, 1.0, REACH_CHECK_SUBSTEPS + 1)
    for attempt in range(SMOOTH_REFINEMENTS + 1):
        traj = smooth(q, limits, cycle=cycle)
        if not obstacles or pre < 1:
            break
        at = np.round(np.asarray(traj.knot_times) / cycle).astype(int)
        idx = np.arange(0, at[pre] + 1, SMOOTH_CHECK_STRIDE)
        seg = np.clip(np.searchsorted(at, idx, side="right") - 1, 0, pre - 1)
        got = _per_obstacle(cm, np.asarray(traj.q)[idx], obstacles, prims)
        line = (q[:pre, None, :] + t[None, :, None] * (q[1:pre + 1] - q[:pre])[:, None, :]).reshape(-1, q.shape[1])
        straight = _per_obstacle(cm, line, obstacles, prims).reshape(pre, len(t), -1).min(axis=1)
        need = np.minimum(params.reach_min_clearance, straight) - SMOOTH_TOL  # (pre, O)
        short = got < need[seg]
        bad = np.unique(seg[short.any(axis=1)])
        if not len(bad):
            break
        if attempt == SMOOTH_REFINEMENTS:
            log.warning("the smoothed reach still comes %.1f mm closer to an obstacle than its straight line may",
                        1e3 * float((need[seg] - got).max()))
            break
        q = np.insert(q, bad + 1, 0.5 * (q[bad] + q[bad + 1]), axis=0)
        pre, contact = pre + len(bad), contact + len(bad)
    return traj, dataclasses.replace(ex, q=q, pre_grasp=pre, contact=contact)
