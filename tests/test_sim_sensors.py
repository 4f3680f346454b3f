"""The stateful sensors (docs/plant.md#sensors): biases and their walk, motion
capture at its own rate and latency, per-sensor latency, encoder
quantisation, ESC telemetry and the realistic profile."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerman import Model
from aerman.sim import (
    Plant,
    PlantState,
    RotorDynamics,
    SensorNoise,
    Sensors,
    Truth,
    hover_rotor_speeds,
)
from aerman.sim._checks import FloatArray

DT = 1e-3
Z3 = np.zeros(3)


def _truth(k: int, n: int = 2) -> Truth:
    """A made-up truth at step k whose every signal is a different ramp in k."""
    t = k * DT
    r = np.arange(1.0, 4.0)
    return Truth(
        t=t,
        position=t * r,
        velocity=10 * t * r,
        euler=0.1 * t * r,
        rotation=np.eye(3),
        body_rate=2 * t * r,
        q=0.3 + t * np.arange(1.0, n + 1),
        qd=5 * t * np.arange(1.0, n + 1),
        qdd=np.zeros(n),
        v_dot=Z3,
        body_rate_dot=Z3,
        specific_force=3 * t * r,
        rotor_speeds=500 + t * np.arange(6.0),
        thrust=0.0,
        torque=Z3,
        joint_torque=np.zeros(n),
        tau_dis=Z3,
        F_dis=Z3,
        mount_force=Z3,
        mount_torque=Z3,
        tau_dis_mount=Z3,
        F_dis_mount=Z3,
        gyro=Z3,
        accelerometer=Z3,
        saturated=False,
    )


REF = (np.zeros(2), np.zeros(2), np.zeros(2))


def _run(noise: SensorNoise | None, steps: int, seed: int = 0) -> tuple[Sensors, list[PlantState]]:
    sensors = Sensors(noise, DT)
    rng = np.random.default_rng(seed)
    out = [sensors.reset(_truth(0), REF, rng)]
    out += [sensors(_truth(k), REF, rng) for k in range(1, steps)]
    return sensors, out


def test_constant_bias_statistics_over_many_seeds() -> None:
    """Per-axis constant biases over 500 seeds × 3 axes: sample mean within 5
    standard errors of 0 and sample std within 10 % of the asked one (the
    standard error of the std is 2 %); constant over a run without walk;
    reproducible per seed."""
    g_std, a_std = 5e-3, 0.05
    noise = SensorNoise(gyro_bias=g_std, accel_bias=a_std)
    g, a = [], []
    for seed in range(500):
        _, out = _run(noise, 3, seed)
        bg = [s.body_rate - _truth(k).body_rate for k, s in enumerate(out)]
        ba = [s.specific_force - _truth(k).specific_force for k, s in enumerate(out)]
        assert np.allclose(bg[0], bg[2], atol=1e-15) and np.allclose(ba[0], ba[1], atol=1e-15)
        g.append(bg[0])
        a.append(ba[0])
    for x, std in ((np.ravel(g), g_std), (np.ravel(a), a_std)):
        assert abs(x.mean()) < 5 * std / math.sqrt(x.size)
        assert abs(x.std() / std - 1) < 0.10
    _, o1 = _run(noise, 2, 7)
    _, o2 = _run(noise, 2, 7)
    assert np.array_equal(o1[1].body_rate, o2[1].body_rate)


def test_bias_random_walk_has_the_asked_density() -> None:
    """Bias walk σ: increments σ √dt N(0, 1) per step; over 4000 steps × 3 axes the
    increment std is within 5 % of σ √dt (standard error 0.6 %) and the drift of
    the measurement is the walk (no white noise asked)."""
    walk = 2e-3
    noise = SensorNoise(gyro_bias_walk=walk, accel_bias_walk=10 * walk)
    _, out = _run(noise, 4000, seed=3)
    bg = np.array([s.body_rate - _truth(k).body_rate for k, s in enumerate(out)])
    ba = np.array([s.specific_force - _truth(k).specific_force for k, s in enumerate(out)])
    assert np.array_equal(bg[0], Z3)  # no constant bias asked: the walk starts at 0
    for b, sigma in ((bg, walk), (ba, 10 * walk)):
        inc = np.diff(b, axis=0)
        assert abs(inc.std() / (sigma * math.sqrt(DT)) - 1) < 0.05
        assert abs(inc.mean()) < 5 * sigma * math.sqrt(DT) / math.sqrt(inc.size)


@pytest.mark.parametrize("latency", [0, 3])
def test_mocap_is_held_between_samples_and_delayed(latency: int) -> None:
    """Motion capture at 250 Hz (dt = 1 ms): position, velocity and attitude at
    step k are the truth of step 4 ⌊(k − L)/4⌋ (L = latency steps; the t = 0
    sample before that), exactly; the gyro is unaffected."""
    noise = SensorNoise(mocap_rate=250.0, mocap_latency=latency)
    _, out = _run(noise, 40)
    for k, s in enumerate(out):
        j = 4 * ((k - latency) // 4) if k >= latency else 0
        T = _truth(j)
        assert np.array_equal(s.position, T.position), k
        assert np.array_equal(s.velocity, T.velocity) and np.array_equal(s.euler, T.euler)
        assert np.array_equal(s.body_rate, _truth(k).body_rate)


def test_onboard_attitude_is_not_held_with_the_mocap() -> None:
    """attitude_latency = L: the Euler angles are the truth of k − L at every step
    while position and velocity keep the motion capture's hold and latency."""
    noise = SensorNoise(mocap_rate=250.0, mocap_latency=3, attitude_latency=1)
    _, out = _run(noise, 20)
    for k, s in enumerate(out):
        assert np.array_equal(s.euler, _truth(max(k - 1, 0)).euler)
        j = 4 * ((k - 3) // 4) if k >= 3 else 0
        assert np.array_equal(s.position, _truth(j).position)


def test_mocap_at_a_rate_that_is_not_a_multiple_of_the_step() -> None:
    """120 Hz at 1 kHz: 120 new samples per second after the one at t = 0, each
    taken at the first control instant at or after j/120 s (8 or 9 steps apart)."""
    _, out = _run(SensorNoise(mocap_rate=120.0), 1001)
    x = np.array([s.position[0] for s in out])
    new = np.flatnonzero(np.diff(x) != 0.0) + 1
    assert new.size == 120
    assert set(np.diff(new).tolist()) <= {8, 9}
    expect = [math.ceil(j / 120 / DT - 1e-9) for j in range(1, 121)]
    assert new.tolist() == expect


def test_per_sensor_latency_in_steps() -> None:
    """Gyro L=2, accelerometer L=5, encoders L=1 (q and q̇), each the truth of
    k − L (the first value before that); no quantisation or noise asked."""
    noise = SensorNoise(gyro_latency=2, accel_latency=5, encoder_latency=1)
    _, out = _run(noise, 20)
    for k, s in enumerate(out):
        assert np.array_equal(s.body_rate, _truth(max(k - 2, 0)).body_rate)
        assert np.array_equal(s.specific_force, _truth(max(k - 5, 0)).specific_force)
        assert np.array_equal(s.q, _truth(max(k - 1, 0)).q)
        assert np.array_equal(s.qd, _truth(max(k - 1, 0)).qd)
        assert np.array_equal(s.position, _truth(k).position)


def test_encoder_quantisation_step_is_exact() -> None:
    """4096 counts: q is an integer multiple of 2π/4096 (to 1e-9 of a count) and
    within half a count of the truth; q̇ is not quantised."""
    step = 2 * math.pi / 4096
    _, out = _run(SensorNoise(encoder_counts=4096), 50)
    for k, s in enumerate(out):
        counts = s.q / step
        assert np.abs(counts - np.round(counts)).max() < 1e-9
        assert np.abs(s.q - _truth(k).q).max() <= step / 2 * (1 + 1e-12)
        assert np.array_equal(s.qd, _truth(k).qd)
    assert len({s.q[0] for s in out}) < len(out)  # q1 moves 1 mrad per step < one count


def test_rotor_speed_telemetry_reports_the_delivered_speeds(paper_model: Model) -> None:
    """ESC telemetry: PlantState.rotor_speeds is the plant's delivered (lagged)
    speeds, L steps late; None without the option."""
    noise = SensorNoise(rotor_speed_telemetry=True, rotor_speed_latency=2)
    plant = Plant(paper_model, rotors=RotorDynamics(0.03), noise=noise)
    assert Plant(paper_model).state().rotor_speeds is None
    delivered = [plant.rotor_speeds]
    cmd = hover_rotor_speeds(paper_model) * 1.1
    for k in range(1, 10):
        s = plant.step(cmd)
        delivered.append(plant.rotor_speeds)
        assert s.rotor_speeds is not None
        assert np.array_equal(s.rotor_speeds, delivered[max(k - 2, 0)])
    assert not np.array_equal(delivered[1], delivered[2])


def test_realistic_profile_in_the_plant_is_seeded(paper_model: Model) -> None:
    """SensorNoise.realistic(): the documented values; in the plant, same seed →
    identical measurements, another seed → other biases; reset re-draws; the
    white-only profiles take the plain path."""
    n = SensorNoise.realistic()
    assert (n.gyro, n.gyro_bias, n.accel_bias, n.mocap_rate, n.encoder_counts) == (
        3e-3,
        5e-3,
        0.05,
        120.0,
        4096,
    )
    assert n.mocap_latency == 10 and SensorNoise.realistic(dt=0.002).mocap_latency == 5
    assert n.attitude_latency == 1
    assert not n.white_only and SensorNoise.hover_experiment().white_only
    nb = SensorNoise.realistic(bias=False)
    assert nb.gyro_bias == nb.accel_bias == nb.gyro_bias_walk == nb.accel_bias_walk == 0.0

    def run(seed: int) -> tuple[Plant, FloatArray]:
        plant = Plant(paper_model, noise=n, seed=seed)
        u = hover_rotor_speeds(paper_model)
        rows = [
            np.concatenate([s.position, s.body_rate, s.specific_force, s.q])
            for s in (plant.step(u) for _ in range(30))
        ]
        return plant, np.array(rows)

    p1, a = run(5)
    _, b = run(5)
    p3, c = run(6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.array_equal(p1.sensors.gyro_bias, p3.sensors.gyro_bias)
    before = p1.sensors.gyro_bias.copy()
    p1.reset()
    assert not np.array_equal(before, p1.sensors.gyro_bias)


def test_bad_sensor_options_are_refused() -> None:
    for kw, name in (
        (dict(gyro_bias=-1.0), "gyro_bias"),
        (dict(mocap_rate=float("inf")), "mocap_rate"),
        (dict(mocap_latency=1.5), "mocap_latency"),
        (dict(encoder_counts=-4), "encoder_counts"),
        (dict(gyro_latency=True), "gyro_latency"),
        (dict(rotor_speed_telemetry=1), "rotor_speed_telemetry"),
        (dict(attitude_latency=-1), "attitude_latency"),
    ):
        with pytest.raises(ValueError, match=name):
            SensorNoise(**kw)
    with pytest.raises(ValueError, match="dt"):
        SensorNoise.realistic(dt=0.0)
