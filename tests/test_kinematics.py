"""Kinematics beyond the per-robot checks: batching, composition, scaling, collision distances and
their gradients, and bad input."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
import trimesh
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp import robots
from electrograsp.errors import ConfigError, InvalidInputError
from electrograsp.kinematics import CollisionModel, Kinematics, load_model, obstacle_box, obstacle_from_mesh, parse_urdf

#: The mesh penetration estimate's agreement with an exact box's depth [m]: the broad phase's grid (5 mm) and
#: cover; it errs deep (a primitive's reach towards the nearest surface point overstates it at edges), at most
#: SHALLOW_TOL shallow.
PENETRATION_TOL = 5e-3
SHALLOW_TOL = 3e-3

COMPOSITIONS = [n for n in robots.available() if "compose" in robots.load(n).config]


@pytest.mark.parametrize("name", COMPOSITIONS)
def test_composed_urdf_is_up_to_date(name):
    model = robots.load(name)
    assert robots.compose(name, write=False) == model.urdf_path.read_text(), (
        f"{name}.urdf is stale: run `electrograsp robots compose {name}`")


@pytest.mark.parametrize("name", COMPOSITIONS)
def test_composition_places_the_hand_at_the_adapter(name):
    """The hand's points in the composed robot = the flange pose times the adapter times the hand's FK."""
    from electrograsp.kinematics import transform

    combo = robots.load(name)
    spec = combo.config["compose"]
    arm, hand = robots.load(spec["arm"]), robots.load(spec["hand"])
    rng = np.random.default_rng(0)
    q_arm = arm.lower + (arm.upper - arm.lower) * rng.uniform(0.3, 0.7, arm.dof)
    q_hand = hand.home
    q = np.concatenate([q_arm, q_hand])
    assert combo.actuated == arm.actuated + hand.actuated
    flange = Kinematics(arm).link_pose(q_arm, spec["parent_link"])[0]
    adapter = transform(spec["adapter"]["xyz"], spec["adapter"]["rpy"])
    hand_pts = Kinematics(hand).points(q_hand)[0]
    expected = (flange @ adapter @ np.c_[hand_pts, np.ones(len(hand_pts))].T).T[:, :3]
    combo_pts = Kinematics(combo).points(q)[0]
    assert np.allclose(combo_pts[len(arm.points):], expected, atol=1e-12)


def test_batched_fk_equals_one_at_a_time():
    model = robots.load("lwr4_shadow")
    kin = Kinematics(model)
    rng = np.random.default_rng(1)
    qs = model.lower + (model.upper - model.lower) * rng.uniform(0, 1, (7, model.dof))
    pos, jac = kin.points(qs, jacobian=True)
    for k, q in enumerate(qs):
        p1, j1 = kin.points(q, jacobian=True)
        assert np.array_equal(p1[0], pos[k]) and np.array_equal(j1[0], jac[k])


def test_proxy_vertex_jacobians_match_finite_differences():
    model = robots.load("lwr4_sdh")
    kin = Kinematics(model)
    q = model.home + 0.1
    tris, jac = kin.proxy(q, jacobian=True)
    h = 1e-6
    for i in range(model.dof):
        e = np.zeros(model.dof)
        e[i] = h
        fd = (kin.proxy(q + e) - kin.proxy(q - e)) / (2 * h)
        assert np.abs(fd[0] - jac[0, ..., i]).max() < 1e-8


@settings(max_examples=20, deadline=None)
@given(st.floats(0.12, 0.26))
def test_human_hand_scales_linearly_with_hand_length(hl):
    ref = robots.load("human_hand")
    scaled = robots.load("human_hand", hand_length=hl)
    s = hl / ref.config["scale_reference"]["hand_length"]
    q = ref.home.copy()
    q[6:] += 0.2  # flex every finger joint a little (wrist pose stays at the origin)
    q = np.clip(q, ref.lower, ref.upper)
    pa, pb = Kinematics(ref).points(q)[0], Kinematics(scaled).points(q)[0]
    assert np.allclose(pb, s * pa, atol=1e-12)
    link = next(iter(n for n, l in scaled.urdf.links.items() if l.mass > 0))
    assert np.isclose(scaled.urdf.links[link].mass, ref.urdf.links[link].mass * s**3)


def test_scaling_needs_a_reference():
    with pytest.raises(InvalidInputError, match="scale_reference"):
        robots.load("schunk_sdh", hand_length=0.2)


def test_unknown_robot_lists_the_valid_names():
    with pytest.raises(InvalidInputError, match="lwr4_sdh"):
        robots.load("no_such_robot")


def test_joint_limit_violation_names_the_joint():
    model = robots.load("kuka_lwr4")
    q = model.home.copy()
    q[3] = 5.0
    with pytest.raises(InvalidInputError, match="lwr4_a4_joint"):
        model.check_limits(q)


@pytest.mark.parametrize("xml, message", [
    ("<robot><link name='a'/><joint name='j' type='ball'><parent link='a'/><child link='a'/></joint></robot>",
     "not supported"),
    ("<robot><link name='a'/><link name='b'/><joint name='j' type='fixed'><parent link='a'/>"
     "<child link='c'/></joint></robot>", "unknown links"),
    ("<robot><link name='a'/><link name='a'/></robot>", "duplicated"),
    ("<robot><link name='a'/></robt>", "not valid XML"),
    ("<robot><link name='a'><collision><geometry><box size='1 2'/></geometry></collision></link></robot>",
     "box size"),
])
def test_bad_urdf_is_refused_with_a_clear_error(xml, message):
    with pytest.raises(ConfigError, match=message):
        parse_urdf(xml)


def _fd_distance(cm, q, fn, h=1e-6):
    grads = []
    for i in range(len(q)):
        e = np.zeros(len(q))
        e[i] = h
        grads.append((fn(q + e) - fn(q - e)) / (2 * h))
    return np.stack(grads, axis=-1)


def test_obstacle_distance_of_a_sphere_primitive_is_exact():
    """A box obstacle beside the LWR4 base cylinder: the distance is the analytic gap."""
    model = robots.load("kuka_lwr4")
    cm = CollisionModel(model)
    q = np.zeros(model.dof)
    box = obstacle_box([0.1, 0.1, 0.1], np.array([[1, 0, 0, 0.5], [0, 1, 0, 0.0], [0, 0, 1, 0.05], [0, 0, 0, 1]]))
    ds = cm.obstacle_distances(q, [box])
    base_link = model.link_names[0]
    base_prims = [i for i, (li, _) in enumerate(cm.prims) if model.link_names[li] == base_link]
    g = cm.prims[base_prims[0]][1]
    assert g.kind == "cylinder"
    radius = g.size[0]
    gap = 0.5 - 0.05 - radius  # box face at x = 0.45, base cylinder along z through the origin
    assert abs(ds.distance[base_prims[0]] - gap) < 1e-5


def test_obstacle_distance_gradients_match_finite_differences():
    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model)
    kin = Kinematics(model)
    q = model.home.copy()
    palm = kin.points(q)[0][model.point_index("palm_center")]
    sphere = trimesh.creation.icosphere(3, radius=0.05)
    obs = obstacle_from_mesh(sphere, np.array([[1, 0, 0, palm[0] - 0.12], [0, 1, 0, palm[1]], [0, 0, 1, palm[2] - 0.02],
                                               [0, 0, 0, 1]]))
    ds = cm.obstacle_distances(q, [obs])
    closest = np.argsort(ds.distance)[:5]
    fd = _fd_distance(cm, q, lambda qq: cm.obstacle_distances(qq, [obs], gradient=False).distance)
    for i in closest:
        assert ds.distance[i] > 0
        assert np.allclose(ds.gradient[i], fd[i], atol=2e-3), f"primitive {i}"


def _box_around(kin, q, link: str, shift, ext=(0.04, 0.04, 0.04)):
    """An axis-aligned box (extents, pose) centred ``shift (3,)`` [m] from ``link``'s origin at ``q``."""
    pose = np.eye(4)
    pose[:3, 3] = kin.link_poses(q[None])[0][kin.model.link_index(link)][:3, 3] + np.asarray(shift, float)
    return np.asarray(ext, float), pose


def test_mesh_distance_gradients_of_every_primitive_kind_match_finite_differences():
    """The Shadow hand's spheres, cylinders and boxes against a box given as a mesh, all clear of it: the
    gradients equal finite differences (fcl returns a sphere's witness point against a mesh in the sphere's own
    frame; taken as a world point, it flipped the gradient)."""
    model = robots.load("lwr4_shadow")
    cm = CollisionModel(model)
    kin = cm.kin
    q = model.home + 0.05 * np.random.default_rng(1).normal(size=model.dof)
    ext, pose = _box_around(kin, q, "rh_ffdistal", [0.0, 0.0, 0.03])
    obs = obstacle_from_mesh(trimesh.creation.box(extents=ext, transform=pose))
    ds = cm.obstacle_distances(q, [obs])
    near = np.flatnonzero((ds.distance > 1e-3) & (ds.distance < 0.02))
    kinds = {cm.prims[ds.pairs[i][0]][1].kind for i in near}
    assert {"sphere", "cylinder"} <= kinds  # the case the bug was in, and another
    fd = _fd_distance(cm, q, lambda qq: cm.obstacle_distances(qq, [obs], gradient=False).distance)
    for i in near:
        assert np.allclose(ds.gradient[i], fd[i], atol=2e-3), f"primitive {i} ({cm.prims[ds.pairs[i][0]][1].kind})"


@pytest.mark.parametrize("shift", [[0.0, 0.0, 0.0], [0.0, 0.0, -0.004], [0.01, 0.0, 0.0]])
def test_mesh_penetration_has_the_depth_of_the_exact_box(shift):
    """A box given as a mesh against the same box as an fcl primitive (exact signed distance): where links sink
    in, the mesh's estimate (fcl itself gives -1 or ~0 there) agrees with the exact depth to about the
    broad phase's resolution, is negative, and pushes out (its gradient along the exact one)."""
    model = robots.load("lwr4_shadow")
    cm = CollisionModel(model)
    q = model.home.copy()
    ext, pose = _box_around(cm.kin, q, "rh_ffdistal", shift)
    exact = cm.obstacle_distances(q, [obstacle_box(ext, pose)])
    mesh = cm.obstacle_distances(q, [obstacle_from_mesh(trimesh.creation.box(extents=ext, transform=pose))])
    inside = exact.distance < -1e-3
    assert inside.sum() >= 3
    assert (mesh.distance[inside] < 0).all()
    np.testing.assert_allclose(mesh.distance[inside], exact.distance[inside], atol=PENETRATION_TOL)
    assert (mesh.distance[inside] <= exact.distance[inside] + SHALLOW_TOL).all()
    g1, g2 = exact.gradient[inside], mesh.gradient[inside]
    cos = np.sum(g1 * g2, axis=1) / (np.linalg.norm(g1, axis=1) * np.linalg.norm(g2, axis=1))
    assert np.median(cos) > 0.9 and (cos > 0).mean() >= 0.8


def test_a_primitive_wholly_inside_a_mesh_is_a_penetration():
    """fcl measures a mesh as a shell: a link wholly inside gets its positive distance to the surface; the
    collision model reports it as a penetration at least as deep as that distance."""
    model = robots.load("kuka_lwr4")
    cm = CollisionModel(model)
    q = np.zeros(model.dof)
    ext, pose = _box_around(cm.kin, q, model.link_names[3], [0.0, 0.0, 0.0], ext=(0.5, 0.5, 0.5))
    ds = cm.obstacle_distances(q, [obstacle_from_mesh(trimesh.creation.box(extents=ext, transform=pose))])
    exact = cm.obstacle_distances(q, [obstacle_box(ext, pose)])
    deep = exact.distance < -0.05
    assert deep.any()
    assert (ds.distance[deep] < -0.05).all()


def test_self_distance_gradients_match_finite_differences():
    model = robots.load("schunk_sdh")
    cm = CollisionModel(model)
    q = model.home + np.array([0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5])
    ds = cm.self_distances(q)
    assert len(ds.distance) > 0
    fd = _fd_distance(cm, q, lambda qq: cm.self_distances(qq, gradient=False).distance)
    ok = ds.distance > 1e-3
    assert np.allclose(ds.gradient[ok], fd[ok], atol=2e-3)


def test_self_collision_pairs_exclude_touching_neighbours_and_detect_a_fist():
    """Home has no self-penetration; flexing the SDH's fingers fully brings distal links together."""
    model = robots.load("schunk_sdh")
    cm = CollisionModel(model)
    assert cm.self_distances(model.home, gradient=False).min > 0
    closed = model.home.copy()
    closed[0] = 0.0  # fingers side by side opposing the thumb
    closed[1:] = 1.2  # every flexion joint well bent
    assert cm.self_distances(closed, gradient=False).min < cm.self_distances(model.home, gradient=False).min


def test_batched_distances_equal_one_configuration_at_a_time():
    """The trajectory-wide query (one kinematics pass, fcl only within the cutoff) changes nothing."""
    model = robots.load("lwr4_sdh")
    cm = CollisionModel(model)
    kin = Kinematics(model)
    rng = np.random.default_rng(4)
    qs = model.home + rng.uniform(-0.1, 0.1, (5, model.dof))
    palm = kin.points(model.home)[0][model.point_index("palm_center")]
    obs = obstacle_box([0.06, 0.06, 0.06], np.array([[1, 0, 0, palm[0] + 0.08], [0, 1, 0, palm[1]],
                                                      [0, 0, 1, palm[2]], [0, 0, 0, 1.0]]))
    batch = cm.obstacle_distances_batch(qs, [obs], cutoff=0.05)
    selfb = cm.self_distances_batch(qs)
    for k, q in enumerate(qs):
        one = cm.obstacle_distances(q, [obs], cutoff=0.05)
        assert np.allclose(batch.distance[k], one.distance) and np.allclose(batch.gradient[k], one.gradient)
        ref = cm.self_distances(q)
        assert np.allclose(selfb.distance[k], ref.distance) and np.allclose(selfb.gradient[k], ref.gradient)
    # Beyond the cutoff the bounding-sphere gap is a lower bound of the true distance.
    full = cm.obstacle_distances_batch(qs, [obs])
    skipped = ~batch.checked
    assert skipped.any() and (batch.distance[skipped] <= full.distance[skipped] + 1e-9).all()
    assert (batch.gradient[skipped] == 0).all()


@pytest.fixture(scope="module")
def sdh_near_a_bottle():
    """The LWR4 + SDH, and a spray bottle (a closed mesh) and a box placed around its palm."""
    from electrograsp.objects import spray_bottle

    model = robots.load("lwr4_sdh")
    palm = Kinematics(model).points(model.home)[0][model.point_index("palm_center")]
    bottle = spray_bottle()
    bottle.apply_translation(palm + np.array([0.05, 0.0, -0.2]))
    box = obstacle_box([0.05, 0.3, 0.02], np.array([[1, 0, 0, palm[0]], [0, 1, 0, palm[1]], [0, 0, 1, palm[2] - 0.12],
                                                     [0, 0, 0, 1.0]]))
    return model, CollisionModel(model), [obstacle_from_mesh(bottle), box]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cutoff=st.sampled_from([np.inf, 0.05, 0.01]), spread=st.floats(0.05, 0.5))
def test_the_least_distance_by_branch_and_bound_is_the_full_batch_minimum(sdh_near_a_bottle, seed, cutoff, spread):
    """obstacle_min_distance_batch skips pairs whose bound cannot beat the least distance found: the same
    minimum as every pair computed, clear of the obstacles or through them (penetrations included)."""
    model, cm, scene = sdh_near_a_bottle
    qs = np.clip(model.home + np.random.default_rng(seed).uniform(-spread, spread, (6, model.dof)), model.lower,
                 model.upper)
    full = cm.obstacle_distances_batch(qs, scene, gradient=False, cutoff=cutoff).distance.min(axis=1)
    np.testing.assert_allclose(cm.obstacle_min_distance_batch(qs, scene, cutoff=cutoff), full, rtol=0, atol=1e-9)
    prims = list(range(0, len(cm.prims), 2))
    part = cm.obstacle_distances_batch(qs, scene[:1], gradient=False, cutoff=cutoff, prims=prims).distance.min(axis=1)
    np.testing.assert_allclose(cm.obstacle_min_distance_batch(qs, scene[:1], cutoff=cutoff, prims=prims), part,
                               rtol=0, atol=1e-9)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), yaw=st.floats(-np.pi, np.pi), tilt=st.floats(-0.5, 0.5))
def test_a_box_obstacle_bound_is_a_lower_bound_and_spares_fcl_the_far_side_of_a_table(sdh_near_a_bottle, seed, yaw,
                                                                                        tilt):
    """A table-sized box (0.8 x 0.8 x 0.04 m, turned and tilted) 12 cm under the SDH's palm: its bounding sphere
    holds most links, yet the primitives' distance to the box itself puts most pairs beyond a 2 cm cutoff. Every
    skipped pair's distance is at most the exact one (fcl on every pair), the computed ones are exact, and the
    collision task (the hinge on a 2 cm cutoff) is what it is with every pair computed."""
    from electrograsp.planning.maps import CollisionMap

    model, cm, _ = sdh_near_a_bottle
    palm = Kinematics(model).points(model.home)[0][model.point_index("palm_center")]
    c, s, ct, st_ = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
    pose = np.eye(4)
    pose[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ np.array([[1, 0, 0], [0, ct, -st_], [0, st_, ct]])
    pose[:3, 3] = palm - [0.0, 0.0, 0.12]
    table = obstacle_box([0.8, 0.8, 0.04], pose)
    qs = np.clip(model.home + np.random.default_rng(seed).uniform(-0.3, 0.3, (5, model.dof)), model.lower,
                 model.upper)
    cutoff = 0.02
    batch = cm.obstacle_distances_batch(qs, [table], cutoff=cutoff)
    full = cm.obstacle_distances_batch(qs, [table])
    centres = cm.obstacle_distances_batch(qs, [table], gradient=False, witness=False, cutoff=cutoff).points[..., 0, :]
    sphere_gap = np.linalg.norm(centres - pose[:3, 3], axis=-1) - cm.radii[batch.pairs[:, 0]] - table.radius
    near = sphere_gap <= cutoff  # the pairs the sphere alone would send to fcl: the hand's and the forearm's
    skipped = ~batch.checked
    assert near.mean() > 0.5 and (skipped & near).sum() > 0.5 * near.sum()
    assert (batch.distance[skipped] <= full.distance[skipped] + 1e-12).all()
    assert (full.distance[skipped] > cutoff).all()
    np.testing.assert_array_equal(batch.distance[batch.checked], full.distance[batch.checked])
    hinge = CollisionMap(model, [table], safe_distance=cutoff, collision=cm)
    phi, jac = hinge.evaluate(qs)
    ref_phi, ref_jac = hinge_of(full, cutoff, hinge.dmin)
    np.testing.assert_array_equal(phi, ref_phi)
    np.testing.assert_allclose(jac, ref_jac, rtol=1e-12, atol=1e-12)


def hinge_of(batch, safe: float, dmin: float):
    from electrograsp.planning.maps import _reciprocal_hinge

    return _reciprocal_hinge(batch.distance, batch.gradient, safe, dmin)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_mesh_broad_phase_never_overestimates_the_distance_and_never_misses_the_inside(seed):
    """Box mesh (its signed distance is analytic): the bound is <= the true distance everywhere and
    -inf (never skip) for points inside."""
    from electrograsp.kinematics import obstacle_from_mesh as from_mesh

    ext = np.array([0.08, 0.05, 0.12])
    pose = np.eye(4)
    pose[:3, 3] = [0.3, -0.1, 0.2]
    ob = from_mesh(trimesh.creation.box(ext), pose)
    rng = np.random.default_rng(seed)
    local = rng.uniform(-0.12, 0.12, (200, 3))
    q = np.abs(local) - ext / 2
    outside = np.linalg.norm(np.maximum(q, 0), axis=1)
    true = np.where(outside > 0, outside, q.max(axis=1))
    bound = ob.broad.lower_bound(local)
    assert (bound <= true + 1e-12).all()
    assert np.isneginf(bound[true < 0]).all()
    # and it is useful: far points get a bound within a cell diagonal and the cover of the true distance
    far = true > 0.02
    assert (true[far] - bound[far] < 0.01).all()


@pytest.mark.parametrize("name", ["lwr4_shadow", "human_hand", "kcl_metamorphic"])
def test_compiled_link_poses_equal_the_numpy_composition(name):
    model = robots.load(name)
    kin = Kinematics(model)
    rng = np.random.default_rng(7)
    q = rng.uniform(model.lower, model.upper, (9, model.dof))
    assert np.allclose(kin.link_poses(q), kin._link_poses_numpy(q), atol=1e-12)


@pytest.mark.parametrize(("hand", "key", "value", "match"), [
    *[("shadow_hand", "grip_torque_scale", v, "grip_torque_scale must be a number in")
      for v in (0.0, -0.2, 1.5, "half", True)],
    *[("kcl_metamorphic", "contact_timestep", v, "contact_timestep must be a step in")
      for v in (0.0, -1e-3, 1e-4, 0.02, "fine", True)]])
def test_a_hand_setting_outside_its_range_is_refused(hand, key, value, match):
    folder = robots.robots_dir() / hand
    config = {**yaml.safe_load((folder / "robot.yaml").read_text()), key: value}
    with pytest.raises(ConfigError, match=match):
        load_model(folder, config=config)


@pytest.mark.parametrize("arm_hand, hand", [("lwr4_sdh", "schunk_sdh"), ("lwr4_shadow", "shadow_hand"),
                                            ("lwr4_metamorphic", "kcl_metamorphic")])
def test_an_arm_with_a_hand_grips_with_the_hands_torque(arm_hand, hand):
    # robot.yaml's grip belongs to the hand (the arm names none): the composition takes it from there
    assert robots.load("kuka_lwr4").grip_torque_scale is None
    assert robots.load(arm_hand).grip_torque_scale == robots.load(hand).grip_torque_scale


@pytest.mark.parametrize("arm_hand, hand", [("lwr4_sdh", "schunk_sdh"), ("lwr4_shadow", "shadow_hand"),
                                            ("lwr4_metamorphic", "kcl_metamorphic")])
def test_an_arm_with_a_hand_steps_its_contacts_as_the_hand_does(arm_hand, hand):
    assert robots.load("kuka_lwr4").contact_timestep is None
    assert robots.load(arm_hand).contact_timestep == robots.load(hand).contact_timestep
    # the Metamorphic's light finger links need the finer step (its README); the others keep the verification's
    assert (robots.load(hand).contact_timestep is not None) == (hand == "kcl_metamorphic")


def test_editing_a_hand_reloads_the_arm_with_that_hand(tmp_path, monkeypatch):
    # the composition takes keys from its parts' robot.yaml: the model cache must notice an edit there
    for name in ("kuka_lwr4", "schunk_sdh", "lwr4_sdh"):
        shutil.copytree(robots.robots_dir() / name, tmp_path / name)
    monkeypatch.setenv("ELECTROGRASP_ROBOTS", str(tmp_path))
    before = robots.load("lwr4_sdh").grip_torque_scale
    hand = tmp_path / "schunk_sdh" / "robot.yaml"
    config = yaml.safe_load(hand.read_text())
    config["grip_torque_scale"] = before / 2
    hand.write_text(yaml.safe_dump(config))
    stat = hand.stat()
    os.utime(hand, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # a coarse clock must still see it change
    assert robots.load("lwr4_sdh").grip_torque_scale == before / 2
