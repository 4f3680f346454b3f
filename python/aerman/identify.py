"""Replay a flight log through the payload estimator (``aerman identify``).

The log is in the ``aerman estimate`` format (:mod:`aerman.logio`); the
accelerometer's specific force ``ax ay az`` is required here.  Every row
goes through one :class:`aerman.PayloadEstimator` at the log's rate.

Standard deviations (docs/grasp.md#std): the estimator's covariance ``P`` is
over ``θ = (m, h)`` with ``h = m c`` (kg, kg m).  The mass's standard
deviation is ``√P₀₀``; the CoM ``c = h / m`` is propagated to first order,
``J = ∂c/∂θ = [−c/m, 1/m]`` (3×4), ``Σ_c = J P Jᵀ``, and its standard
deviations are ``√diag Σ_c`` (m, in the frame of the link's ``com``).  With
``m <= 0`` the CoM has no meaning and its standard deviation is infinite.
"""

from __future__ import annotations

import math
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


def standard_deviations(mass: float, com: Any, covariance: Any) -> tuple[float, FloatArray]:
    """``(σ_m, σ_c)`` from the 4×4 covariance over ``(m, m c)`` (module docstring)."""
    p = np.asarray(covariance, dtype=float).reshape(4, 4)
    s_m = math.sqrt(max(float(p[0, 0]), 0.0))
    if not mass > 0.0:
        return s_m, np.full(3, math.inf)
    c = np.asarray(com, dtype=float).reshape(3)
    jac = np.hstack([-c[:, None] / mass, np.eye(3) / mass])
    cov_c = jac @ p @ jac.T
    s_c: FloatArray = np.sqrt(np.maximum(np.diag(cov_c), 0.0))
    return s_m, s_c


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


def require_specific_force(log: FlightLog) -> FloatArray:
    """The log's ``ax ay az`` columns, or a :class:`LogError` naming the file and column."""
    if log.specific_force is None:
        raise LogError(
            f"{log.path}: missing column 'ax' (aerman identify needs the accelerometer's "
            "specific force: columns ax ay az, Σ_B, m/s²)"
        )
    return log.specific_force


def replay(model: Model, log: FlightLog, link: int | None = None, **noise: float) -> Identification:
    """Run every row of ``log`` through a fresh :class:`aerman.PayloadEstimator`
    at the log's rate (``link`` 1-based, default the last; ``noise``: the
    estimator's noise options)."""
    sf = require_specific_force(log)
    est = _core.PayloadEstimator(model, dt=log.dt, link=link, **noise)
    n = len(log.t)
    mass, mass_std = np.empty(n), np.empty(n)
    com, com_std = np.empty((n, 3)), np.empty((n, 3))
    conv = np.zeros(n, dtype=bool)
    qdd, rs = log.qdd, log.rotor_speeds
    for i in range(n):
        e = est.update(
            position=log.position[i],
            velocity=log.velocity[i],
            euler=log.euler[i],
            body_rate=log.body_rate[i],
            q=log.q[i],
            qd=log.qd[i],
            specific_force=sf[i],
            rotor_speeds=rs[i] if rs is not None else None,
            qdd=qdd[i] if qdd is not None else None,
        )
        mass[i] = float(e.mass)
        com[i] = np.asarray(e.com, dtype=float)
        mass_std[i], com_std[i] = standard_deviations(mass[i], com[i], e.covariance)
        conv[i] = bool(e.converged)
    j = model.n_links if link is None else int(link)
    return Identification(j, log.t.copy(), mass, com, mass_std, com_std, conv)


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
    return "\n".join(
        [
            f"mass        {ident.mass[-1]:.6f} kg ± {ident.mass_std[-1]:.6f} kg (1 std)",
            f"com         {vec(ident.com[-1])} m ± {vec(ident.com_std[-1])} m "
            f"(1 std, in the frame of link {ident.link}'s com)",
            when,
        ]
    )
