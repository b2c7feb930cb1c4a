"""Baking: potential, field, far directions and surface projections on a grid around the object.

How the bake beats direct summation (phi + E at 64^3 for 5k triangles by the closed form: about 30 s
on 2 cores; here about 0.5 s, and about 6 s for everything; ``make bench`` has the figures):

- phi and E at outside nodes use the near/far split: one point charge per triangle (a vectorised sum)
  plus the closed form within ``near_factor`` triangle diameters; interior nodes take the interior
  field from their closest surface point.
- Far directions: each node's field line is traced through the grid itself (trilinear, cheap) until
  it leaves the box; where it leaves, the direction is read from an *exit map*, a coarse grid on the
  box's faces whose lines were traced once with the exact field and the multipole tail. Only cells at
  the surface use the exact field.
- Projections: nodes next to the surface trace inwards with the exact field; every other node traces
  through the grid only until it enters such a cell, reads the projection there and snaps it onto
  the surface (projections are constant along field lines).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.ndimage

from .. import _cache
from ..errors import CacheError, ConfigError
from . import _grid, _trace
from .baked import BakedField
from .charged import ChargedObject, _empty_exit, _empty_grid, _empty_proj
from .params import BakeParams

__all__ = ["bake", "bake_key"]

log = logging.getLogger(__name__)

Progress = Callable[[str, float], None]


def bake_key(obj: ChargedObject, params: BakeParams) -> str:
    """Cache key of a bake: mesh, charges, every parameter and the code version."""
    from .api import code_version

    return _cache.cache_key("bake", code_version(), np.asarray(obj.mesh.vertices), np.asarray(obj.mesh.faces),
                            obj.density, obj.solve_params.to_dict(), obj.line_params.to_dict(),
                            obj.interior_length, params.to_dict())


def bake(obj: ChargedObject, resolution: int | None = None, *, params: BakeParams | None = None,
         cache: bool | str | Path = True, progress: Progress | None = None) -> BakedField:
    """Bake ``obj`` on a grid (see the module docstring); cached on disk like the charge solve.

    ``resolution`` overrides ``params.resolution``. ``progress(stage, fraction)`` is called as stages
    finish (the CLI draws a bar from it).
    """
    params = params or BakeParams()
    if resolution is not None:
        if isinstance(resolution, bool) or int(resolution) != resolution:
            raise ConfigError(f"resolution must be an integer number of nodes per axis, got {resolution!r}")
        params = BakeParams(**{**params.to_dict(), "resolution": int(resolution)})
    from .api import _resolve_cache

    folder = _resolve_cache(cache)
    key = bake_key(obj, params)
    path = folder / f"bake-{key[:24]}.npz" if folder else None
    if path is not None and path.exists():
        try:
            field = BakedField.load(path, obj=obj, key=key)
            field.from_cache = True
            log.info("baked field read from cache %s", path)
            if progress:
                progress("cached", 1.0)
            return field
        except CacheError as exc:
            log.warning("rebuilding the baked field: %s", exc)
    field = _bake(obj, params, progress)
    if path is not None:
        field.build_far_field()  # into the cache entry: every process that reads it would build them again
        field.save(path, key=key)
    return field


def _grid_spec(obj: ChargedObject, params: BakeParams):
    lo, hi = obj.mesh.bounds
    grow = params.margin * float((hi - lo).max())
    lo = lo - grow
    hi = hi + grow
    shape = np.full(3, params.resolution, dtype=np.int64)
    spacing = (hi - lo) / (shape - 1)
    return lo, spacing, shape


def _near_cells(obj: ChargedObject, inside: np.ndarray, origin, spacing, shape, dilation: int) -> np.ndarray:
    """Cells with an inside corner or touched by a triangle's bounding box, dilated by ``dilation``."""
    n = shape - 1
    near = np.logical_or.reduce(_grid.cell_corners(inside))
    verts = obj.geometry.verts
    lo = np.floor((verts.min(axis=1) - origin) / spacing).astype(int) - dilation
    hi = np.floor((verts.max(axis=1) - origin) / spacing).astype(int) + dilation
    lo = np.clip(lo, 0, n - 1)
    hi = np.clip(hi, 0, n - 1)
    mark = np.zeros(tuple(n + 1), dtype=np.int32)  # 3-D difference array of the boxes
    for (a, b, c), (d, e, f) in zip(lo, hi + 1, strict=True):
        mark[a, b, c] += 1
        mark[d, b, c] -= 1
        mark[a, e, c] -= 1
        mark[a, b, f] -= 1
        mark[d, e, c] += 1
        mark[d, b, f] += 1
        mark[a, e, f] += 1
        mark[d, e, f] -= 1
    touched = mark.cumsum(0).cumsum(1).cumsum(2)[: n[0], : n[1], : n[2]] > 0
    near |= touched
    if dilation > 0:
        # Grow along each axis by up to ``dilation`` cells: an axis-aligned cross as the structure.
        cross = np.zeros((2 * dilation + 1,) * 3, dtype=bool)
        cross[:, dilation, dilation] = cross[dilation, :, dilation] = cross[dilation, dilation, :] = True
        near = scipy.ndimage.binary_dilation(near, structure=cross)
    return near


def _clearance(near: np.ndarray, spacing: np.ndarray) -> np.ndarray:
    """Lower bound [m] on the distance from any point of each cell to the surface.

    The surface lies inside the near cells; the distance between cell centres to the nearest near cell,
    less one cell diagonal, bounds the point-to-surface distance from below (0 where it cannot).
    """
    if not near.any():
        return np.full(near.shape, np.inf)
    centre_dist = scipy.ndimage.distance_transform_edt(~near, sampling=spacing)
    return np.maximum(centre_dist - float(np.linalg.norm(spacing)), 0.0)


def _bake(obj: ChargedObject, params: BakeParams, progress: Progress | None) -> BakedField:
    t0 = time.perf_counter()
    c0 = time.process_time()
    times: dict[str, float] = {}
    cpu: dict[str, float] = {}

    def done(stage: str, frac: float) -> None:
        times[stage] = time.perf_counter() - t0 - sum(times.values())
        cpu[stage] = time.process_time() - c0 - sum(cpu.values())
        log.info("bake %s: %.2f s (cpu %.2f s)", stage, times[stage], cpu[stage])
        if progress:
            progress(stage, frac)

    origin, spacing, shape = _grid_spec(obj, params)
    inv_h = 1.0 / spacing
    axes = [origin[i] + spacing[i] * np.arange(shape[i]) for i in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = _grid.grid_inside(origin, spacing, shape, obj.geometry.verts)
    near = _near_cells(obj, inside, origin, spacing, shape, params.near_dilation)
    # Traces use the grid up to the cells that touch the surface; look-ups fall back to exact
    # evaluation in a band near_dilation cells wider, where trilinear values are less accurate.
    near_trace = _near_cells(obj, inside, origin, spacing, shape, 0) if params.near_dilation else near
    done("inside test", 0.05)

    flat_in = inside.ravel()
    out_idx = np.flatnonzero(~flat_in)
    in_idx = np.flatnonzero(flat_in)
    phie = np.zeros((len(nodes), 4))
    phi_o, e_o = obj._outside_phi_field(nodes[out_idx], "split")
    phie[out_idx, 0] = phi_o
    phie[out_idx, 1:] = e_o
    cl_in = obj.closest(nodes[in_idx]) if len(in_idx) else None
    b_in = cl_in[0] if cl_in is not None else np.zeros((0, 3))
    if len(in_idx):
        phi_i, e_i = obj._interior(nodes[in_idx], cl_in)
        phie[in_idx, 0] = phi_i
        phie[in_idx, 1:] = e_i
    phie = phie.reshape(*shape, 4)
    done("potential and field", 0.35)

    saddles = obj.saddles()
    prm = obj._prm()
    grid = (origin, inv_h, shape, phie, near_trace, True, _clearance(near_trace, spacing))
    # Exit map: far directions on the box's faces, traced once with the exact field and multipole tail.
    er = params.exit_resolution
    eshape = np.full(3, er, dtype=np.int64)
    espacing = (shape - 1) * spacing / (er - 1)
    eaxes = [origin[i] + espacing[i] * np.arange(er) for i in range(3)]
    enodes = np.stack(np.meshgrid(*eaxes, indexing="ij"), axis=-1)
    on_face = np.zeros((er, er, er), dtype=bool)
    on_face[[0, -1], :, :] = True
    on_face[:, [0, -1], :] = True
    on_face[:, :, [0, -1]] = True
    edirs = np.zeros((er, er, er, 3))
    d_face, _, _, _ = _trace.trace_out(np.ascontiguousarray(enodes[on_face]), obj._tri, _empty_grid(), obj._mp,
                                       _empty_exit(), saddles, prm)
    edirs[on_face] = d_face
    exitmap = (origin, 1.0 / espacing, eshape, edirs, True)
    done("exit map", 0.45)

    # Far directions of the outside nodes; an interior node takes its nearest outside node's (its
    # own closest surface point lies within a cell of it). Look-ups near the surface are exact anyway.
    dirs = np.zeros((len(nodes), 3))
    flagged = np.zeros(len(nodes), dtype=bool)
    d_out, sd, _, status = _trace.trace_out(np.ascontiguousarray(nodes[out_idx]), obj._tri, grid, obj._mp,
                                            exitmap, saddles, prm)
    dirs[out_idx] = d_out
    flagged[out_idx] = (status == _trace.STATUS_ZERO_FIELD) | (sd < obj.line_params.saddle_radius * obj.radius)
    if len(in_idx) and len(out_idx):
        _, nearest = scipy.ndimage.distance_transform_edt(inside, sampling=spacing, return_indices=True)
        src = np.ravel_multi_index(tuple(nearest.reshape(3, -1)[:, in_idx]), tuple(shape))
        dirs[in_idx] = dirs[src]
        flagged[in_idx] = flagged[src]
    done("far directions", 0.7)

    # Projections: exact inward traces next to the surface, grid traces elsewhere, all snapped.
    proj = np.zeros((len(nodes), 3))
    if len(in_idx):
        proj[in_idx] = b_in
    corner = _grid.cells_to_nodes(near_trace)
    near_out = np.flatnonzero(corner.ravel() & ~flat_in)
    far_out = np.flatnonzero(~corner.ravel() & ~flat_in)
    if len(near_out):
        end, _, sd_n, _, st_n = _trace.trace_in(nodes[near_out], obj._tri, grid, obj._mp, saddles, prm,
                                               _empty_proj())
        proj[near_out] = obj.closest(end)[0]
        flagged[near_out] |= (st_n == _trace.STATUS_ZERO_FIELD) | (sd_n < obj.line_params.saddle_radius * obj.radius)
    pgrid = np.ascontiguousarray(proj.reshape(*shape, 3))
    if len(far_out):
        end, _, sd_f, _, st_f = _trace.trace_in(nodes[far_out], obj._tri, grid, obj._mp, saddles, prm, (pgrid, True))
        proj[far_out] = obj.closest(end)[0]
        flagged[far_out] |= (st_f == _trace.STATUS_ZERO_FIELD) | (sd_f < obj.line_params.saddle_radius * obj.radius)
    done("projections", 1.0)

    info = {"seconds": time.perf_counter() - t0, "stages": times, "cpu_stages": cpu, "near_cells": int(near.sum()),
            "inside_nodes": int(flat_in.sum()), "flagged_nodes": int(flagged.sum())}
    log.info("baked %s on %s nodes in %.2f s", obj.name or "object", "x".join(map(str, shape)), info["seconds"])
    return BakedField(obj, params, origin=origin, spacing=spacing, shape=shape, phie=phie,
                      directions=np.ascontiguousarray(dirs.reshape(*shape, 3)),
                      projection=np.ascontiguousarray(proj.reshape(*shape, 3)), inside=inside, near=near,
                      flagged=flagged.reshape(tuple(shape)), exitmap=exitmap, info=info)
