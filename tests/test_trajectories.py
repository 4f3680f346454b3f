"""Joint trajectories: analytic derivatives, bounds, continuity, the experiments' spec.

Checks against central finite differences of q (for q̇) and of q̇ (for q̈),
against the swing amplitudes and periods the issues fix, and across every join.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aerman.trajectories import (
    Blend,
    Constant,
    JointTrajectory,
    Sine,
    experiment1,
    hover_experiment,
    hover_period1,
    hover_period2,
    random_multisine,
    smoothstep,
)

PI = math.pi

ALL = {
    "experiment1": experiment1(),
    "experiment1_noramp": experiment1(ramp=0.0),
    "hover_period1": hover_period1(),
    "hover_period2": hover_period2(),
    "hover_experiment": hover_experiment(),
    "multisine": random_multisine(duration=20.0, seed=3),
}


JOINS = {
    "experiment1": [1.0, 25.0, 26.0],
    "hover_period1": [1.0],
    "hover_period2": [1.0],
    "hover_experiment": [1.0, 20.0, 21.0],
    "multisine": [1.0],
}


def _fd_errors(traj, t, h=1e-5):
    _q, qd, qdd = traj(t)
    qp, qdp, _ = traj(t + h)
    qm, qdm, _ = traj(t - h)
    e1 = np.abs((qp - qm) / (2 * h) - qd).max()
    e2 = np.abs((qdp - qdm) / (2 * h) - qdd).max()
    return e1, e2, np.abs(qd).max(), np.abs(qdd).max()


@pytest.mark.parametrize("name", sorted(ALL))
def test_derivatives_match_finite_differences(name):
    """q̇ and q̈ equal central differences (h = 1e-5 s) of q and q̇ on a dense grid
    (and 1 ms either side of every join), to 1e-6 of the signal's scale (the
    difference's own error is O(h²))."""
    traj = ALL[name]
    t = np.linspace(1e-4, traj.duration - 1e-4, 20001)
    # q⃛ jumps at a C² join, where the central difference of q̇ is O(h) off: skip ±3h there
    joins = np.array([*JOINS.get(name.replace("_noramp", ""), []), 0.0])
    t = t[np.abs(t[:, None] - joins[None, :]).min(1) > 3e-5]
    t = np.concatenate([t, joins[joins > 0] + 1e-3, joins[joins > 0] - 1e-3])
    e1, e2, s1, s2 = _fd_errors(traj, t)
    assert e1 < 1e-6 * max(s1, 1.0)
    assert e2 < 1e-6 * max(s2, 1.0)


@pytest.mark.parametrize("name", sorted(ALL))
def test_scalar_and_array_evaluation_agree(name):
    """traj(t) for a float (the plant's fast path) equals the vectorised traj(array)."""
    traj = ALL[name]
    ts = np.random.default_rng(0).uniform(0, traj.duration, 50)
    qa, qda, qdda = traj(ts)
    for i, t in enumerate(ts):
        q, qd, qdd = traj(float(t))
        assert q.shape == (traj.n_joints,)
        assert np.allclose(q, qa[i], rtol=0, atol=1e-13)
        assert np.allclose(qd, qda[i], rtol=0, atol=1e-12)
        assert np.allclose(qdd, qdda[i], rtol=0, atol=1e-11)


@pytest.mark.parametrize("name", sorted(ALL))
def test_continuous_in_q_qd_qdd(name):
    """No jumps anywhere, joins included: on a 0.1 ms grid successive samples of q,
    q̇, q̈ differ by at most the next derivative's bound times the spacing (×1.01)."""
    traj = ALL[name]
    dt = 1e-4
    _t, q, qd, qdd = traj.sample(dt)
    assert np.abs(np.diff(q, axis=0)).max() <= 1.01 * np.abs(qd).max() * dt + 1e-15
    assert np.abs(np.diff(qd, axis=0)).max() <= 1.01 * np.abs(qdd).max() * dt + 1e-15
    # q̈ has no jump: a jump of 0.2 rad/s² would show as a difference quotient of
    # 2e3 rad/s³, above every smooth jerk here (measured max 367, the multisine)
    assert np.abs(np.diff(qdd, axis=0)).max() / dt < 2e3


@pytest.mark.parametrize("name", sorted(JOINS))
def test_joins_are_c2(name):
    """Across every join (ramp end, blend start and end) q, q̇, q̈ evaluated 1e-9 s
    either side agree to 1e-6 (a C¹-only join would leave a q̈ jump of order 1)."""
    traj = ALL[name]
    for tj in JOINS[name]:
        a = traj(tj - 1e-9)
        b = traj(tj + 1e-9)
        for x, y in zip(a, b, strict=False):
            assert np.abs(x - y).max() < 1e-6, (tj, x, y)


def test_experiment1_spec():
    """Joint 1 swings between ±π/4 with period 3 s; joint 2 holds −π/2 until 25 s,
    then swings between ±π/3 with period 2 s; blended over [25, 26] within
    [−π/2, π/3]; 50 s."""
    traj = experiment1()
    assert traj.duration == 50.0 and traj.n_joints == 2
    t, q, qd, qdd = traj.sample(1e-3)
    late = t >= 1.0
    assert np.abs(q[late, 0]).max() == pytest.approx(PI / 4, abs=1e-6)
    assert np.abs(q[:, 0]).max() <= PI / 4 + 1e-12
    # period 3 s for joint 1 (after the ramp) and 2 s for joint 2 (after the blend)
    for tt in (2.0, 10.0, 40.0):
        assert np.allclose(traj(tt)[0][0], traj(tt + 3.0)[0][0], atol=1e-12)
    for tt in (27.0, 33.3, 45.0):
        assert np.allclose(traj(tt)[0][1], traj(tt + 2.0)[0][1], atol=1e-12)
    hold = t <= 25.0
    assert np.all(q[hold, 1] == -PI / 2) and np.all(qd[hold, 1] == 0) and np.all(qdd[hold, 1] == 0)
    swing = t >= 26.0
    assert q[swing, 1].max() == pytest.approx(PI / 3, abs=1e-6)
    assert q[swing, 1].min() == pytest.approx(-PI / 3, abs=1e-6)
    blend = (t > 25.0) & (t < 26.0)
    assert q[blend, 1].min() >= -PI / 2 - 1e-12 and q[blend, 1].max() <= PI / 3 + 1e-12
    # with ramp = 0 joint 1 is the plain sinusoid from t = 0
    t0 = np.linspace(0, 50, 1001)
    assert np.allclose(
        experiment1(ramp=0.0)(t0)[0][:, 0], PI / 4 * np.sin(2 * PI * t0 / 3), atol=1e-12
    )
    # with the ramp the vehicle starts from rest
    q0, qd0, qdd0 = traj(0.0)
    assert np.allclose(q0, [0, -PI / 2]) and np.all(qd0 == 0) and np.all(qdd0 == 0)


def test_hover_experiment_spec():
    """Period 1: q1 = π/3, q2 swings ±π/3 with period 2 s; period 2: q1 swings ±π/4
    with period 3 s (after a 1 s blend from π/3), q2 unchanged."""
    traj = hover_experiment(period1=20.0, period2=20.0)
    assert traj.duration == 40.0
    t, q, _qd, _qdd = traj.sample(1e-3)
    p1 = t <= 20.0
    assert np.all(q[p1, 0] == PI / 3)
    assert np.abs(q[t >= 1.0, 1]).max() == pytest.approx(PI / 3, abs=1e-6)
    assert np.abs(q[:, 1]).max() <= PI / 3 + 1e-12
    p2 = t >= 21.0
    assert q[p2, 0].max() == pytest.approx(PI / 4, abs=1e-6)
    assert q[p2, 0].min() == pytest.approx(-PI / 4, abs=1e-6)
    assert np.allclose(traj(22.0)[0][0], traj(25.0)[0][0], atol=1e-12)
    assert np.allclose(traj(5.0)[0][1], traj(7.0)[0][1], atol=1e-12)
    blend = (t > 20.0) & (t < 21.0)
    assert q[blend, 0].max() <= PI / 3 + 1e-12 and q[blend, 0].min() >= -PI / 4 - 1e-12
    # the standalone periods match the spec too
    a = hover_period1(duration=10.0)
    assert np.all(a.sample(1e-2)[1][:, 0] == PI / 3)
    b = hover_period2(duration=10.0)
    tb, qb, _, _ = b.sample(1e-3)
    assert np.abs(qb[tb >= 1.0, 0]).max() == pytest.approx(PI / 4, abs=1e-6)
    assert np.abs(qb[tb >= 1.0, 1]).max() == pytest.approx(PI / 3, abs=1e-6)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_multisine_bound_and_band(seed):
    """|q_j| ≤ 1.2 rad on a 0.1 ms grid and reaches at least 80 % of it; seeded
    (same seed, same motion; other seed, other motion); frequencies in
    [0.1, 1.5] Hz; the ramp starts it from rest."""
    traj = random_multisine(duration=30.0, seed=seed)
    t, q, _qd, _qdd = traj.sample(1e-4)
    peak = np.abs(q).max(0)
    assert np.all(peak <= 1.2) and np.all(peak >= 0.8 * 1.2), peak
    for p in traj.profiles:
        f = p.b.omegas / (2 * PI)
        assert f.min() >= 0.1 and f.max() <= 1.5
    again = random_multisine(duration=30.0, seed=seed)
    other = random_multisine(duration=30.0, seed=seed + 10)
    assert np.array_equal(again(t[:1000])[0], q[:1000])
    assert not np.allclose(other(t[:1000])[0], q[:1000])
    q0, qd0, qdd0 = traj(0.0)
    assert np.all(q0 == 0) and np.all(qd0 == 0) and np.all(qdd0 == 0)


@given(st.floats(0.01, 0.99))
def test_smoothstep_is_c2_and_monotone(u):
    """s(0)=0, s(1)=1, s', s'' vanish at both ends, 0 ≤ s ≤ 1, s' ≥ 0, and the
    derivatives match central differences."""
    ends = smoothstep(np.array([0.0, 1.0]))
    assert np.allclose(ends[0], [0, 1]) and np.allclose(ends[1], 0) and np.allclose(ends[2], 0)
    h = 1e-6
    s, ds, dds = smoothstep(np.array([u - h, u, u + h]))
    assert 0.0 <= s[1] <= 1.0 and ds[1] >= 0.0
    assert abs((s[2] - s[0]) / (2 * h) - ds[1]) < 1e-6
    assert abs((ds[2] - ds[0]) / (2 * h) - dds[1]) < 1e-5


def test_blend_joins_two_motions_c2():
    """At both ends of a blend q, q̇, q̈ equal the motion on that side."""
    a, b = Constant(0.3), Sine(0.1, 0.5, 1.7, phase=0.4)
    traj = JointTrajectory([Blend(a, b, 2.0, 0.8)], 5.0)
    for t_join, prof in ((2.0, a), (2.8, b)):
        for eps in (-1e-9, 1e-9):
            got = [x[0] for x in traj(t_join + eps)]
            want = [float(x) for x in prof.eval(np.array(t_join + eps))]
            assert np.allclose(got, want, atol=1e-7)


def test_bad_arguments_are_named():
    """Invalid options raise ValueError naming the argument."""
    with pytest.raises(ValueError, match="duration"):
        experiment1(duration=-1.0)
    with pytest.raises(ValueError, match="switch"):
        experiment1(duration=10.0, switch=20.0)
    with pytest.raises(ValueError, match="ramp"):
        hover_period1(ramp=-0.5)
    with pytest.raises(ValueError, match="n_joints"):
        random_multisine(n_joints=0)
    with pytest.raises(ValueError, match="min_frequency"):
        random_multisine(min_frequency=2.0, max_frequency=1.5)
    with pytest.raises(ValueError, match="period"):
        Sine(0.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="t"):
        experiment1()(float("nan"))


# --- the hover experiment's arm motion on arms with other joint counts ---


@pytest.mark.parametrize("make", [hover_period1, hover_period2])
@pytest.mark.parametrize("n", [1, 3, 5, 7])
def test_hover_periods_on_other_arms(make, n):
    """Joints 1 and 2 move as the paper's, joints past the second are held at
    0 rad; a one-joint arm moves its joint as the paper's q2."""
    t = np.linspace(0.0, 4.0, 401)
    two = make(duration=4.0)(t)
    other = make(duration=4.0, n_joints=n)(t)
    assert make(duration=4.0, n_joints=n).n_joints == n
    for a, b in zip(two, other, strict=True):
        if n == 1:
            np.testing.assert_array_equal(b[..., 0], a[..., 1])
        else:
            np.testing.assert_array_equal(b[..., :2], a)
            np.testing.assert_array_equal(b[..., 2:], 0.0)


@pytest.mark.parametrize("bad", [0, -1, 2.0, True])
def test_hover_period_joint_count_is_checked(bad):
    with pytest.raises(ValueError, match="n_joints: must be a positive integer"):
        hover_period1(n_joints=bad)
