"""Object reconstruction from depth views: plane fit, ICP, the TSDF against its closed form, the decimation,
and whole reconstructions of the spray bottle, soda can and sphere from rendered noisy Kinect frames
compared with the ground-truth meshes (volume, Hausdorff distance)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from capture._decimate import decimate
from capture.depth_render import DepthRenderer, orbit_poses, room_mesh, table_mesh
from capture.fusion import (
    BoxCrop,
    DepthView,
    FusionParams,
    IcpParams,
    Plane,
    ReconstructionError,
    SphereCrop,
    TsdfVolume,
    crop_points,
    fit_plane,
    icp,
    reconstruct,
)
from capture.kinect import Intrinsics, KinectNoise, depth_to_points
from electrograsp.errors import ConfigError, InvalidInputError
from electrograsp.objects import load_mesh, soda_can, sphere, spray_bottle, validate_mesh

#: Volume of a reconstruction within this fraction of the ground truth (the issue's 5 %).
VOLUME_RTOL = 0.05
#: Symmetric Hausdorff distance [m] bound; measured 2.3-3.1 mm with 10 noisy views (2 mm voxels).
HAUSDORFF_TOL = 0.005
#: Points sampled on each surface for the Hausdorff distance (spacing ~1 mm on these objects).
HAUSDORFF_SAMPLES = 40_000
#: The soda can's bottom dome (10 mm deep, concave) cannot be seen from above the table: the reconstruction
#: closes it flat on the table. Its Hausdorff distance is taken above this height [m].
CAN_DOME_CLEARANCE = 0.012
#: The workspace: the table top around the object.
WORKSPACE = SphereCrop((0.0, 0.0, 0.1), 0.3)


def _on_table(name: str) -> trimesh.Trimesh:
    if name == "sphere":
        mesh = sphere()
        mesh.apply_translation([0.0, 0.0, 0.04])  # resting on z = 0
        return mesh
    return {"soda_can": soda_can, "spray_bottle": spray_bottle}[name]()


def _views(mesh: trimesh.Trimesh, n: int, seed: int, *, room: bool = True) -> tuple[list[DepthView], np.ndarray]:
    """``n`` noisy Kinect views in two rings (5 and 40 degrees of elevation) around ``mesh`` on the table."""
    height = float(mesh.bounds[1, 2])
    distance = 0.7 if height > 0.2 else 0.55
    target = [0.0, 0.0, height / 2.0]
    poses = np.concatenate([orbit_poses(target, distance, [5.0], n // 2),
                            orbit_poses(target, distance, [40.0], n - n // 2, azimuth_offset_deg=18.0)])
    k = Intrinsics()
    scene = [mesh, table_mesh()] + ([room_mesh()] if room else [])
    with DepthRenderer(scene, k) as renderer:
        clean = [renderer.render(p) for p in poses]
    rng = np.random.default_rng(seed)
    noise = KinectNoise()
    return [DepthView(noise.apply(d, rng), p, k) for d, p in zip(clean, poses, strict=True)], poses


def _hausdorff(a: trimesh.Trimesh, b: trimesh.Trimesh, above: float = -np.inf) -> float:
    """Symmetric Hausdorff distance [m] between the surfaces (dense samples, nearest-sample distances), over
    the parts above height ``above``."""
    pa = a.sample(HAUSDORFF_SAMPLES)
    pb = b.sample(HAUSDORFF_SAMPLES)
    da = cKDTree(pb).query(pa[pa[:, 2] > above])[0]
    db = cKDTree(pa).query(pb[pb[:, 2] > above])[0]
    return float(max(da.max(), db.max()))


@pytest.fixture(scope="module")
def scenes():
    """Ground truth and 10 views of each object (rendered once)."""
    return {name: (_on_table(name), *_views(_on_table(name), 10, seed)) for seed, name in
            enumerate(("sphere", "soda_can", "spray_bottle"))}


# ---------------------------------------------------------------------- plane, crop, ICP
def test_fit_plane_recovers_a_tilted_table_among_outliers():
    rng = np.random.default_rng(1)
    normal = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    u = np.cross(normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    st = rng.uniform(-0.3, 0.3, (5000, 2))
    table = 0.05 * normal + st[:, :1] * u + st[:, 1:] * v + rng.normal(0, 0.0015, (5000, 1)) * normal
    clutter = rng.uniform(-0.3, 0.3, (2500, 3)) + [0.0, 0.0, 0.2]
    plane, inliers = fit_plane(np.concatenate([table, clutter]), seed=3, up=(0.0, 0.0, 1.0))
    assert np.degrees(np.arccos(np.dot(plane.normal, normal))) < 0.2
    assert plane.offset == pytest.approx(0.05, abs=3e-4)
    assert inliers[:5000].mean() > 0.99 and inliers[5000:].mean() < 0.05
    again, _ = fit_plane(np.concatenate([table, clutter]), seed=3, up=(0.0, 0.0, 1.0))
    assert again == plane  # seeded


def test_plane_and_crops():
    plane = Plane((0.0, 0.0, 2.0), 0.2)  # normalised: z = 0.1
    assert plane.normal == (0.0, 0.0, 1.0) and plane.offset == pytest.approx(0.1)
    np.testing.assert_allclose(plane.distance(np.array([[5.0, 1.0, 0.3]])), [0.2])
    assert Plane.from_point_normal([0, 0, 0.1], [0, 0, -1]).distance(np.array([[0, 0, 0.0]]))[0] == pytest.approx(0.1)
    pts = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 0.5]])
    assert len(crop_points(pts, SphereCrop((0, 0, 0), 0.25))) == 2
    assert len(crop_points(pts, BoxCrop((-0.1, -0.1, -0.1), (0.1, 0.1, 0.6)))) == 2
    with pytest.raises(InvalidInputError):
        Plane((0.0, 0.0, 0.0), 1.0)


def _scene_target(mesh: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    pts, faces = trimesh.sample.sample_surface(mesh, 80_000, seed=2)
    g = np.arange(-0.12, 0.12, 0.002)
    xy = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    table = np.concatenate([xy, np.zeros((len(xy), 1))], 1)
    return np.concatenate([pts, table]), np.concatenate([mesh.face_normals[faces], np.tile([0, 0, 1.0], (len(xy), 1))])


@pytest.mark.parametrize("noisy", [False, True])
def test_icp_recovers_a_perturbed_pose(scenes, noisy):
    mesh, views, poses = scenes["spray_bottle"]
    target, normals = _scene_target(mesh)
    view = views[1]
    depth = view.depth
    if not noisy:
        with DepthRenderer([mesh, table_mesh()], view.intrinsics) as renderer:
            depth = renderer.render(poses[1])
    pts = depth_to_points(depth, view.intrinsics, poses[1])
    pts = pts[BoxCrop((-0.12, -0.12, -0.003), (0.12, 0.12, 0.3)).contains(pts)]
    # 3 mm and 2 degrees off, about the view's centroid
    offset = np.eye(4)
    offset[:3, :3] = Rotation.from_rotvec(np.radians([1.2, -0.8, 1.4])).as_matrix()
    centre = pts.mean(axis=0)
    offset[:3, 3] = centre - offset[:3, :3] @ centre + [0.002, -0.0015, 0.0015]
    moved = pts @ offset[:3, :3].T + offset[:3, 3]
    res = icp(moved, target, params=IcpParams(max_points=20_000, max_iterations=40), target_normals=normals)
    residual = res.transform @ offset  # identity when recovered
    angle = np.degrees(np.linalg.norm(Rotation.from_matrix(residual[:3, :3]).as_rotvec()))
    shift = np.abs(pts @ residual[:3, :3].T + residual[:3, 3] - pts).max()  # worst point displacement
    assert res.fitness > 0.95
    if noisy:  # the Kinect noise (2 mm at 0.7 m) limits the estimate
        assert angle < 0.4 and shift < 1e-3
    else:
        assert angle < 0.02 and shift < 1e-4 and res.converged


def test_icp_refuses_a_hopeless_start():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(200, 3))
    with pytest.raises(Exception, match="correspondences"):
        icp(pts + 10.0, pts)


# ---------------------------------------------------------------------- TSDF and decimation
def test_tsdf_of_a_wall_is_the_truncated_projective_distance():
    k = Intrinsics(width=80, height=60, cx=39.5, cy=29.5, fx=60.0, fy=60.0)
    depth = np.full(k.shape, 1.0)  # a fronto-parallel wall 1 m away
    truncation, h = 0.05, 0.01
    # a column of voxels along the optical axis from z = 0.9 to 1.2
    grid = np.eye(4)
    grid[:3, 3] = [-0.005, -0.005, 0.9]
    vol = TsdfVolume(grid, (2, 2, 31), h, truncation)
    vol.integrate(depth, k, np.eye(4))
    vol.integrate(depth, k, np.eye(4))
    z = 0.9 + h * np.arange(31)
    ray = np.sqrt(1.0 + 2 * (0.005 / z) ** 2)  # voxel centres are 5 mm off the axis
    expected = np.clip((1.0 - z) * ray / truncation, -1.0, 1.0)
    seen = z <= 1.0 + truncation / ray - 1e-9
    np.testing.assert_allclose(vol.tsdf[0, 0, seen], expected[seen], atol=1e-6)
    np.testing.assert_array_equal(vol.weight[0, 0, seen], 2.0)
    assert np.all(vol.weight[0, 0, ~seen] == 0) and np.all(vol.behind[0, 0, ~seen])
    values = vol.values()
    assert np.all(values[0, 0, ~seen] == -1.0)  # only ever seen from behind: inside
    with_table = vol.values(Plane((0.0, 0.0, -1.0), -1.1))  # keep z <= 1.1 only
    assert np.all(with_table[0, 0, z > 1.1 + 1e-9] > 0)


@pytest.mark.parametrize("mesh", [sphere(subdivisions=5), spray_bottle()], ids=["sphere", "spray_bottle"])
def test_decimation_keeps_a_closed_two_manifold(mesh):
    v, f = decimate(mesh.vertices, mesh.faces, 1500)
    out = trimesh.Trimesh(v, f, process=False)
    assert len(f) <= 1500 and len(f) > 1400
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    assert np.all(np.unique(edges, axis=0, return_counts=True)[1] == 2)  # every edge on two triangles
    assert out.is_winding_consistent
    assert out.volume == pytest.approx(mesh.volume, rel=0.01)
    _, report = validate_mesh(out, repair=False)
    assert report.n_bodies == 1


# ---------------------------------------------------------------------- reconstruction
@pytest.mark.parametrize("name", ["sphere", "soda_can", "spray_bottle"])
def test_reconstruction_matches_the_ground_truth(scenes, name):
    truth, views, _ = scenes[name]
    result = reconstruct(views, FusionParams(crop=WORKSPACE))
    mesh = result.mesh
    assert mesh.volume == pytest.approx(truth.volume, rel=VOLUME_RTOL)
    above = CAN_DOME_CLEARANCE if name == "soda_can" else -np.inf
    assert _hausdorff(mesh, truth, above) < HAUSDORFF_TOL
    # charge-ready: closed, outward, one body, in the triangle budget, accepted unchanged by load_mesh
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert 2000 <= len(mesh.faces) <= 5000
    report = load_mesh(mesh, repair=False).metadata["report"]
    assert report.n_bodies == 1
    # the table: z = 0, normal up
    assert np.degrees(np.arccos(result.plane.normal[2])) < 0.5 and abs(result.plane.offset) < 1e-3
    assert set(result.info["stages"]) >= {"integrate", "marching cubes", "simplify"}


def _centre_spread(true_poses: np.ndarray, poses: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """How far [m] each view puts the object's ``centre`` from where the views agree on average: the
    pose errors with their common part (the gauge, which moves the whole reconstruction) removed."""
    moved = np.array([(t @ np.linalg.inv(p) @ np.append(centre, 1.0))[:3] for t, p in
                      zip(true_poses, poses, strict=True)])
    return np.linalg.norm(moved - moved.mean(axis=0), axis=1)


def test_icp_registration_repairs_perturbed_poses(scenes):
    truth, views, poses = scenes["spray_bottle"]
    rng = np.random.default_rng(5)
    off = []
    for i, view in enumerate(views):
        err = np.eye(4)
        if i:  # 1.5 mm and 1.5 degrees (rms) about the world origin, on the table under the bottle
            err[:3, :3] = Rotation.from_rotvec(rng.normal(size=3) * np.radians(1.5) / np.sqrt(3)).as_matrix()
            err[:3, 3] = rng.normal(size=3) * 0.0015 / np.sqrt(3)
        off.append(DepthView(view.depth, err @ view.world_from_camera, view.intrinsics))
    known = reconstruct(off, FusionParams(crop=WORKSPACE))
    fixed = reconstruct(off, FusionParams(crop=WORKSPACE, registration="icp"))
    centre = np.array([0.0, 0.0, 0.12])
    before = _centre_spread(poses, np.array([v.world_from_camera for v in off]), centre)
    after = _centre_spread(poses, fixed.poses, centre)
    assert np.median(after) < 0.5 * np.median(before)  # measured 2.0 mm -> 0.6 mm
    h_known, h_fixed = _hausdorff(known.mesh, truth), _hausdorff(fixed.mesh, truth)
    assert h_fixed < HAUSDORFF_TOL and h_fixed < h_known
    assert fixed.mesh.volume == pytest.approx(truth.volume, rel=VOLUME_RTOL)
    # most points pair up (measured 73-79 %: the rest fall outside the other views or have normals more than
    # 45 degrees apart, as noisy grazing views of the table do)
    assert all(rec.get("fitness", 1.0) > 0.6 for rec in fixed.info["icp"])


@pytest.mark.parametrize("room", [True, False])
def test_reconstruction_without_a_crop_finds_the_object(room):
    truth = _on_table("sphere")
    views, _ = _views(truth, 6, 9, room=room)
    result = reconstruct(views)  # the workspace: around the point the cameras look at (walls, floor left out)
    workspace = result.info["workspace"]
    assert isinstance(workspace, SphereCrop)
    np.testing.assert_allclose(workspace.center, [0.0, 0.0, 0.04], atol=1e-6)  # the orbit's target
    assert result.mesh.volume == pytest.approx(truth.volume, rel=VOLUME_RTOL)
    assert _hausdorff(result.mesh, truth) < HAUSDORFF_TOL


def test_reconstruction_errors():
    empty = np.zeros((48, 64))
    k = Intrinsics(width=64, height=48, cx=31.5, cy=23.5, fx=52.5, fy=52.5)
    with pytest.raises(ReconstructionError):
        reconstruct([DepthView(empty, np.eye(4), k)])
    with pytest.raises(InvalidInputError):
        reconstruct([])
    with pytest.raises(InvalidInputError):
        DepthView(np.ones((10, 10)), np.eye(4), k)  # shape differs from the intrinsics
    bad_pose = np.eye(4)
    bad_pose[0, 0] = 2.0
    with pytest.raises(InvalidInputError, match="rigid"):
        DepthView(empty, bad_pose, k)
    with pytest.raises(ConfigError):
        FusionParams(truncation=0.001, voxel_size=0.002)
    with pytest.raises(ConfigError):
        FusionParams(registration="magic")  # type: ignore[arg-type]
