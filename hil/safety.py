"""The safety layer between a plan and the wire: limits, a step bound, watchdogs and an e-stop, each ending in a
safe hold, never a jump.

::

    from hil.safety import SafetyLayer, SafetyLimits, WatchdogConfig

    safety = SafetyLayer(SafetyLimits.from_model(robots.load("kuka_lwr4"), cycle_s=0.001))
    safety.reset(measured_setpoint, t=0.0)          # the robot at rest here
    for k, q in enumerate(plan):                    # every cycle
        safety.exchange(t, missed=0)                # the peer answered (missed: cycles lost since)
        cmd = safety.filter(q, t)                   # what goes on the wire
    safety.estop("operator")                        # any time, from any thread
    safety.events                                   # [SafetyEvent(t, kind, joint, value, limit, message)]
    safety.holding, safety.stopped

Generic over n joints and any cycle, for the arm over FRI and the hands over CAN alike.

**Discrete limits.** The output sequence ``q_k`` at times ``t_k`` is judged by its divided differences:
``v_k = (q_k - q_{k-1}) / (t_k - t_{k-1})``, ``a_k = 2 (v_k - v_{k-1}) / (t_k - t_{k-2})``,
``j_k = 3 (a_k - a_{k-1}) / (t_k - t_{k-3})``: the velocity, acceleration and jerk that a drive (or the
KRC's interpolation check) sees. A trajectory that respects continuous limits respects these too (a
divided difference is a mean of the derivative), so a ruckig-smoothed plan within the limits passes
unchanged, at any sampling, with gaps (lost cycles) or not.

**Each command** is accepted when it is finite, within the position limits, moves at most ``max_step``
from the previous output (the per-cycle step bound, whatever the time step), keeps ``|v|``, ``|a|``,
``|j|`` within the limits, and leaves the joint able to stop within the limits: the braking envelope
of :func:`braking_extent` (the time-optimal jerk-limited stop from ``(v, a)``, plus a discretisation
margin) stays between the position limits and below the velocity limit. The last condition makes every
accepted state one from which the hold below is safe.

**Events** (:class:`EventKind`): a rejected command (``POSITION``, ``STEP``, ``VELOCITY``,
``ACCELERATION``, ``JERK``, ``BRAKING``, ``NON_FINITE``), the watchdog (``STALE_PLAN``: no fresh plan
sample - a ``None`` command or a ``plan_time`` older than ``stale_plan_s``; ``MISSED_ANSWERS``: too
many missed exchanges in a row or in the window; ``PEER_TIMEOUT``: the peer silent for
``peer_timeout_s``) and ``ESTOP``. Every event latches a **hold** until :meth:`SafetyLayer.reset`: the
output decelerates from the last accepted state to rest within the velocity, acceleration and jerk
limits (per joint, by the discrete time-optimal law of :func:`brake_step`), then holds that position.
The rejected command is never sent, so a hold never jumps.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import deque
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit

from electrograsp.errors import ConfigError, InvalidInputError

if TYPE_CHECKING:  # pragma: no cover
    from electrograsp.kinematics.model import RobotModel
    from electrograsp.planning.smooth import Limits

__all__ = [
    "BRAKE_MARGIN_ACCEL",
    "BRAKE_MARGIN_VELOCITY",
    "LIMIT_TOLERANCE",
    "STEP_BOUND_CYCLES",
    "EventKind",
    "SafetyEvent",
    "SafetyLayer",
    "SafetyLimits",
    "WatchdogConfig",
    "brake_step",
    "braking_extent",
]

log = logging.getLogger(__name__)

#: Relative tolerance of every limit check (float rounding of a plan that runs exactly at a limit).
LIMIT_TOLERANCE = 1e-6
#: Absolute part of the limit checks, in the limit's unit.
_ABS_TOLERANCE = 1e-12
#: Default per-cycle step bound, in cycles at the velocity limit: a plan may skip up to two lost cycles at
#: full speed; a larger jump is refused whatever time has passed.
STEP_BOUND_CYCLES = 3.0
#: Discretisation margin of the braking envelope: the discrete stop of :func:`brake_step` can travel up
#: to about 1.5 |v| h further than the continuous one (h the time step); the envelope adds
#: ``BRAKE_MARGIN_VELOCITY |v| h + BRAKE_MARGIN_ACCEL A h^2``.
BRAKE_MARGIN_VELOCITY = 2.0
#: See :data:`BRAKE_MARGIN_VELOCITY`.
BRAKE_MARGIN_ACCEL = 3.0


class EventKind(StrEnum):
    """Why the layer went to a hold."""

    POSITION = "position"  # a command beyond a joint's position limits
    STEP = "step"  # a command further than max_step from the previous output
    VELOCITY = "velocity"
    ACCELERATION = "acceleration"
    JERK = "jerk"
    BRAKING = "braking"  # a command from which the joint could not stop within its limits
    NON_FINITE = "non_finite"  # NaN or inf in a command
    STALE_PLAN = "stale_plan"  # no fresh plan sample
    MISSED_ANSWERS = "missed_answers"  # too many missed exchanges with the peer
    PEER_TIMEOUT = "peer_timeout"  # the peer silent for too long
    ESTOP = "estop"


class SafetyEvent(NamedTuple):
    """One event: when, what, which joint (-1 for none), the offending value and its limit."""

    t: float  # [s] time of the filter call or report that raised it
    kind: EventKind
    joint: int  # index of the joint, -1 when the event concerns no joint
    value: float  # offending value in the limit's unit (nan when not applicable)
    limit: float  # the limit it broke (nan when not applicable)
    message: str


def _vector(name: str, value, n: int | None = None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"SafetyLimits.{name} must be an array of numbers, got {value!r}") from exc
    if arr.ndim != 1 or arr.size == 0 or (n is not None and arr.size != n):
        raise ConfigError(f"SafetyLimits.{name} must have shape ({n if n else 'n'},), got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class SafetyLimits:
    """Per-joint limits of the safety layer; arrays ``(n,)``."""

    lower: np.ndarray  # [rad] lowest position of each joint
    upper: np.ndarray  # [rad] highest position
    velocity: np.ndarray  # [rad/s] largest |v| (divided difference, see the module docstring)
    acceleration: np.ndarray  # [rad/s^2] largest |a|
    jerk: np.ndarray  # [rad/s^3] largest |j|
    max_step: np.ndarray  # [rad] largest change of the output from one call to the next
    cycle_s: float  # [s] nominal cycle (the reset's virtual history, the braking margin)
    names: tuple[str, ...] = ()  # joint names for messages

    def __post_init__(self) -> None:
        lower = _vector("lower", self.lower)
        n = lower.size
        values = {"lower": lower}
        for name in ("upper", "velocity", "acceleration", "jerk", "max_step"):
            values[name] = _vector(name, getattr(self, name), n)
        for name, arr in values.items():
            object.__setattr__(self, name, arr)
        if np.isnan(self.lower).any() or np.isnan(self.upper).any() or not (self.lower <= self.upper).all():
            raise ConfigError(f"SafetyLimits need lower <= upper, got {self.lower.tolist()} / {self.upper.tolist()}")
        for name in ("velocity", "acceleration", "jerk", "max_step"):
            arr = values[name]
            if not (np.isfinite(arr) & (arr > 0)).all():
                raise ConfigError(f"SafetyLimits.{name} must be finite and > 0, got {arr.tolist()}")
        if not (isinstance(self.cycle_s, int | float) and math.isfinite(self.cycle_s) and self.cycle_s > 0):
            raise ConfigError(f"SafetyLimits.cycle_s must be finite and > 0 [s], got {self.cycle_s!r}")
        names = tuple(str(s) for s in self.names)
        if names and len(names) != n:
            raise ConfigError(f"SafetyLimits.names has {len(names)} names for {n} joints")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "cycle_s", float(self.cycle_s))

    @property
    def dof(self) -> int:
        return self.lower.size

    def joint_name(self, j: int) -> str:
        return self.names[j] if self.names else f"joint {j}"

    @classmethod
    def from_limits(cls, limits: Limits, cycle_s: float, *, max_step=None) -> SafetyLimits:
        """From :class:`electrograsp.planning.smooth.Limits`; ``max_step`` [rad] defaults to
        :data:`STEP_BOUND_CYCLES` cycles at the velocity limit."""
        step = STEP_BOUND_CYCLES * limits.velocity * cycle_s if max_step is None else np.broadcast_to(
            np.asarray(max_step, dtype=float), limits.velocity.shape)
        return cls(lower=limits.lower, upper=limits.upper, velocity=limits.velocity,
                   acceleration=limits.acceleration, jerk=limits.jerk, max_step=step, cycle_s=cycle_s,
                   names=limits.names)

    @classmethod
    def from_model(cls, model: RobotModel, cycle_s: float, *, scale: float = 1.0, max_step=None) -> SafetyLimits:
        """The actuated joints' limits of ``model`` (``robot.yaml`` and URDF), velocity, acceleration and
        jerk times ``scale`` in (0, 1]."""
        from electrograsp.planning.smooth import Limits

        return cls.from_limits(Limits.from_model(model, scale=scale), cycle_s, max_step=max_step)


@dataclass(frozen=True)
class WatchdogConfig:
    """Watchdog thresholds; ``None`` disables one."""

    stale_plan_s: float | None = 0.05  # [s] largest age of the plan sample behind a command (plan_time)
    max_consecutive_missed: int | None = 5  # missed exchanges in a row that trip MISSED_ANSWERS
    max_missed_in_window: int | None = 20  # missed exchanges within the last `window` cycles that trip it
    window: int = 100  # cycles of the missed-exchange window
    peer_timeout_s: float | None = 0.1  # [s] longest silence of the peer (between exchange() reports; armed by
    # the first one)

    def __post_init__(self) -> None:
        for name in ("stale_plan_s", "peer_timeout_s"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"WatchdogConfig.{name} must be None or a duration > 0 [s], got {v!r}")
        for name in ("max_consecutive_missed", "max_missed_in_window"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and v >= 1):
                raise ConfigError(f"WatchdogConfig.{name} must be None or an integer >= 1, got {v!r}")
        if not (isinstance(self.window, int) and self.window >= 1):
            raise ConfigError(f"WatchdogConfig.window must be an integer >= 1, got {self.window!r}")


def braking_extent(v, a, acceleration, jerk) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The continuous time-optimal stop of each joint from velocity ``v`` and acceleration ``a`` (n,).

    Jerk ``+-jerk`` and ``|a| <= acceleration``: ramp the acceleration to ``-a_p`` against the motion,
    hold it (``a_p = acceleration`` when the stop is long enough), ramp back to 0 as the velocity reaches
    0. When the joint already decelerates so hard that it cannot reach zero velocity with zero
    acceleration (``a`` against ``v`` with ``a^2 / (2 jerk) > |v|``), it reverses and stops on the way
    back. Returns ``(forward, backward, peak)`` (n,): the largest displacement [rad] in the + and -
    directions from the current position during the stop (both >= 0) and the largest speed [rad/s].
    """
    v = np.asarray(v, dtype=float)
    a = np.asarray(a, dtype=float)
    big_a = np.asarray(acceleration, dtype=float)
    big_j = np.asarray(jerk, dtype=float)
    sig = np.where(v != 0, np.sign(v), np.where(a != 0, np.sign(a), 1.0))
    u = sig * v
    b = sig * a
    reverse = b < -np.sqrt(2 * big_j * u)

    def stop(u, b):
        e = u + b * b / (2 * big_j)
        ap = np.sqrt(big_j * e)
        t2 = np.where(ap > big_a, e / big_a - big_a / big_j, 0.0)
        ap = np.minimum(ap, big_a)
        t1 = (b + ap) / big_j
        t3 = ap / big_j
        x = u * t1 + b * t1 ** 2 / 2 - big_j * t1 ** 3 / 6
        v1 = u + b * t1 - big_j * t1 ** 2 / 2
        x = x + v1 * t2 - ap * t2 ** 2 / 2
        v2 = v1 - ap * t2
        x = x + v2 * t3 - ap * t3 ** 2 / 2 + big_j * t3 ** 3 / 6
        return x, np.where(b > 0, u + b * b / (2 * big_j), u)

    x_stop, peak_stop = stop(u, np.where(reverse, 0.0, b))
    t_up = np.where(reverse, -b / big_j, 0.0)  # ramp a up to 0: the velocity crosses zero on the way
    x_up = u * t_up + b * t_up ** 2 / 2 + big_j * t_up ** 3 / 6
    u_back = np.abs(u - b * b / (2 * big_j))
    x_back, _ = stop(np.where(reverse, u_back, 0.0), np.zeros_like(u))
    fwd = np.where(reverse, u * t_up, x_stop)
    back = np.where(reverse, np.maximum(0.0, x_back - x_up), 0.0)
    peak = np.where(reverse, np.maximum(u, u_back), peak_stop)
    return np.where(sig > 0, fwd, back), np.where(sig > 0, back, fwd), peak


def brake_step(v, a, h1: float, h2: float, h3: float, velocity, acceleration, jerk) -> tuple[np.ndarray, np.ndarray]:
    """One step of the discrete time-optimal stop: the next ``(v, a)`` (n,) from ``(v, a)``.

    ``h1, h2, h3`` are the divided-difference steps ``t_k - t_{k-1}``, ``(t_k - t_{k-2}) / 2``,
    ``(t_k - t_{k-3}) / 3``. The target acceleration follows the switching curve
    ``a = -sign(v) min(A, sqrt(2 J |v|))`` (along which the jerk is exactly J, so the joint arrives at rest
    with zero acceleration), or stops outright (``a = -v / h2``) when that is gentler and leaves room to
    return to zero acceleration next step. It is clipped to the jerk window ``a +- J h3`` and to
    ``+-A``, so the step never breaks the acceleration or jerk limit; the velocity limit holds for any
    state :func:`braking_extent` accepts (a last clip keeps it, at the expense of the jerk, otherwise).
    The position follows as ``q + v_new h1``.
    """
    big_a, big_j, big_v = acceleration, jerk, velocity
    a_curve = -np.sign(v) * np.minimum(big_a, np.sqrt(2 * big_j * np.abs(v)))
    a_stop = -v / h2
    gentle = np.abs(a_stop) <= np.minimum(np.abs(a_curve), big_j * h3)
    a_des = np.where(gentle, a_stop, a_curve)
    lo = np.maximum(a - big_j * h3, -big_a)
    hi = np.minimum(a + big_j * h3, big_a)
    a_new = np.clip(a_des, np.minimum(lo, hi), np.maximum(lo, hi))
    v_new = v + a_new * h2
    over = np.abs(v_new) > big_v
    if over.any():
        a_new = np.where(over, (np.sign(v_new) * big_v - v) / h2, a_new)
        v_new = np.where(over, np.sign(v_new) * big_v, v_new)
    return v_new, a_new


_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
#: Codes of the check kernel: 0 accepted, else the broken check.
_CHECK_KINDS = (None, EventKind.NON_FINITE, EventKind.POSITION, EventKind.STEP, EventKind.VELOCITY,
                EventKind.ACCELERATION, EventKind.JERK, EventKind.BRAKING, EventKind.BRAKING)


@njit(**_JIT)
def _stop1(u, b, big_a, big_j):
    """Scalar continuous stop from speed u >= 0 and acceleration b (no reversal): (distance, peak speed)."""
    e = u + b * b / (2 * big_j)
    ap = math.sqrt(big_j * e)
    t2 = 0.0
    if ap > big_a:
        t2 = e / big_a - big_a / big_j
        ap = big_a
    t1 = (b + ap) / big_j
    t3 = ap / big_j
    x = u * t1 + b * t1 * t1 / 2 - big_j * t1 ** 3 / 6
    v1 = u + b * t1 - big_j * t1 * t1 / 2
    x += v1 * t2 - ap * t2 * t2 / 2
    v2 = v1 - ap * t2
    x += v2 * t3 - ap * t3 * t3 / 2 + big_j * t3 ** 3 / 6
    return x, (u + b * b / (2 * big_j) if b > 0 else u)


@njit(**_JIT)
def _extent1(v, a, big_a, big_j):
    """Scalar :func:`braking_extent`: (forward, backward, peak)."""
    sig = 1.0
    if v < 0 or (v == 0 and a < 0):
        sig = -1.0
    u = sig * v
    b = sig * a
    if b < -math.sqrt(2 * big_j * u):
        t_up = -b / big_j
        x_up = u * t_up + b * t_up * t_up / 2 + big_j * t_up ** 3 / 6
        u_back = abs(u - b * b / (2 * big_j))
        x_back, _ = _stop1(u_back, 0.0, big_a, big_j)
        fwd = u * t_up
        back = max(0.0, x_back - x_up)
        peak = max(u, u_back)
    else:
        fwd, peak = _stop1(u, b, big_a, big_j)
        back = 0.0
    if sig > 0:
        return fwd, back, peak
    return back, fwd, peak


@njit(**_JIT)
def _check_kernel(q, q0, v0, a0, h1, h2, h3, lower, upper, vel, acc, jerk, max_step, cycle, rtol, atol,
                  margin_v, margin_a, v_out, a_out):
    """Checks of :meth:`SafetyLayer._check`, in order; fills v_out, a_out. Returns (code, joint, value, limit)."""
    n = q.size
    for j in range(n):
        if not math.isfinite(q[j]):
            return 1, j, q[j], math.nan
    for j in range(n):
        ptol = rtol * max(abs(lower[j]), abs(upper[j])) + atol
        if q[j] > upper[j] + ptol:
            return 2, j, q[j], upper[j]
        if q[j] < lower[j] - ptol:
            return 2, j, q[j], lower[j]
    for j in range(n):
        step = abs(q[j] - q0[j])
        if step > max_step[j] * (1 + rtol) + atol:
            return 3, j, step, max_step[j]
    for j in range(n):
        v_out[j] = (q[j] - q0[j]) / h1
        a_out[j] = (v_out[j] - v0[j]) / h2
    for j in range(n):
        if abs(v_out[j]) > vel[j] * (1 + rtol) + atol:
            return 4, j, v_out[j], vel[j]
    for j in range(n):
        if abs(a_out[j]) > acc[j] * (1 + rtol) + atol:
            return 5, j, a_out[j], acc[j]
    for j in range(n):
        jk = (a_out[j] - a0[j]) / h3
        if abs(jk) > jerk[j] * (1 + rtol) + atol:
            return 6, j, jk, jerk[j]
    h = max(h1, cycle)
    for j in range(n):
        fwd, back, peak = _extent1(v_out[j], a_out[j], acc[j], jerk[j])
        if peak > vel[j] * (1 + rtol) + atol:
            return 7, j, peak, vel[j]
        margin = margin_v * abs(v_out[j]) * h + margin_a * acc[j] * h * h
        ptol = rtol * max(abs(lower[j]), abs(upper[j])) + atol
        if q[j] + fwd + margin > upper[j] + ptol:
            return 8, j, q[j] + fwd + margin, upper[j]
        if q[j] - back - margin < lower[j] - ptol:
            return 8, j, q[j] - back - margin, lower[j]
    return 0, -1, 0.0, 0.0


class SafetyLayer:
    """Per-cycle filter of joint commands (see the module docstring). Thread-safe: :meth:`estop` and the
    reports may come from other threads than :meth:`filter`."""

    def __init__(self, limits: SafetyLimits, watchdog: WatchdogConfig | None = None, *,
                 position=None, t: float = 0.0) -> None:
        self.limits = limits
        self.watchdog = watchdog or WatchdogConfig()
        self.events: list[SafetyEvent] = []
        self._lock = threading.RLock()
        self._q: np.ndarray | None = None
        self._pending_estop: str | None = None
        self._warm_up()
        if position is not None:
            self.reset(position, t)

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) the check kernel for these limits' array types now, before a
        real-time loop needs it (a first call costs up to a second)."""
        lim = self.limits
        z = np.zeros(lim.dof)
        self._kernel(z, z, z, z, lim.cycle_s, lim.cycle_s, lim.cycle_s, np.zeros(lim.dof), np.zeros(lim.dof))

    def _kernel(self, q, q0, v0, a0, h1, h2, h3, v_out, a_out):
        lim = self.limits
        return _check_kernel(q, q0, v0, a0, h1, h2, h3, lim.lower, lim.upper, lim.velocity, lim.acceleration,
                             lim.jerk, lim.max_step, lim.cycle_s, LIMIT_TOLERANCE, _ABS_TOLERANCE,
                             BRAKE_MARGIN_VELOCITY, BRAKE_MARGIN_ACCEL, v_out, a_out)

    # ------------------------------------------------------------------ state
    def reset(self, position, t: float) -> None:
        """Start (again) at rest at ``position (n,)`` [rad] at time ``t`` [s]; clears a latched hold.

        The caller vouches that the joints are at rest there (the measured setpoint). Events are kept.
        """
        q = self._as_command(position, "position")
        if not np.isfinite(q).all():
            raise InvalidInputError(f"reset position must be finite, got {q.tolist()}")
        lim = self.limits
        tol = LIMIT_TOLERANCE * np.maximum(np.abs(lim.lower), np.abs(lim.upper)) + _ABS_TOLERANCE
        if ((q < lim.lower - tol) | (q > lim.upper + tol)).any():
            raise InvalidInputError(f"reset position {q.tolist()} is outside the joint limits")
        with self._lock:
            h = lim.cycle_s
            self._q = q.copy()
            self._v = np.zeros_like(q)
            self._a = np.zeros_like(q)
            self._t = (float(t), float(t) - h, float(t) - 2 * h)  # t_{k-1}, t_{k-2}, t_{k-3}: rest before
            self._holding = False
            self._stopped = False
            self._pending_estop = None
            self._last_peer: float | None = None  # armed by the first exchange()
            self._consecutive = 0
            self._window: deque[bool] = deque(maxlen=self.watchdog.window)
            self._missed_in_window = 0

    @property
    def position(self) -> np.ndarray:
        """The last output (n,) [rad]."""
        self._require_reset()
        return self._q.copy()

    @property
    def velocity(self) -> np.ndarray:
        """Divided-difference velocity (n,) [rad/s] of the last output."""
        self._require_reset()
        return self._v.copy()

    @property
    def acceleration(self) -> np.ndarray:
        self._require_reset()
        return self._a.copy()

    @property
    def holding(self) -> bool:
        """An event latched the hold (decelerating or stopped) until :meth:`reset`."""
        return self._q is not None and (self._holding or self._pending_estop is not None)

    @property
    def stopped(self) -> bool:
        """Holding and at rest: the output no longer changes."""
        return self._q is not None and self._holding and self._stopped

    @property
    def time(self) -> float:
        """Time [s] of the last output."""
        self._require_reset()
        return self._t[0]

    def _require_reset(self) -> None:
        if self._q is None:
            raise InvalidInputError("SafetyLayer has no state yet: call reset(position, t) with the measured "
                                    "position first")

    def _as_command(self, command, what: str = "command") -> np.ndarray:
        try:
            q = np.array(command, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{what} must be a vector of numbers, got {command!r}") from exc
        if q.shape != (self.limits.dof,):
            raise InvalidInputError(f"{what} must have shape ({self.limits.dof},), got {q.shape}")
        return q

    # ------------------------------------------------------------------ events
    def _event(self, t: float, kind: EventKind, joint: int = -1, value: float = math.nan, limit: float = math.nan,
               message: str = "") -> None:
        if self._holding and any(e.kind == kind for e in self.events):
            return  # one record per kind while holding
        name = self.limits.joint_name(joint) if joint >= 0 else ""
        text = message or f"{name}: {kind.value} {value:.6g} beyond its limit {limit:.6g}"
        ev = SafetyEvent(float(t), kind, int(joint), float(value), float(limit), text)
        self.events.append(ev)
        if not self._holding:
            log.warning("safety hold at t=%.4f s: %s", t, text)
        self._holding = True

    def hold_at(self, position, t: float, message: str = "") -> None:
        """The actuator is known to be at rest at ``position (n,)`` [rad] (it held through lost commands):
        hold there from ``t`` on, latched until :meth:`reset`, whatever the layer had planned."""
        q = self._as_command(position, "position")
        with self._lock:
            self._require_reset()
            if not self._holding:
                self._event(float(t), EventKind.MISSED_ANSWERS, message=message or "the peer held: holding there")
            lim = self.limits
            self._q, self._v, self._a = q.copy(), np.zeros_like(q), np.zeros_like(q)
            self._t = (float(t), float(t) - lim.cycle_s, float(t) - 2 * lim.cycle_s)
            self._holding = True
            self._stopped = True
            log.info("safety hold: re-based at rest at the peer's position at t=%.4f s", t)

    def trip(self, kind: EventKind, t: float, message: str = "") -> None:
        """Record an event found elsewhere (e.g. a hand that stopped answering) and latch the hold."""
        with self._lock:
            self._require_reset()
            self._event(float(t), EventKind(kind), message=message or f"{EventKind(kind).value} reported")

    def estop(self, reason: str = "e-stop", t: float | None = None) -> None:
        """Latch a hold now (from any thread); recorded as an ``ESTOP`` event at ``t`` (default: the next
        filter call's time)."""
        with self._lock:
            if t is not None and self._q is not None:
                self._event(t, EventKind.ESTOP, message=f"e-stop: {reason}")
            else:
                self._pending_estop = reason

    def exchange(self, t: float, missed: int = 0) -> None:
        """The peer answered at ``t`` [s], after ``missed`` missed exchanges (lost cycles) since the last.

        Feeds the ``MISSED_ANSWERS`` and ``PEER_TIMEOUT`` watchdogs.
        """
        if not (isinstance(missed, int | np.integer) and missed >= 0):
            raise InvalidInputError(f"missed must be an integer >= 0, got {missed!r}")
        with self._lock:
            self._require_reset()
            wd = self.watchdog
            self._last_peer = float(t) if self._last_peer is None else max(self._last_peer, float(t))
            self._consecutive = self._consecutive + int(missed) if missed else 0
            for flag in [True] * min(int(missed), wd.window) + [False]:
                if len(self._window) == self._window.maxlen and self._window[0]:
                    self._missed_in_window -= 1
                self._window.append(flag)
                self._missed_in_window += flag
            if wd.max_consecutive_missed is not None and self._consecutive >= wd.max_consecutive_missed:
                self._event(t, EventKind.MISSED_ANSWERS, value=self._consecutive, limit=wd.max_consecutive_missed,
                            message=f"{self._consecutive} exchanges missed in a row (limit "
                                    f"{wd.max_consecutive_missed})")
            if wd.max_missed_in_window is not None and self._missed_in_window >= wd.max_missed_in_window:
                self._event(t, EventKind.MISSED_ANSWERS, value=self._missed_in_window, limit=wd.max_missed_in_window,
                            message=f"{self._missed_in_window} exchanges missed in the last {wd.window} cycles "
                                    f"(limit {wd.max_missed_in_window})")

    # ------------------------------------------------------------------ the filter
    def filter(self, command, t: float, *, plan_time: float | None = None) -> np.ndarray:
        """The safe command (n,) [rad] for time ``t`` [s] given the plan's ``command (n,)`` (None: no fresh
        sample); ``plan_time`` [s] when the sample was produced (for the stale-plan watchdog).

        Returns ``command`` itself while it is accepted; after an event, the hold's deceleration and then
        its rest position. ``t`` must increase from call to call.
        """
        with self._lock:
            self._require_reset()
            t = float(t)
            t1, t2, t3 = self._t
            if not (math.isfinite(t) and t > t1):
                raise InvalidInputError(f"filter time must be finite and increase: got t={t!r} after {t1!r}")
            wd = self.watchdog
            if self._pending_estop is not None:
                reason, self._pending_estop = self._pending_estop, None
                self._event(t, EventKind.ESTOP, message=f"e-stop: {reason}")
            if (wd.peer_timeout_s is not None and self._last_peer is not None
                    and t - self._last_peer > wd.peer_timeout_s):
                self._event(t, EventKind.PEER_TIMEOUT, value=t - self._last_peer, limit=wd.peer_timeout_s,
                            message=f"peer silent for {t - self._last_peer:.3f} s (limit {wd.peer_timeout_s} s)")
            h1, h2, h3 = t - t1, (t - t2) / 2, (t - t3) / 3
            if not self._holding:
                if command is None:
                    self._event(t, EventKind.STALE_PLAN, message="no plan sample for this cycle")
                elif plan_time is not None and wd.stale_plan_s is not None and t - plan_time > wd.stale_plan_s:
                    self._event(t, EventKind.STALE_PLAN, value=t - plan_time, limit=wd.stale_plan_s,
                                message=f"plan sample {t - plan_time:.3f} s old (limit {wd.stale_plan_s} s)")
                else:
                    q = self._as_command(command)
                    accepted = self._check(q, t, h1, h2, h3)
                    if accepted is not None:
                        v, a = accepted
                        self._advance(q, v, a, t)
                        return q.copy()
            return self._hold_step(t, h1, h2, h3)

    def _advance(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, t: float) -> None:
        self._q, self._v, self._a = q, v, a
        self._t = (t, self._t[0], self._t[1])

    def _check(self, q: np.ndarray, t: float, h1: float, h2: float, h3: float):
        """(v, a) of an acceptable command, else None after recording the first broken limit."""
        lim = self.limits
        v = np.empty_like(q)
        a = np.empty_like(q)
        code, j, value, limit = self._kernel(q, self._q, self._v, self._a, h1, h2, h3, v, a)
        if code == 0:
            return v, a
        kind = _CHECK_KINDS[code]
        name = lim.joint_name(j)
        if code == 1:
            message = f"{name}: command is {value}"
        elif code == 7:
            message = (f"{name}: stopping from v={v[j]:.4g} rad/s, a={a[j]:.4g} rad/s^2 would reach "
                       f"{value:.4g} rad/s > {limit:.4g} rad/s")
        elif code == 8:
            message = (f"{name}: stopping from q={q[j]:.6g} rad, v={v[j]:.4g} rad/s, a={a[j]:.4g} rad/s^2 would "
                       f"end at {value:.6g} rad, beyond the limit {limit:.6g} rad")
        else:
            unit = {2: "rad", 3: "rad", 4: "rad/s", 5: "rad/s^2", 6: "rad/s^3"}[code]
            message = f"{name}: {kind.value} {value:.6g} {unit} beyond the limit {limit:.6g} {unit}"
        self._event(t, kind, j, value, limit, message)
        return None

    def _hold_step(self, t: float, h1: float, h2: float, h3: float) -> np.ndarray:
        lim = self.limits
        if self._stopped:
            self._t = (t, self._t[0], self._t[1])
            return self._q.copy()
        v, a = brake_step(self._v, self._a, h1, h2, h3, lim.velocity, lim.acceleration, lim.jerk)
        q = self._q + v * h1
        self._advance(q, v, a, t)
        if not v.any() and not a.any():
            self._stopped = True
            log.info("safety hold: at rest at t=%.4f s", t)
        return q.copy()
