"""The PX4-style baseline (aerman.baseline): equilibrium, signs, integral action,
anti-windup and refused inputs, on a rigid body written here with numpy."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import aerman
from aerman import _core
from aerman.baseline import (
    Baseline,
    BaselineGains,
    BaselineStep,
    authority,
    full_thrust,
    unit_torque,
)

Arr = npt.NDArray[np.float64]
Force = Callable[[float], Arr]

DT = 0.001
ZERO = np.zeros(3)


@pytest.fixture(scope="module")
def model(paper_model: Any) -> Any:
    return paper_model


# ---- a 6-DoF rigid body with the model's m_s and I_b --------------------------------
def _expm_so3(w: Arr) -> Arr:
    th = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        out: Arr = np.eye(3) + k
        return out
    rot: Arr = np.eye(3) + math.sin(th) / th * k + (1.0 - math.cos(th)) / th**2 * (k @ k)
    return rot


def _euler(r: Arr) -> Arr:
    out: Arr = np.array(
        [math.atan2(r[2, 1], r[2, 2]), -math.asin(r[2, 0]), math.atan2(r[1, 0], r[0, 0])]
    )
    return out


def _none(t: float) -> Arr:
    return ZERO


def last(c: Baseline) -> BaselineStep:
    """The step record (there is one after any step)."""
    assert c.last is not None
    return c.last


def fly_rigid(
    model: Any,
    ctrl: Baseline,
    seconds: float,
    force: Force = _none,
    torque: Force = _none,
    setpoint: tuple[float, float, float] = (0.0, 0.0, 0.0),
    record: Callable[[float, Arr, Baseline], None] | None = None,
) -> tuple[Arr, Arr, Arr, Arr]:
    """Semi-implicit Euler at DT: m v̇ = m g e3 − F R e3 + f_ext (NED), I ω̇ = τ − ω×Iω + τ_ext (Σ_B).
    The rotor wrench is eq22 of the commanded speeds (``_core.rotor_wrench``)."""
    m, g = model.mass_total, model.gravity
    inertia = np.array(model.uav_inertia)
    inv = np.linalg.inv(inertia)
    p, v, w = np.zeros(3), np.zeros(3), np.zeros(3)
    r = np.eye(3)
    for k in range(round(seconds / DT)):
        t = k * DT
        speeds = ctrl.step(p, v, _euler(r), w, setpoint)
        f_t, tau = _core.rotor_wrench(model, speeds)
        acc = g * np.array([0.0, 0.0, 1.0]) - f_t * r[:, 2] / m + force(t) / m
        wdot = inv @ (tau - np.cross(w, inertia @ w) + torque(t))
        v = v + acc * DT
        p = p + v * DT
        w = w + wdot * DT
        r = r @ _expm_so3(w * DT)
        if record is not None:
            record(t, p, ctrl)
    return p, v, r, w


# ---- equilibrium and conversion ------------------------------------------------------
def test_hover_equilibrium_is_weight_and_no_torque(model: Any) -> None:
    c = Baseline(model)
    speeds = c.step(ZERO, ZERO, ZERO, ZERO, ZERO)
    first = last(c)
    w = model.mass_total * model.gravity
    assert abs(first.thrust - w) <= 1e-9 * w
    assert np.abs(first.torque).max() <= 1e-9
    thrust, torque = _core.rotor_wrench(model, speeds)
    assert abs(thrust - w) <= 1e-9 * w and np.abs(torque).max() <= 1e-9
    # a second step at rest changes nothing (integrators and filters stay at zero)
    c.step(ZERO, ZERO, ZERO, ZERO, ZERO)
    assert abs(last(c).thrust - w) <= 1e-9 * w and np.abs(last(c).torque).max() <= 1e-9


def test_unit_torque_is_the_hexrotor_full_scale(model: Any) -> None:
    """PX4's normalised mixer on the eq22 hex: a unit roll/pitch command swings the
    rotors at |y| = d (or the matching x) across their full thrust range, so
    τ = 3 T_max d; a unit yaw command gives 6 c_τ ω_max²."""
    r = model.rotors
    t_max = r.thrust_coeff * r.max_speed**2
    expect = [
        3 * t_max * r.arm_length,
        3 * t_max * r.arm_length,
        6 * r.torque_coeff * r.max_speed**2,
    ]
    np.testing.assert_allclose(unit_torque(model), expect, rtol=1e-12)
    np.testing.assert_allclose(
        authority(model), np.array(expect) / np.diag(model.uav_inertia), rtol=1e-12
    )
    g = BaselineGains.px4_defaults(model)
    assert g.MC_ROLLRATE_P == pytest.approx(0.15 * expect[0] / model.uav_inertia[0][0])
    assert g.MC_YR_INT_LIM == pytest.approx(0.3 * expect[2] / model.uav_inertia[2][2])
    assert g.MPC_XY_VEL_P_ACC == 1.8  # already physical in PX4
    assert g.MPC_THR_HOVER * full_thrust(model) == pytest.approx(
        model.mass_total * model.gravity, rel=1e-12
    )


# ---- signs ------------------------------------------------------------------------------
def _thrust_dir(c: Baseline) -> Arr:
    out: Arr = -_core.rotation_zyx(last(c).euler_sp)[:, 2]
    return out


@pytest.mark.parametrize("axis", [0, 1])
def test_horizontal_error_tilts_the_thrust_back(model: Any, axis: Any) -> None:
    """+x (+y) position error: −x (−y) acceleration set point, and the attitude set
    point tilts the thrust −R e3 towards −x (−y): pitch up (roll left)."""
    c = Baseline(model)
    p = np.zeros(3)
    p[axis] = 0.2
    c.step(p, ZERO, ZERO, ZERO, ZERO)
    assert last(c).acc_sp[axis] < 0.0 and abs(last(c).acc_sp[1 - axis]) < 1e-12
    assert _thrust_dir(c)[axis] < -1e-3
    if axis == 0:
        assert last(c).euler_sp[1] > 0.0  # pitch up
    else:
        assert last(c).euler_sp[0] < 0.0  # roll left
    # and the thrust keeps hover's vertical part
    assert last(c).thrust * (-_thrust_dir(c)[2]) == pytest.approx(
        model.mass_total * model.gravity, rel=1e-9
    )


def test_vertical_error_changes_thrust(model: Any) -> None:
    c = Baseline(model)
    w = model.mass_total * model.gravity
    c.step([0.0, 0.0, 0.2], ZERO, ZERO, ZERO, ZERO)  # 0.2 m below the set point (NED)
    assert last(c).acc_sp[2] < 0.0 and last(c).thrust > w
    c.reset()
    c.step([0.0, 0.0, -0.2], ZERO, ZERO, ZERO, ZERO)
    assert last(c).acc_sp[2] > 0.0 and last(c).thrust < w


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_attitude_error_gives_restoring_torque(model: Any, axis: Any) -> None:
    """A positive roll (pitch, yaw) error gives a negative torque on that axis only."""
    c = Baseline(model)
    e = np.zeros(3)
    e[axis] = 0.1
    c.step(ZERO, ZERO, e, ZERO, ZERO)
    tau = last(c).torque
    assert tau[axis] < 0.0
    others = [i for i in range(3) if i != axis]
    assert np.abs(tau[others]).max() <= 1e-6 * abs(tau[axis])


def test_yaw_rate_set_point_follows_px4_yaw_weight(model: Any) -> None:
    """Yaw error e alone: PX4 rotates by w e (w = MC_YAW_WEIGHT) with gain MC_YAW_P / w,
    so the rate set point is −MC_YAW_P · 2 sin(w e / 2) / w."""
    g = BaselineGains.px4_defaults(model)
    c = Baseline(model, g)
    c.step(ZERO, ZERO, [0.0, 0.0, 0.1], ZERO, ZERO)
    w = g.MC_YAW_WEIGHT
    expect = -g.MC_YAW_P * 2.0 * math.sin(w * 0.1 / 2.0) / w
    assert last(c).rate_sp[2] == pytest.approx(expect, rel=1e-9)
    assert np.abs(last(c).rate_sp[:2]).max() < 1e-12


# ---- integral action ---------------------------------------------------------------------
def test_integrators_remove_constant_force_and_torque(model: Any) -> None:
    """5 % of the weight pushing down and a constant torque (N m, Σ_B) on all axes:
    after 10 s the position error is below 2 mm. Position and velocity gains are
    PX4's defaults × 2 (measured 0.35 mm; bound also 0.7 mm = 2x): with the
    defaults themselves the slowest vertical mode (time constant ~2.2 s) still
    leaves 1.95 mm at 10 s. The P-only loops would leave 60 mm (next test)."""
    w = model.mass_total * model.gravity
    force = np.array([0.0, 0.0, 0.05 * w])
    torque = np.array([0.05, -0.04, 0.02])
    c = Baseline(model, BaselineGains.px4_defaults(model).scaled(position=2.0, velocity=2.0))
    p, v, _r, _ = fly_rigid(model, c, 10.0, force=lambda t: force, torque=lambda t: torque)
    assert np.linalg.norm(p) < 2e-3, p
    assert np.linalg.norm(p) < 0.7e-3, p
    assert np.linalg.norm(v) < 1e-3
    ints = last(c).integrators
    # the vertical velocity integrator carries the 5 % (0.05 g of acceleration)
    assert ints.velocity[2] == pytest.approx(-0.05 * model.gravity, rel=0.05)
    # the rate integrators carry the torque (τ = I_b u)
    np.testing.assert_allclose(
        np.array(model.uav_inertia) @ ints.rate, -torque, rtol=0.05, atol=2e-3
    )


def test_without_integrators_the_force_leaves_an_offset(model: Any) -> None:
    """The same flight with both integrators at zero gain keeps an offset: the
    test above is not passing by the P terms alone."""
    g = BaselineGains.px4_defaults(model, MPC_Z_VEL_I_ACC=0.0, MPC_XY_VEL_I_ACC=0.0)
    w = model.mass_total * model.gravity
    c = Baseline(model, g)
    p, *_ = fly_rigid(model, c, 10.0, force=lambda t: np.array([0.0, 0.0, 0.05 * w]))
    # offset = 0.05 g / (MPC_Z_P · MPC_Z_VEL_P_ACC) = 0.12 m
    assert p[2] == pytest.approx(0.05 * model.gravity / (1.0 * 4.0), rel=0.02)


# ---- anti-windup ----------------------------------------------------------------------
def test_thrust_saturation_does_not_wind_up(model: Any) -> None:
    """2 s of a downward push the rotors cannot carry (1.8 × weight in all, above
    the full thrust), then released. Measured: thrust at MPC_THR_MAX for 2.7 s,
    6.5 m pushed down; the vertical integrator peaks at 0.94 m/s² (limit g), the
    rate integrators stay within theirs, the climb back (at MPC_Z_VEL_MAX_UP)
    does not overshoot (bound 5 cm) and 9 s after the release 27 mm are left
    (bound 6 cm)."""
    w = model.mass_total * model.gravity
    assert 1.8 * w > full_thrust(model)
    g = BaselineGains.px4_defaults(model)
    lim_rate = np.array([g.MC_RR_INT_LIM, g.MC_PR_INT_LIM, g.MC_YR_INT_LIM])
    c = Baseline(model, g)
    f_max = g.MPC_THR_MAX * full_thrust(model)
    seen = {"vz": 0.0, "rate": 0.0, "sat": 0, "low": 0.0, "high": 0.0}

    def record(t: float, p: Arr, ctrl: Baseline) -> None:
        ints = last(ctrl).integrators
        seen["vz"] = max(seen["vz"], abs(ints.velocity[2]))
        seen["rate"] = max(seen["rate"], float(np.max(np.abs(ints.rate) / lim_rate)))
        seen["sat"] += int(last(ctrl).thrust >= f_max * (1.0 - 1e-9))  # MPC_THR_MAX reached
        if t > 1.0:
            seen["low"] = max(seen["low"], p[2])
        if t > 3.0:
            seen["high"] = max(seen["high"], -p[2])

    push = np.array([0.0, 0.0, 0.8 * w])
    p, _v, *_ = fly_rigid(
        model, c, 12.0, force=lambda t: push if 1.0 <= t < 3.0 else ZERO, record=record
    )
    assert seen["sat"] > 1500  # the thrust really was saturated most of the 2 s
    assert seen["low"] > 0.5  # and the vehicle was pushed down
    assert seen["vz"] <= model.gravity * (1 + 1e-12)
    assert seen["rate"] <= 1.0 + 1e-12
    assert seen["high"] < 0.05, seen
    assert np.linalg.norm(p) < 0.06


def test_rate_integrator_stops_on_allocation_saturation(model: Any) -> None:
    """Hold a 0.6 rad roll error with the vehicle clamped (rate zero): the roll
    torque demand exceeds what the rotors can give; once the allocator reports
    it, the roll integrator stops growing and stays inside MC_RR_INT_LIM."""
    g = BaselineGains.px4_defaults(model)
    c = Baseline(model, g)
    ints, sats = [], []
    for _ in range(2000):
        c.step(ZERO, ZERO, [-0.6, 0.0, 0.0], ZERO, ZERO)
        ints.append(last(c).integrators.rate[0])
        sats.append(last(c).saturation["roll_pitch"][0])
    ints_a, sats_a = np.array(ints), np.array(sats)
    assert sats_a[-1] > 0.0  # positive roll torque not delivered
    first = int(np.argmax(sats_a > 0.0))
    assert first < 1000
    assert np.all(np.abs(ints_a) <= g.MC_RR_INT_LIM * (1 + 1e-12))
    # after the first saturated step, the integrator does not grow any further
    assert ints_a[-1] <= ints_a[first + 1] + 1e-12


# ---- refused input ------------------------------------------------------------------------
@pytest.mark.parametrize("arg", ["position", "velocity", "euler", "body_rate", "setpoint_position"])
@pytest.mark.parametrize("bad", [[np.nan, 0.0, 0.0], [0.0, 0.0], [[0.0, 0.0, 0.0]], "xyz"])
def test_bad_vector_raises_naming_argument(model: Any, arg: Any, bad: Any) -> None:
    c = Baseline(model)
    kw: dict[str, Any] = dict(
        position=ZERO, velocity=ZERO, euler=ZERO, body_rate=ZERO, setpoint_position=ZERO
    )
    kw[arg] = bad
    with pytest.raises(ValueError, match=arg):
        c.step(**kw)


@pytest.mark.parametrize("arg", ["setpoint_yaw", "setpoint_yawspeed"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, "a", None])
def test_bad_scalar_raises_naming_argument(model: Any, arg: Any, bad: Any) -> None:
    c = Baseline(model)
    with pytest.raises(ValueError, match=arg):
        kw: dict[str, Any] = {arg: bad}
        c.step(ZERO, ZERO, ZERO, ZERO, ZERO, **kw)


@pytest.mark.parametrize("arg", ["setpoint_velocity", "setpoint_acceleration"])
def test_bad_feed_forward_raises_naming_argument(model: Any, arg: Any) -> None:
    c = Baseline(model)
    with pytest.raises(ValueError, match=arg):
        kw: dict[str, Any] = {arg: [0.0, np.inf, 0.0]}
        c.step(ZERO, ZERO, ZERO, ZERO, ZERO, **kw)


@pytest.mark.parametrize(
    "field, value",
    [
        ("MPC_XY_P", math.nan),
        ("MC_ROLLRATE_P", -1.0),
        ("MPC_THR_HOVER", 1.2),
        ("MC_YAW_WEIGHT", 0.0),
        ("MPC_TILTMAX_AIR", 95.0),
    ],
)
def test_bad_gain_raises_naming_field(model: Any, field: Any, value: Any) -> None:
    with pytest.raises(ValueError, match=field):
        BaselineGains.px4_defaults(model, **{field: value})


def test_bad_dt_and_gains_refused(model: Any) -> None:
    with pytest.raises(ValueError, match="dt"):
        Baseline(model, dt=0.0)
    with pytest.raises(ValueError, match="gains"):
        Baseline(model, gains={"MPC_XY_P": 1.0})  # type: ignore[arg-type]


def test_joint_measurements_are_ignored(model: Any) -> None:
    a, b = Baseline(model), Baseline(model)
    wa = a.step([0.01, 0.0, 0.0], ZERO, ZERO, ZERO, ZERO)
    wb = b.step([0.01, 0.0, 0.0], ZERO, ZERO, ZERO, ZERO, q=[0.3, -0.5], qd=[1.0, 0.5])
    np.testing.assert_array_equal(wa, wb)


def test_reset_restores_the_first_step(model: Any) -> None:
    c = Baseline(model)
    w0 = c.step([0.05, -0.02, 0.01], [0.1, 0.0, 0.0], [0.02, 0.0, 0.1], [0.1, 0.0, 0.0], ZERO)
    for _ in range(50):
        c.step([0.05, -0.02, 0.01], [0.1, 0.0, 0.0], [0.02, 0.0, 0.1], [0.1, 0.0, 0.0], ZERO)
    c.reset()
    w1 = c.step([0.05, -0.02, 0.01], [0.1, 0.0, 0.0], [0.02, 0.0, 0.1], [0.1, 0.0, 0.0], ZERO)
    np.testing.assert_array_equal(w0, w1)


def test_is_importable_from_the_package() -> None:
    import aerman.baseline as b

    assert b.Baseline is Baseline
    assert aerman.load_model is not None


# ---- margins -----------------------------------------------------------------------------
def test_loop_gain_matches_scipy_for_the_vertical_pd_loop(model: Any) -> None:
    """The z loop with the velocity I and D off and no filters is
    ``L = (K_v K_p P_pos + K_v P_vel) z^-d`` with the ZOH of 1/s², 1/s written here
    as polynomials and evaluated by ``scipy.signal.dlti`` (independent code)."""
    from scipy import signal

    from aerman.baseline.margins import loop_gain

    g = BaselineGains.px4_defaults(model, MPC_Z_VEL_I_ACC=0.0, MPC_VELD_LP=0.0)
    kp, kv, d = g.MPC_Z_P, g.MPC_Z_VEL_P_ACC, 1
    omega = np.logspace(-2, math.log10(math.pi / DT * 0.99), 300)
    # P_pos = T² (z + 1) / (2 (z − 1)²), P_vel = T / (z − 1); times z^-1 for the delay
    num = np.polyadd(kv * kp * DT**2 / 2 * np.array([1.0, 1.0]), kv * DT * np.array([1.0, -1.0]))
    den = np.polymul([1.0, -2.0, 1.0], [1.0, 0.0])
    _, h = signal.dlti(num, den, dt=DT).freqresp(w=omega * DT)
    ours = loop_gain(g, "z", omega, DT, model.gravity, 0.0, d)
    # round-off near the double pole at z = 1 is ~5e-7 relative at 0.01 rad/s
    np.testing.assert_allclose(ours, h, rtol=1e-5)


def _fly_delayed(model: Any, gains: BaselineGains, delay: int, seconds: float = 4.0) -> float:
    """Rigid body with every measurement ``delay`` steps old, started with a roll
    rate of 0.05 rad/s: the ratio of |roll rate| peaks, last second / first."""
    mass, grav = model.mass_total, model.gravity
    inertia = np.array(model.uav_inertia)
    inv = np.linalg.inv(inertia)
    c = Baseline(model, gains)
    p, v, w, r = np.zeros(3), np.zeros(3), np.array([0.05, 0.0, 0.0]), np.eye(3)
    hist, early, late = [], 0.0, 0.0
    n = round(seconds / DT)
    for k in range(n):
        hist.append((p.copy(), v.copy(), _euler(r), w.copy()))
        meas = hist[max(0, k - delay)]
        speeds = c.step(meas[0], meas[1], meas[2], meas[3], ZERO)
        f_t, tau = _core.rotor_wrench(model, speeds)
        v = v + (grav * np.array([0.0, 0.0, 1.0]) - f_t * r[:, 2] / mass) * DT
        p = p + v * DT
        w = w + inv @ (tau - np.cross(w, inertia @ w)) * DT
        r = r @ _expm_so3(w * DT)
        if abs(w[0]) > 50.0:
            return math.inf
        if k < 1000:
            early = max(early, abs(w[0]))
        if k >= n - 1000:
            late = max(late, abs(w[0]))
    return late / early


def test_delay_margin_holds_in_the_time_domain(model: Any) -> None:
    """The x/y delay margin of the linear analysis (no computation delay, as this
    rigid body) predicts the nonlinear loop: 0.9 × the margin of measurement
    delay decays (measured ratio 0.003), 1.1 × grows (measured 7)."""
    from aerman.baseline.margins import margins

    g = BaselineGains.px4_defaults(model)
    dm = margins(g, DT, model.gravity, 0.0, 0)["y"].delay_s
    assert 0.03 < dm < 0.08  # PX4 defaults on this vehicle: ~53 ms
    assert _fly_delayed(model, g, round(0.9 * dm / DT)) < 0.1
    assert _fly_delayed(model, g, round(1.1 * dm / DT)) > 2.0


# ---- the hover flight and the search -------------------------------------------------------
def test_fly_hover_flies_the_mujoco_plant(model: Any) -> None:
    """3 s of period 1 in MuJoCo at PX4's defaults: airborne, statistics after the
    first 2 s; the arm's motion moves the vehicle by centimetres (PX4's defaults
    give 30 mm mean |e_x| over 10 s, docs/baseline.md), not by nothing."""
    from aerman.baseline import fly_hover

    r = fly_hover(model, period=1, duration=3.0)
    assert r.airborne and r.t.shape == (3000,)
    assert 1e-3 < r.cost < 0.3
    assert r.cost == pytest.approx(float(r.mean_abs[0] + r.mean_abs[1]))
    with pytest.raises(ValueError, match="period"):
        fly_hover(model, period=3)


def test_search_refuses_candidates_below_the_margins_unflown(model: Any) -> None:
    """Rate gains × 3 on the search start leave 7 ms of delay margin (< 10 ms):
    refused without a flight and never chosen; × 1 (52 ms) is flown and chosen."""
    from aerman.baseline import search_base, search_gains

    best, cands = search_gains(model, grid=((1.0,), (1.0,), (1.0,), (1.0, 3.0)), duration=2.5)
    assert [c.scales[3] for c in cands] == [1.0, 3.0]
    flown, refused = cands
    assert len(flown.costs) == 2 and math.isfinite(flown.cost) and flown.delay_s > 0.04
    assert refused.costs == () and refused.cost == math.inf and refused.delay_s < 0.010
    assert best == search_base(model)
    with pytest.raises(ValueError, match="no candidate"):
        search_gains(model, grid=((1.0,), (1.0,), (1.0,), (3.0,)))


def test_published_realistic_set_keeps_the_margins_and_flies_the_realistic_case(
    model: Any,
) -> None:
    """The ``realistic`` set (docs/baseline.md, the search in the realistic
    default case) keeps the margins it was searched under at 50 ms (x, y:
    45.1°, 26.5 ms measured; z 49.8°, 65.1 ms) and holds the realistic
    default case for 3 s of period 1: cost 20.7 mm measured over its last
    second (bound 36 mm; the ``lag`` set, searched in the lag-free plant, gives
    69 mm there)."""
    from aerman.baseline import GAIN_SETS, fly_hover, margins, published_gains
    from aerman.baseline.hover import realistic_fly

    nominal, fly = realistic_fly(model)
    g = published_gains(nominal)
    assert g == published_gains(nominal, "realistic")
    m = margins(g, DT, nominal.gravity, 0.05, 1)
    for axis in ("x", "y", "z"):
        assert m[axis].phase_deg >= 45.0 and m[axis].delay_s >= 0.010
    assert m["x"].phase_deg == pytest.approx(45.1, abs=0.1)
    r = fly_hover(nominal, g, period=1, duration=3.0, **fly)
    assert r.airborne and r.cost < 0.036
    assert set(GAIN_SETS) == {"auto", "px4", "tuned", "lag", "realistic"}
    with pytest.raises(ValueError, match="gains: expected one of"):
        published_gains(nominal, "stiff")
