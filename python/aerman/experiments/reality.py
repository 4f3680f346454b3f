"""The hover experiment in the realistic plant (docs/reality.md).

Both periods of the hover experiment (:mod:`.hover`) flown by aerman with
compensation off / eq21 / exact (integral action on in all three, the
controller's default) and by the PX4-style baseline (:mod:`aerman.baseline`),
in a plant that is not the controller's model: lagged rotors, a perturbed
vehicle (:func:`aerman.sim.perturb`), measurement latency the controller is
not told about, biased sensors (``SensorNoise.realistic``) and rotor drag.
One factor at a time is swept around a default case (:func:`cases`). Flights
run on two worker processes; the table and the figure are written atomically.
Over 400 lines because the cases, the two flight loops (aerman, baseline),
the table and the figure are one experiment's definition, read together.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .common import map_jobs, pyplot, save_figure, write_table

DT = 0.001  # s, control period (the hover experiment's)
SETTLE = 2.0  # s skipped before the means, as the hover experiment
LATE = 5.0  # s: "max |e_p| after the first 5 s"
LOST = 0.5  # m: |p − p_d| beyond this anywhere is a lost vehicle
NOISE_SEED = 1  # the plant's noise generator, the same in every case
ROTOR_DRAG = 0.01  # s/m, linear rotor drag in every case (docs/plant.md#rotor-drag)
CONTROLLERS = ("off", "eq21", "exact", "baseline")
#: aerman variants: (compensate, exact); integral action stays at its default (on).
AERMAN = {"off": (False, False), "eq21": (True, False), "exact": (True, True)}


@dataclass(frozen=True)
class Case:
    """One plant configuration: rotor time constants of the truth and of the
    controller's model (s), the perturbation size (fraction; CoM offsets
    ``size / 0.1 × 5 mm``) and its seed, extra latency of every measurement
    (control steps, not told to the controller), sensor biases on or off."""

    name: str
    factor: str
    tau_truth: float = 0.05
    tau_model: float = 0.05
    size: float = 0.1
    seed: int = 1
    latency_steps: int = 5
    bias: bool = True


DEFAULT = Case("default", "default")


def cases(quick: bool = False) -> list[Case]:
    """The default case and one-factor-at-a-time sweeps around it (``quick``: fewer)."""
    d = DEFAULT
    taus = (0.0, 0.02, 0.08) if quick else (0.0, 0.02, 0.04, 0.06, 0.08)
    out = [d]
    out += [
        replace(d, name=f"tau {t * 1e3:g} ms", factor="rotor", tau_truth=t, tau_model=t)
        for t in taus
    ]
    out.append(replace(d, name="truth 80 ms, model 50 ms", factor="rotor", tau_truth=0.08))
    draws: list[tuple[float, int]] = [(0.0, 0), (0.2, 1)]
    if not quick:
        draws = [(0.0, 0), (0.1, 2), (0.1, 3), (0.2, 1), (0.2, 2), (0.2, 3)]
    for size, seed in draws:
        label = "no parameter error" if size == 0 else f"±{size * 100:g} % draw {seed}"
        out.append(replace(d, name=label, factor="parameters", size=size, seed=seed))
    for lat in (0, 10):
        out.append(replace(d, name=f"latency {lat} ms", factor="latency", latency_steps=lat))
    out.append(replace(d, name="bias off", factor="bias", bias=False))
    return out


def nominal_model(base: Any, tau: float) -> Any:
    """``base`` with ``rotors.time_constant = tau`` (s)."""
    from ..model import Model

    data = base.to_dict()
    data["rotors"]["time_constant"] = float(tau)
    return Model(data)


def truth_model(base: Any, case: Case) -> Any:
    """The plant's model: ``base`` with the truth's time constant, perturbed."""
    from ..sim import perturb

    m = nominal_model(base, case.tau_truth)
    if case.size == 0.0:
        return m
    s = case.size
    return perturb(m, case.seed, mass=s, com=0.05 * s, inertia=s, rotor=s)


def sensors(case: Case) -> Any:
    """The realistic sensor profile, with or without biases."""
    from ..sim import SensorNoise

    return SensorNoise.realistic(dt=DT, bias=case.bias)


def estimator_noise(noise: Any) -> dict[str, Any]:
    """Estimator noise for ``noise``; encoder quantisation counts as uniform
    noise of standard deviation ``Δ / √12``."""
    from .hover import estimator_noise as hover_noise

    kw = hover_noise(noise)
    if noise.encoder_counts:
        kw["encoder"] = max(kw["encoder"], 2 * math.pi / noise.encoder_counts / math.sqrt(12))
    return kw


@dataclass(frozen=True)
class Job:
    """One flight, picklable for a worker process."""

    case: Case
    controller: str
    period: int
    duration: float
    base: dict[str, Any]  # the base model's tables (``Model.to_dict``)
    K: Any  # aerman's gains for the case's model (None for the baseline)


def _errors(t: Any, err: Any, yaw: Any, sat: Any, duration: float) -> dict[str, Any]:
    """Statistics of one flight (truth errors, NED m, yaw rad)."""
    n_full = round(duration / DT)
    norm = np.linalg.norm(err, axis=1)
    airborne = len(t) == n_full and bool(np.all(norm < LOST))
    keep = t >= SETTLE
    if not keep.any():
        keep = np.ones_like(t, dtype=bool)
    late = t >= LATE
    a = np.abs(err[keep])
    wrapped = np.abs((yaw[keep] + math.pi) % (2 * math.pi) - math.pi)
    return {
        "airborne": airborne,
        "lost_at_s": math.nan if airborne else float(t[-1]),
        "max_abs_position": float(norm.max()),
        "max_abs_position_after_5s": float(norm[late].max()) if late.any() else math.nan,
        "mean_abs_x": float(a[:, 0].mean()),
        "mean_abs_y": float(a[:, 1].mean()),
        "mean_abs_z": float(a[:, 2].mean()),
        "mean_abs_yaw": float(wrapped.mean()),
        "saturation_s": float(np.sum(sat) * DT),
    }


def fly(job: Job) -> dict[str, Any]:
    """Fly one job; the statistics of :func:`_errors`. Stops once lost."""
    from .. import trajectories as tr
    from ..model import Model

    case = job.case
    base = Model(job.base)
    nominal = nominal_model(base, case.tau_model)
    truth = truth_model(base, case)
    noise = sensors(case)
    if job.controller == "baseline":
        return _fly_baseline(job, nominal, truth, noise)
    from .. import _core
    from ..sim import Delay, Plant, PlantState

    traj = (tr.hover_period1 if job.period == 1 else tr.hover_period2)(duration=job.duration)
    plant = Plant(truth, dt=DT, noise=noise, seed=NOISE_SEED, rotor_drag=ROTOR_DRAG)
    state = plant.reset(reference=traj)
    comp, exact = AERMAN[job.controller]
    ctrl = _core.Controller(
        nominal, job.K, dt=DT, compensate=comp, exact=exact, **estimator_noise(noise)
    )
    n = round(job.duration / DT)
    t, err, yaw = np.empty(n), np.empty((n, 3)), np.empty(n)
    sat = np.zeros(n, dtype=bool)
    delay = Delay[PlantState](case.latency_steps, state)
    sp = np.zeros(3)
    k_done = n
    for k in range(n):
        s = delay(state)
        w = ctrl.step(**s.controller_inputs(), setpoint_position=sp, setpoint_yaw=0.0)
        last = ctrl.last
        assert last is not None  # set by every step
        t[k], err[k], yaw[k] = state.t, state.truth.position, state.truth.euler[2]
        sat[k] = last.saturated or state.truth.saturated
        if not np.all(np.isfinite(err[k])) or float(np.linalg.norm(err[k])) >= LOST:
            k_done = k + 1
            break
        state = plant.step(w)
    return _errors(t[:k_done], err[:k_done], yaw[:k_done], sat[:k_done], job.duration)


def baseline_gains(nominal: Any) -> Any:
    """The baseline's gains in every case: the published set searched in this
    experiment's default case (docs/baseline.md, ``realistic``). The
    lag-free plant's ``tuned`` set is not used at τ = 0: it was searched
    without the latency and the biases every case here has (it is lost
    there in 3.2–3.3 s)."""
    from ..baseline import published_gains

    return published_gains(nominal, "realistic")


def _fly_baseline(job: Job, nominal: Any, truth: Any, noise: Any) -> dict[str, Any]:
    from ..baseline import fly_hover

    r = fly_hover(
        nominal,
        baseline_gains(nominal),
        period=job.period,
        duration=job.duration,
        noise=noise,
        seed=NOISE_SEED,
        plant_model=truth,
        latency_steps=job.case.latency_steps,
        plant_options={"rotor_drag": ROTOR_DRAG},
    )
    return _errors(r.t, r.error, r.yaw, r.saturated, job.duration)


HEADER = [
    "case",
    "factor",
    "tau truth (ms)",
    "tau model (ms)",
    "parameter error",
    "draw",
    "latency (ms)",
    "bias",
    "period",
    "controller",
    "airborne",
    "lost at (s)",
    "max|e_p| (m)",
    "max|e_p| after 5 s (m)",
    "mean|e_x| (m)",
    "mean|e_y| (m)",
    "mean|e_z| (m)",
    "mean|e_yaw| (rad)",
    "saturation (s)",
    "xy vs off",
    "xy vs baseline",
]


def rows(results: Sequence[tuple[Job, dict[str, Any]]]) -> list[list[Any]]:
    """One row per case × period × controller; "xy vs …" is mean |e_x| + |e_y|
    divided by the same of "off" / "baseline" in the same case and period."""
    xy = {
        (j.case.name, j.period, j.controller): s["mean_abs_x"] + s["mean_abs_y"] for j, s in results
    }
    out = []
    for j, s in results:
        c = j.case
        mine = xy[(c.name, j.period, j.controller)]
        out.append(
            [
                c.name,
                c.factor,
                c.tau_truth * 1e3,
                c.tau_model * 1e3,
                f"±{c.size * 100:g} %",
                c.seed if c.size else "-",
                c.latency_steps * DT * 1e3,
                "on" if c.bias else "off",
                j.period,
                j.controller,
                "yes" if s["airborne"] else "no",
                s["lost_at_s"],
                s["max_abs_position"],
                s["max_abs_position_after_5s"],
                s["mean_abs_x"],
                s["mean_abs_y"],
                s["mean_abs_z"],
                s["mean_abs_yaw"],
                s["saturation_s"],
                mine / xy[(c.name, j.period, "off")],
                mine / xy[(c.name, j.period, "baseline")],
            ]
        )
    return out


def figure(results: Sequence[tuple[Job, dict[str, Any]]], path: Path) -> None:
    """Mean |e_x| + |e_y| versus the rotor time constant (model = truth), per
    controller and period; a lost flight is drawn as an open marker."""
    plt = pyplot()
    periods = sorted({j.period for j, _ in results})
    fig, axes = plt.subplots(1, len(periods), figsize=(6 * len(periods), 4), squeeze=False)
    colors = {"off": "C3", "eq21": "C1", "exact": "C0", "baseline": "C2"}
    for ax, p in zip(axes[0], periods, strict=False):
        for name in CONTROLLERS:
            pts = sorted(
                (j.case.tau_truth * 1e3, s["mean_abs_x"] + s["mean_abs_y"], s["airborne"])
                for j, s in results
                if j.period == p
                and j.controller == name
                and j.case.factor in ("rotor", "default")
                and j.case.tau_truth == j.case.tau_model
            )
            if not pts:
                continue
            x = [q[0] for q in pts]
            y = [q[1] for q in pts]
            ax.plot(x, y, "-", color=colors[name], lw=1, label=name)
            for xi, yi, ok in pts:
                ax.plot(xi, yi, "o", color=colors[name], mfc=colors[name] if ok else "none", ms=5)
        ax.set_yscale("log")
        ax.set_xlabel("rotor time constant τ (ms), model = truth")
        ax.set_ylabel("mean |e_x| + |e_y| (m)")
        ax.set_title(f"period {p} (open marker: lost)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run(
    base: Any,
    out: Path,
    quick: bool = False,
    duration: float | None = None,
    workers: int = 2,
    progress: bool = True,
    case_list: Sequence[Case] | None = None,
) -> tuple[list[str], list[list[Any]]]:
    """Fly every case of :func:`cases` (or ``case_list``) × period × controller;
    write ``reality.md``/``.csv`` and ``reality_tau.png`` in ``out``.
    ``duration`` per period, default 30 s (8 s with ``quick``)."""
    from ..synthesis import SynthesisError, synthesize

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dur = float(duration if duration is not None else (8.0 if quick else 30.0))
    todo = list(case_list if case_list is not None else cases(quick))
    gains: dict[float, Any] = {}
    for tau in sorted({c.tau_model for c in todo}):
        try:
            gains[tau] = synthesize(nominal_model(base, tau)).K
        except SynthesisError as e:
            raise SynthesisError(f"rotors.time_constant = {tau} s: {e}") from e
    data = base.to_dict()
    jobs = [
        Job(c, name, p, dur, data, None if name == "baseline" else gains[c.tau_model])
        for c in todo
        for p in (1, 2)
        for name in CONTROLLERS
    ]
    results = map_jobs(fly, jobs, workers, "reality flights", progress)
    done = list(zip(jobs, results, strict=True))
    table = rows(done)
    write_table(
        out / "reality",
        HEADER,
        table,
        title=f"Hover in the realistic plant, {dur:g} s per period",
        note=(
            f"Plant: truth model (rotor lag, perturbed by aerman.sim.perturb), "
            f"SensorNoise.realistic(), rotor drag {ROTOR_DRAG:g} s/m, extra latency on every "
            f"measurement not told to the controller. Means after the first {SETTLE:g} s; "
            f"airborne = |p − p_d| < {LOST:g} m throughout. aerman: the controller's "
            "defaults for the model (integral action on; with lagged rotors also on roll "
            "and pitch, and the unmodelled-wrench observer, docs/reality.md#default); "
            "baseline: docs/baseline.md's 'realistic' set in every case."
        ),
    )
    figure(done, out / "reality_tau.png")
    return HEADER, table


def summary(header: Sequence[str], table: Sequence[Sequence[Any]]) -> str:
    """A short plain-text summary of the table (one line per row)."""
    col = {h: i for i, h in enumerate(header)}
    lines = [
        f"{'case':<26} {'p':>1} {'controller':<9} {'air':<4} {'max|e_p|':>9} "
        f"{'late max':>9} {'mean|ex|':>9} {'mean|ey|':>9} {'mean|ez|':>9} {'sat(s)':>7}"
    ]
    for r in table:
        lines.append(
            f"{r[col['case']]!s:<26} {r[col['period']]!s:>1} {r[col['controller']]!s:<9} "
            f"{r[col['airborne']]!s:<4} {r[col['max|e_p| (m)']]:9.4f} "
            f"{r[col['max|e_p| after 5 s (m)']]:9.4f} {r[col['mean|e_x| (m)']]:9.2e} "
            f"{r[col['mean|e_y| (m)']]:9.2e} {r[col['mean|e_z| (m)']]:9.2e} "
            f"{r[col['saturation (s)']]:7.3f}"
        )
    return "\n".join(lines)
