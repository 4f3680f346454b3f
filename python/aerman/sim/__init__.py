"""MuJoCo plant for the aerial manipulator (PyPI ``mujoco``).

:func:`build_spec` builds the ``mujoco.MjSpec`` of an :class:`aerman.Model`
(world frame = NED; :func:`build_mjcf` writes it as XML); :class:`Plant`
steps it at the control rate with the arm on an exact computed-torque servo
and reports what a vehicle measures (:class:`PlantState`, with the
:class:`SensorNoise` profiles and :class:`Delay` of :mod:`.sensors`) and the
truth (:class:`Truth`); :class:`HoverController` is a plain PID that holds
the vehicle near a set point (the disturbance experiment), separate from the
project's controller.  The realism options (rotor lag, rotor drag, sensor
biases, rates, latency, quantisation; :func:`perturb` for a plant that is not
the controller's model) are described in docs/plant.md; all are off by
default.

Modules: :mod:`.mjcf` (the model), :mod:`.plant` (stepping), :mod:`.sensors`
(truth, noise profiles, measurement, latency), :mod:`.sensing` (biases,
rates, per-sensor latency), :mod:`.reference` (the arm's joint reference),
:mod:`.rotors` (eq22, rotor lag), :mod:`.perturb` (perturbed models),
:mod:`.frames` (Z-Y-X attitude), :mod:`.hover` (the hover PID).
"""

from .frames import euler_zyx, quaternion, rotation_zyx
from .hover import HoverController
from .mjcf import build_mjcf, build_model, build_spec
from .perturb import perturb
from .plant import Plant
from .reference import JointReference, Reference
from .rotors import (
    RotorDynamics,
    allocate,
    allocation_matrix,
    hover_rotor_speeds,
    lag_step,
    rotor_dynamics,
    rotor_wrench,
)
from .sensing import Sensors
from .sensors import Delay, PlantState, SensorNoise, Truth, measure

__all__ = [
    "Delay",
    "HoverController",
    "JointReference",
    "Plant",
    "PlantState",
    "Reference",
    "RotorDynamics",
    "SensorNoise",
    "Sensors",
    "Truth",
    "allocate",
    "allocation_matrix",
    "build_mjcf",
    "build_model",
    "build_spec",
    "euler_zyx",
    "hover_rotor_speeds",
    "lag_step",
    "measure",
    "perturb",
    "quaternion",
    "rotation_zyx",
    "rotor_dynamics",
    "rotor_wrench",
]
