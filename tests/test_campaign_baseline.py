"""Campaigns with the PX4-style baseline as a controller, and the rotor time
constant as an uncertain parameter (short flights: 0.6 s at 500 Hz)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa  # type: ignore[import-untyped]
import pytest

from aerman.baseline import published_gains as baseline_gains
from aerman.campaign import SpecError, read_runs, run_campaign, sample_values, spec_from_dict
from aerman.campaign.sampling import perturbed_model
from aerman.sim import Plant

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "examples" / "paper_hexarm.toml"
MODEL_50MS = ROOT / "examples" / "paper_hexarm_50ms.toml"
VOLATILE = ["wall_s", "host", "worker"]


def spec(**over: object) -> dict[str, Any]:
    d: dict[str, Any] = {
        "name": "b",
        "model": str(MODEL),
        "samples": 2,
        "duration": 0.6,
        "dt": 0.002,
        "scenario": {
            "arm": "period1",
            "payload": {"mass": 0.0, "time": 0.3},
            "sensors": {"noise": 1.0},
        },
        "controllers": [{"name": "px4", "kind": "baseline"}, {"name": "off", "compensate": "off"}],
        "parameters": {"payload.mass": {"dist": "uniform", "low": 0.0, "high": 0.3}},
    }
    d.update(over)
    return d


def stable(t: pa.Table) -> pa.Table:
    return t.drop_columns([c for c in VOLATILE if c in t.column_names]).sort_by(
        [("sample", "ascending"), ("controller", "ascending")]
    )


def test_baseline_campaign_runs_and_is_deterministic(tmp_path: Path) -> None:
    s = spec_from_dict(spec())
    assert s.controller("px4").kind == "baseline"
    assert s.controller("px4").options == {"gains": "auto"}
    a = run_campaign(s, tmp_path / "a", workers=1, progress=False)
    b = run_campaign(s, tmp_path / "b", workers=2, progress=False)
    assert a.done == b.done == 4 and a.errors == b.errors == a.lost == 0
    ta, tb = stable(read_runs(tmp_path / "a", s)), stable(read_runs(tmp_path / "b", s))
    assert ta.equals(tb)
    rows = [r for r in ta.to_pylist() if r["controller"] == "px4"]
    assert len(rows) == 2 and all(r["status"] == "ok" for r in rows)
    # the tuned set holds the vehicle to a few cm in 0.6 s (measured ~1 cm)
    assert all(r["max_e_p"] < 0.1 for r in rows)


def test_baseline_gain_set_follows_the_rotor_time_constant() -> None:
    ideal = spec_from_dict(spec()).nominal_model()
    lag = spec_from_dict(spec(model=str(MODEL_50MS))).nominal_model()
    assert baseline_gains(ideal, "auto") == baseline_gains(ideal, "tuned")
    assert baseline_gains(lag, "auto") == baseline_gains(lag, "realistic")
    assert baseline_gains(ideal, "tuned") != baseline_gains(ideal, "lag")
    assert baseline_gains(lag, "realistic") != baseline_gains(lag, "lag")


@pytest.mark.parametrize(
    ("controller", "field"),
    [
        ({"name": "p", "kind": "baseline", "compensate": "exact"}, "controllers[0].compensate"),
        ({"name": "p", "kind": "baseline", "gains": "stiff"}, "controllers[0].gains"),
        ({"name": "p", "gains": "tuned"}, "controllers[0].gains"),
    ],
)
def test_bad_baseline_spec_is_refused_by_name(controller: dict[str, str], field: str) -> None:
    with pytest.raises(SpecError, match=field.replace("[", r"\[").replace("]", r"\]")):
        spec_from_dict(spec(controllers=[controller]))


def test_rotor_time_constant_reaches_the_plant() -> None:
    s = spec_from_dict(
        spec(
            model=str(MODEL_50MS),
            samples=20,
            parameters={"rotors.time_constant": {"dist": "uniform", "low": 0.02, "high": 0.06}},
        )
    )
    assert s.nominal_model().rotors.time_constant == 0.05
    taus = []
    for i in range(s.samples):
        _, v = sample_values(s, i)
        plant = Plant(perturbed_model(s, v), dt=s.dt)
        assert plant.rotor_dynamics.time_constant == pytest.approx(v["rotors.time_constant"])
        taus.append(plant.rotor_dynamics.time_constant)
    assert 0.02 <= min(taus) and max(taus) <= 0.06 and np.ptp(taus) > 0.01


def test_rotor_time_constant_is_refused_without_the_field(tmp_path: Path) -> None:
    # paper_hexarm.toml gives no time constant: the path does not exist there
    bad = spec(parameters={"rotors.time_constant": {"dist": "uniform", "low": 0.02, "high": 0.06}})
    with pytest.raises(SpecError, match=r"rotors\.time_constant"):
        spec_from_dict(bad)


def test_example_specs_fly_the_baseline_and_the_bench_spec_is_valid() -> None:
    from aerman.campaign import read_spec

    payload = read_spec(ROOT / "examples" / "campaign_payload.toml")
    reality = read_spec(ROOT / "examples" / "campaign_reality.toml")
    for s in (payload, reality):
        assert any(c.kind == "baseline" for c in s.controllers)
    assert any(p.name == "rotors.time_constant" for p in reality.parameters)
    bench = read_spec(ROOT / "examples" / "campaign_bench.toml")
    assert bench.samples * len(bench.controllers) == 80
