"""The disturbance estimator (``aerman.DisturbanceEstimator``).
Over 400 lines: the filter is checked against the textbook reference, on
signals with known derivatives and on long runs; refused input is apart.

* Against a textbook Kalman filter written from the equations
  (``kalman_reference.py``: the same white-jerk chains and measurements, but
  vector updates with K = P Hᵀ S⁻¹ and the Joseph form, not the order of
  ``estimator/mod.rs``); ω̇, v̇, q̈, F̂_dis and τ̂_dis agree to 1e-9.
* On synthetic signals with known derivatives: exact (to 1e-9) for polynomial
  signals once converged; bounded error and lag (causal, never leading) for
  sinusoids.
* The model pseudo-measurement: ``model_body_rate_dot`` equals the solution of
  the coupled dynamics built independently by probing ``model.disturbance``
  (exact form), which is affine in (ω̇, v̇).
* Long runs stay finite and stationary, and the Kalman gain after 10⁴ steps is
  the reference's covariance recursion's gain (the covariance stayed what a
  symmetric positive-definite Riccati recursion gives).
* The frozen covariance (the fixed point reached, gains reused): the same
  agreement through sensor drop-outs that thaw it.
* Refused input: ``tests/test_estimator_input.py``.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import aerman
from conftest import PAPER_MODEL
from kalman_reference import Chain, RefEstimator, mixer
from reference import E3, euler_zyx
from strategies import assert_close, model_dicts

PAPER_DATA = tomllib.loads(PAPER_MODEL.read_text())
NOISE_DEFAULTS = {
    "gyro": 3e-3,
    "accel": 2e-2,
    "position": 1e-3,
    "velocity": 1e-2,
    "encoder": 5e-4,
    "joint_rate": 1e-2,
    "model_omega_dot": 0.2,
    "model_v_dot": 0.2,
    "jerk_angular": 1e3,
    "jerk_linear": 1e3,
    "jerk_joint": 1e3,
    "bias_angular": 1e-2,
    "bias_linear": 1e-2,
}


def _zero_args(n: int):
    return (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(n), np.zeros(n))


def random_sequence(
    rng: np.random.Generator,
    n: int,
    steps: int,
    *,
    qdd: bool,
    specific_force: bool,
    rotor_speeds: bool,
    rotor_range=(300.0, 900.0),
):
    """Random measurements: a random smooth motion plus white noise of random size."""
    t = np.arange(steps) * 1e-3
    out = []
    freq = rng.uniform(0.5, 4.0, size=(6 + 2 * n,))
    amp = rng.uniform(0.0, 1.0, size=freq.shape)
    noise = 10.0 ** rng.uniform(-4, -1)
    for tk in t:
        s = amp * np.sin(2 * np.pi * freq * tk)
        c = amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * tk)
        args = [
            s[0:3] + noise * rng.standard_normal(3),  # position
            c[0:3] + noise * rng.standard_normal(3),  # velocity
            0.4 * s[3:6] + noise * rng.standard_normal(3),  # euler
            c[3:6] + noise * rng.standard_normal(3),  # body rate
            s[6 : 6 + n] + noise * rng.standard_normal(n),  # q
            c[6 : 6 + n] + noise * rng.standard_normal(n),  # qd
        ]
        kw = {}
        if qdd:
            kw["qdd"] = rng.normal(0.0, 5.0, n)
        if specific_force:
            kw["specific_force"] = rng.normal(0.0, 3.0, 3) - 9.81 * E3
        if rotor_speeds:
            kw["rotor_speeds"] = rng.uniform(*rotor_range, 6)
        out.append((args, kw))
    return out


def _compare(e, r, floor=1.0, rtol=1e-9, what=""):
    last = e.last
    assert_close(last.body_rate, r.body_rate, floor, rtol, f"{what} body_rate")
    assert_close(last.body_rate_dot, r.body_rate_dot, floor, rtol, f"{what} body_rate_dot")
    assert_close(last.v_dot, r.v_dot, floor, rtol, f"{what} v_dot")
    assert_close(last.qdd, r.qdd, floor, rtol, f"{what} qdd")
    assert_close(last.r_oc_ddot, r.r_oc_ddot, floor, rtol, f"{what} r_oc_ddot")
    assert_close(last.F_dis, r.F_dis, floor, rtol, f"{what} F_dis")
    assert_close(last.tau_dis, r.tau_dis, floor, rtol, f"{what} tau_dis")
    if r.model_body_rate_dot is None:
        assert last.model_body_rate_dot is None
    else:
        assert_close(
            last.model_body_rate_dot,
            r.model_body_rate_dot,
            floor,
            rtol,
            f"{what} model_body_rate_dot",
        )


# ---------------------------------------------------------------------------
# (a) against the numpy reference
# ---------------------------------------------------------------------------
log_factor = st.floats(-1.0, 1.0).map(lambda x: 10.0**x)


@given(
    seed=st.integers(0, 2**32 - 1),
    qdd=st.booleans(),
    specific_force=st.booleans(),
    rotor_speeds=st.booleans(),
    exact=st.booleans(),
    dt=st.sampled_from([1e-3, 2e-3, 5e-4]),
    noise_scale=st.fixed_dictionaries({k: log_factor for k in NOISE_DEFAULTS}),
)
@settings(max_examples=25)
def test_filter_matches_numpy_reference_on_paper_platform(
    seed, qdd, specific_force, rotor_speeds, exact, dt, noise_scale
):
    """ω̇, v̇, q̈, ω, r̈_oc, F̂_dis, τ̂_dis and the model's ω̇ equal the numpy
    reference (kalman_reference.RefEstimator) to 1e-9 over 60 random steps, for
    every combination of optional measurements, both τ forms, several dt and
    noise parameters scaled by 0.1..10 from the defaults."""
    noise = {k: NOISE_DEFAULTS[k] * noise_scale[k] for k in NOISE_DEFAULTS}
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model, dt=dt, exact=exact, **noise)
    assert e.noise == pytest.approx(noise, rel=1e-15)
    r = RefEstimator(PAPER_DATA, dt=dt, exact=exact, noise=e.noise)
    rng = np.random.default_rng(seed)
    seq = random_sequence(
        rng, model.n_links, 60, qdd=qdd, specific_force=specific_force, rotor_speeds=rotor_speeds
    )
    for k, (args, kw) in enumerate(seq):
        f_hat, tau_hat = e.update(*args, **kw)
        ref = r.update(*args, **kw)
        np.testing.assert_array_equal(f_hat, e.last.F_dis)
        np.testing.assert_array_equal(tau_hat, e.last.tau_dis)
        _compare(e, ref, what=f"step {k}")


def test_frozen_filters_match_numpy_reference_through_dropouts():
    """The core freezes a filter's covariance once it reaches its fixed point
    (bit for bit, after about 850-1650 steps here) and reuses the gains:
    over 2100 steps, with the accelerometer missing at step 1800 and the
    rotor speeds at 1900 (each thaws the filters), every estimate still
    equals the reference's (which never freezes) to 1e-9, as in the short
    runs."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model, exact=True)
    r = RefEstimator(PAPER_DATA, dt=1e-3, exact=True, noise=e.noise)
    rng = np.random.default_rng(7)
    seq = random_sequence(
        rng, model.n_links, 2100, qdd=False, specific_force=True, rotor_speeds=True
    )
    del seq[1800][1]["specific_force"]
    del seq[1900][1]["rotor_speeds"]
    for k, (args, kw) in enumerate(seq):
        e.update(*args, **kw)
        ref = r.update(*args, **kw)
        if k % 50 == 0 or k >= 1600:
            _compare(e, ref, what=f"step {k}")


@given(
    data=model_dicts(),
    seed=st.integers(0, 2**32 - 1),
    exact=st.booleans(),
    rotor_speeds=st.booleans(),
)
@settings(max_examples=15)
def test_filter_matches_numpy_reference_on_random_platforms(data, seed, exact, rotor_speeds):
    """Same as above on random platforms (1..MAX_LINKS links, full inertia
    tensors, random gravity): the reference's numpy kinematics and the Rust
    core agree to 1e-9 on every estimate over 30 steps."""
    model = aerman.Model(data)
    e = aerman.DisturbanceEstimator(model, exact=exact)
    r = RefEstimator(data, dt=1e-3, exact=exact, noise=e.noise)
    rng = np.random.default_rng(seed)
    seq = random_sequence(
        rng,
        model.n_links,
        30,
        qdd=bool(seed % 2),
        specific_force=bool(seed % 3),
        rotor_speeds=rotor_speeds,
    )
    for k, (args, kw) in enumerate(seq):
        e.update(*args, **kw)
        _compare(e, r.update(*args, **kw), what=f"step {k}")


def test_reset_starts_afresh():
    """After reset() the estimator gives exactly what a fresh one gives for the
    same following measurements (state forgotten, covariance back to P0)."""
    model = aerman.load_model(PAPER_MODEL)
    rng = np.random.default_rng(7)
    seq = random_sequence(rng, model.n_links, 80, qdd=False, specific_force=True, rotor_speeds=True)
    used = aerman.DisturbanceEstimator(model)
    for args, kw in seq[:40]:
        used.update(*args, **kw)
    used.reset()
    assert used.last is None
    fresh = aerman.DisturbanceEstimator(model)
    for args, kw in seq[40:]:
        a = used.update(*args, **kw)
        b = fresh.update(*args, **kw)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(used.last.body_rate_dot, fresh.last.body_rate_dot)


def test_known_qdd_is_used_as_given():
    """A planner's q̈ replaces the joint filters' estimate: Estimate.qdd is the
    value passed in, and r̈_oc is the model's at the filtered joint state with it."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    r = RefEstimator(PAPER_DATA, noise=e.noise)
    for k in range(20):
        qdd = np.array([3.0 * math.sin(0.1 * k), -2.0 + 0.05 * k])
        args = (
            np.zeros(3),
            np.zeros(3),
            np.zeros(3),
            np.zeros(3),
            np.array([0.2, -1.0]) + 0.001 * k,
            np.array([0.5, -0.3]),
        )
        e.update(*args, qdd=qdd)
        ref = r.update(*args, qdd=qdd)
        np.testing.assert_array_equal(e.last.qdd, qdd)
        ip = model.inertia_params(ref.q, ref.qd, qdd)
        assert_close(e.last.r_oc_ddot, ip.r_oc_ddot, 1.0, 1e-9, "r_oc_ddot")


# ---------------------------------------------------------------------------
# (b) synthetic signals with known derivatives
# ---------------------------------------------------------------------------
def test_polynomial_signals_give_exact_derivatives():
    """The chains are integrators of order 3: for ω(t) linear, p(t) and q(t)
    quadratic (exact, noise-free measurements, no rotor speeds) the estimates
    of ω̇, v̇ and q̈ converge to the true constants; measured: error < 1e-10
    after 1 s (asserted < 1e-8 over 1.5-2 s)."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    alpha = np.array([0.7, -1.3, 2.0])
    w0 = np.array([0.1, 0.2, -0.3])
    acc = np.array([0.5, -0.8, 1.1])
    v0 = np.array([0.3, 0.0, -0.2])
    jacc = np.array([1.5, -2.5])
    worst = 0.0
    for k in range(2000):
        t = k * 1e-3
        e.update(
            v0 * t + 0.5 * acc * t * t,
            v0 + acc * t,
            np.zeros(3),
            w0 + alpha * t,
            np.array([0.1, -1.0]) + 0.5 * jacc * t * t,
            jacc * t,
        )
        if t >= 1.5:
            last = e.last
            err = np.concatenate([last.body_rate_dot - alpha, last.v_dot - acc, last.qdd - jacc])
            worst = max(worst, float(np.abs(err).max()))
    assert worst < 1e-8, worst


def _best_lag(est: np.ndarray, true: np.ndarray, lags: range) -> int:
    """The shift (samples) of ``true`` that best explains ``est`` (least squares);
    positive = the estimate lags the truth."""

    def cost(lag):
        if lag >= 0:
            a, b = est[lag:], true[: len(true) - lag]
        else:
            a, b = est[:lag], true[-lag:]
        return float(np.mean((a - b) ** 2))

    return min(lags, key=cost)


def _sinusoid_run(model, steps, specific_force=False):
    dt = 1e-3
    t = np.arange(steps) * dt
    aw, fw, pw = (
        np.array([0.5, 0.3, 0.2]),
        2 * np.pi * np.array([1.0, 1.5, 0.7]),
        np.array([0.1, 0.7, 1.3]),
    )
    ap, fp = np.array([0.2, 0.1, 0.3]), 2 * np.pi * np.array([0.8, 1.2, 0.5])
    aq, fq, q0 = np.array([0.78, 0.6]), np.array([2 * np.pi / 3, np.pi]), np.array([0.0, -1.2])
    e = aerman.DisturbanceEstimator(model)
    est = {"wd": [], "vd": [], "qdd": []}
    for tk in t:
        p = ap * np.sin(fp * tk)
        v = ap * fp * np.cos(fp * tk)
        a = -ap * fp**2 * np.sin(fp * tk)
        kw = {"specific_force": a - 9.81 * E3} if specific_force else {}
        e.update(
            p,
            v,
            np.zeros(3),
            aw * np.sin(fw * tk + pw),
            q0 + aq * np.sin(fq * tk),
            aq * fq * np.cos(fq * tk),
            **kw,
        )
        est["wd"].append(e.last.body_rate_dot)
        est["vd"].append(e.last.v_dot)
        est["qdd"].append(e.last.qdd)
    tt = t[:, None]
    true = {
        "wd": (aw * fw * np.cos(fw * tt + pw), aw * fw),
        "vd": (-ap * fp**2 * np.sin(fp * tt), ap * fp**2),
        "qdd": (-aq * fq**2 * np.sin(fq * tt), aq * fq**2),
    }
    return t, {k: np.array(v) for k, v in est.items()}, true


def test_sinusoids_bounded_error_and_lag():
    """Sinusoidal ω(t) (0.7-1.5 Hz), p(t) (0.5-1.2 Hz) and q(t) (0.33-0.5 Hz),
    exact measurements, default noise model, no rotor speeds or accelerometer:
    after 0.5 s the error of ω̇, v̇ and q̈ relative to each derivative's
    amplitude stays within bounds (measured 3.6 %, 3.0 %, 1.3 %; asserted 6 %,
    5 %, 2.5 %), the best-fit delay is between 0 and 10 ms (measured 0-4 ms):
    a causal filter lags and never leads, and the error is no larger in the
    last second than in the second after the transient (converged)."""
    model = aerman.load_model(PAPER_MODEL)
    t, est, true = _sinusoid_run(model, 3000)
    keep = t >= 0.5
    bounds = {"wd": 0.06, "vd": 0.05, "qdd": 0.025}
    for name, bound in bounds.items():
        e, (x, amp) = est[name], true[name]
        rel = np.abs(e - x)[keep].max(axis=0) / amp
        assert np.all(rel < bound), (name, rel)
        for i in range(e.shape[1]):
            lag = _best_lag(e[keep, i], x[keep, i], range(-20, 40))
            assert 0 <= lag <= 10, (name, i, lag)
        early = np.abs(e - x)[(t >= 0.5) & (t < 1.5)].max(axis=0)
        late = np.abs(e - x)[t >= 2.0].max(axis=0)
        assert np.all(late <= 1.1 * early + 1e-9), (name, early, late)


def test_accelerometer_removes_linear_lag():
    """With the accelerometer's specific force (f = Rᵀ(v̇ − g e3)) the v̇
    estimate follows the true acceleration closely (measured 3e-6 of the
    amplitude; asserted 1e-4), far better than from velocity alone."""
    model = aerman.load_model(PAPER_MODEL)
    t, est, true = _sinusoid_run(model, 1500, specific_force=True)
    keep = t >= 0.5
    x, amp = true["vd"]
    rel = np.abs(est["vd"] - x)[keep].max(axis=0) / amp
    assert np.all(rel < 1e-4), rel


# ---------------------------------------------------------------------------
# (c) the model pseudo-measurement against an independent solve
# ---------------------------------------------------------------------------
def probe_accelerations(model, inputs, exact=True):
    """Solve the coupled dynamics for (ω̇_b, v̇_n) by probing ``model.disturbance``:

    I_b ω̇ + ω × I_b ω = τ + τ_dis(ω̇, v̇)         (eq13 with the disturbance)
    m_s v̇ = m_s g e3 − F_t R e3 + F_dis(ω̇)       (eq12, thrust along −z_B)

    τ_dis and F_dis are affine in (ω̇, v̇), so the residual is A x + b; A and b
    are found from 7 evaluations and the 6×6 system is solved."""
    ib = np.asarray(model.uav_inertia)
    ms, g = model.mass_total, model.gravity
    w = inputs["body_rate"]
    rot = euler_zyx(inputs["euler"])
    thrust, torque = inputs["thrust"], inputs["torque"]

    def residual(x):
        wd, vd = x[:3], x[3:]
        f_dis, tau_dis = model.disturbance(
            inputs["q"], inputs["qd"], inputs["qdd"], inputs["euler"], w, wd, vd, exact=exact
        )
        r_rot = ib @ wd + np.cross(w, ib @ w) - torque - tau_dis
        r_lin = ms * vd - ms * g * E3 + thrust * rot @ E3 - f_dis
        return np.concatenate([r_rot, r_lin])

    b = residual(np.zeros(6))
    a = np.column_stack([residual(np.eye(6)[i]) - b for i in range(6)])
    x = np.linalg.solve(a, -b)
    return x[:3], x[3:]


@given(seed=st.integers(0, 2**32 - 1), qdd=st.booleans())
@settings(max_examples=20)
def test_model_body_rate_dot_solves_coupled_dynamics(seed, qdd):
    """Estimate.model_body_rate_dot equals (to 1e-9) the ω̇ that solves the
    coupled UAV-arm dynamics with the rotor wrench (eq22, docs/derivations.md#eq22) at
    the state the model used (filtered ω and joints, taken from the numpy
    reference of the filter), solved by probing ``model.disturbance(exact=True)``.
    Rotor speeds span min..max speed, so the torques are far from hover."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    r = RefEstimator(PAPER_DATA, noise=e.noise)
    rng = np.random.default_rng(seed)
    seq = random_sequence(
        rng,
        model.n_links,
        12,
        qdd=qdd,
        specific_force=False,
        rotor_speeds=True,
        rotor_range=(model.rotors.min_speed, model.rotors.max_speed),
    )
    for k, (args, kw) in enumerate(seq):
        e.update(*args, **kw)
        ref = r.update(*args, **kw)
        wd, vd = probe_accelerations(model, ref.model_inputs)
        scale = 1.0 + float(np.abs(wd).max())
        assert_close(e.last.model_body_rate_dot, wd, scale, 1e-9, f"step {k} model ω̇")
        # the reference's own Newton-Euler solve agrees with the probing one
        assert_close(
            ref.model_v_dot, vd, 1.0 + float(np.abs(vd).max()), 1e-9, f"step {k} reference model v̇"
        )


def test_rotor_wrench_in_reference_matches_notes_table():
    """The eq22 matrix used by the reference reproduces the hover thrust of the
    paper platform: equal speeds ω give F_t = 6 c_T ω² and zero torque."""
    rot = PAPER_DATA["rotors"]
    mix = mixer(rot["arm_length"], rot["thrust_coeff"], rot["torque_coeff"])
    w = np.full(6, 600.0)
    np.testing.assert_allclose(
        mix @ w**2, [6 * rot["thrust_coeff"] * 600.0**2, 0, 0, 0], atol=1e-12
    )


# ---------------------------------------------------------------------------
# (d) long runs
# ---------------------------------------------------------------------------
def _noisy_hover_run(model, steps, rng, rotor_speeds=None):
    e = aerman.DisturbanceEstimator(model, exact=True)
    out = np.empty((steps, 14))
    q0 = np.array([0.0, -1.5])
    for k in range(steps):
        f, tau = e.update(
            rng.normal(0, 1e-3, 3),
            rng.normal(0, 1e-2, 3),
            rng.normal(0, 1e-3, 3),
            rng.normal(0, 3e-3, 3),
            q0 + rng.normal(0, 5e-4, 2),
            rng.normal(0, 1e-2, 2),
            specific_force=-9.81 * E3 + rng.normal(0, 0.02, 3),
            rotor_speeds=rotor_speeds,
        )
        last = e.last
        out[k] = np.concatenate([last.body_rate_dot, last.v_dot, last.qdd, f, tau])
    return out


@pytest.mark.parametrize("with_rotors", [False, True])
def test_long_noisy_run_stays_finite_and_stationary(with_rotors):
    """10⁴ steps of hover with the noise of a real vehicle: every output is
    finite, the RMS of every estimate over the last 4000 steps is within ±30 %
    of its RMS over steps 2000-6000 (no drift or blow-up), and the ω̇ noise is
    small (measured RMS 0.06 rad/s²; asserted < 0.3)."""
    model = aerman.load_model(PAPER_MODEL)
    rng = np.random.default_rng(3)
    speeds = None
    if with_rotors:
        hover = math.sqrt(model.mass_total * model.gravity / (6 * model.rotors.thrust_coeff))
        speeds = np.full(6, hover)
    out = _noisy_hover_run(model, 10_000, rng, speeds)
    assert np.all(np.isfinite(out))
    mid = out[2000:6000]
    late = out[6000:]
    rms_mid = np.sqrt(np.mean((mid - mid.mean(0)) ** 2, axis=0))
    rms_late = np.sqrt(np.mean((late - late.mean(0)) ** 2, axis=0))
    assert np.all(rms_late < 1.3 * rms_mid + 1e-12), (rms_mid, rms_late)
    assert np.all(rms_late > rms_mid / 1.3 - 1e-12), (rms_mid, rms_late)
    assert np.all(rms_late[:3] < 0.3), rms_late[:3]


def test_gain_after_long_run_equals_reference_riccati():
    """The filter is linear in its measurements, so perturbing only the last
    gyro sample by δ moves ω̂ and ω̇̂ by k₀ δ and k₁ δ, with k the Kalman gain
    of that step; perturbing the last velocity sample moves v̇̂ by the
    velocity gain k₂. After 10⁴ steps these gains equal (to 1e-9) the gains
    of the reference's covariance recursion (predict + sequential Joseph
    updates from 100 I), i.e. the Rust covariance is still the symmetric
    positive-definite solution of that recursion."""
    model = aerman.load_model(PAPER_MODEL)
    steps, delta = 10_000, 1e-3
    rng = np.random.default_rng(11)
    meas = [
        (rng.normal(0, 1e-3, 3), rng.normal(0, 1e-2, 3), rng.normal(0, 3e-3, 3))
        for _ in range(steps)
    ]
    q, qd = np.array([0.3, -1.2]), np.zeros(2)
    a = aerman.DisturbanceEstimator(model)
    b = aerman.DisturbanceEstimator(model)
    nz = a.noise
    for k, (p, v, w) in enumerate(meas):
        a.update(p, v, np.zeros(3), w, q, qd)
        if k < steps - 1:
            b.update(p, v, np.zeros(3), w, q, qd)
        else:
            b.update(
                p, v + np.array([delta, 0, 0]), np.zeros(3), w + np.array([delta, 0, 0]), q, qd
            )
    d_rate = (b.last.body_rate[0] - a.last.body_rate[0]) / delta
    d_rate_dot = (b.last.body_rate_dot[0] - a.last.body_rate_dot[0]) / delta
    d_vdot = (b.last.v_dot[0] - a.last.v_dot[0]) / delta

    rate = Chain(1e-3, nz["jerk_angular"])
    pos = Chain(1e-3, nz["jerk_linear"])
    for _ in range(steps):
        rate.predict()
        s = rate.p[0, 0] + nz["gyro"] ** 2
        k_rate = rate.p[:, 0] / s
        rate.update(0, 0.0, nz["gyro"] ** 2)
        pos.predict()
        pos.update(0, 0.0, nz["position"] ** 2)
        s = pos.p[1, 1] + nz["velocity"] ** 2
        k_vel = pos.p[:, 1] / s
        pos.update(1, 0.0, nz["velocity"] ** 2)
        for c in (rate, pos):
            assert np.array_equal(c.p, c.p.T)
    assert np.linalg.eigvalsh(rate.p).min() > 0 and np.linalg.eigvalsh(pos.p).min() > 0
    assert d_rate == pytest.approx(k_rate[0], rel=1e-8)
    assert d_rate_dot == pytest.approx(k_rate[1], rel=1e-8)
    assert d_vdot == pytest.approx(k_vel[2], rel=1e-8)
