"""CiA 402 joint drives over CANopen: the state machine per the standard's controlwords, PDOs on SYNC,
heartbeat loss, lost frames and bus-off, each ending in the documented safe behaviour (a hold).

The drives' motion runs on a manual clock advanced one SYNC period per cycle, so positions are exact
functions of the commanded targets; heartbeats run in real time (as on a real bus) and are only used
by the heartbeat test, with a timeout of many periods.
"""

from __future__ import annotations

import time
import uuid

import can
import can.interfaces.virtual
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from electrograsp.errors import ConfigError
from hil.can.bus import CANOPEN_BITRATE, BusConfig, open_bus
from hil.can.canopen_drives import (
    CONTROLWORD_DISABLE_OPERATION,
    CONTROLWORD_DISABLE_VOLTAGE,
    CONTROLWORD_ENABLE_OPERATION,
    CONTROLWORD_FAULT_RESET,
    CONTROLWORD_QUICK_STOP,
    CONTROLWORD_SHUTDOWN,
    CONTROLWORD_SWITCH_ON,
    COUNTS_PER_RAD,
    RPDO1_COB_BASE,
    STATUSWORD_TARGET_REACHED,
    SYNC_COB_ID,
    TPDO1_COB_BASE,
    Cia402Master,
    Cia402State,
    DriveConfig,
    MasterConfig,
    MockDrives,
    OperationMode,
    decode_statusword,
    drive_object_dictionary,
    node_cob_ids,
    statusword,
)
from hil.can.clock import ManualClock
from hil.can.errors import BusOffError, HandHeldError, JointLimitError, NodeLostError
from hil.can.faults import FaultConfig, FaultyBus
from hil.can.log import read_log, tap

#: SYNC period of the tests [s] (the clock advances this much per cycle).
PERIOD = 0.01
#: One position increment [rad]: the resolution of every position on the wire.
COUNT = 1.0 / COUNTS_PER_RAD
#: Three joints of the Shadow hand: a small bus for the protocol tests.
JOINTS = ("rh_FFJ4", "rh_FFJ3", "rh_FFJ2")


@pytest.fixture(autouse=True)
def no_leaks(no_can_leaks):
    """Every test here runs under the shared leak check (tests/conftest.py)."""


@pytest.fixture
def cfg() -> BusConfig:
    return BusConfig(channel=f"test-canopen-{uuid.uuid4().hex}", bitrate=CANOPEN_BITRATE)


@pytest.fixture
def clock() -> ManualClock:
    return ManualClock(10.0)


def drive_cfg(**kw) -> DriveConfig:
    kw.setdefault("joints", JOINTS)
    kw.setdefault("watchdog_period", None)  # the tests call check() themselves
    return DriveConfig(**kw)


def master_cfg(**kw) -> MasterConfig:
    """Generous timeouts (they cost time only when frames are really missing): a loaded machine may
    delay a thread by tens of milliseconds, which must not count as a lost node or a stale sample."""
    kw.setdefault("joints", JOINTS)
    kw.setdefault("heartbeat_timeout", 5.0)
    kw.setdefault("pdo_timeout", 2.0)
    return MasterConfig(**kw)


def run(master: Cia402Master, clock: ManualClock, targets=None):
    """One cycle one period later."""
    clock.advance(PERIOD)
    if targets is not None:
        master.set_targets(targets)
    return master.cycle()


# ---------------------------------------------------------------------------------------------- pure
@given(st.sampled_from(list(Cia402State)), st.sets(st.sampled_from([7, 9, 10, 11, 12, 13, 14, 15])))
def test_statusword_encodes_each_state_per_the_standard_masks(state, bits):
    extra = sum(1 << b for b in bits)
    sw = statusword(state, extra)
    assert decode_statusword(sw) == state
    expected = {Cia402State.NOT_READY_TO_SWITCH_ON: (0x4F, 0x00), Cia402State.SWITCH_ON_DISABLED: (0x4F, 0x40),
                Cia402State.READY_TO_SWITCH_ON: (0x6F, 0x21), Cia402State.SWITCHED_ON: (0x6F, 0x23),
                Cia402State.OPERATION_ENABLED: (0x6F, 0x27), Cia402State.QUICK_STOP_ACTIVE: (0x6F, 0x07),
                Cia402State.FAULT_REACTION_ACTIVE: (0x4F, 0x0F), Cia402State.FAULT: (0x4F, 0x08)}[state]
    assert sw & expected[0] == expected[1]


def test_object_dictionary_has_the_cia402_objects_and_pdo_mappings():
    d = drive_object_dictionary(5, -0.35, 0.35, 2.0, 8.0, heartbeat_ms=20)
    for index in (0x6040, 0x6041, 0x6060, 0x6064, 0x607A, 0x1017):
        assert index in d
    assert d[0x6041].access_type == "ro" and d[0x6040].access_type == "rw"
    assert d[0x1017].default == 20 and d[0x1000].default & 0xFFFF == 402
    assert d[0x1400][1].default == 0x205 and d[0x1800][1].default == 0x185 and d[0x1800][2].default == 1
    # mapping entries: index << 16 | subindex << 8 | bits
    assert [d[0x1600][k].default for k in (1, 2)] == [0x6040_0010, 0x607A_0020]
    assert [d[0x1A00][k].default for k in (1, 2)] == [0x6041_0010, 0x6064_0020]
    assert d[0x607D][1].default == round(-0.35 * COUNTS_PER_RAD)
    assert node_cob_ids(5) >= {0x85, 0x185, 0x585, 0x705} and SYNC_COB_ID not in node_cob_ids(5)


def test_configs_are_validated():
    with pytest.raises(ConfigError, match="not actuated joints"):
        DriveConfig(joints=("nope",)) and MockDrives(None, config=DriveConfig(joints=("nope",)))
    with pytest.raises(ConfigError, match="heartbeat_timeout"):
        MasterConfig(heartbeat_period=0.5, heartbeat_timeout=0.2)
    with pytest.raises(ConfigError, match="1..127"):
        Cia402Master(None, MasterConfig(first_node_id=120))


# ---------------------------------------------------------------------------------------------- bus
def test_state_machine_follows_the_controlwords_of_the_standard(cfg, clock):
    with open_bus(cfg) as db, open_bus(cfg) as mb, MockDrives(db, config=drive_cfg(), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(), clock=clock) as master:
        master.connect()
        node = master.nodes[0]
        i = 0

        def command(cw):
            node.sdo[0x6040].raw = cw
            sw = node.sdo[0x6041].raw
            assert decode_statusword(sw) == drives.states()[i]  # SDO read agrees with the drive
            return decode_statusword(sw)

        assert master.read_state(i) == Cia402State.SWITCH_ON_DISABLED  # after boot (transition 1)
        assert command(CONTROLWORD_SWITCH_ON) == Cia402State.SWITCH_ON_DISABLED  # not a valid transition here
        assert command(CONTROLWORD_SHUTDOWN) == Cia402State.READY_TO_SWITCH_ON  # 2: 0x06
        assert command(CONTROLWORD_SWITCH_ON) == Cia402State.SWITCHED_ON  # 3: 0x07
        assert command(CONTROLWORD_ENABLE_OPERATION) == Cia402State.OPERATION_ENABLED  # 4: 0x0F
        assert command(CONTROLWORD_DISABLE_OPERATION) == Cia402State.SWITCHED_ON  # 5: 0x07
        assert command(CONTROLWORD_ENABLE_OPERATION) == Cia402State.OPERATION_ENABLED
        assert command(CONTROLWORD_QUICK_STOP) == Cia402State.QUICK_STOP_ACTIVE  # 11: 0x02
        assert command(CONTROLWORD_ENABLE_OPERATION) == Cia402State.OPERATION_ENABLED  # 16
        assert command(CONTROLWORD_SHUTDOWN) == Cia402State.READY_TO_SWITCH_ON  # 8
        assert command(CONTROLWORD_ENABLE_OPERATION) == Cia402State.OPERATION_ENABLED  # 3 + 4
        assert command(CONTROLWORD_DISABLE_VOLTAGE) == Cia402State.SWITCH_ON_DISABLED  # 9: 0x00
        drives.inject_fault(i)
        assert master.read_state(i) == Cia402State.FAULT  # fault reaction done at rest
        assert command(CONTROLWORD_SHUTDOWN) == Cia402State.FAULT  # only a fault reset leaves FAULT
        assert command(CONTROLWORD_FAULT_RESET) == Cia402State.SWITCH_ON_DISABLED  # 15: 0x80 rising edge
        assert node.sdo[0x603F].raw == 0  # error code cleared
        assert any(e.kind == "emcy" and "0x8611" in e.detail for e in master.events)


def test_pdos_on_sync_carry_the_position_one_cycle_later(cfg, clock):
    with open_bus(cfg) as db, open_bus(cfg) as mb, MockDrives(db, config=drive_cfg(), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(), clock=clock) as master:
        master.start()
        assert set(drives.states()) == {Cia402State.OPERATION_ENABLED}
        q0 = master.positions().copy()
        np.testing.assert_allclose(q0, drives.positions(), atol=COUNT)
        rate = np.array([0.5, -0.4, 0.3])  # [rad/s], within every joint's velocity limit
        sent, measured = [], []
        for k in range(1, 41):
            target = np.clip(q0 + rate * k * PERIOD, master.joints.lower, master.joints.upper)
            sample = run(master, clock, target)
            assert sample.fresh.all() and set(sample.states) == {Cia402State.OPERATION_ENABLED}
            sent.append(target)
            measured.append(sample.positions)
        sent, measured = np.array(sent), np.array(measured)
        # the TPDO of SYNC k reports the position reached on the target of SYNC k-1 (CSP, within limits)
        np.testing.assert_allclose(measured[1:], sent[:-1], atol=1.5 * COUNT)
        np.testing.assert_allclose(measured[0], q0, atol=COUNT)
        clock.advance(PERIOD)  # between SYNCs a drive completes the target it latched, and goes no further
        drives.check()
        np.testing.assert_allclose(drives.positions(), sent[-1], atol=COUNT)
        clock.advance(PERIOD)
        drives.check()
        np.testing.assert_allclose(drives.positions(), sent[-1], atol=COUNT)
        with pytest.raises(JointLimitError, match=r"rh_FFJ3 \(node 2\) = 3 rad is outside its range "
                                                  r"\[-0.261799, 1.5708\] rad"):
            master.set_targets(np.array([0.0, 3.0, 0.0]))


def test_a_target_jump_faults_its_drive_and_the_others_hold(cfg, clock):
    with open_bus(cfg) as db, open_bus(cfg) as mb, MockDrives(db, config=drive_cfg(), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(), clock=clock) as master:
        master.start()
        q0 = master.positions().copy()
        for _ in range(3):
            sample = run(master, clock, q0)
        jump = q0.copy()
        jump[0] = master.joints.upper[0] - 0.01  # far beyond velocity x period + the following error window
        assert jump[0] - q0[0] > master.joints.velocity[0] * PERIOD + 0.1 + 0.1
        run(master, clock, jump)
        for _ in range(5):
            sample = run(master, clock)
        assert master.held is not None and "rh_FFJ4" in master.held
        kinds = [e.kind for e in master.events]
        assert "drive_fault" in kinds and "hold" in kinds
        assert drives.states() == (Cia402State.FAULT, Cia402State.QUICK_STOP_ACTIVE, Cia402State.QUICK_STOP_ACTIVE)
        assert sample.states == drives.states()
        with pytest.raises(HandHeldError, match="rh_FFJ4"):
            master.set_targets(q0)
        held = drives.positions()
        master.recover()  # fault reset, re-enable at the actual positions: no jump
        assert set(drives.states()) == {Cia402State.OPERATION_ENABLED}
        sample = run(master, clock, held)
        np.testing.assert_allclose(sample.positions, held, atol=COUNT)


def test_profile_position_move_takes_the_trapezoid_time(cfg, clock):
    with open_bus(cfg) as db, open_bus(cfg) as mb, MockDrives(db, config=drive_cfg(), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(mode=OperationMode.PROFILE_POSITION), clock=clock) as master:
        master.start()
        v, a = 0.8, 4.0
        master.configure_profile(velocity=v, acceleration=a)
        q0 = master.positions().copy()
        target = q0.copy()
        target[1] = q0[1] + 0.6  # d = 0.6 > v^2 / a = 0.16: trapezoid
        expected = 0.6 / v + v / a
        master.set_targets(target)
        t0 = clock()
        reached = None
        for _ in range(200):
            sample = run(master, clock)
            if sample.statuswords[1] & STATUSWORD_TARGET_REACHED and reached is None and clock() > t0 + PERIOD:
                reached = sample.t
                break
        assert reached is not None
        # the set-point is taken at the first SYNC after set_targets; reported within one more cycle
        assert expected <= reached - t0 <= expected + 2 * PERIOD + 1e-9
        np.testing.assert_allclose(drives.positions(), target, atol=COUNT)


def test_a_silent_node_is_lost_by_heartbeat_and_the_others_quick_stop(cfg, clock):
    mcfg = master_cfg(heartbeat_period=0.02, heartbeat_timeout=1.0)  # 50 periods: no false alarm under load
    with open_bus(cfg) as raw, open_bus(cfg) as mb, FaultyBus(raw) as db, \
            MockDrives(db, config=drive_cfg(), clock=clock) as drives, Cia402Master(mb, mcfg, clock=clock) as master:
        master.start()
        run(master, clock)
        silent = 1
        db.silence(node_cob_ids(master.node_ids[silent]))
        deadline = time.monotonic() + 10.0
        while not master.lost and time.monotonic() < deadline:
            master.check()
            time.sleep(0.02)
        assert master.lost == (silent,)
        lost = [e for e in master.events if e.kind == "node_lost"]
        assert len(lost) == 1 and lost[0].node_id == 2 and "no heartbeat" in lost[0].detail
        drives.check()
        states = drives.states()
        assert states[0] == states[2] == Cia402State.QUICK_STOP_ACTIVE  # the others hold
        with pytest.raises(HandHeldError, match="node 2"):
            master.set_targets(master.positions())
        sample = run(master, clock)  # the master keeps monitoring the reachable nodes
        assert sample.fresh.tolist() == [True, False, True]
        with pytest.raises(NodeLostError, match="rh_FFJ3"):
            master.recover()
        db.unsilence()
        assert master.wait_heartbeats([silent], timeout=5.0) == []
        master.recover()
        assert set(drives.states()) == {Cia402State.OPERATION_ENABLED} and master.held is None
        assert run(master, clock, master.positions()).fresh.all()


def test_missing_tpdos_mark_a_node_lost_after_max_missed_cycles(cfg, clock):
    with open_bus(cfg) as raw, open_bus(cfg) as mb, FaultyBus(raw) as db, \
            MockDrives(db, config=drive_cfg(), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(max_missed_cycles=3, pdo_timeout=0.2), clock=clock) as master:
        master.start()
        db.silence([TPDO1_COB_BASE + master.node_ids[2]])
        fresh = [run(master, clock).fresh[2] for _ in range(3)]
        assert fresh == [False, False, False] and master.lost == (2,)
        assert drives.states()[:2] == (Cia402State.QUICK_STOP_ACTIVE, Cia402State.QUICK_STOP_ACTIVE)


def test_lost_pdo_frames_never_make_a_drive_jump(cfg, clock):
    ids = frozenset({SYNC_COB_ID} | {b + n for n in (1, 2, 3) for b in (RPDO1_COB_BASE, TPDO1_COB_BASE)})
    loss = FaultConfig(loss=0.1, ids=ids, seed=11)
    mcfg = master_cfg(max_missed_cycles=1000, pdo_timeout=0.01)
    with open_bus(cfg) as db, open_bus(cfg) as raw, FaultyBus(raw, loss) as mb, \
            MockDrives(db, config=drive_cfg(), clock=clock) as drives, Cia402Master(mb, mcfg, clock=clock) as master:
        master.start()
        q0 = master.positions().copy()
        vmax = master.joints.velocity
        last, last_sync = drives.positions(), np.array([d.last_sync for d in drives.drives])
        stale = 0
        for k in range(1, 81):
            target = np.clip(q0 + 0.15 * np.sin(0.1 * k), master.joints.lower, master.joints.upper)  # 1.5 rad/s
            sample = run(master, clock, target)
            now, sync = drives.positions(), np.array([d.last_sync for d in drives.drives])
            # never faster than the velocity limit (a lost SYNC or RPDO only delays the motion)
            assert np.all(np.abs(now - last) <= vmax * (sync - last_sync) + COUNT)
            fresh = sample.fresh
            np.testing.assert_allclose(sample.positions[fresh], now[fresh], atol=COUNT)  # fresh = true
            last, last_sync = now, sync
            stale += int((~sample.fresh).sum())
        assert stale > 0 and sum(mb.dropped.values()) > 0
        assert set(drives.states()) == {Cia402State.OPERATION_ENABLED} and master.held is None


def test_bus_off_raises_at_once_and_the_drives_hold_on_their_sync_watchdog(cfg, clock):
    with open_bus(cfg) as db, open_bus(cfg) as raw, FaultyBus(raw) as mb, \
            MockDrives(db, config=drive_cfg(sync_timeout=0.2), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(), clock=clock) as master:
        master.start()
        q0 = master.positions().copy()
        for k in range(1, 11):  # moving at 0.5 rad/s when the bus goes off
            run(master, clock, q0 + 0.5 * k * PERIOD)
        mb.bus_off()
        clock.advance(PERIOD)
        master.set_targets(q0 + 0.5 * 11 * PERIOD)
        with pytest.raises(BusOffError, match="SYNC watchdog") as err:
            master.cycle()
        assert isinstance(err.value.__cause__, can.CanOperationError)  # refused by the send, not waited for
        assert any(e.kind == "bus_off" for e in master.events)
        clock.advance(0.1)
        drives.check()
        assert set(drives.states()) == {Cia402State.OPERATION_ENABLED}  # within the watchdog time
        clock.advance(0.2)
        drives.check()
        assert set(drives.states()) == {Cia402State.QUICK_STOP_ACTIVE}
        clock.advance(1.0)
        drives.check()
        held = drives.positions()
        clock.advance(5.0)
        drives.check()
        np.testing.assert_allclose(drives.positions(), held, atol=0)  # braked to rest, holding
        assert np.all(held - q0 < 0.5 * 11 * PERIOD + 0.5 ** 2 / (2 * 4 * master.joints.acceleration) + COUNT)


def test_canopen_traffic_round_trips_through_blf(cfg, clock, tmp_path):
    path = tmp_path / "canopen.blf"
    with open_bus(cfg) as db, open_bus(cfg) as mb, tap(cfg, path), \
            MockDrives(db, config=drive_cfg(), clock=clock), Cia402Master(mb, master_cfg(), clock=clock) as master:
        master.start()
        q0 = master.positions().copy()
        samples = [run(master, clock, q0 + 0.001 * k) for k in range(1, 6)]
    frames = read_log(path)
    ids = {m.arbitration_id for m in frames}
    assert {SYNC_COB_ID, 0x000} <= ids  # SYNC and NMT
    for n in master.node_ids:
        assert {RPDO1_COB_BASE + n, TPDO1_COB_BASE + n, 0x600 + n, 0x580 + n, 0x700 + n} <= ids
    syncs = [k for k, m in enumerate(frames) if m.arbitration_id == SYNC_COB_ID]
    assert len(syncs) == len(samples)
    # the TPDOs after the last SYNC decode to the last sample's statuswords and positions
    last = {m.arbitration_id - TPDO1_COB_BASE: bytes(m.data) for m in frames[syncs[-1]:]
            if TPDO1_COB_BASE < m.arbitration_id <= TPDO1_COB_BASE + 0x7F}
    for i, n in enumerate(master.node_ids):
        sw, pos = int.from_bytes(last[n][:2], "little"), int.from_bytes(last[n][2:6], "little", signed=True)
        assert sw == samples[-1].statuswords[i] and pos / COUNTS_PER_RAD == pytest.approx(samples[-1].positions[i])


@pytest.mark.parametrize("robot", ["shadow_hand", "kcl_metamorphic"])
def test_one_drive_per_actuated_joint_of_the_hand(cfg, clock, robot):
    with open_bus(cfg) as db, open_bus(cfg) as mb, \
            MockDrives(db, config=DriveConfig(robot=robot, watchdog_period=None), clock=clock) as drives, \
            Cia402Master(mb, master_cfg(robot=robot, joints=None), clock=clock) as master:
        master.start()
        n = len(master.joints.names)
        assert n == {"shadow_hand": 20, "kcl_metamorphic": 13}[robot] and master.node_ids == tuple(range(1, n + 1))
        home = master.positions().copy()
        mid = (master.joints.lower + master.joints.upper) / 2
        target = home + np.clip(mid - home, -0.004, 0.004)
        sample = run(master, clock, target)
        sample = run(master, clock, target)
        assert sample.fresh.all()
        np.testing.assert_allclose(sample.positions, target, atol=1.5 * COUNT)
        np.testing.assert_allclose(drives.positions(), target, atol=1.5 * COUNT)
