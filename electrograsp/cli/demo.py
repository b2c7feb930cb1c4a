"""``electrograsp demo``: the main job on bundled data, headless; results in ``-o`` (default ``out/``).

Two examples of the source checkout (``eg/`` next to the package): ``eg/01_charge_and_field.py`` (charge
the spray bottle, bake its field, draw it, check the bake against exact evaluation) into ``out/field``,
then ``eg/06_report.py``: every transfer experiment of the paper on the bundled sessions (three hands on
the spray bottle, bottle to can, sphere styles, obstacle), with the two baselines, verified in PyBullet,
into ``out/report.md`` and ``out/report.json``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from ..errors import ElectrograspError
from ._common import add_cache_options, bake_progress, cache_setting

__all__ = ["EXAMPLE", "add_parser", "example_path", "load_example", "run"]

#: The example the demo runs, relative to the repository root.
EXAMPLE = Path("eg") / "01_charge_and_field.py"


def add_parser(sub, common: argparse.ArgumentParser) -> None:
    """Register ``demo`` on the ``electrograsp`` subparsers ``sub``."""
    p = sub.add_parser("demo", parents=[common], help="run the main job on bundled data; results in out/",
                       description="Charge the spray bottle, bake its field and draw it "
                                   f"({EXAMPLE}, into OUT/field), then run every transfer experiment on the "
                                   "bundled sessions with both baselines, verified in PyBullet (eg/06_report.py): "
                                   "OUT/report.md and OUT/report.json, frames and videos in OUT/runs.")
    p.add_argument("-o", "--out", type=Path, default=Path("out"), help="output folder (default out/)")
    p.add_argument("--quick", action="store_true", help="coarse settings (as CI runs it)")
    p.add_argument("--resolution", type=int, default=None, metavar="N",
                   help="bake grid nodes per axis (default 64, 24 with --quick)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_cache_options(p)
    p.set_defaults(run=run)


def example_path() -> Path:
    """The demo's example script in the source checkout; ElectrograspError if it is not there."""
    path = Path(__file__).resolve().parents[2] / EXAMPLE
    if not path.is_file():
        raise ElectrograspError(f"electrograsp demo runs {EXAMPLE} of a source checkout, but {path} does not "
                                "exist; run it from a clone of the repository (make demo)")
    return path


def load_example(path: Path) -> ModuleType:
    """Import an example script by path (registered in sys.modules under ``eg_<stem>``)."""
    name = "eg_" + path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ElectrograspError(f"cannot import the example {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


#: The experiments example (all experiments, both baselines, the report).
REPORT_EXAMPLE = Path("eg") / "06_report.py"


def run(args: argparse.Namespace) -> int:
    """``demo``: the field example into ``out/field``, then every transfer experiment and the report into
    ``out`` (``report.md``, ``report.json``, ``runs/``)."""
    example = load_example(example_path())
    settings = example.QUICK if args.quick else example.FULL
    if args.resolution is not None:
        settings = settings._replace(resolution=args.resolution)
    _say(f"1/2 charge the spray bottle and bake its field -> {args.out / 'field'}")
    with bake_progress(quiet=args.quiet, desc="bake") as progress:
        example.run(args.out / "field", settings, cache=cache_setting(args), progress=progress, say=_say)
    report = load_example(example_path().parent / REPORT_EXAMPLE.name)
    _say(f"2/2 transfer experiments (electrostatic transfer and two baselines, verified in PyBullet) -> {args.out}")
    argv = ["-o", str(args.out)] + (["--quick"] if args.quick else [])
    return int(report.main(argv) or 0)


def _say(message: str) -> None:
    from tqdm import tqdm

    tqdm.write(message, file=sys.stdout)
