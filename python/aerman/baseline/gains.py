"""The baseline's parameters: PX4's names, this vehicle's units.

PX4's position and velocity gains are already physical (m/s per m, m/s² per
m/s), so they carry over unchanged. Its rate loop outputs a *normalised*
torque (1 = the mixer's full-scale command) and its thrust is normalised by
the rotors' full thrust; :meth:`BaselineGains.px4_defaults` converts both to
this vehicle (docs/baseline.md, "Converting PX4's defaults"):

- rate-loop gains are multiplied by the angular-acceleration authority
  ``α_unit = τ_unit / I_b,ii`` (rad/s² per unit normalised torque), so the
  rate loop outputs an angular acceleration and the body torque is
  ``τ = I_b · u`` (Σ_B, N m);
- ``MPC_THR_HOVER = m_s g / F_full`` with ``F_full`` the thrust of every
  rotor at ``max_speed``, so hover thrust is ``m_s g``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _core

Vec = npt.NDArray[np.float64]

# PX4's defaults of the normalised rate loop (mc_rate_control_params.yaml).
PX4_RATE_DEFAULTS: dict[str, float] = {
    "MC_ROLLRATE_P": 0.15,
    "MC_ROLLRATE_I": 0.2,
    "MC_ROLLRATE_D": 0.003,
    "MC_ROLLRATE_FF": 0.0,
    "MC_RR_INT_LIM": 0.3,
    "MC_PITCHRATE_P": 0.15,
    "MC_PITCHRATE_I": 0.2,
    "MC_PITCHRATE_D": 0.003,
    "MC_PITCHRATE_FF": 0.0,
    "MC_PR_INT_LIM": 0.3,
    "MC_YAWRATE_P": 0.2,
    "MC_YAWRATE_I": 0.1,
    "MC_YAWRATE_D": 0.0,
    "MC_YAWRATE_FF": 0.0,
    "MC_YR_INT_LIM": 0.3,
}
_RATE_AXIS = {
    "MC_ROLLRATE": 0,
    "MC_RR": 0,
    "MC_PITCHRATE": 1,
    "MC_PR": 1,
    "MC_YAWRATE": 2,
    "MC_YR": 2,
}

# Which fields each loop-scale factor of :meth:`BaselineGains.scaled` multiplies.
LOOPS: dict[str, tuple[str, ...]] = {
    "position": ("MPC_XY_P", "MPC_Z_P"),
    "velocity": (
        "MPC_XY_VEL_P_ACC",
        "MPC_XY_VEL_I_ACC",
        "MPC_XY_VEL_D_ACC",
        "MPC_Z_VEL_P_ACC",
        "MPC_Z_VEL_I_ACC",
        "MPC_Z_VEL_D_ACC",
    ),
    "attitude": ("MC_ROLL_P", "MC_PITCH_P", "MC_YAW_P"),
    "rate": (
        "MC_ROLLRATE_P",
        "MC_ROLLRATE_I",
        "MC_ROLLRATE_D",
        "MC_PITCHRATE_P",
        "MC_PITCHRATE_I",
        "MC_PITCHRATE_D",
    ),
    "yaw_rate": ("MC_YAWRATE_P", "MC_YAWRATE_I", "MC_YAWRATE_D"),
}


def full_thrust(model: Any) -> float:
    """``F_full``: thrust of every rotor at ``max_speed`` (N) = PX4's collective thrust 1."""
    return float(model.max_thrust)


def unit_torque(model: Any) -> Vec:
    """Body torque (Σ_B, N m) of a unit normalised roll, pitch and yaw command (3,).

    PX4's pseudo-inverse mixer (ControlAllocationPseudoInverse) with each
    rotor's command ``u_i ∈ [0, 1]`` the fraction of its thrust at
    ``max_speed``: roll and pitch columns of ``pinv(B)`` share the scale
    ``sqrt(max(|m_roll|², |m_pitch|²) / (n / 2))``, the yaw column is scaled
    by its largest entry; a unit command then gives ``1 / scale``.
    """
    r = model.rotors
    if not r.rotor:  # eq22's closed form (bit for bit as before)
        layout = _core.rotor_layout(model)  # (6, 3): x, y, spin sign
        t_max = float(r.thrust_coeff) * float(r.max_speed) ** 2
        q_max = float(r.torque_coeff) * float(r.max_speed) ** 2
        b = np.vstack(
            [-t_max * layout[:, 1], t_max * layout[:, 0], q_max * layout[:, 2], np.full(6, t_max)]
        )
    else:  # PX4's effectiveness per unit command: the core's matrix times ω_max²
        m = np.asarray(_core.effectiveness(model), dtype=float) * float(r.max_speed) ** 2
        b = np.vstack([m[1], m[2], m[3], m[0]])
    mix = np.linalg.pinv(b)
    n = b.shape[1]
    s_rp = math.sqrt(max(float(mix[:, 0] @ mix[:, 0]), float(mix[:, 1] @ mix[:, 1])) / (n / 2.0))
    s_yaw = float(mix[:, 2].max())
    return np.array([1.0 / s_rp, 1.0 / s_rp, 1.0 / s_yaw])


def authority(model: Any) -> Vec:
    """``α_unit = τ_unit / I_b,ii`` (rad/s² per unit normalised torque), roll, pitch, yaw."""
    inertia = np.asarray(model.uav_inertia, dtype=float)
    out: Vec = unit_torque(model) / np.diag(inertia)
    return out


@dataclass(frozen=True, kw_only=True)
class BaselineGains:
    """PX4 cascade parameters in this vehicle's units (module docstring).

    Position (m/s per m), velocity (m/s² per m/s, per m, per m/s²) and limits
    as in PX4. Rate-loop ``*_P`` (rad/s² per rad/s), ``*_I`` (rad/s² per rad),
    ``*_D`` (rad/s² per rad/s²), ``*_FF`` (rad/s² per rad/s) and the
    integrator limits ``MC_RR/PR/YR_INT_LIM`` (rad/s²) are PX4's normalised
    values times :func:`authority`; they have no vehicle-free default, so
    build a set with :meth:`px4_defaults`.
    """

    MPC_XY_P: float = 0.95
    MPC_Z_P: float = 1.0
    MPC_XY_VEL_P_ACC: float = 1.8
    MPC_XY_VEL_I_ACC: float = 0.4
    MPC_XY_VEL_D_ACC: float = 0.2
    MPC_Z_VEL_P_ACC: float = 4.0
    MPC_Z_VEL_I_ACC: float = 2.0
    MPC_Z_VEL_D_ACC: float = 0.0
    MPC_XY_VEL_MAX: float = 12.0  # m/s
    MPC_Z_VEL_MAX_UP: float = 3.0  # m/s
    MPC_Z_VEL_MAX_DN: float = 1.5  # m/s
    MPC_TILTMAX_AIR: float = 45.0  # deg
    MPC_THR_HOVER: float  # normalised (F_full = 1)
    MPC_THR_MIN: float = 0.12  # normalised
    MPC_THR_MAX: float = 1.0  # normalised
    MPC_THR_XY_MARG: float = 0.3  # normalised
    MPC_VELD_LP: float = 5.0  # Hz, velocity-derivative low-pass (0: off)
    MC_ROLL_P: float = 4.0  # rad/s per rad
    MC_PITCH_P: float = 4.0
    MC_YAW_P: float = 2.8
    MC_YAW_WEIGHT: float = 0.4
    MC_ROLLRATE_MAX: float = 220.0  # deg/s
    MC_PITCHRATE_MAX: float = 220.0
    MC_YAWRATE_MAX: float = 200.0
    MC_ROLLRATE_P: float
    MC_ROLLRATE_I: float
    MC_ROLLRATE_D: float
    MC_ROLLRATE_FF: float
    MC_RR_INT_LIM: float
    MC_PITCHRATE_P: float
    MC_PITCHRATE_I: float
    MC_PITCHRATE_D: float
    MC_PITCHRATE_FF: float
    MC_PR_INT_LIM: float
    MC_YAWRATE_P: float
    MC_YAWRATE_I: float
    MC_YAWRATE_D: float
    MC_YAWRATE_FF: float
    MC_YR_INT_LIM: float
    MC_YAW_TQ_CUTOFF: float = 2.0  # Hz, yaw-torque low-pass (0: off)
    IMU_GYRO_CUTOFF: float = 40.0  # Hz, 2nd-order Butterworth on the gyro (0: off)
    IMU_DGYRO_CUTOFF: float = 30.0  # Hz, 1st-order low-pass on the D-term input (0: off)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{f.name}: must be a finite number, got {v!r}")
            if v < 0.0:
                raise ValueError(f"{f.name}: must be >= 0, got {v!r}")
        positive = (
            "MPC_XY_VEL_P_ACC",
            "MPC_THR_HOVER",
            "MPC_THR_MAX",
            "MPC_TILTMAX_AIR",
            "MC_YAW_WEIGHT",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        if self.MPC_THR_MAX > 1.0 or self.MPC_THR_HOVER >= self.MPC_THR_MAX:
            raise ValueError(
                f"MPC_THR_HOVER: must be below MPC_THR_MAX <= 1 (got {self.MPC_THR_HOVER!r}, "
                f"{self.MPC_THR_MAX!r}): the vehicle cannot hover"
            )
        if self.MPC_THR_MIN >= self.MPC_THR_HOVER:
            raise ValueError(f"MPC_THR_MIN: must be below MPC_THR_HOVER, got {self.MPC_THR_MIN!r}")
        if self.MPC_TILTMAX_AIR >= 90.0:
            raise ValueError(f"MPC_TILTMAX_AIR: must be below 90 deg, got {self.MPC_TILTMAX_AIR!r}")
        if self.MC_YAW_WEIGHT > 1.0:
            raise ValueError(f"MC_YAW_WEIGHT: must be in (0, 1], got {self.MC_YAW_WEIGHT!r}")

    @classmethod
    def px4_defaults(cls, model: Any, **overrides: float) -> BaselineGains:
        """PX4's default parameters converted to ``model`` (module docstring).

        Rate-loop values: PX4's default times :func:`authority` of the axis;
        ``MPC_THR_HOVER = m_s g / F_full`` from the nominal total mass.
        ``overrides`` replace fields after the conversion (this vehicle's units).
        """
        alpha = authority(model)
        rate = {}
        for name, v in PX4_RATE_DEFAULTS.items():
            axis = _RATE_AXIS[name.rsplit("_", 1)[0].removesuffix("_INT")]
            rate[name] = v * float(alpha[axis])
        hover = float(model.mass_total) * float(model.gravity) / full_thrust(model)
        g = cls(MPC_THR_HOVER=hover, **rate)
        return dataclasses.replace(g, **overrides) if overrides else g

    def scaled(
        self,
        position: float = 1.0,
        velocity: float = 1.0,
        attitude: float = 1.0,
        rate: float = 1.0,
        yaw_rate: float = 1.0,
    ) -> BaselineGains:
        """A copy with each loop's gains (:data:`LOOPS`) multiplied by its factor
        (``rate``: roll and pitch rate P, I, D; ``yaw_rate``: yaw rate P, I, D)."""
        changes: dict[str, float] = {}
        for loop, k in (
            ("position", position),
            ("velocity", velocity),
            ("attitude", attitude),
            ("rate", rate),
            ("yaw_rate", yaw_rate),
        ):
            if not (math.isfinite(k) and k > 0.0):
                raise ValueError(f"{loop}: scale factor must be positive and finite, got {k!r}")
            for name in LOOPS[loop]:
                changes[name] = getattr(self, name) * k
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """Field name -> value, in declaration order."""
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}
