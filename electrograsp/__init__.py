"""electrograsp: transferable reach-and-grasp motion through electrostatic representations.

Charge an object as a conductor at 1 V and use its field: electric coordinates (u, v, phi) that
parametrise the space around it, flux through a hand-shaped surface as a measure of coverage, and
(next) AICO planning in those spaces to transfer grasps between hands and objects.

Subpackages are imported on first use, so ``import electrograsp`` stays cheap::

    import electrograsp
    f = electrograsp.charge("spray_bottle")       # electrograsp.electrostatics.charge
    electrograsp.objects.available()
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

if TYPE_CHECKING:  # pragma: no cover
    from . import electrostatics, errors, grasp, kinematics, objects, planning, render, robots, sim
    from .electrostatics import charge
    from .errors import ElectrograspError

__all__ = ["ElectrograspError", "__version__", "charge", "electrostatics", "errors", "grasp", "kinematics", "objects",
           "planning", "render", "robots", "sim", "transfer"]

#: Subpackages and modules loaded on first attribute access.
_SUBMODULES = ("electrostatics", "errors", "grasp", "kinematics", "objects", "planning", "render", "robots", "sim",
               "transfer")
#: Re-exported names: name -> module that defines it.
_REEXPORTS = {"charge": "electrostatics", "ElectrograspError": "errors"}


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    if name in _REEXPORTS:
        return getattr(importlib.import_module(f".{_REEXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'electrograsp' has no attribute {name!r}; public names: {', '.join(__all__)}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
