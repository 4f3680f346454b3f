"""Gain, phase and delay margins of the sampled loop (rotor lag, computation delay).

The design model of eq30 (``docs/derivations.md#eq30``) is, after feedback
linearisation, a double integrator per axis driven by ν (acceleration level,
m/s² or rad/s²).  Here the loop ``u = K x`` is closed the way the core runs it:

- the command ``u_k = K x_k`` is computed at sample k and applied one sample
  later (``delay_steps`` samples of computation delay, ``z⁻¹`` each), held
  by a zero-order hold over the loop period ``dt`` (s);
- the delivered input follows the held command through a first-order rotor
  lag ``ν_delivered = ν_cmd / (τ s + 1)`` per axis (``tau_rotor`` = τ, s;
  0 = ideal rotors), the small-signal form of a first-order lag of the rotor
  speeds (``docs/margins.md#lag``).

Each loop is broken at the plant input of its axis (the command channel i,
which carries the delay, the hold and the lag of that axis only) with the
other five loops closed; ``L_i(z)`` is the return ratio there, negative
feedback convention (the closed loop is stable with margin where
``1 + L_i`` stays away from 0).  It is evaluated on ``z = e^{jω dt}`` over a
dense logarithmic grid up to Nyquist and every crossing is refined by
Brent's method.  Nothing is computed before the sampled closed loop with the
lag and the delay is shown stable (eigenvalues of the augmented discrete
system); an unstable loop raises :class:`MarginsError` naming its axes.

Derivations, definitions and the measured margins of the default design:
``docs/margins.md``.  (Over 400 lines because the result types, the
augmented loop and the sweep are one unit; the sweep itself is
``_axis_margins``.)  The public home is :mod:`aerman.margins`, whose
``python -m aerman.margins MODEL.toml --tau 0.05`` prints them; the code
lives in the synthesis package so that :func:`aerman.synthesize` and
:func:`aerman.load_gains` can put them in the certificate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .certificate import zoh
from .errors import SynthesisError
from .plant import AXES, eq30_matrices

if TYPE_CHECKING:
    from ..model import Model
    from .result import Gains

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

#: Grid points per decade of the frequency sweep (before Brent refinement).
POINTS_PER_DECADE = 2000
#: Lowest swept frequency: this fraction of the slowest closed-loop mode
#: (|ln z| / dt), and at most this fraction of Nyquist.
LOW_FRACTION = 1e-3
LOW_NYQUIST_FRACTION = 1e-6
#: Highest swept interior frequency as a fraction of Nyquist (Nyquist itself,
#: where L is real, is treated exactly).
HIGH_NYQUIST_FRACTION = 1.0 - 1e-9
#: Closed-loop eigenvalues with |z| ≥ 1 − this are refused as unstable.
SCHUR_TOL = 1e-12
#: Frequencies evaluated per batched solve (bounds the memory of the sweep).
_CHUNK = 1024


class MarginsError(SynthesisError):
    """The sampled loop has no margins: it is unstable (``axes`` names the
    axes of the unstable modes) or the inputs are ill-posed."""

    def __init__(self, message: str, axes: Sequence[str] = ()):
        super().__init__(message)
        self.axes = tuple(axes)


@dataclass(frozen=True)
class AxisMargins:
    """Margins of one loop broken at the plant input of its axis.

    ``gain_margin``: the upper gain margin, the factor (≥ 1) by which the
    loop gain of this channel can grow before the sampled closed loop has a
    pole on the unit circle (``inf`` if none); ``lower_gain_margin``: the
    factor (≤ 1) it can shrink to (0 if any reduction is safe; > 0 only for a
    conditionally stable loop, e.g. roll with slow rotors); both also in dB.
    ``phase_margin`` (deg): ``arg(−L(e^{jω_c dt}))`` at the gain crossover
    ``crossover`` (rad/s) where it is smallest in magnitude; ``delay_margin``
    (s): the smallest extra loop delay that puts a pole on the unit circle,
    ``min_c φ_c / ω_c`` with φ_c ∈ [0, 2π) the phase lag that reaches −1 at
    crossover c, set at ``delay_crossover`` (rad/s).  ``phase_crossover``
    (rad/s) is where the upper gain margin is read (nan if none).  All
    crossings found are in ``gain_crossovers`` and ``phase_crossovers``.
    """

    axis: str
    gain_margin: float
    gain_margin_db: float
    lower_gain_margin: float
    lower_gain_margin_db: float
    phase_crossover: float
    phase_margin: float
    crossover: float
    delay_margin: float
    delay_crossover: float
    gain_crossovers: tuple[float, ...]
    phase_crossovers: tuple[float, ...]

    def meets(self, phase_deg: float = 45.0, delay_s: float = 0.010) -> bool:
        """Phase margin ≥ ``phase_deg`` (deg) and delay margin ≥ ``delay_s`` (s)."""
        return self.phase_margin >= phase_deg and self.delay_margin >= delay_s


@dataclass(frozen=True)
class Margins:
    """Per-axis margins of the sampled loop (``axes`` in input order), with
    the loop period ``dt`` (s), rotor time constant ``tau_rotor`` (s),
    computation delay ``delay_steps`` (samples) and the spectral radius of
    the closed loop they were computed for."""

    axes: tuple[AxisMargins, ...]
    dt: float
    tau_rotor: float
    delay_steps: int
    spectral_radius: float

    def __getitem__(self, axis: str | int) -> AxisMargins:
        if isinstance(axis, int):
            return self.axes[axis]
        for a in self.axes:
            if a.axis == axis:
                return a
        raise KeyError(axis)

    def meets(self, phase_deg: float = 45.0, delay_s: float = 0.010) -> bool:
        """Every axis has phase margin ≥ ``phase_deg`` (deg) and delay margin ≥ ``delay_s`` (s)."""
        return not self.missing(phase_deg, delay_s)

    def missing(self, phase_deg: float = 45.0, delay_s: float = 0.010) -> tuple[str, ...]:
        """Names of the axes that miss ``phase_deg`` or ``delay_s``."""
        return tuple(a.axis for a in self.axes if not a.meets(phase_deg, delay_s))

    def require(self, phase_deg: float = 45.0, delay_s: float = 0.010) -> Margins:
        """``self`` if :meth:`meets`, else :class:`MarginsError` naming each
        axis that misses and by how much."""
        bad = [a for a in self.axes if not a.meets(phase_deg, delay_s)]
        if not bad:
            return self
        parts = [
            f"{a.axis}: phase margin {a.phase_margin:.2f}°, delay margin "
            f"{1e3 * a.delay_margin:.2f} ms"
            for a in bad
        ]
        raise MarginsError(
            f"margins (tau_rotor = {self.tau_rotor:g} s, {self.delay_steps} step(s) of delay "
            f"at dt = {self.dt:g} s) below phase ≥ {phase_deg:g}° and delay ≥ "
            f"{1e3 * delay_s:g} ms: " + "; ".join(parts),
            axes=[a.axis for a in bad],
        )

    def as_dict(self) -> dict[str, Any]:
        """Plain values (floats, lists) for a ``[certificate.margins]`` table."""
        return {
            "break": "plant input, per axis, other loops closed",
            "tau_rotor": self.tau_rotor,
            "delay_steps": self.delay_steps,
            "dt": self.dt,
            "spectral_radius": self.spectral_radius,
            "axes": [a.axis for a in self.axes],
            "gain_margin": [a.gain_margin for a in self.axes],
            "lower_gain_margin": [a.lower_gain_margin for a in self.axes],
            "phase_margin_deg": [a.phase_margin for a in self.axes],
            "crossover": [a.crossover for a in self.axes],
            "delay_margin": [a.delay_margin for a in self.axes],
        }

    def table(self) -> str:
        """A Markdown table, one row per axis."""
        rows = [
            "| axis | GM | GM (dB) | lower GM | PM (deg) | ω_c (rad/s) | delay margin (ms) |",
            "|---|---|---|---|---|---|---|",
        ]
        for a in self.axes:
            lower = "—" if a.lower_gain_margin == 0.0 else f"{a.lower_gain_margin:.4g}"
            rows.append(
                f"| {a.axis} | {a.gain_margin:.4g} | {a.gain_margin_db:.2f} | {lower} | "
                f"{a.phase_margin:.2f} | {a.crossover:.4g} | {1e3 * a.delay_margin:.2f} |"
            )
        return "\n".join(rows)


@dataclass(frozen=True)
class SampledLoop:
    """The augmented discrete system ``ξ_{k+1} = Φ ξ_k + Γ u_k``, ``y_k = C ξ_k``
    (``y = K x``: the controller's output, channel by channel), with
    ``ξ = (x, ν_delivered if τ > 0, the delay line of u)``.  The loop closed
    on every channel is ``u = y``; ``state_axis[s]`` is the input channel
    state s belongs to (−1: none); the first ``n_plant`` states are the
    plant's (x and ν_delivered), then ``delay_steps`` blocks of m delayed
    commands, newest first."""

    Phi: FloatArray
    Gamma: FloatArray
    C: FloatArray
    state_axis: tuple[int, ...]
    n_plant: int
    delay_steps: int

    def closed(self, open_channel: int | None = None) -> FloatArray:
        """Φ with every loop closed except ``open_channel``."""
        S = np.eye(self.Gamma.shape[1])
        if open_channel is not None:
            S[open_channel, open_channel] = 0.0
        out: FloatArray = self.Phi + self.Gamma @ S @ self.C
        return out


def _check_inputs(
    A: FloatArray, B: FloatArray, K: FloatArray, dt: float, tau_rotor: float, delay_steps: int
) -> None:
    n = A.shape[0] if A.ndim == 2 else -1
    if A.shape != (n, n) or B.ndim != 2 or B.shape[0] != n or K.shape != (B.shape[1], n):
        raise MarginsError(
            f"shapes: need A (n, n), B (n, m), K (m, n); got {A.shape}, {B.shape}, {K.shape}"
        )
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(K))):
        raise MarginsError("A, B and K must be finite")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise MarginsError(f"dt: must be a positive loop period in s, got {dt!r}")
    if not (isinstance(tau_rotor, (int, float)) and math.isfinite(tau_rotor) and tau_rotor >= 0):
        raise MarginsError(f"tau_rotor: must be a time constant ≥ 0 in s, got {tau_rotor!r}")
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or delay_steps < 0:
        raise MarginsError(f"delay_steps: must be an integer ≥ 0, got {delay_steps!r}")


def _state_channels(A: FloatArray, B: FloatArray) -> list[int]:
    """Channel of each plant state: the input that reaches it through the
    fewest integrations (A^k B), largest entry first (−1 if none does)."""
    n = B.shape[0]
    out = [-1] * n
    R = B.copy()
    for _ in range(n):
        scale = float(np.max(np.abs(R))) if R.size else 0.0
        for s in range(n):
            if out[s] < 0 and scale > 0 and np.max(np.abs(R[s])) > 1e-12 * scale:
                out[s] = int(np.argmax(np.abs(R[s])))
        if min(out) >= 0:
            break
        R = A @ R
    return out


def sampled_loop(
    A: FloatArray,
    B: FloatArray,
    K: FloatArray,
    dt: float,
    tau_rotor: float = 0.0,
    delay_steps: int = 1,
    lead: tuple[float, float] | None = None,
) -> SampledLoop:
    """The sampled loop of ``ẋ = A x + B ν``, ``τ ν̇ = u_held − ν`` (or
    ``ν = u_held`` for τ = 0), ``u_k = K x_{k − delay_steps}``, zero-order hold
    at ``dt`` (s).  The hold is applied to the lag and the plant together, so
    the discretisation is exact for this linear model.

    ``lead = (τ_m, τ_L)``: the controller's rotor lead on its own rotor model
    of time constant τ_m (docs/derivations.md#lead) between the delayed
    command ``u`` and the hold: ``c = ŵ + G (u − ŵ)``,
    ``ŵ⁺ = a_m ŵ + (1 − a_m) c``, ``G = (1 − a_L) / (1 − a_m)``,
    ``a = e^{−dt/τ}``; the plant's lag is ``tau_rotor`` (the truth, which
    may differ from τ_m).  Ignored unless ``0 < τ_L < τ_m``."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    K = np.asarray(K, dtype=float)
    _check_inputs(A, B, K, dt, tau_rotor, delay_steps)
    n, m = B.shape
    chans = _state_channels(A, B)
    if tau_rotor > 0:
        Ac = np.zeros((n + m, n + m))
        Ac[:n, :n] = A
        Ac[:n, n:] = B
        Ac[n:, n:] = -np.eye(m) / tau_rotor
        Bc = np.zeros((n + m, m))
        Bc[n:, :] = np.eye(m) / tau_rotor
        Phi_p, Gamma_p = zoh(Ac, Bc, float(dt))
        chans += list(range(m))
    else:
        Phi_p, Gamma_p = zoh(A, B, float(dt))
    if lead is not None and 0.0 < lead[1] < lead[0]:
        a_m, a_l = math.exp(-dt / lead[0]), math.exp(-dt / lead[1])
        gain = (1.0 - a_l) / (1.0 - a_m)
        npl0 = Phi_p.shape[0]
        Phi_l = np.zeros((npl0 + m, npl0 + m))
        Phi_l[:npl0, :npl0] = Phi_p
        Phi_l[:npl0, npl0:] = Gamma_p * (1.0 - gain)
        Phi_l[npl0:, npl0:] = np.eye(m) * a_l  # a_m + (1 − a_m)(1 − G)
        Gamma_l = np.vstack([Gamma_p * gain, np.eye(m) * (1.0 - a_m) * gain])
        Phi_p, Gamma_p = Phi_l, Gamma_l
        chans += list(range(m))
    npl = Phi_p.shape[0]
    N = npl + delay_steps * m
    Phi = np.zeros((N, N))
    Gamma = np.zeros((N, m))
    Phi[:npl, :npl] = Phi_p
    if delay_steps == 0:
        Gamma[:npl, :] = Gamma_p
    else:
        # delay line q_1 … q_d: q_1 ← u_k, q_{j+1} ← q_j, the plant is driven by q_d
        Gamma[npl : npl + m, :] = np.eye(m)
        Phi[:npl, N - m :] = Gamma_p
        for j in range(1, delay_steps):
            r = npl + j * m
            Phi[r : r + m, r - m : r] = np.eye(m)
        chans += list(range(m)) * delay_steps
    C = np.zeros((m, N))
    C[:, :n] = K
    return SampledLoop(
        Phi=Phi, Gamma=Gamma, C=C, state_axis=tuple(chans), n_plant=npl, delay_steps=delay_steps
    )


def _check_stable(loop: SampledLoop, names: Sequence[str], what: str) -> ComplexArray:
    """Eigenvalues of the closed loop; raises naming the axes of the
    unstable modes (largest share of each eigenvector) unless all |z| < 1."""
    ev = np.linalg.eigvals(loop.closed())
    mag = np.abs(ev)
    rho = float(np.max(mag)) if mag.size else 0.0
    if math.isfinite(rho) and rho < 1.0 - SCHUR_TOL:
        out: ComplexArray = ev.astype(complex)
        return out
    ev, V = np.linalg.eig(loop.closed())
    mag = np.abs(ev)
    chans = np.asarray(loop.state_axis)
    bad: list[str] = []
    for k in np.flatnonzero(~(mag < 1.0 - SCHUR_TOL)):
        w = np.abs(V[:, k]) ** 2
        share = [float(np.sum(w[chans == i])) for i in range(len(names))]
        name = names[int(np.argmax(share))]
        if name not in bad:
            bad.append(name)
    raise MarginsError(
        f"the sampled closed loop ({what}) is unstable: spectral radius {rho:.6g} ≥ 1, "
        f"unstable modes in axis {', '.join(bad)}; it has no margins",
        axes=bad,
    )


def _path_states(
    Phi: FloatArray, b: FloatArray, c: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Restriction of (Φ, b, c) to the states on a path from b to c in the
    sparsity graph of Φ.  Exact: ``c Φ^k b`` sums over such paths only, so
    the transfer function is unchanged (with decoupled axes it keeps the
    channel's own states)."""
    G = Phi != 0

    def closure(start: NDArray[np.bool_], adj: NDArray[np.bool_]) -> NDArray[np.bool_]:
        seen = start.copy()
        while True:
            nxt = seen | np.any(adj[:, seen], axis=1)
            if np.array_equal(nxt, seen):
                return seen
            seen = nxt

    keep = np.flatnonzero(closure(b != 0, G) & closure(c != 0, G.T))
    return Phi[np.ix_(keep, keep)], b[keep], c[keep]


def _return_ratio(
    Phi_i: FloatArray, b: FloatArray, c: FloatArray, dt: float, delay: int
) -> tuple[Callable[[FloatArray], ComplexArray], Callable[[float], complex]]:
    """``L(ω) = −z^-delay c (zI − Φ_i)⁻¹ b`` at ``z = e^{jω dt}``, as a
    vectorised and a scalar function."""
    N = Phi_i.shape[0]
    eye = np.eye(N)
    bc = b.astype(complex)

    def many(w: FloatArray) -> ComplexArray:
        out = np.empty(w.size, dtype=complex)
        for s in range(0, w.size, _CHUNK):
            z = np.exp(1j * w[s : s + _CHUNK] * dt)
            M = z[:, None, None] * eye[None, :, :] - Phi_i[None, :, :]
            rhs = np.broadcast_to(bc, (z.size, N))[:, :, None]
            out[s : s + _CHUNK] = -(np.linalg.solve(M, rhs)[:, :, 0] @ c) * z**-delay
        return out

    def one(w: float) -> complex:
        z = complex(np.exp(1j * w * dt))
        return complex(-(c @ np.linalg.solve(z * eye - Phi_i, bc)) * z**-delay)

    return many, one


def _db(ratio: float) -> float:
    if ratio == 0.0:
        return -math.inf
    return 20.0 * math.log10(ratio)


def _axis_margins(loop: SampledLoop, i: int, name: str, dt: float, w_lo: float) -> AxisMargins:
    # Channel i's own delay line is a pure z^-d once loop i is open: the loop
    # is broken where it meets the plant, and z^-d is applied analytically
    # (the same return ratio, the delay line being in series in channel i).
    Phi_i = loop.closed(open_channel=i)
    d, m = loop.delay_steps, loop.Gamma.shape[1]
    b, c = loop.Gamma[:, i], loop.C[i]
    if d > 0:
        b = Phi_i[:, loop.n_plant + (d - 1) * m + i]  # oldest command into the plant
        own = [loop.n_plant + j * m + i for j in range(d)]
        rest = np.setdiff1d(np.arange(Phi_i.shape[0]), own)
        Phi_i, b, c = Phi_i[np.ix_(rest, rest)], b[rest], c[rest]
    Phi_i, b, c = _path_states(Phi_i, b, c)
    many, one = _return_ratio(Phi_i, b, c, dt, d)
    w_nyq = math.pi / dt
    w_hi = HIGH_NYQUIST_FRACTION * w_nyq
    decades = math.log10(w_hi / w_lo)
    grid = np.logspace(math.log10(w_lo), math.log10(w_hi), int(decades * POINTS_PER_DECADE) + 2)
    Lg = many(grid)

    def logmag(w: float) -> float:
        return math.log(abs(one(w)))

    def imag(w: float) -> float:
        return one(w).imag

    # gain crossovers |L| = 1
    f = np.log(np.abs(Lg))
    wc: list[float] = []
    for k in np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) <= 0):
        r = float(brentq(logmag, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-13))
        if not wc or not math.isclose(r, wc[-1], rel_tol=1e-9):
            wc.append(r)
    # phase crossovers: L real negative (arg L = −180° mod 360°), Nyquist included
    wp: list[float] = []
    mags: list[float] = []
    g = Lg.imag
    for k in np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) <= 0):
        if Lg.real[k] >= 0 and Lg.real[k + 1] >= 0:
            continue
        r = float(brentq(imag, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-13))
        Lr = one(r)
        if Lr.real < 0 and (not wp or not math.isclose(r, wp[-1], rel_tol=1e-9)):
            wp.append(r)
            mags.append(abs(Lr))
    L_nyq = one(w_nyq)
    if L_nyq.real < 0:
        wp.append(w_nyq)
        mags.append(abs(L_nyq))
    ratios = [1.0 / a for a in mags]
    upper = [(q, w) for q, w in zip(ratios, wp, strict=True) if q > 1.0]
    lower = [q for q in ratios if q < 1.0]
    gm, w_gm = min(upper) if upper else (math.inf, math.nan)
    lgm = max(lower) if lower else 0.0
    # phase and delay margins at the gain crossovers
    pm, w_pm, dm, w_dm = math.inf, math.nan, math.inf, math.nan
    for w in wc:
        p = math.degrees(float(np.angle(-one(w))))  # (−180, 180]
        if abs(p) < abs(pm):
            pm, w_pm = p, w
        lag = math.radians(p if p >= 0 else p + 360.0)
        if lag / w < dm:
            dm, w_dm = lag / w, w
    return AxisMargins(
        axis=name,
        gain_margin=gm,
        gain_margin_db=_db(gm),
        lower_gain_margin=lgm,
        lower_gain_margin_db=_db(lgm),
        phase_crossover=w_gm,
        phase_margin=pm,
        crossover=w_pm,
        delay_margin=dm,
        delay_crossover=w_dm,
        gain_crossovers=tuple(wc),
        phase_crossovers=tuple(wp),
    )


def loop_margins(
    A: FloatArray,
    B: FloatArray,
    K: FloatArray,
    dt: float,
    tau_rotor: float = 0.0,
    delay_steps: int = 1,
    names: Sequence[str] | None = None,
    lead: tuple[float, float] | None = None,
) -> Margins:
    """Per-axis margins of ``ẋ = A x + B ν`` under ``u_k = K x_k`` sampled at
    ``dt`` (s), applied ``delay_steps`` samples later through a zero-order
    hold and a rotor lag ``1/(tau_rotor s + 1)`` (s) on every input, each
    loop broken at the plant input of its axis with the others closed.

    ``K`` uses the sign of eq30 (``u = K x``, negative feedback built in).
    ``names`` label the inputs (default: x, y, z, roll, pitch, yaw for six).
    Raises :class:`MarginsError` if the sampled closed loop is not stable.
    ``lead``: the controller's rotor lead (:func:`sampled_loop`).
    """
    loop = sampled_loop(A, B, K, dt, tau_rotor, delay_steps, lead)
    m = loop.Gamma.shape[1]
    if names is None:
        names = AXES if m == len(AXES) else tuple(f"u{i}" for i in range(m))
    if len(names) != m:
        raise MarginsError(f"names: need {m} input names, got {len(names)}")
    what = f"tau_rotor = {tau_rotor:g} s, {delay_steps} step(s) of delay at dt = {dt:g} s"
    ev = _check_stable(loop, names, what)
    rho = float(np.max(np.abs(ev)))
    rates = np.abs(np.log(ev[np.abs(ev) > 1e-300])) / dt
    rates = rates[rates > 0]
    w_lo = LOW_NYQUIST_FRACTION * math.pi / dt
    if rates.size:
        w_lo = min(w_lo, LOW_FRACTION * float(np.min(rates)))
    axes = tuple(_axis_margins(loop, i, names[i], float(dt), w_lo) for i in range(m))
    return Margins(
        axes=axes,
        dt=float(dt),
        tau_rotor=float(tau_rotor),
        delay_steps=delay_steps,
        spectral_radius=rho,
    )


def design_margins(
    model: Model,
    gains: Gains,
    tau_rotor: float | None = None,
    dt: float | None = None,
    delay_steps: int = 1,
) -> Margins:
    """:func:`loop_margins` of a synthesised design: A, B of eq30, K of
    ``gains``; ``tau_rotor`` defaults to the model's ``rotors.time_constant``
    (0 if the model has none), ``dt`` to ``1 / gains.loop_rate``."""
    if tau_rotor is None:
        tau_rotor = model.rotors.time_constant
    if dt is None:
        dt = 1.0 / gains.loop_rate
    sysm = eq30_matrices(gains.sigma)
    return loop_margins(sysm.A, sysm.B, gains.K, dt, tau_rotor, delay_steps)
