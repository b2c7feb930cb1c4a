"""Our FRI remote (the controller side): a UDP server that answers every measurement of the KRC, mirrors the
setpoint outside command mode, switches MON -> CMD through the KRL handshake, streams a plan through the
safety layer in joint position mode, and returns to MON.

::

    from hil.fri.remote import FriRemote, RemoteConfig

    with FriRemote(RemoteConfig(port=49938), capture="run.pcap") as remote:
        first = remote.connect()                 # waits for the KRC; first.setpoint (7,) [rad]
        # plan from first.setpoint, sampled at remote.cycle_s (the KRC's cycle)
        result = remote.stream(plan_q)           # (N, 7) [rad]: MON -> CMD, plan, settle, CMD -> MON
        result.status, result.reason, result.records, result.events
        for rec in remote.iter_stream(plan_q):   # the same, one CycleRecord per answered packet
            ...                                  # runs between answers: keep it short
        remote.idle(1.0)                         # keep answering (mirroring) while doing something else

**Answers.** Each received datagram is decoded (malformed ones are counted and ignored); only a
measurement newer than the last one answered (uint16 ``sendSeqCount`` in serial-number order) is
answered - duplicates and late (reordered, stale) packets are ignored, and when several are queued
only the newest is answered (a KRC that restarted its counter is followed after
:data:`SEQ_RESYNC_PACKETS` older-looking packets). The answer copies its ``sendSeqCount`` into ``reflSeqCount``, carries
our own counter and ``cmdFlags = JNTPOS``, and goes back to the sender's address. The work between
receipt and send is a decode, a safety filter call and an encode (tens of microseconds); records and
the capture are written after the send.

**Timing.** The thread that calls :meth:`FriRemote.exchange` (through ``stream``, ``idle`` ...) must be
free at each measurement: a callback (``on_cycle``, or the body of an ``iter_stream`` loop) runs in
the slack after an answer; other Python threads of the process hold the GIL for up to
``sys.getswitchinterval()`` (5 ms by default), so keep heavy work in another process or lower the
switch interval; ``realtime_priority`` runs the answering thread SCHED_FIFO where permitted; freezing
the garbage collector's heap (``gc.collect(); gc.freeze()``) before streaming avoids long collections.

**Mirroring.** Outside command mode every answer commands ``cmdJntPos + cmdJntPosFriOffset``
(:func:`~hil.fri.packets.setpoint`), so the switch to CMD never jumps.

**Streaming** (:meth:`FriRemote.iter_stream`): connect (first measurement; the plan's first sample must
be within ``plan_start_tolerance_rad`` of the setpoint, and the plan is shifted onto it exactly), ask for
CMD through the handshake (:mod:`hil.fri.handshake`) until the KRC is in CMD (``start_timeout_s``), then
command ``plan[i]`` with ``i`` the KRC cycles since the switch (by sequence counter: a lost cycle is
skipped, never replayed late, so the plan keeps the KRC's time), through a
:class:`~hil.safety.SafetyLayer` with the robot's limits; hold the last sample ``settle_s``; ask for
MON and mirror once there. The safety layer's watchdog is fed the cycles missed (measurements we never
saw, and the KRC's miss counter); any safety event decelerates to a hold, after which the remote asks
for MON. The KRC holds its setpoint through missed answers (our mock does; to be checked on the real
KRC): once it has missed :data:`~hil.fri.mock_krc.HISTORY_RESET_CYCLES` in a row the arm is at rest
there, and the remote's hold moves there too (:meth:`~hil.safety.SafetyLayer.hold_at`), so that the
next answer that gets through commands no jump. The result's :class:`StreamStatus` says how it ended:
the KRC refusing to start, an interpolation error, the KRC leaving CMD (quality), a safety hold, the
KRC falling silent.
"""

from __future__ import annotations

import logging
import math
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum
from pathlib import Path
from typing import NamedTuple

import numpy as np

from electrograsp.errors import ConfigError, ElectrograspError, InvalidInputError

from ..safety import EventKind, SafetyEvent, SafetyLayer, SafetyLimits, WatchdogConfig
from ._rt import restore_scheduling, set_realtime
from .capture import CaptureWriter
from .handshake import Handshake, Request, request_for, write_request
from .mock_krc import DEFAULT_PORT, HISTORY_RESET_CYCLES
from .packets import (
    N_JOINTS,
    SEQ_MODULUS,
    CmdFlags,
    FriPacketError,
    FriQuality,
    FriState,
    RobotError,
    RobotWarning,
    decode_measurement,
    encode_command,
    new_command,
    seq_newer,
    setpoint,
)
from .records import RECORD_DTYPE, RecordLog, save_records

#: The cycle [s] of the safety layer built to warm its kernel up (any: the kernel compiles for the array types).
WARM_UP_CYCLE_S = 0.001

__all__ = [
    "PLAN_START_TOLERANCE",
    "SEQ_RESYNC_PACKETS",
    "CycleRecord",
    "Decision",
    "FriError",
    "FriRemote",
    "FriStreamError",
    "FriTimeoutError",
    "Phase",
    "RemoteConfig",
    "StreamResult",
    "StreamRun",
    "StreamStatus",
]

log = logging.getLogger(__name__)

#: Largest distance [rad] of a plan's first sample from the KRC's setpoint; within it the plan is shifted
#: onto the setpoint, beyond it refused (plan from the measured setpoint: :meth:`FriRemote.connect`).
PLAN_START_TOLERANCE = 1e-3
#: Consecutive measurements that are not newer than the last one answered after which the remote accepts
#: the KRC's counter afresh (the KRC restarted: friClose / friOpen); fewer are duplicates or stale ones.
SEQ_RESYNC_PACKETS = 50
_RECV_BYTES = 2048


class FriError(ElectrograspError):
    """An FRI session that did not go as asked."""


class FriTimeoutError(FriError):
    """The KRC sent nothing within the timeout."""


class FriStreamError(FriError):
    """A stream that did not complete; ``result`` holds its :class:`StreamResult`."""

    def __init__(self, result: StreamResult) -> None:
        super().__init__(f"FRI stream ended {result.status.value}: {result.reason}")
        self.result = result


class Phase(IntEnum):
    """What the remote is doing (recorded per cycle)."""

    IDLE = 0  # mirroring, wants MON
    STARTING = 1  # mirroring, asking for CMD
    STREAMING = 2  # commanding the plan
    SETTLING = 3  # commanding the plan's last sample
    HOLDING = 4  # the safety layer decelerates to a hold
    STOPPING = 5  # holding, asking for MON
    DONE = 6  # the stream ended; mirroring


class StreamStatus(StrEnum):
    """How a stream ended."""

    COMPLETED = "completed"  # the whole plan, back in MON
    START_REFUSED = "start_refused"  # the KRC did not enter CMD (quality, pending error, timeout)
    INTERPOLATION_ERROR = "interpolation_error"  # the KRC raised an interpolation (or joint limit) error
    KRC_LEFT_CMD = "krc_left_cmd"  # the KRC dropped to MON mid-plan (quality collapsed)
    SAFETY_HOLD = "safety_hold"  # a safety event stopped the plan; held, back in MON
    PEER_TIMEOUT = "peer_timeout"  # the KRC fell silent
    STOP_TIMEOUT = "stop_timeout"  # held, but the KRC did not return to MON in time


@dataclass(frozen=True)
class RemoteConfig:
    """The remote's setup; the defaults suit a real KRC on the robot's network."""

    host: str = "0.0.0.0"  # address to bind ("127.0.0.1" for loopback tests)
    port: int = DEFAULT_PORT  # UDP port (0: a free one, see FriRemote.address)
    handshake: Handshake = Handshake.STANFORD  # KRL handshake of the KRC's program
    robot: str = "kuka_lwr4"  # electrograsp robot whose limits the safety layer enforces
    safety_scale: float = 1.0  # safety velocity / acceleration / jerk limits = the robot's times this
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)  # safety watchdog thresholds
    connect_timeout_s: float = 10.0  # [s] wait for the first measurement
    start_timeout_s: float = 5.0  # [s] wait for CMD after asking
    stop_timeout_s: float = 2.0  # [s] wait for MON after asking
    peer_timeout_s: float = 0.1  # [s] longest silence of the KRC during a stream
    settle_s: float = 0.1  # [s] hold the plan's last sample this long before asking for MON
    plan_start_tolerance_rad: float = PLAN_START_TOLERANCE  # [rad] plan[0] vs setpoint (see the constant)
    realtime_priority: int | None = None  # SCHED_FIFO priority of the thread that opens the remote (1..99;
    # None: normal); set at open(), restored at close() (same thread)

    def __post_init__(self) -> None:
        if not (isinstance(self.port, int) and 0 <= self.port < 65536):
            raise ConfigError(f"RemoteConfig.port must be in 0..65535, got {self.port!r}")
        object.__setattr__(self, "handshake", Handshake(self.handshake))
        if not (isinstance(self.safety_scale, int | float) and 0 < self.safety_scale <= 1):
            raise ConfigError(f"RemoteConfig.safety_scale must be in (0, 1], got {self.safety_scale!r}")
        for name in ("connect_timeout_s", "start_timeout_s", "stop_timeout_s", "peer_timeout_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"RemoteConfig.{name} must be a duration > 0 [s], got {v!r}")
        for name in ("settle_s", "plan_start_tolerance_rad"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"RemoteConfig.{name} must be finite and >= 0, got {v!r}")


class Decision(NamedTuple):
    """What a policy answers to one measurement."""

    command: np.ndarray | None  # (7,) [rad] jntPos; None: mirror the setpoint
    request: Request  # handshake request to write
    phase: Phase = Phase.IDLE
    plan_index: int = -1
    holding: bool = False
    events: tuple[SafetyEvent, ...] = ()


#: A policy maps (measurement record, gap, krc_time [s]) to a Decision.
Policy = Callable[[np.ndarray, int, float], Decision]


class CycleRecord(NamedTuple):
    """One answered measurement (see :data:`~hil.fri.records.RECORD_DTYPE` for the fields)."""

    index: int  # row in FriRemote.records()
    t_recv: float  # [s] perf_counter at receipt
    t_send: float  # [s] perf_counter after the answer was sent
    seq: int  # the KRC's sendSeqCount
    krc_time: float  # [s] unwrapped KRC cycles times the cycle
    gap: int  # measurements never seen before this one
    state: FriState
    quality: FriQuality
    error: int  # robot.error bits
    warning: int  # robot.warning bits
    miss_counter: int
    phase: Phase
    request: Request
    plan_index: int
    holding: bool
    setpoint: np.ndarray  # (7,) [rad]
    measured: np.ndarray  # (7,) [rad]
    commanded: np.ndarray  # (7,) [rad] what we sent (float32 on the wire)
    events: tuple[SafetyEvent, ...]  # safety events raised in this cycle
    msr: np.ndarray  # the decoded measurement (read-only)


@dataclass(frozen=True, eq=False)
class StreamResult:
    """How a stream ended and what happened on the way."""

    status: StreamStatus
    reason: str
    records: np.ndarray  # RECORD_DTYPE rows of this stream
    events: list[SafetyEvent]  # safety events of this stream
    plan_offset: np.ndarray  # (7,) [rad] shift applied to the plan to start on the setpoint
    cycle_s: float  # [s] the KRC's cycle
    plan_samples: int  # N

    @property
    def ok(self) -> bool:
        return self.status is StreamStatus.COMPLETED

    def raise_for_status(self) -> StreamResult:
        """Raise :class:`FriStreamError` unless the stream completed; returns self."""
        if not self.ok:
            raise FriStreamError(self)
        return self

    @property
    def cycles_in_cmd(self) -> int:
        return int((self.records["state"] == FriState.CMD).sum())

    def tracking_error(self) -> np.ndarray:
        """measured - commanded (M, 7) [rad] over the cycles in CMD."""
        r = self.records[self.records["state"] == FriState.CMD]
        return r["measured"] - r["commanded"]


class FriRemote:
    """The controller side of FRI (see the module docstring). Single-threaded: the calling thread answers."""

    def __init__(self, config: RemoteConfig | None = None, *, capture: str | Path | CaptureWriter | None = None,
                 max_records: int | None = 10_000_000) -> None:
        from electrograsp import robots

        self.config = config or RemoteConfig()
        self.model = robots.load(self.config.robot)
        if self.model.dof != N_JOINTS:
            raise ConfigError(f"FRI drives {N_JOINTS} joints; robot {self.config.robot!r} has {self.model.dof}")
        # A stream builds its safety layer between the KRC's first two measurements: its check kernel is compiled
        # (or loaded from numba's cache, ~0.1 s) here, once, so that this costs the KRC no answers then.
        SafetyLayer(SafetyLimits.from_model(self.model, WARM_UP_CYCLE_S, scale=self.config.safety_scale),
                    self.config.watchdog)
        self._capture_arg = capture
        self.capture: CaptureWriter | None = None
        self._sock: socket.socket | None = None
        self._sched: tuple[int, int] | None = None
        self._log = RecordLog(RECORD_DTYPE, max_rows=max_records)
        self._cmd = new_command()
        self._cmd["cmd"]["cmdFlags"] = int(CmdFlags.JNTPOS)
        self._our_seq = 0
        self._last_seq: int | None = None
        self._krc_cycles = 0
        self.cycle_s: float | None = None
        self.peer: tuple[str, int] | None = None
        self.last: np.ndarray | None = None
        self.events: list[SafetyEvent] = []
        self.active: StreamRun | None = None
        self.counts = {"received": 0, "answered": 0, "duplicate": 0, "stale": 0, "superseded": 0, "malformed": 0,
                       "resyncs": 0}
        self._not_newer = 0
        self._received: list[tuple[bytes, tuple[str, int], float]] = []  # for the capture, written after the send
        self._local_addr: tuple[str, int] = ("0.0.0.0", 0)

    # ------------------------------------------------------------------ life cycle
    def open(self) -> tuple[str, int]:
        """Bind the UDP socket (idempotent); returns the bound address."""
        if self._sock is None:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                sock.bind((self.config.host, self.config.port))
            except BaseException:
                sock.close()
                raise
            self._sock = sock
            self._local_addr = sock.getsockname()[:2]  # bound once: the capture's endpoint of every datagram
            self._sched = set_realtime(self.config.realtime_priority, "FRI remote")
            if isinstance(self._capture_arg, CaptureWriter):
                self.capture = self._capture_arg
            elif self._capture_arg is not None:
                self.capture = CaptureWriter(self._capture_arg)
            log.info("FRI remote listening on %s:%d (handshake %s, config %s)", *sock.getsockname(),
                     self.config.handshake.value, self.config)
        return self._sock.getsockname()

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        return self.open()

    def close(self) -> None:
        """Close the socket and the capture. Idempotent."""
        sock, self._sock = self._sock, None
        try:
            if sock is not None:
                sock.close()
                restore_scheduling(self._sched)
                self._sched = None
        finally:
            if self.capture is not None:
                self._flush_capture()
            cap, self.capture = self.capture, None
            if cap is not None:
                cap.close()

    def __enter__(self) -> FriRemote:
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def records(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Per-cycle records of every answered measurement since open (:data:`RECORD_DTYPE`)."""
        return self._log.array(start, stop)

    def save(self, path, **meta) -> Path:
        """Records, safety events and the config to ``path`` (.npz, :func:`~hil.fri.records.save_records`)."""
        return save_records(path, self.records(), self.events, {"config": repr(self.config), "counts": self.counts,
                                                                "cycle_s": self.cycle_s, **meta})

    def estop(self, reason: str = "e-stop") -> None:
        """Latch the active stream's safety hold (from any thread); no effect outside a stream."""
        run = self.active
        if run is not None and run.safety is not None:
            run.safety.estop(reason)
        else:
            log.warning("e-stop (%s) outside a stream: nothing is commanded", reason)

    # ------------------------------------------------------------------ one exchange
    def _receive(self, timeout: float):
        """The newest new measurement within ``timeout`` [s]: (record, sender, t_recv), or None."""
        self.open()
        sock = self._sock
        deadline = time.perf_counter() + timeout
        best = None
        while True:
            if best is None:
                remaining = deadline - time.perf_counter()
                if remaining <= 0:
                    return None
                sock.settimeout(remaining)
            else:
                sock.settimeout(0.0)
            try:
                data, addr = sock.recvfrom(_RECV_BYTES)
            except (TimeoutError, BlockingIOError, InterruptedError):
                if best is not None:
                    return best
                continue
            except ConnectionRefusedError:  # ICMP from an earlier answer to a peer that went away
                continue
            t = time.perf_counter()
            self.counts["received"] += 1
            if self.capture is not None:  # written after the answer left (_flush_capture): not on its way
                self._received.append((data, addr, t))
            try:
                msr = decode_measurement(data)
            except FriPacketError as exc:
                self.counts["malformed"] += 1
                log.debug("ignoring a malformed datagram from %s: %s", addr, exc)
                continue
            seq = int(msr["head"]["sendSeqCount"])
            ref = best[0]["head"]["sendSeqCount"] if best is not None else self._last_seq
            if ref is not None and not seq_newer(seq, int(ref)):
                self.counts["duplicate" if seq == int(ref) else "stale"] += 1
                self._not_newer += 1
                if self._not_newer < SEQ_RESYNC_PACKETS or best is not None:
                    continue
                log.warning("FRI remote: %d measurements in a row older than #%d: the KRC restarted its counter; "
                            "following it from #%d", self._not_newer, int(ref), seq)
                self._last_seq = None
                self.counts["resyncs"] += 1
            self._not_newer = 0
            if best is not None:
                self.counts["superseded"] += 1
            best = (msr, addr, t)

    def _flush_capture(self) -> None:
        """Write the datagrams received since the last flush into the capture, with their receipt times."""
        for data, addr, t in self._received:
            self.capture.write(data, addr, self._local_addr, t)
        self._received.clear()

    def exchange(self, policy: Policy, timeout: float) -> CycleRecord | None:
        """Receive the next new measurement (up to ``timeout`` [s]) and answer it with ``policy``'s decision.

        Returns its :class:`CycleRecord`, or None when nothing came. The building block of
        :meth:`step`, :meth:`idle` and :meth:`iter_stream`.
        """
        got = self._receive(timeout)
        if got is None:
            if self.capture is not None:
                self._flush_capture()
            return None
        msr, addr, t_recv = got
        seq = int(msr["head"]["sendSeqCount"])
        gap = 0 if self._last_seq is None else (seq - self._last_seq) % SEQ_MODULUS - 1
        self._krc_cycles += gap + 1
        self._last_seq = seq
        if self.cycle_s is None:
            self.cycle_s = round(float(msr["intf"]["desiredMsrSampleTime"]), 6) or 0.001
            log.info("FRI remote: KRC at %s:%d, cycle %g ms", *addr, self.cycle_s * 1e3)
        krc_time = self._krc_cycles * self.cycle_s
        decision = policy(msr, gap, krc_time)
        sp = setpoint(msr)
        command = sp if decision.command is None else decision.command
        cmd = self._cmd
        cmd["head"]["sendSeqCount"] = self._our_seq
        cmd["head"]["reflSeqCount"] = seq
        write_request(cmd["krl"], self.config.handshake, decision.request)
        cmd["cmd"]["jntPos"] = command
        payload = encode_command(cmd)
        self._sock.sendto(payload, addr)
        t_send = time.perf_counter()
        # ---- after the answer left
        our_seq = self._our_seq
        self._our_seq = (self._our_seq + 1) % SEQ_MODULUS
        self.peer = addr
        self.last = msr
        self.counts["answered"] += 1
        if self.capture is not None:
            self._flush_capture()
            self.capture.write(payload, self._local_addr, addr, t_send)
        intf, robot, st = msr["intf"], msr["robot"], msr["intf"]["stat"]
        measured = msr["data"]["msrJntPos"].astype(np.float64)
        commanded = np.asarray(command, dtype=np.float64)
        index = len(self._log)
        self._log.append((t_recv, t_send, seq, krc_time, gap, our_seq, int(intf["state"]), int(intf["quality"]),
                          int(robot["error"]), int(robot["warning"]), int(st["missCounter"]), float(st["answerRate"]),
                          float(st["latency"]), float(st["jitter"]), int(decision.request), int(decision.phase),
                          decision.plan_index, decision.holding, sp, measured, commanded))
        return CycleRecord(index, t_recv, t_send, seq, krc_time, gap, FriState(int(intf["state"])),
                           FriQuality(int(intf["quality"])), int(robot["error"]), int(robot["warning"]),
                           int(st["missCounter"]), decision.phase, decision.request, decision.plan_index,
                           decision.holding, sp, measured, commanded, decision.events, msr)

    def step(self, command=None, request: Request = Request.NONE, timeout: float | None = None) -> CycleRecord | None:
        """Answer the next measurement with ``command (7,)`` [rad] (None: mirror) and a handshake request.

        Low level and unchecked (no safety layer): for tests and custom loops.
        """
        cmd = None if command is None else np.asarray(command, dtype=float)
        if cmd is not None and cmd.shape != (N_JOINTS,):
            raise InvalidInputError(f"command must have shape ({N_JOINTS},), got {cmd.shape}")
        return self.exchange(lambda msr, gap, t: Decision(cmd, Request(request)),
                             self.config.peer_timeout_s if timeout is None else timeout)

    def _mirror(self, msr, gap: int, t: float) -> Decision:
        return Decision(None, request_for(self.config.handshake, False, int(msr["intf"]["state"])))

    def connect(self, timeout: float | None = None) -> CycleRecord:
        """Wait for a measurement (``connect_timeout_s`` by default) and answer it (mirroring, asking for MON)."""
        rec = self.exchange(self._mirror, self.config.connect_timeout_s if timeout is None else timeout)
        if rec is None:
            raise FriTimeoutError(f"no FRI measurement on {self.address[0]}:{self.address[1]} within "
                                  f"{self.config.connect_timeout_s if timeout is None else timeout} s; is the KRC's "
                                  "friOpen running and sending to this host and port?")
        return rec

    def idle(self, duration_s: float | None = None, cycles: int | None = None) -> int:
        """Keep answering (mirroring, asking for MON) for ``duration_s`` [s] or ``cycles`` answers;
        returns the number answered (stops early when the KRC falls silent for ``peer_timeout_s``)."""
        if duration_s is None and cycles is None:
            raise InvalidInputError("idle needs duration_s or cycles")
        end = math.inf if duration_s is None else time.perf_counter() + duration_s
        n = 0
        while time.perf_counter() < end and (cycles is None or n < cycles):
            rec = self.exchange(self._mirror, min(self.config.peer_timeout_s, max(end - time.perf_counter(), 1e-4)))
            if rec is None:
                if duration_s is None:
                    break
                continue
            n += 1
        return n

    # ------------------------------------------------------------------ streaming
    def iter_stream(self, positions, *, safety: SafetyLayer | bool = True) -> StreamRun:
        """A stream of ``positions (N, 7)`` [rad], one sample per KRC cycle: iterate it for the
        :class:`CycleRecord` of each answered measurement; ``.result`` once exhausted.

        ``safety``: True builds a :class:`~hil.safety.SafetyLayer` from the robot's limits (times
        ``safety_scale``) at the KRC's cycle; a SafetyLayer is used as given (reset at the switch);
        False streams unchecked (only to rehearse the KRC's own checks).
        """
        return StreamRun(self, positions, safety)

    def stream(self, positions, *, safety: SafetyLayer | bool = True,
               on_cycle: Callable[[CycleRecord], None] | None = None) -> StreamResult:
        """Run :meth:`iter_stream` to its end, calling ``on_cycle(record)`` after each answer."""
        run = self.iter_stream(positions, safety=safety)
        for rec in run:
            if on_cycle is not None:
                on_cycle(rec)
        return run.result


class StreamRun:
    """One stream (see :meth:`FriRemote.iter_stream`): an iterator of CycleRecords, then ``result``."""

    def __init__(self, remote: FriRemote, positions, safety: SafetyLayer | bool) -> None:
        q = np.array(positions, dtype=float)
        if q.ndim != 2 or q.shape[1] != N_JOINTS or len(q) == 0:
            raise InvalidInputError(f"positions must have shape (N, {N_JOINTS}) [rad], got {q.shape}")
        if not np.isfinite(q).all():
            raise InvalidInputError("positions contain NaN or inf")
        self.remote = remote
        self.positions = q
        self._start: np.ndarray | None = None  # the KRC's setpoint at the switch: the shifted plan's first sample
        self._safety_arg = safety
        self.safety: SafetyLayer | None = safety if isinstance(safety, SafetyLayer) else None
        self.phase = Phase.IDLE
        self.result: StreamResult | None = None
        self.plan_offset = np.zeros(N_JOINTS)
        self._status: StreamStatus | None = None
        self._reason = ""
        self._t0 = 0.0
        self._settle_left = 0
        self._deadline = math.inf
        self._last_miss: int | None = None
        self._missed_run = 0  # the KRC's consecutive missed answers (from gaps and its miss counter)
        self._n_events = 0
        self._plan_index = -1

    def __iter__(self) -> Iterator[CycleRecord]:
        remote = self.remote
        cfg = remote.config
        remote.open()
        first_row = len(remote._log)
        remote.active = self
        try:
            rec = remote.exchange(remote._mirror, cfg.connect_timeout_s)
            if rec is None:
                self._finish(StreamStatus.PEER_TIMEOUT, f"no FRI measurement within {cfg.connect_timeout_s} s")
            else:
                yield rec
                self._prepare(rec)
            while self._status is None:
                timeout = cfg.peer_timeout_s if self.phase is not Phase.STARTING else min(cfg.start_timeout_s, 1.0)
                rec = remote.exchange(self._policy, timeout)
                if rec is None:
                    if self.phase is Phase.STARTING and time.perf_counter() < self._deadline:
                        continue
                    self._silent(timeout)
                    break
                yield rec
        finally:
            remote.active = None
            if self._status is None:
                self._status, self._reason = StreamStatus.PEER_TIMEOUT, "stream abandoned by the caller"
            events = list(self.safety.events) if self.safety is not None else []
            remote.events.extend(events[self._n_events:])
            self._n_events = len(events)
            self.result = StreamResult(self._status, self._reason, remote.records(first_row), events,
                                       self.plan_offset.copy(), remote.cycle_s or math.nan, len(self.positions))
            level = logging.INFO if self._status is StreamStatus.COMPLETED else logging.WARNING
            log.log(level, "FRI stream %s: %s", self._status.value, self._reason)

    @property
    def plan(self) -> np.ndarray:
        """The positions (N, 7) [rad] as streamed: shifted onto the KRC's setpoint at the switch (built on demand;
        the loop shifts one sample per cycle, so the switch's cycle copies nothing)."""
        if self._start is None:
            return self.positions
        shifted = self.positions + self.plan_offset
        shifted[0] = self._start
        return shifted

    def _finish(self, status: StreamStatus, reason: str) -> None:
        if self._status is None:
            self._status, self._reason = status, reason
            self.phase = Phase.DONE

    def _silent(self, timeout: float) -> None:
        t = self.remote._krc_cycles * (self.remote.cycle_s or 0.0)
        if self.safety is not None and self.phase not in (Phase.IDLE, Phase.STARTING, Phase.DONE):
            self.safety.trip(EventKind.PEER_TIMEOUT, t, f"KRC silent for {timeout} s")
        self._finish(StreamStatus.PEER_TIMEOUT, f"KRC silent for {timeout} s in phase {self.phase.name}")

    def _prepare(self, rec: CycleRecord) -> None:
        """After the first measurement: check the plan's start, build the safety layer, ask for CMD."""
        cfg = self.remote.config
        if rec.error:
            self._finish(StreamStatus.INTERPOLATION_ERROR if rec.error & RobotError.INTERPOLATION
                         else StreamStatus.START_REFUSED,
                         f"the KRC reports error {RobotError(rec.error)!r}; acknowledge it on the KRC first")
            return
        offset = rec.setpoint - self.positions[0]
        worst = int(np.argmax(np.abs(offset)))
        if abs(offset[worst]) > cfg.plan_start_tolerance_rad:
            self._finish(StreamStatus.START_REFUSED, "plan does not start at the setpoint")
            raise InvalidInputError(f"the plan starts {offset[worst]:+.6f} rad from the KRC's setpoint at joint "
                                    f"A{worst + 1} (tolerance {cfg.plan_start_tolerance_rad} rad); plan from the "
                                    f"measured setpoint ({np.round(rec.setpoint, 6).tolist()})")
        if self._safety_arg is True:
            limits = SafetyLimits.from_model(self.remote.model, self.remote.cycle_s, scale=cfg.safety_scale)
            self.safety = SafetyLayer(limits, cfg.watchdog)
        elif self._safety_arg is False:
            log.warning("FRI stream without the safety layer: commands go to the KRC unchecked")
        self.phase = Phase.STARTING
        self._deadline = time.perf_counter() + cfg.start_timeout_s

    def _policy(self, msr, gap: int, t: float) -> Decision:
        cfg = self.remote.config
        hs = cfg.handshake
        state = int(msr["intf"]["state"])
        robot = msr["robot"]
        error, warning = int(robot["error"]), int(robot["warning"])
        miss = int(msr["intf"]["stat"]["missCounter"])
        krc_missed = 0 if self._last_miss is None else (miss - self._last_miss) % (1 << 32)
        self._last_miss = miss
        if self.phase is Phase.STARTING:
            if state == FriState.CMD:
                self._switched(msr, t)
            else:
                if error:
                    self._finish(StreamStatus.INTERPOLATION_ERROR if error & RobotError.INTERPOLATION
                                 else StreamStatus.START_REFUSED, f"KRC error {RobotError(error)!r} at the switch")
                elif time.perf_counter() > self._deadline:
                    self._finish(StreamStatus.START_REFUSED,
                                 f"the KRC stayed in {FriState(state).name} for {cfg.start_timeout_s} s (quality "
                                 f"{FriQuality(int(msr['intf']['quality'])).name}, warning {RobotWarning(warning)!r})")
                return Decision(None, request_for(hs, self._status is None, state), self.phase)
        if self.phase is Phase.DONE:
            return Decision(None, request_for(hs, False, state), self.phase)
        if state != FriState.CMD:
            held = self.safety is not None and self.safety.holding
            if warning & RobotWarning.QUALITY_DROP and not error:
                self._finish(StreamStatus.KRC_LEFT_CMD,
                             f"the KRC left command mode at plan sample {self._plan_index}: quality "
                             f"{FriQuality(int(msr['intf']['quality'])).name} (warning {RobotWarning(warning)!r})")
            elif self.phase is Phase.STOPPING:
                status = StreamStatus.SAFETY_HOLD if held else StreamStatus.COMPLETED
                reason = self._hold_reason() if held else f"{len(self.positions)} samples streamed, back in MON"
                self._finish(status, reason)
            elif error:
                self._finish(StreamStatus.INTERPOLATION_ERROR,
                             f"KRC error {RobotError(error)!r} at plan sample {self._plan_index}")
            else:
                self._finish(StreamStatus.KRC_LEFT_CMD,
                             f"the KRC left command mode at plan sample {self._plan_index} (quality "
                             f"{FriQuality(int(msr['intf']['quality'])).name}, warning {RobotWarning(warning)!r})")
            return Decision(None, request_for(hs, False, state), Phase.DONE, self._plan_index, held,
                            self._new_events())
        # in CMD: the KRC's trailing run of missed answers (packets we never saw are missed; the answer to
        # the last one we saw may or may not have arrived: the miss counter tells)
        self._missed_run = self._missed_run + gap + 1 if krc_missed > gap else gap
        i = int(round((t - self._t0) / self.remote.cycle_s))
        last = len(self.positions) - 1
        self._plan_index = k = min(i, last)
        target = self.positions[k] + self.plan_offset if k else self._start
        if self.safety is not None:
            self.safety.exchange(t, missed=max(gap, krc_missed))
            if self._missed_run >= HISTORY_RESET_CYCLES and not self.safety.stopped:
                # the KRC has held its setpoint this long: the arm is at rest there, so is our hold
                self.safety.hold_at(setpoint(msr), t - self.remote.cycle_s,
                                    f"the KRC missed {self._missed_run} answers in a row and held: holding there")
            command = self.safety.filter(target, t)
            holding = self.safety.holding
        else:
            command, holding = target, False
        if holding and self.phase in (Phase.STREAMING, Phase.SETTLING):
            self.phase = Phase.HOLDING
        elif self.phase is Phase.STREAMING and i >= last:
            self.phase = Phase.SETTLING
        elif self.phase is Phase.SETTLING:
            self._settle_left -= 1
            if self._settle_left <= 0:
                self._stop_phase()
        if self.phase is Phase.HOLDING and self.safety.stopped:
            self._stop_phase()
        if self.phase is Phase.STOPPING and time.perf_counter() > self._deadline:
            self._finish(StreamStatus.STOP_TIMEOUT, f"holding, but the KRC stayed in CMD for {cfg.stop_timeout_s} s "
                                                    "after the stop request (answers keep mirroring: call idle())")
        want = self.phase in (Phase.STREAMING, Phase.SETTLING, Phase.HOLDING)
        return Decision(command, request_for(hs, want, state), self.phase, self._plan_index, holding,
                        self._new_events())

    def _switched(self, msr, t: float) -> None:
        """First measurement in CMD: shift the plan onto the setpoint, reset the safety layer there."""
        sp = setpoint(msr)
        # The plan moves onto the setpoint sample by sample in the loop: shifting the whole of it here (60 s at
        # 1 ms: 3.4 MB) took 2 ms of this one cycle and cost the KRC an answer at the switch.
        self.plan_offset = sp - self.positions[0]
        self._start = sp
        self._t0 = t
        if self.safety is not None:
            self.safety.reset(sp, t - self.remote.cycle_s)
        self._settle_left = max(1, round(self.remote.config.settle_s / self.remote.cycle_s))
        self.phase = Phase.STREAMING
        log.info("FRI stream: in CMD at KRC time %.3f s, %d samples (%.3f s)", t, len(self.positions),
                 len(self.positions) * self.remote.cycle_s)

    def _stop_phase(self) -> None:
        self.phase = Phase.STOPPING
        self._deadline = time.perf_counter() + self.remote.config.stop_timeout_s

    def _hold_reason(self) -> str:
        evs = self.safety.events if self.safety is not None else []
        first = evs[0] if evs else None
        return f"safety hold ({first.kind.value}: {first.message})" if first else "safety hold"

    def _new_events(self) -> tuple[SafetyEvent, ...]:
        if self.safety is None:
            return ()
        evs = self.safety.events
        if len(evs) == self._n_events:
            return ()
        new = tuple(evs[self._n_events:])
        self.remote.events.extend(new)
        self._n_events = len(evs)
        return new

