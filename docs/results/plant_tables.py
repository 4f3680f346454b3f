"""Re-measures the closed-loop tables of docs/plant.md#measured.

    PYTHONPATH=python python docs/results/plant_tables.py factors   # one factor at a time
    PYTHONPATH=python python docs/results/plant_tables.py sensors   # which sensor option matters

Hover period 1, 10 s, 20 ms rotors in the plant, the default synthesis and
controller; prints Markdown rows. "factors": max |e_p| and mean |e_x| after
2 s, exact compensation and off; "sensors": max |e_p| over the flight, exact.
"""

import dataclasses as dc
import sys

import numpy as np

import aerman
from aerman import trajectories as tr
from aerman.experiments.hover import estimator_noise
from aerman.sim import Plant, RotorDynamics, SensorNoise, perturb

m = aerman.load_model("examples/paper_hexarm.toml")
K = aerman.synthesize(m).K
R = RotorDynamics(0.02)


def fly(plant, compensate, noise, duration=10.0):
    s = plant.reset(reference=tr.hover_period1(duration=duration))
    kw = dict(estimator_noise(noise), encoder=1e-3) if noise is not None else {}
    ctrl = aerman.Controller(m, K, dt=1e-3, compensate=compensate, exact=True, **kw)
    worst, ex = 0.0, []
    for _ in range(round(duration / 1e-3)):
        w = ctrl.step(**s.controller_inputs(), setpoint_position=np.zeros(3), setpoint_yaw=0.0)
        s = plant.step(w)
        p = s.truth.position
        e = float(np.linalg.norm(p))
        if not e < 0.5:
            return f"lost at {s.t:.2f} s", None
        if s.t > 2.0 or which != "factors":
            worst = max(worst, e)
        if s.t > 2.0:
            ex.append(abs(p[0]))
    return f"{worst * 1e3:.1f} mm", f"{np.mean(ex) * 1e3:.1f} mm"


which = sys.argv[1]
if which == "factors":
    real = SensorNoise.realistic()
    pm = perturb(m, 1)
    cases = [
        ("20 ms rotors only", lambda: Plant(m, rotors=R), None),
        (
            "+ `SensorNoise.realistic()` (seed 1)",
            lambda: Plant(m, rotors=R, noise=real, seed=1),
            real,
        ),
        ("+ `perturb(m, 1)` as the truth", lambda: Plant(pm, rotors=R), None),
        ("+ `rotor_drag=0.01`", lambda: Plant(m, rotors=R, rotor_drag=0.01), None),
        ("all of them", lambda: Plant(pm, rotors=R, noise=real, seed=1, rotor_drag=0.01), real),
    ]
    for name, mk, noise in cases:
        a = fly(mk(), True, noise)
        b = fly(mk(), False, noise)
        print(f"| {name} | {a[0]}, {a[1]} | {b[0]}, {b[1]} |", flush=True)
else:
    real = SensorNoise.realistic()
    white = dc.replace(
        real,
        gyro_bias=0.0,
        gyro_bias_walk=0.0,
        accel_bias=0.0,
        accel_bias_walk=0.0,
        mocap_rate=0.0,
        mocap_latency=0,
        attitude_latency=None,
        encoder_counts=0,
    )
    rows = [
        ("white noise only", white),
        (
            "+ gyro bias and walk",
            dc.replace(white, gyro_bias=real.gyro_bias, gyro_bias_walk=real.gyro_bias_walk),
        ),
        (
            "+ accelerometer bias and walk",
            dc.replace(white, accel_bias=real.accel_bias, accel_bias_walk=real.accel_bias_walk),
        ),
        ("+ 4096-count encoders", dc.replace(white, encoder_counts=4096)),
        (
            "+ motion capture 120 Hz, no latency (attitude included)",
            dc.replace(white, mocap_rate=120.0),
        ),
        (
            "+ motion capture 250 Hz, 5 ms (attitude included)",
            dc.replace(white, mocap_rate=250.0, mocap_latency=5),
        ),
        (
            "+ motion capture 120 Hz, 10 ms (attitude included)",
            dc.replace(white, mocap_rate=120.0, mocap_latency=10),
        ),
        (
            "+ motion capture at 1 kHz, 10 ms (attitude included)",
            dc.replace(white, mocap_latency=10),
        ),
        (
            "+ motion capture 120 Hz, 10 ms, onboard attitude (1 ms)",
            dc.replace(white, mocap_rate=120.0, mocap_latency=10, attitude_latency=1),
        ),
        ("`realistic(bias=False)`", SensorNoise.realistic(bias=False)),
        ("`realistic()` with `attitude_latency=0`", dc.replace(real, attitude_latency=0)),
    ]
    for name, n in rows:
        a = fly(Plant(m, rotors=R, noise=n, seed=1), True, n)
        print(f"| {name} | {a[0]} |", flush=True)
