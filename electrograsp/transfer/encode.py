"""A demonstration in the object's electrostatic spaces: electric coordinates and coverage over time.

For every time slice of the (resampled) demonstration: the electric coordinates (u, v, phi) of the
hand's interaction points (:meth:`BakedField.coordinates`: u, v [rad] where the field line through the
point reaches the far sphere, phi [V]) and the coverage (flux * eps0 / Q) of the hand's proxy surface.
Nothing here is specific to the human hand: any model with interaction points and a proxy works, so a
robot's own motion can be encoded the same way (the transfer error is measured like that).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..kinematics import Kinematics
from ..kinematics.model import RobotModel

__all__ = ["Encoding", "encode", "resample", "standing_frame"]


@dataclass(frozen=True)
class Encoding:
    """``t (S,)`` [s]; ``point_names (P,)``; ``uvp (S, P, 3)`` (u, v [rad], phi [V]); ``points (S, P, 3)`` [m]
    in the object frame; ``coverage (S,)``; ``grasp_centre (S, 3)`` [m] object frame; ``flagged (S, P)``
    points whose field line passed near a saddle (their (u, v) is less reliable)."""

    t: np.ndarray
    point_names: tuple[str, ...]
    uvp: np.ndarray
    points: np.ndarray
    coverage: np.ndarray
    grasp_centre: np.ndarray
    flagged: np.ndarray

    def slices(self, index) -> Encoding:
        """The encoding at the time slices ``index`` (a slice or indices)."""
        return Encoding(self.t[index], self.point_names, self.uvp[index], self.points[index], self.coverage[index],
                        self.grasp_centre[index], self.flagged[index])

    def select(self, names) -> Encoding:
        """The encoding of the named points only, in that order."""
        idx = [self.point_names.index(n) for n in names]
        return Encoding(self.t, tuple(names), self.uvp[:, idx], self.points[:, idx], self.coverage,
                        self.grasp_centre, self.flagged[:, idx])

    def moved(self, new_from_old: np.ndarray) -> Encoding:
        """The same encoding with its positions (points, grasp centre) in another object frame: ``new_from_old``
        (4, 4) maps this frame to the new one. The electric coordinates and coverage are the field's, unchanged."""
        rot, trans = np.asarray(new_from_old, float)[:3, :3], np.asarray(new_from_old, float)[:3, 3]
        return Encoding(self.t, self.point_names, self.uvp, self.points @ rot.T + trans, self.coverage,
                        self.grasp_centre @ rot.T + trans, self.flagged)


def standing_frame(source_bounds: np.ndarray, target_bounds: np.ndarray) -> np.ndarray:
    """``target_from_source (4, 4)``: the frame change that stands a target object where a source object stood,
    on the same table: both frames' z axes up, their lowest points (``bounds (2, 3)`` [m], own frames) level,
    their origins on one vertical line. Moves a demonstration's positions onto another object (bottle to can:
    both origins at the base; a sphere centred on its origin)."""
    out = np.eye(4)
    out[2, 3] = float(np.asarray(target_bounds)[0, 2] - np.asarray(source_bounds)[0, 2])
    return out


def resample(t: np.ndarray, q: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """``steps`` evenly spaced times over ``t (F,)`` [s] and ``q (F, n)`` linearly interpolated there."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.shape[0] != len(t) or len(t) < 2 or not (np.diff(t) > 0).all():
        raise InvalidInputError("resample needs increasing times (F,) and joints (F, n) with F >= 2")
    ts = np.linspace(t[0], t[-1], steps)
    return ts, np.stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])], axis=1)


def encode(field, model: RobotModel, q: np.ndarray, t: np.ndarray, *, object_from_base: np.ndarray | None = None,
           points=None) -> Encoding:
    """Encode the motion ``q (S, n)`` at times ``t (S,)`` of ``model`` whose base sits at ``object_from_base``
    (4, 4) in the field's (object) frame; ``points`` names (default all interaction points)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    t = np.asarray(t, dtype=float)
    if len(t) != len(q):
        raise InvalidInputError(f"encode: {len(t)} times for {len(q)} configurations")
    kin = Kinematics(model)
    pose = np.eye(4) if object_from_base is None else np.asarray(object_from_base, dtype=float)
    rot, trans = pose[:3, :3], pose[:3, 3]
    names = tuple(p.name for p in model.points) if points is None else tuple(points)
    idx = [model.point_index(n) for n in names]
    pts = kin.points(q)[:, idx] @ rot.T + trans
    uvp, info = field.coordinates(pts.reshape(-1, 3), return_info=True)
    s, p = pts.shape[:2]
    from ..planning.maps import CoverageMap

    cov = CoverageMap(model, field, kinematics=kin, base_pose=pose).evaluate(q)[0][:, 0] if len(model.proxy) else \
        np.zeros(s)
    gc = model.config.get("grasp_center")
    if gc:
        centre = kin.attached(q, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][:, 0]
    else:
        centre = pts.mean(axis=1)
    centre = centre @ rot.T + trans if gc else centre
    return Encoding(t.copy(), names, uvp.reshape(s, p, 3), pts, cov, centre,
                    np.asarray(info.flagged).reshape(s, p))
