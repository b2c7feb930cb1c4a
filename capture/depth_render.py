"""Depth images of triangle meshes from PyBullet's camera: synthetic Kinect frames and test data.

A headless PyBullet client (DIRECT, :func:`electrograsp.sim.bullet.bullet_client`) holds the meshes as
visual shapes; ``getCameraImage`` with the TinyRenderer rasterises them, and the OpenGL depth buffer is
linearised to metric depth along the optical axis::

    from capture.depth_render import DepthRenderer, look_at

    with DepthRenderer([bottle, table], Intrinsics()) as renderer:
        depth = renderer.render(look_at(eye=[0.6, 0.0, 0.4], target=[0.0, 0.0, 0.1]))   # (480, 640) [m]

Conventions (as :mod:`capture.kinect`): poses ``world_from_camera (4, 4)`` of the optical frame
(x right, y down, z forward); the depth image holds ``z`` [m] with 0 where no mesh is hit (background);
pixel ``(u, v)`` samples the ray through ``X/Z = (u - cx) / fx``, ``Y/Z = (v - cy) / fy``.

The projection matrix is built from the intrinsics. TinyRenderer samples pixel column ``k`` at viewport
x = k and row ``k`` at viewport y = H - 1 - k (measured against the edges of rendered squares: with the
textbook half-pixel offsets the image is shifted by half a pixel right and up); :func:`projection_matrix`
maps pixel centres onto those sample points, so silhouette edges fall on the pixel centres' rays. Only
triangles facing the camera are drawn (back faces are culled): meshes must be closed and wound outward.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Sequence
from typing import Any

import numpy as np
import trimesh

from electrograsp.errors import InvalidInputError

from .kinect import KINECT_V1, Intrinsics, _check_pose

__all__ = [
    "DEFAULT_FAR",
    "DEFAULT_NEAR",
    "DepthRenderer",
    "linearise_depth",
    "look_at",
    "orbit_poses",
    "projection_matrix",
    "render_depth",
    "room_mesh",
    "table_mesh",
]

log = logging.getLogger(__name__)

#: Near and far clipping distances [m] of the render camera; depth beyond ``far`` is background. The
#: float32 depth buffer then resolves z to about ``z^2 (far - near) / (far near) * 6e-8``: 1 um at 1 m.
DEFAULT_NEAR = 0.05
DEFAULT_FAR = 10.0
#: A depth-buffer value at or above ``1 - BACKGROUND_EPS`` is the cleared buffer (background).
BACKGROUND_EPS = 1e-6
#: Optical frame (x right, y down, z forward) to OpenGL camera frame (x right, y up, z backward).
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])

MeshSpec = trimesh.Trimesh | tuple[trimesh.Trimesh, np.ndarray]


def projection_matrix(intrinsics: Intrinsics, near: float = DEFAULT_NEAR, far: float = DEFAULT_FAR) -> np.ndarray:
    """OpenGL projection ``(4, 4)`` (row-major; PyBullet wants its transpose flattened) of a pinhole camera.

    Maps the OpenGL camera frame to clip space so that pixel ``(u, v)`` of TinyRenderer samples the ray of
    ``intrinsics`` through ``(u, v)``: ``ndc_x = 2 u / W - 1``, ``ndc_y = 1 - 2 (v + 1) / H`` at the pixel
    centres (TinyRenderer's viewport sampling, see the module docstring), depth mapped to [-1, 1] between
    ``near`` and ``far`` [m].
    """
    if not 0 < near < far:
        raise InvalidInputError(f"need 0 < near < far, got near={near!r}, far={far!r}")
    w, h = float(intrinsics.width), float(intrinsics.height)
    return np.array([
        [2.0 * intrinsics.fx / w, 0.0, 1.0 - 2.0 * intrinsics.cx / w, 0.0],
        [0.0, 2.0 * intrinsics.fy / h, 2.0 * (intrinsics.cy + 1.0) / h - 1.0, 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2.0 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0],
    ])


def linearise_depth(buffer: np.ndarray, near: float = DEFAULT_NEAR, far: float = DEFAULT_FAR) -> np.ndarray:
    """OpenGL depth-buffer values in [0, 1] to metric depth ``z`` [m] along the optical axis; background -> 0.

    The buffer holds ``d = (ndc_z + 1) / 2`` with ``ndc_z = (f + n) / (f - n) - 2 f n / ((f - n) z)``, so
    ``z = f n / (f - (f - n) d)``.
    """
    d = np.asarray(buffer, dtype=np.float64)
    z = far * near / (far - (far - near) * d)
    return np.where(d >= 1.0 - BACKGROUND_EPS, 0.0, z)


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """``world_from_camera (4, 4)`` of an optical frame at ``eye`` [m] whose z axis points at ``target``,
    with the image's "up" (-y) as close to ``up`` as possible."""
    eye_a, target_a, up_a = (np.asarray(x, dtype=np.float64) for x in (eye, target, up))
    forward = target_a - eye_a
    dist = np.linalg.norm(forward)
    if not dist > 0:
        raise InvalidInputError(f"look_at: eye and target coincide at {eye_a.tolist()}")
    z = forward / dist
    x = np.cross(z, up_a)
    if np.linalg.norm(x) < 1e-9:
        raise InvalidInputError(f"look_at: up {up_a.tolist()} is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, eye_a
    return pose


def orbit_poses(target: Sequence[float], distance: float, elevations_deg: Sequence[float], n_azimuth: int,
                *, azimuth_offset_deg: float = 0.0) -> np.ndarray:
    """Camera poses ``(n, 4, 4)`` on circles around ``target`` [m] looking at it: ``n_azimuth`` equally spaced
    azimuths (about world z, from +x, offset by ``azimuth_offset_deg``) at each elevation [deg] above the
    horizontal plane, ``distance`` [m] from the target."""
    if not distance > 0 or n_azimuth < 1:
        raise InvalidInputError(f"orbit_poses needs distance > 0 and n_azimuth >= 1, got {distance!r}, {n_azimuth!r}")
    t = np.asarray(target, dtype=np.float64)
    poses = []
    for k, elev in enumerate(elevations_deg):
        e = np.radians(elev)
        for i in range(n_azimuth):
            # stagger the rings by half a step so that the views of two rings do not line up
            a = np.radians(azimuth_offset_deg) + 2.0 * np.pi * (i + 0.5 * (k % 2)) / n_azimuth
            eye = t + distance * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
            poses.append(look_at(eye, t))
    return np.array(poses).reshape(-1, 4, 4)


def table_mesh(extent: float = 0.6, thickness: float = 0.03) -> trimesh.Trimesh:
    """A square table top ``extent`` x ``extent`` [m], ``thickness`` [m] thick, its top face on z = 0 (where
    the library's objects stand), centred on the z axis."""
    if not (extent > 0 and thickness > 0):
        raise InvalidInputError(f"table_mesh needs a positive extent and thickness, got {extent!r}, {thickness!r}")
    top = trimesh.creation.box(extents=[extent, extent, thickness])
    top.apply_translation([0.0, 0.0, -thickness / 2.0])
    return top


def room_mesh(lower: Sequence[float] = (-1.5, -1.5, -0.75),
              upper: Sequence[float] = (1.5, 1.5, 1.5)) -> trimesh.Trimesh:
    """An axis-aligned box [m] wound inward (visible from inside): walls, floor and ceiling behind the scene,
    so that every ray of a synthetic frame returns a depth, as in a real room (rays into the void would be
    missing pixels, which carve nothing in a TSDF). The default room is 3 x 3 m, the floor 0.75 m below
    the table top at z = 0, within the Kinect's 4 m range from anywhere inside."""
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(hi > lo):
        raise InvalidInputError(f"room_mesh needs lower < upper (3 values each), got {lower!r}, {upper!r}")
    box = trimesh.creation.box(extents=hi - lo)
    box.apply_translation((lo + hi) / 2.0)
    box.invert()
    return box


def _mesh_specs(meshes: MeshSpec | Sequence[MeshSpec]) -> list[tuple[trimesh.Trimesh, np.ndarray]]:
    if isinstance(meshes, trimesh.Trimesh) or (isinstance(meshes, tuple) and len(meshes) == 2
                                               and isinstance(meshes[0], trimesh.Trimesh)):
        meshes = [meshes]  # type: ignore[list-item]
    out = []
    for i, spec in enumerate(meshes):  # type: ignore[union-attr]
        mesh, pose = (spec, np.eye(4)) if isinstance(spec, trimesh.Trimesh) else spec
        if not isinstance(mesh, trimesh.Trimesh):
            raise InvalidInputError(f"mesh {i} must be a trimesh.Trimesh or (Trimesh, pose), got {type(mesh).__name__}")
        if len(mesh.faces) == 0:
            raise InvalidInputError(f"mesh {i} has no faces")
        out.append((mesh, _check_pose(pose, f"pose of mesh {i}")))
    if not out:
        raise InvalidInputError("DepthRenderer needs at least one mesh")
    return out


class DepthRenderer:
    """Render depth images of a fixed set of meshes from many camera poses in one PyBullet client.

    Parameters
    ----------
    meshes
      A ``trimesh.Trimesh``, or a sequence of meshes or ``(mesh, world_from_mesh (4, 4))`` pairs [m]. Closed,
      outward-wound surfaces (back faces are culled).
    intrinsics
      The camera; images are ``intrinsics.shape``.
    near, far
      Clipping distances [m]; nothing nearer than ``near`` is drawn, depth beyond ``far`` is background.

    Use as a context manager (``with DepthRenderer(...) as r:``) or call :meth:`close`; the client is
    disconnected on every path.
    """

    def __init__(self, meshes: MeshSpec | Sequence[MeshSpec], intrinsics: Intrinsics = KINECT_V1, *,
                 near: float = DEFAULT_NEAR, far: float = DEFAULT_FAR) -> None:
        self.intrinsics = intrinsics
        self.near, self.far = float(near), float(far)
        self._projection = projection_matrix(intrinsics, self.near, self.far)
        self._specs = _mesh_specs(meshes)
        self._stack: contextlib.ExitStack | None = None
        self._client: Any = None
        self._bodies: list[int] = []

    def __enter__(self) -> DepthRenderer:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Connect the PyBullet client and load the meshes (idempotent)."""
        if self._client is not None:
            return
        import pybullet as pb

        from electrograsp.sim.bullet import bullet_client, capture_native_output

        stack = contextlib.ExitStack()
        try:
            with capture_native_output() as native:
                self._client = stack.enter_context(bullet_client())
                for mesh, pose in self._specs:
                    vis = self._client.createVisualShape(
                        pb.GEOM_MESH, vertices=np.asarray(mesh.vertices, dtype=np.float64).tolist(),
                        indices=np.asarray(mesh.faces, dtype=np.int64).ravel().tolist())
                    if vis < 0:
                        raise InvalidInputError(f"PyBullet refused a mesh of {len(mesh.faces)} triangles")
                    body = self._client.createMultiBody(baseMass=0.0, baseVisualShapeIndex=vis)
                    self._bodies.append(body)
                    self._place(len(self._bodies) - 1, pose)
            log.debug("pybullet: %s", native[0].strip() if native else "")
        except BaseException:
            stack.close()
            self._client = None
            self._bodies = []
            raise
        self._stack = stack

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self._stack is not None:
            self._stack.close()
        self._stack, self._client, self._bodies = None, None, []

    def _place(self, index: int, pose: np.ndarray) -> None:
        from scipy.spatial.transform import Rotation

        quat_xyzw = Rotation.from_matrix(pose[:3, :3]).as_quat()  # PyBullet and scipy are (x, y, z, w)
        self._client.resetBasePositionAndOrientation(self._bodies[index], pose[:3, 3].tolist(), quat_xyzw.tolist())

    def set_pose(self, index: int, world_from_mesh: np.ndarray) -> None:
        """Move mesh ``index`` (in the order given) to ``world_from_mesh (4, 4)``."""
        if self._client is None:
            raise InvalidInputError("DepthRenderer is closed; use it as a context manager or call open()")
        if not 0 <= index < len(self._bodies):
            raise InvalidInputError(f"mesh index {index!r} out of range 0..{len(self._bodies) - 1}")
        self._place(index, _check_pose(world_from_mesh, "world_from_mesh"))

    def render(self, world_from_camera: np.ndarray) -> np.ndarray:
        """Depth image ``(H, W)`` [m] (z along the optical axis, 0 = background) seen from
        ``world_from_camera (4, 4)`` (optical frame: x right, y down, z forward)."""
        import pybullet as pb

        if self._client is None:
            raise InvalidInputError("DepthRenderer is closed; use it as a context manager or call open()")
        pose = _check_pose(world_from_camera)
        view = np.linalg.inv(pose @ _OPTICAL_TO_GL)  # OpenGL view matrix: gl_camera_from_world
        w, h = int(self.intrinsics.width), int(self.intrinsics.height)
        img = self._client.getCameraImage(
            w, h, viewMatrix=view.T.ravel().tolist(), projectionMatrix=self._projection.T.ravel().tolist(),
            renderer=pb.ER_TINY_RENDERER, flags=pb.ER_NO_SEGMENTATION_MASK)
        buffer = np.reshape(np.asarray(img[3], dtype=np.float64), (h, w))
        return linearise_depth(buffer, self.near, self.far)


def render_depth(meshes: MeshSpec | Sequence[MeshSpec], world_from_camera: np.ndarray | Sequence[np.ndarray],
                 intrinsics: Intrinsics = KINECT_V1, *, near: float = DEFAULT_NEAR,
                 far: float = DEFAULT_FAR) -> np.ndarray:
    """Depth image(s) [m] of ``meshes`` from one pose ``(4, 4)`` -> ``(H, W)``, or several ``(n, 4, 4)`` ->
    ``(n, H, W)``; see :class:`DepthRenderer`."""
    poses = np.asarray(world_from_camera, dtype=np.float64)
    single = poses.ndim == 2
    with DepthRenderer(meshes, intrinsics, near=near, far=far) as renderer:
        images = [renderer.render(p) for p in poses.reshape(-1, 4, 4)]
    return images[0] if single else np.array(images)
