"""Kinect depth frames: intrinsics and back-projection, Burrus decoding, TUM files, the noise model's
statistics, point cloud files (PLY, PCD with its LZF body) and PyBullet depth rendering against closed
forms."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from capture.depth_render import DepthRenderer, look_at, orbit_poses, render_depth, room_mesh
from capture.kinect import (
    BURRUS_OFFSET,
    BURRUS_SLOPE,
    RAW_MAX_VALID,
    RAW_NO_READING,
    TUM_DEPTH_SCALE,
    DepthFormatError,
    Intrinsics,
    KinectNoise,
    associate,
    depth_to_points,
    depth_to_raw,
    project_points,
    quantise_depth,
    raw_to_depth,
    read_depth_png,
    read_groundtruth,
    read_listing,
    write_depth_png,
)
from capture.pointcloud import (
    PCD_DATA_KINDS,
    PointCloud,
    PointCloudFormatError,
    lzf_compress,
    lzf_decompress,
    read_pcd,
    read_ply,
    read_point_cloud,
    write_pcd,
    write_ply,
    write_point_cloud,
)
from electrograsp.errors import InvalidInputError

#: Rendered depth must match the closed form to this [m]: the float32 depth buffer resolves ~1 um at 1 m,
#: an icosphere's faces lie inside the sphere by at most r (1 - cos(half an edge angle)) ~ 20 um here.
RENDER_TOL = 1e-4
#: Relative tolerance of sample standard deviations over ~300k pixels (standard error 0.13 %).
STD_RTOL = 0.03


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)


# ---------------------------------------------------------------------- intrinsics and back-projection
def test_default_intrinsics_are_kinect_v1():
    k = Intrinsics()
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (525.0, 525.0, 319.5, 239.5, 640, 480)
    assert k.shape == (480, 640)
    np.testing.assert_array_equal(k.matrix, [[525, 0, 319.5], [0, 525, 239.5], [0, 0, 1]])


@pytest.mark.parametrize("kwargs", [{"fx": 0.0}, {"fy": -1.0}, {"cx": float("nan")}, {"width": 0},
                                    {"height": 2.5}])
def test_intrinsics_refuse_bad_values(kwargs):
    with pytest.raises(InvalidInputError):
        Intrinsics(**kwargs)


def test_back_projection_formula_and_projection_inverse(rng):
    k = Intrinsics(fx=580.0, fy=570.0, cx=310.0, cy=250.0, width=64, height=48)
    depth = rng.uniform(0.5, 3.0, k.shape)
    depth[rng.random(k.shape) < 0.1] = 0.0  # missing
    depth[3, 5] = np.nan  # NaN is missing too
    organised = depth_to_points(depth, k, organized=True)
    v, u = 7, 11
    z = depth[v, u]
    np.testing.assert_allclose(organised[v, u], [(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], rtol=1e-12)
    assert np.isnan(organised[3, 5]).all()
    pts = depth_to_points(depth, k)
    valid = np.isfinite(depth) & (depth > 0)
    assert len(pts) == valid.sum()
    uv, zz = project_points(pts, k)
    vv, uu = np.nonzero(valid)
    np.testing.assert_allclose(uv, np.stack([uu, vv], 1), atol=1e-9)
    np.testing.assert_allclose(zz, depth[valid])


def test_back_projection_into_the_world_and_strides(rng):
    k = Intrinsics(width=40, height=30, cx=19.5, cy=14.5)
    depth = rng.uniform(0.5, 2.0, k.shape)
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    pose[:3, 3] = [0.1, -0.4, 1.2]
    cam = depth_to_points(depth, k)
    np.testing.assert_allclose(depth_to_points(depth, k, pose), cam @ pose[:3, :3].T + pose[:3, 3], atol=1e-12)
    sub = depth_to_points(depth, k, stride=3, organized=True)
    np.testing.assert_allclose(sub, depth_to_points(depth, k, organized=True)[::3, ::3])


def test_scaled_intrinsics_keep_the_rays():
    k = Intrinsics()
    half = k.scaled(0.5)
    assert half.shape == (240, 320)
    # the centre of half-resolution pixel (0, 0) is the corner shared by full pixels (0, 0) .. (1, 1)
    ru, rv = k.rays()
    hu, hv = half.rays()
    assert hu[0, 0] == pytest.approx((ru[0, 0] + ru[0, 1]) / 2)
    assert hv[0, 0] == pytest.approx((rv[0, 0] + rv[1, 0]) / 2)


@pytest.mark.parametrize("bad", [np.zeros((4, 4, 3)), np.array([[0.5, -1.0]]), np.array([[np.inf]]),
                                 np.array([["a"]]), np.full((2, 2), 5000, np.uint16)])
def test_bad_depth_images_are_refused(bad):
    with pytest.raises(DepthFormatError):
        depth_to_points(bad, Intrinsics(width=bad.shape[1], height=bad.shape[0]) if bad.ndim == 2 else Intrinsics())


def test_depth_shape_must_match_the_intrinsics():
    with pytest.raises(DepthFormatError, match="intrinsics expect"):
        depth_to_points(np.ones((10, 10)), Intrinsics())


# ---------------------------------------------------------------------- raw disparity
def test_burrus_closed_form():
    raw = np.array([0, 500, 900, 1084])
    np.testing.assert_allclose(raw_to_depth(raw), 1.0 / (raw * BURRUS_SLOPE + BURRUS_OFFSET), rtol=1e-15)
    assert raw_to_depth(np.array([0]))[0] == pytest.approx(0.3002, abs=1e-4)  # nearest representable depth
    assert raw_to_depth(np.array([RAW_NO_READING]))[0] == 0.0
    assert raw_to_depth(np.array([RAW_MAX_VALID + 1, 2000]))[1] == 0.0  # no positive depth: missing


def test_raw_round_trip_is_exact_on_every_valid_value():
    raw = np.arange(RAW_MAX_VALID + 1, dtype=np.uint16)
    depth = raw_to_depth(raw)
    assert np.all(np.diff(depth) > 0)  # depth grows with the raw value
    np.testing.assert_array_equal(depth_to_raw(depth), raw)
    np.testing.assert_array_equal(quantise_depth(depth), depth)


@settings(max_examples=50, deadline=None)
@given(z=st.floats(0.31, 8.0))
def test_quantisation_error_is_at_most_half_a_raw_step(z):
    q = quantise_depth(np.array([[z]]))[0, 0]
    step = -BURRUS_SLOPE * z**2  # d z / d raw
    assert abs(q - z) <= 0.5 * step * 1.05


def test_unrepresentable_depths_become_no_reading():
    raw = depth_to_raw(np.array([[0.0, 0.1, 1.0, np.nan, 1e4]]))
    assert raw[0, 0] == raw[0, 1] == raw[0, 3] == raw[0, 4] == RAW_NO_READING
    assert raw[0, 2] < RAW_MAX_VALID


@pytest.mark.parametrize("bad", [np.array([1.5, 2.0]), np.array([0, 2048]), np.array([-1, 5])])
def test_raw_must_be_11_bit_integers(bad):
    with pytest.raises(DepthFormatError):
        raw_to_depth(bad)


# ---------------------------------------------------------------------- PNG files
def test_tum_png_round_trip(tmp_path, rng):
    depth = np.round(rng.uniform(0.3, 6.0, (48, 64)) * TUM_DEPTH_SCALE) / TUM_DEPTH_SCALE
    depth[rng.random(depth.shape) < 0.2] = 0.0
    path = write_depth_png(tmp_path / "d" / "depth.png", depth)
    assert sorted(os.listdir(path.parent)) == ["depth.png"]  # the temporary file was renamed away
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert img.dtype == np.uint16 and img.shape == depth.shape
    np.testing.assert_array_equal(img, np.rint(depth * 5000).astype(np.uint16))  # 5000 units per metre
    np.testing.assert_allclose(read_depth_png(path), depth, atol=1e-12)


def test_raw_png_round_trip(tmp_path):
    raw = np.arange(0, 1085, 1, dtype=np.uint16)[:1080].reshape(30, 36)
    raw[0, :5] = RAW_NO_READING
    cv2.imwrite(str(tmp_path / "raw.png"), raw)
    depth = read_depth_png(tmp_path / "raw.png", encoding="raw")
    np.testing.assert_array_equal(depth, raw_to_depth(raw))
    write_depth_png(tmp_path / "again.png", depth, encoding="raw")
    np.testing.assert_array_equal(cv2.imread(str(tmp_path / "again.png"), cv2.IMREAD_UNCHANGED), raw)


def test_png_errors(tmp_path):
    with pytest.raises(DepthFormatError, match="does not exist"):
        read_depth_png(tmp_path / "missing.png")
    cv2.imwrite(str(tmp_path / "eight.png"), np.zeros((4, 4), np.uint8))
    with pytest.raises(DepthFormatError, match="16-bit"):
        read_depth_png(tmp_path / "eight.png")
    cv2.imwrite(str(tmp_path / "colour.png"), np.zeros((4, 4, 3), np.uint16))
    with pytest.raises(DepthFormatError, match="channels"):
        read_depth_png(tmp_path / "colour.png")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(DepthFormatError, match="decoded"):
        read_depth_png(tmp_path / "junk.png")
    with pytest.raises(DepthFormatError, match="does not fit"):
        write_depth_png(tmp_path / "far.png", np.full((2, 2), 14.0))
    with pytest.raises(InvalidInputError, match="encoding"):
        read_depth_png(tmp_path / "eight.png", encoding="kinect2")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- TUM text files
def test_tum_listing_and_groundtruth(tmp_path):
    (tmp_path / "depth.txt").write_text(
        "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n"
        "1305031102.160407 depth/1305031102.160407.png\n\n1305031102.194330 depth/1305031102.194330.png\n"
    )
    listing = read_listing(tmp_path / "depth.txt")
    np.testing.assert_allclose(listing.timestamps, [1305031102.160407, 1305031102.194330])
    assert listing.files[1] == tmp_path / "depth" / "1305031102.194330.png"

    q = Rotation.from_rotvec([0.1, 0.2, -0.3]).as_quat()  # x y z w
    (tmp_path / "groundtruth.txt").write_text(
        "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n"
        f"1305031098.6659 1.3563 0.6305 1.6380 {' '.join(str(2 * x) for x in q)}\n"  # not normalised
        "1305031098.6758 1.3543 0.6306 1.6360 0 0 0 1\n"
    )
    track = read_groundtruth(tmp_path / "groundtruth.txt")
    np.testing.assert_allclose(track.quaternion_xyzw[0], q, atol=1e-12)
    mats = track.matrices()
    np.testing.assert_allclose(mats[0, :3, :3], Rotation.from_quat(q).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(mats[1, :3, 3], [1.3543, 0.6306, 1.6360])
    np.testing.assert_allclose(mats[1, :3, :3], np.eye(3))


def test_tum_text_errors_name_the_line(tmp_path):
    (tmp_path / "bad.txt").write_text("# c\n1.0 a.png\nabc b.png\n")
    with pytest.raises(DepthFormatError, match=r"bad.txt:3"):
        read_listing(tmp_path / "bad.txt")
    (tmp_path / "gt.txt").write_text("1.0 0 0 0 0 0 0\n")
    with pytest.raises(DepthFormatError, match=r"gt.txt:1: expected 8 values"):
        read_groundtruth(tmp_path / "gt.txt")
    (tmp_path / "gt0.txt").write_text("1.0 0 0 0 0 0 0 0\n")
    with pytest.raises(DepthFormatError, match="quaternion"):
        read_groundtruth(tmp_path / "gt0.txt")
    with pytest.raises(DepthFormatError, match="does not exist"):
        read_listing(tmp_path / "none.txt")


def test_association_is_greedy_one_to_one_within_the_window():
    rgb = [0.000, 0.033, 0.066, 0.100, 0.500]
    depth = [0.010, 0.030, 0.070, 0.131, 0.900]
    ia, ib = associate(rgb, depth)
    # 0.033-0.030 (3 ms) wins over 0.000-0.010 (10 ms) for depth 1; rgb 0 still gets depth 0
    assert list(zip(ia.tolist(), ib.tolist(), strict=True)) == [(0, 0), (1, 1), (2, 2)]
    ia, ib = associate(rgb, depth, offset=-0.031)  # shifts depth: 0.100 pairs with 0.100
    assert (3, 3) in set(zip(ia.tolist(), ib.tolist(), strict=True))


# ---------------------------------------------------------------------- noise model
def test_noise_sigma_fit_passes_through_the_reported_points():
    noise = KinectNoise()
    assert noise.axial_sigma(0.5) == pytest.approx(0.0015, rel=1e-12)
    assert noise.axial_sigma(3.0) == pytest.approx(0.025, rel=1e-12)
    z = np.linspace(0.5, 3.0, 11)
    np.testing.assert_allclose(noise.axial_sigma(z), noise.sigma_offset + noise.sigma_quadratic * z**2)


@pytest.mark.parametrize("z", [0.6, 1.0, 2.5])
@pytest.mark.parametrize("quantise", [False, True])
def test_noise_statistics_on_a_flat_wall(z, quantise):
    noise = KinectNoise(quantise=quantise, edge_dropout=0.0)
    clean = np.full((480, 640), z)
    out = noise.apply(clean, np.random.default_rng(7))
    inner = out[2:-2, 2:-2]  # the image border is a discontinuity (missing outside)
    assert np.all(inner > 0)
    err = inner - z
    expected = noise.total_sigma(z) if quantise else noise.axial_sigma(z)
    assert err.std() == pytest.approx(expected, rel=STD_RTOL)
    assert abs(err.mean()) < 0.05 * expected  # unbiased up to the quantisation's local asymmetry
    if quantise:  # every value is a Kinect depth
        np.testing.assert_array_equal(quantise_depth(inner), inner)


def test_noise_is_seeded():
    clean = np.full((60, 80), 1.2)
    clean[:, 40:] = 2.0
    noise = KinectNoise(flying_pixels=0.3)
    np.testing.assert_array_equal(noise.apply(clean, 3), noise.apply(clean, np.random.default_rng(3)))
    assert not np.array_equal(noise.apply(clean, 3), noise.apply(clean, 4))


def test_edge_dropout_flying_pixels_and_range():
    clean = np.full((100, 120), 1.0)
    clean[:, 60:] = 2.0  # a step of 1 m between columns 59 and 60
    clean[:10, :] = 5.0  # beyond the range: missing
    noise = KinectNoise(edge_dropout=0.6, edge_width=1, flying_pixels=0.5, sigma_offset=0.0, sigma_quadratic=0.0,
                        quantise=False)
    out = noise.apply(clean, 11)
    assert np.all(out[:10] == 0)
    body = out[12:-2]
    near, far = body[:, 2:57], body[:, 63:-2]
    assert np.all(near == 1.0) and np.all(far == 2.0)  # away from the step: untouched
    band = body[:, 58:62]
    missing = np.mean(band == 0)
    assert 0.45 < missing < 0.75  # 60 % of the band, with flying pixels taken from the survivors
    flying = band[(band > 1.0) & (band < 2.0)]
    assert len(flying) > 0 and np.all((flying > 1.0) & (flying < 2.0))  # between the near and far surfaces


def test_noise_parameters_are_validated():
    with pytest.raises(InvalidInputError):
        KinectNoise(edge_dropout=1.5)
    with pytest.raises(InvalidInputError):
        KinectNoise(min_depth=3.0, max_depth=2.0)


# ---------------------------------------------------------------------- point cloud files
def _cloud(rng, n=300, organised=False) -> PointCloud:
    pts = rng.normal(size=(n, 3))
    if organised:
        pts[::7] = np.nan
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return PointCloud(pts, rng.integers(0, 256, (n, 3)).astype(np.uint8), normals,
                      {"intensity": rng.random(n).astype(np.float32), "label": rng.integers(0, 9, n).astype(np.uint16),
                       "curv3": rng.random((n, 3))},
                      width=20 if organised else None, height=n // 20 if organised else 1,
                      viewpoint=(0.1, 0.2, 0.3, np.cos(0.2), 0.0, 0.0, np.sin(0.2)))


@pytest.mark.parametrize("data", PCD_DATA_KINDS)
def test_pcd_round_trip(tmp_path, rng, data):
    cloud = _cloud(rng, organised=True)
    path = write_pcd(tmp_path / f"c_{data}.pcd", cloud, data=data, dtype=np.float64)
    back = read_pcd(path)
    np.testing.assert_array_equal(back.points, cloud.points)  # float64 written: exact, NaN kept
    np.testing.assert_array_equal(back.colors, cloud.colors)
    np.testing.assert_array_equal(back.normals, cloud.normals)
    assert set(back.fields) == {"intensity", "label", "curv3"}
    assert back.fields["label"].dtype == np.uint16
    for key, values in cloud.fields.items():
        np.testing.assert_array_equal(back.fields[key], values)
    assert (back.width, back.height) == (20, 15)
    np.testing.assert_allclose(back.viewpoint, cloud.viewpoint)
    assert len(back.finite()) == np.isfinite(cloud.points).all(axis=1).sum()


def test_pcd_float32_and_header(tmp_path, rng):
    pts = rng.normal(size=(50, 3))
    path = write_point_cloud(tmp_path / "f.pcd", pts, data="binary_compressed")
    header = path.read_bytes().split(b"DATA")[0].decode()
    assert "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 50\nHEIGHT 1" in header
    np.testing.assert_array_equal(read_point_cloud(path).points, pts.astype(np.float32))


def test_pcd_reads_pcl_style_ascii_with_padding_and_float_rgb(tmp_path):
    rgb = np.array([0x00FF8001], dtype=np.uint32).view(np.float32)[0]  # PCL packs rgb into a float
    (tmp_path / "pcl.pcd").write_text(
        "# .PCD v.7 - Point Cloud Data file format\nVERSION .7\nFIELDS x y z _ rgb\nSIZE 4 4 4 1 4\n"
        "TYPE F F F U F\nCOUNT 1 1 1 4 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
        f"0.5 -1 2 0 0 0 0 {float(rgb):.9g}\nnan nan nan 0 0 0 0 0\n"
    )
    cloud = read_pcd(tmp_path / "pcl.pcd")
    np.testing.assert_array_equal(cloud.points[0], [0.5, -1.0, 2.0])
    assert np.isnan(cloud.points[1]).all()
    np.testing.assert_array_equal(cloud.colors[0], [255, 128, 1])
    assert cloud.fields == {}


def test_pcd_errors(tmp_path, rng):
    with pytest.raises(PointCloudFormatError, match="does not exist"):
        read_pcd(tmp_path / "none.pcd")
    path = write_pcd(tmp_path / "ok.pcd", rng.normal(size=(100, 3)), data="binary")
    (tmp_path / "cut.pcd").write_bytes(path.read_bytes()[:-10])
    with pytest.raises(PointCloudFormatError, match="truncated"):
        read_pcd(tmp_path / "cut.pcd")
    path = write_pcd(tmp_path / "z.pcd", np.tile(rng.normal(size=(10, 3)), (20, 1)), data="binary_compressed")
    raw = bytearray(path.read_bytes())
    raw[-3] ^= 0xFF  # corrupt the LZF stream
    (tmp_path / "zbad.pcd").write_bytes(bytes(raw))
    with pytest.raises(PointCloudFormatError):
        read_pcd(tmp_path / "zbad.pcd")
    (tmp_path / "h.pcd").write_text("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2\n")
    with pytest.raises(PointCloudFormatError, match="no z"):
        read_pcd(tmp_path / "h.pcd")
    (tmp_path / "t.pcd").write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F X\nWIDTH 1\nHEIGHT 1\n"
                                    "DATA ascii\n1 2 3\n")
    with pytest.raises(PointCloudFormatError, match="TYPE"):
        read_pcd(tmp_path / "t.pcd")
    with pytest.raises(PointCloudFormatError, match="extension"):
        read_point_cloud(tmp_path / "c.xyz")


def test_lzf_decodes_a_hand_made_stream():
    # liblzf format: 0x00 = literal run of 1 byte ("a"); 0xE0 0x00 0x00 = back-reference of length
    # 7 + 0 + 2 = 9 at offset 0 + 1 (the byte just written), copied byte by byte (overlapping)
    assert lzf_decompress(bytes([0x00, 0x61, 0xE0, 0x00, 0x00]), 10) == b"a" * 10
    # two literals "ab", then a reference of length 1 + 2 = 3 at offset 1 + 1: "aba"
    assert lzf_decompress(bytes([0x01, 0x61, 0x62, 0x20, 0x01]), 5) == b"ababa"
    with pytest.raises(PointCloudFormatError, match="decodes to"):
        lzf_decompress(bytes([0x00, 0x61]), 2)


@settings(max_examples=40, deadline=None)
@given(data=st.one_of(st.binary(max_size=3000), st.lists(st.sampled_from([b"ab", b"xyz", b"\x00" * 5, b"q"]),
                                                         max_size=800).map(b"".join)))
def test_lzf_round_trip(data):
    packed = lzf_compress(data)
    assert lzf_decompress(packed, len(data)) == data
    assert len(packed) <= len(data) + len(data) // 32 + 1


def test_ply_round_trip(tmp_path, rng):
    cloud = _cloud(rng)
    path = write_ply(tmp_path / "c.ply", cloud)
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    back = read_ply(path)
    np.testing.assert_allclose(back.points, cloud.points, atol=1e-6 * np.abs(cloud.points).max())  # float32
    np.testing.assert_array_equal(back.colors, cloud.colors)
    np.testing.assert_allclose(back.normals, cloud.normals, atol=1e-6)
    assert len(read_point_cloud(write_point_cloud(tmp_path / "p.ply", cloud.points))) == len(cloud)


# ---------------------------------------------------------------------- rendering
def test_look_at_is_an_optical_frame():
    pose = look_at([1.0, 2.0, 3.0], [0.0, 0.0, 0.5])
    z = pose[:3, 2]
    np.testing.assert_allclose(z, -np.array([1.0, 2.0, 2.5]) / np.linalg.norm([1.0, 2.0, 2.5]))
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)
    assert pose[2, 1] < 0  # image y (down) points downwards in the world: the image is upright
    assert pose[2, 0] == pytest.approx(0.0, abs=1e-12)  # x is horizontal


def test_rendered_plane_has_constant_depth():
    slab = trimesh.creation.box(extents=[2.0, 2.0, 0.02])
    slab.apply_translation([0.0, 0.0, -0.01])
    k = Intrinsics(width=160, height=120, cx=79.5, cy=59.5, fx=131.25, fy=131.25)
    depth = render_depth(slab, look_at([0.0, 0.0, 0.8], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0)), k)
    np.testing.assert_allclose(depth, 0.8, atol=RENDER_TOL)


def test_rendered_sphere_depth_at_the_centre_and_on_the_surface():
    radius, centre = 0.05, np.array([0.02, -0.03, 0.1])
    ball = trimesh.creation.icosphere(subdivisions=5, radius=radius)
    eye = centre + np.array([0.3, 0.4, 0.5])
    distance = np.linalg.norm(eye - centre)
    k = Intrinsics(cx=320.0, cy=240.0, width=641, height=481)  # the optical axis through pixel (320, 240)
    with DepthRenderer([(ball, np.block([[np.eye(3), centre[:, None]], [np.zeros((1, 3)), 1.0]]))], k) as renderer:
        pose = look_at(eye, centre)
        depth = renderer.render(pose)
    assert depth[240, 320] == pytest.approx(distance - radius, abs=RENDER_TOL)
    pts = depth_to_points(depth, k, pose)
    np.testing.assert_allclose(np.linalg.norm(pts - centre, axis=1), radius, atol=RENDER_TOL)
    # the silhouette is a circle of angular radius asin(r / D): compare the covered pixel count
    ru, rv = k.rays()
    cos = 1.0 / np.sqrt(1.0 + ru**2 + rv**2)
    inside = cos > np.cos(np.arcsin(radius / distance))
    assert np.count_nonzero(depth > 0) == pytest.approx(np.count_nonzero(inside), rel=0.01)


def test_renderer_moves_meshes_and_sees_a_room():
    cube = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    k = Intrinsics().scaled(0.25)
    pose = look_at([0.0, -1.0, 0.0], [0.0, 0.0, 0.0])
    with DepthRenderer([cube, room_mesh()], k) as renderer:
        before = renderer.render(pose)
        moved = np.eye(4)
        moved[:3, 3] = [0.0, 0.5, 0.0]
        renderer.set_pose(0, moved)
        after = renderer.render(pose)
    assert np.all(before > 0)  # the room closes every ray
    c = (k.height // 2, k.width // 2)
    assert before[c] == pytest.approx(0.95, abs=RENDER_TOL)  # front face of the cube
    assert after[c] == pytest.approx(1.45, abs=RENDER_TOL)
    with pytest.raises(InvalidInputError, match="closed"):
        renderer.render(pose)


def test_orbit_poses_look_at_the_target():
    poses = orbit_poses([0.0, 0.0, 0.1], 0.6, [10.0, 45.0], 6)
    assert poses.shape == (12, 4, 4)
    for pose in poses:
        to_target = np.array([0.0, 0.0, 0.1]) - pose[:3, 3]
        assert np.linalg.norm(to_target) == pytest.approx(0.6)
        np.testing.assert_allclose(pose[:3, 2], to_target / 0.6, atol=1e-12)
