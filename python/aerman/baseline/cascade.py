"""PX4's multicopter cascade, one step at a time (docs/baseline.md).

P position → PID velocity (acceleration set point, anti-windup) → thrust
vector and attitude set point (mc_pos_control PositionControl) → P attitude
on the quaternion error with yaw de-prioritised (mc_att_control
AttitudeControl) → PID rate with feed-forward and anti-windup (rate_control)
→ body torque ``τ = I_b u`` and thrust ``F`` → aerman's allocation
(``aerman._core.allocate``) within the rotor limits.

Frames (docs/derivations.md#frames): NED inertial, FRD body, gravity
``+g e3``, thrust along ``−z_B``. Quaternions are Hamilton ``(w, x, y, z)``,
rotating Σ_B vectors into NED as PX4's do. The baseline knows the nominal
total mass (through ``MPC_THR_HOVER``) and ``I_b``, nothing of the arm.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _core
from ._math import (
    LowPass2p,
    alpha,
    constrain_xy,
    euler_of,
    quat_between,
    quat_dcm_z,
    quat_from_dcm,
    quat_inv,
    quat_mul,
)
from .gains import BaselineGains, Vec, full_thrust

ArrayLike = npt.ArrayLike
_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Integrators:
    """Integrator states after a step: velocity loop (NED, m/s²) and rate loop (Σ_B, rad/s²)."""

    velocity: Vec
    rate: Vec


@dataclass(frozen=True)
class BaselineStep:
    """What one :meth:`Baseline.step` computed.

    ``thrust`` N (along −z_B), ``torque`` Σ_B N m (demanded, before the
    allocation), ``vel_sp`` and ``acc_sp`` NED, ``thr_sp`` the normalised
    thrust vector (NED), ``att_sp`` the attitude set point as a quaternion
    ``(w, x, y, z)``, ``euler_sp`` the same as Z-Y-X Euler angles,
    ``rate_sp`` rad/s (Σ_B), ``saturation`` the allocation's report (what was
    not delivered, signed demand − delivered), ``rotor_speeds`` rad/s.
    """

    thrust: float
    torque: Vec
    vel_sp: Vec
    acc_sp: Vec
    thr_sp: Vec
    att_sp: Vec
    euler_sp: Vec
    rate_sp: Vec
    saturation: Mapping[str, Any]
    integrators: Integrators
    rotor_speeds: Vec


def _vec3(name: str, value: ArrayLike) -> Vec:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected 3 numbers, got {value!r}") from None
    if a.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    return a


def _scalar(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return x


class Baseline:
    """PX4-style cascade flying ``model`` through aerman's allocation.

    ``gains`` default to :meth:`BaselineGains.px4_defaults`; ``dt`` (s) is the
    period of every loop (PX4 runs them at different rates; here all at the
    control rate, as aerman's controller). Knows ``m_s`` (via
    ``MPC_THR_HOVER``) and ``I_b``; not the arm.
    """

    def __init__(self, model: Any, gains: BaselineGains | None = None, dt: float = 0.001):
        dt = _scalar("dt", dt)
        if dt <= 0.0:
            raise ValueError(f"dt: must be a positive number of seconds, got {dt!r}")
        if gains is not None and not isinstance(gains, BaselineGains):
            raise ValueError(f"gains: expected BaselineGains or None, got {type(gains).__name__}")
        self.model = model
        self.gains: BaselineGains = (
            gains if gains is not None else BaselineGains.px4_defaults(model)
        )
        self.dt = dt
        g = self.gains
        self._g = float(model.gravity)
        self._inertia = np.array(model.uav_inertia, dtype=float)
        self._f_full = full_thrust(model)
        self._kp_pos = np.array([g.MPC_XY_P, g.MPC_XY_P, g.MPC_Z_P])
        self._kp_vel = np.array([g.MPC_XY_VEL_P_ACC, g.MPC_XY_VEL_P_ACC, g.MPC_Z_VEL_P_ACC])
        self._ki_vel = np.array([g.MPC_XY_VEL_I_ACC, g.MPC_XY_VEL_I_ACC, g.MPC_Z_VEL_I_ACC])
        self._kd_vel = np.array([g.MPC_XY_VEL_D_ACC, g.MPC_XY_VEL_D_ACC, g.MPC_Z_VEL_D_ACC])
        self._tilt = math.radians(g.MPC_TILTMAX_AIR)
        self._thr_min = max(g.MPC_THR_MIN, 10e-4)
        w = g.MC_YAW_WEIGHT
        self._yaw_w = w
        self._kp_att = np.array([g.MC_ROLL_P, g.MC_PITCH_P, g.MC_YAW_P / w])
        self._rate_max = np.radians([g.MC_ROLLRATE_MAX, g.MC_PITCHRATE_MAX, g.MC_YAWRATE_MAX])
        self._kp_rate = np.array([g.MC_ROLLRATE_P, g.MC_PITCHRATE_P, g.MC_YAWRATE_P])
        self._ki_rate = np.array([g.MC_ROLLRATE_I, g.MC_PITCHRATE_I, g.MC_YAWRATE_I])
        self._kd_rate = np.array([g.MC_ROLLRATE_D, g.MC_PITCHRATE_D, g.MC_YAWRATE_D])
        self._kff_rate = np.array([g.MC_ROLLRATE_FF, g.MC_PITCHRATE_FF, g.MC_YAWRATE_FF])
        self._lim_rate_int = np.array([g.MC_RR_INT_LIM, g.MC_PR_INT_LIM, g.MC_YR_INT_LIM])
        self._a_veld = alpha(dt, g.MPC_VELD_LP)
        self._a_dgyro = alpha(dt, g.IMU_DGYRO_CUTOFF)
        self._a_yaw = alpha(dt, g.MC_YAW_TQ_CUTOFF)
        self._gyro_lpf = LowPass2p(1.0 / dt, g.IMU_GYRO_CUTOFF)
        self.last: BaselineStep | None = None
        self.reset()

    def reset(self) -> None:
        """Zero the integrators and filters (the next step starts them from its measurements)."""
        self._vel_int = np.zeros(3)
        self._rate_int = np.zeros(3)
        self._vel_prev: Vec | None = None
        self._vel_dot = np.zeros(3)
        self._gyro_prev: Vec | None = None
        self._ang_acc = np.zeros(3)
        self._yaw_tq = 0.0
        self._sat_pos = np.zeros(3, dtype=bool)
        self._sat_neg = np.zeros(3, dtype=bool)
        self.last = None

    @property
    def hover_thrust(self) -> float:
        """``MPC_THR_HOVER · F_full`` (N): ``m_s g`` with the default gains."""
        return self.gains.MPC_THR_HOVER * self._f_full

    def step(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        euler: ArrayLike,
        body_rate: ArrayLike,
        setpoint_position: ArrayLike,
        setpoint_yaw: float = 0.0,
        setpoint_velocity: ArrayLike | None = None,
        setpoint_acceleration: ArrayLike | None = None,
        setpoint_yawspeed: float = 0.0,
        q: ArrayLike | None = None,
        qd: ArrayLike | None = None,
    ) -> Vec:
        """Rotor speeds (6,) rad/s from the measurements aerman's controller takes.

        ``position``, ``velocity`` NED (m, m/s); ``euler`` Z-Y-X (rad);
        ``body_rate`` Σ_B (rad/s); set points NED, ``setpoint_yaw`` rad,
        ``setpoint_yawspeed`` rad/s (about NED z). ``q``, ``qd`` (the arm's
        joints) are accepted and ignored: the baseline knows nothing of the
        arm. A NaN or a wrong shape raises ``ValueError`` naming the argument.
        """
        p = _vec3("position", position)
        v = _vec3("velocity", velocity)
        eul = _vec3("euler", euler)
        rate_raw = _vec3("body_rate", body_rate)
        p_sp = _vec3("setpoint_position", setpoint_position)
        yaw_sp = _scalar("setpoint_yaw", setpoint_yaw)
        yawspeed_sp = _scalar("setpoint_yawspeed", setpoint_yawspeed)
        v_ff = (
            np.zeros(3)
            if setpoint_velocity is None
            else _vec3("setpoint_velocity", setpoint_velocity)
        )
        a_ff = (
            np.zeros(3)
            if setpoint_acceleration is None
            else _vec3("setpoint_acceleration", setpoint_acceleration)
        )
        dt, g, gn = self.dt, self._g, self.gains

        # sensors: velocity derivative (MPC_VELD_LP), gyro low-pass, D-term input
        if self._vel_prev is None or self._gyro_prev is None:
            self._vel_dot = np.zeros(3)
            self._ang_acc = np.zeros(3)
            rate = self._gyro_lpf.reset(rate_raw)
        else:
            self._vel_dot += self._a_veld * ((v - self._vel_prev) / dt - self._vel_dot)
            self._ang_acc += self._a_dgyro * ((rate_raw - self._gyro_prev) / dt - self._ang_acc)
            rate = self._gyro_lpf(rate_raw)
        self._vel_prev, self._gyro_prev = v, rate_raw

        # P position (PositionControl::_positionControl)
        vel_sp_pos = self._kp_pos * (p_sp - p)
        vel_sp = v_ff + vel_sp_pos
        vel_sp[:2] = constrain_xy(vel_sp_pos[:2], v_ff[:2], gn.MPC_XY_VEL_MAX)
        vel_sp[2] = min(max(vel_sp[2], -gn.MPC_Z_VEL_MAX_UP), gn.MPC_Z_VEL_MAX_DN)

        # PID velocity (PositionControl::_velocityControl)
        vel_err = vel_sp - v
        acc_sp = a_ff + self._kp_vel * vel_err + self._vel_int - self._kd_vel * self._vel_dot
        thr = self._acceleration_control(acc_sp)
        thr_min, thr_max, t_hover = self._thr_min, gn.MPC_THR_MAX, gn.MPC_THR_HOVER
        if (thr[2] >= -thr_min and vel_err[2] >= 0.0) or (thr[2] <= -thr_max and vel_err[2] <= 0.0):
            vel_err[2] = 0.0  # vertical anti-windup: stop integrating into the thrust limit
        xy_norm = float(np.linalg.norm(thr[:2]))
        z_max_sq = thr_max * thr_max - min(xy_norm, gn.MPC_THR_XY_MARG) ** 2
        thr[2] = max(thr[2], -math.sqrt(z_max_sq))
        xy_max_sq = thr_max * thr_max - thr[2] * thr[2]
        xy_max = math.sqrt(xy_max_sq) if xy_max_sq > 0.0 else 0.0
        if xy_norm > xy_max:
            thr[:2] *= xy_max / xy_norm
        # horizontal tracking anti-windup (Rundqwist), only while the produced
        # acceleration falls short of the demand (PX4 main)
        acc_xy_produced = thr[:2] * (g / t_hover)
        if float(acc_sp[:2] @ acc_sp[:2]) > float(acc_xy_produced @ acc_xy_produced):
            vel_err[:2] -= (2.0 / self._kp_vel[0]) * (acc_sp[:2] - acc_xy_produced)
        self._vel_int += vel_err * self._ki_vel * dt
        self._vel_int[2] = min(abs(self._vel_int[2]), g) * math.copysign(1.0, self._vel_int[2])

        # thrust and attitude set point (ControlMath::thrustToAttitude)
        thr_norm = float(np.linalg.norm(thr))
        thrust = thr_norm * self._f_full
        r_sp = self._body_z_to_dcm(-thr / thr_norm, yaw_sp)
        q_sp = quat_from_dcm(r_sp)

        # P attitude (AttitudeControl::update)
        r = _core.rotation_zyx(eul)
        q_att = quat_from_dcm(r)
        rate_sp = self._attitude_control(q_att, r, q_sp, yawspeed_sp)

        # PID rate (RateControl::update), output an angular acceleration (rad/s²)
        rate_err = rate_sp - rate
        u = (
            self._kp_rate * rate_err
            + self._rate_int
            - self._kd_rate * self._ang_acc
            + self._kff_rate * rate_sp
        )
        self._update_rate_integral(rate_err)
        self._yaw_tq += self._a_yaw * (u[2] - self._yaw_tq)  # MC_YAW_TQ_CUTOFF
        u[2] = self._yaw_tq
        torque = self._inertia @ u

        speeds, sat = _core.allocate(self.model, thrust, torque)
        # the allocator's report drives the next step's rate anti-windup (PX4: previous cycle)
        deficit = np.array([sat["roll_pitch"][0], sat["roll_pitch"][1], sat["yaw"]])
        self._sat_pos = deficit > 0.0
        self._sat_neg = deficit < 0.0
        self.last = BaselineStep(
            thrust=thrust,
            torque=torque,
            vel_sp=vel_sp,
            acc_sp=acc_sp,
            thr_sp=thr,
            att_sp=q_sp,
            euler_sp=euler_of(r_sp),
            rate_sp=rate_sp,
            saturation=sat,
            integrators=Integrators(self._vel_int.copy(), self._rate_int.copy()),
            rotor_speeds=speeds,
        )
        return speeds

    # ---- the stages ----------------------------------------------------------
    def _acceleration_control(self, acc_sp: Vec) -> Vec:
        """Normalised thrust vector (NED) of an acceleration set point (PX4: tilt from g alone)."""
        g, t_hover = self._g, self.gains.MPC_THR_HOVER
        body_z = np.array([-acc_sp[0], -acc_sp[1], g])
        body_z /= np.linalg.norm(body_z)
        # ControlMath::limitTilt against the world's up (0, 0, 1) in PX4's sign
        cos_t = float(body_z[2])
        angle = min(math.acos(max(-1.0, min(1.0, cos_t))), self._tilt)
        rej = body_z - cos_t * _E3
        # PX4 tests |rej|² < FLT_EPSILON in float32, where acos cannot resolve tilts
        # that small anyway; in float64 that threshold (3.5e-4 rad) would snap small
        # tilts onto +x and make a limit cycle, so only exactly parallel vectors count.
        if float(rej @ rej) < np.finfo(np.float64).tiny:
            rej = np.array([1.0, 0.0, 0.0])
        body_z = math.cos(angle) * _E3 + math.sin(angle) * rej / np.linalg.norm(rej)
        collective = acc_sp[2] * (t_hover / g) - t_hover
        collective /= float(body_z[2])
        collective = min(collective, -self._thr_min)
        out: Vec = body_z * collective
        return out

    @staticmethod
    def _body_z_to_dcm(body_z: Vec, yaw: float) -> Vec:
        """ControlMath::bodyzToAttitude: the rotation with this z axis (FRD, NED) and yaw."""
        y_c = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        body_x = np.cross(y_c, body_z)
        if body_z[2] < 0.0:
            body_x = -body_x
        if abs(body_z[2]) < 1e-6:
            body_x = np.array([0.0, 0.0, 1.0])
        body_x /= np.linalg.norm(body_x)
        body_y = np.cross(body_z, body_x)
        return np.column_stack([body_x, body_y, body_z])

    def _attitude_control(self, q: Vec, r: Vec, qd: Vec, yawspeed_sp: float) -> Vec:
        """Rate set point (Σ_B, rad/s): reduced attitude first, yaw weighted by MC_YAW_WEIGHT."""
        e_z = r[:, 2]
        e_z_d = quat_dcm_z(qd)
        qd_red = quat_between(e_z, e_z_d)
        if abs(qd_red[1]) > 1.0 - 1e-5 or abs(qd_red[2]) > 1.0 - 1e-5:
            qd_red = qd
        else:
            qd_red = quat_mul(qd_red, q)
        q_mix = quat_mul(quat_inv(qd_red), qd)
        if q_mix[0] < 0.0:
            q_mix = -q_mix
        w0 = max(-1.0, min(1.0, float(q_mix[0])))
        w3 = max(-1.0, min(1.0, float(q_mix[3])))
        qd_w = quat_mul(
            qd_red,
            np.array(
                [
                    math.cos(self._yaw_w * math.acos(w0)),
                    0.0,
                    0.0,
                    math.sin(self._yaw_w * math.asin(w3)),
                ]
            ),
        )
        qe = quat_mul(quat_inv(q), qd_w)
        if qe[0] < 0.0:
            qe = -qe
        rate_sp: Vec = 2.0 * qe[1:] * self._kp_att
        rate_sp = rate_sp + r[2, :] * yawspeed_sp  # world z in Σ_B times the yaw-rate feed-forward
        return np.clip(rate_sp, -self._rate_max, self._rate_max)

    def _update_rate_integral(self, rate_err: Vec) -> None:
        """RateControl::updateIntegral: stop on the allocator's saturation of that axis."""
        e = rate_err.copy()
        e = np.where(self._sat_pos, np.minimum(e, 0.0), e)
        e = np.where(self._sat_neg, np.maximum(e, 0.0), e)
        i_factor = np.maximum(0.0, 1.0 - (e / math.radians(400.0)) ** 2)
        new = self._rate_int + i_factor * self._ki_rate * e * self.dt
        self._rate_int = np.clip(new, -self._lim_rate_int, self._lim_rate_int)
