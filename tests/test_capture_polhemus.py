"""Polhemus Liberty logs: writer/reader round trips, every kind of damage reported where it is, gap filling.

Each damaged log is a clean log (written by :func:`write_liberty`) with bytes or lines removed,
inserted or overwritten here (``corrupt`` helpers): the reader must name the damage, at its byte
offset or line, and keep every sample the damage did not touch exactly as in the clean log. The Euler
conversion is checked against scipy's Z-Y-X rotations, SLERP against closed-form half-angle rotations.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from capture import _quat
from capture.polhemus import (
    ASCII_QUATERNION_FORMAT,
    INCH_M,
    MAX_RANGE_M,
    LibertyFormat,
    LibertyFormatError,
    LibertyGapError,
    ProblemKind,
    encode_liberty,
    parse_liberty,
    read_liberty,
    sidecar_path,
    write_liberty,
)
from electrograsp.errors import InvalidInputError

RATE = 240.0
#: float32 storage of a position in inches or cm, read back in metres [m] (|p| < 1 m: ulp 6e-8 in).
F32_POS_M = 1e-7
#: ASCII positions have 3 decimals in inches or cm: half a unit of the last place, in metres.
ASCII_POS_M = 0.0005 * INCH_M + 1e-9
#: Rotation angle [rad] between a written and a read orientation: float32 (about 1e-7), ASCII quaternions
#: with 4 decimals (each component within 5e-5: angle within 4 x 5e-5 / |q| after renormalising) and ASCII
#: Euler angles with 3 decimals (5e-4 deg each: 3 x 8.7e-6 rad).
F32_ANGLE = 2e-6
ASCII_ANGLE = {"quaternion": 2.5e-4, "euler": 3e-5}

ALL_FORMATS = [LibertyFormat(mode=m, units=u, orientation=o, clock=c)
               for m in ("binary", "ascii") for u in ("in", "cm") for o in ("quaternion", "euler")
               for c in ("timestamp", "frame_count")]


def fmt_id(f: LibertyFormat) -> str:
    return f"{f.mode}-{f.units}-{f.orientation}-{f.clock}"


def angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] between unit quaternions (..., 4), sign-blind."""
    d = np.abs(np.sum(q1 * q2, axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def synthetic(stations=(1, 2, 3, 4), n_frames=200, seed=0) -> dict[int, dict[str, np.ndarray]]:
    """Smooth motions: a position within 0.6 m of the source, a rotation turning about a fixed axis."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / RATE
    out = {}
    for s in stations:
        c = rng.uniform(-0.3, 0.3, 3)
        a = rng.uniform(0.05, 0.2, 3)
        w = rng.uniform(0.5, 3.0, 3)
        pos = c + a * np.sin(np.outer(t, w) + rng.uniform(0, 6, 3))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q0 = Rotation.random(random_state=int(rng.integers(1 << 31)))
        rot = Rotation.from_rotvec(np.outer(t * rng.uniform(1.0, 4.0), axis)) * q0
        xyzw = rot.as_quat()
        out[s] = {"position": pos, "quaternion": np.roll(xyzw, 1, axis=1)}  # wxyz
    return out


def assert_same_samples(lg, ref, frames=None, atol=F32_POS_M, angle=F32_ANGLE, skip=()):
    """Every valid sample of ``ref`` (a LibertyLog) is valid in ``lg`` with the same values; ``skip``
    (station, frame) pairs are exempt. ``frames`` maps ref frames to lg frames (default identity)."""
    assert lg.stations == ref.stations
    for s in ref.stations:
        a, b = lg[s], ref[s]
        k = np.flatnonzero(b.valid)
        k = np.array([f for f in k if (s, f) not in skip], dtype=int)
        kk = k if frames is None else frames[k]
        assert lg[s].valid[kk].all(), f"station {s}: valid samples lost"
        np.testing.assert_allclose(a.position[kk], b.position[k], atol=atol, rtol=0)
        assert angle_between(a.quaternion[kk], b.quaternion[k]).max(initial=0) < angle


def kinds(lg) -> list[str]:
    return [p.kind.value for p in lg.problems]


@functools.cache
def clean_binary_log() -> dict:
    """A clean binary log: 4 stations x 200 frames, its bytes, record size and reading."""
    fmt = LibertyFormat()
    data = synthetic()
    raw = encode_liberty(data, fmt)
    return {"fmt": fmt, "data": data, "raw": raw, "R": fmt.record_bytes, "S": 4, "log": parse_liberty(raw, fmt)}


@functools.cache
def clean_ascii_log() -> dict:
    """The same log in ASCII: bytes, lines without CR LF, reading."""
    fmt = LibertyFormat(mode="ascii")
    raw = encode_liberty(clean_binary_log()["data"], fmt)
    return {"fmt": fmt, "raw": raw, "lines": raw.split(b"\r\n")[:-1], "log": parse_liberty(raw, fmt)}


@pytest.fixture
def clean() -> dict:
    return clean_binary_log()


@pytest.fixture
def clean_ascii() -> dict:
    return clean_ascii_log()


# ---------------------------------------------------------------------------------------------- rotations
angles = st.tuples(st.floats(-180, 180), st.floats(-90, 90), st.floats(-180, 180))


@settings(max_examples=200, deadline=None)
@given(angles)
def test_euler_is_scipy_intrinsic_zyx(e):
    q = _quat.euler_to_quat(np.array(e))
    ref = Rotation.from_euler("ZYX", e, degrees=True).as_quat()  # xyzw
    assert angle_between(q, np.roll(ref, 1)) < 1e-7
    assert abs(np.linalg.norm(q) - 1) < 1e-12


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1))
def test_quat_to_euler_inverts(v):
    q = np.array(v) / np.linalg.norm(v)
    e = _quat.quat_to_euler(q)
    assert -180 <= e[0] <= 180 and -90 <= e[1] <= 90 and -180 <= e[2] <= 180
    back = _quat.euler_to_quat(e)
    np.testing.assert_allclose(Rotation.from_quat(np.roll(back, -1)).as_matrix(),
                               Rotation.from_quat(np.roll(q, -1)).as_matrix(), atol=1e-6)
    if abs(e[1]) < 89:
        ref = Rotation.from_quat(np.roll(q, -1)).as_euler("ZYX", degrees=True)
        np.testing.assert_allclose((e - ref + 180.0) % 360.0 - 180.0, 0.0, atol=1e-6)  # +-180 are one angle


def test_euler_gimbal_lock():
    for el in (90.0, -90.0):
        e = _quat.quat_to_euler(_quat.euler_to_quat(np.array([30.0, el, 0.0])))
        np.testing.assert_allclose(e, [30.0, el, 0.0], atol=1e-5)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
       st.floats(0.01, 3.1), st.floats(0.0, 1.0))
def test_slerp_of_a_rotation_is_the_fractional_rotation(axis, theta, u):
    axis = np.array(axis) / np.linalg.norm(axis)
    base = Rotation.from_rotvec([0.3, -0.2, 0.5])
    q0 = np.roll(base.as_quat(), 1)
    q1 = np.roll((Rotation.from_rotvec(theta * axis) * base).as_quat(), 1)
    mid = _quat.slerp(q0, -q1 if u > 0.5 else q1, u)  # either sign of the end: the shorter arc
    ref = np.roll((Rotation.from_rotvec(u * theta * axis) * base).as_quat(), 1)
    assert angle_between(mid, ref) < 1e-7
    # The midpoint of identity -> rotation(theta) is the half-angle rotation.
    half = _quat.slerp(np.array([1.0, 0, 0, 0]), np.concatenate([[np.cos(theta / 2)], np.sin(theta / 2) * axis]), 0.5)
    np.testing.assert_allclose(half, np.concatenate([[np.cos(theta / 4)], np.sin(theta / 4) * axis]), atol=1e-12)


def test_continuous_hemisphere():
    rng = np.random.default_rng(1)
    q = np.roll(Rotation.from_rotvec(np.outer(np.linspace(0, 20, 500), [0, 0, 1])).as_quat(), 1, axis=1)
    flipped = q * rng.choice([-1.0, 1.0], size=(500, 1))
    valid = rng.random(500) > 0.2
    c = _quat.continuous(flipped, valid)
    v = c[valid]
    assert v[0, 0] >= 0 and (np.sum(v[1:] * v[:-1], axis=1) >= 0).all()
    assert np.allclose(np.abs(np.sum(c * q, axis=1)), 1.0)


# ---------------------------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("fmt", ALL_FORMATS, ids=fmt_id)
def test_round_trip(tmp_path, fmt):
    data = synthetic(stations=(1, 3, 16), n_frames=120, seed=2)
    t0 = 12.5  # the device clock need not start at 0
    t = t0 + np.arange(120) / RATE
    path = write_liberty(tmp_path / "log.liberty", data, fmt, t=t)
    assert json.loads(sidecar_path(path).read_text()) == fmt.to_dict()
    lg = read_liberty(path)
    assert lg.format == fmt and lg.format_inferred == ()
    assert lg.stations == (1, 3, 16) and lg.n_frames == 120 and lg.problems == []
    np.testing.assert_allclose(lg.t, t, atol=1e-9)
    ascii_mode = fmt.mode == "ascii"
    for s in lg.stations:
        tr = lg[s]
        assert tr.valid.all() and not tr.filled.any() and tr.present.all()
        np.testing.assert_allclose(tr.position, data[s]["position"], rtol=0,
                                   atol=(ASCII_POS_M if ascii_mode else F32_POS_M))
        ang = angle_between(tr.quaternion, data[s]["quaternion"])
        assert ang.max() < (ASCII_ANGLE[fmt.orientation] if ascii_mode else F32_ANGLE)
        np.testing.assert_allclose(np.linalg.norm(tr.quaternion, axis=1), 1.0, atol=1e-12)
        assert (np.sum(tr.quaternion[1:] * tr.quaternion[:-1], axis=1) > 0).all() and tr.quaternion[0, 0] >= 0
    assert lg.station(3) is lg[3]
    with pytest.raises(InvalidInputError, match="no station 2"):
        lg.station(2)
    # The reading writes back to the same samples.
    again = read_liberty(write_liberty(tmp_path / "again.liberty", lg, fmt, sidecar=False), fmt)
    if ascii_mode:  # rounded again to the printed decimals
        assert_same_samples(again, lg, atol=2 * ASCII_POS_M, angle=2 * ASCII_ANGLE[fmt.orientation])
    else:
        assert_same_samples(again, lg, atol=1e-12, angle=1e-7)
    np.testing.assert_allclose(again.t, lg.t, atol=1e-9)


@pytest.mark.parametrize("fmt", [f for f in ALL_FORMATS if f.units == "in"], ids=fmt_id)
def test_format_inferred_without_sidecar(tmp_path, fmt):
    data = synthetic(stations=(2, 5), n_frames=60, seed=3)
    path = write_liberty(tmp_path / "log", data, fmt, sidecar=False)
    lg = read_liberty(path)
    assert lg.format == fmt
    assert set(lg.format_inferred) == {"mode", "orientation", "clock"}
    assert lg.problems == []


def test_units_cannot_be_inferred_but_can_be_given(tmp_path):
    data = synthetic(stations=(1,), n_frames=30)
    path = write_liberty(tmp_path / "cm.liberty", data, LibertyFormat(units="cm"), sidecar=False)
    as_inches = read_liberty(path)
    as_cm = read_liberty(path, units="cm")
    np.testing.assert_allclose(as_cm[1].position, data[1]["position"], atol=F32_POS_M)
    np.testing.assert_allclose(as_inches[1].position, data[1]["position"] * INCH_M / 0.01, rtol=1e-6)


def test_explicit_format_that_contradicts_the_file(tmp_path, clean):
    with pytest.raises(LibertyFormatError, match="payload length 28"):
        parse_liberty(clean["raw"], LibertyFormat(orientation="euler"))


@settings(max_examples=25, deadline=None)
@given(st.sets(st.integers(1, 16), min_size=1, max_size=5), st.integers(2, 40), st.integers(0, 2**31),
       st.sampled_from(["binary", "ascii"]), st.sampled_from(["quaternion", "euler"]))
def test_round_trip_with_missing_samples(stations, n_frames, seed, mode, orientation):
    """Samples written as invalid (not written at all) come back invalid, every other one intact, and
    each run of absence of a station is one sensor_dropout with its first frame and length."""
    rng = np.random.default_rng(seed)
    stations = sorted(stations)
    data = synthetic(stations=stations, n_frames=n_frames, seed=seed % 1000)
    keep = rng.random((len(stations), n_frames)) > 0.3
    keep[0] = True  # one station in every frame: no frame is dropped whole
    for i, s in enumerate(stations):
        data[s]["valid"] = keep[i]
    fmt = LibertyFormat(mode=mode, orientation=orientation)
    lg = parse_liberty(encode_liberty(data, fmt), fmt)
    assert lg.stations == tuple(s for i, s in enumerate(stations) if keep[i].any())
    assert lg.n_frames == n_frames
    tol_pos = ASCII_POS_M if mode == "ascii" else F32_POS_M
    tol_ang = ASCII_ANGLE[orientation] if mode == "ascii" else F32_ANGLE
    dropouts = {(p.station, p.frame, p.count) for p in lg.problems if p.kind is ProblemKind.SENSOR_DROPOUT}
    assert {p.kind for p in lg.problems} <= {ProblemKind.SENSOR_DROPOUT}
    expected = set()
    for i, s in enumerate(stations):
        if s not in lg:
            continue
        tr = lg[s]
        assert np.array_equal(tr.valid, keep[i]) and np.array_equal(tr.present, keep[i])
        assert np.isnan(tr.position[~keep[i]]).all()
        np.testing.assert_allclose(tr.position[keep[i]], data[s]["position"][keep[i]], atol=tol_pos, rtol=0)
        assert angle_between(tr.quaternion[keep[i]], data[s]["quaternion"][keep[i]]).max() < tol_ang
        m = np.concatenate([[False], ~keep[i], [False]]).astype(int)
        starts, ends = np.flatnonzero(np.diff(m) == 1), np.flatnonzero(np.diff(m) == -1)
        expected |= {(s, int(a), int(b - a)) for a, b in zip(starts, ends, strict=True)}
    assert dropouts == expected


def test_reader_makes_quaternions_continuous(tmp_path):
    data = synthetic(stations=(1,), n_frames=300)
    rng = np.random.default_rng(4)
    data[1]["quaternion"] = data[1]["quaternion"] * rng.choice([-1.0, 1.0], size=(300, 1))
    lg = parse_liberty(encode_liberty(data))
    q = lg[1].quaternion
    assert q[0, 0] >= 0 and (np.sum(q[1:] * q[:-1], axis=1) > 0).all()


def test_writer_is_atomic_and_validates(tmp_path):
    data = synthetic(stations=(1,), n_frames=10)
    write_liberty(tmp_path / "a.liberty", data)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.liberty", "a.liberty.format.json"]
    with pytest.raises(InvalidInputError, match="station 17"):
        encode_liberty({17: data[1]})
    with pytest.raises(InvalidInputError, match=r"\(F, 3\)"):
        encode_liberty({1: {"position": np.zeros((10, 2)), "quaternion": np.zeros((10, 4))}})
    with pytest.raises(InvalidInputError, match="printable"):
        encode_liberty({1: {**data[1], "error": np.full(10, 7)}}, LibertyFormat(mode="ascii"))
    with pytest.raises(InvalidInputError, match="frames"):
        encode_liberty({1: data[1], 2: synthetic(stations=(2,), n_frames=11)[2]})


def test_ascii_fields_are_fixed_width():
    raw = encode_liberty(synthetic(stations=(1, 12), n_frames=5), LibertyFormat(mode="ascii"))
    lines = raw.split(b"\r\n")[:-1]
    assert raw.endswith(b"\r\n") and len({len(x) for x in lines}) == 1
    assert lines[0][:4] == b" 1C " and lines[1][:4] == b"12C "
    width = int(ASCII_QUATERNION_FORMAT[1])
    assert len(lines[0]) == 4 + 3 * 8 + 4 * width + 10 + 7  # header, 8 fields, 7 separating spaces


# ---------------------------------------------------------------------------------------------- damage
def check_intact(lg, clean, skip=(), frames=None):
    assert_same_samples(lg, clean["log"], skip=skip, frames=frames)


def test_clean_file_through_the_scanner(clean):
    """One garbage byte in front forces the scanning path: the same samples, one resync at byte 0."""
    lg = parse_liberty(b"\x00" + clean["raw"], clean["fmt"])
    assert kinds(lg) == ["resync"] and lg.problems[0].offset == 0 and lg.problems[0].count == 1
    check_intact(lg, clean)


def test_truncated_at_end(clean):
    R, raw = clean["R"], clean["raw"]
    n = len(raw) // R
    lg = parse_liberty(raw[:-13], clean["fmt"])
    d, p = lg.problems  # in file order: the dropout at the start of the last frame
    assert p.kind is ProblemKind.TRUNCATED_RECORD and p.offset == (n - 1) * R and p.station == 4
    assert d.kind is ProblemKind.SENSOR_DROPOUT and (d.station, d.frame, d.count) == (4, 199, 1)
    assert not lg[4].valid[-1]
    check_intact(lg, clean, skip={(4, 199)})


def test_header_truncated_at_end(clean):
    lg = parse_liberty(clean["raw"] + b"LY\x01", clean["fmt"])
    assert kinds(lg) == ["truncated_record"] and lg.problems[0].offset == len(clean["raw"])
    check_intact(lg, clean)


def test_truncated_mid_file(clean):
    R, raw = clean["R"], clean["raw"]
    k = 301  # frame 75, station 2
    lg = parse_liberty(raw[:k * R + 17] + raw[(k + 1) * R:], clean["fmt"])
    trunc = lg.problems_of("truncated_record")
    assert len(trunc) == 1 and trunc[0].offset == k * R and trunc[0].station == 2 and trunc[0].frame == 75
    drop = lg.problems_of("sensor_dropout")
    assert [(p.station, p.frame, p.count) for p in drop] == [(2, 75, 1)]
    assert not lg[2].valid[75] and lg.n_frames == 200
    check_intact(lg, clean, skip={(2, 75)})


def test_two_truncated_records_in_a_row(clean):
    R, raw = clean["R"], clean["raw"]
    lg = parse_liberty(raw[:10 * R + 20] + raw[11 * R:11 * R + 30] + raw[12 * R:], clean["fmt"])
    trunc = lg.problems_of("truncated_record")
    assert [p.offset for p in trunc] == [10 * R, 10 * R + 20]
    check_intact(lg, clean, skip={(3, 2), (4, 2)})


@pytest.mark.parametrize("garbage", [bytes(range(100, 123)), b"xxLY\x02A\x00\x00\x20\x00" + bytes(13), b"\x4c" * 57],
                         ids=["plain", "fake-header", "L-run"])
def test_resync_after_garbage(clean, garbage):
    R, raw = clean["R"], clean["raw"]
    k = 123
    lg = parse_liberty(raw[:k * R] + garbage + raw[k * R:], clean["fmt"])
    assert lg.problems, "garbage not reported"
    assert all(k * R <= p.offset < k * R + len(garbage) for p in lg.problems)
    assert {p.kind for p in lg.problems} <= {ProblemKind.RESYNC, ProblemKind.TRUNCATED_RECORD}
    assert sum(p.count for p in lg.problems if p.kind is ProblemKind.RESYNC) <= len(garbage)
    assert lg.problems[0].frame == k // 4
    check_intact(lg, clean)
    assert lg.n_frames == 200


def test_fake_header_inside_a_payload(clean):
    """A payload whose bytes look like a record header does not break the record around it."""
    data = {s: {k: v.copy() for k, v in d.items()} for s, d in clean["data"].items()}
    fake = np.frombuffer(b"LY\x01A\x00\x00\x20\x00", "<f4").astype(np.float64)  # position x, y [in]
    data[2]["position"][40, :2] = fake * INCH_M
    raw = encode_liberty(data)
    assert raw.count(b"LY\x01A\x00\x00\x20\x00") == 1
    for damaged in (raw, b"\x00" + raw, raw[:161 * 40 + 40] + b"junk" * 3 + raw[161 * 40 + 40:]):
        lg = parse_liberty(damaged, clean["fmt"])
        assert lg[2].valid[40] and lg.n_records == 800
        np.testing.assert_allclose(lg[2].position[40, :2], fake * INCH_M, rtol=1e-6)


def test_nan_saturated_bad_quaternion(clean):
    data = {s: {k: v.copy() for k, v in d.items()} for s, d in clean["data"].items()}
    data[1]["position"][10, 1] = np.nan
    data[3]["quaternion"][20] *= np.nan
    data[2]["position"][30:33] = [0.0, 0.0, MAX_RANGE_M * 1.5]
    data[4]["quaternion"][40] *= 1.5
    raw = encode_liberty(data)
    R = clean["R"]
    lg = parse_liberty(raw)
    got = {(p.kind.value, p.station, p.frame, p.count, p.offset) for p in lg.problems}
    assert got == {("nan", 1, 10, 1, (10 * 4 + 0) * R), ("nan", 3, 20, 1, (20 * 4 + 2) * R),
                   ("saturated", 2, 30, 3, (30 * 4 + 1) * R), ("bad_orientation", 4, 40, 1, (40 * 4 + 3) * R)}
    bad = {(1, 10), (3, 20), (2, 30), (2, 31), (2, 32), (4, 40)}
    for s, f in bad:
        assert not lg[s].valid[f] and lg[s].present[f] and np.isnan(lg[s].position[f]).all()
    check_intact(lg, clean, skip=bad)


def test_euler_out_of_range(clean):
    fmt = LibertyFormat(orientation="euler")
    raw = bytearray(encode_liberty(clean["data"], fmt))
    R = fmt.record_bytes
    k = 17
    raw[k * R + 8 + 16:k * R + 8 + 20] = np.float32(95.0).tobytes()  # elevation beyond 90 deg
    lg = parse_liberty(bytes(raw), fmt)
    assert kinds(lg) == ["bad_orientation"] and lg.problems[0].offset == k * R


def test_nan_bytes_in_place(clean):
    R = clean["R"]
    raw = bytearray(clean["raw"])
    k = 77
    raw[k * R + 12:k * R + 16] = np.float32(np.nan).tobytes()  # position y
    lg = parse_liberty(bytes(raw), clean["fmt"])
    assert [(p.kind.value, p.offset, p.station, p.frame) for p in lg.problems] == [("nan", k * R, 2, 19)]
    check_intact(lg, clean, skip={(2, 19)})


@pytest.mark.parametrize("clock", ["timestamp", "frame_count"])
def test_dropped_frames(clean, clock):
    fmt = LibertyFormat(clock=clock)
    raw = encode_liberty(clean["data"], fmt)
    R, S = clean["R"], clean["S"]
    lg = parse_liberty(raw[:50 * S * R] + raw[53 * S * R:], fmt)
    (p,) = lg.problems
    assert p.kind is ProblemKind.DROPPED_FRAMES and (p.frame, p.count, p.offset) == (50, 3, 50 * S * R)
    assert lg.n_frames == 200
    np.testing.assert_allclose(lg.t, clean["log"].t, atol=1e-12)
    assert (lg.clock[50:53] == -1).all()
    for s in lg.stations:
        assert not lg[s].valid[50:53].any()
    check_intact(lg, clean, skip={(s, f) for s in range(1, 5) for f in (50, 51, 52)})


def test_sensor_vanishes(clean):
    data = {s: dict(d) for s, d in clean["data"].items()}
    valid = np.ones(200, bool)
    valid[100:150] = False
    data[2]["valid"] = valid
    raw = encode_liberty(data)
    lg = parse_liberty(raw)
    (p,) = lg.problems
    assert p.kind is ProblemKind.SENSOR_DROPOUT and (p.station, p.frame, p.count) == (2, 100, 50)
    assert p.offset == 100 * 4 * clean["R"]  # where frame 100 starts
    assert lg.n_frames == 200 and not lg[2].valid[100:150].any() and not lg[2].present[100:150].any()
    check_intact(lg, clean, skip={(2, f) for f in range(100, 150)})


def test_timestamp_wrap(clean):
    t0 = (2**32 - 100) / 1000.0  # 100 ms before the uint32 millisecond clock wraps
    t = t0 + np.arange(200) / RATE
    lg = parse_liberty(encode_liberty(clean["data"], t=t))
    (p,) = lg.problems
    k = int(np.argmax(np.rint(t * 1000) >= 2**32))
    assert p.kind is ProblemKind.TIMESTAMP_WRAP and p.frame == k and p.offset == k * 4 * clean["R"]
    np.testing.assert_allclose(lg.t, t, atol=1e-3)
    assert (np.diff(lg.clock) > 0).all() and lg.clock[-1] > 2**32
    check_intact(lg, clean)


@pytest.mark.parametrize("shift_s", [-5.0, -1.5 / RATE, 100.0], ids=["back", "back-small", "far-forward"])
def test_timestamp_jump(clean, shift_s):
    t = np.arange(200) / RATE + 10.0
    t[120:] += shift_s
    lg = parse_liberty(encode_liberty(clean["data"], t=t))
    (p,) = lg.problems
    assert p.kind is ProblemKind.TIMESTAMP_JUMP and p.frame == 120 and p.offset == 120 * 4 * clean["R"]
    assert lg.n_frames == 200  # the frame axis continues
    check_intact(lg, clean)


def test_error_flag(clean):
    data = {s: dict(d) for s, d in clean["data"].items()}
    err = np.zeros(200, np.uint8)
    err[10:13] = ord("E")
    data[3]["error"] = err
    for mode in ("binary", "ascii"):
        fmt = LibertyFormat(mode=mode)
        raw = encode_liberty(data, fmt)
        lg = parse_liberty(raw, fmt)
        (p,) = lg.problems
        assert p.kind is ProblemKind.ERROR_FLAG and (p.station, p.frame, p.count) == (3, 10, 3)
        assert not lg[3].valid[10:13].any() and (lg[3].error[10:13] == ord("E")).all()
        kept = parse_liberty(raw, fmt, flagged_valid=True)
        assert kept[3].valid.all()
        np.testing.assert_allclose(kept[3].position[10:13], data[3]["position"][10:13],
                                   atol=ASCII_POS_M if mode == "ascii" else F32_POS_M)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(4, 195), st.sampled_from(["garbage", "cut", "delete"]), st.integers(1, 39),
                          st.booleans()), min_size=1, max_size=6),
       st.sampled_from(["binary", "ascii"]))
def test_random_damage_loses_nothing_valid(sites, mode):
    """Garbage before a record, a record cut short, a record deleted, at random places (apart, the first
    frame intact): every untouched record is read back at its frame with its values, every damage site
    is reported at its place in the damaged file."""
    clean = clean_binary_log()
    src = clean if mode == "binary" else clean_ascii_log()
    if mode == "binary":
        R = clean["R"]
        units = [src["raw"][i * R:(i + 1) * R] for i in range(len(src["raw"]) // R)]
    else:
        units = [x + b"\r\n" for x in src["lines"]]
    chosen: dict[int, tuple[str, int, bool]] = {}
    for k, op, size, fake in sites:
        if all(abs(k - j) >= 3 for j in chosen):
            chosen[k] = (op, size, fake)
    parts, spans, touched = [], [], set()
    pos = 0
    for i, u in enumerate(units):
        if i in chosen:
            op, size, fake = chosen[i]
            if op == "garbage":
                g = bytes((size * 7 + j * 13) % 256 for j in range(size)).replace(b"LY", b"L!").replace(b"\n", b"!")
                if fake and mode == "binary":
                    g = (g + b"LY\x02A\x00\x00\x20\x00")[-min(len(g) + 8, 30):]  # a header cut by the next record
                parts.append(g)
                spans.append((op, pos, pos + len(g)))
                pos += len(g)
            elif op == "cut":
                cut = u[:max(1, min(size, len(u) - 3))] + (b"\r\n" if mode == "ascii" else b"")
                parts.append(cut)
                spans.append((op, pos, pos + len(cut)))
                pos += len(cut)
                touched.add(i)
                continue
            else:
                touched.add(i)
                spans.append((op, pos, pos))
                continue
        parts.append(u)
        pos += len(u)
    lg = parse_liberty(b"".join(parts), src["fmt"])
    assert lg.n_frames == 200
    skip = {(i % 4 + 1, i // 4) for i in touched}
    tol = (1e-12, 1e-7)
    assert_same_samples(lg, src["log"], skip=skip, atol=tol[0], angle=tol[1])
    for s, f in skip:
        assert not lg[s].valid[f]
    for op, a, b in spans:
        if op == "delete":
            assert any(p.kind is ProblemKind.SENSOR_DROPOUT and p.offset <= a for p in lg.problems)
        else:
            assert any(a <= p.offset < b for p in lg.problems
                       if p.kind in (ProblemKind.RESYNC, ProblemKind.TRUNCATED_RECORD)), (op, a, b, lg.problems)
    for p in lg.problems:  # nothing reported away from the damage
        if p.kind in (ProblemKind.RESYNC, ProblemKind.TRUNCATED_RECORD):
            assert any(a <= p.offset < b for op, a, b in spans if op != "delete")
        else:
            assert p.kind is ProblemKind.SENSOR_DROPOUT


def ascii_join(lines):
    return b"".join(x + b"\r\n" for x in lines)


def test_ascii_damage(clean_ascii):
    fmt, lines, ref = clean_ascii["fmt"], clean_ascii["lines"], clean_ascii["log"]
    width = len(lines[0]) + 2

    def same(lg, skip=()):
        assert_same_samples(lg, ref, atol=1e-12, angle=1e-7, skip=skip)

    # A garbage line and a blank line between records.
    lg = parse_liberty(ascii_join(lines[:100] + [b"\x00\x17garbage here", b""] + lines[100:]), fmt)
    (p,) = lg.problems
    assert p.kind is ProblemKind.RESYNC and p.line == 101 and p.offset == 100 * width
    same(lg)
    # A record cut short in the middle of the file (its line end survives).
    lg = parse_liberty(ascii_join(lines[:57] + [lines[57][:30]] + lines[58:]), fmt)
    trunc = lg.problems_of("truncated_record")
    assert [(p.line, p.station, p.offset) for p in trunc] == [(58, 2, 57 * width)]
    assert [(p.station, p.frame) for p in lg.problems_of("sensor_dropout")] == [(2, 14)]
    same(lg, skip={(2, 14)})
    # A record cut by the end of the file (no line end).
    lg = parse_liberty(ascii_join(lines[:-1]) + lines[-1][:50], fmt)
    assert [(p.kind.value, p.line) for p in lg.problems] == [("sensor_dropout", 797), ("truncated_record", 800)]
    same(lg, skip={(4, 199)})
    # Two records run together (a lost line end): both read.
    lg = parse_liberty(ascii_join(lines[:9] + [lines[9] + lines[10]] + lines[11:]), fmt)
    assert lg.problems == []
    same(lg)
    # Garbage, or a record cut short, in front of a record on its line.
    lg = parse_liberty(ascii_join(lines[:9] + [b"#?" + lines[9], lines[10][:20] + lines[11]] + lines[12:]), fmt)
    assert [(p.kind.value, p.line, p.offset) for p in lg.problems if p.kind is not ProblemKind.SENSOR_DROPOUT] == \
        [("resync", 10, 9 * width), ("truncated_record", 11, 10 * width + 2)]
    same(lg, skip={(3, 2)})
    # A non-numeric and a NaN field.
    bad = lines[200].replace(b".", b",", 1)
    nan = lines[201][:4] + b"     nan" + lines[201][12:]
    lg = parse_liberty(ascii_join(lines[:200] + [bad, nan] + lines[202:]), fmt)
    assert sorted((p.kind.value, p.line) for p in lg.problems if p.kind is not ProblemKind.SENSOR_DROPOUT) == \
        [("nan", 202), ("resync", 201)]
    same(lg, skip={(1, 50), (2, 50)})


# ---------------------------------------------------------------------------------------------- gaps
def constant_motion(n_frames=120):
    """Station 1 moves at constant velocity and turns at a constant rate about a fixed axis: linear
    interpolation and SLERP reproduce it exactly."""
    t = np.arange(n_frames) / RATE
    pos = np.array([0.1, -0.2, 0.3]) + np.outer(t, [0.5, 0.25, -0.1])
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    rot = Rotation.from_rotvec(np.outer(3.0 * t, axis)) * Rotation.from_rotvec([0.2, 0.1, 0.0])
    return {1: {"position": pos, "quaternion": np.roll(rot.as_quat(), 1, axis=1)},
            2: {"position": pos[::-1].copy(), "quaternion": np.tile([1.0, 0, 0, 0], (n_frames, 1))}}


def test_fill_gaps_interpolates(tmp_path):
    data = constant_motion()
    valid = np.ones(120, bool)
    valid[50:60] = False
    valid[[5, 7]] = False
    valid[115:] = False  # at the end: cannot be interpolated, stays invalid
    data[1]["valid"] = valid
    path = write_liberty(tmp_path / "gap.liberty", data)
    lg = read_liberty(path, fill_gaps=10 / RATE)
    tr = lg[1]
    filled = np.zeros(120, bool)
    filled[50:60] = filled[[5, 7]] = True
    assert np.array_equal(tr.filled, filled) and tr.valid[:115].all() and not tr.valid[115:].any()
    np.testing.assert_allclose(tr.position[:115], data[1]["position"][:115], atol=F32_POS_M)
    assert angle_between(tr.quaternion[:115], data[1]["quaternion"][:115]).max() < F32_ANGLE
    assert not lg[2].filled.any()
    assert lg.problems_of("sensor_dropout")  # the file's problems stay reported


def test_fill_gaps_refuses_long_gaps(tmp_path):
    data = constant_motion()
    valid = np.ones(120, bool)
    valid[40:64] = False  # 24 frames = 0.1 s
    data[1]["valid"] = valid
    raw = encode_liberty(data)
    with pytest.raises(LibertyGapError, match=r"station 1 .*0\.1 s .*frame 40 .*fill_gaps = 0\.05") as exc:
        parse_liberty(raw, fill_gaps=0.05)
    assert exc.value.gaps == [(1, 40, pytest.approx(40 / RATE), pytest.approx(0.1))]
    assert isinstance(exc.value, InvalidInputError)
    assert parse_liberty(raw, fill_gaps=0.1)[1].filled.sum() == 24
    with pytest.raises(InvalidInputError, match="fill_gaps"):
        parse_liberty(raw, fill_gaps=-1.0)


# ---------------------------------------------------------------------------------------------- bad files
def test_empty_and_garbage_files(tmp_path):
    empty = tmp_path / "empty.liberty"
    empty.write_bytes(b"")
    with pytest.raises(LibertyFormatError, match="empty"):
        read_liberty(empty)
    rng = np.random.default_rng(5)
    noise = rng.integers(0, 256, 4000, dtype=np.uint8).tobytes().replace(b"LY", b"LZ")
    with pytest.raises(LibertyFormatError, match="neither binary"):
        parse_liberty(noise)
    with pytest.raises(LibertyFormatError, match="no valid LY record"):
        parse_liberty(noise, LibertyFormat())
    with pytest.raises(LibertyFormatError, match="no ASCII Liberty record|no complete"):
        parse_liberty(b"hello\r\nworld\r\n", LibertyFormat(mode="ascii"))
    with pytest.raises(LibertyFormatError, match="no complete binary"):
        parse_liberty(b"LY\x01C\x00\x00\x20\x00" + bytes(10))  # one header, cut short


def test_strict_and_bad_sidecar(tmp_path, clean):
    with pytest.raises(LibertyFormatError, match="1 resync"):
        parse_liberty(b"\x00" + clean["raw"], strict=True)
    assert parse_liberty(clean["raw"], strict=True).problems == []
    path = write_liberty(tmp_path / "x.liberty", clean["data"])
    sidecar_path(path).write_text('{"mode": "morse"}')
    with pytest.raises(LibertyFormatError, match="morse"):
        read_liberty(path)
    assert read_liberty(path, LibertyFormat()).n_frames == 200
