"""Force closure of the interaction points projected onto the object's surface, as an AICO task map.

Each chosen interaction point x_i(q) is projected onto the surface along its field line (the paper's
projection, :meth:`BakedField.project`), giving contact s_i with the inward normal n_i (the mesh's
area-weighted vertex normals interpolated barycentrically at s_i, so n_i is continuous across edges).
The map is the smoothed Q-distance of :func:`electrograsp.grasp.smooth_quality` at these contacts
(m = 1; positive only if force closure), with friction ``mu`` and a linearised cone of ``edges``.

Its Jacobian is by central differences in q, as in the paper (the projection is a look-up, the quality
an optimisation): for K configurations all 2 n K perturbed configurations go through the kinematics and
the projection in one batch; only the quality is evaluated one configuration at a time. A final-step
task (the usual use) costs 2 n + 1 quality evaluations per sweep.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..grasp import smooth_quality
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel
from .task import TaskMap

__all__ = ["ForceClosureMap", "surface_contacts"]

#: Central-difference step in the joints [rad]: above the projection's look-up noise, below the scale
#: on which the contacts move across the surface's curvature.
FD_STEP = 1e-4
#: Default temperature of the smooth quality for planning: smoother than the measure's default (which
#: targets the sign), so the cost landscape has useful slopes far from the optimum.
PLANNING_TEMPERATURE = 1e-3


def surface_contacts(field, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Surface points (P, 3) [m] of ``points (P, 3)`` projected along field lines, and inward unit
    normals (P, 3) interpolated from the vertex normals of the object's mesh."""
    obj = getattr(field, "obj", field)
    surface = field.project(points)
    closest, tri, _ = obj.closest(surface)
    mesh = obj.mesh
    faces = np.asarray(mesh.faces)[tri]  # (P, 3) vertex indices
    v = np.asarray(mesh.vertices)[faces]  # (P, 3, 3)
    # Barycentric coordinates of the closest point in its triangle.
    e0, e1, ep = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], closest - v[:, 0]
    d00 = np.einsum("pi,pi->p", e0, e0)
    d01 = np.einsum("pi,pi->p", e0, e1)
    d11 = np.einsum("pi,pi->p", e1, e1)
    d20 = np.einsum("pi,pi->p", ep, e0)
    d21 = np.einsum("pi,pi->p", ep, e1)
    den = d00 * d11 - d01**2
    b1 = (d11 * d20 - d01 * d21) / den
    b2 = (d00 * d21 - d01 * d20) / den
    bary = np.clip(np.stack([1.0 - b1 - b2, b1, b2], axis=1), 0.0, 1.0)
    normals = np.einsum("pv,pvx->px", bary, np.asarray(mesh.vertex_normals)[faces])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return closest, -normals


class ForceClosureMap(TaskMap):
    """Smooth force-closure quality (m = 1) of the chosen interaction points' surface projections.

    ``field`` a baked field (or charged object) in the object's frame; ``base_pose (4, 4)`` the robot
    base in that frame; ``mu`` Coulomb friction; ``edges`` of the linearised cone; ``temperature`` of
    the smooth measure. Target: the quality wanted (e.g. 0.05); the residual is plain.
    """

    name = "force_closure"
    dim = 1

    def __init__(self, model: RobotModel, field, points, *, mu: float = 0.5, edges: int = 8,
                 temperature: float = PLANNING_TEMPERATURE, kinematics: Kinematics | None = None,
                 base_pose: np.ndarray | None = None, step: float = FD_STEP) -> None:
        if len(points) < 2:
            raise InvalidInputError(f"force closure needs at least 2 contact points, got {len(points)}")
        if not (mu > 0 and edges >= 3 and temperature > 0 and step > 0):
            raise InvalidInputError("ForceClosureMap needs mu > 0, edges >= 3, temperature > 0 and step > 0")
        self.model = model
        self.field = field
        self.kin = kinematics or Kinematics(model)
        idx = np.array([model.point_index(p) if isinstance(p, str) else int(p) for p in points], dtype=int)
        self.links = self.kin.point_links[idx]
        self.offsets = self.kin.point_offsets[idx]
        self.base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        self.mu, self.edges, self.temperature, self.step = float(mu), int(edges), float(temperature), float(step)

    def contacts(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Contacts (K, P, 3) [m] and inward normals (K, P, 3) at configurations ``q (K, n)``."""
        q = np.atleast_2d(q)
        pos = self.kin.attached(q, self.links, self.offsets, jacobian=False)[0]
        pos = pos @ self.base[:3, :3].T + self.base[:3, 3]
        k, p = pos.shape[:2]
        s, n = surface_contacts(self.field, pos.reshape(-1, 3))
        return s.reshape(k, p, 3), n.reshape(k, p, 3)

    def _quality(self, s: np.ndarray, n: np.ndarray) -> float:
        return smooth_quality(s, n, self.mu, self.edges, temperature=self.temperature)

    def evaluate(self, q):
        q = np.atleast_2d(q)
        k, dof = q.shape
        h = self.step
        pert = np.concatenate([q[:, None, :] + h * np.eye(dof), q[:, None, :] - h * np.eye(dof), q[:, None, :]],
                              axis=1)  # (K, 2n + 1, n)
        s, n = self.contacts(pert.reshape(-1, dof))
        s = s.reshape(k, 2 * dof + 1, -1, 3)
        n = n.reshape(k, 2 * dof + 1, -1, 3)
        phi = np.empty((k, 1))
        jac = np.empty((k, 1, dof))
        for i in range(k):
            vals = np.array([self._quality(s[i, j], n[i, j]) for j in range(2 * dof + 1)])
            phi[i, 0] = vals[-1]
            jac[i, 0] = (vals[:dof] - vals[dof:2 * dof]) / (2.0 * h)
        return phi, jac
