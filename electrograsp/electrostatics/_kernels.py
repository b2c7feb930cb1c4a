"""Compiled kernels: the closed-form potential and field of uniformly charged flat triangles.

Conventions (see ``shared/reference/electrostatics.md``): the kernel is 1/R with 4 pi eps0 left out, so
``I(x) = integral over T of dA / |x - y|`` [m] and ``g(x) = -grad I`` [1]. A triangle with density s
(in units of 4 pi eps0 V) contributes ``s * I`` to the potential [V] and ``s * g`` to the field [V/m].

Per triangle the geometry is precomputed once (:class:`TriangleGeometry`):
``verts (L, 3, 3)`` vertices p1, p2, p3 counter-clockwise about the unit normal ``normal (L, 3)``;
``edge_normal (L, 3, 3)`` the in-plane outward normals m_i = l_i x n of the edges p_i -> p_{i+1};
``edge_len (L, 3)``.

Closed forms (Wilton et al. 1984; Graglia 1993; solid angle by Van Oosterom and Strackee 1983)::

    I = sum_i t_i f_i - h w          g = sum_i m_i f_i + n w

with h the signed height over the plane, t_i = m_i . (p_i - x), f_i the edge log and w = -Omega the
solid angle (positive on the +n side). The edge log is evaluated in a form that is stable on the
edge lines, past the edges' ends and far away; on the plane itself w is the principal value 0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = [
    "EDGE_LOG_FLOOR",
    "FAR_SWITCH",
    "PLANE_TOL",
    "POINT_CHARGE_SOFTENING",
    "assemble",
    "assemble_split",
    "build_buckets",
    "build_near_buckets",
    "closest_points",
    "eval_exact",
    "eval_split",
    "far_matvec",
    "near_matrix",
    "near_pairs_count",
    "ray_hit",
    "ray_parity_inside",
    "solid_angles",
    "tri_kernel",
]

#: Relative floor on (R_i + R_{i+1} - L_i) / L_i. On an edge line the in-plane field really diverges
#: logarithmically; the floor caps the edge log at ln(2 / 1e-14) ~ 33 instead of returning inf.
EDGE_LOG_FLOOR = 1e-14
#: |det[a, b, c]| / (|a||b||c|) below this counts as "on the triangle's plane": the solid angle takes
#: its principal value 0 there (the mean of the two one-sided limits +-2 pi).
PLANE_TOL = 1e-13
#: Beyond this many triangle diameters the closed form loses digits to cancellation (field 3e-7 relative at
#: 1e3 diameters, potential 1e-9 at
#: 1e4, 0.2 at 1e7); a point charge plus the triangle's quadrupole is good to 1e-10 from 500 on.
FAR_SWITCH = 500.0
#: Squared-distance floor [m^2] in the point-charge sum: keeps the masked-out self pair finite (no NaN
#: from 0 * inf) without touching any real pair.
POINT_CHARGE_SOFTENING = 1e-300

#: Rings of bucket cells searched around a closest-point query before a pruned scan takes over.
CLOSEST_MAX_RINGS = 3

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}
# The point-charge far sum is the only place where reassociation pays (SIMD); no approximate functions.
_FAST = {"nnan", "ninf", "nsz", "arcp", "contract", "reassoc"}


@njit(**_JIT)
def _edge_log(ax, ay, az, bx, by, bz, ra, rb, length):
    """f = ln((ra + rb + L) / (ra + rb - L)) for a = x - p_i, b = x - p_{i+1}, stable everywhere."""
    s = ra + rb
    ab = ax * bx + ay * by + az * bz
    if ab >= 0.0:
        # x sees the edge under at most 90 deg: L / s <= 1 stays away from 1 unless x sits on a vertex.
        q = length / s if s > 0.0 else 0.0
        qmax = 1.0 / (1.0 + EDGE_LOG_FLOOR)
        if q > qmax:
            q = qmax
        return 2.0 * math.atanh(q)
    # x is close to the segment: s - L cancels; use s - L = 2 |a x b|^2 / ((ra rb - a.b)(s + L)).
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    smin = 2.0 * (cx * cx + cy * cy + cz * cz) / ((ra * rb - ab) * (s + length))
    floor = EDGE_LOG_FLOOR * length
    if smin < floor:
        smin = floor
    return math.log((s + length) / smin)


@njit(**_JIT)
def _tri_far(dx, dy, dz, r2, p, cx, cy, cz, normal, edge_len, l):
    """Point charge plus the triangle's own quadrupole, for points beyond FAR_SWITCH diameters.

    Second moment of a uniform triangle about its centroid: M = A / 12 sum_i (p_i - c)(p_i - c)^T.
    """
    e0 = edge_len[l, 0]
    e1 = edge_len[l, 1]
    e2 = edge_len[l, 2]
    sp = 0.5 * (e0 + e1 + e2)
    area = math.sqrt(max(sp * (sp - e0) * (sp - e1) * (sp - e2), 0.0))
    m00 = m01 = m02 = m11 = m12 = m22 = 0.0
    for i in range(3):
        ux, uy, uz = p[i, 0] - cx, p[i, 1] - cy, p[i, 2] - cz
        m00 += ux * ux
        m01 += ux * uy
        m02 += ux * uz
        m11 += uy * uy
        m12 += uy * uz
        m22 += uz * uz
    c = area / 12.0
    m00 *= c
    m01 *= c
    m02 *= c
    m11 *= c
    m12 *= c
    m22 *= c
    tr = m00 + m11 + m22
    mdx = m00 * dx + m01 * dy + m02 * dz
    mdy = m01 * dx + m11 * dy + m12 * dz
    mdz = m02 * dx + m12 * dy + m22 * dz
    dmd = dx * mdx + dy * mdy + dz * mdz
    r = math.sqrt(r2)
    inv2 = 1.0 / r2
    inv3 = inv2 / r
    inv5 = inv3 * inv2
    phq = (3.0 * dmd - r2 * tr) * 0.5 * inv5
    a = area * inv3 + 5.0 * phq * inv2 + tr * inv5
    gx = a * dx - 3.0 * mdx * inv5
    gy = a * dy - 3.0 * mdy * inv5
    gz = a * dz - 3.0 * mdz * inv5
    return area / r + phq, gx, gy, gz


@njit(**_JIT)
def tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l):
    """Return (I, gx, gy, gz) of triangle ``l`` at point (x, y, z): I = int dA/R, g = -grad I."""
    p = verts[l]
    nx, ny, nz = normal[l, 0], normal[l, 1], normal[l, 2]
    diam = max(edge_len[l, 0], edge_len[l, 1], edge_len[l, 2])
    cx = (p[0, 0] + p[1, 0] + p[2, 0]) / 3.0
    cy = (p[0, 1] + p[1, 1] + p[2, 1]) / 3.0
    cz = (p[0, 2] + p[1, 2] + p[2, 2]) / 3.0
    dx, dy, dz = x - cx, y - cy, z - cz
    r2 = dx * dx + dy * dy + dz * dz
    if r2 > (FAR_SWITCH * diam) ** 2:
        return _tri_far(dx, dy, dz, r2, p, cx, cy, cz, normal, edge_len, l)
    a0x, a0y, a0z = p[0, 0] - x, p[0, 1] - y, p[0, 2] - z
    a1x, a1y, a1z = p[1, 0] - x, p[1, 1] - y, p[1, 2] - z
    a2x, a2y, a2z = p[2, 0] - x, p[2, 1] - y, p[2, 2] - z
    r0 = math.sqrt(a0x * a0x + a0y * a0y + a0z * a0z)
    r1 = math.sqrt(a1x * a1x + a1y * a1y + a1z * a1z)
    r2 = math.sqrt(a2x * a2x + a2y * a2y + a2z * a2z)
    # Signed height of x over the plane (positive on the +n side).
    h = -(nx * a0x + ny * a0y + nz * a0z)

    # Solid angle, Van Oosterom and Strackee: w = -Omega is positive in front (+n side).
    det = (a0x * (a1y * a2z - a1z * a2y) + a0y * (a1z * a2x - a1x * a2z) + a0z * (a1x * a2y - a1y * a2x))
    den = (r0 * r1 * r2 + (a0x * a1x + a0y * a1y + a0z * a1z) * r2
           + (a0x * a2x + a0y * a2y + a0z * a2z) * r1 + (a1x * a2x + a1y * a2y + a1z * a2z) * r0)
    if abs(det) <= PLANE_TOL * r0 * r1 * r2:
        w = 0.0
    else:
        w = -2.0 * math.atan2(det, den)

    # Edges i -> i+1 with a = x - p_i, b = x - p_{i+1}.
    s_tf = 0.0
    gx = nx * w
    gy = ny * w
    gz = nz * w
    for i in range(3):
        j = (i + 1) % 3
        if i == 0:
            ax, ay, az, ra = -a0x, -a0y, -a0z, r0
        elif i == 1:
            ax, ay, az, ra = -a1x, -a1y, -a1z, r1
        else:
            ax, ay, az, ra = -a2x, -a2y, -a2z, r2
        if j == 0:
            bx, by, bz, rb = -a0x, -a0y, -a0z, r0
        elif j == 1:
            bx, by, bz, rb = -a1x, -a1y, -a1z, r1
        else:
            bx, by, bz, rb = -a2x, -a2y, -a2z, r2
        f = _edge_log(ax, ay, az, bx, by, bz, ra, rb, edge_len[l, i])
        mx, my, mz = edge_normal[l, i, 0], edge_normal[l, i, 1], edge_normal[l, i, 2]
        t = -(mx * ax + my * ay + mz * az)  # m_i . (p_i - x)
        s_tf += t * f
        gx += mx * f
        gy += my * f
        gz += mz * f
    return s_tf - h * w, gx, gy, gz


@njit(parallel=True, **_JIT)
def assemble(targets, verts, normal, edge_normal, edge_len):
    """Collocation matrix P (n, L): P[m, l] = I_l(targets[m]) [m]."""
    n = targets.shape[0]
    nl = verts.shape[0]
    out = np.empty((n, nl))
    for m in prange(n):
        x, y, z = targets[m, 0], targets[m, 1], targets[m, 2]
        for l in range(nl):
            out[m, l] = tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l)[0]
    return out


@njit(fastmath=_FAST, **_JIT)
def _quadrature_row(row, x, y, z, qx, qy, qz, qw):
    """row[l] = sum_k qw[k, l] / |x - q_k,l|: a 7-point rule over every triangle (vectorises)."""
    nl = row.shape[0]
    for l in range(nl):
        row[l] = 0.0
    for k in range(qw.shape[0]):
        for l in range(nl):
            dx = x - qx[k, l]
            dy = y - qy[k, l]
            dz = z - qz[k, l]
            row[l] += qw[k, l] / math.sqrt(dx * dx + dy * dy + dz * dz + POINT_CHARGE_SOFTENING)


@njit(parallel=True, **_JIT)
def assemble_split(targets, verts, normal, edge_normal, edge_len, qx, qy, qz, qw, centroid, near2, nbo, nbc,
                   nbn, nbstart, nbitems):
    """Collocation matrix (n, L) as :func:`assemble`, 15x faster: the 7-point Dunavant rule for pairs
    beyond each triangle's near radius (relative error 1e-7 at 3 diameters, 1e-6 at 2), the closed form
    within it (self terms included). ``q* (7, L)`` are the rule's points and area-weighted weights."""
    n = targets.shape[0]
    out = np.empty((n, verts.shape[0]))
    for m in prange(n):
        x, y, z = targets[m, 0], targets[m, 1], targets[m, 2]
        _quadrature_row(out[m], x, y, z, qx, qy, qz, qw)
        ci = int(math.floor((x - nbo[0]) / nbc[0]))
        cj = int(math.floor((y - nbo[1]) / nbc[1]))
        ck = int(math.floor((z - nbo[2]) / nbc[2]))
        for i in range(max(ci - 1, 0), min(ci + 1, nbn[0] - 1) + 1):
            for j in range(max(cj - 1, 0), min(cj + 1, nbn[1] - 1) + 1):
                for k in range(max(ck - 1, 0), min(ck + 1, nbn[2] - 1) + 1):
                    c = (i * nbn[1] + j) * nbn[2] + k
                    for t in range(nbstart[c], nbstart[c + 1]):
                        l = nbitems[t]
                        d2 = (x - centroid[l, 0]) ** 2 + (y - centroid[l, 1]) ** 2 + (z - centroid[l, 2]) ** 2
                        if d2 < near2[l]:
                            out[m, l] = tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l)[0]
    return out


@njit(parallel=True, **_JIT)
def eval_exact(targets, verts, normal, edge_normal, edge_len, density):
    """Potential (n,) and field (n, 3) by the closed form over every triangle: O(n L)."""
    n = targets.shape[0]
    nl = verts.shape[0]
    phi = np.zeros(n)
    field = np.zeros((n, 3))
    for m in prange(n):
        x, y, z = targets[m, 0], targets[m, 1], targets[m, 2]
        sp = 0.0
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for l in range(nl):
            i_, gx, gy, gz = tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l)
            s = density[l]
            sp += s * i_
            sx += s * gx
            sy += s * gy
            sz += s * gz
        phi[m] = sp
        field[m, 0] = sx
        field[m, 1] = sy
        field[m, 2] = sz
    return phi, field


@njit(fastmath=_FAST, **_JIT)
def _far_sum(x, y, z, cx, cy, cz, q, near2):
    """Point-charge potential and field at (x, y, z) of every triangle outside its near radius.

    Near pairs are masked with a select, not a branch, so the loop still vectorises (SIMD).
    """
    sp = 0.0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    for l in range(q.shape[0]):
        dx = x - cx[l]
        dy = y - cy[l]
        dz = z - cz[l]
        r2 = dx * dx + dy * dy + dz * dz
        inv = 1.0 / math.sqrt(r2 + POINT_CHARGE_SOFTENING)
        qi = q[l] * inv if r2 >= near2[l] else 0.0
        qi3 = qi * inv * inv
        sp += qi
        sx += qi3 * dx
        sy += qi3 * dy
        sz += qi3 * dz
    return sp, sx, sy, sz


@njit(fastmath=True, **_JIT)
def _far_sum32(x, y, z, cx, cy, cz, q, near2):
    """:func:`_far_sum` in float32 (8-wide SIMD): relative error about 1e-6 over thousands of terms,
    far below the point-charge approximation's own 1e-4."""
    sp = np.float32(0.0)
    sx = np.float32(0.0)
    sy = np.float32(0.0)
    sz = np.float32(0.0)
    x32 = np.float32(x)
    y32 = np.float32(y)
    z32 = np.float32(z)
    one = np.float32(1.0)
    tiny = np.float32(1e-30)
    zero = np.float32(0.0)
    for l in range(q.shape[0]):
        dx = x32 - cx[l]
        dy = y32 - cy[l]
        dz = z32 - cz[l]
        r2 = dx * dx + dy * dy + dz * dz
        inv = one / np.sqrt(r2 + tiny)
        qi = q[l] * inv if r2 >= near2[l] else zero
        qi3 = qi * inv * inv
        sp += qi
        sx += qi3 * dx
        sy += qi3 * dy
        sz += qi3 * dz
    return np.float64(sp), np.float64(sx), np.float64(sy), np.float64(sz)


def build_near_buckets(centroid: np.ndarray, near2: np.ndarray):
    """Centroid buckets with cells as large as the largest near radius: a point's near triangles lie
    in its own and the 26 neighbouring cells. Same layout as :func:`build_buckets`."""
    cell = float(np.sqrt(near2.max()))
    lo = centroid.min(axis=0) - 1e-9
    n = np.maximum(np.ceil((centroid.max(axis=0) - lo) / cell).astype(np.int64), 1)
    idx = np.minimum(np.floor((centroid - lo) / cell).astype(np.int64), n - 1)
    start, items = _fill_buckets(idx, idx, n)
    return lo.astype(np.float64), np.full(3, cell), n, start, items


@njit(**_JIT)
def split_point(x, y, z, verts, normal, edge_normal, edge_len, density, cx, cy, cz, q, near2, nbo, nbc, nbn,
                nbstart, nbitems):
    """Field at one point: closed form within each triangle's near radius, a point charge beyond.

    ``cx, cy, cz, q, near2 (L,)`` are float32 (the far sum runs in float32, see :func:`_far_sum32`);
    ``near2`` is each triangle's squared near radius [m^2]; ``nb*`` the near buckets of
    :func:`build_near_buckets`, which yield the near candidates without scanning every triangle.
    """
    sp, sx, sy, sz = _far_sum32(x, y, z, cx, cy, cz, q, near2)
    fi = (x - nbo[0]) / nbc[0]
    fj = (y - nbo[1]) / nbc[1]
    fk = (z - nbo[2]) / nbc[2]
    if fi < -1.0 or fj < -1.0 or fk < -1.0 or fi >= nbn[0] + 1 or fj >= nbn[1] + 1 or fk >= nbn[2] + 1:
        return sp, sx, sy, sz  # more than a near radius from every centroid
    ci = int(math.floor(fi))
    cj = int(math.floor(fj))
    ck = int(math.floor(fk))
    for i in range(max(ci - 1, 0), min(ci + 1, nbn[0] - 1) + 1):
        for j in range(max(cj - 1, 0), min(cj + 1, nbn[1] - 1) + 1):
            for k in range(max(ck - 1, 0), min(ck + 1, nbn[2] - 1) + 1):
                c = (i * nbn[1] + j) * nbn[2] + k
                for t in range(nbstart[c], nbstart[c + 1]):
                    l = nbitems[t]
                    # Same float32 test as the far sum, so each pair is counted exactly once.
                    dx = np.float32(x) - cx[l]
                    dy = np.float32(y) - cy[l]
                    dz = np.float32(z) - cz[l]
                    if dx * dx + dy * dy + dz * dz < near2[l]:
                        i_, gx, gy, gz = tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l)
                        s = density[l]
                        sp += s * i_
                        sx += s * gx
                        sy += s * gy
                        sz += s * gz
    return sp, sx, sy, sz


@njit(parallel=True, **_JIT)
def far_matvec(targets, cx, cy, cz, q, near2):
    """Far part of the collocation operator: sum over far pairs of q_l / |x_m - c_l| (n,)."""
    n = targets.shape[0]
    out = np.empty(n)
    for m in prange(n):
        out[m] = _far_sum(targets[m, 0], targets[m, 1], targets[m, 2], cx, cy, cz, q, near2)[0]
    return out


@njit(**_JIT)
def near_pairs_count(targets, cx, cy, cz, near2):
    n = targets.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    for m in range(n):
        c = 0
        for l in range(cx.shape[0]):
            d2 = (targets[m, 0] - cx[l]) ** 2 + (targets[m, 1] - cy[l]) ** 2 + (targets[m, 2] - cz[l]) ** 2
            if d2 < near2[l]:
                c += 1
        counts[m] = c
    return counts


@njit(parallel=True, **_JIT)
def near_matrix(targets, verts, normal, edge_normal, edge_len, cx, cy, cz, near2, indptr):
    """CSR column indices and closed-form values of the near part of the collocation operator."""
    n = targets.shape[0]
    nnz = indptr[n]
    cols = np.empty(nnz, dtype=np.int64)
    vals = np.empty(nnz)
    for m in prange(n):
        k = indptr[m]
        x, y, z = targets[m, 0], targets[m, 1], targets[m, 2]
        for l in range(cx.shape[0]):
            d2 = (x - cx[l]) ** 2 + (y - cy[l]) ** 2 + (z - cz[l]) ** 2
            if d2 < near2[l]:
                cols[k] = l
                vals[k] = tri_kernel(x, y, z, verts, normal, edge_normal, edge_len, l)[0]
                k += 1
    return cols, vals


@njit(parallel=True, **_JIT)
def eval_split(targets, verts, normal, edge_normal, edge_len, density, cx, cy, cz, q, near2, nbo, nbc, nbn,
               nbstart, nbitems):
    """Potential (n,) and field (n, 3) by the near/far split of :func:`split_point`."""
    n = targets.shape[0]
    phi = np.empty(n)
    field = np.empty((n, 3))
    for m in prange(n):
        sp, sx, sy, sz = split_point(targets[m, 0], targets[m, 1], targets[m, 2], verts, normal,
                                     edge_normal, edge_len, density, cx, cy, cz, q, near2, nbo, nbc, nbn,
                                     nbstart, nbitems)
        phi[m] = sp
        field[m, 0] = sx
        field[m, 1] = sy
        field[m, 2] = sz
    return phi, field


@njit(**_JIT)
def solid_angle_one(x, y, z, p):
    """Signed solid angle Omega [sr] of triangle ``p (3, 3)`` seen from (x, y, z).

    Positive when the point is behind the triangle (on the -n side of its counter-clockwise normal),
    so for an outward-oriented closed surface the sum is +4 pi for a point inside.
    """
    a0x, a0y, a0z = p[0, 0] - x, p[0, 1] - y, p[0, 2] - z
    a1x, a1y, a1z = p[1, 0] - x, p[1, 1] - y, p[1, 2] - z
    a2x, a2y, a2z = p[2, 0] - x, p[2, 1] - y, p[2, 2] - z
    r0 = math.sqrt(a0x * a0x + a0y * a0y + a0z * a0z)
    r1 = math.sqrt(a1x * a1x + a1y * a1y + a1z * a1z)
    r2 = math.sqrt(a2x * a2x + a2y * a2y + a2z * a2z)
    det = (a0x * (a1y * a2z - a1z * a2y) + a0y * (a1z * a2x - a1x * a2z) + a0z * (a1x * a2y - a1y * a2x))
    den = (r0 * r1 * r2 + (a0x * a1x + a0y * a1y + a0z * a1z) * r2
           + (a0x * a2x + a0y * a2y + a0z * a2z) * r1 + (a1x * a2x + a1y * a2y + a1z * a2z) * r0)
    if abs(det) <= PLANE_TOL * r0 * r1 * r2:
        return 0.0
    return 2.0 * math.atan2(det, den)


@njit(parallel=True, **_JIT)
def solid_angles(points, tris):
    """Omega (n, m) [sr] of every triangle ``tris (m, 3, 3)`` seen from every point ``(n, 3)``."""
    n = points.shape[0]
    m = tris.shape[0]
    out = np.empty((n, m))
    for i in prange(n):
        for j in range(m):
            out[i, j] = solid_angle_one(points[i, 0], points[i, 1], points[i, 2], tris[j])
    return out


@njit(**_JIT)
def _closest_on_triangle(px, py, pz, p):
    """Closest point of triangle ``p (3, 3)`` to (px, py, pz) (Ericson, Real-Time Collision Detection)."""
    ax, ay, az = p[0, 0], p[0, 1], p[0, 2]
    abx, aby, abz = p[1, 0] - ax, p[1, 1] - ay, p[1, 2] - az
    acx, acy, acz = p[2, 0] - ax, p[2, 1] - ay, p[2, 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az
    bpx, bpy, bpz = px - p[1, 0], py - p[1, 1], pz - p[1, 2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return p[1, 0], p[1, 1], p[1, 2]
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz
    cpx, cpy, cpz = px - p[2, 0], py - p[2, 1], pz - p[2, 2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return p[2, 0], p[2, 1], p[2, 2]
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return (p[1, 0] + w * (p[2, 0] - p[1, 0]), p[1, 1] + w * (p[2, 1] - p[1, 1]),
                p[1, 2] + w * (p[2, 2] - p[1, 2]))
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w


@njit(**_JIT)
def _closest_scan(px, py, pz, verts, centroid, radius):
    """Closest point by a scan over every triangle, pruned by each triangle's bounding sphere."""
    best = np.inf
    bx = by = bz = 0.0
    bi = -1
    for l in range(verts.shape[0]):
        best, bx, by, bz, bi = _try_triangle(px, py, pz, l, verts, centroid, radius, best, bx, by, bz, bi)
    return bx, by, bz, bi, math.sqrt(best)


@njit(**_JIT)
def _try_triangle(px, py, pz, l, verts, centroid, radius, best, bx, by, bz, bi):
    """Update the closest point so far (squared distance ``best``) with triangle ``l``, skipping it when
    its bounding sphere is farther than ``best``."""
    dx = px - centroid[l, 0]
    dy = py - centroid[l, 1]
    dz = pz - centroid[l, 2]
    lb = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[l]
    if lb > 0.0 and lb * lb >= best:
        return best, bx, by, bz, bi
    qx, qy, qz = _closest_on_triangle(px, py, pz, verts[l])
    d2 = (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
    if d2 < best:
        return d2, qx, qy, qz, l
    return best, bx, by, bz, bi


def build_buckets(verts: np.ndarray, cells_per_axis: int = 32):
    """Uniform bucket grid over the mesh for closest-point queries.

    Returns ``(origin (3,), cell (3,), n (3,) int64, start (ncell + 1,) int64, items (m,) int64)``:
    the triangles whose bounding box overlaps cell c are ``items[start[c]:start[c + 1]]``.
    """
    lo = verts.min(axis=(0, 1))
    hi = verts.max(axis=(0, 1))
    ext = np.maximum(hi - lo, 1e-12)
    cell = np.full(3, ext.max() / cells_per_axis)
    n = np.maximum(np.ceil(ext / cell).astype(np.int64), 1)
    tlo = np.clip(np.floor((verts.min(axis=1) - lo) / cell).astype(np.int64), 0, n - 1)
    thi = np.clip(np.floor((verts.max(axis=1) - lo) / cell).astype(np.int64), 0, n - 1)
    start, items = _fill_buckets(tlo, thi, n)
    return lo.astype(np.float64), cell.astype(np.float64), n, start, items


@njit(**_JIT)
def _fill_buckets(tlo, thi, n):
    ncell = n[0] * n[1] * n[2]
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for l in range(tlo.shape[0]):
        for i in range(tlo[l, 0], thi[l, 0] + 1):
            for j in range(tlo[l, 1], thi[l, 1] + 1):
                for k in range(tlo[l, 2], thi[l, 2] + 1):
                    counts[(i * n[1] + j) * n[2] + k + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for l in range(tlo.shape[0]):
        for i in range(tlo[l, 0], thi[l, 0] + 1):
            for j in range(tlo[l, 1], thi[l, 1] + 1):
                for k in range(tlo[l, 2], thi[l, 2] + 1):
                    c = (i * n[1] + j) * n[2] + k
                    items[fill[c]] = l
                    fill[c] += 1
    return start, items


@njit(**_JIT)
def closest_point_one(px, py, pz, verts, centroid, radius, buckets):
    """Closest surface point (x, y, z), its triangle and the distance [m], from the bucket grid.

    Cells are visited in rings of growing Chebyshev radius around the (clamped) query cell, until
    the best distance is below the lower bound of every unvisited ring. Clamping onto the bucket box
    cannot increase distances to points inside it (projection onto a convex set), so the bound holds
    for queries outside the box too. Queries far outside fall back to the pruned scan.
    """
    bo, bc, bn, start, items = buckets
    qx = min(max(px, bo[0]), bo[0] + bn[0] * bc[0])
    qy = min(max(py, bo[1]), bo[1] + bn[1] * bc[1])
    qz = min(max(pz, bo[2]), bo[2] + bn[2] * bc[2])
    off = math.sqrt((px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2)
    if off > 4.0 * bc[0]:
        return _closest_scan(px, py, pz, verts, centroid, radius)
    ci = min(int((qx - bo[0]) / bc[0]), bn[0] - 1)
    cj = min(int((qy - bo[1]) / bc[1]), bn[1] - 1)
    ck = min(int((qz - bo[2]) / bc[2]), bn[2] - 1)
    best = np.inf
    bx = by = bz = 0.0
    bi = -1
    rmax = max(bn[0], bn[1], bn[2])
    cmin = min(bc[0], bc[1], bc[2])
    for r in range(rmax + 1):
        for i in range(max(ci - r, 0), min(ci + r, bn[0] - 1) + 1):
            for j in range(max(cj - r, 0), min(cj + r, bn[1] - 1) + 1):
                for k in range(max(ck - r, 0), min(ck + r, bn[2] - 1) + 1):
                    if max(abs(i - ci), abs(j - cj), abs(k - ck)) != r:
                        continue
                    c = (i * bn[1] + j) * bn[2] + k
                    for t in range(start[c], start[c + 1]):
                        best, bx, by, bz, bi = _try_triangle(px, py, pz, items[t], verts, centroid, radius, best,
                                                             bx, by, bz, bi)
        if bi >= 0 and best <= (r * cmin) ** 2:
            break
        if r >= CLOSEST_MAX_RINGS:
            # Far from the surface the rings grow as r^2 while holding nothing: scan instead.
            return _closest_scan(px, py, pz, verts, centroid, radius)
    return bx, by, bz, bi, math.sqrt(best)


@njit(parallel=True, **_JIT)
def closest_points(points, verts, centroid, radius, buckets):
    """Closest surface points (n, 3), their triangles (n,) and distances (n,) [m]."""
    n = points.shape[0]
    out = np.empty((n, 3))
    tri = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    for i in prange(n):
        bx, by, bz, bi, d = closest_point_one(points[i, 0], points[i, 1], points[i, 2], verts, centroid,
                                              radius, buckets)
        out[i, 0] = bx
        out[i, 1] = by
        out[i, 2] = bz
        tri[i] = bi
        dist[i] = d
    return out, tri, dist


@njit(inline="always", **_JIT)
def ray_hit(px, py, pz, dx, dy, dz, verts, l):
    """1 if the ray p + t d, t > 0 crosses triangle ``l`` of ``verts`` (Moller-Trumbore), else 0."""
    p = verts[l]
    e1x, e1y, e1z = p[1, 0] - p[0, 0], p[1, 1] - p[0, 1], p[1, 2] - p[0, 2]
    e2x, e2y, e2z = p[2, 0] - p[0, 0], p[2, 1] - p[0, 1], p[2, 2] - p[0, 2]
    hx = dy * e2z - dz * e2y
    hy = dz * e2x - dx * e2z
    hz = dx * e2y - dy * e2x
    a = e1x * hx + e1y * hy + e1z * hz
    if a == 0.0:
        return 0
    f = 1.0 / a
    sx, sy, sz = px - p[0, 0], py - p[0, 1], pz - p[0, 2]
    u = f * (sx * hx + sy * hy + sz * hz)
    if u < 0.0 or u > 1.0:
        return 0
    qx = sy * e1z - sz * e1y
    qy = sz * e1x - sx * e1z
    qz = sx * e1y - sy * e1x
    v = f * (dx * qx + dy * qy + dz * qz)
    if v < 0.0 or u + v > 1.0:
        return 0
    t = f * (e2x * qx + e2y * qy + e2z * qz)
    return 1 if t > 0.0 else 0


@njit(**_JIT)
def _ray_crossings(px, py, pz, dx, dy, dz, verts):
    """Number of triangles crossed by the ray p + t d, t > 0."""
    count = 0
    for l in range(verts.shape[0]):
        count += ray_hit(px, py, pz, dx, dy, dz, verts, l)
    return count


@njit(parallel=True, **_JIT)
def ray_parity_inside(points, verts, directions):
    """Inside test (n,) bool for a closed mesh: majority over rays in ``directions (k, 3)`` (k odd).

    Each ray counts crossings (odd = inside); several generic directions make a hit exactly on an
    edge or vertex, which can miscount one ray, harmless.
    """
    n = points.shape[0]
    k = directions.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in prange(n):
        votes = 0
        for r in range(k):
            c = _ray_crossings(points[i, 0], points[i, 1], points[i, 2], directions[r, 0],
                               directions[r, 1], directions[r, 2], verts)
            votes += c & 1
        out[i] = 2 * votes > k
    return out


@njit(parallel=True, fastmath=True, **_JIT)
def point_charge_field_jacobian(targets, cx, cy, cz, q):
    """Potential (n,), field (n, 3) and dE_i/dx_j (n, 3, 3) of point charges ``q`` at (cx, cy, cz)
    (float32 arrays): dE/dx = sum q (I / r^3 - 3 r r^T / r^5). For targets far from every triangle."""
    n = targets.shape[0]
    phi = np.zeros(n)
    field = np.zeros((n, 3))
    jac = np.zeros((n, 3, 3))
    for m in prange(n):
        x, y, z = targets[m, 0], targets[m, 1], targets[m, 2]
        sp = 0.0
        e0 = e1 = e2 = 0.0
        j00 = j01 = j02 = j11 = j12 = j22 = 0.0
        for l in range(q.shape[0]):
            dx = x - cx[l]
            dy = y - cy[l]
            dz = z - cz[l]
            r2 = dx * dx + dy * dy + dz * dz + POINT_CHARGE_SOFTENING
            inv = 1.0 / math.sqrt(r2)
            qi = q[l] * inv
            qi3 = qi * inv * inv
            qi5 = 3.0 * qi3 * inv * inv
            sp += qi
            e0 += qi3 * dx
            e1 += qi3 * dy
            e2 += qi3 * dz
            j00 += qi3 - qi5 * dx * dx
            j11 += qi3 - qi5 * dy * dy
            j22 += qi3 - qi5 * dz * dz
            j01 -= qi5 * dx * dy
            j02 -= qi5 * dx * dz
            j12 -= qi5 * dy * dz
        phi[m] = sp
        field[m, 0], field[m, 1], field[m, 2] = e0, e1, e2
        jac[m, 0, 0], jac[m, 1, 1], jac[m, 2, 2] = j00, j11, j22
        jac[m, 0, 1] = jac[m, 1, 0] = j01
        jac[m, 0, 2] = jac[m, 2, 0] = j02
        jac[m, 1, 2] = jac[m, 2, 1] = j12
    return phi, field, jac
