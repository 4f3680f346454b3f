"""Experiment 1 of the paper (Section IV-B, Table 1, Fig. 5): the torque
disturbance of the moving arm, estimated and "measured", in MuJoCo.

The UAV hovers under a simple PID (``aerman.sim.HoverController``, not the
project's controller) while the arm follows the experiment-1 trajectory. The
"measured" disturbance is MuJoCo's own: ``τ_dis = I_b ω̇ + ω × I_b ω − τ_rotors``
from the body's accelerations at the logged instant (the plant checks it
against the mount sensor moved to O). The log is replayed through
``aerman.DisturbanceEstimator`` with eq21 and with the exact form.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import trajectories as tr
from ..estimate import Replay, replay
from ..logio import FlightLog, log_header, write_csv_atomic
from ..metrics import axis_table
from ..sim import HoverController, Plant, SensorNoise
from .common import progress as progress_bar
from .common import pyplot, save_figure, write_table

DT = 0.001
SKIP = 0.5
SWITCH = 25.0  # s: when joint 2 starts to swing (at half a run of SWITCH s or less)
#: The sensors of ``--noise`` (one profile, :mod:`aerman.sim.sensors`).
NOISE = SensorNoise.estimator_experiment


def simulate(
    model: Any,
    traj: Any,
    noise: SensorNoise | None = None,
    seed: int = 0,
    progress: bool = True,
    label: str = "simulate",
    plant_model: Any = None,
) -> FlightLog:
    """Fly ``traj`` in MuJoCo under the hover PID; return the flight log.
    ``plant_model`` (default ``model``) is what MuJoCo simulates; the hover
    PID keeps ``model``."""
    plant = Plant(model if plant_model is None else plant_model, dt=DT, noise=noise, seed=seed)
    state = plant.reset(reference=traj)
    hold = HoverController(model, dt=DT)
    n = round(traj.duration / DT) + 1
    nj = model.n_links
    cols = {k: np.empty((n, 3)) for k in ("p", "v", "e", "w", "f", "tau", "F")}
    q = np.empty((n, nj))
    qd = np.empty((n, nj))
    qdd = np.empty((n, nj))
    rotors = np.empty((n, model.n_rotors))
    t = np.empty(n)
    bar = progress_bar(n, label, progress)
    for k in range(n):
        tr_ = state.truth
        t[k] = state.t
        cols["p"][k], cols["v"][k], cols["e"][k] = state.position, state.velocity, state.euler
        cols["w"][k], cols["f"][k] = state.body_rate, state.specific_force
        q[k], qd[k], qdd[k] = state.q, state.qd, state.qdd_ref
        rotors[k] = tr_.rotor_speeds
        cols["tau"][k], cols["F"][k] = tr_.tau_dis, tr_.F_dis
        if k + 1 < n:
            state = plant.step(hold(state))
        bar.update(1)
    bar.close()
    return FlightLog(
        path="<simulated>",
        t=t,
        position=cols["p"],
        velocity=cols["v"],
        euler=cols["e"],
        body_rate=cols["w"],
        q=q,
        qd=qd,
        qdd=qdd,
        specific_force=cols["f"],
        rotor_speeds=rotors,
        tau_measured=cols["tau"],
        F_measured=cols["F"],
    )


def write_log(path: Path, log: FlightLog) -> None:
    """The log in the ``aerman estimate`` format."""
    n = log.q.shape[1]
    data = np.column_stack(
        [
            log.t,
            log.position,
            log.velocity,
            log.euler,
            log.body_rate,
            log.q,
            log.qd,
            column(log.qdd, "qdd"),
            column(log.specific_force, "specific force"),
            column(log.rotor_speeds, "rotor speeds"),
            column(log.tau_measured, "measured tau_dis"),
            column(log.F_measured, "measured F_dis"),
        ]
    )
    n_rotors = column(log.rotor_speeds, "rotor speeds").shape[1]
    write_csv_atomic(path, log_header(n, n_rotors=n_rotors), data)


#: Parameter-error rows: the truth plant is ``perturb(model, seed, **DRAW_SIZES)``
#: (±10 % on masses, inertias and rotor coefficients, ±5 mm on CoMs) for each seed,
#: while the estimator keeps the nominal model.
DRAW_SEEDS = (1, 2, 3)
DRAW_SIZES = {"mass": 0.1, "com": 0.005, "inertia": 0.1, "rotor": 0.1}

#: Estimator variants: name -> (exact form, use planner q̈, use rotor speeds).
#: The shipped configuration is "exact" / "eq21" (all inputs); the others show
#: what the model-based pseudo-measurement and the planner's q̈ contribute.
VARIANTS = {
    "eq21": (False, True, True),
    "exact": (True, True, True),
    "exact, no rotor speeds": (True, True, False),
    "exact, no planner qdd": (True, False, True),
}


def column(x: np.ndarray | None, name: str) -> np.ndarray:
    """A log column a simulated log always has (``ValueError`` if it is missing)."""
    if x is None:
        raise ValueError(f"log: no {name} column (not a simulated log)")
    return x


@dataclass
class Case:
    """One simulated log and its estimator replays by variant name."""

    name: str
    log: FlightLog
    replays: dict[str, Replay]

    @property
    def eq21(self) -> Replay:
        return self.replays["eq21"]

    @property
    def exact(self) -> Replay:
        return self.replays["exact"]


def evaluate(name: str, model: Any, log: FlightLog, **noise: Any) -> Case:
    """Replay ``log`` through every estimator variant (each names ``exact``)."""
    reps = {
        v: replay(model, log, exact=ex, use_qdd=qdd, use_rotors=rot, **noise)
        for v, (ex, qdd, rot) in VARIANTS.items()
    }
    return Case(name, log, reps)


def table_rows(case: Case) -> list[list[Any]]:
    """Table 1 rows: per variant, quantity and axis, MAPD (docs/derivations.md#mapd),
    masked MAPD, NRMSE."""
    keep = case.log.t >= case.log.t[0] + SKIP
    rows: list[list[Any]] = []
    for form, rep in case.replays.items():
        for quantity, est, meas in (
            ("tau_dis", rep.tau_hat, column(case.log.tau_measured, "measured tau_dis")),
            ("F_dis", rep.F_hat, column(case.log.F_measured, "measured F_dis")),
        ):
            if quantity == "F_dis" and form == "eq21":
                continue  # F_dis (eq20) is the same in both forms
            for r in axis_table(est[keep], meas[keep]):
                rows.append(
                    [
                        case.name,
                        form,
                        quantity,
                        r["axis"],
                        r["mapd_pct"],
                        r["masked_mapd_pct"],
                        r["nrmse"],
                    ]
                )
    return rows


def figure5(case: Case, path: Path) -> None:
    """Fig. 5: measured and estimated τ_dis per axis."""
    plt = pyplot()
    measured = column(case.log.tau_measured, "measured tau_dis")
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    t = case.log.t
    for i, (ax, name) in enumerate(zip(axes, "XYZ", strict=False)):
        ax.plot(t, measured[:, i], "k", lw=1.2, label="measured (MuJoCo)")
        ax.plot(t, case.eq21.tau_hat[:, i], "C1", lw=0.8, label="estimated, eq21")
        ax.plot(t, case.exact.tau_hat[:, i], "C0--", lw=0.8, label="estimated, exact")
        ax.set_ylabel(f"τ_dis {name} (N m)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Fig. 5: measured and estimated torque disturbance ({case.name})")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run(
    model: Any,
    out: Path,
    duration: float = 50.0,
    fast_duration: float = 30.0,
    noise: bool = False,
    progress: bool = True,
    draws: tuple[int, ...] = DRAW_SEEDS,
) -> list[list[Any]]:
    """Run experiment 1 (and the fast multisine), write log, Table 1 and Fig. 5;
    then experiment 1 again in a perturbed plant per seed of ``draws``
    (:data:`DRAW_SIZES`; rows after the others, the estimator on the nominal model)."""
    from ..sim import perturb

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sensors = NOISE() if noise else None
    tag = "noisy" if noise else "clean"
    cases = []
    switch = SWITCH if duration > SWITCH else duration / 2
    traj = tr.experiment1(duration=duration, switch=switch)
    log = simulate(model, traj, sensors, progress=progress, label=f"experiment 1 ({tag})")
    write_log(out / "experiment1_log.csv", log)
    cases.append(evaluate(f"experiment1-{tag}", model, log))
    if fast_duration > 0:
        fast = tr.random_multisine(duration=fast_duration, n_joints=model.n_links, seed=1)
        flog = simulate(model, fast, sensors, progress=progress, label=f"fast multisine ({tag})")
        cases.append(evaluate(f"multisine-{tag}", model, flog))
    for seed in draws:
        truth = perturb(model, seed, **DRAW_SIZES)
        dlog = simulate(
            model,
            traj,
            sensors,
            progress=progress,
            label=f"experiment 1, draw {seed}",
            plant_model=truth,
        )
        cases.append(evaluate(f"experiment1-{tag}-draw{seed}", model, dlog))
    rows = [r for c in cases for r in table_rows(c)]
    header = ["case", "form", "quantity", "axis", "MAPD_pct", "masked_MAPD_pct", "NRMSE"]
    write_table(
        out / "table1",
        header,
        rows,
        title="Table 1: estimated vs measured disturbance",
        note=(
            "MAPD as the paper defines it; masked MAPD skips samples with |measured| "
            "< 10 % of the axis RMS; NRMSE = rms(error)/rms(measured); the first "
            f"{SKIP} s are skipped. Paper (hardware, eq21): MAPD 9.92 % (X), "
            "6.59 % (Y), 11.97 % (Z). Rows '-drawN': the plant is "
            "aerman.sim.perturb(model, N, mass=0.1, com=0.005, inertia=0.1, rotor=0.1), "
            "the estimator keeps the nominal model."
        ),
    )
    figure5(cases[0], out / "fig5_tau_dis.png")
    return rows
