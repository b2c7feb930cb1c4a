"""``electrograsp hil mock-lwr4|dry-run|replay``, registered on the core CLI by the ``electrograsp.commands``
entry point (the core never imports ``hil``).

    electrograsp hil mock-lwr4 --remote 127.0.0.1:49938 --cycle-ms 1      # a mock KRC alone
    electrograsp hil dry-run plan.npz --robot lwr4_sdh -o out/hil           # with the mocks (default)
    electrograsp hil dry-run plan.npz --no-mock                             # our remote against a real KRC
    electrograsp hil replay out/hil --json
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from electrograsp.cli._common import emit_json

__all__ = ["add_parser", "main"]


def _hostport(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT (e.g. 127.0.0.1:49938), got {text!r}")
    return host, int(port)


def add_parser(sub, common: argparse.ArgumentParser) -> None:
    """Register ``hil`` and its subcommands on the ``electrograsp`` subparsers ``sub``."""
    p = sub.add_parser("hil", parents=[common], help="hardware-in-the-loop dry runs over FRI and CAN",
                       description="Rehearse a plan against stand-ins that speak the LWR4's FRI and the hands' CAN "
                                   "protocols, or run our remote against a real KRC.")
    hs = p.add_subparsers(dest="hil_command", metavar="SUBCOMMAND", required=True)
    m = hs.add_parser("mock-lwr4", parents=[common], help="run a mock KRC (the robot side of FRI) alone")
    m.add_argument("--remote", type=_hostport, required=True, metavar="HOST:PORT", help="where the FRI remote listens")
    m.add_argument("--cycle-ms", type=float, default=2.0, help="friOpen cycle [ms] (1 .. 100; default 2)")
    m.add_argument("--handshake", choices=("stanford", "bool_flag"), default="stanford")
    m.add_argument("--initial", type=float, nargs=7, default=None, metavar="Q", help="start pose [rad] (default home)")
    m.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds (default: Ctrl-C)")
    m.add_argument("--loss", type=float, default=0.0, help="drop this fraction of the measurements sent")
    m.add_argument("--wait-quality", choices=("perfect", "ok", "bad"), default="perfect",
                   help="quality the KRL program waits for before friStart (default perfect)")
    m.set_defaults(run=_mock)
    d = hs.add_parser("dry-run", parents=[common], help="stream a plan to the arm (FRI) and the hand (CAN)")
    d.add_argument("plan", type=Path, help="plan.npz (electrograsp transfer)")
    d.add_argument("--robot", default=None, help="robot of the plan (default: the plan's)")
    mock = d.add_mutually_exclusive_group()
    mock.add_argument("--mock", dest="mock", action="store_true", default=True, help="run the mocks (default)")
    mock.add_argument("--no-mock", dest="mock", action="store_false", help="a real KRC and hand bus")
    d.add_argument("--port", type=int, default=None, help="our remote's UDP port (default 49938 without mocks)")
    d.add_argument("--cycle-ms", type=float, default=1.0, help="FRI cycle [ms] (default 1)")
    d.add_argument("--can-interface", default="virtual", help="python-can interface of the hand bus")
    d.add_argument("--can-channel", default="electrograsp-hand", help="its channel")
    d.add_argument("--mock-wait-quality", choices=("perfect", "ok", "bad"), default="perfect",
                   help="quality the mock KRC's KRL program waits for before friStart (default perfect)")
    d.add_argument("-o", "--out", type=Path, default=Path("out") / "hil", help="recordings (default out/hil)")
    d.add_argument("--json", action="store_true", help="print the report as JSON")
    d.set_defaults(run=_dry_run)
    r = hs.add_parser("replay", parents=[common], help="read a dry run's recordings back")
    r.add_argument("folder", type=Path)
    r.add_argument("--json", action="store_true")
    r.set_defaults(run=_replay)


def _mock(args: argparse.Namespace) -> int:
    from hil.fri import FriQuality, KrcConfig, LinkFaults, MockKrc
    from hil.fri.handshake import Handshake

    cfg = KrcConfig(remote=args.remote, cycle_s=args.cycle_ms / 1e3, handshake=Handshake(args.handshake),
                    initial=tuple(args.initial) if args.initial else None, faults_out=LinkFaults(loss=args.loss),
                    krl_wait_quality=FriQuality[args.wait_quality.upper()])
    krc = MockKrc(cfg)
    print(f"mock KRC: {args.cycle_ms:g} ms cycle, sending to {args.remote[0]}:{args.remote[1]}", flush=True)
    try:
        krc.run(duration_s=args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        krc.close()
    print(f"mock KRC: stopped after {krc.counts}", flush=True)
    return 0


def _dry_run(args: argparse.Namespace) -> int:
    from hil.runner import DryRunConfig, dry_run

    cfg = DryRunConfig(robot=args.robot or "lwr4_sdh", mock=args.mock, cycle_s=args.cycle_ms / 1e3,
                       fri_host="127.0.0.1" if args.mock else "0.0.0.0",  # noqa: S104 - a real KRC is remote
                       fri_port=args.port if args.port is not None else (0 if args.mock else 49938),
                       can_interface=args.can_interface, can_channel=args.can_channel,
                       mock_wait_quality=args.mock_wait_quality)
    report = dry_run(args.plan, args.out, cfg)
    if args.json:
        emit_json(report.to_dict())
    else:
        lat = report.stats["fri"]["answer_latency_ms"]
        print(f"dry run {'ok' if report.ok else 'FAILED'}: arm {report.arm_status} ({report.arm_reason}); hand "
              f"{'ok' if report.hand_ok else report.hand_reason}; FRI latency p99 {lat.get('p99', float('nan')):.3f} "
              f"ms; recordings in {args.out}")
    return 0 if report.ok else 1


def _replay(args: argparse.Namespace) -> int:
    from hil.runner import replay

    data = replay(args.folder)
    if args.json:
        emit_json(data)
    else:
        rep = data["report"]
        print(f"{args.folder}: {'ok' if rep['ok'] else 'failed'} ({rep['arm_status']}), {data['fri_cycles']} FRI "
              f"cycles, {data['can_frames']} CAN frames {data['can_ids']}")
    return 0


def main(argv=None) -> int:
    """``python -m hil.cli ...`` (what the dry run spawns for the mock KRC): the same as ``electrograsp hil``."""
    from electrograsp.cli import main as core_main

    return core_main(["hil", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    logging.basicConfig(level=logging.WARNING)
    sys.exit(main())
