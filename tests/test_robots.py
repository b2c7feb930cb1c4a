"""Generic tests over every robot in robots/ (like mujoco_menagerie's model tests)."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from electrograsp import robots
from electrograsp.kinematics import Kinematics, parse_urdf
from electrograsp.sim import bullet_client, capture_native_output, load_robot

NAMES = robots.available()

#: Home must be held within this under gravity and position control for 1 s [rad].
HOLD_TOL = 0.01
#: Interaction points must lie this close to their link's collision surface [m].
POINT_SURFACE_TOL = 3e-3
#: Proxy triangles must lie this close to their link's collision surface [m].
PROXY_SURFACE_TOL = 1.5e-3
#: FK positions must agree with PyBullet to this [m] (PyBullet stores poses in float32 precision).
FK_TOL = 1e-6
JAC_TOL = 1e-6
#: Central differences of PyBullet's float32 poses with h = 1e-3 rad are good to about 1e-4 m/rad.
FD_PB_TOL = 3e-4


def _model(name):
    return robots.load(name)


def test_library_has_the_papers_robots():
    for name in ("kuka_lwr4", "schunk_sdh", "shadow_hand", "kcl_metamorphic", "human_hand", "lwr4_sdh",
                 "lwr4_shadow", "lwr4_metamorphic"):
        assert name in NAMES, f"robot {name} missing from robots/"


@pytest.mark.parametrize("name", NAMES)
def test_loads_in_pybullet_without_warnings_and_holds_home(name):
    model = _model(name)
    with capture_native_output() as out, bullet_client() as client:
        robot = load_robot(client, model)
        for j, q in zip(robot.actuated, model.home, strict=True):
            client.resetJointState(robot.body, j, q)
        for row, jn in enumerate(model.joint_names):
            client.resetJointState(robot.body, robot.joint[jn], float(model.joint_values(model.home)[row]))
        client.setJointMotorControlArray(robot.body, list(robot.actuated), pb.POSITION_CONTROL,
                                         targetPositions=model.home.tolist(), forces=model.effort.tolist())
        for _ in range(240):
            client.stepSimulation()
        q = np.array([client.getJointState(robot.body, j)[0] for j in robot.actuated])
    text = "".join(out).lower()
    assert "warning" not in text and "error" not in text, text
    err = np.abs(q - model.home)
    assert err.max() < HOLD_TOL, f"{name}: joint {model.actuated[int(err.argmax())]} drifted {err.max():.4f} rad"


@pytest.mark.parametrize("name", NAMES)
def test_config_matches_urdf(name):
    model = _model(name)
    urdf = parse_urdf(model.urdf_path)
    moving = {n for n, j in urdf.joints.items() if j.kind != "fixed"}
    assert set(model.joint_names) == moving
    for a, lo, hi, v, e in zip(model.actuated, model.lower, model.upper, model.velocity, model.effort, strict=True):
        j = urdf.joints[a]
        assert (lo, hi, v, e) == (j.lower, j.upper, j.velocity, j.effort)
        assert np.isfinite([lo, hi, v, e]).all() and lo < hi and v > 0 and e > 0, f"{a} lacks finite limits"
    assert np.all(model.home >= model.lower) and np.all(model.home <= model.upper)
    assert np.all(model.acceleration > 0) and np.all(np.isfinite(model.acceleration))
    assert np.all(model.jerk > 0) and np.all(np.isfinite(model.jerk))
    # Every <mimic> is a coupling in robot.yaml with the same multiplier, and vice versa.
    mimics = {n: j.mimic for n, j in urdf.joints.items() if j.mimic}
    coupled = {}
    for row, jn in enumerate(model.joint_names):
        col = np.flatnonzero(model.coupling[row])
        if model.actuated[col[0]] != jn:
            coupled[jn] = (model.actuated[col[0]], model.coupling[row, col[0]], model.coupling_offset[row])
    assert set(mimics) == set(coupled)
    for jn, (master, mult, off) in coupled.items():
        assert mimics[jn][0] == master and np.isclose(mimics[jn][1], mult) and np.isclose(mimics[jn][2], off)
    for p in model.points:
        assert p.link in urdf.links
    for link in model.proxy.link_of:
        assert link in urdf.links


@pytest.mark.parametrize("name", NAMES)
def test_inertias_are_physical(name):
    urdf = parse_urdf(_model(name).urdf_path)
    for link in urdf.links.values():
        if link.mass == 0 and not link.collisions:
            continue  # a massless frame link (e.g. a flange marker)
        assert link.mass > 0, f"{link.name} has no mass"
        ev = np.linalg.eigvalsh(link.inertia)
        assert ev.min() > 0, f"{link.name} inertia is not positive definite"
        a, b, c = np.sort(ev)
        assert a + b >= c * (1 - 1e-9), f"{link.name} inertia violates the triangle inequality"


@pytest.mark.parametrize("name", NAMES)
def test_coupled_joints_move_together_in_pybullet(name):
    model = _model(name)
    rows = [r for r, jn in enumerate(model.joint_names) if model.actuated[np.flatnonzero(model.coupling[r])[0]] != jn]
    if not rows:
        pytest.skip(f"{name} has no couplings")
    rng = np.random.default_rng(0)
    target = model.lower + (model.upper - model.lower) * rng.uniform(0.3, 0.7, model.dof)
    with bullet_client(gravity=0.0) as client:
        robot = load_robot(client, model)
        client.setJointMotorControlArray(robot.body, list(robot.actuated), pb.POSITION_CONTROL,
                                         targetPositions=target.tolist(), forces=model.effort.tolist())
        for _ in range(480):
            client.stepSimulation()
        q = np.array([client.getJointState(robot.body, j)[0] for j in robot.actuated])
        qj = np.array([client.getJointState(robot.body, robot.joint[jn])[0] for jn in model.joint_names])
    expected = model.joint_values(q)
    for r in rows:
        assert abs(qj[r] - expected[r]) < 0.02, f"{model.joint_names[r]}: {qj[r]:.3f} vs coupled {expected[r]:.3f}"


def _distance_to_primitives(model, link, point):
    from electrograsp.kinematics.collision import _primitive_distance

    best = np.inf
    for g in model.urdf.links[link].collisions:
        inv = np.linalg.inv(g.origin)
        best = min(best, _primitive_distance(g, inv[:3, :3] @ point + inv[:3, 3]))
    return best


@pytest.mark.parametrize("name", NAMES)
def test_interaction_points_lie_on_link_surfaces(name):
    model = _model(name)
    for p in model.points:
        d = _distance_to_primitives(model, p.link, p.offset)
        assert d < POINT_SURFACE_TOL, f"{name}: point {p.name} is {d * 1e3:.1f} mm from {p.link}'s surface"
    for link, tri in zip(model.proxy.link_of, model.proxy.triangles, strict=True):
        for v in (*tri, tri.mean(axis=0)):
            d = _distance_to_primitives(model, link, v)
            assert d < PROXY_SURFACE_TOL, f"{name}: proxy vertex on {link} is {d * 1e3:.1f} mm off its surface"


@pytest.mark.parametrize("name", NAMES)
def test_proxy_surface_is_oriented_towards_the_grasp(name):
    model = _model(name)
    if not len(model.proxy):
        pytest.skip(f"{name} has no proxy surface (an arm)")
    kin = Kinematics(model)
    tris = kin.proxy(model.home)[0]
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    gc = model.config.get("grasp_center")
    assert gc, f"{name}: robot.yaml needs a grasp_center (link, offset) to check the proxy orientation"
    center = kin.attached(model.home, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    towards = ((center - tris.mean(axis=1)) * normals).sum(axis=1)
    assert (towards > 0).all(), f"{name}: {(towards <= 0).sum()} proxy triangles face away from the grasp"


@pytest.mark.parametrize("name", NAMES)
def test_forward_kinematics_and_jacobians_match_pybullet(name):
    model = _model(name)
    if not model.points:
        pytest.skip(f"{name} has no interaction points")
    kin = Kinematics(model)
    rng = np.random.default_rng(1)
    with bullet_client(gravity=0.0) as client:
        robot = load_robot(client, model)
        movable = [i for i in range(client.getNumJoints(robot.body))
                   if client.getJointInfo(robot.body, i)[2] != pb.JOINT_FIXED]
        for _ in range(3):
            q = model.lower + (model.upper - model.lower) * rng.uniform(0.1, 0.9, model.dof)
            qj = model.joint_values(q)
            for r, jn in enumerate(model.joint_names):
                client.resetJointState(robot.body, robot.joint[jn], float(qj[r]))
            pos, jac = kin.points(q, jacobian=True)
            state = [client.getJointState(robot.body, i)[0] for i in movable]
            for m, p in enumerate(model.points):
                li = robot.link[p.link]
                if li < 0:
                    expected = p.offset
                    j_lin = np.zeros((3, len(movable)))
                else:
                    ls = client.getLinkState(robot.body, li, computeForwardKinematics=True)
                    rot = np.array(pb.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
                    expected = np.array(ls[4]) + rot @ p.offset
                    # PyBullet takes the point in the URDF link frame (measured); for links whose inertial
                    # frame is rotated its Jacobian is off by centimetres, so those are checked below by
                    # finite differences of PyBullet's own forward kinematics instead.
                    if np.allclose(ls[3], (0, 0, 0, 1), atol=1e-9):
                        j_lin = np.array(client.calculateJacobian(robot.body, li, p.offset.tolist(), state,
                                                                  [0.0] * len(state), [0.0] * len(state))[0])
                    else:
                        j_lin = None
                assert np.abs(pos[0, m] - expected).max() < FK_TOL, f"{name}: {p.name} position"
                if j_lin is not None:
                    # PyBullet's columns are per movable joint; map them through the coupling matrix.
                    col = {client.getJointInfo(robot.body, i)[1].decode(): c for c, i in enumerate(movable)}
                    j_joints = np.stack([j_lin[:, col[jn]] for jn in model.joint_names], axis=1)
                    assert np.abs(jac[0, m] - j_joints @ model.coupling).max() < JAC_TOL, f"{name}: {p.name} Jacobian"
            # Jacobians against central differences of PyBullet's FK (float32 poses: h = 1e-3 rad).
            h = 1e-3

            def pb_points(qa):
                qq = model.joint_values(qa)
                for r, jn in enumerate(model.joint_names):
                    client.resetJointState(robot.body, robot.joint[jn], float(qq[r]))
                out = []
                for p in model.points:
                    li = robot.link[p.link]
                    if li < 0:
                        out.append(p.offset)
                        continue
                    ls = client.getLinkState(robot.body, li, computeForwardKinematics=True)
                    out.append(np.array(ls[4]) + np.array(pb.getMatrixFromQuaternion(ls[5])).reshape(3, 3) @ p.offset)
                return np.array(out)

            for i in range(model.dof):
                e = np.zeros(model.dof)
                e[i] = h
                fd = (pb_points(q + e) - pb_points(q - e)) / (2 * h)
                assert np.abs(fd - jac[0, :, :, i]).max() < FD_PB_TOL, f"{name}: d/d{model.actuated[i]}"


@pytest.mark.parametrize("name", NAMES)
def test_jacobians_match_finite_differences(name):
    model = _model(name)
    kin = Kinematics(model)
    rng = np.random.default_rng(2)
    q = model.lower + (model.upper - model.lower) * rng.uniform(0.2, 0.8, model.dof)
    links = np.arange(len(model.link_names))
    offsets = np.tile([0.01, -0.02, 0.03], (len(links), 1))
    _, jac = kin.attached(q, links, offsets)
    h = 1e-6
    for i in range(model.dof):
        e = np.zeros(model.dof)
        e[i] = h
        fd = (kin.attached(q + e, links, offsets, jacobian=False)[0]
              - kin.attached(q - e, links, offsets, jacobian=False)[0]) / (2 * h)
        assert np.abs(fd[0] - jac[0, :, :, i]).max() < 1e-7


def _dh(q, d, alpha):
    t = np.eye(4)
    for qi, di, ai in zip(q, d, alpha, strict=True):
        ct, st, ca, sa = np.cos(qi), np.sin(qi), np.cos(ai), np.sin(ai)
        t = t @ np.array([[ct, -st * ca, st * sa, 0.0], [st, ct * ca, -ct * sa, 0.0], [0.0, sa, ca, di],
                          [0.0, 0.0, 0.0, 1.0]])
    return t


def test_lwr4_flange_matches_dh_parameters():
    """Standard DH of the LWR4 (reference: d = 0.3105, 0, 0.40, 0, 0.39, 0, 0.078; a = 0).

    The URDF axes are z, -y, z, y, z, -y, z: with alternating alpha = +-90 deg the DH angles equal the
    joint angles when alpha is chosen so that each DH z axis is the URDF joint axis.
    """
    model = _model("kuka_lwr4")
    kin = Kinematics(model)
    d = [0.3105, 0.0, 0.40, 0.0, 0.39, 0.0, 0.078]
    alpha = [np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, 0.0]
    assert np.allclose(kin.link_pose(np.zeros(7), "lwr4_flange_link")[0][:3, 3], [0, 0, 1.1785], atol=1e-9)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 7)
        ours = kin.link_pose(q, "lwr4_flange_link")[0][:3, 3]
        assert np.allclose(ours, _dh(q, d, alpha)[:3, 3], atol=1e-9)


#: Fingers per hand, from the hardware (SDH: three fingers; the others are five-fingered), 0 for the bare arm.
FINGERS = {"kuka_lwr4": 0, "schunk_sdh": 3, "lwr4_sdh": 3, "shadow_hand": 5, "lwr4_shadow": 5,
           "kcl_metamorphic": 5, "lwr4_metamorphic": 5, "human_hand": 5}


@pytest.mark.parametrize("name", sorted(FINGERS))
def test_fingertips_are_one_per_finger(name):
    """One fingertip point per finger: each on a link of its own that some joint moves without moving another."""
    from electrograsp.transfer._joints import fingertips

    model = _model(name)
    tips = fingertips(model)
    assert len(tips) == FINGERS[name], [p.name for p in tips]
    kin = Kinematics(model)
    moves = kin.ancestors[[model.link_index(p.link) for p in tips]]  # (tips, joints): joint moves the tip's link
    assert len({p.link for p in tips}) == len(tips)
    for i, p in enumerate(tips):
        others = np.delete(moves, i, axis=0).any(axis=0)
        assert (moves[i] & ~others).any(), f"{name}: no joint moves {p.name} alone"
