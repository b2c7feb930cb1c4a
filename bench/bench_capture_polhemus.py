"""Polhemus Liberty log parsing: a 60 s, 16-station binary log (230,400 records) read onto its frame axis.

The log is synthetic (smooth motions of 16 sensors at 240 Hz, quaternions, millisecond timestamps),
written by :func:`capture.polhemus.write_liberty` to a temporary folder in the output folder (removed
afterwards) before timing. Timed: the whole :func:`read_liberty` (file read, record search or the
clean-file fast path, frames, validation, quaternion continuity). For information, untargeted: the
same log in ASCII, and the binary log with damage (garbage, truncated records, dropped frames) that
forces the scanning path.

Target (issue): <= 1 s for the clean binary log.
"""

from __future__ import annotations

import importlib.util
import logging
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from _common import REPO, Context, repeat, target

if importlib.util.find_spec("capture") is None:  # an editable install made before capture/ existed
    sys.path.insert(0, str(REPO))

NAME = "capture_polhemus"
log = logging.getLogger("bench.capture_polhemus")

STATIONS = 16
RATE_HZ = 240.0
DURATION_S = 60.0
DURATION_S_QUICK = 10.0
TARGET_S = 1.0
REPEATS = 10
REPEATS_QUICK = 3
BUDGET_S = 10.0


def _synthetic(n_frames: int, rng: np.random.Generator) -> dict[int, dict[str, np.ndarray]]:
    """Each sensor circles within 0.5 m of the source and turns about its own axis."""
    from capture._quat import euler_to_quat

    t = np.arange(n_frames) / RATE_HZ
    data = {}
    for s in range(1, STATIONS + 1):
        c = rng.uniform(-0.3, 0.3, 3)
        w = rng.uniform(0.2, 2.0, 3)
        pos = c + 0.15 * np.sin(np.outer(t, w) + rng.uniform(0, 6, 3))
        euler = np.stack([170 * np.sin(0.3 * t + s), 80 * np.sin(0.2 * t), 170 * np.cos(0.1 * t + s)], axis=1)
        data[s] = {"position": pos, "quaternion": euler_to_quat(euler)}
    return data


def _damage(raw: bytes, record: int, rng: np.random.Generator) -> tuple[bytes, int]:
    """Garbage in 20 places, 20 records cut short, 20 whole frames dropped: (bytes, number of sites)."""
    n = len(raw) // record
    sites = np.sort(rng.choice(np.arange(STATIONS, n - STATIONS), size=60, replace=False))
    out, last = [], 0
    for i, k in enumerate(sites.tolist()):
        kind = i % 3
        start = (k // STATIONS) * STATIONS if kind == 2 else k
        if start * record < last:
            continue
        out.append(raw[last:start * record])
        if kind == 0:  # garbage between records
            out.append(rng.integers(0, 256, int(rng.integers(5, 200)), dtype=np.uint8).tobytes().replace(b"LY", b"L!"))
            last = k * record
        elif kind == 1:  # a record cut short
            out.append(raw[k * record:k * record + int(rng.integers(9, record))])
            last = (k + 1) * record
        else:  # the frame containing record k dropped whole
            last = (start + STATIONS) * record
    out.append(raw[last:])
    return b"".join(out), len(sites)


def run(ctx: Context) -> dict[str, Any]:
    duration = DURATION_S_QUICK if ctx.quick else DURATION_S
    repeats = REPEATS_QUICK if ctx.quick else REPEATS
    ctx.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="capture_polhemus.", dir=ctx.out) as tmp:
        return _run(ctx, Path(tmp), duration, repeats)


def _run(ctx: Context, folder: Path, duration: float, repeats: int) -> dict[str, Any]:
    from capture.polhemus import LibertyFormat, read_liberty, write_liberty

    n_frames = int(round(duration * RATE_HZ))
    rng = ctx.rng(5)
    data = _synthetic(n_frames, rng)
    binary = write_liberty(folder / "clean.liberty", data, LibertyFormat())
    ascii_ = write_liberty(folder / "clean_ascii.liberty", data, LibertyFormat(mode="ascii"))
    record = LibertyFormat().record_bytes
    damaged_bytes, n_sites = _damage(binary.read_bytes(), record, rng)
    damaged = folder / "damaged.liberty"
    damaged.write_bytes(damaged_bytes)
    shutil.copy(binary.with_name(binary.name + ".format.json"), damaged.with_name(damaged.name + ".format.json"))

    lg = read_liberty(binary)
    checks = {"records": lg.n_records, "frames": lg.n_frames, "stations": len(lg.stations),
              "problems": len(lg.problems), "all_valid": bool(all(lg[s].valid.all() for s in lg.stations))}
    if lg.n_records != n_frames * STATIONS or lg.problems or not checks["all_valid"]:
        raise RuntimeError(f"clean log read back wrong: {checks}")
    dmg = read_liberty(damaged)  # logs its problems once
    quiet = logging.getLogger("capture")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # not one INFO line and problem warning per timed call
    try:
        r_bin = repeat(lambda: read_liberty(binary), repeats=repeats, budget=BUDGET_S)
        r_ascii = repeat(lambda: read_liberty(ascii_), repeats=max(3, repeats // 3), budget=BUDGET_S)
        r_dmg = repeat(lambda: read_liberty(damaged), repeats=max(3, repeats // 3), budget=BUDGET_S)
    finally:
        quiet.setLevel(level)
    results = {"binary": r_bin, "ascii": r_ascii, "damaged_binary": r_dmg, "clean_checks": checks,
               "binary_bytes": binary.stat().st_size, "ascii_bytes": ascii_.stat().st_size,
               "damaged_sites": n_sites, "damaged_problems": dmg.problem_counts(),
               "damaged_records": dmg.n_records, "damaged_frames": dmg.n_frames,
               "binary_records_per_s": lg.n_records / r_bin["median_s"]}
    label = f"{duration:g} s x {STATIONS} stations"
    return {"parameters": {"duration_s": duration, "stations": STATIONS, "rate_hz": RATE_HZ, "records": lg.n_records,
                           "format": "binary, inches, quaternion, ms timestamps", "repeats": repeats},
            "results": results,
            "highlights": [("binary", f"{r_bin['median_s'] * 1e3:.0f} ms ({lg.n_records} records, "
                                      f"{lg.n_records / r_bin['median_s'] / 1e6:.2f} M records/s)"),
                           ("ascii", f"{r_ascii['median_s'] * 1e3:.0f} ms"),
                           ("damaged binary", f"{r_dmg['median_s'] * 1e3:.0f} ms ({n_sites} damage sites: "
                                              f"{dmg.problem_counts()})")],
            "targets": [target(f"parse {label} binary", r_bin["median_s"], TARGET_S, "s", applies=not ctx.quick,
                               note=None if not ctx.quick else "quick run: 10 s log, target is for 60 s")]}
