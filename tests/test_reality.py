"""The realistic-plant experiment (docs/reality.md): short flights of its cases
and the table of a tiny run."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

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


def test_whole_controller_delay_margin(paper_model: Model, monkeypatch: pytest.MonkeyPatch) -> None:
    """The certificate's delay margin of the 50 ms design (roll, 72.6 ms) is
    not the whole controller's in MuJoCo (docs/reality.md#delay-margin):
    with ⌈1.1 ×⌉ of it (80 ms) off and exact are lost (measured at 1.4 s /
    1.8 s; asserted lost within 4 s), and so they are at ⌊0.9 ×⌋ (65 ms:
    2.1 s / 1.8 s). Off keeps flying with 35 ms (measured 10 s airborne, max
    |e_p| 0.38 m; asserted airborne for 6 s)."""
    g = aerman.synthesize(R.nominal_model(paper_model, 0.05))
    assert g.margins is not None
    dm = min(a.delay_margin for a in g.margins.axes)
    assert dm == pytest.approx(0.0726, rel=0.01)
    for factor in (0.9, 1.1):
        steps = math.floor(factor * dm / R.DT) if factor < 1 else math.ceil(factor * dm / R.DT)
        for controller in ("off", "exact"):
            s = _clean_flight(paper_model, g.K, monkeypatch, steps, controller, 4.0)
            assert not s["airborne"], (factor, controller, s)
    s = _clean_flight(paper_model, g.K, monkeypatch, 35, "off", 6.0)
    assert s["airborne"], s
