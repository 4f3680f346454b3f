"""aerman: keep an aerial manipulator steady while its arm moves.

The model of Zhang et al. (variable inertia parameters of the arm and the
coupling disturbance they cause), with a no_std Rust core.
Frames: Σ_I NED, Σ_B FRD at the UAV's CoM, Euler Z-Y-X (see README).
"""

from typing import TYPE_CHECKING

from ._core import (
    MAX_LINKS,
    MAX_ROTORS,
    Controller,
    DisturbanceEstimator,
    Estimate,
    InertiaParams,
    PayloadEstimate,
    PayloadEstimator,
    Saturation,
    StepInfo,
    TorqueTerms,
    allocate,
    rotor_wrench,
    thrust_attitude,
)
from .model import Link, Model, ModelError, Rotor, Rotors, load_model

if TYPE_CHECKING:
    from .baseline import Baseline, BaselineGains
    from .gains import Gains, GainsFileError, load_gains
    from .synthesis import SynthesisError, synthesize

__all__ = [
    "MAX_LINKS",
    "MAX_ROTORS",
    "Baseline",
    "BaselineGains",
    "Controller",
    "DisturbanceEstimator",
    "Estimate",
    "Gains",
    "GainsFileError",
    "InertiaParams",
    "Link",
    "Model",
    "ModelError",
    "PayloadEstimate",
    "PayloadEstimator",
    "Rotor",
    "Rotors",
    "Saturation",
    "StepInfo",
    "SynthesisError",
    "TorqueTerms",
    "allocate",
    "load_gains",
    "load_model",
    "rotor_wrench",
    "synthesize",
    "thrust_attitude",
]

# Gain synthesis (Clarabel, scipy) is imported on first use, not with the package.
_LAZY = {
    "Baseline": "baseline",
    "BaselineGains": "baseline",
    "synthesize": "synthesis",
    "SynthesisError": "synthesis",
    "Gains": "gains",
    "GainsFileError": "gains",
    "load_gains": "gains",
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
