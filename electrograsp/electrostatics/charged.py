"""A charged object: the mesh at 1 V with its solved surface charges, and everything derived from them.

Frames and units: points are ``(n, 3)`` [m] in the mesh's frame; potentials [V] with the object at
1 V; fields [V/m] point away from the object (E = -grad phi); angles [rad]. Electric coordinates are
``(u, v, phi)``: u = atan2(d_y, d_x) in (-pi, pi], v = asin(d_z) in [-pi/2, pi/2], where d is the unit
direction, seen from the charge centroid, in which the field line through the point reaches the far
sphere. Inside the object the paper's interior field replaces the simulated one:
phi = (1 + |x - b| / l)^3 with b the closest surface point and l = ``interior_length`` (1 m, as in the
paper), whose field points to b; interior points project to b.
"""

from __future__ import annotations

import contextlib
import logging
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numba
import numpy as np
import trimesh

from ..errors import InvalidInputError
from . import _flux, _grid, _inside, _kernels, _trace
from .geometry import TriangleGeometry
from .params import FieldLineParams, SolveParams
from .solve import ChargeSolution

__all__ = ["ChargedObject", "TraceInfo", "as_points", "serial_if_small"]

log = logging.getLogger(__name__)

#: Ray directions of the inside test (unit, generic: no mesh built on round numbers is aligned with them).
_RAY_DIRECTIONS = np.array([[0.5773502691896258, 0.5773502691896258, 0.5773502691896258],
                            [-0.2672612419124244, 0.5345224838248488, -0.8017837257372732],
                            [0.8164965809277261, -0.4082482904638631, 0.4082482904638631]])
#: |E| below this fraction of Q / a^2 counts as zero when refining saddle points.
SADDLE_FIELD_TOL = 1e-7
#: Newton iterations when refining a saddle candidate.
SADDLE_NEWTON_STEPS = 30
#: Finite-difference step of the saddle Newton Jacobian [a].
SADDLE_FD_STEP = 1e-4
#: Nodes per axis of the coarse grid searched for saddles, and its margin [fraction of the extent].
SADDLE_SEARCH_RESOLUTION = 28
SADDLE_SEARCH_MARGIN = 0.3

_NO_SADDLES = np.zeros((0, 3))
#: Batches smaller than this run numba's parallel kernels on one thread: on a loaded 2-core machine a
#: parallel region waits for a descheduled thread (milliseconds) while a few points take microseconds.
SERIAL_BATCH = 64


@contextlib.contextmanager
def serial_if_small(n: int):
    """Run the enclosed numba kernels single-threaded when the batch has fewer than SERIAL_BATCH items."""
    if n >= SERIAL_BATCH:
        yield
        return
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def as_points(points, name: str = "points") -> np.ndarray:
    """Validate ``points`` as a finite ``(n, 3)`` float array (a single (3,) point is promoted)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape == (3,):
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(f"{name} must have shape (n, 3), got {p.shape}")
    if not np.isfinite(p).all():
        bad = int((~np.isfinite(p)).any(axis=1).sum())
        raise InvalidInputError(f"{name} has {bad} rows with NaN or inf; all coordinates must be finite")
    return np.ascontiguousarray(p)


def _empty_grid():
    return (np.zeros(3), np.ones(3), np.array([2, 2, 2], dtype=np.int64), np.zeros((2, 2, 2, 4)),
            np.zeros((1, 1, 1), dtype=np.bool_), False, np.zeros((1, 1, 1)))


def _empty_exit():
    return (np.zeros(3), np.ones(3), np.array([2, 2, 2], dtype=np.int64), np.zeros((2, 2, 2, 3)), False)


def _empty_proj():
    return (np.zeros((2, 2, 2, 3)), False)


@dataclass(frozen=True, eq=False)
class TraceInfo:
    """Per-point diagnostics of a field-line trace.

    ``flagged (n,)`` True where the line ran into a zero of the field or passed within the saddle
    radius of a saddle point: (u, v) and the projection are ambiguous there (a separatrix), not wrong
    by accident; ``saddle_distance (n,)`` [m]; ``steps (n,)``; ``status (n,)`` (0 ok, 1 zero field,
    2 step budget exhausted).
    """

    flagged: np.ndarray
    saddle_distance: np.ndarray
    steps: np.ndarray
    status: np.ndarray


class ChargedObject:
    """A closed triangle mesh charged as a conductor at 1 V. Build it with :func:`charge`.

    Attributes: ``mesh`` (trimesh.Trimesh) [m]; ``geometry`` (:class:`TriangleGeometry`); ``density
    (L,)`` surface density [V/m, units of 4 pi eps0]; ``charges (L,)`` = density * area; ``capacitance``
    C / (4 pi eps0) [m]; ``residual`` of the solve; ``charge_centroid (3,)`` [m]; ``radius`` a, the
    largest distance of a vertex from the charge centroid [m].
    """

    def __init__(self, mesh: trimesh.Trimesh, solution: ChargeSolution, *,
                 solve_params: SolveParams = SolveParams(), line_params: FieldLineParams = FieldLineParams(),
                 interior_length: float = 1.0, name: str | None = None,
                 geometry: TriangleGeometry | None = None) -> None:
        self.mesh = mesh
        self.name = name
        self.geometry = geometry or TriangleGeometry.from_mesh(mesh.vertices, mesh.faces)
        self.solution = solution
        self.solve_params = solve_params
        self.line_params = line_params
        if not interior_length > 0:
            raise InvalidInputError(f"interior_length must be > 0 [m], got {interior_length!r}")
        self.interior_length = float(interior_length)
        self.from_cache = False  # set by charge() when the solution was read from the disk cache
        g = self.geometry
        self.density = np.ascontiguousarray(solution.density, dtype=np.float64)
        self.charges = self.density * g.area
        self.total_charge = float(self.charges.sum())
        self.charge_centroid = (self.charges[:, None] * g.centroid).sum(axis=0) / self.total_charge
        self.radius = float(np.linalg.norm(mesh.vertices - self.charge_centroid, axis=1).max())
        d = g.centroid - self.charge_centroid
        self.dipole = (self.charges[:, None] * d).sum(axis=0)
        # Traceless quadrupole about the centroid, each triangle's own second moment included.
        quad = 3.0 * np.einsum("l,li,lj->ij", self.charges, d, d) - np.eye(3) * (self.charges * (d * d).sum(1)).sum()
        rel = g.verts - g.centroid[:, None, :]
        second = np.einsum("l,lki,lkj->ij", self.density * g.area / 12.0, rel, rel)
        self.quadrupole = quad + 3.0 * second - np.eye(3) * np.trace(second)
        near2 = (solve_params.near_factor * g.diameter) ** 2
        c = g.centroid
        # The point-charge far sum runs in float32 (3x faster, 1e-7 relative): see _kernels._far_sum32.
        f32 = [np.ascontiguousarray(a, dtype=np.float32) for a in (c[:, 0], c[:, 1], c[:, 2], self.charges, near2)]
        self._tri = (g.verts, g.normal, g.edge_normal, g.edge_len, self.density, *f32, g.centroid, g.radius,
                     *_kernels.build_buckets(g.verts), *_kernels.build_near_buckets(g.centroid, near2))
        self._mp = (self.charge_centroid.copy(), self.total_charge, self.dipole.copy(), self.quadrupole.copy(),
                    line_params.multipole_radius * self.radius)

    @property
    def _split_args(self) -> tuple:
        """Arguments of the split kernels: triangle data, far sum data and near buckets."""
        return self._tri[:10] + self._tri[17:22]

    # ------------------------------------------------------------------ scalar properties
    @property
    def capacitance(self) -> float:
        """C / (4 pi eps0) [m] (the total charge at 1 V in our units; unit sphere: 1)."""
        return self.total_charge

    @property
    def residual(self) -> float:
        """Relative residual |P s - 1| / |1| of the charge solve."""
        return self.solution.residual

    def __repr__(self) -> str:
        return (f"ChargedObject({self.name or 'mesh'}: {len(self.geometry)} triangles, "
                f"C/(4 pi eps0) = {self.capacitance:.6g} m, residual {self.residual:.1e})")

    def _prm(self) -> np.ndarray:
        lp, a = self.line_params, self.radius
        prm = np.zeros(_trace.PRM_SIZE)
        prm[_trace.P_STEP] = lp.step
        prm[_trace.P_STEP_FAR] = lp.step_far
        prm[_trace.P_RMIN] = lp.min_radius * a
        prm[_trace.P_RFAR] = lp.far_radius * a
        prm[_trace.P_SADDLE_R] = lp.saddle_radius * a
        prm[_trace.P_MAXSTEPS] = lp.max_steps
        prm[_trace.P_STOP] = lp.stop_distance * a
        prm[_trace.P_HMIN] = lp.min_step * a
        prm[_trace.P_RSMOOTH] = lp.smooth_radius * a
        return prm

    # ------------------------------------------------------------------ geometry queries
    def inside(self, points) -> np.ndarray:
        """(n,) bool: strictly inside the closed mesh (ray parity, majority of three rays; each ray tests the
        triangles its grid cell lists, :mod:`._inside`)."""
        p = as_points(points)
        return _inside.inside(p, self.geometry.verts, self._ray_grid)

    @cached_property
    def _ray_grid(self) -> _inside.RayGrid:
        return _inside.build_ray_grid(self.geometry.verts, _RAY_DIRECTIONS)

    def closest(self, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points (n, 3) [m], their triangle indices (n,) and distances (n,) [m]."""
        p = as_points(points)
        g = self.geometry
        return _kernels.closest_points(p, g.verts, g.centroid, g.radius, self._tri[12:17])

    # ------------------------------------------------------------------ potential and field
    def _outside_phi_field(self, p: np.ndarray, method: str) -> tuple[np.ndarray, np.ndarray]:
        if method == "exact":
            return _kernels.eval_exact(p, *self.geometry.kernel_args, self.density)
        if method == "split":
            return _kernels.eval_split(p, *self._split_args)
        raise InvalidInputError(f"method must be 'exact' or 'split', got {method!r}")

    def _interior(self, p: np.ndarray, closest=None) -> tuple[np.ndarray, np.ndarray]:
        b, _, d = closest if closest is not None else self.closest(p)
        ell = self.interior_length
        phi = (1.0 + d / ell) ** 3
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(d[:, None] > 0, (p - b) / d[:, None], 0.0)
        field = -3.0 * (1.0 + d / ell)[:, None] ** 2 / ell * unit  # points from x towards b
        return phi, field

    def potential_and_field(self, points, *, method: Literal["exact", "split"] = "exact",
                            interior: bool = True) -> tuple[np.ndarray, np.ndarray]:
        p = as_points(points)
        with serial_if_small(len(p)):
            return self._potential_and_field(p, method, interior)

    def _potential_and_field(self, p, method, interior) -> tuple[np.ndarray, np.ndarray]:
        """Potential (n,) [V] and field (n, 3) [V/m].

        ``method="exact"`` sums the closed form over every triangle (O(n L)); ``"split"`` uses point
        charges beyond ``SolveParams.near_factor`` triangle diameters (median relative error ~1e-4,
        O(n L) with a small constant). With ``interior`` the interior field replaces the simulated
        one inside the object.
        """
        phi, field = self._outside_phi_field(p, method)
        if interior and len(p):
            inside = self.inside(p)
            if inside.any():
                phi[inside], field[inside] = self._interior(p[inside])
        return phi, field

    def potential(self, points, *, method: Literal["exact", "split"] = "exact") -> np.ndarray:
        """Potential (n,) [V]: < 1 outside, 1 on the surface, (1 + d / l)^3 >= 1 inside."""
        return self.potential_and_field(points, method=method)[0]

    def field(self, points, *, method: Literal["exact", "split"] = "exact") -> np.ndarray:
        """Electric field E = -grad phi (n, 3) [V/m]."""
        return self.potential_and_field(points, method=method)[1]

    # ------------------------------------------------------------------ field lines
    def _trace_starts(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Outward trace start points: interior points start just outside their closest surface point."""
        start = p.copy()
        inside = self.inside(p) if len(p) else np.zeros(0, bool)
        if inside.any():
            b, tri, _ = self.closest(p[inside])
            start[inside] = b + self.line_params.surface_offset * self.radius * self.geometry.normal[tri]
        return start, inside

    def direction(self, points, *, return_info: bool = False):
        """Unit far directions d (n, 3) of the field lines through ``points`` (from the charge centroid).

        With ``return_info`` also a :class:`TraceInfo`. Points inside use their closest surface point.
        """
        p = as_points(points)
        with serial_if_small(len(p)):
            start, _ = self._trace_starts(p)
            d, sd, steps, status = _trace.trace_out(start, self._tri, _empty_grid(), self._mp, _empty_exit(),
                                                   self.saddles(), self._prm())
        info = self._info(sd, steps, status)
        return (d, info) if return_info else d

    def _info(self, sd, steps, status) -> TraceInfo:
        zero = status == _trace.STATUS_ZERO_FIELD
        near_saddle = sd < self.line_params.saddle_radius * self.radius
        flagged = zero | near_saddle
        if near_saddle.any():
            log.warning("%d of %d field lines pass within the saddle radius of a saddle point: their electric "
                        "coordinates are ambiguous (flagged)", int(near_saddle.sum()), len(flagged))
        if (zero & ~near_saddle).any():
            log.warning("%d of %d field lines ran into a zero of the field away from any known saddle "
                        "(flagged)", int((zero & ~near_saddle).sum()), len(flagged))
        if (status == _trace.STATUS_MAXSTEPS).any():
            log.warning("%d field lines exhausted the step budget (FieldLineParams.max_steps)",
                        int((status == _trace.STATUS_MAXSTEPS).sum()))
        return TraceInfo(flagged, sd, steps, status)

    def coordinates(self, points, *, method: Literal["exact", "split"] = "exact", return_info: bool = False):
        """Electric coordinates (n, 3): u [rad], v [rad], phi [V] (phi by ``method``, as in
        :meth:`potential_and_field`). ``return_info`` adds a TraceInfo."""
        p = as_points(points)
        d, info = self.direction(p, return_info=True)
        phi = self.potential(p, method=method)
        uvp = np.column_stack([np.arctan2(d[:, 1], d[:, 0]), np.arcsin(np.clip(d[:, 2], -1.0, 1.0)), phi])
        return (uvp, info) if return_info else uvp

    def surface_direction(self, points) -> np.ndarray:
        """Far directions (n, 3) of the field lines leaving the surface at (or closest to) ``points``.

        Points are snapped onto the surface and nudged out along its normal by
        ``FieldLineParams.surface_offset`` (the field on the surface itself is one-sided).
        """
        b, tri, _ = self.closest(as_points(points))
        return self.direction(b + self.line_params.surface_offset * self.radius * self.geometry.normal[tri])

    def project(self, points, *, return_info: bool = False):
        """Surface points (n, 3) [m] reached by following the field line inwards (interior: closest)."""
        p = as_points(points)
        with serial_if_small(len(p)):
            return self._project(p, return_info)

    def _project(self, p: np.ndarray, return_info: bool):
        out = np.empty_like(p)
        inside = self.inside(p) if len(p) else np.zeros(0, bool)
        sd = np.full(len(p), np.inf)
        steps = np.zeros(len(p), dtype=np.int64)
        status = np.zeros(len(p), dtype=np.int8)
        if inside.any():
            out[inside] = self.closest(p[inside])[0]
        outside = ~inside
        if outside.any():
            end, _, sdo, st, stt = _trace.trace_in(p[outside], self._tri, _empty_grid(), self._mp, self.saddles(),
                                                  self._prm(), _empty_proj())
            out[outside] = self.closest(end)[0]
            sd[outside], steps[outside], status[outside] = sdo, st, stt
        info = self._info(sd, steps, status)
        return (out, info) if return_info else out

    def surface_point(self, directions) -> np.ndarray:
        """Surface points (n, 3) whose field lines reach the far sphere in ``directions (n, 3)``.

        The inverse of :meth:`direction` on the surface (a bijection when the field has no saddles).
        """
        d = as_points(directions, "directions")
        norm = np.linalg.norm(d, axis=1)
        if (norm == 0).any():
            raise InvalidInputError("directions must be non-zero vectors")
        start = self.charge_centroid + (self.line_params.far_radius * self.radius) * (d / norm[:, None])
        end, _, _, _, _ = _trace.trace_in(start, self._tri, _empty_grid(), self._mp, self.saddles(), self._prm(),
                                          _empty_proj())
        return self.closest(end)[0]

    def from_coordinates(self, uv) -> np.ndarray:
        """Surface points (n, 3) with electric coordinates ``uv (n, 2)`` [rad]."""
        uv = np.atleast_2d(np.asarray(uv, dtype=np.float64))
        if uv.ndim != 2 or uv.shape[1] < 2:
            raise InvalidInputError(f"uv must have shape (n, 2), got {uv.shape}")
        u, v = uv[:, 0], uv[:, 1]
        return self.surface_point(np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)]))

    # ------------------------------------------------------------------ saddles
    def saddles(self) -> np.ndarray:
        """Zeros of the field outside the object (n_s, 3) [m], found once and cached."""
        return self._saddles

    @cached_property
    def _saddles(self) -> np.ndarray:
        return find_saddles(self)

    # ------------------------------------------------------------------ flux
    def flux(self, vertices, faces) -> np.ndarray:
        """Flux (W,) of the field through each triangle of an oriented mesh, along its CCW normal.

        ``vertices (V, 3)`` [m], ``faces (W, 3)``. In our units a unit charge sends 4 pi through a
        closed surface around it (Gauss's Q / eps0); :meth:`coverage` divides by 4 pi Q.
        """
        v = as_points(vertices, "vertices")
        f = np.asarray(faces)
        if f.ndim != 2 or f.shape[1] != 3 or (f.size and (f.min() < 0 or f.max() >= len(v))):
            raise InvalidInputError(f"faces must be (W, 3) indices into {len(v)} vertices, got shape {f.shape}")
        g = self.geometry
        return _flux.flux_per_triangle(np.ascontiguousarray(v[f]), g.verts, g.centroid, g.diameter, self.charges)

    def coverage(self, vertices, faces, *, per_face: bool = False):
        """Coverage = flux * eps0 / Q through an oriented mesh: 1 around the object, 0 beside it.

        ``per_face`` returns each triangle's share (W,) instead of the sum (for weighting by part).
        """
        share = self.flux(vertices, faces) / (4.0 * np.pi * self.total_charge)
        return share if per_face else float(share.sum())

    # ------------------------------------------------------------------ baking
    def bake(self, resolution: int | None = None, **kwargs):
        """Bake potential, field, coordinates and projection on a grid: see :func:`.bake.bake`
        (``resolution`` overrides ``params.resolution``; the default grid is 64^3)."""
        from .bake import bake

        return bake(self, resolution=resolution, **kwargs)


def find_saddles(obj: ChargedObject, resolution: int = SADDLE_SEARCH_RESOLUTION) -> np.ndarray:
    """Saddle points of the field outside ``obj``: sign changes of all three field components in a
    cell of a coarse grid, refined by Newton's method on the split field, deduplicated."""
    lo, hi = obj.mesh.bounds
    ext = float((hi - lo).max())
    lo = lo - SADDLE_SEARCH_MARGIN * ext
    hi = hi + SADDLE_SEARCH_MARGIN * ext
    axes = [np.linspace(lo[i], hi[i], resolution) for i in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = obj.inside(nodes)
    _, e = _kernels.eval_split(nodes, *obj._split_args)
    e = e.reshape(resolution, resolution, resolution, 3)
    ins = inside.reshape((resolution,) * 3)
    # Cells outside the object in which every field component changes sign.
    cand = ~np.logical_or.reduce(_grid.cell_corners(ins))
    for c in range(3):
        corners = _grid.cell_corners(e[..., c])
        cand &= (np.minimum.reduce(corners) <= 0) & (np.maximum.reduce(corners) >= 0)
    idx = np.argwhere(cand)
    if len(idx) == 0:
        return _NO_SADDLES.copy()
    h = (hi - lo) / (resolution - 1)
    a = obj.radius
    e_scale = obj.total_charge / a**2
    step = SADDLE_FD_STEP * a
    found: list[np.ndarray] = []
    for ijk in idx:
        x = lo + (ijk + 0.5) * h
        ok = False
        for _ in range(SADDLE_NEWTON_STEPS):
            probe = np.vstack([x, x + step * np.eye(3), x - step * np.eye(3)])
            _, ef = _kernels.eval_split(probe, *obj._split_args)
            jac = (ef[1:4] - ef[4:7]).T / (2 * step)  # jac[i, j] = dE_i / dx_j
            if np.linalg.norm(ef[0]) < SADDLE_FIELD_TOL * e_scale:
                ok = True
                break
            try:
                dx = np.linalg.solve(jac, -ef[0])
            except np.linalg.LinAlgError:
                break
            dx_norm = np.linalg.norm(dx)
            if dx_norm > h.max():
                dx *= h.max() / dx_norm
            x = x + dx
            if np.any(np.abs(x - (lo + (ijk + 0.5) * h)) > 2 * h):
                break
        if ok and not obj.inside(x[None])[0] and all(np.linalg.norm(x - y) > 0.5 * h.min() for y in found):
            found.append(x)
    saddles = np.array(found) if found else _NO_SADDLES.copy()
    if len(saddles):
        log.info("%d saddle point(s) of the field found outside %s", len(saddles), obj.name or "the object")
    return saddles
