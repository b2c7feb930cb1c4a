"""``electrograsp capture synth|ingest|inspect``: registered on the core CLI through the
``electrograsp.commands`` entry point (the core never imports ``capture``).

    electrograsp capture synth --object spray_bottle -o captures/bottle
    electrograsp capture ingest --polhemus captures/bottle/liberty.bin --depth captures/bottle/kinect -o s/bottle
    electrograsp capture inspect s/bottle --json
    electrograsp capture inspect s/bottle --plot s/bottle.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from electrograsp.cli._common import bake_progress, emit_json
from electrograsp.errors import InvalidInputError

__all__ = ["add_parser", "plot_session"]

#: --object names and the grasp each means (the sphere has two styles: --grasp picks the other).
OBJECT_GRASPS = {"spray_bottle": "spray_bottle", "soda_can": "soda_can", "sphere": "sphere_three_finger"}


def add_parser(sub, common: argparse.ArgumentParser) -> None:
    """Register ``capture`` and its subcommands on the ``electrograsp`` subparsers ``sub``."""
    p = sub.add_parser("capture", parents=[common], help="synthetic captures, ingest and inspect sessions",
                       description="Digitise a human demonstration: Liberty marker logs and Kinect depth frames "
                                   "into a session (object mesh, hand joints, interaction points).")
    cs = p.add_subparsers(dest="capture_command", metavar="SUBCOMMAND", required=True)

    s = cs.add_parser("synth", parents=[common], help="write a synthetic capture in the real formats")
    s.add_argument("--object", choices=sorted(OBJECT_GRASPS), default="spray_bottle")
    s.add_argument("--grasp", default=None, help="a scripted grasp by name (overrides --object): "
                                                  "spray_bottle, soda_can, sphere_two_finger, sphere_three_finger")
    s.add_argument("-o", "--out", type=Path, required=True, help="output folder")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--reach", type=float, default=2.0, metavar="S", help="reach duration [s] (default 2)")
    s.add_argument("--views", type=int, default=8, help="Kinect depth views (default 8)")
    s.add_argument("--no-depth", action="store_true", help="markers only, no depth frames")
    s.add_argument("--json", action="store_true", help="print what was written as JSON")
    s.set_defaults(run=_synth)

    i = cs.add_parser("ingest", parents=[common], help="Liberty log + depth frames -> session")
    i.add_argument("--polhemus", type=Path, required=True, metavar="LOG", help="Liberty log (binary or ASCII)")
    i.add_argument("--depth", type=Path, default=None, metavar="DIR",
                   help="TUM-style depth folder (depth.txt, groundtruth.txt, depth/*.png)")
    i.add_argument("--object-mesh", type=Path, default=None, metavar="MESH",
                   help="the object's mesh in the world frame instead of depth frames")
    i.add_argument("--calibration", type=Path, default=None, metavar="JSON",
                   help="tracker_points_m / world_points_m (default: calibration.json beside the log)")
    i.add_argument("--name", default=None, help="object name (default: from synth.json beside the log, or 'object')")
    i.add_argument("--hand-length", type=float, default=None, metavar="M", help="known hand length [m]")
    i.add_argument("--fill-gaps", type=float, default=None, metavar="S", help="fill marker gaps up to S seconds")
    i.add_argument("-o", "--out", type=Path, required=True, help="session folder (or .npz file)")
    i.add_argument("--overwrite", action="store_true")
    i.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    i.add_argument("--json", action="store_true", help="print the session summary as JSON")
    i.set_defaults(run=_ingest)

    n = cs.add_parser("inspect", parents=[common], help="frames, stations, gaps and fit residuals of a session")
    n.add_argument("session", type=Path)
    n.add_argument("--json", action="store_true", help="machine-readable summary")
    n.add_argument("--plot", type=Path, default=None, metavar="PNG", help="draw marker tracks and fit residuals")
    n.set_defaults(run=_inspect)


def _synth(args: argparse.Namespace) -> int:
    from .synth import SynthParams, synth_capture

    grasp = args.grasp or OBJECT_GRASPS[args.object]
    params = SynthParams(grasp=grasp, seed=args.seed, reach_s=args.reach, views=args.views)
    out = synth_capture(args.out, params, depth=not args.no_depth)
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    if args.json:
        emit_json({"out": str(out), "grasp": grasp, "files": files})
    else:
        print(f"wrote {len(files)} files to {out} (grasp {grasp})")
    return 0


def _ingest(args: argparse.Namespace) -> int:
    import trimesh

    from .hand import HandFitParams
    from .ingest import ingest
    from .session import save_session

    if args.depth is None and args.object_mesh is None:
        raise InvalidInputError("capture ingest needs --depth DIR or --object-mesh MESH")
    name = args.name
    meta = args.polhemus.with_name("synth.json")
    if name is None and meta.exists():
        name = json.loads(meta.read_text()).get("object")
    mesh = trimesh.load(args.object_mesh, force="mesh") if args.object_mesh else None
    with bake_progress(args.quiet, desc="ingest") as progress:
        session = ingest(args.polhemus, args.depth, calibration=args.calibration, object_mesh=mesh,
                         object_name=name or "object", fit=HandFitParams(hand_length=args.hand_length),
                         fill_gaps=args.fill_gaps, progress=progress)
    path = save_session(session, args.out, overwrite=args.overwrite,
                        raw={"liberty" + args.polhemus.suffix: args.polhemus})
    if args.json:
        emit_json({"session": str(path), **session.summary()})
    else:
        fit = session.hand.summary()
        print(f"session {path}: {fit['frames']} frames, hand length {fit['hand_length_m']:.3f} m, median marker "
              f"residual {1000 * fit['position_residual_median_m']:.2f} mm, object {len(session.object_mesh.faces)} "
              "triangles")
    return 0


def plot_session(session, path: Path) -> Path:
    """Marker tracks (x, y, z per station) and per-marker fit residuals over time, as one PNG (atomic)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from electrograsp._cache import atomic_write_bytes

    t = session.t
    m = session.markers
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for k, axis in enumerate("xyz"):
        for j, station in enumerate(m.stations):
            y = np.where(m.valid[:, j], m.position[:, j, k], np.nan)
            axes[k].plot(t, y, lw=0.8, label=f"station {station}")
        axes[k].set_ylabel(f"{axis} [m]")
    axes[0].legend(ncol=6, fontsize=7, loc="upper right")
    axes[0].set_title(f"{session.object_name}: marker tracks (world frame) and fit residuals")
    for j, station in enumerate(m.stations):
        axes[3].plot(t, 1000 * session.hand.position_residual[:, j], lw=0.8, label=f"station {station}")
    axes[3].set_ylabel("residual [mm]")
    axes[3].set_xlabel("t [s]")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())
    return Path(path)


def _inspect(args: argparse.Namespace) -> int:
    from .session import load_session

    session = load_session(args.session)
    summary = session.summary()
    if args.plot is not None:
        summary["plot"] = str(plot_session(session, args.plot))
    if args.json:
        emit_json(summary)
        return 0
    fit = summary["fit"]
    print(f"{args.session}: {summary['object']} ({summary['faces']} triangles), {summary['frames']} frames over "
          f"{summary['duration_s']:.2f} s at {summary['rate_hz']:.0f} Hz, stations {summary['stations']}")
    for station, g in summary["gaps"].items():
        print(f"  station {station}: {g['invalid_frames']} invalid frames in {g['gaps']} gaps (longest "
              f"{g['longest_gap_s']:.3f} s)")
    print(f"  hand length {fit['hand_length_m']:.4f} m; marker residual median "
          f"{1000 * fit['position_residual_median_m']:.2f} mm, p95 {1000 * fit['position_residual_p95_m']:.2f} mm")
    if args.plot is not None:
        print(f"  plot: {summary['plot']}", file=sys.stdout)
    return 0


def add_transfer_parser(sub, common: argparse.ArgumentParser) -> None:
    """Register ``transfer`` (a session onto a robot and object) on the ``electrograsp`` subparsers."""
    t = sub.add_parser("transfer", parents=[common], help="plan a captured grasp for a robot (and another object)",
                       description="Encode a session's grasp in the object's electric coordinates and coverage, "
                                   "re-plan it for a robot with AICO and smooth it with ruckig; writes plan.npz "
                                   "(check it with `electrograsp verify`).")
    t.add_argument("session", type=Path, help="session folder or .npz (electrograsp capture ingest)")
    t.add_argument("--robot", default="lwr4_sdh", help="robot (electrograsp robots list; default lwr4_sdh)")
    t.add_argument("--object", default=None, help="grasp this library object instead of the session's own")
    t.add_argument("--profile", default="paper", help="transfer profile: paper, precision, stable, two_finger, "
                                                      "three_finger (default paper)")
    t.add_argument("--steps", type=int, default=100, help="AICO steps T (default 100)")
    t.add_argument("--resolution", type=int, default=48, help="bake grid nodes per axis (default 48)")
    t.add_argument("-o", "--out", type=Path, default=Path("plan.npz"), help="plan file (default plan.npz)")
    t.add_argument("--json", action="store_true", help="print the plan's summary as JSON")
    t.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    t.set_defaults(run=_transfer)


def _transfer(args: argparse.Namespace) -> int:
    import numpy as np

    from electrograsp.electrostatics import BakeParams, charge
    from electrograsp.objects import named
    from electrograsp.transfer import encode_demonstration, plan_transfer, profile, standing_frame

    from .session import load_session

    session = load_session(args.session)
    demo = session.demonstration()
    prof = profile(args.profile, T=args.steps)
    bake = BakeParams(resolution=args.resolution)
    with bake_progress(args.quiet, desc="bake") as progress:
        own = charge(session.object_mesh).bake(params=bake, progress=progress)
    human, _ = encode_demonstration(demo, own, prof.T + 1)
    if args.object is None:
        field, mesh, target = own, session.object_mesh, session.object_name
    else:
        mesh = named(args.object)
        with bake_progress(args.quiet, desc=f"bake {args.object}") as progress:
            field = charge(mesh).bake(params=bake, progress=progress)
        target = args.object
    # The other object stands where the demonstrated one stood: the demonstration's positions move into its frame.
    target_from_demo = standing_frame(session.object_mesh.bounds, mesh.bounds)
    plan = plan_transfer(demo, args.robot, field, prof, object_mesh=mesh, human=human.moved(target_from_demo),
                         target=target, world_from_object=demo.world_from_object @ np.linalg.inv(target_from_demo))
    plan.save(args.out)
    summary = {"plan": str(args.out), **plan.summary()}
    if args.json:
        emit_json(summary)
    else:
        print(f"plan {args.out}: {plan.robot} grasps {target} ({prof.name}); final (u, v) error median "
              f"{summary['final_uv_error_median_rad']:.3f} rad; {plan.aico['iterations']} sweeps "
              f"({plan.aico['stop_reason']}); smoothed duration {summary['duration_s']:.2f} s")
    return 0
