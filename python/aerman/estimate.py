"""Replay a flight log through the disturbance estimator (``aerman estimate``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import _core
from .logio import FlightLog, write_csv_atomic
from .metrics import AxisRow, axis_table

if TYPE_CHECKING:
    from .model import Model

OUT_HEADER = ["t", "F_x", "F_y", "F_z", "tau_x", "tau_y", "tau_z"]
SKIP_SECONDS = 0.5


@dataclass
class Replay:
    t: np.ndarray
    F_hat: np.ndarray  # (N, 3) NED
    tau_hat: np.ndarray  # (N, 3) Σ_B

    def table(self, log: FlightLog, skip: float = SKIP_SECONDS) -> dict[str, list[AxisRow]]:
        """Per-axis MAPD / masked MAPD / NRMSE against the log's measured columns."""
        keep = self.t >= self.t[0] + skip
        out: dict[str, list[AxisRow]] = {}
        if log.tau_measured is not None:
            out["tau_dis"] = axis_table(self.tau_hat[keep], log.tau_measured[keep])
        if log.F_measured is not None:
            out["F_dis"] = axis_table(self.F_hat[keep], log.F_measured[keep])
        return out


def replay(
    model: Model,
    log: FlightLog,
    exact: bool = True,
    use_qdd: bool = True,
    use_accel: bool = True,
    use_rotors: bool = True,
    **noise: float,
) -> Replay:
    """Run every row of ``log`` through a fresh estimator at the log's rate.

    ``use_*`` switch off optional log columns (planner q̈, accelerometer,
    rotor speeds) to study the estimator without them.
    """
    est = _core.DisturbanceEstimator(model, dt=log.dt, exact=exact, **noise)
    n = len(log.t)
    F = np.empty((n, 3))
    tau = np.empty((n, 3))
    qdd = log.qdd if use_qdd else None
    sf = log.specific_force if use_accel else None
    rs = log.rotor_speeds if use_rotors else None
    for i in range(n):
        F[i], tau[i] = est.update(
            log.position[i],
            log.velocity[i],
            log.euler[i],
            log.body_rate[i],
            log.q[i],
            log.qd[i],
            qdd[i] if qdd is not None else None,
            sf[i] if sf is not None else None,
            rs[i] if rs is not None else None,
        )
    return Replay(t=log.t.copy(), F_hat=F, tau_hat=tau)


def write_estimates(path: str | Path, rep: Replay) -> None:
    """OUT.csv: t, F_x, F_y, F_z, tau_x, tau_y, tau_z for every input row."""
    write_csv_atomic(path, OUT_HEADER, np.column_stack([rep.t, rep.F_hat, rep.tau_hat]))
