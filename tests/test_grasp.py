"""``aerman identify`` and the grasp experiment (docs/grasp.md), short versions.

- A log from the MuJoCo plant holding a known payload (no noise), written in
  the ``aerman estimate`` format, is identified by ``aerman identify`` to 2 %
  in mass and 2 mm in CoM.
- A log without ``ax ay az`` is refused, naming the column and the file.
- With no payload, identification on (the controller's ``identify_payload``
  and the experiment's host loop) keeps the mean x/y error within 1.05 × the
  same flight with it off.
- A short grasp flight: identification, the controller's own (c) and the
  host loop's (c′), beats the nominal model (b).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import aerman
from aerman import _core
from aerman.cli import main
from aerman.experiments import grasp
from aerman.logio import log_header, read_log, write_csv_atomic
from aerman.sim import Plant
from conftest import PAPER_MODEL

MASS, COM = grasp.PAYLOADS[2]  # 0.3 kg at (0.04, −0.02, 0.01) m


@pytest.fixture(scope="module")
def gains():
    return grasp.gains_for(aerman.load_model(PAPER_MODEL), realistic=False)


def _synthetic_log(path, model, K, duration=8.0, drop=()):
    """Fly the plant holding the payload from t = 0 (no noise), the arm in period-2
    motion from 0.5 s, the nominal controller; write the log in the estimate format."""
    plant = Plant(model)
    plant.grasp(MASS, COM)
    traj = grasp.trajectory(duration, t_grasp=0.5)
    state = plant.reset(position=(0.0, 0.0, -1.0), reference=traj)
    ctrl = _core.Controller(model, K, dt=grasp.DT)
    sp = np.array([0.0, 0.0, -1.0])
    rows = []
    for _ in range(round(duration / grasp.DT)):
        rows.append(state.log_row())
        w = ctrl.step(**state.controller_inputs(), setpoint_position=sp, setpoint_yaw=0.0)
        state = plant.step(w)
    header = log_header(model.n_links)
    data = np.array(rows)
    if drop:
        keep = [i for i, h in enumerate(header) if h not in drop]
        header, data = [header[i] for i in keep], data[:, keep]
    write_csv_atomic(path, header, data)
    return path


def test_identify_recovers_a_known_payload_from_a_clean_log(tmp_path, gains, capsys):
    """8 s clean log, payload 0.3 kg at (0.04, −0.02, 0.01) m: mass within 2 %,
    CoM within 2 mm (the issue's test; measured 0.05 %, 0.58 mm), converged,
    OUT.csv one row per input row."""
    model = aerman.load_model(PAPER_MODEL)
    log = _synthetic_log(tmp_path / "log.csv", model, gains)
    out = tmp_path / "ident.csv"
    assert main(["identify", str(PAPER_MODEL), str(log), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mass" in text and "com" in text and "converged" in text
    with open(out, newline="") as fh:
        r = list(csv.DictReader(fh))
    assert len(r) == round(8.0 / grasp.DT)
    last = r[-1]
    m = float(last["mass"])
    c = np.array([float(last[k]) for k in ("cx", "cy", "cz")])
    # the 2 % / 2 mm; measured 0.05 % and 0.58 mm, so 0.2 % / 1.5 mm (~4x, 2.6x)
    assert abs(m - MASS) / MASS < 0.002, m
    assert float(np.linalg.norm(c - np.array(COM))) < 1.5e-3, c
    assert float(last["converged"]) == 1.0
    assert 0.0 < float(last["mass_std"]) < 0.02
    # the printed/written stds are the first-order propagation from the covariance
    est = _core.PayloadEstimator(model, dt=grasp.DT)
    lg = read_log(log, model.n_links)
    for i in range(len(lg.t)):
        e = est.update(
            lg.position[i],
            lg.velocity[i],
            lg.euler[i],
            lg.body_rate[i],
            lg.q[i],
            lg.qd[i],
            lg.specific_force[i],
            lg.rotor_speeds[i],
            lg.qdd[i],
        )
    s_m, s_c = _first_order_std(e)
    assert float(last["mass_std"]) == pytest.approx(s_m, rel=1e-9)
    np.testing.assert_allclose(
        [float(last[k]) for k in ("cx_std", "cy_std", "cz_std")], s_c, rtol=1e-9
    )


@pytest.mark.parametrize(
    ("drop", "column"),
    [(("ax", "ay", "az"), "'ax'"), (tuple(f"w{i}" for i in range(1, 7)), "'w1'")],
)
def test_identify_refuses_a_log_without_accelerometer_or_rotor_speeds(
    tmp_path, gains, capsys, drop, column
):
    model = aerman.load_model(PAPER_MODEL)
    log = _synthetic_log(tmp_path / "partial.csv", model, gains, duration=0.05, drop=drop)
    out = tmp_path / "ident.csv"
    assert main(["identify", str(PAPER_MODEL), str(log), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert column in err and "partial.csv" in err
    assert not out.exists()


def _first_order_std(e):
    """σ_m and σ_c by hand from the covariance over (m, m c): J = [−c/m, 1/m]."""
    p = np.asarray(e.covariance).reshape(4, 4)
    m, c = e.mass, np.asarray(e.com)
    jac = np.hstack([-c[:, None] / m, np.eye(3) / m])
    return math.sqrt(p[0, 0]), np.sqrt(np.diag(jac @ p @ jac.T))


def _kw(gains, duration, t_grasp, identify_by):
    base = aerman.load_model(PAPER_MODEL).to_dict()
    return dict(
        duration=duration,
        realistic=False,
        base=base,
        K=gains,
        t_grasp=t_grasp,
        identify_by=identify_by,
    )


def _xy(s):
    return s["mean_abs_x"] + s["mean_abs_y"]


@pytest.fixture(scope="module")
def no_payload(gains):
    """No payload, 8 s of period-2 motion from 1 s, hover-experiment noise."""
    kw = _kw(gains, 8.0, 1.0, 2.0)
    return {
        c: grasp.fly(grasp.Job(None, c, **kw)).stats
        for c in ("nominal", "identify", "identify-host")
    }


def test_identification_on_does_not_hurt_without_a_payload(no_payload):
    """identify_payload=True keeps the mean x/y error within 1.05 × the same flight
    with it off (measured 1.000); so does the host loop (measured 1.005)."""
    off = no_payload["nominal"]
    for c in ("identify", "identify-host"):
        on = no_payload[c]
        assert on["airborne"]
        assert _xy(on) <= 1.05 * _xy(off), (c, _xy(on), _xy(off))


def test_mass_estimate_stays_near_zero_without_a_payload(no_payload):
    """The mass estimate 2 s after the empty "grasp": within 0.01 kg of zero
    (measured 0.0013 kg for both, the controller's and the host loop's)."""
    for c in ("identify", "identify-host"):
        assert no_payload[c]["mass_error"] < 0.01, c


@pytest.fixture(scope="module")
def grasp_flights(gains):
    """0.3 kg grasped at 1 s, arm moving, hover-experiment noise, 12 s; window
    from 6 s after the grasp."""
    kw = _kw(gains, 12.0, 1.0, 6.0)
    return {
        c: grasp.fly(grasp.Job(2, c, **kw)).stats for c in ("nominal", "identify", "identify-host")
    }


def test_host_identification_beats_the_nominal_model_after_a_grasp(grasp_flights):
    """Host loop (c′): mean x/y error over the nominal model's, measured 0.069,
    below 0.15 (about 2x; the experiment's target is 0.6)."""
    ratio = _xy(grasp_flights["identify-host"]) / _xy(grasp_flights["nominal"])
    assert ratio < 0.15, ratio


def test_controller_identification_beats_the_nominal_model_after_a_grasp(grasp_flights):
    """(c), ``identify_payload=True``: measured 0.069 of the nominal model's mean x/y
    error, below 0.15 (about 2x; the experiment's target is 0.6)."""
    ratio = _xy(grasp_flights["identify"]) / _xy(grasp_flights["nominal"])
    assert ratio < 0.15, ratio


def test_identify_baseline_takes_what_is_held_at_the_start_as_model_error(tmp_path, gains, capsys):
    """``--baseline S`` reaches the estimator: with the payload already held over
    the first 0.4 s (arm still), that part is taken as model error, so the final
    mass drops from the payload's to about half of it (measured 0.300 -> 0.151 kg;
    asserted below 0.2 kg, docs/grasp.md). A negative value is refused by the
    estimator's own check, naming the option, and nothing is written."""
    model = aerman.load_model(PAPER_MODEL)
    log = _synthetic_log(tmp_path / "log.csv", model, gains)
    out = tmp_path / "ident.csv"
    assert main(["identify", str(PAPER_MODEL), str(log), "--baseline", "0.4", "-o", str(out)]) == 0
    with open(out, newline="") as fh:
        last = list(csv.DictReader(fh))[-1]
    assert float(last["mass"]) < 0.2, last["mass"]
    bad = tmp_path / "bad.csv"
    assert main(["identify", str(PAPER_MODEL), str(log), "--baseline", "-1", "-o", str(bad)]) == 2
    assert "baseline_time" in capsys.readouterr().err
    assert not bad.exists()
