"""The Schunk SDH's ASCII command language tunnelled over CAN: the host driver and a mock hand.

Wire facts (SDHLibrary ``sdhserial``/``canserial``, the ROS ``schunk_sdh`` node):

- The SDH speaks the same line protocol as on its RS232 port, carried as a byte stream in CAN frames:
  PC -> hand on id **42 (0x2A)**, hand -> PC on id **43 (0x2B)** (11-bit ids, 1 Mbit/s). A line is cut into
  chunks of at most 8 bytes, one per frame, in order; the receiver concatenates the data of successive
  frames and splits at the line end. Lines end with **CR LF** (``"\\r\\n"``).
- Commands are lower case; replies repeat the command name in upper case: ``pos`` -> ``POS=v0,...,v6``,
  ``pos(3)`` -> ``POS(3)=v3``, ``p=v0,...,v6`` -> ``P=v0,...,v6``. Reply lines starting with ``@`` are debug
  output (skipped). An error reply is ``E<code>`` (firmware error codes, e.g. ``E24`` = E_RANGE_ERROR).
- Angles in **degrees**, velocities [deg/s], accelerations [deg/s^2]; our API is in **radians** (and
  rad/s, rad/s^2), the conversion happens here.
- 7 axes in SDH order: 0 knuckle (rotation of fingers 1 and 2 about the palm normal, shared), 1-2 finger 1
  proximal/distal, 3-4 thumb proximal/distal (the SDH's finger 1, which does not rotate), 5-6 finger 2
  proximal/distal (SDHLibrary's finger 2; ROS orders them the same way). Our API uses the model's order
  (``robots/schunk_sdh/robot.yaml``: knuckle, finger1, finger2, thumb): see :data:`WIRE_JOINTS`.
- Commands: ``p`` target angles, ``v`` target velocities (default 40 deg/s), ``a`` target accelerations
  (default 100 deg/s^2), ``vlim``/``alim`` their limits, ``m`` move (replies ``M=<expected duration>s``; all
  enabled axes start and stop together, the slowest sets the duration), ``stop``, ``pos``/``vel``/``state``
  actual values, ``temp`` 9 temperatures [deg C] (7 motors, FPGA, PCB), ``power=`` enable axes (0/1),
  ``con`` controller (0 pose, 1 velocity, 2 velocity with acceleration ramp), ``ver``, ``id``, ``sn``,
  ``numaxis``.

:class:`MockSdh` is the hand: a thread answers each command line on id 43 and moves its axes in closed
form (trapezoidal profiles, :mod:`hil.can._motion`) on an injectable clock, so a test with a
:class:`~hil.can.clock.ManualClock` is deterministic. :class:`SdhClient` is the host driver: typed methods
in radians, joint limits checked before anything is sent (:class:`~hil.can.errors.JointLimitError`), a
timeout on every reply (:class:`~hil.can.errors.ReplyTimeoutError`), malformed replies refused
(:class:`~hil.can.errors.SdhParseError`), retries after a garbled exchange. Both are context managers over
any python-can bus and never shut it down (whoever opened the bus does, e.g. :func:`hil.can.bus.open_bus`).
The mock needs its own bus object (a bus does not receive its own frames)::

    with open_bus(cfg) as hand_bus, open_bus(cfg) as host_bus:
        with MockSdh(hand_bus), SdhClient(host_bus) as sdh:
            t = sdh.move_to(q)          # [rad] -> expected duration [s]
            sdh.positions()             # (7,) [rad], model order

The protocol has no sequence numbers: before each command the client drops frames already waiting,
but a reply delayed beyond the timeout can still be taken for the reply to the next command of the same
name (values at most one timeout old).

Streaming a trajectory (a dry run at 50-100 Hz): in pose mode each cycle sends the next target with
:meth:`SdhClient.move_to` (``p=`` and ``m``; a move commanded while the axes move is re-planned from their
current position and velocity) and reads :meth:`SdhClient.positions`; in velocity mode
(:meth:`SdhClient.set_controller`) each cycle sends signed velocities with :meth:`SdhClient.set_velocities`.
On a lost link a pose-mode move ends at its target (a hold); in velocity mode the axes keep their last
velocity until a position limit, so prefer pose mode unless a watchdog sends ``stop``.
"""

from __future__ import annotations

import logging
import math
import re
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import can
import numpy as np

from electrograsp.errors import ConfigError, InvalidInputError

from . import _motion
from .clock import Clock, monotonic
from .errors import BusOffError, HilCanError, JointLimitError, ReplyTimeoutError, SdhFirmwareError, SdhParseError
from .events import CanEvent

__all__ = [
    "DEFAULT_ACCELERATION_DEG",
    "DEFAULT_VELOCITY_DEG",
    "EOL",
    "FIRMWARE_ERRORS",
    "FRAME_BYTES",
    "FROM_HAND_ID",
    "NUM_AXES",
    "NUM_TEMPERATURES",
    "TO_HAND_ID",
    "WIRE_JOINTS",
    "AxisState",
    "Controller",
    "LineAssembler",
    "MockSdh",
    "MockSdhConfig",
    "SdhClient",
    "SdhClientConfig",
    "SdhLinkStats",
    "frames_for_line",
    "parse_values",
]

log = logging.getLogger(__name__)

#: CAN id of frames from the PC to the hand (11-bit).
TO_HAND_ID = 0x2A
#: CAN id of frames from the hand to the PC.
FROM_HAND_ID = 0x2B
#: Payload bytes per classic CAN frame: a line is cut into chunks of this size.
FRAME_BYTES = 8
#: Line end on the wire, both directions.
EOL = b"\r\n"
#: Axes of the SDH.
NUM_AXES = 7
#: Temperature sensors reported by ``temp``: 7 motors, FPGA, PCB.
NUM_TEMPERATURES = 9
#: Model joint of each SDH axis, in the SDH's axis order (see the module docstring).
WIRE_JOINTS = ("sdh_knuckle_joint", "sdh_finger1_proximal_joint", "sdh_finger1_distal_joint",
               "sdh_thumb_proximal_joint", "sdh_thumb_distal_joint", "sdh_finger2_proximal_joint",
               "sdh_finger2_distal_joint")
#: Target velocity of every axis after power-up [deg/s] (SDHLibrary).
DEFAULT_VELOCITY_DEG = 40.0
#: Target acceleration of every axis after power-up [deg/s^2] (SDHLibrary).
DEFAULT_ACCELERATION_DEG = 100.0
#: Decimals of the numbers the mock replies with and the client sends (1e-3 deg = 1.7e-5 rad).
WIRE_DECIMALS = 3
#: Half a unit of the last decimal [deg]: values read back agree with the sent ones to this.
WIRE_RESOLUTION_DEG = 0.5 * 10.0 ** -WIRE_DECIMALS
#: Slack [deg] when checking a value against a limit (the limits are themselves rounded radians).
LIMIT_TOL_DEG = 1e-6
#: Longest line the assemblers accept [bytes]; beyond it the stream is garbled and the buffer is dropped.
MAX_LINE_BYTES = 1024
#: Poll period [s] of the mock's receive loop (how fast it notices it should stop).
MOCK_POLL_S = 0.05
#: After a garbled exchange, the client waits until the hand has been quiet this long [s] ...
RESYNC_QUIET_S = 0.01
#: ... but at most this long [s], before it re-sends.
RESYNC_MAX_S = 0.1

#: SDH firmware error codes (SDHLibrary ``eErrorCode``) the mock uses or the client names.
FIRMWARE_ERRORS = {
    0: "E_SUCCESS", 1: "E_NOT_AVAILABLE", 2: "E_NOT_INITIALIZED", 3: "E_ALREADY_RUNNING",
    4: "E_FEATURE_NOT_SUPPORTED", 5: "E_INCONSISTENT_DATA", 6: "E_TIMEOUT", 7: "E_READ_ERROR", 8: "E_WRITE_ERROR",
    9: "E_INSUFFICIENT_RESOURCES", 10: "E_CHECKSUM_ERROR", 11: "E_NOT_ENOUGH_PARAMS", 12: "E_NO_PARAMS_EXPECTED",
    13: "E_CMD_UNKNOWN", 14: "E_CMD_FORMAT_ERROR", 15: "E_ACCESS_DENIED", 16: "E_ALREADY_OPEN", 17: "E_CMD_FAILED",
    18: "E_CMD_ABORTED", 19: "E_INVALID_HANDLE", 20: "E_DEVICE_NOT_FOUND", 21: "E_DEVICE_NOT_OPENED",
    22: "E_IO_ERROR", 23: "E_INVALID_PARAMETER", 24: "E_RANGE_ERROR", 25: "E_NO_DATAPIPE",
    26: "E_INDEX_OUT_OF_BOUNDS", 27: "E_HOMING_ERROR", 28: "E_AXIS_DISABLED", 29: "E_OVER_TEMPERATURE",
    30: "E_MAX_COMMANDS_EXCEEDED", 31: "E_INVALID_PASSWORD", 32: "E_MAX_COMMANDLINE_EXCEEDED", 33: "E_CRC_ERROR",
    34: "E_NO_COMMAND", 35: "E_INTERNAL", 36: "E_UNKNOWN_ERROR",
}
_E_NOT_ENOUGH_PARAMS, _E_CMD_UNKNOWN, _E_CMD_FORMAT_ERROR, _E_CMD_FAILED = 11, 13, 14, 17
_E_RANGE_ERROR, _E_INDEX_OUT_OF_BOUNDS, _E_AXIS_DISABLED = 24, 26, 28
#: Error replies that mean the hand received a garbled line (the client retries them).
_GARBLED_ERRORS = frozenset({_E_NOT_ENOUGH_PARAMS, _E_CMD_UNKNOWN, _E_CMD_FORMAT_ERROR})


class AxisState(IntEnum):
    """State of one axis as ``state`` reports it (SDHLibrary ``eAxisState``)."""

    IDLE = 0
    POSITIONING = 1  # moving towards its target (pose controller)
    SPEED_MODE = 2  # moving at a commanded velocity (velocity controllers)
    NOT_INITIALIZED = 3
    CW_BLOCKED = 4
    CCW_BLOCKED = 5
    DISABLED = 6  # powered off
    LIMITS_REACHED = 7  # stopped at a position limit


class Controller(IntEnum):
    """The SDH's controller types (``con``)."""

    POSE = 0  # p + m: coordinated moves to target angles
    VELOCITY = 1  # v: signed velocities, applied at once
    VELOCITY_ACCELERATION = 2  # v: signed velocities, ramped at the target acceleration


# ---------------------------------------------------------------------------------------------- wire
def frames_for_line(text: str, can_id: int) -> list[can.Message]:
    """The frames carrying ``text + CR LF`` on ``can_id``: chunks of 8 bytes, the last one shorter."""
    try:
        data = text.encode("ascii") + EOL
    except UnicodeEncodeError as exc:
        raise InvalidInputError(f"SDH command lines are ASCII, got {text!r}") from exc
    if b"\r" in data[:-2] or b"\n" in data[:-2]:
        raise InvalidInputError(f"an SDH command is one line, got {text!r} with a line break inside")
    return [can.Message(arbitration_id=can_id, data=data[i:i + FRAME_BYTES], is_extended_id=False)
            for i in range(0, len(data), FRAME_BYTES)]


class LineAssembler:
    """Reassemble lines from the data of successive frames: ``feed(data) -> [complete lines]``.

    Lines end with LF; a CR before it is dropped (so CR LF split across two frames works). A buffer that
    grows beyond :data:`MAX_LINE_BYTES` without a line end is dropped (``dropped`` counts such events);
    bytes that are not ASCII are replaced (the line then fails to parse, it is never guessed at).
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self.dropped = 0

    def reset(self) -> None:
        """Forget a partial line."""
        self._buf.clear()

    @property
    def pending(self) -> bytes:
        """Bytes of a line not yet ended."""
        return bytes(self._buf)

    def feed(self, data: bytes) -> list[str]:
        self._buf += data
        lines = []
        while True:
            i = self._buf.find(b"\n")
            if i < 0:
                break
            raw = bytes(self._buf[:i])
            del self._buf[:i + 1]
            if raw.endswith(b"\r"):
                raw = raw[:-1]
            lines.append(raw.decode("ascii", errors="replace"))
        if len(self._buf) > MAX_LINE_BYTES:
            log.warning("SDH stream: %d bytes without a line end, dropped", len(self._buf))
            self._buf.clear()
            self.dropped += 1
        return lines


_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_NUMBER_RE = re.compile(rf"^{_NUMBER}$")
_ERROR_RE = re.compile(r"^E(\d+)$")


def parse_values(line: str, name: str, count: int | None = None, axis: int | None = None) -> list[float]:
    """The numbers of reply ``NAME=v0,...`` (or ``NAME(axis)=v``); :class:`SdhParseError` if it does not parse.

    ``count``: how many values are expected (None: any number >= 1).
    """
    head = f"{name.upper()}({axis})=" if axis is not None else f"{name.upper()}="
    if not line.startswith(head):
        raise SdhParseError(f"SDH reply {line!r} to {name!r} does not start with {head!r}")
    fields = line[len(head):].split(",")
    if not all(_NUMBER_RE.match(f.strip()) for f in fields):
        raise SdhParseError(f"SDH reply {line!r} to {name!r}: values are not all numbers")
    values = [float(f) for f in fields]
    want = 1 if axis is not None else count
    if want is not None and len(values) != want:
        raise SdhParseError(f"SDH reply {line!r} to {name!r}: {len(values)} values, expected {want}")
    if not all(math.isfinite(v) for v in values):
        raise SdhParseError(f"SDH reply {line!r} to {name!r}: non-finite value")
    return values


def _firmware_error(line: str) -> int | None:
    m = _ERROR_RE.match(line)
    return int(m.group(1)) if m else None


def _fmt(values: Iterable[float]) -> str:
    return ",".join(f"{v:.{WIRE_DECIMALS}f}" for v in values)


def _send_frames(bus: can.BusABC, frames: Sequence[can.Message], what: str) -> None:
    if getattr(bus, "state", can.BusState.ACTIVE) == can.BusState.ERROR:
        raise BusOffError(f"{what}: the CAN bus {bus.channel_info!r} is in the error (bus-off) state")
    try:
        for frame in frames:
            bus.send(frame)
    except can.CanError as exc:
        raise BusOffError(f"{what}: the CAN interface {bus.channel_info!r} refused a frame: {exc}") from exc


def _sdh_model(robot: str):
    from electrograsp import robots

    model = robots.load(robot)
    if sorted(model.actuated) != sorted(WIRE_JOINTS):
        raise ConfigError(f"robot {robot!r} is not an SDH: actuated joints {list(model.actuated)}, expected "
                          f"{list(WIRE_JOINTS)}")
    return model


# ---------------------------------------------------------------------------------------------- mock
@dataclass(frozen=True)
class MockSdhConfig:
    """The mock hand; limits come from the robot's ``robot.yaml``."""

    robot: str = "schunk_sdh"  # robot whose joint limits (position, velocity, acceleration) the hand has
    initial: tuple[float, ...] | None = None  # [rad] start angles in model order; None: the model's home pose
    powered: bool = False  # axes powered at start; the host switches them on with power= (SdhClient does)
    reply_delay: float = 0.0  # [s] processing time before each reply (wall time), 0: answer at once
    debug_lines: bool = True  # emit an '@...' debug line before the reply to m (as older firmware did)
    version: str = "0.0.3.1"  # ver
    hand_id: int = 0  # id
    serial_number: int = 0  # sn
    temperatures: tuple[float, ...] = (32.0,) * 7 + (41.0, 36.0)  # [deg C] temp: 7 motors, FPGA, PCB

    def __post_init__(self) -> None:
        if not self.reply_delay >= 0.0:
            raise ConfigError(f"MockSdhConfig.reply_delay must be >= 0 s, got {self.reply_delay!r}")
        if len(self.temperatures) != NUM_TEMPERATURES:
            raise ConfigError(f"MockSdhConfig.temperatures needs {NUM_TEMPERATURES} values, got "
                              f"{len(self.temperatures)}")
        if self.initial is not None and len(self.initial) != NUM_AXES:
            raise ConfigError(f"MockSdhConfig.initial needs {NUM_AXES} angles [rad], got {len(self.initial)}")


class _BadCommand(Exception):
    def __init__(self, code: int) -> None:
        super().__init__(code)
        self.code = code


_COMMAND_RE = re.compile(r"^([a-z_]+)(?:\((\d+)\))?(?:=(.*))?$")
#: Per-axis values that can be read and written, read only, and scalar commands.
_AXIS_RW = ("p", "v", "a", "power")
_AXIS_RO = ("pos", "vel", "state", "vlim", "alim", "temp")
_SCALAR = ("m", "stop", "ver", "id", "sn", "numaxis", "con")


class MockSdh:
    """A Schunk SDH on a CAN bus: answers the ASCII protocol on id 43 and moves its 7 axes.

    Motion: in pose mode ``m`` plans every powered axis from its current position and velocity to its
    target with a trapezoidal profile under its ``v`` and ``a``; the slowest axis sets the duration (the
    ``M=`` reply) and the others are slowed to arrive together. ``stop`` brakes every axis at its
    acceleration limit (``alim``) to rest. In velocity mode ``v`` sets signed velocities (ramped at ``a``
    with controller 2); an axis stops at a position limit (state LIMITS_REACHED). Powered-off axes stay
    where they are. Everything is a closed-form function of ``clock()`` at the time a command is served.

    Use as a context manager (starts and stops the serving thread); the bus is not shut down.
    """

    def __init__(self, bus: can.BusABC, *, config: MockSdhConfig | None = None, clock: Clock = monotonic) -> None:
        self.bus = bus
        self.config = MockSdhConfig() if config is None else config
        self.clock = clock
        model = _sdh_model(self.config.robot)
        self.joint_names: tuple[str, ...] = tuple(model.actuated)
        #: wire axis j is model joint _model_index[j]
        self._model_index = [self.joint_names.index(n) for n in WIRE_JOINTS]
        q0 = np.asarray(model.home if self.config.initial is None else self.config.initial, dtype=float)
        wire = lambda arr: [math.degrees(float(arr[k])) for k in self._model_index]  # noqa: E731
        self.lower_deg = wire(model.lower)
        self.upper_deg = wire(model.upper)
        self.vlim_deg = wire(model.velocity)
        self.alim_deg = wire(model.acceleration)
        start = [min(max(x, lo), hi) for x, lo, hi in zip(wire(q0), self.lower_deg, self.upper_deg, strict=True)]
        now = self.clock()
        self._targets = list(start)
        self._v = [min(DEFAULT_VELOCITY_DEG, lim) for lim in self.vlim_deg]
        self._a = [min(DEFAULT_ACCELERATION_DEG, lim) for lim in self.alim_deg]
        self._power = [bool(self.config.powered)] * NUM_AXES
        self._controller = Controller.POSE
        self._motion = [_motion.rest(p, now) for p in start]
        self._lock = threading.RLock()
        self._assembler = LineAssembler()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        #: the last lines received (newest last), for tests and diagnostics
        self.lines: deque[str] = deque(maxlen=1000)
        #: number of replies sent, and of lines answered with an error
        self.replies = 0
        self.errors = 0

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> MockSdh:
        self.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def start(self) -> None:
        """Start serving (idempotent)."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="MockSdh", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop serving (idempotent); the bus stays open."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5 * MOCK_POLL_S + 1.0)
            self._thread = None

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                msg = self.bus.recv(timeout=MOCK_POLL_S)
            except can.CanError as exc:  # bus off: keep trying until closed
                log.debug("MockSdh: receive failed: %s", exc)
                self._stop.wait(MOCK_POLL_S)
                continue
            if msg is None or msg.arbitration_id != TO_HAND_ID or msg.is_extended_id or msg.is_error_frame \
                    or msg.is_remote_frame:
                continue
            for line in self._assembler.feed(bytes(msg.data)):
                self._serve_line(line)

    def _serve_line(self, line: str) -> None:
        line = line.strip(" ")
        if not line:  # an empty line (the host resynchronising) is not answered
            return
        self.lines.append(line)
        try:
            replies = self.handle(line)
        except Exception:  # noqa: BLE001 - the hand must keep serving whatever a line does
            log.exception("MockSdh: internal error serving %r", line)
            replies = ["E35"]
        if self.config.reply_delay:
            time.sleep(self.config.reply_delay)
        for reply in replies:
            try:
                _send_frames(self.bus, frames_for_line(reply, FROM_HAND_ID), "MockSdh reply")
            except BusOffError as exc:
                log.warning("%s", exc)
                return
            self.replies += 1

    # ------------------------------------------------------------------ truth (for tests and reports)
    def positions(self, t: float | None = None) -> np.ndarray:
        """True joint angles (7,) [rad], model order, at clock time ``t`` (default now)."""
        return self._model_order([s[0] for s in self._states(self.clock() if t is None else t)])

    def velocities(self, t: float | None = None) -> np.ndarray:
        """True joint velocities (7,) [rad/s], model order."""
        return self._model_order([s[1] for s in self._states(self.clock() if t is None else t)])

    def _model_order(self, wire_deg: Sequence[float]) -> np.ndarray:
        out = np.empty(NUM_AXES)
        for j, k in enumerate(self._model_index):
            out[k] = math.radians(wire_deg[j])
        return out

    # ------------------------------------------------------------------ the firmware
    def _states(self, t: float) -> list[tuple[float, float, bool]]:
        """(position [deg], velocity [deg/s], stopped at a limit) of each axis at ``t``, wire order."""
        with self._lock:
            out = []
            for j in range(NUM_AXES):
                p, v = self._motion[j].state(t)
                lo, hi = self.lower_deg[j], self.upper_deg[j]
                if p < lo - LIMIT_TOL_DEG or p > hi + LIMIT_TOL_DEG:
                    out.append((min(max(p, lo), hi), 0.0, True))
                else:
                    out.append((p, v, False))
            return out

    def _axis_state(self, j: int, st: tuple[float, float, bool], t: float) -> AxisState:
        if not self._power[j]:
            return AxisState.DISABLED
        if st[2]:
            return AxisState.LIMITS_REACHED
        if self._controller == Controller.POSE:
            return AxisState.POSITIONING if self._motion[j].moving(t) else AxisState.IDLE
        return AxisState.SPEED_MODE if abs(st[1]) > _motion.VEL_TOL else AxisState.IDLE

    def handle(self, line: str) -> list[str]:
        """Reply lines to one command line (what the thread sends back)."""
        m = _COMMAND_RE.match(line)
        if m is None:
            self.errors += 1
            return [f"E{_E_CMD_FORMAT_ERROR}"]
        name, axis, args = m.group(1), m.group(2), m.group(3)
        try:
            with self._lock:
                now = self.clock()
                if name in _SCALAR:
                    if axis is not None:
                        raise _BadCommand(_E_CMD_FORMAT_ERROR)
                    return self._scalar(name, args, now)
                if name in _AXIS_RW or name in _AXIS_RO:
                    return [self._axis_command(name, None if axis is None else int(axis), args, now)]
                raise _BadCommand(_E_CMD_UNKNOWN)
        except _BadCommand as bad:
            self.errors += 1
            return [f"E{bad.code}"]

    def _values(self, name: str, now: float) -> list[float]:
        if name == "temp":
            return list(self.config.temperatures)
        if name in ("pos", "vel", "state"):
            states = self._states(now)
            if name == "pos":
                return [s[0] for s in states]
            if name == "vel":
                return [s[1] for s in states]
            return [float(self._axis_state(j, s, now)) for j, s in enumerate(states)]
        return list({"p": self._targets, "v": self._v, "a": self._a, "vlim": self.vlim_deg, "alim": self.alim_deg,
                     "power": [float(x) for x in self._power]}[name])

    def _axis_command(self, name: str, axis: int | None, args: str | None, now: float) -> str:
        n = NUM_TEMPERATURES if name == "temp" else NUM_AXES
        if axis is not None and not 0 <= axis < n:
            raise _BadCommand(_E_INDEX_OUT_OF_BOUNDS)
        if args is not None:
            if name in _AXIS_RO:
                raise _BadCommand(_E_CMD_FORMAT_ERROR)
            fields = [f.strip() for f in args.split(",")]
            if not all(_NUMBER_RE.match(f) for f in fields):
                raise _BadCommand(_E_CMD_FORMAT_ERROR)
            values = [float(f) for f in fields]
            want = 1 if axis is not None else NUM_AXES
            if len(values) < want:
                raise _BadCommand(_E_NOT_ENOUGH_PARAMS)
            if len(values) > want:
                raise _BadCommand(_E_CMD_FORMAT_ERROR)
            axes = [axis] if axis is not None else list(range(NUM_AXES))
            self._write(name, axes, values, now)
        values = self._values(name, now)
        if name in ("state", "power"):
            text = lambda vs: ",".join(str(int(v)) for v in vs)  # noqa: E731
        else:
            text = _fmt
        if axis is not None:
            return f"{name.upper()}({axis})={text([values[axis]])}"
        return f"{name.upper()}={text(values)}"

    def _write(self, name: str, axes: list[int], values: list[float], now: float) -> None:
        for j, x in zip(axes, values, strict=True):  # validate all before changing any
            if not math.isfinite(x):
                raise _BadCommand(_E_RANGE_ERROR)
            if name == "p" and not self.lower_deg[j] - LIMIT_TOL_DEG <= x <= self.upper_deg[j] + LIMIT_TOL_DEG:
                raise _BadCommand(_E_RANGE_ERROR)
            if name == "v":
                lo = -self.vlim_deg[j] if self._controller != Controller.POSE else 0.0
                if not lo - LIMIT_TOL_DEG <= x <= self.vlim_deg[j] + LIMIT_TOL_DEG:
                    raise _BadCommand(_E_RANGE_ERROR)
            if name == "a" and not 0.0 < x <= self.alim_deg[j] + LIMIT_TOL_DEG:
                raise _BadCommand(_E_RANGE_ERROR)
            if name == "power" and x not in (0.0, 1.0):
                raise _BadCommand(_E_RANGE_ERROR)
        states = self._states(now)
        for j, x in zip(axes, values, strict=True):
            if name == "p":
                self._targets[j] = min(max(x, self.lower_deg[j]), self.upper_deg[j])
            elif name == "a":
                self._a[j] = min(x, self.alim_deg[j])
            elif name == "v":
                self._v[j] = max(min(x, self.vlim_deg[j]), -self.vlim_deg[j])
                if self._controller != Controller.POSE and self._power[j]:
                    ramp = math.inf if self._controller == Controller.VELOCITY else self._a[j]
                    p, v, _ = states[j]
                    self._motion[j] = _motion.plan_velocity(p, v, self._v[j], ramp, t0=now)
            elif name == "power":
                self._power[j] = bool(x)
                self._motion[j] = _motion.rest(states[j][0], now)  # switched on or off: it holds where it is

    def _brake(self, j: int, state: tuple[float, float, bool], now: float) -> None:
        self._motion[j] = _motion.plan_velocity(state[0], state[1], 0.0, self.alim_deg[j], t0=now)

    def _scalar(self, name: str, args: str | None, now: float) -> list[str]:
        if name == "con":
            if args is not None:
                if args.strip() not in ("0", "1", "2"):
                    raise _BadCommand(_E_RANGE_ERROR)
                new = Controller(int(args))
                if new != self._controller:
                    for j, st in enumerate(self._states(now)):
                        self._brake(j, st, now)
                    self._controller = new
                    default = [min(DEFAULT_VELOCITY_DEG, lim) for lim in self.vlim_deg]
                    self._v = default if new == Controller.POSE else [0.0] * NUM_AXES
            return [f"CON={int(self._controller)}"]
        if args is not None:
            raise _BadCommand(_E_CMD_FORMAT_ERROR)
        if name == "m":
            return self._move(now)
        if name == "stop":
            for j, st in enumerate(self._states(now)):
                self._brake(j, st, now)
            if self._controller != Controller.POSE:
                self._v = [0.0] * NUM_AXES
            return ["STOP"]
        return [{"ver": f"VER={self.config.version}", "id": f"ID={self.config.hand_id}",
                 "sn": f"SN={self.config.serial_number}", "numaxis": f"NUMAXIS={NUM_AXES}"}[name]]

    def _move(self, now: float) -> list[str]:
        if self._controller != Controller.POSE:
            raise _BadCommand(_E_CMD_FAILED)
        if not any(self._power):
            raise _BadCommand(_E_AXIS_DISABLED)
        states = self._states(now)
        movers = []
        for j, (p, v, _) in enumerate(states):
            if not self._power[j]:
                continue
            if self._v[j] <= _motion.VEL_TOL:  # zero speed: this axis does not take part (it stops)
                self._brake(j, states[j], now)
            elif abs(self._targets[j] - p) > _motion.POS_TOL or abs(v) > _motion.VEL_TOL:
                movers.append(j)
            else:
                self._motion[j] = _motion.rest(p, now)
        duration = max((_motion.min_duration(states[j][0], states[j][1], self._targets[j], self._v[j], self._a[j])
                        for j in movers), default=0.0)
        for j in movers:
            p, v, _ = states[j]
            self._motion[j] = _motion.plan_move(p, v, self._targets[j], self._v[j], self._a[j], t0=now,
                                                duration=duration)
        replies = []
        if self.config.debug_lines:
            distance = max((abs(self._targets[j] - states[j][0]) for j in movers), default=0.0)
            replies.append(f"@max distance={distance:.2f}, T={duration:.3f}s, num_points: {int(duration * 100)}")
        # rounded up: once the reported time has passed, the move is over
        scale = 10.0 ** WIRE_DECIMALS
        replies.append(f"M={math.ceil(duration * scale - 1e-6) / scale:.{WIRE_DECIMALS}f}s")
        return replies


# ---------------------------------------------------------------------------------------------- client
@dataclass(frozen=True)
class SdhClientConfig:
    """The host driver."""

    robot: str = "schunk_sdh"  # robot whose joint limits are checked before sending
    timeout: float = 0.25  # [s] wait for a reply line
    retries: int = 2  # re-sends after a timeout, a garbled reply or a garbled-command error (E11, E13, E14)
    handshake: bool = True  # ask the firmware version on entering: fail early when no hand answers
    power_on_enter: bool = True  # switch all axes on when entering (the hand starts with power off)
    stop_on_exit: bool = True  # send stop when leaving: the axes brake to rest and hold

    def __post_init__(self) -> None:
        if not self.timeout > 0.0:
            raise ConfigError(f"SdhClientConfig.timeout must be > 0 s, got {self.timeout!r}")
        if not (isinstance(self.retries, int) and self.retries >= 0):
            raise ConfigError(f"SdhClientConfig.retries must be an int >= 0, got {self.retries!r}")


@dataclass
class SdhLinkStats:
    """Counters of the link (for the run report)."""

    commands: int = 0  # exchanges that got a valid reply
    retries: int = 0  # re-sends
    timeouts: int = 0  # replies that did not arrive in time
    parse_errors: int = 0  # replies that did not parse or did not echo what was sent
    firmware_errors: int = 0  # E<code> replies
    last_round_trip_s: float | None = None  # [s] send of the command to its reply line (wall time)


class SdhClient:
    """Host driver of a Schunk SDH over CAN (ids 42/43). Radians in and out, model joint order.

    Every method sends one command line and waits for its reply (serialised with a lock, so threads may
    share a client). Joint limits of the robot model are checked before sending (JointLimitError names
    the joint, its SDH axis, the value and the valid range); E replies raise SdhFirmwareError; a reply
    that does not arrive within ``config.timeout`` or does not parse is retried ``config.retries`` times
    after a resynchronisation, then ReplyTimeoutError / SdhParseError is raised. A refused send raises
    BusOffError at once (no retry, no hang).
    """

    def __init__(self, bus: can.BusABC, config: SdhClientConfig | None = None) -> None:
        self.bus = bus
        self.config = SdhClientConfig() if config is None else config
        model = _sdh_model(self.config.robot)
        #: joint names in the order of every array of this API
        self.joint_names: tuple[str, ...] = tuple(model.actuated)
        #: joint limits [rad], [rad/s], [rad/s^2], model order
        self.lower = np.array(model.lower, dtype=float)
        self.upper = np.array(model.upper, dtype=float)
        self.velocity_limit = np.array(model.velocity, dtype=float)
        self.acceleration_limit = np.array(model.acceleration, dtype=float)
        self._model_index = [self.joint_names.index(n) for n in WIRE_JOINTS]
        self._wire_index = [WIRE_JOINTS.index(n) for n in self.joint_names]
        self._assembler = LineAssembler()
        self._lines: deque[str] = deque()
        self._lock = threading.RLock()
        self._controller: Controller | None = None
        self.stats = SdhLinkStats()
        #: debug lines ('@...') received, newest last
        self.debug_lines: deque[str] = deque(maxlen=200)
        #: retries, timeouts and refusals, for the run report
        self.events: list[CanEvent] = []

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> SdhClient:
        if self.config.handshake:
            version = self.version()
            log.info("SDH on %s: firmware %s, controller %s", self.bus.channel_info, version, self.controller().name)
        if self.config.power_on_enter:
            self.power(True)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.config.stop_on_exit:
            try:
                self.stop()
            except HilCanError as err:
                log.warning("SDH: stop on exit failed: %s", err)

    # ------------------------------------------------------------------ conversions
    def _to_wire(self, values: np.ndarray) -> list[float]:
        """(7,) model order -> wire order, radians -> degrees."""
        return [math.degrees(float(values[k])) for k in self._model_index]

    def _from_wire(self, values_deg: Sequence[float]) -> np.ndarray:
        out = np.empty(NUM_AXES)
        for j, k in enumerate(self._model_index):
            out[k] = math.radians(values_deg[j])
        return out

    def _joint(self, joint: str | int) -> tuple[int, int]:
        """(model index, wire axis) of a joint name or model index."""
        if isinstance(joint, str):
            if joint not in self.joint_names:
                raise InvalidInputError(f"unknown SDH joint {joint!r}; valid: {', '.join(self.joint_names)}")
            k = self.joint_names.index(joint)
        elif isinstance(joint, (int, np.integer)) and 0 <= int(joint) < NUM_AXES:
            k = int(joint)
        else:
            raise InvalidInputError(f"SDH joint must be a name or an index in [0, {NUM_AXES}), got {joint!r}")
        return k, self._wire_index[k]

    def _vector(self, values, what: str) -> np.ndarray:
        arr = np.asarray(values, dtype=float)
        if arr.ndim == 0:
            arr = np.full(NUM_AXES, float(arr))
        if arr.shape != (NUM_AXES,):
            raise InvalidInputError(f"SDH {what} must have shape ({NUM_AXES},) (model order: "
                                    f"{', '.join(self.joint_names)}), got {arr.shape}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise InvalidInputError(f"SDH {what}: {self.joint_names[bad[0]]} = {arr[bad[0]]!r} is not finite")
        return arr

    def _check_range(self, what: str, unit: str, arr: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     ks: Iterable[int]) -> None:
        tol = math.radians(LIMIT_TOL_DEG)
        for k in ks:
            if not lo[k] - tol <= arr[k] <= hi[k] + tol:
                raise JointLimitError(
                    f"SDH {what} for {self.joint_names[k]} (SDH axis {self._wire_index[k]}) = {arr[k]:.6g} {unit} "
                    f"({math.degrees(arr[k]):.4g} deg{unit[3:]}) is outside its range [{lo[k]:.6g}, {hi[k]:.6g}] "
                    f"{unit} ([{math.degrees(lo[k]):.4g}, {math.degrees(hi[k]):.4g}] deg{unit[3:]})")

    def _velocity_range(self) -> tuple[np.ndarray, np.ndarray]:
        signed = self._controller not in (None, Controller.POSE)
        return (-self.velocity_limit if signed else np.zeros(NUM_AXES)), self.velocity_limit

    # ------------------------------------------------------------------ the exchange
    def _drain(self) -> None:
        """Drop frames already waiting (late replies to an earlier command) and any partial line."""
        try:
            while self.bus.recv(timeout=0.0) is not None:
                pass
        except can.CanError:
            pass
        self._assembler.reset()
        self._lines.clear()

    def _resync(self) -> None:
        """After a garbled exchange: end any partial line on the hand's side, wait for quiet, drop it all."""
        try:
            _send_frames(self.bus, [can.Message(arbitration_id=TO_HAND_ID, data=EOL, is_extended_id=False)],
                         "SDH resync")
        except BusOffError:
            raise
        start = last = time.monotonic()
        while True:
            now = time.monotonic()
            if now - last >= RESYNC_QUIET_S or now - start >= RESYNC_MAX_S:
                break
            try:
                msg = self.bus.recv(timeout=RESYNC_QUIET_S)
            except can.CanError:
                break
            if msg is not None:
                last = time.monotonic()
        self._assembler.reset()
        self._lines.clear()

    def _read_line(self, command: str, deadline: float) -> str:
        while True:
            while self._lines:
                line = self._lines.popleft().strip(" ")
                if line.startswith("@"):
                    self.debug_lines.append(line)
                    log.debug("SDH debug: %s", line)
                elif line:
                    return line
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                partial = self._assembler.pending
                raise ReplyTimeoutError(
                    f"no reply from the SDH to {command!r} within {self.config.timeout:g} s on CAN id "
                    f"{FROM_HAND_ID} ({self.bus.channel_info})" + (f"; partial line {partial!r}" if partial else
                                                                   ": is the hand powered and on this bus?"))
            try:
                msg = self.bus.recv(timeout=remaining)
            except can.CanError as exc:
                raise BusOffError(f"receiving the SDH's reply to {command!r} failed on {self.bus.channel_info!r}: "
                                  f"{exc}") from exc
            if msg is None or msg.arbitration_id != FROM_HAND_ID or msg.is_extended_id or msg.is_error_frame \
                    or msg.is_remote_frame:
                continue
            self._lines.extend(self._assembler.feed(bytes(msg.data)))

    def _exchange(self, command: str, parse: Callable[[str], Any], *, retry_garbled: bool = True) -> Any:
        frames = frames_for_line(command, TO_HAND_ID)
        attempts = self.config.retries + 1
        failure: HilCanError | None = None
        with self._lock:
            for attempt in range(attempts):
                if attempt:
                    self.stats.retries += 1
                    self.events.append(CanEvent(time.monotonic(), "retry", None, None, f"{command!r}: {failure}"))
                    log.info("SDH: retrying %r after: %s", command, failure)
                    self._resync()
                else:
                    self._drain()
                t0 = time.monotonic()
                _send_frames(self.bus, frames, f"sending {command!r} to the SDH")
                try:
                    reply = self._read_line(command, t0 + self.config.timeout)
                except ReplyTimeoutError as exc:
                    self.stats.timeouts += 1
                    failure = exc
                    continue
                code = _firmware_error(reply)
                if code is not None:
                    self.stats.firmware_errors += 1
                    name = FIRMWARE_ERRORS.get(code, "unknown error code")
                    failure = SdhFirmwareError(f"the SDH refused {command!r}: {reply} ({name})", code, name)
                    if retry_garbled and code in _GARBLED_ERRORS:
                        continue
                    raise failure
                try:
                    value = parse(reply)
                except SdhParseError as exc:
                    self.stats.parse_errors += 1
                    failure = exc
                    continue
                self.stats.commands += 1
                self.stats.last_round_trip_s = time.monotonic() - t0
                return value
        assert failure is not None
        self.events.append(CanEvent(time.monotonic(), "timeout" if isinstance(failure, ReplyTimeoutError)
                                    else "protocol_error", None, None, f"{command!r}: {failure}"))
        if attempts > 1:
            failure.args = (f"{failure.args[0]} (after {attempts} attempts)",)
        raise failure

    def command(self, line: str) -> str:
        """Send one raw command line (no CR LF), return its reply line (debug lines skipped).

        Raises SdhFirmwareError on an ``E<code>`` reply, ReplyTimeoutError without a reply.
        """
        return self._exchange(line, lambda reply: reply, retry_garbled=False)

    def _get(self, name: str, count: int = NUM_AXES) -> list[float]:
        return self._exchange(name, lambda r: parse_values(r, name, count))

    def _set(self, name: str, wire_values: Sequence[float]) -> list[float]:
        text = ",".join(f"{v:.{WIRE_DECIMALS + 1}f}" for v in wire_values)

        def parse(reply: str) -> list[float]:
            echo = parse_values(reply, name, len(wire_values))
            bad = [j for j, (a, b) in enumerate(zip(echo, wire_values, strict=True))
                   if abs(a - b) > 2 * WIRE_RESOLUTION_DEG]
            if bad:
                raise SdhParseError(f"SDH reply {reply!r} to {name!r} does not echo the sent values at axis {bad[0]}")
            return echo

        return self._exchange(f"{name}={text}", parse)

    def _axis_get(self, name: str, axis: int) -> float:
        return self._exchange(f"{name}({axis})", lambda r: parse_values(r, name, axis=axis))[0]

    # ------------------------------------------------------------------ targets and motion
    def set_targets(self, q) -> np.ndarray:
        """Target angles ``q (7,)`` [rad] (``p=``); returns the targets the hand stored [rad]."""
        q = self._vector(q, "targets [rad]")
        self._check_range("target", "rad", q, self.lower, self.upper, range(NUM_AXES))
        q = np.clip(q, self.lower, self.upper)
        return self._from_wire(self._set("p", self._to_wire(q)))

    def set_target(self, joint: str | int, q: float) -> float:
        """One joint's target angle [rad] (``p(i)=x``), by name or model index; returns the stored value."""
        k, axis = self._joint(joint)
        arr = np.zeros(NUM_AXES)
        arr[k] = float(q)
        self._check_range("target", "rad", arr, self.lower, self.upper, [k])
        value = math.degrees(min(max(float(q), self.lower[k]), self.upper[k]))
        reply = self._exchange(f"p({axis})={value:.{WIRE_DECIMALS + 1}f}", lambda r: parse_values(r, "p", axis=axis))
        return math.radians(reply[0])

    def targets(self) -> np.ndarray:
        """Target angles (7,) [rad]."""
        return self._from_wire(self._get("p"))

    def set_velocities(self, qd) -> np.ndarray:
        """Target velocities (7,) [rad/s] (``v=``): speeds ``>= 0`` of the pose controller's moves, or the
        signed velocities of the velocity controllers (which start moving at once)."""
        qd = self._vector(qd, "velocities [rad/s]")
        lo, hi = self._velocity_range()
        self._check_range("velocity", "rad/s", qd, lo, hi, range(NUM_AXES))
        return self._from_wire(self._set("v", self._to_wire(np.clip(qd, lo, hi))))

    def target_velocities(self) -> np.ndarray:
        """Target velocities (7,) [rad/s]."""
        return self._from_wire(self._get("v"))

    def set_accelerations(self, qdd) -> np.ndarray:
        """Target accelerations (7,) [rad/s^2] (``a=``), each in (0, limit]."""
        qdd = self._vector(qdd, "accelerations [rad/s^2]")
        self._check_range("acceleration", "rad/s^2", qdd, np.zeros(NUM_AXES), self.acceleration_limit,
                          range(NUM_AXES))
        bad = np.flatnonzero(qdd <= 0.0)
        if bad.size:
            raise JointLimitError(f"SDH acceleration for {self.joint_names[bad[0]]} must be > 0 rad/s^2, got "
                                  f"{qdd[bad[0]]!r}")
        return self._from_wire(self._set("a", self._to_wire(qdd)))

    def target_accelerations(self) -> np.ndarray:
        """Target accelerations (7,) [rad/s^2]."""
        return self._from_wire(self._get("a"))

    def velocity_limits(self) -> np.ndarray:
        """The hand's velocity limits (7,) [rad/s] (``vlim``)."""
        return self._from_wire(self._get("vlim"))

    def acceleration_limits(self) -> np.ndarray:
        """The hand's acceleration limits (7,) [rad/s^2] (``alim``)."""
        return self._from_wire(self._get("alim"))

    def move(self) -> float:
        """Start the move to the targets (``m``); returns its expected duration [s]. Does not wait."""
        def parse(reply: str) -> float:
            m = re.match(rf"^M=({_NUMBER})s?$", reply)
            if m is None:
                raise SdhParseError(f"SDH reply {reply!r} to 'm' is not 'M=<duration>s'")
            return float(m.group(1))

        return self._exchange("m", parse)

    def move_to(self, q) -> float:
        """:meth:`set_targets` then :meth:`move`: the expected duration [s]. One streaming step in pose mode."""
        self.set_targets(q)
        return self.move()

    def stop(self) -> None:
        """Stop all axes: they brake to rest and hold (``stop``)."""
        def parse(reply: str) -> None:
            if reply != "STOP":
                raise SdhParseError(f"SDH reply {reply!r} to 'stop' is not 'STOP'")

        self._exchange("stop", parse)

    def set_controller(self, controller: Controller | int) -> Controller:
        """Select the controller (``con=``): POSE (p + m), VELOCITY or VELOCITY_ACCELERATION (v)."""
        try:
            controller = Controller(int(controller))
        except ValueError as exc:
            raise InvalidInputError(f"SDH controller must be one of {[c.name for c in Controller]}, got "
                                    f"{controller!r}") from exc
        value = self._exchange(f"con={int(controller)}", lambda r: parse_values(r, "con", 1))[0]
        self._controller = Controller(int(value))
        return self._controller

    def controller(self) -> Controller:
        """The active controller (``con``)."""
        value = int(self._exchange("con", lambda r: parse_values(r, "con", 1))[0])
        try:
            self._controller = Controller(value)
        except ValueError as exc:
            raise SdhParseError(f"SDH reports unknown controller {value}") from exc
        return self._controller

    # ------------------------------------------------------------------ actual values
    def positions(self) -> np.ndarray:
        """Measured joint angles (7,) [rad] (``pos``)."""
        return self._from_wire(self._get("pos"))

    def position(self, joint: str | int) -> float:
        """One joint's measured angle [rad] (``pos(i)``)."""
        _, axis = self._joint(joint)
        return math.radians(self._axis_get("pos", axis))

    def velocities(self) -> np.ndarray:
        """Measured joint velocities (7,) [rad/s] (``vel``)."""
        return self._from_wire(self._get("vel"))

    def state(self) -> tuple[AxisState, ...]:
        """Axis states (7,), model order (``state``)."""
        values = self._get("state")
        try:
            wire = [AxisState(int(v)) for v in values]
        except ValueError as exc:
            raise SdhParseError(f"SDH reports an unknown axis state in {values}") from exc
        return tuple(wire[self._wire_index[k]] for k in range(NUM_AXES))

    def temperatures(self) -> np.ndarray:
        """Temperatures (9,) [deg C]: the 7 motors (SDH axis order), FPGA, PCB (``temp``)."""
        return np.array(self._get("temp", NUM_TEMPERATURES))

    def power(self, on: bool | Sequence[bool] = True) -> np.ndarray:
        """Switch axes on or off (``power=``): one flag for all or (7,) flags, model order; returns the flags."""
        flags = np.broadcast_to(np.asarray(on, dtype=bool), (NUM_AXES,))
        values = self._exchange("power=" + ",".join(str(int(flags[k])) for k in self._model_index),
                                lambda r: parse_values(r, "power", NUM_AXES))
        return self._from_wire_flags(values)

    def powered(self) -> np.ndarray:
        """Power flags (7,) bool, model order (``power``)."""
        return self._from_wire_flags(self._get("power"))

    def _from_wire_flags(self, values: Sequence[float]) -> np.ndarray:
        return np.array([bool(values[self._wire_index[k]]) for k in range(NUM_AXES)])

    # ------------------------------------------------------------------ identification
    def _text(self, name: str) -> str:
        def parse(reply: str) -> str:
            head = f"{name.upper()}="
            if not reply.startswith(head):
                raise SdhParseError(f"SDH reply {reply!r} to {name!r} does not start with {head!r}")
            return reply[len(head):]

        return self._exchange(name, parse)

    def version(self) -> str:
        """Firmware version (``ver``)."""
        return self._text("ver")

    def hand_id(self) -> str:
        """The hand's id (``id``)."""
        return self._text("id")

    def serial_number(self) -> str:
        """Serial number (``sn``)."""
        return self._text("sn")

    def num_axes(self) -> int:
        """Number of axes (``numaxis``)."""
        return int(self._exchange("numaxis", lambda r: parse_values(r, "numaxis", 1))[0])
