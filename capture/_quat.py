"""Quaternion helpers of the capture readers, vectorised over a leading axis.

Every quaternion is ``(..., 4)`` in the order **w, x, y, z** (scalar first, the Polhemus order) and
rotates vectors from the sensor frame into the source (tracker) frame: ``v_source = q v_sensor q*``.
Euler angles are the Polhemus azimuth, elevation, roll in degrees: an intrinsic Z-Y'-X'' sequence,
``R = Rz(azimuth) Ry(elevation) Rx(roll)`` (scipy's ``Rotation.from_euler("ZYX", ...)``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["continuous", "euler_to_quat", "normalize", "quat_to_euler", "slerp"]

#: Below this angle [rad] between the two ends, :func:`slerp` blends linearly and renormalises
#: (sin(omega) ~ omega loses precision; the chord and the arc agree to omega^3 there).
SLERP_LINEAR_BELOW_RAD = 1e-6


def normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)``; a zero or non-finite quaternion becomes NaN."""
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = q / n
    out[~np.isfinite(out).all(axis=-1) | (n[..., 0] == 0)] = np.nan
    return out


def euler_to_quat(euler_deg: np.ndarray) -> np.ndarray:
    """Azimuth, elevation, roll ``(..., 3)`` [deg] (Z-Y-X, azimuth first) to quaternions ``(..., 4)`` wxyz."""
    e = np.radians(np.asarray(euler_deg, dtype=np.float64)) * 0.5
    cz, sz = np.cos(e[..., 0]), np.sin(e[..., 0])
    cy, sy = np.cos(e[..., 1]), np.sin(e[..., 1])
    cx, sx = np.cos(e[..., 2]), np.sin(e[..., 2])
    # qz(az) * qy(el) * qx(roll), expanded.
    w = cz * cy * cx + sz * sy * sx
    x = cz * cy * sx - sz * sy * cx
    y = cz * sy * cx + sz * cy * sx
    z = sz * cy * cx - cz * sy * sx
    return np.stack([w, x, y, z], axis=-1)


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` wxyz (any norm) to azimuth, elevation, roll ``(..., 3)`` [deg].

    Azimuth and roll in [-180, 180], elevation in [-90, 90]. At gimbal lock (elevation +-90) the
    split between azimuth and roll is arbitrary: roll is set to 0.
    """
    q = normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    # Rotation matrix entries of R = Rz Ry Rx: R20 = -sin(el), R21 = cos(el) sin(roll), R22 = cos(el) cos(roll),
    # R10 = cos(el) sin(az), R00 = cos(el) cos(az).
    r20 = 2.0 * (x * z - w * y)
    r21 = 2.0 * (y * z + w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    r10 = 2.0 * (x * y + w * z)
    r00 = 1.0 - 2.0 * (y * y + z * z)
    el = np.arcsin(np.clip(-r20, -1.0, 1.0))
    cos_el = np.hypot(r00, r10)
    az = np.arctan2(r10, r00)
    roll = np.arctan2(r21, r22)
    lock = cos_el < 1e-9
    if np.any(lock):
        # R01 = sin(el) sin(roll) cos(az) - cos(roll) sin(az); with roll = 0: -sin(az); R11 = cos(az).
        r01 = 2.0 * (x * y - w * z)
        r11 = 1.0 - 2.0 * (x * x + z * z)
        az = np.where(lock, np.arctan2(-r01, r11), az)
        roll = np.where(lock, 0.0, roll)
    return np.degrees(np.stack([az, el, roll], axis=-1))


def continuous(q: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Signs flipped along axis 0 so that consecutive valid quaternions ``(F, 4)`` lie in one hemisphere.

    The first valid quaternion gets ``w >= 0``; each later valid one the sign that makes its dot
    product with the previous valid one non-negative (``q`` and ``-q`` are the same rotation).
    Invalid rows are left as they are.
    """
    q = np.array(q, dtype=np.float64)
    idx = np.flatnonzero(np.ones(len(q), bool) if valid is None else valid)
    if idx.size == 0:
        return q
    qv = q[idx]
    dots = np.einsum("ij,ij->i", qv[1:], qv[:-1])
    signs = np.concatenate([[1.0 if qv[0, 0] >= 0 else -1.0], np.where(dots < 0, -1.0, 1.0)])
    q[idx] = qv * np.cumprod(signs)[:, None]
    return q


def slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation ``(..., 4)`` from unit ``q0`` (u = 0) to unit ``q1`` (u = 1).

    Takes the shorter arc (``q1`` is negated where ``q0 . q1 < 0``); the result is unit.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    d = np.einsum("...i,...i->...", q0, q1)[..., None]
    q1 = np.where(d < 0, -q1, q1)
    d = np.abs(d)
    omega = np.arccos(np.clip(d, -1.0, 1.0))
    s = np.sin(omega)
    small = omega < SLERP_LINEAR_BELOW_RAD
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(small, 1.0 - u, np.sin((1.0 - u) * omega) / s)
        b = np.where(small, u, np.sin(u * omega) / s)
    return normalize(a * q0 + b * q1)
