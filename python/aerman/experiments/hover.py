"""Experiment 2 of the paper (Section IV-C, Fig. 9-12): hovering while the arm
moves, without and with disturbance compensation, in a MuJoCo closed loop at
1 kHz with the project's controller (``aerman.Controller``) and synthesised
gains (``aerman.synthesize``).

Period 1: q1 held at π/3, q2 swings between −π/3 and π/3 with period 2 s.
Period 2: q1 swings between −π/4 and π/4 with period 3 s, q2 as in period 1.
Each period is flown from the same start three times with the same gains:
compensation off, on with eq21, on with the exact form.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .. import trajectories as tr
from ..logio import write_csv_atomic
from ..sim import Delay, Plant, PlantState, SensorNoise
from ..sim._checks import FloatArray
from .common import progress as progress_bar
from .common import pyplot, save_figure, write_table

DT = 0.001
SETTLE = 2.0  # s skipped before statistics (the arm's motion is blended in over 1 s)
#: (name, compensate, exact): every variant names the disturbance form explicitly.
VARIANTS = (("off", False, False), ("eq21", True, False), ("exact", True, True))
OUTPUTS = ("x", "y", "z", "yaw")
#: The sensors of ``--noise`` (one profile, :mod:`aerman.sim.sensors`).
NOISE = SensorNoise.hover_experiment


def estimator_noise(noise: SensorNoise | None) -> dict[str, Any]:
    """Estimator noise parameters matching the plant's sensors (defaults if clean)."""
    if noise is None:
        return {}
    return dict(
        gyro=max(noise.gyro, 1e-4),
        accel=max(noise.accelerometer, 1e-3),
        position=max(noise.position, 1e-4),
        velocity=max(noise.velocity, 1e-3),
        encoder=max(noise.encoder, 1e-5),
        joint_rate=max(noise.joint_rate, 1e-4),
    )


@dataclass
class Run:
    """One flight: time (s), truth errors (NED m, rad), estimates, statistics."""

    period: int
    variant: str
    t: FloatArray
    position: FloatArray  # truth, NED (set point at 0)
    euler: FloatArray  # truth
    euler_d: FloatArray
    saturated: np.ndarray[Any, np.dtype[np.bool_]]  # bool per step
    F_hat: FloatArray
    tau_hat: FloatArray
    tau_true: FloatArray
    stats: dict[str, Any] = field(default_factory=dict)


def fly(
    model: Any,
    K: Any,
    traj: Any,
    period: int,
    variant: str,
    compensate: bool,
    exact: bool,
    noise: SensorNoise | None = None,
    seed: int = 0,
    progress: bool = True,
    setpoint: Any = (0.0, 0.0, 0.0),
    plant_model: Any = None,
    latency_steps: int = 0,
    rotor_thrust_scale: Any = None,
    reject_unmodelled: bool = False,
) -> Run:
    """One closed-loop flight of ``traj``; ``plant_model`` (default ``model``)
    is what MuJoCo simulates, so a fault can make it differ from the
    controller's model; ``latency_steps`` delays the measurements;
    ``rotor_thrust_scale`` (6,) scales the plant's rotor thrust coefficients."""
    plant = Plant(plant_model or model, dt=DT, noise=noise, seed=seed)
    if rotor_thrust_scale is not None:
        plant.set_rotor_thrust_scale(rotor_thrust_scale)
    state = plant.reset(reference=traj)
    ctrl = _core.Controller(
        model,
        K,
        dt=DT,
        compensate=compensate,
        exact=exact,
        reject_unmodelled=reject_unmodelled,
        **estimator_noise(noise),
    )
    sp = np.asarray(setpoint, float)
    n = round(traj.duration / DT)
    t = np.empty(n)
    pos = np.empty((n, 3))
    eul = np.empty((n, 3))
    eul_d = np.empty((n, 3))
    sat = np.zeros(n, bool)
    F_hat = np.empty((n, 3))
    tau_hat = np.empty((n, 3))
    tau_true = np.empty((n, 3))
    delay = Delay[PlantState](latency_steps, state)  # step k measures the state of k - latency
    bar = progress_bar(n, f"period {period}, {variant}", progress)
    for k in range(n):
        s = delay(state)
        w = ctrl.step(**s.controller_inputs(), setpoint_position=sp, setpoint_yaw=0.0)
        last = ctrl.last
        assert last is not None  # set by every step
        t[k] = state.t
        pos[k] = state.truth.position - sp
        eul[k] = state.truth.euler
        eul_d[k] = last.euler_d
        sat[k] = last.saturated or state.truth.saturated
        F_hat[k], tau_hat[k] = last.F_dis_hat, last.tau_dis_hat
        tau_true[k] = state.truth.tau_dis
        state = plant.step(w)
        if (
            not np.all(np.isfinite(state.truth.position))
            or np.abs(state.truth.position).max() > 1e3
        ):
            t, pos, eul, eul_d = t[: k + 1], pos[: k + 1], eul[: k + 1], eul_d[: k + 1]
            sat, F_hat, tau_hat, tau_true = (
                sat[: k + 1],
                F_hat[: k + 1],
                tau_hat[: k + 1],
                tau_true[: k + 1],
            )
            break
        bar.update(1)
    bar.close()
    run = Run(period, variant, t, pos, eul, eul_d, sat, F_hat, tau_hat, tau_true)
    run.stats = statistics(run, traj.duration)
    return run


def statistics(run: Run, duration: float) -> dict[str, Any]:
    """Mean and variance of |error| per output after ``SETTLE``, max position error,
    saturated time (s), and whether the flight ran to ``duration``."""
    keep = run.t >= SETTLE
    err = np.column_stack([run.position, _wrap(run.euler[:, 2])])[keep]
    a = np.abs(err)
    out: dict[str, Any] = {"completed": bool(run.t[-1] >= duration - 2 * DT)}
    for i, name in enumerate(OUTPUTS):
        out[f"mean_abs_{name}"] = float(a[:, i].mean())
        out[f"var_abs_{name}"] = float(a[:, i].var())
    out["max_abs_position"] = float(np.linalg.norm(run.position[keep], axis=1).max())
    out["saturation_s"] = float(run.saturated.sum() * DT)
    return out


def _wrap(a: FloatArray) -> FloatArray:
    out: FloatArray = (a + np.pi) % (2 * np.pi) - np.pi
    return out


def summary_rows(runs: list[Run]) -> tuple[list[str], list[list[Any]]]:
    """The table of every run: statistics and the x/y ratios against "off"."""
    header = ["period", "variant"]
    header += [f"mean|e_{o}|" for o in OUTPUTS] + [f"var|e_{o}|" for o in OUTPUTS]
    header += ["max|e_p| (m)", "saturation (s)", "x ratio vs off", "y ratio vs off"]
    base = {r.period: r for r in runs if r.variant == "off"}
    rows = []
    for r in runs:
        s, b = r.stats, base[r.period].stats
        row: list[Any] = [r.period, r.variant]
        row += [s[f"mean_abs_{o}"] for o in OUTPUTS] + [s[f"var_abs_{o}"] for o in OUTPUTS]
        row += [
            s["max_abs_position"],
            s["saturation_s"],
            s["mean_abs_x"] / b["mean_abs_x"],
            s["mean_abs_y"] / b["mean_abs_y"],
        ]
        rows.append(row)
    return header, rows


def figures(runs: list[Run], out: Path, tag: str) -> None:
    """Fig. 9 (position error), 10 (attitude error), 11-12 (statistics per period)."""
    plt = pyplot()
    periods = sorted({r.period for r in runs})
    colors = {"off": "C3", "eq21": "C1", "exact": "C0"}
    for fig_no, what, labels in (
        (9, "position", ("e_x (m)", "e_y (m)", "e_z (m)")),
        (10, "attitude", ("e_φ (rad)", "e_θ (rad)", "e_ψ (rad)")),
    ):
        fig, axes = plt.subplots(
            3, len(periods), figsize=(6 * len(periods), 7), sharex="col", squeeze=False
        )
        for c, p in enumerate(periods):
            for r in (r for r in runs if r.period == p):
                data = r.position if what == "position" else r.euler - r.euler_d
                if what == "attitude":
                    data = data.copy()
                    data[:, 2] = _wrap(data[:, 2])
                for i in range(3):
                    axes[i][c].plot(
                        r.t, data[:, i], color=colors[r.variant], lw=0.8, label=r.variant
                    )
            axes[0][c].set_title(f"period {p}")
            axes[-1][c].set_xlabel("t (s)")
            for i in range(3):
                axes[i][c].set_ylabel(labels[i])
                axes[i][c].grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"Fig. {fig_no}: {what} error, without and with compensation ({tag})")
        fig.tight_layout()
        save_figure(fig, out / f"fig{fig_no}_{what}_error.png")
        plt.close(fig)
    for fig_no, p in zip((11, 12), periods, strict=False):
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        sel = [r for r in runs if r.period == p]
        x = np.arange(len(OUTPUTS))
        wdt = 0.8 / len(sel)
        for j, r in enumerate(sel):
            for ax, kind in zip(axes, ("mean", "var"), strict=False):
                vals = [r.stats[f"{kind}_abs_{o}"] for o in OUTPUTS]
                ax.bar(x + j * wdt, vals, wdt, color=colors[r.variant], label=r.variant)
        for ax, kind in zip(axes, ("mean", "variance"), strict=False):
            ax.set_xticks(x + wdt * (len(sel) - 1) / 2, ["x (m)", "y (m)", "z (m)", "ψ (rad)"])
            ax.set_yscale("log")
            ax.set_title(f"{kind} of absolute error")
            ax.grid(alpha=0.3, axis="y")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Fig. {fig_no}: period {p} ({tag})")
        fig.tight_layout()
        save_figure(fig, out / f"fig{fig_no}_period{p}_stats.png")
        plt.close(fig)


def run(
    model: Any,
    out: Path,
    duration: float = 30.0,
    noise: bool = False,
    progress: bool = True,
    gains: Any = None,
) -> tuple[list[str], list[list[Any]]]:
    """Fly both periods with every variant; write gains, table and Fig. 9-12."""
    from ..synthesis import synthesize

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if gains is None:
        gains = synthesize(model)
    gains.save(out / "gains.toml")
    sensors = NOISE() if noise else None
    tag = "noisy sensors" if noise else "perfect sensing"
    runs = []
    for period, make in ((1, tr.hover_period1), (2, tr.hover_period2)):
        traj = make(duration=duration, n_joints=model.n_links)
        for variant, comp, exact in VARIANTS:
            runs.append(
                fly(model, gains.K, traj, period, variant, comp, exact, sensors, progress=progress)
            )
    header, rows = summary_rows(runs)
    stem = "hover_noisy" if noise else "hover"
    write_table(
        out / stem,
        header,
        rows,
        title=f"Hover experiment ({tag}), {duration:g} s per period",
        note=(
            f"Absolute errors after the first {SETTLE:g} s; set point at the origin, yaw 0. "
            f"Gains: γ = {gains.gamma:.4g}, λ = {gains.lam:.4g}, max|K| = "
            f"{np.abs(gains.K).max():.4g}. Ratios are mean|e| with / without compensation."
        ),
    )
    figures(runs, out, tag)
    for r in runs:
        write_csv_atomic(
            out / f"hover_{'noisy_' if noise else ''}p{r.period}_{r.variant}.csv",
            [
                "t",
                "e_x",
                "e_y",
                "e_z",
                "roll",
                "pitch",
                "yaw",
                "roll_d",
                "pitch_d",
                "yaw_d",
                "saturated",
            ],
            np.column_stack([r.t, r.position, r.euler, r.euler_d, r.saturated]),
        )
    return header, rows
