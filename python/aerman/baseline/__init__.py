"""A PX4-style multicopter cascade flying aerman's vehicle: the baseline a user
would pick instead of aerman's controller (docs/baseline.md).

:class:`Baseline` (the cascade), :class:`BaselineGains` (PX4's parameter
names in this vehicle's units), :func:`fly_hover` (the hover experiment's
flight with the baseline in place of ``aerman.Controller``) and
:func:`search_gains` (the documented gain search, constrained by
:func:`margins`). ``python -m aerman.baseline`` runs the comparison flights
and the search.
"""

from .cascade import Baseline, BaselineStep, Integrators
from .gains import LOOPS, PX4_RATE_DEFAULTS, BaselineGains, authority, full_thrust, unit_torque
from .hover import Candidate, HoverResult, fly_hover, search_base, search_gains
from .margins import Margins, loop_gain, margins

__all__ = [
    "LOOPS",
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
    "search_base",
    "search_gains",
    "unit_torque",
]
