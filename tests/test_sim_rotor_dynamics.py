"""The plant's rotor lag and slew limit (docs/plant.md#rotor-dynamics) and the
linear rotor drag (docs/plant.md#rotor-drag)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import aerman
from aerman import Model
from aerman.sim import (
    Plant,
    RotorDynamics,
    SensorNoise,
    hover_rotor_speeds,
    lag_step,
    rotor_dynamics,
    rotor_wrench,
)
from aerman.sim._checks import FloatArray
from aerman.trajectories import random_multisine
from sim_support import lagged_model


def _step_response(
    model: Any, dyn: RotorDynamics | None, substeps: int = 1, n: int = 200, factor: float = 1.2
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Delivered speeds at the step boundaries after a step command from hover."""
    plant = Plant(model, substeps=substeps, rotors=dyn)
    w0 = hover_rotor_speeds(model)
    plant.reset(rotor_speeds=w0)
    cmd = w0 * np.array([factor, 1.0, 1.0 / factor, factor, 1.0, 1.0 / factor])
    out = []
    for _ in range(n):
        s = plant.step(cmd)
        out.append(s.truth.rotor_speeds)
        assert np.array_equal(s.truth.rotor_speeds, plant.rotor_speeds)
        assert np.array_equal(s.truth.rotor_command, cmd)
    return w0, cmd, np.array(out)


@pytest.mark.parametrize("substeps", [1, 4])
def test_lag_is_the_exact_exponential_at_step_boundaries(paper_model: Model, substeps: int) -> None:
    """A step command: ω_k = ω_c + (ω_0 − ω_c) e^(−k dt/τ) at every boundary k, to
    1e-12 of the step size (measured: < 1e-14), with one and with four substeps
    (the boundary value is the per-step definition either way)."""
    tau = 0.03
    w0, cmd, w = _step_response(paper_model, RotorDynamics(tau), substeps)
    k = np.arange(1, w.shape[0] + 1)[:, None]
    exact = cmd + (w0 - cmd) * np.exp(-k * 1e-3 / tau)
    size = np.abs(cmd - w0).max()
    assert size > 50.0
    assert np.abs(w - exact).max() < 1e-12 * size
    # the first step moved by (1 − e^(−dt/τ)) of the step, not all of it
    assert np.abs(w[0] - w0).max() == pytest.approx(size * (1 - math.exp(-1e-3 / tau)))


def test_lag_step_follows_the_definition() -> None:
    """lag_step: exponential, then the slew bound, then the speed range; τ = 0 is the command."""
    w = np.array([500.0, 500.0, 500.0])
    c = np.array([900.0, 100.0, 505.0])
    dyn = RotorDynamics(0.02, 1.0e4)
    out = lag_step(w, c, 1e-3, dyn, 150.0, 1050.0)
    lag = c + (w - c) * math.exp(-1e-3 / 0.02)
    assert np.abs(lag[:2] - w[:2]).min() > 19.0  # the lag asks for more than slew·dt = 10
    assert out[0] == 500.0 + 10.0 and out[1] == 500.0 - 10.0
    assert out[2] == lag[2]  # within the slew bound: the exponential
    assert np.array_equal(lag_step(w, c, 1e-3, RotorDynamics(), 150.0, 1050.0), [900, 150, 505])


_speed = st.floats(0.0, 1200.0)


@given(
    w=st.lists(_speed, min_size=6, max_size=6),
    c=st.lists(_speed, min_size=6, max_size=6),
    tau=st.floats(0.0, 0.2),
    slew=st.none() | st.floats(1.0, 1e6),
    dt=st.floats(1e-4, 2e-2),
)
def test_lag_step_moves_towards_the_command_within_bounds(
    w: list[float], c: list[float], tau: float, slew: float | None, dt: float
) -> None:
    """For any speeds, τ, slew and dt: the new speed lies between the old speed
    (clipped) and the command, changes by at most slew·dt, stays in the range."""
    lo, hi = 150.0, 1050.0
    wa, ca = np.array(w), np.clip(np.array(c), lo, hi)
    out = lag_step(wa, ca, dt, RotorDynamics(tau, slew), lo, hi)
    assert np.all(out >= lo) and np.all(out <= hi)
    a, b = np.minimum(np.clip(wa, lo, hi), ca), np.maximum(np.clip(wa, lo, hi), ca)
    assert np.all(out >= a - 1e-9) and np.all(out <= b + 1e-9)
    if slew is not None:
        inside = (wa >= lo) & (wa <= hi)
        assert np.all(np.abs(out - wa)[inside] <= slew * dt * (1 + 1e-12) + 1e-9)


def test_slew_limit_is_respected_and_reached(paper_model: Model) -> None:
    """With a slew limit the speed changes by at most slew·dt per step (and by
    exactly that while the lag asks for more); it still reaches the command."""
    slew = 5.0e3
    w0, cmd, w = _step_response(paper_model, RotorDynamics(0.01, slew), substeps=2, n=400)
    dw = np.abs(np.diff(np.vstack([w0, w]), axis=0))
    assert dw.max() <= slew * 1e-3 * (1 + 1e-12)
    assert dw[0].max() == pytest.approx(slew * 1e-3, rel=1e-12)
    assert np.abs(w[-1] - cmd).max() < 1e-6


def test_lagged_speeds_stay_in_range_and_saturation_is_the_command(paper_model: Model) -> None:
    """A command beyond max_speed is clipped first (flagged); the lag then
    approaches the clipped command and never leaves [min_speed, max_speed]."""
    r = paper_model.rotors
    plant = Plant(paper_model, rotors=RotorDynamics(0.02))
    cmd = np.array([0.0, 2000.0, 500.0, 500.0, 500.0, 500.0])
    for _ in range(300):
        T = plant.step(cmd).truth
        assert T.saturated
        assert np.all(T.rotor_speeds >= r.min_speed) and np.all(T.rotor_speeds <= r.max_speed)
    assert T.rotor_command[0] == r.min_speed and T.rotor_command[1] == r.max_speed
    assert np.abs(T.rotor_speeds - T.rotor_command).max() < 1e-3


def test_tau_zero_is_the_ideal_plant_bit_for_bit(paper_model: Model) -> None:
    """τ = 0 delivers the command; forcing the lag path (τ = 0 with a slew limit
    too large to act) gives the ideal plant bit for bit, with substeps, a
    moving arm and noise. A model without the fields has ideal rotors."""
    assert rotor_dynamics(paper_model) == (0.0, None)
    assert Plant(paper_model).rotor_dynamics.ideal
    traj = random_multisine(duration=1.0, n_joints=2, seed=3, ramp=0.0)

    def run(dyn: RotorDynamics | None) -> FloatArray:
        plant = Plant(
            paper_model, substeps=3, rotors=dyn, noise=SensorNoise.hover_experiment(), seed=2
        )
        plant.reset(velocity=(0.3, 0.1, 0.0), reference=traj)
        u = hover_rotor_speeds(paper_model)
        rows = []
        for k in range(150):
            s = plant.step(u * (1.0 + 0.05 * np.sin(0.1 * k + np.arange(6))))
            rows.append(np.concatenate([s.log_row(), s.truth.position, s.truth.v_dot]))
        return np.array(rows)

    ideal = run(None)
    assert np.array_equal(ideal, run(RotorDynamics(0.0, 1e12)))
    assert not np.array_equal(ideal, run(RotorDynamics(0.02)))


def test_plant_takes_the_lag_from_its_truth_model(paper_model: Model) -> None:
    """rotor_dynamics reads rotors.time_constant / rotors.slew_rate of the model
    the plant is built from; bad values are refused with the field's name."""
    m = lagged_model(paper_model, 0.04, 3.0e4)
    assert rotor_dynamics(m) == (0.04, 3.0e4)
    assert Plant(m).rotor_dynamics == (0.04, 3.0e4)
    w0, cmd, w = _step_response(m, None, n=5)
    assert w[0] == pytest.approx(cmd + (w0 - cmd) * math.exp(-1e-3 / 0.04), abs=1e-9)
    with pytest.raises(ValueError, match="time_constant"):
        Plant(paper_model, rotors=RotorDynamics(-0.01))
    with pytest.raises(ValueError, match="slew_rate"):
        Plant(paper_model, rotors=RotorDynamics(0.01, 0.0))


def test_model_file_fields_reach_the_plant_and_survive_perturb(paper_model: Model) -> None:
    """A model built by the loader with ``rotors.time_constant`` and
    ``rotors.slew_rate`` gives the plant that lag, and perturb keeps it
    and the rest of the rotor table."""
    data = paper_model.to_dict()
    data["rotors"].update(time_constant=0.05, slew_rate=4.0e4)
    m = aerman.Model(data)
    assert rotor_dynamics(m) == (0.05, 4.0e4)
    assert Plant(m).rotor_dynamics == (0.05, 4.0e4)
    assert rotor_dynamics(aerman.sim.perturb(m, 2)) == (0.05, 4.0e4)
    del data["rotors"]["slew_rate"]
    assert rotor_dynamics(aerman.Model(data)) == (0.05, None)


def test_truth_wrench_and_disturbance_follow_the_delivered_speeds(paper_model: Model) -> None:
    """Under the lag (four substeps) the truth's thrust and torque are eq22 of the
    delivered speeds, and the disturbance from MuJoCo's accelerations still
    equals Model.disturbance(exact=True) to 1e-9 of its scale: MuJoCo applied
    the delivered speeds at the instant."""
    traj = random_multisine(duration=1.0, n_joints=2, seed=5, ramp=0.0)
    plant = Plant(paper_model, substeps=4, rotors=RotorDynamics(0.05))
    plant.reset(euler=(0.1, -0.1, 0.3), body_rate=(0.3, -0.2, 0.1), reference=traj)
    u = hover_rotor_speeds(paper_model) * np.array([1.1, 0.9, 1.0, 1.05, 0.95, 1.0])
    err, scale = 0.0, 0.0
    for _ in range(100):
        T = plant.step(u).truth
        ft, tau = rotor_wrench(paper_model, T.rotor_speeds)
        assert T.thrust == pytest.approx(ft, rel=1e-12) and np.allclose(T.torque, tau, atol=1e-12)
        _F, tau_m = paper_model.disturbance(
            T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
        )
        err = max(err, np.abs(T.tau_dis - tau_m).max())
        scale = max(scale, np.abs(T.tau_dis).max())
    assert scale > 0.05 and err < 1e-9 * scale


# ---------------------------------------------------------------------------
# rotor drag
# ---------------------------------------------------------------------------
def test_rotor_drag_opposes_the_in_plane_velocity(paper_model: Model) -> None:
    """drag = −k_d F_t (v_x, v_y, 0) in Σ_B at O: opposes the velocity's rotor-plane
    part, has no component along z_B, shows in F_dis (body accelerations) and
    not in the mount pair; off by default."""
    k_d = 0.01
    plant = Plant(paper_model, rotor_drag=k_d)
    eul = np.array([0.2, -0.1, 0.7])
    vel = np.array([2.0, -1.0, 0.5])
    s = plant.reset(euler=eul, velocity=vel)
    T = s.truth
    R = T.rotation
    v_b = R.T @ vel
    drag_b = R.T @ T.drag_force
    expect = -k_d * T.thrust * np.array([v_b[0], v_b[1], 0.0])
    assert np.abs(drag_b - expect).max() < 1e-12 * np.abs(expect).max()
    assert np.dot(T.drag_force, vel) < 0.0 and abs(drag_b[2]) < 1e-12
    F_m, _tau = paper_model.disturbance(
        T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
    )
    # F_dis = m_s v̇ + F_t R e3 − m_s g e3 holds the drag (a force on the body)
    assert np.abs(F_m - T.F_dis_mount).max() < 1e-9
    assert np.abs(T.F_dis - T.drag_force - T.F_dis_mount).max() < 1e-9
    # over 0.2 s it slows the vehicle against the plant without drag, by about
    # |drag| t / m_s (within 20 %: the drag falls as the vehicle slows)
    off = Plant(paper_model)
    assert not off.reset(euler=eul, velocity=vel).truth.drag_force.any()
    u = hover_rotor_speeds(paper_model)
    for _ in range(200):
        s = plant.step(u)
        s_off = off.step(u)
    dv = s.truth.velocity - s_off.truth.velocity
    expect_dv = T.drag_force * 0.2 / paper_model.mass_total
    assert np.dot(dv, vel) < 0.0
    assert np.linalg.norm(dv - expect_dv) < 0.2 * np.linalg.norm(expect_dv)
    with pytest.raises(ValueError, match="rotor_drag"):
        Plant(paper_model, rotor_drag=-1.0)
