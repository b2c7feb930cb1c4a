"""Tracker calibration and the human-hand fit, on markers generated from known joint trajectories."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from capture.hand import (
    Calibration,
    HandFitParams,
    MarkerFrames,
    calibrate,
    fit_hand,
    marker_specs,
    matrix_to_quat,
    quat_to_matrix,
)
from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics

HL = 0.18  # subject's hand length [m] (the model's reference is 0.19)
NOISE_M = 5e-4  # marker position noise [m] (the Liberty's static accuracy is about 0.8 mm RMS)


def _markers(q: np.ndarray, hand_length: float, seed: int = 0, noise: float = NOISE_M):
    model = robots.load("human_hand", hand_length=hand_length)
    kin = Kinematics(model)
    specs = marker_specs(model)
    links = [model.link_index(m.link) for m in specs]
    poses = kin.link_poses(q)[:, links]
    pos = np.einsum("kmab,mb->kma", poses[..., :3, :3], np.array([m.offset for m in specs])) + poses[..., :3, 3]
    rot = poses[..., :3, :3] @ np.array([m.rotation for m in specs])
    rng = np.random.default_rng(seed)
    pos = pos + rng.normal(0.0, noise, pos.shape)
    t = np.arange(len(q)) / 240.0
    return MarkerFrames(tuple(m.station for m in specs), t, pos, matrix_to_quat(rot), np.ones(pos.shape[:2], bool))


def _grasp_motion(frames: int, seed: int = 0) -> np.ndarray:
    """A reach (wrist translation and rotation) while the fingers close from open to a grip."""
    model = robots.load("human_hand")
    rng = np.random.default_rng(seed)
    s = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, frames))
    q = np.tile(model.home, (frames, 1))
    q[:, :3] = np.array([0.4, 0.0, 0.15]) + s[:, None] * np.array([-0.2, 0.1, 0.05])
    q[:, 3:6] = s[:, None] * np.array([0.3, -0.2, 0.1])
    grip = rng.uniform(0.2, 0.9, 20)
    grip[[0, 4, 8, 12]] = rng.uniform(-0.1, 0.1, 4)  # abductions stay small
    q[:, 6:] += s[:, None] * grip
    return np.clip(q, model.lower, model.upper)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 12))
def test_calibration_recovers_a_rigid_transform(seed, n):
    rng = np.random.default_rng(seed)
    rot = Rotation.random(random_state=seed % 2**31).as_matrix()
    t = rng.uniform(-1, 1, 3)
    a = rng.uniform(-0.5, 0.5, (n, 3))
    b = a @ rot.T + t
    cal = calibrate(a, b)
    assert np.allclose(cal.world_from_tracker[:3, :3], rot, atol=1e-9)
    assert np.allclose(cal.world_from_tracker[:3, 3], t, atol=1e-9)
    assert cal.rms < 1e-9 and np.allclose(cal.points(a), b, atol=1e-9)


def test_calibration_refuses_too_few_or_collinear_points():
    with pytest.raises(InvalidInputError, match="at least 3"):
        calibrate(np.zeros((2, 3)), np.zeros((2, 3)))
    line = np.outer(np.linspace(0, 1, 5), [1.0, 2.0, 0.5])
    with pytest.raises(InvalidInputError, match="line"):
        calibrate(line, line)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_quaternion_matrix_round_trip_is_scipys_rotation(seed):
    r = Rotation.random(random_state=seed)
    xyzw = r.as_quat()
    wxyz = np.r_[xyzw[3], xyzw[:3]]
    assert np.allclose(quat_to_matrix(wxyz), r.as_matrix(), atol=1e-12)
    back = matrix_to_quat(r.as_matrix())
    assert np.allclose(back, wxyz * np.sign(wxyz[0]), atol=1e-12)


def test_noise_free_markers_are_fitted_exactly_at_the_known_hand_length():
    q = _grasp_motion(120, seed=1)
    frames = _markers(q, HL, noise=0.0)
    # Without the posture prior (which biases unobserved joints on purpose) the fit is exact.
    fit = fit_hand(frames, HandFitParams(hand_length=HL, posture_weight=0.0, iterations=30))
    assert np.nanmax(fit.position_residual) < 1e-6
    assert np.nanmax(fit.orientation_residual) < 1e-5
    assert np.allclose(fit.q[:, :6], q[:, :6], atol=1e-6)  # the wrist in closed form, refined


def test_noisy_markers_fit_below_3_mm_with_the_hand_length_estimated():
    """The issue's bar: median marker residual below 3 mm on synthetic data; the length within 2 %."""
    q = _grasp_motion(480, seed=2)
    frames = _markers(q, HL, seed=3)
    fit = fit_hand(frames)
    s = fit.summary()
    assert s["position_residual_median_m"] < 3e-3
    assert abs(fit.hand_length - HL) < 0.02 * HL
    # The fingertips (what the transfer uses) follow the true ones to a few millimetres.
    model = robots.load("human_hand", hand_length=HL)
    true_pts = Kinematics(model).points(q)
    tips = [model.point_index(f"{d}_tip") for d in ("thumb", "index", "middle", "ring", "little")]
    assert np.median(np.linalg.norm(fit.points[:, tips] - true_pts[:, tips], axis=-1)) < 3e-3


def test_a_vanished_sensor_is_ignored_and_a_frame_without_the_wrist_holds_its_neighbour():
    q = _grasp_motion(200, seed=4)
    frames = _markers(q, HL, seed=5)
    valid = frames.valid.copy()
    valid[50:80, 3] = False  # the middle-finger nail sensor drops out
    valid[120:125, 0] = False  # the back-of-hand sensor drops out: those frames are not fitted
    frames = MarkerFrames(frames.stations, frames.t, frames.position, frames.quaternion, valid)
    fit = fit_hand(frames, HandFitParams(hand_length=HL))
    assert np.isnan(fit.position_residual[50:80, 3]).all()
    assert not fit.fitted[120:125].any() and fit.fitted[:120].all()
    assert np.allclose(fit.q[120:123], fit.q[119]) and np.allclose(fit.q[123:125], fit.q[125])
    assert np.nanmedian(fit.position_residual) < 3e-3


def test_bad_frames_are_refused():
    q = _grasp_motion(10)
    frames = _markers(q, HL)
    with pytest.raises(InvalidInputError, match="shape"):
        MarkerFrames(frames.stations, frames.t, frames.position[:, :2], frames.quaternion, frames.valid)
    bad = frames.position.copy()
    bad[3, 1, 0] = np.nan
    with pytest.raises(InvalidInputError, match="NaN"):
        MarkerFrames(frames.stations, frames.t, bad, frames.quaternion, frames.valid)
    with pytest.raises(InvalidInputError, match="stations"):
        fit_hand(MarkerFrames((1, 99), frames.t, frames.position[:, :2], frames.quaternion[:, :2],
                              frames.valid[:, :2]))
    with pytest.raises(InvalidInputError, match="hand_length_range"):
        HandFitParams(hand_length_range=(0.2, 0.1))


def test_calibration_maps_tracker_frames_to_the_world():
    cal = Calibration()
    assert np.allclose(cal.points(np.ones(3)), 1.0)
