"""Dry runs: stream a smoothed plan to the arm over FRI and to the hand over CAN, synchronised, recorded.

``dry_run(plan, config)``:

1. The plan (``electrograsp transfer``'s ``plan.npz``: the ruckig trajectory sampled every 1 ms) splits into
   the arm's seven LWR4 joints, resampled at the FRI cycle, and the hand's joints, sampled at the hand's
   rate. With ``mock`` (the default) a mock KRC (:class:`hil.fri.MockKrc`) starts at the plan's first arm
   pose and a mock hand answers on the CAN bus (:class:`hil.can.sdh.MockSdh` for the SDH, CiA 402 drives
   (:class:`hil.can.canopen_drives.MockDrives`) for the Shadow and Metamorphic hands, a stand-in for the
   Shadow hand's EtherCAT link); without it, our remote waits for a real KRC and the hand bus is the one
   the config names (``interface: socketcan``, ``pcan``, ...).
2. The arm streams on the calling thread (:meth:`hil.fri.FriRemote.stream`, through its safety layer);
   the hand streams on a second thread from the moment the arm starts commanding, on the same clock.
   A failure on either side latches the other's safe hold (the FRI remote's e-stop; the hand's stop).
3. Everything is recorded in ``out``: ``fri_records.npz`` (per-cycle send/receive times, sequence numbers,
   state, quality, safety events), ``fri.pcap`` (the packets), ``hand.blf`` (CAN traffic), ``hand.npz``
   (hand targets and measured positions), ``report.json`` (latency and jitter statistics, tracking errors,
   every safety event, the resolved config) and ``report.png`` (latency histogram, tracking errors).
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from electrograsp._cache import atomic_write_bytes
from electrograsp.errors import ConfigError, InvalidInputError

__all__ = ["DryRunConfig", "DryRunReport", "dry_run", "replay"]

log = logging.getLogger(__name__)

#: Joints of the arm in a composed robot (the LWR4's).
ARM_PREFIX = "lwr4_"
#: The KRC counts as silent after this many cycles without a measurement (at least PEER_TIMEOUT_MIN_S [s]).
PEER_TIMEOUT_CYCLES = 10
PEER_TIMEOUT_MIN_S = 0.1
#: Hand streaming rates [Hz]: the SDH's ASCII protocol, and the CiA 402 drives' SYNC.
SDH_RATE_HZ = 50.0
CANOPEN_RATE_HZ = 100.0


@dataclass(frozen=True)
class DryRunConfig:
    """How and where a plan is rehearsed (logged with every run)."""

    robot: str = "lwr4_sdh"  # the composed robot of the plan (its arm must be the LWR4)
    mock: bool = True  # run the mock KRC and mock hand alongside (False: a real KRC and hand bus)
    fri_host: str = "127.0.0.1"  # address our remote binds ("0.0.0.0" on the robot's network)
    fri_port: int = 0  # UDP port of our remote (0: a free one with the mock; 49938 for a real KRC)
    cycle_s: float = 0.001  # FRI cycle [s] (the KRL friOpen argument); the mock KRC sends at it
    handshake: str = "stanford"  # KRL handshake of the KRC program: "stanford" or "bool_flag"
    can_interface: str = "virtual"  # python-can interface of the hand bus (socketcan, pcan, ...)
    can_channel: str = "electrograsp-hand"  # its channel
    can_bitrate: int = 1_000_000  # [bit/s]
    hand_rate_hz: float | None = None  # hand command rate [Hz] (None: 50 for the SDH, 100 for CANopen)
    speed_scale: float = 1.0  # the plan is played this much slower (< 1) ... faster is refused
    fri_faults: dict = field(default_factory=dict)  # hil.fri.LinkFaults fields for the mock's measurements
    mock_process: bool = True  # the mock KRC in its own process (as the real one is another machine)
    mock_wait_quality: str = "perfect"  # quality the mock's KRL program waits for before friStart (perfect, ok, bad)
    seed: int = 0  # of the fault injectors

    def __post_init__(self) -> None:
        if not 0.001 - 1e-12 <= self.cycle_s <= 0.1:
            raise ConfigError(f"DryRunConfig.cycle_s must be in [0.001, 0.1] s, got {self.cycle_s}")
        if not 0 < self.speed_scale <= 1:
            raise ConfigError(f"DryRunConfig.speed_scale must be in (0, 1], got {self.speed_scale}")
        if self.mock_wait_quality not in ("perfect", "ok", "bad"):
            raise ConfigError("DryRunConfig.mock_wait_quality must be perfect, ok or bad, got "
                              f"{self.mock_wait_quality!r}")
        if self.handshake not in ("stanford", "bool_flag"):
            raise ConfigError(f"DryRunConfig.handshake must be 'stanford' or 'bool_flag', got {self.handshake!r}")


@dataclass(frozen=True)
class DryRunReport:
    """What a dry run measured (``to_dict`` is what ``report.json`` holds)."""

    ok: bool
    arm_status: str
    arm_reason: str
    hand_ok: bool
    hand_reason: str
    stats: dict
    files: dict

    def to_dict(self) -> dict:
        return asdict(self)


def _split(model, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
    arm = [j for j, n in enumerate(model.actuated) if n.startswith(ARM_PREFIX)]
    hand = [j for j, n in enumerate(model.actuated) if not n.startswith(ARM_PREFIX)]
    if len(arm) != 7:
        raise InvalidInputError(f"{model.name}: a dry run streams an LWR4 arm (7 joints '{ARM_PREFIX}*'), found "
                                f"{len(arm)}")
    return q[:, arm], q[:, hand], [model.actuated[j] for j in hand]


def _resample(t: np.ndarray, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    ts = np.arange(0.0, t[-1] + 1e-12, dt)
    return ts, np.stack([np.interp(ts, t, q[:, j]) for j in range(q.shape[1])], axis=1)


def _stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return {"n": 0}
    return {"n": int(len(v)), "p50": float(np.percentile(v, 50)), "p99": float(np.percentile(v, 99)),
            "p999": float(np.percentile(v, 99.9)), "max": float(v.max()), "mean": float(v.mean())}


class _Hand:
    """The hand's streaming thread (SDH over its ASCII protocol, or CiA 402 drives over canopen)."""

    def __init__(self, kind: str, joints: list[str], t: np.ndarray, q: np.ndarray, rate: float) -> None:
        self.kind, self.joints, self.t, self.q, self.rate = kind, joints, t, q, rate
        self.start = threading.Event()
        self.stop = threading.Event()
        self.failed: str | None = None
        self.rows: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.t0 = 0.0

    def target(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t, self.q[:, j]) for j in range(self.q.shape[1])])

    def run(self, device, order: np.ndarray) -> None:
        """Stream until the plan ends or ``stop``; ``device`` has move_to/positions (SDH) or
        set_targets/cycle (CANopen)."""
        try:
            if not self.start.wait(timeout=30.0):
                self.failed = "the arm never started commanding"
                return
            period = 1.0 / self.rate
            k = 0
            while not self.stop.is_set():
                t = time.perf_counter() - self.t0
                target = self.target(min(t, self.t[-1]))
                goal = target[order]
                if self.kind == "sdh":
                    device.move_to(goal)
                    measured = np.asarray(device.positions())
                else:
                    device.set_targets(goal)
                    measured = np.asarray(device.cycle().positions)
                self.rows.append((t, goal, measured))
                if t > self.t[-1]:
                    break
                k += 1
                delay = self.t0 + k * period - time.perf_counter()
                if delay > 0:
                    self.stop.wait(delay)
        except Exception as exc:  # noqa: BLE001 - reported, and the arm is held by the caller
            self.failed = f"{type(exc).__name__}: {exc}"
            log.error("hand streaming failed: %s", self.failed)


def _process_failure(proc) -> str:
    """'' while ``proc`` runs or after it ended well; else its exit status and the last line it wrote to stderr."""
    if proc is None or proc.poll() in (None, 0):
        return ""
    lines = proc.stderr.read().decode(errors="replace").strip().splitlines() if proc.stderr else []
    return f"the mock KRC process exited with status {proc.returncode}" + (f": {lines[-1]}" if lines else "")


@contextlib.contextmanager
def _krc_process(address: tuple[str, int], config: DryRunConfig, initial: np.ndarray, duration_s: float):
    """``electrograsp hil mock-lwr4`` in a child process for the run's length; terminated on every path."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "hil.cli", "mock-lwr4", "--remote", f"{address[0]}:{address[1]}",
           "--cycle-ms", f"{1e3 * config.cycle_s:g}", "--handshake", config.handshake,
           "--duration", f"{duration_s:.1f}", "--wait-quality", config.mock_wait_quality,
           "--initial", *[repr(float(x)) for x in initial]]  # exact; the CLI reads "-1e-17"
    if config.fri_faults.get("loss"):
        cmd += ["--loss", str(config.fri_faults["loss"])]
    log.info("mock KRC process: %s", " ".join(cmd))
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        yield proc
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _hand_kind(model) -> str:
    return "sdh" if any(n.startswith("sdh_") for n in model.actuated) else "canopen"


@contextlib.contextmanager
def _hand_devices(cfg: DryRunConfig, model, kind: str, joints: list[str], q0: np.ndarray, out: Path):
    """(device, order): the host-side hand driver (recorded to hand.blf) and the permutation from the plan's
    hand joints to the driver's joint order; mocks alongside when ``cfg.mock``."""
    from hil.can.bus import BusConfig, open_bus
    from hil.can.log import record

    channel = cfg.can_channel if not cfg.mock else f"{cfg.can_channel}-{id(out):x}"
    bus_cfg = BusConfig(interface=cfg.can_interface, channel=channel, bitrate=cfg.can_bitrate)
    with contextlib.ExitStack() as stack:
        host = stack.enter_context(open_bus(bus_cfg))
        if cfg.mock:
            if cfg.can_interface != "virtual":
                raise ConfigError("the mock hand runs on the virtual CAN interface only")
            mock_bus = stack.enter_context(open_bus(bus_cfg))
        recorded = stack.enter_context(record(host, out / "hand.blf"))
        if kind == "sdh":
            from hil.can.sdh import MockSdh, SdhClient

            if cfg.mock:
                stack.enter_context(MockSdh(mock_bus))
            dev = stack.enter_context(SdhClient(recorded))
            names = list(dev.joint_names)
        else:
            from hil.can.canopen_drives import Cia402Master, DriveConfig, MasterConfig, MockDrives

            hand_robot = "shadow_hand" if any(n.startswith("rh_") for n in joints) else "kcl_metamorphic"
            if cfg.mock:
                stack.enter_context(MockDrives(mock_bus, config=DriveConfig(robot=hand_robot)))
            dev = stack.enter_context(Cia402Master(recorded, MasterConfig(robot=hand_robot)))
            dev.start()
            names = list(dev.joints.names)
        missing = [n for n in names if n not in joints]
        if missing:
            raise InvalidInputError(f"the hand driver's joints {missing} are not in the plan ({joints})")
        order = np.array([joints.index(n) for n in names], dtype=int)
        yield dev, order


def dry_run(plan_path: str | Path, out: str | Path, config: DryRunConfig = DryRunConfig()) -> DryRunReport:  # noqa: B008
    """Rehearse ``plan_path`` (a ``plan.npz``) as the module docstring says; recordings in ``out``."""
    from electrograsp import robots
    from electrograsp.transfer import load_plan
    from hil.fri import FriRemote, KrcConfig, LinkFaults, MockKrc, RemoteConfig
    from hil.fri._rt import responsive_interpreter
    from hil.fri.handshake import Handshake

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan = load_plan(plan_path)
    if plan.smooth_q is None:
        raise InvalidInputError(f"{plan_path} has no smoothed trajectory (write it with electrograsp transfer)")
    if plan.robot != config.robot:
        log.warning("plan is for %s, config says %s: using the plan's robot", plan.robot, config.robot)
    model = robots.load(plan.robot)
    t = np.asarray(plan.smooth_t) / config.speed_scale
    arm_q, hand_q, hand_joints = _split(model, np.asarray(plan.smooth_q))
    ta, arm = _resample(t, arm_q, config.cycle_s)
    kind = _hand_kind(model)
    rate = config.hand_rate_hz or (SDH_RATE_HZ if kind == "sdh" else CANOPEN_RATE_HZ)
    hand = _Hand(kind, hand_joints, t, hand_q, rate)
    log.info("dry run of %s: %s, %d arm samples at %.1f ms, hand %s at %.0f Hz, config %s", plan_path, plan.robot,
             len(arm), 1e3 * config.cycle_s, kind, rate, asdict(config))
    handshake = Handshake(config.handshake)
    rcfg = RemoteConfig(host=config.fri_host, port=config.fri_port if not config.mock else 0, handshake=handshake,
                        peer_timeout_s=max(PEER_TIMEOUT_MIN_S, PEER_TIMEOUT_CYCLES * config.cycle_s))
    started = [False]

    def on_cycle(rec) -> None:
        if not started[0] and rec.plan_index >= 0:
            started[0] = True
            hand.t0 = time.perf_counter() - rec.plan_index * config.cycle_s
            hand.start.set()
        if hand.failed and not getattr(on_cycle, "held", False):
            on_cycle.held = True
            remote.estop(f"hand: {hand.failed}")

    t_start = time.perf_counter()
    krc_proc = None
    with contextlib.ExitStack() as stack:
        stack.enter_context(responsive_interpreter())
        dev, order = stack.enter_context(_hand_devices(config, model, kind, hand_joints, hand_q[0], out))
        # The hand goes to the plan's first posture before the arm streams (and every code path of its
        # driver has run once, so nothing is loaded or compiled while the FRI loop is timed).
        if kind == "sdh":
            time.sleep(dev.move_to(hand_q[0][order]))
            dev.positions()
        else:
            for _ in range(3):
                dev.set_targets(hand_q[0][order])
                dev.cycle()
        # The arm side comes up once the hand is ready: nobody answers the KRC's measurements before the
        # stream starts, and a KRC rates that as lost packets (quality UNACCEPTABLE).
        remote = stack.enter_context(FriRemote(rcfg, capture=out / "fri.pcap"))
        if config.mock:
            if config.mock_process:
                # The robot is another machine: a process of its own keeps the two loops off one GIL.
                krc_proc = stack.enter_context(_krc_process(remote.address, config, arm[0],
                                                            len(arm) * config.cycle_s + 30.0))
            else:
                faults = LinkFaults(**config.fri_faults) if config.fri_faults else LinkFaults()
                stack.enter_context(MockKrc(KrcConfig(remote=remote.address, cycle_s=config.cycle_s,
                                                      initial=tuple(float(x) for x in arm[0]), handshake=handshake,
                                                      faults_out=faults, seed=config.seed)))
        worker = threading.Thread(target=hand.run, args=(dev, order), name="hand-stream", daemon=True)
        worker.start()
        try:
            result = remote.stream(arm, on_cycle=on_cycle)
            krc_failed = _process_failure(krc_proc)
        finally:
            hand.stop.set()
            hand.start.set()
            worker.join(timeout=5.0)
            with contextlib.suppress(Exception):
                if kind == "sdh":
                    dev.stop()
                else:
                    dev.quick_stop("dry run ended")
        remote.save(out / "fri_records.npz", plan=str(plan_path))
    recs = result.records
    latency = (recs["t_send"] - recs["t_recv"]) * 1e3
    # Cycle statistics from the handshake on (the first measurements arrive while the KRC starts up).
    live = recs[recs["phase"] >= 1] if "phase" in recs.dtype.names else recs
    period = np.diff(live["t_recv"]) * 1e3
    err = result.tracking_error()
    hand_rows = hand.rows
    if hand_rows:
        ht = np.array([r[0] for r in hand_rows])
        hg = np.array([r[1] for r in hand_rows])
        hm = np.array([r[2] for r in hand_rows])
        buf = io.BytesIO()
        np.savez_compressed(buf, t=ht, target=hg, measured=hm)
        atomic_write_bytes(out / "hand.npz", buf.getvalue())
        hand_err = np.abs(hm - hg)
    else:
        ht = hg = hm = np.zeros((0, 1))
        hand_err = np.zeros((0, 1))
    states = {str(s): int((recs["state"] == s).sum()) for s in np.unique(recs["state"])}
    quality = {str(q): int((recs["quality"] == q).sum()) for q in np.unique(recs["quality"])}
    stats = {"plan": str(plan_path), "robot": plan.robot, "seconds": time.perf_counter() - t_start,
             "fri": {"cycles": int(len(recs)), "cycles_in_cmd": result.cycles_in_cmd, "cycle_ms": 1e3 * config.cycle_s,
                     "answer_latency_ms": _stats(latency), "receive_period_ms": _stats(period),
                     "jitter_ms": _stats(np.abs(period - 1e3 * config.cycle_s)),
                     "missed_measurements": int(recs["gap"].sum()) if len(recs) else 0, "states": states,
                     "quality": quality},
             "arm_tracking_error_rad": {"max": float(np.abs(err).max()) if len(err) else None,
                                        "rms": float(np.sqrt((err**2).mean())) if len(err) else None},
             "hand": {"kind": kind, "rate_hz": rate, "cycles": len(hand_rows),
                      "tracking_error_rad": {"max": float(hand_err.max()) if hand_err.size else None,
                                             "final": float(hand_err[-1].max()) if hand_err.size else None}},
             "safety_events": [str(e) for e in result.events], "config": asdict(config)}
    files = {"fri_records": str(out / "fri_records.npz"), "fri_pcap": str(out / "fri.pcap"),
             "hand_blf": str(out / "hand.blf"), "hand": str(out / "hand.npz"), "plot": str(out / "report.png")}
    ok = result.ok and hand.failed is None
    reason = f"{result.reason}; {krc_failed}" if krc_failed else result.reason
    if krc_failed:
        log.error("dry run: %s", krc_failed)
    report = DryRunReport(ok, str(result.status), reason, hand.failed is None, hand.failed or "", stats, files)
    atomic_write_bytes(out / "report.json", json.dumps(report.to_dict(), indent=1, default=str).encode())
    _plot(out / "report.png", latency, recs, err, ht, hand_err, config.cycle_s)
    return report


def _plot(path: Path, latency, recs, err, ht, hand_err, cycle_s: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    if len(latency):
        ax[0].hist(latency, bins=60, log=True)
    ax[0].set_xlabel("FRI answer latency [ms]")
    ax[0].set_title("latency (receive to send)")
    if len(err):
        tc = recs["krc_time"][recs["state"] == 2] if "krc_time" in recs.dtype.names else np.arange(len(err)) * cycle_s
        ax[1].plot(tc[: len(err)], np.abs(err).max(axis=1) * 1e3)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("arm |measured - commanded| max [mrad]")
    if hand_err.size:
        ax[2].plot(ht, hand_err.max(axis=1) * 1e3)
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("hand |measured - target| max [mrad]")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def replay(folder: str | Path) -> dict[str, Any]:
    """Read a dry run's recordings back: the FRI records and the CAN log (with counts), and the report."""
    from hil.can.log import read_log
    from hil.fri import load_records

    folder = Path(folder)
    if not (folder / "report.json").exists():
        raise InvalidInputError(f"{folder} is not a dry-run recording (no report.json)")
    report = json.loads((folder / "report.json").read_text())
    loaded = load_records(folder / "fri_records.npz")
    records = loaded[0] if isinstance(loaded, tuple) else loaded
    frames = read_log(folder / "hand.blf") if (folder / "hand.blf").exists() else []
    ids: dict[str, int] = {}
    for m in frames:
        ids[hex(m.arbitration_id)] = ids.get(hex(m.arbitration_id), 0) + 1
    return {"report": report, "fri_cycles": int(len(records)), "can_frames": len(frames), "can_ids": ids}
