"""Tasks for AICO: a task map (phi and its Jacobian for a batch of configurations), a precision rho and a
target y, per time step or at the last step only.

A task map is any object with ``evaluate(q) -> (phi (k, m), J (k, m, n))`` for ``q (k, n)``; the
:class:`TaskMap` base class adds the dimension, a name and a residual hook for maps whose error is not
a plain difference (angles wrap: see :meth:`TaskMap.residual`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

__all__ = ["LinearMap", "PostureMap", "Task", "TaskMap"]


class TaskMap(ABC):
    """phi: R^n -> R^m, evaluated for a batch of configurations."""

    #: Output dimension m.
    dim: int = 0
    name: str = "task"

    @abstractmethod
    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi (k, m) and J (k, m, n) at ``q (k, n)``."""

    def residual(self, phi: np.ndarray, target: np.ndarray) -> np.ndarray:
        """phi - y (k, m); override for maps with wrapped components (angles)."""
        return phi - target


class LinearMap(TaskMap):
    """phi(q) = A q + b: with it AICO's fixed point is the LQR optimum (the tests' oracle)."""

    def __init__(self, a: np.ndarray, b: np.ndarray | None = None, name: str = "linear") -> None:
        self.a = np.atleast_2d(np.asarray(a, dtype=float))
        self.b = np.zeros(len(self.a)) if b is None else np.asarray(b, dtype=float)
        self.dim = len(self.a)
        self.name = name

    def evaluate(self, q):
        q = np.atleast_2d(q)
        return q @ self.a.T + self.b, np.broadcast_to(self.a, (len(q), *self.a.shape)).copy()


class PostureMap(LinearMap):
    """phi(q) = q: pulls towards a posture (target) with a per-joint precision."""

    def __init__(self, n: int, name: str = "posture") -> None:
        super().__init__(np.eye(n), name=name)


@dataclass(frozen=True)
class Task:
    """A task map with its precision ``rho`` (scalar or (T+1,)) and ``target`` ((m,) or (T+1, m)).

    The cost is sum_t rho_t |residual(phi(q_t), y_t)|^2; ``final_only`` sets rho to zero before T.
    """

    map: TaskMap
    rho: float | np.ndarray
    target: np.ndarray
    final_only: bool = False
    name: str = ""

    def schedule(self, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """rho (T+1,) and targets (T+1, m) for ``steps`` = T + 1 time slices."""
        rho = np.asarray(self.rho, dtype=float)
        if rho.ndim == 0:
            rho = np.full(steps, float(rho))
        elif rho.shape != (steps,):
            raise InvalidInputError(f"task {self.label}: rho must be a scalar or have shape ({steps},), "
                                    f"got {np.shape(self.rho)}")
        else:
            rho = rho.copy()
        if (rho < 0).any() or not np.isfinite(rho).all():
            raise InvalidInputError(f"task {self.label}: rho must be finite and >= 0")
        if self.final_only:
            rho[:-1] = 0.0
        y = np.asarray(self.target, dtype=float)
        # A duck-typed map (only ``evaluate``) takes its dimension from the target.
        m = getattr(self.map, "dim", None) or (y.shape[-1] if y.ndim else 1)
        if y.shape == (m,):
            y = np.broadcast_to(y, (steps, m)).copy()
        if y.shape != (steps, m):
            raise InvalidInputError(f"task {self.label}: target must have shape ({m},) or ({steps}, {m}), "
                                    f"got {np.shape(self.target)}")
        return rho, y

    def residual(self, phi: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The map's residual hook if it has one, else phi - y."""
        hook = getattr(self.map, "residual", None)
        return hook(phi, target) if hook is not None else phi - target

    @property
    def label(self) -> str:
        return self.name or getattr(self.map, "name", type(self.map).__name__)
