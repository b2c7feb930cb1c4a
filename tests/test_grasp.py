"""Grasp quality: force closure by LP, the Ferrari-Canny epsilon and the smooth measure, checked
against physics facts (frictionless spheres, two hard fingers, the planar antipodal closed form),
geometric invariances, monotonicity in the cone, and each other."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from electrograsp.errors import InvalidInputError
from electrograsp.grasp import (
    DEFAULT_TEMPERATURE,
    epsilon,
    epsilon_planar,
    force_closure,
    smooth_quality,
    smooth_quality_and_gradient,
    smooth_quality_warm,
    wrench_basis,
)

#: |epsilon| below which the LP and the hull may legitimately disagree (both sit at their tolerances).
AGREE_TOL = 1e-7
#: Well-spread contact directions on a sphere.
TETRAHEDRON = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3.0)
OCTAHEDRON = np.vstack([np.eye(3), -np.eye(3)])
CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) / np.sqrt(3.0)


def sphere_grasp(directions, radius=1.0, origin=(0.0, 0.0, 0.0)):
    """Contacts on a sphere at the given directions, normals to its centre."""
    d = np.asarray(directions, dtype=float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return np.asarray(origin) + radius * d, -d


def rotation(q) -> np.ndarray:
    """The rotation of a (non-zero) quaternion ``wxyz``."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def random_grasp(rng, k_max=6):
    """Contacts near a sphere of radius 5 cm, normals roughly to its centre: about a third force closure."""
    k = int(rng.integers(2, k_max + 1))
    d = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    points = 0.05 * d * rng.uniform(0.8, 1.2, size=(k, 1))
    normals = -d + rng.normal(scale=0.3, size=(k, 3))
    mu = 0.0 if rng.random() < 0.1 else float(rng.uniform(0.05, 1.0))
    return points, normals, mu, int(rng.integers(3, 9))


unit3 = hnp.arrays(float, 3, elements=st.floats(-1.0, 1.0)).filter(lambda v: np.linalg.norm(v) > 0.1)
quaternions = hnp.arrays(float, 4, elements=st.floats(-1.0, 1.0)).filter(lambda v: np.linalg.norm(v) > 0.1)


@st.composite
def grasps(draw, k_min=2, k_max=6):
    """Contacts near a sphere with perturbed inward normals (a mix of force-closure and not)."""
    k = draw(st.integers(k_min, k_max))
    d = np.array([draw(unit3) for _ in range(k)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    radii = np.array([draw(st.floats(0.5, 1.5)) for _ in range(k)])
    tilt = np.array([draw(hnp.arrays(float, 3, elements=st.floats(-0.5, 0.5))) for _ in range(k)])
    normals = -d + tilt
    if np.any(np.linalg.norm(normals, axis=1) < 0.1):
        normals = -d
    return d * radii[:, None], normals, draw(st.floats(0.0, 1.5)), draw(st.integers(3, 8))


# --- the public surface and bad input -------------------------------------------------------------

def test_all_names_resolve():
    module = importlib.import_module("electrograsp.grasp")
    assert len(module.__all__) == len(set(module.__all__))
    assert [n for n in module.__all__ if not hasattr(module, n)] == []


def test_module_examples_run():
    from electrograsp.grasp import quality

    assert doctest.testmod(quality).failed == 0


P, N = sphere_grasp(TETRAHEDRON)


@pytest.mark.parametrize("fn", [epsilon, force_closure, wrench_basis, smooth_quality])
@pytest.mark.parametrize("args, kwargs, match", [
    ((P[:, :2], N[:, :2], 0.5), {}, r"points must have shape \(k, 3\)"),
    ((np.empty((0, 3)), np.empty((0, 3)), 0.5), {}, "k >= 1"),
    ((P, N[:3], 0.5), {}, "normals must have the shape of points"),
    ((np.where(np.eye(4, 3, dtype=bool), np.nan, P), N, 0.5), {}, "points must be finite"),
    ((P, np.where(np.eye(4, 3, dtype=bool), np.inf, N), 0.5), {}, "normals must be finite"),
    ((P, np.vstack([N[:3], [0, 0, 0]]), 0.5), {}, r"normals must be non-zero.*\[3\]"),
    ((P, N, -0.1), {}, "mu must be a finite friction coefficient >= 0"),
    ((P, N, float("nan")), {}, "mu must be a finite real"),
    ((P, N, "high"), {}, "mu must be a finite real"),
    ((P, N, 0.5, 2), {}, "edges must be an integer >= 3, got 2"),
    ((P, N, 0.5, 4.5), {}, "edges must be an integer >= 3, got 4.5"),
    ((P, N, 0.5), {"center": [0.0, 0.0]}, r"center must be None or a point of shape \(3,\)"),
    ((P, N, 0.5), {"center": [0.0, np.nan, 0.0]}, "center must be finite"),
    ((P, N, 0.5), {"torque_scale": 0.0}, "torque_scale must be a finite real > 0"),
    ((P, N, 0.5), {"torque_scale": np.nan}, "torque_scale must be a finite real"),
])
def test_bad_input_is_named(fn, args, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        fn(*args, **kwargs)


@pytest.mark.parametrize("temperature", [0.0, -1e-3, float("nan"), None])
def test_bad_temperature(temperature):
    with pytest.raises(InvalidInputError, match="temperature must be a finite real"):
        smooth_quality(P, N, 0.5, temperature=temperature)


def test_bad_planar_input():
    with pytest.raises(InvalidInputError, match=r"points must have shape \(k, 2\)"):
        epsilon_planar(P, N, 0.5)
    with pytest.raises(InvalidInputError, match=r"center must be None or a point of shape \(2,\)"):
        epsilon_planar(P[:, :2], N[:, :2], 0.5, center=[0.0, 0.0, 0.0])


# --- the wrench convention ------------------------------------------------------------------------

def test_wrench_basis_convention():
    """Edges have unit normal component and tangential part mu; torques are about the mean over the
    largest distance; normals are normalised; the frame is right-handed, edges evenly spaced."""
    rng = np.random.default_rng(0)
    points, normals, mu, m = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), 0.7, 6
    w = wrench_basis(points, 3.0 * normals, mu, m).reshape(5, m, 6)
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    f, tau = w[..., :3], w[..., 3:]
    np.testing.assert_allclose(np.einsum("kmj,kj->km", f, n), 1.0, atol=1e-12)
    tangential = f - n[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), mu, atol=1e-12)
    cos_step = np.einsum("kj,kj->k", tangential[:, 0], tangential[:, 1]) / mu**2
    np.testing.assert_allclose(cos_step, np.cos(2 * np.pi / m), atol=1e-12)
    turn = np.einsum("kj,kj->k", np.cross(tangential[:, 0], tangential[:, 1]), n)
    assert np.all(turn > 0), "edges must turn counter-clockwise about the normal"
    c = points.mean(axis=0)
    rho = np.linalg.norm(points - c, axis=1).max()
    np.testing.assert_allclose(tau, np.cross((points - c)[:, None, :], f) / rho, atol=1e-12)
    w2 = wrench_basis(points, normals, mu, m, center=np.zeros(3), torque_scale=2.0).reshape(5, m, 6)
    np.testing.assert_allclose(w2[..., 3:], np.cross(points[:, None, :], f) / 2.0, atol=1e-12)


def test_coincident_contacts_at_the_center_guard_rho():
    """All contacts at c: rho = 0 is guarded, the torques vanish and the nearest wrench is the push."""
    w = wrench_basis(np.zeros((3, 3)), [[0, 0, 1], [0, 1, 0], [1, 0, 0]], 0.5)
    assert np.all(np.isfinite(w)) and np.all(w[:, 3:] == 0.0)


def test_single_contact_is_minus_one():
    """One contact resists nothing; its nearest wrench to zero is the pure normal push [n; 0], of
    length 1 with unit-normal-component edges: epsilon = -1 whatever mu and m."""
    for mu, m in [(0.0, 3), (0.4, 5), (2.0, 8)]:
        assert epsilon([[0.1, 0.2, 0.3]], [[0.0, 0.0, 2.0]], mu, m) == pytest.approx(-1.0, abs=1e-12)
        assert not force_closure([[0.1, 0.2, 0.3]], [[0.0, 0.0, 2.0]], mu, m)


def test_outside_epsilon_is_minus_the_distance_to_the_hull():
    """Against an independent solve of min |W^T lambda| over the simplex (SLSQP)."""
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 6:
        points, normals, mu, m = random_grasp(rng, k_max=4)
        e = epsilon(points, normals, mu, m)
        if e >= -1e-3:
            continue
        assert -e == pytest.approx(_distance_by_slsqp(wrench_basis(points, normals, mu, m)), abs=1e-6)
        checked += 1


def _distance_by_slsqp(w):
    from scipy.optimize import minimize

    n_w = w.shape[0]
    res = minimize(lambda lam: np.sum((w.T @ lam) ** 2), np.full(n_w, 1.0 / n_w),
                   jac=lambda lam: 2.0 * w @ (w.T @ lam), bounds=[(0.0, None)] * n_w, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda lam: lam.sum() - 1.0, "jac": lambda lam: np.ones(n_w)}],
                   options={"ftol": 1e-15, "maxiter": 500})
    return float(np.sqrt(res.fun))


def test_qhull_failure_falls_back_to_joggle(monkeypatch):
    """If plain qhull raises (precision trouble on a barely full hull), the joggled hull is used."""
    from scipy.spatial import ConvexHull, QhullError

    from electrograsp.grasp import _hull

    points, normals = sphere_grasp(OCTAHEDRON)
    expected = epsilon(points, normals, 0.5)
    calls = []

    def flaky(w, qhull_options=None):
        calls.append(qhull_options)
        if qhull_options is None:
            raise QhullError("QH6271 simulated precision error")
        return ConvexHull(w, qhull_options=qhull_options)

    monkeypatch.setattr(_hull, "ConvexHull", flaky)
    assert epsilon(points, normals, 0.5) == pytest.approx(expected, abs=1e-8)
    assert calls == [None, "QJ"]


# --- physics facts --------------------------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(directions=st.lists(unit3, min_size=1, max_size=12), radius=st.floats(0.01, 2.0),
       origin=hnp.arrays(float, 3, elements=st.floats(-1.0, 1.0)),
       center=st.none() | hnp.arrays(float, 3, elements=st.floats(-1.0, 1.0)), m=st.integers(3, 8))
def test_frictionless_sphere_is_never_force_closure(directions, radius, origin, center, m):
    """Every frictionless normal passes through the centre: no torque about it can be resisted."""
    points, normals = sphere_grasp(directions, radius, origin)
    assert not force_closure(points, normals, 0.0, m, center=center)
    assert epsilon(points, normals, 0.0, m, center=center) <= 0.0
    assert smooth_quality(points, normals, 0.0, m, center=center) < 0.0


@settings(max_examples=40, deadline=None)
@given(points=hnp.arrays(float, (2, 3), elements=st.floats(-1.0, 1.0)), normals=st.lists(unit3, min_size=2, max_size=2),
       mu=st.floats(0.0, 10.0), m=st.integers(3, 12))
def test_two_hard_fingers_are_never_force_closure(points, normals, mu, m):
    """Forces through two points have no moment about the line joining them, whatever the friction."""
    assert not force_closure(points, normals, mu, m)
    assert epsilon(points, normals, mu, m) <= 0.0
    assert smooth_quality(points, normals, mu, m) < 0.0


def test_two_antipodal_fingers_with_huge_friction():
    points, normals = sphere_grasp([[1, 0, 0], [-1, 0, 0]])
    assert not force_closure(points, normals, 100.0, 16)
    assert epsilon(points, normals, 100.0, 16) == 0.0      # the origin is inside a flat (rank 5) hull


@pytest.mark.parametrize("mu", [0.05, 0.2, 0.5, 1.0, 2.0, 5.0])
@pytest.mark.parametrize("radius", [0.03, 1.0])
def test_planar_antipodal_disk_closed_form(mu, radius):
    """Contacts at (±r, 0), normals to the centre, edges n ± mu t: epsilon = mu / sqrt(2 + mu^2)."""
    points = [[radius, 0.0], [-radius, 0.0]]
    normals = [[-1.0, 0.0], [1.0, 0.0]]
    assert epsilon_planar(points, normals, mu) == pytest.approx(mu / np.sqrt(2.0 + mu**2), rel=1e-12)
    turn = rotation([np.cos(0.35), 0.0, 0.0, np.sin(0.35)])[:2, :2]     # rotate the grasp in the plane
    shifted = np.asarray(points) @ turn.T + [0.3, -0.2]
    assert epsilon_planar(shifted, np.asarray(normals) @ turn.T, mu) == pytest.approx(
        mu / np.sqrt(2.0 + mu**2), rel=1e-12)


def test_planar_non_closure():
    assert epsilon_planar([[1, 0], [-1, 0]], [[-1, 0], [1, 0]], 0.0) == 0.0     # frictionless squeeze
    assert epsilon_planar([[1, 0], [0, 1]], [[-1, 0], [0, -1]], 0.2) < 0.0       # nothing resists -x - y


@pytest.mark.parametrize("directions", [TETRAHEDRON, OCTAHEDRON, CUBE], ids=["4", "6", "8"])
def test_well_spread_sphere_contacts_are_force_closure(directions):
    points, normals = sphere_grasp(directions, radius=0.04, origin=(0.1, 0.2, 0.3))
    assert force_closure(points, normals, 0.5)
    assert epsilon(points, normals, 0.5) > 0.1
    assert smooth_quality(points, normals, 0.5) > 0.1


def test_epsilon_increases_with_mu_and_edges_on_the_tetrahedron():
    points, normals = sphere_grasp(TETRAHEDRON)
    by_mu = [epsilon(points, normals, mu) for mu in (0.1, 0.3, 0.5, 0.8, 1.2)]
    assert np.all(np.diff(by_mu) > 0.01)
    by_m = [epsilon(points, normals, 0.5, m) for m in (4, 8, 16, 32)]
    assert np.all(np.diff(by_m) > 0.0)
    assert by_m[3] - by_m[2] < by_m[2] - by_m[1] < by_m[1] - by_m[0]      # converging to the true cone


@settings(max_examples=25, deadline=None)
@given(grasp=grasps(), ratio=st.floats(0.1, 0.9))
def test_epsilon_is_monotone_in_mu_and_nested_edges(grasp, ratio):
    """Smaller-mu edges lie inside the bigger cone's hull; m edges are among 2m: the hull only grows."""
    points, normals, mu, m = grasp
    assert epsilon(points, normals, ratio * mu, m) <= epsilon(points, normals, mu, m) + 1e-12
    assert epsilon(points, normals, mu, m) <= epsilon(points, normals, mu, 2 * m) + 1e-12


# --- units and invariances ------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_torque_scale(seed):
    """Joint scaling of the grasp and of rho changes nothing; rho alone changes |eps| within the
    stretch of diag(1, 1, 1, s, s, s), s = rho / rho', and never its sign."""
    points, normals, mu, m = random_grasp(np.random.default_rng(seed))
    rng = np.random.default_rng(100 + seed)
    center, rho = rng.normal(scale=0.01, size=3), 0.07
    e = epsilon(points, normals, mu, m, center=center, torque_scale=rho)
    for factor in (0.01, 3.0, 1000.0):
        assert epsilon(factor * points, normals, mu, m, center=factor * center,
                       torque_scale=factor * rho) == pytest.approx(e, rel=1e-9, abs=1e-12)
        assert epsilon(factor * points, normals, mu, m) == pytest.approx(epsilon(points, normals, mu, m),
                                                                         rel=1e-9, abs=1e-12)
    for s in (0.25, 0.5, 2.0, 4.0):
        e2 = epsilon(points, normals, mu, m, center=center, torque_scale=rho / s)
        assert np.sign(e2) == np.sign(e)
        assert min(1, s) * abs(e) - 1e-12 <= abs(e2) <= max(1, s) * abs(e) + 1e-12


@settings(max_examples=30, deadline=None)
@given(grasp=grasps(k_min=3), q=quaternions, shift=hnp.arrays(float, 3, elements=st.floats(-2.0, 2.0)),
       center=st.none() | hnp.arrays(float, 3, elements=st.floats(-0.5, 0.5)))
def test_rigid_motion_invariance(grasp, q, shift, center):
    """Rotating and translating the whole grasp (and the centre with it) changes no quality; the
    smooth measure's gradient rotates with the grasp."""
    points, normals, mu, m = grasp
    rot = rotation(q)
    moved_center = None if center is None else center @ rot.T + shift
    e = epsilon(points, normals, mu, m, center=center)
    e_moved = epsilon(points @ rot.T + shift, normals @ rot.T, mu, m, center=moved_center)
    assert e_moved == pytest.approx(e, abs=1e-9)
    value, grad = smooth_quality_and_gradient(points, normals, mu, m, center=center, temperature=1e-2)
    value2, grad2 = smooth_quality_and_gradient(points @ rot.T + shift, normals @ rot.T, mu, m,
                                                center=moved_center, temperature=1e-2)
    assert value2 == pytest.approx(value, abs=1e-9)
    unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    if np.linalg.norm(np.cross(unit[0], unit[1:]), axis=1).max() > 1e-3:
        # (with every normal parallel the grasp frame hangs on the points and may switch under the
        # gradient's differences: the measure is invariant, its gradient at such a switch is not defined)
        np.testing.assert_allclose(grad2, grad @ rot.T, atol=1e-5 * (1 + np.abs(grad).max()))


def test_rigid_motion_invariance_of_a_pad_grasp():
    """All normals parallel (two flat pads): the grasp frame comes from the points, still invariant."""
    pad = np.array([[0.01, 0.0], [-0.005, 0.009], [-0.005, -0.009]])
    points = np.vstack([np.c_[pad, np.full(3, 0.02)], np.c_[pad[::-1] * [1, -1], np.full(3, -0.02)]])
    normals = np.repeat([[0, 0, -1.0], [0, 0, 1.0]], 3, axis=0)
    e = epsilon(points, normals, 0.6)
    assert e > 0.0 and force_closure(points, normals, 0.6)
    for seed in range(3):
        rot = rotation(np.random.default_rng(seed).normal(size=4))
        assert epsilon(points @ rot.T + 0.5, normals @ rot.T, 0.6) == pytest.approx(e, abs=1e-10)


# --- LP against hull, smooth against epsilon ------------------------------------------------------

@settings(max_examples=80, deadline=None)
@given(grasp=grasps(k_max=7))
def test_lp_agrees_with_epsilon(grasp):
    points, normals, mu, m = grasp
    e = epsilon(points, normals, mu, m)
    closure = force_closure(points, normals, mu, m)
    if abs(e) > AGREE_TOL:
        assert closure == (e > 0.0), f"LP says {closure}, epsilon = {e}"


def test_smooth_sign_agrees_with_epsilon():
    """On 300 random grasps (about a third force closure): Q < 0 and Q <= eps whenever not force
    closure; eps - T (log(12 N) + 2.5e-3) <= Q <= sqrt(6) eps whenever force closure. So the signs
    differ only for force-closure grasps with eps < T log(12 N) (< 1e-3 here)."""
    rng = np.random.default_rng(2024)
    rows = []
    for _ in range(300):
        points, normals, mu, m = random_grasp(rng)
        rows.append((epsilon(points, normals, mu, m), smooth_quality(points, normals, mu, m), len(points) * m))
    e, q, n_w = np.array(rows).T
    closure = e > 0.0
    assert 0.2 < closure.mean() < 0.6, "the sample should mix force closure and not"
    band = DEFAULT_TEMPERATURE * (np.log(12 * n_w) + 2.5e-3)
    assert np.all(q[~closure] < 0.0) and np.all(q[~closure] <= e[~closure] + 1e-12)
    assert np.all(q[closure] >= e[closure] - band[closure] - 1e-12)
    assert np.all(q[closure] <= np.sqrt(6.0) * e[closure] + 1e-12)
    disagree = (q > 0.0) != closure
    assert np.all(np.abs(e[disagree]) < 1e-3), f"sign disagreements at eps = {e[disagree]}"
    assert disagree.mean() <= 0.02


#: Warm and cold solves of the same grasp agree to this (both converge to the Newton tolerance).
WARM_TOL = 1e-12


@settings(max_examples=40, deadline=None)
@given(grasp=grasps(k_max=5), which=st.integers(0, 4), shift=hnp.arrays(float, 3, elements=st.floats(-1e-3, 1e-3)),
       temperature=st.sampled_from([1e-2, 1e-3, DEFAULT_TEMPERATURE]))
def test_a_warm_start_reaches_the_cold_value(grasp, which, shift, temperature):
    """From the face minimisers of a nearby grasp (what the force-closure map's finite differences do) the
    solve skips the continuation and lands on the same value: each face problem has a unique minimiser."""
    points, normals, mu, m = grasp
    value, state = smooth_quality_warm(points, normals, mu, m, temperature=temperature)
    assert value == smooth_quality(points, normals, mu, m, temperature=temperature)  # no start: the cold solve
    moved = points.copy()
    moved[which % len(points)] += shift
    warm, _ = smooth_quality_warm(moved, normals, mu, m, temperature=temperature, start=state)
    assert warm == pytest.approx(smooth_quality(moved, normals, mu, m, temperature=temperature), abs=WARM_TOL)


def test_a_warm_start_of_the_wrong_shape_is_refused():
    points, normals = sphere_grasp(TETRAHEDRON)
    with pytest.raises(InvalidInputError, match="face minimisers"):
        smooth_quality_warm(points, normals, 0.5, start=np.zeros((12, 6)))
    with pytest.raises(InvalidInputError, match="face minimisers"):
        smooth_quality_warm(points, normals, 0.5, start=np.full((12, 5), np.nan))


@pytest.mark.parametrize("temperature", [1e-2, DEFAULT_TEMPERATURE])
@pytest.mark.parametrize("seed", [3, 7, 11])
def test_smooth_gradient_matches_finite_differences(seed, temperature):
    points, normals, mu, m = random_grasp(np.random.default_rng(seed), k_max=4)
    value, grad = smooth_quality_and_gradient(points, normals, mu, m, temperature=temperature)
    assert value == smooth_quality(points, normals, mu, m, temperature=temperature)
    h = 0.05 * (1e-7 if temperature < 1e-3 else 1e-6)
    fd = np.zeros_like(points)
    for i in range(points.shape[0]):
        for x in range(3):
            step = np.zeros_like(points)
            step[i, x] = h
            fd[i, x] = (smooth_quality(points + step, normals, mu, m, temperature=temperature)
                        - smooth_quality(points - step, normals, mu, m, temperature=temperature)) / (2 * h)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-4 * np.abs(fd).max())
