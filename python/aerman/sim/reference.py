"""The arm's joint reference, as the plant's computed-torque servo reads it.

A reference is either a callable ``ref(t) -> (q, qd, qdd)`` (a
:class:`aerman.trajectories.JointTrajectory`, say), evaluated at every
integrator step so that a 1 kHz staircase never reaches the servo
(docs/derivations.md#timing), or arrays held over a control period.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ._checks import FloatArray, vec

Triple = tuple[FloatArray, FloatArray, FloatArray]
Reference = Callable[[float], tuple[Any, Any, Any]]


def evaluate(ref: Reference, t: float, n: int) -> Triple:
    """``ref(t)`` checked: three finite arrays of shape ``(n,)`` (rad, rad/s, rad/s²)."""
    try:
        q, qd, qdd = ref(t)
    except (TypeError, ValueError) as e:
        raise ValueError(f"reference: must return (q, qd, qdd) at t = {t}: {e}") from None
    return vec(q, n, "reference q"), vec(qd, n, "reference qd"), vec(qdd, n, "reference qdd")


class JointReference:
    """The servo's reference for ``n`` joints: ``function`` if set, else ``held``."""

    def __init__(self, n: int):
        self.n = n
        self.function: Reference | None = None
        self.held: Triple = (np.zeros(n), np.zeros(n), np.zeros(n))

    def follow(self, ref: Reference) -> None:
        """Evaluate ``ref`` at every integrator step from now on."""
        if not callable(ref):
            raise ValueError("reference: expected a callable t -> (q, qd, qdd)")
        self.function = ref

    def hold(self, q: Any, qd: Any = None, qdd: Any = None) -> None:
        """Hold ``q`` (``qd``, ``qdd`` default to zero) until changed."""
        z = np.zeros(self.n)
        self.function = None
        self.held = (
            vec(q, self.n, "q_ref"),
            z if qd is None else vec(qd, self.n, "qd_ref"),
            z.copy() if qdd is None else vec(qdd, self.n, "qdd_ref"),
        )

    def __call__(self, t: float) -> Triple:
        if self.function is not None:
            return evaluate(self.function, t, self.n)
        return self.held
