"""CiA 402 joint drives over CANopen (the ``canopen`` package): mock drives and a master.

**A stand-in.** The Shadow Dexterous Hand's host link is EtherCAT (its palm's EtherCAT slave; Shadow's
``ros_ethercat`` driver), not CAN, and the KCL Metamorphic hand has no public protocol. To rehearse a
plan against drives that answer with real protocol timing and failure modes, each actuated joint of
those hands is modelled here as one CiA 402 position drive (the device profile real CAN joint modules
such as Schunk's LWA4P / Powerball run, at 500 kbit/s) on one CANopen bus. Nothing here speaks the
Shadow hand's EtherCAT protocol: a real Shadow hand needs its own driver.

The pieces (one python-can bus, two bus objects on it: the master's and the drives'):

- :class:`MockDrives`: one ``canopen.LocalNode`` per joint (node ids ``first_node_id, ...`` in the model's
  actuated order), with an object dictionary built in code (:func:`drive_object_dictionary`): 0x6040
  controlword, 0x6041 statusword, 0x6060/0x6061 mode, 0x6064 position actual, 0x607A target position,
  0x607D software limits, 0x6081/0x6083/0x6085 profile velocity, acceleration, quick stop deceleration,
  0x6065 following error window, 0x605A quick stop and 0x6007 abort connection option codes, 0x1017
  heartbeat producer time, RPDO1 (0x1400/0x1600: controlword + target position, COB-ID 0x200 + id,
  synchronous) and TPDO1 (0x1800/0x1A00: statusword + position actual, COB-ID 0x180 + id, every SYNC).
  The CiA 402 state machine (switch on disabled -> ready to switch on -> switched on -> operation
  enabled; quick stop active; fault reaction active -> fault; fault reset), profile position (mode 1)
  and cyclic synchronous position (mode 8). Motion is computed on an injectable clock at each SYNC.
- :class:`Cia402Master`: ``canopen.RemoteNode`` per joint on the master's bus: configures the drives by
  SDO, starts them with NMT, enables them with the controlword sequence 0x06, 0x07, 0x0F, then runs the
  cycle: RPDOs (controlword, target) then SYNC, and waits for every TPDO (statusword, position).

Units on the wire: positions in increments of 1/:data:`COUNTS_PER_RAD` rad, velocities [increments/s],
accelerations [increments/s^2]; the API is in radians (model order of the selected joints).

Safety (documented behaviour, tested):

- A node whose heartbeat stops for ``heartbeat_timeout`` (wall clock; heartbeats run in real time) or
  whose TPDO is missing ``max_missed_cycles`` cycles in a row is reported lost (:class:`CanEvent`
  ``node_lost``); the master then commands a **quick stop** to every other node (they brake at their
  quick stop deceleration and hold, powered, in QUICK STOP ACTIVE: option code 6) and refuses new
  targets (:class:`~hil.can.errors.HandHeldError`) until :meth:`Cia402Master.recover`.
- A drive in FAULT (e.g. a following error: a target jump the drive cannot follow) leads to the same
  hold; :meth:`Cia402Master.recover` resets the fault (controlword 0x80) and re-enables.
- A lost RPDO leaves the drive at its previous target (no jump); a lost TPDO is reported as a stale
  sample (``DriveSample.fresh``). A TPDO counts for a cycle only if its frame timestamp (python-can:
  seconds since the epoch, from the interface) is not before that cycle's SYNC, so a late answer to an
  earlier SYNC is never taken for a fresh one.
- Bus off: every send raises :class:`~hil.can.errors.BusOffError` at once (no hang); the drives, which no
  longer see SYNC, run their SYNC watchdog (``sync_timeout``) and execute the abort connection option
  (0x6007 = 3: quick stop): they brake and hold.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, IntEnum
from typing import Any, NamedTuple

import can
import canopen
import numpy as np
from canopen import objectdictionary as od
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from electrograsp.errors import ConfigError, InvalidInputError

from . import _motion
from .clock import Clock, monotonic
from .errors import BusOffError, DriveFaultError, HandHeldError, HilCanError, JointLimitError, NodeLostError
from .events import CanEvent

__all__ = [
    "ABORT_CONNECTION_QUICK_STOP",
    "CONTROLWORD_DISABLE_OPERATION",
    "CONTROLWORD_DISABLE_VOLTAGE",
    "CONTROLWORD_ENABLE_OPERATION",
    "CONTROLWORD_FAULT_RESET",
    "CONTROLWORD_NEW_SET_POINT",
    "CONTROLWORD_QUICK_STOP",
    "CONTROLWORD_SHUTDOWN",
    "CONTROLWORD_SWITCH_ON",
    "COUNTS_PER_RAD",
    "DEVICE_TYPE_SERVO",
    "EMCY_FOLLOWING_ERROR",
    "EMCY_SYNC_LOSS",
    "RPDO1_COB_BASE",
    "STATUSWORD_FOLLOWING_ERROR",
    "STATUSWORD_INTERNAL_LIMIT",
    "STATUSWORD_SET_POINT_ACK",
    "STATUSWORD_TARGET_REACHED",
    "SYNC_COB_ID",
    "TPDO1_COB_BASE",
    "Cia402Master",
    "Cia402State",
    "DriveConfig",
    "DriveSample",
    "MasterConfig",
    "MockDrive",
    "MockDrives",
    "OperationMode",
    "decode_statusword",
    "drive_joints",
    "drive_object_dictionary",
    "node_cob_ids",
    "statusword",
]

log = logging.getLogger(__name__)

#: Position increments per radian on the wire (a resolution of 1e-5 rad).
COUNTS_PER_RAD = 100_000
#: 0x1000 device type: CiA 402 (0x0192), servo drive (0x0002 in the upper word).
DEVICE_TYPE_SERVO = 0x0002_0192

# controlword commands (CiA 402, bits 7 and 3..0)
CONTROLWORD_SHUTDOWN = 0x06
CONTROLWORD_SWITCH_ON = 0x07
CONTROLWORD_ENABLE_OPERATION = 0x0F
CONTROLWORD_DISABLE_VOLTAGE = 0x00
CONTROLWORD_QUICK_STOP = 0x02
CONTROLWORD_DISABLE_OPERATION = 0x07
CONTROLWORD_FAULT_RESET = 0x80
#: Profile position: bit 4 new set-point (rising edge), bit 5 change set immediately.
CONTROLWORD_NEW_SET_POINT = 0x10
_CONTROLWORD_CHANGE_IMMEDIATELY = 0x20

# statusword bits besides the state bits
_SW_VOLTAGE_ENABLED = 1 << 4
_SW_QUICK_STOP = 1 << 5  # 1: quick stop NOT active
_SW_REMOTE = 1 << 9
STATUSWORD_TARGET_REACHED = 1 << 10
STATUSWORD_INTERNAL_LIMIT = 1 << 11
STATUSWORD_SET_POINT_ACK = 1 << 12  # profile position: set-point acknowledged; CSP: drive follows the target
STATUSWORD_FOLLOWING_ERROR = 1 << 13

#: EMCY error codes the mock drives send (CiA 402 / CiA 301).
EMCY_FOLLOWING_ERROR = 0x8611
EMCY_SYNC_LOSS = 0x8100  # communication: SYNC (the master) lost
#: 0x6007 abort connection option code: 3 = quick stop.
ABORT_CONNECTION_QUICK_STOP = 3
_ABORT_FAULT, _ABORT_DISABLE_VOLTAGE = 1, 2
#: 0x605A quick stop option codes the mock supports: 2 = brake, then switch on disabled; 6 = brake, stay in
#: QUICK STOP ACTIVE (powered, holding): the default here, a hand that holds an object must not go limp.
_QUICK_STOP_OPTIONS = (2, 6)
_QUICK_STOP_HOLD = 6

SYNC_COB_ID = 0x80
RPDO1_COB_BASE = 0x200
TPDO1_COB_BASE = 0x180
_EMCY_COB_BASE, _SDO_TX_BASE, _SDO_RX_BASE, _HEARTBEAT_BASE = 0x80, 0x580, 0x600, 0x700
#: RPDO1 mapping: controlword (16 bit), target position (32 bit); TPDO1: statusword, position actual.
_RPDO1_MAP = (0x6040_0010, 0x607A_0020)
_TPDO1_MAP = (0x6041_0010, 0x6064_0020)
#: Transmission type 1: synchronous, every SYNC.
_SYNCHRONOUS = 1
_SDO_ABORT_VALUE_RANGE = 0x0609_0030
#: Receive timeout [s] of the networks' notifier threads: how long closing one may take.
NOTIFIER_POLL_S = 0.05
#: NMT state code of OPERATIONAL in heartbeats.
_NMT_OPERATIONAL = 5
_INT32 = (-(2 ** 31), 2 ** 31 - 1)


class OperationMode(IntEnum):
    """0x6060 modes of operation used here."""

    PROFILE_POSITION = 1
    CYCLIC_SYNC_POSITION = 8


class Cia402State(Enum):
    """The CiA 402 power state machine."""

    NOT_READY_TO_SWITCH_ON = "not ready to switch on"
    SWITCH_ON_DISABLED = "switch on disabled"
    READY_TO_SWITCH_ON = "ready to switch on"
    SWITCHED_ON = "switched on"
    OPERATION_ENABLED = "operation enabled"
    QUICK_STOP_ACTIVE = "quick stop active"
    FAULT_REACTION_ACTIVE = "fault reaction active"
    FAULT = "fault"


#: Statusword state bits (0-3, 5, 6) of each state, and whether the power stage is on (bit 4).
_STATE_BITS = {
    Cia402State.NOT_READY_TO_SWITCH_ON: (0x0000, False),
    Cia402State.SWITCH_ON_DISABLED: (0x0040, False),
    Cia402State.READY_TO_SWITCH_ON: (0x0021, True),
    Cia402State.SWITCHED_ON: (0x0023, True),
    Cia402State.OPERATION_ENABLED: (0x0027, True),
    Cia402State.QUICK_STOP_ACTIVE: (0x0007, True),
    Cia402State.FAULT_REACTION_ACTIVE: (0x000F, True),
    Cia402State.FAULT: (0x0008, False),
}


def statusword(state: Cia402State, extra: int = 0) -> int:
    """The statusword of ``state`` (with remote bit 9 and the power bit 4 where it applies), OR ``extra``."""
    bits, powered = _STATE_BITS[state]
    return bits | (_SW_VOLTAGE_ENABLED if powered else 0) | _SW_REMOTE | extra


def decode_statusword(sw: int) -> Cia402State:
    """The state a statusword reports (CiA 402 masks 0x4F / 0x6F)."""
    if sw & 0x4F == 0x00:
        return Cia402State.NOT_READY_TO_SWITCH_ON
    if sw & 0x4F == 0x40:
        return Cia402State.SWITCH_ON_DISABLED
    if sw & 0x6F == 0x21:
        return Cia402State.READY_TO_SWITCH_ON
    if sw & 0x6F == 0x23:
        return Cia402State.SWITCHED_ON
    if sw & 0x6F == 0x27:
        return Cia402State.OPERATION_ENABLED
    if sw & 0x6F == 0x07:
        return Cia402State.QUICK_STOP_ACTIVE
    if sw & 0x4F == 0x0F:
        return Cia402State.FAULT_REACTION_ACTIVE
    if sw & 0x4F == 0x08:
        return Cia402State.FAULT
    raise ValueError(f"statusword 0x{sw:04X} encodes no CiA 402 state")


def node_cob_ids(node_id: int) -> frozenset[int]:
    """Every COB-ID node ``node_id`` sends on: EMCY, TPDO1-4, SDO response, heartbeat (to silence it)."""
    return frozenset({_EMCY_COB_BASE + node_id, _SDO_TX_BASE + node_id, _HEARTBEAT_BASE + node_id,
                      *(TPDO1_COB_BASE + k * 0x100 + node_id for k in range(4))})


def _counts(q: float) -> int:
    return int(min(max(round(q * COUNTS_PER_RAD), _INT32[0]), _INT32[1]))


def _var(name: str, index: int, subindex: int, data_type: int, access: str, default: int) -> od.ODVariable:
    var = od.ODVariable(name, index, subindex)
    var.data_type = data_type
    var.access_type = access
    var.default = default
    return var


def _record(name: str, index: int, members: Sequence[tuple[str, int, str, int]]) -> od.ODRecord:
    rec = od.ODRecord(name, index)
    rec.add_member(_var("Highest sub-index supported", index, 0, od.UNSIGNED8, "ro", len(members)))
    for sub, (member, data_type, access, default) in enumerate(members, start=1):
        rec.add_member(_var(member, index, sub, data_type, access, default))
    return rec


def drive_object_dictionary(node_id: int, lower: float, upper: float, velocity: float, acceleration: float, *,
                            heartbeat_ms: int = 100, quick_stop_deceleration: float | None = None,
                            following_error_window: float = 0.1) -> od.ObjectDictionary:
    """The object dictionary of one mock drive (also the master's view of it).

    ``lower``/``upper`` [rad] the software position limits (0x607D), ``velocity`` [rad/s] the profile and
    maximum velocity, ``acceleration`` [rad/s^2] the profile acceleration, ``quick_stop_deceleration``
    [rad/s^2] (default 4x ``acceleration``), ``following_error_window`` [rad]. PDO mappings are fixed
    (read-only) and complete in the dictionary, so both sides can ``read(from_od=True)`` them.
    """
    qs = 4.0 * acceleration if quick_stop_deceleration is None else quick_stop_deceleration
    d = od.ObjectDictionary()
    d.node_id = node_id
    d.bitrate = 500_000
    u8, u16, u32, i8, i16, i32 = od.UNSIGNED8, od.UNSIGNED16, od.UNSIGNED32, od.INTEGER8, od.INTEGER16, od.INTEGER32
    d.add_object(_var("Device type", 0x1000, 0, u32, "ro", DEVICE_TYPE_SERVO))
    d.add_object(_var("Error register", 0x1001, 0, u8, "ro", 0))
    d.add_object(_var("Producer heartbeat time", 0x1017, 0, u16, "rw", heartbeat_ms))
    d.add_object(_record("Identity object", 0x1018, [("Vendor-ID", u32, "ro", 0), ("Product code", u32, "ro", 402),
                                                     ("Revision number", u32, "ro", 1),
                                                     ("Serial number", u32, "ro", node_id)]))
    d.add_object(_record("RPDO1 communication parameter", 0x1400,
                         [("COB-ID used by RPDO", u32, "ro", RPDO1_COB_BASE + node_id),
                          ("Transmission type", u8, "ro", _SYNCHRONOUS)]))
    d.add_object(_record("RPDO1 mapping parameter", 0x1600,
                         [(f"Application object {k + 1}", u32, "ro", m) for k, m in enumerate(_RPDO1_MAP)]))
    d.add_object(_record("TPDO1 communication parameter", 0x1800,
                         [("COB-ID used by TPDO", u32, "ro", TPDO1_COB_BASE + node_id),
                          ("Transmission type", u8, "ro", _SYNCHRONOUS)]))
    d.add_object(_record("TPDO1 mapping parameter", 0x1A00,
                         [(f"Application object {k + 1}", u32, "ro", m) for k, m in enumerate(_TPDO1_MAP)]))
    d.add_object(_var("Error code", 0x603F, 0, u16, "ro", 0))
    d.add_object(_var("Controlword", 0x6040, 0, u16, "rw", 0))
    d.add_object(_var("Statusword", 0x6041, 0, u16, "ro", 0))
    d.add_object(_var("Abort connection option code", 0x6007, 0, i16, "rw", ABORT_CONNECTION_QUICK_STOP))
    d.add_object(_var("Quick stop option code", 0x605A, 0, i16, "rw", _QUICK_STOP_HOLD))
    d.add_object(_var("Modes of operation", 0x6060, 0, i8, "rw", int(OperationMode.CYCLIC_SYNC_POSITION)))
    d.add_object(_var("Modes of operation display", 0x6061, 0, i8, "ro", 0))
    d.add_object(_var("Position actual value", 0x6064, 0, i32, "ro", 0))
    d.add_object(_var("Following error window", 0x6065, 0, u32, "rw", _counts(following_error_window)))
    d.add_object(_var("Target position", 0x607A, 0, i32, "rw", 0))
    d.add_object(_record("Software position limit", 0x607D, [("Min position limit", i32, "ro", _counts(lower)),
                                                            ("Max position limit", i32, "ro", _counts(upper))]))
    d.add_object(_var("Max profile velocity", 0x607F, 0, u32, "ro", _counts(velocity)))
    d.add_object(_var("Profile velocity", 0x6081, 0, u32, "rw", _counts(velocity)))
    d.add_object(_var("Profile acceleration", 0x6083, 0, u32, "rw", _counts(acceleration)))
    d.add_object(_var("Quick stop deceleration", 0x6085, 0, u32, "rw", _counts(qs)))
    return d


class _Joints(NamedTuple):
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    home: np.ndarray


def drive_joints(robot: str, joints: Sequence[str] | None = None) -> _Joints:
    """Names and limits (rad, rad/s, rad/s^2) and home pose of the robot's actuated joints (or the listed
    ones, in the model's order), one drive each."""
    from electrograsp import robots

    model = robots.load(robot)
    names = list(model.actuated)
    if joints is None:
        idx = list(range(len(names)))
    else:
        unknown = [j for j in joints if j not in names]
        if unknown or not joints:
            raise ConfigError(f"joints {unknown or list(joints)} are not actuated joints of {robot!r}; valid: "
                              f"{', '.join(names)}")
        idx = sorted(names.index(j) for j in set(joints))
    pick = lambda a: np.asarray(a, dtype=float)[idx]  # noqa: E731
    return _Joints(tuple(names[i] for i in idx), pick(model.lower), pick(model.upper), pick(model.velocity),
                   pick(model.acceleration), pick(model.home))


def _check_node_ids(first: int, n: int) -> None:
    if not (isinstance(first, int) and 1 <= first and first + n - 1 <= 127):
        raise ConfigError(f"node ids {first}..{first + n - 1} are outside CANopen's 1..127 ({n} joints)")


# ---------------------------------------------------------------------------------------------- mock
@dataclass(frozen=True)
class DriveConfig:
    """The mock drives (one per joint)."""

    robot: str = "shadow_hand"  # robot whose actuated joints get a drive: shadow_hand or kcl_metamorphic
    joints: tuple[str, ...] | None = None  # a subset of its actuated joints; None: all
    first_node_id: int = 1  # node id of the first joint, then consecutive (model order)
    heartbeat_ms: int = 100  # 0x1017 producer heartbeat time at boot [ms] (the master sets its own)
    following_error_window: float = 0.1  # [rad] 0x6065: a larger gap between target and position faults
    quick_stop_factor: float = 4.0  # quick stop deceleration 0x6085 = this x the joint's acceleration limit
    sync_timeout: float | None = 0.2  # [s] CSP SYNC watchdog: no SYNC this long -> abort connection option
    watchdog_period: float | None = 0.02  # [s] background check of the watchdog; None: call check() yourself
    initial: tuple[float, ...] | None = None  # [rad] start positions (selected joints); None: home pose

    def __post_init__(self) -> None:
        if self.sync_timeout is not None and not self.sync_timeout > 0.0:
            raise ConfigError(f"DriveConfig.sync_timeout must be > 0 s or None, got {self.sync_timeout!r}")
        if self.watchdog_period is not None and not self.watchdog_period > 0.0:
            raise ConfigError(f"DriveConfig.watchdog_period must be > 0 s or None, got {self.watchdog_period!r}")
        if not self.following_error_window > 0.0 or not self.quick_stop_factor > 0.0:
            raise ConfigError("DriveConfig.following_error_window and quick_stop_factor must be > 0")


class MockDrive:
    """One CiA 402 position drive: state machine, modes 1 (profile) and 8 (cyclic synchronous) position.

    All methods are called with the owning :class:`MockDrives`' lock held. Positions are in radians.
    """

    def __init__(self, node: canopen.LocalNode, joint: str, lower: float, upper: float, velocity: float,
                 acceleration: float, position: float, config: DriveConfig, now: float) -> None:
        self.node = node
        self.joint = joint
        self.lower, self.upper = lower, upper
        self.max_velocity = velocity
        self.profile_velocity = velocity
        self.profile_acceleration = acceleration
        self.quick_stop_deceleration = config.quick_stop_factor * acceleration
        self.following_error_window = config.following_error_window
        self.sync_timeout = config.sync_timeout
        self.quick_stop_option = _QUICK_STOP_HOLD
        self.abort_option = ABORT_CONNECTION_QUICK_STOP
        self.state = Cia402State.SWITCH_ON_DISABLED  # transition 1 (self-test done) at boot
        self.mode = OperationMode.CYCLIC_SYNC_POSITION
        self.controlword = 0
        self.position = float(position)
        self.velocity = 0.0
        self.target = float(position)  # 0x607A [rad]
        self.demand = float(position)  # the position the drive follows (CSP) [rad]
        self.error_code = 0
        self.following_error = False
        self.internal_limit = False
        self.set_point_ack = False
        self._motion = _motion.rest(position, now)
        self._t = now
        #: clock time [s] of the last SYNC this drive processed, and how many it processed
        self.last_sync = now
        self.syncs = 0

    # ------------------------------------------------------------------ state machine
    def apply_controlword(self, cw: int, now: float) -> None:
        """Process a controlword (by SDO at once, by RPDO at the SYNC)."""
        self.advance(now)
        previous, self.controlword = self.controlword, cw
        s = self.state
        if s == Cia402State.FAULT:
            if cw & CONTROLWORD_FAULT_RESET and not previous & CONTROLWORD_FAULT_RESET:  # transition 15
                self.error_code = 0
                self.following_error = False
                self._enter(Cia402State.SWITCH_ON_DISABLED, now)
            return
        if s in (Cia402State.FAULT_REACTION_ACTIVE, Cia402State.NOT_READY_TO_SWITCH_ON) or cw & 0x80:
            return
        if not cw & 0x02:
            command = "disable voltage"
        elif not cw & 0x04:
            command = "quick stop"
        elif not cw & 0x01:
            command = "shutdown"
        elif not cw & 0x08:
            command = "switch on"  # = disable operation
        else:
            command = "enable operation"
        new = s
        if s == Cia402State.SWITCH_ON_DISABLED:
            new = Cia402State.READY_TO_SWITCH_ON if command == "shutdown" else s  # 2
        elif s == Cia402State.READY_TO_SWITCH_ON:
            new = {"switch on": Cia402State.SWITCHED_ON, "enable operation": Cia402State.OPERATION_ENABLED,  # 3 (+4)
                   "disable voltage": Cia402State.SWITCH_ON_DISABLED,  # 7
                   "quick stop": Cia402State.SWITCH_ON_DISABLED}.get(command, s)
        elif s == Cia402State.SWITCHED_ON:
            new = {"enable operation": Cia402State.OPERATION_ENABLED, "shutdown": Cia402State.READY_TO_SWITCH_ON,
                   "disable voltage": Cia402State.SWITCH_ON_DISABLED,  # 4, 6, 10
                   "quick stop": Cia402State.SWITCH_ON_DISABLED}.get(command, s)
        elif s == Cia402State.OPERATION_ENABLED:
            new = {"switch on": Cia402State.SWITCHED_ON, "shutdown": Cia402State.READY_TO_SWITCH_ON,  # 5, 8
                   "disable voltage": Cia402State.SWITCH_ON_DISABLED,  # 9
                   "quick stop": Cia402State.QUICK_STOP_ACTIVE}.get(command, s)  # 11
        elif s == Cia402State.QUICK_STOP_ACTIVE:
            new = {"disable voltage": Cia402State.SWITCH_ON_DISABLED,  # 12
                   "enable operation": Cia402State.OPERATION_ENABLED}.get(command, s)  # 16
        if new != s:
            self._enter(new, now)
        if self.state == Cia402State.OPERATION_ENABLED and self.mode == OperationMode.PROFILE_POSITION:
            rising = cw & CONTROLWORD_NEW_SET_POINT and not previous & CONTROLWORD_NEW_SET_POINT
            if rising:  # a new set-point: move from where the axis is (bit 5 is always honoured)
                self._motion = _motion.plan_move(self.position, self.velocity, self.target, self.profile_velocity,
                                                 self.profile_acceleration, t0=now)
            self.set_point_ack = bool(cw & CONTROLWORD_NEW_SET_POINT)

    def _enter(self, state: Cia402State, now: float) -> None:
        log.debug("drive %d (%s): %s -> %s", self.node.id, self.joint, self.state.value, state.value)
        self.state = state
        if state == Cia402State.OPERATION_ENABLED:
            self.demand = self.clamp(self.target)  # follow 0x607A from here (the master set it to the actual)
            self._motion = _motion.rest(self.position, now)
            self.last_sync = now
        elif state in (Cia402State.QUICK_STOP_ACTIVE, Cia402State.FAULT_REACTION_ACTIVE):
            self._motion = _motion.plan_velocity(self.position, self.velocity, 0.0, self.quick_stop_deceleration,
                                                 t0=now)
        else:
            self.velocity = 0.0
            self._motion = _motion.rest(self.position, now)

    def fault(self, code: int, now: float, detail: str = "") -> None:
        """Enter FAULT REACTION ACTIVE (brake), then FAULT; send EMCY ``code``."""
        self.advance(now)
        self._fault(code, now, detail)

    def _fault(self, code: int, now: float, detail: str) -> None:
        if self.state in (Cia402State.FAULT, Cia402State.FAULT_REACTION_ACTIVE):
            return
        log.warning("drive %d (%s): fault 0x%04X %s", self.node.id, self.joint, code, detail)
        self.error_code = code
        self._enter(Cia402State.FAULT_REACTION_ACTIVE, now)
        try:
            self.node.emcy.send(code, register=0x01)
        except can.CanError as exc:
            log.warning("drive %d: EMCY not sent: %s", self.node.id, exc)
        self.advance(now)

    def clamp(self, q: float) -> float:
        """``q`` within the software position limits; sets the internal-limit bit when it was outside."""
        self.internal_limit = not self.lower <= q <= self.upper
        return min(max(q, self.lower), self.upper)

    def hold(self, now: float) -> None:
        """Stand still where the axis is (after a mode change)."""
        self.advance(now)
        self.velocity = 0.0
        self._motion = _motion.rest(self.position, now)

    # ------------------------------------------------------------------ motion
    def advance(self, now: float) -> None:
        """Move the axis from the last update to ``now``."""
        dt = now - self._t
        if dt < 0.0:
            return
        self._t = now
        s = self.state
        if s == Cia402State.OPERATION_ENABLED:
            if self.mode == OperationMode.CYCLIC_SYNC_POSITION:
                if dt > 0.0:
                    reach = self.max_velocity * dt
                    step = min(max(self.demand - self.position, -reach), reach)
                    self.position += step
                    self.velocity = step / dt
                gap = abs(self.demand - self.position)
                if gap > self.following_error_window:
                    self.following_error = True
                    self._fault(EMCY_FOLLOWING_ERROR, now, f"following error {gap:.4g} rad > window "
                                                          f"{self.following_error_window:g} rad")
            else:
                self.position, self.velocity = self._motion.state(now)
        elif s in (Cia402State.QUICK_STOP_ACTIVE, Cia402State.FAULT_REACTION_ACTIVE):
            self.position, self.velocity = self._motion.state(now)
            if not self._motion.moving(now):
                self.velocity = 0.0
                if s == Cia402State.FAULT_REACTION_ACTIVE:
                    self.state = Cia402State.FAULT  # transition 14
                elif self.quick_stop_option == 2:
                    self._enter(Cia402State.SWITCH_ON_DISABLED, now)
        else:
            self.velocity = 0.0

    def statusword(self) -> int:
        extra = STATUSWORD_FOLLOWING_ERROR if self.following_error else 0
        if self.internal_limit:
            extra |= STATUSWORD_INTERNAL_LIMIT
        if self.state == Cia402State.OPERATION_ENABLED:
            if self.mode == OperationMode.PROFILE_POSITION:
                if not self._motion.moving(self._t):
                    extra |= STATUSWORD_TARGET_REACHED
                if self.set_point_ack:
                    extra |= STATUSWORD_SET_POINT_ACK
            else:
                extra |= STATUSWORD_SET_POINT_ACK  # CSP: the drive follows the target
                if abs(self.demand - self.position) <= 1.0 / COUNTS_PER_RAD:
                    extra |= STATUSWORD_TARGET_REACHED
        elif self.state == Cia402State.QUICK_STOP_ACTIVE and not self._motion.moving(self._t):
            extra |= STATUSWORD_TARGET_REACHED  # halted
        return statusword(self.state, extra)

    def on_sync(self, now: float, rpdo: tuple[int, int] | None) -> None:
        """At SYNC: advance the motion, apply the RPDO received since the last SYNC (if any)."""
        self.syncs += 1
        self.last_sync = now
        self.advance(now)
        if rpdo is not None:
            cw, target_counts = rpdo
            self.target = target_counts / COUNTS_PER_RAD
            if self.state == Cia402State.OPERATION_ENABLED and self.mode == OperationMode.CYCLIC_SYNC_POSITION:
                self.demand = self.clamp(self.target)
            self.apply_controlword(cw, now)

    def watchdog(self, now: float) -> None:
        """The CSP SYNC watchdog: no SYNC for ``sync_timeout`` -> abort connection option (0x6007)."""
        self.advance(now)
        if (self.sync_timeout is None or self.state != Cia402State.OPERATION_ENABLED
                or self.mode != OperationMode.CYCLIC_SYNC_POSITION or now - self.last_sync <= self.sync_timeout):
            return
        log.warning("drive %d (%s): no SYNC for %.3g s, abort connection option %d", self.node.id, self.joint,
                    now - self.last_sync, self.abort_option)
        if self.abort_option == _ABORT_FAULT:
            self._fault(EMCY_SYNC_LOSS, now, "SYNC lost")
            return
        try:
            self.node.emcy.send(EMCY_SYNC_LOSS, register=0x10)
        except can.CanError:
            pass
        if self.abort_option == ABORT_CONNECTION_QUICK_STOP:
            self._enter(Cia402State.QUICK_STOP_ACTIVE, now)
        elif self.abort_option == _ABORT_DISABLE_VOLTAGE:
            self._enter(Cia402State.SWITCH_ON_DISABLED, now)


class MockDrives:
    """CiA 402 drives, one ``canopen.LocalNode`` per joint, on one python-can bus (a stand-in for the Shadow
    hand's EtherCAT link, and for the KCL Metamorphic hand, which has no public protocol).

    Context manager: boots the nodes (boot-up message, PRE-OPERATIONAL, heartbeat), serves SDO, NMT,
    SYNC and PDOs on the network's notifier thread, and runs the SYNC watchdog; on exit stops the
    heartbeats, the watchdog and the notifier. The bus is not shut down.
    """

    def __init__(self, bus: can.BusABC, *, config: DriveConfig | None = None, clock: Clock = monotonic) -> None:
        self.bus = bus
        self.config = DriveConfig() if config is None else config
        self.clock = clock
        self.joints = drive_joints(self.config.robot, self.config.joints)
        n = len(self.joints.names)
        _check_node_ids(self.config.first_node_id, n)
        initial = self.joints.home if self.config.initial is None else np.asarray(self.config.initial, dtype=float)
        if initial.shape != (n,):
            raise ConfigError(f"DriveConfig.initial needs {n} positions [rad], got shape {initial.shape}")
        self.network = canopen.Network(bus)
        self.network.NOTIFIER_CYCLE = NOTIFIER_POLL_S
        self._lock = threading.RLock()
        self._rpdo_new: dict[int, tuple[int, int]] = {}
        self.drives: list[MockDrive] = []
        now = clock()
        for i, name in enumerate(self.joints.names):
            nid = self.config.first_node_id + i
            d = drive_object_dictionary(nid, self.joints.lower[i], self.joints.upper[i], self.joints.velocity[i],
                                        self.joints.acceleration[i], heartbeat_ms=self.config.heartbeat_ms,
                                        quick_stop_deceleration=self.config.quick_stop_factor
                                        * self.joints.acceleration[i],
                                        following_error_window=self.config.following_error_window)
            node = canopen.LocalNode(nid, d)
            self.network.add_node(node)
            position = min(max(float(initial[i]), self.joints.lower[i]), self.joints.upper[i])
            drive = MockDrive(node, name, self.joints.lower[i], self.joints.upper[i], self.joints.velocity[i],
                              self.joints.acceleration[i], position, self.config, now)
            node.add_read_callback(self._reader(drive))
            node.add_write_callback(self._writer(drive))
            self.drives.append(drive)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._started = False

    @property
    def node_ids(self) -> tuple[int, ...]:
        return tuple(d.node.id for d in self.drives)

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> MockDrives:
        self.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def start(self) -> None:
        """Connect to the bus and boot every node (idempotent)."""
        if self._started:
            return
        self._started = True
        try:
            self._boot()
        except BaseException:
            self.close()
            raise

    def _boot(self) -> None:
        self.network.connect()
        self.network.subscribe(SYNC_COB_ID, self._on_sync)
        for drive in self.drives:
            node = drive.node
            node.rpdo.read(from_od=True)
            node.tpdo.read(from_od=True)
            node.rpdo[1].add_callback(self._rpdo_callback(drive))
            node.nmt.send_command(0x81)  # reset node: boot-up message (state INITIALISING)
            node.nmt.send_command(0x80)  # -> PRE-OPERATIONAL, heartbeat producer starts (0x1017)
        if self.config.watchdog_period is not None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._watch, name="MockDrives-watchdog", daemon=True)
            self._thread.start()
        log.info("mock CiA 402 drives: %s nodes %s (%s) on %s", self.config.robot, list(self.node_ids),
                 ", ".join(self.joints.names), self.bus.channel_info)

    def close(self) -> None:
        """Stop heartbeats, watchdog and notifier (idempotent); the bus stays open."""
        if not self._started:
            return
        self._started = False
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for drive in self.drives:
            drive.node.nmt.stop_heartbeat()
            drive.node.pdo.stop()
        if self.network.notifier is not None:
            self.network.notifier.stop(timeout=2.0)
            self.network.notifier = None

    def _watch(self) -> None:
        while not self._stop.wait(self.config.watchdog_period):
            try:
                self.check()
            except Exception:  # noqa: BLE001 - the watchdog must keep running
                log.exception("MockDrives watchdog")

    def check(self, now: float | None = None) -> None:
        """Advance every drive to ``now`` (default the clock) and run the SYNC watchdogs."""
        now = self.clock() if now is None else now
        with self._lock:
            for drive in self.drives:
                drive.watchdog(now)

    # ------------------------------------------------------------------ faults and truth
    def inject_fault(self, index: int, code: int = EMCY_FOLLOWING_ERROR) -> None:
        """Make drive ``index`` (position in ``joints.names``) fault with EMCY ``code``."""
        with self._lock:
            self.drives[index].fault(code, self.clock(), "injected")

    def positions(self) -> np.ndarray:
        """True positions (n,) [rad] as of each drive's last update."""
        with self._lock:
            return np.array([d.position for d in self.drives])

    def states(self) -> tuple[Cia402State, ...]:
        with self._lock:
            return tuple(d.state for d in self.drives)

    # ------------------------------------------------------------------ the CANopen side
    def _rpdo_callback(self, drive: MockDrive):
        def on_rpdo(pdo_map) -> None:
            cw, target = pdo_map[0].raw, pdo_map[1].raw
            with self._lock:
                self._rpdo_new[drive.node.id] = (cw, target)

        return on_rpdo

    def _on_sync(self, can_id: int, data: bytes, timestamp: float) -> None:
        now = self.clock()
        with self._lock:
            for drive in self.drives:
                if drive.node.nmt.state != "OPERATIONAL":
                    continue
                try:
                    drive.on_sync(now, self._rpdo_new.pop(drive.node.id, None))
                    tpdo = drive.node.tpdo[1]
                    tpdo[0].raw = drive.statusword()
                    tpdo[1].raw = _counts(drive.position)
                    tpdo.transmit()
                except can.CanError as exc:
                    log.debug("drive %d: TPDO not sent: %s", drive.node.id, exc)
                except Exception:  # noqa: BLE001 - one drive's error must not silence the others
                    log.exception("drive %d: SYNC handling failed", drive.node.id)

    def _reader(self, drive: MockDrive):
        def read(index: int, subindex: int, od: od.ODVariable):
            with self._lock:
                if index == 0x6041:
                    drive.advance(self.clock())
                    return drive.statusword()
                if index == 0x6064:
                    drive.advance(self.clock())
                    return _counts(drive.position)
                return {0x6040: drive.controlword, 0x6061: int(drive.mode), 0x607A: _counts(drive.target),
                        0x603F: drive.error_code, 0x1001: 0x01 if drive.error_code else 0,
                        0x605A: drive.quick_stop_option, 0x6007: drive.abort_option,
                        0x6081: _counts(drive.profile_velocity), 0x6083: _counts(drive.profile_acceleration),
                        0x6085: _counts(drive.quick_stop_deceleration),
                        0x6065: _counts(drive.following_error_window)}.get(index)

        return read

    def _writer(self, drive: MockDrive):
        def write(index: int, subindex: int, od: od.ODVariable, data: bytes) -> None:
            value = od.decode_raw(data)
            with self._lock:
                now = self.clock()
                if index == 0x6040:
                    drive.apply_controlword(value, now)
                elif index == 0x6060:
                    if value not in tuple(OperationMode):
                        raise SdoAbortedError(_SDO_ABORT_VALUE_RANGE)
                    drive.advance(now)
                    drive.mode = OperationMode(value)
                    drive.hold(now)
                elif index == 0x607A:
                    drive.target = value / COUNTS_PER_RAD
                    csp = drive.mode == OperationMode.CYCLIC_SYNC_POSITION
                    if drive.state == Cia402State.OPERATION_ENABLED and csp:
                        drive.demand = drive.clamp(drive.target)
                elif index in (0x6081, 0x6083, 0x6085, 0x6065):
                    if value <= 0:
                        raise SdoAbortedError(_SDO_ABORT_VALUE_RANGE)
                    if index == 0x6081:
                        drive.profile_velocity = min(value / COUNTS_PER_RAD, drive.max_velocity)
                    elif index == 0x6083:
                        drive.profile_acceleration = value / COUNTS_PER_RAD
                    elif index == 0x6085:
                        drive.quick_stop_deceleration = value / COUNTS_PER_RAD
                    else:
                        drive.following_error_window = value / COUNTS_PER_RAD
                elif index == 0x605A:
                    if value not in _QUICK_STOP_OPTIONS:
                        raise SdoAbortedError(_SDO_ABORT_VALUE_RANGE)
                    drive.quick_stop_option = value
                elif index == 0x6007:
                    if value not in (0, _ABORT_FAULT, _ABORT_DISABLE_VOLTAGE, ABORT_CONNECTION_QUICK_STOP):
                        raise SdoAbortedError(_SDO_ABORT_VALUE_RANGE)
                    drive.abort_option = value

        return write


# ---------------------------------------------------------------------------------------------- master
@dataclass(frozen=True)
class MasterConfig:
    """The CANopen master (must name the same robot, joints and node ids as the drives)."""

    robot: str = "shadow_hand"  # robot whose actuated joints are driven: shadow_hand or kcl_metamorphic
    joints: tuple[str, ...] | None = None  # a subset of its actuated joints; None: all
    first_node_id: int = 1  # node id of the first joint, then consecutive (model order)
    mode: OperationMode = OperationMode.CYCLIC_SYNC_POSITION  # 0x6060 set at start
    heartbeat_period: float = 0.05  # [s] producer heartbeat time written to every node's 0x1017
    heartbeat_timeout: float = 0.5  # [s] (wall clock) without a heartbeat -> node lost
    pdo_timeout: float = 0.05  # [s] wait for the TPDOs of one SYNC
    max_missed_cycles: int = 3  # consecutive cycles without a node's TPDO -> node lost
    sdo_timeout: float = 0.3  # [s] per SDO response
    enable_timeout: float = 1.0  # [s] for each step of the enable sequence

    def __post_init__(self) -> None:
        for name in ("heartbeat_period", "heartbeat_timeout", "pdo_timeout", "sdo_timeout", "enable_timeout"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"MasterConfig.{name} must be > 0 s, got {getattr(self, name)!r}")
        if self.heartbeat_timeout <= self.heartbeat_period:
            raise ConfigError(f"MasterConfig.heartbeat_timeout ({self.heartbeat_timeout} s) must exceed the "
                              f"heartbeat_period ({self.heartbeat_period} s)")
        if not (isinstance(self.max_missed_cycles, int) and self.max_missed_cycles >= 1):
            raise ConfigError(f"MasterConfig.max_missed_cycles must be an int >= 1, got {self.max_missed_cycles!r}")


class DriveSample(NamedTuple):
    """One SYNC cycle as the master saw it.

    ``t`` [s] master clock at the SYNC; ``positions (n,)`` [rad] measured (the last known value where a
    TPDO is missing); ``fresh (n,)`` bool, the TPDO of this cycle arrived; ``statuswords (n,)``;
    ``states`` decoded; ``round_trip_s`` [s] wall time from sending SYNC to the last TPDO (or the timeout).
    """

    t: float
    positions: np.ndarray
    fresh: np.ndarray
    statuswords: np.ndarray
    states: tuple[Cia402State | None, ...]
    round_trip_s: float


class Cia402Master:
    """CANopen master of CiA 402 joint drives (``canopen.RemoteNode`` per joint) over one python-can bus.

    Usage (a dry run at the SYNC rate)::

        with Cia402Master(bus, MasterConfig(robot="shadow_hand")) as master:
            master.start()                       # SDO config, NMT operational, enable (0x06, 0x07, 0x0F)
            for q in trajectory:                 # (n,) [rad] per cycle
                master.set_targets(q)
                sample = master.cycle()          # RPDOs + SYNC -> TPDOs: sample.positions (n,) [rad]

    Context manager: on exit stops the notifier (the bus stays open). Safety: see the module docstring.
    """

    def __init__(self, bus: can.BusABC, config: MasterConfig | None = None, *, clock: Clock = monotonic) -> None:
        self.bus = bus
        self.config = MasterConfig() if config is None else config
        self.clock = clock
        self.joints = drive_joints(self.config.robot, self.config.joints)
        n = len(self.joints.names)
        _check_node_ids(self.config.first_node_id, n)
        self.node_ids = tuple(self.config.first_node_id + i for i in range(n))
        self.network = canopen.Network(bus)
        self.network.NOTIFIER_CYCLE = NOTIFIER_POLL_S
        self.nodes: list[canopen.RemoteNode] = []
        for i, nid in enumerate(self.node_ids):
            d = drive_object_dictionary(nid, self.joints.lower[i], self.joints.upper[i], self.joints.velocity[i],
                                        self.joints.acceleration[i])
            node = canopen.RemoteNode(nid, d)
            node.sdo.RESPONSE_TIMEOUT = self.config.sdo_timeout
            self.network.add_node(node)
            self.nodes.append(node)
        self._cond = threading.Condition()
        self._lock = threading.RLock()
        self._arrived: set[int] = set()
        self._sync_epoch = math.inf  # time.time() when the current cycle's SYNC went out
        self._value_stamp = np.full(n, -math.inf)  # message timestamp of each node's stored TPDO values
        self._statuswords = np.zeros(n, dtype=np.int64)
        self._counts = np.zeros(n, dtype=np.int64)
        self._last_heartbeat = np.full(n, -math.inf)
        self._heartbeat_state = [None] * n
        self._missed = np.zeros(n, dtype=np.int64)
        self._targets = self.joints.home.copy()
        self._controlwords = np.full(n, CONTROLWORD_ENABLE_OPERATION, dtype=np.int64)
        self._lost: set[int] = set()
        self._faulted: set[int] = set()
        self._held: str | None = None
        self._new_set_point = False
        self._started = False
        self._connected = False
        self.mode = self.config.mode
        #: node lost, drive faults, EMCY, holds and recoveries, oldest first
        self.events: list[CanEvent] = []

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Cia402Master:
        self.connect()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def connect(self) -> None:
        """Attach to the bus: PDO maps from the dictionaries, heartbeat and EMCY consumers (idempotent)."""
        if self._connected:
            return
        self._connected = True
        try:
            self._attach()
        except BaseException:
            self.close()
            raise

    def _attach(self) -> None:
        self.network.connect()
        for i, node in enumerate(self.nodes):
            node.rpdo.read(from_od=True)
            node.tpdo.read(from_od=True)
            node.tpdo[1].add_callback(self._tpdo_callback(i))
            add = getattr(node.nmt, "add_heartbeat_callback", None) or node.nmt.add_hearbeat_callback  # canopen < 2.4
            add(self._heartbeat_callback(i))
            node.emcy.add_callback(self._emcy_callback(i))
        log.info("CiA 402 master: %s nodes %s (%s) on %s, %s", self.config.robot, list(self.node_ids),
                 ", ".join(self.joints.names), self.bus.channel_info, self.config)

    def close(self) -> None:
        """Stop the notifier (idempotent); the bus stays open. Drives keep their last command."""
        if not self._connected:
            return
        self._connected = False
        self._started = False
        if self.network.notifier is not None:
            self.network.notifier.stop(timeout=2.0)
            self.network.notifier = None

    @property
    def held(self) -> str | None:
        """Why the hand holds (None while running)."""
        return self._held

    @property
    def lost(self) -> tuple[int, ...]:
        """Indices (into ``joints.names``) of the nodes reported lost."""
        return tuple(sorted(self._lost))

    def _event(self, kind: str, i: int | None, detail: str) -> CanEvent:
        ev = CanEvent(self.clock(), kind, None if i is None else self.node_ids[i],
                      None if i is None else self.joints.names[i], detail)
        self.events.append(ev)
        where = "" if i is None else f" node {ev.node_id} ({ev.joint})"
        (log.warning if kind in ("node_lost", "drive_fault", "hold", "bus_off") else log.info)(
            "CANopen %s%s: %s", kind, where, detail)
        return ev

    # ------------------------------------------------------------------ callbacks (notifier thread)
    def _tpdo_callback(self, i: int):
        def on_tpdo(pdo_map) -> None:
            sw, counts, stamp = pdo_map[0].raw, pdo_map[1].raw, pdo_map.timestamp
            stamp = -math.inf if stamp is None else float(stamp)
            with self._cond:
                if stamp >= self._value_stamp[i]:  # never replace values by older ones
                    self._statuswords[i] = sw
                    self._counts[i] = counts
                    self._value_stamp[i] = stamp
                if stamp >= self._sync_epoch:  # sent after this cycle's SYNC: this cycle's answer
                    self._arrived.add(i)
                    self._cond.notify_all()

        return on_tpdo

    def _heartbeat_callback(self, i: int):
        def on_heartbeat(state: int) -> None:
            self._last_heartbeat[i] = time.monotonic()
            self._heartbeat_state[i] = state

        return on_heartbeat

    def _emcy_callback(self, i: int):
        def on_emcy(err) -> None:
            self.events.append(CanEvent(self.clock(), "emcy", self.node_ids[i], self.joints.names[i],
                                        f"EMCY 0x{err.code:04X} register 0x{err.register:02X}"))

        return on_emcy

    # ------------------------------------------------------------------ SDO helpers
    def _sdo(self, i: int, index: int, value: int | None = None, subindex: int | None = None) -> int:
        node = self.nodes[i]
        entry = node.sdo[index] if subindex is None else node.sdo[index][subindex]
        try:
            if value is None:
                return entry.raw
            entry.raw = value
            return value
        except can.CanError as exc:
            raise BusOffError(f"SDO to node {node.id} ({self.joints.names[i]}) not sent: {exc}") from exc
        except SdoCommunicationError as exc:
            raise NodeLostError(f"node {node.id} ({self.joints.names[i]}) does not answer SDO 0x{index:04X}: "
                                f"{exc}") from exc
        except SdoAbortedError as exc:
            raise HilCanError(f"node {node.id} ({self.joints.names[i]}) refused SDO 0x{index:04X}"
                              f"{'' if value is None else f' = {value}'}: {exc}") from exc

    def read_state(self, i: int) -> Cia402State:
        """The CiA 402 state of node ``i`` (index into ``joints.names``), read by SDO (0x6041)."""
        return decode_statusword(self._sdo(i, 0x6041))

    def _command(self, i: int, cw: int, want: Sequence[Cia402State]) -> Cia402State:
        self._sdo(i, 0x6040, cw)
        deadline = time.monotonic() + self.config.enable_timeout
        while True:
            state = self.read_state(i)
            if state in want:
                return state
            if time.monotonic() > deadline:
                raise DriveFaultError(f"node {self.node_ids[i]} ({self.joints.names[i]}) is {state.value!r} after "
                                      f"controlword 0x{cw:02X}, expected {' or '.join(s.value for s in want)}")

    def _enable(self, i: int) -> None:
        """Bring node ``i`` to OPERATION ENABLED holding its actual position (no jump)."""
        state = self.read_state(i)
        if state == Cia402State.FAULT:
            state = self._command(i, CONTROLWORD_FAULT_RESET, [Cia402State.SWITCH_ON_DISABLED])
        actual = self._sdo(i, 0x6064)
        self._sdo(i, 0x607A, actual)
        self._counts[i] = actual
        self._targets[i] = actual / COUNTS_PER_RAD
        if state == Cia402State.QUICK_STOP_ACTIVE:
            self._command(i, CONTROLWORD_ENABLE_OPERATION, [Cia402State.OPERATION_ENABLED])  # transition 16
            return
        if state != Cia402State.OPERATION_ENABLED:
            self._command(i, CONTROLWORD_SHUTDOWN, [Cia402State.READY_TO_SWITCH_ON])
            self._command(i, CONTROLWORD_SWITCH_ON, [Cia402State.SWITCHED_ON])
            self._command(i, CONTROLWORD_ENABLE_OPERATION, [Cia402State.OPERATION_ENABLED])

    # ------------------------------------------------------------------ start, cycle, targets
    def start(self, mode: OperationMode | None = None) -> None:
        """Configure (SDO), start (NMT) and enable (CiA 402) every node; targets := actual positions.

        Checks each node's device type (CiA 402 servo) and PDO mapping, writes the heartbeat producer time
        and the mode, waits for every node's heartbeat. Raises NodeLostError naming a node that does not
        answer.
        """
        self.connect()
        mode = self.mode if mode is None else OperationMode(mode)
        hb_ms = max(1, round(self.config.heartbeat_period * 1000))
        for i, node in enumerate(self.nodes):
            node.nmt.state = "PRE-OPERATIONAL"
            device = self._sdo(i, 0x1000)
            if device & 0xFFFF != DEVICE_TYPE_SERVO & 0xFFFF:
                raise HilCanError(f"node {node.id} ({self.joints.names[i]}) is not a CiA 402 drive: device type "
                                  f"0x{device:08X}")
            for index, mapping in ((0x1600, _RPDO1_MAP), (0x1A00, _TPDO1_MAP)):
                got = tuple(self._sdo(i, index, subindex=k + 1) for k in range(len(mapping)))
                if got != mapping:
                    raise HilCanError(f"node {node.id}: PDO mapping 0x{index:04X} is "
                                      f"{[hex(g) for g in got]}, expected {[hex(m) for m in mapping]}")
            self._sdo(i, 0x1017, hb_ms)
            self._sdo(i, 0x6060, int(mode))
        self.mode = mode
        for node in self.nodes:
            node.nmt.state = "OPERATIONAL"
        for i in range(len(self.nodes)):
            self._enable(i)
        self._controlwords[:] = CONTROLWORD_ENABLE_OPERATION
        missing = self.wait_heartbeats(timeout=self.config.heartbeat_timeout + self.config.heartbeat_period,
                                       operational=True)
        if missing:
            raise NodeLostError(f"no heartbeat from nodes {[self.node_ids[i] for i in missing]} within "
                                f"{self.config.heartbeat_timeout:g} s of start")
        self._lost.clear()
        self._faulted.clear()
        self._missed[:] = 0
        self._held = None
        self._started = True
        self._event("started", None, f"{len(self.nodes)} nodes in {mode.name}")

    def wait_heartbeats(self, indices: Sequence[int] | None = None, timeout: float = 1.0, *,
                        operational: bool = False) -> list[int]:
        """Wait (wall clock) until each listed node (default all) has sent a heartbeat after this call began
        (reporting OPERATIONAL, if ``operational``); returns the indices that did not within ``timeout`` [s]."""
        indices = list(range(len(self.nodes))) if indices is None else list(indices)
        start = time.monotonic()
        while True:
            missing = [i for i in indices if self._last_heartbeat[i] < start
                       or (operational and self._heartbeat_state[i] != _NMT_OPERATIONAL)]
            if not missing or time.monotonic() - start > timeout:
                return missing
            time.sleep(min(0.005, self.config.heartbeat_period / 4))

    def set_targets(self, q) -> None:
        """Target positions ``q (n,)`` [rad] for the next cycle (CSP), or a new set-point (profile position).

        Refused with JointLimitError beyond a joint's limits, with HandHeldError while the hand holds.
        """
        self._require_running()
        q = np.asarray(q, dtype=float)
        n = len(self.nodes)
        if q.shape != (n,):
            raise InvalidInputError(f"targets must have shape ({n},) for joints {', '.join(self.joints.names)}, "
                                    f"got {q.shape}")
        for i in range(n):
            lo, hi = self.joints.lower[i], self.joints.upper[i]
            if not (math.isfinite(q[i]) and lo - 0.5 / COUNTS_PER_RAD <= q[i] <= hi + 0.5 / COUNTS_PER_RAD):
                raise JointLimitError(f"target for {self.joints.names[i]} (node {self.node_ids[i]}) = "
                                      f"{float(q[i]):.6g} rad is outside its range [{lo:.6g}, {hi:.6g}] rad")
        with self._lock:
            self._targets = np.clip(q, self.joints.lower, self.joints.upper)
            if self.mode == OperationMode.PROFILE_POSITION:
                self._new_set_point = True

    def configure_profile(self, velocity=None, acceleration=None) -> None:
        """Profile velocity (n,) [rad/s] and/or acceleration (n,) [rad/s^2] of profile position moves (SDO)."""
        for values, index, what in ((velocity, 0x6081, "velocity"), (acceleration, 0x6083, "acceleration")):
            if values is None:
                continue
            arr = np.broadcast_to(np.asarray(values, dtype=float), (len(self.nodes),))
            for i, x in enumerate(arr):
                if not x > 0.0:
                    raise InvalidInputError(f"profile {what} of {self.joints.names[i]} must be > 0, got {x!r}")
                self._sdo(i, index, _counts(x))

    def _require_running(self) -> None:
        if not self._started:
            raise HilCanError("the master is not started: call start() first")
        if self._held is not None:
            raise HandHeldError(f"the hand holds ({self._held}); call recover() before commanding it again")

    def _exchange(self, controlwords: np.ndarray) -> tuple[set[int], float]:
        """RPDOs (controlword, target) to every node not lost, SYNC, then wait for their TPDOs."""
        expected = {i for i in range(len(self.nodes)) if i not in self._lost}
        try:
            for i in expected:
                rpdo = self.nodes[i].rpdo[1]
                rpdo[0].raw = int(controlwords[i])
                rpdo[1].raw = _counts(self._targets[i])
                rpdo.transmit()
            with self._cond:
                self._arrived = set()
                self._sync_epoch = time.time()  # frame timestamps are seconds since the epoch (python-can)
            t0 = time.perf_counter()
            self.network.sync.transmit()
        except can.CanError as exc:
            self._event("bus_off", None, f"send failed: {exc}")
            raise BusOffError(f"CANopen cycle: the CAN interface {self.bus.channel_info!r} refused a frame ({exc}); "
                              f"the drives stop on their SYNC watchdog (quick stop, hold)") from exc
        with self._cond:
            self._cond.wait_for(lambda: expected <= self._arrived, timeout=self.config.pdo_timeout)
            arrived = set(self._arrived) & expected
        return arrived, time.perf_counter() - t0

    def cycle(self) -> DriveSample:
        """One SYNC cycle: send the targets, SYNC, collect the measured positions; then the safety checks."""
        if not self._started:
            raise HilCanError("the master is not started: call start() first")
        with self._lock:
            t = self.clock()
            cws = self._controlwords.copy()
            if self._new_set_point and self._held is None:
                cws[:] = CONTROLWORD_ENABLE_OPERATION | CONTROLWORD_NEW_SET_POINT | _CONTROLWORD_CHANGE_IMMEDIATELY
                self._new_set_point = False
            arrived, rtt = self._exchange(cws)
            n = len(self.nodes)
            fresh = np.array([i in arrived for i in range(n)])
            for i in range(n):
                if fresh[i] or i in self._lost:
                    self._missed[i] = 0 if fresh[i] else self._missed[i]
                else:
                    self._missed[i] += 1
                    if self._missed[i] >= self.config.max_missed_cycles:
                        self._mark_lost(i, f"no TPDO in {self._missed[i]} consecutive cycles")
            sample = self._sample(t, fresh, rtt)
            self.check(sample)
            return sample

    def _sample(self, t: float, fresh: np.ndarray, rtt: float) -> DriveSample:
        with self._cond:
            sws = self._statuswords.copy()
            counts = self._counts.copy()
        states = []
        for sw in sws:
            try:
                states.append(decode_statusword(int(sw)))
            except ValueError:
                states.append(None)
        return DriveSample(t, counts / COUNTS_PER_RAD, fresh, sws, tuple(states), rtt)

    def positions(self) -> np.ndarray:
        """The last measured positions (n,) [rad]."""
        with self._cond:
            return self._counts / COUNTS_PER_RAD

    # ------------------------------------------------------------------ safety
    def _mark_lost(self, i: int, why: str) -> None:
        if i in self._lost:
            return
        self._lost.add(i)
        self._event("node_lost", i, why)
        self._hold(f"node {self.node_ids[i]} ({self.joints.names[i]}) lost: {why}")

    def check(self, sample: DriveSample | None = None) -> list[CanEvent]:
        """Heartbeat timeouts, NMT state changes and drive faults -> events and a hold; returns new events."""
        before = len(self.events)
        if not self._started:
            return []
        now = time.monotonic()
        for i in range(len(self.nodes)):
            if i in self._lost:
                continue
            age = now - self._last_heartbeat[i]
            if age > self.config.heartbeat_timeout:
                self._mark_lost(i, f"no heartbeat for {age:.3g} s (timeout {self.config.heartbeat_timeout:g} s)")
            elif self._heartbeat_state[i] not in (None, _NMT_OPERATIONAL):
                self._mark_lost(i, f"heartbeat reports NMT state {self._heartbeat_state[i]} (not OPERATIONAL)")
        if sample is not None:
            for i, state in enumerate(sample.states):
                if i in self._lost or not sample.fresh[i]:
                    continue
                if state in (Cia402State.FAULT, Cia402State.FAULT_REACTION_ACTIVE) and i not in self._faulted:
                    self._faulted.add(i)
                    self._event("drive_fault", i, f"statusword 0x{int(sample.statuswords[i]):04X} ({state.value})")
                    self._hold(f"node {self.node_ids[i]} ({self.joints.names[i]}) in {state.value}")
        return self.events[before:]

    def _hold(self, reason: str) -> None:
        """Quick stop to every node still reachable, at once (an extra RPDO + SYNC exchange)."""
        if self._held is not None:
            return
        self._held = reason
        self._new_set_point = False
        self._controlwords[:] = CONTROLWORD_QUICK_STOP
        self._event("hold", None, f"quick stop to all nodes: {reason}")
        try:
            self._exchange(self._controlwords)
        except BusOffError:
            pass

    def quick_stop(self, reason: str = "requested") -> None:
        """Hold the hand: quick stop to every node (an e-stop from the runner)."""
        with self._lock:
            self._hold(reason)

    def recover(self) -> None:
        """Leave the hold: every node must answer again; faults are reset and the nodes re-enabled at their
        actual positions (targets := actual, no jump). Raises NodeLostError if a node is still silent."""
        with self._lock:
            now = time.monotonic()
            silent = [i for i in range(len(self.nodes))
                      if now - self._last_heartbeat[i] > self.config.heartbeat_timeout]
            if silent:
                raise NodeLostError(f"cannot recover: no heartbeat from nodes {[self.node_ids[i] for i in silent]} "
                                    f"({', '.join(self.joints.names[i] for i in silent)})")
            for node in self.nodes:
                node.nmt.state = "OPERATIONAL"
            for i in range(len(self.nodes)):
                self._enable(i)
            self._controlwords[:] = CONTROLWORD_ENABLE_OPERATION
            missing = self.wait_heartbeats(timeout=self.config.heartbeat_timeout, operational=True)
            if missing:
                raise NodeLostError(f"cannot recover: nodes {[self.node_ids[i] for i in missing]} do not report "
                                    f"OPERATIONAL")
            self._lost.clear()
            self._faulted.clear()
            self._missed[:] = 0
            self._held = None
            self._started = True
            self._event("recovered", None, "all nodes enabled at their actual positions")
