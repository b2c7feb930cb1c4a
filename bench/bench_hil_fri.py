"""FRI on loopback: our remote against the mock KRC at a 1 ms cycle: answer latency, misses, jitter, quality.

The mock KRC runs in its own process (as a real KRC is another machine), the remote in this one; both
sockets on 127.0.0.1. The remote streams a smoothed back-and-forth plan (joints A1 and A4, 5 degrees, half
the rated limits) through the safety layer, restarting (handshake again) whenever a stream ends early.
Both loops run SCHED_FIFO when the machine allows it (a real FRI remote runs at real-time priority; the
JSON records whether it did), and the remote freezes the garbage collector's heap before streaming.

Cases: ``nominal`` 60 s (quick: 5 s); ``nominal_normal_priority`` the same without real-time scheduling
(10 s, quick 3 s, for information); ``loss_5pct`` (5 % of the datagrams lost in each direction) and
``spikes_2ms`` (1 % of the datagrams in each direction start a 2 ms stall of the link), 20 s each (quick
5 s) after 3 s of clean link (so that the first stream is in CMD when they start). Reported per case:
the KRC's answer latency (measurement sent to answer received, what FRI's ``stat.latency`` measures)
p50 / p99 / p99.9 / max while a stream runs (the remote answers between streams too, but plans the next
one meanwhile), the remote's own processing time (receipt to send), missed answers (while streaming, and
over the whole span: the first plan is made before the first measurement, a later one between streams),
cycle jitter (send time minus the cycle grid, and the period), time in CMD, the quality histogram (per
cycle, as the KRC rated it), the KRC's drop-outs (left CMD for quality) and the stream outcomes.

Targets (issue): no missed answer at nominal load; answer latency p99 <= 0.5 ms (nominal case).
Other processes share the 2 cores: the numbers are as measured, noisy. ``machine_baseline`` measures the
floor: a bare 1 kHz sleep-and-spin loop at the same priority, how late the machine wakes it (on a
virtual machine the host's scheduling stalls every guest thread, whatever its priority).
"""

from __future__ import annotations

import gc
import importlib.util
import logging
import math
import multiprocessing as mp
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import REPO, Context, target

if importlib.util.find_spec("hil") is None:  # an editable install made before hil/ existed
    sys.path.insert(0, str(REPO))

NAME = "hil_fri"
log = logging.getLogger("bench.hil_fri")

CYCLE_S = 0.001
NOMINAL_S, NOMINAL_QUICK_S = 60.0, 5.0
NORMAL_PRIORITY_S, NORMAL_PRIORITY_QUICK_S = 10.0, 3.0
FAULT_S, FAULT_QUICK_S = 20.0, 5.0
RT_PRIORITY = 20  # SCHED_FIFO priority of both loops (1..99)
TARGET_LATENCY_MS = 0.5
PLAN_DEGREES = 5.0
PLAN_SCALE = 0.5  # of the rated velocity, acceleration and jerk
CHILD_START_TIMEOUT_S = 60.0  # the child imports numpy, numba kernels, the robot model
BASELINE_S, BASELINE_QUICK_S = 10.0, 2.0
FAULT_AFTER_S = 3.0  # [s] of clean link before the faults start (the first stream is in CMD by then)


def _krc_child(config, stop, out: str) -> None:
    """The mock KRC process: run until ``stop`` is set, then save its records and counts."""
    import json

    from hil.fri import MockKrc

    logging.basicConfig(level=logging.WARNING)
    krc = MockKrc(config)
    gc.collect()
    gc.freeze()  # as the remote does: collections then scan only what the loop allocates
    try:
        krc.run(stop=stop)
    finally:
        np.save(out + ".npy", krc.records())
        Path(out + ".json").write_text(json.dumps({"counts": krc.counts, "link_out": krc.link_out.counts,
                                                   "link_in": krc.link_in.counts}))
        krc.close()


def _plan(model, start: np.ndarray, seconds: float) -> np.ndarray:
    from electrograsp.planning.smooth import Limits, smooth

    d = np.zeros(7)
    d[[0, 3]] = np.radians(PLAN_DEGREES)
    knots = [start, start + d]
    lim = Limits.from_model(model, scale=PLAN_SCALE)
    one = smooth(np.array(knots), lim, cycle=CYCLE_S)
    legs = max(1, math.ceil(seconds / one.duration))  # at least ``seconds``: the case ends with its stream
    knots = [start + (k % 2) * d for k in range(legs + 1)]
    return smooth(np.array(knots), lim, cycle=CYCLE_S, knot_velocity="zero").q


def _pct(x: np.ndarray, scale: float = 1e3) -> dict[str, float | None]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"p50": None, "p99": None, "p99_9": None, "max": None, "n": 0}
    p = np.percentile(x, [50, 99, 99.9]) * scale
    return {"p50": float(p[0]), "p99": float(p[1]), "p99_9": float(p[2]), "max": float(x.max() * scale),
            "n": int(x.size)}


def _case(name: str, seconds: float, *, realtime: bool, faults: dict | None = None) -> dict[str, Any]:
    """Stream for ``seconds`` (after :data:`FAULT_AFTER_S` of clean link when ``faults`` are given)."""
    import json

    from electrograsp import robots
    from hil.fri import FriRemote, FriState, KrcConfig, LinkFaults, RemoteConfig, RobotWarning, StreamStatus

    model = robots.load("kuka_lwr4")
    prio = RT_PRIORITY if realtime else None
    rcfg = RemoteConfig(host="127.0.0.1", port=0, realtime_priority=prio, connect_timeout_s=CHILD_START_TIMEOUT_S)
    link = LinkFaults(**faults, after_s=FAULT_AFTER_S) if faults else LinkFaults()
    lead = FAULT_AFTER_S if faults else 0.0
    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory(prefix="bench_hil_fri_") as tmp, FriRemote(rcfg) as remote:
        out = os.path.join(tmp, "krc")
        kcfg = KrcConfig(remote=remote.address, cycle_s=CYCLE_S, realtime_priority=prio, faults_out=link,
                         faults_in=link, seed=7)
        stop = ctx.Event()
        child = ctx.Process(target=_krc_child, args=(kcfg, stop, out), name="mock-krc", daemon=True)
        child.start()
        windows: list[tuple[float, float]] = []
        statuses: list[str] = []
        try:
            # The first plan is made before the KRC's first measurement, from the pose it starts at: planning takes
            # ~0.2 s, and a remote planning between measurements answers none of them (as a dry run streams a
            # plan it loaded). Later streams start where an earlier one left the arm, and plan there.
            start = np.array(kcfg.initial if kcfg.initial is not None else model.home)
            plan = _plan(model, start, lead + seconds)
            gc.collect()  # a full collection takes ~0.1 s: before the KRC's first measurement, not after it
            gc.freeze()
            remote.connect()
            t_first = remote.records()["t_recv"][0]
            t_begin = t_first + lead  # the measured span starts here (faults begin with it)
            t_end = time.perf_counter() + lead + seconds
            while (remaining := t_end - time.perf_counter()) > 0.5:
                sp = remote.connect(timeout=1.0).setpoint
                if plan is None or np.abs(plan[0] - sp).max() > rcfg.plan_start_tolerance_rad:
                    plan = _plan(model, sp, remaining - 0.3)
                t_stream = time.perf_counter()
                res = remote.stream(plan)
                plan = None
                statuses.append(res.status.value)
                if res.status is StreamStatus.INTERPOLATION_ERROR:
                    log.warning("%s: the KRC raised an error (%s); the case ends here", name, res.reason)
                    break
                if time.perf_counter() - t_stream < 0.2:
                    remote.idle(0.2)  # do not hammer a KRC that keeps refusing
                r = res.records
                active = r[(r["phase"] >= 2) & (r["phase"] <= 5)]  # STREAMING .. STOPPING
                if len(active):
                    windows.append((float(active["t_recv"][0]), float(active["t_send"][-1])))
                if res.status is not StreamStatus.COMPLETED:
                    log.info("%s: stream %s (%s); restarting", name, res.status.value, res.reason)
            gc.unfreeze()
            rec = remote.records()
        finally:
            stop.set()
            remote.idle(0.05)  # keep answering while the child stops
            child.join(30)
            if child.is_alive():  # pragma: no cover
                child.terminate()
                child.join(5)
        kr = np.load(out + ".npy")
        kinfo = json.loads(Path(out + ".json").read_text())
    t_stop = rec["t_send"][-1]
    kr = kr[(kr["t_send"] >= t_begin) & (kr["t_send"] <= t_stop)]
    rec = rec[(rec["t_recv"] >= t_begin)]
    streaming = np.zeros(len(kr), dtype=bool)
    for a, b in windows:
        streaming |= (kr["t_send"] >= a) & (kr["t_send"] <= b)
    in_cmd = kr["state"] == FriState.CMD
    lat = kr["latency"]
    period = np.diff(kr["t_send"])
    q_hist = np.bincount(kr["quality"], minlength=4)
    dropped = (kr["warning"][1:] & RobotWarning.QUALITY_DROP) & ~(kr["warning"][:-1] & RobotWarning.QUALITY_DROP)
    drop_at = np.flatnonzero(dropped)
    result = {
        "seconds": float(t_stop - t_begin), "cycles": int(len(kr)), "cycles_streaming": int(streaming.sum()),
        "realtime": realtime, "faults": faults or {},
        "answer_latency_ms": _pct(lat[streaming]),
        "answer_latency_all_ms": _pct(lat),
        "remote_processing_ms": _pct(rec["t_send"] - rec["t_recv"]),
        "missed_answers": int((~kr["answered"] & streaming).sum()),
        "missed_answers_all": int((~kr["answered"]).sum()),
        "miss_rate": float((~kr["answered"]).mean()),
        "send_after_deadline_ms": _pct(kr["t_send"] - kr["t_deadline"]),
        "period_jitter_ms": _pct(np.abs(period - CYCLE_S)),
        "remote_interarrival_jitter_ms": _pct(np.abs(np.diff(rec["t_recv"]) - CYCLE_S * (rec["gap"][1:] + 1))),
        "time_in_cmd_fraction": float(in_cmd.mean()),
        "quality_histogram": {"UNACCEPTABLE": int(q_hist[0]), "BAD": int(q_hist[1]), "OK": int(q_hist[2]),
                              "PERFECT": int(q_hist[3])},
        "krc_dropouts": int(drop_at.size),
        "time_to_first_dropout_s": float(kr["t_send"][drop_at[0]] - t_begin) if drop_at.size else None,
        "streams": {s: statuses.count(s) for s in sorted(set(statuses))},
        "remote_counts": dict(remote.counts), "krc_counts": kinfo["counts"],
        "link_out": kinfo["link_out"], "link_in": kinfo["link_in"],
        "safety_events": [f"{e.kind.value}: {e.message}" for e in remote.events][:20],
    }
    log.info("%s: latency p99 %s ms, missed %d while streaming, in CMD %.1f %%, quality %s", name,
             result["answer_latency_ms"]["p99"], result["missed_answers"], 100 * result["time_in_cmd_fraction"],
             result["quality_histogram"])
    return result


def _baseline(seconds: float, realtime: bool) -> dict[str, Any]:
    """A bare 1 kHz loop (sleep to SPIN_S before each deadline, then spin) in this process, at the priority
    the FRI loops get: how late the machine itself wakes a real-time loop (the floor under every FRI number)."""
    from hil.fri._rt import restore_scheduling, set_realtime
    from hil.fri.mock_krc import SPIN_S

    prev = set_realtime(RT_PRIORITY if realtime else None, "baseline loop")
    late = np.empty(int(seconds / CYCLE_S))
    try:
        deadline = time.perf_counter()
        for k in range(late.size):
            deadline += CYCLE_S
            while (remaining := deadline - time.perf_counter()) > 0:
                if remaining > SPIN_S:
                    time.sleep(remaining - SPIN_S)
            late[k] = time.perf_counter() - deadline
    finally:
        restore_scheduling(prev)
    return {"seconds": seconds, "realtime": realtime, "late_ms": _pct(late),
            "late_over_1ms_fraction": float((late > 1e-3).mean()), "late_over_5ms": int((late > 5e-3).sum())}


def _can_realtime() -> bool:
    try:
        prev = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
        os.sched_setscheduler(0, prev[0], os.sched_param(prev[1]))
        return True
    except (AttributeError, OSError):
        return False


def run(ctx: Context) -> dict[str, Any]:
    quick = ctx.quick
    rt = _can_realtime()
    baseline = _baseline(BASELINE_QUICK_S if quick else BASELINE_S, rt)
    cases = {
        "nominal": _case("nominal", NOMINAL_QUICK_S if quick else NOMINAL_S, realtime=rt),
        "nominal_normal_priority": _case("nominal_normal_priority",
                                         NORMAL_PRIORITY_QUICK_S if quick else NORMAL_PRIORITY_S, realtime=False),
        "loss_5pct": _case("loss_5pct", FAULT_QUICK_S if quick else FAULT_S, realtime=rt, faults={"loss": 0.05}),
        "spikes_2ms": _case("spikes_2ms", FAULT_QUICK_S if quick else FAULT_S, realtime=rt,
                            faults={"spike_probability": 0.01, "spike_s": 0.002}),
    }
    nom = cases["nominal"]
    lat = nom["answer_latency_ms"]
    note = ("SCHED_FIFO" if rt else "normal priority (SCHED_FIFO not permitted)") + \
        f", {nom['seconds']:.0f} s at 1 ms" + (" (quick run; the issue asks for 60 s)" if quick else "")
    targets = [
        target("FRI answer latency p99", lat["p99"], TARGET_LATENCY_MS, "ms", note=note),
        # "no missed answer": fewer than one (target() needs a limit > 0)
        target("FRI missed answers at nominal load", float(nom["missed_answers"]), 0.5, "answers",
               note=note + "; limit 0.5: none missed"),
    ]

    def ms(x) -> str:
        return "-" if x is None else f"{x:.3f}"

    def hl(c: dict) -> str:
        a, j = c["answer_latency_ms"], c["send_after_deadline_ms"]
        q = c["quality_histogram"]
        first = c["time_to_first_dropout_s"]
        return (f"latency p50/p99/p99.9/max {ms(a['p50'])}/{ms(a['p99'])}/{ms(a['p99_9'])}/{ms(a['max'])} ms, "
                f"missed {c['missed_answers']}/{c['cycles_streaming']} streaming ({c['missed_answers_all']}/"
                f"{c['cycles']} all), send jitter p99.9 {ms(j['p99_9'])} ms, in CMD "
                f"{100 * c['time_in_cmd_fraction']:.1f} %, quality U/B/O/P {q['UNACCEPTABLE']}/{q['BAD']}/"
                f"{q['OK']}/{q['PERFECT']}, drop-outs {c['krc_dropouts']}"
                + (f" (first after {first:.1f} s)" if first is not None else "") + f", streams {c['streams']}")

    b = baseline["late_ms"]
    return {"parameters": {"cycle_s": CYCLE_S, "plan_degrees": PLAN_DEGREES, "plan_scale": PLAN_SCALE,
                           "realtime_priority": RT_PRIORITY if rt else None},
            "machine_baseline": baseline,
            "cases": cases,
            "highlights": [("machine baseline", f"bare 1 kHz loop late p50/p99/p99.9/max {ms(b['p50'])}/"
                                                f"{ms(b['p99'])}/{ms(b['p99_9'])}/{ms(b['max'])} ms, "
                                                f"{100 * baseline['late_over_1ms_fraction']:.2f} % over 1 ms")]
            + [(name, hl(c)) for name, c in cases.items()],
            "notes": ["answer latency = the KRC's view: its measurement sent to our answer received (loopback, "
                      "two processes); cycle jitter = the mock's send time minus its 1 ms grid",
                      "loss and spikes apply to both directions; the KRL program waits for PERFECT before "
                      "friStart, so after a drop-out under sustained loss it may not restart"],
            "targets": targets}
