"""The grasp-posture solve: bounded least squares against closed-form optima, the best of several starts, the
penetration map against the interior potential, and the blend into the solved grasp."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp.errors import InvalidInputError
from electrograsp.planning import Task
from electrograsp.planning.task import LinearMap, PostureMap
from electrograsp.transfer.grasp_pose import (
    DepthMap,
    GraspPoseParams,
    PenetrationMap,
    blend_into,
    solve_grasp_pose,
)

STEPS = 5  # T + 1 slices of the schedules
TOL = 1e-6


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_linear_tasks_reach_the_weighted_least_squares_optimum(seed):
    """Two linear tasks, rho_1 |A q - a|^2 + rho_2 |q - b|^2, and the pull p |q - q0|^2 to the start q0: the
    optimum solves the normal equations; the cost reported is the tasks' alone."""
    rng = np.random.default_rng(seed)
    n = 4
    a_mat, a, b, q0 = rng.normal(size=(3, n)), rng.normal(size=3), rng.normal(size=n), rng.normal(size=n)
    rho1, rho2 = 10.0 ** rng.uniform(-1, 2), 10.0 ** rng.uniform(-1, 2)
    pull = rng.choice([0.0, 10.0 ** rng.uniform(-2, 1)])
    tasks = [Task(LinearMap(a_mat), rho=rho1, target=a, final_only=True),
             Task(PostureMap(n), rho=rho2, target=b, final_only=True)]
    exact = np.linalg.solve(rho1 * a_mat.T @ a_mat + (rho2 + pull) * np.eye(n),
                            rho1 * a_mat.T @ a + rho2 * b + pull * q0)
    big = np.full(n, 100.0)
    pose = solve_grasp_pose(tasks, [q0], -big, big, STEPS, GraspPoseParams(tolerance=1e-12, posture=pull))
    np.testing.assert_allclose(pose.q, exact, atol=1e-6)
    expected = rho1 * np.sum((a_mat @ exact - a) ** 2) + rho2 * np.sum((exact - b) ** 2)
    assert pose.cost == pytest.approx(expected, rel=1e-6, abs=1e-9)


def test_bounds_hold_and_a_separable_target_beyond_them_ends_on_the_bound():
    n = 3
    lo, hi = np.array([-1.0, -1.0, 0.0]), np.array([1.0, 0.5, 2.0])
    target = np.array([3.0, 0.2, -4.0])  # beyond, inside, beyond
    pose = solve_grasp_pose([Task(PostureMap(n), rho=1.0, target=target)], [np.zeros(n)], lo, hi, STEPS,
                            GraspPoseParams(posture=0.0))
    np.testing.assert_allclose(pose.q, [1.0, 0.2, 0.0], atol=1e-5)
    assert (pose.q >= lo).all() and (pose.q <= hi).all()


class _DoubleWell:
    """phi(q) = q^2 - 1 for one joint: minima at q = +-1; a tilt task makes +1 the better one."""

    dim = 1

    def evaluate(self, q):
        q = np.atleast_2d(q)
        return q**2 - 1.0, (2.0 * q)[:, :, None]


def test_the_best_start_wins():
    tasks = [Task(_DoubleWell(), rho=1.0, target=np.zeros(1)),
             Task(PostureMap(1), rho=0.01, target=np.array([2.0]))]
    pose = solve_grasp_pose(tasks, [np.array([-0.8]), np.array([0.8])], np.array([-3.0]), np.array([3.0]), STEPS,
                            GraspPoseParams(posture=0.0))
    assert pose.start == 1 and pose.q[0] > 0.9
    assert pose.start_costs[0] > pose.start_costs[1]
    assert set(pose.task_costs) == {"_DoubleWell", "posture"}


def test_only_tasks_weighted_at_the_last_slice_count():
    early = np.ones(STEPS)
    early[-1] = 0.0
    tasks = [Task(PostureMap(2), rho=early, target=np.array([5.0, 5.0]), name="early"),
             Task(PostureMap(2), rho=1.0, target=np.array([0.3, -0.2]), final_only=True, name="late")]
    pose = solve_grasp_pose(tasks, [np.zeros(2)], -np.ones(2) * 9, np.ones(2) * 9, STEPS, GraspPoseParams(posture=0.0))
    np.testing.assert_allclose(pose.q, [0.3, -0.2], atol=1e-6)
    assert list(pose.task_costs) == ["late"]


@settings(max_examples=25, deadline=None)
@given(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(0.01, 1.0))
def test_the_posture_pull_picks_the_nearest_of_a_redundant_tasks_solutions(x0, y0, pull):
    """rho (q_0 + q_1 - 1)^2 leaves q_0 - q_1 free (as the tasks leave an arm's self-motion); with the pull
    p |q - q0|^2 the optimum is q0 + t (1, 1), t = rho (1 - s0) / (2 rho + p), s0 = q0_0 + q0_1: the start
    moved straight onto the solution line, not anywhere along it."""
    rho = 100.0
    task = Task(LinearMap(np.array([[1.0, 1.0]])), rho=rho, target=np.array([1.0]), final_only=True)
    q0 = np.array([x0, y0])
    pose = solve_grasp_pose([task], [q0], -np.full(2, 9.0), np.full(2, 9.0), STEPS,
                            GraspPoseParams(tolerance=1e-12, posture=pull))
    t = rho * (1.0 - x0 - y0) / (2 * rho + pull)
    np.testing.assert_allclose(pose.q, q0 + t, atol=1e-6)


def test_bad_input_is_refused():
    task = Task(PostureMap(2), rho=1.0, target=np.zeros(2))
    with pytest.raises(InvalidInputError, match="start"):
        solve_grasp_pose([task], [], -np.ones(2), np.ones(2), STEPS)
    with pytest.raises(InvalidInputError, match="last slice"):
        solve_grasp_pose([Task(PostureMap(2), rho=0.0, target=np.zeros(2))], [np.zeros(2)], -np.ones(2),
                         np.ones(2), STEPS)
    with pytest.raises(InvalidInputError, match="finite"):
        solve_grasp_pose([task], [np.array([np.nan, 0.0])], -np.ones(2), np.ones(2), STEPS)
    with pytest.raises(InvalidInputError):
        GraspPoseParams(blend_from=1.0)
    with pytest.raises(InvalidInputError, match="posture"):
        GraspPoseParams(posture=-1.0)
    with pytest.raises(InvalidInputError, match="allowance"):
        PenetrationMap(_PointsInField(None, 1), allowance=-0.001)


class _PointsInField:
    """A duck-typed potential map: the joints are the coordinates of points (3 per point) in a baked field."""

    def __init__(self, field, m):
        self.field, self.dim = field, m

    def evaluate(self, q):
        q = np.atleast_2d(q)
        k = len(q)
        phi, e = self.field.potential_and_field(q.reshape(-1, 3), exact_near=False)
        jac = np.zeros((k, self.dim, 3 * self.dim))
        g = -e.reshape(k, self.dim, 3)
        for p in range(self.dim):
            jac[:, p, 3 * p:3 * p + 3] = g[:, p]
        return phi.reshape(k, self.dim), jac


def test_penetration_grows_with_depth_as_the_interior_potential_and_is_zero_outside(baked_sphere, sphere_radius):
    """Inside the sphere the baked potential is (1 + depth / 1 m)^3: the map is that minus 1 (~3 V/m x depth)."""
    depths = np.array([0.004, 0.01, 0.02])
    inside = np.stack([[sphere_radius - d, 0.0, 0.0] for d in depths])
    outside = np.array([[0.0, 0.0, 1.3 * sphere_radius]])
    pts = np.vstack([inside, outside])
    pen = PenetrationMap(_PointsInField(baked_sphere, len(pts)))
    phi, jac = pen.evaluate(pts.reshape(1, -1))
    np.testing.assert_allclose(phi[0, :3], (1.0 + depths) ** 3 - 1.0, rtol=0.15)
    assert phi[0, 3] == 0.0 and not jac[0, 3].any()
    # with an allowance, a point costs only beyond it: (1 + d)^3 - (1 + a)^3, and nothing shallower
    allow = PenetrationMap(_PointsInField(baked_sphere, len(pts)), allowance=0.007)
    phi_a = allow.evaluate(pts.reshape(1, -1))[0][0]
    assert phi_a[0] == 0.0 and phi_a[3] == 0.0
    np.testing.assert_allclose(phi_a[1:3], (1.0 + depths[1:]) ** 3 - 1.007**3, rtol=0.3)
    # the Jacobian is the potential's gradient where the point is inside: finite differences
    h = 1e-5
    x = pts.reshape(-1)
    for i in range(3):  # the first point's coordinates
        e = np.zeros_like(x)
        e[i] = h
        fd = (pen.evaluate((x + e)[None])[0][0, 0] - pen.evaluate((x - e)[None])[0][0, 0]) / (2 * h)
        assert fd == pytest.approx(jac[0, 0, i], rel=0.05, abs=0.05)


#: Icosphere (subdivisions 3) faces lie within this fraction of the radius inside the true sphere.
ICOSPHERE_SAG = 0.012


def test_depth_is_the_exact_depth_in_the_mesh_beyond_the_allowance(sphere3, sphere_radius):
    """A finger tip placed (by the base pose) at a known depth under a sphere's surface: the map reads the depth
    minus the allowance (within the icosphere's facet sag), zero outside or shallower, and its Jacobian is the
    finite-difference one."""
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics

    model = robots.load("schunk_sdh")
    kin = Kinematics(model)
    q = model.home.copy()
    link = model.link_index("sdh_finger1_distal_link")
    tip = kin.attached(q, [link], np.zeros((1, 3)), jacobian=False)[0][0, 0]
    allow = 0.003
    direction = np.array([0.6, 0.0, 0.8])
    for depth, want in ((0.012, 0.012 - allow), (0.025, 0.025 - allow), (0.002, 0.0), (-0.01, 0.0)):
        base = np.eye(4)
        base[:3, 3] = (sphere_radius - depth) * direction - tip  # the tip at that depth, the base unrotated
        dm = DepthMap(kin, sphere3, [link], np.zeros((1, 3)), base, allowance=allow)
        phi, jac = dm.evaluate(q[None])
        assert phi[0, 0] == pytest.approx(want, abs=ICOSPHERE_SAG * sphere_radius)
        if want == 0.0:
            assert phi[0, 0] == 0.0 and not jac.any()
            continue
        h = 1e-6
        fd = np.array([(dm.evaluate((q + h * e)[None])[0][0, 0] - dm.evaluate((q - h * e)[None])[0][0, 0]) / (2 * h)
                       for e in np.eye(model.dof)])
        np.testing.assert_allclose(jac[0, 0], fd, atol=1e-6)
        assert np.abs(fd).max() > 1e-3  # the finger's joints move the tip: the check is not of zeros
    with pytest.raises(InvalidInputError, match="allowance"):
        DepthMap(kin, sphere3, [link], np.zeros((1, 3)), np.eye(4), allowance=-0.001)


def test_depth_maps_inside_test_is_the_objects_ray_parity(sphere3, sphere_radius):
    """The depth map tells inside from outside by the closest triangle's plane (the ray test only near edges):
    on points scattered through the sphere's box, most within a few mm of its surface, both agree."""
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics

    model = robots.load("schunk_sdh")
    dm = DepthMap(Kinematics(model), sphere3, [0], np.zeros((1, 3)), np.eye(4))
    rng = np.random.default_rng(3)
    d = rng.normal(size=(600, 3))
    r = sphere_radius * (1.0 + rng.uniform(-0.15, 0.15, size=600))
    pts = np.vstack([d / np.linalg.norm(d, axis=1, keepdims=True) * r[:, None],
                     rng.uniform(-sphere_radius, sphere_radius, size=(200, 3))])
    near, tri, _ = sphere3.closest(pts)
    np.testing.assert_array_equal(dm._inside(pts, near, tri), sphere3.inside(pts))


def test_blend_ends_at_the_grasp_and_leaves_the_start_alone():
    q = np.linspace(0.0, 1.0, 21)[:, None] * np.array([[1.0, -2.0]])
    goal = np.array([1.5, -1.0])
    out = blend_into(q, goal, 0.5)
    np.testing.assert_allclose(out[-1], goal, atol=TOL)
    np.testing.assert_allclose(out[:11], q[:11], atol=TOL)  # untouched before half way
    step = np.abs(np.diff(out, axis=0)).max()
    assert step <= np.abs(np.diff(q, axis=0)).max() + 2 * np.abs(goal - q[-1]).max() / 10 * 1.875


class _Costly(_DoubleWell):
    """The double well, flagged costly: it is brought in only to polish what the cheap tasks found."""

    costly = True


def test_a_costly_task_polishes_the_cheap_tasks_solution():
    """Cheap: rho |q - 0.9|^2; costly: the double well (minima at +-1). The cheap stage lands near 0.9 from
    either side, the polish then settles in the well at +1 (the joint optimum, between 0.9 and 1)."""
    tasks = [Task(_Costly(), rho=1.0, target=np.zeros(1)), Task(PostureMap(1), rho=0.1, target=np.array([0.9]))]
    pose = solve_grasp_pose(tasks, [np.array([-0.9])], np.array([-3.0]), np.array([3.0]), STEPS,
                            GraspPoseParams(polish_evaluations=30, posture=0.0))
    # d/dq [(q^2 - 1)^2 + 0.1 (q - 0.9)^2] = 0 near q = 1: 4 q (q^2 - 1) + 0.2 (q - 0.9) = 0
    q = pose.q[0]
    assert 0.9 < q < 1.0 and abs(4 * q * (q**2 - 1) + 0.2 * (q - 0.9)) < 1e-4


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["box", "cylinder", "capsule", "sphere"]),
       st.lists(st.floats(0.005, 0.2), min_size=3, max_size=3))
def test_surface_samples_lie_on_the_primitive(kind, dims):
    """Every sample is on the primitive's surface (its unsigned distance to it is zero), and they span it."""
    from electrograsp.kinematics.collision import _primitive_distance
    from electrograsp.kinematics.urdf import Geometry
    from electrograsp.transfer.grasp_pose import _surface_samples

    size = {"box": dims, "cylinder": dims[:2], "capsule": dims[:2], "sphere": dims[:1]}[kind]
    g = Geometry(kind, tuple(size), np.eye(4))
    pts = _surface_samples(kind, size)
    assert len(pts) >= 6
    assert max(_primitive_distance(g, p) for p in pts) < 1e-12
    np.testing.assert_allclose(pts.mean(axis=0), 0.0, atol=1e-12)  # symmetric about the primitive's centre


def test_link_samples_cover_every_primitive_in_its_link_frame():
    """The samples of a link, mapped back through each primitive's origin, lie on that primitive's surface."""
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics
    from electrograsp.kinematics.collision import CollisionModel, _primitive_distance
    from electrograsp.transfer.grasp_pose import link_samples

    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model, Kinematics(model))
    links, offsets = link_samples(cm, model.link_names)
    assert set(links.tolist()) == {link for link, _ in cm.prims}
    for link in set(links.tolist()):
        prims = [g for lk, g in cm.prims if lk == link]
        for p in offsets[links == link]:
            d = min(_primitive_distance(g, np.linalg.inv(g.origin)[:3, :3] @ p + np.linalg.inv(g.origin)[:3, 3])
                    for g in prims)
            assert d < 1e-9


class _JointWell:
    """phi(q) = (q_j - c)^2 - w^2 on one joint j of n: minima at q_j = c -+ w."""

    dim = 1

    def __init__(self, n: int, j: int, centre: float, half_width: float) -> None:
        self.n, self.j, self.c, self.w = n, j, centre, half_width

    def evaluate(self, q):
        q = np.atleast_2d(q)
        d = q[:, self.j] - self.c
        jac = np.zeros((len(q), 1, self.n))
        jac[:, 0, self.j] = 2.0 * d
        return (d**2 - self.w**2)[:, None], jac


def test_a_stuck_posture_is_solved_again_with_the_hand_open_and_the_better_kept():
    """A finger joint in the wrong one of two wells (the LWR4 + SDH's finger 1 proximal, wells at home - 0.6 and
    at home, a weak pull making the one at home better): the solve from inside the wrong well stays there; from
    the same arm posture with the hand at home it reaches the right one, and that is kept with the arm untouched;
    a posture already in the right well is kept as it is."""
    from electrograsp import robots
    from electrograsp.kinematics import Kinematics
    from electrograsp.transfer._joints import arm_joints
    from electrograsp.transfer.plan import GRASP_STARTS, _restart_open

    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    j = model.actuated.index("sdh_finger1_proximal_joint")
    home = model.home[j]
    select = np.eye(model.dof)[[j]]
    tasks = [Task(_JointWell(model.dof, j, home - 0.3, 0.3), rho=10.0, target=np.zeros(1), final_only=True),
             Task(LinearMap(select), rho=0.01, target=np.array([home + 0.5]), final_only=True)]
    params = GraspPoseParams(posture=0.0, restart_cost=0.005)
    rng = np.random.default_rng(3)
    start = np.clip(model.home + rng.normal(0.0, 0.3, model.dof), model.lower, model.upper)
    start[j] = home - 0.55  # in the wrong well
    other, third = start.copy(), start.copy()
    other[j], third[j] = home - 0.7, home - 0.65  # the plan's three starts (AICO's, the naive and the located one),
    #   all in the wrong well
    stuck = solve_grasp_pose(tasks, [start, other, third], model.lower, model.upper, STEPS, params)
    assert stuck.q[j] == pytest.approx(home - 0.6, abs=0.02) and stuck.cost > params.restart_cost
    fixed = _restart_open(stuck, tasks, model, kin, STEPS, params)
    assert fixed.q[j] == pytest.approx(home, abs=0.02)
    assert fixed.cost < stuck.cost and GRASP_STARTS[fixed.start] == "open hand"
    assert fixed.start_costs[-1] == pytest.approx(fixed.cost) and min(fixed.start_costs[:3]) == stuck.cost
    arm = arm_joints(model, kin)
    np.testing.assert_allclose(fixed.q[arm], stuck.q[arm], atol=1e-9)
    # already right: the open hand solves to the same well, no better; the posture stays
    good = solve_grasp_pose(tasks, [np.where(np.arange(model.dof) == j, home + 0.05, start), other, third],
                            model.lower, model.upper, STEPS, params)
    kept = _restart_open(good, tasks, model, kin, STEPS, params)
    assert kept.start == good.start == 0 and np.array_equal(kept.q, good.q) and len(kept.start_costs) == 4
