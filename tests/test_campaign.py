"""Monte Carlo campaigns: spec validation, seeds, determinism over workers,
resume, failures recorded, report and replay (short flights: 0.6 s at 500 Hz).
Over 400 lines: the fixtures share one small campaign across the tests."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from aerman import ModelError
from aerman.campaign import (
    CampaignDirError,
    SpecError,
    read_runs,
    read_spec,
    replay_run,
    run_campaign,
    sample_seed,
    sample_values,
    spec_from_dict,
    write_report,
)
from aerman.campaign.flight import Series, metrics
from aerman.campaign.report import spearman, summarise
from aerman.campaign.runner import FAIL_ENV, execute, task_list
from aerman.campaign.sampling import perturbed_model

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "examples" / "paper_hexarm.toml"
PYTHON_DIR = Path(__import__("aerman").__file__).resolve().parents[1]
VOLATILE = ["wall_s", "host", "worker"]


def base_spec(**over: object) -> dict:
    d: dict = {
        "name": "t",
        "model": str(MODEL),
        "samples": 3,
        "duration": 0.6,
        "dt": 0.002,
        "scenario": {
            "arm": "period1",
            "payload": {"mass": 0.0, "time": 0.3},
            "sensors": {"noise": 1.0},
        },
        "controllers": [{"name": "off", "compensate": "off"}, {"name": "exact"}],
        "parameters": {
            "payload.mass": {"dist": "uniform", "low": 0.0, "high": 0.4},
            "uav.mass": {
                "dist": "normal",
                "mean": 1.0,
                "std": 0.03,
                "low": 0.92,
                "high": 1.08,
                "mode": "scale",
            },
            "arm.links[0].com[2]": {
                "dist": "uniform",
                "low": -0.01,
                "high": 0.01,
                "mode": "offset",
            },
            "sensors.latency_steps": {"dist": "choice", "values": [0, 1, 2]},
        },
    }
    d.update(over)
    return d


def write_spec(path: Path, data: dict) -> Path:
    import tomli_w

    path.write_text(tomli_w.dumps(data))
    return path


def stable(table: pa.Table) -> pa.Table:
    return table.drop_columns(VOLATILE)


def same_rows(a: pa.Table, b: pa.Table) -> bool:
    """Every column but the volatile ones equal, NaN equal to NaN (a metric such
    as ``settle_s`` is NaN for a run that never settled)."""
    a, b = stable(a), stable(b)
    if a.schema != b.schema or a.num_rows != b.num_rows:
        return False
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        for u, v in zip(x, y, strict=True):
            both_nan = isinstance(u, float) and isinstance(v, float) and u != u and v != v
            if u != v and not both_nan:
                return False
    return True


@pytest.fixture(scope="module")
def gains_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from aerman import load_model, synthesize

    path = tmp_path_factory.mktemp("gains") / "gains.toml"
    synthesize(load_model(MODEL)).save(path)
    return path


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory: pytest.TempPathFactory, gains_file: Path) -> Path:
    return write_spec(
        tmp_path_factory.mktemp("spec") / "spec.toml", base_spec(gains=str(gains_file))
    )


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory: pytest.TempPathFactory, spec_path: Path) -> Path:
    out = tmp_path_factory.mktemp("w1") / "camp"
    s = run_campaign(read_spec(spec_path), out, workers=1, progress=False)
    assert (s.done, s.errors) == (6, 0)
    return out


# ---------------------------------------------------------------------------
# the spec
# ---------------------------------------------------------------------------
def _params(**p: dict) -> dict:
    return {"parameters": p}


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"sampels": 3}, "sampels: unknown key"),
        ({"samples": 0}, "samples: must be >= 1"),
        (
            _params(**{"uav.mass": {"dist": "uniform", "low": 5.0, "high": 4.0}}),
            'parameters."uav.mass".low: low (5) must be less than high (4)',
        ),
        (
            _params(**{"uav.mass": {"dist": "uniform", "low": 4.0, "high": 5.0, "sd": 1}}),
            'parameters."uav.mass".sd: unknown key',
        ),
        (
            _params(**{"arm.links[5].mass": {"dist": "uniform", "low": 0.1, "high": 0.2}}),
            'parameters."arm.links[5].mass": not a scenario key',
        ),
        (
            _params(**{"uav.weight": {"dist": "uniform", "low": 0.1, "high": 0.2}}),
            "uav.weight does not exist",
        ),
        (
            _params(**{"rotors.time_constant": {"dist": "uniform", "low": 0.01, "high": 0.02}}),
            "rotors.time_constant does not exist",
        ),
        (
            _params(**{"uav.mass": {"dist": "lognormal", "low": 1, "high": 2}}),
            'parameters."uav.mass".dist: expected one of',
        ),
        (
            _params(**{"uav.inertia": {"dist": "uniform", "low": 0.9, "high": 1.1}}),
            'parameters."uav.inertia".mode: a path to an array can only be scaled',
        ),
        (
            _params(**{"sensors.latency_steps": {"dist": "uniform", "low": 0.0, "high": 2.0}}),
            "sensors.latency_steps is an integer",
        ),
        ({"controllers": [{"name": "a", "compensate": "eq22"}]}, "controllers[0].compensate"),
        ({"controllers": [{"name": "a"}, {"name": "a"}]}, "controllers[1].name: duplicate"),
        ({"controllers": [{"name": "x", "kind": "lqr"}]}, "controllers[0].kind"),
        ({"scenario": {"arm": "period1", "wind": 3}}, "scenario.wind: unknown key"),
        ({"model": "no_such_model.toml"}, "model: cannot read"),
    ],
)
def test_bad_spec_is_refused_by_name(tmp_path: Path, over: dict, field: str) -> None:
    data = base_spec()
    if "parameters" in over:
        data["parameters"] = over.pop("parameters")
    data.update(over)
    with pytest.raises(SpecError) as e:
        read_spec(write_spec(tmp_path / "bad.toml", data))
    assert field in str(e.value)
    assert str(tmp_path / "bad.toml") in str(e.value)


def test_model_path_is_relative_to_the_spec(tmp_path: Path) -> None:
    (tmp_path / "m.toml").write_bytes(MODEL.read_bytes())
    spec = read_spec(write_spec(tmp_path / "s.toml", base_spec(model="m.toml")))
    assert spec.model_path == tmp_path / "m.toml"
    # the same model bytes elsewhere: same hashes (the path does not enter)
    assert spec.spec_hash == spec_from_dict(base_spec()).spec_hash


def test_seed_depends_on_physics_and_index_only() -> None:
    ref = spec_from_dict(base_spec())
    fewer = spec_from_dict(
        base_spec(samples=100, controllers=[{"name": "eq21", "compensate": "eq21"}])
    )
    other = spec_from_dict(base_spec(duration=0.8))
    assert ref.seed_hash == fewer.seed_hash and ref.spec_hash != fewer.spec_hash
    assert other.seed_hash != ref.seed_hash
    seeds = [sample_seed(ref.seed_hash, i) for i in range(50)]
    assert len(set(seeds)) == 50 and all(0 <= s < 2**63 for s in seeds)
    assert sample_values(ref, 7) == sample_values(fewer, 7)
    assert sample_values(ref, 7) != sample_values(other, 7)


def test_distributions_stay_in_bounds() -> None:
    spec = spec_from_dict(
        base_spec(
            parameters={
                "uav.mass": {"dist": "normal", "mean": 4.2, "std": 1.0, "low": 4.0, "high": 4.3},
                "sensors.latency_steps": {"dist": "integer", "low": 0, "high": 3},
                "sensors.noise": {"dist": "choice", "values": [0.0, 2.0]},
            }
        )
    )
    vals = [sample_values(spec, i)[1] for i in range(400)]
    m = np.array([v["uav.mass"] for v in vals])
    assert m.min() >= 4.0 and m.max() <= 4.3
    assert set(v["sensors.latency_steps"] for v in vals) == {0.0, 1.0, 2.0, 3.0}
    assert set(v["sensors.noise"] for v in vals) == {0.0, 2.0}


def test_perturbed_model_goes_through_the_loader() -> None:
    spec = spec_from_dict(
        base_spec(
            parameters={
                "uav.mass": {"dist": "uniform", "low": 1.1, "high": 1.2, "mode": "scale"},
                "arm.links[1].com[0]": {
                    "dist": "uniform",
                    "low": 0.01,
                    "high": 0.02,
                    "mode": "offset",
                },
                "uav.inertia": {"dist": "uniform", "low": 1.5, "high": 1.6, "mode": "scale"},
            }
        )
    )
    _, v = sample_values(spec, 0)
    m = perturbed_model(spec, v)
    assert m.mass_uav == pytest.approx(4.2 * v["uav.mass"], rel=1e-15)
    assert m.links[1].com[0] == pytest.approx(-0.10 + v["arm.links[1].com[0]"], rel=1e-15)
    assert m.uav_inertia[2, 2] == pytest.approx(0.16 * v["uav.inertia"], rel=1e-15)
    bad = spec_from_dict(
        base_spec(parameters={"arm.links[0].mass": {"dist": "uniform", "low": -1.0, "high": -0.5}})
    )
    with pytest.raises(ModelError, match=r"arm.links\[0\].mass"):
        perturbed_model(bad, sample_values(bad, 0)[1])
    # in a campaign the refusal is recorded as the run's error
    row = execute(bad, np.zeros((6, 12)), 0, "off")
    assert row["status"] == "error" and "arm.links[0].mass" in row["error"]
    assert math.isnan(row["max_e_p"]) and row["survived"] is False


def test_settle_time_definition() -> None:
    spec = spec_from_dict(
        base_spec(
            scenario={"setpoint": {"step_time": 0.2, "step_x": 0.3}}, metrics={"settle_band": 0.05}
        )
    )
    t = np.arange(300) * 0.002
    d = np.where(t < 0.2, 0.01, 0.3 * np.exp(-(t - 0.2) / 0.05))
    e = np.column_stack([d, 0 * t, 0 * t])
    m = metrics(spec, spec.scenario, "ok", Series(t, e, 0 * t, t > 0.5, 0 * e))
    # |e_p| leaves the band at the step and re-enters at 0.2 + 0.05 ln(6) = 0.2896 s
    first_in = t[(t > 0.2) & (d < 0.05)][0]
    assert m["settle_s"] == pytest.approx(first_in - 0.2, abs=1e-12)
    assert m["max_e_p"] == pytest.approx(0.3)
    assert m["saturation_s"] == pytest.approx(np.sum(t > 0.5) * 0.002)
    assert math.isnan(
        metrics(spec, spec.scenario, "lost", Series(t, e, 0 * t, t < 0, 0 * e))["settle_s"]
    )


# ---------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------
def test_one_and_two_workers_give_identical_rows(
    one_worker: Path, spec_path: Path, tmp_path: Path
) -> None:
    out = tmp_path / "w2"
    run_campaign(read_spec(spec_path), out, workers=2, progress=False)
    a, b = read_runs(one_worker), read_runs(out)
    assert a.num_rows == 6 and same_rows(a, b)
    assert set(a.column("status").to_pylist()) == {"ok"}
    assert len(set(b.column("worker").to_pylist())) == 2
    # paired: one seed and one draw per sample, shared by its controllers
    rows = a.to_pylist()
    for i in range(0, 6, 2):
        assert rows[i]["seed"] == rows[i + 1]["seed"]
        assert rows[i]["p:uav.mass"] == rows[i + 1]["p:uav.mass"]
    # the controllers differ (exact compensation beats none on mean |e_y|)
    for i in range(0, 6, 2):
        ex, off = rows[i], rows[i + 1]
        assert (ex["controller"], off["controller"]) == ("exact", "off")
        assert ex["mean_e_y"] < off["mean_e_y"]


def test_resume_after_limit_gives_the_same_dataset(
    one_worker: Path, spec_path: Path, tmp_path: Path
) -> None:
    out = tmp_path / "r"
    spec = read_spec(spec_path)
    s1 = run_campaign(spec, out, workers=1, limit=1, progress=False)
    assert (s1.total, s1.done) == (2, 2)
    s2 = run_campaign(spec, out, workers=2, progress=False)
    assert (s2.total, s2.skipped, s2.done) == (6, 2, 4)
    s3 = run_campaign(spec, out, workers=2, progress=False)
    assert s3.done == 0
    t = read_runs(out)
    assert same_rows(t, read_runs(one_worker))
    keys = list(
        zip(t.column("sample").to_pylist(), t.column("controller").to_pylist(), strict=True)
    )
    assert sorted(keys) == sorted(task_list(spec)) and len(set(keys)) == len(keys)


def test_resume_after_kill_gives_the_same_dataset(
    one_worker: Path, tmp_path: Path, gains_file: Path
) -> None:
    # a longer campaign (2 s flights, 8 runs), killed with SIGKILL after its first run
    data = base_spec(gains=str(gains_file), samples=4, duration=2.0)
    spec_file = write_spec(tmp_path / "k.toml", data)
    out = tmp_path / "k"
    env = dict(os.environ, PYTHONPATH=str(PYTHON_DIR))
    cmd = [
        sys.executable,
        "-m",
        "aerman.campaign",
        "run",
        str(spec_file),
        "-o",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "runs").is_dir() and any((out / "runs").glob("*.parquet")):
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its worker
    finally:
        proc.wait(timeout=60)
    stored = len(list((out / "runs").glob("*.parquet")))
    assert 1 <= stored < 8, stored
    s = run_campaign(read_spec(spec_file), out, workers=2, progress=False)
    assert s.skipped == stored and s.done == 8 - stored
    ref = tmp_path / "k_ref"
    run_campaign(read_spec(spec_file), ref, workers=2, progress=False)
    assert same_rows(read_runs(out), read_runs(ref))
    assert not list((out / "runs").glob(".*"))  # no half-written file left behind


def test_changed_spec_is_refused_unless_new(
    one_worker: Path, tmp_path: Path, gains_file: Path
) -> None:
    changed = read_spec(
        write_spec(tmp_path / "c.toml", base_spec(gains=str(gains_file), duration=0.5))
    )
    with pytest.raises(CampaignDirError, match=r"another spec.*--new"):
        run_campaign(changed, one_worker, workers=1, progress=False)
    out = tmp_path / "c"
    run_campaign(
        read_spec(write_spec(tmp_path / "d.toml", base_spec(gains=str(gains_file)))),
        out,
        workers=1,
        limit=1,
        progress=False,
    )
    s = run_campaign(changed, out, workers=1, limit=1, new=True, progress=False)
    assert s.skipped == 0 and read_runs(out).num_rows == 2


def test_a_task_that_raises_is_recorded(
    tmp_path: Path, spec_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(FAIL_ENV, "1")  # the workers inherit it: sample 1 raises
    out = tmp_path / "f"
    s = run_campaign(read_spec(spec_path), out, workers=2, progress=False)
    assert (s.done, s.errors) == (6, 2)
    rows = read_runs(out).to_pylist()
    bad = [r for r in rows if r["status"] == "error"]
    assert [r["sample"] for r in bad] == [1, 1]
    assert all("injected failure of sample 1" in r["error"] for r in bad)
    assert all(r["status"] == "ok" for r in rows if r["sample"] != 1)
    res = summarise(out)  # the report counts them and leaves them out of the quantiles
    assert res["controllers"]["exact"]["errors"] == 1
    assert res["controllers"]["exact"]["survival"] == pytest.approx(2 / 3)
    ok = [r["max_e_p"] for r in rows if r["controller"] == "exact" and r["status"] == "ok"]
    assert res["controllers"]["exact"]["max_e_p_max"] == max(ok)
    assert res["ratios"]["exact"]["max_e_p"]["pairs"] == 2
    assert "injected failure" in write_report(out, figures=False).read_text()


def test_a_lost_vehicle_is_recorded(tmp_path: Path, gains_file: Path) -> None:
    # a thrust coefficient 45 % short: the vehicle sinks out of the 0.5 m radius
    data = base_spec(
        gains=str(gains_file),
        samples=1,
        duration=1.5,
        controllers=[{"name": "off", "compensate": "off"}],
        parameters={
            "rotors.thrust_coeff": {"dist": "uniform", "low": 0.55, "high": 0.56, "mode": "scale"}
        },
    )
    out = tmp_path / "l"
    s = run_campaign(
        read_spec(write_spec(tmp_path / "l.toml", data)), out, workers=1, progress=False
    )
    (row,) = read_runs(out).to_pylist()
    assert s.lost == 1 and row["status"] == "lost" and row["survived"] is False
    assert row["max_e_p"] >= 0.5 and row["flown_s"] < 1.5 and ">= 0.5 m" in row["error"]


# ---------------------------------------------------------------------------
# report and replay
# ---------------------------------------------------------------------------
def test_report(one_worker: Path) -> None:
    path = write_report(one_worker)
    text = path.read_text()
    for part in (
        "Survival",
        "max_e_p",
        "Paired comparison against `off`",
        "Spearman",
        "Worst 10 runs",
    ):
        assert part in text
    assert (one_worker / "cdf_max_e_p.png").stat().st_size > 1000
    res = summarise(one_worker)
    rows = read_runs(one_worker).to_pylist()
    ex = [r["max_e_p"] for r in rows if r["controller"] == "exact"]
    assert res["controllers"]["exact"]["max_e_p_max"] == max(ex)
    assert res["controllers"]["exact"]["max_e_p_p50"] == float(np.median(ex))
    assert res["controllers"]["off"]["survival"] == 1.0
    assert res["ratios"]["exact"]["mean_e_y"]["better"] == 1.0
    assert res["worst"][0]["max_e_p"] == max(r["max_e_p"] for r in rows)
    x = np.arange(10.0)
    assert spearman(x, x**3) == pytest.approx(1.0) and spearman(x, -x) == pytest.approx(-1.0)


def test_replay_reproduces_the_stored_run(one_worker: Path) -> None:
    (r,) = replay_run(one_worker, 2, "exact", figures=False)
    assert r.matches is True and r.stored is not None
    ts = np.loadtxt(r.csv, delimiter=",", skiprows=1)
    assert ts.shape == (300, 9)
    assert np.linalg.norm(ts[:, 1:4], axis=1).max() == r.stored["max_e_p"]
    with pytest.raises(ValueError, match="sample"):
        replay_run(one_worker, 3)


def test_command_line(one_worker: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import argparse

    from aerman.campaign.cli import add_campaign_commands

    parser = argparse.ArgumentParser(prog="aerman")
    add_campaign_commands(parser.add_subparsers(dest="command", required=True))

    def main(*argv: str) -> int:
        args = parser.parse_args(["campaign", *argv])
        return int(args.func(args))

    bad = write_spec(tmp_path / "bad.toml", base_spec(samples=0))
    assert main("run", str(bad), "-o", str(tmp_path / "x")) == 2
    assert "samples: must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main("report", str(one_worker), "--no-figures") == 0
    assert main("replay", str(one_worker), "0", "--controller", "off", "--no-figures") == 0
    assert "equal to the stored run" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main("run", str(bad), "-o", "x", "--workers", "0")


@pytest.mark.parametrize("name", ["campaign_payload.toml", "campaign_reality.toml"])
def test_example_specs_are_valid(name: str) -> None:
    spec = read_spec(ROOT / "examples" / name)
    assert spec.samples * len(spec.controllers) >= 300 and spec.parameters
    _, values = sample_values(spec, 0)
    perturbed_model(spec, values)  # the core accepts the first sample


def test_payload_pickup_and_latency_reach_the_plant(gains_file: Path) -> None:
    from aerman import load_gains

    K = np.array(load_gains(gains_file).K)

    def run(**scenario: object) -> dict:
        sc = {"arm": "period1", **scenario}
        spec = spec_from_dict(base_spec(samples=1, duration=1.0, scenario=sc, parameters={}))
        row = execute(spec, K, 0, "off")
        assert row["status"] == "ok", row["error"]
        return row

    none = run()
    picked = run(payload={"mass": 0.4, "time": 0.5})
    carried = run(payload={"mass": 0.4, "time": 0.0})
    late = run(sensors={"latency_steps": 3})
    # 0.4 kg on a 5 kg vehicle sags it: measured mean |e_z| 18x the payload-free
    # flight when picked up at 0.5 s and 60x when carried from the start (threshold 5x)
    assert picked["mean_e_z"] > 5 * none["mean_e_z"]
    assert carried["mean_e_z"] > 2 * picked["mean_e_z"]  # measured 3.4x: heavier for longer
    assert carried["mean_e_z"] != picked["mean_e_z"]
    assert late["max_e_p"] != none["max_e_p"]
