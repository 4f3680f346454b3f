"""A short closed loop in the realistic plant: the project's controller
(``aerman.Controller`` with ``aerman.synthesize``'s gains) hovering while the
arm moves (hover period 1), with lagged rotors in the plant."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import aerman
from aerman import Model
from aerman import trajectories as tr
from aerman.sim import Plant, RotorDynamics, SensorNoise

DT = 1e-3


@pytest.fixture(scope="module")
def gains(paper_model: Model) -> Any:
    return aerman.synthesize(paper_model)


def _hover(
    model: Model,
    K: Any,
    plant: Plant,
    duration: float = 2.0,
    noise: SensorNoise | None = None,
) -> float:
    """Max |p − p_d| (m) of a hover at the origin; inf once it passes 0.5 m."""
    traj = tr.hover_period1(duration=duration)
    s = plant.reset(reference=traj)
    kw: dict[str, Any] = {}
    if noise is not None:
        kw = dict(
            gyro=noise.gyro,
            accel=noise.accelerometer,
            position=noise.position,
            velocity=noise.velocity,
            encoder=1e-3,
            joint_rate=noise.joint_rate,
        )
    ctrl = aerman.Controller(model, K, dt=DT, compensate=True, exact=True, **kw)
    worst = 0.0
    for _ in range(round(duration / DT)):
        w = ctrl.step(**s.controller_inputs(), setpoint_position=np.zeros(3), setpoint_yaw=0.0)
        s = plant.step(w)
        e = float(np.linalg.norm(s.truth.position))
        if not np.isfinite(e) or e > 0.5:
            return float("inf")
        worst = max(worst, e)
    return worst


def test_hover_stays_airborne_with_20ms_rotors(paper_model: Model, gains: Any) -> None:
    """τ = 20 ms rotors (perfect model and sensors otherwise): airborne
    (|e_p| < 0.5 m) for 2 s; measured max |e_p| 0.79 mm, asserted < 2 mm."""
    plant = Plant(paper_model, dt=DT, rotors=RotorDynamics(0.02))
    assert _hover(paper_model, gains.K, plant) < 2e-3


def test_hover_stays_airborne_in_the_realistic_plant(paper_model: Model, gains: Any) -> None:
    """τ = 20 ms, the realistic sensors (biases, 120 Hz motion capture with 10 ms
    latency, 4096-count encoders), a ±10 % model draw and rotor drag 0.01 s/m:
    airborne for 2 s; measured max |e_p| 14.7 mm (seed 1), asserted < 30 mm."""
    noise = SensorNoise.realistic()
    truth = aerman.sim.perturb(paper_model, 1)
    plant = Plant(truth, dt=DT, rotors=RotorDynamics(0.02), rotor_drag=0.01, noise=noise, seed=1)
    assert _hover(paper_model, gains.K, plant, noise=noise) < 30e-3
