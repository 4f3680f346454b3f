"""The rotors in the simulator: rotor speeds ↔ (F_t, τ), the geometry from the core.

The rotor geometry is the core's (:func:`aerman._core.effectiveness`,
:func:`aerman._core.rotor_geometry`; eq22's hexarotor, docs/derivations.md#eq22,
or the rotor entries, docs/platforms.md#rotors); nothing here re-types it.
:func:`allocate` is the hover PID's own allocator (minimum-norm inverse, yaw
scaled down first), separate from the project's ``aerman.allocate``.
:func:`rotor_dynamics` and :func:`lag_step` are the plant's rotor lag
(docs/plant.md#rotor-dynamics).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .. import _core
from ._checks import FloatArray, vec


def allocation_matrix(model: Any) -> FloatArray:
    """The 4×n effectiveness matrix ``A``: ``(F_t, τx, τy, τz) = A (ω_1², …, ω_n²)``
    (N, N m; the core's, eq22 for the hexarotor)."""
    return np.asarray(_core.effectiveness(model), dtype=float)


def thrust_coeffs(model: Any) -> FloatArray:
    """Each rotor's ``c_T`` (N/(rad/s)², (n,)): the force ``c_T ω²`` along its axis."""
    return np.asarray(_core.rotor_geometry(model)["thrust_coeff"], dtype=float)


#: eq22: ``rotor_wrench(model, speeds) -> (F_t, τ)``, thrust (N, along −z_B) and
#: body torque (Σ_B, N m): the core's function.
rotor_wrench = _core.rotor_wrench


_PINV: dict[int, tuple[object, FloatArray]] = {}


def _pinv(model: Any) -> FloatArray:
    """eq22's minimum-norm right inverse ``Aᵀ (A Aᵀ)⁻¹`` (6×4), cached per model."""
    hit = _PINV.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    a = allocation_matrix(model)
    pinv = np.asarray(np.linalg.solve(a @ a.T, a).T, dtype=float)  # (A Aᵀ)⁻¹ A, transposed
    _PINV[id(model)] = (model, pinv)
    return pinv


def hover_rotor_speeds(model: Any) -> FloatArray:
    """Rotor speeds whose thrust carries ``m_s g`` with zero torque (rad/s, (n,)):
    equal speeds for the eq22 hexarotor, the core's allocation for a general
    geometry."""
    r = model.rotors
    if not getattr(r, "rotor", ()):
        w = math.sqrt(model.mass_total * model.gravity / (6.0 * r.thrust_coeff))
        return np.full(6, w)
    speeds, _ = _core.allocate(model, model.mass_total * model.gravity, np.zeros(3))
    return np.asarray(speeds, dtype=float)


def allocate(model: Any, thrust: float, torque: Any) -> tuple[FloatArray, bool]:
    """Rotor speeds (rad/s) for a demanded ``(F_t, τ)`` by eq22's minimum-norm inverse.

    Within ``[min_speed, max_speed]``: when the exact solution does not fit,
    the yaw torque is scaled down first (the hex-rotor's yaw authority is
    small), then whatever is still out of range is clipped.
    Returns ``(speeds, saturated)``.
    """
    r = model.rotors
    tau = vec(torque, 3, "torque")
    if not math.isfinite(thrust):
        raise ValueError(f"thrust: must be finite, got {thrust!r}")
    pinv = _pinv(model)
    lo, hi = r.min_speed**2, r.max_speed**2
    base = pinv[:, 0] * thrust + pinv[:, 1] * tau[0] + pinv[:, 2] * tau[1]
    yaw_dir = pinv[:, 3]
    w2 = base + tau[2] * yaw_dir
    saturated = bool(np.any(w2 < lo) or np.any(w2 > hi))
    if saturated and np.all(base >= lo) and np.all(base <= hi):
        # largest k in [0, 1] with base + k τz yaw_dir inside the box
        step = tau[2] * yaw_dir
        k = 1.0
        for b, s in zip(base, step, strict=True):
            if s > 0.0:
                k = min(k, (hi - b) / s)
            elif s < 0.0:
                k = min(k, (lo - b) / s)
        w2 = base + max(k, 0.0) * step
    w2 = np.clip(w2, lo, hi)
    return np.sqrt(w2), saturated


class RotorDynamics(NamedTuple):
    """First-order rotor lag (docs/plant.md#rotor-dynamics): time constant ``τ``
    (s, >= 0; 0 = the speed is the command) and slew limit (rad/s², None = unlimited)."""

    time_constant: float = 0.0
    slew_rate: float | None = None

    @property
    def ideal(self) -> bool:
        """True when the delivered speed is the command (``τ = 0``, no slew limit)."""
        return self.time_constant == 0.0 and self.slew_rate is None


def check_dynamics(dyn: RotorDynamics) -> RotorDynamics:
    """``dyn`` with float fields; ``ValueError`` for a negative or non-finite ``τ``
    or a non-positive slew rate."""
    tau, slew = dyn
    if not (isinstance(tau, (int, float)) and math.isfinite(tau) and tau >= 0.0):
        raise ValueError(f"rotors.time_constant: must be a finite number of s >= 0, got {tau!r}")
    if slew is not None and not (
        isinstance(slew, (int, float)) and math.isfinite(slew) and slew > 0.0
    ):
        raise ValueError(f"rotors.slew_rate: must be a positive rad/s² or absent, got {slew!r}")
    return RotorDynamics(float(tau), None if slew is None else float(slew))


def rotor_dynamics(model: Any) -> RotorDynamics:
    """The rotor lag of ``model``: ``rotors.time_constant`` (s, 0 = ideal) and
    ``rotors.slew_rate`` (rad/s², None = unlimited), checked."""
    r = model.rotors
    return check_dynamics(RotorDynamics(r.time_constant, r.slew_rate))


def lag_step(
    speed: FloatArray,
    command: FloatArray,
    dt: float,
    dyn: RotorDynamics,
    lo: float = 0.0,
    hi: float = math.inf,
) -> FloatArray:
    """One step of the rotor lag (docs/plant.md#rotor-dynamics), rad/s:
    ``ω⁺ = ω_c + (ω − ω_c) e^(−dt/τ)`` (``τ = 0``: ``ω⁺ = ω_c``), then the change
    limited to ``|ω⁺ − ω| <= slew dt``, then clipped to ``[lo, hi]``."""
    tau, slew = dyn
    w = command.copy() if tau == 0.0 else command + (speed - command) * math.exp(-dt / tau)
    if slew is not None:
        lim = slew * dt
        w = speed + np.clip(w - speed, -lim, lim)
    out: FloatArray = np.clip(w, lo, hi)
    return out
