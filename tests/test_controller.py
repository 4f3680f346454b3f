"""The hierarchical controller (``aerman.Controller``) and ``aerman.thrust_attitude``.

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
  and yaw-rate set points in ``x``, the yaw acceleration in Φ̈_d;
* ``Controller.last`` is a typed ``StepInfo`` whose flags agree with its bits;
* bad numbers never raise and give finite speeds within the rotor limits with a
  status flag; bad shapes, options and gains raise naming the argument.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import aerman
from conftest import PAPER_MODEL
from reference import E3, euler_zyx, skew


def _f(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def vec(lo, hi, n=3):
    return st.lists(_f(lo, hi), min_size=n, max_size=n).map(np.array)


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


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


# ---------------------------------------------------------------------------
# numpy helpers checked themselves
# ---------------------------------------------------------------------------
@given(e=st.tuples(_f(-3, 3), _f(-1.3, 1.3), _f(-3, 3)).map(np.array), ed=vec(-3, 3))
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
@given(f_h=vec(-150.0, 150.0, 2), f_z=_f(1e-2, 300.0), yaw=_f(-10.0, 10.0))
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
        "euler": st.tuples(_f(-0.3, 0.3), _f(-0.3, 0.3), _f(-3.0, 3.0)).map(np.array),
        "body_rate": vec(-1.0, 1.0),
        "q": vec(-1.5, 1.5, 2),
        "qd": vec(-2.0, 2.0, 2),
        "setpoint_position": vec(-0.5, 0.5),
        "setpoint_yaw": _f(-3.0, 3.0),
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
# StepInfo and the set point's feed-forward (eq32)
# ---------------------------------------------------------------------------
STATUS_BITS = {
    "saturated": 1,
    "thrust_floor": 2,
    "tilt_limited": 4,
    "asin_clamped": 8,
    "input_rejected": 16,
    "gimbal_lock": 32,
    "numeric_fault": 64,
}


def _wrap(a):
    """Angles to (−π, π]."""
    return -np.angle(np.exp(-1j * np.asarray(a)))


def test_last_is_typed_step_info(model):
    """Controller.last is None before a step, then an aerman.StepInfo whose
    arrays have their documented shapes, whose torque terms sum to the torque,
    whose saturation is an aerman.Saturation, and whose status flags agree
    with its bits, its per-flag booleans and Controller.status(_flags)."""
    c = aerman.Controller(model, pd_gains(kp=10.0), max_position_error=100.0)
    assert c.last is None
    # a set point 50 m below asks for negative thrust: thrust_floor is set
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
    last = c.last
    assert isinstance(last, aerman.StepInfo)
    for name, shape in [
        ("rotor_speeds", (6,)),
        ("F_dis_hat", (3,)),
        ("tau_dis_hat", (3,)),
        ("F_unmodelled", (3,)),
        ("tau_unmodelled", (3,)),
        ("torque", (3,)),
        ("nu1", (3,)),
        ("nu2", (3,)),
        ("euler_d", (3,)),
        ("euler_rate_d", (3,)),
        ("euler_accel_d", (3,)),
        ("x", (12,)),
    ]:
        v = getattr(last, name)
        assert v.shape == shape and v.dtype == np.float64, name
    t = last.torque_terms
    np.testing.assert_allclose(
        t.linearising + t.gyro + t.compensation, last.torque, rtol=1e-12, atol=1e-12
    )
    sat = last.saturation
    assert isinstance(sat, aerman.Saturation)
    assert sat.roll_pitch.shape == (2,)
    assert isinstance(sat.thrust, float) and isinstance(sat.rotors_at_limit, int)
    assert sat.any == last.saturated
    assert "thrust_floor" in last.status_flags and last.thrust_floor
    assert last.status == sum(STATUS_BITS[f] for f in last.status_flags)
    for flag, bit in STATUS_BITS.items():
        assert getattr(last, flag) == bool(last.status & bit), flag
    assert (last.status, last.status_flags) == (c.status, c.status_flags)
    assert last.error is None
    np.testing.assert_array_equal(last.F_unmodelled, 0.0)  # reject_unmodelled is off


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
    s=states, v_d=vec(-0.5, 0.5), a_d=vec(-1.0, 1.0), yaw_rate=_f(-1.0, 1.0), yaw_acc=_f(-2.0, 2.0)
)
@settings(max_examples=30)
def test_setpoint_feed_forward_enters_eq32(model, s, v_d, a_d, yaw_rate, yaw_acc):
    """eq32 with feed-forward, checked in numpy over 4 steps: the state's
    velocity error is v − ṗ_d and its yaw-rate error (T ω)_z − ψ̇_d; the
    desired yaw rate and acceleration are the set point's; and
    ν1 = K₁ x' + p̈_d, where x' is built in numpy from the measurement and the
    previous step's Φ_d and Φ̇_d (at the first step (0, 0, ψ_d) and 0), its
    position error scaled down to max_position_error (1 m) when longer, to
    1e-9 of |ν1|; ν2 = K₂ x + Φ̈_d to 1e-9."""
    k = pd_gains()
    c = aerman.Controller(model, k)
    ff = dict(
        setpoint_velocity=v_d,
        setpoint_acceleration=a_d,
        setpoint_yaw_rate=yaw_rate,
        setpoint_yaw_acceleration=yaw_acc,
    )
    prev_d, prev_rate_d = np.array([0.0, 0.0, s["setpoint_yaw"]]), np.zeros(3)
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
        nu1 = k[0:3] @ x_prev + a_d
        np.testing.assert_allclose(last.nu1, nu1, atol=1e-9 * (1.0 + np.abs(nu1).max()))
        nu2 = k[3:6] @ last.x + last.euler_accel_d
        np.testing.assert_allclose(last.nu2, nu2, atol=1e-9 * (1.0 + np.abs(nu2).max()))
        prev_d, prev_rate_d = last.euler_d, last.euler_rate_d


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------
wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            math.nan,
            math.inf,
            -math.inf,
            1e300,
            -1e300,
            5e-324,
            0.0,
            1e6,
            -1e6,
            math.pi / 2,
            -math.pi / 2,
        ]
    ),
    _f(-2.0, 2.0),
)


def wild_vec(n=3):
    return st.lists(wild, min_size=n, max_size=n).map(lambda v: np.array(v, float))


@given(
    position=wild_vec(),
    velocity=wild_vec(),
    euler=wild_vec(),
    body_rate=wild_vec(),
    q=wild_vec(2),
    qd=wild_vec(2),
    sp=wild_vec(),
    yaw=wild,
    sf=st.none() | wild_vec(),
    rs=st.none() | wild_vec(6),
    qdd=st.none() | wild_vec(2),
    compensate=st.booleans(),
)
@settings(max_examples=200)
def test_fuzzed_step_never_raises_and_is_safe(
    model, position, velocity, euler, body_rate, q, qd, sp, yaw, sf, rs, qdd, compensate
):
    """Arbitrary floats (NaN, ±inf, ±1e300, subnormals, θ = ±π/2) in every
    numeric input: step() never raises, and returns finite rotor speeds within
    [min_speed, max_speed]. A non-finite or beyond-1e6 value sets
    input_rejected and the output is the hover command; otherwise a pitch with
    |cos θ| < 1e-6 sets gimbal_lock and the output is the hover command."""
    c = aerman.Controller(model, pd_gains(), compensate=compensate)
    good = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
        specific_force=-9.81 * E3,
    )
    c.step(**good)
    kw = dict(
        position=position,
        velocity=velocity,
        euler=euler,
        body_rate=body_rate,
        q=q,
        qd=qd,
        setpoint_position=sp,
        setpoint_yaw=yaw,
        specific_force=sf,
        rotor_speeds=rs,
        qdd=qdd,
    )
    out = c.step(**kw)
    lo, hi = model.rotors.min_speed, model.rotors.max_speed
    assert out.shape == (6,)
    assert np.all(np.isfinite(out)), out
    assert np.all((out >= lo) & (out <= hi)), out
    np.testing.assert_array_equal(out, c.last.rotor_speeds)
    vals = [v for v in kw.values() if v is not None]
    flat = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in vals])
    bad = (
        (not np.all(np.isfinite(flat)))
        or np.abs(flat).max() > 1e6
        or (rs is not None and np.any(rs < 0))
    )
    if bad:
        assert "input_rejected" in c.status_flags, (c.status_flags, kw)
        assert c.last.error is not None
        np.testing.assert_array_equal(out, c.hover_speeds)
    elif abs(math.cos(euler[1])) < 1e-6:
        assert "gimbal_lock" in c.status_flags, (c.status_flags, kw)
        np.testing.assert_array_equal(out, c.hover_speeds)
    # the controller is usable afterwards
    out = c.step(**good)
    assert np.all(np.isfinite(out)) and "input_rejected" not in c.status_flags


@pytest.mark.parametrize(
    "arg,bad,flag",
    [
        ("position", [math.nan, 0, 0], "input_rejected"),
        ("velocity", [0, math.inf, 0], "input_rejected"),
        ("body_rate", [0, 0, 1e300], "input_rejected"),
        ("q", [-math.inf, 0], "input_rejected"),
        ("setpoint_position", [0, math.nan, 0], "input_rejected"),
        ("setpoint_velocity", [0, 0, math.inf], "input_rejected"),
        ("setpoint_acceleration", [1e300, 0, 0], "input_rejected"),
        ("setpoint_yaw_rate", math.nan, "input_rejected"),
        ("setpoint_yaw_acceleration", -math.inf, "input_rejected"),
        ("setpoint_yaw", math.nan, "input_rejected"),
        ("setpoint_yaw", 1e300, "input_rejected"),
        ("euler", [0.0, math.pi / 2, 0.0], "gimbal_lock"),
        ("euler", [0.3, -math.pi / 2, 1.0], "gimbal_lock"),
    ],
)
def test_bad_numbers_give_safe_output_and_flag(model, arg, bad, flag):
    """Each bad number gives the hover command (finite, within the rotor
    limits), its status flag, and no exception; an input refusal names the
    input in .last.error (gimbal lock names euler)."""
    c = aerman.Controller(model, pd_gains())
    kw = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
    )
    kw[arg] = np.array(bad, float) if isinstance(bad, list) else bad
    out = c.step(**kw)
    assert flag in c.status_flags
    np.testing.assert_array_equal(out, c.hover_speeds)
    lo, hi = model.rotors.min_speed, model.rotors.max_speed
    assert np.all((out >= lo) & (out <= hi))
    if flag == "input_rejected":
        name = "setpoint" if arg.startswith("setpoint") else arg
        assert c.last.error.startswith(f"{name}:"), c.last.error
        assert c.last.input_rejected
    else:
        assert c.last.gimbal_lock and c.last.error.startswith("euler:"), c.last.error


@pytest.mark.parametrize(
    "arg,value",
    [
        ("position", np.zeros(2)),
        ("velocity", np.zeros(4)),
        ("euler", np.zeros((3, 1))),
        ("body_rate", np.zeros(0)),
        ("q", np.zeros(3)),
        ("qd", np.zeros(1)),
        ("setpoint_position", np.zeros(2)),
        ("qdd", np.zeros(3)),
        ("specific_force", np.zeros(4)),
        ("rotor_speeds", np.zeros(7)),
        ("q", "abc"),
        ("setpoint_velocity", np.zeros(2)),
        ("setpoint_acceleration", np.zeros((1, 3))),
        ("setpoint_velocity", "abc"),
    ],
)
def test_wrong_shape_raises_naming_argument(model, arg, value):
    """Shapes are programming errors, not sensor faults: ValueError starting
    with the argument's name."""
    c = aerman.Controller(model, pd_gains())
    kw = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
    )
    kw[arg] = value
    with pytest.raises(ValueError, match=rf"^{arg}:"):
        c.step(**kw)


def test_gains_for_another_model_refused(model):
    """A gains object whose model_sha256 differs from the model's sha256 is
    refused (ValueError saying it was made for another model); the same K with
    the right hash is accepted."""

    class G:
        K = pd_gains()
        model_sha256 = "0" * 64

    with pytest.raises(ValueError, match=r"another model"):
        aerman.Controller(model, G())
    G.model_sha256 = model.sha256
    aerman.Controller(model, G())


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_gain_with_non_finite_entry_refused(model, bad):
    """K with a NaN or infinite entry is refused naming gains.K."""
    k = pd_gains()
    k[4, 7] = bad
    with pytest.raises(ValueError, match=r"^gains\.K:.*NaN"):
        aerman.Controller(model, k)


@pytest.mark.parametrize("shape", [(12, 6), (6, 11), (72,)])
def test_gain_with_wrong_shape_refused(model, shape):
    """K of the wrong shape is refused naming gains.K and the expected shape."""
    with pytest.raises(ValueError, match=r"^gains\.K: expected shape \(6, 12\)"):
        aerman.Controller(model, np.zeros(shape))


@pytest.mark.parametrize(
    "kw,message",
    [
        ({"max_tilt": 0.0}, "max_tilt: must be in (0, 1.5) rad"),
        ({"max_tilt": 2.0}, "max_tilt: must be in (0, 1.5) rad"),
        ({"max_tilt": math.nan}, "max_tilt: contains NaN or infinite values"),
        ({"max_position_error": 0.0}, "max_position_error: must be positive"),
        ({"max_position_error": math.inf}, "max_position_error: contains NaN or infinite values"),
        ({"derivative_tau": -1.0}, "derivative_tau: must be a non-negative number of seconds"),
        ({"accel_tau": math.inf}, "accel_tau: contains NaN or infinite values"),
        ({"accel_tau": -0.1}, "accel_tau: must be a non-negative number of seconds"),
        ({"delay_steps": 33}, "delay_steps: must be at most MAX_DELAY_STEPS (32) steps"),
        ({"dt": 0.0}, "dt: out of range: must be in (0, 1] s"),
        ({"dt": -1e-3}, "dt: out of range: must be in (0, 1] s"),
        ({"dt": math.nan}, "dt: contains NaN or infinite values"),
        ({"gyro": -1.0}, "noise.gyro: must be positive"),
        ({"bias_linear": math.inf}, "noise.bias_linear: contains NaN or infinite values"),
    ],
)
def test_bad_options_refused(model, kw, message):
    """Out-of-range options raise ValueError with the core's message, which
    starts with the option's name (noise figures as ``noise.<name>``)."""
    with pytest.raises(ValueError) as info:
        aerman.Controller(model, pd_gains(), **kw)
    assert str(info.value) == message


def test_largest_delay_accepted(model):
    """delay_steps = MAX_DELAY_STEPS (32) is accepted, one more is not (above)."""
    aerman.Controller(model, pd_gains(), delay_steps=32)


def test_unknown_option_refused(model):
    """An unknown keyword (here a noise name typo) raises TypeError naming it."""
    with pytest.raises(TypeError, match=r"gyr0"):
        aerman.Controller(model, pd_gains(), gyr0=1e-3)
