"""Synthetic capture -> ingest -> session on disk: round trips, the validator, atomic writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from capture import session as session_mod
from capture.hand import HandFit
from capture.ingest import load_calibration
from capture.polhemus import read_liberty
from capture.session import Session, SessionError, load_session, save_session


@pytest.fixture(scope="module")
def capture_dir(sphere_capture):
    return sphere_capture[0]


@pytest.fixture(scope="module")
def params(sphere_capture):
    return sphere_capture[1]


@pytest.fixture(scope="module")
def session(sphere_capture):
    return sphere_capture[2]


def test_synthetic_log_is_a_real_format_liberty_log_with_the_scripted_frames(capture_dir):
    log = read_liberty(capture_dir / "liberty.bin")
    truth = np.load(capture_dir / "truth.npz")
    assert log.stations == (1, 2, 3, 4, 5, 6) and log.n_frames == len(truth["t"])
    # Dropouts in the script are invalid samples in the log (never dropped frames).
    for m, station in enumerate(log.stations):
        assert np.array_equal(log[station].valid, truth["valid"][:, m])


def test_calibration_from_the_stylus_points_recovers_the_transmitter_pose(capture_dir, params):
    truth = np.load(capture_dir / "truth.npz")
    cal = load_calibration(capture_dir / "calibration.json")
    assert np.abs(cal.world_from_tracker - truth["world_from_tracker"]).max() < 5e-3
    assert cal.rms < 3 * params.calibration_noise_m


def test_ingested_hand_matches_the_script(session, capture_dir):
    truth = np.load(capture_dir / "truth.npz")
    fit = session.summary()["fit"]
    assert fit["position_residual_median_m"] < 3e-3
    assert abs(session.hand.hand_length - float(truth["hand_length"])) < 0.03 * float(truth["hand_length"])
    assert np.median(np.abs(session.hand.q[:, :3] - truth["q"][:, :3])) < 5e-3


@pytest.mark.parametrize("suffix", ["", ".npz"])
def test_session_round_trip(session, tmp_path, suffix):
    path = save_session(session, tmp_path / f"s{suffix}")
    back = load_session(path)
    assert back.object_name == session.object_name
    assert np.array_equal(back.hand.q, session.hand.q) and np.array_equal(back.markers.valid, session.markers.valid)
    assert np.allclose(back.object_mesh.vertices, session.object_mesh.vertices)
    assert np.array_equal(back.calibration.world_from_tracker, session.calibration.world_from_tracker)
    assert back.summary()["frames"] == session.summary()["frames"]


def _with_hand(s: Session, **changes) -> Session:
    h = s.hand
    fields = {k: getattr(h, k) for k in HandFit.__dataclass_fields__}
    fields.update(changes)
    return Session(s.object_name, s.object_mesh, s.world_from_object, HandFit(**fields), s.markers, s.calibration,
                   s.provenance)


def test_inconsistent_sessions_are_refused(session, tmp_path):
    pts = session.hand.points.copy()
    pts[3, 0, 0] += 0.01
    with pytest.raises(SessionError, match="not the model's"):
        save_session(_with_hand(session, points=pts), tmp_path / "a")
    q = session.hand.q.copy()
    q[0, 10] = 9.0
    with pytest.raises(SessionError, match="limits"):
        save_session(_with_hand(session, q=q), tmp_path / "b")
    with pytest.raises(SessionError, match="frames"):
        save_session(_with_hand(session, t=session.hand.t[:-1]), tmp_path / "c")
    bad_pose = session.world_from_object.copy()
    bad_pose[0, 0] = 2.0
    with pytest.raises(SessionError, match="rigid"):
        save_session(Session(session.object_name, session.object_mesh, bad_pose, session.hand, session.markers),
                     tmp_path / "d")
    open_mesh = session.object_mesh.copy()
    open_mesh.faces = open_mesh.faces[:-3]
    with pytest.raises(SessionError, match="charge-ready"):
        save_session(Session(session.object_name, open_mesh, session.world_from_object, session.hand,
                             session.markers), tmp_path / "e")
    assert not any(tmp_path.iterdir())  # nothing written for a refused session


def test_damaged_session_folders_are_refused(session, tmp_path):
    path = save_session(session, tmp_path / "s")
    manifest = json.loads((path / "manifest.json").read_text())
    manifest["format_version"] = "9.0"
    (path / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(SessionError, match="format 9.0"):
        load_session(path)
    (path / "object.ply").unlink()
    with pytest.raises(SessionError, match="missing"):
        load_session(path)
    with pytest.raises(SessionError, match="no session"):
        load_session(tmp_path / "nothing.npz")


def test_a_failed_write_keeps_the_previous_session(session, tmp_path, monkeypatch):
    path = save_session(session, tmp_path / "s")
    before = (path / "arrays.npz").read_bytes()

    def broken(arrays):
        raise OSError("disk full")

    monkeypatch.setattr(session_mod, "_npz_bytes", broken)
    with pytest.raises(OSError, match="disk full"):
        save_session(session, path, overwrite=True)
    assert (path / "arrays.npz").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["s"]  # no temporary folder left behind
    with pytest.raises(SessionError, match="exists"):
        save_session(session, path)
