"""Batched forward kinematics and analytic Jacobians of points attached to links.

Everything is vectorised over K configurations (a whole trajectory at once): link poses
``(K, n_links, 4, 4)`` in the base frame, points ``(K, M, 3)`` [m], Jacobians ``(K, M, 3, n)`` [m/rad]
with respect to the actuated joints. The Jacobian of a point p on a link moved by revolute joint j
(world axis a_j through o_j) is a_j x (p - o_j), by prismatic joint j it is a_j; couplings enter
through ``J_actuated = J_joints @ C``.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from . import _fk_kernel as K
from .model import RobotModel

__all__ = ["Kinematics"]


def _axis_rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations (K, 3, 3) about unit ``axis (3,)`` by ``angle (K,)`` [rad] (Rodrigues)."""
    kx = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s = np.sin(angle)[:, None, None]
    c = np.cos(angle)[:, None, None]
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


class Kinematics:
    """Forward kinematics of a :class:`RobotModel` (stateless; thread-safe)."""

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        urdf = model.urdf
        self._link_index = {n: i for i, n in enumerate(model.link_names)}
        moving = {n: i for i, n in enumerate(model.joint_names)}
        # Every joint in topological order (the order links were discovered in).
        order = sorted(urdf.joints.values(), key=lambda j: self._link_index[j.child])
        self._steps = [(self._link_index[j.parent], self._link_index[j.child], j.origin, j.kind, j.axis,
                        moving.get(j.name, -1)) for j in order]
        nl, nj = len(model.link_names), len(model.joint_names)
        # ancestors[l, j]: moving joint j moves link l.
        anc = np.zeros((nl, nj), dtype=bool)
        parent_link = {self._link_index[j.child]: (self._link_index[j.parent], moving.get(j.name, -1)) for j in order}
        for l in range(nl):
            cur = l
            while cur in parent_link:
                par, mj = parent_link[cur]
                if mj >= 0:
                    anc[l, mj] = True
                cur = par
        self.ancestors = anc
        self._prismatic = np.array([urdf.joints[n].kind == "prismatic" for n in model.joint_names])
        self._joint_parent_link = np.array([self._link_index[urdf.joints[n].parent] for n in model.joint_names],
                                           dtype=int)
        self._joint_origin = np.array([urdf.joints[n].origin for n in model.joint_names]).reshape(-1, 4, 4)
        self._joint_axis = np.array([urdf.joints[n].axis for n in model.joint_names]).reshape(-1, 3)
        pts = model.points
        self.point_links = np.array([self._link_index[p.link] for p in pts], dtype=int)
        self.point_offsets = np.array([p.offset for p in pts]).reshape(-1, 3)
        px = model.proxy
        self.proxy_links = np.repeat(np.array([self._link_index[n] for n in px.link_of], dtype=int), 3)
        self.proxy_offsets = px.triangles.reshape(-1, 3)
        self._kernel_data = self._pack()

    def _pack(self) -> tuple:
        """Arrays of the compiled kernel (see :func:`._fk_kernel.fk_points`)."""
        kinds = {"fixed": K.KIND_FIXED, "revolute": K.KIND_REVOLUTE, "continuous": K.KIND_REVOLUTE,
                 "prismatic": K.KIND_PRISMATIC}
        steps = self._steps
        c = self.model.coupling
        col = np.array([int(np.flatnonzero(row)[0]) for row in c], dtype=np.int64)
        mult = np.array([row[i] for row, i in zip(c, col, strict=True)], dtype=np.float64)
        anc_start = np.zeros(len(self.model.link_names) + 1, dtype=np.int64)
        anc_start[1:] = np.cumsum(self.ancestors.sum(axis=1))
        anc_items = np.concatenate([np.flatnonzero(row) for row in self.ancestors] + [np.zeros(0, int)])
        return (col, mult, np.ascontiguousarray(self.model.coupling_offset, dtype=np.float64),
                np.array([s[0] for s in steps], dtype=np.int64), np.array([s[1] for s in steps], dtype=np.int64),
                np.array([s[2] for s in steps], dtype=np.float64).reshape(-1, 4, 4),
                np.array([kinds[s[3]] for s in steps], dtype=np.int64),
                np.array([s[4] for s in steps], dtype=np.float64).reshape(-1, 3),
                np.array([s[5] for s in steps], dtype=np.int64),
                self._joint_parent_link.astype(np.int64), np.ascontiguousarray(self._joint_origin),
                np.ascontiguousarray(self._joint_axis), self._prismatic.copy(),
                anc_start, anc_items.astype(np.int64))

    # ------------------------------------------------------------------ inputs
    def _as_q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            q = q[None, :]
        if q.ndim != 2 or q.shape[1] != self.model.dof:
            raise InvalidInputError(f"{self.model.name}: q must have shape (K, {self.model.dof}) or "
                                    f"({self.model.dof},), got {np.shape(q)}")
        if not np.isfinite(q).all():
            raise InvalidInputError(f"{self.model.name}: q contains NaN or inf")
        return q

    # ------------------------------------------------------------------ poses
    def link_poses(self, q) -> np.ndarray:
        """Poses (K, n_links, 4, 4) of every link in the base frame."""
        q = self._as_q(q)
        d = self._kernel_data
        return K.fk_poses(q, d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8])

    def _link_poses_numpy(self, q) -> np.ndarray:
        """:meth:`link_poses` in numpy (the reference the compiled kernel is tested against)."""
        q = self._as_q(q)
        qj = self.model.joint_values(q)
        k = len(q)
        poses = np.empty((k, len(self.model.link_names), 4, 4))
        poses[:, 0] = np.eye(4)
        for parent, child, origin, kind, axis, mj in self._steps:
            frame = poses[:, parent] @ origin
            if kind == "fixed" or mj < 0:
                poses[:, child] = frame
                continue
            motion = np.broadcast_to(np.eye(4), (k, 4, 4)).copy()
            if kind == "prismatic":
                motion[:, :3, 3] = axis[None, :] * qj[:, mj, None]
            else:
                motion[:, :3, :3] = _axis_rotations(axis, qj[:, mj])
            poses[:, child] = frame @ motion
        return poses

    def _joint_frames(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World axes (K, nj, 3) and origins (K, nj, 3) of the moving joints."""
        frames = poses[:, self._joint_parent_link] @ self._joint_origin  # (K, nj, 4, 4)
        axes = np.einsum("kjab,jb->kja", frames[..., :3, :3], self._joint_axis)
        return axes, frames[..., :3, 3]

    # ------------------------------------------------------------------ points
    def attached(self, q, links, offsets, *, jacobian: bool = True, poses: np.ndarray | None = None):
        """Positions (K, M, 3) [m] of points ``offsets (M, 3)`` fixed to ``links (M,)`` (indices), and
        their Jacobians (K, M, 3, n) [m/rad] w.r.t. the actuated joints (None unless ``jacobian``).

        Compiled (numba, serial: about 1 ms for 100 configurations of 30 points); given ``poses`` (from
        :meth:`link_poses`) it reuses them in numpy instead."""
        q = self._as_q(q)
        links = np.asarray(links, dtype=np.int64)
        offsets = np.ascontiguousarray(offsets, dtype=float).reshape(-1, 3)
        if poses is None:
            d = self._kernel_data
            pos, jac = K.fk_points(q, d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7], d[8], d[9], d[10], d[11],
                                   d[12], links, offsets, d[13], d[14], jacobian)
            return pos, (jac if jacobian else None)
        lp = poses[:, links]  # (K, M, 4, 4)
        pos = np.einsum("kmab,mb->kma", lp[..., :3, :3], offsets) + lp[..., :3, 3]
        if not jacobian:
            return pos, None
        axes, origins = self._joint_frames(poses)
        rel = pos[:, :, None, :] - origins[:, None, :, :]  # (K, M, nj, 3)
        jj = np.where(self._prismatic[None, None, :, None], axes[:, None, :, :],
                      np.cross(axes[:, None, :, :], rel))
        jj *= self.ancestors[links][None, :, :, None]
        jac = np.einsum("kmjd,ja->kmda", jj, self.model.coupling)
        return pos, jac

    def points(self, q, *, jacobian: bool = False):
        """Interaction points (K, M, 3) [m] (and Jacobians (K, M, 3, n) if asked)."""
        pos, jac = self.attached(q, self.point_links, self.point_offsets, jacobian=jacobian)
        return (pos, jac) if jacobian else pos

    def proxy(self, q, *, jacobian: bool = False):
        """Proxy-surface triangles (K, W, 3, 3) [m] (and vertex Jacobians (K, W, 3, 3, n) if asked)."""
        pos, jac = self.attached(q, self.proxy_links, self.proxy_offsets, jacobian=jacobian)
        k = pos.shape[0]
        tris = pos.reshape(k, -1, 3, 3)
        if not jacobian:
            return tris
        return tris, jac.reshape(k, -1, 3, 3, self.model.dof)

    def link_pose(self, q, link: str) -> np.ndarray:
        """Pose (K, 4, 4) of one link."""
        return self.link_poses(q)[:, self._link_index[link]]
