"""Frames of a verification run from a fixed camera: PyBullet's CPU renderer (``ER_TINY_RENDERER``, no
display needed) to PNG files and an MP4 (opencv, ``mp4v``), each written atomically."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from .._cache import atomic_write_bytes
from ..errors import ConfigError, DependencyError

__all__ = ["Camera", "FrameRecorder"]

log = logging.getLogger(__name__)

#: Direction towards the light of the tiny renderer (world frame).
LIGHT_DIRECTION = (0.4, -0.6, 1.0)


@dataclass(frozen=True)
class Camera:
    """A fixed pinhole camera orbiting a target point (PyBullet's yaw/pitch convention, z up). With ``target``
    None it looks at the settled object's centre of mass raised by half the lift height."""

    target: tuple[float, float, float] | None = None  # [m] world point looked at; None: above the object
    distance: float = 0.75  # [m] from the target
    yaw_deg: float = 45.0  # [deg] about world z
    pitch_deg: float = -25.0  # [deg] negative looks down
    fov_deg: float = 50.0  # [deg] vertical field of view
    width: int = 320  # [px]
    height: int = 240  # [px]
    near: float = 0.02  # [m] clipping planes
    far: float = 5.0

    def __post_init__(self) -> None:
        if not (self.width > 0 and self.height > 0 and self.distance > 0 and 0 < self.fov_deg < 180
                and 0 < self.near < self.far):
            raise ConfigError(f"camera needs positive width, height, distance, 0 < fov_deg < 180 and "
                              f"0 < near < far, got {self}")
        if self.target is not None and (len(self.target) != 3 or not np.isfinite(self.target).all()):
            raise ConfigError(f"camera target must be three finite numbers [m] or None, got {self.target!r}")


def _cv2():
    try:
        import cv2
    except ImportError as exc:  # pragma: no cover - a core dependency
        raise DependencyError("rendering a verification run needs opencv: pip install opencv-python-headless") from exc
    return cv2


class FrameRecorder:
    """Renders the client's scene on :meth:`capture`; every ``png_stride``-th frame (and the last) goes to
    ``out_dir/frames/frame_NNNNN.png`` when ``png``, every frame to ``out_dir/video.mp4`` when ``video``.
    :meth:`close` finishes the files (the MP4 appears by an atomic rename) and returns their paths."""

    def __init__(self, client, camera: Camera, target, out_dir: Path, *, fps: float, png: bool, video: bool,
                 png_stride: int) -> None:
        self.client, self.camera, self.fps = client, camera, float(fps)
        self.png, self.video, self.png_stride = png, video, max(1, int(png_stride))
        self.out_dir = Path(out_dir)
        tgt = camera.target if camera.target is not None else target
        self._view = client.computeViewMatrixFromYawPitchRoll([float(v) for v in tgt], camera.distance,
                                                              camera.yaw_deg, camera.pitch_deg, 0.0, 2)
        self._proj = client.computeProjectionMatrixFOV(camera.fov_deg, camera.width / camera.height, camera.near,
                                                       camera.far)
        self.frames: list[str] = []
        self._count = 0
        self._last: np.ndarray | None = None
        self._writer = None
        self._tmp_video: Path | None = None
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if png:  # frames of an earlier run in the same folder would mix with these
            for old in (self.out_dir / "frames").glob("frame_*.png"):
                old.unlink()
        if video:
            cv2 = _cv2()
            self._tmp_video = self.out_dir / f".video.{os.getpid()}.tmp.mp4"
            self._writer = cv2.VideoWriter(str(self._tmp_video), cv2.VideoWriter_fourcc(*"mp4v"), self.fps,
                                           (camera.width, camera.height))
            if not self._writer.isOpened():
                raise DependencyError("opencv could not open an mp4v video writer; install opencv-python-headless")

    def capture(self) -> None:
        cam = self.camera
        img = self.client.getCameraImage(cam.width, cam.height, self._view, self._proj, shadow=0,
                                         lightDirection=list(LIGHT_DIRECTION), renderer=pb.ER_TINY_RENDERER)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (cam.height, cam.width, 4))
        bgr = np.ascontiguousarray(rgba[..., 2::-1])
        if self._writer is not None:
            self._writer.write(bgr)
        if self.png and self._count % self.png_stride == 0:
            self._write_png(bgr, self._count)
            self._last = None
        else:
            self._last = bgr
        self._count += 1

    def _write_png(self, bgr: np.ndarray, index: int) -> None:
        ok, buf = _cv2().imencode(".png", bgr)
        if not ok:  # pragma: no cover
            raise DependencyError("opencv could not encode a PNG frame")
        path = self.out_dir / "frames" / f"frame_{index:05d}.png"
        atomic_write_bytes(path, buf.tobytes())
        self.frames.append(str(path))

    def close(self, *, keep: bool = True) -> tuple[list[str], str | None]:
        """Finish the files; ``keep=False`` (an error) drops the partial video. Returns (PNG paths, MP4 path)."""
        video = None
        if self.png and self._last is not None and keep:
            self._write_png(self._last, self._count - 1)
            self._last = None
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            final = self.out_dir / "video.mp4"
            if keep and self._count > 0:
                os.replace(self._tmp_video, final)
                video = str(final)
            else:
                self._tmp_video.unlink(missing_ok=True)
        return list(self.frames), video
