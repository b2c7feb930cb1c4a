"""Kinect v1 depth frames: intrinsics, depth decoding, back-projection, TUM RGB-D files and a noise model.

Conventions
-----------
- Camera frame: the **optical frame**: x right, y down, z forward along the optical axis [m]. A pose
  ``world_from_camera (4, 4)`` maps optical-frame points to the world: ``p_world = T @ p_camera``.
- Pixels: ``u`` the column (right), ``v`` the row (down); pixel ``(u, v)`` has its centre at the integer
  coordinates, the top-left pixel's centre is ``(0, 0)``.
- Depth images ``(H, W)`` float [m] hold ``z`` along the optical axis (not the range along the ray);
  **0 means missing**. On input NaN is accepted as missing too (and turned into 0).
- Back-projection (pinhole, no distortion): ``X = (u - cx) Z / fx``, ``Y = (v - cy) Z / fy``.

Formats
-------
- Raw Kinect v1 frames: 11-bit disparity 0..2047, 2047 = no reading; metres by Nicolas Burrus's fit
  ``z = 1 / (raw * -0.0030711016 + 3.3309495161)`` (:func:`raw_to_depth`, inverse :func:`depth_to_raw`).
- TUM RGB-D depth: 16-bit PNG, 5000 units per metre, 0 = missing (:func:`read_depth_png`,
  :func:`write_depth_png`); ``rgb.txt`` / ``depth.txt`` listings (:func:`read_listing`), the
  ``groundtruth.txt`` trajectory ``timestamp tx ty tz qx qy qz qw`` (scalar last, :func:`read_groundtruth`)
  and the timestamp association within 0.02 s (:func:`associate`).

Noise
-----
:class:`KinectNoise` turns a clean rendered depth image into a plausible Kinect v1 frame: axial Gaussian
noise growing with depth squared, quantisation through the 11-bit disparity, missing pixels at depth
discontinuities and outside the working range, optional flying pixels; driven by a seeded
``numpy.random.Generator``.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from electrograsp._cache import atomic_write_bytes
from electrograsp.errors import InvalidInputError

__all__ = [
    "ASSOCIATION_MAX_DIFFERENCE",
    "BURRUS_OFFSET",
    "BURRUS_SLOPE",
    "RAW_MAX_VALID",
    "RAW_NO_READING",
    "TUM_DEPTH_SCALE",
    "DepthFormatError",
    "KINECT_V1",
    "FrameList",
    "Intrinsics",
    "KinectNoise",
    "PoseTrack",
    "associate",
    "check_depth",
    "depth_to_points",
    "depth_to_raw",
    "project_points",
    "quantise_depth",
    "raw_to_depth",
    "read_depth_png",
    "read_groundtruth",
    "read_listing",
    "write_depth_png",
]

log = logging.getLogger(__name__)

#: Raw value of a pixel without a reading (all 11 bits set).
RAW_NO_READING = 2047
#: Burrus's raw-to-metres fit ``z = 1 / (raw * BURRUS_SLOPE + BURRUS_OFFSET)`` (Nicolas Burrus, Kinect calibration).
BURRUS_SLOPE = -0.0030711016
BURRUS_OFFSET = 3.3309495161
#: Largest raw value the fit maps to a positive depth (the denominator vanishes at raw 1084.6); larger
#: raw values other than :data:`RAW_NO_READING` are treated as missing.
RAW_MAX_VALID = 1084
#: TUM RGB-D depth PNGs store ``round(z * 5000)`` (0.2 mm units), 0 = missing.
TUM_DEPTH_SCALE = 5000.0
#: Largest time difference [s] for two TUM timestamps to be associated (TUM's ``associate.py`` default).
ASSOCIATION_MAX_DIFFERENCE = 0.02
#: Largest unsigned 16-bit value, the deepest TUM depth is UINT16_MAX / TUM_DEPTH_SCALE = 13.1 m.
_UINT16_MAX = 65535


class DepthFormatError(InvalidInputError):
    """A depth image or a TUM text file that cannot be read: wrong dtype, shape, bit depth or syntax."""


# ---------------------------------------------------------------------- intrinsics
@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of a depth camera in the optical frame (x right, y down, z forward).

    Defaults: the Kinect v1 values used by ROS and the TUM RGB-D benchmark (640 x 480). A pixel ``(u, v)``
    (column, row; centre of the top-left pixel at (0, 0)) at depth ``Z`` [m] back-projects to
    ``X = (u - cx) Z / fx``, ``Y = (v - cy) Z / fy``.
    """

    fx: float = 525.0  # focal length along u [px]
    fy: float = 525.0  # focal length along v [px]
    cx: float = 319.5  # principal point, column [px]
    cy: float = 239.5  # principal point, row [px]
    width: int = 640  # image columns [px]
    height: int = 480  # image rows [px]

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            value = getattr(self, name)
            if not isinstance(value, (int, float, np.integer, np.floating)) or not np.isfinite(value):
                raise InvalidInputError(f"Intrinsics.{name} must be a finite number, got {value!r}")
        if self.fx <= 0 or self.fy <= 0:
            raise InvalidInputError(f"Intrinsics focal lengths must be positive, got fx={self.fx!r}, fy={self.fy!r}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise InvalidInputError(f"Intrinsics.{name} must be a positive integer, got {value!r}")

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape ``(height, width)`` as numpy orders it."""
        return (int(self.height), int(self.width))

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix ``K``: ``[u, v, 1]^T ~ K [X, Y, Z]^T``."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, factor: float) -> Intrinsics:
        """The same camera at ``factor`` times the resolution (pixel centres stay on the same rays)."""
        if not factor > 0:
            raise InvalidInputError(f"scale factor must be positive, got {factor!r}")
        return Intrinsics(fx=self.fx * factor, fy=self.fy * factor, cx=(self.cx + 0.5) * factor - 0.5,
                          cy=(self.cy + 0.5) * factor - 0.5, width=max(1, round(self.width * factor)),
                          height=max(1, round(self.height * factor)))

    def rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Per pixel ``(X/Z, Y/Z)`` of its ray, two ``(H, W)`` arrays: ``(u - cx) / fx`` and ``(v - cy) / fy``."""
        u = (np.arange(self.width) - self.cx) / self.fx
        v = (np.arange(self.height) - self.cy) / self.fy
        return np.broadcast_to(u[None, :], self.shape), np.broadcast_to(v[:, None], self.shape)


#: Kinect v1 defaults (ROS, TUM): fx = fy = 525, cx = 319.5, cy = 239.5, 640 x 480.
KINECT_V1 = Intrinsics()


# ---------------------------------------------------------------------- depth arrays
def check_depth(depth: np.ndarray, intrinsics: Intrinsics | None = None, *, name: str = "depth") -> np.ndarray:
    """Validate a metric depth image and return it as a new float64 ``(H, W)`` array, missing = 0.

    Raises :class:`DepthFormatError` for a dtype that is not float (integers are raw or TUM units, not
    metres), a shape that is not 2-D (or differs from ``intrinsics.shape``), negative or infinite values.
    NaN is accepted as missing.
    """
    arr = np.asarray(depth)
    if arr.ndim != 2:
        raise DepthFormatError(f"{name} must be a 2-D image (H, W) of metres, got shape {arr.shape}")
    if intrinsics is not None and arr.shape != intrinsics.shape:
        raise DepthFormatError(f"{name} has shape {arr.shape}, the intrinsics expect (H, W) = {intrinsics.shape}")
    return _metres(arr, name)


def _metres(depth: np.ndarray, name: str = "depth") -> np.ndarray:
    """Any-shape depth [m] as a new float64 array, NaN -> 0; refuses non-float, infinite, negative."""
    arr = np.asarray(depth)
    if arr.dtype.kind in "iu":
        raise DepthFormatError(
            f"{name} must be float metres, got integers ({arr.dtype}): decode raw Kinect disparity with "
            "raw_to_depth, TUM PNG units with read_depth_png (or divide by 5000)"
        )
    if arr.dtype.kind != "f":
        raise DepthFormatError(f"{name} must be a float array of metres, got dtype {arr.dtype}")
    out = np.array(arr, dtype=np.float64)
    nan = np.isnan(out)
    out[nan] = 0.0
    if np.isinf(out).any():
        raise DepthFormatError(f"{name} has infinite values; use 0 (or NaN) for missing pixels")
    if (out < 0).any():
        raise DepthFormatError(f"{name} has negative depths (min {out.min():.4g} m); depths are >= 0, 0 = missing")
    return out


def raw_to_depth(raw: np.ndarray) -> np.ndarray:
    """Raw 11-bit Kinect v1 disparity (integers 0..2047) to depth [m] by Burrus's fit; missing -> 0.

    ``RAW_NO_READING`` (2047) and values above :data:`RAW_MAX_VALID` (where the fit has no positive
    depth) are missing. Raises :class:`DepthFormatError` for a non-integer dtype or values outside 0..2047.
    """
    arr = np.asarray(raw)
    if arr.dtype.kind not in "iu":
        raise DepthFormatError(
            f"raw Kinect disparity must be an integer array (11-bit, 0..2047), got dtype {arr.dtype}"
        )
    if arr.size and (arr.min() < 0 or arr.max() > RAW_NO_READING):
        raise DepthFormatError(
            f"raw Kinect disparity must be 11-bit (0..{RAW_NO_READING}), got values {arr.min()}..{arr.max()}"
        )
    r = arr.astype(np.float64)
    valid = arr <= RAW_MAX_VALID
    out = np.zeros(arr.shape, dtype=np.float64)
    out[valid] = 1.0 / (r[valid] * BURRUS_SLOPE + BURRUS_OFFSET)
    return out


def depth_to_raw(depth: np.ndarray) -> np.ndarray:
    """Depth [m] to raw 11-bit disparity (uint16), the inverse of :func:`raw_to_depth` rounded to integers.

    Missing pixels (0 or NaN) and depths the fit cannot represent (nearer than raw 0, 0.30 m, or beyond
    raw :data:`RAW_MAX_VALID`) become :data:`RAW_NO_READING`.
    """
    z = _metres(depth)
    out = np.full(z.shape, RAW_NO_READING, dtype=np.uint16)
    valid = z > 0
    raw = np.rint((1.0 / np.where(valid, z, 1.0) - BURRUS_OFFSET) / BURRUS_SLOPE)
    ok = valid & (raw >= 0) & (raw <= RAW_MAX_VALID)
    out[ok] = raw[ok].astype(np.uint16)
    return out


def quantise_depth(depth: np.ndarray) -> np.ndarray:
    """Depth [m] as the Kinect v1 can report it: encoded to raw disparity, rounded, decoded.

    The step between representable depths is about ``-BURRUS_SLOPE * z**2``: 0.8 mm at 0.5 m, 3.1 mm at
    1 m, 2.8 cm at 3 m. Depths the fit cannot represent become missing (0).
    """
    return raw_to_depth(depth_to_raw(depth))


def depth_to_points(
    depth: np.ndarray,
    intrinsics: Intrinsics = KINECT_V1,
    world_from_camera: np.ndarray | None = None,
    *,
    stride: int = 1,
    organized: bool = False,
) -> np.ndarray:
    """Back-project a depth image [m] to 3-D points [m].

    Parameters
    ----------
    depth : (H, W) float
      Depth along the optical axis [m], 0 (or NaN) = missing; ``(H, W)`` must match ``intrinsics``.
    intrinsics : Intrinsics
      Pinhole model: ``X = (u - cx) Z / fx``, ``Y = (v - cy) Z / fy`` in the optical frame (x right, y down,
      z forward).
    world_from_camera : (4, 4) float, optional
      Pose of the optical frame; points are returned in the world frame when given, else in the camera frame.
    stride : int
      Use every ``stride``-th pixel along rows and columns (a cheap subsample).
    organized : bool
      Return ``(H', W', 3)`` with NaN at missing pixels instead of the ``(n, 3)`` valid points (row-major).
    """
    z = check_depth(depth, intrinsics)
    if not isinstance(stride, (int, np.integer)) or stride < 1:
        raise InvalidInputError(f"stride must be a positive integer, got {stride!r}")
    ru, rv = intrinsics.rays()
    z, ru, rv = z[::stride, ::stride], ru[::stride, ::stride], rv[::stride, ::stride]
    pts = np.stack([ru * z, rv * z, z], axis=-1)
    if world_from_camera is not None:
        pose = _check_pose(world_from_camera)
        pts = pts @ pose[:3, :3].T + pose[:3, 3]
    if organized:
        pts = pts.copy()
        pts[z <= 0] = np.nan
        return pts
    return np.ascontiguousarray(pts[z > 0])


def project_points(points_camera: np.ndarray, intrinsics: Intrinsics = KINECT_V1) -> tuple[np.ndarray, np.ndarray]:
    """Project optical-frame points ``(n, 3)`` [m] to pixel coordinates: ``uv (n, 2)`` [px] and ``z (n,)`` [m].

    ``u = fx X / Z + cx``, ``v = fy Y / Z + cy``; points with ``Z <= 0`` (behind the camera) get NaN pixels.
    """
    p = np.asarray(points_camera, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(f"points must be (n, 3), got shape {p.shape}")
    z = p[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(z > 0, 1.0 / z, np.nan)
    uv = np.stack([intrinsics.fx * p[:, 0] * inv + intrinsics.cx, intrinsics.fy * p[:, 1] * inv + intrinsics.cy], 1)
    return uv, z.copy()


def _check_pose(pose: np.ndarray, name: str = "world_from_camera") -> np.ndarray:
    arr = np.asarray(pose, dtype=np.float64)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be a finite (4, 4) homogeneous transform, got shape {arr.shape}")
    if not np.allclose(arr[3], [0.0, 0.0, 0.0, 1.0]) or not np.allclose(arr[:3, :3] @ arr[:3, :3].T, np.eye(3),
                                                                        atol=1e-6):
        raise InvalidInputError(f"{name} must be a rigid transform (orthonormal rotation, last row 0 0 0 1)")
    return arr


# ---------------------------------------------------------------------- PNG files
DepthEncoding = Literal["tum", "raw"]


def read_depth_png(path: str | os.PathLike, *, encoding: DepthEncoding = "tum",
                   scale: float = TUM_DEPTH_SCALE) -> np.ndarray:
    """Read a 16-bit single-channel depth image (PNG, or any format OpenCV reads unchanged) to metres.

    ``encoding="tum"``: values are ``z * scale`` (TUM: 5000 per metre), 0 = missing.
    ``encoding="raw"``: values are raw 11-bit Kinect disparity, decoded by :func:`raw_to_depth`.
    Returns ``(H, W)`` float64 [m], 0 = missing. Raises :class:`DepthFormatError` for a missing or
    unreadable file, an 8-bit or multi-channel image, or raw values beyond 11 bits.
    """
    import cv2

    if encoding not in ("tum", "raw"):
        raise InvalidInputError(f"encoding must be 'tum' or 'raw', got {encoding!r}")
    p = Path(path)
    if not p.is_file():
        raise DepthFormatError(f"depth image {str(p)!r} does not exist")
    img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise DepthFormatError(f"depth image {str(p)!r} could not be decoded by OpenCV")
    if img.ndim != 2:
        raise DepthFormatError(f"depth image {str(p)!r} has {img.shape[2]} channels; a depth image has one")
    if img.dtype != np.uint16:
        raise DepthFormatError(
            f"depth image {str(p)!r} is {img.dtype} ({8 * img.dtype.itemsize}-bit); depth images are 16-bit "
            "single channel (TUM: 5000 units per metre)"
        )
    if encoding == "raw":
        return raw_to_depth(img)
    if not scale > 0:
        raise InvalidInputError(f"scale must be positive (units per metre), got {scale!r}")
    return img.astype(np.float64) / float(scale)


def write_depth_png(path: str | os.PathLike, depth: np.ndarray, *, encoding: DepthEncoding = "tum",
                    scale: float = TUM_DEPTH_SCALE) -> Path:
    """Write a depth image [m] (0 or NaN = missing) as a 16-bit PNG, atomically.

    ``encoding="tum"``: ``round(z * scale)``; a depth above ``65535 / scale`` (13.1 m for TUM) is refused.
    ``encoding="raw"``: 11-bit Kinect disparity (:func:`depth_to_raw`). Returns the path.
    """
    import cv2

    z = check_depth(depth)
    if encoding == "raw":
        img = depth_to_raw(z)
    elif encoding == "tum":
        if not scale > 0:
            raise InvalidInputError(f"scale must be positive (units per metre), got {scale!r}")
        units = np.rint(z * float(scale))
        if units.max(initial=0.0) > _UINT16_MAX:
            raise DepthFormatError(
                f"depth up to {z.max():.4g} m does not fit a 16-bit PNG at {scale:g} units per metre "
                f"(max {_UINT16_MAX / scale:.4g} m)"
            )
        img = units.astype(np.uint16)
    else:
        raise InvalidInputError(f"encoding must be 'tum' or 'raw', got {encoding!r}")
    ok, buf = cv2.imencode(".png", img)
    if not ok:  # pragma: no cover - OpenCV always encodes uint16 PNG
        raise DepthFormatError(f"OpenCV could not encode a {img.shape} uint16 PNG")
    p = Path(path)
    atomic_write_bytes(p, buf.tobytes())
    return p


# ---------------------------------------------------------------------- TUM text files
class FrameList(NamedTuple):
    """A TUM ``rgb.txt`` / ``depth.txt`` listing: ``timestamps (n,)`` [s] and the files, resolved against
    the listing's folder."""

    timestamps: np.ndarray
    files: tuple[Path, ...]


@dataclass(frozen=True, eq=False)
class PoseTrack:
    """A TUM ground-truth trajectory: ``t (n,)`` [s], ``position (n, 3)`` [m], ``quaternion_xyzw (n, 4)``
    (scalar last, as in the file and in scipy/PyBullet), unit norm."""

    t: np.ndarray  # (n,) timestamps [s], as in the file
    position: np.ndarray  # (n, 3) translation tx ty tz [m]
    quaternion_xyzw: np.ndarray  # (n, 4) rotation qx qy qz qw, normalised

    def matrices(self) -> np.ndarray:
        """``(n, 4, 4)`` poses ``world_from_sensor`` (TUM's groundtruth gives the sensor in the world)."""
        from scipy.spatial.transform import Rotation

        out = np.tile(np.eye(4), (len(self.t), 1, 1))
        if len(self.t):
            out[:, :3, :3] = Rotation.from_quat(self.quaternion_xyzw).as_matrix()
        out[:, :3, 3] = self.position
        return out


def _data_lines(path: Path) -> list[tuple[int, list[str]]]:
    if not path.is_file():
        raise DepthFormatError(f"TUM file {str(path)!r} does not exist")
    rows = []
    for number, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        rows.append((number, text.replace(",", " ").split()))
    return rows


def _float(token: str, path: Path, number: int, what: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise DepthFormatError(f"{path}:{number}: {what} {token!r} is not a number") from None
    if not np.isfinite(value):
        raise DepthFormatError(f"{path}:{number}: {what} {token!r} is not finite")
    return value


def read_listing(path: str | os.PathLike) -> FrameList:
    """Read a TUM ``rgb.txt`` / ``depth.txt``: ``timestamp filename`` per line, ``#`` comments skipped.

    Raises :class:`DepthFormatError` (with the line number) for a line without a filename or a
    non-numeric timestamp.
    """
    p = Path(path)
    times, files = [], []
    for number, tokens in _data_lines(p):
        if len(tokens) < 2:
            raise DepthFormatError(f"{p}:{number}: expected 'timestamp filename', got {' '.join(tokens)!r}")
        times.append(_float(tokens[0], p, number, "timestamp"))
        files.append(p.parent / tokens[1])
    return FrameList(np.array(times, dtype=np.float64), tuple(files))


def read_groundtruth(path: str | os.PathLike) -> PoseTrack:
    """Read a TUM ``groundtruth.txt``: ``timestamp tx ty tz qx qy qz qw`` (scalar last), ``#`` comments.

    Quaternions are normalised; a zero quaternion or a line with the wrong number of values raises
    :class:`DepthFormatError` naming the line.
    """
    p = Path(path)
    rows = []
    for number, tokens in _data_lines(p):
        if len(tokens) != 8:
            raise DepthFormatError(
                f"{p}:{number}: expected 8 values 'timestamp tx ty tz qx qy qz qw', got {len(tokens)}"
            )
        values = [_float(tok, p, number, "value") for tok in tokens]
        q = np.array(values[4:])
        norm = float(np.linalg.norm(q))
        if norm < 1e-9:
            raise DepthFormatError(f"{p}:{number}: quaternion qx qy qz qw is zero")
        rows.append(values[:4] + list(q / norm))
    arr = np.array(rows, dtype=np.float64).reshape(-1, 8)
    return PoseTrack(t=arr[:, 0].copy(), position=arr[:, 1:4].copy(), quaternion_xyzw=arr[:, 4:8].copy())


def associate(t_a: Sequence[float] | np.ndarray, t_b: Sequence[float] | np.ndarray, *,
              max_difference: float = ASSOCIATION_MAX_DIFFERENCE, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Match two timestamp lists one-to-one, as TUM's ``associate.py``: all pairs with
    ``|t_a - (t_b + offset)| < max_difference`` [s], accepted greedily from the closest.

    Returns index arrays ``(ia, ib)`` sorted by ``ia``.
    """
    a = np.asarray(t_a, dtype=np.float64).ravel()
    b = np.asarray(t_b, dtype=np.float64).ravel() + float(offset)
    order = np.argsort(b, kind="stable")
    bs = b[order]
    lo = np.searchsorted(bs, a - max_difference, side="left")
    hi = np.searchsorted(bs, a + max_difference, side="right")
    counts = hi - lo
    ia = np.repeat(np.arange(len(a)), counts)
    jb = (np.concatenate([np.arange(s, e) for s, e in zip(lo, hi, strict=True)]) if len(a) else np.zeros(0, int))
    jb = jb.astype(np.int64)
    diff = np.abs(a[ia] - bs[jb])
    keep = diff < max_difference
    ia, jb, diff = ia[keep], jb[keep], diff[keep]
    used_a = np.zeros(len(a), bool)
    used_b = np.zeros(len(b), bool)
    out_a, out_b = [], []
    for k in np.argsort(diff, kind="stable"):
        i, j = ia[k], jb[k]
        if not used_a[i] and not used_b[j]:
            used_a[i] = used_b[j] = True
            out_a.append(i)
            out_b.append(order[j])
    ra, rb = np.array(out_a, dtype=np.int64), np.array(out_b, dtype=np.int64)
    s = np.argsort(ra)
    return ra[s], rb[s]


# ---------------------------------------------------------------------- noise model
#: The axial noise fit passes through these (depth [m], sigma [m]) points: 1.5 mm at 0.5 m, 2.5 cm at 3 m
#: (the Kinect v1 noise reported by Khoshelham and Elberink 2012 and Nguyen et al. 2012).
_SIGMA_NEAR = (0.5, 0.0015)
_SIGMA_FAR = (3.0, 0.025)
_SIGMA_QUADRATIC = (_SIGMA_FAR[1] - _SIGMA_NEAR[1]) / (_SIGMA_FAR[0] ** 2 - _SIGMA_NEAR[0] ** 2)
_SIGMA_OFFSET = _SIGMA_NEAR[1] - _SIGMA_QUADRATIC * _SIGMA_NEAR[0] ** 2


@dataclass(frozen=True)
class KinectNoise:
    """Kinect v1 depth noise for synthetic frames (:meth:`apply`), every stage optional.

    1. Range: pixels nearer than ``min_depth`` or farther than ``max_depth`` are missing.
    2. Edges: a pixel whose 4-neighbour differs by more than ``edge_jump * z`` (or is missing) lies on a
       depth discontinuity; the pixels within ``edge_width`` of one drop out with probability
       ``edge_dropout``. With probability ``flying_pixels`` a surviving far-side edge pixel becomes a
       flying pixel, a uniform mix of the near and far depth.
    3. Random dropout of any pixel with probability ``dropout``.
    4. Axial noise: Gaussian with ``sigma(z) = sigma_offset + sigma_quadratic * z**2`` (a + b z^2, fitted
       through 1.5 mm at 0.5 m and 2.5 cm at 3 m: a = 0.83 mm, b = 2.69 mm/m^2).
    5. Quantisation through the 11-bit disparity (:func:`quantise_depth`): adds a uniform error of one raw
       step ``~ 3.07e-3 z^2`` [m], variance step^2 / 12, to the Gaussian part.
    """

    sigma_offset: float = _SIGMA_OFFSET  # [m] a of sigma(z) = a + b z^2
    sigma_quadratic: float = _SIGMA_QUADRATIC  # [1/m] b of sigma(z) = a + b z^2
    quantise: bool = True  # round through the 11-bit raw disparity
    min_depth: float = 0.5  # [m] nearer pixels are missing (Kinect v1 minimum range)
    max_depth: float = 4.0  # [m] farther pixels are missing (usable range of Kinect v1)
    edge_jump: float = 0.03  # relative depth jump |dz| / z between 4-neighbours that marks a discontinuity
    edge_width: int = 1  # [px] half-width of the band around a discontinuity that may drop out
    edge_dropout: float = 0.5  # probability that a pixel in the edge band is missing
    flying_pixels: float = 0.0  # probability that a far-side edge pixel becomes a flying pixel
    dropout: float = 0.0  # probability that any pixel is missing

    def __post_init__(self) -> None:
        for name in ("sigma_offset", "sigma_quadratic", "min_depth", "max_depth", "edge_jump"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise InvalidInputError(f"KinectNoise.{name} must be finite and >= 0, got {value!r}")
        if self.max_depth <= self.min_depth:
            raise InvalidInputError(
                f"KinectNoise needs min_depth < max_depth, got {self.min_depth!r}, {self.max_depth!r}"
            )
        for name in ("edge_dropout", "flying_pixels", "dropout"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise InvalidInputError(f"KinectNoise.{name} is a probability in [0, 1], got {value!r}")
        if not isinstance(self.edge_width, (int, np.integer)) or self.edge_width < 0:
            raise InvalidInputError(f"KinectNoise.edge_width must be an integer >= 0, got {self.edge_width!r}")

    def axial_sigma(self, z: np.ndarray | float) -> np.ndarray:
        """Standard deviation [m] of the Gaussian axial noise at depth ``z`` [m] (before quantisation)."""
        z = np.asarray(z, dtype=np.float64)
        return self.sigma_offset + self.sigma_quadratic * z**2

    def total_sigma(self, z: np.ndarray | float) -> np.ndarray:
        """Expected standard deviation [m] at depth ``z`` of the whole model: Gaussian plus, when quantising,
        the uniform error of one raw step (Sheppard: variance step^2 / 12)."""
        z = np.asarray(z, dtype=np.float64)
        var = self.axial_sigma(z) ** 2
        if self.quantise:
            var = var + (-BURRUS_SLOPE * z**2) ** 2 / 12.0
        return np.sqrt(var)

    def edges(self, depth: np.ndarray) -> np.ndarray:
        """``(H, W)`` bool: valid pixels on a depth discontinuity (a 4-neighbour jumps by more than
        ``edge_jump * z`` or is missing)."""
        z = check_depth(depth)
        valid = z > 0
        edge = np.zeros(z.shape, dtype=bool)
        for axis in (0, 1):
            a = np.moveaxis(z, axis, 0)
            va = np.moveaxis(valid, axis, 0)
            e = np.moveaxis(edge, axis, 0)
            jump = (np.abs(a[1:] - a[:-1]) > self.edge_jump * np.maximum(a[1:], a[:-1])) | (va[1:] != va[:-1])
            e[1:] |= jump
            e[:-1] |= jump
        return edge & valid

    def apply(self, depth: np.ndarray, rng: np.random.Generator | int = 0) -> np.ndarray:
        """A noisy copy of the clean depth image ``(H, W)`` [m] (0 = missing), drawn from ``rng``
        (a ``numpy.random.Generator`` or a seed)."""
        from scipy import ndimage

        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        z = check_depth(depth)
        z[(z < self.min_depth) | (z > self.max_depth)] = 0.0
        edge = self.edges(z)
        if self.flying_pixels > 0 and edge.any():
            # the far side of a discontinuity: a neighbour that is nearer by more than the jump
            near = ndimage.grey_erosion(np.where(z > 0, z, np.inf), footprint=_CROSS)
            far_side = edge & np.isfinite(near) & (z - near > self.edge_jump * z)
            fly = far_side & (gen.random(z.shape) < self.flying_pixels)
            mix = gen.random(z.shape)
            z[fly] = near[fly] + mix[fly] * (z[fly] - near[fly])
        band = ndimage.binary_dilation(edge, iterations=self.edge_width) if self.edge_width > 0 else edge
        drop = band & (gen.random(z.shape) < self.edge_dropout)
        if self.dropout > 0:
            drop |= gen.random(z.shape) < self.dropout
        z[drop] = 0.0
        valid = z > 0
        noise = gen.standard_normal(z.shape) * self.axial_sigma(z)
        z = np.where(valid, np.maximum(z + noise, 0.0), 0.0)
        if self.quantise:
            z = quantise_depth(z)
        z[(z < self.min_depth) | (z > self.max_depth)] = 0.0
        return z


_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
