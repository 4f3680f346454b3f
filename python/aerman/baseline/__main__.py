"""``python -m aerman.baseline [--model M] [--duration S] [--time-constant T] [--search
[--grid default|refined|lag|realistic|realistic-refined]] [--quick]``

Flies the hover experiment's periods 1 and 2 with the baseline at PX4's
converted defaults, prints their margins and costs, and with ``--search``
runs the margin-constrained grid search (docs/baseline.md) and flies its
best gains. ``--grid realistic`` (and its refinement ``realistic-refined``)
flies every candidate in the realistic experiment's default case (50 ms
rotors, parameter error, latency, biased sensors) with the margins at its
50 ms. ``--quick``: a 2 × 2 × 1 × 1 grid and 5 s flights.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from .gains import BaselineGains
from .hover import (
    DEFAULT_GRID,
    LAG_GRID,
    REALISTIC_GRID,
    REALISTIC_REFINED_GRID,
    REFINED_GRID,
    fly_hover,
    realistic_fly,
    search_gains,
)
from .margins import margins

_DEFAULT_MODEL = Path(__file__).resolve().parents[3] / "examples" / "paper_hexarm.toml"


def _report(
    label: str,
    model: object,
    gains: BaselineGains,
    duration: float,
    tau: float,
    fly: dict[str, Any],
) -> None:
    m = margins(gains, time_constant=tau)
    print(f"{label}: margins (1 step of delay, rotor lag {tau * 1e3:g} ms)")
    for axis, v in m.items():
        print(
            f"  {axis:>3}: GM {v.gain_db:6.1f} dB  PM {v.phase_deg:6.1f} deg  "
            f"DM {v.delay_s * 1e3:7.1f} ms  at {v.crossover:7.2f} rad/s"
        )
    for period in (1, 2):
        r = fly_hover(model, gains, period=period, duration=duration, **fly)
        print(
            f"  period {period}: mean |e_x| {r.mean_abs[0] * 1e3:.2f} mm, "
            f"|e_y| {r.mean_abs[1] * 1e3:.2f} mm, |e_z| {r.mean_abs[2] * 1e3:.2f} mm, "
            f"max |e_p| {r.max_abs_position * 1e3:.1f} mm, cost {r.cost * 1e3:.2f} mm, "
            f"airborne {r.airborne}"
        )


def main(argv: list[str] | None = None) -> int:
    from .. import load_model

    ap = argparse.ArgumentParser(prog="python -m aerman.baseline", description=__doc__)
    ap.add_argument("--model", default=str(_DEFAULT_MODEL))
    ap.add_argument("--duration", type=float, default=10.0, help="s per flight")
    ap.add_argument(
        "--time-constant",
        type=float,
        default=0.0,
        help="rotor lag (s) the margins are computed with",
    )
    ap.add_argument("--search", action="store_true")
    ap.add_argument(
        "--grid",
        choices=("default", "refined", "lag", "realistic", "realistic-refined"),
        default="default",
        help="which grid of docs/baseline.md (lag: use with --time-constant 0.05; "
        "realistic: flown in the realistic default case, margins at 50 ms)",
    )
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    model = load_model(a.model)
    duration = 5.0 if a.quick else a.duration
    fly: dict[str, Any] = {}
    tau = a.time_constant
    if a.grid.startswith("realistic"):
        model, fly = realistic_fly(model)
        tau = float(model.rotors.time_constant)
    px4 = BaselineGains.px4_defaults(model)
    _report("PX4 defaults (converted)", model, px4, duration, tau, fly)
    if a.search:
        grids = {
            "default": DEFAULT_GRID,
            "refined": REFINED_GRID,
            "lag": LAG_GRID,
            "realistic": REALISTIC_GRID,
            "realistic-refined": REALISTIC_REFINED_GRID,
        }
        grid = ((1.0, 2.0), (1.0, 2.0), (1.0,), (1.0,)) if a.quick else grids[a.grid]
        t0 = time.perf_counter()
        best, cands = search_gains(
            model, grid=grid, duration=duration, time_constant=tau, progress=True, **fly
        )
        print(
            f"search: {len(cands)} candidates, {time.perf_counter() - t0:.0f} s; "
            f"best scales {cands[0].scales}, cost {cands[0].cost * 1e3:.2f} mm"
        )
        _report("searched", model, best, duration, tau, fly)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
