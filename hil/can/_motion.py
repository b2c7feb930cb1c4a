"""Closed-form single-axis motion for the mocks: piecewise constant acceleration, evaluated at any time.

A :class:`Motion` starts at clock time ``t0`` from ``(p0, v0)`` and runs through phases of constant
acceleration; after the last one it keeps its final velocity (zero for a move, the commanded velocity in
speed mode). Units are the caller's (degrees for the SDH, radians for the drives).

- :func:`plan_move`: to ``target`` at rest, velocity-limited ``|v| <= vmax`` and acceleration-limited
  ``|a| <= amax``: a trapezoidal profile (triangular when the cruise velocity is not reached), after a
  braking phase when the axis moves away from the target or could not stop before it. With
  ``duration``, the cruise velocity is lowered in closed form so that the move lasts exactly that long
  (how the SDH synchronises its axes).
- :func:`plan_velocity`: ramp to a velocity at ``amax`` (instantly for ``amax = inf``) and keep it.

Rest-to-rest, distance ``D``: ``T = D / vmax + vmax / amax`` when ``D >= vmax^2 / amax``, else
``T = 2 sqrt(D / amax)``.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

__all__ = ["Motion", "min_duration", "plan_move", "plan_velocity", "rest"]

#: Distances below this (in the caller's unit) count as zero: an axis that close to its target is there.
POS_TOL = 1e-9
#: Velocities below this count as zero.
VEL_TOL = 1e-9
#: Durations below this [s] are dropped from a profile.
TIME_TOL = 1e-12


@dataclass(frozen=True)
class Motion:
    """Piecewise constant-acceleration motion from clock time ``t0``.

    ``starts[i]`` [s after t0], ``p[i]``, ``v[i]`` the state at the start of phase ``i`` and ``a[i]`` its
    acceleration; after ``end`` [s after t0] the axis is at ``p_end`` moving at ``v_end``.
    """

    t0: float
    starts: tuple[float, ...]
    p: tuple[float, ...]
    v: tuple[float, ...]
    a: tuple[float, ...]
    end: float
    p_end: float
    v_end: float

    @property
    def t_end(self) -> float:
        """Clock time [s] when the last phase ends."""
        return self.t0 + self.end

    def state(self, t: float) -> tuple[float, float]:
        """Position and velocity at clock time ``t`` (before ``t0``: the start state)."""
        tau = t - self.t0
        if tau >= self.end:
            return self.p_end + self.v_end * (tau - self.end), self.v_end
        if tau <= 0.0 or not self.starts:
            return (self.p[0], self.v[0]) if self.starts else (self.p_end, self.v_end)
        i = bisect.bisect_right(self.starts, tau) - 1
        dt = tau - self.starts[i]
        return self.p[i] + self.v[i] * dt + 0.5 * self.a[i] * dt * dt, self.v[i] + self.a[i] * dt

    def moving(self, t: float) -> bool:
        """True while a phase is running or the final velocity is not zero."""
        return t < self.t_end or abs(self.v_end) > VEL_TOL


def rest(p: float, t0: float = 0.0) -> Motion:
    """An axis at rest at ``p``."""
    return Motion(t0=t0, starts=(), p=(), v=(), a=(), end=0.0, p_end=float(p), v_end=0.0)


def _build(t0: float, p0: float, v0: float, phases: list[tuple[float, float]], *, p_end: float | None = None,
           v_end: float | None = None) -> Motion:
    starts, ps, vs, accs = [], [], [], []
    tau, p, v = 0.0, float(p0), float(v0)
    for dt, acc in phases:
        if dt <= TIME_TOL:
            continue
        starts.append(tau)
        ps.append(p)
        vs.append(v)
        accs.append(acc)
        p += v * dt + 0.5 * acc * dt * dt
        v += acc * dt
        tau += dt
    return Motion(t0=float(t0), starts=tuple(starts), p=tuple(ps), v=tuple(vs), a=tuple(accs), end=tau,
                  p_end=p if p_end is None else float(p_end), v_end=v if v_end is None else float(v_end))


def _check_limits(vmax: float, amax: float) -> None:
    if not (vmax > 0.0 and math.isfinite(vmax)):
        raise ValueError(f"vmax must be finite and > 0, got {vmax!r}")
    if not (amax > 0.0 and math.isfinite(amax)):
        raise ValueError(f"amax must be finite and > 0, got {amax!r}")


def _to_rest_phases(dist: float, u: float, vmax: float, amax: float, duration: float | None):
    """Phases (dt, acc) covering ``dist >= 0`` from velocity ``0 <= u`` (stoppable: u^2 / 2a <= dist) to rest,
    in the frame where the motion is positive; time-optimal, or lasting ``duration`` when that is longer."""
    a = amax
    if u > vmax:  # slow down to the limit first, cruise, stop
        cruise = max(dist - u * u / (2 * a), 0.0) / vmax
        phases = [((u - vmax) / a, -a), (cruise, 0.0), (vmax / a, -a)]
    else:
        vp = math.sqrt(max((2 * a * dist + u * u) / 2, 0.0))
        if vp <= vmax:
            phases = [((vp - u) / a, a), (vp / a, -a)]
        else:
            cruise = (dist - (2 * vmax * vmax - u * u) / (2 * a)) / vmax
            phases = [((vmax - u) / a, a), (max(cruise, 0.0), 0.0), (vmax / a, -a)]
    t_min = sum(dt for dt, _ in phases)
    if duration is None or duration <= t_min + TIME_TOL:
        return phases
    T = duration
    # cruise velocity vc >= u: accelerate u -> vc, cruise, stop: vc^2 - (u + aT) vc + (aD + u^2/2) = 0
    b = u + a * T
    disc = b * b - 4 * (a * dist + u * u / 2)
    vc = (b - math.sqrt(max(disc, 0.0))) / 2
    if vc >= u:
        t1, t3 = (vc - u) / a, vc / a
        return [(t1, a), (max(T - t1 - t3, 0.0), 0.0), (t3, -a)]
    # cruise velocity vc < u: slow down u -> vc, cruise, stop: u^2/2a + vc (T - u/a) = D
    vc = max(dist - u * u / (2 * a), 0.0) / (T - u / a)
    t1, t3 = (u - vc) / a, vc / a
    return [(t1, -a), (max(T - t1 - t3, 0.0), 0.0), (t3, -a)]


def plan_move(p0: float, v0: float, target: float, vmax: float, amax: float, *, t0: float = 0.0,
              duration: float | None = None) -> Motion:
    """Move from ``(p0, v0)`` at ``t0`` to rest at ``target``; time-optimal under ``vmax`` and ``amax``, or
    lasting ``duration`` [s] when that is longer than the optimum (the cruise velocity is lowered)."""
    _check_limits(vmax, amax)
    phases: list[tuple[float, float]] = []
    p, v = float(p0), float(v0)
    d = target - p
    if abs(v) > VEL_TOL and (d * v < 0 or v * v / (2 * amax) > abs(d) + POS_TOL):
        tb = abs(v) / amax  # moving away, or too fast to stop before the target: brake first
        phases.append((tb, -math.copysign(amax, v)))
        p += v * tb / 2
        v = 0.0
        d = target - p
        if duration is not None:
            duration -= tb
    s = 1.0 if d >= 0 else -1.0
    dist, u = abs(d), max(s * v, 0.0)
    if dist > POS_TOL or u > VEL_TOL:
        phases += [(dt, s * acc) for dt, acc in _to_rest_phases(dist, u, vmax, amax, duration)]
    return _build(t0, p0, v0, phases, p_end=float(target), v_end=0.0)


def min_duration(p0: float, v0: float, target: float, vmax: float, amax: float) -> float:
    """Duration [s] of the time-optimal :func:`plan_move`."""
    return plan_move(p0, v0, target, vmax, amax).end


def plan_velocity(p0: float, v0: float, velocity: float, amax: float = math.inf, *, t0: float = 0.0) -> Motion:
    """Ramp from ``v0`` to ``velocity`` at ``amax`` (``inf``: a step) and keep it."""
    if not amax > 0.0:
        raise ValueError(f"amax must be > 0, got {amax!r}")
    dv = velocity - v0
    phases = [] if math.isinf(amax) or abs(dv) <= VEL_TOL else [(abs(dv) / amax, math.copysign(amax, dv))]
    return _build(t0, p0, v0 if phases else velocity, phases, v_end=float(velocity))
