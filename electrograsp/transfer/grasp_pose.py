"""The grasp posture on its own: the last slice's tasks as a bounded least squares over q, from several starts.

AICO plans the whole motion, and its last slice is tied to the one before by the smoothness prior: from
a naive start that penetrates the object, the collision terms push the hand out and the prior keeps it
from travelling back round to where the targets are, so the grasp ends in a poor local minimum (the hand
short of the object, the fingertips' (u, v) off by ~0.5 rad). The grasp itself is a small problem: the
robot's n joints against the final slice's targets (potential and (u, v) of the fingertips, coverage,
force closure) and hinges (collision; every link kept from sinking into the object, :class:`PenetrationMap`,
and the fingers off the table). It is solved here with a trust-region reflective least squares inside the joint
limits (``scipy.optimize.least_squares``: bounds, analytic Jacobians from the task maps) from each start,
and the best kept. The trajectory is then blended into that grasp (:func:`blend_into`) and the reach to
it re-planned at execution (:mod:`.approach`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .._blas import single_blas_thread
from ..errors import InvalidInputError
from ..planning import Task
from ..planning.maps import PotentialMap
from ..planning.task import TaskMap

__all__ = ["AttachedPotentialMap", "DepthMap", "GraspPose", "GraspPoseParams", "PenetrationMap", "blend_into",
           "link_samples", "solve_grasp_pose"]

#: Samples along a collision primitive's long axis, as fractions of its half length (and its centre).
AXIS_SAMPLES = (-0.8, 0.0, 0.8)
#: Surface samples of a link's collision primitives are about this far apart at most [m].
SAMPLE_SPACING = 0.015
#: Surface samples per ring of a cylinder or capsule, at least.
RING_POINTS = 4

#: The conductor's potential [V]: the object's surface; inside, the baked interior potential exceeds it.
SURFACE_POTENTIAL = 1.0
#: Length scale of the interior potential, (1 + depth / l)^3 [m], where the field does not say
#: (``ChargedObject.interior_length``, 1 m as in the paper).
INTERIOR_LENGTH = 1.0

#: A closest point's barycentric coordinate at most this is zero: the point is on an edge (one) or at a vertex
#: (two) of its triangle (DepthMap picks the pseudo-normal that tells the side).
FACE_INTERIOR = 1e-6

#: The joint bounds of the least squares sit this far inside the model's limits [rad] (scipy needs the start
#: strictly inside).
BOUND_MARGIN = 1e-6


@dataclass(frozen=True)
class GraspPoseParams:
    """Numbers of the grasp-posture solve."""

    max_evaluations: int = 80  # residual evaluations per start (scipy's max_nfev)
    polish_evaluations: int = 12  # with a costly task (a map flagged ``costly``: force closure, ~0.15 s per
    #   Jacobian): the solve runs without it first, then this many evaluations with every task
    tolerance: float = 1e-6  # ftol = xtol of the least squares
    scene_clearance: float = 0.03  # [m] hinge distance of the finger links to the table and obstacles at the grasp
    #   (room to open them for the approach: a finger wedged against the table cannot, and knocks the object)
    penetration: float = 1e6  # rho of the links' surface points' penetration [1/V^2] (PenetrationMap: ~3 V per m
    #   of depth; link_samples)
    penetration_allowance: float = 0.004  # [m] depth a link's surface point may sink in at no cost (soft contact:
    #   around a fingertip on the surface its pad's samples are a few mm inside; a link deeper is a collision)
    finger_depth: float = 1e4  # rho of the finger links' surface points' depth beyond penetration_allowance
    #   [1/m^2] (DepthMap: exact, where the interior potential is blurred over a grid cell)
    restart_cost: float | None = 20.0  # a best posture costing more than this (well-met targets cost ~1-10 on the
    #   bundled experiments) is solved again from its arm posture with the hand open; None: never
    blend_from: float = 0.5  # the trajectory blends into the solved grasp from this fraction of the motion on
    posture: float = 0.1  # rho of the joints' distance from the start [1/rad^2]: small against the tasks, it
    #   holds the arm's self-motion (7 joints for a 6-D hand pose, plus the hand's spare ones), which the tasks
    #   leave free; without it the solve drifts to another arm configuration, and the motion blended into
    #   it swings the hand through the scene

    def __post_init__(self) -> None:
        counts = (self.max_evaluations, self.polish_evaluations)
        if (min(counts) < 1 or not self.tolerance > 0 or self.scene_clearance < 0 or self.penetration < 0
                or self.posture < 0 or self.penetration_allowance < 0 or self.finger_depth < 0
                or (self.restart_cost is not None and not self.restart_cost >= 0)):
            raise InvalidInputError("GraspPoseParams needs max_evaluations >= 1, polish_evaluations >= 1, "
                                    "tolerance > 0, and scene_clearance, penetration, penetration_allowance, "
                                    "finger_depth and posture >= 0, restart_cost >= 0 or None")
        if not 0 <= self.blend_from < 1:
            raise InvalidInputError(f"GraspPoseParams.blend_from must be in [0, 1), got {self.blend_from!r}")


@dataclass(frozen=True)
class GraspPose:
    """The solved posture ``q (n,)`` [rad], its cost (sum of rho |residual|^2 over the tasks' last slice), the
    cost of each task there, which start it came from, every start's cost, and the solve's wall time."""

    q: np.ndarray
    cost: float
    task_costs: dict
    start: int
    start_costs: tuple[float, ...]
    seconds: float = 0.0  # [s] wall time of the solve


class PenetrationMap(TaskMap):
    """max(0, phi - phi_a) [V] at each chosen robot point: inside the object the baked potential is the interior
    field (1 + depth / l)^3 (l the object's ``interior_length``, 1 m: ~3 V per metre of depth), so this grows
    smoothly with how deep a point sinks in (fcl's depth in a mesh is a coarse estimate). ``allowance`` [m]:
    the depth a point may sink in at no cost, phi_a = (1 + allowance / l)^3 (soft contact: a fingertip's pad
    at the surface puts the samples around it a little inside). Zero outside."""

    name = "penetration"

    def __init__(self, potential: PotentialMap, allowance: float = 0.0) -> None:
        if allowance < 0:
            raise InvalidInputError(f"PenetrationMap allowance must be >= 0 [m], got {allowance!r}")
        self.potential = potential
        self.dim = potential.dim
        obj = getattr(getattr(potential, "field", None), "obj", None)
        length = getattr(obj, "interior_length", INTERIOR_LENGTH)
        self.threshold = SURFACE_POTENTIAL * (1.0 + allowance / length) ** 3

    def evaluate(self, q):
        phi, jac = self.potential.evaluate(q)
        inside = phi > self.threshold
        return np.where(inside, phi - self.threshold, 0.0), jac * inside[..., None]


class AttachedPotentialMap(PotentialMap):
    """Potential [V] at points fixed to links (``links (m,)`` indices, ``offsets (m, 3)`` [m] in the link frames),
    the robot's base at ``base_pose`` in the field's (object) frame: :class:`PotentialMap` (its kinematics, frame
    change and look-up) at arbitrary link points instead of the model's named interaction points."""

    name = "attached_potential"

    def __init__(self, kinematics, field, links, offsets, base_pose: np.ndarray) -> None:
        super().__init__(kinematics.model, field, [], kinematics=kinematics, base_pose=base_pose)
        self.links = np.asarray(links, dtype=int)
        self.offsets = np.asarray(offsets, dtype=float).reshape(-1, 3)

    @property
    def dim(self) -> int:
        return len(self.links)


class DepthMap(AttachedPotentialMap):
    """max(0, depth - allowance) [m] at points fixed to links (as :class:`AttachedPotentialMap`): how much
    deeper than ``allowance`` [m] each point is inside the field's object, from the exact closed-mesh inside
    test and closest-point distance (``ChargedObject.inside``/``closest``), its Jacobian along the way out to
    the closest surface point. Where :class:`PenetrationMap` reads the baked interior potential, blurred over a
    grid cell (a finger pushed 3 cm through a bottle's 2.5 cm neck has its core samples barely inside), and
    fcl's depth in a mesh is a coarse estimate whose gradient can point the wrong way, this one is exact."""

    name = "depth"

    def __init__(self, kinematics, field, links, offsets, base_pose: np.ndarray, allowance: float = 0.0) -> None:
        super().__init__(kinematics, field, links, offsets, base_pose)
        if allowance < 0:
            raise InvalidInputError(f"DepthMap allowance must be >= 0 [m], got {allowance!r}")
        self.obj = getattr(field, "obj", field)
        self.allowance = float(allowance)
        self.bounds = np.asarray(self.obj.mesh.bounds, float)  # the object's box (field frame) [m]
        self._pseudo = _pseudo_normals(self.obj)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        pos, jac = self._points(q)
        k, m = pos.shape[:2]
        flat = pos.reshape(-1, 3)
        phi = np.zeros(len(flat))
        grad = np.zeros((len(flat), 3))
        lo, hi = self.bounds
        rows = np.flatnonzero(((flat >= lo) & (flat <= hi)).all(axis=1))  # only those can be inside
        if len(rows):
            near, tri, d = self.obj.closest(flat[rows])
            far = d > self.allowance  # the others cost nothing, inside or not
            rows, near, tri, d = rows[far], near[far], tri[far], d[far]
            inside = self._inside(flat[rows], near, tri)
            rows, near, d = rows[inside], near[inside], d[inside]
            phi[rows] = d - self.allowance
            grad[rows] = (flat[rows] - near) / d[:, None]  # deeper away from the closest surface point
        return phi.reshape(k, m), np.einsum("kmx,kmxn->kmn", grad.reshape(k, m, 3), jac)

    def _inside(self, pts: np.ndarray, near: np.ndarray, tri: np.ndarray) -> np.ndarray:
        """(m,) bool: inside the (closed, outward) mesh, from the side of the closest point ``near`` on triangle
        ``tri`` that ``pts`` lie on: along the face normal where ``near`` is inside the triangle, the
        angle-weighted pseudo-normal on an edge or at a vertex (Baerentzen and Aanaes 2005: that sign is exact
        for the closest point), or the object's ray-parity test without the mesh's vertex indices."""
        g = self.obj.geometry
        if self._pseudo is None:
            return self.obj.inside(pts)
        edge_n, vert_n = self._pseudo
        v = g.verts[tri]
        e0, e1, w = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], near - v[:, 0]
        d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
        d20, d21 = (w * e0).sum(1), (w * e1).sum(1)
        den = d00 * d11 - d01 * d01
        b1, b2 = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
        bary = np.stack([1.0 - b1 - b2, b1, b2], axis=1)
        small = bary <= FACE_INTERIOR
        count = small.sum(axis=1)
        normal = g.normal[tri].copy()
        rows = np.flatnonzero(count == 1)  # on the edge opposite the vertex whose coordinate vanishes
        normal[rows] = edge_n[tri[rows], small[rows].argmax(axis=1)]
        rows = np.flatnonzero(count >= 2)  # at the vertex whose coordinate is ~1
        normal[rows] = vert_n[tri[rows], bary[rows].argmax(axis=1)]
        return ((pts - near) * normal).sum(axis=1) < 0.0


def _pseudo_normals(obj) -> tuple[np.ndarray, np.ndarray] | None:
    """Per triangle of ``obj.geometry``: the pseudo-normals (L, 3, 3) of its edges (the edge opposite corner k:
    the sum of the two faces' normals) and of its corners (the angle-weighted sum of the normals around the
    vertex); None where the object's mesh does not index the same triangles."""
    g = obj.geometry
    mesh = getattr(obj, "mesh", None)
    if mesh is None or len(mesh.faces) != len(g.verts) or not np.allclose(mesh.vertices[mesh.faces], g.verts):
        return None
    faces = np.asarray(mesh.faces)
    n = g.normal
    # corner angles, then the angle-weighted normal of each vertex
    a, b, c = g.verts[:, 0], g.verts[:, 1], g.verts[:, 2]

    def angle(p, q, r):  # at p, between p->q and p->r
        u, w = q - p, r - p
        return np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), (u * w).sum(axis=1))

    angles = np.stack([angle(a, b, c), angle(b, c, a), angle(c, a, b)], axis=1)
    vn = np.zeros((len(mesh.vertices), 3))
    np.add.at(vn, faces.reshape(-1), (angles[:, :, None] * n[:, None, :]).reshape(-1, 3))
    vert_n = vn[faces]
    # each edge's two faces: the edge opposite corner k joins corners k+1 and k+2
    edges = np.stack([faces[:, [1, 2]], faces[:, [2, 0]], faces[:, [0, 1]]], axis=1).reshape(-1, 2)
    key = np.sort(edges, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    sk = key[order]
    same = (sk[1:] == sk[:-1]).all(axis=1)
    edge_sum = np.repeat(n, 3, axis=0).copy()  # (3L, 3): each half-edge's own face normal
    pair = np.flatnonzero(same)
    i, j = order[pair], order[pair + 1]
    own_i, own_j = edge_sum[i].copy(), edge_sum[j].copy()
    edge_sum[i] += own_j
    edge_sum[j] += own_i
    return edge_sum.reshape(-1, 3, 3), vert_n


def _surface_samples(kind: str, size, spacing: float = SAMPLE_SPACING) -> np.ndarray:
    """(m, 3) [m] points on a collision primitive's surface (its frame), at most about ``spacing`` apart (so
    that a narrow part of an object cannot poke in between them unseen): a box's boundary points of a lattice
    over it; a cylinder's or capsule's rings along its axis (z) and its end centres; a sphere's 6 axis
    points and 8 diagonals."""
    size = np.asarray(size, float)

    def ticks(length: float) -> np.ndarray:
        return np.linspace(-1.0, 1.0, max(3, int(np.ceil(length / spacing)) + 1))

    if kind == "box":
        grid = np.stack(np.meshgrid(*(ticks(x) for x in size), indexing="ij"), axis=-1).reshape(-1, 3)
        return grid[np.abs(grid).max(axis=1) >= 1.0] * (size / 2)
    if kind in ("cylinder", "capsule"):
        r, half = size[0], size[1] / 2
        ang = np.linspace(0.0, 2 * np.pi, max(RING_POINTS, int(np.ceil(2 * np.pi * r / spacing))), endpoint=False)
        ring = np.stack([r * np.cos(ang), r * np.sin(ang), np.zeros_like(ang)], axis=1)
        rings = [ring + [0.0, 0.0, f * half] for f in ticks(size[1])]
        cap = half + (r if kind == "capsule" else 0.0)
        return np.vstack([*rings, [[0.0, 0.0, cap], [0.0, 0.0, -cap]]])
    r = size[0]
    diag = np.stack(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0], indexing="ij"), axis=-1).reshape(-1, 3)
    return np.vstack([np.eye(3) * r, -np.eye(3) * r, diag * r / np.sqrt(3.0)])


def _axis_samples(kind: str, size) -> np.ndarray:
    """(m, 3) [m] points on a collision primitive's long axis (its frame): its centre and AXIS_SAMPLES of the
    way to its ends."""
    size = np.asarray(size, float)
    if kind == "box":
        axis = int(np.argmax(size))
        half = 0.5 * size[axis]
    elif kind in ("cylinder", "capsule"):
        axis, half = 2, 0.5 * size[1]
    else:
        return np.zeros((1, 3))
    out = np.zeros((len(AXIS_SAMPLES), 3))
    out[:, axis] = np.asarray(AXIS_SAMPLES) * half
    return out


def link_samples(collision, links, *, surface: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(link indices (m,), offsets (m, 3) [m]): points of each collision primitive of ``links`` (names), where
    a link sinks into an object between (or away from) the named interaction points: on its surface
    (:func:`_surface_samples`, for the palm: any depth of it is a collision) or, ``surface`` False, on its long
    axis (:func:`_axis_samples`, for finger segments: a segment touching the object has its surface in it, and
    the executed closing stops at the touch anyway; only a finger sunk in to its core is wrong)."""
    idx, offs = [], []
    for k in collision.prims_of(links):
        link, g = collision.prims[k]
        local = _surface_samples(g.kind, g.size) if surface else _axis_samples(g.kind, g.size)
        idx.extend([link] * len(local))
        offs.append(local @ g.origin[:3, :3].T + g.origin[:3, 3])
    return np.array(idx, dtype=int), (np.vstack(offs) if offs else np.zeros((0, 3)))


def _final(tasks: list[Task], steps: int):
    out = []
    for task in tasks:
        rho, y = task.schedule(steps)
        if rho[-1] > 0:
            out.append((task, float(rho[-1]), y[-1]))
    return out


def _residual(final, q: np.ndarray, jacobian: bool = True):
    """The weighted residual (and its Jacobian): without the Jacobian a map's ``value`` (if it has one: the
    force-closure map's costs one quality evaluation instead of 6 P + 1) stands in for ``evaluate``."""
    rs, js = [], []
    for task, rho, y in final:
        value = getattr(task.map, "value", None)
        if jacobian or value is None:
            phi, jac = task.map.evaluate(q[None])
        else:
            phi, jac = value(q[None]), None
        w = np.sqrt(rho)
        rs.append(w * np.asarray(task.residual(phi, y[None]))[0])
        if jacobian:
            js.append(w * jac[0])
    r = np.concatenate(rs)
    return (r, np.vstack(js)) if jacobian else r


def _costs(final, q: np.ndarray) -> dict:
    return {f[0].label: float(np.sum(_residual([f], q, jacobian=False) ** 2)) for f in final}


def _least_squares(final, x0, lo, hi, evaluations: int, tolerance: float, posture: float = 0.0,
                   anchor: np.ndarray | None = None) -> np.ndarray:
    """The bounded least squares from ``x0`` (moved strictly inside ``[lo, hi]``), with ``posture`` x |x - anchor|^2
    added (``anchor`` default x0).

    Solved for the step d = x - x0 from d = 0: scipy's TRF sizes its first trust region by |x0| (1 if x0 = 0),
    which for joint angles depends only on where each joint's zero lies (a start near zero stalls at once, one
    far from it takes a first step of radians)."""
    from scipy.optimize import least_squares

    x0 = np.clip(np.asarray(x0, float), lo + BOUND_MARGIN, hi - BOUND_MARGIN)  # d = 0 strictly inside
    anchor = np.asarray(x0 if anchor is None else anchor, float)
    w = np.sqrt(posture)
    eye = w * np.eye(len(anchor))

    def fun(d):
        x = x0 + d
        return np.concatenate([_residual(final, x, jacobian=False), w * (x - anchor)])

    def jac(d):
        return np.vstack([_residual(final, x0 + d)[1], eye])

    # scipy evaluates the residual at every trial point and the Jacobian only where a step was accepted
    sol = least_squares(fun, np.zeros_like(x0), jac=jac, bounds=(lo - x0, hi - x0), method="trf",
                        max_nfev=evaluations, ftol=tolerance, xtol=tolerance, x_scale="jac")
    return np.clip(x0 + sol.x, lo, hi)


@single_blas_thread
def solve_grasp_pose(tasks: list[Task], starts: list[np.ndarray], lower: np.ndarray, upper: np.ndarray,
                     steps: int, params: GraspPoseParams = GraspPoseParams()) -> GraspPose:  # noqa: B008 - frozen
    """The posture minimising the tasks' last-slice cost (``steps`` = T + 1 slices of their schedules) within
    ``[lower, upper]`` [rad], from each of ``starts`` ((n,) each), held near it by ``params.posture``; the
    lowest task cost wins (a start already best stays)."""
    t0 = time.perf_counter()
    final = _final(tasks, steps)
    if not final:
        raise InvalidInputError("solve_grasp_pose needs at least one task weighted at the last slice")
    if not starts:
        raise InvalidInputError("solve_grasp_pose needs at least one start")
    lo = np.asarray(lower, float) + BOUND_MARGIN
    hi = np.asarray(upper, float) - BOUND_MARGIN
    best_q, best_cost, best_start, costs = None, np.inf, -1, []
    for k, q0 in enumerate(starts):
        q0 = np.clip(np.asarray(q0, float), lo + BOUND_MARGIN, hi - BOUND_MARGIN)  # strictly inside
        if q0.shape != lo.shape or not np.isfinite(q0).all():
            raise InvalidInputError(f"start {k} must be {lo.shape} finite joint values [rad], got shape {q0.shape}")
        cheap = [f for f in final if not getattr(f[0].map, "costly", False)]
        x = q0
        if cheap and len(cheap) < len(final):  # the costly task only polishes what the others found
            x = _least_squares(cheap, x, lo, hi, params.max_evaluations, params.tolerance, params.posture, q0)
            x = _least_squares(final, x, lo, hi, params.polish_evaluations, params.tolerance, params.posture, q0)
        else:
            x = _least_squares(final, x, lo, hi, params.max_evaluations, params.tolerance, params.posture, q0)
        cost = float(np.sum(_residual(final, x, jacobian=False) ** 2))
        costs.append(cost)
        if cost < best_cost:
            best_q, best_cost, best_start = x.copy(), cost, k
    return GraspPose(best_q, best_cost, _costs(final, best_q), best_start, tuple(costs), time.perf_counter() - t0)


def blend_into(q: np.ndarray, q_final: np.ndarray, blend_from: float) -> np.ndarray:
    """The trajectory ``q (S, n)`` shifted smoothly (a quintic from ``blend_from`` of the way on, zero before)
    so that it ends at ``q_final (n,)``."""
    from .approach import _smoothstep

    q = np.asarray(q, dtype=float)
    s = np.linspace(0.0, 1.0, len(q))
    w = _smoothstep((s - blend_from) / (1.0 - blend_from))[:, None]
    return q + w * (np.asarray(q_final, float) - q[-1])[None, :]
