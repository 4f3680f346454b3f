"""A simple hover PID (plain Python, not the project's controller).

It holds the vehicle near a set point while the arm moves in the disturbance
experiment, so that the "measured" disturbance comes from a vehicle in
hover; the estimator under test never sees its internals.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._checks import FloatArray, cross, vec
from .rotors import allocate
from .sensors import PlantState


class HoverController:
    """PID on position and Euler attitude with gravity feed-forward.

    Outer loop: ``a = −k_p e_p − k_d v − k_i ∫e_p``; thrust vector
    ``f = m_s (g e3 − a)`` (NED, N) gives ``F_t = ‖f‖`` and the desired roll and
    pitch (docs/derivations.md#eq27) with the tilt limited to ``max_tilt``.
    Inner loop: ``τ = I_b (−k_pa e_Φ − k_da ω − k_ia ∫e_Φ) + ω × I_b ω − tau_ff``
    (Σ_B, N m).  Allocation by :func:`aerman.sim.allocate` (yaw desaturated
    first).  The integral terms take up the static moment of an offset arm.
    """

    def __init__(
        self,
        model: Any,
        position: Any = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        dt: float = 0.001,
        pos_frequency: float = 2.0,
        att_frequency: float = 15.0,
        damping: float = 0.9,
        pos_integral: float = 0.5,
        att_integral: float = 2.0,
        max_tilt: float = math.radians(30.0),
    ):
        self.model = model
        self.position = vec(position, 3, "position")
        self.yaw = float(yaw)
        self.dt = float(dt)
        wp, wa = float(pos_frequency), float(att_frequency)
        self.kp, self.kd, self.ki = wp * wp, 2.0 * damping * wp, float(pos_integral)
        self.kpa, self.kda, self.kia = wa * wa, 2.0 * damping * wa, float(att_integral)
        self.max_tilt = float(max_tilt)
        self.saturated = False
        self.reset()

    def reset(self) -> None:
        """Clear the integrators."""
        self._ip = np.zeros(3)
        self._ia = np.zeros(3)

    def __call__(self, state: PlantState, force_ff: Any = None, tau_ff: Any = None) -> FloatArray:
        """Rotor speeds (rad/s) for the measured ``state``; ``force_ff`` (NED, N) is
        subtracted from the thrust vector and ``tau_ff`` (Σ_B, N m) from the
        torque (pass F̂_dis, τ̂_dis to compensate)."""
        m = self.model
        ms, g = m.mass_total, m.gravity
        e_p = state.position - self.position
        self._ip += e_p * self.dt
        a = -self.kp * e_p - self.kd * state.velocity - self.ki * self._ip
        f = ms * (np.array([0.0, 0.0, g]) - a)
        if force_ff is not None:
            f = f - vec(force_ff, 3, "force_ff")
        # tilt limit: keep the vertical component, shrink the horizontal one
        horiz = math.hypot(f[0], f[1])
        lim = max(f[2], 0.1 * ms * g) * math.tan(self.max_tilt)
        if horiz > lim:
            f[:2] *= lim / horiz
        f[2] = max(f[2], 0.1 * ms * g)
        ft = float(np.linalg.norm(f))
        b = f / ft
        sy, cy = math.sin(self.yaw), math.cos(self.yaw)
        phi_d = math.asin(max(-1.0, min(1.0, b[0] * sy - b[1] * cy)))
        theta_d = math.atan2(b[0] * cy + b[1] * sy, b[2])
        e_a = state.euler - np.array([phi_d, theta_d, self.yaw])
        e_a = (e_a + math.pi) % (2.0 * math.pi) - math.pi
        self._ia += e_a * self.dt
        w = state.body_rate
        I_b = m.uav_inertia
        tau = I_b @ (-self.kpa * e_a - self.kda * w - self.kia * self._ia) + cross(w, I_b @ w)
        if tau_ff is not None:
            tau = tau - vec(tau_ff, 3, "tau_ff")
        speeds, self.saturated = allocate(m, ft, tau)
        return speeds
