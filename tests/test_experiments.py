"""Short runs of the paper's experiments in MuJoCo, asserting the issue
targets at a proportionally looser bound (the full-length figures are in
docs/). The "measured" disturbance is MuJoCo's own (body accelerations)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from aerman import trajectories as tr  # noqa: E402
from aerman.experiments import disturbance as dist  # noqa: E402
from aerman.metrics import axis_table  # noqa: E402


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
    """Exact form + Kalman filter vs MuJoCo: NRMSE <= 0.03 and masked MAPD <= 5 %
    on every axis at full length; asserted here at twice those bounds."""
    for row in _table(exp1_case, exp1_case.exact, "tau"):
        assert row["nrmse"] <= 0.06, row
        assert row["masked_mapd_pct"] <= 10.0, row


def test_force_estimate_meets_the_target(exp1_case):
    """F̂_dis vs MuJoCo's F_dis: NRMSE <= 0.05 at full length, 0.10 here."""
    for row in _table(exp1_case, exp1_case.exact, "F"):
        assert row["nrmse"] <= 0.10, row


def test_eq21_is_limited_by_its_approximation(exp1_case):
    """eq21 drops the spread of the link masses (docs/derivations.md#eq21): it is clearly worse
    than the exact form on every axis, and worst on z."""
    exact = _table(exp1_case, exp1_case.exact, "tau")
    paper = _table(exp1_case, exp1_case.eq21, "tau")
    for e, p in zip(exact, paper):
        assert p["nrmse"] > 5 * e["nrmse"]
    assert paper[2]["nrmse"] == max(r["nrmse"] for r in paper)


def test_fast_motion_exact_form(paper_model):
    """A random multisine up to 1.5 Hz within ±1.2 rad: exact-form NRMSE <= 0.10
    at full length; 0.20 here on a short run."""
    traj = tr.random_multisine(duration=5.0, n_joints=paper_model.n_links, seed=1)
    log = dist.simulate(paper_model, traj, progress=False)
    case = dist.evaluate("fast", paper_model, log)
    for row in _table(case, case.exact, "tau"):
        assert row["nrmse"] <= 0.20, row


def test_log_round_trips_through_the_estimate_cli(tmp_path, exp1_case, paper_model):
    """The experiment's log replays through `aerman estimate` to the same
    estimates as the in-memory replay."""
    from conftest import PAPER_MODEL

    from aerman.cli import main
    from aerman.logio import read_log

    path = tmp_path / "log.csv"
    dist.write_log(path, exp1_case.log)
    back = read_log(path, paper_model.n_links)
    np.testing.assert_array_equal(back.tau_measured, exp1_case.log.tau_measured)
    out = tmp_path / "est.csv"
    assert main(["estimate", str(PAPER_MODEL), str(path), "-o", str(out), "--exact"]) == 0
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(got[:, 4:7], exp1_case.exact.tau_hat, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def gains(paper_model):
    from aerman.synthesis import synthesize

    return synthesize(paper_model)


@pytest.mark.parametrize("noisy", [False, True], ids=["perfect", "noisy"])
@pytest.mark.parametrize("period", [1, 2])
def test_hover_compensation_halves_the_xy_error(paper_model, gains, period, noisy):
    """Closed loop in MuJoCo at 1 kHz, same gains: with compensation the mean
    |e_x| and |e_y| are at most half of those without (the paper: "decreased by
    half approximately"); the exact form beats eq21; no rotor saturation."""
    from aerman.experiments import hover

    make = tr.hover_period1 if period == 1 else tr.hover_period2
    traj = make(duration=6.0)
    noise = hover.hover_noise() if noisy else None
    runs = {v: hover.fly(paper_model, gains.K, traj, period, v, c, e, noise, progress=False)
            for v, c, e in hover.VARIANTS}
    off = runs["off"].stats
    for v in ("eq21", "exact"):
        s = runs[v].stats
        assert s["completed"]
        assert s["mean_abs_x"] <= 0.5 * off["mean_abs_x"], (v, s, off)
        assert s["mean_abs_y"] <= 0.5 * off["mean_abs_y"], (v, s, off)
        assert s["saturation_s"] == 0.0
    ex, pa = runs["exact"].stats, runs["eq21"].stats
    assert ex["mean_abs_x"] + ex["mean_abs_y"] < pa["mean_abs_x"] + pa["mean_abs_y"]
    assert off["saturation_s"] == 0.0


def test_recovers_from_saturation_without_windup(paper_model, gains):
    """A set point 15 m away saturates the outer loop (tilt limit) and the
    rotors; the controller has no integrators, so once the demand is feasible
    again it settles on the set point without a wound-up overshoot: within
    5 cm after 12 s, and the overshoot past the set point stays small."""
    import aerman
    from aerman.sim import Plant

    plant = Plant(paper_model)
    s = plant.reset(q=np.array([0.0, -1.0]))
    ctrl = aerman.Controller(paper_model, gains, compensate=True, exact=True)
    target = np.array([15.0, 0.0, 0.0])
    flags = set()
    xs = []
    for _ in range(12000):
        w = ctrl.step(s.position, s.velocity, s.euler, s.body_rate, s.q, s.qd, target, 0.0,
                      qdd=np.zeros(2), specific_force=s.specific_force)
        flags.update(ctrl.status_flags)
        assert np.all(np.isfinite(w))
        s = plant.step(w, q_ref=np.array([0.0, -1.0]), qd_ref=np.zeros(2), qdd_ref=np.zeros(2))
        xs.append(s.truth.position[0])
    xs = np.array(xs)
    assert "tilt_limited" in flags
    assert np.linalg.norm(s.truth.position - target) < 0.05
    assert xs.max() - target[0] < 0.5  # bounded overshoot, no windup
