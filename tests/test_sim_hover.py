"""The simulator's hover helpers: eq22 allocation with yaw desaturated first,
the hover controller, the flight-log row format."""

from __future__ import annotations

import numpy as np
import pytest

from aerman.sim import (
    HoverController,
    Plant,
    SensorNoise,
    allocate,
    allocation_matrix,
    hover_rotor_speeds,
)
from aerman.trajectories import experiment1
from sim_support import (
    MODELS,
    model_for,
)


@pytest.fixture(scope="module", params=MODELS)
def any_model(request, paper_model):
    return model_for(request.param, paper_model)


# ---------------------------------------------------------------------------
# the hover helper
# ---------------------------------------------------------------------------
def test_allocate_inverts_eq22_and_desaturates_yaw_first(paper_model):
    """allocate reproduces (F_t, τ) exactly when it fits; with too much yaw demand
    it keeps thrust, roll and pitch and reduces only yaw."""
    ms, g = paper_model.mass_total, paper_model.gravity
    A = allocation_matrix(paper_model)
    w, sat = allocate(paper_model, ms * g, [0.3, -0.2, 0.1])
    assert not sat
    assert np.abs(A @ (w * w) - [ms * g, 0.3, -0.2, 0.1]).max() < 1e-9
    w, sat = allocate(paper_model, ms * g, [0.3, -0.2, 5.0])
    assert sat
    out = A @ (w * w)
    assert np.abs(out[:3] - [ms * g, 0.3, -0.2]).max() < 1e-9
    assert 0.0 < out[3] < 5.0
    r = paper_model.rotors
    assert np.all(w >= r.min_speed - 1e-9) and np.all(w <= r.max_speed + 1e-9)


def test_hover_controller_holds_position_during_experiment1(paper_model):
    """The hover helper keeps O within 0.1 m and the tilt within 0.1 rad of the
    set point over 3 s of experiment 1, without rotor saturation."""
    plant = Plant(paper_model)
    s = plant.reset(reference=experiment1())
    ctrl = HoverController(paper_model)
    for _ in range(3000):
        s = plant.step(ctrl(s))
        assert not s.truth.saturated
        assert np.abs(s.truth.position).max() < 0.1
        assert np.abs(s.truth.euler[:2]).max() < 0.1


def test_log_row_round_trips_through_the_log_reader(paper_model, tmp_path):
    """PlantState.log_row() follows logio.log_header(n): written with
    write_csv_atomic and read back with read_log, every group is the state's."""
    from aerman.logio import log_header, read_log, write_csv_atomic

    plant = Plant(paper_model, noise=SensorNoise.estimator_experiment(), seed=3)
    s = plant.reset(reference=experiment1())
    states = [s]
    for _ in range(20):
        s = plant.step(hover_rotor_speeds(paper_model) * 1.01)
        states.append(s)
    header = log_header(paper_model.n_links)
    rows = [x.log_row() for x in states]
    assert all(len(r) == len(header) for r in rows)
    path = tmp_path / "log.csv"
    write_csv_atomic(path, header, rows)
    log = read_log(path, paper_model.n_links)

    def pick(f):
        return np.array([f(x) for x in states])

    assert np.array_equal(log.t, pick(lambda x: x.t))
    assert np.array_equal(log.position, pick(lambda x: x.position))
    assert np.array_equal(log.body_rate, pick(lambda x: x.body_rate))
    assert np.array_equal(log.q, pick(lambda x: x.q))
    assert np.array_equal(log.qdd, pick(lambda x: x.qdd_ref))
    assert np.array_equal(log.specific_force, pick(lambda x: x.specific_force))
    assert np.array_equal(log.rotor_speeds, pick(lambda x: x.truth.rotor_speeds))
    assert np.array_equal(log.tau_measured, pick(lambda x: x.truth.tau_dis))
    assert np.array_equal(log.F_measured, pick(lambda x: x.truth.F_dis))
