"""Fields of charged objects: potential, field, electric coordinates, projection, interior field, flux
and coverage, the uniform mapping of charge onto the (u, v) sphere, saddles, correspondence, bad input.

References are closed forms (a charged sphere is a point charge outside; solid-angle fractions of
flux), Gauss's law, brute-force geometry written here in numpy, and round trips.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from electrograsp.electrostatics import (
    BakeParams,
    ChargedObject,
    FieldLineParams,
    SolveParams,
    charge,
    map_surface_points,
    solid_angle,
    triangle_potential_field,
)
from electrograsp.errors import ConfigError, InvalidInputError, MeshError
from electrograsp.objects import sphere, winding_number


# ---------------------------------------------------------------------------------------- helpers
def brute_closest(points: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points (n, 3), triangle indices (n,) and distances (n,) by brute force over ``tris``.

    Per triangle: the projection onto its plane if it falls inside, else the closest point of its three
    edges (clamped segment projections); the best over all triangles.
    """
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    out_p, out_t, out_d = [], [], []
    for x in np.atleast_2d(points):
        q = x - np.einsum("lj,lj->l", x - a, n)[:, None] * n
        inside = np.ones(len(tris), bool)
        cands = []
        for i in range(3):
            p0, p1 = tris[:, i], tris[:, (i + 1) % 3]
            e = p1 - p0
            inside &= np.einsum("lj,lj->l", np.cross(e, q - p0), n) >= 0
            t = np.clip(np.einsum("lj,lj->l", x - p0, e) / np.einsum("lj,lj->l", e, e), 0, 1)
            cands.append(p0 + t[:, None] * e)
        cands.append(np.where(inside[:, None], q, np.inf))
        cands = np.stack(cands)  # (4, L, 3)
        dist = np.linalg.norm(cands - x, axis=2)
        k = np.argmin(dist, axis=0)
        best = dist[k, np.arange(len(tris))]
        tri = int(np.argmin(best))
        out_p.append(cands[k[tri], tri])
        out_t.append(tri)
        out_d.append(best[tri])
    return np.array(out_p), np.array(out_t), np.array(out_d)


def unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def sph_dirs(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def clipped_area_above(tris: np.ndarray, z0: float) -> np.ndarray:
    """Area (L,) of each triangle's part above the plane z = z0 (Sutherland-Hodgman on one plane)."""
    out = np.zeros(len(tris))
    for i, t in enumerate(tris):
        poly = []
        for j in range(3):
            p, q = t[j], t[(j + 1) % 3]
            if p[2] >= z0:
                poly.append(p)
            if (p[2] >= z0) != (q[2] >= z0):
                poly.append(p + (z0 - p[2]) / (q[2] - p[2]) * (q - p))
        if len(poly) >= 3:
            poly = np.array(poly)
            out[i] = 0.5 * np.linalg.norm(np.cross(poly[1:-1] - poly[0], poly[2:] - poly[0]).sum(axis=0))
    return out


def flat_disk(a: float, h: float, around: int = 128, rings: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Disk of radius ``a`` in the plane z = h, normal +z: vertices (V, 3), faces (F, 3)."""
    from scipy.spatial import Delaunay

    pts = [np.zeros(2)]
    for k in range(1, rings + 1):
        m = max(6, around * k // rings)
        th = 2 * np.pi * np.arange(m) / m
        pts.extend(np.column_stack([a * k / rings * np.cos(th), a * k / rings * np.sin(th)]))
    pts = np.array(pts)
    faces = Delaunay(pts).simplices
    verts = np.column_stack([pts, np.full(len(pts), h)])
    t = verts[faces]
    cw = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])[:, 2] < 0
    faces[cw] = faces[cw][:, ::-1]
    return verts, faces


def mesh_arrays(m: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces)


# ---------------------------------------------------------------------------------------- the helpers
def test_object_closest_matches_brute_force(sphere3, charged_bowl, rng):
    """``closest`` (pruned, compiled) against the numpy brute force here, inside, outside and on the
    surface of a convex and a non-convex object. Measured: 1e-17 m."""
    for f, lo, hi in ((sphere3, -0.08, 0.08), (charged_bowl, -0.08, 0.08)):
        pts = rng.uniform(lo, hi, size=(12, 3)) + f.charge_centroid
        pts = np.vstack([pts, f.geometry.centroid[:3], f.geometry.verts[5, 0]])
        b, tri, d = f.closest(pts)
        bb, _, dd = brute_closest(pts, f.geometry.verts)
        np.testing.assert_allclose(d, dd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b, bb, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(pts - b, axis=1), d, rtol=0, atol=1e-12)
        # the reported triangle contains the reported point
        assert np.all(brute_closest(b, f.geometry.verts)[2] < 1e-12)
        np.testing.assert_allclose(brute_closest(b[:1], f.geometry.verts[tri[:1]])[2], 0.0, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------- sphere: point charge
# Measured at 200 random directions (sphere of 1280 triangles): max |phi r / C - 1|, max ||E| r^2 / C - 1|,
# max angle(E, r_hat) [rad], max split-vs-exact relative (phi, |dE| / |E|).
SPHERE_FIELD = {
    1.2: (1.4e-4, 1.25e-3, 7.5e-4, (2.7e-4, 8.7e-4)),
    1.5: (3.0e-5, 2.1e-4, 1.4e-4, (1.9e-5, 1.9e-4)),
    3.0: (5.4e-7, 3.8e-6, 2.1e-6, (1.2e-7, 8.9e-7)),
}


@pytest.mark.parametrize("rr", sorted(SPHERE_FIELD))
def test_sphere_is_a_point_charge_outside(sphere3, sphere_radius, rr, rng):
    """phi = C / r and E = C r_hat / r^2 outside a charged sphere (C the computed capacitance); the
    faceting's deviation decays fast with r. Tolerances: 3x the measured maxima (SPHERE_FIELD)."""
    e_phi, e_e, e_ang, (s_phi, s_e) = SPHERE_FIELD[rr]
    d = unit_vectors(rng, 200)
    p = rr * sphere_radius * d
    c = sphere3.capacitance
    phi, e = sphere3.potential_and_field(p)
    r = np.linalg.norm(p, axis=1)
    assert np.abs(phi * r / c - 1).max() < 3 * e_phi
    assert np.abs(np.linalg.norm(e, axis=1) * r**2 / c - 1).max() < 3 * e_e
    assert angle_between(e, d).max() < 3 * e_ang
    assert np.all(phi < 1)
    phi_s, e_s = sphere3.potential_and_field(p, method="split")
    assert np.abs(phi_s / phi - 1).max() < 3 * s_phi
    assert (np.linalg.norm(e_s - e, axis=1) / np.linalg.norm(e, axis=1)).max() < 3 * s_e
    np.testing.assert_allclose(sphere3.potential(p), phi, rtol=0, atol=0)
    np.testing.assert_allclose(sphere3.field(p), e, rtol=0, atol=0)


def test_charge_centroid_and_multipoles_of_sphere(sphere3, sphere_radius):
    """A centred sphere: charge centroid at the origin, no dipole, no quadrupole (the icosahedral
    symmetry kills it), radius a = R. Measured: centroid 8e-18 m, dipole 7e-17 Q R, quadrupole
    1.3e-15 Q R^2."""
    assert np.linalg.norm(sphere3.charge_centroid) < 1e-12
    assert np.linalg.norm(sphere3.dipole) < 1e-12 * sphere3.capacitance * sphere_radius
    assert np.abs(sphere3.quadrupole).max() < 1e-10 * sphere3.capacitance * sphere_radius**2
    assert sphere3.radius == pytest.approx(sphere_radius, rel=1e-12)
    assert sphere3.capacitance == pytest.approx(sphere3.charges.sum(), rel=1e-14)


# ---------------------------------------------------------------------------------------- electric coordinates
@pytest.mark.parametrize("rr, tol", [(1.1, 5e-4), (1.5, 1e-4), (4.0, 1e-6)])
def test_sphere_coordinates_are_spherical_angles(sphere3, sphere_radius, rr, tol, rng):
    """Field lines of a sphere are radial: (u, v) of a point are its own azimuth and elevation, and the
    third coordinate is the potential. Measured max |du| cos v, |dv|: 1.9e-4 at 1.1 R, 2.9e-5 at 1.5 R,
    7e-8 at 4 R (the faceting bends the lines near the surface)."""
    p = rr * sphere_radius * unit_vectors(rng, 60)
    uvp, info = sphere3.coordinates(p, return_info=True)
    u0 = np.arctan2(p[:, 1], p[:, 0])
    v0 = np.arcsin(p[:, 2] / np.linalg.norm(p, axis=1))
    du = np.angle(np.exp(1j * (uvp[:, 0] - u0)))
    assert np.abs(du * np.cos(v0)).max() < tol
    assert np.abs(uvp[:, 1] - v0).max() < tol
    assert np.all((uvp[:, 0] > -np.pi) & (uvp[:, 0] <= np.pi))
    assert np.all(np.abs(uvp[:, 1]) <= np.pi / 2)
    np.testing.assert_allclose(uvp[:, 2], sphere3.potential(p), rtol=3 * 2.7e-4)  # split vs exact
    assert not info.flagged.any()
    assert np.all(info.status == 0)
    # direction() is the unit vector of (u, v)
    np.testing.assert_allclose(sphere3.direction(p), sph_dirs(uvp[:, 0], uvp[:, 1]), rtol=0, atol=1e-12)


def test_sphere_project_is_radial(sphere3, sphere_radius, rng):
    """project() follows the radial field line inwards: the result lies on the mesh (brute-force
    distance 0) on the radial line of the point. Measured angle to the radial line: max 1.1e-3 rad from
    1.05 R to 3 R (facets bend the last stretch of the line), radius down to 0.9956 R (inscribed
    facets)."""
    d = unit_vectors(rng, 50)
    for rr in (1.05, 1.5, 3.0):
        proj = sphere3.project(rr * sphere_radius * d)
        assert brute_closest(proj, sphere3.geometry.verts)[2].max() < 1e-12
        assert angle_between(proj, d).max() < 3e-3
        r = np.linalg.norm(proj, axis=1) / sphere_radius
        assert np.all((r > 0.99) & (r <= 1 + 1e-12))


def test_from_coordinates_inverts_coordinates(sphere3, sphere_radius, rng):
    """from_coordinates(u, v) lands on the surface point whose (u, v) are (u, v): on a sphere, the
    point R (cos v cos u, cos v sin u, sin v). Measured: 9.9e-4 rad max (as project)."""
    u = rng.uniform(-np.pi, np.pi, 40)
    v = np.arcsin(rng.uniform(-0.95, 0.95, 40))
    pts = sphere3.from_coordinates(np.column_stack([u, v]))
    assert angle_between(pts, sph_dirs(u, v)).max() < 3e-3
    assert brute_closest(pts, sphere3.geometry.verts)[2].max() < 1e-12


# ---------------------------------------------------------------------------------------- interior
def test_interior_potential_and_field(sphere3, sphere_radius, rng):
    """Inside, phi = (1 + d / l)^3 >= 1 with d the distance to the surface (brute force here), and
    E = -grad phi points to the closest surface point. l = 0.02 m makes the check sensitive (phi up to
    ~8). Measured: phi exact to 1e-15; E against central differences (step 1e-6 m) 5e-10 where the
    stencil keeps the same closest triangle (d is not differentiable on the medial sheets)."""
    ell = 0.02
    f = ChargedObject(sphere3.mesh, sphere3.solution, interior_length=ell)
    p = rng.uniform(-1, 1, size=(600, 3)) * sphere_radius
    p = p[np.linalg.norm(p, axis=1) < 0.9 * sphere_radius][:60]
    phi, e = f.potential_and_field(p)
    b, tri, d = brute_closest(p, f.geometry.verts)
    np.testing.assert_allclose(phi, (1 + d / ell) ** 3, rtol=1e-12)
    assert np.all(phi >= 1)
    assert np.all(sphere3.potential(p) >= 1)  # with l = 1 m as well
    # E points from x to its closest surface point b, with |E| = 3 (1 + d / l)^2 / l
    np.testing.assert_allclose(angle_between(e, b - p), 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(e, axis=1), 3 * (1 + d / ell) ** 2 / ell, rtol=1e-12)
    h = 1e-6
    grad = np.empty_like(p)
    same = np.ones(len(p), bool)
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        grad[:, k] = (f.potential(p + step) - f.potential(p - step)) / (2 * h)
        same &= (brute_closest(p + step, f.geometry.verts)[1] == tri) & (
            brute_closest(p - step, f.geometry.verts)[1] == tri)
    assert same.sum() > 40
    err = np.linalg.norm(e + grad, axis=1) / np.linalg.norm(e, axis=1)
    assert err[same].max() < 1e-7
    # interior points project to their closest surface point
    np.testing.assert_allclose(f.project(p), b, rtol=0, atol=1e-12)


def test_inside_matches_winding_number(sphere3, charged_bowl, charged_torus, rng):
    """inside() (ray parity) against the generalised winding number of electrograsp.objects, on a
    convex object, a cavity and a hole. Measured: 0 mismatches of 2000."""
    for f, half, centre in ((sphere3, 0.06, 0.0), (charged_bowl, 0.075, 0.03), (charged_torus, 0.07, 0.0)):
        p = rng.uniform(-half, half, size=(700, 3)) + [0.0, 0.0, centre]
        wn = winding_number(f.mesh, p)
        assert np.abs(wn - np.round(wn)).max() < 1e-9  # no point on the surface
        assert 20 < (wn > 0.5).sum() < len(p) - 20  # both kinds occur
        np.testing.assert_array_equal(f.inside(p), wn > 0.5)


#: Offsets [m] of the near-surface points of the grid test: on the surface (a ray may graze an edge there) and
#: just off it either way, far below the grid's widening of each triangle's box.
NEAR_SURFACE_OFFSETS = (0.0, 1e-9, 1e-6)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**16), offset=st.sampled_from(NEAR_SURFACE_OFFSETS))
def test_the_grid_inside_test_is_the_full_scans(sphere3, unit_cube, charged_bowl, charged_torus, seed, offset):
    """inside() tests each ray only against the triangles its grid cell lists: the answers are those of the scan
    over every triangle (the same Moller-Trumbore test and majority), bit for bit, on points in and around the box,
    on the surface, on its vertices and a hair off it (where a widening too small would drop a crossing)."""
    from electrograsp.electrostatics import _kernels
    from electrograsp.electrostatics.charged import _RAY_DIRECTIONS

    rng = np.random.default_rng(seed)
    for f in (sphere3, unit_cube, charged_bowl, charged_torus):
        lo, hi = f.mesh.bounds
        box = rng.uniform(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo), size=(300, 3))
        surface, face = trimesh.sample.sample_surface(f.mesh, 300, seed=seed)
        off = surface + offset * rng.choice([-1.0, 1.0], size=(300, 1)) * f.mesh.face_normals[face]
        p = np.vstack([box, off, f.mesh.vertices + offset * rng.normal(size=f.mesh.vertices.shape)])
        np.testing.assert_array_equal(f.inside(p), _kernels.ray_parity_inside(p, f.geometry.verts, _RAY_DIRECTIONS))
    with pytest.raises(InvalidInputError, match="finite"):
        f.inside(np.full((1, 3), np.nan))


# ---------------------------------------------------------------------------------------- Gauss and coverage
@pytest.mark.parametrize("name", ["sphere3", "unit_cube", "charged_bowl"])
def test_coverage_of_closed_mesh_around_is_one(name, request):
    """Gauss: all the flux leaves through any closed surface around the object, coverage 1. Measured:
    sphere 1 - 1e-15 (radius 2 R) and 1 - 1.7e-9 (radius 1.1 R, flux through nearby coarse facets),
    cube 1 + 1.9e-6 (icosphere of radius 1 m around the unit cube), bowl 1 + 1e-15 (box)."""
    f = request.getfixturevalue(name)
    lo, hi = f.mesh.bounds
    centre, ext = (lo + hi) / 2, float((hi - lo).max())
    m = trimesh.creation.icosphere(subdivisions=2, radius=ext)
    m.apply_translation(centre)
    assert f.coverage(*mesh_arrays(m)) == pytest.approx(1.0, abs=1e-5)
    box = trimesh.creation.box(bounds=[lo - 0.2 * ext, hi + 0.2 * ext])
    assert f.coverage(*mesh_arrays(box)) == pytest.approx(1.0, abs=1e-5)
    if name == "sphere3":
        tight = trimesh.creation.icosphere(subdivisions=1, radius=0.55 * ext)
        assert f.coverage(*mesh_arrays(tight)) == pytest.approx(1.0, abs=1e-7)


def test_coverage_beside_and_inside_is_zero(sphere3, sphere_radius, charged_bowl):
    """No charge enclosed, no net flux: a closed mesh beside the object, one close beside it, a small
    one strictly inside the sphere, one in the bowl's cavity (outside the material, near charges).
    Measured: -5.8e-7, -3.8e-6, 4.4e-5, 3.1e-5 (quadrature of solid angles over nearby triangles)."""
    R = sphere_radius
    cases = [(sphere3, 0.5 * R, [2 * R, 0, 0], 5e-6), (sphere3, 0.3 * R, [1.35 * R, 0, 0], 2e-5),
             (sphere3, 0.5 * R, [0.2 * R, 0, 0], 1.5e-4), (charged_bowl, 0.02, [0, 0, 0.035], 1e-4),
             (charged_bowl, 0.04, [0, 0, 0.058], 1e-4)]
    for f, radius, centre, tol in cases:
        m = trimesh.creation.icosphere(subdivisions=2, radius=radius)
        m.apply_translation(centre)
        assert abs(f.coverage(*mesh_arrays(m))) < tol, (radius, centre)


@pytest.mark.parametrize("z0", [-0.6, -0.2, 0.0, 0.3, 0.7])
def test_coverage_of_box_cutting_sphere(sphere3, sphere_radius, z0):
    """A closed box over the sphere from z = z0 R up, wider than it, encloses the charge above z0 R:
    coverage = charge fraction above = (1 - z0) / 2 for a uniform shell. Measured against the mesh's
    own charge above the plane (triangles clipped here): 1.4e-5 worst (the flux quadrature of the cut
    triangles); against (1 - z0) / 2: 8.7e-4 worst (the icosphere's charge is not a perfect shell)."""
    R = sphere_radius
    box = trimesh.creation.box(bounds=[[-2 * R, -2 * R, z0 * R], [2 * R, 2 * R, 2 * R]])
    cov = sphere3.coverage(*mesh_arrays(box))
    above = (sphere3.density * clipped_area_above(sphere3.geometry.verts, z0 * R)).sum() / sphere3.total_charge
    assert cov == pytest.approx(above, abs=5e-5)
    assert cov == pytest.approx((1 - z0) / 2, abs=2.5e-3)


@pytest.mark.parametrize("a, h", [(1.0, 1.5), (2.0, 1.2), (0.5, 3.0)])
def test_coverage_of_disk_is_solid_angle_fraction(sphere3, sphere_radius, a, h):
    """A flat disk of radius a at height h over a charged sphere catches the solid-angle fraction of
    the flux of a point charge: (1 - h / sqrt(h^2 + a^2)) / 2; flipping its orientation flips the sign.
    Measured with a 128-gon: -3.2e-5, -2.5e-5, -2.7e-6 (the polygon's area deficit, 1 / n^2: -4e-4 with
    a 32-gon)."""
    R = sphere_radius
    verts, faces = flat_disk(a * R, h * R)
    expected = (1 - h / np.hypot(h, a)) / 2
    cov = sphere3.coverage(verts, faces)
    assert cov == pytest.approx(expected, abs=1e-4)
    assert sphere3.coverage(verts, faces[:, ::-1]) == pytest.approx(-cov, rel=1e-12)
    per_face = sphere3.coverage(verts, faces, per_face=True)
    assert per_face.shape == (len(faces),)
    assert per_face.sum() == pytest.approx(cov, rel=1e-12)
    assert np.all(per_face > 0)  # every face sees the sphere from its +n side
    # flux is additive over the surface: the two halves sum to the whole
    left = verts[faces].mean(axis=1)[:, 0] < 0
    assert sphere3.coverage(verts, faces[left]) + sphere3.coverage(verts, faces[~left]) == pytest.approx(cov, rel=1e-12)


def test_coverage_per_face_of_box_is_one_sixth(sphere3, sphere_radius):
    """A cube centred on the sphere: by symmetry each of its six faces passes 1/6 of the flux. Measured
    per face: 1/6 to 2e-16."""
    box = trimesh.creation.box(extents=[4 * sphere_radius] * 3)
    per_face = sphere3.coverage(*mesh_arrays(box), per_face=True)
    normals = box.face_normals
    for axis in range(3):
        for sign in (1, -1):
            assert per_face[np.isclose(normals[:, axis], sign)].sum() == pytest.approx(1 / 6, abs=1e-9)


def test_flux_units(sphere3, sphere_radius):
    """flux() is in units where a unit charge sends 4 pi through a closed surface: 4 pi Q in all; outside
    a (nearly) uniform shell the field is a point charge's, so each face passes Q Omega_face with Omega
    seen from the centre. Measured: total 6e-16, per face 2.9e-6 relative."""
    m = trimesh.creation.icosphere(subdivisions=2, radius=3 * sphere_radius)
    flux = sphere3.flux(*mesh_arrays(m))
    assert flux.sum() == pytest.approx(4 * np.pi * sphere3.total_charge, rel=1e-9)
    tris = np.asarray(m.vertices)[np.asarray(m.faces)]
    # seen from the centre, which is behind every outward face, each face subtends a positive Omega
    omega = solid_angle(np.zeros((1, 3)), tris)[0]
    np.testing.assert_allclose(flux, sphere3.total_charge * omega, rtol=1e-5)


# ---------------------------------------------------------------------------------------- uniform mapping (non-convex)
@pytest.fixture(scope="module")
def bowl_landing(charged_bowl):
    """N = 1000 seeded uniform directions and the bowl's surface points whose field lines reach them."""
    d = unit_vectors(np.random.default_rng(12345), 1000)
    return d, charged_bowl.surface_point(d)


def _bowl_patches(f: ChargedObject) -> dict[str, np.ndarray]:
    c = f.geometry.centroid
    rho = np.linalg.norm(c - [0.0, 0.0, 0.06], axis=1)  # inner and outer hemispheres centred at z = R
    inner = (rho < 0.057) & (c[:, 2] < 0.06)  # the cavity's surface, rim excluded
    return {"cavity": inner, "deep cavity": inner & (c[:, 2] < 0.035), "upper half": c[:, 2] > 0.03}


#: Allowance for discretisation (landing within the trace's end-point error of a patch boundary; the
#: discrete solution's interior field lets a little flux cross the object).
MAPPING_SYSTEMATIC = 0.01


@pytest.mark.parametrize("patch_name", ["cavity", "deep cavity", "upper half"])
def test_charge_maps_uniformly_onto_uv_sphere(charged_bowl, bowl_landing, patch_name):
    """Flux tubes carry the charge to the far sphere uniformly: the fraction of uniformly sampled far
    directions whose field lines land on a patch of the surface equals the patch's share of the charge.

    The bowl's cavity holds 41 % of the area but only 8.7 % of the charge (2.2 % for its deeper part):
    a mapping that ignored the field would be off by many sigma. Measured (1000 directions, seed 12345):
    cavity 0.091 vs 0.0868 (z = +0.47), deep cavity 0.026 vs 0.0218 (+0.92), upper half 0.667 vs 0.672
    (-0.31); with 4000 other directions z = -0.69, +0.97, -1.56. Tolerance: 3 binomial sigmas +
    MAPPING_SYSTEMATIC. (The sharp half-round rim, z >= R, holds 21.0 % but receives 19.7 % of 4000
    directions, z = -2.0: a ~1 % systematic at the sharpest feature, hence the allowance; not tested.)
    """
    f = charged_bowl
    patch = _bowl_patches(f)[patch_name]
    q = f.charges[patch].sum() / f.total_charge
    d, landing = bowl_landing
    _, tri, dist = f.closest(landing)
    assert dist.max() < 1e-12  # surface_point returns surface points
    frac = patch[tri].mean()
    sigma = np.sqrt(q * (1 - q) / len(d))
    assert abs(frac - q) < 3 * sigma + MAPPING_SYSTEMATIC, (frac, q, sigma)
    area = f.geometry.area[patch].sum() / f.geometry.area.sum()
    if patch_name.endswith("cavity"):
        assert area > 4 * q  # the test discriminates: the area fraction would fail by far
        assert abs(area - q) > 10 * sigma


def test_surface_point_round_trip(charged_bowl, bowl_landing):
    """direction(surface point nudged out along the normal) recovers the sampled direction. Measured
    on the bowl (200 directions): median 4.9e-5 rad, 90 % below 5.8e-4, max 3.2e-3 (lines grazing the
    rim are sensitive to the start point)."""
    f = charged_bowl
    d, landing = bowl_landing
    d, landing = d[:200], landing[:200]
    b, tri, _ = f.closest(landing)
    start = b + f.line_params.surface_offset * f.radius * f.geometry.normal[tri]
    back, info = f.direction(start, return_info=True)
    ang = angle_between(back, d)
    assert np.median(ang) < 2e-4
    assert np.percentile(ang, 90) < 2e-3
    assert ang.max() < 1e-2
    assert not info.flagged.any()


def test_far_directions_converge(charged_bowl):
    """The far direction is a limit (r -> infinity) of the field line: ending the lines at the default
    20 a agrees with ending them at 80 a (multipole tail from 40 a), and a 4x smaller step changes
    little. Measured on the bowl at 1.5 a: 20 a vs 80 a median 3.5e-4, max 7.3e-4 rad (at 6.5 a:
    3.8e-3); step 0.01 vs 0.04: max 7.9e-5 rad."""
    f = charged_bowl
    d = unit_vectors(np.random.default_rng(3), 100)
    p = f.charge_centroid + 1.5 * f.radius * d
    default = f.direction(p)
    far = ChargedObject(f.mesh, f.solution, line_params=FieldLineParams(far_radius=80.0, multipole_radius=40.0))
    ang = angle_between(default, far.direction(p))
    assert np.median(ang) < 1e-3 and ang.max() < 2e-3
    fine = ChargedObject(f.mesh, f.solution, line_params=FieldLineParams(step=0.01))
    assert angle_between(default, fine.direction(p)).max() < 3e-4


# ---------------------------------------------------------------------------------------- saddles
def test_torus_saddle_at_centre(charged_torus):
    """By symmetry E = 0 at the torus's centre: saddles() finds it; the field there is ~0 (measured 7e-15
    against Q / a^2 = 11.7 V/m) and grows linearly away from it, out along the axis and in within the
    plane (E_z ~ +z, E_r ~ -r): a saddle, not an extremum."""
    s = charged_torus.saddles()
    assert s.ndim == 2 and s.shape[1] == 3
    assert np.linalg.norm(s, axis=1).min() < 3e-3
    e = charged_torus.field(np.array([[0.0, 0, 0], [0, 0, 0.005], [0.005, 0, 0], [0, 0, -0.005]]))
    scale = charged_torus.capacitance / charged_torus.radius**2
    assert np.linalg.norm(e[0]) < 1e-6 * scale
    assert e[1, 2] > 0 and e[3, 2] < 0 and e[2, 0] < 0


def test_torus_saddle_flags_lines(charged_torus):
    """A point in the torus plane inside the hole lies on the separatrix: its outward line runs into the
    saddle (flagged). A point far up the axis is not flagged outward, but its inward line comes down the
    axis, the other separatrix, into the saddle (flagged by project)."""
    pts = np.array([[0.01, 0.0, 0.0], [0.0, 0.0, 0.3]])
    _, info = charged_torus.coordinates(pts, return_info=True)
    assert info.flagged[0] and not info.flagged[1]
    assert info.saddle_distance[0] < charged_torus.line_params.saddle_radius * charged_torus.radius
    _, pinfo = charged_torus.project(pts, return_info=True)
    assert pinfo.flagged[1]


@pytest.mark.parametrize("name", ["sphere3", "unit_cube"])
def test_convex_objects_have_no_saddles(name, request):
    """Outside a convex conductor the field never vanishes."""
    assert request.getfixturevalue(name).saddles().shape == (0, 3)


# ---------------------------------------------------------------------------------------- correspondence
def test_map_sphere_to_bigger_sphere_is_radial(sphere3, big_sphere, big_sphere_radius, sphere_radius, rng):
    """Concentric spheres: the correspondence through the (u, v) sphere is the radial map. Measured angle
    (1280 -> 320 triangles): median 1.9e-3, max 3.2e-3 rad (the coarse target's facets), radius down to
    0.983 of the target's."""
    d = unit_vectors(rng, 60)
    src = sphere3.closest(sphere_radius * d)[0]
    out = map_surface_points(sphere3, big_sphere, src)
    ang = angle_between(out, src)
    assert np.median(ang) < 4e-3
    assert ang.max() < 8e-3
    assert brute_closest(out, big_sphere.geometry.verts)[2].max() < 1e-12
    r = np.linalg.norm(out, axis=1) / big_sphere_radius
    assert np.all((r > 0.97) & (r <= 1 + 1e-12))


def test_map_cube_face_centres_to_sphere(unit_cube, sphere3, sphere_radius):
    """Cube -> sphere maps each face centre to the sphere point in that face's normal direction (by
    symmetry the line from a face centre is straight); corners go to the diagonal directions.
    Measured: face centres 1.5e-5 rad (0 with the symmetric traces of later code), corners 7.5e-3 rad
    (lines from singular corners)."""
    normals = np.vstack([np.eye(3), -np.eye(3)])
    out = map_surface_points(unit_cube, sphere3, 0.5 * normals)
    assert angle_between(out, normals).max() < 1e-3
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), sphere_radius, rtol=2e-3)
    corners = 0.5 * np.array([[1.0, 1, 1], [-1, 1, 1], [1, -1, -1]])
    assert angle_between(map_surface_points(unit_cube, sphere3, corners), corners).max() < 2e-2


# ---------------------------------------------------------------------------------------- bad input
def test_charge_rejects_open_mesh():
    m = sphere(radius=0.05, subdivisions=1)
    m = trimesh.Trimesh(np.asarray(m.vertices), np.asarray(m.faces)[1:], process=False)
    with pytest.raises(MeshError, match="watertight"):
        charge(m, cache=False)


def test_charge_rejects_nan_mesh():
    m = sphere(radius=0.05, subdivisions=1)
    v = np.array(m.vertices)
    v[3, 1] = np.nan
    with pytest.raises(MeshError, match="NaN"):
        charge(trimesh.Trimesh(v, np.asarray(m.faces), process=False), cache=False)


def test_charge_rejects_millimetre_mesh():
    """An 80 mm sphere written in millimetres: the message suggests the unit fix."""
    m = sphere(radius=40.0, subdivisions=1)
    with pytest.raises(MeshError, match="millimetres") as exc:
        charge(m, cache=False)
    assert "0.001" in str(exc.value)
    with pytest.raises(MeshError, match="smaller than"):
        charge(sphere(radius=1e-4, subdivisions=1), cache=False)


@pytest.mark.parametrize("bad", [np.zeros((4, 2)), np.zeros((2, 3, 3)), np.array([[0.1, np.nan, 0.0]]),
                                 np.array([[np.inf, 0.0, 0.0]]), np.zeros(4)])
def test_bad_points_raise(sphere3, bad):
    for method in (sphere3.potential, sphere3.field, sphere3.coordinates, sphere3.project, sphere3.inside,
                   sphere3.closest, sphere3.direction):
        with pytest.raises(InvalidInputError):
            method(bad)
    with pytest.raises(InvalidInputError):
        triangle_potential_field(bad, sphere3.geometry.verts[:2])


def test_bad_arguments_raise(sphere3):
    with pytest.raises(InvalidInputError, match="method"):
        sphere3.potential(np.ones((1, 3)), method="fmm")
    with pytest.raises(InvalidInputError, match="non-zero"):
        sphere3.surface_point(np.zeros((1, 3)))
    with pytest.raises(InvalidInputError, match="density"):
        triangle_potential_field(np.ones((1, 3)), sphere3.geometry.verts[:2], np.ones(3))
    with pytest.raises(InvalidInputError, match=r"\(L, 3, 3\)"):
        solid_angle(np.ones((1, 3)), np.ones((2, 3)))
    with pytest.raises(InvalidInputError, match="faces"):
        sphere3.coverage(np.ones((3, 3)), np.array([[0, 1, 5]]))
    with pytest.raises(InvalidInputError, match="interior_length"):
        ChargedObject(sphere3.mesh, sphere3.solution, interior_length=0.0)


@pytest.mark.parametrize("make, words", [
    (lambda: BakeParams(resolution=2), "resolution"),
    (lambda: BakeParams(resolution=16.5), "resolution"),
    (lambda: BakeParams(margin=-0.1), "margin"),
    (lambda: BakeParams(exit_resolution=2), "exit_resolution"),
    (lambda: SolveParams(method="lsq"), "'auto', 'direct' or 'iterative'"),
    (lambda: SolveParams(gmres_rtol=0.0), "gmres_rtol"),
    (lambda: FieldLineParams(step=-1.0), "step"),
    (lambda: FieldLineParams(far_radius=5.0), "far_radius"),
    (lambda: SolveParams.from_dict({"methd": "direct"}), "methd"),
    (lambda: BakeParams.from_dict({"resolution": 8, "colour": 1}), "colour"),
])
def test_bad_params_raise_config_error(make, words):
    """Messages name the bad value or key (and, for choices, the valid ones)."""
    with pytest.raises(ConfigError) as exc:
        make()
    assert words in str(exc.value)


def test_params_round_trip():
    for p in (BakeParams(resolution=12, margin=0.4), SolveParams(method="iterative"), FieldLineParams(step=0.02)):
        assert type(p).from_dict(p.to_dict()) == p
