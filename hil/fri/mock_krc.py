"""A mock KRC (the robot side of FRI): measurement packets at the cycle, quality rating, the MON/CMD state
machine with both KRL handshakes, the interpolation checks, joint limits, and a simulated arm.

::

    from hil.fri.mock_krc import KrcConfig, MockKrc

    with MockKrc(KrcConfig(remote=("127.0.0.1", port), cycle_s=0.002)) as krc:   # a thread
        ...                                        # run a remote against it
        krc.state, krc.quality, krc.error, krc.fault_reason, krc.position
        krc.records()                              # KRC-side per-cycle records (KRC_RECORD_DTYPE)
    MockKrc(config).run(duration_s=60)             # or in the foreground (the CLI's mock-lwr4)

**Cycle.** Every ``cycle_s`` (1 or 2 ms) the mock (1) takes the answer to its previous packet, if one
arrived within a cycle of it (an answer carries the packet's ``sendSeqCount`` in ``reflSeqCount``;
late, stale and duplicate answers are ignored), and rates the link (:mod:`hil.fri.quality`); (2) in
command mode applies the answer's ``jntPos`` after the checks below, or holds the setpoint when the
answer is missing; (3) runs the KRL program of the handshake (:mod:`hil.fri.handshake`); (4) steps the
arm (:class:`~hil.fri.plant.ServoPlant`: measured positions lag the setpoint) and (5) sends the next
measurement to ``remote``. Waiting for a deadline it sleeps until ``spin_s`` before it, then spins
(a plain sleep overshoots by about 0.1 ms), receiving answers all along. A cycle that starts more than
a cycle late (the machine stalled the mock) is counted in ``counts["overruns"]`` and the grid restarts
there (no burst of catch-up packets). ``realtime_priority`` runs the loop SCHED_FIFO where permitted.
In the same process as the remote, a spinning mock competes for the GIL: ``spin_s=0`` there.

**States.** friOpen at start: MON. friStart (from the KRL program) is refused below
``min_command_quality`` or with an error pending (warning ``START_REFUSED``); otherwise it checks
that the remote's current answer commands the setpoint (within :data:`SWITCH_TOLERANCE`): a mismatch
is the FRI interpolation error. In CMD the quality is re-rated every cycle: below
``min_command_quality`` (i.e. at UNACCEPTABLE by default) the KRC leaves CMD for MON, holding the
setpoint (warning ``QUALITY_DROP``). friStop returns to MON. Errors (``robot.error``, bits of
:class:`~hil.fri.packets.RobotError`): the interpolation error (mismatch at the switch; a received
command whose step from the previous received one implies a velocity or acceleration beyond the
robot's limits, see :data:`LIMIT_TOLERANCE`; the check follows the received commands across missed
cycles, and starts afresh from rest at the held setpoint after :data:`HISTORY_RESET_CYCLES` of them) and
a commanded position beyond a joint limit. Either
brakes the arm where it is (setpoint := measured position, drives off), returns to MON and blocks
friStart until :meth:`MockKrc.reset_error`, as an operator's acknowledgement would.

**Setpoint reporting.** ``cmdJntPos`` is the KRL program's position (where friStart happened),
``cmdJntPosFriOffset`` the FRI part of the setpoint; both stay after friStop, so a remote that mirrors
``cmdJntPos`` alone, without the offset, jumps at its next switch. ``msrCartPos`` and ``cmdCartPos``
are the flange frames by forward kinematics; torques, Jacobian, mass matrix and gravity are zeros.

**Faults.** ``faults_out`` applies to the measurements it sends, ``faults_in`` to the answers it
receives (before it looks at them), both through :class:`~hil.fri.faults.FaultInjector` with seeds
from ``seed``: the remote under test runs unchanged.
"""

from __future__ import annotations

import logging
import math
import select
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from electrograsp.errors import ConfigError, ElectrograspError

from ._rt import restore_scheduling, set_realtime
from .faults import FaultInjector, LinkFaults
from .handshake import STANFORD_INT_INDEX, Handshake, Request, read_request
from .packets import (
    MSR_PACKET_SIZE,
    N_JOINTS,
    POWER_ALL,
    SEQ_MODULUS,
    ControlMode,
    FriPacketError,
    FriQuality,
    FriState,
    RobotError,
    RobotWarning,
    decode_command,
    new_measurement,
)
from .plant import PlantConfig, ServoPlant
from .quality import QualityMonitor, QualityThresholds
from .records import KRC_RECORD_DTYPE, RecordLog

__all__ = [
    "DEFAULT_PORT",
    "FLOAT32_EPS",
    "HISTORY_RESET_CYCLES",
    "LIMIT_TOLERANCE",
    "SPIN_S",
    "SWITCH_TOLERANCE",
    "KrcConfig",
    "MockKrc",
]

log = logging.getLogger(__name__)

#: The remote's default UDP port.
DEFAULT_PORT = 49938
#: Largest difference [rad] between the remote's command and the setpoint at friStart.
SWITCH_TOLERANCE = 1e-4
#: Relative slack of the interpolation check above the robot's velocity and acceleration limits.
LIMIT_TOLERANCE = 0.05
#: float32 spacing at 1: the positions on the wire are float32, so the check allows the differences of
#: rounded positions (``2 eps max(|q|, 1) / h`` on a velocity, ``4 eps max(|q|, 1) / h^2`` on an acceleration).
FLOAT32_EPS = float(np.finfo(np.float32).eps)
#: Cycles without an answer in CMD after which the interpolation check forgets the command history: the
#: setpoint has been held that long, so the next command is checked against rest at the held setpoint.
HISTORY_RESET_CYCLES = 10
#: Default spin before each deadline [s] (see hil.md "Timing").
SPIN_S = 0.0002
#: Temperature reported for every drive [degC].
_TEMPERATURE_C = 30.0
_RECV_BYTES = 2048


@dataclass(frozen=True)
class KrcConfig:
    """The mock KRC's setup; the default is a 2 ms LWR4 sending to a remote on this machine."""

    remote: tuple[str, int] = ("127.0.0.1", DEFAULT_PORT)  # where the remote listens (host, UDP port)
    bind: tuple[str, int] = ("127.0.0.1", 0)  # our own socket (port 0: any free one)
    cycle_s: float = 0.002  # [s] friOpen cycle: 0.001 .. 0.1
    robot: str = "kuka_lwr4"  # electrograsp robot: limits from its robot.yaml / URDF
    initial: tuple[float, ...] | None = None  # [rad] start pose (7); None: the robot's home
    handshake: Handshake = Handshake.STANFORD  # KRL program's handshake
    krl_wait_quality: FriQuality | None = FriQuality.PERFECT  # the KRL program waits for this before friStart
    # (None: it calls friStart at once, and the KRC may refuse)
    min_command_quality: FriQuality = FriQuality.BAD  # friStart refused below; in CMD, below it: back to MON
    switch_tolerance_rad: float = SWITCH_TOLERANCE  # [rad] allowed setpoint mismatch at friStart
    limit_tolerance: float = LIMIT_TOLERANCE  # relative slack of the velocity / acceleration check
    plant: PlantConfig = field(default_factory=PlantConfig)  # simulated joint drives
    quality: QualityThresholds = field(default_factory=QualityThresholds)  # rating thresholds
    faults_out: LinkFaults = field(default_factory=LinkFaults)  # faults on the measurements we send
    faults_in: LinkFaults = field(default_factory=LinkFaults)  # faults on the answers we receive
    seed: int = 0  # of the fault injectors
    spin_s: float = SPIN_S  # [s] busy-wait before each deadline (0: sleep only)
    tcp_link: str | None = "lwr4_flange_link"  # link whose frame is msrCartPos (None: identity, no kinematics)
    record: bool = True  # keep per-cycle records (records())
    realtime_priority: int | None = None  # SCHED_FIFO priority of the loop's thread (1..99; None: normal)

    def __post_init__(self) -> None:
        if not (isinstance(self.cycle_s, int | float) and 0.001 - 1e-12 <= self.cycle_s <= 0.1):
            raise ConfigError(f"KrcConfig.cycle_s must be in [0.001, 0.1] s (friOpen), got {self.cycle_s!r}")
        for name in ("remote", "bind"):
            host, port = getattr(self, name)
            if not (isinstance(port, int) and 0 <= port < 65536):
                raise ConfigError(f"KrcConfig.{name} port must be in 0..65535, got {port!r}")
        if self.remote[1] == 0:
            raise ConfigError("KrcConfig.remote needs the remote's port, got 0")
        object.__setattr__(self, "handshake", Handshake(self.handshake))
        if self.krl_wait_quality is not None:
            object.__setattr__(self, "krl_wait_quality", FriQuality(self.krl_wait_quality))
        object.__setattr__(self, "min_command_quality", FriQuality(self.min_command_quality))
        for name in ("switch_tolerance_rad", "limit_tolerance", "spin_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"KrcConfig.{name} must be finite and >= 0, got {v!r}")
        if self.initial is not None:
            q = tuple(float(x) for x in self.initial)
            if len(q) != N_JOINTS or not all(math.isfinite(x) for x in q):
                raise ConfigError(f"KrcConfig.initial must be {N_JOINTS} finite joint positions [rad], got {q!r}")
            object.__setattr__(self, "initial", q)


class MockKrc:
    """The robot side of FRI (see the module docstring). A context manager running :meth:`run` in a thread."""

    def __init__(self, config: KrcConfig | None = None) -> None:
        from electrograsp import robots

        self.config = cfg = config or KrcConfig()
        self.model = model = robots.load(cfg.robot)
        if model.dof != N_JOINTS:
            raise ConfigError(f"FRI drives {N_JOINTS} joints; robot {cfg.robot!r} has {model.dof}")
        self.lower = np.asarray(model.lower, dtype=float)
        self.upper = np.asarray(model.upper, dtype=float)
        self.velocity_limit = np.asarray(model.velocity, dtype=float)
        self.acceleration_limit = np.asarray(model.acceleration, dtype=float)
        q0 = np.array(cfg.initial if cfg.initial is not None else model.home, dtype=float)
        if ((q0 < self.lower) | (q0 > self.upper)).any():
            raise ConfigError(f"initial pose {q0.tolist()} is outside the joint limits of {cfg.robot}")
        self.plant = ServoPlant(cfg.plant, q0, cfg.cycle_s)
        self._kin = None
        if cfg.tcp_link is not None:
            from electrograsp.kinematics import Kinematics

            self._kin = Kinematics(model)
            self._kin.link_pose(q0[None], cfg.tcp_link)  # compile or load the kernel before the loop
        self.quality_monitor = QualityMonitor(cfg.cycle_s, cfg.quality)
        seeds = np.random.SeedSequence(cfg.seed).spawn(2)
        self.link_out = FaultInjector(cfg.faults_out, seed=seeds[0], name="krc->remote")
        self.link_in = FaultInjector(cfg.faults_in, seed=seeds[1], name="remote->krc")
        self._log = RecordLog(KRC_RECORD_DTYPE) if cfg.record else None
        # robot state
        self.state = FriState.OFF
        self.quality = FriQuality.UNACCEPTABLE
        self.error = RobotError(0)
        self.warning = RobotWarning(0)
        self.power = POWER_ALL
        self.fault_reason = ""
        self.setpoint = q0.copy()  # [rad] total setpoint (float64)
        self._krl_pose = q0.copy()  # [rad] cmdJntPos: the KRL program's position
        self._ack = 0
        self.counts = {"sent": 0, "answers": 0, "stale_answers": 0, "late_answers": 0, "duplicate_answers": 0,
                       "malformed": 0, "overruns": 0, "starts": 0, "stops": 0, "refused_starts": 0,
                       "quality_drops": 0, "interpolation_errors": 0, "joint_limit_errors": 0}
        # link state
        self._missed_run = 0
        self._t_deadline = 0.0
        self._prev = None
        self._k = 0  # cycles since friOpen
        self._seq_sent: int | None = None
        self._t_sent = 0.0
        self._answer: tuple[np.ndarray, float] | None = None
        self._answered_seq: int | None = None
        self._last_cmd: np.ndarray | None = None  # the last valid command received (its KRL block)
        self._last_cmd_seq = 0
        # interpolation check history (received commands): position, velocity, time, time before
        self._c_q = q0.copy()
        self._c_v = np.zeros(N_JOINTS)
        self._c_t = (0.0, -cfg.cycle_s)
        self._reset_request = False
        self._msr = new_measurement()
        self._buf = bytearray(_RECV_BYTES)
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._thread_error: BaseException | None = None

    # ------------------------------------------------------------------ life cycle
    def open(self) -> tuple[str, int]:
        """Bind the socket (idempotent); returns our address."""
        if self._sock is None:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                sock.bind(self.config.bind)
                sock.setblocking(False)
            except BaseException:
                sock.close()
                raise
            self._sock = sock
        return self._sock.getsockname()

    @property
    def address(self) -> tuple[str, int]:
        return self.open()

    def close(self) -> None:
        """Stop the thread (if any) and close the socket. Idempotent."""
        self.stop()
        if self._sock is not None:
            sock, self._sock = self._sock, None
            sock.close()

    def start(self) -> MockKrc:
        """Run :meth:`run` in a daemon thread until :meth:`stop`."""
        if self._thread is not None and self._thread.is_alive():
            return self
        self.open()
        self._stop.clear()
        self._thread = threading.Thread(target=self._thread_main, name="mock-krc", daemon=True)
        self._thread.start()
        return self

    def _thread_main(self) -> None:
        try:
            self.run()
        except BaseException as exc:  # noqa: BLE001 - reported by stop()
            log.exception("mock KRC thread failed")
            self._thread_error = exc

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the loop and join the thread; re-raises an exception the thread died of."""
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout)
            if thread.is_alive():  # pragma: no cover - the loop checks the event every cycle
                log.error("mock KRC thread did not stop within %.1f s", timeout)
        if self._thread_error is not None:
            exc, self._thread_error = self._thread_error, None
            raise ElectrograspError(f"mock KRC thread failed: {exc!r}") from exc

    def __enter__(self) -> MockKrc:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def reset_error(self) -> None:
        """Acknowledge an error (the operator's key): next cycle the drives power up at the braked pose."""
        self._reset_request = True

    @property
    def position(self) -> np.ndarray:
        """Measured joint positions (7,) [rad] of the simulated arm."""
        return self.plant.position.copy()

    def records(self) -> np.ndarray:
        """KRC-side per-cycle records so far (:data:`~hil.fri.records.KRC_RECORD_DTYPE`)."""
        if self._log is None:
            raise ConfigError("records were not kept: KrcConfig(record=True)")
        return self._log.array()

    # ------------------------------------------------------------------ the loop
    def run(self, duration_s: float | None = None, stop: threading.Event | None = None) -> None:
        """The KRC loop in the calling thread: friOpen, cycles until ``duration_s``, :meth:`stop` or
        ``stop`` is set, friClose."""
        self.open()
        cfg = self.config
        cycle = cfg.cycle_s
        self.state = FriState.MON
        self.quality_monitor.reset()
        log.info("mock KRC: friOpen(%g ms) -> MON, sending to %s:%d, handshake %s", cycle * 1e3, *cfg.remote,
                 cfg.handshake.value)
        t0 = time.perf_counter()
        end = math.inf if duration_s is None else t0 + duration_s
        flag = stop or self._stop
        previous = set_realtime(cfg.realtime_priority, "mock KRC")
        try:
            self._loop(t0, end, flag)
        finally:
            restore_scheduling(previous)
            self.state = FriState.OFF
        log.info("mock KRC: friClose after %d cycles (%s)", self._k, self.counts)

    def _loop(self, t0: float, end: float, flag: threading.Event) -> None:
        cycle = self.config.cycle_s
        deadline = t0
        while not (flag.is_set() or self._stop.is_set()) and deadline < end:
            self._wait_until(deadline)
            now = time.perf_counter()
            if now - deadline > cycle:
                self.counts["overruns"] += 1
                log.debug("mock KRC: cycle %d late by %.3f ms", self._k, (now - deadline) * 1e3)
                deadline = now
            self._cycle(deadline)
            deadline += cycle

    def _wait_until(self, deadline: float) -> None:
        """Receive answers and release delayed datagrams until ``deadline``: sleep, then spin."""
        sock = self._sock
        spin = self.config.spin_s
        link_out, link_in = self.link_out, self.link_in
        remote = self.config.remote
        while True:
            now = time.perf_counter()
            if link_out.pending():
                for d in link_out.due(now):
                    self._send(d, remote)
            if link_in.pending():
                for d in link_in.due(now):
                    self._on_answer(d, now)
            if now >= deadline:
                return
            wake = deadline
            for due in (link_out.next_due(), link_in.next_due()):
                if due is not None and due < wake:
                    wake = due
            remaining = wake - now
            timeout = remaining - spin if remaining > spin else 0.0
            readable, _, _ = select.select([sock], [], [], timeout)
            if readable:
                self._drain(sock)

    def _drain(self, sock: socket.socket) -> None:
        while True:
            try:
                n, addr = sock.recvfrom_into(self._buf)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:  # ICMP port unreachable from an earlier send: no remote yet
                continue
            t = time.perf_counter()
            self.link_in.process(bytes(self._buf[:n]), t)
            for d in self.link_in.due(t):
                self._on_answer(d, t)

    def _send(self, data: bytes, addr) -> None:
        try:
            self._sock.sendto(data, addr)
        except OSError as exc:  # a remote that is not there yet: the packet is lost, as on a real network
            log.debug("mock KRC: send failed: %s", exc)

    def _on_answer(self, data: bytes, t: float) -> None:
        try:
            rec = decode_command(data)
        except FriPacketError as exc:
            self.counts["malformed"] += 1
            log.debug("mock KRC: malformed answer ignored: %s", exc)
            return
        refl = int(rec["head"]["reflSeqCount"])
        if self._seq_sent is None or refl != self._seq_sent:
            self.counts["stale_answers"] += 1
            return
        if self._answered_seq == refl:
            self.counts["duplicate_answers"] += 1
            return
        self._answered_seq = refl
        self._answer = (rec, t)
        self._last_cmd = rec
        self.counts["answers"] += 1

    # ------------------------------------------------------------------ one cycle
    def _cycle(self, now: float) -> None:
        cfg = self.config
        qm = self.quality_monitor
        answer = None
        if self._seq_sent is not None:
            latency = None if self._answer is None else self._answer[1] - self._t_sent
            if latency is not None and latency <= cfg.cycle_s:
                answer = self._answer[0]
                qm.record(latency)
            else:  # no answer, or one that came later than a cycle (we were late ourselves to see it)
                if latency is not None:
                    self.counts["late_answers"] += 1
                qm.record(None)
            if self._log is not None:
                self._log_previous(answer is not None, latency)
        self._answer = None
        stats = qm.stats()
        self.quality = qm.quality(stats)
        if self._reset_request:
            self._reset_request = False
            self.error = RobotError(0)
            self.fault_reason = ""
            self.power = POWER_ALL
            self.setpoint = self.plant.position.copy()
            log.info("mock KRC: error acknowledged, drives on at %s", np.round(self.setpoint, 4).tolist())
        t_k = self._k * cfg.cycle_s
        if self.state is FriState.CMD:
            if self.quality < cfg.min_command_quality:
                self.state = FriState.MON
                self.warning |= RobotWarning.QUALITY_DROP
                self.counts["quality_drops"] += 1
                log.warning("mock KRC: quality %s below %s: leaving command mode", self.quality.name,
                            cfg.min_command_quality.name)
            elif answer is not None:
                self._missed_run = 0
                self._apply(answer, t_k)
            else:  # hold the setpoint; after a long hold the check starts afresh from rest there
                self._missed_run += 1
                if self._missed_run >= HISTORY_RESET_CYCLES:
                    self._c_q, self._c_v, self._c_t = self.setpoint.copy(), np.zeros(N_JOINTS), (t_k, t_k - cfg.cycle_s)
        self._krl_program(answer, t_k)
        if self.power:
            self.plant.step(self.setpoint)
        self._send_measurement(now, stats)
        self._k += 1

    def _apply(self, answer: np.ndarray, t: float) -> None:
        """Check and apply a command in CMD (the interpolation check against the previous received command)."""
        q = answer["cmd"]["jntPos"].astype(np.float64)
        bad = np.flatnonzero((q < self.lower) | (q > self.upper))
        if bad.size:
            j = int(bad[0])
            self._fault(RobotError.JOINT_LIMIT, f"joint A{j + 1} commanded to {q[j]:.6f} rad, outside "
                                                f"[{self.lower[j]:.6f}, {self.upper[j]:.6f}] rad")
            return
        tol = 1.0 + self.config.limit_tolerance
        t1, t2 = self._c_t
        h1, h2 = t - t1, (t - t2) / 2
        mag = np.maximum(np.abs(q), 1.0)
        v = (q - self._c_q) / h1
        a = (v - self._c_v) / h2
        v_lim = self.velocity_limit * tol + 2 * FLOAT32_EPS * mag / h1
        a_lim = self.acceleration_limit * tol + 4 * FLOAT32_EPS * mag / (h1 * h2)
        over_v = np.flatnonzero(np.abs(v) > v_lim)
        if over_v.size:
            j = int(over_v[0])
            self._fault(RobotError.INTERPOLATION, f"joint A{j + 1}: step {q[j] - self._c_q[j]:+.6f} rad in "
                                                  f"{h1 * 1e3:.1f} ms implies velocity {v[j]:.4f} rad/s beyond "
                                                  f"{self.velocity_limit[j]:.4f} rad/s")
            return
        over_a = np.flatnonzero(np.abs(a) > a_lim)
        if over_a.size:
            j = int(over_a[0])
            self._fault(RobotError.INTERPOLATION, f"joint A{j + 1}: step implies acceleration {a[j]:.3f} rad/s^2 "
                                                  f"beyond {self.acceleration_limit[j]:.3f} rad/s^2")
            return
        self._c_q, self._c_v, self._c_t = q, v, (t, t1)
        self.setpoint = q

    def _fault(self, error: RobotError, reason: str) -> None:
        """Brake where the arm is, back to MON, latch the error."""
        self.error |= error
        self.fault_reason = reason
        self.counts["interpolation_errors" if error is RobotError.INTERPOLATION else "joint_limit_errors"] += 1
        log.error("mock KRC: %s: %s; brakes on, back to MON", error.name, reason)
        self.plant.brake()
        self.setpoint = self.plant.position.copy()
        self.power = 0
        self.state = FriState.MON

    def _krl_program(self, answer: np.ndarray | None, t: float) -> None:
        """The KRL program's loop body for the configured handshake (see hil.fri.handshake)."""
        cfg = self.config
        if self._last_cmd is None:
            return
        request = read_request(self._last_cmd["krl"], cfg.handshake)
        if request is Request.START and self.state is FriState.MON:
            if cfg.krl_wait_quality is not None and self.quality < cfg.krl_wait_quality:
                return  # WAIT FOR $FRIQUALITY >= ...
            self._fri_start(answer, t)
        elif request is Request.STOP and self.state is FriState.CMD:
            self.state = FriState.MON
            self._ack = int(Request.STOP)
            self.counts["stops"] += 1
            log.info("mock KRC: friStop -> MON")

    def _fri_start(self, answer: np.ndarray | None, t: float) -> None:
        cfg = self.config
        if self.error or not self.power:
            if not self.warning & RobotWarning.START_REFUSED:
                log.warning("mock KRC: friStart refused: error %s pending (%s)", self.error.name, self.fault_reason)
            self.warning |= RobotWarning.START_REFUSED
            self.counts["refused_starts"] += 1
            return
        if self.quality < cfg.min_command_quality:
            if not self.warning & RobotWarning.START_REFUSED:
                log.warning("mock KRC: friStart refused: quality %s below %s", self.quality.name,
                            cfg.min_command_quality.name)
            self.warning |= RobotWarning.START_REFUSED
            self.counts["refused_starts"] += 1
            return
        if answer is None:
            return  # the switch needs this cycle's command to compare; try again next cycle
        q = answer["cmd"]["jntPos"].astype(np.float64)
        mismatch = np.abs(q - self.setpoint)
        if (mismatch > cfg.switch_tolerance_rad).any():
            j = int(np.argmax(mismatch))
            self._fault(RobotError.INTERPOLATION, f"setpoint mismatch at friStart: joint A{j + 1} commanded "
                                                  f"{q[j]:.6f} rad, setpoint {self.setpoint[j]:.6f} rad "
                                                  f"(tolerance {cfg.switch_tolerance_rad:g} rad)")
            return
        self.state = FriState.CMD
        self.warning &= ~(RobotWarning.START_REFUSED | RobotWarning.QUALITY_DROP)
        self._krl_pose = self.setpoint.copy()
        self._c_q, self._c_v, self._c_t = self.setpoint.copy(), np.zeros(N_JOINTS), (t, t - cfg.cycle_s)
        self._ack = int(Request.START)
        self.counts["starts"] += 1
        log.info("mock KRC: friStart -> CMD (quality %s)", self.quality.name)

    def _send_measurement(self, now: float, stats) -> None:
        cfg = self.config
        msr = self._msr
        seq = self._k % SEQ_MODULUS
        head = msr["head"]
        head["sendSeqCount"] = seq
        if self._last_cmd is not None:
            head["reflSeqCount"] = self._last_cmd["head"]["sendSeqCount"]
        msr["krl"]["intData"][STANFORD_INT_INDEX] = self._ack
        intf = msr["intf"]
        intf["timestamp"] = self._k * cfg.cycle_s
        intf["state"] = int(self.state)
        intf["quality"] = int(self.quality)
        intf["desiredMsrSampleTime"] = cfg.cycle_s
        intf["desiredCmdSampleTime"] = cfg.cycle_s
        st = intf["stat"]
        st["answerRate"] = stats.answer_rate
        st["latency"] = stats.latency_s
        st["jitter"] = stats.jitter_s
        st["missRate"] = stats.miss_rate
        st["missCounter"] = stats.miss_counter
        robot = msr["robot"]
        robot["power"] = self.power
        robot["control"] = int(ControlMode.POSITION)
        robot["error"] = int(self.error)
        robot["warning"] = int(self.warning)
        robot["temperature"] = _TEMPERATURE_C
        data = msr["data"]
        measured = self.plant.position
        data["msrJntPos"] = measured
        data["cmdJntPos"] = self._krl_pose
        data["cmdJntPosFriOffset"] = self.setpoint - self._krl_pose
        if self._kin is not None:
            poses = self._kin.link_pose(np.stack([measured, self.setpoint]), cfg.tcp_link)
            data["msrCartPos"] = poses[0, :3, :].ravel()
            data["cmdCartPos"] = poses[1, :3, :].ravel()
        else:
            data["msrCartPos"] = data["cmdCartPos"] = np.eye(3, 4).ravel()
        payload = msr.tobytes()
        assert len(payload) == MSR_PACKET_SIZE
        t_send = time.perf_counter()
        self.link_out.process(payload, t_send)
        for d in self.link_out.due(t_send):
            self._send(d, cfg.remote)
        self.counts["sent"] += 1
        self._seq_sent = seq
        self._t_sent = t_send
        self._t_deadline = now
        if self._log is not None:
            self._prev = (int(self.state), int(self.quality), int(self.error), int(self.warning), self.setpoint.copy(),
                          measured.copy())

    def _log_previous(self, answered: bool, lat: float | None) -> None:
        """Record the previous packet's outcome (called once its answer window closed)."""
        state, quality, error, warning, setpoint, measured = self._prev
        self._log.append((self._t_deadline, self._t_sent, self._seq_sent, answered,
                          math.nan if lat is None else lat, state, quality, self.quality_monitor.miss_counter,
                          error, warning, setpoint, measured))
