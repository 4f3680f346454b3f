"""The hierarchical controller's law (``aerman.Controller``) and ``aerman.thrust_attitude``.
Over 400 lines: the law is checked term by term (eq24, eq28, feed-forward)
against numpy; refused input and the typed result have their own files.

Checked against numpy written here from the equations
(docs/derivations.md#eq24, #eq28, #feedforward), not from the Rust code:

* eq24 (derived form): ``F_t R(φ_d, θ_d, ψ_d) e3 = f`` for the thrust and
  attitude that ``thrust_attitude`` returns (eq18 in numpy), and inside the
  controller ``f = m_s g e3 + F̂ − m_s ν1`` (F̂ only when compensating) when no
  tilt or thrust limit is active;
* eq28 feedback linearisation: with the demanded torque and the rigid-body
  model ``I_b ω̇ = τ − ω × I_b ω + τ_dis`` (τ_dis = τ̂ when compensating),
  ``Φ̈ = Ṫ(Φ, Φ̇) ω + T(Φ) ω̇`` equals ν2;
* hover at rest with K = 0 demands m_s g and (without compensation) no torque;
* eq32 with the set point's feed-forward: ``ν1 = K₁ x + p̈_d`` (x built in
  numpy from the measurement and the previous step's Φ_d, Φ̇_d), the velocity
  and yaw-rate set points in ``x``, the yaw acceleration in Φ̈_d.
* the rotor model (docs/derivations.md#lag): the delivered speeds the
  controller predicts (``StepInfo.delivered_speeds``) equal a numpy lag with
  slew limit of the recorded commands.

The typed result is tested in test_step_info.py, refused input in
test_controller_input.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import aerman
from conftest import PAPER_MODEL
from control_support import euler_rate_matrix, euler_rate_matrix_dot, finite, pd_gains, vec
from reference import E3, euler_zyx, skew


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


# ---------------------------------------------------------------------------
# numpy helpers checked themselves
# ---------------------------------------------------------------------------
@given(e=st.tuples(finite(-3, 3), finite(-1.3, 1.3), finite(-3, 3)).map(np.array), ed=vec(-3, 3))
def test_numpy_t_and_tdot_helpers(e, ed):
    """The numpy T(Φ) maps ω to the Euler rates of R(t) = R exp(t Skew(ω))
    (finite difference of the angles), and Ṫ equals a central difference of T
    along Φ̇; these are the oracles of the linearisation test."""
    t = euler_rate_matrix(e)
    w = np.linalg.solve(t, ed)
    h = 1e-6

    def angles(s):
        r = euler_zyx(e) @ (np.eye(3) + s * skew(w) + 0.5 * s * s * skew(w) @ skew(w))
        u, _, vt = np.linalg.svd(r)
        r = u @ vt
        theta = -math.asin(max(-1.0, min(1.0, r[2, 0])))
        return np.array([math.atan2(r[2, 1], r[2, 2]), theta, math.atan2(r[1, 0], r[0, 0])])

    diff = angles(h) - angles(-h)
    d = np.angle(np.exp(1j * diff)) / (2 * h)  # angles wrap at ±π
    np.testing.assert_allclose(d, ed, atol=1e-5 * (1 + np.abs(ed).max()) * (1 + np.abs(t).max()))
    fd = (euler_rate_matrix(e + h * ed) - euler_rate_matrix(e - h * ed)) / (2 * h)
    np.testing.assert_allclose(euler_rate_matrix_dot(e, ed), fd, atol=1e-6 * (1 + np.abs(fd).max()))


# ---------------------------------------------------------------------------
# eq24
# ---------------------------------------------------------------------------
@given(f_h=vec(-150.0, 150.0, 2), f_z=finite(1e-2, 300.0), yaw=finite(-10.0, 10.0))
def test_thrust_attitude_eq24_identity(f_h, f_z, yaw):
    """For every f with f_z > 0 and every yaw, (F_t, φ_d, θ_d) =
    thrust_attitude(f, ψ) satisfy F_t R(φ_d, θ_d, ψ) e3 = f (numpy eq18) to
    1e-9 of |f|, with F_t = |f| > 0 and φ_d in [−π/2, π/2]."""
    f = np.array([f_h[0], f_h[1], f_z])
    ft, phi, theta = aerman.thrust_attitude(f, yaw)
    norm = float(np.linalg.norm(f))
    assert ft == pytest.approx(norm, rel=1e-12)
    assert -math.pi / 2 <= phi <= math.pi / 2
    got = ft * euler_zyx([phi, theta, yaw]) @ E3
    np.testing.assert_allclose(got, f, atol=1e-9 * norm)


@pytest.mark.parametrize("f", [[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [1.0, 2.0, -5.0]])
def test_thrust_attitude_refuses_non_positive_vertical(f):
    """f_z ≤ 0 (no upward thrust in NED) is refused naming f."""
    with pytest.raises(ValueError, match=r"^f:"):
        aerman.thrust_attitude(np.array(f), 0.0)


@pytest.mark.parametrize("f,yaw", [([math.nan, 0, 40], 0.0), ([0, 0, 40], math.inf)])
def test_thrust_attitude_refuses_non_finite(f, yaw):
    """NaN or infinite f or yaw are refused with ValueError."""
    with pytest.raises(ValueError):
        aerman.thrust_attitude(np.array(f, float), yaw)


states = st.fixed_dictionaries(
    {
        "position": vec(-0.5, 0.5),
        "velocity": vec(-0.5, 0.5),
        "euler": st.tuples(finite(-0.3, 0.3), finite(-0.3, 0.3), finite(-3.0, 3.0)).map(np.array),
        "body_rate": vec(-1.0, 1.0),
        "q": vec(-1.5, 1.5, 2),
        "qd": vec(-2.0, 2.0, 2),
        "setpoint_position": vec(-0.5, 0.5),
        "setpoint_yaw": finite(-3.0, 3.0),
        "specific_force": vec(-2.0, 2.0).map(lambda v: v - 9.81 * E3),
    }
)


def _steps(c, s, n_steps=4, rotor_speeds=None):
    """A few steps along a slowly moving state (so the filters have history)."""
    for k in range(n_steps):
        kw = dict(s)
        kw["position"] = s["position"] + 1e-3 * k * s["velocity"]
        kw["q"] = s["q"] + 1e-3 * k * s["qd"]
        if rotor_speeds is not None:
            kw["rotor_speeds"] = rotor_speeds
        out = c.step(**kw)
    return out


@given(s=states, compensate=st.booleans(), exact=st.booleans())
@settings(max_examples=40)
def test_controller_thrust_and_attitude_satisfy_eq24(model, s, compensate, exact):
    """With no tilt or thrust limit active, the last step's thrust and desired
    attitude satisfy F_t R(φ_d, θ_d, ψ_d) e3 = m_s g e3 + F̂ − m_s ν1 (F̂ = 0
    without compensation) to 1e-9 of m_s g, with ψ_d the setpoint yaw."""
    c = aerman.Controller(model, pd_gains(), compensate=compensate, exact=exact)
    _steps(c, s)
    flags = c.status_flags
    assume("tilt_limited" not in flags and "thrust_floor" not in flags)
    assert "input_rejected" not in flags and "gimbal_lock" not in flags
    last = c.last
    ms, g = model.mass_total, model.gravity
    f_hat = last.F_dis_hat if compensate else np.zeros(3)
    f = ms * g * E3 + f_hat - ms * last.nu1
    ed = last.euler_d
    assert ed[2] == s["setpoint_yaw"]
    got = last.thrust * euler_zyx(ed) @ E3
    np.testing.assert_allclose(got, f, atol=1e-9 * ms * g)


def test_tilt_limit_is_flagged_and_respected(model):
    """A large position error (10 m) demands more tilt than max_tilt: the
    tilt_limited flag is set and the desired attitude's tilt, the angle of
    R(Φ_d) e3 from e3, is max_tilt (to 1e-12). (The position-error bound is
    raised so that the error reaches K whole.)"""
    c = aerman.Controller(model, pd_gains(), max_tilt=0.4, max_position_error=100.0)
    c.step(
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.array([0.0, -1.5]),
        np.zeros(2),
        np.array([10.0, -5.0, 0.0]),
        0.3,
        specific_force=-9.81 * E3,
    )
    assert "tilt_limited" in c.status_flags
    b = euler_zyx(c.last.euler_d) @ E3
    assert math.acos(b[2]) == pytest.approx(0.4, abs=1e-12)


def test_thrust_floor_is_flagged(model):
    """A set point far below in NED (+z, 50 m down) with a stiff gain asks for
    negative thrust: the thrust_floor flag is set and the thrust stays positive."""
    c = aerman.Controller(model, pd_gains(kp=10.0), max_position_error=100.0)
    c.step(
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.array([0.0, -1.5]),
        np.zeros(2),
        np.array([0.0, 0.0, 50.0]),
        0.0,
        specific_force=-9.81 * E3,
    )
    assert "thrust_floor" in c.status_flags
    assert c.last.thrust > 0.0
    assert np.all(np.isfinite(c.last.rotor_speeds))


# ---------------------------------------------------------------------------
# eq28: feedback linearisation
# ---------------------------------------------------------------------------
@given(s=states, compensate=st.booleans(), with_rotors=st.booleans())
@settings(max_examples=40)
def test_feedback_linearisation_gives_nu2(model, s, compensate, with_rotors):
    """With the last step's demanded torque τ, the measured Φ and ω and the
    rigid-body model I_b ω̇ = τ − ω × I_b ω + τ_dis, where τ_dis = τ̂ (the
    estimate the controller compensated; 0 when not compensating), the Euler
    accelerations Φ̈ = Ṫ(Φ, T ω) ω + T ω̇ (numpy T, Ṫ) equal ν2 to 1e-9; and
    τ is the sum of its reported eq28 terms, the compensation term being −τ̂."""
    c = aerman.Controller(model, pd_gains(), compensate=compensate)
    speeds = np.full(6, 560.0) if with_rotors else None
    _steps(c, s, rotor_speeds=speeds)
    assert "input_rejected" not in c.status_flags
    last = c.last
    ib = np.asarray(model.uav_inertia)
    e, w = s["euler"], s["body_rate"]
    tau = last.torque
    tau_dis = last.tau_dis_hat if compensate else np.zeros(3)
    np.testing.assert_allclose(last.torque_terms.compensation, -tau_dis, rtol=0, atol=0)
    np.testing.assert_allclose(
        last.torque_terms.linearising + last.torque_terms.gyro + last.torque_terms.compensation,
        tau,
        rtol=1e-12,
        atol=1e-12,
    )
    wd = np.linalg.solve(ib, tau - np.cross(w, ib @ w) + tau_dis)
    t = euler_rate_matrix(e)
    phi_dd = euler_rate_matrix_dot(e, t @ w) @ w + t @ wd
    nu2 = last.nu2
    np.testing.assert_allclose(phi_dd, nu2, atol=1e-9 * (1.0 + np.abs(nu2).max()))


# ---------------------------------------------------------------------------
# hover at rest
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("q", [[0.0, -1.5], [math.pi / 3, -0.7], [0.0, 0.0]])
def test_hover_at_rest_with_zero_gain(model, q):
    """K = 0, level at the set point, at rest, accelerometer reading −g e3:
    without compensation the controller demands F_t = m_s g and zero torque and
    outputs its hover speeds, which eq22 (rotor_wrench) maps back to m_s g and
    no torque. With compensation, F̂ = 0 at rest and the torque is −τ̂, where
    τ̂ is the static gravity moment m_s r_oc × g e3 (from model.inertia_params)."""
    ms, g = model.mass_total, model.gravity
    args = (
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.array(q),
        np.zeros(2),
        np.zeros(3),
        0.0,
    )
    c = aerman.Controller(model, np.zeros((6, 12)), compensate=False)
    speeds = c.step(*args, specific_force=-g * E3)
    assert c.status == 0 and c.status_flags == []
    assert c.last.thrust == pytest.approx(ms * g, rel=1e-12)
    np.testing.assert_allclose(c.last.torque, 0.0, atol=1e-12)
    np.testing.assert_allclose(speeds, c.hover_speeds, rtol=1e-12)
    thrust, torque = aerman.rotor_wrench(model, speeds)
    assert thrust == pytest.approx(ms * g, rel=1e-12)
    np.testing.assert_allclose(torque, 0.0, atol=1e-9)

    c = aerman.Controller(model, np.zeros((6, 12)), compensate=True)
    c.step(*args, specific_force=-g * E3)
    r_oc = model.inertia_params(np.array(q), np.zeros(2), np.zeros(2)).r_oc
    tau_g = ms * np.cross(r_oc, g * E3)
    np.testing.assert_allclose(c.last.F_dis_hat, 0.0, atol=1e-12)
    np.testing.assert_allclose(c.last.tau_dis_hat, tau_g, atol=1e-12)
    assert c.last.thrust == pytest.approx(ms * g, rel=1e-12)
    np.testing.assert_allclose(c.last.torque, -tau_g, atol=1e-12)


def test_hover_speeds_give_weight(model):
    """hover_speeds are the eq22 speeds for m_s g and zero torque."""
    c = aerman.Controller(model, np.zeros((6, 12)))
    thrust, torque = aerman.rotor_wrench(model, c.hover_speeds)
    assert thrust == pytest.approx(model.mass_total * model.gravity, rel=1e-12)
    np.testing.assert_allclose(torque, 0.0, atol=1e-9)


def test_exact_form_is_the_default(model):
    """Controller() uses the exact disturbance form unless told otherwise: over
    10 steps with the arm moving, its output is bit-identical to exact=True,
    and its τ̂_dis differs from that of exact=False (eq21): measured up to
    0.036 N m, asserted > 0.015 (about half)."""
    k = pd_gains()
    default, exact, eq21 = (
        aerman.Controller(model, k, **kw) for kw in ({}, {"exact": True}, {"exact": False})
    )
    gap = 0.0
    for step in range(10):
        t = 1e-3 * step
        args = (
            np.zeros(3),
            np.zeros(3),
            np.zeros(3),
            np.array([0.1, -0.2, 0.3]),
            np.array([0.3 + 2.0 * t, -1.2 - 1.5 * t]),
            np.array([2.0, -1.5]),
            np.zeros(3),
            0.0,
        )
        kw = dict(specific_force=-9.81 * E3, rotor_speeds=np.full(6, 560.0))
        w = [c.step(*args, **kw) for c in (default, exact, eq21)]
        np.testing.assert_array_equal(w[0], w[1])
        gap = max(gap, float(np.abs(default.last.tau_dis_hat - eq21.last.tau_dis_hat).max()))
    assert gap > 0.015, gap


def test_gain_matrix_is_kept(model):
    """Controller.K returns the gain it was given (a (6, 12) array or an
    object with a K attribute)."""
    k = pd_gains()
    np.testing.assert_array_equal(aerman.Controller(model, k).K, k)

    class G:
        K = k

    np.testing.assert_array_equal(aerman.Controller(model, G()).K, k)


# ---------------------------------------------------------------------------
# eq32: the set point's feed-forward
# ---------------------------------------------------------------------------
def _wrap(a):
    """Angles to (−π, π]."""
    return -np.angle(np.exp(-1j * np.asarray(a)))


def test_setpoint_feed_forward_defaults_to_zero(model):
    """Leaving out the feed-forward arguments is the same as passing zeros:
    bit-identical rotor speeds over 5 steps."""
    a = aerman.Controller(model, pd_gains())
    b = aerman.Controller(model, pd_gains())
    args = (
        np.zeros(3),
        np.array([0.1, 0.0, 0.0]),
        np.array([0.05, 0.0, 0.2]),
        np.zeros(3),
        np.array([0.0, -1.5]),
        np.zeros(2),
        np.array([0.2, 0.0, 0.0]),
        0.1,
    )
    for _ in range(5):
        wa = a.step(*args, specific_force=-9.81 * E3)
        wb = b.step(
            *args,
            specific_force=-9.81 * E3,
            setpoint_velocity=np.zeros(3),
            setpoint_acceleration=[0.0, 0.0, 0.0],
            setpoint_yaw_rate=0.0,
            setpoint_yaw_acceleration=0.0,
        )
        np.testing.assert_array_equal(wa, wb)


@given(
    s=states,
    v_d=vec(-0.5, 0.5),
    a_d=vec(-1.0, 1.0),
    yaw_rate=finite(-1.0, 1.0),
    yaw_acc=finite(-2.0, 2.0),
)
@settings(max_examples=30)
def test_setpoint_feed_forward_enters_eq32(model, s, v_d, a_d, yaw_rate, yaw_acc):
    """eq32 with feed-forward, checked in numpy over 4 steps: the state's
    velocity error is v − ṗ_d and its yaw-rate error (T ω)_z − ψ̇_d; the
    desired yaw rate and acceleration are the set point's; and
    ν1 = K₁ x' + p̈_d, where x' is built in numpy from the measurement and the
    previous step's Φ_d and Φ̇_d (at the first step (0, 0, ψ_d) and 0), its
    position error scaled down to max_position_error (1 m) when longer, to
    1e-9 of |ν1|; ν2 = K₂ x + Φ̈_d to 1e-9; each plus the integral action
    (on by default): `StepInfo.integral` starts at zero and, in a step with
    no limit active, moves by −k_I e dt with k_I = 0.2 k_p k_d per axis
    (e = (e_p, e_ψ)), to 1e-12."""
    k = pd_gains()
    c = aerman.Controller(model, k)
    ff = dict(
        setpoint_velocity=v_d,
        setpoint_acceleration=a_d,
        setpoint_yaw_rate=yaw_rate,
        setpoint_yaw_acceleration=yaw_acc,
    )
    prev_d, prev_rate_d = np.array([0.0, 0.0, s["setpoint_yaw"]]), np.zeros(3)
    k_i = 0.2 * np.array([4.0 * 4.0] * 3 + [60.0 * 15.0])  # pd_gains' k_p k_d
    integral = np.zeros(4)
    for step in range(4):
        kw = dict(s)
        kw["position"] = s["position"] + 1e-3 * step * s["velocity"]
        kw["q"] = s["q"] + 1e-3 * step * s["qd"]
        c.step(**kw, **ff)
        last = c.last
        assert not last.input_rejected and not last.gimbal_lock
        rate = euler_rate_matrix(s["euler"]) @ s["body_rate"]
        np.testing.assert_array_equal(last.x[3:6], s["velocity"] - v_d)
        assert last.euler_rate_d[2] == yaw_rate and last.euler_accel_d[2] == yaw_acc
        assert last.x[11] == pytest.approx(rate[2] - yaw_rate, abs=1e-12)
        e_p = kw["position"] - s["setpoint_position"]
        e_p *= min(1.0, 1.0 / max(np.linalg.norm(e_p), 1e-300))  # max_position_error = 1 m
        e_att = s["euler"] - prev_d
        e_att[2] = _wrap(e_att[2])
        x_prev = np.concatenate(
            [
                e_p,
                s["velocity"] - v_d,
                e_att,
                rate - prev_rate_d,
            ]
        )
        np.testing.assert_allclose(last.integral, integral, rtol=0, atol=1e-12)
        nu1 = k[0:3] @ x_prev + a_d + integral[:3]
        np.testing.assert_allclose(last.nu1, nu1, atol=1e-9 * (1.0 + np.abs(nu1).max()))
        nu2 = k[3:6] @ last.x + last.euler_accel_d + np.array([0.0, 0.0, integral[3]])
        np.testing.assert_allclose(last.nu2, nu2, atol=1e-9 * (1.0 + np.abs(nu2).max()))
        if last.tilt_limited or last.thrust_floor or last.saturated:
            break  # conditional integration: checked in the core's tests
        e = np.append(e_p, last.x[8])
        integral = np.clip(integral - k_i * e * 1e-3, -2.0, 2.0)
        prev_d, prev_rate_d = last.euler_d, last.euler_rate_d


def _lagged(model, time_constant: float, slew_rate: float | None) -> aerman._core.Model:
    """``model`` with rotors of the given time constant (s) and slew limit (rad/s²)."""
    r = model.rotors
    return aerman._core.Model(
        gravity=model.gravity,
        uav_mass=model.mass_uav,
        uav_inertia=model.uav_inertia,
        arm_length=r.arm_length,
        thrust_coeff=r.thrust_coeff,
        torque_coeff=r.torque_coeff,
        min_speed=r.min_speed,
        max_speed=r.max_speed,
        base_position=model.base_position,
        base_rotation=model.base_rotation,
        dh=model.dh_table,
        link_mass=np.array([lk.mass for lk in model.links]),
        link_com=np.array([lk.com for lk in model.links]),
        link_inertia=np.array([lk.inertia for lk in model.links]),
        time_constant=time_constant,
        slew_rate=slew_rate,
    )


def _numpy_rotor_lag(commands, start, dt: float, time_constant: float, slew_rate: float | None):
    """The plant's rotor model per control step, as defined: exact first-order
    lag toward the held command, ω' = ω_c + (ω − ω_c) e^(−dt/τ) (τ = 0: ω_c),
    then the slew limit |ω⁺ − ω| ≤ s dt; ω⁺ is what acts over the step."""
    w = np.array(start, float)
    decay = math.exp(-dt / time_constant) if time_constant > 0 else 0.0
    step = math.inf if slew_rate is None else slew_rate * dt
    out = []
    for c in commands:
        target = c + (w - c) * decay
        w = w + np.clip(target - w, -step, step)
        out.append(w.copy())
    return np.array(out)


@pytest.mark.parametrize("time_constant,slew_rate", [(0.05, None), (0.03, 4000.0), (0.0, None)])
def test_predicted_rotor_speeds_follow_the_lag_model(model, time_constant, slew_rate):
    """Over a recorded flight of 600 steps (a set point jump that drives
    rotors to their limits at step 200, one refused measurement at step 300,
    whose safe hover command passes through the rotors too, and measured
    rotor speeds on every 7th step, which do not reset the prediction),
    ``StepInfo.delivered_speeds`` equals the numpy lag of the commands from
    the hover speeds (the plant's start) to 1e-12 relative; ideal rotors
    deliver the command bit for bit; ``reset`` starts again from hover."""
    core = _lagged(model, time_constant, slew_rate)
    assert core.time_constant == time_constant and core.slew_rate == slew_rate
    c = aerman.Controller(core, pd_gains())
    hover = c.hover_speeds
    rng = np.random.default_rng(4)
    for _ in range(2):  # the second pass after reset()
        commands, predicted = [], []
        for k in range(600):
            sp = np.zeros(3) if k < 200 else np.array([2.0, -1.0, -0.5])
            velocity = 0.01 * rng.standard_normal(3)
            if k == 300:
                velocity[0] = math.nan
            w = c.step(
                1e-3 * rng.standard_normal(3),
                velocity,
                0.01 * rng.standard_normal(3),
                0.01 * rng.standard_normal(3),
                [0.0, -1.5],
                [0.0, 0.0],
                sp,
                0.0,
                specific_force=[0.0, 0.0, -9.81],
                rotor_speeds=hover + 10.0 if k % 7 == 3 else None,
            )
            assert c.last is not None
            assert c.last.input_rejected == (k == 300)
            commands.append(w)
            predicted.append(c.last.delivered_speeds)
        commands_a = np.array(commands)
        assert (commands_a == model.rotors.max_speed).any(), "no rotor at a limit"
        want = _numpy_rotor_lag(commands_a, hover, 1e-3, time_constant, slew_rate)
        if time_constant == 0.0 and slew_rate is None:
            np.testing.assert_array_equal(np.array(predicted), commands_a)
        else:
            np.testing.assert_allclose(np.array(predicted), want, rtol=1e-12, atol=0)
            assert np.abs(want - commands_a).max() > 50.0, "the lag did not show"
        c.reset()


def test_rotor_fields_are_checked(model):
    """A negative time constant and a non-positive slew rate are refused by
    the core and named by their model-file path."""
    with pytest.raises(aerman.ModelError, match=r"rotors\.time_constant: must be non-negative"):
        _lagged(model, -0.01, None)
    with pytest.raises(aerman.ModelError, match=r"rotors\.slew_rate: must be positive"):
        _lagged(model, 0.0, 0.0)
    with pytest.raises(aerman.ModelError, match=r"rotors\.slew_rate: must be a positive number"):
        _lagged(model, 0.0, math.nan)
