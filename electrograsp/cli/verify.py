"""``electrograsp verify PLAN``: execute a transfer plan in a headless PyBullet world and judge the grasp.

The plan file (``electrograsp transfer``) carries the robot, the grasped object's mesh and pose and the
smoothed trajectory; the world puts the table under the object and the robot's base where the plan
placed it. Close, lift, hold and shake follow :mod:`electrograsp.sim.verify`.

    electrograsp verify plan.npz --json
    electrograsp verify plan.npz --render out/run    # frames and an MP4 from a fixed camera
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InvalidInputError
from ._common import emit_json

__all__ = ["add_parser", "run"]

#: The smoothed plan (1 ms samples) goes to the simulator every this many samples.
DECIMATE = 4


def add_parser(sub, common: argparse.ArgumentParser) -> None:
    """Register ``verify`` on the ``electrograsp`` subparsers ``sub``."""
    p = sub.add_parser("verify", parents=[common], help="check a transfer plan in PyBullet (lift and shake)",
                       description="Execute a plan (electrograsp transfer) in a headless PyBullet world: close, "
                                   "lift, hold, shake; success if the object stays within 2 cm and 20 deg of the "
                                   "palm with contact kept.")
    p.add_argument("plan", type=Path, help="plan.npz written by electrograsp transfer")
    p.add_argument("--render", type=Path, default=None, metavar="DIR", help="write frames and an MP4 here")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from .. import robots
    from ..sim.verify import VerifyParams, verify_grasp
    from ..transfer import load_plan

    plan = load_plan(args.plan)
    if plan.smooth_q is None or plan.object_mesh is None or plan.world_from_object is None:
        raise InvalidInputError(f"{args.plan} has no smoothed trajectory or no object: write it with "
                                "electrograsp transfer (which stores both)")
    model = robots.load(plan.robot)
    params = VerifyParams(render=True, video=True) if args.render else VerifyParams()
    dt = float(plan.smooth_t[1] - plan.smooth_t[0]) * DECIMATE
    res = verify_grasp(model, plan.smooth_q[::DECIMATE], dt, plan.object_mesh, plan.world_from_object,
                       plan.base_in_world(), params=params, out_dir=args.render, close_direction=plan.close_direction)
    out = {"plan": str(args.plan), "robot": plan.robot, "target": plan.target, **res.to_dict()}
    if args.json:
        emit_json(out)
    else:
        print(f"{args.plan}: {'success' if res.success else 'failure'} ({res.reason})"
              + (f"\n  {res.diagnosis}" if res.diagnosis else ""))
    return 0 if res.success else 1
