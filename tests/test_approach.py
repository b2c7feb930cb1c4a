"""Staged grasp execution: pre-shape clearance, a straight approach with the palm's orientation kept, a
collision-free reach, and the frame that stands another object where the demonstrated one stood."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh

from electrograsp import robots
from electrograsp.errors import InvalidInputError
from electrograsp.kinematics import Kinematics, obstacle_from_mesh
from electrograsp.kinematics.collision import CollisionModel, obstacle_box
from electrograsp.objects import named
from electrograsp.transfer import Encoding, closing_direction, standing_frame
from electrograsp.transfer._ik import track
from electrograsp.transfer._joints import hand_joints
from electrograsp.transfer.approach import ApproachParams, execute_grasp
from electrograsp.transfer.plan import rigid_links, table_box

#: Straightness of the approach line and constancy of the palm's orientation along it (IK tolerances).
LINE_TOL = 2e-3  # [m]
TURN_TOL_DEG = 1.0
#: The set-up's grasp centre above the sphere's centre [m]: the fingers at home cut into the sphere, the palm clears it.
GRASP_HEIGHT = 0.02
#: How far the through-the-object plan drives the grasp centre down [m].
SINK_M = 0.05
#: Knots of that plan's reach before refinement.
COARSE_REACH_KNOTS = 4
#: How far the too-deep grasp's palm sits below the set-up's [m]: no opening of the fingers then keeps them out of
#: the sphere; at NEAR_M they pass it, closer than the clearance.
DEEP_M, NEAR_M = 0.03, 0.02


@pytest.fixture(scope="module")
def top_grasp():
    """The SDH over a 4 cm sphere standing on a table, grasp centre GRASP_HEIGHT over the sphere's centre, palm normal
    down, fingers at home (which cuts into the sphere: the pre-shape must open them)."""
    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    mesh = named("sphere")
    table_z = float(mesh.bounds[0, 2])
    base = np.eye(4)
    base[:3, :3] = np.diag([-1.0, -1.0, 1.0])  # the LWR4's home reaches along its -x: turned to face the sphere
    base[:3, 3] = [-0.55, 0.0, table_z]
    gc = model.config["grasp_center"]
    gl = model.link_index(gc["link"])
    palm = model.point_index("palm_center")
    links = np.array([gl, kin.point_links[palm]])
    offs = np.vstack([gc["offset"], kin.point_offsets[palm]])
    home = kin.attached(model.home, links, offs, jacobian=False)[0][0]
    depth = np.linalg.norm(home[0] - home[1])
    start = home @ base[:3, :3].T + base[:3, 3]
    goal = np.array([[0.0, 0.0, GRASP_HEIGHT], [0.0, 0.0, GRASP_HEIGHT + depth]])
    path = start[None] + np.linspace(0.0, 1.0, 30)[:, None, None] * (goal - start)[None]
    grasp = track(model, kin, links, offs, path, np.ones(2), model.home, base_pose=base)[-1]
    reached = kin.attached(grasp, links, offs, jacobian=False)[0][0] @ base[:3, :3].T + base[:3, 3]
    assert np.abs(reached - goal).max() < 1e-3  # the set-up itself is right
    q_plan = model.home + np.linspace(0.0, 1.0, 21)[:, None] * (grasp - model.home)
    inv = np.linalg.inv(base)
    obj = obstacle_from_mesh(mesh, inv)
    scene = [obstacle_from_mesh(table_box(table_z), inv)]
    return model, kin, mesh, base, table_z, q_plan, obj, scene


def test_pre_shape_clears_the_object_and_the_closing_stops_short(top_grasp):
    model, kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    p = ApproachParams()
    ex = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene, params=p)
    cm = CollisionModel(model, kin)
    fingers = [n for n in model.link_names if n not in rigid_links(model)]
    prims = cm.prims_of(fingers)
    before = cm.obstacle_distances_batch(q_plan[-1:], [obj], gradient=False, prims=prims).distance.min()
    assert before < p.clearance  # the planned grasp's fingers are close (else the test proves nothing)
    at_open = cm.obstacle_distances_batch(ex.q_open[None], [obj], gradient=False, prims=prims).distance.min()
    assert at_open >= p.clearance - 1e-6
    at_end = cm.obstacle_distances_batch(ex.q[-1][None], [obj], gradient=False, prims=prims).distance.min()
    assert p.contact_gap - 1e-6 <= at_end <= at_open
    # Opening only moves closing joints, against their closing direction.
    closing = closing_direction(model)
    moved = ex.q_open - ex.q_grasp
    assert np.all(moved[closing == 0] == 0)
    assert np.all(moved * closing <= 1e-12)


def test_a_finger_the_grasp_closes_the_other_way_pre_shapes_the_other_way(top_grasp):
    """A grasp closing that extends a finger onto the object (:func:`grasp_closing`'s aim rule) has it pre-shape by
    flexing, away from where its closing goes; the other fingers open as under the kinematic closing."""
    model, _kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    closing = closing_direction(model)
    plain = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene)
    turned = closing.copy()
    j = model.actuated.index("sdh_finger1_proximal_joint")
    turned[j] = -turned[j]
    ex = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene, close_direction=turned)
    moved = ex.q_open - ex.q_grasp
    assert moved[j] * turned[j] < -0.1  # opened against the grasp's own closing, i.e. flexed
    assert (plain.q_open[j] - plain.q_grasp[j]) * closing[j] < -0.1  # where the kinematic opening extends it
    # (the arm may back the grasp off along the approach, the flexed finger being nearer the sphere)
    hand = hand_joints(model)
    assert np.all(moved[hand] * turned[hand] <= 1e-12) and np.all(moved[hand][closing[hand] == 0] == 0)
    with pytest.raises(InvalidInputError, match="close_direction"):
        execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene, close_direction=closing[:3])


def test_approach_is_a_straight_line_along_the_palm_normal_without_turning(top_grasp):
    model, kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    p = ApproachParams()
    ex = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene, params=p)
    line = ex.q[ex.pre_grasp:ex.contact + 1]
    gl = model.link_index(model.config["grasp_center"]["link"])
    poses = kin.link_poses(line)[:, gl]
    pos = poses[:, :3, :3] @ np.asarray(model.config["grasp_center"]["offset"]) + poses[:, :3, 3]
    pos = pos @ base[:3, :3].T + base[:3, 3]
    # From the pre-grasp down to the grasp: top grasp, so the line goes straight down by the retreat.
    d = pos[-1] - pos[0]
    assert np.linalg.norm(d) == pytest.approx(p.retreat, abs=LINE_TOL)
    assert d / np.linalg.norm(d) @ np.array([0.0, 0.0, -1.0]) > 0.99
    off_line = np.cross(pos - pos[0], d / np.linalg.norm(d))
    assert np.linalg.norm(off_line, axis=1).max() < LINE_TOL
    rel = np.einsum("ji,kjl->kil", poses[0, :3, :3], poses[:, :3, :3])
    angle = np.degrees(np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert angle.max() < TURN_TOL_DEG


def test_reach_starts_at_the_plans_start_and_keeps_every_link_off_object_and_table(top_grasp):
    model, kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    ex = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=scene)
    assert np.allclose(ex.q[0], q_plan[0])
    cm = CollisionModel(model, kin)
    reach = ex.q[:ex.pre_grasp + 1]
    # Dense in joint space between the knots (ruckig passes through them, close to straight in between).
    dense = np.concatenate([a + np.linspace(0, 1, 10)[:, None] * (b - a) for a, b in zip(reach[:-1], reach[1:],
                                                                                          strict=True)])
    d = cm.obstacle_distances_batch(dense, [obj, *scene], gradient=False).distance
    assert d.min() > 0.0


def test_a_plan_through_the_object_gets_a_reach_around_it(top_grasp):
    """The plan's middle drives the palm down through the sphere: the re-planned reach (refined where its path
    between knots still comes close) keeps every link ApproachParams.reach_min_clearance off it, densely."""
    model, kin, mesh, base, table_z, q_plan, obj, scene = top_grasp
    gc = model.config["grasp_center"]
    links = np.array([model.link_index(gc["link"])])
    offs = np.asarray(gc["offset"], float)[None]
    grasp = q_plan[-1]
    at = kin.attached(grasp, links, offs, jacobian=False)[0][0] @ base[:3, :3].T + base[:3, 3]
    sink = at[None] + np.linspace(0.0, 1.0, 10)[:, None, None] * np.array([0.0, 0.0, -SINK_M])
    through = track(model, kin, links, offs, sink, np.ones(1), grasp, base_pose=base)[-1]
    cm = CollisionModel(model, kin)
    assert cm.obstacle_distances_batch(through[None], [obj], gradient=False).distance.min() < -0.01  # it is through
    s = np.linspace(0.0, 1.0, 21)[:, None]
    plan = np.where(s < 0.5, q_plan[0] + 2 * s * (through - q_plan[0]), through + (2 * s - 1) * (grasp - through))
    plan[-1] = grasp
    p = ApproachParams(reach_knots=COARSE_REACH_KNOTS)  # coarse: the first solve's path cuts between its knots
    ex = execute_grasp(model, plan, obj, base_pose=base, table_z=table_z, scene=scene, params=p)
    reach = ex.q[:ex.pre_grasp + 1]
    dense = np.concatenate([a + np.linspace(0, 1, 10)[:, None] * (b - a) for a, b in zip(reach[:-1], reach[1:],
                                                                                          strict=True)])
    d = cm.obstacle_distances_batch(dense, [obj], gradient=False).distance.min()
    assert d > p.reach_min_clearance - LINE_TOL


def test_a_grasp_no_pre_shape_clears_backs_off_along_the_approach(top_grasp):
    """The palm planned DEEP_M too deep: every opening of the fingers leaves them in the sphere (checked with the
    back-off off). The executed grasp backs off straight along the approach line, by at most max_backoff,
    until the open hand clears it by the clearance. At NEAR_M the open hand passes closer than the clearance
    but outside: the planned grasp is kept."""
    model, kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    gc = model.config["grasp_center"]
    links = np.array([model.link_index(gc["link"])])
    offs = np.asarray(gc["offset"], float)[None]
    at = kin.attached(q_plan[-1], links, offs, jacobian=False)[0][0] @ base[:3, :3].T + base[:3, 3]

    def centre(q):
        return kin.attached(q, links, offs, jacobian=False)[0][0][0] @ base[:3, :3].T + base[:3, 3]

    p = ApproachParams()
    for sink in (DEEP_M, NEAR_M):
        down = at[None] + np.linspace(0.0, 1.0, 10)[:, None, None] * np.array([0.0, 0.0, -sink])
        grasp = track(model, kin, links, offs, down, np.ones(1), q_plan[-1], base_pose=base)[-1]
        plan = q_plan[0] + np.linspace(0.0, 1.0, len(q_plan))[:, None] * (grasp - q_plan[0])
        stuck = execute_grasp(model, plan, obj, base_pose=base, table_z=table_z, scene=scene,
                              params=ApproachParams(max_backoff=0.0))
        ex = execute_grasp(model, plan, obj, base_pose=base, table_z=table_z, scene=scene, params=p)
        shift = centre(ex.q[ex.contact]) - centre(grasp)
        if sink == DEEP_M:
            assert stuck.finger_clearance < 0.0  # the set-up's premise
            assert ex.finger_clearance >= p.clearance - 1e-6
            assert 0.0 < np.linalg.norm(shift) <= p.max_backoff + LINE_TOL
            assert shift / np.linalg.norm(shift) @ ex.retreat_direction < -0.99  # out along the line (top: up)
        else:
            assert 0.0 < stuck.finger_clearance < p.clearance
            assert ex.finger_clearance == stuck.finger_clearance
            assert np.linalg.norm(shift) < LINE_TOL


def test_bad_plans_and_parameters_are_refused(top_grasp):
    model, _kin, _mesh, base, table_z, q_plan, obj, _scene = top_grasp
    with pytest.raises(InvalidInputError, match="q_plan of shape"):
        execute_grasp(model, q_plan[:, :5], obj, base_pose=base, table_z=table_z)
    with pytest.raises(InvalidInputError, match="contact_gap < clearance"):
        ApproachParams(contact_gap=0.02, clearance=0.01)
    with pytest.raises(InvalidInputError, match="retreat"):
        ApproachParams(retreat=0.0)
    with pytest.raises(InvalidInputError, match="max_backoff"):
        ApproachParams(max_backoff=-0.01)
    with pytest.raises(InvalidInputError, match="min_retreat <= retreat"):
        ApproachParams(retreat=0.02, min_retreat=0.03)


def test_standing_frame_levels_the_bottoms_and_moved_round_trips():
    sphere, can = named("sphere"), named("soda_can")
    t = standing_frame(can.bounds, sphere.bounds)  # the can's frame -> the sphere's
    bottom_can = np.array([0.0, 0.0, can.bounds[0, 2], 1.0])
    assert (t @ bottom_can)[2] == pytest.approx(sphere.bounds[0, 2])
    rng = np.random.default_rng(3)
    enc = Encoding(np.arange(4.0), ("a", "b"), rng.normal(size=(4, 2, 3)), rng.normal(size=(4, 2, 3)),
                   rng.uniform(size=4), rng.normal(size=(4, 3)), np.zeros((4, 2), bool))
    back = enc.moved(t).moved(np.linalg.inv(t))
    assert np.allclose(back.points, enc.points) and np.allclose(back.grasp_centre, enc.grasp_centre)
    assert np.array_equal(enc.moved(t).uvp, enc.uvp)  # the coordinates are the field's: unchanged


def test_table_obstacle_is_the_table_box_with_a_depth_in_penetration():
    """The table as an fcl box: the same distances as its mesh where the robot is clear of it, and the exact
    (negative, finite) depth where a link sinks in (the mesh's is an estimate, see test_kinematics)."""
    from electrograsp.transfer.scene import table_obstacle

    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model, Kinematics(model))
    q = model.home
    for table_z, sinks in ((-0.05, False), (0.05, True)):  # below the base; 5 cm up into the base link
        box = cm.obstacle_distances(q, [table_obstacle(table_z, np.eye(4))], gradient=False).distance
        mesh = cm.obstacle_distances(q, [obstacle_from_mesh(table_box(table_z))], gradient=False).distance
        if not sinks:  # (far from a mesh, the distance may be its broad phase's lower bound)
            near = mesh < 0.2
            assert near.sum() >= 2
            np.testing.assert_allclose(box[near], mesh[near], atol=1e-5)
        else:
            assert -0.2 < box.min() < -0.01 and mesh.min() < 0


def test_scene_obstacle_is_an_exact_box_for_a_box_primitive():
    """A ``trimesh.primitives.Box`` obstacle collides as an fcl box (exact): its distances match the same box as
    a mesh where the robot is clear, and a link inside it gets a depth; other meshes stay meshes."""
    import trimesh

    from electrograsp.transfer.scene import scene_obstacle

    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model, Kinematics(model))
    q = model.home
    ext = np.array([0.3, 0.3, 0.1])
    base_from_object = np.eye(4)
    base_from_object[:3, 3] = [0.0, 0.0, -0.3]
    for z, sinks in ((0.23, False), (0.33, True)):  # 2 cm under the base; around the base link (base at z 0.3)
        pose = np.eye(4)
        pose[:3, :3] = trimesh.transformations.rotation_matrix(0.3, [0, 0, 1])[:3, :3]
        pose[2, 3] = z
        box = trimesh.primitives.Box(extents=ext, transform=pose)
        mesh = trimesh.creation.box(extents=ext, transform=pose)
        assert scene_obstacle(mesh, base_from_object).broad is not None  # a plain mesh stays a BVH
        d_box = cm.obstacle_distances(q, [scene_obstacle(box, base_from_object)], gradient=False).distance
        d_mesh = cm.obstacle_distances(q, [scene_obstacle(mesh, base_from_object)], gradient=False).distance
        if not sinks:
            near = d_mesh < 0.2
            assert near.sum() >= 2
            np.testing.assert_allclose(d_box[near], d_mesh[near], atol=1e-5)
        else:
            assert -0.2 < d_box.min() < -0.005 and d_mesh.min() < 0


def test_the_planners_table_is_the_verifications_whatever_the_objects_yaw():
    """Given where the object stands, the planner's table is the simulator's (``sim._scene.add_table``): axis-
    aligned in the world, centred under the object, its top at the object's bottom; not turned with the object."""
    import trimesh

    from electrograsp.transfer.scene import TABLE_EXTENTS, _table_pose

    world_from_object = trimesh.transformations.rotation_matrix(np.radians(15.0), [0, 0, 1])
    world_from_object[:3, 3] = [0.31, -0.12, 0.05]  # the object's frame origin 5 cm over its bottom
    table_z = -0.05  # the object's bottom, object frame
    world = world_from_object @ _table_pose(table_z, world_from_object)
    np.testing.assert_allclose(world[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(world[:3, 3], [0.31, -0.12, -TABLE_EXTENTS[2] / 2], atol=1e-12)
    # without the world pose: the table turns with the object (the object frame's own)
    np.testing.assert_allclose(_table_pose(table_z)[:3, :3], np.eye(3))



def test_a_start_posture_inside_an_obstacle_is_moved_out_to_the_clearance(top_grasp):
    """A box around the finger tips of the plan's start: the transfer's start is moved (least squares on the
    signed distances) until every link clears it by the clearance asked, within the joint limits, and a start
    already clear stays as it is."""
    from electrograsp.transfer.plan import _clear_start
    from electrograsp.transfer.scene import scene_obstacle

    model, kin, _mesh, base, _table_z, q_plan, _obj, _scene = top_grasp
    q0 = q_plan[0]
    tip = kin.points(q0)[0][model.point_index("finger1_tip")]
    pose = np.eye(4)
    pose[:3, 3] = tip
    box = scene_obstacle(trimesh.primitives.Box(extents=[0.04, 0.04, 0.04], transform=base @ pose), np.linalg.inv(base))
    cm = CollisionModel(model, kin)
    assert cm.obstacle_distances_batch(q0[None], [box], gradient=False).distance.min() < 0
    clearance = 0.008
    q = _clear_start(model, q0, [box], clearance)
    assert cm.obstacle_distances_batch(q[None], [box], gradient=False).distance.min() >= clearance - 1e-4
    assert (q >= model.lower).all() and (q <= model.upper).all()
    assert np.array_equal(_clear_start(model, q, [box], clearance), q)


def test_moving_links_leave_out_the_base_only():
    """The LWR4's base link is the one link no joint moves: a distance of it is a constant no plan can change."""
    from electrograsp.transfer._joints import moving_links

    model = robots.load("lwr4_sdh")
    moving = moving_links(model)
    still = [n for n in model.link_names if n not in moving]
    assert "lwr4_base_link" in still and "sdh_thumb_distal_link" in moving and "lwr4_link_1" in moving
    kin = Kinematics(model)
    q = model.home + 0.1
    for name in still:  # the left-out links do not move with any joint
        i = model.link_index(name)
        np.testing.assert_allclose(kin.link_poses(q)[0][i], kin.link_poses(model.home)[0][i], atol=1e-12)


#: The ceiling's clearance over the arm at the grasp [m]: less than the full retreat raises it, more than the shortest.
CEILING_GAP = 0.03


def test_an_obstacle_behind_the_hand_shortens_the_pre_grasp_instead_of_hitting_it(top_grasp):
    """A ceiling CEILING_GAP over the arm at the top grasp: every approach line (all go up from a top grasp) of the
    full retreat would run the arm into it; a shorter pre-grasp keeps the line clear, the palm still travelling
    straight (its points move by the chosen retreat, less than the full one)."""
    model, kin, _mesh, base, table_z, q_plan, obj, scene = top_grasp
    inv = np.linalg.inv(base)
    cm = CollisionModel(model, kin)
    slab = 0.02

    def ceiling_at(z):  # an exact fcl box (a mesh's broad phase took 4 s to build, 30 times over in the bisection)
        return obstacle_box([2.0, 2.0, slab], inv @ trimesh.transformations.translation_matrix(
            [0.0, 0.0, z + slab / 2]))  # its underside at z

    lo, hi = table_z, table_z + 2.0  # bisection for the height at which the grasp clears it by CEILING_GAP
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if cm.obstacle_distances_batch(q_plan[-1:], [ceiling_at(mid)], gradient=False).distance.min() < CEILING_GAP:
            lo = mid
        else:
            hi = mid
    ceiling = ceiling_at(hi)
    gap = cm.obstacle_distances_batch(q_plan[-1:], [ceiling], gradient=False).distance.min()
    assert 0.5 * CEILING_GAP < gap < 2 * CEILING_GAP  # the set-up: the grasp itself clears the ceiling
    world = [*scene, ceiling]
    p = ApproachParams()
    stuck = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=world,
                          params=dataclasses.replace(p, min_retreat=p.retreat))
    ex = execute_grasp(model, q_plan, obj, base_pose=base, table_z=table_z, scene=world, params=p)

    def line_room(e):
        return cm.obstacle_distances_batch(e.q[e.pre_grasp:e.contact + 1], [ceiling], gradient=False).distance.min()

    assert line_room(stuck) < p.scene_clearance  # the full retreat cannot clear it (else the test proves nothing)
    assert line_room(ex) >= p.scene_clearance - 1e-4
    gl = model.link_index(model.config["grasp_center"]["link"])
    off = [model.config["grasp_center"]["offset"]]
    ends = [kin.attached(ex.q[i], [gl], off, jacobian=False)[0][0, 0] for i in (ex.pre_grasp, ex.contact)]
    assert p.min_retreat - 1e-3 <= np.linalg.norm(ends[0] - ends[1]) < p.retreat - 1e-3
