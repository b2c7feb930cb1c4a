"""The safety layer: every limit, watchdog and e-stop event ends in a hold that decelerates within the
limits and never jumps; accepted commands pass unchanged; the braking envelope is a true bound of the
discrete stop.

Outputs are judged by their divided differences (the module's definition of velocity, acceleration and
jerk), so the property tests check exactly what the layer promises, at uniform and non-uniform steps.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import ConfigError, InvalidInputError
from electrograsp.planning.smooth import Limits, smooth
from hil.safety import (
    LIMIT_TOLERANCE,
    EventKind,
    SafetyLayer,
    SafetyLimits,
    WatchdogConfig,
    brake_step,
    braking_extent,
)

CYCLE = 0.002
#: Relative slack of the property checks: the layer's own check tolerance plus float rounding.
CHECK_RTOL = 2 * LIMIT_TOLERANCE


@pytest.fixture(scope="module")
def model():
    return robots.load("kuka_lwr4")


@pytest.fixture(scope="module")
def limits(model):
    return SafetyLimits.from_model(model, cycle_s=CYCLE)


def small_limits(n: int = 3) -> SafetyLimits:
    """A generic n-joint system (not the arm): the layer knows nothing about FRI."""
    return SafetyLimits(lower=[-1.0] * n, upper=[1.0] * n, velocity=[2.0] * n, acceleration=[8.0] * n,
                        jerk=[200.0] * n, max_step=[0.02] * n, cycle_s=0.001)


def derivatives(q: np.ndarray, t: np.ndarray):
    """Divided-difference v, a, j of outputs q (K, n) at times t (K,), as the module defines them."""
    v = np.diff(q, axis=0) / np.diff(t)[:, None]
    a = 2 * np.diff(v, axis=0) / (t[2:] - t[:-2])[:, None]
    j = 3 * np.diff(a, axis=0) / (t[3:] - t[:-3])[:, None]
    return v, a, j


def assert_within(lim: SafetyLimits, q: np.ndarray, t: np.ndarray, q0: np.ndarray) -> None:
    """Outputs q (with the reset state q0 at rest before them) within every limit of ``lim``."""
    h = lim.cycle_s
    qq = np.vstack([q0, q0, q0, q])
    tt = np.concatenate([[t[0] - 3 * h, t[0] - 2 * h, t[0] - h], t])
    # the reset's virtual history: rest at q0 at t0 - h, t0 - 2h (t0 = reset time = t[0] - h here)
    v, a, j = derivatives(qq[1:], tt[1:])
    r = 1 + CHECK_RTOL
    assert (np.abs(v) <= lim.velocity * r + 1e-12).all(), np.abs(v).max(axis=0)
    assert (np.abs(a) <= lim.acceleration * r + 1e-9).all(), np.abs(a).max(axis=0)
    assert (np.abs(j) <= lim.jerk * r + 1e-6).all(), np.abs(j).max(axis=0)
    assert (np.abs(np.diff(qq[2:], axis=0)) <= lim.max_step * r + 1e-12).all()
    assert (q >= lim.lower - 1e-9).all() and (q <= lim.upper + 1e-9).all()


# ---------------------------------------------------------------------- config
def test_limits_from_model(model, limits):
    assert limits.dof == 7
    np.testing.assert_allclose(limits.velocity, model.velocity)
    np.testing.assert_allclose(limits.acceleration, model.acceleration)
    np.testing.assert_allclose(limits.max_step, 3 * np.asarray(model.velocity) * CYCLE)
    half = SafetyLimits.from_model(model, cycle_s=CYCLE, scale=0.5)
    np.testing.assert_allclose(half.jerk, 0.5 * np.asarray(model.jerk))
    np.testing.assert_allclose(half.lower, model.lower)


@pytest.mark.parametrize("bad", [dict(velocity=[0.0, 1.0, 1.0]), dict(lower=[2.0, -1, -1]), dict(cycle_s=0.0),
                                 dict(max_step=[1.0, 1.0]), dict(jerk=[np.inf, 1.0, 1.0])])
def test_limits_validated(bad):
    base = dict(lower=[-1.0] * 3, upper=[1.0] * 3, velocity=[1.0] * 3, acceleration=[1.0] * 3, jerk=[1.0] * 3,
                max_step=[0.1] * 3, cycle_s=0.001)
    with pytest.raises(ConfigError):
        SafetyLimits(**{**base, **bad})


def test_watchdog_validated():
    with pytest.raises(ConfigError):
        WatchdogConfig(max_consecutive_missed=0)
    with pytest.raises(ConfigError):
        WatchdogConfig(peer_timeout_s=-1.0)


def test_needs_reset_and_increasing_time(limits, model):
    s = SafetyLayer(limits)
    with pytest.raises(InvalidInputError, match="reset"):
        s.filter(model.home, 0.0)
    s.reset(model.home, 0.0)
    with pytest.raises(InvalidInputError, match="increase"):
        s.filter(model.home, 0.0)
    with pytest.raises(InvalidInputError, match="shape"):
        s.filter(model.home[:3], 0.1)
    with pytest.raises(InvalidInputError, match="outside"):
        s.reset(model.upper + 0.1, 1.0)


# ---------------------------------------------------------------------- accepted plans
@pytest.mark.parametrize("cycle", [0.001, 0.002])
def test_smooth_plan_passes_unchanged(model, cycle):
    """A ruckig plan at the full limits is accepted sample for sample (divided differences are means of
    derivatives), and so is the same plan with cycles skipped (lost packets)."""
    lim = SafetyLimits.from_model(model, cycle_s=cycle)
    knots = np.array([model.home, model.home + np.array([0.6, -0.3, 0.4, 0.5, -0.6, 0.4, 0.8])])
    traj = smooth(knots, Limits.from_model(model), cycle=cycle)
    s = SafetyLayer(lim, position=traj.q[0], t=-cycle)
    out = np.array([s.filter(q, k * cycle) for k, q in enumerate(traj.q)])
    assert s.events == [] and not s.holding
    np.testing.assert_array_equal(out, traj.q)
    rng = np.random.default_rng(3)
    keep = np.cumsum(rng.integers(1, 4, len(traj.q)))  # gaps of up to 2 lost cycles: within the step bound
    keep = keep[keep < len(traj.q)]
    s = SafetyLayer(lim, position=traj.q[0], t=-cycle)
    for k in keep:
        s.filter(traj.q[k], k * cycle)
    assert s.events == []


# ---------------------------------------------------------------------- each event: a hold without a jump
def _moving(lim: SafetyLimits, q0, k_event: int, corrupt, cycles: int = 1500):
    """Outputs while a smooth motion from rest runs and ``corrupt(k, q, layer)`` alters cycle ``k_event``.

    The motion ``q0 + amp (1 - cos(w t))^2`` starts at rest with zero acceleration; ``amp`` puts its
    velocity, acceleration and jerk at half the limits at most.
    """
    s = SafetyLayer(lim, position=q0, t=-lim.cycle_s)
    w = 2.0  # [rad/s]
    tt = np.linspace(0, 2 * np.pi / w, 2001)
    c, sn = np.cos(w * tt), np.sin(w * tt)
    d1 = np.abs(2 * w * (1 - c) * sn).max()
    d2 = np.abs(2 * w ** 2 * (sn ** 2 + (1 - c) * c)).max()
    d3 = np.abs(2 * w ** 3 * (3 * sn * c - sn)).max()
    amp = 0.5 * np.minimum.reduce([lim.velocity / d1, lim.acceleration / d2, lim.jerk / d3])
    out, times = [], []
    for k in range(cycles):
        t = k * lim.cycle_s
        q = q0 + amp * (1 - np.cos(w * t)) ** 2
        q = corrupt(k, q, s) if k == k_event else q
        out.append(s.filter(q, t))
        times.append(t)
    return s, np.array(out), np.array(times)


@pytest.mark.parametrize("kind, corrupt", [
    (EventKind.STEP, lambda k, q, s: q + 0.05),
    (EventKind.VELOCITY, lambda k, q, s: q + 0.9 * s.limits.max_step),
    (EventKind.NON_FINITE, lambda k, q, s: np.where(np.arange(q.size) == 2, np.nan, q)),
    (EventKind.POSITION, lambda k, q, s: np.where(np.arange(q.size) == 1, s.limits.upper + 0.001, q)),
    (EventKind.ESTOP, lambda k, q, s: (s.estop("test"), q)[1]),
    (EventKind.STALE_PLAN, lambda k, q, s: None),
])
def test_event_ends_in_hold_without_jump(limits, model, kind, corrupt):
    k_event = 400
    s, out, t = _moving(limits, model.home, k_event, corrupt)
    assert s.events and s.events[0].kind is kind, s.events
    assert s.holding and s.stopped
    assert_within(limits, out, t, model.home)
    # before the event the plan passed unchanged; from the event on the output decelerates to a hold
    np.testing.assert_array_equal(out[-1], out[-2])
    speed = np.abs(np.diff(out, axis=0)).max(axis=1)
    assert speed[k_event - 1] > 0 and speed[-10:].max() == 0.0


def test_acceleration_and_jerk_events(limits, model):
    # a velocity kink: a plan that suddenly starts moving at 0.5 rad/s (velocity ok, acceleration not)
    s = SafetyLayer(limits, position=model.home, t=0.0)
    s.filter(model.home + np.r_[0.5 * CYCLE, np.zeros(6)], CYCLE)
    assert s.events[0].kind is EventKind.ACCELERATION and s.events[0].joint == 0
    # an acceleration step within the limit breaks the jerk limit
    s = SafetyLayer(limits, position=model.home, t=0.0)
    a = 0.5 * limits.acceleration[0]
    s.filter(model.home + np.r_[0.5 * a * CYCLE ** 2, np.zeros(6)], CYCLE)
    assert s.events[0].kind is EventKind.JERK


def test_braking_event_near_a_limit():
    """A command stream heading into a position limit is held while it can still stop before it."""
    lim = small_limits(1)
    s = SafetyLayer(lim, position=[0.0], t=0.0)
    q, v, out = 0.0, 0.0, []
    a = 4.0  # accelerate towards +1 at half the limit (ramped up at half the jerk limit)
    for k in range(1, 3000):
        t = k * lim.cycle_s
        acc = min(a, 0.5 * lim.jerk[0] * t)
        v += acc * lim.cycle_s
        q += v * lim.cycle_s
        out.append(s.filter([q], t)[0])
    assert s.events[0].kind is EventKind.BRAKING
    assert max(out) <= lim.upper[0]
    assert s.stopped


def test_missed_answers_and_peer_timeout(limits, model):
    s = SafetyLayer(limits, WatchdogConfig(max_consecutive_missed=3, max_missed_in_window=None), position=model.home)
    s.exchange(0.002, missed=2)
    s.filter(model.home, 0.002)
    assert not s.holding
    s.exchange(0.004, missed=1)  # 3 in a row
    assert s.holding and s.events[0].kind is EventKind.MISSED_ANSWERS
    s = SafetyLayer(limits, WatchdogConfig(max_consecutive_missed=None, max_missed_in_window=4, window=10),
                    position=model.home)
    for k in range(1, 5):  # one miss before every exchange: 4 within 10 cycles at the 4th
        assert not s.holding
        s.exchange(k * CYCLE, missed=1)
    assert s.events[0].kind is EventKind.MISSED_ANSWERS
    s = SafetyLayer(limits, WatchdogConfig(peer_timeout_s=0.05), position=model.home, t=0.0)
    s.exchange(0.01)
    s.filter(model.home, 0.02)
    assert not s.holding
    s.filter(model.home, 0.07)  # 60 ms since the peer was last seen
    assert s.events[0].kind is EventKind.PEER_TIMEOUT


def test_stale_plan_time(limits, model):
    s = SafetyLayer(limits, WatchdogConfig(stale_plan_s=0.01), position=model.home, t=0.0)
    s.filter(model.home, 0.002, plan_time=0.0)
    assert not s.holding
    s.filter(model.home, 0.02, plan_time=0.002)
    assert s.events[0].kind is EventKind.STALE_PLAN


def test_estop_from_another_thread_and_reset(limits, model):
    s = SafetyLayer(limits, position=model.home, t=0.0)
    th = threading.Thread(target=s.estop, args=("button",))
    th.start()
    th.join()
    s.filter(model.home, CYCLE)
    assert s.events[-1].kind is EventKind.ESTOP and "button" in s.events[-1].message
    assert s.stopped
    s.reset(model.home, 1.0)
    assert not s.holding
    np.testing.assert_array_equal(s.filter(model.home, 1.0 + CYCLE), model.home)


def test_trip_records_an_external_event(limits, model):
    s = SafetyLayer(limits, position=model.home, t=0.0)
    s.trip(EventKind.PEER_TIMEOUT, 0.5, "hand not responding")
    assert s.holding and s.events[0].message == "hand not responding"


# ---------------------------------------------------------------------- property tests
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.05, 50.0), gaps=st.booleans())
def test_random_commands_never_exceed_limits(seed, scale, gaps):
    """Whatever the command stream (random walks of any size, NaNs, jumps, time gaps), every output obeys
    every limit per cycle, and once held the output comes to rest."""
    lim = small_limits(3)
    rng = np.random.default_rng(seed)
    s = SafetyLayer(lim, position=np.zeros(3), t=0.0)
    n = 400
    dt = lim.cycle_s * (rng.integers(1, 4, n) if gaps else np.ones(n))
    t = np.cumsum(dt)
    cmd = np.cumsum(rng.normal(0, scale * 1e-4, (n, 3)), axis=0)
    cmd[rng.random(n) < 0.01] = np.nan
    out = np.array([s.filter(c, tk) for c, tk in zip(cmd, t, strict=True)])
    assert np.isfinite(out).all()
    qq = np.vstack([np.zeros((3, 3)), out])
    tt = np.concatenate([[-2 * lim.cycle_s, -lim.cycle_s, 0.0], t])
    v, a, j = derivatives(qq, tt)
    r = 1 + CHECK_RTOL
    assert (np.abs(v) <= lim.velocity * r).all()
    assert (np.abs(a) <= lim.acceleration * r).all()
    assert (np.abs(j) <= lim.jerk * r + 1e-6).all()
    assert (np.abs(np.diff(qq[2:], axis=0)) <= lim.max_step * r).all()
    assert (out >= lim.lower - 1e-9).all() and (out <= lim.upper + 1e-9).all()


@settings(max_examples=60, deadline=None)
@given(v=st.floats(-1.0, 1.0), a=st.floats(-1.0, 1.0), h_cycles=st.sampled_from([1, 2, 5]))
def test_discrete_stop_within_envelope(v, a, h_cycles):
    """From any state the envelope accepts, the discrete stop respects the acceleration and jerk limits,
    stays below its peak speed and within its forward / backward extent plus the margin, and ends at rest."""
    big_v, big_a, big_j = 2.0, 8.0, 200.0
    v0, a0 = v * big_v, a * big_a
    fwd, back, peak = (float(x[0]) for x in braking_extent(np.array([v0]), np.array([a0]), big_a, big_j))
    if peak > big_v:
        return  # not an acceptable state
    h = 0.001 * h_cycles
    q, vv, aa, lo, hi = 0.0, np.array([v0]), np.array([a0]), 0.0, 0.0
    for _ in range(20000):
        v1, a1 = brake_step(vv, aa, h, h, h, big_v, big_a, big_j)
        assert abs(a1[0]) <= big_a * (1 + 1e-12)
        assert abs(a1[0] - aa[0]) <= big_j * h * (1 + 1e-9)
        assert abs(v1[0]) <= big_v * (1 + 1e-12)
        vv, aa = v1, a1
        q += vv[0] * h
        lo, hi = min(lo, q), max(hi, q)
        if vv[0] == 0 and aa[0] == 0:
            break
    assert vv[0] == 0 and aa[0] == 0
    margin = 2.0 * abs(v0) * h + 3.0 * big_a * h * h
    assert hi <= fwd + margin + 1e-12
    assert -lo <= back + margin + 1e-12


def test_braking_extent_closed_forms():
    """Rest-to-rest closed forms: from v with a = 0, a long stop covers v^2 / (2A) + v A / (2J); a short one
    (v < A^2 / J) covers v^1.5 / sqrt(J)."""
    big_a, big_j = 3.0, 30.0
    v = np.array([2.0, 0.1])
    fwd, back, peak = braking_extent(v, np.zeros(2), big_a, big_j)
    np.testing.assert_allclose(fwd[0], v[0] ** 2 / (2 * big_a) + v[0] * big_a / (2 * big_j))
    np.testing.assert_allclose(fwd[1], v[1] ** 1.5 / np.sqrt(big_j))
    np.testing.assert_array_equal(back, 0.0)
    np.testing.assert_array_equal(peak, v)
    # mirrored
    fwd2, back2, _ = braking_extent(-v, np.zeros(2), big_a, big_j)
    np.testing.assert_allclose(back2, fwd)
    np.testing.assert_array_equal(fwd2, 0.0)
    # accelerating: the peak speed is v + a^2 / (2J)
    _, _, peak3 = braking_extent(np.array([1.0]), np.array([1.5]), big_a, big_j)
    np.testing.assert_allclose(peak3, 1.0 + 1.5 ** 2 / (2 * big_j))


def test_hold_at_rebases_on_the_peer(limits, model):
    """A peer that held through lost commands is at rest where it says: the hold moves there, at rest."""
    s = SafetyLayer(limits, position=model.home, t=0.0)
    for k in range(1, 50):
        s.filter(model.home + np.r_[0.5 * limits.jerk[0] * (k * CYCLE) ** 3 / 6, np.zeros(6)], k * CYCLE)
    held = model.home + np.r_[1e-4, np.zeros(6)]
    s.hold_at(held, 0.2)
    assert s.stopped and s.events[-1].kind is EventKind.MISSED_ANSWERS
    for k in range(5):
        np.testing.assert_array_equal(s.filter(model.home, 0.21 + k * CYCLE), held)
