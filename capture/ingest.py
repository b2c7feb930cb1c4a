"""From raw capture files to a digitised session: Liberty log + depth frames -> :class:`capture.session.Session`.

Steps (each reported to ``progress(stage, overall fraction done)`` if given):

1. calibration: ``calibration.json`` (``tracker_points_m`` and ``world_points_m``, N x 3 each) through
   :func:`capture.hand.calibrate`, or a given :class:`~capture.hand.Calibration`;
2. markers: :func:`capture.polhemus.read_liberty` (problems logged, short gaps filled if asked) into world
   frame marker poses;
3. hand: :func:`capture.hand.fit_hand` (hand length estimated unless given);
4. object: the TUM depth folder (``depth.txt`` + ``groundtruth.txt`` camera poses) fused by
   :func:`capture.fusion.reconstruct`; the object frame puts the origin at the centre of the mesh's base
   (its lowest point) with the world's axes, so ``world_from_object`` is a translation.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

from electrograsp.errors import InvalidInputError

from .hand import Calibration, HandFitParams, MarkerFrames, calibrate, fit_hand
from .session import Session, validate_session

__all__ = ["ingest", "load_calibration", "reconstruct_folder"]

log = logging.getLogger(__name__)

Progress = Callable[[str, float], None]


def load_calibration(path: str | os.PathLike) -> Calibration:
    """A calibration from a JSON file with ``tracker_points_m`` and ``world_points_m`` (N x 3 each)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        return calibrate(np.asarray(data["tracker_points_m"], dtype=float), np.asarray(data["world_points_m"],
                                                                                         dtype=float))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInputError(f"calibration {path}: {exc}; expected JSON with 'tracker_points_m' and "
                                "'world_points_m' lists of [x, y, z] [m]") from exc


def reconstruct_folder(depth_dir: str | os.PathLike, params=None) -> tuple[trimesh.Trimesh, dict]:
    """Fuse a TUM depth folder (``depth.txt``, ``groundtruth.txt``) into a mesh [m] in the world frame."""
    from .fusion import DepthView, FusionParams, reconstruct
    from .kinect import associate, read_depth_png, read_groundtruth, read_listing

    depth_dir = Path(depth_dir)
    for name in ("depth.txt", "groundtruth.txt"):
        if not (depth_dir / name).exists():
            raise InvalidInputError(f"{depth_dir} has no {name}: a depth folder needs the TUM listing of its "
                                    "frames and the camera poses")
    frames = read_listing(depth_dir / "depth.txt")
    poses = read_groundtruth(depth_dir / "groundtruth.txt")
    ia, ib = associate(frames.timestamps, poses.t)
    if not len(ia):
        raise InvalidInputError(f"{depth_dir}: no depth frame has a camera pose within the association window")
    mats = poses.matrices()
    views = [DepthView(read_depth_png(frames.files[i]), mats[j]) for i, j in zip(ia, ib, strict=True)]
    result = reconstruct(views, params or FusionParams())
    return result.mesh, {"views": len(views), "faces": int(len(result.mesh.faces))}


def ingest(polhemus: str | os.PathLike, depth_dir: str | os.PathLike | None, *,
           calibration: str | os.PathLike | Calibration | None = None, object_mesh: trimesh.Trimesh | None = None,
           object_name: str = "object", fit: HandFitParams = HandFitParams(),  # noqa: B008 - frozen
           fill_gaps: float | None = None,
           fusion=None, progress: Progress | None = None) -> Session:
    """Build a :class:`Session` from a Liberty log and a depth folder (or a given ``object_mesh`` in the
    world frame instead of ``depth_dir``); see the module docstring."""
    from .polhemus import read_liberty

    def report(stage: str, fraction: float) -> None:
        if progress is not None:
            progress(stage, fraction)

    if depth_dir is None and object_mesh is None:
        raise InvalidInputError("ingest needs the object: a depth folder or an object mesh")
    if isinstance(calibration, Calibration):
        cal = calibration
    elif calibration is not None:
        cal = load_calibration(calibration)
    else:
        side = Path(polhemus).with_name("calibration.json")
        cal = load_calibration(side) if side.exists() else Calibration()
        if not side.exists():
            log.warning("no calibration given and none beside the log: the tracker frame is taken as the world")
    report("calibration", 0.05)
    liberty = read_liberty(polhemus, fill_gaps=fill_gaps)
    for p in liberty.problems:
        log.info("liberty %s: %s", polhemus, p.message)
    frames = MarkerFrames.from_liberty(liberty, cal)
    report("markers", 0.15)
    hand = fit_hand(frames, fit)
    report("hand fit", 0.6)
    info: dict = {}
    if object_mesh is None:
        mesh_world, info = reconstruct_folder(depth_dir, fusion)
    else:
        mesh_world = object_mesh.copy()
    report("object", 1.0)
    base = mesh_world.bounds
    origin = np.array([0.5 * (base[0, 0] + base[1, 0]), 0.5 * (base[0, 1] + base[1, 1]), base[0, 2]])
    world_from_object = np.eye(4)
    world_from_object[:3, 3] = origin
    mesh = mesh_world.copy()
    mesh.apply_translation(-origin)
    provenance = {"polhemus": str(polhemus), "depth": str(depth_dir) if depth_dir else None,
                  "liberty_problems": liberty.problem_counts() if hasattr(liberty, "problem_counts") else {},
                  "reconstruction": info, "fit": hand.summary()}
    session = Session(object_name, mesh, world_from_object, hand, frames, cal, provenance)
    return validate_session(session)
