"""The inside test of a closed mesh: ray parity, each ray's candidate triangles from a grid.

A ray p + t d can only cross a triangle whose projection along d covers p's. Per ray direction the triangles'
projections onto the plane normal to d are binned on a uniform 2D grid: each triangle goes into every cell that
its projected bounding box, widened by :data:`RAY_GRID_MARGIN`, overlaps. A point's ray then runs the full scan's
Moller-Trumbore test (:func:`._kernels.ray_hit`) on the triangles of its own cell only. The widening keeps every
triangle that test could count, so the answers are the full scan's (:func:`._kernels.ray_parity_inside`) at a
few triangles per ray instead of all of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ..errors import InvalidInputError
from ._kernels import ray_hit

__all__ = ["RAY_GRID_MARGIN", "RayGrid", "build_ray_grid", "inside"]

#: Widening of each projected bounding box [fraction of the mesh's largest extent]: far above the test's rounding
#: (1e-16 relative), far below a triangle (a 0.2 m object: 0.2 um).
RAY_GRID_MARGIN = 1e-6
#: Cells per grid axis: about the square root of the triangle count (a closed surface covers the plane at least
#: twice, so a few triangles per cell), within these bounds ...
RAY_GRID_MIN_CELLS, RAY_GRID_MAX_CELLS = 1, 1024
#: ... and halved while the triangles' cell lists would hold more than this many entries per triangle (a mesh of a
#: few large faces beside many small ones: each large face would be listed in a great many cells).
RAY_GRID_MAX_ITEMS_PER_TRIANGLE = 64

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@dataclass(frozen=True)
class RayGrid:
    """Per ray direction r (``directions (k, 3)``, unit): the plane basis ``basis[r] (2, 3)``, the grid's corner
    ``origin[r] (2,)`` [m] and ``inv_cell[r] (2,)`` [1/m]; ``shape (2,)`` cells per axis (the same for every
    direction); the triangles of cell c of direction r are ``items[starts[r, c]:starts[r, c + 1]]``."""

    directions: np.ndarray
    basis: np.ndarray
    origin: np.ndarray
    inv_cell: np.ndarray
    shape: np.ndarray
    starts: np.ndarray
    items: np.ndarray


def _plane_basis(d: np.ndarray) -> np.ndarray:
    """Two unit vectors (2, 3) spanning the plane normal to the unit vector ``d``."""
    helper = np.eye(3)[int(np.argmin(np.abs(d)))]
    a = np.cross(d, helper)
    a /= np.linalg.norm(a)
    return np.array([a, np.cross(d, a)])


@njit(**_JIT)
def _bin(first, last, n1, n_cells):
    """CSR (starts (n_cells + 1,), items) of triangles l over the cells (i, j), first[l] <= (i, j) <= last[l]."""
    starts = np.zeros(n_cells + 1, dtype=np.int64)
    for l in range(first.shape[0]):
        for i in range(first[l, 0], last[l, 0] + 1):
            for j in range(first[l, 1], last[l, 1] + 1):
                starts[i * n1 + j + 1] += 1
    for c in range(n_cells):
        starts[c + 1] += starts[c]
    items = np.empty(starts[n_cells], dtype=np.int64)
    cursor = starts[:-1].copy()
    for l in range(first.shape[0]):
        for i in range(first[l, 0], last[l, 0] + 1):
            for j in range(first[l, 1], last[l, 1] + 1):
                c = i * n1 + j
                items[cursor[c]] = l
                cursor[c] += 1
    return starts, items


def build_ray_grid(verts: np.ndarray, directions: np.ndarray) -> RayGrid:
    """The grids of triangles ``verts (L, 3, 3)`` [m] (L >= 1) for the rays along ``directions (k, 3)`` (unit)."""
    verts = np.ascontiguousarray(verts, dtype=float)
    directions = np.ascontiguousarray(directions, dtype=float)
    if not len(verts):
        raise InvalidInputError("the inside test needs at least one triangle")
    margin = RAY_GRID_MARGIN * float(np.ptp(verts.reshape(-1, 3), axis=0).max())
    boxes = []
    for d in directions:
        basis = _plane_basis(d)
        proj = verts @ basis.T  # (L, 3 vertices, 2)
        lo, hi = proj.min(axis=1) - margin, proj.max(axis=1) + margin
        boxes.append((basis, lo, hi, lo.min(axis=0), np.maximum(hi.max(axis=0) - lo.min(axis=0), margin)))
    n = int(np.clip(math.ceil(math.sqrt(len(verts))), RAY_GRID_MIN_CELLS, RAY_GRID_MAX_CELLS))
    while True:
        ranges = []
        for _, lo, hi, origin, span in boxes:
            inv = n / span
            # The query's rounding of a point's cell (monotone in the coordinate), clipped into the grid.
            first = np.clip(np.floor((lo - origin) * inv), 0, n - 1).astype(np.int64)
            last = np.clip(np.floor((hi - origin) * inv), 0, n - 1).astype(np.int64)
            ranges.append((inv, first, last))
        entries = sum(int(np.prod(last - first + 1, axis=1).sum()) for _, first, last in ranges)
        if n == RAY_GRID_MIN_CELLS or entries <= RAY_GRID_MAX_ITEMS_PER_TRIANGLE * len(verts) * len(boxes):
            break
        n = max(RAY_GRID_MIN_CELLS, n // 2)
    starts, items, offset = [], [], 0
    for _, first, last in ranges:
        s, it = _bin(first, last, n, n * n)
        starts.append(s + offset)
        items.append(it)
        offset += len(it)
    return RayGrid(directions, np.array([b[0] for b in boxes]), np.array([b[3] for b in boxes]),
                   np.array([r[0] for r in ranges]), np.array([n, n]), np.array(starts), np.concatenate(items))


@njit(parallel=True, **_JIT)
def _inside(points, verts, directions, basis, origin, inv_cell, shape, starts, items):
    n = points.shape[0]
    k = directions.shape[0]
    n0, n1 = shape[0], shape[1]
    out = np.empty(n, dtype=np.bool_)
    for i in prange(n):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        votes = 0
        for r in range(k):
            fa = (px * basis[r, 0, 0] + py * basis[r, 0, 1] + pz * basis[r, 0, 2] - origin[r, 0]) * inv_cell[r, 0]
            fb = (px * basis[r, 1, 0] + py * basis[r, 1, 1] + pz * basis[r, 1, 2] - origin[r, 1]) * inv_cell[r, 1]
            # Outside the grid (or NaN): the ray misses every triangle, an even count.
            if not (fa >= 0.0 and fa < n0 + 1.0 and fb >= 0.0 and fb < n1 + 1.0):
                continue
            ci = min(int(math.floor(fa)), n0 - 1)
            cj = min(int(math.floor(fb)), n1 - 1)
            c = ci * n1 + cj
            count = 0
            for t in range(starts[r, c], starts[r, c + 1]):
                count += ray_hit(px, py, pz, directions[r, 0], directions[r, 1], directions[r, 2], verts, items[t])
            votes += count & 1
        out[i] = 2 * votes > k
    return out


def inside(points: np.ndarray, verts: np.ndarray, grid: RayGrid) -> np.ndarray:
    """(n,) bool: ``points (n, 3)`` [m] strictly inside the closed mesh ``verts``, by the majority of the grid's
    rays (each counts its crossings: odd is inside)."""
    return _inside(np.ascontiguousarray(points, dtype=float), verts, grid.directions, grid.basis, grid.origin,
                   grid.inv_cell, grid.shape, grid.starts, grid.items)
