"""Hands over CAN on the virtual bus: SDH command round trips and CANopen SYNC cycles with N drives.

- SDH (``hil.can.sdh``): the mock hand serves from its own thread; the host sends one command line and
  waits for its reply line. Round trips of ``pos`` (4-char command, 8-frame reply), ``p=`` (8-frame
  command, 8-frame echo) and ``m``; one pose-mode streaming step (``p=``, ``m``, ``pos``: what a dry run
  sends per hand cycle); and ``pos`` with 5 % of the frames lost both ways (retries, failures).
- CANopen (``hil.can.canopen_drives``): N mock CiA 402 drives (one LocalNode each) and the master on one
  virtual bus; one cycle = N RPDOs + SYNC + N TPDOs. Round trip = SYNC sent to the last TPDO received;
  cycle = the whole ``Cia402Master.cycle()`` (RPDOs, SYNC, wait, safety checks).

Targets (derived from the hand rates of a dry run, not from the issue's FRI numbers): the SDH streaming
step p99 within a 100 Hz hand cycle (10 ms); the CANopen cycle p99 with the Shadow hand's 20 drives within
a 100 Hz SYNC period (10 ms). Both run in-process through python's threads, so the tails are the
scheduler's on a shared 2-core machine.
"""

from __future__ import annotations

import logging
import time
import uuid
from typing import Any

import numpy as np
from _common import Context, target

NAME = "hil_can"
log = logging.getLogger("bench.hil_can")

#: Hand cycle of the streaming targets [s] (100 Hz).
HAND_CYCLE_S = 0.01


def _ms(samples) -> dict[str, float]:
    a = np.asarray(samples, dtype=float) * 1e3
    return {"p50_ms": float(np.median(a)), "p90_ms": float(np.percentile(a, 90)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max()), "mean_ms": float(a.mean()),
            "n": int(a.size)}


def _timed(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _sdh(ctx: Context) -> dict[str, Any]:
    from hil.can.bus import BusConfig, open_bus
    from hil.can.errors import HilCanError
    from hil.can.faults import FaultConfig, FaultyBus
    from hil.can.sdh import MockSdh, SdhClient, SdhClientConfig

    n = 200 if ctx.quick else 2000
    cfg = BusConfig(channel=f"bench-sdh-{uuid.uuid4().hex}")
    out: dict[str, Any] = {"commands_per_case": n}
    rng = ctx.rng(1)
    with open_bus(cfg) as hb, open_bus(cfg) as cb, MockSdh(hb), SdhClient(cb) as sdh:
        q0 = sdh.positions()
        lo, hi = sdh.lower, sdh.upper
        for _ in range(50):  # warm-up
            sdh.positions()
        out["pos"] = _ms(_timed(sdh.positions, n))
        targets = np.clip(q0 + rng.uniform(-0.05, 0.05, (n, 7)), lo, hi)
        it = iter(targets)
        out["p_set"] = _ms(_timed(lambda: sdh.set_targets(next(it)), n))
        out["m"] = _ms(_timed(sdh.move, n))
        it = iter(targets)

        def step():
            sdh.move_to(next(it))
            sdh.positions()

        out["stream_step"] = _ms(_timed(step, n))
        out["stats"] = vars(sdh.stats).copy()
    # 5 % of the frames lost, both directions
    m = n // 4
    with open_bus(cfg) as hb, open_bus(cfg) as raw, MockSdh(hb), \
            FaultyBus(raw, FaultConfig(loss=0.05, seed=ctx.seed)) as bus:
        sdh = SdhClient(bus, SdhClientConfig(timeout=0.02, retries=3, handshake=False, stop_on_exit=False))
        times, failures = [], 0
        for _ in range(m):
            t0 = time.perf_counter()
            try:
                sdh.positions()
                times.append(time.perf_counter() - t0)
            except HilCanError:
                failures += 1
        out["pos_loss_5pct"] = {**_ms(times), "failed": failures, "commands": m, "retries": sdh.stats.retries,
                                "timeouts": sdh.stats.timeouts, "parse_errors": sdh.stats.parse_errors,
                                "frames_dropped": int(sum(bus.dropped.values()))}
    return out


def _canopen(ctx: Context, robot: str, joints: tuple[str, ...] | None, cycles: int) -> dict[str, Any]:
    from hil.can.bus import CANOPEN_BITRATE, BusConfig, open_bus
    from hil.can.canopen_drives import Cia402Master, DriveConfig, MasterConfig, MockDrives

    cfg = BusConfig(channel=f"bench-canopen-{uuid.uuid4().hex}", bitrate=CANOPEN_BITRATE)
    with open_bus(cfg) as db, open_bus(cfg) as mb, \
            MockDrives(db, config=DriveConfig(robot=robot, joints=joints)), \
            Cia402Master(mb, MasterConfig(robot=robot, joints=joints)) as master:
        t0 = time.perf_counter()
        master.start()
        start_s = time.perf_counter() - t0
        n = len(master.node_ids)
        q0 = master.positions().copy()
        amp = np.minimum(0.05, (master.joints.upper - master.joints.lower) / 4)
        for _ in range(20):  # warm-up
            master.cycle()
        rtts, cycle_s, stale = [], [], 0
        for k in range(cycles):
            q = np.clip(q0 + amp * np.sin(2 * np.pi * k / 200), master.joints.lower, master.joints.upper)
            t1 = time.perf_counter()
            master.set_targets(q)
            sample = master.cycle()
            cycle_s.append(time.perf_counter() - t1)
            rtts.append(sample.round_trip_s)
            stale += int((~sample.fresh).sum())
        held = master.held
    return {"robot": robot, "nodes": n, "cycles": cycles, "start_s": start_s, "round_trip": _ms(rtts),
            "cycle": _ms(cycle_s), "stale_tpdos": stale, "held": held}


def run(ctx: Context) -> dict[str, Any]:
    quiet = [logging.getLogger(name) for name in ("hil", "canopen", "can")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:
        lg.setLevel(logging.WARNING)
    try:
        sdh = _sdh(ctx)
        cycles = 200 if ctx.quick else 1000
        cases = [("shadow_hand", ("rh_FFJ4",)), ("kcl_metamorphic", None), ("shadow_hand", None)]
        if ctx.quick:
            cases = [cases[0], cases[2]]
        canopen = [_canopen(ctx, robot, joints, cycles) for robot, joints in cases]
    finally:
        for lg, level in zip(quiet, levels, strict=True):
            lg.setLevel(level)
    shadow = next(c for c in canopen if c["robot"] == "shadow_hand" and c["nodes"] == 20)
    targets = [
        target("SDH streaming step (p=, m, pos) p99 within a 100 Hz hand cycle", sdh["stream_step"]["p99_ms"],
               HAND_CYCLE_S * 1e3, "ms"),
        target("CANopen cycle with 20 drives (Shadow hand) p99 within a 100 Hz SYNC period", shadow["cycle"]["p99_ms"],
               HAND_CYCLE_S * 1e3, "ms"),
    ]
    highlights = [
        ("SDH", f"round trip pos p50 {sdh['pos']['p50_ms']:.3f} / p99 {sdh['pos']['p99_ms']:.3f} ms, p= p50 "
                f"{sdh['p_set']['p50_ms']:.3f} / p99 {sdh['p_set']['p99_ms']:.3f} ms, m p50 {sdh['m']['p50_ms']:.3f} "
                f"/ p99 {sdh['m']['p99_ms']:.3f} ms; streaming step p50 {sdh['stream_step']['p50_ms']:.3f} / p99 "
                f"{sdh['stream_step']['p99_ms']:.3f} ms"),
        ("SDH 5 % loss", f"pos p50 {sdh['pos_loss_5pct']['p50_ms']:.3f} / p99 {sdh['pos_loss_5pct']['p99_ms']:.2f} ms, "
                         f"{sdh['pos_loss_5pct']['failed']}/{sdh['pos_loss_5pct']['commands']} failed, "
                         f"{sdh['pos_loss_5pct']['retries']} retries"),
        *((f"CANopen {c['nodes']} nodes", f"SYNC->TPDOs p50 {c['round_trip']['p50_ms']:.3f} / p99 "
                                          f"{c['round_trip']['p99_ms']:.3f} ms, cycle p50 {c['cycle']['p50_ms']:.3f} / "
                                          f"p99 {c['cycle']['p99_ms']:.3f} / max {c['cycle']['max_ms']:.2f} ms, "
                                          f"{c['stale_tpdos']} stale TPDOs, start {c['start_s']:.2f} s")
          for c in canopen),
    ]
    return {"parameters": {"quick": ctx.quick, "canopen_cycles": cycles, "hand_cycle_s": HAND_CYCLE_S},
            "results": {"sdh": sdh, "canopen": canopen},
            "highlights": highlights,
            "notes": ["in-process virtual bus (python-can): no wire time; a real 1 Mbit/s link adds about 0.13 ms "
                      "per 8-byte frame (8 frames each way for pos), a 500 kbit/s CANopen bus about 0.2 ms per "
                      "PDO (2 x 20 PDOs + SYNC per cycle for the Shadow hand: about 8 ms)"],
            "targets": targets}
