"""What the vehicle measures: the truth, sensor noise and its named profiles, latency.

:class:`SensorNoise` holds the sensor options (docs/plant.md#sensors); each
experiment has exactly one named profile, here and nowhere else
(:meth:`SensorNoise.estimator_experiment` for the disturbance experiment,
:meth:`SensorNoise.hover_experiment` for the hover experiment and its
faults, :meth:`SensorNoise.realistic` for the reality experiment).
:func:`measure` turns the truth into a :class:`PlantState` with white noise;
:class:`Sensors` adds the stateful parts (biases, rates, latency,
quantisation, telemetry); :class:`Delay` holds values back by whole control
periods.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Generic, TypedDict, TypeVar

import numpy as np

from ._checks import FloatArray

#: The white-noise fields of :class:`SensorNoise`, in the order :func:`measure` draws them.
WHITE = ("position", "velocity", "attitude", "gyro", "accelerometer", "encoder", "joint_rate")
_FLOATS = (
    *WHITE,
    "gyro_bias",
    "gyro_bias_walk",
    "accel_bias",
    "accel_bias_walk",
    "mocap_rate",
    "rotor_speed",
)
_STEPS = (
    "gyro_latency",
    "accel_latency",
    "mocap_latency",
    "encoder_latency",
    "rotor_speed_latency",
    "encoder_counts",
)


@dataclass(frozen=True)
class SensorNoise:
    """The sensors of the vehicle (docs/plant.md#sensors); every default is off.

    White Gaussian noise (standard deviations, per sample): ``position`` m and
    ``attitude`` rad (motion capture, on each Euler angle), ``velocity`` m/s,
    ``gyro`` rad/s, ``accelerometer`` m/s² (on the specific force), ``encoder``
    rad (q), ``joint_rate`` rad/s (q̇).

    Biases (per axis, Σ_B): ``gyro_bias`` rad/s and ``accel_bias`` m/s², the
    standard deviation of a constant drawn once per run; ``gyro_bias_walk``
    rad/s/√s and ``accel_bias_walk`` m/s²/√s, the density of a random walk
    added to it (increment ``σ √dt N(0, 1)`` per control step).

    Rates, latency, resolution: ``mocap_rate`` Hz (0 = every control step; the
    position, velocity and attitude are sampled at this rate and held);
    ``mocap_latency``, ``gyro_latency``, ``accel_latency``, ``encoder_latency``
    (q and q̇), ``rotor_speed_latency``: whole control steps; ``encoder_counts``
    per revolution (0 = no quantisation; ``q`` in steps of ``2π / counts``).
    ``attitude_latency``: None (default) = the attitude comes with the motion
    capture; a number of steps = it comes from an onboard attitude estimate,
    every control step with that latency.

    ESC telemetry: ``rotor_speed_telemetry`` reports the delivered rotor speeds
    in ``PlantState.rotor_speeds`` with white noise ``rotor_speed`` rad/s.
    """

    position: float = 0.0
    attitude: float = 0.0
    velocity: float = 0.0
    gyro: float = 0.0
    accelerometer: float = 0.0
    encoder: float = 0.0
    joint_rate: float = 0.0
    gyro_bias: float = 0.0
    gyro_bias_walk: float = 0.0
    accel_bias: float = 0.0
    accel_bias_walk: float = 0.0
    mocap_rate: float = 0.0
    mocap_latency: int = 0
    attitude_latency: int | None = None
    gyro_latency: int = 0
    accel_latency: int = 0
    encoder_latency: int = 0
    encoder_counts: int = 0
    rotor_speed_telemetry: bool = False
    rotor_speed: float = 0.0
    rotor_speed_latency: int = 0

    def __post_init__(self) -> None:
        for k in _FLOATS:
            v = getattr(self, k)
            if isinstance(v, bool) or not (
                isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0
            ):
                raise ValueError(f"SensorNoise.{k}: must be a finite number >= 0, got {v!r}")
        for k in _STEPS:
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"SensorNoise.{k}: must be an integer >= 0, got {v!r}")
        a = self.attitude_latency
        if a is not None and (isinstance(a, bool) or not isinstance(a, int) or a < 0):
            raise ValueError(
                f"SensorNoise.attitude_latency: must be None or an integer >= 0, got {a!r}"
            )
        if not isinstance(self.rotor_speed_telemetry, bool):
            raise ValueError(
                "SensorNoise.rotor_speed_telemetry: must be True or False, "
                f"got {self.rotor_speed_telemetry!r}"
            )

    @classmethod
    def estimator_experiment(cls) -> SensorNoise:
        """The disturbance experiment's noise of a real vehicle: gyro 0.003 rad/s,
        accelerometer 0.02 m/s², encoders 5e-4 rad, joint rates 0.01 rad/s
        (no motion-capture noise)."""
        return cls(gyro=0.003, accelerometer=0.02, encoder=5e-4, joint_rate=0.01)

    @classmethod
    def hover_experiment(cls) -> SensorNoise:
        """The hover experiment's (and its faults') noise: motion capture 1 mm and
        1 mrad, velocity 0.01 m/s, gyro 5e-3 rad/s, accelerometer 0.05 m/s²,
        encoders 5e-4 rad, joint rates 0.01 rad/s."""
        return cls(
            position=1e-3,
            attitude=1e-3,
            velocity=0.01,
            gyro=5e-3,
            accelerometer=0.05,
            encoder=5e-4,
            joint_rate=0.01,
        )

    @classmethod
    def realistic(
        cls, dt: float = 0.001, bias: bool = True, telemetry: bool = False
    ) -> SensorNoise:
        """The reality experiment's sensors (docs/plant.md#realistic), for control
        period ``dt`` (s; latencies in seconds are rounded to whole steps):
        motion capture at 120 Hz with 10 ms latency, 1 mm, 0.01 m/s; attitude
        from an onboard estimate every step, 1 mrad, 1 ms latency;
        gyro 3e-3 rad/s with bias std 5e-3 rad/s and walk 1e-4 rad/s/√s;
        accelerometer 0.05 m/s² with bias std 0.05 m/s² and walk 1e-3 m/s²/√s;
        encoders of 4096 counts, joint rates 0.01 rad/s.  ``bias=False`` leaves
        the biases and walks out; ``telemetry=True`` adds ESC rotor speeds
        (5 rad/s, 2 ms latency)."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
        b = 1.0 if bias else 0.0
        return cls(
            position=1e-3,
            attitude=1e-3,
            velocity=0.01,
            gyro=3e-3,
            accelerometer=0.05,
            joint_rate=0.01,
            gyro_bias=5e-3 * b,
            gyro_bias_walk=1e-4 * b,
            accel_bias=0.05 * b,
            accel_bias_walk=1e-3 * b,
            mocap_rate=120.0,
            mocap_latency=round(0.010 / dt),
            attitude_latency=round(0.001 / dt),
            encoder_counts=4096,
            rotor_speed_telemetry=telemetry,
            rotor_speed=5.0 if telemetry else 0.0,
            rotor_speed_latency=round(0.002 / dt) if telemetry else 0,
        )

    @property
    def any(self) -> bool:
        """True when any white-noise standard deviation (:data:`WHITE`) is positive."""
        return any(getattr(self, k) > 0.0 for k in WHITE)

    @property
    def white_only(self) -> bool:
        """True when nothing but white noise is on (no bias, rate, latency,
        quantisation or telemetry): :func:`measure` is then the whole model."""
        return (
            all(getattr(self, k) == 0 for k in _FLOATS + _STEPS if k not in WHITE)
            and not self.rotor_speed_telemetry
            and self.attitude_latency in (None, 0)
        )


@dataclass(frozen=True)
class Truth:
    """The simulator's own values at one instant (:mod:`aerman.sim.plant`: timing)."""

    t: float
    position: FloatArray  # NED, m (O)
    velocity: FloatArray  # NED, m/s
    euler: FloatArray  # (roll, pitch, yaw) Z-Y-X, rad
    rotation: FloatArray  # ^I R_B
    body_rate: FloatArray  # ω_b, Σ_B, rad/s
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray  # MuJoCo's joint accelerations
    v_dot: FloatArray  # NED acceleration of O, m/s²
    body_rate_dot: FloatArray  # ω̇_b, Σ_B, rad/s²
    specific_force: FloatArray  # f = Rᵀ(v̇ − g e3), Σ_B, m/s²
    rotor_speeds: FloatArray  # delivered over the last period (after lag, clipping), rad/s
    thrust: float  # F_t, N
    torque: FloatArray  # rotor torque τ, Σ_B, N m
    joint_torque: FloatArray  # servo torques, N m
    tau_dis: FloatArray  # I_b ω̇ + ω × I_b ω − τ, Σ_B about O
    F_dis: FloatArray  # m_s v̇ + F_t R e3 − m_s g e3, NED
    mount_force: FloatArray  # force of the arm on the UAV at the mount, Σ_B
    mount_torque: FloatArray  # torque of the arm on the UAV about the mount point, Σ_B
    tau_dis_mount: FloatArray  # τ_mount + p_0 × F_mount: the mount wrench moved to O, Σ_B
    F_dis_mount: FloatArray  # R F_mount + m_man (v̇ − g e3), NED
    gyro: FloatArray  # MuJoCo's gyro sensor at O (= body_rate)
    accelerometer: FloatArray  # MuJoCo's accelerometer at O (= specific_force)
    saturated: bool  # the commanded rotor speeds were clipped
    rotor_command: FloatArray = field(default_factory=lambda: np.zeros(6))  # last command, clipped
    drag_force: FloatArray = field(default_factory=lambda: np.zeros(3))  # rotor drag at O, NED, N


class ControllerInputs(TypedDict):
    """The measurement keyword arguments of ``aerman.Controller.step``."""

    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rate: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    specific_force: FloatArray


@dataclass(frozen=True)
class PlantState:
    """What the vehicle measures (noisy if the plant has :class:`SensorNoise`),
    the arm planner's reference, and the :class:`Truth`.

    ``position`` (NED, m), ``velocity`` (NED, m/s), ``euler`` (Z-Y-X, rad),
    ``body_rate`` (Σ_B, rad/s), ``specific_force`` (Σ_B, m/s²), ``q`` (rad),
    ``qd`` (rad/s); ``q_ref, qd_ref, qdd_ref`` the joint reference at ``t``;
    ``rotor_speeds`` (rad/s) the ESC telemetry, None unless
    ``SensorNoise.rotor_speed_telemetry``.
    """

    t: float
    position: FloatArray
    velocity: FloatArray
    euler: FloatArray
    body_rate: FloatArray
    specific_force: FloatArray
    q: FloatArray
    qd: FloatArray
    q_ref: FloatArray
    qd_ref: FloatArray
    qdd_ref: FloatArray
    truth: Truth = field(repr=False)
    rotor_speeds: FloatArray | None = None

    def controller_inputs(self) -> ControllerInputs:
        """The measurements as the keyword arguments of ``aerman.Controller.step``
        (``qdd`` is the arm planner's reference): one mapping from what the
        plant measures to what the controller takes, for every flight loop."""
        return {
            "position": self.position,
            "velocity": self.velocity,
            "euler": self.euler,
            "body_rate": self.body_rate,
            "q": self.q,
            "qd": self.qd,
            "qdd": self.qdd_ref,
            "specific_force": self.specific_force,
        }

    def log_row(self) -> FloatArray:
        """One row in the column order of ``aerman.logio.log_header(n)`` (all groups):
        the measured ``t, x y z, vx vy vz, roll pitch yaw, wx wy wz, q, qd``, the
        planner's ``qdd`` (``qdd_ref``), the measured specific force ``ax ay az``,
        the rotor speeds in effect up to ``t`` (``truth.rotor_speeds``) and the
        "measured" disturbance ``tau_x..`` = ``truth.tau_dis``, ``F_x..`` = ``truth.F_dis``."""
        T = self.truth
        return np.concatenate(
            [
                [self.t],
                self.position,
                self.velocity,
                self.euler,
                self.body_rate,
                self.q,
                self.qd,
                self.qdd_ref,
                self.specific_force,
                T.rotor_speeds,
                T.tau_dis,
                T.F_dis,
            ]
        )


def measure(
    truth: Truth,
    reference: tuple[FloatArray, FloatArray, FloatArray],
    noise: SensorNoise | None,
    rng: np.random.Generator,
) -> PlantState:
    """The measurement of ``truth``: position, velocity, Euler angles, body rate,
    specific force, q, q̇, each with its white noise of ``noise`` drawn from
    ``rng`` in that order (none drawn for a zero standard deviation)."""
    T = truth
    meas = [T.position, T.velocity, T.euler, T.body_rate, T.specific_force, T.q, T.qd]
    if noise is not None and noise.any:
        stds = (
            noise.position,
            noise.velocity,
            noise.attitude,
            noise.gyro,
            noise.accelerometer,
            noise.encoder,
            noise.joint_rate,
        )
        meas = [
            x + std * rng.standard_normal(x.shape) if std > 0.0 else x.copy()
            for x, std in zip(meas, stds, strict=True)
        ]
    else:
        meas = [x.copy() for x in meas]
    pos, vel, eul, rate, f, q, qd = meas
    q_r, qd_r, qdd_r = reference
    return PlantState(T.t, pos, vel, eul, rate, f, q, qd, q_r.copy(), qd_r.copy(), qdd_r.copy(), T)


S = TypeVar("S")


class Delay(Generic[S]):
    """A measurement latency of ``steps`` control periods: ``delay(x)`` returns
    the ``x`` given ``steps`` calls before (the first ``initial`` until then)."""

    def __init__(self, steps: int, initial: S):
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"steps: must be an integer >= 0, got {steps!r}")
        self.steps = steps
        self._queue: deque[S] = deque([initial] * steps)

    def __call__(self, x: S) -> S:
        self._queue.append(x)
        return self._queue.popleft()
