"""Small maths of the baseline: quaternions, PX4's filters, ``constrainXY``.

Quaternions are Hamilton ``(w, x, y, z)`` rotating Σ_B vectors into NED
(docs/derivations.md#frames), as PX4's ``matrix::Quatf``.
"""

from __future__ import annotations

import math

import numpy as np

from .gains import Vec


# ---- quaternions (w, x, y, z), Hamilton, body -> NED ------------------------
def quat_mul(p: Vec, q: Vec) -> Vec:
    """Hamilton product ``p ⊗ q``."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


def quat_inv(q: Vec) -> Vec:
    """Inverse of a unit quaternion."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_from_dcm(r: Vec) -> Vec:
    """Unit quaternion of a rotation matrix (Shepperd's method, ``w ≥ 0``)."""
    tr = float(r[0, 0] + r[1, 1] + r[2, 2])
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        q = np.array(
            [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
        )
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2.0
        q = np.array(
            [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
        )
    elif r[1, 1] > r[2, 2]:
        s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2.0
        q = np.array(
            [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
        )
    else:
        s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2.0
        q = np.array(
            [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
        )
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q


def quat_between(src: Vec, dst: Vec) -> Vec:
    """Shortest rotation taking unit vector ``src`` to ``dst`` (PX4's ``Quatf(src, dst)``)."""
    cr = np.cross(src, dst)
    dt = float(src @ dst)
    if float(np.linalg.norm(cr)) < 1e-5 and dt < 0.0:
        a = np.abs(src)
        axis = np.zeros(3)
        axis[int(np.argmin(a))] = 1.0
        q = np.concatenate([[0.0], np.cross(src, axis)])
    else:
        q = np.concatenate([[dt + math.sqrt(float(src @ src) * float(dst @ dst))], cr])
    out: Vec = q / np.linalg.norm(q)
    return out


def euler_of(r: Vec) -> Vec:
    """Z-Y-X Euler angles (roll, pitch, yaw) of ``R = Rz Ry Rx``."""
    return np.array(
        [
            math.atan2(r[2, 1], r[2, 2]),
            -math.asin(max(-1.0, min(1.0, r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]),
        ]
    )


# ---- filters as PX4 runs them ----------------------------------------------
class LowPass2p:
    """PX4's LowPassFilter2p: 2nd-order Butterworth, bilinear with pre-warping; off at fc <= 0."""

    def __init__(self, fs: float, fc: float):
        self.on = fc > 0.0
        if not self.on:
            return
        if fc >= 0.5 * fs:
            raise ValueError(f"IMU_GYRO_CUTOFF: {fc} Hz is at or above the Nyquist frequency")
        ohm = math.tan(math.pi * fc / fs)
        c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
        self.b0 = ohm * ohm / c
        self.b1 = 2.0 * self.b0
        self.b2 = self.b0
        self.a1 = 2.0 * (ohm * ohm - 1.0) / c
        self.a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
        self.d1 = np.zeros(3)
        self.d2 = np.zeros(3)

    def reset(self, x: Vec) -> Vec:
        if self.on:
            self.d1 = x / (self.b0 + self.b1 + self.b2)
            self.d2 = self.d1.copy()
        return x.copy()

    def __call__(self, x: Vec) -> Vec:
        if not self.on:
            return x.copy()
        d0 = x - self.d1 * self.a1 - self.d2 * self.a2
        y: Vec = d0 * self.b0 + self.d1 * self.b1 + self.d2 * self.b2
        self.d2, self.d1 = self.d1, d0
        return y


def alpha(dt: float, fc: float) -> float:
    """PX4's AlphaFilter (first order): ``y += α (x − y)``, ``α = dt / (dt + 1/(2π fc))``."""
    return 1.0 if fc <= 0.0 else dt / (dt + 1.0 / (2.0 * math.pi * fc))


def constrain_xy(v0: Vec, v1: Vec, vmax: float) -> Vec:
    """PX4's ``ControlMath::constrainXY``: ``v0 + v1`` limited to ``vmax``, ``v0`` first."""
    s = v0 + v1
    if float(np.linalg.norm(s)) <= vmax:
        return s
    n0 = float(np.linalg.norm(v0))
    if n0 >= vmax or float(np.linalg.norm(v1 - v0)) < 1e-3:
        return v0 / n0 * vmax if n0 > 0.0 else np.zeros(2)
    n1 = float(np.linalg.norm(v1))
    if n0 < 1e-3:
        return v1 / n1 * vmax
    u1 = v1 / n1
    m = float(u1 @ v0)
    c = float(v0 @ v0) - vmax * vmax
    out: Vec = v0 + u1 * (-m + math.sqrt(m * m - c))
    return out


def quat_dcm_z(q: Vec) -> Vec:
    """Third column of the rotation matrix of unit quaternion ``q``."""
    w, x, y, z = q
    return np.array([2.0 * (w * y + x * z), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z])
