"""A baked field: O(1) trilinear look-up of everything a :class:`ChargedObject` computes, with Jacobians.

Nodes store ``[phi, Ex, Ey, Ez]``, the unit far direction d and the surface projection. A look-up in a
cell away from the surface interpolates; a look-up in a near-surface cell (it straddles or touches the
surface) or outside the box falls back to exact evaluation by the charged object (the near/far split
for phi and E, a field-line trace for d and the projection), so values are never worse than the
grid's resolution allows. Planning look-ups (``exact_near=False``) interpolate near-surface cells too,
and outside the box read nested far-field shells (:mod:`._shells`: built on first use, or read with a
cached bake, which carries them). Directions are interpolated as vectors and renormalised, so u never
wraps inside a cell; (u, v) follow from d, and their Jacobians from d's.

Jacobians are with respect to the point [per m]: ``potential_jacobian (n, 3)`` = -E (the interpolated
field, smoother than differentiating the trilinear phi), ``field_jacobian (n, 3, 3)`` [i, j] = dE_i/dx_j,
``direction_jacobian (n, 3, 3)``, ``coordinates_jacobian (n, 3, 3)`` rows d(u, v, phi)/dx. Fallback
points get central finite differences of the exact evaluation.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np
import trimesh

from .. import _cache
from ..errors import CacheError, InvalidInputError
from . import _grid, _kernels, _shells, _trace
from .charged import ChargedObject, TraceInfo, _empty_proj, as_points, serial_if_small
from .params import BakeParams, FieldLineParams, SolveParams
from .solve import ChargeSolution

__all__ = ["BakedField"]

log = logging.getLogger(__name__)

#: Central-difference step of fallback Jacobians, as a fraction of the object's radius a.
FD_STEP = 1e-4
#: Outside the grid box, planning look-ups take the multipole field beyond this many object radii
#: (error about (1/3)^3 times the octupole's share: ~1 %), the point-charge sum nearer.
MULTIPOLE_SAFE_RADIUS = 3.0
#: cos(v) floor in the (u, v) Jacobian: at the poles du/dx is genuinely unbounded.
POLE_EPS = 1e-9


class BakedField:
    """Look-up tables around a charged object (build with :meth:`ChargedObject.bake`).

    ``obj`` the :class:`ChargedObject`; ``origin (3,)`` [m], ``spacing (3,)`` [m], ``shape (3,)`` of the
    node grid; ``info`` timing and counts of the bake.
    """

    def __init__(self, obj: ChargedObject, params: BakeParams, *, origin, spacing, shape, phie, directions,
                 projection, inside, near, flagged, exitmap, info) -> None:
        self.obj = obj
        self.params = params
        self.origin = np.asarray(origin, dtype=np.float64)
        self.spacing = np.asarray(spacing, dtype=np.float64)
        self.shape = np.asarray(shape, dtype=np.int64)
        self.inv_h = 1.0 / self.spacing
        self.phie = np.ascontiguousarray(phie)
        self.directions = np.ascontiguousarray(directions)
        self.projection = np.ascontiguousarray(projection)
        self.inside_nodes = np.ascontiguousarray(inside)
        self.near = np.ascontiguousarray(near)
        self.flagged_nodes = np.ascontiguousarray(flagged)
        self.exitmap = exitmap
        self.info = dict(info)
        self.from_cache = False  # True when bake() read this field from its disk cache
        from .bake import _clearance

        self._grid = (self.origin, self.inv_h, self.shape, self.phie, self.near, True,
                      _clearance(self.near, self.spacing))
        self._flags = np.ascontiguousarray(self.flagged_nodes.astype(np.float64)[..., None])
        self.flagged_nodes = self.flagged_nodes.astype(np.bool_)
        self._no_near = np.zeros_like(self.near)
        from .charged import _empty_exit, _empty_grid

        self._no_grid = _empty_grid()
        self._no_exit = _empty_exit()
        self._shells: list[_shells.Shell] = []  # far-field shells, built on first use (see ._shells)

    def __repr__(self) -> str:
        return (f"BakedField({self.obj.name or 'mesh'}: {'x'.join(map(str, self.shape))} nodes, "
                f"{int(self.near.sum())} near-surface cells)")

    @property
    def capacitance(self) -> float:
        """C / (4 pi eps0) [m] of the charged object."""
        return self.obj.capacitance

    def lookup_status(self, points) -> np.ndarray:
        """(n,) int8 per point: 0 interpolated from the grid, 1 near-surface cell (exact fallback),
        2 outside the grid box (exact fallback)."""
        return _grid.trilinear(as_points(points), self.origin, self.inv_h, self.shape, self._flags, self.near,
                               False)[2]

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) corners of the grid box [m]."""
        return np.array([self.origin, self.origin + (self.shape - 1) * self.spacing])

    # ------------------------------------------------------------------ look-up machinery
    def _lookup(self, data: np.ndarray, p: np.ndarray, grad: bool):
        return _grid.trilinear(p, self.origin, self.inv_h, self.shape, data, self.near, grad)

    def _fd(self, fn, p: np.ndarray) -> np.ndarray:
        """Central-difference Jacobian (n, m, 3) of ``fn: (k, 3) -> (k, m)``."""
        h = FD_STEP * self.obj.radius
        n = len(p)
        probes = np.concatenate([p + h * e for e in np.eye(3)] + [p - h * e for e in np.eye(3)])
        vals = np.asarray(fn(probes)).reshape(6, n, -1)
        return np.stack([(vals[i] - vals[i + 3]) / (2 * h) for i in range(3)], axis=-1)

    # ------------------------------------------------------------------ the fused look-up
    def _query(self, points, jac: bool, need_dirs: bool = True, exact_near: bool = True,
               shells: int = _shells.SHELL_LEVELS) -> dict[str, np.ndarray]:
        """One pass of :func:`._grid.lookup`, then exact fallback for outside points and, with
        ``exact_near``, for points in near-surface cells (else those are interpolated too: the
        interior nodes carry the interior field and their nearest outside node's direction, so the
        trilinear blend across the surface is continuous; what planners use, as the paper does).
        Without ``exact_near``, points outside the box are read from the first ``shells`` far-field
        shells (see :mod:`._shells`) and evaluated beyond them."""
        p = as_points(points)
        near = self.near if exact_near else self._no_near
        phi, e, d, uv, ejac, djac, uvjac, flagged, status = _grid.lookup(
            p, self.origin, self.inv_h, self.shape, self.phie, self.directions, self.flagged_nodes, near, jac,
            POLE_EPS)
        fb = status != _grid.LOOKUP_GRID
        if not exact_near and fb.any():
            # Planning mode, outside the box (at least the margin away from the object): the shells, and
            # beyond them phi and E by the point-charge sum (every triangle is far there: no closed forms),
            # directions by tracing the multipole field (good to (a / r)^3).
            far = status == _grid.LOOKUP_OUTSIDE
            left = self._from_shells(p, far, jac, shells, (phi, e, d, uv, ejac, djac, uvjac))
            self._multipole(p[left], left, jac, need_dirs, phi, e, d, uv, ejac, djac, uvjac)
            fb = fb & ~far
        if fb.any():
            with serial_if_small(int(fb.sum())):
                self._fallback(p[fb], fb, jac, need_dirs, phi, e, d, uv, ejac, djac, uvjac, flagged)
        return {"p": p, "phi": phi, "E": e, "d": d, "uv": uv, "E_jac": ejac, "d_jac": djac, "uv_jac": uvjac,
                "flagged": flagged, "fallback": fb}

    def _from_shells(self, p: np.ndarray, far: np.ndarray, jac: bool, levels: int, out: tuple) -> np.ndarray:
        """Fill ``out`` (phi, E, d, uv and their Jacobians) at the ``far`` points that lie in one of the
        first ``levels`` shells; returns the mask of those beyond them."""
        left = far.copy()
        for level in range(1, levels + 1):
            idx = np.flatnonzero(left)
            if not len(idx):
                break
            vals = _grid.lookup(p[idx], *self._shell(level).lookup_args(), jac, POLE_EPS)
            hit = vals[-1] == _grid.LOOKUP_GRID
            rows = idx[hit]
            for dst, src in zip(out, vals[:7], strict=True):
                dst[rows] = src[hit]
            left[rows] = False
        return left

    def _shell(self, level: int) -> _shells.Shell:
        """Far-field shell ``level`` (1 = innermost), built with the levels inside it on first use."""
        while len(self._shells) < level:
            inner = len(self._shells)
            t0 = time.perf_counter()

            def planning(nodes: np.ndarray, inner: int = inner):
                q = self._query(nodes, False, exact_near=False, shells=inner)
                return q["phi"], q["E"], q["d"]

            self._shells.append(_shells.build_shell(self.bounds, inner + 1, planning))
            log.debug("far-field shell %d of %s built in %.2f s", inner + 1, self.obj.name or "mesh",
                      time.perf_counter() - t0)
        return self._shells[level - 1]

    def build_far_field(self) -> None:
        """Build every far-field shell now (otherwise each is built by the first look-up that lands in it):
        before a save, so that the file carries them and each process that loads it skips the build."""
        self._shell(_shells.SHELL_LEVELS)

    def _shell_arrays(self) -> dict[str, np.ndarray]:
        return {k: v for sh in self._shells for k, v in ((f"shell{sh.level}_phie", sh.phie),
                                                          (f"shell{sh.level}_dirs", sh.dirs))}

    def _restore_shells(self, arrays, meta: dict) -> None:
        """The persisted shells, if they are this code's (levels and resolution) around this grid box: the nodes'
        frame is recomputed from the box, so a file whose box or shell layout differs keeps none (they are
        rebuilt on use)."""
        info = meta.get("shells") or {}
        if info.get("resolution") != _shells.SHELL_RESOLUTION:
            return
        n = _shells.SHELL_RESOLUTION
        for level in range(1, min(int(info.get("levels", 0)), _shells.SHELL_LEVELS) + 1):
            phie, dirs = arrays.get(f"shell{level}_phie"), arrays.get(f"shell{level}_dirs")
            if phie is None or dirs is None or phie.shape != (n, n, n, 4) or dirs.shape != (n, n, n, 3):
                break
            origin, spacing = _shells.shell_frame(self.bounds, level)
            self._shells.append(_shells.shell_from_values(level, origin, spacing, phie, dirs))

    def _far_from_all(self, pts: np.ndarray) -> np.ndarray:
        """(n,) True where a point is beyond every triangle's near radius (there the point-charge sum is
        the split evaluation's far part, and its Jacobian has a closed form)."""
        lo, hi = self.obj.mesh.bounds
        reach = float(np.sqrt(self.obj._tri[9].max()))
        gap = np.maximum(np.maximum(lo - pts, pts - hi), 0.0)
        return np.linalg.norm(gap, axis=1) > reach

    def _outside_fields(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """phi, E outside the box: the multipole expansion beyond MULTIPOLE_SAFE_RADIUS object radii (good
        to ~1 %), the point-charge sum nearer."""
        c0, q, dip, quad, _ = self.obj._mp
        x = pts - c0
        r2 = (x * x).sum(axis=1)
        far = r2 > (MULTIPOLE_SAFE_RADIUS * self.obj.radius) ** 2
        phi = np.empty(len(pts))
        field = np.empty((len(pts), 3))
        if far.any():
            xf = x[far]
            rf = np.sqrt(r2[far])
            inv3 = 1.0 / (r2[far] * rf)
            inv5 = inv3 / r2[far]
            pd = xf @ dip
            qx = xf @ quad.T
            xqx = (xf * qx).sum(axis=1)
            phi[far] = q / rf + pd * inv3 + 0.5 * xqx * inv5
            a = q * inv3 + 3.0 * pd * inv5 + 2.5 * xqx * inv5 / r2[far]
            field[far] = a[:, None] * xf - dip[None, :] * inv3[:, None] - qx * inv5[:, None]
        if (~far).any():
            phi[~far], field[~far] = self.obj.potential_and_field(pts[~far], method="split", interior=False)
        return phi, field

    def _multipole_directions(self, pts: np.ndarray) -> np.ndarray:
        c0, q, dip, quad, _ = self.obj._mp
        mp_only = (c0, q, dip, quad, 0.0)  # r_mp = 0: the multipole field everywhere
        return _trace.trace_out(pts, self.obj._tri, self._no_grid, mp_only, self._no_exit,
                                self.obj.saddles(), self.obj._prm())[0]

    def _multipole(self, pf, far, jac, need_dirs, phi, e, d, uv, ejac, djac, uvjac) -> None:
        """Planning-mode values (and finite-difference Jacobians) at points outside the grid box."""
        if not far.any():
            return
        with serial_if_small(len(pf)):
            if jac:
                # Point charges give the field Jacobian in closed form. Beyond every triangle's near radius
                # they are the split sum itself; nearer (big triangles of a coarse mesh, just outside the
                # box) the values come from the split sum and the Jacobian stays the point charges' (off by
                # ~(size / distance)^2: a Gauss-Newton direction, not a value, and 6x cheaper than FD).
                idx = np.flatnonzero(far)
                t = self.obj._tri
                vals = list(_kernels.point_charge_field_jacobian(pf, t[5], t[6], t[7], t[8]))
                near_big = ~self._far_from_all(pf)
                if near_big.any():
                    vals[0][near_big], vals[1][near_big] = self._outside_fields(pf[near_big])
                phi[idx], e[idx], ejac[idx] = vals
            else:
                phi[far], e[far] = self._outside_fields(pf)
        if need_dirs:
            with serial_if_small(len(pf)):
                df = self._multipole_directions(pf)
                d[far] = df
                uv[far] = self._uv(df)
                if jac:
                    djf = self._fd(self._multipole_directions, pf)
                    djac[far] = djf
                    uvjac[far] = self._uv_jac(df, djf)

    def _fallback(self, pf, fb, jac, need_dirs, phi, e, d, uv, ejac, djac, uvjac, flagged) -> None:
        """Exact evaluation at the points ``pf`` where the grid look-up did not apply (mask ``fb``)."""
        phi[fb], e[fb] = self.obj.potential_and_field(pf, method="split")
        if jac:
            # The split field jumps where a triangle crosses its near radius: difference the exact one.
            ejac[fb] = self._fd(lambda q: self.obj.field(q, method="exact"), pf)
        if need_dirs:
            df, info = self._direction_exact(pf)
            d[fb] = df
            uv[fb] = self._uv(df)
            flagged[fb] = info.flagged
            if jac:
                djf = self._fd(lambda q: self._direction_exact(q)[0], pf)
                djac[fb] = djf
                uvjac[fb] = self._uv_jac(df, djf)

    @staticmethod
    def _uv(d: np.ndarray) -> np.ndarray:
        return np.column_stack([np.arctan2(d[:, 1], d[:, 0]), np.arcsin(np.clip(d[:, 2], -1.0, 1.0))])

    @staticmethod
    def _uv_jac(d: np.ndarray, djac: np.ndarray) -> np.ndarray:
        rho2 = np.maximum(d[:, 0] ** 2 + d[:, 1] ** 2, POLE_EPS**2)
        out = np.empty((len(d), 2, 3))
        out[:, 0] = (-d[:, 1, None] * djac[:, 0] + d[:, 0, None] * djac[:, 1]) / rho2[:, None]
        out[:, 1] = djac[:, 2] / np.sqrt(rho2)[:, None]
        return out

    def _direction_exact(self, p: np.ndarray) -> tuple[np.ndarray, TraceInfo]:
        starts, _ = self.obj._trace_starts(p)
        d, sd, steps, status = _trace.trace_out(starts, self.obj._tri, self._grid, self.obj._mp, self.exitmap,
                                                self.obj.saddles(), self.obj._prm())
        return d, self.obj._info(sd, steps, status)

    @staticmethod
    def _info(q: dict) -> TraceInfo:
        n = len(q["p"])
        return TraceInfo(q["flagged"], np.full(n, np.nan), np.zeros(n, np.int64), np.zeros(n, np.int8))

    # ------------------------------------------------------------------ potential and field
    def potential_and_field(self, points, *, exact_near: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Potential (n,) [V] and field (n, 3) [V/m] (interior field inside the object).

        ``exact_near=False`` interpolates in near-surface cells too (constant time everywhere in the box).
        """
        q = self._query(points, False, need_dirs=False, exact_near=exact_near)
        return q["phi"], q["E"]

    def field_and_jacobian(self, points, *, exact_near: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Field (n, 3) [V/m] and dE_i/dx_j (n, 3, 3) [V/m^2] in one look-up."""
        q = self._query(points, True, need_dirs=False, exact_near=exact_near)
        return q["E"], q["E_jac"]

    def potential(self, points) -> np.ndarray:
        """Potential (n,) [V]."""
        return self.potential_and_field(points)[0]

    def field(self, points) -> np.ndarray:
        """Field E = -grad phi (n, 3) [V/m]."""
        return self.potential_and_field(points)[1]

    def potential_jacobian(self, points) -> np.ndarray:
        """d phi / dx (n, 3) [V/m] = -E."""
        return -self.field(points)

    def field_jacobian(self, points) -> np.ndarray:
        """dE_i / dx_j (n, 3, 3) [V/m^2]."""
        return self._query(points, True, need_dirs=False)["E_jac"]

    # ------------------------------------------------------------------ far directions and coordinates
    def direction(self, points, *, return_info: bool = False, exact_near: bool = True):
        """Unit far directions (n, 3); ``return_info`` adds per-point ``flagged`` (saddle) as TraceInfo."""
        q = self._query(points, False, exact_near=exact_near)
        return (q["d"], self._info(q)) if return_info else q["d"]

    def direction_jacobian(self, points, *, exact_near: bool = True) -> np.ndarray:
        """d(d_i) / dx_j (n, 3, 3) [per m] of the unit far direction."""
        return self._query(points, True, exact_near=exact_near)["d_jac"]

    def direction_and_jacobian(self, points, *, exact_near: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Unit far directions (n, 3) and their Jacobians (n, 3, 3) in one look-up."""
        q = self._query(points, True, exact_near=exact_near)
        return q["d"], q["d_jac"]

    def coordinates(self, points, *, return_info: bool = False):
        """Electric coordinates (n, 3): u [rad], v [rad], phi [V]."""
        q = self._query(points, False)
        uvp = np.column_stack([q["uv"], q["phi"]])
        return (uvp, self._info(q)) if return_info else uvp

    def coordinates_jacobian(self, points) -> np.ndarray:
        """d(u, v, phi) / dx (n, 3, 3) [rad/m, rad/m, V/m]; rows u, v, phi."""
        q = self._query(points, True)
        jac = np.empty((len(q["p"]), 3, 3))
        jac[:, :2] = q["uv_jac"]
        jac[:, 2] = -q["E"]
        return jac

    def coordinates_and_jacobian(self, points, *, exact_near: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Both at once, one look-up: what a planner's task map calls."""
        q = self._query(points, True, exact_near=exact_near)
        jac = np.empty((len(q["p"]), 3, 3))
        jac[:, :2] = q["uv_jac"]
        jac[:, 2] = -q["E"]
        return np.column_stack([q["uv"], q["phi"]]), jac

    # ------------------------------------------------------------------ projection and the rest
    def project(self, points, *, return_info: bool = False):
        """Surface points (n, 3) [m] along the field line through each point (interior: closest)."""
        p = as_points(points)
        vals, _, status = self._lookup(self.projection, p, False)
        fb = status != _grid.LOOKUP_GRID
        out = self.obj.closest(vals)[0]
        flagged = self._lookup(self._flags, p, False)[0][:, 0] > 0
        if fb.any():
            pf = p[fb]
            res = np.empty_like(pf)
            inside = self.obj.inside(pf)
            if inside.any():
                res[inside] = self.obj.closest(pf[inside])[0]
            if (~inside).any():
                end, _, sd, steps, status_t = _trace.trace_in(pf[~inside], self.obj._tri, self._grid, self.obj._mp,
                                                              self.obj.saddles(), self.obj._prm(), _empty_proj())
                res[~inside] = self.obj.closest(end)[0]
                fl = flagged[fb]
                fl[~inside] = self.obj._info(sd, steps, status_t).flagged
                flagged[fb] = fl
            out[fb] = res
        if return_info:
            n = len(p)
            return out, TraceInfo(flagged, np.full(n, np.nan), np.zeros(n, np.int64), np.zeros(n, np.int8))
        return out

    def inside(self, points) -> np.ndarray:
        """(n,) bool inside the object: from the grid where a cell's corners agree, else a ray test."""
        p = as_points(points)
        ins = np.ascontiguousarray(self.inside_nodes.astype(np.float64)[..., None])
        vals, _, status = self._lookup(ins, p, False)
        frac = vals[:, 0]
        out = frac > 0.5
        undecided = (status != _grid.LOOKUP_GRID) | ((frac > 0) & (frac < 1))
        if undecided.any():
            out[undecided] = self.obj.inside(p[undecided])
        return out

    def flagged(self, points) -> np.ndarray:
        """(n,) bool: the point's cell touches a node whose field line passes a saddle."""
        return self._lookup(self._flags, as_points(points), False)[0][:, 0] > 0

    def coverage(self, vertices, faces, *, per_face: bool = False):
        """Coverage of an oriented mesh (exact quadrature of solid angles; see ChargedObject.coverage)."""
        return self.obj.coverage(vertices, faces, per_face=per_face)

    def saddles(self) -> np.ndarray:
        """Saddle points of the field (n_s, 3) [m] (see :meth:`ChargedObject.saddles`)."""
        return self.obj.saddles()

    # ------------------------------------------------------------------ persistence
    def _arrays(self) -> dict[str, np.ndarray]:
        eo, ei, es, ed, _ = self.exitmap
        return {"vertices": np.asarray(self.obj.mesh.vertices), "faces": np.asarray(self.obj.mesh.faces),
                "density": self.obj.density, "origin": self.origin, "spacing": self.spacing, "shape": self.shape,
                "phie": self.phie, "directions": self.directions, "projection": self.projection,
                "inside": self.inside_nodes, "near": self.near, "flagged": self.flagged_nodes,
                "exit_origin": eo, "exit_inv_h": ei, "exit_shape": es, "exit_directions": ed,
                "saddles": self.obj.saddles(), **self._shell_arrays()}

    def save(self, path, *, key: str | None = None) -> Path:
        """Write the field to ``path`` (.npz) atomically, with a digest that :meth:`load` verifies."""
        from .bake import bake_key

        path = Path(path)
        s = self.obj.solution
        meta = {"bake_params": self.params.to_dict(), "solve_params": self.obj.solve_params.to_dict(),
                "line_params": self.obj.line_params.to_dict(), "interior_length": self.obj.interior_length,
                "name": self.obj.name, "info": self.info,
                "shells": {"levels": len(self._shells), "resolution": _shells.SHELL_RESOLUTION},
                "solution": {"residual": s.residual, "method": s.method, "iterations": s.iterations,
                             "seconds": s.seconds}}
        _cache.save_entry(path, key or bake_key(self.obj, self.params), self._arrays(), meta)
        return path

    @classmethod
    def load(cls, path, *, obj: ChargedObject | None = None, key: str | None = None) -> BakedField:
        """Read a baked field; raises :class:`CacheError` if the file is corrupt or (with ``key``) stale."""
        if not Path(path).exists():
            raise InvalidInputError(f"baked field file {path} does not exist")
        arrays, meta = _cache.load_entry(Path(path), key)
        try:
            if obj is None:
                mesh = trimesh.Trimesh(arrays["vertices"], arrays["faces"], process=False)
                sol = meta["solution"]
                obj = ChargedObject(mesh, ChargeSolution(arrays["density"], sol["residual"], sol["method"],
                                                         sol["iterations"], sol["seconds"]),
                                    solve_params=SolveParams.from_dict(meta["solve_params"]),
                                    line_params=FieldLineParams.from_dict(meta["line_params"]),
                                    interior_length=meta["interior_length"], name=meta.get("name"))
            if len(arrays["saddles"]):
                obj.__dict__["_saddles"] = arrays["saddles"]
            else:
                obj.__dict__["_saddles"] = np.zeros((0, 3))
            exitmap = (arrays["exit_origin"], arrays["exit_inv_h"], arrays["exit_shape"].astype(np.int64),
                       np.ascontiguousarray(arrays["exit_directions"]), True)
            field = cls(obj, BakeParams.from_dict(meta["bake_params"]), origin=arrays["origin"],
                        spacing=arrays["spacing"], shape=arrays["shape"], phie=arrays["phie"],
                        directions=arrays["directions"], projection=arrays["projection"], inside=arrays["inside"],
                        near=arrays["near"], flagged=arrays["flagged"], exitmap=exitmap, info=meta.get("info", {}))
            field._restore_shells(arrays, meta)
            return field
        except (KeyError, TypeError, ValueError) as exc:
            raise CacheError(f"baked field {path} is incomplete or malformed: {exc}") from exc

    def to_json(self) -> str:
        return json.dumps({"shape": self.shape.tolist(), "bounds": self.bounds.tolist(), **self.info})
