"""Stability margins of the baseline's sampled loops, linearised at hover.

Each axis is broken at its plant input (the angular acceleration ``u`` of
that axis for x, y and yaw — the horizontal axes through their tilt —, the
vertical acceleration for z), with the rotors a first-order lag of time
constant ``time_constant`` and ``delay_steps`` control periods of
computation delay. Plant: ZOH discretisation of the integrator chain
(``θ̈ = u``, ``ẍ = −g θ`` for x; ``φ̈ = u``, ``ÿ = g φ`` for y; ``z̈ = u``;
``ψ̈ = u``). Controller: the same gains, filters and integrators as
:class:`Baseline` (small angles, no saturation), as transfer functions in
``z = e^{jωT}``. The loop gain is ``L = −C(z) P(z) z^{−d}``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .gains import BaselineGains, Vec

AXES = ("x", "y", "z", "yaw")


@dataclass(frozen=True)
class Margins:
    """One axis: gain margin (dB, at phase crossovers above the last gain
    crossover; ``inf`` if none), phase margin (deg, at the lowest), delay
    margin (s, the smallest ``PM_i / ω_i`` over gain crossovers) and the
    gain-crossover frequency (rad/s)."""

    gain_db: float
    phase_deg: float
    delay_s: float
    crossover: float


def _plant(dt: float, tau: float, n_int: int, out_gain: Vec) -> tuple[Vec, Vec, Vec]:
    """ZOH discretisation of ``u → lag → n_int integrators``; outputs the integrator
    states from the last (position) to the first (rate), each times ``out_gain``."""
    from scipy.signal import cont2discrete  # scipy is imported on first use

    lag = tau > 0.0
    n = n_int + int(lag)
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    # states: [lagged u (if any), s1 = ∫u, s2 = ∫s1, ...]
    first = 1 if lag else 0
    if lag:
        a[0, 0] = -1.0 / tau
        b[0, 0] = 1.0 / tau
        a[1, 0] = 1.0
    else:
        b[0, 0] = 1.0
    for i in range(first + 1, n):
        a[i, i - 1] = 1.0
    c = np.zeros((n_int, n))
    for k in range(n_int):  # output k: integrator n_int - k (position first)
        c[k, n - 1 - k] = out_gain[k]
    ad, bd, cd, _, _ = cont2discrete((a, b, c, np.zeros((n_int, 1))), dt, method="zoh")
    return np.asarray(ad), np.asarray(bd), np.asarray(cd)


def _response(ad: Vec, bd: Vec, cd: Vec, z: complex) -> Vec:
    n = ad.shape[0]
    out: Vec = cd @ np.linalg.solve(z * np.eye(n) - ad, bd)[:, 0]
    return out


def _wrap(a: Vec | float) -> Any:
    """Angle(s) wrapped into (−π, π]."""
    return -((-np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi)


def _alpha(dt: float, fc: float) -> float:
    return 1.0 if fc <= 0.0 else dt / (dt + 1.0 / (2.0 * math.pi * fc))


def _lp2(dt: float, fc: float, zi: complex) -> complex:
    if fc <= 0.0:
        return 1.0
    ohm = math.tan(math.pi * fc * dt)
    c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
    b0 = ohm * ohm / c
    a1 = 2.0 * (ohm * ohm - 1.0) / c
    a2 = (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c
    return b0 * (1.0 + 2.0 * zi + zi * zi) / (1.0 + a1 * zi + a2 * zi * zi)


def loop_gain(
    gains: BaselineGains,
    axis: str,
    omega: Vec,
    dt: float = 0.001,
    gravity: float = 9.81,
    time_constant: float = 0.0,
    delay_steps: int = 1,
) -> Vec:
    """``L(e^{jωT})`` of ``axis`` (one of :data:`AXES`) at the frequencies ``omega`` (rad/s)."""
    g = gains
    if axis not in AXES:
        raise ValueError(f"axis: must be one of {AXES}, got {axis!r}")
    horizontal = axis in ("x", "y")
    if horizontal:
        sign = -1.0 if axis == "x" else 1.0  # ẍ = −g θ, ÿ = +g φ
        plant = _plant(dt, time_constant, 4, np.array([sign * gravity, sign * gravity, 1, 1]))
        kp, kv, ki, kd = g.MPC_XY_P, g.MPC_XY_VEL_P_ACC, g.MPC_XY_VEL_I_ACC, g.MPC_XY_VEL_D_ACC
        k_att = g.MC_PITCH_P if axis == "x" else g.MC_ROLL_P
        pre = "MC_PITCHRATE" if axis == "x" else "MC_ROLLRATE"
    elif axis == "z":
        plant = _plant(dt, time_constant, 2, np.ones(2))
        kp, kv, ki, kd = g.MPC_Z_P, g.MPC_Z_VEL_P_ACC, g.MPC_Z_VEL_I_ACC, g.MPC_Z_VEL_D_ACC
    else:
        plant = _plant(dt, time_constant, 2, np.ones(2))
        k_att, pre = g.MC_YAW_P, "MC_YAWRATE"
    a_v, a_g, a_y = (
        _alpha(dt, g.MPC_VELD_LP),
        _alpha(dt, g.IMU_DGYRO_CUTOFF),
        _alpha(dt, g.MC_YAW_TQ_CUTOFF),
    )
    out = np.empty(len(omega), dtype=complex)
    for i, w in enumerate(omega):
        z = complex(math.cos(w * dt), math.sin(w * dt))
        zi = 1.0 / z
        integ = dt * zi / (1.0 - zi)  # the integrators use the state before the update
        p = _response(*plant, z)
        if axis != "z":
            gr = getattr(g, f"{pre}_P") + getattr(g, f"{pre}_I") * integ
            kff, kdr = getattr(g, f"{pre}_FF"), getattr(g, f"{pre}_D")
            d_g = a_g * (1.0 - zi) / dt / (1.0 - (1.0 - a_g) * zi)
            c_rate = -gr * _lp2(dt, g.IMU_GYRO_CUTOFF, zi) - kdr * d_g
            to_u = gr + kff  # u per unit rate set point
        if horizontal or axis == "z":
            gv = kv + ki * integ
            d_v = a_v * (1.0 - zi) / dt / (1.0 - (1.0 - a_v) * zi)
            acc_pos, acc_vel = -gv * kp, -(gv + kd * d_v)  # a_sp per unit position, velocity
        if horizontal:
            tilt = -sign / gravity  # θ_sp = −a_x/g, φ_sp = +a_y/g
            c = np.array(
                [
                    to_u * k_att * tilt * acc_pos,
                    to_u * k_att * tilt * acc_vel,
                    -to_u * k_att,
                    c_rate,
                ]
            )
        elif axis == "z":
            c = np.array([acc_pos, acc_vel])
        else:
            lpf = a_y / (1.0 - (1.0 - a_y) * zi)
            c = lpf * np.array([-to_u * k_att, c_rate])
        out[i] = -(c @ p) * zi**delay_steps
    return out


def margins(
    gains: BaselineGains,
    dt: float = 0.001,
    gravity: float = 9.81,
    time_constant: float = 0.0,
    delay_steps: int = 1,
    n_freq: int = 4000,
) -> dict[str, Margins]:
    """:class:`Margins` of every axis (module docstring), from a log grid of
    ``n_freq`` frequencies between 10⁻³ rad/s and the Nyquist frequency."""
    omega = np.logspace(-3.0, math.log10(math.pi / dt * 0.999), n_freq)
    result: dict[str, Margins] = {}
    for axis in AXES:
        lg = loop_gain(gains, axis, omega, dt, gravity, time_constant, delay_steps)
        mag = np.abs(lg)
        ph = np.unwrap(np.angle(lg))
        above = mag >= 1.0
        cross = [int(k) for k in np.nonzero(above[:-1] != above[1:])[0]]
        pms, dms, wcs = [], [], []
        for k in cross:
            f = (0.0 - math.log(mag[k])) / (math.log(mag[k + 1]) - math.log(mag[k]))
            wc = math.exp(math.log(omega[k]) + f * (math.log(omega[k + 1]) - math.log(omega[k])))
            phase = ph[k] + f * (ph[k + 1] - ph[k])
            pm = math.degrees(_wrap(phase + math.pi))  # PM = 180° + ∠L, in (−180°, 180°]
            pms.append(pm)
            wcs.append(wc)
            dms.append(math.radians(pm) / wc if pm > 0.0 else 0.0)
        if not pms:
            result[axis] = Margins(math.inf, math.inf, math.inf, math.nan)
            continue
        last = cross[-1]
        gm = math.inf
        wrapped = _wrap(ph + math.pi)  # 0 where ∠L = −180°
        for j in range(last, len(omega) - 1):
            if wrapped[j] * wrapped[j + 1] < 0.0 and abs(wrapped[j] - wrapped[j + 1]) < math.pi:
                gm = min(gm, -20.0 * math.log10(max(float(mag[j]), 1e-300)))
        result[axis] = Margins(gm, min(pms), min(dms), wcs[int(np.argmin(pms))])
    return result
