"""Capture: a human demonstration digitised from Polhemus Liberty marker logs and Kinect depth frames.

Modules (imported lazily, so ``import capture`` is cheap):

- :mod:`capture.polhemus`: read and write Liberty logs (binary ``LY`` records and ASCII), with their faults.
- :mod:`capture.kinect`: depth frames (raw 11-bit disparity, TUM 16-bit PNG) to point clouds, the Kinect
  noise model, TUM listings and ground truth.
- :mod:`capture.pointcloud`: PLY and PCD (ascii, binary, binary_compressed) read and write.
- :mod:`capture.depth_render`: depth frames of meshes rendered by PyBullet's camera (synthetic data, tests).
- :mod:`capture.fusion`: the object from several depth views (table removal, registration, TSDF,
  marching cubes, simplification).
- :mod:`capture.hand`: tracker-to-world calibration and the ``human_hand`` fit to the markers.
- :mod:`capture.session`: a digitised session on disk (load, save, validate).
- :mod:`capture.ingest`: raw files (Liberty log, depth folder, calibration points) to a session.
- :mod:`capture.synth`: realistic synthetic sessions (scripted grasps, real-format logs and depth).

``capture`` depends on :mod:`electrograsp`; the core never imports ``capture``.
"""

from __future__ import annotations

import importlib
from typing import Any

_SUBMODULES = ("depth_render", "fusion", "hand", "ingest", "kinect", "pointcloud", "polhemus", "session", "synth")

__all__ = list(_SUBMODULES)


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
