"""Short runs of the paper's experiments in MuJoCo (the full-length figures are
in docs/). The "measured" disturbance is MuJoCo's own (body accelerations).

Every threshold is about twice the value measured on these short runs (each
test states the measured value), so that a real regression fails; the
project's targets at full length are far looser."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from aerman import trajectories as tr
from aerman.experiments import disturbance as dist
from aerman.metrics import axis_table
from aerman.sim import SensorNoise


@pytest.fixture(scope="module")
def exp1_case(paper_model):
    traj = tr.experiment1(duration=8.0, switch=4.0)
    log = dist.simulate(paper_model, traj, progress=False)
    return dist.evaluate("short", paper_model, log)


def _table(case, rep, quantity):
    keep = case.log.t >= dist.SKIP
    est = rep.tau_hat if quantity == "tau" else rep.F_hat
    meas = case.log.tau_measured if quantity == "tau" else case.log.F_measured
    return axis_table(est[keep], meas[keep])


def test_exact_form_meets_the_tau_targets(exp1_case):
    """Exact form + Kalman filter vs MuJoCo (targets at full length: NRMSE <= 0.03,
    masked MAPD <= 5 %). Measured here (x, y, z): NRMSE 0.0011, 0.0011, 0.0050;
    masked MAPD 0.15, 0.16, 0.65 %; asserted at about 2x."""
    nrmse_max = (0.0025, 0.0025, 0.010)
    mapd_max = (0.3, 0.3, 1.3)
    rows = _table(exp1_case, exp1_case.exact, "tau")
    for row, n_max, m_max in zip(rows, nrmse_max, mapd_max, strict=True):
        assert row["nrmse"] <= n_max, row
        assert row["masked_mapd_pct"] <= m_max, row


def test_force_estimate_meets_the_target(exp1_case):
    """F̂_dis vs MuJoCo's F_dis (target 0.05 at full length). Measured NRMSE
    (x, y, z): 0.0043, 0.0054, 0.0013; asserted at about 2x."""
    rows = _table(exp1_case, exp1_case.exact, "F")
    for row, n_max in zip(rows, (0.009, 0.011, 0.0025), strict=True):
        assert row["nrmse"] <= n_max, row


def test_eq21_is_limited_by_its_approximation(exp1_case):
    """eq21 drops the spread of the link masses (docs/derivations.md#eq21): it is
    far worse than the exact form on every axis, and worst on z. Measured NRMSE
    ratio eq21 / exact (x, y, z): 49, 122, 115, asserted above about half of that;
    eq21's own NRMSE 0.055, 0.13, 0.57, asserted within a factor 2 either way."""
    exact = _table(exp1_case, exp1_case.exact, "tau")
    paper = _table(exp1_case, exp1_case.eq21, "tau")
    for e, p, r_min, n in zip(exact, paper, (25, 60, 57), (0.055, 0.13, 0.57), strict=True):
        assert p["nrmse"] > r_min * e["nrmse"], (p, e)
        assert n / 2 < p["nrmse"] < 2 * n, p
    assert paper[2]["nrmse"] == max(r["nrmse"] for r in paper)


def test_fast_motion_exact_form(paper_model):
    """A random multisine up to 1.5 Hz within ±1.2 rad (target at full length:
    exact-form NRMSE <= 0.10). Measured (x, y, z): 0.0086, 0.0080, 0.0089;
    asserted at 0.018 (about 2x)."""
    traj = tr.random_multisine(duration=5.0, n_joints=paper_model.n_links, seed=1)
    log = dist.simulate(paper_model, traj, progress=False)
    case = dist.evaluate("fast", paper_model, log)
    for row in _table(case, case.exact, "tau"):
        assert row["nrmse"] <= 0.018, row


def test_log_round_trips_through_the_estimate_cli(tmp_path, exp1_case, paper_model):
    """The experiment's log replays through `aerman estimate` to the same
    estimates as the in-memory replay."""
    from aerman.cli import main
    from aerman.logio import read_log
    from conftest import PAPER_MODEL

    path = tmp_path / "log.csv"
    dist.write_log(path, exp1_case.log)
    back = read_log(path, paper_model.n_links)
    np.testing.assert_array_equal(back.tau_measured, exp1_case.log.tau_measured)
    out = tmp_path / "est.csv"
    assert main(["estimate", str(PAPER_MODEL), str(path), "-o", str(out), "--exact"]) == 0
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(got[:, 4:7], exp1_case.exact.tau_hat, rtol=0, atol=1e-12)


def test_progress_bar_is_silent_off_a_terminal(capsys):
    """The tqdm bar writes nothing when stderr is not a terminal (a log file, or
    pytest's capture) and nothing when disabled."""
    from aerman.experiments.common import progress

    for enabled in (True, False):
        bar = progress(1000, "label", enabled)
        for _ in range(1000):
            bar.update(1)
        bar.close()
    assert capsys.readouterr().err == ""


@pytest.fixture(scope="module")
def gains(paper_model):
    from aerman.synthesis import synthesize

    return synthesize(paper_model)


#: (period, variant) -> largest mean|e_x|, mean|e_y| with / without compensation,
#: about 2x the measured (x, y) ratios (values in the comments below).
HOVER_RATIO_MAX = {
    # measured (6 s runs, lag-aware default design, integral action on in
    # every variant): the larger of perfect and noisy sensing, x then y
    (1, "eq21"): (0.18, 0.33),  # measured 0.090, 0.166
    (1, "exact"): (0.05, 0.32),  # measured 0.025, 0.161
    (2, "eq21"): (0.32, 0.08),  # measured 0.162, 0.040
    (2, "exact"): (0.063, 0.025),  # measured 0.031, 0.012
}


def test_each_experiment_has_one_noise_profile():
    """One named sensor-noise profile per experiment, from aerman.sim.sensors: the
    hover experiment and its faults use SensorNoise.hover_experiment, the
    disturbance experiment SensorNoise.estimator_experiment."""
    from aerman.experiments import faults, hover

    assert hover.NOISE == SensorNoise.hover_experiment
    assert faults.NOISE == SensorNoise.hover_experiment
    assert dist.NOISE == SensorNoise.estimator_experiment
    assert not hasattr(hover, "hover_noise")


@pytest.mark.parametrize("noisy", [False, True], ids=["perfect", "noisy"])
@pytest.mark.parametrize("period", [1, 2])
def test_hover_compensation_halves_the_xy_error(paper_model, gains, period, noisy):
    """Closed loop in MuJoCo at 1 kHz, same gains: with compensation the mean
    |e_x| and |e_y| fall far below half of those without (the paper: "decreased
    by half approximately"); the exact form beats eq21; no rotor saturation.
    Thresholds on mean|e| with / without compensation are about 2x the measured
    ratio, the larger of perfect and noisy sensing (HOVER_RATIO_MAX)."""
    from aerman.experiments import hover

    make = tr.hover_period1 if period == 1 else tr.hover_period2
    traj = make(duration=6.0)
    noise = hover.NOISE() if noisy else None
    runs = {
        v: hover.fly(paper_model, gains.K, traj, period, v, c, e, noise, progress=False)
        for v, c, e in hover.VARIANTS
    }
    off = runs["off"].stats
    for v in ("eq21", "exact"):
        s = runs[v].stats
        x_max, y_max = HOVER_RATIO_MAX[period, v]
        assert s["completed"]
        assert s["mean_abs_x"] <= x_max * off["mean_abs_x"], (v, s, off)
        assert s["mean_abs_y"] <= y_max * off["mean_abs_y"], (v, s, off)
        assert s["saturation_s"] == 0.0
    ex, pa = runs["exact"].stats, runs["eq21"].stats
    # exact / eq21 on mean|e_x| + mean|e_y|: measured 0.448 (perfect and noisy)
    # in period 1, 0.243 and 0.238 in period 2
    beat = 0.7 if period == 1 else 0.45
    assert ex["mean_abs_x"] + ex["mean_abs_y"] < beat * (pa["mean_abs_x"] + pa["mean_abs_y"])
    assert off["saturation_s"] == 0.0


def test_recovers_from_saturation_without_windup(paper_model, gains):
    """A set point 15 m away saturates the outer loop (tilt limit) and the
    rotors; the integral action stops while the position error is bounded or
    the tilt limited, so once the demand is feasible again it settles on the set
    point without a wound-up overshoot. Measured (lag-aware default design,
    integral on): 3.3e-3 m from the set point after 12 s, overshoot 0.197 m;
    asserted at 7e-3 m and 0.35 m (about 2x)."""
    import aerman
    from aerman.sim import Plant

    plant = Plant(paper_model)
    s = plant.reset(q=np.array([0.0, -1.0]))
    ctrl = aerman.Controller(paper_model, gains, compensate=True, exact=True)
    target = np.array([15.0, 0.0, 0.0])
    flags = set()
    xs = []
    for _ in range(12000):
        w = ctrl.step(
            s.position,
            s.velocity,
            s.euler,
            s.body_rate,
            s.q,
            s.qd,
            target,
            0.0,
            qdd=np.zeros(2),
            specific_force=s.specific_force,
        )
        flags.update(ctrl.status_flags)
        assert np.all(np.isfinite(w))
        s = plant.step(w, q_ref=np.array([0.0, -1.0]), qd_ref=np.zeros(2), qdd_ref=np.zeros(2))
        xs.append(s.truth.position[0])
    xs = np.array(xs)
    assert "tilt_limited" in flags
    assert np.linalg.norm(s.truth.position - target) < 7e-3
    assert xs.max() - target[0] < 0.35  # bounded overshoot, no windup
