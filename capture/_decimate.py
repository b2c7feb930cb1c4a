"""Quadric edge-collapse decimation of a closed two-manifold that stays a closed two-manifold.

Garland and Heckbert's quadric error metric ("Surface Simplification Using Quadric Error Metrics",
SIGGRAPH 1997): every vertex carries the sum of the area-weighted squared-distance quadrics of its
triangles' planes; the cheapest edge is collapsed to the point minimising the summed quadric. Unlike
fast-simplification (which trimesh wraps), each collapse is checked before it is made:

- the link condition (Dey et al. 1999): the endpoints share exactly the two neighbours opposite the edge,
  so the surface stays a two-manifold (no pinched edges, no duplicate triangles);
- no triangle around the edge flips or degenerates;
- no vertex exceeds :data:`MAX_VALENCE` triangles.

A small length term (:data:`SHAPE_WEIGHT` ``* |e|^4``, lengths in units of the bounding-box diagonal, as
are the quadrics) orders the collapses of flat regions (zero quadric
error) by length, so that flat parts are decimated into even triangles instead of slivers. Compiled with
numba; deterministic.
"""

from __future__ import annotations

import numba
import numpy as np

from electrograsp.errors import InvalidInputError

__all__ = ["MAX_VALENCE", "SHAPE_WEIGHT", "decimate"]

#: Most triangles around one vertex; a collapse that would exceed it is skipped.
MAX_VALENCE = 48
#: Weight of the ``|edge|^4`` term added to the quadric cost of a collapse (both in units of the diagonal).
SHAPE_WEIGHT = 1e-3
#: A collapse is refused when a surrounding triangle's normal turns by more than ~84 degrees (cosine below
#: this) or its doubled area drops below ``DEGENERATE_REL`` times the squared edge length.
FLIP_COS = 0.1
DEGENERATE_REL = 1e-10


@numba.njit(cache=True)
def _qform(q, x, y, z):  # pragma: no cover - numba
    """``h^T q h`` for ``h = (x, y, z, 1)``."""
    h = (x, y, z, 1.0)
    total = 0.0
    for i in range(4):
        for j in range(4):
            total += h[i] * q[i, j] * h[j]
    return total


@numba.njit(cache=True)
def _cost(q, pa, pb):  # pragma: no cover - numba
    """Position and cost of merging two vertices with summed quadric ``q`` (4x4): the quadric's minimum
    when it is well defined and within half an edge of the midpoint, else the best of the endpoints and
    the midpoint; plus the length term."""
    length2 = (pa[0] - pb[0]) ** 2 + (pa[1] - pb[1]) ** 2 + (pa[2] - pb[2]) ** 2
    mx, my, mz = 0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])
    bx, by, bz = mx, my, mz
    best = np.inf
    # Cramer's rule on q[:3, :3] v = -q[:3, 3]
    a00, a01, a02, a11, a12, a22 = q[0, 0], q[0, 1], q[0, 2], q[1, 1], q[1, 2], q[2, 2]
    r0, r1, r2 = -q[0, 3], -q[1, 3], -q[2, 3]
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    scale = max(abs(a00), abs(a11), abs(a22))
    if scale > 0.0 and abs(det) > 1e-12 * scale * scale * scale:
        c11 = a00 * a22 - a02 * a02
        c12 = a01 * a02 - a00 * a12
        c22 = a00 * a11 - a01 * a01
        x = (c00 * r0 + c01 * r1 + c02 * r2) / det
        y = (c01 * r0 + c11 * r1 + c12 * r2) / det
        z = (c02 * r0 + c12 * r1 + c22 * r2) / det
        if (x - mx) ** 2 + (y - my) ** 2 + (z - mz) ** 2 <= 0.25 * length2:
            bx, by, bz, best = x, y, z, _qform(q, x, y, z)
    for k in range(3):
        if k == 0:
            x, y, z = pa[0], pa[1], pa[2]
        elif k == 1:
            x, y, z = pb[0], pb[1], pb[2]
        else:
            x, y, z = mx, my, mz
        c = _qform(q, x, y, z)
        if c < best:
            bx, by, bz, best = x, y, z, c
    return np.array([bx, by, bz]), max(best, 0.0) + SHAPE_WEIGHT * length2 * length2


@numba.njit(cache=True)
def _heap_push(cost, keys, size, c, a, b, va, vb):  # pragma: no cover - numba
    """Push onto the binary min-heap ``cost[:size]`` / ``keys[:size]`` (a, b, version a, version b), which
    must have room; returns the new size."""
    i = size
    cost[i] = c
    keys[i, 0], keys[i, 1], keys[i, 2], keys[i, 3] = a, b, va, vb
    while i > 0:
        parent = (i - 1) // 2
        if cost[parent] <= cost[i]:
            break
        cost[parent], cost[i] = cost[i], cost[parent]
        for k in range(4):
            keys[parent, k], keys[i, k] = keys[i, k], keys[parent, k]
        i = parent
    return size + 1


@numba.njit(cache=True)
def _heap_pop(cost, keys, size):  # pragma: no cover - numba
    """Remove the minimum: moves the last entry to the root and sifts it down; returns the new size (the
    popped entry is left at index ``size - 1`` of the arrays)."""
    last = size - 1
    cost[0], cost[last] = cost[last], cost[0]
    for k in range(4):
        keys[0, k], keys[last, k] = keys[last, k], keys[0, k]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= last:
            break
        child = left
        if left + 1 < last and cost[left + 1] < cost[left]:
            child = left + 1
        if cost[i] <= cost[child]:
            break
        cost[i], cost[child] = cost[child], cost[i]
        for k in range(4):
            keys[i, k], keys[child, k] = keys[child, k], keys[i, k]
        i = child
    return last


@numba.njit(cache=True)
def _remove_face(vf, vfn, v, f):  # pragma: no cover - numba
    n = vfn[v]
    for i in range(n):
        if vf[v, i] == f:
            vf[v, i] = vf[v, n - 1]
            vfn[v] = n - 1
            return


@numba.njit(cache=True)
def _decimate_kernel(pos, tri, quad, vf, vfn, target, flip_cos, degenerate_rel):  # pragma: no cover - numba
    """Collapse edges in place (``pos``, ``tri``, ``quad``, ``vf``, ``vfn``); returns the live-face mask."""
    nv = pos.shape[0]
    nf = tri.shape[0]
    max_valence = vf.shape[1]
    face_alive = np.ones(nf, dtype=np.bool_)
    vert_alive = np.ones(nv, dtype=np.bool_)
    version = np.zeros(nv, dtype=np.int64)
    capacity = 4 * nf
    hcost = np.empty(capacity)
    hkeys = np.empty((capacity, 4), dtype=np.int64)
    hsize = 0
    for f in range(nf):
        for c in range(3):
            a, b = tri[f, c], tri[f, (c + 1) % 3]
            if a < b:
                _, cost = _cost(quad[a] + quad[b], pos[a], pos[b])
                hsize = _heap_push(hcost, hkeys, hsize, cost, a, b, 0, 0)
    mark = np.zeros(nv, dtype=np.int64)
    stamp = 0
    alive = nf
    while alive > target and hsize > 0:
        hsize = _heap_pop(hcost, hkeys, hsize)
        a, b, va, vb = hkeys[hsize, 0], hkeys[hsize, 1], hkeys[hsize, 2], hkeys[hsize, 3]
        if not (vert_alive[a] and vert_alive[b]) or version[a] != va or version[b] != vb:
            continue
        if alive - 2 < 4 or vfn[a] + vfn[b] - 4 > max_valence:
            continue
        # the two triangles on the edge, and their third vertices
        shared0, shared1, nshared = -1, -1, 0
        for i in range(vfn[a]):
            f = vf[a, i]
            if tri[f, 0] == b or tri[f, 1] == b or tri[f, 2] == b:
                if nshared == 0:
                    shared0 = f
                else:
                    shared1 = f
                nshared += 1
        if nshared != 2:
            continue
        opp0, opp1 = -1, -1
        for c in range(3):
            if tri[shared0, c] != a and tri[shared0, c] != b:
                opp0 = tri[shared0, c]
            if tri[shared1, c] != a and tri[shared1, c] != b:
                opp1 = tri[shared1, c]
        if opp0 == opp1:
            continue
        # link condition: the common neighbours of a and b are exactly opp0 and opp1
        stamp += 1
        for i in range(vfn[a]):
            f = vf[a, i]
            for c in range(3):
                mark[tri[f, c]] = stamp
        ok = True
        for i in range(vfn[b]):
            f = vf[b, i]
            for c in range(3):
                x = tri[f, c]
                if x != a and x != b and x != opp0 and x != opp1 and mark[x] == stamp:
                    ok = False
        if not ok:
            continue
        q = quad[a] + quad[b]
        new, _ = _cost(q, pos[a], pos[b])
        # no flipped or degenerate triangle around the collapsed edge
        length2 = np.sum((pos[a] - pos[b]) ** 2)
        for e in range(2):
            end = a if e == 0 else b
            for i in range(vfn[end]):
                f = vf[end, i]
                if f == shared0 or f == shared1:
                    continue
                i0, i1, i2 = tri[f, 0], tri[f, 1], tri[f, 2]
                before = np.cross(pos[i1] - pos[i0], pos[i2] - pos[i0])
                q0 = new if (i0 == a or i0 == b) else pos[i0]
                q1 = new if (i1 == a or i1 == b) else pos[i1]
                q2 = new if (i2 == a or i2 == b) else pos[i2]
                after = np.cross(q1 - q0, q2 - q0)
                nb = np.sqrt(np.sum(before * before))
                na = np.sqrt(np.sum(after * after))
                if na <= degenerate_rel * length2 or np.sum(before * after) < flip_cos * nb * na:
                    ok = False
                    break
            if not ok:
                break
        if not ok:
            continue
        # collapse b into a
        for s in range(2):
            f = shared0 if s == 0 else shared1
            face_alive[f] = False
            for c in range(3):
                _remove_face(vf, vfn, tri[f, c], f)
        alive -= 2
        for i in range(vfn[b]):
            f = vf[b, i]
            for c in range(3):
                if tri[f, c] == b:
                    tri[f, c] = a
            vf[a, vfn[a]] = f
            vfn[a] += 1
        vfn[b] = 0
        vert_alive[b] = False
        pos[a] = new
        quad[a] = q
        version[a] += 1
        version[b] += 1
        # new costs of the edges around a
        stamp += 1
        for i in range(vfn[a]):
            f = vf[a, i]
            for c in range(3):
                x = tri[f, c]
                if x != a and mark[x] != stamp:
                    mark[x] = stamp
                    lo, hi = (a, x) if a < x else (x, a)
                    _, cost = _cost(quad[lo] + quad[hi], pos[lo], pos[hi])
                    if hsize == capacity:  # grow the heap
                        capacity *= 2
                        c2 = np.empty(capacity)
                        k2 = np.empty((capacity, 4), dtype=np.int64)
                        c2[:hsize] = hcost[:hsize]
                        k2[:hsize] = hkeys[:hsize]
                        hcost, hkeys = c2, k2
                    hsize = _heap_push(hcost, hkeys, hsize, cost, lo, hi, version[lo], version[hi])
    return face_alive


def decimate(vertices: np.ndarray, faces: np.ndarray, target_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """Collapse edges of the closed two-manifold ``(vertices (n, 3) [m], faces (m, 3))`` until at most
    ``target_faces`` triangles remain (or no allowed collapse is left). Returns new ``(vertices, faces)``,
    a closed two-manifold with the input's orientation."""
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise InvalidInputError(f"decimate needs (n, 3) vertices and (m, 3) faces, got {v.shape} and {f.shape}")
    if target_faces >= len(f):
        return v.copy(), f.copy()
    # work in units of the bounding-box diagonal so that the cost weights do not depend on the scale
    centre = v.mean(axis=0)
    scale = float(np.linalg.norm(np.ptp(v, axis=0))) or 1.0
    pos = (v - centre) / scale
    # per-vertex quadrics: area-weighted outer products of the face planes
    normal = np.cross(pos[f[:, 1]] - pos[f[:, 0]], pos[f[:, 2]] - pos[f[:, 0]])
    area2 = np.linalg.norm(normal, axis=1)
    unit = normal / np.where(area2 > 0, area2, 1.0)[:, None]
    plane = np.concatenate([unit, -np.einsum("ij,ij->i", unit, pos[f[:, 0]])[:, None]], axis=1)
    k = 0.5 * area2[:, None, None] * plane[:, :, None] * plane[:, None, :]
    quad = np.zeros((len(pos), 4, 4))
    for c in range(3):
        np.add.at(quad, f[:, c], k)
    # vertex -> faces table with room for MAX_VALENCE faces each
    owner = f.ravel()
    valence = np.bincount(owner, minlength=len(pos))
    if valence.max(initial=0) > MAX_VALENCE:
        raise InvalidInputError(f"decimate: a vertex has {valence.max()} triangles, more than {MAX_VALENCE}")
    order = np.argsort(owner, kind="stable")
    slot = np.arange(len(owner)) - np.repeat(np.cumsum(valence) - valence, valence)
    vf = np.full((len(pos), MAX_VALENCE), -1, dtype=np.int64)
    vf[owner[order], slot] = order // 3
    tri = f.copy()
    alive = _decimate_kernel(pos, tri, quad, vf, valence.astype(np.int64), int(max(target_faces, 4)), FLIP_COS,
                             DEGENERATE_REL)
    kept = tri[alive]
    used, inverse = np.unique(kept, return_inverse=True)
    return pos[used] * scale + centre, inverse.reshape(-1, 3)
