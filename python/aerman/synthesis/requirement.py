"""What the margins of the sampled loop must meet (docs/synthesis.md#margins).

The loop is the one of :mod:`aerman.synthesis.margins`: eq30 behind a
first-order rotor lag, one or more steps of computation delay and a
zero-order hold, each loop broken at the plant input of its axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .errors import SynthesisError

if TYPE_CHECKING:
    from ..model import Model

#: Required at the model's rotor time constant: phase margin (deg) and
#: delay margin (s) of every axis.
PHASE_MARGIN = 45.0
DELAY_MARGIN = 0.010
#: A model without a time constant (ideal rotors) is designed for this one
#: (s), with this phase margin (deg) and DELAY_MARGIN: the design then
#: tolerates a rotor lag the model does not know about.
NOMINAL_TIME_CONSTANT = 0.030
NOMINAL_PHASE_MARGIN = 30.0
#: Prefix of ``MarginRequirement.source`` for the nominal case.
NOMINAL = "nominal"


@dataclass(frozen=True)
class MarginRequirement:
    """Every axis's phase margin ≥ ``phase_deg`` (deg) and delay margin ≥
    ``delay_s`` (s) in the sampled loop with a rotor lag of ``tau_rotor`` (s);
    ``source`` says where τ came from."""

    tau_rotor: float
    phase_deg: float
    delay_s: float
    source: str

    def check(self) -> None:
        """Raise :class:`SynthesisError` unless this is the rule of
        :func:`margin_requirement` for its τ (a file may not weaken it)."""
        nominal = self.source.startswith(NOMINAL)
        want_phase = NOMINAL_PHASE_MARGIN if nominal else PHASE_MARGIN
        ok = (
            self.delay_s == DELAY_MARGIN
            and self.phase_deg == want_phase
            and (self.tau_rotor == NOMINAL_TIME_CONSTANT if nominal else self.tau_rotor > 0)
        )
        if not ok:
            raise SynthesisError(
                f"margin requirement (tau_rotor = {self.tau_rotor!r} s, phase ≥ "
                f"{self.phase_deg!r}°, delay ≥ {self.delay_s!r} s, {self.source!r}) is not the "
                f"rule: phase ≥ {PHASE_MARGIN:g}° and delay ≥ {1e3 * DELAY_MARGIN:g} ms at the "
                f"model's time constant, or {NOMINAL_PHASE_MARGIN:g}° and "
                f"{1e3 * DELAY_MARGIN:g} ms at a nominal {1e3 * NOMINAL_TIME_CONSTANT:g} ms"
            )


def margin_requirement(model: Model, tau_rotor: float | None = None) -> MarginRequirement:
    """What :func:`aerman.synthesize` requires of the sampled loop.

    ``tau_rotor`` (s) defaults to the model's ``rotors.time_constant``.  A
    positive τ: phase margin ≥ PHASE_MARGIN and delay margin ≥ DELAY_MARGIN
    at that τ.  τ = 0 (ideal rotors): NOMINAL_PHASE_MARGIN and DELAY_MARGIN
    at NOMINAL_TIME_CONSTANT.
    """
    if tau_rotor is None:
        tau, source = float(model.rotors.time_constant), "model rotors.time_constant"
    else:
        if isinstance(tau_rotor, bool) or not isinstance(tau_rotor, (int, float)):
            raise SynthesisError(f"tau_rotor: expected a time constant in s, got {tau_rotor!r}")
        tau, source = float(tau_rotor), "given tau_rotor"
    if not (math.isfinite(tau) and tau >= 0.0):
        raise SynthesisError(f"tau_rotor: must be a finite time constant ≥ 0 in s, got {tau!r}")
    if tau == 0.0:
        return MarginRequirement(
            NOMINAL_TIME_CONSTANT,
            NOMINAL_PHASE_MARGIN,
            DELAY_MARGIN,
            f"{NOMINAL}: {source} = 0 (ideal rotors)",
        )
    return MarginRequirement(tau, PHASE_MARGIN, DELAY_MARGIN, source)
