"""An object's closed surface from several depth views: table removal, crop, registration, TSDF fusion,
marching cubes and simplification to a charge-ready mesh.

::

    from capture.fusion import DepthView, FusionParams, reconstruct

    views = [DepthView(depth, world_from_camera, Intrinsics()) for depth, world_from_camera in frames]
    result = reconstruct(views, FusionParams(registration="icp"))   # or "known" poses (the default)
    result.mesh            # closed, outward trimesh in the world frame [m], ~3000 triangles
    result.info["stages"]  # seconds per stage

The pipeline (:func:`reconstruct`):

1. **Points**: every view back-projected (every ``sample_stride``-th pixel) into the world with its pose.
2. **Table**: a plane fitted by RANSAC (:func:`fit_plane`, seeded, inliers within ``plane_tolerance``) or
   given; its normal points towards the cameras.
3. **Object points**: first of all, only the points inside the workspace: ``crop`` (a :class:`BoxCrop` or
   :class:`SphereCrop`) when given, else (``auto_crop``) a sphere around the point the cameras' optical
   axes pass closest to, of half the median camera distance (so that walls and floor do not compete with
   the table); then those more than ``object_clearance`` above the table and over it (inside the prism on
   the convex hull of the table's points), and of these the largest connected cluster.
4. **Registration**: the poses as given (``"known"``) or refined by point-to-plane ICP (:func:`icp`), a
   simple multi-view ICP: each view's points on and around the object (every ``icp_stride``-th pixel)
   are registered to the union of all the other views (thinned to one point per voxel), all corrections
   applied at once, ``icp_rounds`` times. (Registering a view to its neighbour alone, with which it
   overlaps only partly, lets a nearly symmetric object slide round its axis; registering to a TSDF
   model fused from misaligned views registers to a model eroded by the free-space carving.)
5. **TSDF** (:class:`TsdfVolume`, KinectFusion, Newcombe et al. 2011): a voxel grid aligned with the
   table around the object; per view each voxel centre is projected into the depth image, its projective
   signed distance ``(depth - z) * |ray|`` truncated to ``truncation`` and averaged with weight 1 per view
   (capped at ``max_weight``). Voxels only ever seen more than ``truncation`` behind a surface are inside;
   voxels never seen are outside.
6. **Closing the bottom**: the table side of the object is never seen. The volume is intersected with the
   half-space above the table (the voxel value is the maximum of the TSDF and the distance below the
   plane, both positive outside), so the surface closes exactly on the table plane.
7. **Surface**: marching cubes (``skimage.measure.marching_cubes``) of the largest inside component with
   its cavities filled, simplified to ``target_faces`` by quadric edge collapse (``simplifier="qem"``:
   :func:`capture._decimate.decimate`, which checks the link condition and so stays a closed two-manifold;
   trimesh's ``simplify_quadric_decimation`` through fast-simplification does not check it and leaves
   non-manifold edges on some of these meshes, so ``"fast-simplification"`` falls back to ``"qem"``
   when that happens), validated by :func:`electrograsp.objects.validate_mesh` (closed, outward).

Frames: points and poses in the world frame [m]; cameras in the optical frame (x right, y down, z
forward), depth images ``(H, W)`` [m] with 0 = missing (see :mod:`capture.kinect`). Signed distances
are positive outside the object.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numba
import numpy as np
import trimesh
from numba import prange

from electrograsp.errors import ConfigError, InvalidInputError, MeshError, SolverError

from .kinect import KINECT_V1, Intrinsics, _check_pose, check_depth, depth_to_points

__all__ = [
    "DEFAULT_TARGET_FACES",
    "PLANE_INLIER_TOL",
    "BoxCrop",
    "DepthView",
    "FusionParams",
    "IcpParams",
    "IcpResult",
    "Plane",
    "ReconstructionError",
    "ReconstructionResult",
    "SphereCrop",
    "TsdfVolume",
    "crop_points",
    "fit_plane",
    "icp",
    "reconstruct",
]

log = logging.getLogger(__name__)

#: RANSAC inlier tolerance [m] of the table plane: about 2 sigma of Kinect v1 noise at 0.8 m (2.6 mm with the
#: 2 mm quantisation step, see :class:`capture.kinect.KinectNoise`).
PLANE_INLIER_TOL = 0.005
#: Triangle budget of the reconstructed mesh: the issue asks 2-5k triangles for charging.
DEFAULT_TARGET_FACES = 3000
#: Points scored per RANSAC hypothesis (a random subset of the cloud; the final fit uses every inlier).
RANSAC_SCORE_POINTS = 50_000
#: Largest number of voxels a volume may have (256 MB of float32 TSDF, weights and flags).
MAX_VOXELS = 30_000_000
#: ICP leaves a direction of the 6-D pose unchanged when its curvature (eigenvalue of the Gauss-Newton
#: matrix, rotations scaled by the cloud's radius) is below this fraction of the largest one.
ICP_CONDITION = 1e-3
#: Pixel offset of the differences that give a depth pixel's normal (a wider base than 1 px averages noise).
NORMAL_STEP = 2
#: A normal is dropped when a neighbour's depth differs by more than this many times the lateral spacing
#: (a surface steeper than ~84 degrees to the ray, or a discontinuity).
NORMAL_MAX_JUMP = 10.0
#: The automatic workspace's radius as a fraction of the median camera distance to the focus point.
AUTO_CROP_FRACTION = 0.5
#: The optical axes converge when the smallest eigenvalue of sum(I - d d^T) is at least this fraction of the
#: largest (parallel axes leave it 0).
AUTO_CROP_MIN_SPREAD = 0.01
#: Fewest points of a view in the object region for it to be registered (else its pose is kept).
ICP_MIN_POINTS = 50
#: (aggression, face-count factor) pairs tried in turn by ``simplifier="fast-simplification"`` until one gives
#: a closed two-manifold; aggression 0-10 is fast-simplification's "slow and good" to "fast and bad".
SIMPLIFY_ATTEMPTS = ((7, 1.0), (5, 1.0), (3, 1.0), (7, 1.1), (5, 1.1), (3, 1.1), (7, 0.9), (5, 0.9), (3, 0.9))
#: Cross-product norm [m^2] below which three RANSAC samples count as collinear.
_EPS = 1e-12


class ReconstructionError(SolverError):
    """The views do not yield an object: no table found, no points above it, an empty volume."""


# ---------------------------------------------------------------------- inputs and parameters
@dataclass(frozen=True, eq=False)
class DepthView:
    """One registered depth frame: ``depth (H, W)`` [m] along the optical axis (0 = missing), the pose
    ``world_from_camera (4, 4)`` of its optical frame (x right, y down, z forward), its intrinsics."""

    depth: np.ndarray  # (H, W) float [m], 0 = missing
    world_from_camera: np.ndarray  # (4, 4) rigid transform, optical frame to world
    intrinsics: Intrinsics = KINECT_V1  # pinhole model of the depth camera

    def __post_init__(self) -> None:
        object.__setattr__(self, "depth", check_depth(self.depth, self.intrinsics))
        object.__setattr__(self, "world_from_camera", _check_pose(self.world_from_camera))


@dataclass(frozen=True)
class Plane:
    """The plane ``normal . x = offset`` [m]; ``distance(x) = normal . x - offset`` is positive on the side
    the unit ``normal`` points to (above the table)."""

    normal: tuple[float, float, float]  # unit normal
    offset: float  # [m] signed distance of the plane from the origin along the normal

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=np.float64).ravel()
        norm = float(np.linalg.norm(n)) if n.size == 3 else 0.0
        if not norm > 0 or not np.isfinite(self.offset):
            raise InvalidInputError(f"Plane needs a non-zero 3-vector normal and a finite offset, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(x) for x in n / norm))
        object.__setattr__(self, "offset", float(self.offset) / norm)

    @classmethod
    def from_point_normal(cls, point: Sequence[float], normal: Sequence[float]) -> Plane:
        n = np.asarray(normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        return cls(tuple(n), float(n @ np.asarray(point, dtype=np.float64)))

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distances ``(n,)`` [m] of ``points (n, 3)``, positive above."""
        return np.asarray(points, dtype=np.float64) @ np.asarray(self.normal) - self.offset

    def flipped(self) -> Plane:
        return Plane(tuple(-np.asarray(self.normal)), -self.offset)


@dataclass(frozen=True)
class BoxCrop:
    """Keep the points inside the axis-aligned world box ``lower <= p <= upper`` [m]."""

    lower: tuple[float, float, float]  # [m] world frame
    upper: tuple[float, float, float]  # [m] world frame

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64)
        return np.all((p >= np.asarray(self.lower)) & (p <= np.asarray(self.upper)), axis=1)


@dataclass(frozen=True)
class SphereCrop:
    """Keep the points within ``radius`` [m] of ``center`` [m] (world frame)."""

    center: tuple[float, float, float]  # [m] world frame
    radius: float  # [m]

    def contains(self, points: np.ndarray) -> np.ndarray:
        d = np.asarray(points, dtype=np.float64) - np.asarray(self.center)
        return np.einsum("ij,ij->i", d, d) <= float(self.radius) ** 2


Crop = BoxCrop | SphereCrop


def crop_points(points: np.ndarray, crop: Crop) -> np.ndarray:
    """The rows of ``points (n, 3)`` inside ``crop``."""
    p = np.asarray(points, dtype=np.float64)
    return p[crop.contains(p)]


@dataclass(frozen=True)
class IcpParams:
    """Point-to-plane ICP (Chen and Medioni 1992; linearised as Low 2004)."""

    max_iterations: int = 20  # Gauss-Newton steps at most
    max_distance: float = 0.015  # [m] correspondences farther apart are rejected
    tolerance: float = 1e-5  # stop when the step's rotation [rad] and translation [m] fall below this
    normal_neighbours: int = 12  # target points per normal estimate (PCA)
    max_points: int = 4_000  # source points used (a seeded random subset)
    max_normal_angle_deg: float = 45.0  # [deg] pairs with more different normals are rejected (if given)
    seed: int = 0  # of the subset


@dataclass(frozen=True)
class FusionParams:
    """Parameters of :func:`reconstruct`; every length in metres."""

    voxel_size: float = 0.002  # [m] edge of a TSDF voxel
    truncation: float = 0.008  # [m] TSDF truncation distance (several voxels, above the depth noise)
    max_weight: float = 64.0  # cap of the running-average weight per voxel
    table: Literal["ransac", "none"] | Plane = "ransac"  # fit the table, no table, or a known plane
    plane_tolerance: float = PLANE_INLIER_TOL  # [m] RANSAC inlier distance of the table
    ransac_iterations: int = 300  # RANSAC hypotheses
    object_clearance: float = 0.01  # [m] points this far above the table belong to the object
    crop: BoxCrop | SphereCrop | None = None  # workspace: only points inside it count (None: see auto_crop)
    auto_crop: bool = True  # without a crop: the sphere around the point the cameras look at (see reconstruct)
    cluster_voxel: float = 0.006  # [m] grid of the connected-cluster search
    registration: Literal["known", "icp"] = "known"  # use the poses, or refine them by ICP
    icp: IcpParams = field(default_factory=IcpParams)  # ICP settings for registration="icp"
    icp_surround: float = 0.05  # [m] table around the object used by ICP (constrains tilt and height)
    icp_rounds: int = 2  # rounds of registering every view to all the others
    icp_stride: int = 1  # pixel stride of the points registered (every pixel: noise averages out)
    margin: float = 0.015  # [m] volume beyond the object's points on every side (> truncation)
    sample_stride: int = 4  # pixel stride of the point clouds for the plane and the object's bounds
    target_faces: int = DEFAULT_TARGET_FACES  # triangle budget of the simplified mesh (0: no simplification)
    simplifier: Literal["qem", "fast-simplification"] = "qem"  # own manifold-safe QEM, or trimesh's (+ fallback)
    seed: int = 0  # RANSAC seed

    def __post_init__(self) -> None:
        for name in ("voxel_size", "truncation", "max_weight", "plane_tolerance", "cluster_voxel", "margin"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ConfigError(f"FusionParams.{name} must be positive, got {value!r}")
        if self.truncation < self.voxel_size:
            raise ConfigError(f"FusionParams.truncation ({self.truncation!r}) must be at least voxel_size "
                              f"({self.voxel_size!r})")
        if self.margin < self.truncation:
            raise ConfigError(
                f"FusionParams.margin ({self.margin!r}) must be at least truncation ({self.truncation!r})"
            )
        if not (isinstance(self.table, Plane) or self.table in ("ransac", "none")):
            raise ConfigError(f"FusionParams.table must be 'ransac', 'none' or a Plane, got {self.table!r}")
        if self.simplifier not in ("qem", "fast-simplification"):
            raise ConfigError(
                f"FusionParams.simplifier must be 'qem' or 'fast-simplification', got {self.simplifier!r}"
            )
        if self.registration not in ("known", "icp"):
            raise ConfigError(f"FusionParams.registration must be 'known' or 'icp', got {self.registration!r}")
        if self.target_faces < 0 or min(self.sample_stride, self.icp_stride, self.ransac_iterations) < 1 \
                or self.icp_rounds < 0:
            raise ConfigError("FusionParams: target_faces >= 0, sample_stride, icp_stride, ransac_iterations >= 1 and "
                              "icp_rounds >= 0 needed")


class IcpResult(NamedTuple):
    """``transform (4, 4)`` maps the source onto the target (``target ~ transform @ source``); ``rmse`` [m]
    of the point-to-plane residuals of the inlier pairs; ``fitness`` the fraction of source points with a
    correspondence within ``max_distance``."""

    transform: np.ndarray
    rmse: float
    fitness: float
    iterations: int
    converged: bool


@dataclass(frozen=True, eq=False)
class ReconstructionResult:
    """What :func:`reconstruct` returns."""

    mesh: trimesh.Trimesh  # closed outward surface [m], world frame, validated (metadata["report"])
    info: dict[str, Any]  # stages [s], plane, grid, counts, ICP statistics, volume [m^3]
    poses: np.ndarray  # (n, 4, 4) world_from_camera used for the fusion (refined with ICP)
    plane: Plane | None  # the table plane (None without a table)


# ---------------------------------------------------------------------- plane fit
def fit_plane(points: np.ndarray, *, tolerance: float = PLANE_INLIER_TOL, iterations: int = 300,
              seed: int | np.random.Generator = 0, up: Sequence[float] | None = None) -> tuple[Plane, np.ndarray]:
    """Fit the dominant plane of ``points (n, 3)`` [m] by RANSAC, then least squares on its inliers.

    Hypotheses from three random points (a seeded generator) are scored on up to
    :data:`RANSAC_SCORE_POINTS` points by their inlier count (``|distance| <= tolerance``); the best is
    refined by a total least-squares fit (SVD) of all its inliers, twice. The normal is oriented towards
    ``up`` when given. Returns the plane and the ``(n,)`` inlier mask.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3:
        raise InvalidInputError(f"fit_plane needs (n, 3) points with n >= 3, got shape {p.shape}")
    if not tolerance > 0:
        raise InvalidInputError(f"tolerance must be positive, got {tolerance!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    score = p if len(p) <= RANSAC_SCORE_POINTS else p[rng.choice(len(p), RANSAC_SCORE_POINTS, replace=False)]
    best_n, best_d, best_count = None, 0.0, -1
    for _ in range(int(iterations)):
        a, b, c = score[rng.choice(len(score), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm < _EPS:
            continue
        n /= norm
        d = float(n @ a)
        count = int(np.count_nonzero(np.abs(score @ n - d) <= tolerance))
        if count > best_count:
            best_n, best_d, best_count = n, d, count
    if best_n is None:
        raise ReconstructionError("fit_plane: every sampled triple was collinear; the points span no plane")
    n, d = best_n, best_d
    for _ in range(2):
        inliers = np.abs(p @ n - d) <= tolerance
        if np.count_nonzero(inliers) < 3:
            break
        q = p[inliers]
        centre = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
        n = vt[2] * np.sign(vt[2] @ n)
        d = float(n @ centre)
    plane = Plane(tuple(n), d)
    if up is not None and np.asarray(plane.normal) @ np.asarray(up, dtype=np.float64) < 0:
        plane = plane.flipped()
    return plane, np.abs(plane.distance(p)) <= tolerance


# ---------------------------------------------------------------------- ICP
def _normals(points: np.ndarray, k: int) -> np.ndarray:
    from scipy.spatial import cKDTree

    k = int(min(max(k, 3), len(points)))
    _, idx = cKDTree(points).query(points, k=k)
    nb = points[idx] - points[idx].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb)
    _, vecs = np.linalg.eigh(cov)
    return vecs[:, :, 0]  # the eigenvector of the smallest eigenvalue


def _se3(omega: np.ndarray, t: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(omega).as_matrix()
    out[:3, 3] = t
    return out


def icp(source: np.ndarray, target: np.ndarray, init: np.ndarray | None = None,
        params: IcpParams = IcpParams(), *,  # noqa: B008 - frozen dataclass
        target_normals: np.ndarray | None = None, source_normals: np.ndarray | None = None) -> IcpResult:
    """Point-to-plane ICP: the rigid ``transform`` that brings ``source (n, 3)`` onto ``target (m, 3)`` [m].

    Each iteration pairs every (transformed) source point with its nearest target point within
    ``params.max_distance`` and solves the linearised point-to-plane least squares
    ``min sum ((R p + t - q) . n_q)^2`` for a small rotation vector and translation (Gauss-Newton), composed
    onto the estimate. Target normals come from a PCA of ``params.normal_neighbours`` neighbours unless
    given. With ``source_normals`` (same orientation convention), pairs whose normals differ by more than
    ``params.max_normal_angle_deg`` are rejected (the two sides of a thin part, a surface behind a silhouette).
    Directions the data does not constrain (a rotation about a symmetry axis) get no update.
    """
    from scipy.spatial import cKDTree

    src = np.asarray(source, dtype=np.float64)
    dst = np.asarray(target, dtype=np.float64)
    for name, arr in (("source", src), ("target", dst)):
        if arr.ndim != 2 or arr.shape[1] != 3 or len(arr) < 6:
            raise InvalidInputError(f"icp: {name} must be (n, 3) with n >= 6, got shape {arr.shape}")
    transform = np.eye(4) if init is None else _check_pose(init, "init").copy()
    src_n = None if source_normals is None else np.asarray(source_normals, dtype=np.float64)
    if src_n is not None and src_n.shape != src.shape:
        raise InvalidInputError(f"icp: source_normals must be {src.shape}, got {src_n.shape}")
    if len(src) > params.max_points:
        pick = np.random.default_rng(params.seed).choice(len(src), params.max_points, replace=False)
        src = src[pick]
        src_n = None if src_n is None else src_n[pick]
    min_cos = np.cos(np.radians(params.max_normal_angle_deg))
    normals = _normals(dst, params.normal_neighbours) if target_normals is None else np.asarray(target_normals)
    tree = cKDTree(dst)
    rmse, fitness, converged, iterations = np.inf, 0.0, False, 0
    for iterations in range(1, int(params.max_iterations) + 1):  # noqa: B007 - the count is returned
        p = src @ transform[:3, :3].T + transform[:3, 3]
        dist, idx = tree.query(p, distance_upper_bound=params.max_distance)
        ok = np.isfinite(dist)
        if src_n is not None:
            ok[ok] &= np.einsum("ij,ij->i", src_n[ok] @ transform[:3, :3].T, normals[idx[ok]]) >= min_cos
        fitness = float(np.count_nonzero(ok)) / len(src)
        if np.count_nonzero(ok) < 6:
            raise SolverError(f"icp: only {int(np.count_nonzero(ok))} correspondences within "
                              f"{params.max_distance} m; the initial pose is too far off")
        pp, q, n = p[ok], dst[idx[ok]], normals[idx[ok]]
        r = np.einsum("ij,ij->i", pp - q, n)
        rmse = float(np.sqrt(np.mean(r**2)))
        # rotate about the centroid, the rotation scaled by the cloud's radius, so that the six unknowns
        # have comparable units [m] and the conditioning cut-off means the same for all of them
        centre = pp.mean(axis=0)
        arm = pp - centre
        radius = float(np.sqrt(np.mean(np.einsum("ij,ij->i", arm, arm)))) or 1.0
        a = np.concatenate([np.cross(arm, n) / radius, n], axis=1)  # d r / d (omega * radius, t)
        ata, atb = a.T @ a, a.T @ r
        # solve in the well-constrained subspace only: a direction the data hardly constrains (a rotation
        # about a symmetry axis, a slide along a plane) gets no update instead of a noisy one
        w, v = np.linalg.eigh(ata)
        keep = w > w.max() * ICP_CONDITION
        step = -(v[:, keep] @ ((v[:, keep].T @ atb) / w[keep]))
        omega, t = step[:3] / radius, step[3:]
        update = _se3(omega, np.zeros(3))
        update[:3, 3] = centre - update[:3, :3] @ centre + t
        transform = update @ transform
        if np.linalg.norm(omega) < params.tolerance and np.linalg.norm(t) < params.tolerance:
            converged = True
            break
    return IcpResult(transform, rmse, fitness, iterations, converged)


# ---------------------------------------------------------------------- TSDF
@numba.njit(parallel=True, cache=True)
def _integrate_kernel(tsdf, weight, behind, cam_from_grid, voxel, depth, fx, fy, cx, cy, trunc,
                      max_weight):  # pragma: no cover - numba
    nx, ny, nz = tsdf.shape
    height, width = depth.shape
    r = cam_from_grid
    for i in prange(nx):
        x = i * voxel
        for j in range(ny):
            y = j * voxel
            bx = r[0, 0] * x + r[0, 1] * y + r[0, 3]
            by = r[1, 0] * x + r[1, 1] * y + r[1, 3]
            bz = r[2, 0] * x + r[2, 1] * y + r[2, 3]
            for k in range(nz):
                z = k * voxel
                cx_ = bx + r[0, 2] * z
                cy_ = by + r[1, 2] * z
                cz_ = bz + r[2, 2] * z
                if cz_ <= 0.0:
                    continue
                a = cx_ / cz_
                b = cy_ / cz_
                u = int(np.floor(fx * a + cx + 0.5))
                v = int(np.floor(fy * b + cy + 0.5))
                if u < 0 or u >= width or v < 0 or v >= height:
                    continue
                d = depth[v, u]
                if d <= 0.0:
                    continue
                sdf = (d - cz_) * np.sqrt(1.0 + a * a + b * b)
                if sdf < -trunc:
                    behind[i, j, k] = True
                    continue
                val = sdf / trunc
                if val > 1.0:
                    val = 1.0
                w = weight[i, j, k]
                tsdf[i, j, k] = (tsdf[i, j, k] * w + val) / (w + 1.0)
                weight[i, j, k] = min(w + 1.0, max_weight)


class TsdfVolume:
    """A truncated signed distance volume (KinectFusion), values in [-1, 1] (distance / truncation),
    positive outside.

    Voxel ``(i, j, k)`` has its centre at ``world_from_grid @ (i h, j h, k h, 1)`` with ``h = voxel_size``
    [m]. ``tsdf`` and ``weight`` are ``shape`` float32 arrays; ``behind`` marks voxels a view saw more than
    ``truncation`` behind its surface (occluded: inside unless another view sees them).
    """

    def __init__(self, world_from_grid: np.ndarray, shape: Sequence[int], voxel_size: float, truncation: float,
                 max_weight: float = 64.0) -> None:
        self.world_from_grid = _check_pose(world_from_grid, "world_from_grid")
        self.shape = tuple(int(s) for s in shape)
        if len(self.shape) != 3 or min(self.shape) < 2:
            raise InvalidInputError(f"TsdfVolume shape must be 3 sizes >= 2, got {shape!r}")
        count = int(np.prod(self.shape))
        if count > MAX_VOXELS:
            raise ConfigError(f"TSDF volume of {self.shape} = {count} voxels exceeds {MAX_VOXELS}; use a larger "
                              "voxel_size or a tighter crop")
        self.voxel_size, self.truncation, self.max_weight = float(voxel_size), float(truncation), float(max_weight)
        self.tsdf = np.ones(self.shape, dtype=np.float32)
        self.weight = np.zeros(self.shape, dtype=np.float32)
        self.behind = np.zeros(self.shape, dtype=np.bool_)

    def integrate(self, depth: np.ndarray, intrinsics: Intrinsics, world_from_camera: np.ndarray) -> None:
        """Fuse one depth image ``(H, W)`` [m] (0 = missing) seen from ``world_from_camera``."""
        z = check_depth(depth, intrinsics)
        cam_from_grid = np.linalg.inv(_check_pose(world_from_camera)) @ self.world_from_grid
        _integrate_kernel(self.tsdf, self.weight, self.behind, np.ascontiguousarray(cam_from_grid),
                          self.voxel_size, z, float(intrinsics.fx), float(intrinsics.fy), float(intrinsics.cx),
                          float(intrinsics.cy), self.truncation, self.max_weight)

    def centres(self) -> np.ndarray:
        """Voxel centres ``shape + (3,)`` in the world frame [m]."""
        axes = [np.arange(n) * self.voxel_size for n in self.shape]
        g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        return g @ self.world_from_grid[:3, :3].T + self.world_from_grid[:3, 3]

    def values(self, plane: Plane | None = None) -> np.ndarray:
        """The signed field (positive outside) for the surface: the TSDF where observed, -1 where only seen
        from behind, +1 where never seen; intersected with the half-space above ``plane`` when given."""
        v = np.where(self.weight > 0, self.tsdf, np.where(self.behind, np.float32(-1.0), np.float32(1.0)))
        if plane is not None:
            below = -plane.distance(self.centres().reshape(-1, 3)).reshape(self.shape) / self.truncation
            v = np.maximum(v, np.clip(below, -1.0, 1.0).astype(np.float32))
        return v.astype(np.float32)

    def extract_mesh(self, plane: Plane | None = None) -> trimesh.Trimesh:
        """Marching cubes of the largest inside component of :meth:`values` (cavities filled), in the world
        frame; closed (the volume is padded with outside voxels). Raises :class:`ReconstructionError` when
        nothing is inside."""
        from scipy import ndimage
        from skimage.measure import marching_cubes

        v = self.values(plane)
        inside = v < 0
        labels, count = ndimage.label(inside)
        if count == 0:
            raise ReconstructionError("the fused volume has no inside voxels: no surface was seen")
        if count > 1:
            sizes = np.bincount(labels.ravel())[1:]
            keep = int(np.argmax(sizes)) + 1
            log.debug("TSDF: %d inside components, keeping the largest (%d of %d voxels)", count,
                      sizes[keep - 1], int(sizes.sum()))
            v = np.where(inside & (labels != keep), np.float32(1.0), v)
            inside = labels == keep
        holes = ndimage.binary_fill_holes(inside) & ~inside
        if holes.any():
            v = np.where(holes, np.float32(-1.0), v)
        padded = np.pad(v, 1, constant_values=1.0)
        verts, faces, _, _ = marching_cubes(padded, level=0.0, spacing=(self.voxel_size,) * 3,
                                            allow_degenerate=False)
        verts = verts - self.voxel_size  # undo the padding
        verts = verts @ self.world_from_grid[:3, :3].T + self.world_from_grid[:3, 3]
        mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=False)
        if mesh.volume < 0:
            mesh.invert()
        return mesh


# ---------------------------------------------------------------------- pipeline helpers
def _largest_cluster(points: np.ndarray, cell: float) -> np.ndarray:
    """Mask of the points in the largest 26-connected cluster of occupied ``cell``-sized voxels."""
    from scipy import ndimage

    idx = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    shape = idx.max(axis=0) + 1
    occ = np.zeros(shape, dtype=bool)
    occ[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    labels, count = ndimage.label(occ, structure=np.ones((3, 3, 3), bool))
    lab = labels[idx[:, 0], idx[:, 1], idx[:, 2]]
    if count <= 1:
        return np.ones(len(points), bool)
    sizes = np.bincount(lab, minlength=count + 1)
    sizes[0] = 0
    return lab == int(np.argmax(sizes))


def _table_frame(plane: Plane | None, centre: np.ndarray) -> np.ndarray:
    """world_from_table: z along the plane normal, origin at ``centre`` projected onto the plane."""
    frame = np.eye(4)
    if plane is None:
        frame[:3, 3] = centre
        return frame
    n = np.asarray(plane.normal)
    x = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(x) < 0.1:
        x = np.array([0.0, 1.0, 0.0]) - n[1] * n
    x /= np.linalg.norm(x)
    frame[:3, 0], frame[:3, 1], frame[:3, 2] = x, np.cross(n, x), n
    frame[:3, 3] = centre - plane.distance(centre[None])[0] * n
    return frame


def _voxel_subsample_index(points: np.ndarray, cell: float) -> np.ndarray:
    """Indices of the first point in every occupied ``cell``-sized voxel."""
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    key = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    dims = key.max(axis=0) + 1
    flat = (key[:, 0] * dims[1] + key[:, 1]) * dims[2] + key[:, 2]
    _, first = np.unique(flat, return_index=True)
    return np.sort(first)


def _points_and_normals(view: DepthView, world_from_camera: np.ndarray, stride: int,
                        region: BoxCrop) -> tuple[np.ndarray, np.ndarray]:
    """World points ``(n, 3)`` of every ``stride``-th pixel in the image of ``region`` and their unit normals,
    from the cross product of the organised cloud's differences over :data:`NORMAL_STEP` pixels, oriented
    towards the camera; pixels whose neighbours are missing or across a depth jump are dropped."""
    k = NORMAL_STEP
    intr = view.intrinsics
    corners = np.array([[x, y, z] for x in (region.lower[0], region.upper[0]) for y in (region.lower[1],
                        region.upper[1]) for z in (region.lower[2], region.upper[2])])
    cam_corners = (corners - world_from_camera[:3, 3]) @ world_from_camera[:3, :3]
    if np.any(cam_corners[:, 2] <= 0):  # the region reaches behind the camera: use the whole image
        u0, u1, v0, v1 = 0, intr.width, 0, intr.height
    else:
        uv = cam_corners[:, :2] / cam_corners[:, 2:] * [intr.fx, intr.fy] + [intr.cx, intr.cy]
        u0, v0 = np.maximum(np.floor(uv.min(axis=0)).astype(int) - k, 0)
        u1, v1 = np.minimum(np.ceil(uv.max(axis=0)).astype(int) + k + 1, [intr.width, intr.height])
    if u1 - u0 <= 2 * k or v1 - v0 <= 2 * k:
        return np.zeros((0, 3)), np.zeros((0, 3))
    sub = Intrinsics(fx=intr.fx, fy=intr.fy, cx=intr.cx - u0, cy=intr.cy - v0, width=int(u1 - u0),
                     height=int(v1 - v0))
    cam = depth_to_points(view.depth[v0:v1, u0:u1], sub, organized=True)
    du = np.full(cam.shape, np.nan)
    dv = np.full(cam.shape, np.nan)
    du[:, k:-k] = cam[:, 2 * k:] - cam[:, :-2 * k]
    dv[k:-k] = cam[2 * k:] - cam[:-2 * k]
    n = np.cross(du, dv)
    # a neighbour across a depth discontinuity makes a meaningless normal
    jump = np.maximum(np.abs(du[..., 2]), np.abs(dv[..., 2])) > NORMAL_MAX_JUMP * 2 * k * np.abs(cam[..., 2]) / \
        intr.fx
    n[jump] = np.nan
    n, cam = n[::stride, ::stride].reshape(-1, 3), cam[::stride, ::stride].reshape(-1, 3)
    norm = np.linalg.norm(n, axis=1)
    ok = np.isfinite(norm) & (norm > 0) & np.all(np.isfinite(cam), axis=1)
    n, cam = n[ok] / norm[ok, None], cam[ok]
    n *= -np.sign(np.einsum("ij,ij->i", n, cam))[:, None]  # towards the camera at the origin
    rot, t = world_from_camera[:3, :3], world_from_camera[:3, 3]
    return cam @ rot.T + t, n @ rot.T


def _table_region(points: np.ndarray, plane: Plane, params: FusionParams) -> tuple[np.ndarray, np.ndarray] | None:
    """The table's outline: ``to_table (2, 4)`` (world point to in-plane x, y [m]) and the counter-clockwise
    convex hull ``(k, 2)`` of the largest connected cluster of the plane's inliers (so that strips of walls
    at table height do not count); None when there are too few inliers."""
    from scipy.spatial import ConvexHull, QhullError

    inliers = points[np.abs(plane.distance(points)) <= params.plane_tolerance]
    if len(inliers) < 3:
        return None
    frame = _table_frame(plane, inliers.mean(axis=0))
    flat = ((inliers - frame[:3, 3]) @ frame[:3, :2])
    flat = flat[_largest_cluster(np.concatenate([flat, np.zeros((len(flat), 1))], axis=1), params.cluster_voxel)]
    try:
        hull = ConvexHull(flat)
    except QhullError:
        return None
    to_table = np.concatenate([frame[:3, :2].T, -(frame[:3, :2].T @ frame[:3, 3])[:, None]], axis=1)
    return to_table, flat[hull.vertices]


def _in_polygon(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Points ``(n, 2)`` inside the convex counter-clockwise ``polygon (k, 2)``."""
    inside = np.ones(len(xy), bool)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        edge = b - a
        inside &= edge[0] * (xy[:, 1] - a[1]) - edge[1] * (xy[:, 0] - a[0]) >= 0
    return inside


def _object_points(points: np.ndarray, plane: Plane | None, params: FusionParams) -> np.ndarray:
    """The object's points: above the table by ``object_clearance``, over the table (inside the prism on the
    table's convex hull), in the largest connected cluster (``points`` are already cropped)."""
    keep = np.ones(len(points), bool)
    if plane is not None:
        keep &= plane.distance(points) > params.object_clearance
        region = _table_region(points, plane, params)
        if region is not None:
            to_table, polygon = region
            xy = points @ to_table[:, :3].T + to_table[:, 3]
            keep &= _in_polygon(xy, polygon)
    obj = points[keep]
    if len(obj) == 0:
        raise ReconstructionError(
            f"no points {params.object_clearance} m above the table"
            + " inside the workspace; is the object in view?"
        )
    return obj[_largest_cluster(obj, params.cluster_voxel)]


def _edge_face_counts(faces: np.ndarray) -> np.ndarray:
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return counts


def _drop_duplicate_pairs(faces: np.ndarray) -> np.ndarray:
    """Remove every triangle whose vertex set occurs more than once (the two sides of a zero-volume
    "pillow" that quadric decimation leaves behind); the surface around them stays closed."""
    key = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return faces[counts[inverse.ravel()] == 1]


def _clean_closed(mesh: trimesh.Trimesh) -> trimesh.Trimesh | None:
    """``mesh`` without duplicate pairs and unused vertices if it is then a closed two-manifold, else None."""
    faces = _drop_duplicate_pairs(np.asarray(mesh.faces, dtype=np.int64))
    if len(faces) < 4 or np.any(_edge_face_counts(faces) != 2):
        return None
    used, inverse = np.unique(faces, return_inverse=True)
    out = trimesh.Trimesh(vertices=np.asarray(mesh.vertices)[used], faces=inverse.reshape(-1, 3), process=False)
    return out if out.is_winding_consistent else None


def _simplify(mesh: trimesh.Trimesh, target: int, method: str) -> tuple[trimesh.Trimesh, str]:
    """Reduce a closed mesh to about ``target`` triangles; returns the mesh and how it was made.

    ``"qem"``: :func:`capture._decimate.decimate`, quadric edge collapse that checks the link condition and
    face flips, so the result is a closed two-manifold. ``"fast-simplification"``: trimesh's
    ``simplify_quadric_decimation`` (fast, but without the link condition it now and then leaves
    non-manifold edges); each (aggression, face-count factor) of :data:`SIMPLIFY_ATTEMPTS` is cleaned of
    duplicate-triangle pairs and accepted only when closed and two-manifold, else ``"qem"`` is used.
    """
    from ._decimate import decimate

    if target <= 0 or len(mesh.faces) <= target:
        return mesh, "none"
    if method == "fast-simplification":
        for aggression, factor in SIMPLIFY_ATTEMPTS:
            count = int(round(target * factor))
            if count >= len(mesh.faces):
                continue
            try:
                simple = mesh.simplify_quadric_decimation(face_count=count, aggression=aggression)
            except ImportError as exc:  # pragma: no cover - fast-simplification is a dependency
                from electrograsp.errors import DependencyError

                raise DependencyError("simplifier 'fast-simplification' needs it installed: "
                                      "pip install fast-simplification") from exc
            clean = _clean_closed(simple)
            if clean is not None:
                return clean, f"fast-simplification (aggression {aggression}, {count} faces asked)"
            log.debug("fast-simplification to %d faces (aggression %d) is not a closed manifold", count, aggression)
        log.info("fast-simplification gave no closed two-manifold; using the QEM decimation")
    vertices, faces = decimate(np.asarray(mesh.vertices), np.asarray(mesh.faces), int(target))
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False), "qem"


def _focus_crop(poses: np.ndarray) -> SphereCrop | None:
    """The workspace of views that converge on an object: a sphere around the point closest (least squares)
    to every optical axis, of radius :data:`AUTO_CROP_FRACTION` times the median camera distance to it;
    None when the axes do not converge (parallel, or the point is behind a camera)."""
    eyes, axes = poses[:, :3, 3], poses[:, :3, 2]
    proj = np.eye(3)[None] - axes[:, :, None] * axes[:, None, :]  # removes the component along each axis
    a, b = proj.sum(axis=0), np.einsum("nij,nj->i", proj, eyes)
    w = np.linalg.eigvalsh(a)
    if len(poses) < 2 or w[0] < AUTO_CROP_MIN_SPREAD * w[-1]:
        return None
    focus = np.linalg.solve(a, b)
    ahead = np.einsum("ij,ij->i", focus - eyes, axes)
    if np.any(ahead <= 0):
        return None
    return SphereCrop(tuple(float(x) for x in focus), float(AUTO_CROP_FRACTION * np.median(ahead)))


def _volume_around(obj: np.ndarray, plane: Plane | None, params: FusionParams) -> TsdfVolume:
    """An empty TSDF volume: a table-aligned box around the object points with ``margin`` on every side,
    reaching ``margin`` below the table."""
    frame = _table_frame(plane, obj.mean(axis=0))
    local = (obj - frame[:3, 3]) @ frame[:3, :3]
    lo, hi = local.min(axis=0) - params.margin, local.max(axis=0) + params.margin
    if plane is not None:
        lo[2] = -params.margin
    shape = np.ceil((hi - lo) / params.voxel_size).astype(int) + 1
    world_from_grid = frame.copy()
    world_from_grid[:3, 3] = frame[:3, 3] + frame[:3, :3] @ lo
    return TsdfVolume(world_from_grid, shape, params.voxel_size, params.truncation, params.max_weight)


# ---------------------------------------------------------------------- reconstruct
def reconstruct(views: Sequence[DepthView],
                params: FusionParams = FusionParams()) -> ReconstructionResult:  # noqa: B008 - frozen
    """Fuse registered depth ``views`` of an object standing on a table into a closed, outward,
    charge-ready triangle mesh [m] in the world frame. See the module docstring for the stages.

    Raises :class:`ReconstructionError` when no table (with ``table="ransac"``) or no object is found, and
    :class:`~electrograsp.errors.MeshError` when the surface cannot be made charge-ready.
    """
    from electrograsp.objects import validate_mesh

    views = list(views)
    if not views:
        raise InvalidInputError("reconstruct needs at least one DepthView")
    for i, view in enumerate(views):
        if not isinstance(view, DepthView):
            raise InvalidInputError(f"views[{i}] must be a DepthView, got {type(view).__name__}")
    stages: dict[str, float] = {}
    info: dict[str, Any] = {"n_views": len(views), "params": params}
    t0 = time.perf_counter()

    def stage(name: str) -> None:
        nonlocal t0
        now = time.perf_counter()
        stages[name] = stages.get(name, 0.0) + now - t0
        t0 = now

    poses = np.array([v.world_from_camera for v in views])
    clouds = [depth_to_points(v.depth, v.intrinsics, stride=params.sample_stride) for v in views]  # camera frame

    def world(i: int) -> np.ndarray:
        return clouds[i] @ poses[i, :3, :3].T + poses[i, :3, 3]

    eyes = poses[:, :3, 3]
    workspace = params.crop if params.crop is not None else (_focus_crop(poses) if params.auto_crop else None)
    info["workspace"] = workspace
    stage("points")

    def table_and_object() -> tuple[Plane | None, np.ndarray]:
        all_pts = np.concatenate([world(i) for i in range(len(views))])
        if workspace is not None:
            all_pts = all_pts[workspace.contains(all_pts)]
        if len(all_pts) < 3:
            raise ReconstructionError("the views hold fewer than 3 valid depth pixels"
                                      + (" inside the workspace" if workspace is not None else ""))
        if isinstance(params.table, Plane):
            plane: Plane | None = params.table
        elif params.table == "ransac":
            fit, inliers = fit_plane(all_pts, tolerance=params.plane_tolerance, iterations=params.ransac_iterations,
                                     seed=params.seed)
            # orient the normal towards the cameras
            plane = fit if np.mean(fit.distance(eyes)) > 0 else fit.flipped()
            info["plane_inlier_fraction"] = float(np.count_nonzero(inliers)) / len(all_pts)
        else:
            plane = None
        return plane, _object_points(all_pts, plane, params)

    plane, obj = table_and_object()
    stage("table and crop")

    if params.registration == "icp":
        info["icp"] = []
        for round_ in range(params.icp_rounds):
            lo, hi = obj.min(axis=0) - params.icp_surround, obj.max(axis=0) + params.icp_surround
            region = BoxCrop(tuple(lo), tuple(hi))
            dense, dense_normals, thin, thin_normals = [], [], [], []
            for i, view in enumerate(views):
                pts, nrm = _points_and_normals(view, poses[i], params.icp_stride, region)
                keep = region.contains(pts)
                if plane is not None:
                    keep &= plane.distance(pts) > -params.plane_tolerance
                pts, nrm = pts[keep], nrm[keep]
                dense.append(pts)
                dense_normals.append(nrm)
                # the registration target of a view: every other view, thinned to one point per voxel
                first = _voxel_subsample_index(pts, params.voxel_size)
                thin.append(pts[first])
                thin_normals.append(nrm[first])
            labels = np.concatenate([np.full(len(p), i) for i, p in enumerate(thin)])
            union, normals = np.concatenate(thin), np.concatenate(thin_normals)
            corrections = []
            for i, pts in enumerate(dense):
                others = labels != i
                if len(pts) < ICP_MIN_POINTS or np.count_nonzero(others) < ICP_MIN_POINTS:
                    info["icp"].append({"round": round_, "view": i, "skipped": f"{len(pts)} points in the region"})
                    corrections.append(np.eye(4))
                    continue
                res = icp(pts, union[others], params=params.icp, target_normals=normals[others],
                          source_normals=dense_normals[i])
                corrections.append(res.transform)
                centre = pts.mean(axis=0)
                moved = res.transform[:3, :3] @ centre + res.transform[:3, 3] - centre
                angle = float(np.degrees(np.arccos(np.clip((np.trace(res.transform[:3, :3]) - 1) / 2, -1, 1))))
                info["icp"].append({"round": round_, "view": i, "rmse_m": res.rmse, "fitness": res.fitness,
                                    "iterations": res.iterations, "converged": res.converged,
                                    "correction_m": float(np.linalg.norm(moved)), "correction_deg": angle})
            for i, correction in enumerate(corrections):  # all at once (Jacobi): no view is favoured
                poses[i] = correction @ poses[i]
            stage("registration")
            plane, obj = table_and_object()  # again, with the refined poses
            stage("table and crop")

    volume = _volume_around(obj, plane, params)
    info["grid_shape"] = volume.shape
    info["n_object_points"] = len(obj)
    stage("volume")
    for view, pose in zip(views, poses, strict=True):
        volume.integrate(view.depth, view.intrinsics, pose)
    stage("integrate")
    raw = volume.extract_mesh(plane)
    info["marching_cubes_faces"] = len(raw.faces)
    stage("marching cubes")
    simple, info["simplification"] = _simplify(raw, params.target_faces, params.simplifier)
    stage("simplify")
    try:
        mesh, report = validate_mesh(simple)
    except MeshError as exc:
        log.warning("simplified mesh failed validation (%s); using the marching-cubes mesh", exc)
        mesh, report = validate_mesh(raw)
    mesh.metadata["name"] = "reconstruction"
    mesh.metadata["report"] = report
    stage("validate")
    info.update(stages=stages, seconds=float(sum(stages.values())), n_faces=len(mesh.faces), volume=report.volume,
                plane=None if plane is None else {"normal": list(plane.normal), "offset": plane.offset})
    log.info("reconstructed %d views into %d triangles, volume %.4g m^3 in %.2f s", len(views), len(mesh.faces),
             report.volume, info["seconds"])
    return ReconstructionResult(mesh=mesh, info=info, poses=poses, plane=plane)
