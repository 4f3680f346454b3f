"""Margins of the horizontal position loops through the attitude loop (docs/synthesis.md#cascade).

eq30 drives ν1 (m/s²) directly, so the x and y margins of
:mod:`.margins` leave out that the vehicle realises a horizontal
acceleration by tilting: x through pitch, y through roll.  Here each
horizontal loop is broken at its command ν1_i with the attitude loop of its
axis closed in the path (continuous frequency response, small angles):

    L_i(s) = (k_p + k_d s) / s² · T_a(s),   T_a = C_a G / (1 + C_a G),
    C_a = k_p,a + k_d,a s,                  G = e^{−s (d + ½) dt} / (s² (τ s + 1)),

with the PD gains of K (``k = −K[i, ·]``), the rotor lag τ (s), ``d``
steps of computation delay and half a sample of hold at ``dt`` (s).  The
desired attitude's rate and acceleration (``Φ̇_d``, ``Φ̈_d``, through the
core's filters) and the arm (its uncancelled inertia, the lever of O over
the centre of mass) are left out; that is **not** conservative: for the
50 ms design this loop keeps 45.2° / 115 ms while the tilt loop with them
closed (:mod:`.wholeloop`) had 22.0° / 45.8 ms with eq28's ``I_b`` and no
rotor lead, the delay margin MuJoCo measured; the controller as built for a
lagged model (whole inertia, 20 ms lead, tilt integral) has 47.0° /
69.5 ms there (51.5° / 71.6 ms without the tilt integral;
docs/synthesis.md#whole-loop).  This is a design rule of the
margin search (:func:`aerman.synthesize` with a rotor time constant), not
a certificate check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Horizontal axis → (row of ν1, its (position, velocity) columns, the
#: attitude row and columns that tilt it): x by pitch, y by roll.
CASCADE = {"x": (0, 0, 3, 4, 7, 10), "y": (1, 1, 4, 3, 6, 9)}
#: Sweep: points and range (rad/s) of the logarithmic grid.
_POINTS = 40000
_RANGE = (1e-3, 1e3)


@dataclass(frozen=True)
class CascadeMargin:
    """Phase margin (deg), delay margin (s) and gain crossover (rad/s) of one
    horizontal loop through its attitude loop (``inf`` with no crossover)."""

    axis: str
    phase_margin: float
    delay_margin: float
    crossover: float

    def meets(self, phase_deg: float, delay_s: float) -> bool:
        return self.phase_margin >= phase_deg and self.delay_margin >= delay_s


def cascade_margin(
    pd: tuple[float, float],
    attitude: tuple[float, float],
    tau_rotor: float,
    dt: float,
    delay_steps: int = 1,
    axis: str = "x",
) -> CascadeMargin:
    """Margins of ``L(s)`` (module docs) for the position PD ``(k_p, k_d)``
    (1/s², 1/s) behind the attitude PD ``(k_p, k_d)``; the smallest phase
    margin over the gain crossovers and the smallest delay margin."""
    kp, kd = pd
    ka, kda = attitude
    w = np.logspace(math.log10(_RANGE[0]), math.log10(min(_RANGE[1], math.pi / dt)), _POINTS)
    s = 1j * w
    g = np.exp(-s * (delay_steps + 0.5) * dt) / (s**2 * (tau_rotor * s + 1.0))
    ca = ka + kda * s
    loop = (kp + kd * s) / s**2 * (ca * g / (1.0 + ca * g))
    phase = np.unwrap(np.angle(loop))
    logmag = np.log(np.abs(loop))
    idx = np.nonzero(np.diff(np.sign(logmag)))[0]
    if len(idx) == 0:
        return CascadeMargin(axis, math.inf, math.inf, math.inf)
    pms, dms, wcs = [], [], []
    for j in idx:
        f = logmag[j] / (logmag[j] - logmag[j + 1])
        wc = w[j] + f * (w[j + 1] - w[j])
        ph = phase[j] + f * (phase[j + 1] - phase[j])
        pm = math.degrees(ph) + 180.0
        pm = (pm + 180.0) % 360.0 - 180.0
        pms.append(pm)
        wcs.append(wc)
        dms.append(math.radians(pm % 360.0) / wc)
    k = int(np.argmin(np.abs(pms)))
    return CascadeMargin(axis, pms[k], min(dms), wcs[k])


def _pd(K: Any, row: int, col_p: int, col_v: int) -> tuple[float, float]:
    return float(-K[row, col_p]), float(-K[row, col_v])


def cascade_margins(
    K: Any, tau_rotor: float, dt: float, delay_steps: int = 1
) -> dict[str, CascadeMargin]:
    """:func:`cascade_margin` of x and y for the gain K (6×12)."""
    K = np.asarray(K, dtype=float)
    out = {}
    for axis, (r, cp, cv, ra, cap, cav) in CASCADE.items():
        out[axis] = cascade_margin(
            _pd(K, r, cp, cv), _pd(K, ra, cap, cav), tau_rotor, dt, delay_steps, axis
        )
    return out


def cascade_scale(
    pd: tuple[float, float],
    attitude: tuple[float, float],
    tau_rotor: float,
    dt: float,
    delay_steps: int,
    phase_deg: float,
    delay_s: float,
    lo: float = 0.3,
    hi: float = 0.97,
) -> float:
    """The largest factor s in [lo, hi] on the position disc whose scaled PD
    ``(s² k_p, s k_d)`` meets ``phase_deg`` / ``delay_s`` through the
    attitude loop (bisection; ``lo`` if none does)."""
    kp, kd = pd

    def ok(sc: float) -> bool:
        m = cascade_margin((sc * sc * kp, sc * kd), attitude, tau_rotor, dt, delay_steps)
        return m.meets(phase_deg, delay_s)

    if not ok(lo):
        return lo
    if ok(hi):
        return hi
    a, b = lo, hi
    for _ in range(30):
        m = 0.5 * (a + b)
        a, b = (m, b) if ok(m) else (a, m)
    return a
