"""Compiled batched forward kinematics: link poses, attached points and their Jacobians.

Per configuration one pass over the joints in topological order
composes the link poses; each point's Jacobian then sums over the moving joints that move its link
(``anc_start``/``anc_items``, CSR), each column added into its actuated column with its coupling
multiplier (couplings are one master per joint, so the coupling matrix is never formed).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["KIND_FIXED", "KIND_PRISMATIC", "KIND_REVOLUTE", "fk_points", "fk_poses"]

KIND_FIXED = 0
KIND_REVOLUTE = 1
KIND_PRISMATIC = 2

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_JIT)
def _poses_one(qj, parent, child, origin, kind, axis, mj, poses):
    """Fill ``poses (n_links, 4, 4)`` for one configuration of the moving joints ``qj``."""
    for a in range(4):
        for b in range(4):
            poses[0, a, b] = 1.0 if a == b else 0.0
    frame = np.empty((4, 4))
    motion = np.empty((4, 4))
    for s in range(parent.shape[0]):
        p = poses[parent[s]]
        o = origin[s]
        for a in range(4):
            for b in range(4):
                acc = 0.0
                for c in range(4):
                    acc += p[a, c] * o[c, b]
                frame[a, b] = acc
        c_ = child[s]
        if kind[s] == KIND_FIXED or mj[s] < 0:
            poses[c_] = frame
            continue
        for a in range(4):
            for b in range(4):
                motion[a, b] = 1.0 if a == b else 0.0
        x, y, z = axis[s, 0], axis[s, 1], axis[s, 2]
        q = qj[mj[s]]
        if kind[s] == KIND_PRISMATIC:
            motion[0, 3] = x * q
            motion[1, 3] = y * q
            motion[2, 3] = z * q
        else:
            cq = math.cos(q)
            sq = math.sin(q)
            t = 1.0 - cq
            motion[0, 0] = t * x * x + cq
            motion[0, 1] = t * x * y - sq * z
            motion[0, 2] = t * x * z + sq * y
            motion[1, 0] = t * x * y + sq * z
            motion[1, 1] = t * y * y + cq
            motion[1, 2] = t * y * z - sq * x
            motion[2, 0] = t * x * z - sq * y
            motion[2, 1] = t * y * z + sq * x
            motion[2, 2] = t * z * z + cq
        for a in range(4):
            for b in range(4):
                acc = 0.0
                for c in range(4):
                    acc += frame[a, c] * motion[c, b]
                poses[c_, a, b] = acc


# Serial on purpose: a batch of ~100 configurations takes ~1 ms on one core, while a parallel region on
# a loaded 2-core machine waits for a descheduled thread (measured 31 ms at load 5.6 against 1.3 ms).
@njit(**_JIT)
def fk_points(qa, coupling_col, coupling_mult, coupling_off, parent, child, origin, kind, axis, mj,
              jparent, jorigin, jaxis, jprismatic, links, offsets, anc_start, anc_items, want_jac):
    """Positions (K, M, 3) and Jacobians (K, M, 3, n) of points ``offsets (M, 3)`` on ``links (M,)``.

    ``qa (K, n)`` actuated joints; moving joint j has value ``coupling_mult[j] * qa[coupling_col[j]] +
    coupling_off[j]``. ``parent, child, origin, kind, axis, mj`` describe every joint step in
    topological order (``mj`` its moving-joint index or -1); ``jparent, jorigin, jaxis, jprismatic``
    the moving joints' parent links, origins and axes.
    """
    k_n = qa.shape[0]
    n = qa.shape[1]
    nl = 1 + parent.shape[0]
    nj = coupling_col.shape[0]
    m_n = links.shape[0]
    pos = np.empty((k_n, m_n, 3))
    jac = np.zeros((k_n, m_n, 3, n)) if want_jac else np.zeros((0, m_n, 3, n))
    for k in range(k_n):
        qj = np.empty(nj)
        for j in range(nj):
            qj[j] = coupling_mult[j] * qa[k, coupling_col[j]] + coupling_off[j]
        poses = np.empty((nl, 4, 4))
        _poses_one(qj, parent, child, origin, kind, axis, mj, poses)
        waxis = np.empty((nj, 3))
        worig = np.empty((nj, 3))
        if want_jac:
            for j in range(nj):
                p = poses[jparent[j]]
                o = jorigin[j]
                for a in range(3):
                    worig[j, a] = p[a, 0] * o[0, 3] + p[a, 1] * o[1, 3] + p[a, 2] * o[2, 3] + p[a, 3]
                    acc = 0.0
                    for c in range(3):
                        r = p[a, 0] * o[0, c] + p[a, 1] * o[1, c] + p[a, 2] * o[2, c]
                        acc += r * jaxis[j, c]
                    waxis[j, a] = acc
        for m in range(m_n):
            t = poses[links[m]]
            ox, oy, oz = offsets[m, 0], offsets[m, 1], offsets[m, 2]
            px = t[0, 0] * ox + t[0, 1] * oy + t[0, 2] * oz + t[0, 3]
            py = t[1, 0] * ox + t[1, 1] * oy + t[1, 2] * oz + t[1, 3]
            pz = t[2, 0] * ox + t[2, 1] * oy + t[2, 2] * oz + t[2, 3]
            pos[k, m, 0] = px
            pos[k, m, 1] = py
            pos[k, m, 2] = pz
            if not want_jac:
                continue
            for s in range(anc_start[links[m]], anc_start[links[m] + 1]):
                j = anc_items[s]
                ax, ay, az = waxis[j, 0], waxis[j, 1], waxis[j, 2]
                if jprismatic[j]:
                    cx, cy, cz = ax, ay, az
                else:
                    rx, ry, rz = px - worig[j, 0], py - worig[j, 1], pz - worig[j, 2]
                    cx = ay * rz - az * ry
                    cy = az * rx - ax * rz
                    cz = ax * ry - ay * rx
                col = coupling_col[j]
                mult = coupling_mult[j]
                jac[k, m, 0, col] += mult * cx
                jac[k, m, 1, col] += mult * cy
                jac[k, m, 2, col] += mult * cz
    return pos, jac


@njit(**_JIT)
def fk_poses(qa, coupling_col, coupling_mult, coupling_off, parent, child, origin, kind, axis, mj):
    """Link poses (K, n_links, 4, 4) for actuated joints ``qa (K, n)`` (arguments as :func:`fk_points`)."""
    k_n = qa.shape[0]
    nl = 1 + parent.shape[0]
    nj = coupling_col.shape[0]
    out = np.empty((k_n, nl, 4, 4))
    qj = np.empty(nj)
    for k in range(k_n):
        for j in range(nj):
            qj[j] = coupling_mult[j] * qa[k, coupling_col[j]] + coupling_off[j]
        _poses_one(qj, parent, child, origin, kind, axis, mj, out[k])
    return out
