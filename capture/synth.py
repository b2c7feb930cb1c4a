"""Synthetic captures in the real formats: a scripted human reach and grasp, Liberty logs, Kinect depth.

No public Liberty log or Kinect capture of a grasp can be shipped, so :func:`synth_capture` makes one:

1. the grasp posture of the ``human_hand`` (IK onto the scripted contacts of :mod:`capture._grasps`);
2. a reach: the wrist comes along the grasp's approach direction on a minimum-jerk profile, the fingers
   open during the reach (pre-shape) and close onto the object at its end, then hold;
3. the Liberty sensors (``robot.yaml`` ``markers``) follow by forward kinematics, seen from a tracker
   whose transmitter sits at ``tracker_pose``: position noise, orientation noise, dropouts of single
   sensors, written as a binary Liberty log at 240 Hz (:func:`capture.polhemus.write_liberty`);
4. stylus points for the tracker calibration (table corners, measured with noise);
5. Kinect depth frames of the object on a table, rendered by PyBullet's camera from views around it and
   corrupted by the Kinect noise model, written as TUM 16-bit PNGs with ``depth.txt`` and the camera
   poses in ``groundtruth.txt``.

Folder written (everything a user's own capture would have, plus the truth for tests)::

    DIR/liberty.bin (+ liberty.bin.format.json)   DIR/calibration.json
    DIR/kinect/{depth.txt, groundtruth.txt, depth/*.png}  (a TUM RGB-D style dataset folder)
    DIR/truth.npz (joints, hand length, object pose)  DIR/synth.json (parameters, seeds, versions)

Everything is seeded; the same parameters give the same bytes.
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from electrograsp import robots
from electrograsp._cache import atomic_write_bytes
from electrograsp._version import __version__
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics

from ._grasps import GRASPS, grasp_posture, object_for
from .hand import marker_specs, matrix_to_quat

__all__ = ["SynthParams", "available_grasps", "grasp_motion", "synth_capture"]

log = logging.getLogger(__name__)

#: Liberty static accuracy, 0.03 in RMS position and 0.15 deg RMS orientation (Polhemus specification).
LIBERTY_POSITION_RMS_M = 0.03 * 0.0254
LIBERTY_ORIENTATION_RMS_DEG = 0.15
#: The table: top at z = 0, this big [m] (it carries the object in the depth frames).
TABLE_EXTENTS = (0.8, 0.8, 0.04)


@dataclass(frozen=True)
class SynthParams:
    """Parameters of :func:`synth_capture`."""

    grasp: str = "spray_bottle"  # a key of capture._grasps.GRASPS
    hand_length: float = 0.185  # [m] the actor's hand length (the fit must estimate it)
    reach_s: float = 2.0  # [s] duration of the reach and close
    hold_s: float = 0.5  # [s] holding still at the end
    start_distance: float = 0.25  # [m] the grasp centre starts this far back along the approach
    rate_hz: float = 240.0  # Liberty frame rate [Hz]
    position_noise_m: float = LIBERTY_POSITION_RMS_M  # per-axis sensor position noise [m]
    orientation_noise_deg: float = LIBERTY_ORIENTATION_RMS_DEG  # sensor orientation noise [deg]
    dropouts_per_s: float = 0.3  # dropout events per second, over all sensors (not the wrist's)
    dropout_frames: tuple[int, int] = (5, 30)  # length range of a dropout [frames]
    tracker_xyz: tuple[float, float, float] = (-0.45, 0.35, -0.10)  # transmitter position in the world [m]
    tracker_yaw_deg: float = 30.0  # transmitter rotation about world z [deg]
    calibration_noise_m: float = 0.0008  # stylus measurement noise of the calibration points [m]
    views: int = 8  # Kinect depth frames around the object
    view_distance: float = 0.75  # [m] camera to object
    view_elevations_deg: tuple[float, ...] = (30.0, 55.0)  # camera rings above the table [deg]
    seed: int = 0  # every random draw

    def __post_init__(self) -> None:
        if self.grasp not in GRASPS:
            raise InvalidInputError(f"unknown grasp {self.grasp!r}; available: {sorted(GRASPS)}")
        for name in ("hand_length", "reach_s", "rate_hz", "start_distance", "view_distance"):
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"SynthParams.{name} must be > 0, got {getattr(self, name)!r}")
        if self.views < 1:
            raise InvalidInputError("SynthParams.views must be >= 1")


def available_grasps() -> tuple[str, ...]:
    """Names of the scripted grasps."""
    return tuple(sorted(GRASPS))


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def grasp_motion(params: SynthParams, *, field=None) -> tuple[np.ndarray, np.ndarray, dict]:
    """Frame times (F,) [s], joints (F, 26) of the reach and grasp in the world frame, and the posture
    report of :func:`capture._grasps.grasp_posture`."""
    spec = GRASPS[params.grasp]
    q_grasp, report = grasp_posture(spec, params.hand_length, field=field)
    model = robots.load("human_hand", hand_length=params.hand_length)
    n_reach = round(params.reach_s * params.rate_hz)
    n = n_reach + round(params.hold_s * params.rate_hz) + 1
    t = np.arange(n) / params.rate_hz
    s = np.minimum(t / params.reach_s, 1.0)
    mesh, pose = object_for(spec)
    approach = pose[:3, :3] @ (np.asarray(spec.approach, dtype=float) / np.linalg.norm(spec.approach))
    q = np.tile(q_grasp, (n, 1))
    # Wrist: translated back along the approach, a little rotated, both on a minimum-jerk profile.
    back = (1.0 - _min_jerk(s))[:, None]
    q[:, :3] = q_grasp[:3] + back * params.start_distance * approach
    q[:, 3:6] = q_grasp[3:6] + back * np.array([0.25, -0.15, 0.1])
    # Fingers: open from a relaxed posture during the reach (pre-shape), close over the last 40 %.
    hand = np.arange(6, model.dof)
    opened = np.clip(model.home[hand] - 0.05, model.lower[hand], model.upper[hand])
    close = _min_jerk((s - 0.6) / 0.4)[:, None]
    relaxed = 0.5 * (q_grasp[hand] + opened)
    pre = relaxed + _min_jerk(s / 0.6)[:, None] * (opened - relaxed)
    q[:, hand] = pre + close * (q_grasp[hand] - pre)
    return t, np.clip(q, model.lower, model.upper), report


def _rot_z(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def _small_rotations(rng: np.random.Generator, sigma_rad: float, shape: tuple[int, ...]) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    vec = rng.normal(0.0, sigma_rad, shape + (3,))
    return Rotation.from_rotvec(vec.reshape(-1, 3)).as_matrix().reshape(shape + (3, 3))


def _markers(params: SynthParams, q: np.ndarray, rng: np.random.Generator):
    """Sensor positions (F, M, 3) [m] and rotations (F, M, 3, 3) in the world, with validity (F, M)."""
    model = robots.load("human_hand", hand_length=params.hand_length)
    kin = Kinematics(model)
    specs = marker_specs(model)
    links = [model.link_index(m.link) for m in specs]
    poses = kin.link_poses(q)[:, links]
    pos = np.einsum("kmab,mb->kma", poses[..., :3, :3], np.array([m.offset for m in specs])) + poses[..., :3, 3]
    rot = poses[..., :3, :3] @ np.array([m.rotation for m in specs])
    f, m = pos.shape[:2]
    pos = pos + rng.normal(0.0, params.position_noise_m, pos.shape)
    rot = rot @ _small_rotations(rng, np.radians(params.orientation_noise_deg), (f, m))
    valid = np.ones((f, m), dtype=bool)
    events = rng.poisson(params.dropouts_per_s * f / params.rate_hz)
    lo, hi = params.dropout_frames
    for _ in range(events):
        station = int(rng.integers(1, m))  # never the wrist sensor (index 0): the fit needs it
        start = int(rng.integers(0, f))
        valid[start:start + int(rng.integers(lo, hi + 1)), station] = False
    return specs, pos, rot, valid


def _table_scene(mesh: trimesh.Trimesh, pose: np.ndarray):
    from .depth_render import room_mesh

    table = trimesh.creation.box(extents=TABLE_EXTENTS)
    table.apply_translation((0.0, 0.0, -TABLE_EXTENTS[2] / 2.0))
    return [(mesh, pose), table, room_mesh()]


def _write_tum_poses(path: Path, stamps: np.ndarray, poses: np.ndarray) -> None:
    from scipy.spatial.transform import Rotation

    lines = ["# camera poses world_from_camera (optical frame): timestamp tx ty tz qx qy qz qw"]
    for ts, p in zip(stamps, poses, strict=True):
        q = Rotation.from_matrix(p[:3, :3]).as_quat()
        lines.append(f"{ts:.6f} " + " ".join(f"{v:.9f}" for v in (*p[:3, 3], *q)))
    atomic_write_bytes(path, ("\n".join(lines) + "\n").encode())


def _depth_frames(params: SynthParams, mesh: trimesh.Trimesh, pose: np.ndarray, out: Path,
                  rng: np.random.Generator) -> None:
    from .depth_render import DepthRenderer, orbit_poses
    from .kinect import KINECT_V1, KinectNoise, write_depth_png

    centre = pose[:3, :3] @ mesh.bounding_box.centroid + pose[:3, 3]
    rings = list(params.view_elevations_deg)
    per_ring = max(1, -(-params.views // len(rings)))
    cams = orbit_poses(centre, params.view_distance, rings, per_ring, azimuth_offset_deg=float(rng.uniform(0, 30)))
    cams = cams[: params.views]
    intr = KINECT_V1
    noise = KinectNoise()
    out.mkdir(parents=True, exist_ok=True)
    stamps = 100.0 + np.arange(len(cams)) / 30.0  # a 30 Hz sensor clock, like a recording
    listing = ["# depth maps: timestamp filename (TUM RGB-D, 16-bit PNG, 5000 units per metre)"]
    with DepthRenderer(_table_scene(mesh, pose), intr) as renderer:
        for ts, cam in zip(stamps, cams, strict=True):
            depth = noise.apply(renderer.render(cam), rng)
            name = f"depth/{ts:.6f}.png"
            write_depth_png(out / name, depth)
            listing.append(f"{ts:.6f} {name}")
    atomic_write_bytes(out / "depth.txt", ("\n".join(listing) + "\n").encode())
    _write_tum_poses(out / "groundtruth.txt", stamps, cams)


def synth_capture(out: str | os.PathLike, params: SynthParams = SynthParams(), *, depth: bool = True) -> Path:
    """Write a synthetic capture of ``params.grasp`` into folder ``out`` (see the module docstring)."""
    from .polhemus import LibertyFormat, write_liberty

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(params.seed)
    spec = GRASPS[params.grasp]
    mesh, pose = object_for(spec)
    t, q, report = grasp_motion(params)
    specs, pos, rot, valid = _markers(params, q, rng)
    # The tracker frame: world_from_tracker; the sensors are reported in the transmitter's frame.
    wft = np.eye(4)
    wft[:3, :3] = _rot_z(params.tracker_yaw_deg)
    wft[:3, 3] = params.tracker_xyz
    tfw = np.linalg.inv(wft)
    pos_t = pos @ tfw[:3, :3].T + tfw[:3, 3]
    quat_t = matrix_to_quat(tfw[:3, :3] @ rot)
    data = {m.station: {"position": pos_t[:, i], "quaternion": quat_t[:, i], "valid": valid[:, i]}
            for i, m in enumerate(specs)}
    write_liberty(out / "liberty.bin", data, LibertyFormat(mode="binary", units="in", rate_hz=params.rate_hz), t=t)
    # Calibration: the table's corners (world) touched with the stylus (tracker frame, noisy).
    hx, hy = TABLE_EXTENTS[0] / 2, TABLE_EXTENTS[1] / 2
    world_pts = np.array([[hx, hy, 0.0], [-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0], [0.0, 0.0, 0.3]])
    tracker_pts = world_pts @ tfw[:3, :3].T + tfw[:3, 3] + rng.normal(0, params.calibration_noise_m, world_pts.shape)
    cal = {"world_points_m": world_pts.tolist(), "tracker_points_m": tracker_pts.tolist(),
           "note": "table corners and a point 30 cm above the centre, touched with the Liberty stylus"}
    atomic_write_bytes(out / "calibration.json", json.dumps(cal, indent=2).encode())
    if depth:
        _depth_frames(params, mesh, pose, out / "kinect", rng)
    buf = trimesh.util.wrap_as_stream(b"")
    np.savez_compressed(buf, t=t, q=q, hand_length=params.hand_length, world_from_object=pose,
                        world_from_tracker=wft, valid=valid)
    atomic_write_bytes(out / "truth.npz", buf.getvalue())
    meta = {"object": spec.object, "grasp": params.grasp, "style": spec.style, "params": asdict(params),
            "posture": report, "electrograsp": __version__, "frames": int(len(t)),
            "stations": [m.station for m in specs]}
    atomic_write_bytes(out / "synth.json", json.dumps(meta, indent=2, default=float).encode())
    log.info("synthetic capture %s: %d frames, %d depth views -> %s", params.grasp, len(t),
             params.views if depth else 0, out)
    return out

