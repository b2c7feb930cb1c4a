"""Object reconstruction: 30 noisy Kinect frames (640 x 480) of the spray bottle fused into a charge-ready mesh.

Frames rendered with PyBullet's camera (untimed) in a room, the bottle on a table, three rings of ten views
at 5, 30 and 55 degrees of elevation 0.7 m from the bottle, with the Kinect v1 noise model; timed:
``capture.fusion.reconstruct`` with known poses (table fit, crop, TSDF at 2 mm, marching cubes, QEM
simplification to 3000 triangles, validation). Accuracy against the ground-truth mesh: volume error and
symmetric Hausdorff distance. Not timed against a target: the same with the poses perturbed by 1.5 mm and
1.5 degrees and registered by ICP.

Target (issue): fuse 30 depth frames into a mesh in at most 10 s.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
from _common import Context, repeat, target

NAME = "capture_fusion"
log = logging.getLogger("bench.capture_fusion")

TARGET_S = 10.0
OBJECT = "spray_bottle"
ELEVATIONS_DEG = (5.0, 30.0, 55.0)
VIEWS_PER_RING = 10
DISTANCE_M = 0.7
#: Points sampled on each surface for the Hausdorff distance.
SAMPLES = 40_000
#: Pose perturbation of the ICP case: rms translation [m] and rotation [deg].
PERTURB_M, PERTURB_DEG = 0.0015, 1.5


def _frames(ctx: Context, mesh, rings: int):
    from capture.depth_render import DepthRenderer, orbit_poses, room_mesh, table_mesh
    from capture.fusion import DepthView
    from capture.kinect import Intrinsics, KinectNoise

    centre = [0.0, 0.0, float(mesh.bounds[1, 2]) / 2.0]
    poses = np.concatenate([orbit_poses(centre, DISTANCE_M, [e], VIEWS_PER_RING, azimuth_offset_deg=12.0 * k)
                            for k, e in enumerate(ELEVATIONS_DEG[:rings])])
    k = Intrinsics()
    with DepthRenderer([mesh, table_mesh(), room_mesh()], k) as renderer:
        clean = [renderer.render(p) for p in poses]
    rng = ctx.rng(1)
    noise = KinectNoise()
    return [DepthView(noise.apply(d, rng), p, k) for d, p in zip(clean, poses, strict=True)]


def _accuracy(mesh, truth) -> dict[str, float]:
    from scipy.spatial import cKDTree

    a, b = mesh.sample(SAMPLES), truth.sample(SAMPLES)
    da, db = cKDTree(b).query(a)[0], cKDTree(a).query(b)[0]
    return {"volume_error_pct": float(100.0 * (mesh.volume / truth.volume - 1.0)),
            "hausdorff_mm": float(1e3 * max(da.max(), db.max())),
            "mean_distance_mm": float(1e3 * 0.5 * (da.mean() + db.mean())), "faces": len(mesh.faces)}


def run(ctx: Context) -> dict[str, Any]:
    from scipy.spatial.transform import Rotation

    from capture.fusion import DepthView, FusionParams, SphereCrop, reconstruct
    from electrograsp.objects import named

    truth = named(OBJECT)
    rings = 1 if ctx.quick else len(ELEVATIONS_DEG)
    t0 = time.perf_counter()
    views = _frames(ctx, truth, rings)
    render_s = time.perf_counter() - t0
    params = FusionParams(crop=SphereCrop((0.0, 0.0, 0.12), 0.3))
    last = {}

    def fuse():
        last["result"] = reconstruct(views, params)

    timing = repeat(fuse, repeats=2 if ctx.quick else 5, budget=60.0)
    result = last["result"]
    known = {**_accuracy(result.mesh, truth), "stages_s": result.info["stages"],
             "grid_shape": result.info["grid_shape"], "marching_cubes_faces": result.info["marching_cubes_faces"],
             "simplification": result.info["simplification"], "timing": timing}

    icp_case = None
    if not ctx.quick:
        rng = ctx.rng(2)
        off = []
        for i, v in enumerate(views):
            err = np.eye(4)
            if i:
                rotvec = rng.normal(size=3) * np.radians(PERTURB_DEG) / np.sqrt(3)
                err[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
                err[:3, 3] = rng.normal(size=3) * PERTURB_M / np.sqrt(3)
            off.append(DepthView(v.depth, err @ v.world_from_camera, v.intrinsics))
        t0 = time.perf_counter()
        unregistered = reconstruct(off, params)
        t1 = time.perf_counter()
        registered = reconstruct(off, FusionParams(crop=params.crop, registration="icp"))
        t2 = time.perf_counter()
        icp_case = {"perturbation": {"translation_rms_m": PERTURB_M, "rotation_rms_deg": PERTURB_DEG},
                    "known_poses": {**_accuracy(unregistered.mesh, truth), "seconds": t1 - t0},
                    "icp": {**_accuracy(registered.mesh, truth), "seconds": t2 - t1,
                            "registration_s": registered.info["stages"].get("registration")}}

    n = len(views)
    seconds = timing["median_s"]
    stages = ", ".join(f"{k} {v:.2f}" for k, v in result.info["stages"].items())
    highlights = [("fusion", f"{n} frames in {seconds:.2f} s (first {timing['first_s']:.2f} s); {stages} s"),
                  ("accuracy", f"volume {known['volume_error_pct']:+.2f} %, Hausdorff {known['hausdorff_mm']:.2f} mm, "
                               f"mean {known['mean_distance_mm']:.2f} mm, {known['faces']} triangles")]
    if icp_case:
        highlights.append(("icp", f"perturbed {PERTURB_M * 1e3:.1f} mm / {PERTURB_DEG:.1f} deg: Hausdorff "
                                  f"{icp_case['known_poses']['hausdorff_mm']:.2f} mm unregistered, "
                                  f"{icp_case['icp']['hausdorff_mm']:.2f} mm with ICP "
                                  f"({icp_case['icp']['seconds']:.1f} s)"))
    return {"parameters": {"object": OBJECT, "frames": n, "resolution": [640, 480], "elevations_deg":
                           list(ELEVATIONS_DEG[:rings]), "distance_m": DISTANCE_M, "voxel_size_m": params.voxel_size,
                           "truncation_m": params.truncation, "target_faces": params.target_faces},
            "results": {"render_s": render_s, "known_poses": known, "icp": icp_case},
            "highlights": highlights,
            "notes": ["rendering untimed; one untimed warm-up reconstruct (numba cache load) precedes the timings",
                      "quick: one ring of 10 frames, so the 30-frame target does not apply"],
            "targets": [target(f"fuse {n} depth frames into a mesh" if ctx.quick else
                               "fuse 30 depth frames into a mesh", seconds, TARGET_S, "s", applies=not ctx.quick)]}
