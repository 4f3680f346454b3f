"""The stateful part of the sensors (docs/plant.md#sensors): biases with their
random walk, motion capture at its own rate, per-sensor latency, encoder
quantisation and ESC rotor-speed telemetry, on top of :func:`measure`'s white
noise.

Per control step, from the truth at ``t``: (1) :func:`measure` draws the white
noise exactly as without these options; (2) the gyro and accelerometer get
their current bias, ``q`` is quantised; (3) the motion capture (position,
velocity, attitude) takes a new sample if one is due, else holds the last;
(4) the telemetry draws its noise; (5) each group passes its own
:class:`Delay` (the attitude its own one when ``attitude_latency`` is set:
an onboard estimate, not the motion capture); (6) the bias walks draw their
increments for the next step.
"""

from __future__ import annotations

import math

import numpy as np

from ._checks import FloatArray
from .sensors import Delay, PlantState, SensorNoise, Truth, measure

Reference = tuple[FloatArray, FloatArray, FloatArray]
_Mocap = tuple[FloatArray, FloatArray, FloatArray]
_Encoders = tuple[FloatArray, FloatArray]


class Sensors:
    """The measurement model of a :class:`aerman.sim.Plant` with control period ``dt`` (s).

    :meth:`reset` starts a run (draws the constant biases, takes the first
    motion-capture sample, fills the delays with the first measurement);
    :meth:`__call__` measures one control instant.  ``gyro_bias`` (rad/s) and
    ``accel_bias`` (m/s²) are the biases the next measurement carries (Σ_B).
    """

    def __init__(self, noise: SensorNoise | None, dt: float):
        self.noise = noise
        self.dt = float(dt)
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self._plain = noise is None or noise.white_only
        self._next_sample = 0
        self._held: _Mocap | None = None
        self._d_mocap: Delay[_Mocap] | None = None
        self._d_att: Delay[FloatArray] | None = None
        self._d_gyro: Delay[FloatArray] | None = None
        self._d_accel: Delay[FloatArray] | None = None
        self._d_enc: Delay[_Encoders] | None = None
        self._d_rotor: Delay[FloatArray] | None = None

    def reset(self, truth: Truth, reference: Reference, rng: np.random.Generator) -> PlantState:
        """Start a run at ``truth`` (biases drawn from ``rng``: gyro then accelerometer,
        3 normals each, only for a positive standard deviation) and measure it."""
        n = self.noise
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        if n is not None and n.gyro_bias > 0.0:
            self.gyro_bias = n.gyro_bias * rng.standard_normal(3)
        if n is not None and n.accel_bias > 0.0:
            self.accel_bias = n.accel_bias * rng.standard_normal(3)
        self._next_sample = 0
        self._held = None
        self._d_mocap = None
        return self(truth, reference, rng)

    def __call__(self, truth: Truth, reference: Reference, rng: np.random.Generator) -> PlantState:
        """The measurement at ``truth.t`` (see the module for the order of the draws)."""
        s0 = measure(truth, reference, self.noise, rng)
        n = self.noise
        if self._plain or n is None:
            return s0
        rate = s0.body_rate + self.gyro_bias
        force = s0.specific_force + self.accel_bias
        q = s0.q
        if n.encoder_counts > 0:
            step = 2.0 * math.pi / n.encoder_counts
            q = step * np.round(q / step)
        # motion capture: sample j is due at j / rate (the first control instant at or after it)
        if self._held is None or n.mocap_rate == 0.0:
            due = True
        else:
            due = truth.t >= self._next_sample / n.mocap_rate - 1e-9 * self.dt
        if due:
            self._held = (s0.position, s0.velocity, s0.euler)
            if n.mocap_rate > 0.0:
                self._next_sample = math.floor(truth.t * n.mocap_rate + 1e-9) + 1
        held = self._held
        assert held is not None  # sampled above on the first call
        speeds = None
        if n.rotor_speed_telemetry:
            speeds = truth.rotor_speeds.copy()
            if n.rotor_speed > 0.0:
                speeds = speeds + n.rotor_speed * rng.standard_normal(len(speeds))
        if self._d_mocap is None:  # first measurement of the run: it fills the delays
            self._d_mocap = Delay(n.mocap_latency, held)
            self._d_att = Delay(n.attitude_latency or 0, s0.euler)
            self._d_gyro = Delay(n.gyro_latency, rate)
            self._d_accel = Delay(n.accel_latency, force)
            self._d_enc = Delay(n.encoder_latency, (q, s0.qd))
            self._d_rotor = None if speeds is None else Delay(n.rotor_speed_latency, speeds)
        assert self._d_gyro is not None and self._d_accel is not None
        assert self._d_enc is not None and self._d_att is not None
        pos, vel, eul = self._d_mocap(held)
        if n.attitude_latency is not None:  # onboard attitude: every step, its own latency
            eul = self._d_att(s0.euler)
        rate = self._d_gyro(rate)
        force = self._d_accel(force)
        q, qd = self._d_enc((q, s0.qd))
        if speeds is not None and self._d_rotor is not None:
            speeds = self._d_rotor(speeds)
        sq = math.sqrt(self.dt)
        if n.gyro_bias_walk > 0.0:
            self.gyro_bias = self.gyro_bias + n.gyro_bias_walk * sq * rng.standard_normal(3)
        if n.accel_bias_walk > 0.0:
            self.accel_bias = self.accel_bias + n.accel_bias_walk * sq * rng.standard_normal(3)
        return PlantState(
            s0.t,
            pos.copy(),
            vel.copy(),
            eul.copy(),
            rate,
            force,
            q,
            qd,
            s0.q_ref,
            s0.qd_ref,
            s0.qdd_ref,
            truth,
            rotor_speeds=speeds,
        )
