"""Force closure of the interaction points projected onto the object's surface, as an AICO task map.

Each chosen interaction point x_i(q) is projected onto the surface along its field line (the paper's
projection, :meth:`BakedField.project`), giving contact s_i with the inward normal n_i (the mesh's
area-weighted vertex normals interpolated barycentrically at s_i, so n_i is continuous across edges).
The map is the smoothed Q-distance of :func:`electrograsp.grasp.smooth_quality` at these contacts
(m = 1; positive only if force closure), with friction ``mu`` and a linearised cone of ``edges``.

Its Jacobian is by central differences, as in the paper (the projection is a look-up, the quality an
optimisation), but in the interaction points' positions rather than in q: a contact moves only with its
own point, so the 3 P coordinates are perturbed one at a time (6 P projections, in one batch) and chained
with the points' analytic Jacobians. A final-step task costs 6 P + 1 quality evaluations per sweep
(19 for three fingertips) instead of 2 n + 1 (29 for the LWR4 + SDH, 63 with the Shadow hand). The 6 P
perturbed solves start from the unperturbed one's minimisers (``warm_start``), about 5 times cheaper each
(``bench/bench_force_closure.py``).
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..grasp import smooth_quality_warm
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel
from .task import TaskMap

__all__ = ["ForceClosureMap", "surface_contacts"]

#: Central-difference step of the interaction points [m]: above the projection's look-up noise, below the
#: scale on which the contacts move across the surface's curvature (what a 1e-4 rad joint step moves a
#: point at a 0.5 m lever).
POINT_FD_STEP = 5e-5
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
    the smooth measure; ``warm_start``: the finite differences' perturbed grasps start their solves from the
    unperturbed grasp's face minimisers (:func:`~electrograsp.grasp.smooth_quality_warm`: the same values to
    round-off, a few Newton steps each instead of a continuation), False solves each from zero. Target: the
    quality wanted (e.g. 0.05); the residual is plain.
    """

    name = "force_closure"
    dim = 1
    costly = True  # ~19 smooth-quality solves per Jacobian: solvers may bring it in late (transfer.grasp_pose)

    def __init__(self, model: RobotModel, field, points, *, mu: float = 0.5, edges: int = 8,
                 temperature: float = PLANNING_TEMPERATURE, kinematics: Kinematics | None = None,
                 base_pose: np.ndarray | None = None, point_step: float = POINT_FD_STEP,
                 warm_start: bool = True) -> None:
        if len(points) < 2:
            raise InvalidInputError(f"force closure needs at least 2 contact points, got {len(points)}")
        if not (mu > 0 and edges >= 3 and temperature > 0 and point_step > 0):
            raise InvalidInputError("ForceClosureMap needs mu > 0, edges >= 3, temperature > 0 and point_step > 0")
        self.model = model
        self.field = field
        self.kin = kinematics or Kinematics(model)
        idx = np.array([model.point_index(p) if isinstance(p, str) else int(p) for p in points], dtype=int)
        self.links = self.kin.point_links[idx]
        self.offsets = self.kin.point_offsets[idx]
        self.base = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        self.mu, self.edges, self.temperature = float(mu), int(edges), float(temperature)
        self.point_step = float(point_step)
        self.warm_start = bool(warm_start)

    def contacts(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Contacts (K, P, 3) [m] and inward normals (K, P, 3) at configurations ``q (K, n)``."""
        q = np.atleast_2d(q)
        pos = self.kin.attached(q, self.links, self.offsets, jacobian=False)[0]
        pos = pos @ self.base[:3, :3].T + self.base[:3, 3]
        k, p = pos.shape[:2]
        s, n = surface_contacts(self.field, pos.reshape(-1, 3))
        return s.reshape(k, p, 3), n.reshape(k, p, 3)

    def _quality(self, s: np.ndarray, n: np.ndarray, start: np.ndarray | None = None) -> tuple[float, np.ndarray]:
        """(quality, face minimisers) of contacts ``s``, normals ``n``; solved from ``start`` if warm-starting."""
        return smooth_quality_warm(s, n, self.mu, self.edges, temperature=self.temperature,
                                   start=start if self.warm_start else None)

    def value(self, q) -> np.ndarray:
        """Quality (K, 1) alone (one quality evaluation per configuration; no Jacobian)."""
        s, n = self.contacts(q)
        return np.array([[self._quality(s[i], n[i])[0]] for i in range(len(s))])

    def evaluate(self, q):
        """Quality (K, 1) and its Jacobian (K, 1, n): central differences of the quality in the interaction
        points' positions (3 P of them: a contact moves only with its own point), chained with the points'
        analytic Jacobians; 6 P + 1 quality evaluations per configuration, whatever the robot's n."""
        q = np.atleast_2d(q)
        k, dof = q.shape
        pos, jac = self.kin.attached(q, self.links, self.offsets)
        rot = self.base[:3, :3]
        pos = pos @ rot.T + self.base[:3, 3]
        jac = np.einsum("ab,kpbn->kpan", rot, jac)  # (K, P, 3, n), object frame
        p = pos.shape[1]
        h = self.point_step
        shifts = h * np.eye(3)
        moved = np.concatenate([pos[:, :, None, :] + shifts, pos[:, :, None, :] - shifts], axis=2)  # (K, P, 6, 3)
        s0, n0 = surface_contacts(self.field, pos.reshape(-1, 3))
        s1, n1 = surface_contacts(self.field, moved.reshape(-1, 3))
        s0, n0 = s0.reshape(k, p, 3), n0.reshape(k, p, 3)
        s1, n1 = s1.reshape(k, p, 6, 3), n1.reshape(k, p, 6, 3)
        phi = np.empty((k, 1))
        out = np.empty((k, 1, dof))
        for i in range(k):
            phi[i, 0], state = self._quality(s0[i], n0[i])
            grad = np.empty((p, 3))
            for a in range(p):
                vals = []
                for c in range(6):  # the perturbed grasps start from the unperturbed one's face minimisers
                    s, n = s0[i].copy(), n0[i].copy()
                    s[a], n[a] = s1[i, a, c], n1[i, a, c]
                    vals.append(self._quality(s, n, state)[0])
                grad[a] = (np.array(vals[:3]) - np.array(vals[3:])) / (2.0 * h)
            out[i, 0] = np.einsum("pa,pan->n", grad, jac[i])
        return phi, out
