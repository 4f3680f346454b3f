"""The realistic-plant experiment (docs/reality.md): short flights of its cases
and the table of a tiny run."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import aerman
from aerman import Model
from aerman.experiments import reality as R

SHORT = 3.0  # s per flight


@pytest.fixture(scope="module")
def gains50(paper_model: Model) -> Any:
    """aerman's gains for the paper's model with 50 ms rotors."""
    return aerman.synthesize(R.nominal_model(paper_model, 0.05)).K


def _fly(paper_model: Model, K: Any, case: R.Case, controller: str) -> dict[str, Any]:
    return R.fly(R.Job(case, controller, 1, SHORT, paper_model.to_dict(), K))


def test_exact_stays_airborne_without_parameter_error(paper_model: Model, gains50: Any) -> None:
    """50 ms rotors (model = truth), 5 ms latency the controller is not told about,
    biased realistic sensors, rotor drag, no parameter error, exact compensation:
    airborne for 3 s (period 1); measured max |e_p| 42.2 mm,
    asserted < 85 mm (2×)."""
    case = replace(R.DEFAULT, size=0.0)
    s = _fly(paper_model, gains50, case, "exact")
    assert s["airborne"], s
    assert s["max_abs_position"] < 0.085


def test_exact_stays_airborne_in_the_default_case(paper_model: Model, gains50: Any) -> None:
    """The default case (the ±10 % draw 1 as the truth, whose thrust coefficient
    is 6 % low), 3 s of period 1: exact airborne, measured max |e_p| 84.5 mm
    (the first second's transient), asserted < 0.17 m (2×); off airborne too,
    measured 0.43 m (close to the 0.5 m bound: asserted airborne only)."""
    s = _fly(paper_model, gains50, R.DEFAULT, "exact")
    assert s["airborne"], s
    assert s["max_abs_position"] < 0.17
    assert _fly(paper_model, gains50, R.DEFAULT, "off")["airborne"]


def test_tiny_run_writes_the_documented_table(tmp_path: Path, paper_model: Model) -> None:
    """One case, 2.5 s per period, both workers: every controller and period has
    a row with the documented columns, the CSV matches, the figure exists."""
    case = replace(R.DEFAULT, name="tiny", size=0.0, latency_steps=0)
    header, rows = R.run(
        paper_model, tmp_path, duration=2.5, case_list=[case], progress=False, workers=2
    )
    assert header == R.HEADER
    for col in (
        "max|e_p| (m)",
        "max|e_p| after 5 s (m)",
        "mean|e_x| (m)",
        "mean|e_y| (m)",
        "mean|e_z| (m)",
        "mean|e_yaw| (rad)",
        "saturation (s)",
        "airborne",
    ):
        assert col in header
    assert sorted((r[8], r[9]) for r in rows) == sorted(
        (p, c) for p in (1, 2) for c in R.CONTROLLERS
    )
    with open(tmp_path / "reality.csv", newline="") as f:
        table = list(csv.reader(f))
    assert table[0] == R.HEADER
    assert len(table) == 1 + len(rows)
    assert (tmp_path / "reality.md").read_text().count("\n| tiny |") == len(rows)
    assert (tmp_path / "reality_tau.png").stat().st_size > 0


def test_cases_sweep_one_factor_at_a_time() -> None:
    """Every case differs from the default in the field its factor names only."""
    fields = {
        "rotor": {"tau_truth", "tau_model"},
        "parameters": {"size", "seed"},
        "latency": {"latency_steps"},
        "bias": {"bias"},
    }
    full = R.cases()
    assert len(full) == 16 and len(R.cases(quick=True)) < len(full)
    for c in full[1:]:
        diff = {
            k
            for k in ("tau_truth", "tau_model", "size", "seed", "latency_steps", "bias")
            if getattr(c, k) != getattr(R.DEFAULT, k)
        }
        assert diff and diff <= fields[c.factor], c


def _clean_flight(
    paper_model: Model,
    K: Any,
    monkeypatch: pytest.MonkeyPatch,
    latency_steps: int,
    controller: str,
    duration: float,
) -> dict[str, Any]:
    """50 ms rotors, model = truth, perfect sensors, no drag, ``latency_steps``
    of extra delay on every measurement (not told to the controller)."""
    from aerman.sim import SensorNoise

    monkeypatch.setattr(R, "sensors", lambda case: SensorNoise())
    monkeypatch.setattr(R, "ROTOR_DRAG", 0.0)
    case = replace(R.DEFAULT, size=0.0, bias=False, latency_steps=latency_steps)
    return R.fly(R.Job(case, controller, 1, duration, paper_model.to_dict(), K))


def _still_arm(model: Model, K: Any, latency_steps: int, **options: Any) -> tuple[float, float]:
    """The small-signal test of a delay margin: the same clean plant, the arm
    held still at q = 0 (balanced), the vehicle released 20 mrad off in roll
    and pitch, 10 s. Returns the largest |roll| over 0.5-2.5 s and over the
    last 2 s (rad; inf if lost)."""
    from aerman import _core
    from aerman import trajectories as tr
    from aerman.sim import Delay, Plant, PlantState, SensorNoise

    dur = 10.0
    traj = tr.JointTrajectory([tr.Constant(0.0)] * model.n_links, dur)
    plant = Plant(model, dt=R.DT, noise=SensorNoise(), seed=1, rotor_drag=0.0)
    state = plant.reset(euler=(0.02, 0.02, 0.0), reference=traj)
    ctrl = _core.Controller(model, K, dt=R.DT, **options)
    delay = Delay[PlantState](latency_steps, state)
    n = round(dur / R.DT)
    roll = np.empty(n)
    for k in range(n):
        w = ctrl.step(
            **delay(state).controller_inputs(), setpoint_position=np.zeros(3), setpoint_yaw=0.0
        )
        roll[k] = abs(state.truth.euler[0])
        if float(np.linalg.norm(state.truth.position)) >= R.LOST:
            return float(roll[500:2500].max()), math.inf
        state = plant.step(w)
    return float(roll[500:2500].max()), float(roll[-2000:].max())


def _authority(model: Model, K: Any, tau_fit: float, **options: Any) -> list[tuple[float, float]]:
    """The still-arm release of :func:`_still_arm` (50 ms rotors, clean plant),
    3 s: per roll and pitch, the least-squares ratio ``b`` of the true
    angular acceleration ω̇ to the commanded ν2 through a first-order lag of
    ``tau_fit`` (s), and the relative residual of that fit."""
    from aerman import _core
    from aerman import trajectories as tr
    from aerman.sim import Plant, SensorNoise

    dur = 3.0
    traj = tr.JointTrajectory([tr.Constant(0.0)] * model.n_links, dur)
    plant = Plant(model, dt=R.DT, noise=SensorNoise(), seed=1, rotor_drag=0.0)
    state = plant.reset(euler=(0.02, 0.02, 0.0), reference=traj)
    ctrl = _core.Controller(model, K, dt=R.DT, **options)
    n = round(dur / R.DT)
    nu = np.zeros((n, 2))
    acc = np.zeros((n, 2))
    decay = math.exp(-R.DT / tau_fit)
    lagged = np.zeros(2)
    for k in range(n):
        w = ctrl.step(**state.controller_inputs(), setpoint_position=np.zeros(3), setpoint_yaw=0.0)
        last = ctrl.last
        assert last is not None
        lagged = last.nu2[:2] + (lagged - last.nu2[:2]) * decay
        nu[k] = lagged
        state = plant.step(w)
        acc[k] = state.truth.body_rate_dot[:2]
    out = []
    for ax in (0, 1):
        x, z = nu[20:2000, ax], acc[20:2000, ax]
        b = float(x @ z / (x @ x))
        out.append((b, float(np.linalg.norm(z - b * x) / np.linalg.norm(z))))
    return out


def test_whole_inertia_restores_the_authority(paper_model: Model, gains50: Any) -> None:
    """docs/derivations.md#whole-inertia and #lead, in MuJoCo: 50 ms rotors
    (model = truth), the arm still, the model's defaults (eq28 with the whole
    vehicle's inertia I_C, the 20 ms rotor lead). The true ω̇ of roll and
    pitch is ``b`` × the commanded ν2 through an exact 20 ms lag: with
    compensation off measured b = 1.000, residual < 1e-3 (asserted
    |b − 1| < 0.02, residual < 0.01); with I_b alone it was 0.586
    (I_b / I_C). With exact compensation b = 0.944 (residual 0.015): its
    gravity term's estimated v̇ of O still carries part of the arm's
    reaction, m_s r_oc × (ω̇ × r_oc), late (asserted 0.9-1.0)."""
    model = R.nominal_model(paper_model, 0.05)
    for b, res in _authority(model, gains50, 0.02, compensate=False):
        assert abs(b - 1.0) < 0.02 and res < 0.01, (b, res)
    for b, res in _authority(model, gains50, 0.02):
        assert 0.9 < b < 1.0 and res < 0.03, (b, res)


def test_whole_controller_delay_margin(paper_model: Model, monkeypatch: pytest.MonkeyPatch) -> None:
    """docs/reality.md#delay-margin. The 50 ms design, the controller as built
    by default (eq28 with the whole vehicle's inertia, the 20 ms rotor lead,
    the tilt integral, the observer with 0.7 of its torque): the whole tilt
    loop of the synthesis, tilt integral included, gives D = 69.5 ms (stored
    in the design; 71.6 ms without the integral; eq30's roll 72.6 ms). With
    the arm still, released 20 mrad off, ⌊0.9 D⌋ = 62 ms of extra latency
    decays (asserted below half; the figures of the docs were measured at
    64 ms: exact max |roll| 6.3 mrad over 0.5-2.5 s, 0.009 mrad over the
    last 2 s) and ⌈1.1 D⌉ = 77 ms grows (79 ms in the docs: both lost). The
    moving-arm hover (exact, default) flies at 50 ms (max |e_p| 8.9 mm,
    asserted < 2×; lost at 64 ms: the observer's estimate of the arm's
    wrench is late by the latency it is not told), and without the observer
    at ⌊0.9 D⌋ (20.2 mm at 64 ms, asserted < 40 mm). The paper's ω̇_b terms
    without the lead still grow at
    10 ms (the loop they close through a late ω̇_b estimate)."""
    model = R.nominal_model(paper_model, 0.05)
    g = aerman.synthesize(model)
    assert g.margins is not None and g.whole_loop is not None
    assert min(a.delay_margin for a in g.margins.axes) == pytest.approx(0.0726, rel=0.01)
    d = min(a.delay_margin for a in g.whole_loop.axes)
    assert d == pytest.approx(0.0695, rel=0.01)
    stable, unstable = math.floor(0.9 * d / R.DT), math.ceil(1.1 * d / R.DT)
    for opts in ({"compensate": False}, {}):
        first, last = _still_arm(model, g.K, stable, **opts)
        assert last < 0.5 * first, (opts, first, last)
        first, last = _still_arm(model, g.K, unstable, **opts)
        assert last > first, (opts, first, last)
    first, last = _still_arm(
        model, g.K, 10, compensate_angular_acceleration=True, rotor_lead_tau=0.0
    )
    assert last > first, (first, last)
    s = _clean_flight(paper_model, g.K, monkeypatch, 50, "exact", 10.0)
    assert s["airborne"] and s["max_abs_position"] < 0.018, s
    from aerman import _core

    monkeypatch.setattr(_core, "Controller", partial(_core.Controller, reject_unmodelled=False))
    s = _clean_flight(paper_model, g.K, monkeypatch, stable, "exact", 10.0)
    assert s["airborne"] and s["max_abs_position"] < 0.040, s
