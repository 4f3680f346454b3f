"""What the vehicle measures: the truth, sensor noise and its named profiles, latency.

:class:`SensorNoise` holds white Gaussian standard deviations; each
experiment has exactly one named profile, here and nowhere else
(:meth:`SensorNoise.estimator_experiment` for the disturbance experiment,
:meth:`SensorNoise.hover_experiment` for the hover experiment and its
faults).  :func:`measure` turns the truth into a :class:`PlantState`;
:class:`Delay` holds measurements back by whole control periods.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

from ._checks import FloatArray


@dataclass(frozen=True)
class SensorNoise:
    """White Gaussian measurement noise (standard deviations, per sample).

    ``position`` m and ``attitude`` rad (motion capture, on each Euler angle),
    ``velocity`` m/s, ``gyro`` rad/s, ``accelerometer`` m/s² (on the
    specific force), ``encoder`` rad (q), ``joint_rate`` rad/s (q̇).
    """

    position: float = 0.0
    attitude: float = 0.0
    velocity: float = 0.0
    gyro: float = 0.0
    accelerometer: float = 0.0
    encoder: float = 0.0
    joint_rate: float = 0.0

    def __post_init__(self) -> None:
        for k, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(
                    f"SensorNoise.{k}: must be a finite standard deviation >= 0, got {v!r}"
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

    @property
    def any(self) -> bool:
        """True when any standard deviation is positive."""
        return any(v > 0.0 for v in self.__dict__.values())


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
    rotor_speeds: FloatArray  # applied (after clipping), rad/s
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


@dataclass(frozen=True)
class PlantState:
    """What the vehicle measures (noisy if the plant has :class:`SensorNoise`),
    the arm planner's reference, and the :class:`Truth`.

    ``position`` (NED, m), ``velocity`` (NED, m/s), ``euler`` (Z-Y-X, rad),
    ``body_rate`` (Σ_B, rad/s), ``specific_force`` (Σ_B, m/s²), ``q`` (rad),
    ``qd`` (rad/s); ``q_ref, qd_ref, qdd_ref`` the joint reference at ``t``.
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
