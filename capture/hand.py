"""The ``human_hand`` model fitted to Polhemus markers: tracker calibration and damped least-squares IK.

Frames and conventions
----------------------
- The tracker reports sensor poses in its transmitter frame; :func:`calibrate` finds the rigid
  ``world_from_tracker`` (4, 4) from a few points known in both frames (Kabsch least squares).
- Marker poses in the world frame: positions [m], quaternions (w, x, y, z) (the Liberty's order; PyBullet's
  is xyzw), sensor axes to world.
- The hand model's markers (``robot.yaml`` ``markers``): station, link, ``offset`` [m] (scaled with the
  hand length) and ``rpy`` [rad] of the sensor in the link frame.

The fit
-------
Per frame, the unknowns are the 26 joints (wrist pose as 3 prismatic + 3 revolute joints, then 20 hand
joints). The residual stacks, for every valid marker, the position error [m] and the orientation error
(rotation vector of R_model R_measured^T [rad]) times ``orientation_weight`` [m/rad]; a small pull to the
home posture keeps joints the markers do not see well-defined. Levenberg-Marquardt steps with a damping
per frame, accepted only if the frame's cost drops, joints clamped to their limits after each step.

Warm start: the wrist joints come in closed form from the back-of-hand sensor's 6-DOF pose; the
fingers from the previous frame's solution. Frames are solved in blocks of ``block`` frames that run
as one batch (a batched kinematics pass and batched 26 x 26 solves per iteration), each block starting
from the last solution of the one before, so a 60 s capture at 240 Hz is a few hundred batched steps.

The hand length is estimated once, before the fit, by a golden-section search of the fit's median
residual over a sample of frames, unless given.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics
from electrograsp.kinematics.model import RobotModel

__all__ = ["Calibration", "HandFit", "HandFitParams", "MarkerFrames", "MarkerSpec", "calibrate", "fit_hand",
           "marker_specs", "quat_to_matrix", "matrix_to_quat"]

log = logging.getLogger(__name__)

#: Kabsch refuses point sets whose second singular value (spread off a line) is below this [m].
CALIBRATION_MIN_SPREAD = 1e-3
#: Name of the marker whose 6-DOF pose gives the wrist pose in closed form.
WRIST_MARKER = "hand_back"
#: A frame whose cost drops by less than this fraction stops iterating (converged) [-].
FIT_RTOL = 1e-6
#: Levenberg-Marquardt damping factors on rejection / acceptance.
DAMPING_UP = 10.0
DAMPING_DOWN = 3.0
#: Golden-section iterations for the hand length (interval shrinks by 0.618 each).
LENGTH_SEARCH_ITERATIONS = 14


# ---------------------------------------------------------------------- rotations (wxyz)
def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from unit quaternions (..., 4) in (w, x, y, z) order."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) (w, x, y, z), w >= 0, from rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    r = np.asarray(r, dtype=float)
    xyzw = Rotation.from_matrix(r.reshape(-1, 3, 3)).as_quat()
    wxyz = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
    return wxyz.reshape(r.shape[:-2] + (4,))


def _rotvec(r: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad] of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(r.reshape(-1, 3, 3)).as_rotvec().reshape(r.shape[:-2] + (3,))


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = (float(v) for v in rpy)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx  # URDF convention: fixed-axis roll, pitch, yaw


# ---------------------------------------------------------------------- calibration
@dataclass(frozen=True)
class Calibration:
    """Rigid transform ``world_from_tracker (4, 4)`` and its fit: ``rms`` residual [m] over ``n_points``."""

    world_from_tracker: np.ndarray = field(default_factory=lambda: np.eye(4))
    rms: float = 0.0
    n_points: int = 0

    def points(self, p: np.ndarray) -> np.ndarray:
        """Tracker-frame points (..., 3) [m] in the world frame."""
        t = self.world_from_tracker
        return np.asarray(p, dtype=float) @ t[:3, :3].T + t[:3, 3]

    def rotations(self, r: np.ndarray) -> np.ndarray:
        """Tracker-frame sensor rotations (..., 3, 3) in the world frame."""
        return self.world_from_tracker[:3, :3] @ np.asarray(r, dtype=float)


def calibrate(tracker_points, world_points) -> Calibration:
    """The rigid ``world_from_tracker`` that best maps ``tracker_points (N, 3)`` onto ``world_points (N, 3)``
    [m] in least squares (Kabsch, proper rotation). Needs N >= 3 points not on one line."""
    a = np.asarray(tracker_points, dtype=float)
    b = np.asarray(world_points, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape:
        raise InvalidInputError(f"calibrate needs two (N, 3) point sets of equal shape, got {a.shape} and {b.shape}")
    if len(a) < 3:
        raise InvalidInputError(f"calibrate needs at least 3 point pairs, got {len(a)}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise InvalidInputError("calibrate: the points contain NaN or inf")
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    sv = np.linalg.svd(a - ca, compute_uv=False)
    if sv[1] < CALIBRATION_MIN_SPREAD:
        raise InvalidInputError(f"calibrate: the tracker points lie on a line (spread {sv[1]:.2e} m < "
                                f"{CALIBRATION_MIN_SPREAD} m); use points spread in a plane or volume")
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = cb - rot @ ca
    res = np.linalg.norm(a @ rot.T + t[:3, 3] - b, axis=1)
    return Calibration(t, float(np.sqrt(np.mean(res**2))), len(a))


# ---------------------------------------------------------------------- markers
@dataclass(frozen=True)
class MarkerSpec:
    """A sensor worn on the hand: Liberty ``station``, ``link``, ``offset (3,)`` [m] and sensor axes
    ``rotation (3, 3)`` in the link frame."""

    name: str
    station: int
    link: str
    offset: np.ndarray
    rotation: np.ndarray


def marker_specs(model: RobotModel) -> tuple[MarkerSpec, ...]:
    """The markers of a hand model's ``robot.yaml``, offsets scaled with the model."""
    specs = model.config.get("markers") or []
    if not specs:
        raise InvalidInputError(f"robot {model.name!r} declares no markers (robot.yaml 'markers')")
    scale = getattr(model, "scale", 1.0)
    return tuple(MarkerSpec(m["name"], int(m["station"]), m["link"], scale * np.asarray(m["offset"], dtype=float),
                            _rpy_matrix(m.get("rpy", (0, 0, 0)))) for m in specs)


@dataclass(frozen=True)
class MarkerFrames:
    """Marker poses over F frames in the world frame.

    ``stations (M,)`` Liberty station numbers; ``t (F,)`` [s]; ``position (F, M, 3)`` [m];
    ``quaternion (F, M, 4)`` (w, x, y, z); ``valid (F, M)`` bool (invalid samples are ignored).
    """

    stations: tuple[int, ...]
    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        f, m = len(self.t), len(self.stations)
        shapes = {"position": (f, m, 3), "quaternion": (f, m, 4), "valid": (f, m)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise InvalidInputError(f"MarkerFrames.{name} must have shape {shape}, got "
                                        f"{np.shape(getattr(self, name))}")
        ok = self.valid
        if not (np.isfinite(self.position[ok]).all() and np.isfinite(self.quaternion[ok]).all()):
            raise InvalidInputError("MarkerFrames: a sample marked valid contains NaN or inf")

    @classmethod
    def from_liberty(cls, log_, calibration: Calibration | None = None,
                     stations: Sequence[int] | None = None) -> MarkerFrames:
        """From a Liberty log (``capture.polhemus.read_liberty``) on its common frame axis, mapped to the
        world by ``calibration`` (default: the tracker frame is the world)."""
        ids = tuple(int(s) for s in (stations if stations is not None else log_.stations))
        get = log_.station if hasattr(log_, "station") else log_.__getitem__
        per = [get(s) for s in ids]
        f = len(per[0].t)
        if any(len(p.t) != f for p in per):
            raise InvalidInputError("MarkerFrames.from_liberty: the stations are not on a common frame axis")
        cal = calibration or Calibration()
        pos = np.stack([np.asarray(p.position, dtype=float) for p in per], axis=1)
        quat = np.stack([np.asarray(p.quaternion, dtype=float) for p in per], axis=1)
        valid = np.stack([np.asarray(p.valid, dtype=bool) for p in per], axis=1)
        valid &= np.isfinite(pos).all(axis=2) & np.isfinite(quat).all(axis=2)
        pos = np.where(valid[..., None], pos, 0.0)
        quat = np.where(valid[..., None], quat, np.array([1.0, 0.0, 0.0, 0.0]))
        pos = cal.points(pos)
        rot = cal.rotations(quat_to_matrix(quat))
        return cls(ids, np.asarray(per[0].t, dtype=float), pos, matrix_to_quat(rot), valid)


# ---------------------------------------------------------------------- the fit
@dataclass(frozen=True)
class HandFitParams:
    """Parameters of :func:`fit_hand`."""

    hand_length: float | None = None  # [m] wrist crease to middle fingertip; None: estimated from the markers
    hand_length_range: tuple[float, float] = (0.15, 0.23)  # [m] search interval of the estimate
    length_frames: int = 24  # frames (evenly spread) used to estimate the hand length
    block: int = 240  # frames solved together as one batch (each block warm-started from the last)
    iterations: int = 12  # Levenberg-Marquardt iterations per block at most
    damping: float = 1e-4  # initial LM damping, relative to the mean diagonal of J^T J
    orientation_weight: float = 0.02  # [m/rad]: one radian of sensor orientation error weighs like 2 cm
    posture_weight: float = 1e-3  # [m/rad]: pull of every hand joint towards home (unobserved DOF)
    min_markers: int = 2  # a frame with fewer valid markers (or without the wrist marker) is not fitted

    def __post_init__(self) -> None:
        lo, hi = self.hand_length_range
        if not 0 < lo < hi:
            raise InvalidInputError("HandFitParams.hand_length_range must be 0 < lo < hi [m], got "
                                    f"{self.hand_length_range}")
        if self.hand_length is not None and not self.hand_length > 0:
            raise InvalidInputError(f"HandFitParams.hand_length must be > 0 [m], got {self.hand_length}")
        for name in ("length_frames", "block", "iterations", "min_markers"):
            if getattr(self, name) < 1:
                raise InvalidInputError(f"HandFitParams.{name} must be >= 1, got {getattr(self, name)}")
        for name in ("damping", "orientation_weight", "posture_weight"):
            if getattr(self, name) < 0:
                raise InvalidInputError(f"HandFitParams.{name} must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class HandFit:
    """The fitted hand: ``q (F, n)`` [rad, m for the wrist translation] over ``t (F,)`` [s];
    ``position_residual (F, M)`` [m] and ``orientation_residual (F, M)`` [rad] per marker (NaN where the
    marker was invalid); ``fitted (F,)`` frames with enough markers (others hold the nearest fit);
    ``points (F, P, 3)`` [m] the interaction points ``point_names`` in the world frame."""

    robot: str
    hand_length: float
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    position_residual: np.ndarray
    orientation_residual: np.ndarray
    fitted: np.ndarray
    point_names: tuple[str, ...]
    points: np.ndarray
    stations: tuple[int, ...]

    def summary(self) -> dict:
        """Residual statistics (median, p95, max [m]; orientation median [rad]) and counts."""
        r = self.position_residual[np.isfinite(self.position_residual)]
        o = self.orientation_residual[np.isfinite(self.orientation_residual)]
        return {"frames": int(len(self.t)), "fitted_frames": int(self.fitted.sum()),
                "hand_length_m": self.hand_length,
                "position_residual_median_m": float(np.median(r)) if len(r) else None,
                "position_residual_p95_m": float(np.percentile(r, 95)) if len(r) else None,
                "position_residual_max_m": float(r.max()) if len(r) else None,
                "orientation_residual_median_rad": float(np.median(o)) if len(o) else None}


class _Problem:
    """Residuals and Jacobians of the marker fit for a model at one hand length."""

    def __init__(self, model: RobotModel, frames: MarkerFrames, params: HandFitParams) -> None:
        self.model = model
        self.kin = Kinematics(model)
        self.params = params
        specs = {m.station: m for m in marker_specs(model)}
        missing = [s for s in frames.stations if s not in specs]
        if missing:
            names = {m.station: m.name for m in specs.values()}
            raise InvalidInputError(f"stations {missing} are not markers of {model.name} (stations: {names})")
        self.specs = [specs[s] for s in frames.stations]
        self.links = np.array([model.link_index(m.link) for m in self.specs], dtype=int)
        self.offsets = np.array([m.offset for m in self.specs])
        self.sensor_rot = np.array([m.rotation for m in self.specs])
        self.wrist = next((i for i, m in enumerate(self.specs) if m.name == WRIST_MARKER), None)
        self.home = model.home.copy()
        n = model.dof
        c = model.coupling
        self._identity_coupling = c.shape[0] == c.shape[1] and np.array_equal(c, np.eye(n))
        self.hand_cols = np.array([j for j, name in enumerate(model.actuated) if not name.startswith("hh_wrist")])
        self.posture = np.zeros(n)
        self.posture[self.hand_cols] = params.posture_weight
        # The wrist chain: joints 0..5, the palm fixed to the last wrist link.
        self.palm = model.link_index(self.specs[self.wrist].link) if self.wrist is not None else None

    def residual(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray, valid: np.ndarray, jacobian: bool):
        """Residuals (K, M, 6) (position [m], weighted orientation) and Jacobians (K, M, 6, n)."""
        k = len(q)
        poses = self.kin.link_poses(q)
        mp, mj = self.kin.attached(q, self.links, self.offsets, jacobian=jacobian)  # compiled kernel
        rmod = poses[:, self.links, :3, :3] @ self.sensor_rot  # (K, M, 3, 3)
        w = self.params.orientation_weight
        err_rot = _rotvec(rmod @ np.swapaxes(rot, -1, -2))
        res = np.concatenate([mp - pos, w * err_rot], axis=2) * valid[..., None]
        if not jacobian:
            return res, None
        axes, _ = self.kin._joint_frames(poses)  # (K, nj, 3)
        revolute = ~self.kin._prismatic
        ang = axes[:, None, :, :] * (self.kin.ancestors[self.links] & revolute)[None, :, :, None]  # (K, M, nj, 3)
        ang = np.swapaxes(ang, 2, 3)  # (K, M, 3, nj)
        if not self._identity_coupling:
            ang = ang @ self.model.coupling
        jac = np.concatenate([mj, w * ang], axis=2) * valid[..., None, None]
        return res, jac.reshape(k, len(self.links), 6, -1)

    def cost(self, q, res) -> np.ndarray:
        dq = (q - self.home) * self.posture
        return (res**2).sum(axis=(1, 2)) + (dq**2).sum(axis=1)

    def wrist_init(self, pos: np.ndarray, rot: np.ndarray, valid: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Wrist joints (K, 6) in closed form from the wrist marker's pose (where valid), else from q."""
        out = q[:, :6].copy()
        if self.wrist is None:
            return out
        ok = valid[:, self.wrist]
        if not ok.any():
            return out
        # Palm pose at zero wrist joints relative to the last wrist link: palm(0) = base(0) @ fixed.
        zero = self.home.copy()
        zero[:6] = 0.0
        fixed = self.kin.link_poses(zero)[0, self.palm]
        sensor = np.eye(4)
        sensor[:3, :3] = self.specs[self.wrist].rotation
        sensor[:3, 3] = self.specs[self.wrist].offset
        meas = np.tile(np.eye(4), (int(ok.sum()), 1, 1))
        meas[:, :3, :3] = rot[ok, self.wrist]
        meas[:, :3, 3] = pos[ok, self.wrist]
        wrist = meas @ np.linalg.inv(fixed @ sensor)
        r = wrist[:, :3, :3]
        # R = Rz(a) Ry(b) Rx(c)
        b = np.arcsin(np.clip(-r[:, 2, 0], -1.0, 1.0))
        a = np.arctan2(r[:, 1, 0], r[:, 0, 0])
        c = np.arctan2(r[:, 2, 1], r[:, 2, 2])
        out[ok] = np.column_stack([wrist[:, :3, 3], a, b, c])
        return out

    def solve(self, q: np.ndarray, pos, rot, valid) -> tuple[np.ndarray, np.ndarray]:
        """Levenberg-Marquardt on every frame of the batch at once; returns (q, cost)."""
        p = self.params
        lo, hi = self.model.lower, self.model.upper
        q = np.clip(q, lo, hi)
        res, jac = self.residual(q, pos, rot, valid, True)
        cost = self.cost(q, res)
        n = q.shape[1]
        lam = np.full(len(q), p.damping)
        active = np.ones(len(q), dtype=bool)
        for _ in range(p.iterations):
            if not active.any():
                break
            idx = np.flatnonzero(active)
            jf = jac[idx].reshape(len(idx), -1, n)
            rf = res[idx].reshape(len(idx), -1)
            jt = np.swapaxes(jf, 1, 2)
            a = jt @ jf  # batched J^T J through BLAS (einsum is ~10x slower here)
            a[:, np.arange(n), np.arange(n)] += self.posture**2
            g = (jt @ rf[..., None])[..., 0] + self.posture**2 * (q[idx] - self.home)
            scale = np.einsum("kii->k", a) / n
            a[:, np.arange(n), np.arange(n)] += (lam[idx] * scale)[:, None]
            step = -np.linalg.solve(a, g[..., None])[..., 0]
            cand = np.clip(q[idx] + step, lo, hi)
            cres, cjac = self.residual(cand, pos[idx], rot[idx], valid[idx], True)
            ccost = self.cost(cand, cres)
            better = ccost < cost[idx]
            gain = (cost[idx] - ccost) / np.maximum(cost[idx], 1e-300)
            acc = idx[better]
            q[acc], res[acc], jac[acc], cost[acc] = cand[better], cres[better], cjac[better], ccost[better]
            lam[acc] /= DAMPING_DOWN
            lam[idx[~better]] *= DAMPING_UP
            done = (better & (gain < FIT_RTOL)) | (~better & (lam[idx] > 1e8))
            active[idx[done]] = False
        return q, cost


def _rotation_error(problem: _Problem, q, rot, valid) -> np.ndarray:
    poses = problem.kin.link_poses(q)
    rmod = poses[:, problem.links, :3, :3] @ problem.sensor_rot
    ang = np.linalg.norm(_rotvec(rmod @ np.swapaxes(rot, -1, -2)), axis=-1)
    return np.where(valid, ang, np.nan)


def _fit(model: RobotModel, frames: MarkerFrames, params: HandFitParams, select: np.ndarray) -> tuple:
    prob = _Problem(model, frames, params)
    pos = frames.position[select]
    rot = quat_to_matrix(frames.quaternion[select])
    valid = frames.valid[select]
    k = len(pos)
    q_all = np.tile(model.home, (k, 1))
    cost = np.full(k, np.nan)
    prev = model.home.copy()
    for s in range(0, k, params.block):
        sl = slice(s, min(k, s + params.block))
        q0 = np.tile(prev, (sl.stop - s, 1))
        q0[:, :6] = prob.wrist_init(pos[sl], rot[sl], valid[sl], q0)
        q_b, c_b = prob.solve(q0, pos[sl], rot[sl], valid[sl])
        q_all[sl], cost[sl] = q_b, c_b
        prev = q_b[-1].copy()
    return prob, q_all, cost, pos, rot, valid


def _estimate_hand_length(frames: MarkerFrames, params: HandFitParams, usable: np.ndarray, robot: str) -> float:
    idx = np.flatnonzero(usable)
    pick = idx[np.linspace(0, len(idx) - 1, min(params.length_frames, len(idx))).astype(int)]
    sel = np.zeros(len(frames.t), dtype=bool)
    sel[pick] = True

    def score(hl: float) -> float:
        model = robots.load(robot, hand_length=hl)
        prob, q, _, pos, rot, valid = _fit(model, frames, params, sel)
        res, _ = prob.residual(q, pos, rot, valid, False)
        return float(np.median(np.linalg.norm(res[..., :3], axis=-1)[valid]))

    lo, hi = params.hand_length_range
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    fa, fb = score(a), score(b)
    for _ in range(LENGTH_SEARCH_ITERATIONS):
        if fa < fb:
            hi, b, fb = b, a, fa
            a = hi - g * (hi - lo)
            fa = score(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = score(b)
    best = 0.5 * (lo + hi)
    log.info("hand length estimated at %.4f m (median marker residual %.2e m)", best, min(fa, fb))
    return best


def fit_hand(frames: MarkerFrames, params: HandFitParams = HandFitParams(), robot: str = "human_hand") -> HandFit:
    """Fit ``robot`` (a hand model with markers) to ``frames``; see the module docstring."""
    prob0 = _Problem(robots.load(robot), frames, params)
    if prob0.wrist is None:
        raise InvalidInputError(f"fit_hand needs the {WRIST_MARKER!r} marker (its station) among the frames' stations")
    usable = (frames.valid.sum(axis=1) >= params.min_markers) & frames.valid[:, prob0.wrist]
    if not usable.any():
        raise InvalidInputError(f"fit_hand: no frame has the {WRIST_MARKER!r} marker and at least "
                                f"{params.min_markers} valid markers")
    hl = params.hand_length or _estimate_hand_length(frames, params, usable, robot)
    model = robots.load(robot, hand_length=hl)
    prob, q_fit, _, pos, rot, valid = _fit(model, frames, params, usable)
    f = len(frames.t)
    q = np.empty((f, model.dof))
    ui = np.flatnonzero(usable)
    q[ui] = q_fit
    if (~usable).any():  # hold the nearest fitted frame
        near = ui[np.clip(np.searchsorted(ui, np.arange(f)), 0, len(ui) - 1)]
        prev = ui[np.clip(np.searchsorted(ui, np.arange(f)) - 1, 0, len(ui) - 1)]
        take_prev = np.abs(prev - np.arange(f)) <= np.abs(near - np.arange(f))  # ties: the earlier frame
        q[~usable] = q[np.where(take_prev, prev, near)[~usable]]
    res, _ = prob.residual(q_fit, pos, rot, valid, False)
    pres = np.full((f, len(frames.stations)), np.nan)
    pres[ui] = np.where(valid, np.linalg.norm(res[..., :3], axis=-1), np.nan)
    ores = np.full_like(pres, np.nan)
    ores[ui] = _rotation_error(prob, q_fit, rot, valid)
    points = prob.kin.points(q)
    fit = HandFit(robot, float(hl), tuple(model.actuated), frames.t.copy(), q, pres, ores, usable,
                  tuple(p.name for p in model.points), points, tuple(frames.stations))
    log.info("hand fit: %s", fit.summary())
    return fit
