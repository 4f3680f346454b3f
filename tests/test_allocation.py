"""eq22 allocation: ``aerman.rotor_wrench`` and ``aerman.allocate``.

Oracles, all in numpy/scipy here:

* the eq22 matrix built from the rotor table (docs/derivations.md#eq22)
  (``kalman_reference.mixer``);
* its minimum-norm inverse (numpy ``pinv``) to pick demands the allocator can
  meet without touching a limit;
* linear programs (``scipy.optimize.linprog``) over the rotor thrusts within
  ``[c_T ω_min², c_T ω_max²]`` for what is feasible at each priority level:
  the largest roll/pitch torque in a direction, the thrust range that keeps a
  roll/pitch demand, the largest yaw torque that keeps roll/pitch and thrust.

The documented order (``allocation/mod.rs``): roll and pitch are kept first,
then thrust, then yaw; speeds stay within [min_speed, max_speed]; the
saturation report is demanded − delivered.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import aerman
from conftest import PAPER_MODEL
from kalman_reference import mixer


def _f(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


def _mix(model):
    r = model.rotors
    return mixer(r.arm_length, r.thrust_coeff, r.torque_coeff)


def _limits(model):
    r = model.rotors
    return r.min_speed**2, r.max_speed**2


def delivered(model, speeds):
    """[F_t, τx, τy, τz] of the speeds by the numpy eq22 matrix."""
    return _mix(model) @ (np.asarray(speeds) ** 2)


def _sat_vector(sat):
    return np.array([sat["thrust"], sat["roll_pitch"][0], sat["roll_pitch"][1], sat["yaw"]])


def _lp(model, c, a_eq=None, b_eq=None, extra_var=False):
    """linprog over rotor thrusts f_i = c_T ω_i² in their limits (N), which
    keeps the problem well scaled; returns the optimal f (and the extra
    variable when asked)."""
    r = model.rotors
    m = _mix(model) / r.thrust_coeff  # maps f_i to [F_t, τx, τy, τz]
    lo, hi = r.thrust_coeff * r.min_speed**2, r.thrust_coeff * r.max_speed**2
    bounds = [(lo, hi)] * 6 + ([(0.0, None)] if extra_var else [])
    res = linprog(
        c, A_eq=a_eq if a_eq is not None else None, b_eq=b_eq, bounds=bounds, method="highs"
    )
    assert res.status == 0, res.message
    return m, res.x


def lp_max_roll_pitch(model, direction):
    """Largest s with τ_xy = s d deliverable by some rotor command (thrust and yaw free)."""
    r = model.rotors
    m = _mix(model) / r.thrust_coeff
    a = np.zeros((2, 7))
    a[:, :6] = m[1:3]
    a[:, 6] = -np.asarray(direction)
    c = np.zeros(7)
    c[6] = -1.0
    _, x = _lp(model, c, a, np.zeros(2), extra_var=True)
    return float(x[6])


def lp_thrust_range(model, tau_xy):
    """(min, max) thrust of rotor commands that deliver τ_xy exactly (yaw free)."""
    r = model.rotors
    m = _mix(model) / r.thrust_coeff
    _, xmin = _lp(model, m[0], m[1:3], tau_xy)
    _, xmax = _lp(model, -m[0], m[1:3], tau_xy)
    return float(m[0] @ xmin), float(m[0] @ xmax)


def lp_yaw_range(model, thrust, tau_xy):
    """(min, max) yaw torque of rotor commands delivering thrust and τ_xy exactly."""
    r = model.rotors
    m = _mix(model) / r.thrust_coeff
    b = np.array([thrust, tau_xy[0], tau_xy[1]])
    _, xmin = _lp(model, m[3], m[:3], b)
    _, xmax = _lp(model, -m[3], m[:3], b)
    return float(m[3] @ xmin), float(m[3] @ xmax)


# ---------------------------------------------------------------------------
# eq22
# ---------------------------------------------------------------------------
@given(
    speeds=st.lists(_f(0.0, 1500.0), min_size=6, max_size=6).map(np.array),
    arm=_f(0.1, 1.0),
    ct=_f(1e-6, 1e-4),
    cq=_f(1e-8, 1e-5),
)
@settings(max_examples=40)
def test_rotor_wrench_is_eq22_of_rotor_table(speeds, arm, ct, cq):
    """rotor_wrench equals the eq22 matrix of the rotor table (docs/derivations.md#eq22)
    (F_t = Σ c_T ω², τx = −Σ y_i c_T ω², τy = Σ x_i c_T ω², τz = Σ s_i c_τ ω²)
    to 1e-12 relative, for random speeds and rotor parameters."""
    import tomllib

    data = tomllib.loads(PAPER_MODEL.read_text())
    data["rotors"].update(arm_length=arm, thrust_coeff=ct, torque_coeff=cq)
    model = aerman.Model(data)
    thrust, torque = aerman.rotor_wrench(model, speeds)
    expect = mixer(arm, ct, cq) @ speeds**2
    scale = ct * float(np.sum(speeds**2)) * (1.0 + arm) + 1e-300
    np.testing.assert_allclose(np.r_[thrust, torque], expect, atol=1e-12 * scale)


def test_rotor_wrench_single_rotor_signs(model):
    """One rotor at a time, read against the table: rotor 1 (y = +d) rolls
    negative, rotor 3 (x = +√3/2 d) pitches positive, and the yaw signs are
    −, +, −, +, +, − for rotors 1..6."""
    r = model.rotors
    w = 600.0
    f = r.thrust_coeff * w * w
    yaw_signs = []
    for i in range(6):
        s = np.zeros(6)
        s[i] = w
        thrust, torque = aerman.rotor_wrench(model, s)
        assert thrust == pytest.approx(f, rel=1e-14)
        yaw_signs.append(np.sign(torque[2]))
        if i == 0:
            assert torque[0] == pytest.approx(-r.arm_length * f, rel=1e-12)
            assert abs(torque[1]) < 1e-12
        if i == 2:
            assert torque[1] == pytest.approx(math.sqrt(3) / 2 * r.arm_length * f, rel=1e-12)
            assert torque[0] == pytest.approx(0.5 * r.arm_length * f, rel=1e-12)
    assert yaw_signs == [-1, 1, -1, 1, 1, -1]


@pytest.mark.parametrize(
    "bad", [np.zeros(5), np.zeros((6, 1)), np.array([1, 2, 3, 4, 5, math.nan])]
)
def test_rotor_wrench_bad_input(model, bad):
    """Wrong shape or NaN speeds are refused naming rotor_speeds."""
    with pytest.raises(ValueError, match=r"^rotor_speeds:"):
        aerman.rotor_wrench(model, bad)


# ---------------------------------------------------------------------------
# round trip
# ---------------------------------------------------------------------------
@given(t=_f(0.6, 1.4), txy=st.tuples(_f(-2.0, 2.0), _f(-2.0, 2.0)), tz=_f(-0.4, 0.4))
@settings(max_examples=100)
def test_round_trip_of_feasible_demands(model, t, txy, tz):
    """Demands around hover (0.6-1.4 m_s g, |τx|, |τy| ≤ 2 N m, |τz| ≤ 0.4 N m)
    whose minimum-norm rotor command (numpy pinv of eq22) lies inside the
    rotor limits: allocate() returns speeds that rotor_wrench maps back to the
    demand to 1e-9 (relative to the hover thrust), with every deficit zero and
    no rotor at a limit."""
    hover = model.mass_total * model.gravity
    demand = np.array([t * hover, txy[0], txy[1], tz])
    lo, hi = _limits(model)
    u = np.linalg.pinv(_mix(model)) @ demand
    assume(u.min() > lo * (1 + 1e-6) and u.max() < hi * (1 - 1e-6))
    speeds, sat = aerman.allocate(model, demand[0], demand[1:])
    thrust, torque = aerman.rotor_wrench(model, speeds)
    np.testing.assert_allclose(np.r_[thrust, torque], demand, atol=1e-9 * hover)
    assert sat["thrust"] == 0.0 and sat["yaw"] == 0.0
    np.testing.assert_array_equal(sat["roll_pitch"], [0.0, 0.0])
    assert sat["rotors_at_limit"] == 0


def test_hover_demand_gives_equal_speeds(model):
    """m_s g and no torque: six equal speeds √(m_s g / (6 c_T))."""
    hover = model.mass_total * model.gravity
    speeds, _sat = aerman.allocate(model, hover, np.zeros(3))
    np.testing.assert_allclose(
        speeds, math.sqrt(hover / (6 * model.rotors.thrust_coeff)), rtol=1e-12
    )


# ---------------------------------------------------------------------------
# saturation: limits, deficits, priorities
# ---------------------------------------------------------------------------
demand_floats = st.one_of(_f(-1e3, 1e3), _f(-5.0, 5.0), st.sampled_from([0.0, 1e9, -1e9]))


@given(
    t=st.one_of(_f(-100.0, 300.0), st.sampled_from([0.0, 1e9, -1e9])),
    tau=st.tuples(demand_floats, demand_floats, demand_floats).map(np.array),
)
@settings(max_examples=150)
def test_speeds_within_limits_and_deficit_is_demand_minus_delivered(model, t, tau):
    """For any finite demand: speeds within [min_speed, max_speed], and each
    reported deficit equals demanded − delivered (delivered by the numpy eq22
    matrix) within 1e-9 (1 + |F_t|), zero deficits reported as exactly 0;
    rotors_at_limit counts the speeds at a limit."""
    speeds, sat = aerman.allocate(model, t, tau)
    r = model.rotors
    assert np.all(np.isfinite(speeds))
    assert np.all((speeds >= r.min_speed) & (speeds <= r.max_speed)), speeds
    got = delivered(model, speeds)
    deficit = np.r_[t, tau] - got
    tol = 1e-9 * (1.0 + abs(t)) + 1e-9 * np.abs(np.r_[t, tau])
    assert np.all(np.abs(_sat_vector(sat) - deficit) <= tol), (_sat_vector(sat), deficit)
    u, (lo, hi) = speeds**2, _limits(model)
    count = lambda eps: int(np.sum((u <= lo * (1 + eps)) | (u >= hi * (1 - eps))))  # noqa: E731
    assert count(1e-14) <= sat["rotors_at_limit"] <= count(1e-10), (sat["rotors_at_limit"], speeds)


@pytest.mark.parametrize(
    "bad",
    [
        (math.nan, [0, 0, 0]),
        (49.0, [math.inf, 0, 0]),
        (-math.inf, [0, 0, 0]),
        (49.0, [0, 0, math.nan]),
    ],
)
def test_non_finite_demand_gives_min_speed(model, bad):
    """A non-finite demand gives every rotor min_speed (documented safe output)."""
    speeds, _sat = aerman.allocate(model, bad[0], np.array(bad[1], float))
    np.testing.assert_array_equal(speeds, np.full(6, model.rotors.min_speed))


def test_huge_yaw_gives_way_first(model):
    """Hover thrust, modest roll/pitch (1, 0.5 N m) and a yaw demand of 5 N m
    (about ten times the authority): roll, pitch and thrust are delivered to
    1e-9, yaw is delivered partly with the demanded sign, and the yaw deficit
    is what was not delivered."""
    hover = model.mass_total * model.gravity
    for yaw in (5.0, -5.0):
        speeds, sat = aerman.allocate(model, hover, np.array([1.0, 0.5, yaw]))
        got = delivered(model, speeds)
        np.testing.assert_allclose(got[:3], [hover, 1.0, 0.5], atol=1e-9 * hover)
        assert 0.0 < got[3] * np.sign(yaw) < abs(yaw)
        assert sat["yaw"] == pytest.approx(yaw - got[3], abs=1e-9)
        assert sat["thrust"] == 0.0 and list(sat["roll_pitch"]) == [0.0, 0.0]
        assert sat["rotors_at_limit"] >= 1


def test_huge_roll_pitch_keeps_direction(model):
    """Roll/pitch demand of (50, 20) N m, far beyond any rotor command: the
    delivered roll/pitch torque points the demanded way (parallel to 1e-9),
    is smaller than demanded, the deficits are demanded − delivered, and at
    least two rotors sit at their limits."""
    hover = model.mass_total * model.gravity
    demand = np.array([50.0, 20.0])
    speeds, sat = aerman.allocate(model, hover, np.r_[demand, 0.0])
    got = delivered(model, speeds)
    cross = got[1] * demand[1] - got[2] * demand[0]
    assert abs(cross) < 1e-9 * np.linalg.norm(demand) * np.linalg.norm(got[1:3])
    assert got[1:3] @ demand > 0 and np.linalg.norm(got[1:3]) < np.linalg.norm(demand)
    np.testing.assert_allclose(sat["roll_pitch"], demand - got[1:3], atol=1e-9)
    assert sat["rotors_at_limit"] >= 2


@pytest.mark.parametrize("thrust", [300.0, 1e4])
def test_thrust_above_max_keeps_roll_pitch(model, thrust):
    """Thrust above the rotors' maximum (79.4 N on the paper platform) with
    roll/pitch (1, 0.5) N m: roll and pitch are delivered exactly, the thrust
    is less than demanded and less than the maximum, and the reported thrust
    deficit is demanded − delivered."""
    r = model.rotors
    t_max = 6 * r.thrust_coeff * r.max_speed**2
    speeds, sat = aerman.allocate(model, thrust, np.array([1.0, 0.5, 0.0]))
    got = delivered(model, speeds)
    np.testing.assert_allclose(got[1:3], [1.0, 0.5], atol=1e-9)
    assert 0.5 * t_max < got[0] < t_max
    assert sat["thrust"] == pytest.approx(thrust - got[0], rel=1e-12)


@pytest.mark.parametrize("thrust", [0.0, -50.0])
def test_thrust_below_min_keeps_roll_pitch(model, thrust):
    """Thrust below the minimum (zero or negative) with roll/pitch (1, −1) N m:
    roll and pitch are delivered exactly, the delivered thrust is above the
    demand and positive, and the deficit (negative) is demanded − delivered."""
    speeds, sat = aerman.allocate(model, thrust, np.array([1.0, -1.0, 0.0]))
    got = delivered(model, speeds)
    np.testing.assert_allclose(got[1:3], [1.0, -1.0], atol=1e-9)
    assert got[0] > max(thrust, 0.0)
    assert sat["thrust"] == pytest.approx(thrust - got[0], abs=1e-9)
    assert sat["thrust"] < 0


@given(
    t=_f(-50.0, 200.0),
    t2=_f(-50.0, 200.0),
    txy=st.tuples(_f(-15, 15), _f(-15, 15)),
    tz=_f(-5.0, 5.0),
    tz2=_f(-5.0, 5.0),
)
@settings(max_examples=100)
def test_lower_priorities_never_take_from_higher(model, t, t2, txy, tz, tz2):
    """The order as a property: the delivered roll/pitch torque does not
    depend on the thrust or yaw demanded, and the delivered thrust does not
    depend on the yaw demanded (a plain pseudo-inverse with clipping fails
    both)."""
    tau = lambda z: np.array([txy[0], txy[1], z])  # noqa: E731
    a = delivered(model, aerman.allocate(model, t, tau(tz))[0])
    b = delivered(model, aerman.allocate(model, t2, tau(tz2))[0])
    c = delivered(model, aerman.allocate(model, t, tau(tz2))[0])
    # The exact stages agree to rounding of their vertex solves: the worst
    # case hypothesis has found differed by 2.2e-9 N (thrust), hence 1e-8.
    np.testing.assert_allclose(a[1:3], b[1:3], atol=1e-8)
    assert a[0] == pytest.approx(c[0], abs=1e-8)


# ---------------------------------------------------------------------------
# priorities against linear programs: is each level as good as it can be?
# ---------------------------------------------------------------------------
@given(angle=_f(-math.pi, math.pi), frac=_f(0.05, 0.99), thrust=_f(0.0, 100.0), yaw=_f(-2.0, 2.0))
@settings(max_examples=40)
def test_roll_pitch_kept_exactly_whenever_feasible(model, angle, frac, thrust, yaw):
    """Roll and pitch come first: a roll/pitch demand that some rotor command
    within the limits can deliver (up to 99 % of the LP maximum in its
    direction, thrust and yaw left free) is delivered exactly (1e-7 N m),
    whatever thrust and yaw are demanded."""
    d = np.array([math.cos(angle), math.sin(angle)])
    txy = frac * lp_max_roll_pitch(model, d) * d
    speeds, _ = aerman.allocate(model, thrust, np.r_[txy, yaw])
    got = delivered(model, speeds)
    np.testing.assert_allclose(
        got[1:3], txy, atol=1e-7, err_msg=f"demand τxy={txy}, thrust={thrust}, yaw={yaw}"
    )


@given(
    txy=st.tuples(_f(-3.0, 3.0), _f(-3.0, 3.0)).map(np.array),
    thrust=st.one_of(_f(-50.0, 5.0), _f(70.0, 300.0)),
    yaw=_f(-1.0, 1.0),
)
@settings(max_examples=40)
def test_thrust_is_nearest_feasible_given_roll_pitch(model, txy, thrust, yaw):
    """Thrust comes second: with a feasible roll/pitch demand kept, the
    delivered thrust is the feasible thrust nearest to the demand, i.e. the
    demand clipped to the LP range of thrusts that deliver that roll/pitch
    (to 1e-6 of the maximum thrust)."""
    t_lo, t_hi = lp_thrust_range(model, txy)
    speeds, _ = aerman.allocate(model, thrust, np.r_[txy, yaw])
    got = delivered(model, speeds)
    expect = min(max(thrust, t_lo), t_hi)
    t_max = 6 * model.rotors.thrust_coeff * model.rotors.max_speed**2
    assert got[0] == pytest.approx(expect, abs=1e-6 * t_max), (
        f"demand thrust={thrust}, τxy={txy}: delivered {got[0]}, LP range [{t_lo}, {t_hi}]"
    )


@given(
    txy=st.tuples(_f(-3.0, 3.0), _f(-3.0, 3.0)).map(np.array),
    t=_f(0.7, 1.3),
    yaw=st.sampled_from([-20.0, 20.0]),
)
@settings(max_examples=30)
def test_yaw_is_largest_feasible_given_roll_pitch_and_thrust(model, txy, t, yaw):
    """Yaw comes last but is not thrown away: with roll/pitch and thrust
    delivered, a yaw demand beyond the authority gets the largest yaw torque
    of the demanded sign that any rotor command keeping them can give (LP),
    to 1e-6 N m."""
    hover = model.mass_total * model.gravity
    speeds, _ = aerman.allocate(model, t * hover, np.r_[txy, yaw])
    got = delivered(model, speeds)
    assume(np.allclose(got[:3], np.r_[t * hover, txy], atol=1e-9 * hover))
    y_lo, y_hi = lp_yaw_range(model, got[0], got[1:3])
    expect = y_hi if yaw > 0 else y_lo
    assert got[3] == pytest.approx(expect, abs=1e-6), (
        f"thrust {t * hover}, τxy={txy}, yaw demand {yaw}: delivered {got[3]}, "
        f"LP range [{y_lo}, {y_hi}]"
    )


@pytest.mark.parametrize("arg,value", [("torque", np.zeros(2)), ("torque", np.zeros((3, 1)))])
def test_allocate_wrong_shape(model, arg, value):
    """A torque of the wrong shape is refused naming torque."""
    with pytest.raises(ValueError, match=r"^torque:"):
        aerman.allocate(model, 49.0, value)


def _prioritised_optimum(model, thrust, tau):
    """The exact prioritised optimum by three linprog stages: the largest
    fraction (≤ 1) of the roll/pitch demand along its direction, then the
    thrust nearest the demand given it, then the yaw nearest given both."""
    txy = np.asarray(tau[:2], float)
    frac = 1.0 if not np.any(txy) else min(1.0, lp_max_roll_pitch(model, txy))
    target = frac * txy
    t_lo, t_hi = lp_thrust_range(model, target)
    t = min(max(thrust, t_lo), t_hi)
    y_lo, y_hi = lp_yaw_range(model, t, target)
    return np.r_[t, target, min(max(tau[2], y_lo), y_hi)]


def test_saturated_allocation_is_prioritised_optimum_within_tolerance(model):
    """The bounded simplex of the saturated path (allocation/lp.rs, at most
    MAX_LP_STEPS steps per range) gives the exact prioritised optimum: on 300
    seeded random saturating wrenches (thrust from below the floor to twice
    the ceiling, roll/pitch up to 3x the authority, yaw up to 10x) the
    delivered wrench equals the linprog stages' optimum within 1e-12 of each
    axis' full scale (the stated tolerance in f64; measured largest 1.1e-15,
    both solvers end on the same vertices)."""
    r = model.rotors
    t_max = 6 * r.thrust_coeff * r.max_speed**2
    tau_max = t_max * r.arm_length
    yaw_max = 6 * r.torque_coeff * r.max_speed**2
    scale = np.array([t_max, tau_max, tau_max, yaw_max])
    rng = np.random.default_rng(13)
    worst = np.zeros(4)
    saturated = 0
    for _ in range(300):
        thrust = rng.uniform(-0.2, 2.0) * t_max
        tau = rng.uniform(-1, 1, 3) * np.array([0.3 * tau_max, 0.3 * tau_max, 10 * yaw_max])
        speeds, sat = aerman.allocate(model, thrust, tau)
        saturated += any(sat[k] != 0 for k in ("thrust", "yaw")) or any(sat["roll_pitch"])
        err = np.abs(delivered(model, speeds) - _prioritised_optimum(model, thrust, tau)) / scale
        worst = np.maximum(worst, err)
    assert saturated >= 250, saturated
    assert np.all(worst <= 1e-12), worst
