"""Transfer experiment: every experiment and both baselines: the report make demo writes.

Plans each bundled demonstration (eg/data/sessions) for the robot with the electrostatic transfer and,
for comparison, the fingertip-position and joint-to-joint mappings; verifies every plan in PyBullet
(close, lift, hold, shake) over perturbed object poses; writes report.md and report.json (every number
from this run) and, for seed 0 of each experiment, frames and an MP4 under runs/.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _experiments as X  # noqa: E402 - eg/ is not a package


def main(argv=None) -> int:
    # quick (CI): the first experiment only; eg/02_three_hands.py's quick run plans the first two already
    return X.example_main(argv, X.EXPERIMENTS, __doc__, name="06_report", quick_experiments=1)


if __name__ == "__main__":
    sys.exit(main())
