"""Building blocks of the verification world: poses, the table, the object, obstacles, contacts.

Frames: every pose is a 4x4 matrix ``world_from_x``; PyBullet's (x, y, z, w) quaternions appear only at
the calls into PyBullet. PyBullet reports a body's base pose at its centre of mass (the URDF inertial
frame); :func:`link_frame` returns the link frame instead, for the base too.

The object's collision shape (:func:`object_collision_shape`): a dynamic PyBullet body with a
``GEOM_MESH`` collides as the convex hull of the mesh, which fills every concavity (the spray bottle's
finger gap behind its trigger, a bowl's cavity). A non-convex mesh is therefore split into convex parts
by PyBullet's V-HACD (``pybullet.vhacd``) and loaded as the compound of their hulls (an OBJ with one
object per part); the decomposition is cached on disk by a hash of the mesh and the V-HACD settings. At
``VHACD_RESOLUTION`` voxels and ``VHACD_CONCAVITY`` the spray bottle becomes 3 parts in about 1.3 s and
a ray through its finger gap passes freely (the plain hull blocks it).
"""

from __future__ import annotations

import logging
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pybullet as pb
import trimesh
from scipy.spatial.transform import Rotation

from .._cache import atomic_write_bytes, cache_key
from ..errors import InvalidInputError

__all__ = [
    "Contact",
    "Obstacle",
    "add_floor",
    "add_object",
    "add_obstacle",
    "add_table",
    "contacts_between",
    "link_frame",
    "net_force",
    "pose_from_pb",
    "pose_to_pb",
]

log = logging.getLogger(__name__)

#: V-HACD voxel resolution and largest concavity [m] of a part: fine enough that the spray bottle's
#: 16 mm finger gap stays open (100000 voxels give one or two parts that close it).
VHACD_RESOLUTION = 400_000
VHACD_CONCAVITY = 0.0005
#: V-HACD's largest number of vertices of a convex part.
VHACD_MAX_VERTICES = 64
#: A mesh whose convex hull is within this relative volume of the mesh counts as convex.
CONVEX_VOLUME_TOL = 0.01
#: Largest deviation of ``R^T R`` from the identity, and of ``det R`` from 1, of a rigid pose.
RIGID_TOL = 1e-6
#: Colours (RGBA) of the rendered scene.
TABLE_RGBA = (0.55, 0.42, 0.30, 1.0)
OBJECT_RGBA = (0.85, 0.25, 0.20, 1.0)
OBSTACLE_RGBA = (0.25, 0.45, 0.85, 1.0)

ObjectCollision = Literal["auto", "hull", "vhacd"]


def pose_to_pb(pose: np.ndarray) -> tuple[list[float], list[float]]:
    """``(position (3,), quaternion xyzw (4,))`` of a 4x4 pose, as lists for PyBullet."""
    pose = np.asarray(pose, dtype=float)
    return pose[:3, 3].tolist(), Rotation.from_matrix(pose[:3, :3]).as_quat().tolist()


def pose_from_pb(position, quat_xyzw) -> np.ndarray:
    """The 4x4 pose of a PyBullet position and (x, y, z, w) quaternion."""
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(np.asarray(quat_xyzw, dtype=float)).as_matrix()
    pose[:3, 3] = position
    return pose


def check_rigid(pose, what: str) -> np.ndarray:
    """``pose`` as a (4, 4) float array; raise :class:`InvalidInputError` unless it is a finite rigid motion."""
    try:
        arr = np.array(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what} must be a (4, 4) array of numbers, got {pose!r}") from exc
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise InvalidInputError(f"{what} must be a finite (4, 4) pose, got shape {arr.shape}")
    rot = arr[:3, :3]
    if (np.abs(rot.T @ rot - np.eye(3)).max() > RIGID_TOL or abs(np.linalg.det(rot) - 1.0) > RIGID_TOL
            or np.abs(arr[3] - [0, 0, 0, 1]).max() > 0):
        raise InvalidInputError(f"{what} must be a rigid motion (orthonormal rotation with det +1, last row "
                                f"0 0 0 1), got\n{arr}")
    return arr


def link_frame(client, body: int, link: int) -> np.ndarray:
    """World pose (4, 4) of the URDF frame of ``link`` (-1: the base), not its centre of mass."""
    if link >= 0:
        state = client.getLinkState(body, link, computeForwardKinematics=True)
        return pose_from_pb(state[4], state[5])
    com = pose_from_pb(*client.getBasePositionAndOrientation(body))
    info = client.getDynamicsInfo(body, -1)
    return com @ np.linalg.inv(pose_from_pb(info[3], info[4]))


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle of the verification world, posed in the WORLD frame (a table top is z = 0).

    Not :class:`electrograsp.kinematics.Obstacle` (an fcl object in the robot's base frame, for the
    planner): :meth:`for_planning` converts. Build one with :meth:`box` or :meth:`from_mesh`.
    """

    kind: Literal["box", "mesh"]  # primitive type
    pose: np.ndarray = field(repr=False)  # (4, 4) world from obstacle frame (the box's centre for a box)
    extents: np.ndarray | None = field(default=None, repr=False)  # (3,) [m] full box sizes (kind "box")
    mesh: trimesh.Trimesh | None = field(default=None, repr=False)  # [m] in the obstacle frame (kind "mesh")
    name: str = "obstacle"  # used in collision reports

    @classmethod
    def box(cls, extents, pose, *, name: str = "box") -> Obstacle:
        """A box of full ``extents (3,)`` [m] centred at ``pose (4, 4)`` (world)."""
        ext = np.array(extents, dtype=float)
        if ext.shape != (3,) or not np.isfinite(ext).all() or (ext <= 0).any():
            raise InvalidInputError(f"box extents must be three positive numbers [m], got {extents!r}")
        return cls("box", check_rigid(pose, f"pose of obstacle {name!r}"), extents=ext, name=name)

    @classmethod
    def from_mesh(cls, mesh: trimesh.Trimesh, pose, *, name: str = "mesh") -> Obstacle:
        """A static mesh [m] (collides as its triangles, concave allowed) at ``pose (4, 4)`` (world)."""
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise InvalidInputError(f"obstacle {name!r} needs a trimesh.Trimesh with faces, got {type(mesh).__name__}")
        return cls("mesh", check_rigid(pose, f"pose of obstacle {name!r}"), mesh=mesh, name=name)

    def for_planning(self, base_pose):
        """This obstacle as a :class:`electrograsp.kinematics.Obstacle` in the frame of a robot whose base
        sits at ``base_pose (4, 4)`` (world)."""
        from ..kinematics import obstacle_box, obstacle_from_mesh

        local = np.linalg.inv(check_rigid(base_pose, "base_pose")) @ self.pose
        if self.kind == "box":
            return obstacle_box(self.extents, local)
        return obstacle_from_mesh(self.mesh, local)


@dataclass(frozen=True)
class Contact:
    """One robot-object contact point: ``position (3,)`` [m] on the object (world), ``normal (3,)`` unit,
    pointing INTO the object (the convention of :mod:`electrograsp.grasp`), ``force`` [N] normal force,
    ``distance`` [m] signed (negative: penetration), ``friction (3,)`` [N] the friction force on the object
    (world frame; tangential)."""

    link: str
    position: np.ndarray
    normal: np.ndarray
    force: float
    distance: float
    friction: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def total(self) -> np.ndarray:
        """(3,) [N] the whole force of this contact on the object (world): normal push plus friction."""
        return self.force * self.normal + self.friction

    def to_dict(self) -> dict:
        return {"link": self.link, "position": [float(v) for v in self.position],
                "normal": [float(v) for v in self.normal], "force": float(self.force),
                "distance": float(self.distance), "friction": [float(v) for v in self.friction]}


def net_force(contacts) -> np.ndarray:
    """(3,) [N] the sum of ``contacts``' forces on the object (world frame; :attr:`Contact.total`)."""
    return np.sum([c.total for c in contacts], axis=0) if len(contacts) else np.zeros(3)


def contacts_between(client, body_a: int, body_b: int, link_names: dict[int, str] | None = None, *,
                     min_force: float = 0.0) -> list[Contact]:
    """Contacts of ``body_a`` on ``body_b`` after the last step, with normals pointing INTO ``body_b``.

    PyBullet's ``contactNormalOnB`` is the normal on B pointing towards A, i.e. out of B; it is negated
    here. Its two lateral friction forces along their directions are the friction on B (checked: a held object's
    contacts sum to its weight, upwards). ``link_names`` names ``body_a``'s link indices; contacts with
    ``force <= min_force`` are dropped.
    """
    out = []
    for c in client.getContactPoints(bodyA=body_a, bodyB=body_b):
        force = float(c[9])
        if force <= min_force:
            continue
        link = (link_names or {}).get(c[3], str(c[3]))
        friction = c[10] * np.array(c[11], dtype=float) + c[12] * np.array(c[13], dtype=float)
        out.append(Contact(link, np.array(c[6], dtype=float), -np.array(c[7], dtype=float), force, float(c[8]),
                           friction))
    return out


def add_table(client, center_xy, half_extents, friction: float) -> int:
    """A static box whose top face is z = 0, centred under ``center_xy (2,)`` [m]."""
    he = [float(v) for v in half_extents]
    col = client.createCollisionShape(pb.GEOM_BOX, halfExtents=he)
    vis = client.createVisualShape(pb.GEOM_BOX, halfExtents=he, rgbaColor=TABLE_RGBA)
    body = client.createMultiBody(0.0, col, vis, [float(center_xy[0]), float(center_xy[1]), -he[2]])
    client.changeDynamics(body, -1, lateralFriction=friction)
    return body


def add_floor(client, z: float) -> int:
    """A static infinite plane at height ``z`` [m] (catches an object that falls off the table)."""
    col = client.createCollisionShape(pb.GEOM_PLANE)
    return client.createMultiBody(0.0, col, -1, [0.0, 0.0, float(z)])


def add_obstacle(client, obstacle: Obstacle, friction: float) -> int:
    """A static body for ``obstacle`` (boxes as boxes, meshes as concave triangle meshes)."""
    pos, quat = pose_to_pb(obstacle.pose)
    if obstacle.kind == "box":
        he = (obstacle.extents / 2).tolist()
        col = client.createCollisionShape(pb.GEOM_BOX, halfExtents=he)
        vis = client.createVisualShape(pb.GEOM_BOX, halfExtents=he, rgbaColor=OBSTACLE_RGBA)
    else:
        v = np.asarray(obstacle.mesh.vertices, dtype=float).tolist()
        f = np.asarray(obstacle.mesh.faces, dtype=int).reshape(-1).tolist()
        col = client.createCollisionShape(pb.GEOM_MESH, vertices=v, indices=f, flags=pb.GEOM_FORCE_CONCAVE_TRIMESH)
        vis = client.createVisualShape(pb.GEOM_MESH, vertices=v, indices=f, rgbaColor=OBSTACLE_RGBA)
    body = client.createMultiBody(0.0, col, vis, pos, quat)
    client.changeDynamics(body, -1, lateralFriction=friction)
    return body


def _is_convex(mesh: trimesh.Trimesh) -> bool:
    if mesh.is_convex:
        return True
    vol = abs(float(mesh.volume)) if mesh.is_watertight else 0.0
    return vol > 0 and mesh.convex_hull.volume <= (1.0 + CONVEX_VOLUME_TOL) * vol


def _vhacd_file(client, mesh: trimesh.Trimesh, cache_dir: Path) -> Path:
    """The cached V-HACD decomposition (an OBJ, one object per convex part) of ``mesh``."""
    v = np.ascontiguousarray(mesh.vertices, dtype=float)
    f = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    key = cache_key("vhacd", v, f, VHACD_RESOLUTION, VHACD_CONCAVITY, VHACD_MAX_VERTICES)[:32]
    out = Path(cache_dir) / f"vhacd-{key}.obj"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent) as tmp:
        src, dst = Path(tmp) / "in.obj", Path(tmp) / "out.obj"
        atomic_write_bytes(src, trimesh.exchange.obj.export_obj(mesh, include_normals=False).encode())
        pb.vhacd(str(src), str(dst), str(Path(tmp) / "log.txt"), resolution=VHACD_RESOLUTION,
                 concavity=VHACD_CONCAVITY, maxNumVerticesPerCH=VHACD_MAX_VERTICES,
                 physicsClientId=client._client)
        if not dst.exists() or dst.stat().st_size == 0:
            raise InvalidInputError("V-HACD could not decompose the object mesh; pass object_collision='hull'")
        os.replace(dst, out)
    log.info("V-HACD decomposition of the object (%d faces) cached in %s", len(f), out)
    return out


def object_collision_shape(client, mesh: trimesh.Trimesh, method: ObjectCollision, cache_dir: Path) -> tuple[int, str]:
    """A collision shape for the dynamic object and the method used (``"hull"`` or ``"vhacd"``)."""
    if method == "auto":
        method = "hull" if _is_convex(mesh) else "vhacd"
    if method == "hull":
        return client.createCollisionShape(pb.GEOM_MESH, vertices=np.asarray(mesh.vertices).tolist()), "hull"
    path = _vhacd_file(client, mesh, cache_dir)
    return client.createCollisionShape(pb.GEOM_MESH, fileName=str(path)), "vhacd"


def _inertia(mesh: trimesh.Trimesh, mass: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre of mass (3,), principal axes (3, 3) (columns, det +1) and principal moments (3,) [kg m^2]
    of a uniform solid of ``mass`` [kg] (the mesh's convex hull if the mesh encloses no volume)."""
    solid = mesh if mesh.is_watertight and abs(mesh.volume) > 0 else mesh.convex_hull
    inertia = np.asarray(solid.moment_inertia, dtype=float) * (mass / float(solid.mass))  # about the COM
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return np.asarray(solid.center_mass, dtype=float), axes, moments


def add_object(client, mesh: trimesh.Trimesh, world_from_object: np.ndarray, *, mass: float, friction: float,
               spinning_friction: float, rolling_friction: float, collision: ObjectCollision,
               cache_dir: Path) -> tuple[int, str]:
    """The dynamic object (uniform density, exact mesh inertia) at ``world_from_object``; returns the body
    id and the collision method used."""
    col, method = object_collision_shape(client, mesh, collision, cache_dir)
    vis = client.createVisualShape(pb.GEOM_MESH, vertices=np.asarray(mesh.vertices, dtype=float).tolist(),
                                   indices=np.asarray(mesh.faces, dtype=int).reshape(-1).tolist(),
                                   rgbaColor=OBJECT_RGBA)
    com, axes, moments = _inertia(mesh, mass)
    pos, quat = pose_to_pb(world_from_object)
    body = client.createMultiBody(mass, col, vis, pos, quat, baseInertialFramePosition=com.tolist(),
                                  baseInertialFrameOrientation=Rotation.from_matrix(axes).as_quat().tolist())
    client.changeDynamics(body, -1, lateralFriction=friction, spinningFriction=spinning_friction,
                          rollingFriction=rolling_friction, localInertiaDiagonal=moments.tolist())
    return body, method
