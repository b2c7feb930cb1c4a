"""The force-closure task map: contacts on the surface, sign agreement with epsilon, and planning."""

from __future__ import annotations

import numpy as np
import pytest

from electrograsp import robots
from electrograsp.electrostatics import charge
from electrograsp.grasp import epsilon, force_closure, smooth_quality
from electrograsp.kinematics import Kinematics
from electrograsp.objects import sphere
from electrograsp.planning import Aico, AicoParams, Task
from electrograsp.planning.force_closure import surface_contacts
from electrograsp.planning.maps import ForceClosureMap, JointLimitMap

RADIUS = 0.03
TIPS = ["thumb_tip", "finger1_tip", "finger2_tip"]
MU = 0.5


@pytest.fixture(scope="module")
def hand(tmp_path_factory):
    """The SDH alone with a 3 cm sphere at its grasp centre (base pose: the hand in the sphere's frame)."""
    cache = tmp_path_factory.mktemp("cache")
    b = charge(sphere(RADIUS), cache=cache).bake(resolution=32, cache=cache)
    model = robots.load("schunk_sdh")
    kin = Kinematics(model)
    gc = model.config["grasp_center"]
    centre = kin.attached(model.home, [model.link_index(gc["link"])], [gc["offset"]], jacobian=False)[0][0, 0]
    base = np.eye(4)
    base[:3, 3] = -centre
    return b, model, ForceClosureMap(model, b, TIPS, mu=MU, base_pose=base)


def test_contacts_lie_on_the_sphere_with_radial_inward_normals(hand):
    b, _, _ = hand
    rng = np.random.default_rng(0)
    d = rng.standard_normal((50, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pts = d * rng.uniform(1.2 * RADIUS, 3 * RADIUS, (50, 1))
    s, n = surface_contacts(b, pts)
    # The icosphere's facets sit within (1 - cos) of the radius; field lines of a sphere are radial.
    assert np.abs(np.linalg.norm(s, axis=1) - RADIUS).max() < 2e-3 * RADIUS / 0.03
    radial = -s / np.linalg.norm(s, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.einsum("pi,pi->p", n, radial), -1, 1))).max() < 3.0
    assert np.degrees(np.arccos(np.clip(np.einsum("pi,pi->p", -radial, d), -1, 1))).max() < 3.0


def test_quality_sign_agrees_with_epsilon_and_the_jacobian_with_a_coarser_difference(hand):
    _, model, fm = hand
    rng = np.random.default_rng(1)
    qs = model.home + rng.uniform(-0.6, 0.6, (4, model.dof))
    qs = np.clip(qs, model.lower, model.upper)
    phi, jac = fm.evaluate(qs)
    s, n = fm.contacts(qs)
    for k in range(len(qs)):
        eps = epsilon(s[k], n[k], MU)
        assert np.sign(phi[k, 0]) == np.sign(eps) or abs(eps) < 1e-3
        assert (phi[k, 0] > 0) <= force_closure(s[k], n[k], MU)
    np.testing.assert_allclose(fm.value(qs), phi, rtol=1e-12, atol=1e-15)  # the Jacobian-free value agrees
    # An independent difference (step 10x larger, straight through contacts and the measure).
    h = 1e-3
    q = qs[0]
    fd = []
    for j in range(model.dof):
        e = np.zeros(model.dof)
        e[j] = h
        vals = [smooth_quality(*[a[0] for a in fm.contacts(q + sgn * e)], MU, temperature=fm.temperature)
                for sgn in (1, -1)]
        fd.append((vals[0] - vals[1]) / (2 * h))
    assert np.allclose(jac[0, 0], fd, atol=5e-2 * np.abs(fd).max())


@pytest.mark.slow
def test_aico_with_the_force_closure_task_turns_an_open_grasp_into_force_closure(hand):
    """At home the three tips project onto the sphere's top cap (not force closure, by the LP);
    planning on the smooth quality alone closes the fingers around the equator."""
    _, model, fm = hand
    s, n = fm.contacts(model.home)
    assert not force_closure(s[0], n[0], MU)
    tasks = [Task(fm, 1e2, [0.1], final_only=True), Task(JointLimitMap(model), 1e4, np.zeros(model.dof))]
    res = Aico(AicoParams(T=10, max_iterations=25), model.home, W=np.eye(model.dof), tasks=tasks).solve()
    s, n = fm.contacts(res.q[-1])
    assert force_closure(s[0], n[0], MU) and epsilon(s[0], n[0], MU) > 0
    assert res.cost < res.cost_history[0]
