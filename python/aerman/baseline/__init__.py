"""A PX4-style multicopter cascade flying aerman's vehicle: the baseline a user
would pick instead of aerman's controller (docs/baseline.md).

:class:`Baseline` (the cascade), :class:`BaselineGains` (PX4's parameter
names in this vehicle's units), :func:`fly_hover` (the hover experiment's
flight with the baseline in place of ``aerman.Controller``),
:func:`search_gains` (the documented gain search, constrained by
:func:`margins`), :func:`published_gains` (its published sets). ``python -m
aerman.baseline`` runs the comparison flights and the search.
"""

from .cascade import Baseline, BaselineStep, Integrators
from .gains import LOOPS, PX4_RATE_DEFAULTS, BaselineGains, authority, full_thrust, unit_torque
from .hover import (
    GAIN_SETS,
    PUBLISHED_SCALES,
    Candidate,
    HoverResult,
    fly_hover,
    published_gains,
    search_base,
    search_gains,
)
from .margins import Margins, loop_gain, margins

__all__ = [
    "GAIN_SETS",
    "LOOPS",
    "PUBLISHED_SCALES",
    "PX4_RATE_DEFAULTS",
    "Baseline",
    "BaselineGains",
    "BaselineStep",
    "Candidate",
    "HoverResult",
    "Integrators",
    "Margins",
    "authority",
    "fly_hover",
    "full_thrust",
    "loop_gain",
    "margins",
    "published_gains",
    "search_base",
    "search_gains",
    "unit_torque",
]
