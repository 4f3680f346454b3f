"""Gain, phase and delay margins of the sampled loop (rotor lag, computation delay).

The public home of the margins API; the code is
:mod:`aerman.synthesis.margins` (inside the synthesis package, so that the
certificate of :func:`aerman.synthesize` can carry them).  Definitions and
measurements: ``docs/margins.md``.  ``python -m aerman.margins MODEL.toml
--tau 0.05`` prints the margins of a design at given rotor time constants.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .synthesis.margins import (
    HIGH_NYQUIST_FRACTION,
    LOW_FRACTION,
    LOW_NYQUIST_FRACTION,
    POINTS_PER_DECADE,
    SCHUR_TOL,
    AxisMargins,
    Margins,
    MarginsError,
    SampledLoop,
    design_margins,
    loop_margins,
    sampled_loop,
)

__all__ = [
    "HIGH_NYQUIST_FRACTION",
    "LOW_FRACTION",
    "LOW_NYQUIST_FRACTION",
    "POINTS_PER_DECADE",
    "SCHUR_TOL",
    "AxisMargins",
    "Margins",
    "MarginsError",
    "SampledLoop",
    "design_margins",
    "loop_margins",
    "sampled_loop",
]


def _main(argv: Sequence[str] | None = None) -> int:
    from .gains import load_gains
    from .model import load_model
    from .synthesis import synthesize

    p = argparse.ArgumentParser(
        prog="python -m aerman.margins",
        description="per-axis gain, phase and delay margins of the sampled loop "
        "with rotor lag and computation delay (docs/margins.md)",
    )
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--gains", help="gains file (default: synthesise the default design)")
    p.add_argument("--tau", type=float, nargs="+", default=None, help="rotor time constant(s), s")
    p.add_argument("--delay-steps", type=int, default=1, help="computation delay, samples")
    p.add_argument("--dt", type=float, default=None, help="loop period, s (default: gains)")
    a = p.parse_args(argv)
    model = load_model(a.model)
    gains = load_gains(a.gains, model) if a.gains else synthesize(model)
    taus: list[float | None] = list(a.tau) if a.tau else [None]
    failed = False
    for tau in taus:
        try:
            mg = design_margins(model, gains, tau, a.dt, a.delay_steps)
        except MarginsError as e:
            print(f"tau_rotor = {tau} s: {e}\n")
            failed = True
            continue
        print(
            f"tau_rotor = {1e3 * mg.tau_rotor:g} ms, {mg.delay_steps} step(s) of delay, "
            f"dt = {1e3 * mg.dt:g} ms, spectral radius {mg.spectral_radius:.6f}"
        )
        print(mg.table())
        miss = mg.missing()
        print(f"miss PM ≥ 45° / delay margin ≥ 10 ms: {', '.join(miss) if miss else 'none'}\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(_main())
