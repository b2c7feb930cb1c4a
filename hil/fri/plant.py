"""A servo model of the arm's joint drives: measured positions lag the setpoint like a real position loop.

::

    from hil.fri.plant import PlantConfig, ServoPlant

    arm = ServoPlant(PlantConfig(order=2, frequency_hz=8.0), q0=home, cycle_s=0.001)
    arm.step(setpoint)          # one cycle: (n,) [rad] in, measured (n,) [rad] out
    arm.position, arm.velocity  # (n,) [rad], [rad/s]
    arm.brake()                 # brakes engage: the joints stop where they are

Per joint, independently, with the same parameters:

- ``order=1``: ``q' = (u - q) / tau``, ``tau = 1 / (2 pi f)``: a first-order lag, steady-state tracking
  error ``v tau`` at constant velocity ``v``;
- ``order=2`` (default): ``q'' = w^2 (u - q) - 2 zeta w q'``, ``w = 2 pi f``: a damped position loop,
  steady-state tracking error ``2 zeta v / w`` at constant velocity, no overshoot for ``zeta >= 1``.

Discretised exactly for a setpoint held over each cycle (zero-order hold: the matrix exponential of the
continuous system, computed once), so the model is stable at any cycle. The default 8 Hz, critically
damped, lags by 2 zeta / w = 40 ms: an assumption in the range of a stiff industrial position loop (the
LWR4's joint position controller bandwidth is not published in our sources).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.linalg import expm

from electrograsp.errors import ConfigError, InvalidInputError

__all__ = ["DEFAULT_FREQUENCY_HZ", "PlantConfig", "ServoPlant"]

#: Default bandwidth [Hz] of the joint position loop.
DEFAULT_FREQUENCY_HZ = 8.0


@dataclass(frozen=True)
class PlantConfig:
    """Joint drive model: the same for every joint."""

    order: Literal[1, 2] = 2  # 1: first-order lag; 2: damped second-order position loop
    frequency_hz: float = DEFAULT_FREQUENCY_HZ  # [Hz] bandwidth: 1 / (2 pi tau) or natural frequency w / (2 pi)
    damping: float = 1.0  # zeta of the second-order loop (1: critically damped); unused for order 1

    def __post_init__(self) -> None:
        if self.order not in (1, 2):
            raise ConfigError(f"PlantConfig.order must be 1 or 2, got {self.order!r}")
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            raise ConfigError(f"PlantConfig.frequency_hz must be finite and > 0, got {self.frequency_hz!r}")
        if not (math.isfinite(self.damping) and self.damping > 0):
            raise ConfigError(f"PlantConfig.damping must be finite and > 0, got {self.damping!r}")

    @property
    def lag_s(self) -> float:
        """Steady-state delay [s] of the measured position behind a constant-velocity setpoint."""
        w = 2 * math.pi * self.frequency_hz
        return 1 / w if self.order == 1 else 2 * self.damping / w


class ServoPlant:
    """Joint positions driven by a setpoint through :class:`PlantConfig`'s lag, stepped once per cycle."""

    def __init__(self, config: PlantConfig, q0, cycle_s: float) -> None:
        q0 = np.array(q0, dtype=float)
        if q0.ndim != 1 or not np.isfinite(q0).all():
            raise InvalidInputError(f"q0 must be a finite (n,) vector [rad], got {q0!r}")
        if not (math.isfinite(cycle_s) and cycle_s > 0):
            raise ConfigError(f"cycle_s must be finite and > 0 [s], got {cycle_s!r}")
        self.config = config
        self.cycle_s = float(cycle_s)
        self.position = q0
        self.velocity = np.zeros_like(q0)
        w = 2 * math.pi * config.frequency_hz
        if config.order == 1:
            a = np.array([[-w, 0.0], [0.0, 0.0]])
            b = np.array([w, 0.0])
        else:
            a = np.array([[0.0, 1.0], [-w * w, -2 * config.damping * w]])
            b = np.array([0.0, w * w])
        aug = np.zeros((3, 3))
        aug[:2, :2] = a
        aug[:2, 2] = b
        m = expm(aug * self.cycle_s)
        self._ad = m[:2, :2]
        self._bd = m[:2, 2]

    def step(self, setpoint) -> np.ndarray:
        """Advance one cycle with ``setpoint (n,)`` [rad] held; returns the new measured positions (n,)."""
        u = np.asarray(setpoint, dtype=float)
        q, v = self.position, self.velocity
        ad, bd = self._ad, self._bd
        if self.config.order == 1:
            q_new = ad[0, 0] * q + bd[0] * u
            self.velocity = (q_new - q) / self.cycle_s
        else:
            q_new = ad[0, 0] * q + ad[0, 1] * v + bd[0] * u
            self.velocity = ad[1, 0] * q + ad[1, 1] * v + bd[1] * u
        self.position = q_new
        return q_new

    def brake(self) -> None:
        """The brakes engage: every joint stops at its current position."""
        self.velocity = np.zeros_like(self.velocity)
