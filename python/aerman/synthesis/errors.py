"""The error type of gain synthesis and certification."""

from __future__ import annotations


class SynthesisError(Exception):
    """Synthesis failed: ill-posed options, infeasible LMI, solver failure
    or a certificate check that did not pass (the message names it).
    ``status`` is the solver status of a failed solve, if any."""

    def __init__(self, message: str, status: str | None = None):
        super().__init__(message)
        self.status = status
