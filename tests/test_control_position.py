"""eq32 against numpy: ``ν = K x + (p̈_d, Φ̈_d)`` at known states.

The 12-state error ``x = (e_p, e_v, e_Φ, e_Φ̇)`` (eq30, ``e = actual −
desired``, NED and Euler rates) is built here in numpy from the measurement
and the set point, with the Euler rates ``Φ̇ = T(Φ) ω`` from the textbook
Z-Y-X matrix, and ``K x`` is a numpy product. The controller's documented
timing (``crates/aerman-core/src/control/``): the ``ν1`` rows use the
previous step's attitude reference ``(Φ_d, Φ̇_d)`` (on the first step
``(0, 0, ψ_d)`` and zero), the ``ν2`` rows the current one. The reference
attitude itself is recomputed here from eq24 (``docs/derivations.md#eq27``):
``f = m_s g e3 + F̂ − m_s ν1``, ``F_t = ‖f‖``, ``φ_d = asin(b_x sψ − b_y
cψ)``, ``θ_d = atan2(b_x cψ + b_y sψ, b_z)``, and checked by the identity
``F_t R(Φ_d) e3 = f``. ``Φ̈_d`` is checked as the documented first-order
low-pass of the difference of ``Φ̇_d`` (``docs/derivations.md#feedforward``);
``Φ̇_d`` itself is tested in ``test_control_attitude_reference.py``.

The states are chosen so that neither the tilt limit nor the thrust floor is
active (asserted on every step). Agreement is to 1e-12 relative with a floor
of 1: the same products and sums in another order differ by round-off, and
every check passed at 1e-14, so the margin is 100×.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import aerman

ROOT = Path(__file__).resolve().parent.parent
PAPER_MODEL = ROOT / "examples" / "paper_hexarm.toml"
RTOL = 1e-12
E3 = np.array([0.0, 0.0, 1.0])
STEP_PARAMS = inspect.signature(aerman.Controller.step).parameters


def _last(ctrl: Any, name: str) -> Any:
    """One field of the last step's typed output (``aerman.StepInfo``)."""
    return getattr(ctrl.last, name)


def rot_zyx(euler: np.ndarray) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ) (eq18), written out."""
    phi, theta, psi = euler
    cf, sf, ct, st, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta),
        np.sin(theta),
        np.cos(psi),
        np.sin(psi),
    )
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_matrix(euler: np.ndarray) -> np.ndarray:
    """T(Φ) with Φ̇ = T(Φ) ω_b for Z-Y-X angles."""
    phi, theta, _ = euler
    cf, sf, ct, tt = np.cos(phi), np.sin(phi), np.cos(theta), np.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def wrap_pi(a: float) -> float:
    return float((a + np.pi) % (2.0 * np.pi) - np.pi) if a != np.pi else a


def thrust_attitude_np(f: np.ndarray, yaw: float) -> tuple[float, float, float]:
    """eq24 solved for (F_t, φ_d, θ_d) (docs/derivations.md#eq27)."""
    ft = float(np.linalg.norm(f))
    b = f / ft
    s, c = np.sin(yaw), np.cos(yaw)
    return ft, float(np.arcsin(b[0] * s - b[1] * c)), float(np.arctan2(b[0] * c + b[1] * s, b[2]))


def error_state(
    meas: dict[str, np.ndarray],
    sp: dict[str, Any],
    euler_d: np.ndarray,
    euler_rate_d: np.ndarray,
    max_position_error: float,
) -> np.ndarray:
    e_p = meas["position"] - sp["position"]
    n = np.linalg.norm(e_p)
    if n > max_position_error:
        e_p = e_p * (max_position_error / n)
    e_v = meas["velocity"] - sp["velocity"]
    e_att = meas["euler"] - euler_d
    e_att[2] = wrap_pi(e_att[2])
    e_rate = euler_rate_matrix(meas["euler"]) @ meas["body_rate"] - euler_rate_d
    return np.concatenate([e_p, e_v, e_att, e_rate])


def _step(ctrl: Any, meas: dict[str, np.ndarray], sp: dict[str, Any]) -> np.ndarray:
    kw: dict[str, Any] = {"specific_force": meas["specific_force"]}
    optional = {
        "setpoint_velocity": sp["velocity"],
        "setpoint_acceleration": sp["accel"],
        "setpoint_yaw_rate": sp["yaw_rate"],
        "setpoint_yaw_acceleration": sp["yaw_accel"],
    }
    kw.update({k: v for k, v in optional.items() if k in STEP_PARAMS})
    return ctrl.step(
        meas["position"],
        meas["velocity"],
        meas["euler"],
        meas["body_rate"],
        meas["q"],
        meas["qd"],
        sp["position"],
        sp["yaw"],
        **kw,
    )


def _setpoint(rng: np.random.Generator, yaw: float) -> dict[str, Any]:
    """The set point; the parts the binding cannot take yet stay zero."""
    sp: dict[str, Any] = {
        "position": np.array([0.3, -0.2, -1.0]),
        "yaw": yaw,
        "velocity": np.zeros(3),
        "accel": np.zeros(3),
        "yaw_rate": 0.0,
        "yaw_accel": 0.0,
    }
    if "setpoint_velocity" in STEP_PARAMS:
        sp["velocity"] = rng.normal(0.0, 0.05, 3)
    if "setpoint_acceleration" in STEP_PARAMS:
        sp["accel"] = rng.normal(0.0, 0.3, 3)
    if "setpoint_yaw_rate" in STEP_PARAMS:
        sp["yaw_rate"] = 0.2
    if "setpoint_yaw_acceleration" in STEP_PARAMS:
        sp["yaw_accel"] = -0.5
    return sp


class _Motion:
    """A smooth motion near the set point: every measured quantity is a sum
    of sines (0.5-2 Hz, random phases), so the reference rates stay small."""

    def __init__(self, rng: np.random.Generator, sp: dict[str, Any], yaw: float):
        self.sp, self.yaw = sp, yaw
        self.freq = rng.uniform(0.5, 2.0, 17)
        self.phase = rng.uniform(0.0, 2.0 * np.pi, 17)
        self.noise = rng

    def at(self, t: float) -> dict[str, np.ndarray]:
        w = np.sin(2.0 * np.pi * self.freq * t + self.phase)
        euler = np.array([0.0, 0.0, self.yaw]) + 0.04 * w[0:3]
        return {
            "position": self.sp["position"] + 0.05 * w[3:6],
            "velocity": 0.05 * w[6:9],
            "euler": euler,
            "body_rate": 0.1 * w[9:12],
            "q": np.array([0.4, -1.2]) + 0.1 * w[12:14],
            "qd": 0.3 * w[14:16],
            "specific_force": rot_zyx(euler).T @ ((-9.81 + 0.2 * w[16]) * E3),
        }


def _gain(rng: np.random.Generator) -> np.ndarray:
    """A dense K (every state feeds every input), entries of a PD-like size.
    The attitude columns of ν1 are kept small (~0.05): through the Φ̇_d
    feed-forward (ν̇1 = K₁ ẋ) they close a one-step loop that a dense random
    K₁ makes unstable at 1 kHz, which would drive the tilt limit."""
    k = rng.normal(0.0, 1.0, (6, 12))
    k[:3, 6:] *= 0.05
    k[:3, :6] += np.hstack([-4.0 * np.eye(3), -3.0 * np.eye(3)])
    k[3:, 6:] += np.hstack([-60.0 * np.eye(3), -12.0 * np.eye(3)])
    return k


@pytest.mark.parametrize("compensate", [False, True])
@pytest.mark.parametrize("max_position_error", [1.0, 0.04])
@pytest.mark.parametrize(("yaw_d", "yaw_meas"), [(0.3, 0.3), (3.1, -3.1)])
def test_nu_equals_k_x_plus_feedforward(
    compensate: bool, max_position_error: float, yaw_d: float, yaw_meas: float
) -> None:
    """Over 200 steps of a smooth random motion: ν1 = K₁ x(Φ_d⁻, Φ̇_d⁻) + p̈_d,
    Φ_d and F_t from eq24 with that ν1, x(Φ_d, Φ̇_d) equal to the reported
    error state, ν2 = K₂ x + Φ̈_d, and Φ̈_d the low-pass of ΔΦ̇_d / dt.
    ``max_position_error=0.04`` makes the position error saturate (|e_p| reaches
    0.087 m) so its scaling is checked too; the yaw pair (3.1, −3.1) checks
    the wrap of e_ψ."""
    rng = np.random.default_rng(7 + int(compensate) + int(100 * max_position_error))
    model = aerman.load_model(PAPER_MODEL)
    ms, g = model.mass_total, 9.81
    dt, tau = 1e-3, 0.05
    k = _gain(rng)
    ctrl = aerman.Controller(
        model,
        k,
        dt=dt,
        compensate=compensate,
        max_position_error=max_position_error,
        derivative_tau=tau,
        integral=False,  # eq32 exactly: the integral action has its own tests
    )
    sp = _setpoint(rng, yaw_d)
    euler_d_prev = np.array([0.0, 0.0, yaw_d])
    rate_d_prev = np.zeros(3)
    accel_d_prev = np.zeros(3)
    alpha = dt / (tau + dt)
    saturated_position = 0
    motion = _Motion(rng, sp, yaw_meas)
    for step in range(200):
        meas = motion.at(step * dt)
        _step(ctrl, meas, sp)
        flags = ctrl.status_flags
        assert not {
            "tilt_limited",
            "thrust_floor",
            "asin_clamped",
            "input_rejected",
            "gimbal_lock",
            "numeric_fault",
        } & set(flags), (step, flags)
        if np.linalg.norm(meas["position"] - sp["position"]) > max_position_error:
            saturated_position += 1

        # outer loop, previous reference
        x_prev = error_state(meas, sp, euler_d_prev, rate_d_prev, max_position_error)
        nu1 = k[:3] @ x_prev + sp["accel"]
        np.testing.assert_allclose(
            _last(ctrl, "nu1"), nu1, rtol=RTOL, atol=RTOL, err_msg=f"step {step} nu1"
        )

        # eq24 → (F_t, Φ_d) from that ν1
        f_hat = np.asarray(_last(ctrl, "F_dis_hat")) if compensate else np.zeros(3)
        f = ms * g * E3 + f_hat - ms * nu1
        ft, phi_d, theta_d = thrust_attitude_np(f, yaw_d)
        euler_d = np.array([phi_d, theta_d, yaw_d])
        np.testing.assert_allclose(rot_zyx(euler_d) @ (ft * E3), f, rtol=0, atol=1e-12 * ft)
        assert _last(ctrl, "thrust") == pytest.approx(ft, rel=RTOL)
        np.testing.assert_allclose(
            _last(ctrl, "euler_d"), euler_d, rtol=0, atol=RTOL, err_msg=f"step {step} euler_d"
        )

        # attitude rows, current reference
        rate_d = np.asarray(_last(ctrl, "euler_rate_d"))
        assert rate_d[2] == sp["yaw_rate"]
        x = error_state(meas, sp, euler_d, rate_d, max_position_error)
        np.testing.assert_allclose(
            _last(ctrl, "x"), x, rtol=RTOL, atol=RTOL, err_msg=f"step {step} x"
        )
        accel_d = accel_d_prev.copy()
        if step > 0:
            accel_d += alpha * ((rate_d - rate_d_prev) / dt - accel_d_prev)
        accel_d[2] = sp["yaw_accel"]
        np.testing.assert_allclose(
            _last(ctrl, "euler_accel_d"),
            accel_d,
            rtol=1e-9,
            atol=1e-9 * (1.0 + np.abs(accel_d).max()),
            err_msg=f"step {step} euler_accel_d",
        )
        nu2 = k[3:] @ x + accel_d
        np.testing.assert_allclose(
            _last(ctrl, "nu2"),
            nu2,
            rtol=RTOL,
            atol=RTOL * (1.0 + np.abs(nu2).max()),
            err_msg=f"step {step} nu2",
        )
        euler_d_prev, rate_d_prev, accel_d_prev = euler_d, rate_d, accel_d
    if max_position_error < 1.0:
        assert saturated_position > 50, saturated_position


def test_nu1_at_a_steady_state_is_k_x() -> None:
    """The same measurement repeated: the reference converges, and at the
    fixed point ν1 = K₁ x with x built from the converged Φ_d (Φ̇_d → 0 since
    nothing moves: velocity and body rate zero), and ν2 = K₂ x (Φ̈_d → 0).
    K₁ has no e_v and e_Φ̇ columns here: the Φ̇_d feed-forward ν̇1 = K₁ ẋ
    takes ẋ from the estimated v̇ and from ν2 (the commanded Φ̈), which are
    not zero at a held, unbalanced state, so with those columns Φ̇_d would
    not settle to zero."""
    model = aerman.load_model(PAPER_MODEL)
    rng = np.random.default_rng(3)
    k = _gain(rng)
    k[:3, 3:6] = 0.0
    k[:3, 9:12] = 0.0
    ctrl = aerman.Controller(model, k, compensate=False, integral=False)
    yaw = 0.5
    sp = {
        "position": np.zeros(3),
        "yaw": yaw,
        "velocity": np.zeros(3),
        "accel": np.zeros(3),
        "yaw_rate": 0.0,
        "yaw_accel": 0.0,
    }
    euler = np.array([0.03, -0.02, yaw + 0.01])
    meas = {
        "position": np.array([0.05, -0.03, 0.02]),
        "velocity": np.zeros(3),
        "euler": euler,
        "body_rate": np.zeros(3),
        "q": np.array([0.4, -1.2]),
        "qd": np.zeros(2),
        "specific_force": rot_zyx(euler).T @ (-9.81 * E3),
    }
    for _ in range(1000):
        _step(ctrl, meas, sp)
    assert not ctrl.status_flags, ctrl.status_flags
    euler_d = np.asarray(_last(ctrl, "euler_d"))
    x = error_state(meas, sp, euler_d, np.zeros(3), 1.0)
    # Measured after 1000 steps: Φ̇_d and Φ̈_d exactly 0, ν1 to 1.4e-17,
    # ν2 to 1.4e-14 (round-off of a 12-term dot product of size ~10).
    assert np.abs(_last(ctrl, "euler_rate_d")).max() < 1e-12
    assert np.abs(_last(ctrl, "euler_accel_d")).max() < 1e-10
    np.testing.assert_allclose(_last(ctrl, "nu1"), k[:3] @ x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(_last(ctrl, "nu2"), k[3:] @ x, rtol=0, atol=1e-12)
    ms = model.mass_total
    ft, phi_d, theta_d = thrust_attitude_np(9.81 * ms * E3 - ms * (k[:3] @ x), yaw)
    np.testing.assert_allclose(euler_d, [phi_d, theta_d, yaw], rtol=0, atol=1e-13)
    assert _last(ctrl, "thrust") == pytest.approx(ft, rel=1e-13)
