"""Collision geometry of a robot for python-fcl: distance queries and their gradients.

Every collision primitive of every link becomes an ``fcl.CollisionObject``; :meth:`CollisionModel.update`
places them at a configuration. Distances are signed (negative in penetration, fcl's GJK/EPA) [m].
Gradients with respect to the actuated joints come from the witness points: for a pair (robot point
p_r on link L, other point p_o), d(dist)/dq = sign(dist) * u^T J_L(p_r) with u = (p_r - p_o) / |p_r - p_o|
(for self-collision the other link's Jacobian enters with the opposite sign).

python-fcl returns the two nearest points in world coordinates but, for mesh-primitive pairs, not
always in argument order; each point is therefore matched to its object by its distance to the robot
primitive (computed analytically), never by position in the result.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass

import fcl
import numpy as np
import trimesh

from ..errors import InvalidInputError
from .fk import Kinematics
from .model import RobotModel
from .urdf import Geometry

__all__ = ["CollisionModel", "DistanceBatch", "DistanceSet", "MeshBroadPhase", "Obstacle", "obstacle_box",
           "obstacle_from_mesh"]

#: Links whose primitives are closer than this at the home pose are treated as always in contact
#: (adjacent by construction) and excluded from self-collision [m].
SELF_CONTACT_AT_HOME = 1e-3
#: Witness points closer than this are degenerate (touching): the gradient direction falls back to
#: the direction between the two objects' centres [m].
WITNESS_EPS = 1e-9
#: A witness point farther than this from its primitive's surface is not on it (fcl gave it in another frame) [m].
WITNESS_TOL = 1e-6
#: fcl's distance of a primitive to a mesh at or below this [m] means the primitive crosses the mesh's surface:
#: fcl then returns -1 (boxes, cylinders, capsules) or an uninitialised ~0 with garbage witness points
#: (spheres), never a depth; and a primitive wholly inside a mesh gets its (positive) distance to the shell.
#: Such pairs get the broad phase's estimate instead (:meth:`MeshBroadPhase.penetration`).
MESH_TOUCH = 1e-9


def _fcl_geometry(g: Geometry):
    if g.kind == "box":
        return fcl.Box(*g.size)
    if g.kind == "cylinder":
        return fcl.Cylinder(g.size[0], g.size[1])
    if g.kind == "capsule":
        return fcl.Capsule(g.size[0], g.size[1])
    return fcl.Sphere(g.size[0])


def _primitive_distance(g: Geometry, p_local: np.ndarray) -> float:
    """Unsigned distance of a point (in the primitive's own frame) to the primitive's surface."""
    if g.kind == "sphere":
        return abs(np.linalg.norm(p_local) - g.size[0])
    if g.kind == "box":
        h = np.asarray(g.size) / 2
        q = np.abs(p_local) - h
        outside = np.linalg.norm(np.maximum(q, 0))
        return outside if outside > 0 else abs(q.max())
    r, ln = g.size
    if g.kind == "capsule":
        z = np.clip(p_local[2], -ln / 2, ln / 2)
        return abs(np.linalg.norm(p_local - np.array([0, 0, z])) - r)
    rho = np.hypot(p_local[0], p_local[1])
    dr, dz = rho - r, abs(p_local[2]) - ln / 2
    outside = np.hypot(max(dr, 0), max(dz, 0))
    return outside if outside > 0 else abs(max(dr, dz))


#: Mesh obstacles: edges are subdivided to at most this length before their vertices go into the
#: broad phase's k-d tree, so every surface point lies within COVER of a tree vertex [m].
BROAD_EDGE = 0.004
#: Node spacing of a mesh obstacle's inside/outside grid (broad phase) and its margin beyond the
#: mesh's bounding box [m].
BROAD_SPACING = 0.005
BROAD_MARGIN = 0.01
#: Broad phases kept per process, by mesh content (building one costs ~1 s; a batch of trials builds the
#: same object's and table's over and over).
BROAD_CACHE_SIZE = 8


@dataclass(frozen=True)
class MeshBroadPhase:
    """A conservative distance bound for a closed mesh obstacle, in the obstacle's own frame.

    ``tree`` holds the vertices of the mesh subdivided to edges <= BROAD_EDGE, so the true distance of
    x to the surface lies in [tree distance - cover, tree distance]; ``inside (nx, ny, nz)`` flags the
    nodes of a grid (``origin``, ``spacing``) inside the mesh (scanline parity). A point farther from
    the surface than half a cell diagonal is on the same side as its nearest node.
    """

    tree: object
    cover: float
    origin: np.ndarray
    spacing: np.ndarray
    inside: np.ndarray

    def lower_bound(self, points: np.ndarray) -> np.ndarray:
        """(P,) lower bounds of the signed distance [m] of ``points (P, 3)`` (obstacle frame); -inf
        where the point may be inside."""
        d, _ = self.tree.query(points)
        lb = d - self.cover
        in_box, node_in = self._nearest_node(points)
        half_diag = 0.5 * float(np.linalg.norm(self.spacing))
        sure_out = ~in_box | (~node_in & (lb > half_diag))
        return np.where(sure_out, lb, -np.inf)

    def is_inside(self, points: np.ndarray) -> np.ndarray:
        """(P,) bool: the grid node nearest each of ``points (P, 3)`` (obstacle frame) is inside the mesh
        (exact farther than half a cell diagonal from the surface)."""
        return self._nearest_node(points)[1]

    def _nearest_node(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(in the grid's box, the nearest node inside the mesh), each (P,) bool, for ``points (P, 3)``."""
        shape = np.array(self.inside.shape)
        idx = np.rint((points - self.origin) / self.spacing).astype(int)
        in_box = ((idx >= 0) & (idx < shape)).all(axis=1)
        node_in = np.zeros(len(points), dtype=bool)
        ib = idx[in_box]
        node_in[in_box] = self.inside[ib[:, 0], ib[:, 1], ib[:, 2]]
        return in_box, node_in

    def surely_inside(self, points: np.ndarray) -> np.ndarray:
        """(P,) bool: ``points (P, 3)`` (obstacle frame) certainly inside the mesh (their nearest grid node is,
        and they are farther from the surface than half a cell diagonal)."""
        d, _ = self.tree.query(points)
        half_diag = 0.5 * float(np.linalg.norm(self.spacing))
        return self.is_inside(points) & (d - self.cover > half_diag)

    def penetration(self, g: Geometry, t: np.ndarray, crossing: bool) -> tuple[float, np.ndarray, np.ndarray]:
        """(signed distance [m], point on the primitive, point on the surface) of primitive ``g`` placed at
        ``t (4, 4)`` (obstacle frame) that crosses the surface (``crossing``) or lies inside: the centre's
        signed distance to the nearest surface point (negative inside) minus the primitive's extent towards
        it. An estimate (to the tree's ``cover``, and the nearest grid node's side), negative by at least
        WITNESS_EPS so that it always reads as a penetration; its witness points give the way out."""
        c = t[:3, 3]
        dist, k = self.tree.query(c)
        s = np.asarray(self.tree.data[k], dtype=float)
        inside = bool(self.is_inside(c[None])[0])
        out = (c - s) if not inside else (s - c)  # the outward normal at s, roughly
        norm = np.linalg.norm(out)
        n = out / norm if norm > WITNESS_EPS else np.array([0.0, 0.0, 1.0])
        centre = dist if not inside else -dist
        h = _support(g, t[:3, :3], n)
        d = centre - h
        if crossing or inside:
            d = min(d, -WITNESS_EPS)
        return float(d), c - h * n, s


_broad_cache: OrderedDict[bytes, MeshBroadPhase] = OrderedDict()
_broad_lock = threading.Lock()


def _mesh_broad_phase(mesh: trimesh.Trimesh) -> MeshBroadPhase:
    """The broad phase of ``mesh`` (in its own frame, so it does not depend on the obstacle's pose), cached by
    the mesh's vertices and faces (read-only once built)."""
    key = hashlib.sha1(np.ascontiguousarray(mesh.vertices, dtype=float).tobytes()
                       + np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes()).digest()
    with _broad_lock:
        if key in _broad_cache:
            _broad_cache.move_to_end(key)
            return _broad_cache[key]
    broad = _build_broad_phase(mesh)
    with _broad_lock:
        _broad_cache[key] = broad
        while len(_broad_cache) > BROAD_CACHE_SIZE:
            _broad_cache.popitem(last=False)
    return broad


def _build_broad_phase(mesh: trimesh.Trimesh) -> MeshBroadPhase:
    from scipy.spatial import cKDTree

    from ..electrostatics import _grid

    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=BROAD_EDGE)
    edges = np.linalg.norm(v[f] - v[np.roll(f, 1, axis=1)], axis=-1)
    # Any point of a triangle lies within max(edge) / sqrt(3) of one of its vertices.
    cover = float(edges.max()) / np.sqrt(3.0)
    lo = np.asarray(mesh.bounds[0]) - BROAD_MARGIN
    hi = np.asarray(mesh.bounds[1]) + BROAD_MARGIN
    shape = np.maximum(np.ceil((hi - lo) / BROAD_SPACING).astype(int) + 1, 2)
    spacing = (hi - lo) / (shape - 1)
    tri = np.ascontiguousarray(np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)])
    inside = _grid.grid_inside(lo, spacing, shape, tri)
    return MeshBroadPhase(cKDTree(v), cover, lo, spacing, inside)


@dataclass(frozen=True)
class Obstacle:
    """An fcl collision object with a bounding sphere (``center (3,)`` [m] in the robot's base frame,
    ``radius`` [m]) for the broad phase; mesh obstacles also carry a :class:`MeshBroadPhase`, boxes their
    ``half_extents (3,)`` [m], and both their ``pose (4, 4)`` (base from obstacle frame)."""

    obj: fcl.CollisionObject
    center: np.ndarray
    radius: float
    broad: MeshBroadPhase | None = None
    pose: np.ndarray | None = None
    half_extents: np.ndarray | None = None


def obstacle_from_mesh(mesh: trimesh.Trimesh, pose: np.ndarray | None = None) -> Obstacle:
    """An obstacle (fcl BVH) from a closed mesh [m], placed at ``pose (4, 4)`` in the robot's base frame."""
    bvh = fcl.BVHModel()
    bvh.beginModel(len(mesh.vertices), len(mesh.faces))
    bvh.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32))
    bvh.endModel()
    pose = np.eye(4) if pose is None else np.asarray(pose, dtype=float)
    v = np.asarray(mesh.vertices, dtype=float)
    c = 0.5 * (v.min(axis=0) + v.max(axis=0))
    radius = float(np.linalg.norm(v - c, axis=1).max())
    broad = _mesh_broad_phase(mesh) if mesh.is_watertight else None
    return Obstacle(fcl.CollisionObject(bvh, fcl.Transform(pose[:3, :3], pose[:3, 3])),
                    pose[:3, :3] @ c + pose[:3, 3], radius, broad, pose.copy())


def obstacle_box(extents, pose: np.ndarray | None = None) -> Obstacle:
    """A box obstacle with full ``extents (3,)`` [m] at ``pose (4, 4)``."""
    pose = np.eye(4) if pose is None else np.asarray(pose, dtype=float)
    ext = np.asarray(extents, dtype=float)
    return Obstacle(fcl.CollisionObject(fcl.Box(*ext.tolist()), fcl.Transform(pose[:3, :3], pose[:3, 3])),
                    pose[:3, 3].copy(), float(np.linalg.norm(ext) / 2), pose=pose.copy(), half_extents=ext / 2)


def _as_obstacle(o) -> Obstacle:
    if isinstance(o, Obstacle):
        return o
    return Obstacle(o, np.asarray(o.getTranslation(), dtype=float), np.inf)  # a bare fcl object: no broad phase


def _support(g: Geometry, rot: np.ndarray, n: np.ndarray) -> float:
    """How far primitive ``g`` (rotated by ``rot``) reaches from its centre along the unit direction ``n`` [m]."""
    local = rot.T @ n
    if g.kind == "box":
        return float(np.abs(local) @ (np.asarray(g.size) / 2))
    if g.kind == "sphere":
        return float(g.size[0])
    r, ln = g.size
    axial = abs(local[2])
    if g.kind == "capsule":
        return float(r + ln / 2 * axial)
    return float(r * np.sqrt(max(0.0, 1.0 - axial**2)) + ln / 2 * axial)


def _bounding_radius(g: Geometry) -> float:
    if g.kind == "box":
        return float(np.linalg.norm(g.size) / 2)
    if g.kind == "sphere":
        return float(g.size[0])
    r, ln = g.size
    return float(r + ln / 2) if g.kind == "capsule" else float(np.hypot(r, ln / 2))


@dataclass(frozen=True)
class DistanceSet:
    """Signed distances (P,) [m] of robot primitives to obstacles (or to each other), with gradients.

    ``pairs (P, 2)``: robot primitive index and obstacle index (or second primitive for self pairs);
    ``points (P, 2, 3)`` witness points [m] (robot first); ``gradient (P, n)`` [m/rad].
    """

    distance: np.ndarray
    pairs: np.ndarray
    points: np.ndarray
    gradient: np.ndarray

    @property
    def min(self) -> float:
        return float(self.distance.min()) if len(self.distance) else np.inf


@dataclass(frozen=True)
class DistanceBatch:
    """:class:`DistanceSet` for K configurations: ``distance (K, P)``, ``points (K, P, 2, 3)``,
    ``gradient (K, P, n)``; ``pairs (P, 2)`` as there. ``checked (K, P)`` marks the pairs fcl computed;
    the others were beyond the cutoff: their distance is the broad phase's lower bound (the bounding spheres'
    gap, or the tighter one of a mesh or box obstacle) and their gradient zero."""

    distance: np.ndarray
    pairs: np.ndarray
    points: np.ndarray
    gradient: np.ndarray
    checked: np.ndarray

    def at(self, k: int) -> DistanceSet:
        """The distances of configuration ``k``."""
        return DistanceSet(self.distance[k], self.pairs, self.points[k], self.gradient[k])


class CollisionModel:
    """fcl collision objects for a robot, placed at a configuration by :meth:`update`."""

    def __init__(self, model: RobotModel, kinematics: Kinematics | None = None,
                 self_ignore: set[tuple[str, str]] | None = None) -> None:
        self.model = model
        self.kin = kinematics or Kinematics(model)
        self.prims: list[tuple[int, Geometry]] = []
        for link, geoms in model.collisions().items():
            li = model.link_index(link)
            for g in geoms:
                self.prims.append((li, g))
        self.objects = [fcl.CollisionObject(_fcl_geometry(g), fcl.Transform()) for _, g in self.prims]
        self.radii = np.array([_bounding_radius(g) for _, g in self.prims])
        self._prim_link = np.array([li for li, _ in self.prims], dtype=int)
        self._prim_origin = np.array([g.origin for _, g in self.prims], dtype=float).reshape(-1, 4, 4)
        self._request = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)
        self._q = None
        self._poses = None
        self.self_pairs = self._self_pairs(self_ignore or set())

    def prims_of(self, links) -> np.ndarray:
        """Indices of the primitives on the named ``links``; unknown names are refused."""
        names = self.model.link_names
        unknown = sorted(set(links) - set(names))
        if unknown:
            raise InvalidInputError(f"{self.model.name} has no links {unknown}; links: {names}")
        wanted = {self.model.link_index(n) for n in links}
        return np.array([i for i, (li, _) in enumerate(self.prims) if li in wanted], dtype=int)

    def _self_pairs(self, ignore: set[tuple[str, str]]) -> np.ndarray:
        parent = {}
        for j in self.model.urdf.joints.values():
            parent[j.child] = j.parent
        names = self.model.link_names
        self.update(self.model.home)
        pairs = []
        for a in range(len(self.prims)):
            for b in range(a + 1, len(self.prims)):
                la, lb = names[self.prims[a][0]], names[self.prims[b][0]]
                if la == lb or parent.get(la) == lb or parent.get(lb) == la:
                    continue
                if (la, lb) in ignore or (lb, la) in ignore:
                    continue
                if self._pair(self.objects[a], self.objects[b])[0] < SELF_CONTACT_AT_HOME:
                    continue  # touching by construction (e.g. a finger base on the palm)
                pairs.append((a, b))
        return np.array(pairs, dtype=int).reshape(-1, 2)

    def update(self, q, poses: np.ndarray | None = None) -> None:
        """Place every primitive at configuration ``q (n,)`` (``poses`` (n_links, 4, 4): its link poses,
        if already computed for a batch)."""
        q = np.asarray(q, dtype=float)
        self._q = q
        self._poses = self.kin.link_poses(q)[0] if poses is None else poses
        for obj, t in zip(self.objects, self._poses[self._prim_link] @ self._prim_origin, strict=True):
            obj.setTransform(fcl.Transform(t[:3, :3], t[:3, 3]))

    def _pair(self, a: fcl.CollisionObject, b: fcl.CollisionObject, witness: bool = True):
        res = fcl.DistanceResult()
        d = fcl.distance(a, b, self._request, res)
        if not witness:
            return d, None, None
        return d, np.array(res.nearest_points[0]), np.array(res.nearest_points[1])

    @staticmethod
    def _robot_first(g: Geometry, t: np.ndarray, p1: np.ndarray, p2: np.ndarray,
                     d: float) -> tuple[np.ndarray, np.ndarray]:
        """(point on primitive g placed at t, the other point), from fcl's witness points at distance d.

        fcl (sphere against a mesh) gives the sphere's witness point in the sphere's own frame: where neither
        point lies on a sphere, its point is rebuilt on the surface towards the other one."""
        rot, trans = t[:3, :3], t[:3, 3]
        d1 = _primitive_distance(g, rot.T @ (p1 - trans))
        if d1 <= WITNESS_TOL:  # the usual case: fcl's first point is on the first object
            return p1, p2
        d2 = _primitive_distance(g, rot.T @ (p2 - trans))
        if g.kind == "sphere" and min(d1, d2) > WITNESS_TOL and d > WITNESS_TOL:
            other = p1 if abs(d1 - d) <= abs(d2 - d) else p2
            u = other - trans
            n = np.linalg.norm(u)
            return (trans + g.size[0] * u / n if n > WITNESS_EPS else trans.copy()), other
        return (p1, p2) if d1 <= d2 else (p2, p1)

    @staticmethod
    def _units(d: np.ndarray, pr: np.ndarray, po: np.ndarray, cr: np.ndarray, co: np.ndarray) -> np.ndarray:
        """Unit directions (A, 3) along which the signed distance grows, for the robot point."""
        v = pr - po
        n = np.linalg.norm(v, axis=1)
        sign = np.where(d < 0, -1.0, 1.0)
        out = sign[:, None] * v / np.where(n > WITNESS_EPS, n, 1.0)[:, None]
        touch = n <= WITNESS_EPS
        if touch.any():  # witness points coincide: push along the line between the centres
            vc = cr[touch] - co[touch]
            nc = np.linalg.norm(vc, axis=1)
            out[touch] = np.where(nc[:, None] > 0, vc / np.where(nc > 0, nc, 1.0)[:, None], 0.0)
        return out

    def _point_jacobians(self, frames, k: np.ndarray, links: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Jacobians (A, 3, n) [m/rad] of world points ``points (A, 3)`` fixed to ``links (A,)`` at
        configurations ``k (A,)`` of a batch whose joint frames are ``frames`` (axes, origins)."""
        axes, origins = frames[0][k], frames[1][k]  # (A, nj, 3)
        rel = points[:, None, :] - origins
        jj = np.where(self.kin._prismatic[None, :, None], axes, np.cross(axes, rel))
        jj = jj * self.kin.ancestors[links][:, :, None]
        return np.einsum("ajd,jn->adn", jj, self.model.coupling)

    def _gaps(self, q, pairs: np.ndarray, obstacles: list[Obstacle] | None, cutoff: float,
              poses: np.ndarray | None):
        """The broad phase of :meth:`_batch`: (q, poses, primitive poses (K, prims, 4, 4), centres of the pairs'
        two sides (K, P, 3) each, lower bounds ``gap (K, P)`` of the pairs' distances, obstacle inverses).
        Within ``cutoff`` of a mesh obstacle's sphere, the bound is the mesh broad phase's; of a box's, the primitive
        centre's distance to the box less the primitive's bounding radius (the table's bounding sphere, 1.1 m
        across, holds every link near the object: without it each of them went to fcl at every step)."""
        q = self.kin._as_q(q)
        poses = self.kin.link_poses(q) if poses is None else poses
        if poses.ndim == 3:
            poses = poses[None]
        prim_t = poses[:, self._prim_link] @ self._prim_origin  # (K, prims, 4, 4)
        a_idx, b_idx = pairs[:, 0], pairs[:, 1]
        centres = prim_t[..., :3, 3]  # (K, prims, 3)
        ca = centres[:, a_idx]
        if obstacles is None:
            cb, rb = centres[:, b_idx], self.radii[b_idx]
        else:
            cb = np.broadcast_to(np.array([o.center for o in obstacles]).reshape(-1, 3)[b_idx], ca.shape)
            rb = np.array([o.radius for o in obstacles])[b_idx]
        gap = np.linalg.norm(ca - cb, axis=-1) - self.radii[a_idx] - rb
        inverse = {} if obstacles is None else {o: np.linalg.inv(ob.pose) for o, ob in enumerate(obstacles)
                                                if ob.broad is not None}
        if obstacles is not None and np.isfinite(cutoff):
            for o, ob in enumerate(obstacles):
                cols = np.flatnonzero(b_idx == o)
                if not len(cols):
                    continue
                if ob.broad is not None:  # a mesh: the distance of each primitive's centre to its surface
                    near = gap[:, cols] <= cutoff
                    if not near.any():
                        continue
                    kk, cc = np.nonzero(near)
                    inv = inverse[o]
                    local = ca[kk, cols[cc]] @ inv[:3, :3].T + inv[:3, 3]
                    bound = ob.broad.lower_bound(local) - self.radii[a_idx[cols[cc]]]
                    gap[kk, cols[cc]] = np.maximum(gap[kk, cols[cc]], bound)
                elif ob.half_extents is not None:  # a box: the distance of each primitive's centre to it
                    rot, off = ob.pose[:3, :3], ob.pose[:3, 3]
                    local = np.abs((ca[:, cols] - off) @ rot) - ob.half_extents  # (K, C, 3): rot.T (c - off)
                    outside = np.linalg.norm(np.maximum(local, 0.0), axis=-1)
                    # a centre inside the box: no bound (the depth may be anything)
                    bound = np.where(outside > 0.0, outside - self.radii[a_idx[cols]], -np.inf)
                    gap[:, cols] = np.maximum(gap[:, cols], bound)
        return q, poses, prim_t, ca, cb, gap, inverse

    def _inside(self, checked: np.ndarray, ca: np.ndarray, b_idx: np.ndarray, obstacles, inverse) -> np.ndarray:
        """(K, P) bool: the checked primitives' centres surely inside a mesh obstacle (one query per mesh)."""
        inside = np.zeros(checked.shape, dtype=bool)
        for o, inv in inverse.items():
            kk, cc = np.nonzero(checked & (b_idx == o)[None, :])
            if len(kk):
                inside[kk, cc] = obstacles[o].broad.surely_inside(ca[kk, cc] @ inv[:3, :3].T + inv[:3, 3])
        return inside

    def _exact(self, prim_t: np.ndarray, k: int, a: int, b: int, obstacles, inverse, inside: bool, witness: bool,
               placed: np.ndarray):
        """(signed distance, (point on the robot primitive, point on the other) or None without ``witness``) of
        one pair: fcl, or the broad phase's estimate for a primitive crossing or inside a closed mesh (see
        MESH_TOUCH). ``prim_t (K, prims, 4, 4)``: the primitives' poses; ``k`` the pair's configuration;
        ``placed (prims,)`` the configuration each primitive's fcl object sits at in this query (-1: none),
        kept up to date (a primitive's pairs with several obstacles place it once)."""
        ta = prim_t[k, a]
        if placed[a] != k:
            self.objects[a].setTransform(fcl.Transform(ta[:3, :3], ta[:3, 3]))
            placed[a] = k
        if obstacles is None:
            if placed[b] != k:
                tb = prim_t[k, b]
                self.objects[b].setTransform(fcl.Transform(tb[:3, :3], tb[:3, 3]))
                placed[b] = k
            other = self.objects[b]
        else:
            other = obstacles[b].obj
        d, p1, p2 = self._pair(self.objects[a], other, witness)
        broad = None if obstacles is None else obstacles[b].broad
        if broad is not None and (d <= MESH_TOUCH or inside):  # a closed mesh: fcl has no depth
            d, p1, p2 = broad.penetration(self.prims[a][1], inverse[b] @ ta, d <= MESH_TOUCH)
            rot, off = obstacles[b].pose[:3, :3], obstacles[b].pose[:3, 3]
            return d, (rot @ p1 + off, rot @ p2 + off)
        return d, (self._robot_first(self.prims[a][1], ta, p1, p2, d) if witness else None)

    def _batch(self, q, pairs: np.ndarray, obstacles: list[Obstacle] | None, cutoff: float, gradient: bool,
               poses: np.ndarray | None, witness: bool = True) -> DistanceBatch:
        """Distances of ``pairs`` (robot primitive, obstacle) or, with ``obstacles`` None, (primitive,
        primitive) at every configuration of ``q (K, n)``; without ``witness`` (nor ``gradient``, which needs
        them) fcl's witness points are not read: ``points`` keep the primitives' and obstacles' centres."""
        witness = witness or gradient
        q, poses, prim_t, ca, cb, gap, inverse = self._gaps(q, pairs, obstacles, cutoff, poses)
        k_n, n = q.shape
        a_idx, b_idx = pairs[:, 0], pairs[:, 1]
        checked = gap <= cutoff
        dist = gap.copy()
        points = np.stack([ca, cb], axis=2).copy()
        inside = self._inside(checked, ca, b_idx, obstacles, inverse)
        placed = np.full(len(self.prims), -1)
        for k, p in zip(*np.nonzero(checked), strict=True):
            d, pts = self._exact(prim_t, k, a_idx[p], b_idx[p], obstacles, inverse, bool(inside[k, p]), witness,
                                 placed)
            dist[k, p] = d
            if pts is not None:
                points[k, p] = pts
        grad = np.zeros((k_n, len(pairs), n))
        kk, pp = np.nonzero(checked)
        if gradient and len(kk):
            u = self._units(dist[kk, pp], points[kk, pp, 0], points[kk, pp, 1], ca[kk, pp], cb[kk, pp])
            frames = self.kin._joint_frames(poses)
            jac = self._point_jacobians(frames, kk, self._prim_link[a_idx[pp]], points[kk, pp, 0])
            if obstacles is None:
                jac = jac - self._point_jacobians(frames, kk, self._prim_link[b_idx[pp]], points[kk, pp, 1])
            grad[kk, pp] = np.einsum("ad,adn->an", u, jac)
        self._q, self._poses = None, None  # the objects now sit at mixed configurations
        return DistanceBatch(dist, pairs.copy(), points, grad, checked)

    def _obstacle_pairs(self, prims, n_obstacles: int) -> np.ndarray:
        """(P, 2) every (robot primitive in ``prims``, default all; obstacle) pair."""
        chosen = range(len(self.prims)) if prims is None else prims
        return np.array([(i, k) for i in chosen for k in range(n_obstacles)], dtype=int).reshape(-1, 2)

    def obstacle_min_distance_batch(self, q, obstacles: list, *, cutoff: float = np.inf, prims=None) -> np.ndarray:
        """(K,) the least signed distance [m] of the robot primitives ``prims`` (default all) to ``obstacles`` at
        each configuration of ``q (K, n)``: what ``obstacle_distances_batch(..., gradient=False).distance.min(axis=1)``
        gives, by branch and bound. Every pair whose broad-phase bound is <= 0 (a possible penetration, whose
        estimate is not bounded below by it) is computed; the others in order of their bounds, until the next
        bound reaches the least distance found (fcl's distance of separated bodies is never below the bound)."""
        obs = [_as_obstacle(o) for o in obstacles]
        pairs = self._obstacle_pairs(prims, len(obs))
        q, _, prim_t, ca, _, gap, inverse = self._gaps(q, pairs, obs, cutoff, None)
        a_idx, b_idx = pairs[:, 0], pairs[:, 1]
        inside = self._inside(gap <= min(cutoff, 0.0), ca, b_idx, obs, inverse)
        out = np.full(len(q), np.inf)
        placed = np.full(len(self.prims), -1)
        for k in range(len(q)):
            best = np.inf
            for p in np.argsort(gap[k], kind="stable"):
                g = gap[k, p]
                if g > 0.0 and g >= best:
                    break
                if g > cutoff:  # beyond the cutoff the bound is the value (as in obstacle_distances_batch)
                    best = min(best, g)
                    continue
                d, _ = self._exact(prim_t, k, a_idx[p], b_idx[p], obs, inverse, bool(inside[k, p]), False, placed)
                best = min(best, d)
            out[k] = best
        self._q, self._poses = None, None
        return out

    def obstacle_distances(self, q, obstacles: list, *, gradient: bool = True, cutoff: float = np.inf,
                           poses: np.ndarray | None = None) -> DistanceSet:
        """Signed distance of every robot primitive to every obstacle at ``q (n,)``.

        Pairs whose broad-phase bound (the bounding spheres' gap, or the tighter one of a mesh or box obstacle) is
        beyond ``cutoff`` [m] skip fcl: their distance is that lower bound and their gradient zero.
        """
        if np.ndim(q) != 1:
            raise InvalidInputError("obstacle_distances takes one configuration q of shape (n,)")
        batch = self.obstacle_distances_batch(np.asarray(q, dtype=float)[None], obstacles, gradient=gradient,
                                              cutoff=cutoff, poses=None if poses is None else poses[None])
        return batch.at(0)

    def obstacle_distances_batch(self, q, obstacles: list, *, gradient: bool = True, cutoff: float = np.inf,
                                 poses: np.ndarray | None = None, prims=None, witness: bool = True) -> DistanceBatch:
        """:meth:`obstacle_distances` for every configuration of ``q (K, n)`` (a whole trajectory):
        one batched kinematics pass, fcl only for pairs within ``cutoff``, Jacobians in one batch.
        ``prims`` restricts the robot primitives (indices into ``self.prims``; default all); ``witness`` False
        (with ``gradient`` False) skips the witness points (``points`` then hold centres): distances only."""
        obs = [_as_obstacle(o) for o in obstacles]
        pairs = self._obstacle_pairs(prims, len(obs))
        return self._batch(q, pairs, obs, cutoff, gradient, poses, witness)

    def self_distances(self, q, *, gradient: bool = True, cutoff: float = np.inf) -> DistanceSet:
        """Signed distances of the non-adjacent primitive pairs at ``q (n,)`` (``cutoff`` as in
        :meth:`obstacle_distances`)."""
        if np.ndim(q) != 1:
            raise InvalidInputError("self_distances takes one configuration q of shape (n,)")
        return self.self_distances_batch(np.asarray(q)[None], gradient=gradient, cutoff=cutoff).at(0)

    def self_distances_batch(self, q, *, gradient: bool = True, cutoff: float = np.inf,
                             poses: np.ndarray | None = None) -> DistanceBatch:
        """:meth:`self_distances` for every configuration of ``q (K, n)``."""
        return self._batch(q, self.self_pairs, None, cutoff, gradient, poses)
