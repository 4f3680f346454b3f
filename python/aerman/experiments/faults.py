"""Faults in the MuJoCo closed loop: the world differs from the
controller's model, and the sensors are worse than perfect.

Each fault is flown on the hover experiment's arm motion (period 1, then
period 2) with compensation off, eq21 and exact, the same synthesised gains
and the controller's nominal model; the plant (MuJoCo) carries the fault.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import trajectories as tr
from ..model import Model
from .common import write_table
from .hover import NOISE, SETTLE, VARIANTS, fly

#: The hover variants plus the exact form with the unmodelled wrench also
#: rejected (the estimator's bias states; a disturbance observer beyond the paper).
VARIANTS_FAULTS = [(v, c, e, False) for v, c, e in VARIANTS] + [("exact+dob", True, True, True)]


class TimeScaled:
    """``traj`` played ``factor`` times faster: q(t) = q₀(factor·t)."""

    def __init__(self, traj: Any, factor: float):
        self.traj, self.factor = traj, float(factor)
        self.duration = traj.duration / self.factor
        self.n_joints = traj.n_joints

    def __call__(self, t: Any) -> tuple[Any, Any, Any]:
        q, qd, qdd = self.traj(self.factor * np.asarray(t, float))
        return q, qd * self.factor, qdd * self.factor**2


def with_payload(model: Model, mass: float) -> Model:
    """A point mass at the end of the arm (the origin of the last DH frame),
    lumped into the last link by the parallel-axis theorem."""
    d = model.to_dict()
    lk = d["arm"]["links"][-1]
    m, c, inertia = lk["mass"], np.array(lk["com"]), np.array(lk["inertia"])
    mt = m + mass
    c_new = m * c / mt  # the payload sits at the frame origin (0, 0, 0)

    def shift(mm: float, r: np.ndarray) -> np.ndarray:
        return np.asarray(mm * (r @ r * np.eye(3) - np.outer(r, r)), dtype=float)

    lk["inertia"] = (inertia + shift(m, c - c_new) + shift(mass, -c_new)).tolist()
    lk["mass"], lk["com"] = mt, c_new.tolist()
    return Model(d, source=f"{model.source} + payload {mass:g} kg")


def with_link_masses(model: Model, factor: float) -> Model:
    """Every link's mass (and inertia, same shape) scaled by ``factor``."""
    d = model.to_dict()
    for lk in d["arm"]["links"]:
        lk["mass"] *= factor
        lk["inertia"] = (np.array(lk["inertia"]) * factor).tolist()
    return Model(d, source=f"{model.source} x{factor:g} link masses")


@dataclass
class Fault:
    """A fault of the plant (the controller keeps the nominal model)."""

    name: str
    plant_model: Callable[[Model], Model] | None = None
    noise: bool = False
    latency_steps: int = 0
    rotor_thrust_scale: tuple[float, ...] | None = None
    speed: float = 1.0


FAULTS = [
    Fault("none"),
    Fault("payload 0.1 kg", lambda m: with_payload(m, 0.1)),
    Fault("payload 0.2 kg", lambda m: with_payload(m, 0.2)),
    Fault("payload 0.3 kg", lambda m: with_payload(m, 0.3)),
    Fault("link masses +20 %", lambda m: with_link_masses(m, 1.2)),
    Fault("link masses -20 %", lambda m: with_link_masses(m, 0.8)),
    Fault("noise + 5 ms latency", noise=True, latency_steps=5),
    Fault("rotor 1 at 70 % thrust", rotor_thrust_scale=(0.7, 1, 1, 1, 1, 1)),
    Fault("arm twice as fast", speed=2.0),
]


def run(
    model: Model,
    out: Path,
    duration: float = 15.0,
    progress: bool = True,
    gains: Any = None,
    faults: list[Fault] = FAULTS,
) -> tuple[list[str], list[list[Any]]]:
    """Fly every fault with every variant; write ``faults.md`` / ``faults.csv``."""
    from ..synthesis import synthesize

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if gains is None:
        gains = synthesize(model)
    header = [
        "fault",
        "variant",
        "completed",
        "max|e_p| (m)",
        "mean|e_x| (m)",
        "mean|e_y| (m)",
        "mean|e_z| (m)",
        "saturation (s)",
        "x ratio vs off",
        "y ratio vs off",
    ]
    rows = []
    for f in faults:
        base = tr.hover_experiment(period1=duration, period2=duration)
        traj = TimeScaled(base, f.speed) if f.speed != 1.0 else base
        plant_model = f.plant_model(model) if f.plant_model else None
        off = None
        for variant, comp, exact, dob in VARIANTS_FAULTS:
            r = fly(
                model,
                gains.K,
                traj,
                0,
                f"{f.name}: {variant}",
                comp,
                exact,
                NOISE() if f.noise else None,
                progress=progress,
                plant_model=plant_model,
                latency_steps=f.latency_steps,
                rotor_thrust_scale=f.rotor_thrust_scale,
                reject_unmodelled=dob,
            )
            s = r.stats
            if variant == "off":
                off = s
            assert off is not None  # "off" is the first variant
            rows.append(
                [
                    f.name,
                    variant,
                    s["completed"],
                    s["max_abs_position"],
                    s["mean_abs_x"],
                    s["mean_abs_y"],
                    s["mean_abs_z"],
                    s["saturation_s"],
                    s["mean_abs_x"] / off["mean_abs_x"],
                    s["mean_abs_y"] / off["mean_abs_y"],
                ]
            )
    write_table(
        out / "faults",
        header,
        rows,
        title=f"Faults in the MuJoCo closed loop ({2 * duration:g} s: hover period 1 then 2)",
        note=(
            f"Statistics after the first {SETTLE:g} s. The controller keeps the nominal "
            "model; the plant carries the fault. 'completed': the flight ran to the end "
            "without leaving a 1 km box or producing non-finite states."
        ),
    )
    return header, rows
