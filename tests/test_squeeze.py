"""The squeeze task: how much of a fingertip's closing motion goes into the object, against a point charge's
field (radial: E at the tip points away from the charge, so "into the object" is towards it)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics
from electrograsp.transfer import SqueezeMap, closing_direction
from electrograsp.transfer.squeeze import finger_closing

COS45 = np.cos(np.radians(45.0))
STANDOFF = 0.05  # [m] charge to fingertip


class _PointCharge:
    """phi = 1 / |x - c|, E = (x - c) / |x - c|^3 (arbitrary units: only E's direction matters here)."""

    def __init__(self, centre):
        self.c = np.asarray(centre, float)

    def potential_and_field(self, x, exact_near=False):
        d = np.asarray(x, float) - self.c
        r = np.linalg.norm(d, axis=-1)
        return 1.0 / r, d / r[:, None] ** 3


@pytest.fixture(scope="module")
def sdh():
    return robots.load("lwr4_sdh")


def _tip_motion(model, tip, q):
    """The tip's position (3,) and unit closing velocity (3,) at q, from the kinematics directly."""
    kin = Kinematics(model)
    i = model.point_index(tip)
    pos, jac = kin.attached(q, kin.point_links[[i]], kin.point_offsets[[i]])
    v = jac[0, 0] @ finger_closing(model, [tip])[0]
    return pos[0, 0], v / np.linalg.norm(v)


@pytest.mark.parametrize("tip", ["thumb_tip", "finger1_tip", "finger2_tip"])
def test_closing_straight_at_the_object_costs_nothing_along_it_cos45_and_away_1_plus_cos45(sdh, tip):
    q = sdh.home
    p, v = _tip_motion(sdh, tip, q)
    side = np.cross(v, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    for centre, s in ((p + STANDOFF * v, 1.0), (p + STANDOFF * side, 0.0), (p - STANDOFF * v, -1.0)):
        m = SqueezeMap(sdh, _PointCharge(centre), [tip])
        assert m.inward(q)[0, 0] == pytest.approx(s, abs=1e-9)
        assert m.evaluate(q)[0][0, 0] == pytest.approx(max(0.0, COS45 - s), abs=1e-9)
    # a tighter limit: closing 30 deg off straight costs cos(20 deg) - cos(30 deg) at a 20 deg limit
    tilt = np.cos(np.radians(30.0)) * v + np.sin(np.radians(30.0)) * side
    m = SqueezeMap(sdh, _PointCharge(p + STANDOFF * tilt), [tip], limit_deg=20.0)
    assert m.evaluate(q)[0][0, 0] == pytest.approx(np.cos(np.radians(20.0)) - np.cos(np.radians(30.0)), abs=1e-9)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_the_jacobian_is_the_derivative_of_the_value_along_any_direction(seed):
    """Away from the hinge's kink, J dq = (value(q + h dq) - value(q - h dq)) / 2h for a random dq."""
    model = robots.load("lwr4_sdh")
    rng = np.random.default_rng(seed)
    q = np.clip(model.home + rng.normal(0.0, 0.3, model.dof), model.lower, model.upper)
    tips = ["thumb_tip", "finger1_tip", "finger2_tip"]
    kin = Kinematics(model)
    centre = kin.points(q)[0][[model.point_index(t) for t in tips]].mean(axis=0) + rng.normal(0.0, 0.02, 3)
    m = SqueezeMap(model, _PointCharge(centre), tips, limit_deg=0.0)  # 1 - s: the hinge active everywhere
    value, jac = m.evaluate(q[None])
    assert value.shape == (1, 3) and jac.shape == (1, 3, model.dof) and (value > 0).all()
    dq = rng.normal(size=model.dof)
    h = 1e-5
    fd = (m.evaluate((q + h * dq)[None])[0] - m.evaluate((q - h * dq)[None])[0]) / (2 * h)
    np.testing.assert_allclose(jac[0] @ dq, fd[0], rtol=1e-3, atol=1e-6)
    # k postures at once give each posture's own rows
    v2, j2 = m.evaluate(np.stack([q, q + 0.1 * dq]))
    np.testing.assert_allclose(v2[0], value[0], atol=1e-12)
    np.testing.assert_allclose(j2[0], jac[0], atol=1e-9)


def test_each_finger_closes_with_its_own_joints_only(sdh):
    """The SDH's knuckle turns fingers 1 and 2 together: no one finger's own; every other closing joint moves
    exactly one tip, and carries the kinematic closing's sign."""
    tips = ["thumb_tip", "finger1_tip", "finger2_tip"]
    d = finger_closing(sdh, tips)
    full = closing_direction(sdh)
    kin = Kinematics(sdh)
    idx = [sdh.point_index(t) for t in tips]
    _, jac = kin.attached(sdh.home, kin.point_links[idx], kin.point_offsets[idx])
    moved = np.linalg.norm(jac[0], axis=1) > 1e-6
    assert not d[:, sdh.actuated.index("sdh_knuckle_joint")].any()
    for row, tip_moved in zip(d, moved, strict=True):
        on = np.flatnonzero(row)
        assert len(on) > 0 and (moved[:, on].sum(axis=0) == 1).all() and tip_moved[on].all()
        np.testing.assert_array_equal(row[on], full[on])
    assert np.count_nonzero(d, axis=0).max() == 1  # no joint is two fingers' own


def test_bad_input_is_refused(sdh):
    field = _PointCharge([0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="not fingertip"):
        SqueezeMap(sdh, field, ["palm_center"])
    with pytest.raises(InvalidInputError, match="limit_deg"):
        SqueezeMap(sdh, field, ["thumb_tip"], limit_deg=180.0)
    with pytest.raises(InvalidInputError, match="directions"):
        SqueezeMap(sdh, field, ["thumb_tip"], directions=np.zeros((2, sdh.dof)))
