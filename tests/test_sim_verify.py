"""Headless grasp verification (electrograsp.sim.verify): good grasps hold, bad ones fail, for physical reasons.

Scenes: the bare Schunk SDH pointing down over a standing cylinder (three fingers 120 deg apart, knuckle
pi/3), and the LWR4 + SDH reaching the same cylinder through IK. Simulated durations are shortened
(``FAST``); the protocol is the same as the defaults'.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import cv2
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import ConfigError, InvalidInputError
from electrograsp.grasp import epsilon
from electrograsp.kinematics import Kinematics
from electrograsp.objects import spray_bottle
from electrograsp.sim import (
    Contact,
    Obstacle,
    VerifyParams,
    _scene,
    bullet_client,
    capture_native_output,
    closing_directions,
    grip_mode,
    hand_joint_indices,
    net_force,
    verify,
    verify_grasp,
)

#: The test cylinder [m]: 44 mm across (the SDH's finger pads stand 25 mm from its axis), 16 cm tall.
CYL_R, CYL_H = 0.022, 0.16
#: Gap between the cylinder's top and the SDH palm face [m]; the palm face is 0.0745 m above the mount.
PALM_GAP, SDH_PALM_FACE = 0.015, 0.0745
#: SDH flexion joints in `model.actuated` order (proximal, distal of finger1, finger2, thumb).
SDH_PROXIMAL, SDH_DISTAL = [1, 3, 5], [2, 4, 6]
#: Shortened protocol: 0.1 m lift at 0.2 m/s, one shake period (the closing keeps its default time: it travels
#: close_offset at the rated velocity, then must stall).
FAST = VerifyParams(settle_s=0.1, lift_height=0.1, lift_speed=0.2, hold_s=0.25, shake_s=0.5,
                    final_s=0.1)
#: Contact forces at rest balance the weight to this fraction of it (the solver's residual, the object's sway).
EQUILIBRIUM_TOL = 0.01
#: Tolerance on the object's rise against the commanded lift [m].
LIFT_TOL = 0.01
#: Contact forces of a stalled closing follow its torque to this (absolute, of their ratio): the contacts shift and
#: friction takes part of the torque as the squeeze changes (the SDH at 0.375 against 0.75 of its efforts: 0.50 of the
#: force; 0.25 against 0.5: 0.42).
SQUEEZE_TOL = 0.1
#: A plan holding the robot still must be tracked to this [rad].
HOLD_TOL = 0.05
#: A mount pointing down: its +z along world -z.
DOWN = np.diag([1.0, -1.0, -1.0])
#: Where the LWR4 + SDH scene puts the cylinder [m].
ARM_OBJECT_XY = (0.55, 0.0)


def _cylinder() -> trimesh.Trimesh:
    mesh = trimesh.creation.cylinder(radius=CYL_R, height=CYL_H, sections=32)
    mesh.apply_translation([0.0, 0.0, CYL_H / 2])
    return mesh


def _translation(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = (x, y, z)
    return pose


def _smoothstep(a, b, n):
    s = np.linspace(0.0, 1.0, n)[1:, None]
    return a + (b - a) * (10 * s**3 - 15 * s**4 + 6 * s**5)


@pytest.fixture(scope="module")
def sdh():
    return robots.load("schunk_sdh")


@pytest.fixture(scope="module")
def lwr4_sdh():
    return robots.load("lwr4_sdh")


def _sdh_closed(model) -> np.ndarray:
    """Centric posture around the cylinder: proximal links upright, distal links tilted in by 0.1 rad."""
    q = model.home.copy()
    q[SDH_PROXIMAL], q[SDH_DISTAL] = 0.0, 0.1
    return q


def _sdh_plan(model, q_final) -> np.ndarray:
    """0.25 s open at home, then 1 s to ``q_final``, sampled every 2.5 ms."""
    return np.vstack([np.repeat(model.home[None], 100, axis=0), _smoothstep(model.home, q_final, 401)])


def _sdh_base(dx=0.0) -> np.ndarray:
    base = _translation(dx, 0.0, CYL_H + PALM_GAP + SDH_PALM_FACE)
    base[:3, :3] = DOWN
    return base


def _run_sdh(model, q_final, params=FAST, dx=0.0, **kw):
    return verify_grasp(model, _sdh_plan(model, q_final), 0.0025, _cylinder(), np.eye(4), _sdh_base(dx),
                        params=params, **kw)


@pytest.fixture(scope="module")
def good(sdh):
    return _run_sdh(sdh, _sdh_closed(sdh))


# ------------------------------------------------------------------------------------------ outcomes
def test_a_centric_grasp_holds_through_lift_hold_and_shake(good):
    assert good.success, good.reason
    assert good.reason == "ok"
    assert good.displacement < FAST.max_displacement and good.rotation_deg < FAST.max_rotation_deg
    assert len(good.contact_links) == 3  # the three fingers
    assert set(good.closed_links) == set(good.contact_links)  # the grasp closed on it is the one that held
    assert abs(good.object_lift - FAST.lift_height) < LIFT_TOL
    assert not good.on_table and not good.collision.collided
    assert good.closing_stalled  # the cylinder, not the joint limits, stopped the fingers
    assert good.epsilon > 0  # three contacts 120 deg apart with mu = 1: force closure


def test_held_object_weight_is_carried_by_friction(good):
    # Vertical equilibrium at rest: friction must carry m g, at most mu * (sum of normal forces).
    normal = sum(c.force for c in good.contacts)
    assert good.mu * normal >= FAST.object_mass * abs(FAST.gravity)


def test_contact_forces_balance_the_weight(good):
    """Newton at rest: held at the end, the hand's contact forces (normal push plus friction) sum to the weight,
    straight up; when the closing stalled on the standing cylinder, the hand's and the table's forces do."""
    weight = np.array([0.0, 0.0, FAST.object_mass * abs(FAST.gravity)])
    assert np.linalg.norm(net_force(good.contacts) - weight) < EQUILIBRIUM_TOL * weight[2]
    assert all(np.abs(c.friction @ c.normal) < 1e-6 * max(1.0, np.linalg.norm(c.friction)) for c in good.contacts)
    closed = net_force(good.closed_contacts) + good.closed_table_force
    assert np.linalg.norm(closed - weight) < EQUILIBRIUM_TOL * weight[2]
    assert set(good.closed_links) == {c.link for c in good.closed_contacts}
    assert good.diagnosis == ""  # a grasp that held needs no explaining


def test_a_grip_that_wedges_nothing_holds_stiffly_and_either_grip_holds(sdh, good):
    """The centric grasp's closed contacts press the cylinder's side (horizontal normals): nothing wedges it, so the
    grip holds stiffly; with grip_squeeze None the same grasp keeps chasing and holds too."""
    assert all(abs(c.normal[2]) < FAST.wedge_slope for c in good.closed_contacts)
    assert good.grip == "stiff"
    chase = _run_sdh(sdh, _sdh_closed(sdh), params=dataclasses.replace(FAST, grip_squeeze=None))
    assert chase.grip == "chase" and chase.success, chase.reason
    assert chase.closed_links == good.closed_links  # the grip mode acts after the closing, not on it


def test_the_grip_torque_is_the_hands_own_and_the_squeeze_follows_it(sdh, good):
    """With ``close_force_scale`` None the closing torque is robot.yaml's ``grip_torque_scale``, or the default for
    a hand that names none. A stalled finger's joint torque is its contact force times the lever: the same
    posture at half the torque squeezes the cylinder about half as hard, and the params say which torque was used."""
    assert good.params["close_force_scale"] == sdh.grip_torque_scale is not None
    half = copy.copy(sdh)  # the loaded model is cached: change a copy
    half.grip_torque_scale = sdh.grip_torque_scale / 2
    soft = _run_sdh(half, _sdh_closed(half))
    assert soft.params["close_force_scale"] == half.grip_torque_scale
    explicit = _run_sdh(sdh, _sdh_closed(sdh),
                        params=dataclasses.replace(FAST, close_force_scale=half.grip_torque_scale))
    assert [c.force for c in explicit.closed_contacts] == [c.force for c in soft.closed_contacts]
    squeeze = sum(c.force for c in soft.closed_contacts) / sum(c.force for c in good.closed_contacts)
    assert squeeze == pytest.approx(0.5, abs=SQUEEZE_TOL)
    assert soft.closing_stalled and soft.success, soft.reason
    plain = copy.copy(sdh)
    plain.grip_torque_scale = None
    assert _run_sdh(plain, _sdh_closed(plain)).params["close_force_scale"] == verify.DEFAULT_CLOSE_FORCE_SCALE


@settings(max_examples=50, deadline=None)
@given(st.floats(-89.0, 89.0), st.floats(0.0, 1.0))
def test_the_grip_chases_exactly_when_a_contact_pushes_the_object_down_steeply(below_deg, slope):
    """A contact's normal points into the object (world z up): pushing at ``below_deg`` below horizontal, its z is
    -sin(below_deg); the grip chases iff that push is steeper than wedge_slope, whatever the other contacts do."""
    params = dataclasses.replace(FAST, wedge_slope=slope)
    a = np.radians(below_deg)
    press = Contact("finger", np.zeros(3), np.array([np.cos(a), 0.0, -np.sin(a)]), 5.0, 0.0, np.zeros(3))
    side = Contact("thumb", np.zeros(3), np.array([-1.0, 0.0, 0.0]), 5.0, 0.0, np.zeros(3))
    expected = "chase" if np.sin(a) > slope else "stiff"
    assert grip_mode([side, press], params) == expected
    assert grip_mode([side], params) == "stiff"
    assert grip_mode([side, press], dataclasses.replace(params, grip_squeeze=None)) == "chase"


def test_too_little_friction_slips(sdh, good):
    # The same squeeze with mu = 0.05: the friction capacity falls below the weight, so the cylinder slides out.
    low = 0.05
    assert low * sum(c.force for c in good.contacts) < FAST.object_mass * abs(FAST.gravity)
    res = _run_sdh(sdh, _sdh_closed(sdh), params=dataclasses.replace(FAST, object_friction=low))
    assert not res.success
    assert res.displacement > FAST.max_displacement
    assert len(res.closed_links) == 3  # it closed on the cylinder, then the cylinder slid out
    assert res.contacts_kept or "3 did when the hand had closed" in res.reason
    # It slid as the palm rose (friction below the weight from the first lift step on), not in the shake.
    lift = res.motion_by_phase["lift"]
    assert lift["displacement"] > FAST.max_displacement
    assert "during the lift" in res.diagnosis


def test_the_motion_by_phase_accumulates_to_the_final_one(good, sdh):
    """Each phase's motion is counted from the end of closing: the last phase's is the verdict's, and a grasp that
    holds stays within the limits through every phase; a run stopped in the lift has no later phases."""
    assert list(good.motion_by_phase) == ["lift", "hold", "shake", "final"]
    final = good.motion_by_phase["final"]
    assert final["displacement"] == good.displacement and final["rotation_deg"] == good.rotation_deg
    for m in good.motion_by_phase.values():
        assert m["displacement"] < FAST.max_displacement and m["rotation_deg"] < FAST.max_rotation_deg
    short = _run_sdh(sdh, sdh.home, params=dataclasses.replace(FAST, stop_when_dropped=True))
    assert "final" not in short.motion_by_phase and set(short.motion_by_phase) <= {"lift"}


def test_a_plan_that_never_closes_fails_the_lift(sdh):
    res = _run_sdh(sdh, sdh.home)
    assert not res.success
    assert res.closing_joints == ()  # no joint moved in the plan, none is closed
    # The cylinder stays on the table while the palm rises by the lift height.
    assert res.on_table and not res.contacts_kept and res.closed_links == ()
    assert abs(res.displacement - FAST.lift_height) < LIFT_TOL
    assert abs(res.object_lift) < LIFT_TOL
    assert "touches the table" in res.reason
    assert res.diagnosis == "the hand closed without touching the object"
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))  # strict JSON: no NaN
    assert d["epsilon"] is None and d["contacts"] == [] and d["params"]["lift_height"] == FAST.lift_height


def test_a_lift_that_lost_the_object_stops_early_with_the_same_verdict(sdh, good):
    """stop_when_dropped ends the lift once no link touches the object and it is past max_displacement: the run
    is shorter and fails as the full one does; a grasp that holds runs to the end as before."""
    full = _run_sdh(sdh, sdh.home)
    short = _run_sdh(sdh, sdh.home, params=dataclasses.replace(FAST, stop_when_dropped=True))
    assert not full.success and not short.success
    assert short.steps < full.steps
    assert FAST.max_displacement < short.displacement <= full.displacement + LIFT_TOL
    assert "stop_when_dropped" in short.reason and "stop_when_dropped" not in full.reason
    held = _run_sdh(sdh, _sdh_closed(sdh), params=dataclasses.replace(FAST, stop_when_dropped=True))
    assert held.success and held.steps == good.steps and held.displacement == pytest.approx(good.displacement)


def test_a_hand_beside_the_object_fails(sdh):
    res = _run_sdh(sdh, _sdh_closed(sdh), dx=0.06)  # the thumb starts inside the cylinder
    assert not res.success
    assert res.collision.collided and "object" in res.collision.hits
    assert res.collision.start_penetration > FAST.obstacle_penetration
    assert not res.contacts_kept


def test_runs_are_deterministic(sdh, good):
    again = _run_sdh(sdh, _sdh_closed(sdh)).to_dict()
    first = good.to_dict()
    for d in (first, again):
        d.pop("wall_time")
    assert first == again


# ------------------------------------------------------------------------------------------ conventions
def test_pybullet_contact_normals_and_our_inward_normals():
    # A box resting on the table: PyBullet's contactNormalOnB points from B towards A, i.e. out of B;
    # contacts_between negates it, so its normals point into body_b.
    mass = 0.35
    with capture_native_output(), bullet_client() as client:
        box_mesh = trimesh.creation.box((0.05, 0.05, 0.05))
        box_mesh.apply_translation([0, 0, 0.025])
        table = _scene.add_table(client, (0.0, 0.0), (0.2, 0.2, 0.02), 0.5)
        box, method = _scene.add_object(client, box_mesh, np.eye(4), mass=mass, friction=1.0, spinning_friction=0.0,
                                        rolling_friction=0.0, collision="auto", cache_dir=None)
        for _ in range(120):
            client.stepSimulation()
        raw = client.getContactPoints(bodyA=table, bodyB=box)
        into_box = _scene.contacts_between(client, table, box)
        into_table = _scene.contacts_between(client, box, table)
    assert method == "hull"
    assert raw and all(np.allclose(c[7], [0, 0, -1], atol=1e-6) for c in raw)  # on B (box), towards A (table)
    assert into_box and all(np.allclose(c.normal, [0, 0, 1], atol=1e-6) for c in into_box)
    assert into_table and all(np.allclose(c.normal, [0, 0, -1], atol=1e-6) for c in into_table)
    # Static equilibrium: the normal forces carry the weight.
    assert sum(c.force for c in into_box) == pytest.approx(mass * 9.81, rel=1e-3)


def test_final_contact_normals_point_into_the_cylinder(good):
    for c in good.contacts:
        towards_axis = -c.position[:2] / np.linalg.norm(c.position[:2])
        assert c.normal[:2] @ towards_axis > 0.9, c
    # The reported epsilon is grasp.epsilon of exactly these contacts and inward normals.
    p = np.array([c.position for c in good.contacts])
    n = np.array([c.normal for c in good.contacts])
    assert epsilon(p, n, good.mu) == pytest.approx(good.epsilon)


# ------------------------------------------------------------------------------------------ the arm
def _ik(model, world_pose, seed, iterations=100):
    """Arm joints placing the SDH mount at ``world_pose`` (base at the origin): damped least squares on
    three points of the mount."""
    kin = Kinematics(model)
    li = model.link_index("sdh_mount")
    offs = np.array([[0.0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]])
    target = offs @ world_pose[:3, :3].T + world_pose[:3, 3]
    q, arm = seed.copy(), np.arange(7)
    for _ in range(iterations):
        pos, jac = kin.attached(q, np.full(3, li), offs)
        err = (target - pos[0]).reshape(-1)
        ja = jac[0].reshape(9, -1)[:, arm]
        q[arm] = np.clip(q[arm] + ja.T @ np.linalg.solve(ja @ ja.T + 1e-4 * np.eye(9), err),
                         model.lower[arm], model.upper[arm])
    assert np.abs(err).max() < 1e-6
    return q


@pytest.fixture(scope="module")
def arm_plan(lwr4_sdh):
    """From 12 cm above the cylinder down to the grasp (0.6 s), then the fingers close (0.4 s); 1 ms samples."""
    grasp = _translation(*ARM_OBJECT_XY, CYL_H + PALM_GAP + SDH_PALM_FACE)
    grasp[:3, :3] = DOWN
    above = grasp.copy()
    above[2, 3] += 0.12
    q_above = _ik(lwr4_sdh, above, lwr4_sdh.home)
    q_grasp = _ik(lwr4_sdh, grasp, q_above)
    q_closed = q_grasp.copy()
    q_closed[7 + np.array(SDH_PROXIMAL)], q_closed[7 + np.array(SDH_DISTAL)] = 0.0, 0.1
    return np.vstack([q_above[None], _smoothstep(q_above, q_grasp, 601), _smoothstep(q_grasp, q_closed, 401)])


def _run_arm(model, plan, obstacles=(), params=FAST):
    return verify_grasp(model, plan, 0.001, _cylinder(), _translation(*ARM_OBJECT_XY), np.eye(4),
                        obstacles=obstacles, params=params)


def test_the_arm_grasps_and_lifts(lwr4_sdh, arm_plan):
    res = _run_arm(lwr4_sdh, arm_plan)
    assert res.success, res.reason
    assert abs(res.object_lift - FAST.lift_height) < LIFT_TOL
    assert res.lift_ik_error < 1e-4
    assert res.tracking_error_final < HOLD_TOL
    assert not res.collision.collided and res.collision.min_distance > 0  # above the table all the way


#: An LWR4 posture folded at the elbow (A4 at its -120 deg limit), from a Metamorphic grasp of the spray bottle
#: whose lift the clipped least squares left 25 mm short.
FOLDED_ARM = (0.89, 1.02, -0.42, -2.094, -1.6, 1.44, 2.68)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 3))
def test_a_joint_at_its_limit_hands_its_share_of_the_step_to_the_others(seed, n_blocked):
    # 3 task rows, 7 joints: with up to 3 of them pinned at a limit the others still span the task, so the step
    # must reach it exactly (up to the damping) without moving a pinned joint outwards.
    rng = np.random.default_rng(seed)
    jac, err = rng.normal(size=(3, 7)), rng.normal(scale=0.01, size=3)
    lower, upper = np.full(7, -10.0), np.full(7, 10.0)
    q = rng.uniform(-1.0, 1.0, 7)
    pinned = rng.choice(7, n_blocked, replace=False)
    at_upper = rng.random(n_blocked) < 0.5
    upper[pinned[at_upper]] = q[pinned[at_upper]]
    lower[pinned[~at_upper]] = q[pinned[~at_upper]]
    out = verify._limited_step(jac, err, q, lower, upper, 1e-12)
    assert np.all(out >= lower) and np.all(out <= upper)
    np.testing.assert_allclose(jac @ (out - q), err, atol=1e-8)
    # and without a pinned joint it is the plain damped least-squares step
    free = verify._limited_step(jac, err, q, np.full(7, -10.0), np.full(7, 10.0), 1e-12)
    np.testing.assert_allclose(free - q, np.linalg.lstsq(jac, err, rcond=None)[0], atol=1e-8)


def test_a_folded_arm_lifts_the_palm_straight_up(lwr4_sdh):
    q0 = lwr4_sdh.home.copy()
    q0[:7] = FOLDED_ARM
    arm, rise = np.arange(7), np.linspace(0.0, 0.15, 300)
    offset = np.asarray(lwr4_sdh.config["grasp_center"]["offset"], float)
    path, worst = verify._lift_path(lwr4_sdh, arm, q0, np.eye(4), "sdh_mount", offset, rise)
    assert worst < verify.LIFT_IK_TOL
    assert np.all(path >= lwr4_sdh.lower - 1e-12) and np.all(path <= lwr4_sdh.upper + 1e-12)
    kin = Kinematics(lwr4_sdh)
    li = np.array([lwr4_sdh.link_index("sdh_mount")])
    start = kin.attached(q0, li, offset[None], jacobian=False)[0][0, 0]
    end = kin.attached(path[-1], li, offset[None], jacobian=False)[0][0, 0]
    np.testing.assert_allclose(end - start, [0.0, 0.0, 0.15], atol=worst + 1e-9)


def test_a_plan_through_an_obstacle_is_reported(lwr4_sdh, arm_plan):
    # A small slab on the cylinder's axis, halfway between its top and the palm at the start: the open
    # fingers pass beside it, the descending palm hits it.
    kin = Kinematics(lwr4_sdh)
    palm_start = kin.link_pose(arm_plan[0], "sdh_mount")[0][2, 3] - SDH_PALM_FACE
    slab = Obstacle.box((0.03, 0.03, 0.01), _translation(*ARM_OBJECT_XY, (CYL_H + palm_start) / 2), name="slab")
    res = _run_arm(lwr4_sdh, arm_plan, obstacles=[slab])
    assert not res.success
    col = res.collision
    assert col.collided and "slab" in col.hits
    assert col.start_penetration == 0 and "sdh_palm_link" in col.links
    assert col.min_distance < 0 and col.max_force > FAST.obstacle_force
    assert 0 < col.first_time <= (len(arm_plan) - 1) * 0.001
    assert "collision during the approach with slab" in res.reason
    # stopping there: the same collision, the grasp failed, and closing, lift and shake were never simulated
    stop = _run_arm(lwr4_sdh, arm_plan, obstacles=[slab],
                    params=dataclasses.replace(FAST, stop_on_collision=True))
    assert not stop.success and "stopped there" in stop.reason
    assert stop.collision.to_dict() == col.to_dict()
    assert stop.steps < res.steps and np.isnan(stop.displacement) and stop.closing_joints == ()


# ------------------------------------------------------------------------------------------ joints
def test_hand_joints_from_the_kinematic_tree():
    lwr4_shadow = robots.load("lwr4_shadow")
    idx = hand_joint_indices(lwr4_shadow)
    assert [lwr4_shadow.actuated[i] for i in idx] == [a for a in lwr4_shadow.actuated if a.startswith("rh_")]
    model = robots.load("lwr4_sdh")
    assert hand_joint_indices(model) == tuple(range(7, 14))
    assert hand_joint_indices(robots.load("schunk_sdh")) == tuple(range(7))
    assert hand_joint_indices(model, ["sdh_knuckle_joint", 8]) == (7, 8)
    with pytest.raises(InvalidInputError, match="pass hand_joints"):
        hand_joint_indices(robots.load("kuka_lwr4"))
    with pytest.raises(InvalidInputError, match="not an actuated joint"):
        hand_joint_indices(model, ["nope"])


def test_closing_direction_follows_the_last_motion():
    model = robots.load("lwr4_shadow")
    ffj3, ffj2, wrj1 = (model.actuated.index(n) for n in ("rh_FFJ3", "rh_FFJ2", "rh_WRJ1"))
    q = np.repeat(model.home[None], 3, axis=0)
    q[:, ffj3] = [0.8, 0.0, 0.5]  # opened, then closed: final - first < 0, but the last motion closes
    q[:, ffj2] = [0.2, 0.2, 0.2 + 0.5 * 0.02]  # moved less than CLOSE_DIRECTION_TOL
    q[:, wrj1] = [0.0, 0.0, 0.3]  # the wrist moves the palm: never "closed"
    d = closing_directions(model, q, hand_joint_indices(model))
    assert d[ffj3] == 1 and d[ffj2] == 0 and d[wrj1] == 0
    assert (d[:7] == 0).all()


# ------------------------------------------------------------------------------------------ inputs
def _bad(model, kind):
    plan = _sdh_plan(model, _sdh_closed(model))
    args = dict(q_plan=plan, dt_plan=0.0025, object_mesh=_cylinder(), world_from_object=np.eye(4),
                base_pose=_sdh_base())
    kw = {}
    if kind == "shape":
        args["q_plan"] = plan[:, :-1]
    elif kind == "one row":
        args["q_plan"] = plan[:1]
    elif kind == "nan":
        plan[10, 2] = np.nan
    elif kind == "limits":
        plan[10, 0] = model.upper[0] + 0.1
    elif kind == "dt":
        args["dt_plan"] = 0.0
    elif kind == "pose":
        args["world_from_object"] = np.diag([2.0, 1.0, 1.0, 1.0])
    elif kind == "mesh":
        args["object_mesh"] = "cylinder"
    elif kind == "render":
        kw["params"] = VerifyParams(render=True)
    elif kind == "direction":
        kw["close_direction"] = np.full(model.dof, 0.5)
    return args, kw


@pytest.mark.parametrize("kind, match", [
    ("shape", "shape"), ("one row", "N >= 2"), ("nan", "finite"), ("limits", "outside"), ("dt", "dt_plan"),
    ("pose", "rigid"), ("mesh", "trimesh"), ("render", "out_dir"), ("direction", "close_direction")])
def test_malformed_input_raises(sdh, kind, match):
    args, kw = _bad(sdh, kind)
    with pytest.raises(InvalidInputError, match=match):
        verify_grasp(sdh, args["q_plan"], args["dt_plan"], args["object_mesh"], args["world_from_object"],
                     args["base_pose"], **kw)


def test_params_are_validated_and_round_trip():
    with pytest.raises(ConfigError, match="object_mass"):
        VerifyParams(object_mass=-1.0)
    with pytest.raises(ConfigError, match="unknown"):
        VerifyParams.from_dict({"object_mas": 1.0})
    assert VerifyParams.from_dict(json.loads(json.dumps(FAST.to_dict()))) == FAST
    for bad in ({"grip_squeeze": -0.1}, {"grip_squeeze": float("nan")}, {"wedge_slope": 1.5}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            VerifyParams(**bad)
    loose = dataclasses.replace(FAST, grip_squeeze=None, contact_timestep=None)
    assert VerifyParams.from_dict(json.loads(json.dumps(loose.to_dict()))) == loose
    for bad in (0.0, -1e-3, float("nan"), "fine"):
        with pytest.raises(ConfigError, match="contact_timestep"):
            VerifyParams(contact_timestep=bad)


def test_the_contact_step_keeps_the_protocols_durations(sdh, good):
    """From the closing on the world steps at ``contact_timestep``: the same simulated durations (settle, the
    plan, the closing, the lift profile) in more steps; with the contact step equal to the step (the SDH's own,
    None), the very run of a single step throughout, and the result records the step used."""
    from electrograsp.sim.verify import _rise_profile

    n_app = math.ceil((len(_sdh_plan(sdh, _sdh_closed(sdh))) - 1) * 0.0025 / FAST.timestep - 1e-9)
    n_before, before_s = round(FAST.settle_s / FAST.timestep) + n_app, FAST.settle_s + n_app * FAST.timestep
    fine = dataclasses.replace(FAST, contact_timestep=FAST.timestep / 2)
    assert sdh.contact_timestep is None  # the SDH steps at the verification's step throughout by default
    for res, dt in ((_run_sdh(sdh, _sdh_closed(sdh), fine), fine.contact_timestep), (good, FAST.timestep)):
        rise = len(_rise_profile(FAST, dt)[0]) * dt
        assert res.sim_time == pytest.approx(before_s + res.closing_time + rise, abs=1e-9)
        assert res.steps == n_before + round((res.sim_time - before_s) / dt)
    same = good.to_dict()
    alike = _run_sdh(sdh, _sdh_closed(sdh), dataclasses.replace(FAST, contact_timestep=FAST.timestep)).to_dict()
    assert same["params"]["contact_timestep"] == alike["params"]["contact_timestep"] == FAST.timestep
    for d in (same, alike):
        d.pop("wall_time")
    assert same == alike


# ------------------------------------------------------------------------------------------ scene
def test_a_concave_object_keeps_its_finger_gap(tmp_path):
    # The spray bottle's trigger hangs 16 mm in front of the neck (x from 14 to 30 mm, z 0.17 .. 0.20 m):
    # a ray through that gap misses the V-HACD compound and hits the plain convex hull.
    mesh = spray_bottle()
    rays = [([0.022, -0.2, z], [0.022, 0.2, z]) for z in np.linspace(0.175, 0.195, 5)]
    hit = {}
    with capture_native_output(), bullet_client() as client:
        for method in ("auto", "hull"):
            col, used = _scene.object_collision_shape(client, mesh, method, tmp_path)
            body = client.createMultiBody(1.0, col, -1, [0, 0, 0])
            hit[used] = [r[0] == body for r in client.rayTestBatch([a for a, _ in rays], [b for _, b in rays])]
            client.removeBody(body)
    assert not any(hit["vhacd"]) and all(hit["hull"])
    assert len(list(tmp_path.glob("vhacd-*.obj"))) == 1  # cached


TINY = VerifyParams(settle_s=0.05, close_s=0.1, lift_height=0.02, lift_speed=0.2, hold_s=0.05, shake_s=0.0,
                    final_s=0.05)


@pytest.mark.parametrize("name", robots.available())
def test_every_robot_runs_in_the_scene(name, capfd):
    model = robots.load(name)
    hand = None
    if name == "kuka_lwr4":
        hand = [6]
    elif name == "human_hand":
        hand = [a for a in model.actuated if not a.startswith("hh_wrist")]
    far = _translation(2.0, 0.0, 0.0)
    res = verify_grasp(model, np.vstack([model.home, model.home]), 0.01, _cylinder(), far, np.eye(4),
                       params=TINY, hand_joints=hand)
    out = capfd.readouterr()
    text = (out.out + out.err).lower()
    assert "warning" not in text and "error" not in text, text
    assert not res.success  # nothing to hold
    assert res.tracking_error_final < HOLD_TOL
    assert res.lift_ik_error < 1e-4


def test_rendering_writes_frames_a_video_and_the_result(sdh, tmp_path):
    from electrograsp.sim import Camera

    cam = Camera(width=64, height=48, distance=0.5)
    params = dataclasses.replace(TINY, camera=cam, render=True, video=True, fps=10.0, png_stride=3)
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "frame_99999.png").write_bytes(b"stale")
    res = _run_sdh(sdh, _sdh_closed(sdh), params=params, out_dir=tmp_path)
    # a frame every 1 / fps simulated seconds, whatever the step (the contact phases step twice as often)
    n_frames = int(cv2.VideoCapture(res.video).get(cv2.CAP_PROP_FRAME_COUNT))
    assert abs(n_frames - res.sim_time * params.fps) <= 1
    assert len(res.frames) == -(-n_frames // params.png_stride) + ((n_frames - 1) % params.png_stride != 0)
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == sorted(p.split("/")[-1] for p in res.frames)
    img = cv2.imread(res.frames[-1])
    assert img.shape == (cam.height, cam.width, 3) and img.std() > 0
    cap = cv2.VideoCapture(res.video)
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == n_frames
    cap.release()
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["success"] == res.success and saved["steps"] == res.steps and saved["video"] == res.video
    assert not [p for p in tmp_path.iterdir() if "tmp" in p.name]
