"""FRI for the LWR4: the wire format against the published layout, golden packets, round trips; the link
quality, fault injection, servo plant, captures and records; and dry runs of our remote against the mock
KRC on loopback: the handshakes, tracking, the interpolation errors, refusal, and every injected fault
ending in its documented behaviour.

Loopback runs use a 2 ms cycle, thresholds loosened for a loaded 2-core machine (``LENIENT_*``: on such a
machine a Python remote misses up to a third of the answers in a bad second) except where a test is about
them, the mock's spin off except in the dry runs (a spinning thread takes the GIL from the remote in the same
process), and no timing asserts (those statistics live in bench/bench_hil_fri.py). Loopbacks run with a
collected, frozen heap and a short GIL switch interval, as dry runs do; a test that needs a completed stream
is re-run when the machine stalled it past the KRC's 10-cycle history (``retry_on_stall``).
"""

from __future__ import annotations

import functools
import inspect
import logging
import struct
import time
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import ConfigError, InvalidInputError
from electrograsp.planning.smooth import Limits, smooth
from hil.fri import (
    CMD_DTYPE,
    MSR_DTYPE,
    CaptureError,
    CaptureWriter,
    FaultInjector,
    FriPacketError,
    FriQuality,
    FriRemote,
    FriState,
    FriTimeoutError,
    Handshake,
    KrcConfig,
    LinkFaults,
    MockKrc,
    Phase,
    PlantConfig,
    QualityMonitor,
    QualityThresholds,
    RemoteConfig,
    Request,
    RobotError,
    RobotWarning,
    ServoPlant,
    StreamStatus,
    capture_records,
    decode_command,
    decode_measurement,
    encode_command,
    encode_measurement,
    iter_fri,
    load_records,
    new_command,
    new_measurement,
    read_capture,
    save_records,
    setpoint,
)
from hil.fri._rt import responsive_interpreter
from hil.fri.capture import LINKTYPE_RAW, PCAP_MAGIC_NS
from hil.fri.handshake import read_request, request_for, write_request
from hil.fri.mock_krc import SPIN_S
from hil.fri.packets import field_offsets, seq_newer
from hil.safety import EventKind, WatchdogConfig

CYCLE = 0.002
#: Measurements a KRC may have sent, and the remote answered, after a test's cut callback ran (a loaded machine).
IN_FLIGHT = 3
LENIENT_QUALITY = QualityThresholds(perfect_miss_rate=0.05, ok_miss_rate=0.15, bad_miss_rate=0.5,
                                    perfect_latency=0.5, ok_latency=0.9, perfect_jitter=0.5, ok_jitter=0.9)
LENIENT_WATCHDOG = WatchdogConfig(max_consecutive_missed=25, max_missed_in_window=40)

# ---------------------------------------------------------------------- the published layout (hil.md)
#: Measurement packet, 916 bytes: (field, offset, type, count), from /work/shared/reference/hil.md.
MSR_LAYOUT = [
    ("head.sendSeqCount", 0, "u2", 1), ("head.reflSeqCount", 2, "u2", 1), ("head.packetSize", 4, "u2", 1),
    ("head.datagramId", 6, "u2", 1),
    ("krl.realData", 8, "f4", 16), ("krl.intData", 72, "i4", 16), ("krl.boolData", 136, "u2", 1),
    ("krl.fill", 138, "u2", 1),
    ("intf.timestamp", 140, "f4", 1), ("intf.state", 144, "u2", 1), ("intf.quality", 146, "u2", 1),
    ("intf.desiredMsrSampleTime", 148, "f4", 1), ("intf.desiredCmdSampleTime", 152, "f4", 1),
    ("intf.safetyLimits", 156, "f4", 1),
    ("intf.stat.answerRate", 160, "f4", 1), ("intf.stat.latency", 164, "f4", 1), ("intf.stat.jitter", 168, "f4", 1),
    ("intf.stat.missRate", 172, "f4", 1), ("intf.stat.missCounter", 176, "u4", 1),
    ("robot.power", 180, "u2", 1), ("robot.control", 182, "u2", 1), ("robot.error", 184, "u2", 1),
    ("robot.warning", 186, "u2", 1), ("robot.temperature", 188, "f4", 7),
    ("data.msrJntPos", 216, "f4", 7), ("data.msrCartPos", 244, "f4", 12), ("data.cmdJntPos", 292, "f4", 7),
    ("data.cmdJntPosFriOffset", 320, "f4", 7), ("data.cmdCartPos", 348, "f4", 12),
    ("data.cmdCartPosFriOffset", 396, "f4", 12), ("data.msrJntTrq", 444, "f4", 7),
    ("data.estExtJntTrq", 472, "f4", 7), ("data.estExtTcpFT", 500, "f4", 6), ("data.jacobian", 524, "f4", 42),
    ("data.massMatrix", 692, "f4", 49), ("data.gravity", 888, "f4", 7),
]
#: Command packet, 376 bytes.
CMD_LAYOUT = [
    ("head.sendSeqCount", 0, "u2", 1), ("head.reflSeqCount", 2, "u2", 1), ("head.packetSize", 4, "u2", 1),
    ("head.datagramId", 6, "u2", 1),
    ("krl.realData", 8, "f4", 16), ("krl.intData", 72, "i4", 16), ("krl.boolData", 136, "u2", 1),
    ("krl.fill", 138, "u2", 1),
    ("cmd.cmdFlags", 140, "u4", 1), ("cmd.jntPos", 144, "f4", 7), ("cmd.cartPos", 172, "f4", 12),
    ("cmd.addJntTrq", 220, "f4", 7), ("cmd.addTcpFT", 248, "f4", 6), ("cmd.jntStiffness", 272, "f4", 7),
    ("cmd.jntDamping", 300, "f4", 7), ("cmd.cartStiffness", 328, "f4", 6), ("cmd.cartDamping", 352, "f4", 6),
]


@pytest.mark.parametrize("dtype, layout, size", [(MSR_DTYPE, MSR_LAYOUT, 916), (CMD_DTYPE, CMD_LAYOUT, 376)])
def test_layout_field_by_field(dtype, layout, size):
    assert dtype.itemsize == size
    fields = field_offsets(dtype)
    assert list(fields) == [name for name, *_ in layout]
    for name, offset, code, count in layout:
        off, base, shape = fields[name]
        assert off == offset, name
        assert base == np.dtype("<" + code), name
        assert int(np.prod(shape)) == count, name
    # the fields tile the packet: no gap, no overlap, last byte at size - 1
    end = 0
    for name, offset, code, count in layout:
        assert offset == end, f"gap or overlap before {name}"
        end = offset + np.dtype(code).itemsize * count
    assert end == size


def _golden_measurement() -> tuple[bytes, dict]:
    """A measurement built by hand with struct at the documented offsets."""
    buf = bytearray(916)
    values = {"seq": 65535, "refl": 17, "timestamp": 12.5, "state": 2, "quality": 3, "msr_t": 0.002,
              "answer": 0.98, "latency": 0.00025, "miss": 123, "power": 0x7F, "control": 1, "error": 1,
              "warning": 2, "msr": [0.1 * i - 0.3 for i in range(7)], "cmd": [0.05 * i for i in range(7)],
              "off": [-0.01 * i for i in range(7)], "int16": -20, "bools": 0b101, "gravity": [1.5] * 7}
    struct.pack_into("<HHHH", buf, 0, values["seq"], values["refl"], 916, 0x2006)
    struct.pack_into("<i", buf, 72 + 15 * 4, values["int16"])
    struct.pack_into("<H", buf, 136, values["bools"])
    struct.pack_into("<fHHff", buf, 140, values["timestamp"], values["state"], values["quality"], values["msr_t"],
                     values["msr_t"])
    struct.pack_into("<ffffI", buf, 160, values["answer"], values["latency"], 0.0, 1 - values["answer"], values["miss"])
    struct.pack_into("<HHHH", buf, 180, values["power"], values["control"], values["error"], values["warning"])
    struct.pack_into("<7f", buf, 216, *values["msr"])
    struct.pack_into("<7f", buf, 292, *values["cmd"])
    struct.pack_into("<7f", buf, 320, *values["off"])
    struct.pack_into("<7f", buf, 888, *values["gravity"])
    return bytes(buf), values


def test_golden_measurement_decodes():
    raw, v = _golden_measurement()
    m = decode_measurement(raw)
    assert int(m["head"]["sendSeqCount"]) == v["seq"] and int(m["head"]["reflSeqCount"]) == v["refl"]
    assert int(m["krl"]["intData"][15]) == v["int16"] and int(m["krl"]["boolData"]) == v["bools"]
    assert float(m["intf"]["timestamp"]) == v["timestamp"]
    assert FriState(int(m["intf"]["state"])) is FriState.CMD
    assert FriQuality(int(m["intf"]["quality"])) is FriQuality.PERFECT
    assert int(m["intf"]["stat"]["missCounter"]) == v["miss"]
    np.testing.assert_allclose(m["intf"]["stat"]["latency"], v["latency"], rtol=1e-7)
    assert int(m["robot"]["power"]) == v["power"] and int(m["robot"]["warning"]) == v["warning"]
    np.testing.assert_array_equal(m["data"]["msrJntPos"], np.float32(v["msr"]))
    np.testing.assert_array_equal(m["data"]["gravity"], np.float32(v["gravity"]))
    np.testing.assert_allclose(setpoint(m), np.float32(v["cmd"]).astype(float) + np.float32(v["off"]))
    assert encode_measurement(m) == raw  # and back, byte for byte


def test_golden_command_encodes():
    c = new_command()
    c["head"]["sendSeqCount"] = 4242
    c["head"]["reflSeqCount"] = 65535
    c["krl"]["intData"][15] = 10
    c["cmd"]["cmdFlags"] = 0x0001
    q = [0.5, -0.25, 1.0, -1.5, 0.125, 2.0, -2.5]
    c["cmd"]["jntPos"] = q
    c["cmd"]["jntStiffness"] = 1000.0
    expected = bytearray(376)
    struct.pack_into("<HHHH", expected, 0, 4242, 65535, 376, 0x1005)
    struct.pack_into("<i", expected, 72 + 60, 10)
    struct.pack_into("<I7f", expected, 140, 1, *q)
    struct.pack_into("<7f", expected, 272, *[1000.0] * 7)
    assert encode_command(c) == bytes(expected)
    d = decode_command(bytes(expected))
    np.testing.assert_array_equal(d["cmd"]["jntPos"], np.float32(q))


f32 = st.floats(width=32, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None)
@given(seq=st.integers(0, 65535), refl=st.integers(0, 65535), q=st.lists(f32, min_size=7, max_size=7),
       real=st.lists(f32, min_size=16, max_size=16), ints=st.lists(st.integers(-2**31, 2**31 - 1), min_size=16,
                                                                    max_size=16), bools=st.integers(0, 65535),
       jac=st.lists(f32, min_size=42, max_size=42), state=st.integers(0, 2), miss=st.integers(0, 2**32 - 1))
def test_round_trips(seq, refl, q, real, ints, bools, jac, state, miss):
    m = new_measurement()
    m["head"]["sendSeqCount"], m["head"]["reflSeqCount"] = seq, refl
    m["krl"]["realData"], m["krl"]["intData"], m["krl"]["boolData"] = real, ints, bools
    m["intf"]["state"], m["intf"]["stat"]["missCounter"] = state, miss
    m["data"]["msrJntPos"] = m["data"]["cmdJntPos"] = q
    m["data"]["jacobian"] = jac
    raw = encode_measurement(m)
    assert len(raw) == 916
    back = decode_measurement(raw)
    assert back.tobytes() == m.tobytes()
    np.testing.assert_array_equal(back["data"]["jacobian"], np.float32(jac))
    c = new_command()
    c["head"]["sendSeqCount"] = seq
    c["krl"]["intData"] = ints
    c["cmd"]["jntPos"] = q
    assert decode_command(encode_command(c)).tobytes() == c.tobytes()


def test_malformed_packets_raise():
    raw = encode_measurement(new_measurement())
    with pytest.raises(FriPacketError, match="915 bytes"):
        decode_measurement(raw[:-1])
    with pytest.raises(FriPacketError, match="datagramId"):
        decode_measurement(raw[:6] + struct.pack("<H", 0x1005) + raw[8:])
    with pytest.raises(FriPacketError, match="packetSize"):
        decode_measurement(raw[:4] + struct.pack("<H", 900) + raw[6:])
    with pytest.raises(FriPacketError, match="datagramId"):
        decode_command(encode_command(new_command())[:6] + struct.pack("<H", 0x2006) + bytes(368))
    c = new_command()
    c["cmd"]["jntPos"][3] = np.nan
    with pytest.raises(FriPacketError, match="jntPos"):
        encode_command(c)
    with pytest.raises(FriPacketError, match="jntPos"):
        decode_command(c.tobytes())
    m = new_measurement()
    m["data"]["msrJntPos"][0] = np.inf
    with pytest.raises(FriPacketError, match="msrJntPos"):
        decode_measurement(m.tobytes())
    with pytest.raises(FriPacketError):
        encode_command(new_measurement())
    assert issubclass(FriPacketError, InvalidInputError)


def test_sequence_counter_order():
    assert seq_newer(1, 0) and seq_newer(0, 65535) and seq_newer(100, 65500)
    assert not seq_newer(5, 5) and not seq_newer(4, 5) and not seq_newer(65535, 0)


# ---------------------------------------------------------------------- handshakes
@pytest.mark.parametrize("hs", list(Handshake))
def test_handshake_round_trip(hs):
    c = new_command()
    for req in (Request.START, Request.STOP):
        write_request(c["krl"], hs, req)
        assert read_request(c["krl"], hs) is req
    if hs is Handshake.STANFORD:
        assert int(c["krl"]["intData"][15]) == 20
        write_request(c["krl"], hs, Request.NONE)
        assert read_request(c["krl"], hs) is Request.NONE
    else:
        write_request(c["krl"], hs, Request.START)
        assert int(c["krl"]["boolData"]) & 1


def test_request_for():
    s = Handshake.STANFORD
    assert request_for(s, True, FriState.MON) is Request.START and request_for(s, True, FriState.CMD) is Request.NONE
    assert request_for(s, False, FriState.CMD) is Request.STOP and request_for(s, False, FriState.MON) is Request.NONE
    b = Handshake.BOOL_FLAG
    assert request_for(b, True, FriState.CMD) is Request.START and request_for(b, False, FriState.MON) is Request.STOP


# ---------------------------------------------------------------------- quality
def test_quality_statistics_closed_form():
    qm = QualityMonitor(0.001)
    lat = [0.0001, 0.0002, 0.0003]
    for k in range(200):  # the window keeps the last 100: 97 answered cycling through lat, 3 missed
        qm.record(None if k in (120, 150, 199) else lat[k % 3])
    s = qm.stats()
    kept = [None if k in (120, 150, 199) else lat[k % 3] for k in range(100, 200)]
    got = np.array([x for x in kept if x is not None])
    assert s.answer_rate == pytest.approx(0.97) and s.miss_rate == pytest.approx(0.03)
    assert s.latency_s == pytest.approx(got.mean()) and s.jitter_s == pytest.approx(got.std(), rel=1e-6)
    assert s.miss_counter == 3
    assert qm.quality() is FriQuality.OK  # 3 % misses: not PERFECT (1 %), OK (3 %)


@pytest.mark.parametrize("misses, latency, expected", [
    (0, 0.1, FriQuality.PERFECT), (1, 0.1, FriQuality.PERFECT), (2, 0.1, FriQuality.OK), (0, 0.5, FriQuality.OK),
    (5, 0.1, FriQuality.BAD), (10, 0.1, FriQuality.BAD), (11, 0.1, FriQuality.UNACCEPTABLE),
    (0, 0.7, FriQuality.BAD),
])
def test_quality_thresholds(misses, latency, expected):
    qm = QualityMonitor(0.002)
    for k in range(100):
        qm.record(None if k < misses else latency * 0.002)
    assert qm.quality() is expected


def test_quality_needs_packets():
    qm = QualityMonitor(0.001)
    for _ in range(9):
        qm.record(1e-5)
    assert qm.quality() is FriQuality.UNACCEPTABLE
    qm.record(1e-5)
    assert qm.quality() is FriQuality.PERFECT
    with pytest.raises(ConfigError):
        QualityThresholds(perfect_miss_rate=0.2, ok_miss_rate=0.1)


# ---------------------------------------------------------------------- faults (pure)
def _run_link(faults: LinkFaults, n: int = 4000, dt: float = 0.001, seed: int = 5):
    """Send packets 0..n-1 every dt through an injector; returns [(arrival time, index)]."""
    inj = FaultInjector(faults, seed=seed)
    out = []
    for k in range(n):
        t = k * dt
        inj.process(k.to_bytes(4, "little"), t)
        out += [(t, int.from_bytes(d, "little")) for d in inj.due(t)]
    t = n * dt
    while inj.pending():
        t = max(t, inj.next_due())
        out += [(t, int.from_bytes(d, "little")) for d in inj.due(t)]
    return inj, out


def test_faults_loss_and_duplicates_rates():
    inj, out = _run_link(LinkFaults(loss=0.1, duplicate=0.05))
    idx = [i for _, i in out]
    lost = 4000 - len(set(idx))
    assert lost == inj.counts["lost"] and abs(lost / 4000 - 0.1) < 0.02
    dups = len(idx) - len(set(idx))
    assert dups == inj.counts["duplicated"] and abs(dups / (4000 - lost) - 0.05) < 0.015


def test_faults_reorder_swaps_neighbours():
    inj, out = _run_link(LinkFaults(reorder=0.1))
    idx = [i for _, i in out]
    assert sorted(idx) == list(range(4000))  # nothing lost
    inversions = [(a, b) for a, b in zip(idx, idx[1:], strict=False) if b < a]
    assert len(inversions) == inj.counts["reordered"] > 0
    assert all(a == b + 1 for a, b in inversions)  # each held one arrives right after its successor


def test_faults_delay_jitter_and_stall():
    _, out = _run_link(LinkFaults(delay_s=0.0005, jitter_s=0.0002), n=1000)
    late = np.array([t - i * 0.001 for t, i in out])
    assert late.min() >= 0.0005 - 1e-12 and late.max() <= 0.0007 + 1e-3  # arrivals are on the 1 ms grid
    inj, out = _run_link(LinkFaults(spike_probability=0.01, spike_s=0.005), n=2000)
    idx = [i for _, i in out]
    assert idx == sorted(idx) and len(idx) == 2000  # a stall delays in order and loses nothing
    arrival = dict((i, t) for t, i in out)
    delayed = [i for i in range(2000) if arrival[i] > i * 0.001 + 1e-9]
    assert inj.counts["stalls"] > 5 and len(delayed) >= 4 * inj.counts["stalls"] - 5


def test_faults_blackout_and_validation():
    inj, out = _run_link(LinkFaults(blackouts=((0.1, 0.2),)), n=500)
    idx = {i for _, i in out}
    assert idx == set(range(500)) - set(range(100, 200)) and inj.counts["blackout"] == 100
    inj = FaultInjector(LinkFaults(), seed=1)
    inj.blackout(0.01, now=1.0)
    inj.process(b"x", 1.005)
    inj.process(b"y", 1.02)
    assert inj.due(2.0) == [b"y"]
    # counted in datagrams, however far apart they are sent
    inj.drop_next(3)
    for k, t in enumerate((3.0, 3.5, 10.0, 10.001, 10.002)):
        inj.process(bytes([k]), t)
    assert inj.due(11.0) == [bytes([3]), bytes([4])] and inj.counts["blackout"] == 4
    with pytest.raises(InvalidInputError):
        inj.drop_next(-1)
    with pytest.raises(ConfigError):
        LinkFaults(loss=1.5)
    with pytest.raises(ConfigError):
        LinkFaults.from_dict({"los": 0.1})
    assert LinkFaults.from_dict({"loss": 0.1, "blackouts": [[0, 1]]}).blackouts == ((0.0, 1.0),)


def test_faults_start_after():
    inj, out = _run_link(LinkFaults(loss=1.0, after_s=0.1), n=300)
    assert sorted(i for _, i in out) == list(range(100))


def test_faults_are_seeded():
    a = _run_link(LinkFaults(loss=0.2, jitter_s=0.001), n=500, seed=9)[1]
    b = _run_link(LinkFaults(loss=0.2, jitter_s=0.001), n=500, seed=9)[1]
    assert a == b


# ---------------------------------------------------------------------- plant
@pytest.mark.parametrize("order", [1, 2])
def test_plant_lag_closed_form(order):
    cfg = PlantConfig(order=order, frequency_hz=8.0)
    p = ServoPlant(cfg, np.zeros(1), 0.001)
    v = 0.3
    out = [p.step([v * k * 0.001])[0] for k in range(3000)]
    # step k holds u_k over [k h, (k+1) h] and returns the position at (k+1) h; at constant velocity that
    # lags the ramp v t by lag_s plus half a cycle (the zero-order hold)
    lag = (v * 3000 * 0.001 - out[-1]) / v
    assert lag == pytest.approx(cfg.lag_s + 0.0005, rel=1e-3)
    p = ServoPlant(cfg, np.zeros(1), 0.001)
    steps = np.array([p.step([1.0])[0] for _ in range(2000)])
    assert (np.diff(steps) >= -1e-12).all() and steps.max() <= 1.0 + 1e-9  # no overshoot (zeta = 1)
    assert steps[-1] == pytest.approx(1.0, abs=1e-6)


# ---------------------------------------------------------------------- capture and records
def test_capture_round_trip(tmp_path):
    path = tmp_path / "fri.pcap"
    m, c = new_measurement(), new_command()
    with CaptureWriter(path) as cap:
        assert not path.exists()  # appears at close
        for k in range(5):
            m["head"]["sendSeqCount"] = k
            cap.write(encode_measurement(m), ("192.168.0.10", 49001), ("192.168.0.2", 49938), t=100.0 + k * 0.001)
            c["head"]["reflSeqCount"] = k
            cap.write(encode_command(c), ("192.168.0.2", 49938), ("192.168.0.10", 49001), t=100.0 + k * 0.001 + 2e-4)
    raw = path.read_bytes()
    magic, vmaj, vmin, _, _, _, link = struct.unpack_from("<IHHiIII", raw)
    assert (magic, vmaj, vmin, link) == (PCAP_MAGIC_NS, 2, 4, LINKTYPE_RAW)
    # the IPv4 header checksum of the first packet verifies (one's complement sum 0xFFFF)
    ip = raw[24 + 16:24 + 16 + 20]
    s = sum(struct.unpack("!10H", ip))
    s = (s & 0xFFFF) + (s >> 16)
    assert s == 0xFFFF
    pkts = read_capture(path)
    assert len(pkts) == 10 and pkts[0].src == ("192.168.0.10", 49001) and pkts[1].dst == ("192.168.0.10", 49001)
    assert pkts[2].t_ns - pkts[0].t_ns == 1_000_000 and pkts[1].t_ns - pkts[0].t_ns == 200_000
    decoded = list(iter_fri(path))
    assert [d for _, d, _ in decoded] == ["msr", "cmd"] * 5
    assert [int(r["head"]["sendSeqCount"]) for _, d, r in decoded if d == "msr"] == list(range(5))
    path.write_bytes(raw[:-10])
    with pytest.raises(CaptureError, match="byte"):
        read_capture(path)


def test_record_log_chunks():
    from hil.fri.records import RecordLog

    log = RecordLog(np.dtype([("a", "i8")]), chunk=4, max_rows=10)
    for i in range(12):
        log.append((i,))
    assert len(log) == 10 and log.dropped == 2
    assert log.array()["a"].tolist() == list(range(10))
    for a, b in [(3, 9), (4, 8), (0, 4), (5, 5), (9, None), (10, None)]:
        assert log.array(a, b)["a"].tolist() == list(range(10))[a:b]


def test_public_names_resolve():
    import importlib

    for name in ["hil.fri", "hil.safety", "hil.fri.packets", "hil.fri.remote", "hil.fri.mock_krc", "hil.fri.quality",
                 "hil.fri.faults", "hil.fri.capture", "hil.fri.records", "hil.fri.plant", "hil.fri.handshake"]:
        module = importlib.import_module(name)
        assert len(set(module.__all__)) == len(module.__all__), name
        assert all(hasattr(module, n) for n in module.__all__), name


def test_records_round_trip(tmp_path):
    from hil.fri.records import RECORD_DTYPE
    from hil.safety import SafetyEvent

    rec = np.zeros(3, RECORD_DTYPE)
    rec["seq"] = [1, 2, 3]
    rec["commanded"][1] = 0.5
    ev = [SafetyEvent(0.1, EventKind.STEP, 2, 0.3, 0.01, "big step")]
    save_records(tmp_path / "r.npz", rec, ev, {"robot": "kuka_lwr4"})
    back, events, meta = load_records(tmp_path / "r.npz")
    assert back.tobytes() == rec.tobytes() and events[0]["kind"] == "step" and meta["robot"] == "kuka_lwr4"


# ---------------------------------------------------------------------- loopback: mock KRC vs our remote
@pytest.fixture(scope="module")
def model():
    return robots.load("kuka_lwr4")


@contextmanager
def loopback(*, cycle: float = CYCLE, handshake: Handshake = Handshake.STANFORD, remote: dict | None = None,
             capture=None, **krc):
    rcfg = RemoteConfig(**{"host": "127.0.0.1", "port": 0, "handshake": handshake, "watchdog": LENIENT_WATCHDOG,
                           "peer_timeout_s": 0.5, "start_timeout_s": 3.0, **(remote or {})})
    with responsive_interpreter(), FriRemote(rcfg, capture=capture) as r:
        kcfg = dict(remote=r.address, cycle_s=cycle, handshake=handshake, quality=LENIENT_QUALITY,
                    krl_wait_quality=FriQuality.OK, spin_s=0.0)
        kcfg.update(krc)
        with MockKrc(KrcConfig(**kcfg)) as k:
            yield r, k


#: The friOpen cycles [s] of a loopback test's runs: a run the machine stalled is run again, at a longer cycle
#: after the second (friOpen allows 1..100 ms), so that a machine too loaded for 2 ms (a shared CI runner:
#: busy neighbours starve both threads) still judges the protocol; a run that fails for another reason
#: fails the test. Faults and limits in the tests are scaled by the cycle.
STALL_CYCLES = (CYCLE, CYCLE, 2 * CYCLE, 4 * CYCLE)
#: Pause between the runs [s]: stalls come in bursts.
STALL_PAUSE_S = 1.0


class MachineStalled(Exception):
    """The machine stalled this process past the KRC's history (its threads missed 10 answers in a row):
    the KRC held, as a real one would, and the remote held with it. Not what the test is about."""


def expect(res, status: StreamStatus) -> None:
    """The stream ended in ``status``. Otherwise a hold whose only cause is a run of missed answers, the KRC
    leaving CMD on a quality drop, or refusing CMD at a quality below OK (its rating under LENIENT_QUALITY
    collapses only when the machine starves both threads) raises MachineStalled; anything else fails."""
    if res.status is StreamStatus.SAFETY_HOLD and _missed_only(res):
        raise MachineStalled(res.reason)
    if res.status is status:
        return
    if res.status is StreamStatus.KRC_LEFT_CMD and (res.records["warning"] & RobotWarning.QUALITY_DROP).any():
        raise MachineStalled(res.reason)
    if res.status is StreamStatus.START_REFUSED and len(res.records) and res.records["quality"][-1] < FriQuality.OK:
        raise MachineStalled(res.reason)  # the lenient rating never reached OK on a fault-free link
    assert res.status is status, res.reason


def _missed_only(res) -> bool:
    return bool(res.events) and all(e.kind is EventKind.MISSED_ANSWERS for e in res.events)


def assert_completed(res) -> None:
    expect(res, StreamStatus.COMPLETED)


def ended_before_the_cut(res, sample: int) -> None:
    """A stream that ended before its cut callback ran at ``sample``: the machine stalled it (or it failed)."""
    expect(res, StreamStatus.COMPLETED)
    raise MachineStalled(f"the stream ended ({res.status.value}) before sample {sample}")


def retry_on_stall(test):
    """Run a loopback test (given its ``cycle`` [s], hidden from pytest) with fresh sockets, mock and remote
    at each of STALL_CYCLES in turn until one run is not stalled by the machine."""
    @functools.wraps(test)
    def run(*args, **kwargs):
        last = None
        for attempt, cycle in enumerate(STALL_CYCLES, 1):
            try:
                return test(*args, cycle=cycle, **kwargs)
            except MachineStalled as exc:
                logging.getLogger(__name__).warning("attempt %d of %d (cycle %.0f ms): %s", attempt,
                                                    len(STALL_CYCLES), 1e3 * cycle, exc)
                last = exc
                time.sleep(STALL_PAUSE_S)
        pytest.fail(f"the machine stalled the loopback in all {len(STALL_CYCLES)} runs (cycles "
                    f"{[1e3 * c for c in STALL_CYCLES]} ms): {last}")
    sig = inspect.signature(test)
    run.__signature__ = sig.replace(parameters=[v for k, v in sig.parameters.items() if k != "cycle"])
    return run


def plan_from(model, start, joint: int = 0, degrees: float = 4.0, scale: float = 0.5) -> np.ndarray:
    """A rest-to-rest move of one joint, one sample per cycle, smoothed at the base CYCLE: at a longer cycle the
    same samples run slower (within the limits still), so sample indices mean the same at every cycle."""
    goal = np.array(start, dtype=float)
    goal[joint] += np.radians(degrees)
    return smooth(np.array([start, goal]), Limits.from_model(model, scale=scale), cycle=CYCLE).q


def commanded_within_limits(model, res) -> None:
    """The commands of a stream, in CMD, as divided differences at the KRC's times: within the robot's limits."""
    r = res.records[res.records["state"] == FriState.CMD]
    q, t = r["commanded"], r["krc_time"]
    v = np.diff(q, axis=0) / np.diff(t)[:, None]
    a = 2 * np.diff(v, axis=0) / (t[2:] - t[:-2])[:, None]
    assert (np.abs(v) <= np.asarray(model.velocity) * 1.0001).all()
    assert (np.abs(a) <= np.asarray(model.acceleration) * 1.0001).all()


@pytest.mark.parametrize("handshake", list(Handshake))
@retry_on_stall
def test_dry_run_tracks_plan_and_returns_to_mon(model, handshake, tmp_path, cycle):
    cap = tmp_path / "run.pcap"
    with loopback(cycle=cycle, handshake=handshake, capture=cap, spin_s=SPIN_S) as (remote, krc):
        first = remote.connect()
        assert remote.cycle_s == cycle and first.state is FriState.MON
        plan = plan_from(model, first.setpoint)
        res = remote.stream(plan)
        assert_completed(res)
        assert krc.state is FriState.MON and krc.counts["starts"] == 1 and krc.counts["stops"] == 1
        assert not krc.error and res.events == []
        r = res.records
        phases = list(dict.fromkeys(r["phase"].tolist()))
        assert phases[:3] == [Phase.IDLE, Phase.STARTING, Phase.STREAMING] and Phase.STOPPING in phases
        # mirroring outside CMD: the command is the setpoint (float32 on the wire)
        mon = r[r["state"] != FriState.CMD]
        np.testing.assert_allclose(mon["commanded"], mon["setpoint"], atol=1e-6)
        # the plan is commanded by KRC time: sample i at the i-th cycle after the switch
        cmd = r[r["phase"] == Phase.STREAMING]
        np.testing.assert_array_equal(np.diff(cmd["plan_index"]), cmd["gap"][1:] + 1)
        np.testing.assert_allclose(cmd["commanded"], plan[cmd["plan_index"]] + res.plan_offset, atol=1e-12)
        # measured positions lag the command (a servo), and follow it within the lag's bound
        err = res.tracking_error()[:, 0]
        v_max = np.abs(np.diff(plan[:, 0])).max() / cycle
        lag = krc.config.plant.lag_s + 2 * cycle  # the drive's lag, the answer's cycle and the zero-order hold
        assert np.abs(err).max() <= v_max * lag * 1.2
        assert np.mean(err[: len(plan) // 2]) < 0  # behind on the way up (joint A1 moves +)
        commanded_within_limits(model, res)
        time.sleep(0.3)
        np.testing.assert_allclose(krc.position, plan[-1], atol=2e-4)
        # a second stream back: the KRC's setpoint now carries an FRI offset; mirroring the sum keeps the
        # switch jump-free
        back = plan[::-1].copy()
        res2 = remote.stream(back)
        assert_completed(res2)
        last = remote.records()[-1]
        assert np.abs(last["setpoint"] - krc.plant.position).max() < 1e-3
        msr = remote.last
        assert np.abs(msr["data"]["cmdJntPosFriOffset"]).max() > 1e-3  # the offset is really there
        n_answered = remote.counts["answered"]
        rows = remote.records()
    pkts = list(iter_fri(cap))
    assert sum(d == "cmd" for _, d, _ in pkts) == n_answered
    assert sum(d == "msr" for _, d, _ in pkts) >= n_answered
    # the capture alone replays the session's records (what is on the wire)
    replay = capture_records(cap)
    assert len(replay) == len(rows)
    np.testing.assert_array_equal(replay["seq"], rows["seq"])
    np.testing.assert_array_equal(replay["state"], rows["state"])
    np.testing.assert_array_equal(replay["gap"], rows["gap"])
    np.testing.assert_array_equal(replay["commanded"], rows["commanded"].astype(np.float32))
    np.testing.assert_allclose(replay["krc_time"], rows["krc_time"])
    np.testing.assert_allclose(np.diff(replay["t_send"] - replay["t_recv"]), np.diff(rows["t_send"] - rows["t_recv"]),
                               atol=1e-6)


@retry_on_stall
def test_interpolation_error_on_mismatch_at_switch(model, cycle):
    with loopback(cycle=cycle) as (remote, krc):
        rec = remote.connect()
        wrong = rec.setpoint + np.r_[0.0, 0.01, 0, 0, 0, 0, 0]
        for _ in range(1000):
            rec = remote.step(wrong, Request.START)
            if rec.error:
                break
        if not rec.error and krc.counts["refused_starts"] and krc.quality < krc.config.min_command_quality:
            # the link's quality (this machine's timing) kept friStart from comparing the setpoints at all
            raise MachineStalled(f"friStart refused {krc.counts['refused_starts']} times for link quality "
                                 f"{krc.quality.name}")
        assert rec.error & RobotError.INTERPOLATION and rec.state is FriState.MON
        assert "mismatch" in krc.fault_reason and "A2" in krc.fault_reason
        assert krc.power == 0 and krc.counts["starts"] == 0
        # an error blocks the next start until acknowledged
        res = remote.stream(np.array([rec.setpoint] * 10))
        assert res.status is StreamStatus.INTERPOLATION_ERROR
        krc.reset_error()
        remote.idle(0.1)
        first = remote.connect()
        res = remote.stream(plan_from(model, first.setpoint, joint=3, degrees=-2.0))
        assert_completed(res)


@pytest.mark.parametrize("what", ["velocity", "acceleration"])
@retry_on_stall
def test_interpolation_error_on_large_step(model, what, cycle):
    with loopback(cycle=cycle) as (remote, krc):
        sp = remote.connect().setpoint
        plan = np.repeat(sp[None], 200, axis=0)
        if what == "velocity":  # a 0.05 rad step in one cycle: 25 rad/s at 2 ms
            plan[50:, 2] += 0.05
        else:  # from rest to 0.5 rad/s at once: the velocity is fine, the acceleration (250 rad/s^2 at 2 ms) is not
            plan[50:, 2] += 0.5 * cycle * np.arange(1, 151)
        pos_before = krc.position
        res = remote.stream(plan, safety=False)
        expect(res, StreamStatus.INTERPOLATION_ERROR)
        assert krc.error & RobotError.INTERPOLATION and what in krc.fault_reason and "A3" in krc.fault_reason
        assert krc.state is FriState.MON and krc.power == 0
        assert np.abs(krc.position - pos_before).max() < 1e-6  # braked before moving: no jump
        # through the safety layer, the same plan is held instead: no interpolation error
        krc.reset_error()
        remote.idle(0.1)
        res = remote.stream(plan)
        expect(res, StreamStatus.SAFETY_HOLD)
        assert res.events[0].kind in (EventKind.STEP, EventKind.VELOCITY, EventKind.ACCELERATION, EventKind.JERK)
        assert not krc.error
        commanded_within_limits(model, res)


@retry_on_stall
def test_joint_limit_enforced(model, cycle):
    upper = float(model.upper[0])
    start = np.array(model.home, dtype=float)
    start[0] = upper - 0.02
    with loopback(cycle=cycle, initial=tuple(start)) as (remote, krc):
        sp = remote.connect().setpoint
        s = np.linspace(0, 1, 300)
        quintic = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5  # rest to rest, jerk 11 rad/s^3 at most
        ramp = sp + np.outer(0.04 * quintic, np.eye(7)[0])  # ends 0.02 rad beyond the limit
        res = remote.stream(ramp, safety=False)
        expect(res, StreamStatus.INTERPOLATION_ERROR)
        assert krc.error & RobotError.JOINT_LIMIT
        assert krc.position[0] <= upper and krc.setpoint[0] <= upper
        # with the safety layer the remote holds before the limit and the KRC never trips
        krc.reset_error()
        remote.idle(0.1)
        sp = remote.connect().setpoint
        ramp = sp + np.outer(0.04 * quintic, np.eye(7)[0])
        res = remote.stream(ramp)
        expect(res, StreamStatus.SAFETY_HOLD)
        assert res.events[0].kind in (EventKind.BRAKING,
                                                                                  EventKind.POSITION)
        assert not krc.error and res.records["commanded"][:, 0].max() <= upper


def test_start_refused_at_unacceptable_quality(model):
    with loopback(krl_wait_quality=None, quality=QualityThresholds(), faults_in=LinkFaults(loss=0.5),
                  remote={"start_timeout_s": 0.6}) as (remote, krc):
        sp = remote.connect().setpoint
        res = remote.stream(plan_from(model, sp))
        assert res.status is StreamStatus.START_REFUSED
        assert krc.counts["refused_starts"] > 0 and krc.counts["starts"] == 0
        assert res.records["warning"][-1] & RobotWarning.START_REFUSED
        assert (res.records["quality"][-20:] == FriQuality.UNACCEPTABLE).all()
        assert krc.state is FriState.MON


def test_connect_timeout_and_bad_plans(model):
    with FriRemote(RemoteConfig(host="127.0.0.1", port=0, connect_timeout_s=0.2)) as remote:
        with pytest.raises(FriTimeoutError, match="no FRI measurement"):
            remote.connect()
        with pytest.raises(InvalidInputError, match="shape"):
            remote.iter_stream(np.zeros((5, 6)))
    with loopback() as (remote, krc):
        sp = remote.connect().setpoint
        with pytest.raises(InvalidInputError, match="setpoint"):
            remote.stream(plan_from(model, sp + 0.01))
        assert krc.counts["starts"] == 0


def test_remote_follows_a_restarted_krc():
    """A KRC that restarts counts from 0 again: older-looking packets are ignored at first (stale), then the
    remote follows the new counter."""
    with FriRemote(RemoteConfig(host="127.0.0.1", port=0)) as remote:
        with MockKrc(KrcConfig(remote=remote.address, cycle_s=CYCLE, spin_s=0.0)):
            remote.connect()
            remote.idle(0.5)
        remote.idle(0.05)  # what the first KRC sent before it closed
        seq_before = int(remote.last["head"]["sendSeqCount"])
        assert seq_before > 100
        with MockKrc(KrcConfig(remote=remote.address, cycle_s=CYCLE, spin_s=0.0)):
            rec = remote.connect()
            assert remote.counts["resyncs"] == 1 and rec.seq < seq_before
            assert remote.idle(cycles=20) == 20


def test_sockets_closed_on_every_path():
    remote = FriRemote(RemoteConfig(host="127.0.0.1", port=0))
    with pytest.raises(RuntimeError), remote:
        sock = remote._sock
        krc = MockKrc(KrcConfig(remote=remote.address, cycle_s=CYCLE))
        with krc:
            ksock = krc._sock
            raise RuntimeError("boom")
    assert sock.fileno() == -1 and ksock.fileno() == -1 and remote._sock is None and krc._thread is None


# ---------------------------------------------------------------------- injected faults on the link
@retry_on_stall
def test_moderate_loss_degrades_quality_but_plan_completes(model, cycle):
    with loopback(cycle=cycle, faults_out=LinkFaults(loss=0.05), faults_in=LinkFaults(loss=0.05)) as (remote, krc):
        sp = remote.connect().setpoint
        plan = plan_from(model, sp, degrees=6.0)
        res = remote.stream(plan)
        assert_completed(res)
        r = res.records[res.records["phase"] == Phase.STREAMING]
        assert r["gap"].max() >= 1  # measurements lost: plan samples skipped, never replayed late
        np.testing.assert_array_equal(np.diff(r["plan_index"]), r["gap"][1:] + 1)
        assert krc.link_in.counts["lost"] > 0 and krc.quality_monitor.miss_counter > 0
        assert (res.records["quality"] < FriQuality.PERFECT).any()
        assert not krc.error


@retry_on_stall
def test_quality_collapse_makes_the_krc_leave_cmd(model, cycle):
    """All answers lost mid-plan: the KRC's quality collapses, it leaves CMD holding its setpoint (no error);
    the remote's watchdog had already started its hold; the stream ends KRC_LEFT_CMD."""
    with loopback(cycle=cycle, remote={"watchdog": WatchdogConfig(max_consecutive_missed=5)},
                  quality=QualityThresholds(bad_miss_rate=0.3)) as (remote, krc):
        sp = remote.connect().setpoint
        plan = plan_from(model, sp, degrees=8.0)

        cut_at = []

        def cut(rec):  # from sample 60 on, once (a late cycle may skip sample 60 itself)
            if rec.plan_index >= 60 and not cut_at and not krc.link_in.pending():
                cut_at.append(rec.plan_index)
                krc.link_in.blackout(2.0, time.perf_counter())

        res = remote.stream(plan, on_cycle=cut)
        if not cut_at:
            ended_before_the_cut(res, 60)
        assert res.status is StreamStatus.KRC_LEFT_CMD, res.reason
        assert krc.counts["quality_drops"] == 1 and not krc.error and krc.state is FriState.MON
        assert res.records["warning"][-1] & RobotWarning.QUALITY_DROP
        assert any(e.kind is EventKind.MISSED_ANSWERS for e in res.events)
        kr = krc.records()
        steps = np.abs(np.diff(kr["setpoint"], axis=0)).max()
        assert steps <= np.max(model.velocity) * cycle  # the KRC's setpoint never jumped


@retry_on_stall
def test_remote_holds_on_missed_measurements(model, cycle):
    """15 measurements lost in a row: the remote's watchdog holds (at the KRC's setpoint, where the KRC held
    for 15 cycles) and asks for MON; the KRC, which saw 15 misses, stays in CMD until asked."""
    with loopback(cycle=cycle, remote={"watchdog": WatchdogConfig(max_consecutive_missed=10)}) as (remote, krc):
        sp = remote.connect().setpoint
        plan = plan_from(model, sp, degrees=8.0)

        cut_at = []

        def cut(rec):  # at the first answer from sample 80 on (a late cycle may skip sample 80 itself)
            if rec.plan_index >= 80 and not cut_at:
                cut_at.append(rec.plan_index)
                krc.link_out.drop_next(15)  # counted in packets: a stalled KRC thread sends them later

        res = remote.stream(plan, on_cycle=cut)
        if not cut_at:  # the stream ended before sample 80: the machine stalled it
            raise MachineStalled(res.reason)
        assert res.status is StreamStatus.SAFETY_HOLD, res.reason
        assert res.events[0].kind is EventKind.MISSED_ANSWERS
        assert krc.counts["quality_drops"] == 0 and not krc.error and krc.state is FriState.MON
        # the KRC held through the gap (its arm at rest), the remote's hold moved there: the KRC's setpoint
        # never jumped, and it stands where the last command before the gap left it
        kr = krc.records()
        assert np.abs(np.diff(kr["setpoint"], axis=0)).max() <= np.max(model.velocity) * cycle
        # (the last command the KRC got is the one at the cut, or one of the few answering measurements it had
        # already sent when the drop began: under load the remote answers those after its cut callback)
        idx = res.records["plan_index"]
        near = res.records[(idx >= cut_at[0]) & (idx <= cut_at[0] + IN_FLIGHT)]["commanded"]
        hit = bool(len(near)) and np.abs(near - krc.setpoint).max(axis=1).min() <= 1e-6
        if not hit:  # one of the commands after the window: more than IN_FLIGHT were in flight, a stall
            later = res.records[idx > cut_at[0] + IN_FLIGHT]["commanded"]
            if len(later) and np.abs(later - krc.setpoint).max(axis=1).min() <= 1e-6:
                raise MachineStalled(f"more than {IN_FLIGHT} answers were in flight at the cut")
        assert hit, (krc.setpoint, near)


@retry_on_stall
def test_peer_not_responding(model, cycle):
    with loopback(cycle=cycle) as (remote, krc):
        sp = remote.connect().setpoint
        plan = plan_from(model, sp, degrees=8.0)

        cut_at = []

        def cut(rec):  # from sample 60 on, once (a late cycle may skip sample 60 itself)
            if rec.plan_index >= 60 and not cut_at:
                cut_at.append(rec.plan_index)
                now = time.perf_counter()
                krc.link_out.blackout(1.5, now)
                krc.link_in.blackout(1.5, now)

        res = remote.stream(plan, on_cycle=cut)
        if not cut_at:
            ended_before_the_cut(res, 60)
        expect(res, StreamStatus.PEER_TIMEOUT)
        time.sleep(0.3)
        assert krc.state is FriState.MON and krc.counts["quality_drops"] == 1 and not krc.error


@pytest.mark.parametrize("delay_cycles", [0.3, 1.5])
@retry_on_stall
def test_answer_delay(model, delay_cycles, cycle):
    """Answers a fraction of the cycle late raise the KRC's reported latency; later than the cycle, every
    answer misses and the KRC never enters CMD."""
    delay = delay_cycles * cycle
    with loopback(cycle=cycle, faults_in=LinkFaults(delay_s=delay), krl_wait_quality=None,
                  quality=QualityThresholds(), remote={"start_timeout_s": max(1.0, 300 * cycle)}) as (remote, krc):
        sp = remote.connect().setpoint
        res = remote.stream(plan_from(model, sp))
        if delay < cycle:
            if res.status is StreamStatus.START_REFUSED:  # the strict rating, starved threads: never OK
                raise MachineStalled(res.reason)
            assert res.status in (StreamStatus.COMPLETED, StreamStatus.KRC_LEFT_CMD), res.reason
            assert np.median(res.records["latency"][-50:]) >= delay
        else:
            assert res.status is StreamStatus.START_REFUSED
            # (an answer counts only when the mock ran late, so that the next packet had not left yet)
            if krc.counts["answers"] > 0.1 * krc.counts["sent"]:
                raise MachineStalled(f"the mock ran late for {krc.counts['answers']} of {krc.counts['sent']} "
                                     "packets, so that late answers counted")
            assert krc.counts["stale_answers"] > 0


@retry_on_stall
def test_jitter_and_spikes(model, cycle):
    with loopback(cycle=cycle, faults_in=LinkFaults(jitter_s=0.6 * cycle),
                  faults_out=LinkFaults(spike_probability=0.02, spike_s=3 * cycle)) as (remote, krc):
        sp = remote.connect().setpoint
        res = remote.stream(plan_from(model, sp, degrees=6.0))
        assert_completed(res)
        assert krc.link_out.counts["stalls"] > 0
        assert remote.counts["superseded"] + remote.counts["stale"] > 0 or res.records["gap"].max() > 0
        assert np.median(res.records["jitter"][-50:]) > 0.05 * cycle
        assert not krc.error


@retry_on_stall
def test_duplicates_and_reordering_are_ignored(model, cycle):
    with loopback(cycle=cycle, faults_out=LinkFaults(duplicate=0.3, reorder=0.2),
                  faults_in=LinkFaults(duplicate=0.3)) as (remote, krc):
        sp = remote.connect().setpoint
        plan = plan_from(model, sp, degrees=6.0)
        res = remote.stream(plan)
        assert_completed(res)
        assert remote.counts["duplicate"] > 0 and remote.counts["stale"] > 0
        assert krc.counts["duplicate_answers"] > 0
        r = res.records
        assert (np.diff(r["krc_time"]) > 0).all()  # only ever newer measurements answered
        streaming = r[r["phase"] == Phase.STREAMING]
        assert (np.diff(streaming["plan_index"]) >= 1).all()
        assert not krc.error
