"""The hover experiment flown by the baseline, and its gain search (docs/baseline.md).

:func:`fly_hover` builds the plant and the arm's motion as the hover
experiment does (``aerman.experiments.hover``: MuJoCo at 1 kHz, period 1 or
2 of ``aerman.trajectories``) and flies :class:`Baseline` in place of
``aerman.Controller``. The cost is the one aerman is judged by: mean
``|e_x| + |e_y|`` after the first ``SETTLE`` s. :func:`search_gains` is a
small grid over one scale factor per loop.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .cascade import Baseline
from .gains import BaselineGains, Vec

DT = 0.001  # s, the hover experiment's control period
SETTLE = 2.0  # s skipped before statistics, as the hover experiment
LOST = 0.5  # m: |p − p_d| beyond this anywhere is a lost vehicle (not airborne)


@dataclass(frozen=True)
class HoverResult:
    """One flight: truth position error (NED, m) and yaw per step, and its statistics."""

    period: int
    t: Vec
    error: Vec  # (n, 3) p − p_d, truth, NED
    yaw: Vec
    saturated: Vec  # bool per step: the allocator could not deliver the demand
    airborne: bool  # |p − p_d| < LOST throughout and the flight completed
    mean_abs: Vec  # mean |e_x|, |e_y|, |e_z| after SETTLE, m
    mean_abs_yaw: float  # rad
    max_abs_position: float  # max |e_p| after SETTLE, m
    saturation_s: float

    @property
    def cost(self) -> float:
        """Mean ``|e_x| + |e_y|`` (m) after ``SETTLE``; infinite if not airborne."""
        return float(self.mean_abs[0] + self.mean_abs[1]) if self.airborne else math.inf


def fly_hover(
    model: Any,
    gains: BaselineGains | None = None,
    period: int = 1,
    duration: float = 10.0,
    noise: Any = None,
    seed: int = 0,
    plant_model: Any = None,
    latency_steps: int = 0,
    setpoint: Sequence[float] = (0.0, 0.0, 0.0),
    plant_options: dict[str, Any] | None = None,
) -> HoverResult:
    """Fly the hover experiment's ``period`` (1 or 2) for ``duration`` s with the baseline.

    ``plant_model`` (default ``model``) is what MuJoCo simulates, ``noise`` an
    ``aerman.sim.SensorNoise``, ``latency_steps`` delays every measurement,
    ``plant_options`` go to ``aerman.sim.Plant`` unchanged.
    """
    from .. import trajectories as tr
    from ..sim import Plant

    if period not in (1, 2):
        raise ValueError(f"period: must be 1 or 2, got {period!r}")
    if isinstance(latency_steps, bool) or not isinstance(latency_steps, int) or latency_steps < 0:
        raise ValueError(f"latency_steps: must be an integer >= 0, got {latency_steps!r}")
    traj = (tr.hover_period1 if period == 1 else tr.hover_period2)(duration=duration)
    plant = Plant(
        plant_model if plant_model is not None else model,
        dt=DT,
        noise=noise,
        seed=seed,
        **(plant_options or {}),
    )
    state = plant.reset(reference=traj)
    ctrl = Baseline(model, gains, dt=DT)
    sp = np.asarray(setpoint, dtype=float)
    n = round(traj.duration / DT)
    t = np.empty(n)
    err = np.empty((n, 3))
    yaw = np.empty(n)
    sat = np.zeros(n, dtype=bool)
    queue = [state] * latency_steps  # the measurement at step k is the state of step k - latency
    k_done = n
    for k in range(n):
        queue.append(state)
        s = queue.pop(0)
        w = ctrl.step(s.position, s.velocity, s.euler, s.body_rate, sp, 0.0)
        last = ctrl.last
        assert last is not None
        t[k] = state.t
        err[k] = state.truth.position - sp
        yaw[k] = state.truth.euler[2]
        report = last.saturation
        sat[k] = bool(
            report["thrust"] != 0.0
            or report["yaw"] != 0.0
            or np.any(np.asarray(report["roll_pitch"]) != 0.0)
        )
        if float(np.linalg.norm(err[k])) > LOST:
            k_done = k + 1
            break
        state = plant.step(w)
        if not np.all(np.isfinite(state.truth.position)):
            k_done = k + 1
            break
    t, err, yaw, sat = t[:k_done], err[:k_done], yaw[:k_done], sat[:k_done]
    airborne = k_done == n and bool(np.all(np.linalg.norm(err, axis=1) < LOST))
    keep = t >= SETTLE
    if not keep.any():
        keep = np.ones_like(t, dtype=bool)
    a = np.abs(err[keep])
    yaw_err = np.abs((yaw[keep] + math.pi) % (2.0 * math.pi) - math.pi)
    return HoverResult(
        period=period,
        t=t,
        error=err,
        yaw=yaw,
        saturated=sat,
        airborne=airborne,
        mean_abs=a.mean(axis=0),
        mean_abs_yaw=float(yaw_err.mean()),
        max_abs_position=float(np.linalg.norm(err[keep], axis=1).max()),
        saturation_s=float(sat.sum() * DT),
    )


@dataclass(frozen=True)
class Candidate:
    """One grid point of :func:`search_gains`: the loop scale factors, the
    worst phase and delay margins over x, y, z and the hover costs."""

    scales: tuple[float, float, float, float]  # position, velocity, attitude, rate
    phase_deg: float
    delay_s: float
    costs: tuple[float, ...]  # per period, m (empty if the margins refused it)
    cost: float  # mean over periods, m (inf if refused or lost)
    seconds: float  # wall time of its flights


# The yaw loop is not in the cost; PX4's yaw defaults converted to this vehicle
# keep a 19° phase margin (docs/baseline.md), so the search starts from this retune.
YAW_RETUNE: dict[str, float] = {"MC_YAW_P": 1.4, "MC_YAW_TQ_CUTOFF": 0.0}
YAW_RATE_SCALE = 4.0

# Factors per loop (position, velocity, attitude, rate) of the searches in
# docs/baseline.md: the first round, its refinement around the best corner,
# and the round held to the margins at 50 ms rotors.
DEFAULT_GRID: tuple[tuple[float, ...], ...] = (
    (1.0, 2.0, 4.0, 8.0),
    (1.0, 2.0, 4.0, 8.0),
    (1.0, 2.0, 4.0),
    (1.0, 2.0),
)
REFINED_GRID: tuple[tuple[float, ...], ...] = (
    (4.0, 8.0, 16.0),
    (8.0, 16.0, 32.0),
    (4.0, 8.0),
    (1.0, 2.0, 3.0),
)
LAG_GRID: tuple[tuple[float, ...], ...] = (
    (1.0, 2.0),
    (1.0, 2.0, 4.0),
    (0.5, 1.0, 2.0),
    (0.5, 1.0, 2.0),
)
#: The round flown in the realistic plant's default case (50 ms rotors, ±10 %
#: parameter error, 5 ms latency, biased sensors; :func:`realistic_fly`),
#: margins at 50 ms.
REALISTIC_GRID: tuple[tuple[float, ...], ...] = (
    (0.5, 1.0, 2.0),
    (2.0, 4.0, 8.0),
    (1.0, 2.0, 4.0),
    (0.5, 1.0, 2.0),
)
#: Its refinement around the best of :data:`REALISTIC_GRID`, (1, 4, 1, 1).
REALISTIC_REFINED_GRID: tuple[tuple[float, ...], ...] = (
    (0.75, 1.0, 1.5),
    (3.0, 4.0, 6.0),
    (0.75, 1.0, 1.5),
    (0.75, 1.0, 1.5),
)


def realistic_fly(model: Any) -> tuple[Any, dict[str, Any]]:
    """The nominal model (``model`` with 50 ms rotors) and the :func:`fly_hover`
    keywords of the realistic experiment's default case
    (:data:`aerman.experiments.reality.DEFAULT`): its perturbed truth, sensors,
    noise seed, latency and rotor drag, so that a search is scored in the
    plant the reality experiment flies."""
    from ..experiments import reality as R

    case = R.DEFAULT
    nominal = R.nominal_model(model, case.tau_model)
    fly = {
        "noise": R.sensors(case),
        "seed": R.NOISE_SEED,
        "plant_model": R.truth_model(model, case),
        "latency_steps": case.latency_steps,
        "plant_options": {"rotor_drag": R.ROTOR_DRAG},
    }
    return nominal, fly


def search_base(model: Any) -> BaselineGains:
    """PX4's defaults (converted) with the yaw retune the search starts from."""
    g = BaselineGains.px4_defaults(model, **YAW_RETUNE)
    return g.scaled(yaw_rate=YAW_RATE_SCALE)


#: The published gain sets (docs/baseline.md, gain search) as loop scales
#: (position, velocity, attitude, rate) of :func:`search_base`: ``tuned``, the
#: best with sensor noise in the lag-free plant; ``lag``, the best held to the
#: margins at 50 ms rotors, flown in the lag-free plant; ``realistic``, the
#: best held to the same margins and flown in the realistic default case
#: (:data:`REALISTIC_REFINED_GRID`).
PUBLISHED_SCALES: dict[str, tuple[float, float, float, float]] = {
    "tuned": (16.0, 16.0, 8.0, 1.0),
    "lag": (1.0, 4.0, 2.0, 0.5),
    "realistic": (0.75, 4.0, 1.0, 1.5),
}
#: What :func:`published_gains` takes: ``px4`` (PX4's defaults, converted),
#: a key of :data:`PUBLISHED_SCALES`, or ``auto``.
GAIN_SETS = ("auto", "px4", *PUBLISHED_SCALES)


def published_gains(model: Any, choice: str = "auto") -> BaselineGains:
    """The baseline's gains for the nominal ``model``: ``px4``, a published
    set (:data:`PUBLISHED_SCALES`), or ``auto`` = ``realistic`` if the model
    gives a rotor time constant (``rotors.time_constant`` > 0), else
    ``tuned``. ``ValueError`` names an unknown choice."""
    if choice == "px4":
        return BaselineGains.px4_defaults(model)
    if choice == "auto":
        choice = "realistic" if float(model.rotors.time_constant) > 0.0 else "tuned"
    if choice not in PUBLISHED_SCALES:
        raise ValueError(f"gains: expected one of {', '.join(GAIN_SETS)}, got {choice!r}")
    return search_base(model).scaled(*PUBLISHED_SCALES[choice])


def search_gains(
    model: Any,
    grid: Sequence[Sequence[float]] | None = None,
    base: BaselineGains | None = None,
    periods: Sequence[int] = (1, 2),
    duration: float = 10.0,
    min_phase_deg: float = 45.0,
    min_delay_s: float = 0.010,
    time_constant: float = 0.0,
    delay_steps: int = 1,
    progress: bool = False,
    **fly: Any,
) -> tuple[BaselineGains, list[Candidate]]:
    """Grid search over one scale factor per loop (position, velocity, attitude, rate).

    Every combination of ``grid`` (default :data:`DEFAULT_GRID`) applied to
    ``base`` (default :func:`search_base`) is first checked by
    :func:`aerman.baseline.margins.margins` with the rotor ``time_constant``
    and ``delay_steps``: x, y and z must keep ``min_phase_deg`` and
    ``min_delay_s``, else it is refused unflown. The rest fly ``duration`` s
    of each of ``periods`` (:func:`fly_hover`, which gets ``fly``) and are
    scored by the mean cost. Returns the best gains and every candidate, best
    first; ``ValueError`` if none kept the margins and stayed airborne.
    """
    from .margins import margins

    base = base if base is not None else search_base(model)
    grid = grid if grid is not None else DEFAULT_GRID
    if len(grid) != 4:
        raise ValueError(
            f"grid: expected 4 lists of factors (position, velocity, attitude, rate), "
            f"got {len(grid)}"
        )
    out: list[Candidate] = []
    for combo in itertools.product(*grid):
        sc = (float(combo[0]), float(combo[1]), float(combo[2]), float(combo[3]))
        gains = base.scaled(*sc)
        m = margins(gains, DT, float(model.gravity), time_constant, delay_steps)
        pm = min(m[a].phase_deg for a in ("x", "y", "z"))
        dm = min(m[a].delay_s for a in ("x", "y", "z"))
        t0 = time.perf_counter()
        costs: tuple[float, ...] = ()
        if pm >= min_phase_deg and dm >= min_delay_s:
            costs = tuple(
                fly_hover(model, gains, period=p, duration=duration, **fly).cost for p in periods
            )
        cost = float(np.mean(costs)) if costs else math.inf
        cand = Candidate(sc, pm, dm, costs, cost, time.perf_counter() - t0)
        out.append(cand)
        if progress:
            what = f"cost {cost * 1e3:.3f} mm" if costs else "refused by the margins"
            print(
                f"scales {sc}: PM {pm:.1f} deg, DM {dm * 1e3:.1f} ms, {what} "
                f"({cand.seconds:.1f} s)",
                flush=True,
            )
    out.sort(key=lambda c: c.cost)
    if not math.isfinite(out[0].cost):
        raise ValueError("grid: no candidate kept the margins and stayed airborne")
    return base.scaled(*out[0].scales), out
