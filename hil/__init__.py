"""Hardware in the loop: stream a smoothed plan to the LWR4 over FRI (UDP) and to the hands over CAN.

Subpackages (imported lazily):

- :mod:`hil.fri`: the LWR4's Fast Research Interface: packet codec, our remote (controller side) and a
  mock KRC (robot side) that behaves like the real one.
- :mod:`hil.can`: the hands' buses through python-can: the Schunk SDH's ASCII protocol tunnelled over CAN
  (driver and mock hand) and CiA 402 drives through canopen (stand-ins for the Shadow and Metamorphic
  hands).
- :mod:`hil.safety`: limits, step bounds, watchdog and e-stop between the plan and the wire.
- :mod:`hil.runner`: the dry run that ties them together, with recording and replay.

``hil`` depends on :mod:`electrograsp`; the core never imports ``hil``. Mocks are the default backends.
"""

from __future__ import annotations

import importlib
from typing import Any

_SUBMODULES = ("can", "fri", "runner", "safety")

__all__ = list(_SUBMODULES)


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
