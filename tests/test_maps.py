"""Task maps: Jacobians against finite differences, coverage against the exact (solid-angle) coverage."""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from electrograsp import robots
from electrograsp.electrostatics import charge
from electrograsp.kinematics import Kinematics
from electrograsp.planning import Aico, AicoParams, Task
from electrograsp.planning.maps import (
    CollisionMap,
    CoordinateMap,
    CoverageMap,
    DirectionMap,
    JointLimitMap,
    PotentialMap,
    SelfCollisionMap,
)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """LWR4 + SDH with its grasp centre 12 cm beside the spray bottle's neck at home."""
    f = charge("spray_bottle", cache=tmp_path_factory.mktemp("cache"))
    b = f.bake(resolution=32, cache=False)
    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    gc = model.config["grasp_center"]
    centre = kin.attached(model.home, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    base = np.eye(4)
    base[:3, 3] = np.array([0.12, 0.0, 0.20]) - centre
    return f, b, model, base


def _configs(model, n=3, seed=0):
    rng = np.random.default_rng(seed)
    return model.home + rng.uniform(-0.05, 0.05, (n, model.dof))


def _fd(fn, q, h=1e-4):
    """Central differences; h = 1e-4 rad because look-ups carry float32-level noise (~1e-8 V)."""
    cols = []
    for i in range(q.shape[1]):
        e = np.zeros(q.shape[1])
        e[i] = h
        cols.append((fn(q + e) - fn(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("cls", [PotentialMap, CoordinateMap, DirectionMap])
def test_point_map_jacobians_match_finite_differences_of_the_map(scene, cls):
    _, b, model, base = scene
    tm = cls(model, b, base_pose=base)
    q = _configs(model)
    phi, jac = tm.evaluate(q)
    assert phi.shape == (3, tm.dim) and jac.shape == (3, tm.dim, model.dof)
    fd = _fd(lambda qq: tm.evaluate(qq)[0], q)
    scale = np.abs(jac).max()
    err = np.abs(fd - jac) / scale
    # Trilinear maps have kinks at cell faces (a difference that straddles one is not the one-sided
    # derivative) and blend the interior field in cells that straddle the surface: the median entry
    # must agree closely, the worst within the kinks' size.
    if cls is PotentialMap:
        # The analytic gradient is -E interpolated, the difference that of the trilinear phi: both
        # approximate the exact gradient to the bake's resolution (32^3 here: a few per cent).
        assert np.median(err) < 1e-2 and err.max() < 0.4
    else:
        assert np.median(err) < 1e-4 and err.max() < 0.05


def test_potential_map_gradient_matches_the_exact_field(scene):
    f, b, model, base = scene
    tm = PotentialMap(model, b, base_pose=base)
    q = _configs(model, 1)
    pos, pjac = tm._points(q)
    exact = np.einsum("kmx,kmxn->kmn", -f.field(pos.reshape(-1, 3)).reshape(pos.shape), pjac)
    assert np.abs(tm.evaluate(q)[1] - exact).max() < 0.02 * np.abs(exact).max()


def test_coverage_map_jacobian_matches_finite_differences(scene):
    _, b, model, base = scene
    tm = CoverageMap(model, b, base_pose=base)
    q = _configs(model, 2, seed=1)
    _, jac = tm.evaluate(q)
    fd = _fd(lambda qq: tm.evaluate(qq)[0], q)
    assert np.abs(fd - jac).max() < 1e-3 * np.abs(jac).max()


@pytest.mark.parametrize("exact_near", [True, False])
def test_coverage_map_agrees_with_the_exact_coverage(scene, exact_near):
    """7-point quadrature of the baked field against the solid-angle coverage: close with exact
    evaluation in near-surface cells; within a few 1e-3 with the pure grid (what planning uses), where
    cells that straddle the surface blend in the interior field."""
    f, b, model, base = scene
    tm = CoverageMap(model, b, base_pose=base, per_part=True, exact_near=exact_near)
    kin = Kinematics(model)
    q = _configs(model, 1, seed=2)
    tris = kin.proxy(q)[0] @ base[:3, :3].T + base[:3, 3]
    # Flux through a proxy that penetrates the conductor is not defined by the field (inside it is the
    # made-up interior field): the pose must keep the hand outside.
    assert not f.inside(tris.reshape(-1, 3)).any()
    exact = f.coverage(tris.reshape(-1, 3), np.arange(tris.size // 3).reshape(-1, 3), per_face=True)
    ours = tm.evaluate(q)[0][0]
    part = np.array([tm.parts.index(p) for p in model.proxy.part])
    exact_parts = np.array([exact[part == i].sum() for i in range(len(tm.parts))])
    assert np.abs(exact_parts).max() > 5e-4  # the hand sees the bottle
    if exact_near:
        assert np.abs(ours - exact_parts).max() < 0.05 * np.abs(exact_parts).max()
    else:
        assert np.abs(ours - exact_parts).max() < 0.1 * np.abs(exact_parts).max()


def test_weighted_coverage_is_the_weighted_sum_of_parts(scene):
    _, b, model, base = scene
    q = _configs(model, 1)
    parts = CoverageMap(model, b, base_pose=base, per_part=True)
    w = {"thumb": 2.0, "palm": 0.0}
    weighted = CoverageMap(model, b, base_pose=base, weights=w)
    per = parts.evaluate(q)[0][0]
    expect = sum(per[i] * w.get(p, 1.0) for i, p in enumerate(parts.parts))
    assert np.isclose(weighted.evaluate(q)[0][0, 0], expect)


def test_collision_map_jacobian_and_activation(scene):
    _, _, model, base = scene
    kin = Kinematics(model)
    palm = kin.points(model.home)[0][model.point_index("palm_center")]
    # A primitive sphere: a meshed one turns its distance gradient discontinuously across its faces.
    ball = fcl.CollisionObject(fcl.Sphere(0.03), fcl.Transform(np.eye(3), palm + np.array([0.12, 0.0, 0.0])))
    tm = CollisionMap(model, [ball], safe_distance=0.15)
    q = model.home[None, :]
    phi, jac = tm.evaluate(q)
    assert (phi > 0).any() and (phi >= 0).all()
    # fcl's GJK distances carry ~6e-6 m of noise (cylinder-sphere, measured: the difference's error grows
    # as 1/h), so the step is 1e-3 rad here.
    fd = _fd(lambda qq: tm.evaluate(qq)[0], q, h=1e-3)
    active = phi[0] > 1.0
    assert np.abs(fd[0, active] - jac[0, active]).max() < 3e-2 * np.abs(jac[0, active]).max()


def test_joint_limit_map_is_zero_inside_and_grows_outside():
    model = robots.load("kuka_lwr4")
    tm = JointLimitMap(model, margin=0.1)
    q = np.stack([model.home, model.upper - 0.05, model.lower + 0.02])
    phi, jac = tm.evaluate(q)
    assert np.all(phi[0] == 0)
    assert np.allclose(phi[1], 0.05) and np.allclose(phi[2], -0.08)
    assert np.allclose(jac[1], np.eye(model.dof))


def test_aico_reaches_a_potential_target_with_electrostatic_tasks(scene):
    """A short reach: the fingertips' potential is raised to a target and their (u, v) kept; AICO
    lowers the cost and ends closer to the targets."""
    _, b, model, base = scene
    tips = ["thumb_tip", "finger1_tip", "finger2_tip"]
    pot = PotentialMap(model, b, tips, base_pose=base)
    q0 = model.home
    phi0 = pot.evaluate(q0)[0][0]
    target = np.minimum(phi0 + 0.15, 0.95)
    tasks = [Task(pot, rho=1e3, target=target, final_only=True),
             Task(JointLimitMap(model), rho=1e4, target=np.zeros(model.dof))]
    res = Aico(AicoParams(T=20, max_iterations=15), q0, W=np.eye(model.dof) * 10.0, tasks=tasks).solve()
    assert res.cost < res.cost_history[0]
    end = pot.evaluate(res.q[-1])[0][0]
    assert np.abs(end - target).max() < 0.5 * np.abs(phi0 - target).max()
    assert np.isfinite(res.q).all()


def test_outside_box_planning_field_is_close_to_the_exact_one(scene):
    """Beyond the grid box the planning look-up reads the far-field shells. 200 seeded points within
    two box widths of the bottle, against the exact field (closed forms) and central differences of
    it. Measured: E median 0.22 %, max 1.0 %; dE/dx median 3.9 %, max 15 % (the trilinear gradient);
    far directions median 3.7e-4 rad, max 0.015 rad (the traced exact line)."""
    f, b, _, _ = scene
    lo, hi = b.bounds
    rng = np.random.default_rng(5)
    pts = 0.5 * (lo + hi) + rng.uniform(-1.0, 1.0, (3000, 3)) * 2.0 * (hi - lo)
    pts = pts[b.lookup_status(pts) == 2][:200]
    e, de = b.field_and_jacobian(pts, exact_near=False)
    exact = f.field(pts, method="exact")
    err = np.linalg.norm(e - exact, axis=1) / np.linalg.norm(exact, axis=1)
    assert np.median(err) < 5e-3 and err.max() < 2e-2
    h = 1e-5
    fd = np.stack([(f.field(pts + h * u, method="exact") - f.field(pts - h * u, method="exact")) / (2 * h)
                   for u in np.eye(3)], axis=-1)
    err = np.linalg.norm(de - fd, axis=(1, 2)) / np.linalg.norm(fd, axis=(1, 2))
    assert np.median(err) < 0.08 and err.max() < 0.3
    d = b.direction(pts, exact_near=False)
    ang = np.arccos(np.clip((d * f.direction(pts)).sum(axis=1), -1.0, 1.0))
    assert np.median(ang) < 2e-3 and ang.max() < 5e-2


def test_self_collision_map_jacobian_and_activation():
    """SDH fingers flexed towards each other: the near pairs activate and the Jacobian is the FD one."""
    model = robots.load("schunk_sdh")
    tm = SelfCollisionMap(model, safe_distance=0.03)
    q = model.home.copy()
    q[0] = 0.0
    q[1:] = 0.7
    q = q[None, :]
    phi, jac = tm.evaluate(q)
    assert phi.shape == (1, tm.dim) and (phi >= 0).all()
    active = phi[0] > 1.0
    assert active.any()
    fd = _fd(lambda qq: tm.evaluate(qq)[0], q, h=1e-3)  # fcl noise: see the obstacle map's test
    assert np.abs(fd[0, active] - jac[0, active]).max() < 3e-2 * np.abs(jac[0, active]).max()
    # Opening the hand deactivates them: home has no pair within the safe distance.
    assert tm.evaluate(model.home)[0].max() <= tm.evaluate(q)[0].max()
