"""MuJoCo plant for the aerial manipulator (PyPI ``mujoco``).

:func:`build_mjcf` writes the MJCF of an :class:`aerman.Model` (world frame =
NED); :class:`Plant` steps it at the control rate with the arm on an exact
computed-torque servo and reports what a vehicle measures and the truth
(:class:`PlantState`, :class:`Truth`); :class:`HoverController` is a plain PID
that holds the vehicle near a set point (experiment 1), separate from the
project's controller.
"""

from .mjcf import ROTOR_LAYOUT, build_mjcf
from .plant import (
    HoverController,
    Plant,
    PlantState,
    SensorNoise,
    Truth,
    allocate,
    allocation_matrix,
    euler_zyx,
    hover_rotor_speeds,
    rotation_zyx,
    rotor_wrench,
)

__all__ = [
    "ROTOR_LAYOUT",
    "HoverController",
    "Plant",
    "PlantState",
    "SensorNoise",
    "Truth",
    "allocate",
    "allocation_matrix",
    "build_mjcf",
    "euler_zyx",
    "hover_rotor_speeds",
    "rotation_zyx",
    "rotor_wrench",
]
