"""The planning scene: the table the object stands on and the obstacles on it, as the planner's
collision obstacles (the robot's base frame) and as meshes (the object frame).

The table is the PyBullet verification's (``sim._scene.add_table``): TABLE_EXTENTS, axis-aligned in the
world, centred under the object, its top where the object's lowest point is.
"""

from __future__ import annotations

import numpy as np
import trimesh

from ..kinematics import obstacle_from_mesh
from ..kinematics.collision import Obstacle, obstacle_box

__all__ = ["TABLE_EXTENTS", "planning_scene", "scene_obstacle", "table_box", "table_obstacle"]

#: The table under the object (extents [m], top at the table height): an obstacle of every plan, the same
#: box the PyBullet verification stands the object on.
TABLE_EXTENTS = (0.8, 0.8, 0.04)


def _table_pose(table_z: float, world_from_object: np.ndarray | None = None) -> np.ndarray:
    """Pose (4, 4) of the table box's centre in the object frame, its top at ``table_z`` (object frame): with
    ``world_from_object (4, 4)``, the verification's table (axis-aligned in the world, centred under the
    object's origin), else one aligned with the object frame."""
    pose = np.eye(4)
    pose[2, 3] = table_z - TABLE_EXTENTS[2] / 2.0
    if world_from_object is None:
        return pose
    wfo = np.asarray(world_from_object, float)
    world = np.eye(4)
    world[:2, 3] = wfo[:2, 3]
    world[2, 3] = (wfo @ [0.0, 0.0, table_z, 1.0])[2] - TABLE_EXTENTS[2] / 2.0
    return np.linalg.inv(wfo) @ world


def table_box(table_z: float, world_from_object: np.ndarray | None = None) -> trimesh.Trimesh:
    """The table the object stands on (object frame, top at ``table_z``): TABLE_EXTENTS centred under the
    object, as the verification's (see :func:`_table_pose`)."""
    return trimesh.creation.box(extents=TABLE_EXTENTS, transform=_table_pose(table_z, world_from_object))


def table_obstacle(table_z: float, base_from_object: np.ndarray,
                   world_from_object: np.ndarray | None = None) -> Obstacle:
    """The table of :func:`table_box` as an fcl box in the robot's base frame: a convex primitive, so a link
    sinking into it has an exact signed distance (depth and direction), where a mesh's is an estimate."""
    return obstacle_box(TABLE_EXTENTS, np.asarray(base_from_object, float) @ _table_pose(table_z, world_from_object))


def scene_obstacle(mesh: trimesh.Trimesh, base_from_object: np.ndarray) -> Obstacle:
    """An obstacle given in the object frame, as the planner's (robot's base frame): a
    ``trimesh.primitives.Box`` becomes an exact fcl box (an exact signed distance, also inside it), any other
    mesh an fcl BVH (inside it, the broad phase's depth estimate: :meth:`.MeshBroadPhase.penetration`)."""
    base_from_object = np.asarray(base_from_object, float)
    if isinstance(mesh, trimesh.primitives.Box):
        return obstacle_box(mesh.primitive.extents, base_from_object @ mesh.primitive.transform)
    return obstacle_from_mesh(mesh, base_from_object)


def planning_scene(obstacles, base_from_object: np.ndarray, table_z: float,
           world_from_object: np.ndarray | None) -> list[Obstacle]:
    """The obstacles (object frame, see :func:`scene_obstacle`) and the table, in the robot's base frame."""
    return [*(scene_obstacle(m, base_from_object) for m in obstacles),
            table_obstacle(table_z, base_from_object, world_from_object)]
