"""Replay a flight log through the payload estimator (``aerman identify``).

The log is in the ``aerman estimate`` format (:mod:`aerman.logio`); the
accelerometer's specific force ``ax ay az`` and the rotor speeds
``w1..wN`` (one per rotor of the model) are required here (the estimator
explains the rotor wrench it measures).  Every row goes through one
:class:`aerman.PayloadEstimator` at the log's rate.

Standard deviations (docs/grasp.md#std) are the estimator's: over
``θ = (m, h)``, ``h = m c``, ``σ_m = √P₀₀`` and the CoM's by first-order
propagation of ``c = h / m``, ``J = [−c/m, 1/m]``, ``Σ_c = J P Jᵀ`` (m, in the
frame of the link's ``com``; zero while the mass estimate is below the
estimator's floor, where the CoM is not reported).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import _core
from .logio import FlightLog, LogError, write_csv_atomic

if TYPE_CHECKING:
    from .model import Model

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

OUT_HEADER = [
    "t",
    "mass",
    "cx",
    "cy",
    "cz",
    "mass_std",
    "cx_std",
    "cy_std",
    "cz_std",
    "converged",
]


@dataclass(frozen=True)
class Identification:
    """The estimate after every row of a log: time (s), mass (kg), CoM (m, in the
    frame of link ``link``'s ``com``), their standard deviations, the converged flag."""

    link: int
    t: FloatArray
    mass: FloatArray
    com: FloatArray  # (N, 3)
    mass_std: FloatArray
    com_std: FloatArray  # (N, 3)
    converged: BoolArray

    @property
    def converged_at(self) -> float | None:
        """The first time from which the estimate stays converged to the end of
        the log (None if it is not converged at the last row)."""
        if not bool(self.converged[-1]):
            return None
        off = np.nonzero(~self.converged)[0]
        k = int(off[-1]) + 1 if off.size else 0
        return float(self.t[k])


def required_columns(log: FlightLog) -> tuple[FloatArray, FloatArray]:
    """The log's ``ax ay az`` and ``w1..wN`` columns, or a :class:`LogError`
    naming the file and the first missing column."""
    if log.specific_force is None:
        raise LogError(
            f"{log.path}: missing column 'ax' (aerman identify needs the accelerometer's "
            "specific force: columns ax ay az, Σ_B, m/s²)"
        )
    if log.rotor_speeds is None:
        raise LogError(
            f"{log.path}: missing column 'w1' (aerman identify needs the rotor speeds: "
            "columns w1..wN, one per rotor, rad/s)"
        )
    return log.specific_force, log.rotor_speeds


def replay(model: Model, log: FlightLog, link: int | None = None, **options: Any) -> Identification:
    """Run every row of ``log`` through a fresh :class:`aerman.PayloadEstimator`
    at the log's rate (``link`` 1-based, default the last; ``options``: the
    estimator's keyword options)."""
    sf, rs = required_columns(log)
    est = _core.PayloadEstimator(model, dt=log.dt, link=link, **options)
    n = len(log.t)
    mass, mass_std = np.empty(n), np.empty(n)
    com, com_std = np.empty((n, 3)), np.empty((n, 3))
    conv = np.zeros(n, dtype=bool)
    qdd = log.qdd
    for i in range(n):
        e = est.update(
            log.position[i],
            log.velocity[i],
            log.euler[i],
            log.body_rate[i],
            log.q[i],
            log.qd[i],
            sf[i],
            rs[i],
            qdd[i] if qdd is not None else None,
        )
        mass[i], mass_std[i] = e.mass, e.mass_std
        com[i], com_std[i] = e.com, e.com_std
        conv[i] = e.converged
    return Identification(int(est.link), log.t.copy(), mass, com, mass_std, com_std, conv)


def write_identification(path: str | Path, ident: Identification) -> None:
    """OUT.csv: ``t, mass, cx, cy, cz, mass_std, cx_std, cy_std, cz_std, converged``
    (1/0) for every input row."""
    write_csv_atomic(
        path,
        OUT_HEADER,
        np.column_stack(
            [
                ident.t,
                ident.mass,
                ident.com,
                ident.mass_std,
                ident.com_std,
                ident.converged.astype(float),
            ]
        ),
    )


def report(ident: Identification) -> str:
    """The final estimate with its standard deviations and the convergence time."""

    def vec(v: FloatArray) -> str:
        return "[" + " ".join(f"{x:.6f}" for x in v) + "]"

    at = ident.converged_at
    when = (
        f"converged   t = {at:.3f} s (and stays converged to the end of the log)"
        if at is not None
        else "converged   no (not converged at the end of the log)"
    )
    com = (
        f"com         {vec(ident.com[-1])} m ± {vec(ident.com_std[-1])} m "
        f"(1 std, in the frame of link {ident.link}'s com)"
        if np.any(ident.com_std[-1] > 0.0)
        else "com         not reported (the mass estimate is below the estimator's floor)"
    )
    return "\n".join(
        [f"mass        {ident.mass[-1]:.6f} kg ± {ident.mass_std[-1]:.6f} kg (1 std)", com, when]
    )
