"""Run the electrograsp benchmarks: numbers to JSON (one file per benchmark plus summary.json) and a
short table on stdout. Timings are reported, never asserted: a missed target is recorded as
"meets_target": false, and the exit status is non-zero only when a benchmark itself failed.

Benchmarks: solve (charge solve, capacitance convergence, bempp-cl side by side), bake (bake stages
and accuracy against exact evaluation), lookup (baked look-ups with Jacobians, us per call), and any
other bench_<name>.py in this folder.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
if str(BENCH_DIR) not in sys.path:
    sys.path.insert(0, str(BENCH_DIR))

from _common import Context, code_info, machine_info, now_iso, write_json  # noqa: E402

#: Benchmarks that run first, in this order (bake before lookup, which reuses its baked field); every
#: other ``bench_<name>.py`` beside this file (each with ``run(ctx) -> dict``) follows alphabetically.
ORDER = ("solve", "bake", "lookup")


def _discover() -> tuple[str, ...]:
    found = {p.stem.removeprefix("bench_") for p in BENCH_DIR.glob("bench_*.py")}
    return tuple(n for n in ORDER if n in found) + tuple(sorted(found - set(ORDER)))


BENCHMARKS = _discover()

log = logging.getLogger("bench")


def _parse(argv) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--out", type=Path, default=Path("out/bench"), help="output folder (default out/bench)")
    parser.add_argument("--only", metavar="NAME[,NAME]", help=f"run only these of {', '.join(BENCHMARKS)}")
    parser.add_argument("--quick", action="store_true",
                        help="fast smoke run (32^3 bake, small sweep, no bempp-cl, no 128^3, fewer repeats)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    parser.add_argument("--max-seconds", type=float, default=None,
                        help="skip a case whose projected time exceeds this (default 900, quick 120)")
    parser.add_argument("-v", "--verbose", action="store_true", help="log the library's progress too")
    args = parser.parse_args(argv)
    if args.only:
        names = [n.strip() for n in args.only.split(",") if n.strip()]
        bad = [n for n in names if n not in BENCHMARKS]
        if bad or not names:
            parser.error(f"--only: unknown benchmark(s) {bad or args.only!r}; valid: {', '.join(BENCHMARKS)}")
        args.names = [n for n in BENCHMARKS if n in names]
    else:
        args.names = list(BENCHMARKS)
    if args.max_seconds is None:
        args.max_seconds = 120.0 if args.quick else 900.0
    return args


def _load() -> list[float] | None:
    """1, 5 and 15 minute load averages: the machine is shared, and 2 cores busy elsewhere halve our speed."""
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


def _overall(targets: list[dict[str, Any]]) -> bool | None:
    judged = [t["meets_target"] for t in targets if t.get("meets_target") is not None]
    return all(judged) if judged else None


def run_one(name: str, ctx: Context, code: dict[str, Any]) -> dict[str, Any]:
    """Run benchmark ``name`` and write ``<out>/<name>.json``; a crash is recorded, not raised."""
    started = now_iso()
    t0 = time.perf_counter()
    record: dict[str, Any] = {"benchmark": name, "timestamp": started, "quick": ctx.quick, "seed": ctx.seed,
                              "load_average_at_start": _load()}
    try:
        module = importlib.import_module(f"bench_{name}")
        record["description"] = (module.__doc__ or "").strip().splitlines()[0]
        report = module.run(ctx)
        record.update(status="ok", **report)
    except Exception as exc:  # noqa: BLE001 - one benchmark failing must not stop the others
        log.exception("benchmark %s failed", name)
        record.update(status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(),
                      targets=[])
    record["seconds"] = time.perf_counter() - t0
    record["load_average_at_end"] = _load()
    record["machine"] = machine_info()
    record["code"] = code
    record["meets_target"] = _overall(record.get("targets", []))
    write_json(ctx.out / f"{name}.json", record)
    return record


def _fmt(value, unit: str) -> str:
    if value is None:
        return "-"
    if unit == "":
        return f"{value:.2e}"
    return f"{value:.3g} {unit}"


def table(records: list[dict[str, Any]]) -> str:
    rows = [("benchmark", "target", "value", "limit", "met", "ratio")]
    for r in records:
        if r["status"] != "ok":
            rows.append((r["benchmark"], f"ERROR {r.get('error', '')}"[:70], "", "", "", ""))
        for t in r.get("targets", []):
            met = {True: "yes", False: "MISS", None: "n/a"}[t["meets_target"]]
            ratio = f"{t['ratio']:.2f}x" if t.get("ratio") is not None else ""
            label = t["name"] + (" (est.)" if t.get("estimated") else "")
            rows.append((r["benchmark"], label, _fmt(t["value"], t["unit"]), f"<= {_fmt(t['target'], t['unit'])}",
                         met, ratio))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    highlights = [(r["benchmark"], k, v) for r in records for k, v in r.get("highlights", [])]
    if highlights:
        w0 = max(len(b) for b, _, _ in highlights)
        w1 = max(len(k) for _, k, _ in highlights)
        lines += ["", *(f"{b.ljust(w0)}  {k.ljust(w1)}  {v}" for b, k, v in highlights)]
    return "\n".join(lines)


def main(argv=None) -> int:
    args = _parse(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S",
                        stream=sys.stderr)
    if not args.verbose:
        for name in ("electrograsp", "capture", "hil", "bempp"):  # bempp logs every assembly step at INFO
            logging.getLogger(name).setLevel(logging.WARNING)
    ctx = Context(out=args.out, quick=args.quick, seed=args.seed, max_seconds=args.max_seconds)
    ctx.out.mkdir(parents=True, exist_ok=True)
    code = code_info()
    t0 = time.perf_counter()
    records = []
    for name in args.names:
        log.info("benchmark %s%s", name, " (quick)" if args.quick else "")
        rec = run_one(name, ctx, code)
        log.info("benchmark %s: %s in %.1f s", name, rec["status"], rec["seconds"])
        records.append(rec)
    summary = {
        "timestamp": now_iso(), "quick": args.quick, "seed": args.seed, "max_seconds": args.max_seconds,
        "seconds": time.perf_counter() - t0, "machine": machine_info(), "code": code,
        "benchmarks": [{"benchmark": r["benchmark"], "status": r["status"], "seconds": r["seconds"],
                        "meets_target": r["meets_target"], "quick": r["quick"], "file": f"{r['benchmark']}.json",
                        "targets": r.get("targets", []), **({"error": r["error"]} if "error" in r else {})}
                       for r in records],
    }
    for name in BENCHMARKS:  # keep the folder's other results in the summary, marked as earlier runs
        path = ctx.out / f"{name}.json"
        if name not in args.names and path.exists():
            try:
                prev = json.loads(path.read_text())
                summary["benchmarks"].append({"benchmark": name, "status": prev.get("status"),
                                              "seconds": prev.get("seconds"), "meets_target": prev.get("meets_target"),
                                              "file": path.name, "targets": prev.get("targets", []),
                                              "previous_run": prev.get("timestamp"), "quick": prev.get("quick")})
            except (OSError, ValueError) as exc:
                log.warning("ignoring %s in the summary: %s", path, exc)
    summary["missed"] = [f"{b['benchmark']}: {t['name']}" for b in summary["benchmarks"] for t in b["targets"]
                         if t["meets_target"] is False]
    summary["meets_target"] = _overall([t for b in summary["benchmarks"] for t in b["targets"]])
    write_json(ctx.out / "summary.json", summary)
    print(table(records))
    print(f"\nJSON in {ctx.out}/ ({', '.join(r['benchmark'] + '.json' for r in records)}, summary.json); "
          f"{time.perf_counter() - t0:.0f} s")
    return 1 if any(r["status"] != "ok" for r in records) else 0


if __name__ == "__main__":
    sys.exit(main())
