"""Attitude conventions of the simulator: Z-Y-X Euler angles and quaternions.

The rotation is the core's (:func:`aerman._core.rotation_zyx`,
docs/derivations.md#frames); MuJoCo turns matrices into quaternions.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from .. import _core
from ._checks import FloatArray, vec


def rotation_zyx(euler: Any) -> FloatArray:
    """eq18: ``R = Rz(ψ) Ry(θ) Rx(φ)`` for ``euler = (φ, θ, ψ)`` (the core's)."""
    return np.asarray(_core.rotation_zyx(vec(euler, 3, "euler")), dtype=float)


def euler_zyx(rot: Any) -> FloatArray:
    """(φ, θ, ψ) of ``R = Rz(ψ) Ry(θ) Rx(φ)`` (rad)."""
    r = np.asarray(rot, dtype=float)
    return np.array(
        [
            math.atan2(r[2, 1], r[2, 2]),
            math.asin(max(-1.0, min(1.0, -r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]),
        ]
    )


def quaternion(rot: Any) -> FloatArray:
    """(w, x, y, z) of a rotation matrix (MuJoCo's ``mju_mat2Quat``)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot, dtype=float).ravel())
    return q
