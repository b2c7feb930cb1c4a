"""Task maps in the object's electrostatic spaces, and the usual robot ones.

Every map takes a batch of configurations ``q (k, n)`` [rad] and returns ``phi (k, m)`` and
``J (k, m, n)``. Electrostatic maps chain the baked field's gradients [per m] with the kinematics'
point Jacobians [m/rad]: d phi/dq = d phi/dx . dx/dq, per interaction point.

- :class:`PotentialMap` potential [V] of the chosen interaction points.
- :class:`CoordinateMap` (u, v) [rad] of the points; the residual wraps u into (-pi, pi]. Near the
  poles of the (u, v) sphere u is ill-defined (du/dx grows like 1 / cos v): prefer
  :class:`DirectionMap` there, the unit far direction d (3 per point), smooth everywhere.
- :class:`CoverageMap` coverage (flux * eps0 / Q) through the robot's proxy surface, optionally per part
  with weights (a grasp "style": e.g. two- or three-finger grasps of a sphere, Fig. 8). Flux by the
  7-point rule over each proxy triangle of the baked field; its Jacobian analytically: for a triangle
  with area vector N = (p1 - p0) x (p2 - p0) / 2, d(E(x) . N)/dp_i = b_i (dE/dx)^T N + (p_{i+1} -
  p_{i+2}) x E / 2.
- :class:`CollisionMap` hinge on the reciprocal distance of every robot primitive to obstacles (fcl):
  phi = max(0, 1/d - 1/d_safe) [1/m], zero beyond d_safe, continued linearly below d_min (contact,
  penetration); target 0. :class:`SelfCollisionMap` the same over non-adjacent pairs of robot primitives.
- :class:`JointLimitMap` hinge beyond a margin inside the joint limits [rad]; target 0.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..kinematics import CollisionModel, Kinematics
from ..kinematics.model import RobotModel
from .task import TaskMap

__all__ = ["CollisionMap", "CoordinateMap", "CoverageMap", "DirectionMap", "JointLimitMap", "PotentialMap",
           "SelfCollisionMap", "ForceClosureMap"]

# Dunavant's degree-5 rule on a triangle: barycentric points (7, 3) and weights (7,), sum 1.
from ..electrostatics._flux import _B as _RULE_B  # noqa: E402
from ..electrostatics._flux import _W as _RULE_W  # noqa: E402


def _point_indices(model: RobotModel, points) -> np.ndarray:
    if points is None:
        return np.arange(len(model.points))
    return np.array([model.point_index(p) if isinstance(p, str) else int(p) for p in points], dtype=int)


class _PointMap(TaskMap):
    """Base of the maps evaluated at interaction points in a baked field.

    ``exact_near=False`` (default) interpolates the grid even in near-surface cells: constant time per
    point, as planning needs (the paper's look-up); True falls back to exact evaluation there.
    """

    def __init__(self, model: RobotModel, field, points=None, *, kinematics: Kinematics | None = None,
                 base_pose: np.ndarray | None = None, exact_near: bool = False) -> None:
        self.exact_near = exact_near
        self.model = model
        self.field = field
        self.kin = kinematics or Kinematics(model)
        self.idx = _point_indices(model, points)
        self.links = self.kin.point_links[self.idx]
        self.offsets = self.kin.point_offsets[self.idx]
        # Robot base pose in the object's (field's) frame.
        self.base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)

    def _points(self, q):
        pos, jac = self.kin.attached(q, self.links, self.offsets)
        rot, t = self.base[:3, :3], self.base[:3, 3]
        return pos @ rot.T + t, np.einsum("ab,kmbn->kman", rot, jac)


class PotentialMap(_PointMap):
    """Potential [V] of each chosen interaction point (m = number of points)."""

    name = "potential"

    @property
    def dim(self) -> int:
        return len(self.idx)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        pos, jac = self._points(q)
        k, m = pos.shape[:2]
        phi, e = self.field.potential_and_field(pos.reshape(-1, 3), exact_near=self.exact_near)
        dphi = -e.reshape(k, m, 3)
        return phi.reshape(k, m), np.einsum("kmx,kmxn->kmn", dphi, jac)


class CoordinateMap(_PointMap):
    """(u, v) [rad] of each chosen point, interleaved (u0, v0, u1, v1, ...): m = 2 x points."""

    name = "uv"

    @property
    def dim(self) -> int:
        return 2 * len(self.idx)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        pos, jac = self._points(q)
        k, m = pos.shape[:2]
        uvp, cj = self.field.coordinates_and_jacobian(pos.reshape(-1, 3), exact_near=self.exact_near)
        uv = uvp[:, :2].reshape(k, 2 * m)
        duv = cj[:, :2].reshape(k, m, 2, 3)
        return uv, np.einsum("kmcx,kmxn->kmcn", duv, jac).reshape(k, 2 * m, -1)

    def residual(self, phi, target):
        r = phi - target
        r[:, 0::2] = (r[:, 0::2] + np.pi) % (2 * np.pi) - np.pi  # u wraps around
        return r


class DirectionMap(_PointMap):
    """Unit far direction d (3 per point): the pole-free form of (u, v)."""

    name = "direction"

    @property
    def dim(self) -> int:
        return 3 * len(self.idx)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        pos, jac = self._points(q)
        k, m = pos.shape[:2]
        d, dj = self.field.direction_and_jacobian(pos.reshape(-1, 3), exact_near=self.exact_near)
        d = d.reshape(k, m, 3)
        dj = dj.reshape(k, m, 3, 3)
        return d.reshape(k, 3 * m), np.einsum("kmcx,kmxn->kmcn", dj, jac).reshape(k, 3 * m, -1)


class CoverageMap(TaskMap):
    """Coverage of the proxy surface (m = 1), or per part with ``weights`` {part: weight} (m = 1, the
    weighted sum), or ``per_part=True`` (m = number of parts, in ``self.parts`` order)."""

    name = "coverage"

    def __init__(self, model: RobotModel, field, *, weights: dict[str, float] | None = None, per_part: bool = False,
                 kinematics: Kinematics | None = None, base_pose: np.ndarray | None = None,
                 exact_near: bool = False) -> None:
        self.exact_near = exact_near
        if not len(model.proxy):
            raise InvalidInputError(f"{model.name} has no proxy surface: coverage needs one")
        self.model = model
        self.field = field
        self.kin = kinematics or Kinematics(model)
        self.base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        self.parts = sorted(set(model.proxy.part))
        part_of = np.array([self.parts.index(p) for p in model.proxy.part])
        if per_part:
            self.mix = np.eye(len(self.parts))[:, part_of]  # (m, W)
        else:
            w = weights or {}
            unknown = set(w) - set(self.parts)
            if unknown:
                raise InvalidInputError(f"coverage weights name unknown parts {sorted(unknown)}; parts: {self.parts}")
            self.mix = np.array([[w.get(p, 1.0) for p in model.proxy.part]])
        self.dim = len(self.mix)
        self.norm = 1.0 / (4.0 * np.pi * field.capacitance)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        tris, vj = self.kin.proxy(q, jacobian=True)  # (k, W, 3, 3), (k, W, 3, 3, n)
        rot, t = self.base[:3, :3], self.base[:3, 3]
        tris = tris @ rot.T + t
        vj = np.einsum("ab,kwvbn->kwvan", rot, vj)
        k, w = tris.shape[:2]
        pts = np.einsum("qv,kwvx->kwqx", _RULE_B, tris)  # (k, W, 7, 3)
        flat = pts.reshape(-1, 3)
        e, de = self.field.field_and_jacobian(flat, exact_near=self.exact_near)
        e = e.reshape(k, w, 7, 3)
        de = de.reshape(k, w, 7, 3, 3)
        area = 0.5 * np.cross(tris[:, :, 1] - tris[:, :, 0], tris[:, :, 2] - tris[:, :, 0])  # (k, W, 3)
        flux = self.norm * np.einsum("q,kwqx,kwx->kw", _RULE_W, e, area)
        # d flux / d vertex v (k, W, 3 vertices, 3 coords)
        grad = np.einsum("q,qv,kwqyx,kwy->kwvx", _RULE_W, _RULE_B, de, area)
        emean = np.einsum("q,kwqx->kwx", _RULE_W, e)
        for v in range(3):
            edge = tris[:, :, (v + 1) % 3] - tris[:, :, (v + 2) % 3]
            grad[:, :, v] += 0.5 * np.cross(edge, emean)
        grad *= self.norm
        dflux = np.einsum("kwvx,kwvxn->kwn", grad, vj)
        return flux @ self.mix.T, np.einsum("mw,kwn->kmn", self.mix, dflux)


def _reciprocal_hinge(d: np.ndarray, grad: np.ndarray, safe: float, dmin: float) -> tuple[np.ndarray, np.ndarray]:
    """phi = max(0, 1/d - 1/safe) (..., P) and its Jacobian (..., P, n) from distances d and dd/dq.

    Closer than dmin (contact, penetration) the hinge continues linearly, so it stays finite and C1 and
    still pushes out with the slope it had at dmin."""
    phi = np.zeros_like(d)
    slope = np.zeros_like(d)
    far = (d < safe) & (d >= dmin)
    close = d < dmin
    phi[far] = 1.0 / d[far] - 1.0 / safe
    slope[far] = -1.0 / d[far] ** 2
    phi[close] = 1.0 / dmin - 1.0 / safe + (dmin - d[close]) / dmin**2
    slope[close] = -1.0 / dmin**2
    return phi, slope[..., None] * grad


class CollisionMap(TaskMap):
    """max(0, 1/d - 1/d_safe) [1/m] per robot primitive and obstacle (fcl signed distance d); ``links``
    restricts the primitives to those links (order: primitive-major, obstacle-minor)."""

    name = "collision"

    def __init__(self, model: RobotModel, obstacles: list, *, safe_distance: float = 0.02,
                 min_distance: float = 1e-3, collision: CollisionModel | None = None, links=None) -> None:
        if not safe_distance > min_distance > 0:
            raise InvalidInputError("CollisionMap needs safe_distance > min_distance > 0 [m]")
        self.cm = collision or CollisionModel(model)
        self.obstacles = list(obstacles)
        self.safe = float(safe_distance)
        self.dmin = float(min_distance)
        # Only these links' primitives (e.g. the arm and palm, not the fingers that are meant to touch).
        self.prims = np.arange(len(self.cm.prims)) if links is None else self.cm.prims_of(links)
        self.dim = len(self.prims) * len(self.obstacles)
        self.n = model.dof

    def evaluate(self, q):
        ds = self.cm.obstacle_distances_batch(np.atleast_2d(q), self.obstacles, cutoff=self.safe, prims=self.prims)
        return _reciprocal_hinge(ds.distance, ds.gradient, self.safe, self.dmin)


class SelfCollisionMap(TaskMap):
    """max(0, 1/d - 1/d_safe) [1/m] per pair of non-adjacent robot primitives (see :class:`CollisionMap`;
    the pairs are ``CollisionModel.self_pairs``: links touching by construction are left out)."""

    name = "self_collision"

    def __init__(self, model: RobotModel, *, safe_distance: float = 0.01, min_distance: float = 1e-3,
                 collision: CollisionModel | None = None) -> None:
        if not safe_distance > min_distance > 0:
            raise InvalidInputError("SelfCollisionMap needs safe_distance > min_distance > 0 [m]")
        self.cm = collision or CollisionModel(model)
        self.safe = float(safe_distance)
        self.dmin = float(min_distance)
        self.dim = len(self.cm.self_pairs)

    def evaluate(self, q):
        ds = self.cm.self_distances_batch(np.atleast_2d(q), cutoff=self.safe)
        return _reciprocal_hinge(ds.distance, ds.gradient, self.safe, self.dmin)


class JointLimitMap(TaskMap):
    """Hinge (q - (upper - margin))_+ + (q - (lower + margin))_- per actuated joint [rad]."""

    name = "joint_limits"

    def __init__(self, model: RobotModel, margin: float = 0.05) -> None:
        self.lo = model.lower + margin
        self.hi = model.upper - margin
        self.dim = model.dof

    def evaluate(self, q):
        q = np.atleast_2d(q)
        over = q > self.hi
        under = q < self.lo
        phi = np.where(over, q - self.hi, 0.0) + np.where(under, q - self.lo, 0.0)
        jac = np.zeros((len(q), self.dim, self.dim))
        idx = np.arange(self.dim)
        jac[:, idx, idx] = (over | under).astype(float)
        return phi, jac


from .force_closure import ForceClosureMap  # noqa: E402  (its own module: FD machinery and contacts)
