"""Gain synthesis for the robust H∞ controller of Theorem II (eq30, eq31).

The error system of eq30 (docs/derivations.md#eq30; 12 states
``x = (e_p, e_v, e_Φ, e_Φ̇)``, 6 inputs ``u = (ν1 − p̈_d, ν2 − Φ̈_d)``) is

    ẋ = A x + B u + E δ(e_Φ) + D Δ,   y = C x,   ‖δ‖ ≤ ‖F x‖,  F = [0 0 σI 0].

The package is split by concept, each module importing only those above it:

- :mod:`.plant`: eq30's matrices, σ of Theorem I (docs/derivations.md#sigma)
  and the actuator authority of each axis from the rotor limits;
- :mod:`.regions`: the structure of K and the per-axis pole regions that make
  the design implementable (docs/derivations.md#lmi: as printed the problem
  has no minimum, since ``D = B`` more gain always lowers γ);
- :mod:`.lmi`: the LMI at fixed λ in conic form, solved by Clarabel;
- :mod:`.certificate`: the checks computed independently of the solver;
- :mod:`.margins`: gain, phase and delay margins of the sampled loop with
  rotor lag and computation delay (public home :mod:`aerman.margins`), and
  :mod:`.requirement`: what they must meet;
- :mod:`.wholeloop`: the roll and pitch margins with the horizontal loop,
  the arm and the reference filters closed (reported; required only by
  :mod:`.wholerule`, the opt-in ``synthesize(..., rule="whole-loop")``);
- :mod:`.result`: the certified :class:`Gains`, its file and firmware exports;
- :mod:`.search`: the λ search and :func:`synthesize`.

Sign convention (the core controller relies on it): ``u = K x`` with
``e = actual − desired``, so K is negative feedback, e.g. the x-axis block
is ``[−k_p, −k_d]``.
"""

from __future__ import annotations

from .certificate import (
    certify,
    check_hurwitz,
    check_regions,
    check_riccati,
    check_schur,
    hinf_norm,
    riccati_lhs,
    zoh,
)
from .errors import SynthesisError
from .lmi import LMISolution, solve_lmi
from .lmi import _svec_pattern as _svec_pattern  # for the tests of the vectorisation
from .margins import AxisMargins, Margins, MarginsError, design_margins, loop_margins
from .plant import (
    AXES,
    INPUT_NAMES,
    K1_APPENDIX,
    K1_BOUND,
    N_INPUTS,
    N_OUTPUTS,
    N_STATES,
    OUTPUT_NAMES,
    STATE_NAMES,
    TILT_MAX,
    Eq30,
    actuator_authority,
    eq30_matrices,
    rotor_allocation,
    sigma_value,
)
from .regions import (
    DAMPING,
    DECAY_FRACTIONS,
    E_REF_ATTITUDE,
    E_REF_POSITION,
    LOOP_SEPARATION,
    SAMPLES_PER_RAD,
    STRUCTURES,
    Regions,
    default_regions,
    resolve_regions,
    structure_groups,
)
from .requirement import (
    DELAY_MARGIN,
    NOMINAL_PHASE_MARGIN,
    NOMINAL_TIME_CONSTANT,
    PHASE_MARGIN,
    MarginRequirement,
    margin_requirement,
)
from .result import FORMAT, VERSION, Gains, GainsFileError, load_gains
from .search import (
    LAM_DECADES,
    LAM_TOL_DECADES,
    MARGIN_ITERATIONS,
    MAX_CERTIFY_TRIES,
    MIN_RADIUS_SCALE,
    search_lambda,
    synthesize,
)
from .wholeloop import tilt_loop, whole_loop_margins

__all__ = [
    "AXES",
    "DAMPING",
    "DECAY_FRACTIONS",
    "DELAY_MARGIN",
    "E_REF_ATTITUDE",
    "E_REF_POSITION",
    "FORMAT",
    "INPUT_NAMES",
    "K1_APPENDIX",
    "K1_BOUND",
    "LAM_DECADES",
    "LAM_TOL_DECADES",
    "LOOP_SEPARATION",
    "MARGIN_ITERATIONS",
    "MAX_CERTIFY_TRIES",
    "MIN_RADIUS_SCALE",
    "NOMINAL_PHASE_MARGIN",
    "NOMINAL_TIME_CONSTANT",
    "N_INPUTS",
    "N_OUTPUTS",
    "N_STATES",
    "OUTPUT_NAMES",
    "PHASE_MARGIN",
    "SAMPLES_PER_RAD",
    "STATE_NAMES",
    "STRUCTURES",
    "TILT_MAX",
    "VERSION",
    "AxisMargins",
    "Eq30",
    "Gains",
    "GainsFileError",
    "LMISolution",
    "MarginRequirement",
    "Margins",
    "MarginsError",
    "Regions",
    "SynthesisError",
    "actuator_authority",
    "certify",
    "check_hurwitz",
    "check_regions",
    "check_riccati",
    "check_schur",
    "default_regions",
    "design_margins",
    "eq30_matrices",
    "hinf_norm",
    "load_gains",
    "loop_margins",
    "margin_requirement",
    "resolve_regions",
    "riccati_lhs",
    "rotor_allocation",
    "search_lambda",
    "sigma_value",
    "solve_lmi",
    "structure_groups",
    "synthesize",
    "tilt_loop",
    "whole_loop_margins",
    "zoh",
]
