"""Regenerate the bundled sample captures and sessions in ``eg/data/`` (``make data``).

For each scripted grasp (:mod:`capture.synth`): a synthetic capture in the real formats in
``captures/<grasp>/`` (Liberty binary log, stylus calibration points, and for the spray bottle six
Kinect depth views as TUM PNGs), then the session ingested from it in ``sessions/<grasp>/`` (the spray
bottle's object reconstructed from its depth views; the others use the library's mesh placed where the
capture put it, as a user with a CAD model would). Seeded: the same code writes the same files.
"""

from __future__ import annotations

import argparse
import logging
import shutil
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: grasp -> depth views (0: markers only; the object then comes from the library).
GRASPS = {"spray_bottle": 6, "soda_can": 0, "sphere_two_finger": 0, "sphere_three_finger": 0}
SEED = 2026


def build(grasp: str, views: int, out: Path) -> Path:
    from capture.ingest import ingest
    from capture.session import save_session
    from capture.synth import SynthParams, synth_capture
    from electrograsp.objects import named

    params = SynthParams(grasp=grasp, views=max(views, 1), seed=SEED)
    cap = out / "captures" / grasp
    shutil.rmtree(cap, ignore_errors=True)
    synth_capture(cap, params, depth=views > 0)
    spec_object = __import__("capture._grasps", fromlist=["GRASPS"]).GRASPS[grasp].object
    if views > 0:
        session = ingest(cap / "liberty.bin", cap / "kinect", object_name=spec_object)
    else:
        truth = np.load(cap / "truth.npz")
        mesh = named(spec_object)
        mesh.apply_transform(truth["world_from_object"])
        session = ingest(cap / "liberty.bin", None, object_mesh=mesh, object_name=spec_object)
    return save_session(session, out / "sessions" / grasp, overwrite=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--out", type=Path, default=HERE, help="data folder (default eg/data)")
    parser.add_argument("--only", nargs="*", default=None, help="grasps to rebuild (default all)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    for grasp, views in GRASPS.items():
        if args.only and grasp not in args.only:
            continue
        path = build(grasp, views, args.out)
        print(f"{grasp}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
