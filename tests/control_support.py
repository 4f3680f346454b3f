"""Shared helpers of the controller tests: number strategies, a PD gain in
the eq32 layout and the Euler-rate matrix T(Φ) with its derivative, written
from the equations (docs/derivations.md#eq28), not from the Rust code."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st


def finite(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def vec(lo, hi, n=3):
    return st.lists(finite(lo, hi), min_size=n, max_size=n).map(np.array)


def pd_gains(kp=4.0, kd=4.0, ka=60.0, kw=15.0) -> np.ndarray:
    """A simple per-axis PD gain in the layout of eq32: rows (ν1, ν2), columns
    (e_p, e_v, e_Φ, e_Φ̇), u = K x with e = actual − desired."""
    k = np.zeros((6, 12))
    k[0:3, 0:3] = -kp * np.eye(3)
    k[0:3, 3:6] = -kd * np.eye(3)
    k[3:6, 6:9] = -ka * np.eye(3)
    k[3:6, 9:12] = -kw * np.eye(3)
    return k


def euler_rate_matrix(e) -> np.ndarray:
    """T(Φ) with Φ̇ = T ω (Z-Y-X Euler angles)."""
    phi, theta, _ = e
    sf, cf, ct, tt = math.sin(phi), math.cos(phi), math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def euler_rate_matrix_dot(e, ed) -> np.ndarray:
    """dT/dt along Φ̇ = ed, differentiated by hand."""
    phi, theta, _ = e
    fd, td = ed[0], ed[1]
    sf, cf = math.sin(phi), math.cos(phi)
    ct, st_ = math.cos(theta), math.sin(theta)
    tt, sec = st_ / ct, 1.0 / ct
    return np.array(
        [
            [0.0, cf * fd * tt + sf * sec**2 * td, -sf * fd * tt + cf * sec**2 * td],
            [0.0, -sf * fd, -cf * fd],
            [0.0, cf * fd * sec + sf * sec * tt * td, -sf * fd * sec + cf * sec * tt * td],
        ]
    )
