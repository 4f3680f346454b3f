"""Grasping an unknown payload in flight (docs/grasp.md).

Hover at the origin with the arm still at q = 0; at ``T_GRASP`` = 5 s the
arm closes on a payload the controller's model does not have (the plant's
last link changes mass, CoM and inertia in one step, :meth:`Plant.grasp`),
then the arm moves as in period 2 of the hover experiment, blended in from
rest over 1 s.  One flight per payload and controller:

(a) ``off``: compensation off; (b) ``nominal``: compensation with the model
file's links; (c) ``identify``: compensation with online payload
identification (``identify_payload=True``); (d) ``oracle``: compensation
with the true payload from the grasp on (``Controller.set_payload``); and,
to show the difference, ``nominal+dob``: (b) with the disturbance
observer's bias states (``reject_unmodelled=True``), which lump the payload
into a bias, and the same observer added to (c) and (d).  All keep the
controller's defaults for integral action.  (c) and its host-loop twin use the
estimator's defaults and the model-error baseline over the first half of the
hover before the grasp (:func:`payload_options`).  Sensors: the hover
experiment's noise profile, or with ``realistic`` the default case of
docs/reality.md (its builders are reused; every controller there leaves the
ω̇_b terms to the attitude loop, the lagged plant's default).  Flights run on
two worker processes; every output is written atomically.  Over 400 lines
because the flight loop, the host identification loop, the
statistics, the targets and the outputs are one experiment's definition,
read together; the figures are in :mod:`.grasp_figures`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import trajectories as tr
from ..logio import write_csv_atomic
from .common import map_jobs, write_table

DT = 0.001  # s, control period
T_GRASP = 5.0  # s, the arm closes on the payload
IDENTIFY_BY = 10.0  # s after the grasp: the identification targets are checked then
NOISE_SEED = 1
LOST = 0.5  # m: |p − p_d| beyond this is a lost vehicle (as docs/reality.md)
#: (mass kg, CoM m in the last link's Σ_j) of the experiment.
PAYLOADS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.1, (0.05, 0.0, 0.0)),
    (0.2, (0.03, 0.02, 0.0)),
    (0.3, (0.04, -0.02, 0.01)),
)
#: name -> (compensate, identify_payload, oracle, reject_unmodelled)
CONTROLLERS: dict[str, tuple[bool, bool, bool, bool]] = {
    "off": (False, False, False, False),
    "nominal": (True, False, False, False),
    "identify": (True, True, False, False),
    "identify-host": (True, True, False, False),
    "oracle": (True, False, True, False),
    "nominal+dob": (True, False, False, True),
    "oracle+dob": (True, False, True, True),
    "identify-host+dob": (True, True, False, True),
}
#: The payload estimator's options of (c) and of the host loop, the same for both
#: (docs/grasp.md#flown): the core's defaults, with the model-error baseline over the
#: first ``BASELINE_FRACTION`` of the hover before the grasp
#: (docs/derivations.md#payload).
BASELINE_FRACTION = 0.5


def payload_options(t_grasp: float) -> dict[str, float]:
    """The estimator's options for a grasp at ``t_grasp`` s."""
    return {"baseline_time": BASELINE_FRACTION * t_grasp}


#: Identification by the host loop (:class:`HostIdentifier`) instead of the controller's own.
HOST = frozenset({"identify-host", "identify-host+dob"})
#: Targets (docs/grasp.md#targets).
MASS_TOL = 0.10  # relative
COM_TOL = 0.01  # m
VS_ORACLE = 1.5
VS_NOMINAL = 0.6


def payload_of(p: int | None) -> tuple[float, tuple[float, float, float]]:
    """(mass kg, CoM m) of payload index ``p``; None: no payload."""
    return PAYLOADS[p] if p is not None else (0.0, (0.0, 0.0, 0.0))


def trajectory(duration: float, t_grasp: float = T_GRASP) -> tr.JointTrajectory:
    """q = 0 until ``t_grasp``, then period 2 of the hover experiment
    (q1 = (π/4) sin(2π(t − t_g)/3), q2 = (π/3) sin(π(t − t_g))) blended in over 1 s."""
    q1 = tr.Blend(tr.Constant(0.0), tr.Sine(0.0, math.pi / 4, 3.0, t0=t_grasp), t_grasp, 1.0)
    q2 = tr.Blend(tr.Constant(0.0), tr.Sine(0.0, math.pi / 3, 2.0, t0=t_grasp), t_grasp, 1.0)
    return tr.JointTrajectory(
        [q1, q2],
        duration,
        "grasp",
        f"q = 0 until {t_grasp:g} s, then hover period 2 blended in over 1 s; {duration:g} s",
    )


@dataclass(frozen=True)
class Job:
    """One flight, picklable for a worker process."""

    payload: int | None  # index into PAYLOADS; None: no grasp
    controller: str
    duration: float
    realistic: bool
    base: dict[str, Any]  # the base model's tables
    K: Any
    t_grasp: float = T_GRASP  # s
    identify_by: float = IDENTIFY_BY  # s after the grasp: targets checked, window starts


@dataclass
class Flight:
    """One flight's time series (after the run) and statistics."""

    job: Job
    t: Any  # (N,) s
    error: Any  # (N, 3) truth position error, NED, m
    tau_residual: Any  # (N, 3) truth τ_dis − τ̂ used (Σ_B, N m)
    mass_hat: Any  # (N,) kg (NaN without identification)
    com_hat: Any  # (N, 3) m, Σ_j
    converged: Any  # (N,) bool
    stats: dict[str, Any]


def _plant_and_controller(job: Job) -> tuple[Any, Any, HostIdentifier | None, int]:
    """(plant, controller, the host identification loop or None, latency steps) of ``job``."""
    from .. import _core
    from ..model import Model
    from ..sim import Plant
    from .hover import NOISE, estimator_noise

    base = Model(job.base)
    comp, ident, _oracle, dob = CONTROLLERS[job.controller]
    if job.realistic:
        from . import reality

        case = reality.DEFAULT
        nominal = reality.nominal_model(base, case.tau_model)
        truth = reality.truth_model(base, case)
        noise = reality.sensors(case)
        kw = reality.estimator_noise(noise)
        plant = Plant(truth, dt=DT, noise=noise, seed=NOISE_SEED, rotor_drag=reality.ROTOR_DRAG)
        latency = case.latency_steps
    else:
        nominal = base
        noise = NOISE()
        kw = estimator_noise(noise)
        plant = Plant(base, dt=DT, noise=noise, seed=NOISE_SEED)
        latency = 0
    opts: dict[str, Any] = {"compensate": comp, "exact": True, "reject_unmodelled": dob}
    if job.realistic:
        # The lagged plant's default (docs/reality.md#tried): the late ω̇_b estimate is
        # left to the attitude loop; cancelling it loses the oracle at 0.3 kg.
        opts["compensate_angular_acceleration"] = False
    host = None
    if ident and job.controller not in HOST:
        ctrl = _core.Controller(
            nominal,
            job.K,
            dt=DT,
            identify_payload=True,
            payload=payload_options(job.t_grasp),
            **opts,
            **kw,
        )
        return plant, ctrl, host, latency
    if ident:
        est = _core.PayloadEstimator(
            nominal, dt=DT, baseline_time=payload_options(job.t_grasp)["baseline_time"]
        )
        host = HostIdentifier(est)
    return plant, _core.Controller(nominal, job.K, dt=DT, **opts, **kw), host, latency


class HostIdentifier:
    """(c) in the flight loop instead of ``identify_payload``: a
    :class:`aerman.PayloadEstimator` with the options of (c) (:func:`payload_options`)
    beside the controller, fed the same measurements and the controller's
    predicted delivered rotor speeds, restarted whenever its mass leaves
    [−0.5, 2] kg; every ``APPLY_EVERY`` steps a converged estimate with mass in
    [0, 2] kg and |c| <= 0.5 m is applied by ``Controller.set_payload``
    (docs/grasp.md#host)."""

    APPLY_EVERY = 10

    def __init__(self, est: Any):
        self.est, self.k, self.last, self.resets = est, 0, None, 0

    def __call__(self, ctrl: Any, inputs: Any, speeds: Any) -> bool:
        """One update; True when the estimate was refused (and the estimator restarted)."""
        self.last = e = self.est.update(**inputs, rotor_speeds=speeds)
        self.k += 1
        if not -0.5 <= e.mass <= 2.0:
            self.est.reset()
            self.resets += 1
            return True
        ok = e.mass >= 0.0 and float(np.linalg.norm(e.com)) <= 0.5
        if e.converged and ok and self.k % self.APPLY_EVERY == 0:
            ctrl.set_payload(e.mass, e.com)
        return False


def payload_estimate(ctrl: Any, host: HostIdentifier | None) -> tuple[float, Any, bool] | None:
    """The controller's (or the host loop's) payload estimate (mass kg, CoM m, converged)."""
    est = host.last if host is not None else getattr(ctrl, "payload_estimate", None)
    if est is not None:
        return float(est.mass), np.asarray(est.com, dtype=float), bool(est.converged)
    return None


def fly(job: Job) -> Flight:
    """Fly one job (stops once ``|p − p_d| >= LOST`` or the state is not finite)."""
    from ..sim import Delay, PlantState

    mass, com = payload_of(job.payload)
    plant, ctrl, host, latency = _plant_and_controller(job)
    oracle = CONTROLLERS[job.controller][2]
    state = plant.reset(reference=trajectory(job.duration, job.t_grasp))
    n = round(job.duration / DT)
    t, err, res = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
    m_hat, c_hat = np.full(n, np.nan), np.full((n, 3), np.nan)
    conv, sat, rej = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool)
    delay = Delay[PlantState](latency, state)
    sp = np.zeros(3)
    grasped = job.payload is None
    k_done = n
    for k in range(n):
        if not grasped and state.t >= job.t_grasp - 0.5 * DT:
            plant.grasp(mass, com)
            if oracle:
                ctrl.set_payload(mass, com)
            grasped = True
        s = delay(state)
        if host is not None and ctrl.last is not None:
            rej[k] = host(ctrl, s.controller_inputs(), ctrl.last.delivered_speeds)
        w = ctrl.step(**s.controller_inputs(), setpoint_position=sp, setpoint_yaw=0.0)
        last = ctrl.last
        assert last is not None  # set by every step
        t[k], err[k] = state.t, state.truth.position - sp
        res[k] = state.truth.tau_dis - last.tau_dis_hat
        sat[k] = last.saturated or state.truth.saturated
        rej[k] |= "payload_rejected" in last.status_flags
        pe = payload_estimate(ctrl, host) if CONTROLLERS[job.controller][1] else None
        if pe is not None:
            m_hat[k], c_hat[k], conv[k] = pe
        if not np.all(np.isfinite(err[k])) or float(np.linalg.norm(err[k])) >= LOST:
            k_done = k + 1
            break
        state = plant.step(w)
    sl = slice(0, k_done)
    f = Flight(job, t[sl], err[sl], res[sl], m_hat[sl], c_hat[sl], conv[sl], {})
    f.stats = statistics(f, sat[sl], rej[sl])
    return f


def statistics(f: Flight, sat: Any, rejected: Any) -> dict[str, Any]:
    """Errors after the grasp and in the window from ``identify_by`` s after it;
    the estimate's errors at that time; convergence time (no payload: mass 0
    and the CoM error left out)."""
    p = f.job.payload
    mass, com = payload_of(p)
    t = f.t
    tg = f.job.t_grasp
    n_full = round(f.job.duration / DT)
    after = t >= tg
    window = t >= tg + f.job.identify_by
    norm = np.linalg.norm(f.error, axis=1)
    a = np.abs(f.error[window]) if window.any() else np.full((1, 3), np.nan)
    out: dict[str, Any] = {
        "airborne": bool(len(t) == n_full),
        "lost_at_s": math.nan if len(t) == n_full else float(t[-1]),
        "max_abs_position": float(norm[after].max()) if after.any() else math.nan,
        "mean_abs_x": float(a[:, 0].mean()),
        "mean_abs_y": float(a[:, 1].mean()),
        "mean_abs_z": float(a[:, 2].mean()),
        # τ̂ with the observer also holds the bias states' equivalent wrench (about the
        # system, not the arm's torque on the UAV): not comparable, left out
        "tau_residual_rms": float(np.sqrt(np.mean(f.tau_residual[window] ** 2)))
        if window.any() and not CONTROLLERS[f.job.controller][3]
        else math.nan,
        "saturation_s": float(np.sum(sat) * DT),
        "rejected_steps": int(np.sum(rejected)),
        "mass_error": math.nan,
        "com_error": math.nan,
        "converged_after_s": math.nan,
    }
    at = np.nonzero(t >= tg + f.job.identify_by - 0.5 * DT)[0]
    if at.size and np.isfinite(f.mass_hat[at[0]]):
        i = int(at[0])
        if p is None:
            out["mass_error"] = abs(float(f.mass_hat[i]))  # kg: the truth is 0
        else:
            out["mass_error"] = abs(float(f.mass_hat[i]) - mass) / mass
            out["com_error"] = float(np.linalg.norm(f.com_hat[i] - np.array(com)))
    conv = f.converged & after
    if conv.any():
        # the first time after the grasp from which the estimate stays converged
        off = np.nonzero(after & ~f.converged)[0]
        start = int(off[-1]) + 1 if off.size else int(np.nonzero(after)[0][0])
        if start < len(t):
            out["converged_after_s"] = float(t[start] - tg)
    return out


HEADER = [
    "payload (kg)",
    "controller",
    "airborne",
    "lost at (s)",
    "max|e_p| after grasp (m)",
    "mean|e_x| (m)",
    "mean|e_y| (m)",
    "mean|e_z| (m)",
    "xy vs nominal",
    "xy vs oracle",
    "rms τ residual (N m)",
    "mass error (%)",
    "CoM error (mm)",
    "converged after (s)",
    "saturation (s)",
    "rejected steps",
]
TARGET_HEADER = [
    "payload (kg)",
    "identification",
    "mass error (%)",
    "CoM error (mm)",
    "xy / oracle xy",
    "xy / nominal xy",
    "targets met",
]


def _xy(s: dict[str, Any]) -> float:
    return float(s["mean_abs_x"] + s["mean_abs_y"])


def rows(flights: Sequence[Flight]) -> tuple[list[list[Any]], list[list[Any]]]:
    """The table (one row per payload × controller) and the targets (one per payload).
    "xy" is mean |e_x| + mean |e_y| over the window from ``IDENTIFY_BY`` s after the grasp."""
    by = {(f.job.payload, f.job.controller): f.stats for f in flights}
    table, targets = [], []
    for f in flights:
        s, p = f.stats, f.job.payload
        nom, ora = by.get((p, "nominal")), by.get((p, "oracle"))
        table.append(
            [
                payload_of(p)[0],
                f.job.controller,
                "yes" if s["airborne"] else "no",
                s["lost_at_s"],
                s["max_abs_position"],
                s["mean_abs_x"],
                s["mean_abs_y"],
                s["mean_abs_z"],
                _xy(s) / _xy(nom) if nom else math.nan,
                _xy(s) / _xy(ora) if ora else math.nan,
                s["tau_residual_rms"],
                100.0 * s["mass_error"],
                1e3 * s["com_error"],
                s["converged_after_s"],
                s["saturation_s"],
                s["rejected_steps"],
            ]
        )
    for p in sorted({f.job.payload for f in flights if f.job.payload is not None}):
        nom, ora = by.get((p, "nominal")), by.get((p, "oracle"))
        for name in ("identify", "identify-host", "identify-host+dob"):
            ide = by.get((p, name))
            if ide is None or nom is None or ora is None:
                continue
            r_o, r_n = _xy(ide) / _xy(ora), _xy(ide) / _xy(nom)
            met = (
                ide["mass_error"] <= MASS_TOL
                and ide["com_error"] <= COM_TOL
                and r_o <= VS_ORACLE
                and r_n <= VS_NOMINAL
            )
            targets.append(
                [
                    payload_of(p)[0],
                    name,
                    100.0 * ide["mass_error"],
                    1e3 * ide["com_error"],
                    r_o,
                    r_n,
                    "yes" if met else "no",
                ]
            )
    return table, targets


#: Times after the grasp (s) of the estimate-error table.
ERROR_TIMES = (1.0, 2.0, 5.0, 10.0, 20.0)


def estimate_errors(flights: Sequence[Flight]) -> tuple[list[str], list[list[Any]]]:
    """Mass error (%) and CoM error (mm) of every identifying flight at
    :data:`ERROR_TIMES` after the grasp (NaN past the flight's end)."""
    header = ["payload (kg)", "controller"]
    header += [f"mass err at {x:g} s (%)" for x in ERROR_TIMES]
    header += [f"CoM err at {x:g} s (mm)" for x in ERROR_TIMES]
    out = []
    for f in flights:
        if not CONTROLLERS[f.job.controller][1] or f.job.payload is None:
            continue
        mass, com = payload_of(f.job.payload)
        m_err, c_err = [], []
        for x in ERROR_TIMES:
            i = np.nonzero(f.t >= f.job.t_grasp + x - 0.5 * DT)[0]
            if i.size == 0:
                m_err.append(math.nan)
                c_err.append(math.nan)
                continue
            k = int(i[0])
            m_err.append(100.0 * abs(float(f.mass_hat[k]) - mass) / mass)
            c_err.append(1e3 * float(np.linalg.norm(f.com_hat[k] - np.array(com))))
        out.append([mass, f.job.controller, *m_err, *c_err])
    return header, out


def write_estimates(flights: Sequence[Flight], path: Path, every: int = 10) -> None:
    """The estimate of (c) over time, every ``every`` steps: t, true mass, m̂, ĉ, converged."""
    parts = []
    for f in flights:
        if not CONTROLLERS[f.job.controller][1]:
            continue
        mass, com = payload_of(f.job.payload)
        i = slice(None, None, every)
        n = len(f.t[i])
        parts.append(
            np.column_stack(
                [
                    f.t[i],
                    np.full(n, mass),
                    np.tile(com, (n, 1)),
                    f.mass_hat[i],
                    f.com_hat[i],
                    f.converged[i].astype(float),
                ]
            )
        )
    if parts:
        header = ["t", "mass", "cx", "cy", "cz", "mass_hat", "cx_hat", "cy_hat", "cz_hat"]
        write_csv_atomic(path, [*header, "converged"], np.vstack(parts))


def gains_for(base: Any, realistic: bool) -> Any:
    """The synthesised gain of the controller's model (the reality default's with ``realistic``)."""
    from ..synthesis import synthesize

    if realistic:
        from . import reality

        return synthesize(reality.nominal_model(base, reality.DEFAULT.tau_model)).K
    return synthesize(base).K


def run(
    base: Any,
    out: Path,
    quick: bool = False,
    duration: float | None = None,
    realistic: bool = False,
    workers: int = 2,
    progress: bool = True,
    payloads: Sequence[int] | None = None,
    controllers: Sequence[str] | None = None,
) -> tuple[list[list[Any]], list[list[Any]], list[Path]]:
    """Fly every payload × controller; write ``grasp[_realistic].md``/``.csv``,
    ``…_targets.md``/``.csv``, ``…_estimate.csv`` and the figures in ``out``.
    ``duration`` per flight, default 30 s (20 s with ``quick``), at least
    ``T_GRASP + IDENTIFY_BY + 2`` s."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dur = float(duration if duration is not None else (20.0 if quick else 30.0))
    if not dur >= T_GRASP + IDENTIFY_BY + 2.0:
        raise ValueError(f"duration: must be >= {T_GRASP + IDENTIFY_BY + 2.0:g} s, got {dur:g}")
    K = gains_for(base, realistic)
    data = base.to_dict()
    names = list(controllers if controllers is not None else CONTROLLERS)
    idx = list(payloads if payloads is not None else range(len(PAYLOADS)))
    jobs = [Job(p, c, dur, realistic, data, K) for p in idx for c in names]
    flights = map_jobs(fly, jobs, workers, "grasp flights", progress)
    stem = "grasp_realistic" if realistic else "grasp"
    tag = "realistic plant" if realistic else "hover-experiment noise"
    table, targets = rows(flights)
    plant = (
        "the realistic plant of docs/reality.md (default case: perturbed truth, 50 ms rotors, "
        "5 ms latency, SensorNoise.realistic(), rotor drag)"
        if realistic
        else "the model file's plant with SensorNoise.hover_experiment()"
    )
    write_table(
        out / stem,
        HEADER,
        table,
        title=f"Grasp at {T_GRASP:g} s, {dur:g} s flights ({tag})",
        note=(
            f"Plant: {plant}. Means over the window from {IDENTIFY_BY:g} s after the grasp "
            f"to the end; 'xy' = mean|e_x| + mean|e_y|; max|e_p| from the grasp on. Mass "
            f"and CoM errors of the identified payload at {IDENTIFY_BY:g} s after the grasp; "
            "'converged after': time after the grasp from which the estimate stays flagged "
            "converged. 'rms τ residual': truth τ_dis − the compensation's τ̂ in the window."
        ),
    )
    write_table(
        out / f"{stem}_targets",
        TARGET_HEADER,
        targets,
        title=f"Identification targets ({tag})",
        note=(
            f"Mass within {100 * MASS_TOL:g} % and CoM within {1e3 * COM_TOL:g} mm at "
            f"{IDENTIFY_BY:g} s after the grasp; identify xy <= {VS_ORACLE:g} x oracle and "
            f"<= {VS_NOMINAL:g} x nominal."
        ),
    )
    e_head, e_rows = estimate_errors(flights)
    write_table(
        out / f"{stem}_estimate_error",
        e_head,
        e_rows,
        title=f"Payload estimate error against time after the grasp ({tag})",
        note="Relative mass error and CoM distance of the controller's payload estimate.",
    )
    write_estimates(flights, out / f"{stem}_estimate.csv")
    from .grasp_figures import figures

    paths = figures(flights, out, stem, tag)
    return table, targets, paths


def summary(table: Sequence[Sequence[Any]]) -> str:
    """A plain-text summary (one line per flight)."""
    lines = [
        f"{'kg':>4} {'controller':<13} {'air':<4} {'lost':>6} {'max|e_p|':>9} {'mean|ex|':>9} "
        f"{'mean|ey|':>9} {'xy/nom':>7} {'xy/ora':>7} {'m err%':>7} {'c err mm':>8}"
    ]
    for r in table:
        lines.append(
            f"{r[0]:4.1f} {r[1]!s:<13} {r[2]!s:<4} {r[3]:6.2f} {r[4]:9.4f} {r[5]:9.2e} "
            f"{r[6]:9.2e} {r[8]:7.3f} {r[9]:7.3f} {r[11]:7.3g} {r[12]:8.3g}"
        )
    return "\n".join(lines)
