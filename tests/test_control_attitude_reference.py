"""The desired attitude and its rate (``docs/derivations.md#eq27``,
``#feedforward``) against finite differences of the thrust-attitude map.

``aerman._core.thrust_attitude(f, ψ)`` solves eq24, ``F_t R(φ_d, θ_d, ψ) e3 =
f``. Its time derivative along ``f(t)``, ``ψ(t)`` is written here from the
derivation (``b = f/‖f‖``, ``ḃ = (ḟ − b (b·ḟ))/‖f‖``, then the derivatives
of ``asin`` and ``atan2``) and checked against a central finite difference of
the map; the controller's ``Φ̇_d`` is then checked against the same finite
difference on a flight where ``f`` changes linearly in time.

Tolerances: the central difference with step ``h`` has truncation error
``h² |d³Φ/dt³| / 6`` and round-off ``~ε/h``; with ``h = 1e-5`` (time units of
the trajectories, rates of order 1) both are below 1e-10, and the checks use
1e-8 (100×).
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import aerman
from aerman import _core

ROOT = Path(__file__).resolve().parent.parent
PAPER_MODEL = ROOT / "examples" / "paper_hexarm.toml"
E3 = np.array([0.0, 0.0, 1.0])
H = 1e-5
TOL = 1e-8
STEP_PARAMS = inspect.signature(aerman.Controller.step).parameters


def _last(ctrl: Any, name: str) -> Any:
    """One field of the last step's typed output (``aerman.StepInfo``)."""
    return getattr(ctrl.last, name)


def attitude(f: np.ndarray, yaw: float) -> np.ndarray:
    _, phi, theta = _core.thrust_attitude(f, yaw)
    return np.array([phi, theta])


def attitude_rate(f: np.ndarray, f_dot: np.ndarray, yaw: float, yaw_rate: float) -> np.ndarray:
    """d/dt (φ_d, θ_d) with φ_d = asin(b_x sψ − b_y cψ), θ_d = atan2(b_x cψ +
    b_y sψ, b_z), b = f/‖f‖ (docs/derivations.md#feedforward)."""
    n = np.linalg.norm(f)
    b = f / n
    b_dot = (f_dot - b * (b @ f_dot)) / n
    s, c = np.sin(yaw), np.cos(yaw)
    sin_phi = b[0] * s - b[1] * c
    d_sin_phi = b_dot[0] * s - b_dot[1] * c + yaw_rate * (b[0] * c + b[1] * s)
    u, w = b[0] * c + b[1] * s, b[2]
    du = b_dot[0] * c + b_dot[1] * s + yaw_rate * (-b[0] * s + b[1] * c)
    dw = b_dot[2]
    return np.array([d_sin_phi / np.sqrt(1.0 - sin_phi**2), (w * du - u * dw) / (u * u + w * w)])


def central_difference(path: Any, t: float) -> np.ndarray:
    """(Φ(t + h) − Φ(t − h)) / 2h of the map along ``path(t) -> (f, ψ)``."""
    return (attitude(*path(t + H)) - attitude(*path(t - H))) / (2.0 * H)


@pytest.mark.parametrize("seed", range(8))
def test_rate_formula_matches_finite_difference_of_the_map(seed: int) -> None:
    """Along f(t) = f0 + f1 t + f2 t², ψ(t) = ψ0 + r t + a t² (tilts up to
    ~35°, any yaw), the derived rate equals the central difference of
    ``_core.thrust_attitude``; measured agreement ~1e-10."""
    rng = np.random.default_rng(seed)
    f0 = np.array([*rng.normal(0.0, 15.0, 2), rng.uniform(30.0, 60.0)])
    f1, f2 = rng.normal(0.0, 10.0, 3), rng.normal(0.0, 5.0, 3)
    psi0, r, a = rng.uniform(-np.pi, np.pi), rng.normal(0.0, 1.0), rng.normal(0.0, 1.0)

    def path(t: float) -> tuple[np.ndarray, float]:
        return f0 + f1 * t + f2 * t * t, psi0 + r * t + a * t * t

    for t in np.linspace(0.0, 0.5, 11):
        f, yaw = path(t)
        rate = attitude_rate(f, f1 + 2.0 * f2 * t, yaw, r + 2.0 * a * t)
        np.testing.assert_allclose(rate, central_difference(path, t), rtol=0, atol=TOL)


def test_identity_of_the_map() -> None:
    """The map solves eq24: F_t R(φ_d, θ_d, ψ) e3 = f (rotation from the core)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        f = np.array([*rng.normal(0.0, 15.0, 2), rng.uniform(30.0, 60.0)])
        yaw = rng.uniform(-np.pi, np.pi)
        ft, phi, theta = _core.thrust_attitude(f, yaw)
        r = np.asarray(_core.rotation_zyx([phi, theta, yaw]))
        np.testing.assert_allclose(ft * r @ E3, f, rtol=0, atol=1e-12 * ft)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.4])
def test_controller_rate_matches_finite_difference(yaw: float) -> None:
    """A flight at constant velocity with K₁ = [k_p I, 0, 0, 0] and no
    compensation: ν1 = k_p e_p(t) is linear in time, so f(t) = m_s g e3 − m_s
    ν1(t) is too, with ḟ = −m_s k_p v exactly (ν̇1 = K₁ ẋ needs only e_v).
    The controller's Φ̇_d equals the central difference of the map along that
    f(t) at every step, and so does the derived formula. (When the binding
    takes a set-point yaw rate, ψ(t) moves too.)"""
    model = aerman.load_model(PAPER_MODEL)
    ms, g, dt, kp = model.mass_total, 9.81, 1e-3, -2.0
    k = np.zeros((6, 12))
    k[:3, :3] = kp * np.eye(3)
    k[3:, 6:9] = -60.0 * np.eye(3)
    k[3:, 9:12] = -12.0 * np.eye(3)
    ctrl = aerman.Controller(model, k, dt=dt, compensate=False)
    p0, v = np.array([-0.1, 0.15, -0.05]), np.array([0.4, -0.3, 0.2])
    yaw_rate = 0.3 if "setpoint_yaw_rate" in STEP_PARAMS else 0.0

    def path(t: float) -> tuple[np.ndarray, float]:
        return ms * g * E3 - ms * kp * (p0 + v * t), yaw + yaw_rate * t

    euler, zero = np.array([0.01, -0.02, yaw]), np.zeros(3)
    worst = 0.0
    for step in range(300):
        t = step * dt
        kw: dict[str, Any] = {}
        if yaw_rate:
            kw["setpoint_yaw_rate"] = yaw_rate
        ctrl.step(
            p0 + v * t,
            v,
            euler,
            zero,
            [0.4, -1.2],
            [0.0, 0.0],
            zero,
            path(t)[1],
            specific_force=-9.81 * E3,
            **kw,
        )
        assert not ctrl.status_flags or ctrl.status_flags == ["saturated"], ctrl.status_flags
        f, psi = path(t)
        np.testing.assert_allclose(_last(ctrl, "nu1"), kp * (p0 + v * t), rtol=0, atol=1e-13)
        fd = central_difference(path, t)
        rate_d = np.asarray(_last(ctrl, "euler_rate_d"))
        np.testing.assert_allclose(rate_d[:2], fd, rtol=0, atol=TOL, err_msg=f"step {step}")
        assert rate_d[2] == yaw_rate
        np.testing.assert_allclose(
            attitude_rate(f, -ms * kp * v, psi, yaw_rate), fd, rtol=0, atol=TOL
        )
        worst = max(worst, float(np.abs(rate_d[:2] - fd).max()))
    # the rates are of order 0.1 rad/s: the check is not vacuous
    assert np.abs(_last(ctrl, "euler_rate_d")[:2]).max() > 0.05
    assert worst < TOL


def _printed_eq27(nu1: np.ndarray, yaw: float, ms: float, g: float) -> tuple[float, float, float]:
    """eq27 exactly as printed in the paper (F̂_dis = 0)."""
    ft = float(np.linalg.norm(ms * nu1 - ms * g * E3))
    s, c = np.sin(yaw), np.cos(yaw)
    phi = float(np.arcsin(ms / ft * (nu1[0] * s - nu1[1] * c)))
    theta = float(np.arctan((nu1[0] * c - nu1[1] * s) / (nu1[2] - g)))
    return ft, phi, theta


def test_printed_eq27_misses_the_eq24_identity() -> None:
    """docs/derivations.md#eq27: over 2000 draws of ν1 (each component within
    ±3 m/s²) and ψ_d on the paper platform, without F̂_dis, the printed eq27
    misses F_t R(Φ_d) e3 = m_s g e3 − m_s ν1 by up to 45 N (measured 45.2 N;
    asserted > 23 N, half of it), while the map of the core meets it to
    round-off (measured 1.5e-14 N; asserted < 1e-12 N)."""
    ms, g = 5.0, 9.81
    assert aerman.load_model(PAPER_MODEL).mass_total == ms
    rng = np.random.default_rng(0)
    worst_printed = worst_core = 0.0
    for _ in range(2000):
        nu1, yaw = rng.uniform(-3.0, 3.0, 3), rng.uniform(-np.pi, np.pi)
        f = ms * g * E3 - ms * nu1
        ft, phi, theta = _printed_eq27(nu1, yaw, ms, g)
        r = np.asarray(_core.rotation_zyx([phi, theta, yaw]))
        worst_printed = max(worst_printed, float(np.linalg.norm(ft * r @ E3 - f)))
        ft, phi, theta = _core.thrust_attitude(f, yaw)
        r = np.asarray(_core.rotation_zyx([phi, theta, yaw]))
        worst_core = max(worst_core, float(np.linalg.norm(ft * r @ E3 - f)))
    assert worst_printed > 23.0, worst_printed
    assert worst_core < 1e-12, worst_core
