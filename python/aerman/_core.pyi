"""Type stubs of the Rust extension ``aerman._core`` (crates/aerman-py)."""

from typing import Any

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Vec = npt.NDArray[np.float64]

MAX_LINKS: int

class ModelError(Exception): ...

class InertiaParams:
    """Variable inertia parameters at one instant, Σ_B about O."""

    @property
    def r_oc(self) -> Vec: ...
    @property
    def r_oc_dot(self) -> Vec: ...
    @property
    def r_oc_ddot(self) -> Vec | None: ...
    @property
    def I_man(self) -> Vec: ...
    @property
    def I_man_dot(self) -> Vec: ...
    @property
    def L_man(self) -> Vec: ...
    @property
    def L_man_dot(self) -> Vec | None: ...

class Model:
    def __init__(
        self,
        *,
        gravity: float,
        uav_mass: float,
        uav_inertia: ArrayLike,
        arm_length: float,
        thrust_coeff: float,
        torque_coeff: float,
        min_speed: float,
        max_speed: float,
        base_position: ArrayLike,
        base_rotation: ArrayLike,
        dh: ArrayLike,
        link_mass: ArrayLike,
        link_com: ArrayLike,
        link_inertia: ArrayLike,
    ) -> None: ...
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
    def inertia_params(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike | None = None
    ) -> InertiaParams: ...
    def link_coms(self, q: ArrayLike) -> Vec: ...
    def com_jacobians(self, q: ArrayLike) -> Vec: ...
    def disturbance(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        euler: ArrayLike,
        body_rate: ArrayLike,
        body_rate_dot: ArrayLike,
        v_dot: ArrayLike,
        exact: bool = False,
    ) -> tuple[Vec, Vec]: ...

class Estimate:
    @property
    def F_dis(self) -> Vec: ...
    @property
    def tau_dis(self) -> Vec: ...
    @property
    def body_rate(self) -> Vec: ...
    @property
    def body_rate_dot(self) -> Vec: ...
    @property
    def v_dot(self) -> Vec: ...
    @property
    def qdd(self) -> Vec: ...
    @property
    def r_oc_ddot(self) -> Vec: ...
    @property
    def model_body_rate_dot(self) -> Vec | None: ...
    @property
    def unmodelled_body_rate_dot(self) -> Vec: ...
    @property
    def unmodelled_v_dot(self) -> Vec: ...
    def tau_terms(self) -> dict[str, Vec]: ...

class DisturbanceEstimator:
    def __init__(self, model: Any, dt: float = 0.001, exact: bool = False, **noise: float) -> None: ...
    def update(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        euler: ArrayLike,
        body_rate: ArrayLike,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike | None = None,
        specific_force: ArrayLike | None = None,
        rotor_speeds: ArrayLike | None = None,
    ) -> tuple[Vec, Vec]: ...
    def reset(self) -> None: ...
    @property
    def last(self) -> Estimate | None: ...
    @property
    def dt(self) -> float: ...
    @property
    def exact(self) -> bool: ...
    @property
    def noise(self) -> dict[str, float]: ...

class Controller:
    def __init__(
        self,
        model: Any,
        gains: Any,
        dt: float = 0.001,
        compensate: bool = True,
        exact: bool = False,
        max_tilt: float = 0.6,
        derivative_tau: float = 0.05,
        accel_tau: float = 0.02,
        reject_unmodelled: bool = False,
        delay_steps: int = 0,
        max_position_error: float = 1.0,
        **noise: float,
    ) -> None: ...
    def step(
        self,
        position: ArrayLike,
        velocity: ArrayLike,
        euler: ArrayLike,
        body_rate: ArrayLike,
        q: ArrayLike,
        qd: ArrayLike,
        setpoint_position: ArrayLike,
        setpoint_yaw: float,
        qdd: ArrayLike | None = None,
        specific_force: ArrayLike | None = None,
        rotor_speeds: ArrayLike | None = None,
    ) -> Vec: ...
    def reset(self) -> None: ...
    @property
    def status(self) -> int: ...
    @property
    def status_flags(self) -> list[str]: ...
    @property
    def hover_speeds(self) -> Vec: ...
    @property
    def K(self) -> Vec: ...
    @property
    def last(self) -> dict[str, Any] | None: ...

def rotor_wrench(model: Any, rotor_speeds: ArrayLike) -> tuple[float, Vec]: ...
def allocate(model: Any, thrust: float, torque: ArrayLike) -> tuple[Vec, dict[str, Any]]: ...
def thrust_attitude(f: ArrayLike, yaw: float) -> tuple[float, float, float]: ...
def rotor_layout(model: Any) -> Vec: ...
def rotation_zyx(euler: ArrayLike) -> Vec: ...
