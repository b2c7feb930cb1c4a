"""A digitised session on disk: the object, the hand's motion, the raw markers, calibration, provenance.

Layout (a folder; ``save_session`` writes it atomically: a temporary sibling renamed into place)::

    SESSION/
      manifest.json    format version, object name and pose, hand model and length, stations, counts,
                       provenance (tool version, sources, seeds, creation time)
      object.ply       object mesh [m] in the object frame (binary little-endian PLY)
      arrays.npz       t (F,) [s]; q (F, n); fitted (F,); points (F, P, 3) [m] world;
                       marker_position (F, M, 3) [m] world; marker_quaternion (F, M, 4) wxyz; marker_valid
                       (F, M); position_residual (F, M) [m]; orientation_residual (F, M) [rad];
                       world_from_tracker (4, 4); world_from_object (4, 4)
      raw/             optional: the sources as captured (Liberty log, depth frames)

``path`` ending in ``.npz`` instead stores everything (the manifest as JSON, the mesh as PLY bytes) in one
file. :func:`load_session` reads either and validates; a session whose parts disagree (frame counts,
joints of another model, interaction points that are not the model's at the stored joints, a non-rigid
pose, an open mesh) is refused with a :class:`SessionError` that says which part and why.
"""

from __future__ import annotations

import io
import json
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from electrograsp import robots
from electrograsp._cache import atomic_write_bytes
from electrograsp._version import __version__
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics

from .hand import Calibration, HandFit, MarkerFrames

__all__ = ["FORMAT_VERSION", "Session", "SessionError", "load_session", "save_session", "validate_session"]

log = logging.getLogger(__name__)

#: Version of the on-disk layout; readers refuse newer major versions.
FORMAT_VERSION = "1.0"
#: Stored interaction points must match the model's at the stored joints to this [m].
POINTS_TOL = 1e-6
#: Rotation blocks of poses must be orthonormal to this.
ROTATION_TOL = 1e-6
#: Stored joints may exceed the model's limits by this (rounding) [rad or m].
LIMIT_TOL = 1e-6

_MANIFEST, _MESH, _ARRAYS, _RAW = "manifest.json", "object.ply", "arrays.npz", "raw"


class SessionError(InvalidInputError):
    """A session on disk is missing a part or its parts disagree."""


@dataclass(frozen=True)
class Session:
    """One captured demonstration.

    ``object_mesh`` in the object frame [m]; ``world_from_object (4, 4)``; ``hand`` the fitted hand
    (:class:`capture.hand.HandFit`: joints, interaction points in the world frame, residuals);
    ``markers`` the marker poses in the world frame; ``calibration`` tracker to world; ``provenance``
    free-form facts (sources, seeds, tool versions).
    """

    object_name: str
    object_mesh: trimesh.Trimesh
    world_from_object: np.ndarray
    hand: HandFit
    markers: MarkerFrames
    calibration: Calibration = field(default_factory=Calibration)
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """Frame times (F,) [s]."""
        return self.hand.t

    def points_in_object(self) -> np.ndarray:
        """Interaction points (F, P, 3) [m] in the object frame (what the field is baked in)."""
        inv = np.linalg.inv(self.world_from_object)
        return self.hand.points @ inv[:3, :3].T + inv[:3, 3]

    def demonstration(self):
        """The :class:`electrograsp.transfer.Demonstration` of this session (what the core's transfer takes)."""
        from electrograsp.transfer import Demonstration

        return Demonstration(self.hand.t, self.hand.q, self.hand.hand_length, self.world_from_object,
                             self.object_name, self.hand.robot)

    def summary(self) -> dict[str, Any]:
        """Counts, duration, gaps and fit residuals (for ``electrograsp capture inspect``)."""
        valid = self.markers.valid
        gaps = {}
        for m, station in enumerate(self.markers.stations):
            runs = _runs(~valid[:, m])
            gaps[str(station)] = {"invalid_frames": int((~valid[:, m]).sum()), "gaps": len(runs),
                                  "longest_gap_s": float(max((b - a for a, b in runs), default=0) /
                                                         max(_rate(self.t), 1e-9))}
        return {"object": self.object_name, "faces": int(len(self.object_mesh.faces)),
                "frames": int(len(self.t)), "duration_s": float(self.t[-1] - self.t[0]) if len(self.t) else 0.0,
                "rate_hz": _rate(self.t), "stations": list(self.markers.stations), "gaps": gaps,
                "calibration_rms_m": self.calibration.rms, "fit": self.hand.summary(),
                "provenance": self.provenance}


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index runs where ``mask`` is True."""
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def _rate(t: np.ndarray) -> float:
    return float(1.0 / np.median(np.diff(t))) if len(t) > 1 else 0.0


# ---------------------------------------------------------------------- validation
def _rigid(name: str, pose: np.ndarray) -> np.ndarray:
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (4, 4) or not np.isfinite(pose).all():
        raise SessionError(f"{name} must be a finite (4, 4) pose, got shape {pose.shape}")
    r = pose[:3, :3]
    if (np.abs(r @ r.T - np.eye(3)).max() > ROTATION_TOL or abs(np.linalg.det(r) - 1.0) > ROTATION_TOL
            or not np.allclose(pose[3], [0, 0, 0, 1])):
        raise SessionError(f"{name} is not a rigid transform (rotation not orthonormal with det 1, or bottom "
                           "row not [0 0 0 1])")
    return pose


def validate_session(s: Session) -> Session:
    """Check that the parts of ``s`` agree; returns it, or raises :class:`SessionError`."""
    from electrograsp.objects import validate_mesh

    h, m = s.hand, s.markers
    f = len(h.t)
    if f < 2:
        raise SessionError(f"a session needs at least 2 frames, got {f}")
    if not (np.isfinite(h.t).all() and (np.diff(h.t) > 0).all()):
        raise SessionError("frame times must be finite and strictly increasing")
    if len(m.t) != f or not np.allclose(m.t, h.t):
        raise SessionError(f"markers have {len(m.t)} frames at other times than the hand's {f}")
    _rigid("world_from_object", s.world_from_object)
    _rigid("calibration.world_from_tracker", s.calibration.world_from_tracker)
    try:
        validate_mesh(s.object_mesh, repair=False)
    except InvalidInputError as exc:
        raise SessionError(f"object mesh {s.object_name!r} is not charge-ready: {exc}") from exc
    try:
        model = robots.load(h.robot, hand_length=h.hand_length)
    except InvalidInputError as exc:
        raise SessionError(f"hand model {h.robot!r} at hand length {h.hand_length}: {exc}") from exc
    if tuple(h.joint_names) != tuple(model.actuated):
        raise SessionError(f"hand joints {list(h.joint_names)[:3]}... are not those of {h.robot}")
    if h.q.shape != (f, model.dof) or not np.isfinite(h.q).all():
        raise SessionError(f"hand joints must be finite with shape ({f}, {model.dof}), got {h.q.shape}")
    if (h.q < model.lower - LIMIT_TOL).any() or (h.q > model.upper + LIMIT_TOL).any():
        j = int(np.flatnonzero(((h.q < model.lower - LIMIT_TOL) | (h.q > model.upper + LIMIT_TOL)).any(axis=0))[0])
        raise SessionError(f"hand joint {h.joint_names[j]} leaves its limits [{model.lower[j]:.3f}, "
                           f"{model.upper[j]:.3f}]")
    names = tuple(p.name for p in model.points)
    if tuple(h.point_names) != names or h.points.shape != (f, len(names), 3):
        raise SessionError(f"interaction points must be {h.robot}'s {len(names)} points for {f} frames, got "
                           f"{h.points.shape}")
    err = np.abs(Kinematics(model).points(h.q) - h.points).max()
    if err > POINTS_TOL:
        raise SessionError(f"interaction points are not the model's at the stored joints (off by {err:.2e} m > "
                           f"{POINTS_TOL} m): the joints or the points were changed alone")
    if tuple(h.stations) != tuple(m.stations):
        raise SessionError(f"fit stations {h.stations} differ from the markers' {m.stations}")
    for name in ("position_residual", "orientation_residual"):
        if getattr(h, name).shape != (f, len(m.stations)):
            raise SessionError(f"hand.{name} must have shape ({f}, {len(m.stations)})")
    if h.fitted.shape != (f,) or not h.fitted.any():
        raise SessionError("a session needs at least one fitted frame")
    return s


# ---------------------------------------------------------------------- save and load
def _arrays(s: Session) -> dict[str, np.ndarray]:
    h, m = s.hand, s.markers
    return {"t": h.t, "q": h.q, "fitted": h.fitted, "points": h.points, "position_residual": h.position_residual,
            "orientation_residual": h.orientation_residual, "marker_position": m.position,
            "marker_quaternion": m.quaternion, "marker_valid": m.valid,
            "world_from_tracker": s.calibration.world_from_tracker, "world_from_object": s.world_from_object}


def _manifest(s: Session) -> dict[str, Any]:
    h = s.hand
    return {"format": "electrograsp-session", "format_version": FORMAT_VERSION, "object": s.object_name,
            "hand": {"robot": h.robot, "hand_length_m": h.hand_length, "joint_names": list(h.joint_names),
                     "point_names": list(h.point_names)},
            "stations": list(s.markers.stations), "frames": int(len(h.t)),
            "calibration": {"rms_m": s.calibration.rms, "n_points": s.calibration.n_points},
            "provenance": {"electrograsp": __version__, "saved": datetime.now(UTC).isoformat(timespec="seconds"),
                           **s.provenance}}


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def save_session(session: Session, path: str | os.PathLike, *, raw: dict[str, str | os.PathLike] | None = None,
                 overwrite: bool = False) -> Path:
    """Validate and write ``session`` to folder ``path`` (or one ``.npz`` file); ``raw`` {name: file} copies
    source files into ``raw/``. Atomic: a failed write leaves any previous session untouched."""
    validate_session(session)
    path = Path(path)
    if path.exists() and not overwrite:
        raise SessionError(f"{path} exists; pass overwrite=True to replace it")
    mesh_bytes = session.object_mesh.export(file_type="ply", encoding="binary")
    manifest = _manifest(session)
    if path.suffix == ".npz":
        arrays = dict(_arrays(session))
        arrays["manifest"] = np.frombuffer(json.dumps(manifest).encode(), dtype=np.uint8)
        arrays["object_ply"] = np.frombuffer(mesh_bytes, dtype=np.uint8)
        atomic_write_bytes(path, _npz_bytes(arrays))
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        (tmp / _MANIFEST).write_text(json.dumps(manifest, indent=2))
        (tmp / _MESH).write_bytes(mesh_bytes)
        (tmp / _ARRAYS).write_bytes(_npz_bytes(_arrays(session)))
        if raw:
            (tmp / _RAW).mkdir()
            for name, src in raw.items():
                src = Path(src)
                if src.is_dir():
                    shutil.copytree(src, tmp / _RAW / name)
                else:
                    shutil.copy2(src, tmp / _RAW / name)
        os.chmod(tmp, 0o755)
        if path.exists():
            old = path.with_name(f".{path.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    log.info("session written to %s (%d frames)", path, len(session.t))
    return path


def _read(path: Path) -> tuple[dict, bytes, dict[str, np.ndarray]]:
    if path.is_dir():
        missing = [n for n in (_MANIFEST, _MESH, _ARRAYS) if not (path / n).exists()]
        if missing:
            raise SessionError(f"{path} is not a session folder: {missing} missing")
        manifest = json.loads((path / _MANIFEST).read_text())
        with np.load(path / _ARRAYS) as z:
            arrays = {k: z[k] for k in z.files}
        return manifest, (path / _MESH).read_bytes(), arrays
    if not path.exists():
        raise SessionError(f"no session at {path}")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    for key in ("manifest", "object_ply"):
        if key not in arrays:
            raise SessionError(f"{path} is not a session file: no {key!r}")
    return json.loads(arrays.pop("manifest").tobytes().decode()), arrays.pop("object_ply").tobytes(), arrays


def load_session(path: str | os.PathLike) -> Session:
    """Read and validate a session folder or ``.npz`` file."""
    path = Path(path)
    try:
        manifest, mesh_bytes, a = _read(path)
    except (OSError, ValueError, json.JSONDecodeError) as exc:
        raise SessionError(f"cannot read session {path}: {exc}") from exc
    if manifest.get("format") != "electrograsp-session":
        raise SessionError(f"{path}: not an electrograsp session (format {manifest.get('format')!r})")
    major = str(manifest.get("format_version", "0")).split(".")[0]
    if major != FORMAT_VERSION.split(".")[0]:
        raise SessionError(f"{path}: session format {manifest.get('format_version')} is not readable by this "
                           f"version (reads {FORMAT_VERSION.split('.')[0]}.x)")
    need = ("t", "q", "fitted", "points", "position_residual", "orientation_residual", "marker_position",
            "marker_quaternion", "marker_valid", "world_from_tracker", "world_from_object")
    missing = [k for k in need if k not in a]
    if missing:
        raise SessionError(f"{path}: arrays {missing} missing")
    mesh = trimesh.load(io.BytesIO(mesh_bytes), file_type="ply", process=False)
    hand_meta = manifest["hand"]
    stations = tuple(int(x) for x in manifest["stations"])
    try:
        markers = MarkerFrames(stations, a["t"], a["marker_position"], a["marker_quaternion"],
                               a["marker_valid"].astype(bool))
    except InvalidInputError as exc:
        raise SessionError(f"{path}: markers: {exc}") from exc
    hand = HandFit(hand_meta["robot"], float(hand_meta["hand_length_m"]), tuple(hand_meta["joint_names"]), a["t"],
                   a["q"], a["position_residual"], a["orientation_residual"], a["fitted"].astype(bool),
                   tuple(hand_meta["point_names"]), a["points"], stations)
    cal = Calibration(a["world_from_tracker"], float(manifest.get("calibration", {}).get("rms_m", 0.0)),
                      int(manifest.get("calibration", {}).get("n_points", 0)))
    session = Session(manifest["object"], mesh, a["world_from_object"], hand, markers, cal,
                      dict(manifest.get("provenance", {})))
    return validate_session(session)

