"""The SDH over CAN (ids 42/43), the bus configuration, fault injection and .blf recording.

Protocol facts are checked on the frames themselves (ids, 8-byte chunks, CR LF, degrees on the wire);
motion against closed forms on a manual clock, so nothing depends on how fast the machine is: the mock
computes its axes from the clock at the moment it serves a command, and the clock moves only when a
test advances it. Every test opens its buses on its own virtual channel and checks that no bus and no
serving thread outlives it.
"""

from __future__ import annotations

import importlib
import math
import uuid

import can
import can.interfaces.virtual
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import ConfigError, InvalidInputError
from hil.can import _motion
from hil.can.bus import BusConfig, open_bus
from hil.can.clock import ManualClock
from hil.can.errors import BusOffError, HilCanError, JointLimitError, ReplyTimeoutError, SdhFirmwareError, SdhParseError
from hil.can.faults import FaultConfig, FaultyBus
from hil.can.log import read_log, record, tap
from hil.can.sdh import (
    EOL,
    FRAME_BYTES,
    FROM_HAND_ID,
    NUM_AXES,
    NUM_TEMPERATURES,
    TO_HAND_ID,
    WIRE_JOINTS,
    WIRE_RESOLUTION_DEG,
    AxisState,
    Controller,
    LineAssembler,
    MockSdh,
    MockSdhConfig,
    SdhClient,
    SdhClientConfig,
    frames_for_line,
    parse_values,
)

#: Radians the wire's 3 decimals of a degree can change a value by (plus the 4-decimal command rounding).
RAD_TOL = math.radians(2 * WIRE_RESOLUTION_DEG)
#: Reported durations are rounded up to 1 ms.
DURATION_TOL = 1e-3
#: A fast client timeout for tests where no reply comes [s].
SHORT_TIMEOUT = 0.05
#: Threads of ours (and python-can's notifier) that must not outlive a test.

SDH = robots.load("schunk_sdh")
NAMES = tuple(SDH.actuated)
LOWER, UPPER = np.asarray(SDH.lower, dtype=float), np.asarray(SDH.upper, dtype=float)
VMAX, AMAX = np.asarray(SDH.velocity, dtype=float), np.asarray(SDH.acceleration, dtype=float)


@pytest.fixture(autouse=True)
def no_leaks(no_can_leaks):
    """Every test here runs under the shared leak check (tests/conftest.py)."""


@pytest.fixture
def cfg() -> BusConfig:
    """A virtual bus on a channel of its own (no crosstalk between tests)."""
    return BusConfig(channel=f"test-sdh-{uuid.uuid4().hex}")


@pytest.fixture
def clock() -> ManualClock:
    return ManualClock(100.0)


def wire_degrees(q: np.ndarray) -> list[float]:
    """Model-order radians -> SDH axis order degrees."""
    return [math.degrees(q[NAMES.index(n)]) for n in WIRE_JOINTS]


# ---------------------------------------------------------------------------------------------- bus
def test_bus_config_is_explicit_validated_and_logged(cfg, caplog):
    with pytest.raises(ConfigError, match="socketcan"):
        BusConfig(interface="no-such-interface")
    with pytest.raises(ConfigError, match="valid: bitrate"):
        BusConfig.from_dict({"interface": "virtual", "speed": 1})
    with pytest.raises(ConfigError, match="bitrate"):
        BusConfig(bitrate=2_000_000)
    real = BusConfig.from_dict({"interface": "socketcan", "channel": "can0", "bitrate": 500000,
                                "options": {"fd": False}})
    assert real.bus_kwargs() == {"interface": "socketcan", "channel": "can0", "bitrate": 500000,
                                 "receive_own_messages": False, "fd": False}
    assert BusConfig.from_dict(real.to_dict()) == real
    assert BusConfig().interface == "virtual"
    caplog.set_level("INFO", logger="hil.can.bus")
    with pytest.raises(RuntimeError, match="boom"), open_bus(cfg):
        raise RuntimeError("boom")
    assert cfg.channel not in can.interfaces.virtual.channels  # shut down on the error path too
    assert f"'channel': '{cfg.channel}'" in caplog.text and "shut down" in caplog.text


def test_virtual_buses_on_one_channel_see_each_other_but_not_themselves(cfg):
    with open_bus(cfg) as a, open_bus(cfg) as b, open_bus(BusConfig(channel=cfg.channel + "-other")) as c:
        a.send(can.Message(arbitration_id=0x123, data=b"\x01\x02", is_extended_id=False))
        got = b.recv(timeout=1.0)
        assert got is not None and got.arbitration_id == 0x123 and bytes(got.data) == b"\x01\x02"
        assert a.recv(timeout=0.0) is None and c.recv(timeout=0.0) is None


# ---------------------------------------------------------------------------------------------- wire
@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126), max_size=120))
def test_a_line_is_cut_into_8_byte_frames_ending_in_cr_lf(text):
    frames = frames_for_line(text, TO_HAND_ID)
    data = b"".join(bytes(f.data) for f in frames)
    assert data == text.encode() + b"\r\n"
    assert len(frames) == math.ceil((len(text) + 2) / FRAME_BYTES)
    assert all(f.arbitration_id == 42 and not f.is_extended_id for f in frames)
    assert all(len(f.data) == FRAME_BYTES for f in frames[:-1]) and 1 <= len(frames[-1].data) <= FRAME_BYTES


@settings(max_examples=200, deadline=None)
@given(st.lists(st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126), max_size=40), max_size=6),
       st.lists(st.integers(1, 8), min_size=1, max_size=20))
def test_lines_are_reassembled_across_any_frame_boundaries(lines, sizes):
    stream = b"".join(line.encode() + EOL for line in lines)
    assembler, out, i, k = LineAssembler(), [], 0, 0
    while i < len(stream):  # cut the stream into chunks of the drawn sizes: CR and LF often split apart
        n = sizes[k % len(sizes)]
        out += assembler.feed(stream[i:i + n])
        i, k = i + n, k + 1
    assert out == lines and assembler.pending == b""


def test_frames_for_line_refuses_what_is_not_one_ascii_line():
    with pytest.raises(InvalidInputError, match="ASCII"):
        frames_for_line("p=1°", TO_HAND_ID)
    with pytest.raises(InvalidInputError, match="one line"):
        frames_for_line("pos\r\nstop", TO_HAND_ID)


@pytest.mark.parametrize("line", ["POS=1,2,3,4,5,6", "POS=1,2,3,4,5,6,7,8", "P=1,2,3,4,5,6,7", "POS=1,2,x,4,5,6,7",
                                  "POS=", "POS=1,,3,4,5,6,7", "POS=nan,2,3,4,5,6,7", "pos=1,2,3,4,5,6,7"])
def test_malformed_replies_do_not_parse(line):
    with pytest.raises(SdhParseError, match="POS|pos"):
        parse_values(line, "pos", NUM_AXES)


def test_well_formed_replies_parse():
    assert parse_values("POS=1,-2.5,+3.,.5,1e1,0,90.000", "pos", 7) == [1, -2.5, 3, 0.5, 10, 0, 90]
    assert parse_values("P(3)=-12.250", "p", axis=3) == [-12.25]
    with pytest.raises(SdhParseError):
        parse_values("P(4)=1", "p", axis=3)


# ---------------------------------------------------------------------------------------------- SDH
def test_radians_in_the_api_degrees_on_the_wire(cfg, clock):
    q = np.array([0.5, -0.3, 0.2, 0.4, -0.6, 0.1, 1.0])  # model order
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        stored = sdh.set_targets(q)
        sent = mock.lines[-1]
        assert sent.startswith("p=")
        assert np.allclose([float(x) for x in sent[2:].split(",")], wire_degrees(q), atol=1e-4)
        np.testing.assert_allclose(stored, q, atol=RAD_TOL)
        np.testing.assert_allclose(sdh.targets(), q, atol=RAD_TOL)
        # the knuckle is SDH axis 0, the thumb axes 3-4: reading one axis uses its SDH index
        assert WIRE_JOINTS[0] == "sdh_knuckle_joint" and WIRE_JOINTS[3] == "sdh_thumb_proximal_joint"
        assert sdh.position("sdh_thumb_proximal_joint") == pytest.approx(mock.positions()[NAMES.index(
            "sdh_thumb_proximal_joint")], abs=RAD_TOL)
        assert mock.lines[-1] == "pos(3)"
        np.testing.assert_allclose(sdh.velocity_limits(), VMAX, atol=RAD_TOL)
        np.testing.assert_allclose(sdh.acceleration_limits(), AMAX, atol=RAD_TOL)


def test_move_lasts_the_closed_form_duration_at_the_commanded_velocity(cfg, clock):
    v, a = np.full(7, 0.5), np.full(7, 1.5)  # [rad/s], [rad/s^2]
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        q0 = sdh.positions()
        q1 = np.clip(q0 + np.array([0.3, 0.9, -0.5, 0.2, 0.1, -0.05, 0.0]), LOWER, UPPER)
        sdh.set_velocities(v)
        sdh.set_accelerations(a)
        t0 = clock()
        duration = sdh.move_to(q1)
        d = np.abs(q1 - q0)
        slow = int(np.argmax(d))
        expected = d[slow] / v[slow] + v[slow] / a[slow]  # trapezoid: cruise reached (d > v^2 / a)
        assert d[slow] > v[slow] ** 2 / a[slow]
        assert expected - 1e-6 <= duration <= expected + DURATION_TOL
        clock.set(t0 + expected / 2)  # mid-move: the slowest axis cruises at the commanded velocity
        assert abs(sdh.velocities()[slow]) == pytest.approx(v[slow], abs=RAD_TOL)
        states = sdh.state()
        assert all(states[k] == AxisState.POSITIONING for k in np.flatnonzero(d > 0))
        clock.set(t0 + expected - 0.01)  # all axes still moving just before the end: they finish together
        assert all(sdh.state()[k] == AxisState.POSITIONING for k in np.flatnonzero(d > 0))
        clock.set(t0 + duration)
        np.testing.assert_allclose(sdh.positions(), q1, atol=RAD_TOL)
        np.testing.assert_allclose(mock.positions(), q1, atol=RAD_TOL)  # q1 as sent: 4 decimals of a degree
        assert set(sdh.state()) == {AxisState.IDLE}
        np.testing.assert_allclose(sdh.velocities(), 0.0, atol=RAD_TOL)


def test_move_from_rest_is_a_trapezoid_whatever_the_distance():
    for dist in (0.1, 1.0, 10.0, 90.0):  # [deg] triangular below v^2/a = 16 deg, trapezoidal above
        m = _motion.plan_move(0.0, 0.0, dist, 40.0, 100.0)
        expected = dist / 40 + 40 / 100 if dist >= 40 ** 2 / 100 else 2 * math.sqrt(dist / 100)
        assert m.end == pytest.approx(expected, rel=1e-12)
        ts = np.linspace(0, m.end, 101)
        p = np.array([m.state(t)[0] for t in ts])
        v = np.array([m.state(t)[1] for t in ts])
        assert np.all(np.diff(p) >= -1e-12) and np.all(v <= 40 + 1e-9) and m.state(m.end) == (dist, 0.0)
        # stretched to a longer duration (how the SDH synchronises its axes): still exact
        assert _motion.plan_move(0.0, 0.0, dist, 40.0, 100.0, duration=2 * expected).end == pytest.approx(
            2 * expected, rel=1e-12)


def test_a_target_beyond_a_limit_is_refused_before_anything_is_sent(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        q = sdh.positions()
        bad = q.copy()
        bad[NAMES.index("sdh_knuckle_joint")] = -0.2  # the knuckle's range is [0, pi/2]
        sent = len(mock.lines)
        with pytest.raises(JointLimitError, match=r"sdh_knuckle_joint \(SDH axis 0\) = -0.2 rad .*\[0, 1.5708\] rad"):
            sdh.set_targets(bad)
        with pytest.raises(InvalidInputError, match="shape"):
            sdh.set_targets(q[:6])
        fast = VMAX / 2
        fast[NAMES.index("sdh_finger1_proximal_joint")] = 2.0 * VMAX[1]
        with pytest.raises(JointLimitError, match=r"velocity for sdh_finger1_proximal_joint \(SDH axis 1\) = 1.39626 "
                                                  r"rad/s \(80 deg/s\) is outside its range \[0, 0.698132\] rad/s"):
            sdh.set_velocities(fast)
        assert len(mock.lines) == sent
        # the hand refuses it too (E24 = E_RANGE_ERROR), and nothing moves
        with pytest.raises(SdhFirmwareError, match="E_RANGE_ERROR") as err:
            sdh.command("p=-20,0,0,0,0,0,0")
        assert err.value.code == 24
        np.testing.assert_allclose(sdh.targets(), mock.positions(), atol=RAD_TOL)


def test_stop_brakes_to_rest_without_a_jump(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        q0 = sdh.positions()
        q1 = np.clip(q0 + 0.8, LOWER, UPPER)
        duration = sdh.move_to(q1)
        clock.advance(duration / 2)
        before, vel = mock.positions(), mock.velocities()
        sdh.stop()
        np.testing.assert_allclose(mock.positions(), before, atol=1e-12)  # continuous at the stop
        clock.advance(float(np.max(np.abs(vel) / AMAX)) + 1e-6)  # braking at the acceleration limit
        held = mock.positions()
        assert np.all(np.abs(held - q1) > 1e-3) and set(sdh.state()) == {AxisState.IDLE}
        clock.advance(5.0)
        np.testing.assert_allclose(mock.positions(), held, atol=1e-12)
        # braking distance v^2 / 2a of each axis, exactly
        np.testing.assert_allclose(np.abs(held - before), vel ** 2 / (2 * AMAX), atol=1e-9)


def test_single_axis_target_and_identification(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        k = NAMES.index("sdh_finger2_distal_joint")  # SDH axis 6
        assert sdh.set_target(k, 0.25) == pytest.approx(0.25, abs=RAD_TOL)
        assert mock.lines[-1].startswith("p(6)=")
        assert sdh.targets()[k] == pytest.approx(0.25, abs=RAD_TOL)
        assert sdh.num_axes() == NUM_AXES and sdh.version() == "0.0.3.1"
        assert sdh.hand_id() == "0" and sdh.serial_number() == "0"
        assert sdh.temperatures().shape == (NUM_TEMPERATURES,)
        sdh.move()
        assert sdh.debug_lines and sdh.debug_lines[-1].startswith("@max distance=")


def test_the_hand_starts_powered_off_and_powered_off_axes_stay(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, \
            SdhClient(cb, SdhClientConfig(power_on_enter=False)) as sdh:
        assert set(sdh.state()) == {AxisState.DISABLED} and not sdh.powered().any()
        sdh.set_targets(np.clip(sdh.positions() + 0.3, LOWER, UPPER))
        with pytest.raises(SdhFirmwareError, match="E_AXIS_DISABLED"):
            sdh.move()
        flags = np.ones(7, dtype=bool)
        flags[0] = False
        assert (sdh.power(flags) == flags).all()
        q0 = mock.positions()
        clock.advance(sdh.move() + 0.1)
        q = mock.positions()
        assert q[0] == q0[0] and np.all(np.abs(q[1:] - q0[1:]) > 0.1)


def test_velocity_controller_moves_at_signed_velocities_and_stops_at_limits(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb, clock=clock) as mock, SdhClient(cb) as sdh:
        assert sdh.set_controller(Controller.VELOCITY) == Controller.VELOCITY
        q0 = mock.positions()
        qd = np.array([0.0, 0.3, -0.2, 0.0, 0.0, 0.0, -0.5])
        sdh.set_velocities(qd)
        clock.advance(0.5)
        np.testing.assert_allclose(mock.positions(), q0 + 0.5 * qd, atol=RAD_TOL)
        assert sdh.state()[1] == AxisState.SPEED_MODE and sdh.state()[0] == AxisState.IDLE
        clock.advance(20.0)  # long enough for every moving axis to reach its limit
        q = sdh.positions()
        for k in np.flatnonzero(qd):
            assert q[k] == pytest.approx(UPPER[k] if qd[k] > 0 else LOWER[k], abs=RAD_TOL)
            assert sdh.state()[k] == AxisState.LIMITS_REACHED
        with pytest.raises(SdhFirmwareError, match="E_CMD_FAILED"):
            sdh.move()  # m is for the pose controller
        sdh.set_controller(Controller.VELOCITY_ACCELERATION)
        q0 = mock.positions()
        sdh.set_velocities(np.array([0.0, -0.3, 0, 0, 0, 0, 0]))
        ramp = 0.3 / AMAX[1]  # ramped at the target acceleration
        clock.advance(ramp)
        assert mock.positions()[1] == pytest.approx(q0[1] - 0.5 * 0.3 * ramp, abs=RAD_TOL)
        assert mock.velocities()[1] == pytest.approx(-0.3, abs=RAD_TOL)


def test_no_hand_on_the_bus_times_out_with_a_clear_error(cfg):
    with open_bus(cfg) as cb:
        sdh = SdhClient(cb, SdhClientConfig(timeout=SHORT_TIMEOUT, retries=1))
        with pytest.raises(ReplyTimeoutError, match=r"no reply from the SDH to 'ver' .* CAN id 43 .*2 attempts"):
            sdh.__enter__()
        assert sdh.stats.timeouts == 2 and sdh.stats.retries == 1


class GarblingSdh(MockSdh):
    """A hand whose pos replies miss a value (as a lost frame in a reply would leave them)."""

    def handle(self, line):
        replies = super().handle(line)
        if line == "pos":
            return [replies[0].rsplit(",", 1)[0]]
        return replies


def test_a_malformed_reply_raises_a_parse_error_after_the_retries(cfg, clock):
    with open_bus(cfg) as hb, open_bus(cfg) as cb, GarblingSdh(hb, clock=clock), \
            SdhClient(cb, SdhClientConfig(retries=2)) as sdh:
        with pytest.raises(SdhParseError, match=r"6 values, expected 7 \(after 3 attempts\)"):
            sdh.positions()
        assert sdh.stats.parse_errors == 3
        assert [e.kind for e in sdh.events].count("retry") == 2 and sdh.events[-1].kind == "protocol_error"
        sdh.targets()  # the link still works


def test_lost_frames_give_right_values_or_an_error_never_wrong_values(cfg, clock):
    """5 % and 20 % of the frames lost both ways: every value returned is the hand's true value."""
    for loss, retries, commands in ((0.05, 3, 40), (0.2, 1, 20)):
        with open_bus(cfg) as hb, open_bus(cfg) as raw, MockSdh(hb, clock=clock) as mock, \
                FaultyBus(raw, FaultConfig(loss=loss, seed=7)) as bus:
            sdh = SdhClient(bus, SdhClientConfig(timeout=SHORT_TIMEOUT, retries=retries, handshake=False))
            ok = failed = 0
            rng = np.random.default_rng(3)
            for k in range(commands):
                try:
                    if k % 2:
                        q = np.clip(mock.positions() + rng.uniform(-0.2, 0.2, 7), LOWER, UPPER)
                        np.testing.assert_allclose(sdh.set_targets(q), q, atol=RAD_TOL)
                    else:
                        np.testing.assert_allclose(sdh.positions(), mock.positions(), atol=RAD_TOL)
                    ok += 1
                except HilCanError:
                    failed += 1
            assert sum(bus.dropped.values()) > 0 and sdh.stats.retries > 0
            assert ok > (failed if loss < 0.1 else 0), (loss, ok, failed)


def test_a_silent_hand_times_out_and_its_last_move_ends_at_the_target(cfg, clock):
    with open_bus(cfg) as raw, open_bus(cfg) as cb, FaultyBus(raw) as hand_bus:
        with MockSdh(hand_bus, clock=clock) as mock, \
                SdhClient(cb, SdhClientConfig(timeout=SHORT_TIMEOUT, retries=1, stop_on_exit=False)) as sdh:
            q1 = np.clip(sdh.positions() + 0.4, LOWER, UPPER)
            duration = sdh.move_to(q1)
            hand_bus.silence([FROM_HAND_ID])
            clock.advance(duration / 2)
            with pytest.raises(ReplyTimeoutError):
                sdh.positions()
            clock.advance(duration)  # the move is bounded: the hand stops at its target and holds
            held = mock.positions()
            np.testing.assert_allclose(held, q1, atol=RAD_TOL)
            clock.advance(10.0)
            np.testing.assert_allclose(mock.positions(), held, atol=1e-12)
            hand_bus.unsilence()
            np.testing.assert_allclose(sdh.positions(), q1, atol=RAD_TOL)


def test_bus_off_raises_at_once_and_exit_does_not_hang(cfg, clock, caplog):
    with open_bus(cfg) as hb, open_bus(cfg) as raw, MockSdh(hb, clock=clock), FaultyBus(raw) as bus:
        with SdhClient(bus) as sdh:
            sdh.positions()
            bus.bus_off()
            assert bus.state == can.BusState.ERROR
            with pytest.raises(BusOffError, match="bus-off"):
                sdh.positions()
            assert sdh.stats.timeouts == 0  # refused at once, not waited for
        assert "stop on exit failed" in caplog.text
        bus.recover()
        with SdhClient(bus) as sdh:
            sdh.positions()


def test_recorded_traffic_round_trips_through_blf(cfg, clock, tmp_path):
    path = tmp_path / "run" / "sdh.blf"
    sniffed = tmp_path / "tap.blf"
    with open_bus(cfg) as hb, open_bus(cfg) as raw, tap(cfg, sniffed), MockSdh(hb, clock=clock) as mock:
        with record(raw, path) as bus:
            with SdhClient(bus) as sdh:
                sdh.move_to(np.clip(sdh.positions() + 0.1, LOWER, UPPER))
                sdh.positions()
            frames = bus.frames
    assert path.exists() and not list(path.parent.glob(".*tmp*"))  # renamed into place
    log = read_log(path)
    assert len(log) == frames and {m.arbitration_id for m in log} == {TO_HAND_ID, FROM_HAND_ID}
    assert all(not m.is_rx for m in log if m.arbitration_id == TO_HAND_ID)
    assert all(m.is_rx for m in log if m.arbitration_id == FROM_HAND_ID)
    assert all(len(m.data) <= FRAME_BYTES for m in log)
    assert np.all(np.diff([m.timestamp for m in log]) >= 0)
    sent = LineAssembler().feed(b"".join(bytes(m.data) for m in log if m.arbitration_id == TO_HAND_ID))
    replies = LineAssembler().feed(b"".join(bytes(m.data) for m in log if m.arbitration_id == FROM_HAND_ID))
    assert sent == list(mock.lines)  # the log holds exactly what the hand received
    assert replies[-2].startswith("POS=") and replies[-1] == "STOP"
    assert any(r.startswith("@max distance") for r in replies)
    assert len(read_log(sniffed)) == len(log)  # the tap saw the same traffic


def test_all_public_names_resolve():
    for name in ("hil.can", "hil.can.bus", "hil.can.sdh", "hil.can.canopen_drives", "hil.can.faults", "hil.can.log",
                 "hil.can.clock", "hil.can.errors", "hil.can.events"):
        module = importlib.import_module(name)
        assert len(module.__all__) == len(set(module.__all__))
        missing = [n for n in module.__all__ if not hasattr(module, n)]
        assert not missing, f"{name}: {missing}"
    import hil.can

    with pytest.raises(AttributeError, match="public names"):
        hil.can.no_such_thing  # noqa: B018
    assert issubclass(JointLimitError, InvalidInputError) and issubclass(ReplyTimeoutError, TimeoutError)


def test_mock_config_is_validated():
    with pytest.raises(ConfigError, match="temperatures"):
        MockSdhConfig(temperatures=(1.0,))
    with pytest.raises(ConfigError, match="robot 'shadow_hand' is not an SDH"):
        MockSdh(None, config=MockSdhConfig(robot="shadow_hand"))
    with pytest.raises(ConfigError, match="timeout"):
        SdhClientConfig(timeout=0)
