"""The charge solve against exact capacitances and charge densities (sphere, thin disk) and the
literature value of the unit cube.

Capacitances are C / (4 pi eps0) [m] with the conductor at 1 V (unit sphere: 1).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial import Delaunay

from electrograsp.electrostatics import SolveParams, TriangleGeometry, solve_density, triangle_potential_field

#: Unit cube, C / (4 pi eps0 a): Hwang and Mascagni, J. Appl. Phys. 95:3798 (2004), +-1e-7.
CUBE_CAPACITANCE = 0.6606782


def graded_disk(radius: float, rings: int, around: int) -> np.ndarray:
    """Flat disk (L, 3, 3) in z = 0, counter-clockwise about +z, rings at r_k = R sin(pi/2 k / n).

    The rings crowd toward the rim, where the density of a charged disk is singular; ring k has
    max(6, around * r_k / R) nodes (staggered), and the nodes are joined by a Delaunay triangulation.
    """
    pts = [np.zeros(2)]
    for k in range(1, rings + 1):
        r = radius * np.sin(np.pi / 2 * k / rings)
        m = max(6, int(round(around * r / radius)))
        th = 2 * np.pi * (np.arange(m) + 0.5 * (k % 2)) / m
        pts.extend(np.column_stack([r * np.cos(th), r * np.sin(th)]))
    pts = np.array(pts)
    tri = np.column_stack([pts, np.zeros(len(pts))])[Delaunay(pts).simplices]
    ccw = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] > 0
    tri[~ccw] = tri[~ccw][:, ::-1]
    return tri


# ---------------------------------------------------------------------------------------- sphere
def test_sphere_capacitance_converges_to_radius(sphere3, sphere4, sphere_radius):
    """C -> R on icospheres, the error shrinking with refinement. Measured C / R - 1: -3.3e-3 at
    subdivisions 3 (1280 triangles), -8.4e-4 at 4 (5120): order ~2 in the edge length (the inscribed
    mesh has 0.24 % / 0.06 % less area than the sphere)."""
    err3 = sphere3.capacitance / sphere_radius - 1
    err4 = sphere4.capacitance / sphere_radius - 1
    assert -8e-3 < err3 < 0
    assert -2e-3 < err4 < 0
    assert abs(err4) < abs(err3) / 3  # halving the edge: ~4x smaller
    assert sphere3.residual < 1e-12 and sphere4.residual < 1e-12


@pytest.mark.parametrize("name", ["sphere3", "sphere4"])
def test_sphere_density_near_uniform(name, request, sphere_radius):
    """sigma is uniform on a sphere: relative std of the density 4.1e-3 (1280) and 1.5e-3 (5120)
    measured, and it equals C / (4 pi R^2) on average."""
    f = request.getfixturevalue(name)
    s = f.density
    assert s.std() / s.mean() < {"sphere3": 1e-2, "sphere4": 4e-3}[name]
    assert s.mean() == pytest.approx(1 / (4 * np.pi * sphere_radius), rel=5e-3)
    assert np.all(s > 0)


def test_sphere_potential_is_one_on_the_surface(sphere3, rng):
    """The solved density, evaluated with the exact closed form, is 1 V at the collocation points
    (measured 1.5e-9: the solve assembles far entries by a 7-point rule, 1e-7 per entry) and close to
    1 V anywhere on the mesh: measured 0.9981..1.00002 at 2000 random surface points (collocation only
    pins the centroids)."""
    g = sphere3.geometry
    phi_c = sphere3.potential_and_field(g.centroid, interior=False)[0]
    np.testing.assert_allclose(phi_c, 1.0, rtol=0, atol=5e-9)
    tri = rng.integers(0, len(g), 200)
    bary = rng.dirichlet([1, 1, 1], 200)
    pts = np.einsum("nk,nkj->nj", bary, g.verts[tri])
    phi = sphere3.potential_and_field(pts, interior=False)[0]
    assert np.all(np.abs(phi - 1) < 5e-3)


# ---------------------------------------------------------------------------------------- cube
def test_unit_cube_capacitance(unit_cube):
    """0.6606782 (Hwang and Mascagni 2004) within 2e-4 on the graded 4800-triangle cube: measured
    0.6605973, 1.2e-4 low, as the reference notes for collocation at this size."""
    assert unit_cube.capacitance == pytest.approx(CUBE_CAPACITANCE, abs=2e-4)
    assert unit_cube.capacitance < CUBE_CAPACITANCE  # collocation converges from below here
    assert unit_cube.residual < 1e-12
    # the density is at 1 V by the exact closed form too (measured 4.2e-9 at every 7th centroid)
    phi_c = unit_cube.potential_and_field(unit_cube.geometry.centroid[::7], interior=False)[0]
    np.testing.assert_allclose(phi_c, 1.0, rtol=0, atol=1.5e-8)
    assert unit_cube.solution.method == "direct"


def test_cube_density_symmetric_and_singular_at_corners(unit_cube):
    """The density respects the mesh's symmetries (the 6 axis permutations, with and without inversion:
    the triangulation of the squares breaks the mirrors) and peaks at the corners, where sigma is
    singular. Measured: symmetric images agree to 2e-13 relative; corner triangles 0.73 or more vs
    0.068 at the face centres (10x)."""
    g = unit_cube.geometry
    s = unit_cube.density
    key = {tuple(np.round(c, 9)): i for i, c in enumerate(g.centroid)}
    for perm in itertools.permutations(range(3)):
        for sign in (1.0, -1.0):
            m = sign * np.eye(3)[list(perm)]
            img = np.array([key[tuple(np.round(c, 9))] for c in g.centroid @ m.T])
            np.testing.assert_allclose(s[img], s, rtol=1e-10)
    corner = np.abs(g.centroid).min(axis=1) > 0.49  # the triangles touching a corner
    face_centre = np.sort(np.abs(g.centroid), axis=1)[:, 1] < 0.05
    assert corner.sum() == 48 and face_centre.sum() > 0
    assert s[corner].min() > 5 * s[face_centre].max()
    assert s.argmax() in np.flatnonzero(corner)


def test_iterative_solver_agrees_with_direct(unit_cube):
    """GMRES on near closed form + far point charges (SolveParams(method="iterative")) against the dense
    LU on the same mesh. Measured: capacitance 1.3e-4 relative apart (the point-charge far field),
    densities median 9.4e-4 / max 5.0e-3 apart; residual 1.8e-11 of its operator, 47 iterations."""
    g = unit_cube.geometry
    sol = solve_density(g, SolveParams(method="iterative"))
    assert sol.method == "iterative"
    assert 0 < sol.iterations < SolveParams().gmres_restart * SolveParams().gmres_maxiter
    assert sol.residual < 1e-9
    c_it = float((sol.density * g.area).sum())
    assert c_it == pytest.approx(unit_cube.capacitance, rel=4e-4)
    assert c_it == pytest.approx(CUBE_CAPACITANCE, abs=3e-4)
    rel = np.abs(sol.density / unit_cube.density - 1)
    assert np.median(rel) < 3e-3
    assert rel.max() < 1.5e-2


# ---------------------------------------------------------------------------------------- thin disk
@pytest.fixture(scope="module")
def disk_solutions():
    """Two graded disks of radius 0.05 m (730 and 1300 triangles) and their solutions."""
    out = []
    for rings, around in ((12, 48), (16, 64)):
        geom = TriangleGeometry.from_triangles(graded_disk(0.05, rings, around))
        out.append((geom, solve_density(geom)))
    return out


def test_thin_disk_capacitance(disk_solutions):
    """C = 2 R / pi for a thin disk (open surface, both faces in one sheet of density). Measured C / C0
    - 1: -5.3e-3 at 730 triangles, -3.3e-3 at 1300; residual 3e-16."""
    radius = 0.05
    errs = []
    for geom, sol in disk_solutions:
        c = float((sol.density * geom.area).sum())
        errs.append(c / (2 * radius / np.pi) - 1)
        assert sol.residual < 1e-12
        assert sol.method == "direct"
    assert abs(errs[0]) < 1.2e-2
    assert abs(errs[1]) < 8e-3
    assert abs(errs[1]) < abs(errs[0])


def test_thin_disk_density_profile(disk_solutions):
    """sigma(r) = Q / (2 pi R sqrt(R^2 - r^2)), i.e. s = 1 / (pi^2 sqrt(R^2 - r^2)) in our units, inside
    r < 0.8 R. Measured relative deviation at 730 triangles: median 7.3e-3, max 1.6e-2; at 1300: median
    4.6e-3, max 1.3e-2."""
    radius = 0.05
    for (geom, sol), (med_tol, max_tol) in zip(disk_solutions, ((1.5e-2, 3.5e-2), (1e-2, 3e-2)), strict=True):
        r = np.linalg.norm(geom.centroid[:, :2], axis=1)
        exact = 1 / (np.pi**2 * np.sqrt(radius**2 - r**2))
        inner = r < 0.8 * radius
        rel = sol.density[inner] / exact[inner] - 1
        assert np.median(np.abs(rel)) < med_tol
        assert np.abs(rel).max() < max_tol
    # the shape alone: the profile s sqrt(1 - r^2/R^2) is flat in the interior (std 0.27 % measured)
    geom, sol = disk_solutions[1]
    r = np.linalg.norm(geom.centroid[:, :2], axis=1)
    flat = sol.density * np.sqrt(1 - (r / radius) ** 2)
    inner = r < 0.8 * radius
    assert flat[inner].std() / flat[inner].mean() < 1e-2
    # rising toward the rim: the rim ring carries more density than anything inside
    assert sol.density[r > 0.97 * radius].min() > 2 * sol.density[inner].max()


def test_disk_potential_is_one_on_the_disk(disk_solutions, rng):
    """The solution's potential, evaluated independently by the kernels, is 1 V on the disk (at random
    interior points, away from the rim; measured |phi - 1| <= 8.1e-4 at 1300 triangles) and C / r far
    away (measured 8.8e-5 at 50 R)."""
    geom, sol = disk_solutions[1]
    radius = 0.05
    r = 0.7 * radius * np.sqrt(rng.uniform(size=100))
    th = rng.uniform(0, 2 * np.pi, 100)
    on = np.column_stack([r * np.cos(th), r * np.sin(th), np.zeros(100)])
    phi, _ = triangle_potential_field(on, geom.verts, sol.density)
    assert np.abs(phi - 1).max() < 2.5e-3
    d = rng.normal(size=(20, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    far = 50 * radius * d
    phi_far, _ = triangle_potential_field(far, geom.verts, sol.density)
    c = float((sol.density * geom.area).sum())
    np.testing.assert_allclose(phi_far * 50 * radius / c, 1.0, rtol=0, atol=3e-4)


#: A solve and a coarse bake in a fresh process (its BLAS and numba thread counts are fixed at import): the SHA-1 of
#: the densities and of every array of the baked field.
_DENSITY_DIGEST = """
import hashlib, numpy as np, trimesh
from electrograsp.electrostatics import BakeParams, TriangleGeometry, charge, solve_density
m = trimesh.creation.icosphere(subdivisions=3)
print(hashlib.sha1(solve_density(TriangleGeometry.from_mesh(m.vertices, m.faces)).density.tobytes()).hexdigest())
baked = charge(m, cache=False).bake(params=BakeParams(resolution=24), cache=False)
h = hashlib.sha1()
for name in sorted(vars(baked)):
    if isinstance(getattr(baked, name), np.ndarray):
        h.update(name.encode() + np.ascontiguousarray(getattr(baked, name)).tobytes())
print(h.hexdigest())
"""


def test_the_charges_and_the_bake_are_the_same_bits_on_one_thread_or_two():
    """1280 triangles, solved and baked (24^3 nodes) in processes with one and with two BLAS and numba threads: the
    same densities and the same baked arrays, bit for bit (a threaded LU sums in another order: its last bits moved,
    and the plans built on them with it; the bake's parallel loops compute each node alone)."""
    import os
    import subprocess
    import sys

    digests = set()
    for threads in ("1", "2"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads, MKL_NUM_THREADS=threads,
                   NUMBA_NUM_THREADS=threads)
        out = subprocess.run([sys.executable, "-c", _DENSITY_DIGEST], capture_output=True, text=True, check=True,
                             env=env)
        digests.add(tuple(out.stdout.strip().splitlines()[-2:]))
    assert len(digests) == 1
