"""Grasp quality for point contacts with Coulomb friction: force closure, the Ferrari-Canny epsilon,
and a smooth measure of the same sign for the planner.

::

    from electrograsp.grasp import epsilon, force_closure, smooth_quality_and_gradient
    epsilon(points, normals, mu=0.5)                     # > 0 iff force closure (a signed distance)
    force_closure(points, normals, mu=0.5)               # by linear programming, no hull
    q, dq = smooth_quality_and_gradient(points, normals, mu=0.5)   # smooth; q > 0 only if force closure

Conventions (contacts ``(k, 3)`` [m], normals INTO the object, cone edges with unit normal component,
torques about the contacts' mean divided by their largest distance from it, tangent frames fixed in a
grasp frame so every quality is invariant under rigid motions) are in :mod:`.wrenches`.
"""

from .quality import epsilon, epsilon_planar, force_closure
from .smooth_measure import (
    DEFAULT_TEMPERATURE,
    SmoothQuality,
    smooth_quality,
    smooth_quality_and_gradient,
    smooth_quality_warm,
)
from .wrenches import wrench_basis

__all__ = [
    "DEFAULT_TEMPERATURE",
    "SmoothQuality",
    "epsilon",
    "epsilon_planar",
    "force_closure",
    "smooth_quality",
    "smooth_quality_and_gradient",
    "smooth_quality_warm",
    "wrench_basis",
]
