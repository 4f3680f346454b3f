"""Type stubs of the Rust extension ``aerman._core`` (crates/aerman-py).

Frames and units: NED for positions, velocities and ``F``; Σ_B (FRD) for body
rates and torques; Z-Y-X Euler angles (φ, θ, ψ) in rad; rotor speeds in rad/s,
eq22 order.
"""

from typing import Final, Protocol, Self, TypedDict, final

import numpy as np
import numpy.typing as npt

from aerman.gains import Gains as _Gains
from aerman.model import Model as _PackageModel

_ArrayLike = npt.ArrayLike
_Vec = npt.NDArray[np.float64]

class _HasK(Protocol):
    """Any object with a (6, 12) gain ``K`` (and optionally ``model_sha256``)."""

    @property
    def K(self) -> _ArrayLike: ...

#: A gain: ``aerman.Gains``, anything with a ``K`` attribute, or the (6, 12) array.
_GainsArg = _Gains | _HasK | _ArrayLike

class _Deficit(TypedDict):
    """What ``allocate`` did not deliver (demanded − delivered)."""

    roll_pitch: _Vec
    thrust: float
    yaw: float
    rotors_at_limit: int
    lost_axes: list[str]

class _RotorGeometry(TypedDict):
    position: _Vec
    axis: _Vec
    spin: _Vec
    thrust_coeff: _Vec
    torque_coeff: _Vec

__all__ = [
    "INPUT_LIMIT",
    "MAX_LINKS",
    "MAX_ROTORS",
    "Controller",
    "DisturbanceEstimator",
    "Estimate",
    "InertiaParams",
    "Model",
    "ModelError",
    "PayloadEstimate",
    "PayloadEstimator",
    "Saturation",
    "StepInfo",
    "TorqueTerms",
    "allocate",
    "effectiveness",
    "rotation_zyx",
    "rotor_geometry",
    "rotor_layout",
    "rotor_wrench",
    "thrust_attitude",
]

MAX_LINKS: Final[int]
MAX_ROTORS: Final[int]
INPUT_LIMIT: Final[float]

class ModelError(Exception):
    """A model file or model parameter was refused."""

@final
class InertiaParams:
    """Variable inertia parameters at one instant, Σ_B about O."""

    @property
    def r_oc(self) -> _Vec: ...
    @property
    def r_oc_dot(self) -> _Vec: ...
    @property
    def r_oc_ddot(self) -> _Vec | None: ...
    @property
    def I_man(self) -> _Vec: ...
    @property
    def I_man_dot(self) -> _Vec: ...
    @property
    def L_man(self) -> _Vec: ...
    @property
    def L_man_dot(self) -> _Vec | None: ...

@final
class Model:
    """Validated platform parameters; ``aerman.load_model`` is the usual way in."""

    def __new__(
        cls,
        *,
        gravity: float,
        uav_mass: float,
        uav_inertia: _ArrayLike,
        arm_length: float,
        thrust_coeff: float,
        torque_coeff: float,
        min_speed: float,
        max_speed: float,
        base_position: _ArrayLike,
        base_rotation: _ArrayLike,
        dh: _ArrayLike,
        link_mass: _ArrayLike,
        link_com: _ArrayLike,
        link_inertia: _ArrayLike,
        placement_rotation: _ArrayLike | None = None,
        placement_translation: _ArrayLike | None = None,
        time_constant: float = 0.0,
        slew_rate: float | None = None,
        rotor_position: _ArrayLike | None = None,
        rotor_axis: _ArrayLike | None = None,
        rotor_spin: _ArrayLike | None = None,
        rotor_thrust_coeff: _ArrayLike | None = None,
        rotor_torque_coeff: _ArrayLike | None = None,
    ) -> Self: ...
    @property
    def n_links(self) -> int: ...
    @property
    def mass_uav(self) -> float: ...
    @property
    def mass_arm(self) -> float: ...
    @property
    def mass_total(self) -> float: ...
    @property
    def gravity(self) -> float: ...
    @property
    def time_constant(self) -> float: ...
    @property
    def slew_rate(self) -> float | None: ...
    def inertia_params(
        self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike | None = None
    ) -> InertiaParams: ...
    def link_coms(self, q: _ArrayLike) -> _Vec: ...
    def com_jacobians(self, q: _ArrayLike) -> _Vec: ...
    def disturbance(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        euler: _ArrayLike,
        body_rate: _ArrayLike,
        body_rate_dot: _ArrayLike,
        v_dot: _ArrayLike,
        exact: bool = True,
    ) -> tuple[_Vec, _Vec]: ...
    def with_payload(self, mass: float, com: _ArrayLike, link: int | None = None) -> Model: ...
    def link_inertia(self, link: int) -> tuple[float, _Vec, _Vec]: ...

#: A model: the package's ``aerman.Model`` (from ``load_model``) or the core one.
_ModelArg = Model | _PackageModel

@final
class Estimate:
    """The last estimate of a ``DisturbanceEstimator``."""

    @property
    def F_dis(self) -> _Vec: ...
    @property
    def tau_dis(self) -> _Vec: ...
    @property
    def body_rate(self) -> _Vec: ...
    @property
    def body_rate_dot(self) -> _Vec: ...
    @property
    def v_dot(self) -> _Vec: ...
    @property
    def qdd(self) -> _Vec: ...
    @property
    def r_oc_ddot(self) -> _Vec: ...
    @property
    def model_body_rate_dot(self) -> _Vec | None: ...
    @property
    def unmodelled_body_rate_dot(self) -> _Vec: ...
    @property
    def unmodelled_v_dot(self) -> _Vec: ...
    @property
    def skipped(self) -> int: ...
    def tau_terms(self) -> dict[str, _Vec]: ...

@final
class DisturbanceEstimator:
    """Kalman filters for ω̇_b, v̇_b, q̈, then F̂_dis (NED) and τ̂_dis (Σ_B)."""

    def __new__(
        cls, model: _ModelArg, dt: float = 0.001, exact: bool = True, **noise: float
    ) -> Self: ...
    def update(
        self,
        position: _ArrayLike,
        velocity: _ArrayLike,
        euler: _ArrayLike,
        body_rate: _ArrayLike,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike | None = None,
        specific_force: _ArrayLike | None = None,
        rotor_speeds: _ArrayLike | None = None,
    ) -> tuple[_Vec, _Vec]: ...
    def reset(self) -> None: ...
    @property
    def last(self) -> Estimate | None: ...
    @property
    def dt(self) -> float: ...
    @property
    def exact(self) -> bool: ...
    @property
    def noise(self) -> dict[str, float]: ...

@final
class Saturation:
    """What allocation could not deliver (demanded − delivered)."""

    @property
    def roll_pitch(self) -> _Vec: ...
    @property
    def thrust(self) -> float: ...
    @property
    def yaw(self) -> float: ...
    @property
    def rotors_at_limit(self) -> int: ...
    @property
    def any(self) -> bool: ...

@final
class TorqueTerms:
    """The eq28 terms of ``StepInfo.torque`` (N m, Σ_B); they sum to it."""

    @property
    def linearising(self) -> _Vec: ...
    @property
    def gyro(self) -> _Vec: ...
    @property
    def compensation(self) -> _Vec: ...

@final
class StepInfo:
    """Everything one ``Controller.step`` produced."""

    @property
    def rotor_speeds(self) -> _Vec: ...
    @property
    def delivered_speeds(self) -> _Vec: ...
    @property
    def integral(self) -> _Vec: ...
    @property
    def F_dis_hat(self) -> _Vec: ...
    @property
    def tau_dis_hat(self) -> _Vec: ...
    @property
    def F_unmodelled(self) -> _Vec: ...
    @property
    def tau_unmodelled(self) -> _Vec: ...
    @property
    def thrust(self) -> float: ...
    @property
    def torque(self) -> _Vec: ...
    @property
    def torque_terms(self) -> TorqueTerms: ...
    @property
    def nu1(self) -> _Vec: ...
    @property
    def nu2(self) -> _Vec: ...
    @property
    def euler_d(self) -> _Vec: ...
    @property
    def euler_rate_d(self) -> _Vec: ...
    @property
    def euler_accel_d(self) -> _Vec: ...
    @property
    def x(self) -> _Vec: ...
    @property
    def saturation(self) -> Saturation: ...
    @property
    def status(self) -> int: ...
    @property
    def status_flags(self) -> list[str]: ...
    @property
    def saturated(self) -> bool: ...
    @property
    def thrust_floor(self) -> bool: ...
    @property
    def tilt_limited(self) -> bool: ...
    @property
    def asin_clamped(self) -> bool: ...
    @property
    def input_rejected(self) -> bool: ...
    @property
    def gimbal_lock(self) -> bool: ...
    @property
    def numeric_fault(self) -> bool: ...
    @property
    def estimator_skipped(self) -> bool: ...
    @property
    def error(self) -> str | None: ...

@final
class Controller:
    """The hierarchical controller with disturbance compensation and (by
    default) integral action; ``integral=False`` is the paper's eq32. An
    option left out (``None``) takes the core's default for the model (see
    ``options``; with lagged rotors ``compensate_angular_acceleration`` is
    False, so eq28 uses the whole vehicle's inertia, rotors slower than
    20 ms get the ``rotor_lead_tau`` = 0.02 s lead, and ``tilt_integral``
    and ``reject_unmodelled`` are on, with ``unmodelled_torque_fraction``
    0.7: docs/reality.md#default)."""

    def __new__(
        cls,
        model: _ModelArg,
        gains: _GainsArg,
        dt: float | None = None,
        compensate: bool | None = None,
        exact: bool = True,
        max_tilt: float | None = None,
        derivative_tau: float | None = None,
        accel_tau: float | None = None,
        reject_unmodelled: bool | None = None,
        delay_steps: int | None = None,
        max_position_error: float | None = None,
        integral: bool = True,
        integral_gain: float | None = None,
        integral_limit: float | None = None,
        identify_payload: bool | None = None,
        payload_link: int | None = None,
        payload: dict[str, float | bool] | None = None,
        compensate_angular_acceleration: bool | None = None,
        rotor_lead_tau: float | None = None,
        tilt_integral: bool | None = None,
        unmodelled_torque_fraction: float | None = None,
        **noise: float,
    ) -> Self: ...
    def step(
        self,
        position: _ArrayLike,
        velocity: _ArrayLike,
        euler: _ArrayLike,
        body_rate: _ArrayLike,
        q: _ArrayLike,
        qd: _ArrayLike,
        setpoint_position: _ArrayLike,
        setpoint_yaw: float,
        qdd: _ArrayLike | None = None,
        specific_force: _ArrayLike | None = None,
        rotor_speeds: _ArrayLike | None = None,
        *,
        setpoint_velocity: _ArrayLike | None = None,
        setpoint_acceleration: _ArrayLike | None = None,
        setpoint_yaw_rate: float = 0.0,
        setpoint_yaw_acceleration: float = 0.0,
    ) -> _Vec: ...
    def reset(self) -> None: ...
    @property
    def status(self) -> int: ...
    @property
    def status_flags(self) -> list[str]: ...
    @property
    def hover_speeds(self) -> _Vec: ...
    @property
    def options(self) -> dict[str, float | bool | int]:
        """The scalar options in force; left out means the core's default."""
    def set_rotor_health(self, healthy: list[bool]) -> list[str]: ...
    @property
    def rotor_health(self) -> list[bool]: ...
    @property
    def lost_axes(self) -> list[str]: ...
    @property
    def K(self) -> _Vec: ...
    @property
    def last(self) -> StepInfo | None: ...
    def set_payload(self, mass: float, com: _ArrayLike, link: int | None = None) -> None: ...
    @property
    def payload(self) -> tuple[float, _Vec, int] | None: ...
    @property
    def payload_estimate(self) -> PayloadEstimate: ...
    @property
    def model(self) -> Model: ...
    @property
    def nominal_model(self) -> Model: ...

@final
class PayloadEstimate:
    """One update of a ``PayloadEstimator``: mass (kg), CoM (3,) m in the
    link's ``com`` frame, covariance (4, 4) over (m, m c)."""

    @property
    def mass(self) -> float: ...
    @property
    def com(self) -> _Vec: ...
    @property
    def theta(self) -> _Vec: ...
    @property
    def covariance(self) -> _Vec: ...
    @property
    def mass_std(self) -> float: ...
    @property
    def com_std(self) -> _Vec: ...
    @property
    def converged(self) -> bool: ...
    @property
    def converged_for(self) -> float: ...
    @property
    def status(self) -> int: ...
    @property
    def status_flags(self) -> list[str]: ...
    @property
    def applied(self) -> bool: ...
    @property
    def error(self) -> str | None: ...

@final
class PayloadEstimator:
    """Online identification of a payload's mass and CoM (docs/derivations.md#payload)."""

    def __new__(
        cls,
        model: _ModelArg,
        dt: float = 0.001,
        link: int | None = None,
        *,
        window: float = 2.0,
        force_noise: float = 0.5,
        moment_noise: float = 0.05,
        use_moment: bool = True,
        rate_tau: float = 0.0,
        mass_std: float = 0.005,
        com_std: float = 0.005,
        hold_time: float = 0.5,
        regression_tau: float = 0.05,
        baseline_time: float = 0.0,
    ) -> Self: ...
    def update(
        self,
        position: _ArrayLike,
        velocity: _ArrayLike,
        euler: _ArrayLike,
        body_rate: _ArrayLike,
        q: _ArrayLike,
        qd: _ArrayLike,
        specific_force: _ArrayLike,
        rotor_speeds: _ArrayLike | None = None,
        qdd: _ArrayLike | None = None,
    ) -> PayloadEstimate: ...
    def reset(self) -> None: ...
    @property
    def link(self) -> int: ...
    @property
    def estimate(self) -> PayloadEstimate: ...

def rotor_wrench(model: _ModelArg, rotor_speeds: _ArrayLike) -> tuple[float, _Vec]: ...
def allocate(
    model: _ModelArg, thrust: float, torque: _ArrayLike, healthy: list[bool] | None = None
) -> tuple[_Vec, _Deficit]: ...
def effectiveness(model: _ModelArg, healthy: list[bool] | None = None) -> _Vec: ...
def rotor_geometry(model: _ModelArg) -> _RotorGeometry: ...
def thrust_attitude(f: _ArrayLike, yaw: float) -> tuple[float, float, float]: ...
def rotor_layout(model: _ModelArg) -> _Vec: ...
def rotation_zyx(euler: _ArrayLike) -> _Vec: ...
