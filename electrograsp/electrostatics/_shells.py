"""Far-field shells: nested look-up boxes around a baked grid, for planning-mode look-ups outside it.

Outside the grid box a planner's look-up used to sum the point charges and trace the multipole
field's line out point by point (about 40 us a point, seven times that with the finite-difference
Jacobian): the early reach, where the hand is far from the object, paid for a third of a plan's time.
Shell k is a box 2^k times the grid box about its centre, with ``SHELL_RESOLUTION`` nodes per axis,
so its spacing grows with the distance from the object and a trilinear look-up keeps about the same
relative error in every shell (measured around a sphere, the same in each: phi median 1e-4, max 2e-3;
directions 1.5e-4 rad). Its nodes hold the planning-mode values the look-up had before the shell existed
(the grid inside the grid box, the inner shells, the multipole field beyond), so a look-up crossing a
shell's face changes by no more than the outer shell's interpolation error there (~1e-3 in phi). A shell
is built the first time a look-up lands in it (1-2 s on one core) and kept with the field, or read from the bake's
cache entry (:func:`.bake.bake` builds them all before it writes one); beyond the last shell the per-point
evaluation stays.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["SHELL_LEVELS", "SHELL_RESOLUTION", "Shell", "build_shell", "shell_frame", "shell_from_values"]

#: Number of nested shells (the last spans 2^SHELL_LEVELS grid boxes; beyond it, per-point evaluation).
SHELL_LEVELS = 3
#: Nodes per axis of each shell (odd: the grid box's centre is a node).
SHELL_RESOLUTION = 33


@dataclass(frozen=True)
class Shell:
    """One shell's node grid: ``origin (3,)`` [m], ``inv_h (3,)`` [1/m], ``shape (3,)`` nodes,
    ``phie (nx, ny, nz, 4)`` [V, V/m] phi and E, ``dirs (nx, ny, nz, 3)`` unit far directions,
    ``flags`` (no node is flagged) and ``near`` (no cell falls back) in :func:`._grid.lookup`'s layout."""

    level: int  # 1 = the innermost shell
    origin: np.ndarray
    inv_h: np.ndarray
    shape: np.ndarray
    phie: np.ndarray
    dirs: np.ndarray
    flags: np.ndarray
    near: np.ndarray

    def lookup_args(self) -> tuple:
        return self.origin, self.inv_h, self.shape, self.phie, self.dirs, self.flags, self.near


Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def shell_frame(bounds: np.ndarray, level: int, resolution: int = SHELL_RESOLUTION) -> tuple[np.ndarray, np.ndarray]:
    """Shell ``level``'s first node ``origin (3,)`` [m] and node ``spacing (3,)`` [m] around the grid box
    ``bounds (2, 3)`` [m]."""
    centre = bounds.mean(axis=0)
    half = 0.5 * (bounds[1] - bounds[0]) * 2.0**level
    return centre - half, 2.0 * half / (resolution - 1)


def shell_from_values(level: int, origin: np.ndarray, spacing: np.ndarray, phie: np.ndarray,
                      dirs: np.ndarray) -> Shell:
    """A shell from its node values ``phie (n, n, n, 4)`` [V, V/m] and ``dirs (n, n, n, 3)`` (as built, or as
    persisted with the bake)."""
    n = phie.shape[0]
    return Shell(level, np.asarray(origin, np.float64), 1.0 / np.asarray(spacing, np.float64),
                 np.full(3, n, dtype=np.int64), np.ascontiguousarray(phie, np.float64),
                 np.ascontiguousarray(dirs, np.float64), np.zeros((n, n, n), dtype=np.bool_),
                 np.zeros((n - 1, n - 1, n - 1), dtype=np.bool_))


def build_shell(bounds: np.ndarray, level: int, evaluate: Evaluate, resolution: int = SHELL_RESOLUTION) -> Shell:
    """Shell ``level`` around the grid box ``bounds (2, 3)`` [m]; ``evaluate(nodes (n, 3))`` returns
    phi (n,), E (n, 3) and unit far directions (n, 3) as the look-up gives them without this shell."""
    origin, spacing = shell_frame(bounds, level, resolution)
    axes = [origin[i] + spacing[i] * np.arange(resolution) for i in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    phi, field, dirs = evaluate(nodes)
    n = resolution
    return shell_from_values(level, origin, spacing, np.column_stack([phi, field]).reshape(n, n, n, 4),
                             dirs.reshape(n, n, n, 3))
