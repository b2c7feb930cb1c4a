"""Grasp transfer: correspondence, encoding, base placement, and a short transfer end to end."""

from __future__ import annotations

import numpy as np
import pytest

from electrograsp import robots
from electrograsp.electrostatics import BakeParams, charge
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics
from electrograsp.objects import named
from electrograsp.transfer import (
    arm_joints,
    closing_direction,
    encode,
    encode_demonstration,
    fingertip_mapping,
    joint_mapping,
    load_plan,
    palm_pair,
    place_base,
    plan_transfer,
    point_pairs,
    profile,
    standing_frame,
)
from electrograsp.transfer.grasp_pose import GraspPoseParams
from electrograsp.transfer.placement import BasePlacement, placement_cost
from electrograsp.transfer.plan import LOCATED_APART, _angle
from electrograsp.transfer.scene import planning_scene

T = 30  # AICO steps of the test transfers (the demos use 100)
#: The icosphere's facets lie at most this far inside the sphere through its vertices [m] (radius 4 cm, 5120 faces:
#: the sagitta of a 6 mm edge, 0.1 mm, with room for the field line's last step).
SPHERE_CHORD = 5e-4
#: The located start's fingertips reach their points within this [m]: the damped IK's residual (1.7 mm measured).
LOCATED_REACH = 0.003
#: ... and their (u, v) is then within this of the targets [rad] (0.02 measured: the tips' pads sit on the facets,
#: where the baked grid's (u, v) is interpolated).
LOCATED_UV = 0.05
#: With a palm target the robot's palm centre ends within this of the human's far direction [rad] (0.044 measured at
#: rho 30 on the sphere; without one, 0.76: the fingertips' targets leave the palm free to turn about the object).
PALM_UV = 0.1
#: A short transfer's fingertips end within this of their targets' (u, v), median [rad] (the report asks 0.1 of the
#: full-length plans; T = 30 with 25 sweeps here).
TIPS_UV = 0.12


@pytest.fixture(scope="module")
def demo(sphere_capture):
    return sphere_capture[2].demonstration()


@pytest.fixture(scope="module")
def sphere_field(tmp_path_factory):
    """The sphere's field, baked with a box big enough for the whole reach (margin 2 x its size)."""
    cache = tmp_path_factory.mktemp("cache")
    return charge(named("sphere"), cache=cache).bake(params=BakeParams(resolution=32, margin=2.0), cache=cache)


def test_finger_correspondence_follows_each_robots_finger_map():
    human = robots.load("human_hand")
    sdh = {(p.human, p.robot) for p in point_pairs(human, robots.load("lwr4_sdh"))}
    assert sdh == {("thumb_tip", "thumb_tip"), ("index_tip", "finger1_tip"), ("middle_tip", "finger2_tip")}
    shadow = point_pairs(human, robots.load("lwr4_shadow"), kinds=("tip", "pip"))
    assert {p.robot for p in shadow} >= {"index_tip", "little_tip", "thumb_tip", "index_pip"}
    assert all(p.human.split("_")[0] == p.robot.split("_")[0] for p in shadow)  # identity finger map
    with pytest.raises(InvalidInputError, match="no interaction points"):
        point_pairs(human, robots.load("lwr4_sdh"), kinds=("knuckle",))


def test_encoding_is_the_fields_coordinates_at_the_hands_points(demo, sphere_field):
    enc, q = encode_demonstration(demo, sphere_field, 11)
    model = demo.model()
    pts = Kinematics(model).points(q) @ demo.object_from_world()[:3, :3].T + demo.object_from_world()[:3, 3]
    assert np.allclose(enc.points, pts)
    assert np.allclose(enc.uvp.reshape(-1, 3), sphere_field.coordinates(pts.reshape(-1, 3)))
    # On a sphere the field lines are radial: (u, v) is the direction of the point from the centre.
    d = enc.points / np.linalg.norm(enc.points, axis=-1, keepdims=True)
    assert np.abs(np.sin(enc.uvp[..., 1]) - d[..., 2]).max() < 1e-2
    # phi = R / r outside a charged sphere at 1 V
    r = np.linalg.norm(enc.points, axis=-1)
    outside = r > 0.045
    assert np.abs(enc.uvp[..., 2][outside] - 0.04 / r[outside]).max() < 2e-2


def _home_centre(model):
    gc = model.config["grasp_center"]
    return Kinematics(model).attached(model.home, [model.link_index(gc["link"])], [gc["offset"]],
                                      jacobian=False)[0][0, 0]


def test_base_is_placed_on_the_table_facing_the_object_on_the_search_grid(demo, sphere_field):
    enc, _ = encode_demonstration(demo, sphere_field, 11)
    model = robots.load("lwr4_sdh")
    table = (demo.object_from_world() @ np.array([0, 0, 0, 1.0]))[2]
    params = BasePlacement()
    base = place_base(model, enc, table, params=params)
    assert np.isclose(base[2, 3], table) and np.allclose(base[:3, :3] @ base[:3, :3].T, np.eye(3))
    assert np.allclose(base[:3, 2], [0, 0, 1])  # upright: a yaw only
    assert np.linalg.norm(base[:2, 3]) >= params.min_distance - 1e-9
    end = enc.grasp_centre[-1, :2]
    reach = np.linalg.norm(base[:2, 3] - end)
    assert np.isclose(reach, params.reaches, atol=1e-9).any()
    # The bearing about the grasp centre, from the direction the human came from, is one of the grid's.
    back = enc.grasp_centre[0, :2] - end
    way = (base[:2, 3] - end) / reach
    bearing = np.degrees(np.arctan2(back[0] * way[1] - back[1] * way[0], back @ way))
    assert np.isclose(bearing, params.bearings_deg, atol=1e-6).any()
    # The home grasp centre lies from the base towards the object's grasp centre.
    towards = (base[:3, :3] @ _home_centre(model))[:2]
    assert towards @ -way / np.linalg.norm(towards) > 1 - 1e-9


def test_base_placement_keeps_the_naive_grasp_off_the_limits_and_the_table(demo, sphere_field):
    """The chosen base costs least over the whole grid (the grid's cost recomputed here), and costs less than
    one too close to the grasp (0.5 m, where the LWR4's elbow folds towards its limit)."""
    enc, _ = encode_demonstration(demo, sphere_field, 11)
    model = robots.load("lwr4_sdh")
    table = (demo.object_from_world() @ np.array([0, 0, 0, 1.0]))[2]
    pairs = point_pairs(demo.model(), model)
    world = demo.world_from_object

    def scene(b):
        return planning_scene([], np.linalg.inv(b), table, world)

    params = BasePlacement(preference=0.0)
    base = place_base(model, enc, table, pairs, scene_at=scene, params=params)
    chosen = placement_cost(model, enc, pairs, base, scene(base), params)
    for reach in params.reaches:
        for bearing in params.bearings_deg:
            grid = BasePlacement(reaches=(reach,), bearings_deg=(bearing,), preference=0.0)
            other = place_base(model, enc, table, pairs, scene_at=scene, params=grid)
            if not np.isclose(np.linalg.norm(other[:2, 3] - enc.grasp_centre[-1, :2]), reach):
                continue  # inside min_distance: not a candidate
            assert chosen["total"] <= placement_cost(model, enc, pairs, other, scene(other), params)["total"] + 1e-9
    assert chosen["limits"] < 0.5 and chosen["clearance"] < 0.5  # within the margins, nearly


def test_a_short_transfer_reaches_the_human_coordinates_and_round_trips(demo, sphere_field, tmp_path):
    prof = profile("three_finger", T=T, max_iterations=25)
    plan = plan_transfer(demo, "lwr4_sdh", sphere_field, prof)
    model = robots.load("lwr4_sdh")
    assert plan.q.shape == (T + 1, model.dof) and np.isfinite(plan.q).all()
    assert (plan.q >= model.lower - 1e-9).all() and (plan.q <= model.upper + 1e-9).all()
    # The plan's own encoding is the field's at its points (the reported error is what it looks like).
    planned = encode(sphere_field, model, plan.q, plan.t, object_from_base=plan.object_from_base,
                     points=[p.robot for p in plan.pairs])
    assert np.allclose(planned.uvp, plan.planned.uvp)
    h = plan.human.select([p.human for p in plan.pairs]).uvp
    err = _angle(planned.uvp[-1], h[-1])
    assert np.allclose(err, plan.uv_error()[-1]) and np.median(err) < TIPS_UV
    assert plan.aico["cost"] < plan.aico["cost_start"]
    # on the demonstrated object the human's points have the targets' coordinates: no located start
    grasp = plan.aico["grasp_pose"]
    assert grasp["located_apart_rad"] < LOCATED_APART / 10 and grasp["start"] != "located"
    assert len(grasp["start_costs"]) == 2 + (grasp["cost"] > GraspPoseParams().restart_cost)
    # The smoothed plan (the staged execution) starts at the plan's start and ends with the arm at the grasp and
    # each finger at the grasp or short of it (opened against its closing direction), within the limits.
    assert np.allclose(plan.smooth_q[0], plan.q[0], atol=1e-6)
    arm = arm_joints(model)
    assert np.allclose(plan.smooth_q[-1][arm], plan.q[-1][arm], atol=1e-3)
    assert np.all((plan.smooth_q[-1] - plan.q[-1]) * closing_direction(model) <= 1e-6)
    assert np.all(plan.smooth_q >= model.lower - 1e-9) and np.all(plan.smooth_q <= model.upper + 1e-9)
    path = tmp_path / "plan.npz"
    plan.save(path)
    back = load_plan(path)
    assert np.array_equal(back.q, plan.q) and back.pairs == plan.pairs and back.summary() == plan.summary()
    # the plan's closing is the kinematic one on the fingers that close, and the file keeps it
    kinematic = closing_direction(model)
    assert np.all((plan.close_direction == 0) | (plan.close_direction == kinematic)) and np.any(plan.close_direction)
    assert np.array_equal(back.close_direction, plan.close_direction)


def test_the_same_encoding_plans_onto_another_object_without_retuning(demo, sphere_field, tmp_path_factory):
    """Sphere demonstration -> soda can: the coordinates, not the positions, are the targets."""
    prof = profile("paper", T=T, max_iterations=15)
    human, _ = encode_demonstration(demo, sphere_field, T + 1)
    cache = tmp_path_factory.mktemp("can")
    can = charge(named("soda_can"), cache=cache).bake(params=BakeParams(resolution=32, margin=2.0), cache=cache)
    # The can stands where the sphere stood: the demonstration's positions move into the can's frame.
    moved = standing_frame(named("sphere").bounds, named("soda_can").bounds)
    plan = plan_transfer(demo, "lwr4_sdh", can, prof, human=human.moved(moved),
                         world_from_object=demo.world_from_object @ np.linalg.inv(moved))
    assert plan.object_name == "sphere" and np.isfinite(plan.q).all()
    assert np.array_equal(plan.human.uvp, human.uvp)
    bottom = plan.world_from_object @ np.array([0.0, 0.0, named("soda_can").bounds[0, 2], 1.0])
    table = demo.world_from_object @ np.array([0.0, 0.0, named("sphere").bounds[0, 2], 1.0])
    assert bottom[2] == pytest.approx(table[2])  # on the same table
    assert np.median(plan.uv_error()[-1]) < 0.3
    # on the can the sphere's fingertips have other coordinates: the grasp is solved from the located start too
    grasp = plan.aico["grasp_pose"]
    assert grasp["located_apart_rad"] > LOCATED_APART and len(grasp["start_costs"]) >= 3


def test_a_palm_target_turns_the_palm_to_where_the_human_palm_faced(demo, sphere_field):
    """On a sphere the fingertips' (u, v) leave the hand free to turn about the object; the palm centre's (u, v)
    target (the human's palm centre's, by role) fixes it: the palm ends at the human palm's far direction."""
    model = robots.load("lwr4_sdh")
    pair = palm_pair(demo.model(), model)
    assert pair is not None and pair.human == "palm_center" and pair.robot == "palm_center"

    def palm_error(palm_uv: float):
        prof = profile("three_finger", T=T, max_iterations=25, palm_uv=palm_uv)
        plan = plan_transfer(demo, model, sphere_field, prof, smooth_plan=False)
        got = encode(sphere_field, model, plan.q[-1:], plan.t[-1:], object_from_base=plan.object_from_base,
                     points=[pair.robot])
        return plan, float(_angle(got.uvp[0], plan.human.select([pair.human]).uvp[-1])[0])

    free, free_err = palm_error(0.0)
    held, held_err = palm_error(30.0)
    assert "palm_uv" not in free.aico["task_costs_final"] and "palm_uv" in held.aico["task_costs_final"]
    assert held_err < PALM_UV < free_err
    assert np.median(held.uv_error()[-1]) < TIPS_UV  # and the fingertips still meet theirs


def test_baselines_track_what_they_map(demo, sphere_field):
    enc, qh = encode_demonstration(demo, sphere_field, 11)
    model = robots.load("lwr4_sdh")
    table = (demo.object_from_world() @ np.array([0, 0, 0, 1.0]))[2]
    base = place_base(model, enc, table)
    pairs = point_pairs(demo.model(), model)
    q = fingertip_mapping(enc, pairs, model, base)
    pts = encode(sphere_field, model, q, enc.t, object_from_base=base, points=[p.robot for p in pairs]).points
    target = enc.select([p.human for p in pairs]).points
    assert np.median(np.linalg.norm(pts - target, axis=-1)) < 0.03  # within the hands' size difference
    qj = joint_mapping(enc, qh, demo.model(), model, base)
    assert qj.shape == (11, model.dof) and np.isfinite(qj).all()


@pytest.mark.parametrize("name", ["lwr4_sdh", "lwr4_shadow", "lwr4_metamorphic", "schunk_sdh"])
def test_arm_and_hand_joints_come_from_the_kinematic_tree(name):
    """The arm's joints are those moving the hand's mount (the LWR4's seven on a composed robot, none on a bare
    hand); no hand joint moves the mount; finger links are moved by closing joints, the hand's links by every
    arm joint."""
    from electrograsp.transfer import hand_joints
    from electrograsp.transfer._joints import finger_links, hand_links

    model = robots.load(name)
    kin = Kinematics(model)
    arm, hand = arm_joints(model, kin), hand_joints(model, kin)
    assert sorted([*arm, *hand]) == list(range(model.dof))
    mount = (model.config.get("compose") or {}).get("parent_link")
    if mount is None:
        assert len(arm) == 0
    else:
        assert [model.actuated[j] for j in arm] == [f"lwr4_a{k}_joint" for k in range(1, 8)]
        cols = [model.joint_names.index(model.actuated[j]) for j in hand]
        assert not kin.ancestors[model.link_index(mount), cols].any()
    fingers, links = finger_links(model, kin), hand_links(model, kin)
    assert set(fingers) <= set(links) and len(fingers) < len(links)  # the palm is no finger
    tips = {model.link_names[kin.point_links[model.point_index(p.name)]] for p in model.points
            if p.role.endswith("_tip")}
    assert tips <= set(fingers)


def test_precision_style_puts_the_whole_uv_weight_on_the_last_step():
    """A (u, v) target at the last step only (precision) weighs there what the per-step schedule spreads over the
    motion: the same total, so the style pulls as hard against force closure as the paper profile's targets do."""
    from electrograsp.transfer.plan import uv_weights

    for steps in (31, 41, 101):
        paper, precision = profile("paper", T=steps - 1), profile("precision", T=steps - 1)
        spread, final = uv_weights(paper, steps), uv_weights(precision, steps)
        assert np.all(np.diff(spread) >= 0) and spread[-1] == pytest.approx(paper.uv)
        assert np.flatnonzero(final).tolist() == [steps - 1]
        assert final.sum() == pytest.approx(precision.uv / paper.uv * spread.sum())


def test_the_located_start_puts_the_fingertips_where_their_target_field_lines_meet_the_sphere(demo, sphere_field):
    """The located start inverts the electric coordinates: on a sphere the field lines are radial, so the surface
    point with coordinates (u, v) is the centre plus R (cos v cos u, cos v sin u, sin v). The SDH's fingertips go
    there from the naive transfer's grasp (IK), and their (u, v) is then the human's."""
    from electrograsp.transfer.baselines import naive_transfer
    from electrograsp.transfer.plan import _located_start

    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    human, _ = encode_demonstration(demo, sphere_field, T + 1)
    pairs = point_pairs(demo.model(), model)
    base = place_base(model, human, (demo.object_from_world() @ np.array([0, 0, 0, 1.0]))[2], pairs)
    goal = human.select([p.human for p in pairs]).uvp[-1]
    u, v = goal[:, 0], goal[:, 1]
    sphere = named("sphere")
    radius = (sphere.bounds[1, 0] - sphere.bounds[0, 0]) / 2.0
    expected = sphere.bounds.mean(axis=0) + radius * np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u),
                                                                      np.sin(v)])
    surface = sphere_field.obj.from_coordinates(goal[:, :2])
    assert np.linalg.norm(surface - expected, axis=1).max() < SPHERE_CHORD
    q0 = naive_transfer(model, human, pairs, base)[1]
    points = [p.robot for p in pairs]
    q = _located_start(model, kin, surface, points, base, q0)
    assert (q >= model.lower).all() and (q <= model.upper).all()

    def tips(q):
        return kin.points(q[None])[0][[model.point_index(n) for n in points]] @ base[:3, :3].T + base[:3, 3]

    # the naive grasp is 8-29 mm off; the located one reaches the points to the IK's damping
    assert np.linalg.norm(tips(q) - expected, axis=1).max() < LOCATED_REACH
    assert np.linalg.norm(tips(q0) - expected, axis=1).max() > 2 * LOCATED_REACH
    now = encode(sphere_field, model, q[None], human.t[-1:], object_from_base=base, points=points).uvp[0]
    was = encode(sphere_field, model, q0[None], human.t[-1:], object_from_base=base, points=points).uvp[0]
    assert _angle(now, goal).max() < LOCATED_UV and _angle(was, goal).max() > 2 * LOCATED_UV
