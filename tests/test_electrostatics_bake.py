"""The baked field: grid look-ups against exact evaluation, Jacobians against finite differences and
closed forms, the exact fallback (near the surface, outside the box), persistence and the disk cache.

The shared bake is the 1280-triangle sphere of radius R = 0.05 m at resolution 32 (grid box 0.16 m,
cells of 5.2 mm, about R / 10). Outside a sphere the exact answers are closed forms: a point charge's
field, (u, v) = the point's own spherical angles.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pytest

from electrograsp.electrostatics import BakedField, BakeParams, bake
from electrograsp.electrostatics._shells import SHELL_LEVELS
from electrograsp.errors import CacheError, InvalidInputError
from electrograsp.objects import winding_number

#: Small, cheap bakes for the persistence and cache tests.
SMALL = BakeParams(resolution=8, exit_resolution=5)
SMALL_OTHER = BakeParams(resolution=8, exit_resolution=5, margin=0.5)


# ---------------------------------------------------------------------------------------- helpers
def cell_of(b: BakedField, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell indices (n, 3) of points in the grid box and whether that cell is a near-surface one."""
    ijk = np.clip(np.floor((p - b.origin) / b.spacing).astype(int), 0, b.shape - 2)
    return ijk, b.near[ijk[:, 0], ijk[:, 1], ijk[:, 2]]


def box_points_outside(b: BakedField, radius: float, rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = b.bounds
    p = rng.uniform(lo, hi, size=(20 * n, 3))
    return p[np.linalg.norm(p, axis=1) > 1.02 * radius][:n]


def cell_interior_points(b: BakedField, rng: np.random.Generator, n: int, pole: float = 0.2) -> np.ndarray:
    """Points in grid (not near-surface) cells, at least 0.2 of a cell from the cell's faces, and not
    within ``pole`` (sin of the polar angle) of the z axis, where du/dx is unbounded."""
    ijk = rng.integers(0, b.shape - 1, size=(30 * n, 3))
    ijk = ijk[~b.near[ijk[:, 0], ijk[:, 1], ijk[:, 2]]]
    p = b.origin + (ijk + 0.5 + rng.uniform(-0.3, 0.3, size=ijk.shape)) * b.spacing
    keep = np.linalg.norm(p[:, :2], axis=1) / np.linalg.norm(p, axis=1) > pole
    return p[keep][:n]


def central_difference(fn, p: np.ndarray, h: float) -> np.ndarray:
    """(n, m, 3) Jacobian of ``fn: (n, 3) -> (n, m)`` (or (n,)) by central differences of step h."""
    cols = []
    for e in np.eye(3):
        cols.append(np.atleast_2d((np.asarray(fn(p + h * e)) - np.asarray(fn(p - h * e))).T).T / (2 * h))
    return np.stack([c.reshape(len(p), -1) for c in cols], axis=-1)


def uv_directions(c: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(c[:, 1]) * np.cos(c[:, 0]), np.cos(c[:, 1]) * np.sin(c[:, 0]), np.sin(c[:, 1])])


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def spherical_jacobian(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form d(u)/dx and d(v)/dx (n, 3) of u = atan2(y, x), v = asin(z / r)."""
    x, y, z = p.T
    r2, rho2 = (p * p).sum(axis=1), x * x + y * y
    du = np.column_stack([-y, x, np.zeros_like(x)]) / rho2[:, None]
    dv = np.column_stack([-x * z, -y * z, rho2]) / (r2 * np.sqrt(rho2))[:, None]
    return du, dv


def point_charge_jacobian(q: float, p: np.ndarray) -> np.ndarray:
    """dE_i / dx_j = q (delta_ij r^2 - 3 x_i x_j) / r^5 of a point charge q at the origin."""
    r2 = (p * p).sum(axis=1)
    return q * (np.eye(3)[None] * r2[:, None, None] - 3 * p[:, :, None] * p[:, None, :]) / r2[:, None, None] ** 2.5


@pytest.fixture(scope="module")
def grid_points(baked_sphere, sphere_radius):
    """400 seeded points in the grid box outside the sphere, and whether each is in a near-surface cell."""
    p = box_points_outside(baked_sphere, sphere_radius, np.random.default_rng(7), 400)
    return p, cell_of(baked_sphere, p)[1]


# ---------------------------------------------------------------------------------------- look-ups vs exact
def test_baked_potential_and_field(baked_sphere, sphere3, grid_points):
    """Trilinear phi and E against exact evaluation at random points outside the sphere. Measured at
    resolution 32, grid cells: phi median 1.05e-4 / p95 4.7e-4 relative; E median 6.3e-4 / p95 1.6e-3.
    Near-surface cells fall back to the near/far split: phi 2.6e-4, E 1.3e-3 worst."""
    p, near = grid_points
    assert near.sum() > 20 and (~near).sum() > 200
    phi_e, e_e = sphere3.potential_and_field(p)
    phi_b, e_b = baked_sphere.potential_and_field(p)
    ep = np.abs(phi_b / phi_e - 1)
    ee = np.linalg.norm(e_b - e_e, axis=1) / np.linalg.norm(e_e, axis=1)
    g = ~near
    assert np.median(ep[g]) < 3e-4 and np.percentile(ep[g], 95) < 1.2e-3
    assert np.median(ee[g]) < 1.5e-3 and np.percentile(ee[g], 95) < 5e-3
    assert ep[near].max() < 1e-3 and ee[near].max() < 4e-3
    np.testing.assert_array_equal(baked_sphere.potential(p), phi_b)
    np.testing.assert_array_equal(baked_sphere.field(p), e_b)


def test_baked_coordinates(baked_sphere, sphere3, grid_points):
    """Baked (u, v) against exact traces and against the closed form (the point's own angles).
    Measured angle between the far directions, grid cells: median 2.0e-4, max 6.8e-4 rad with the
    default exit map of 33 nodes a side (6.9e-4 / 1.4e-3 with 17, 3.0e-4 / 8.8e-4 with 25: the exit
    map dominates); near cells (exact traces through the grid) 3.5e-4 max; phi column median 1.5e-4."""
    p, near = grid_points
    cb, info = baked_sphere.coordinates(p, return_info=True)
    ce = sphere3.coordinates(p)
    ang = angle(uv_directions(cb), uv_directions(ce))
    g = ~near
    assert np.median(ang[g]) < 6e-4 and ang[g].max() < 2e-3
    assert ang[near].max() < 1e-3
    assert angle(uv_directions(cb), p).max() < 2e-3  # radial lines
    assert np.median(np.abs(cb[:, 2] / ce[:, 2] - 1)) < 5e-4
    assert not info.flagged.any()
    np.testing.assert_allclose(baked_sphere.direction(p), uv_directions(cb), rtol=0, atol=1e-12)


def test_baked_project(baked_sphere, sphere3, sphere_radius, grid_points):
    """Baked projections against exact inward traces (typical error): measured median 4.1e-4 R, p95
    7.6e-4 R in grid cells at commit 426ea6b (5.0e-4 / 9.5e-4 R at 79b61b1); exact in near cells, which
    trace exactly. Results lie on the mesh."""
    p, near = grid_points
    pb = baked_sphere.project(p)
    pe = sphere3.project(p)
    dist = np.linalg.norm(pb - pe, axis=1) / sphere_radius
    g = ~near
    assert np.median(dist[g]) < 1.5e-3 and np.percentile(dist[g], 95) < 3e-3
    assert dist[near].max() < 1e-6
    assert sphere3.closest(pb)[2].max() < 1e-12


def test_baked_project_worst_case(baked_sphere, sphere3, sphere_radius, grid_points):
    """The worst baked projection is within a few 1e-3 R of the exact one (field lines of a sphere are
    radial). Measured max 1.0e-3 R at commit 426ea6b, 1.5e-3 R at 30cd13b; 8.9e-3 R at 79b61b1, whose
    inward grid traces stepped a cell at a time and could cross the surface from a cell next to it."""
    p, near = grid_points
    dist = np.linalg.norm(baked_sphere.project(p) - sphere3.project(p), axis=1) / sphere_radius
    assert dist[~near].max() < 3e-3
    assert angle(baked_sphere.project(p), p).max() < 4e-3


def test_baked_projection_nodes_are_radial(baked_sphere):
    """Every outside node's stored projection lies on its radial line (lines of a sphere are radial).
    Measured median 4.3e-4, max 1.3e-3 rad at commit 30cd13b (1.08e-3 at 426ea6b; 2.7e-2 at 79b61b1,
    see above)."""
    axes = [baked_sphere.origin[i] + baked_sphere.spacing[i] * np.arange(baked_sphere.shape[i]) for i in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    out = ~baked_sphere.inside_nodes.ravel()
    ang = angle(baked_sphere.projection.reshape(-1, 3)[out], nodes[out])
    assert np.median(ang) < 1e-3
    assert ang.max() < 3e-3


def test_baked_inside_and_interior(baked_sphere, sphere3, sphere_radius, rng):
    """Inside: the baked inside test agrees with the winding number, and the potential with the exact
    interior field (1 + d / l)^3 (measured equal to rounding)."""
    lo, hi = baked_sphere.bounds
    p = rng.uniform(lo, hi, size=(600, 3))
    np.testing.assert_array_equal(baked_sphere.inside(p), winding_number(sphere3.mesh, p) > 0.5)
    pin = p[np.linalg.norm(p, axis=1) < 0.95 * sphere_radius]
    assert len(pin) > 20
    phi_b = baked_sphere.potential(pin)
    np.testing.assert_allclose(phi_b, sphere3.potential(pin), rtol=1e-6)
    assert np.all(phi_b >= 1)
    np.testing.assert_allclose(baked_sphere.project(pin), sphere3.closest(pin)[0], rtol=0, atol=1e-12)


def test_fallback_outside_the_box(baked_sphere, sphere3):
    """Points outside the grid box are evaluated exactly (split sum, traces): measured phi 8.6e-8, E
    1.8e-7 relative to exact (float32 far sums); directions radial to 3.5e-9; projections (traced
    through the grid once inside the box) within 7.8e-5 R of the exact ones."""
    lo, hi = baked_sphere.bounds
    q = np.array([[0.2, 0.0, 0.0], [0.0, 0.3, 0.1], [-0.15, -0.15, 0.15], [0.0, 0.0, -1.0]])
    assert np.all((q < lo).any(axis=1) | (q > hi).any(axis=1))
    phi_b, e_b = baked_sphere.potential_and_field(q)
    phi_e, e_e = sphere3.potential_and_field(q)
    np.testing.assert_allclose(phi_b, phi_e, rtol=1e-6)
    assert np.all(np.linalg.norm(e_b - e_e, axis=1) < 1e-6 * np.linalg.norm(e_e, axis=1))
    assert angle(uv_directions(baked_sphere.coordinates(q)), q).max() < 1e-5
    pb = baked_sphere.project(q)
    assert np.linalg.norm(pb - sphere3.project(q), axis=1).max() < 3e-3 * sphere3.radius
    assert angle(pb, q).max() < 4e-3


def shell_points(b: BakedField, level: int, rng: np.random.Generator, n: int) -> np.ndarray:
    """Points in far-field shell ``level`` outside the one within it, away from the z axis (sin 0.2)."""
    lo, hi = b.bounds
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    p = centre + rng.uniform(-1.0, 1.0, (40 * n, 3)) * half * 2.0**level
    p = p[~np.all(np.abs(p - centre) < half * 2.0 ** (level - 1), axis=1)]
    return p[np.linalg.norm(p[:, :2], axis=1) / np.linalg.norm(p, axis=1) > 0.2][:n]


@pytest.mark.parametrize("level", [1, 2, 3])
def test_far_field_shells_match_the_point_charge(baked_sphere, sphere3, level):
    """Planning look-ups (``exact_near=False``) outside the grid box read far-field shells: around a
    sphere, against the point charge C / r, radial directions and the spherical angles' Jacobian.
    Measured over 300 points a shell (the same in each: the spacing grows with r): phi median 1.1e-4,
    max 1.8e-3; E 6.7e-4 / 5.9e-3; d 1.5e-4 / 9.4e-4 rad; d(u, v)/dx 1.7 % / 5.1 %; dE/dx 4.0 % /
    12 %, and it is the exact derivative of the returned E (central differences 1.3e-9)."""
    b, c = baked_sphere, sphere3.capacitance
    p = shell_points(b, level, np.random.default_rng(3 + level), 300)
    assert (b.lookup_status(p) == 2).all()
    uvp, jac = b.coordinates_and_jacobian(p, exact_near=False)
    e, de = b.field_and_jacobian(p, exact_near=False)
    r = np.linalg.norm(p, axis=1)
    err = np.abs(uvp[:, 2] - c / r) * r / c
    assert np.median(err) < 5e-4 and err.max() < 5e-3
    err = np.linalg.norm(e - c * p / r[:, None] ** 3, axis=1) * r**2 / c
    assert np.median(err) < 2e-3 and err.max() < 1.5e-2
    ang = angle(uv_directions(uvp), p)
    assert np.median(ang) < 5e-4 and ang.max() < 3e-3
    for row, ref in zip((0, 1), spherical_jacobian(p), strict=True):
        err = np.linalg.norm(jac[:, row] - ref, axis=1) / np.linalg.norm(ref, axis=1)
        assert np.median(err) < 4e-2 and err.max() < 0.12
    ref = point_charge_jacobian(c, p)
    err = np.linalg.norm(de - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))
    assert np.median(err) < 8e-2 and err.max() < 0.25
    fd = central_difference(lambda q: b.field_and_jacobian(q, exact_near=False)[0], p, 1e-6 * b.spacing.min())
    assert np.all(np.linalg.norm(de - fd, axis=(1, 2)) < 1e-6 * np.linalg.norm(de, axis=(1, 2)))


def test_beyond_the_last_shell_the_multipole_field_is_used(baked_sphere, sphere3):
    """Far beyond the outermost shell the planning look-up evaluates the multipole field per point:
    still the point charge's phi and E (measured 1e-16) and radial directions."""
    b, c = baked_sphere, sphere3.capacitance
    lo, hi = b.bounds
    reach = float((hi - lo).max()) * 2.0**SHELL_LEVELS
    p = np.array([[reach, 0.3 * reach, 0.1 * reach], [-0.4 * reach, -reach, 0.5 * reach]])
    phi, e = b.potential_and_field(p, exact_near=False)
    r = np.linalg.norm(p, axis=1)
    np.testing.assert_allclose(phi, c / r, rtol=1e-6)
    np.testing.assert_allclose(e, c * p / r[:, None] ** 3, rtol=1e-6)
    assert angle(b.direction(p, exact_near=False), p).max() < 1e-6


# ---------------------------------------------------------------------------------------- Jacobians
def _outside_planning(b: BakedField, p: np.ndarray) -> tuple[np.ndarray, ...]:
    uvp, jac = b.coordinates_and_jacobian(p, exact_near=False)
    e, de = b.field_and_jacobian(p, exact_near=False)
    return uvp, jac, e, de


def test_far_field_shells_are_persisted_with_the_bake_and_read_back_bit_for_bit(sphere3, tmp_path):
    """A bake that writes its cache entry builds every shell first and the entry carries them: a process that
    reads it looks up outside the box with the very bits a field that builds its shells lazily gives, without
    building any. A file whose shell layout is not this code's keeps none, and builds them on use."""
    fresh = bake(sphere3, params=SMALL, cache=False)
    assert fresh._shells == []  # no cache entry to write: built on first use
    bake(sphere3, params=SMALL, cache=tmp_path)
    path = _the_file(tmp_path)
    read = bake(sphere3, params=SMALL, cache=tmp_path)
    assert read.from_cache and [sh.level for sh in read._shells] == list(range(1, SHELL_LEVELS + 1))
    p = np.vstack([shell_points(fresh, level, np.random.default_rng(20 + level), 40)
                   for level in range(1, SHELL_LEVELS + 1)])
    want = _outside_planning(fresh, p)
    assert len(fresh._shells) == SHELL_LEVELS
    for a, b in zip(_outside_planning(read, p), want, strict=True):
        np.testing.assert_array_equal(a, b)
    for mine, theirs in zip(read._shells, fresh._shells, strict=True):
        for name in ("origin", "inv_h", "shape", "phie", "dirs"):
            np.testing.assert_array_equal(getattr(mine, name), getattr(theirs, name))
    # another shell resolution in the file's record: not used
    from electrograsp import _cache

    arrays, meta = _cache.load_entry(path, None)
    meta["shells"]["resolution"] += 2
    other = tmp_path / "other.npz"
    _cache.save_entry(other, meta.pop("key"), arrays, {k: v for k, v in meta.items() if k != "digest"})
    stale = BakedField.load(other, obj=sphere3)
    assert stale._shells == []
    for a, b in zip(_outside_planning(stale, p), want, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.fixture(scope="module")
def cell_points(baked_sphere):
    return cell_interior_points(baked_sphere, np.random.default_rng(11), 150)


def test_potential_jacobian_is_minus_field(baked_sphere, sphere3, cell_points):
    """d phi / dx = -E: equal to minus the baked field, and against central differences of the exact
    potential (step 1e-6 m). Measured: median 2.1e-4, max 1.65e-3 relative (the interpolated E)."""
    p = cell_points
    jac = baked_sphere.potential_jacobian(p)
    np.testing.assert_array_equal(jac, -baked_sphere.field(p))
    fd = central_difference(sphere3.potential, p, 1e-6)[:, 0]
    err = np.linalg.norm(jac - fd, axis=1) / np.linalg.norm(fd, axis=1)
    assert np.median(err) < 7e-4 and err.max() < 4e-3


def test_coordinates_jacobian_matches_finite_differences(baked_sphere, cell_points):
    """Rows u and v are the exact derivatives of the baked (u, v) inside a cell: central differences of
    baked coordinates with a step of 1e-3 cell, stencils inside the cell. Measured: median 1.2e-9, max
    1.3e-8 relative. Row phi is -E."""
    p = cell_points
    jac = baked_sphere.coordinates_jacobian(p)
    fd = central_difference(lambda q: baked_sphere.coordinates(q)[:, :2], p, 1e-3 * baked_sphere.spacing.min())
    for row in (0, 1):
        err = np.linalg.norm(jac[:, row] - fd[:, row], axis=1) / np.linalg.norm(jac[:, row], axis=1)
        assert err.max() < 1e-6
    np.testing.assert_array_equal(jac[:, 2], -baked_sphere.field(p))
    uvp, jac2 = baked_sphere.coordinates_and_jacobian(p)
    np.testing.assert_array_equal(uvp, baked_sphere.coordinates(p))
    np.testing.assert_array_equal(jac2, jac)


def test_coordinates_jacobian_against_closed_form(baked_sphere, cell_points, sphere_radius, rng):
    """Around a sphere d(u, v)/dx are those of the spherical angles. Measured relative error: grid
    cells median 0.72 % (u) / 0.97 % (v), max 2.9 % / 2.6 % (the trilinear gradient, O(h); up to 4.4 %
    with a 17-node exit map); fallback points at 1.03 R (finite differences of exact traces) median
    0.8 % / 1.3 %."""
    for p, med_tol, max_tol in ((cell_points, 3e-2, 0.1),):
        jac = baked_sphere.coordinates_jacobian(p)
        du, dv = spherical_jacobian(p)
        for row, ref in ((0, du), (1, dv)):
            err = np.linalg.norm(jac[:, row] - ref, axis=1) / np.linalg.norm(ref, axis=1)
            assert np.median(err) < med_tol and err.max() < max_tol
    d = rng.normal(size=(80, 3))
    d = d[np.linalg.norm(d[:, :2], axis=1) / np.linalg.norm(d, axis=1) > 0.3][:20]
    p = 1.03 * sphere_radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    assert cell_of(baked_sphere, p)[1].all()  # all in near-surface cells: the fallback
    jac = baked_sphere.coordinates_jacobian(p)
    du, dv = spherical_jacobian(p)
    for row, ref in ((0, du), (1, dv)):
        err = np.linalg.norm(jac[:, row] - ref, axis=1) / np.linalg.norm(ref, axis=1)
        assert np.median(err) < 5e-2


def test_direction_jacobian_is_tangent(baked_sphere, cell_points):
    """d stays a unit vector: d . (dd/dx) = 0; and dd/dx matches differences of baked directions.
    Measured: 1.5e-16 and 3e-9."""
    p = cell_points
    d = baked_sphere.direction(p)
    jac = baked_sphere.direction_jacobian(p)
    scale = np.linalg.norm(jac, axis=(1, 2))
    assert np.all(np.linalg.norm(np.einsum("ni,nij->nj", d, jac), axis=1) < 1e-10 * scale)
    fd = central_difference(baked_sphere.direction, p, 1e-3 * baked_sphere.spacing.min())
    assert np.all(np.linalg.norm(jac - fd, axis=(1, 2)) < 1e-6 * scale)


def test_field_jacobian(baked_sphere, sphere3, cell_points):
    """dE/dx is the exact derivative of the trilinear field in a cell (central differences, measured
    2.7e-12), close to the point charge's q (r^2 I - 3 x x^T) / r^5 (measured median 2.2 %, max 5.2 %:
    the O(h) trilinear gradient), and nearly traceless (Gauss: div E = 0 in vacuum; median 1.0 %)."""
    p = cell_points
    jac = baked_sphere.field_jacobian(p)
    scale = np.linalg.norm(jac, axis=(1, 2))
    fd = central_difference(baked_sphere.field, p, 1e-3 * baked_sphere.spacing.min())
    assert np.all(np.linalg.norm(jac - fd, axis=(1, 2)) < 1e-8 * scale)
    ref = point_charge_jacobian(sphere3.capacitance, p)
    err = np.linalg.norm(jac - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))
    assert np.median(err) < 6e-2 and err.max() < 0.12
    assert np.median(np.abs(np.trace(jac, axis1=1, axis2=2)) / scale) < 3e-2


@pytest.fixture(scope="module")
def near_surface_points(sphere_radius):
    """200 seeded points at 1.03 R: all in near-surface cells, where look-ups fall back to exact evaluation."""
    d = np.random.default_rng(2).normal(size=(200, 3))
    return 1.03 * sphere_radius * d / np.linalg.norm(d, axis=1, keepdims=True)


def test_field_jacobian_fallback(baked_sphere, sphere3, sphere_radius, near_surface_points):
    """Near-surface points get central differences of the exact field: E = -grad phi, so dE/dx is
    symmetric and (in vacuum) traceless, and it matches a 10x finer difference of the exact field.
    Measured at 30cd13b (200 points at 1.03 R): median 5.6e-7, max 1.5e-6; asymmetry 2.8e-6, trace
    1.9e-6. (At 79b61b1 the fallback differenced the near/far split field, which jumps where a triangle
    crosses its near radius: 11 % off at 1 point in 200, median 3.8e-3, not symmetric.)"""
    p = near_surface_points
    assert cell_of(baked_sphere, p)[1].all()
    jac = baked_sphere.field_jacobian(p)
    scale = np.linalg.norm(jac, axis=(1, 2))
    ref = central_difference(sphere3.field, p, 1e-5 * sphere_radius)
    err = np.linalg.norm(jac - ref, axis=(1, 2)) / np.linalg.norm(ref, axis=(1, 2))
    assert np.median(err) < 5e-6 and err.max() < 1e-5
    assert (np.linalg.norm(jac - jac.transpose(0, 2, 1), axis=(1, 2)) / scale).max() < 1e-5
    assert (np.abs(np.trace(jac, axis1=1, axis2=2)) / scale).max() < 1e-5


# ---------------------------------------------------------------------------------------- persistence
@pytest.fixture(scope="module")
def small_bake(sphere3):
    return bake(sphere3, params=SMALL, cache=False)


def test_charged_object_bake_honours_params(sphere3, monkeypatch):
    """ChargedObject.bake(params=...) must bake with the params' resolution, not the method's default
    (at 79b61b1 the method passed resolution=64 and silently overrode it). The bake itself is replaced
    by a recorder: only the resolved parameters are checked."""
    import sys

    module = sys.modules["electrograsp.electrostatics.bake"]
    seen = []
    monkeypatch.setattr(module, "_bake", lambda obj, params, progress: seen.append(params))
    sphere3.bake(params=BakeParams(resolution=6, exit_resolution=3), cache=False)
    assert seen[0].resolution == 6


def test_bake_resolution_argument_overrides_params(sphere3, monkeypatch):
    """bake(obj, resolution=r, params=p) bakes p with resolution r, keeping p's other fields."""
    import sys

    module = sys.modules["electrograsp.electrostatics.bake"]
    seen = []
    monkeypatch.setattr(module, "_bake", lambda obj, params, progress: seen.append(params))
    bake(sphere3, 12, params=BakeParams(resolution=6, margin=0.45), cache=False)
    bake(sphere3, params=BakeParams(resolution=6, margin=0.45), cache=False)
    assert seen == [BakeParams(resolution=12, margin=0.45), BakeParams(resolution=6, margin=0.45)]


def test_save_load_round_trip(small_bake, sphere3, tmp_path, rng):
    """save() then load() (with and without the charged object) gives equal arrays and equal answers."""
    path = small_bake.save(tmp_path / "field.npz")
    for loaded in (BakedField.load(path), BakedField.load(path, obj=sphere3)):
        for name in ("origin", "spacing", "shape", "phie", "directions", "projection", "inside_nodes", "near",
                     "flagged_nodes"):
            np.testing.assert_array_equal(getattr(loaded, name), getattr(small_bake, name), err_msg=name)
        assert loaded.params == small_bake.params
        assert loaded.capacitance == small_bake.capacitance
        np.testing.assert_array_equal(loaded.obj.density, sphere3.density)
        p = rng.uniform(*loaded.bounds, size=(30, 3))
        np.testing.assert_array_equal(loaded.potential(p), small_bake.potential(p))
        np.testing.assert_allclose(loaded.coordinates(p), small_bake.coordinates(p), rtol=0, atol=1e-12)


def test_load_rejects_corrupt_and_stale(small_bake, tmp_path):
    path = small_bake.save(tmp_path / "field.npz", key="the-key")
    BakedField.load(path, key="the-key")
    with pytest.raises(CacheError, match="stale"):
        BakedField.load(path, key="another-key")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CacheError):
        BakedField.load(path)
    path.write_bytes(b"not a zip file at all")
    with pytest.raises(CacheError):
        BakedField.load(path)


# ---------------------------------------------------------------------------------------- cache
def test_cache_hit_is_read_from_disk(baked_sphere, sphere3, bake_dir, caplog):
    """A second bake with the same cache folder reads the file: identical arrays, no rebuild, fast."""
    stages = []
    t0 = time.perf_counter()
    with caplog.at_level(logging.INFO, logger="electrograsp"):
        again = sphere3.bake(resolution=baked_sphere.params.resolution, cache=bake_dir,
                             progress=lambda stage, frac: stages.append(stage))
    seconds = time.perf_counter() - t0
    assert stages == ["cached"]
    assert "read from cache" in caplog.text
    for name in ("phie", "directions", "projection", "near", "flagged_nodes"):
        np.testing.assert_array_equal(getattr(again, name), getattr(baked_sphere, name))
    assert seconds < 0.5 * baked_sphere.info["seconds"]


def _the_file(folder: Path) -> Path:
    files = sorted(folder.glob("bake-*.npz"))
    assert len(files) == 1, files
    return files[0]


@pytest.mark.parametrize("damage", ["truncate", "flip bytes", "empty"])
def test_corrupt_cache_file_is_rebuilt(sphere3, small_bake, tmp_path, damage, caplog, rng):
    """A damaged cache file is detected (digest, zip structure) and rebuilt: no exception, the values of a
    fresh bake, and the file is valid afterwards."""
    bake(sphere3, params=SMALL, cache=tmp_path)
    path = _the_file(tmp_path)
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) * 2 // 3]
    elif damage == "flip bytes":
        for i in range(len(data) // 3, len(data) // 3 + 64):
            data[i] ^= 0xFF
    else:
        data = bytearray()
    path.write_bytes(bytes(data))
    stages = []
    with caplog.at_level(logging.WARNING, logger="electrograsp"):
        rebuilt = bake(sphere3, params=SMALL, cache=tmp_path, progress=lambda s, f: stages.append(s))
    assert "cached" not in stages and "projections" in stages
    assert "rebuilding" in caplog.text
    for name in ("phie", "directions", "projection"):
        np.testing.assert_allclose(getattr(rebuilt, name), getattr(small_bake, name), rtol=0, atol=1e-12)
    BakedField.load(_the_file(tmp_path))  # the rebuilt file is valid
    p = rng.uniform(*rebuilt.bounds, size=(20, 3))
    np.testing.assert_allclose(rebuilt.potential(p), small_bake.potential(p), rtol=0, atol=1e-12)


def test_stale_cache_entry_is_not_reused(sphere3, tmp_path, caplog):
    """An entry written for other parameters, found at this parameters' path, is not reused."""
    bake(sphere3, params=SMALL, cache=tmp_path)
    mine = _the_file(tmp_path)
    other_dir = tmp_path / "other"
    other = bake(sphere3, params=SMALL_OTHER, cache=other_dir)
    mine.write_bytes(_the_file(other_dir).read_bytes())  # SMALL_OTHER's entry under SMALL's name
    stages = []
    with caplog.at_level(logging.WARNING, logger="electrograsp"):
        b = bake(sphere3, params=SMALL, cache=tmp_path, progress=lambda s, f: stages.append(s))
    assert "cached" not in stages
    assert "stale" in caplog.text
    assert b.params == SMALL
    assert not np.allclose(b.bounds, other.bounds)
    # and different parameters never share a path in the first place
    assert _the_file(other_dir).name != mine.name


# ---------------------------------------------------------------------------------------- bad input
def test_baked_bad_points_raise(small_bake):
    for method in (small_bake.potential, small_bake.field, small_bake.coordinates, small_bake.project,
                   small_bake.coordinates_jacobian, small_bake.field_jacobian, small_bake.inside):
        with pytest.raises(InvalidInputError):
            method(np.zeros((3, 2)))
        with pytest.raises(InvalidInputError):
            method(np.array([[0.0, np.nan, 0.0]]))
