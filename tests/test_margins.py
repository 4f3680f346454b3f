"""Margins of the sampled loop with rotor lag and computation delay (aerman.margins).
Over 400 lines: each margin (gain, phase, delay) is checked against an
independent sweep, a closed form and the stability boundary.

Every reference here is computed by code independent of aerman.margins:
scipy.signal (cont2discrete, dlti, dfreqresp) on a fine grid, closed forms,
and eigenvalues of closed loops built in this file.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.signal as ss
from scipy.optimize import brentq

import aerman
from aerman.gains import Gains
from aerman.margins import MarginsError, design_margins, loop_margins

Paper = tuple[aerman.Model, Gains]

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "examples" / "paper_hexarm.toml"

# The lag-unaware design the synthesis made before it required margins (roll and
# x axes, (k_p, k_d) > 0): fixed gains for the closed-form and boundary tests.
ROLL = (564.313, 41.071)
X_AXIS = (22.652, 6.767)


@pytest.fixture(scope="module")
def paper() -> Paper:
    model = aerman.load_model(PAPER)
    return model, aerman.synthesize(model)


# ---------------------------------------------------------------------------
# independent references
# ---------------------------------------------------------------------------
def siso_plant(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Continuous double integrator (e, ė) behind the lag 1/(τs+1), states (e, ė, ν)."""
    if tau == 0:
        return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / tau]])
    return A, np.array([[0.0], [0.0], [1.0 / tau]])


def scipy_siso_loop(kp: float, kd: float, tau: float, dt: float, delay: int) -> ss.dlti:
    """L(z) = z^-delay · [k_p k_d] · ZOH(plant): scipy.signal only."""
    A, B = siso_plant(tau)
    C = np.zeros((1, A.shape[0]))
    C[0, :2] = [kp, kd]
    Ad, Bd, Cd, Dd, _ = ss.cont2discrete((A, B, C, np.zeros((1, 1))), dt, method="zoh")
    num, den = ss.ss2tf(Ad, Bd, Cd, Dd)
    num = num[0][np.argmax(np.abs(num[0]) > 1e-12 * np.max(np.abs(num[0]))) :]  # exact zeros
    den = np.polymul(den, np.r_[1.0, np.zeros(delay)])
    return ss.dlti(num, den, dt=dt)


def grid(dt: float, n: int, w_lo: float = 1e-2) -> np.ndarray:
    return np.logspace(math.log10(w_lo), math.log10(math.pi / dt * (1 - 1e-7)), n)


def dfreqresp_margins(sys: ss.dlti, dt: float) -> dict[str, float]:
    w = grid(dt, 400_000)
    return sweep_margins(w, ss.dfreqresp(sys, w=w * dt)[1])


def sweep_margins(w: np.ndarray, H: np.ndarray) -> dict[str, float]:
    """Margins read off a fine frequency grid (crossings by linear interpolation)."""
    lm = np.log(np.abs(H))
    ph = np.unwrap(np.angle(H))
    ph -= 2 * math.pi * round((ph[0] + math.pi) / (2 * math.pi))  # start near -180°
    # crossover (take the last one: |L| falls through 1 once for these loops)
    ks = np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))
    assert ks.size == 1
    k = int(ks[0])
    t = lm[k] / (lm[k] - lm[k + 1])
    wc = w[k] + t * (w[k + 1] - w[k])
    pm = math.degrees(ph[k] + t * (ph[k + 1] - ph[k]) + math.pi)
    # upper gain margin: first time the phase falls to -180° after the crossover
    below = np.flatnonzero((ph[:-1] > -math.pi) & (ph[1:] <= -math.pi) & (w[:-1] > wc))
    j = int(below[0])
    t = (ph[j] + math.pi) / (ph[j] - ph[j + 1])
    gm = 1.0 / math.exp(lm[j] + t * (lm[j + 1] - lm[j]))
    return {"pm": pm, "wc": wc, "dm": math.radians(pm) / wc, "gm": gm}


def eq30_axis_gains(K: np.ndarray) -> list[tuple[float, float]]:
    """(k_p, k_d) > 0 per axis; asserts K is the decoupled PD law (so the
    per-axis SISO loops of the references are the loops with the others closed)."""
    pairs = [(0, 3), (1, 4), (2, 5), (6, 9), (7, 10), (8, 11)]
    mask = np.zeros_like(K, dtype=bool)
    for i, (p, d) in enumerate(pairs):
        mask[i, p] = mask[i, d] = True
    assert np.all(K[~mask] == 0.0)
    return [(-K[i, p], -K[i, d]) for i, (p, d) in enumerate(pairs)]


def siso_closed_radius(kp: float, kd: float, tau: float, dt: float, delay: int) -> float:
    """Spectral radius of the sampled SISO loop with `delay` samples, built here."""
    A, B = siso_plant(tau)
    Ad, Bd, *_ = ss.cont2discrete((A, B, np.eye(A.shape[0]), 0 * B), dt, method="zoh")
    n = A.shape[0]
    N = n + delay
    M = np.zeros((N, N))
    M[:n, :n] = Ad
    k = np.zeros(n)
    k[:2] = [-kp, -kd]
    if delay == 0:
        M[:n, :n] += np.outer(Bd[:, 0], k)
    else:
        M[n, :n] = k  # newest command
        M[:n, N - 1] = Bd[:, 0]  # oldest drives the plant
        for j in range(1, delay):
            M[n + j, n + j - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def first_root(f: Callable[[float], float], grid: np.ndarray) -> float:
    """First sign change of f on the grid, refined by brentq."""
    v = np.array([f(w) for w in grid])
    k = int(np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0])
    return float(brentq(f, grid[k], grid[k + 1], xtol=1e-14))


def siso(kp: float, kd: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, B = siso_plant(0.0)
    return A, B, np.array([[-kp, -kd]])


# ---------------------------------------------------------------------------
# (1) agreement with an independent scipy.signal sweep
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("tau", [0.0, 0.02, 0.05])
def test_default_design_agrees_with_scipy_signal_sweep(paper: Paper, tau: float) -> None:
    model, gains = paper
    mg = design_margins(model, gains, tau_rotor=tau)
    for (kp, kd), am in zip(eq30_axis_gains(gains.K), mg.axes, strict=True):
        ref = dfreqresp_margins(scipy_siso_loop(kp, kd, tau, 1e-3, 1), 1e-3)
        # 1 % is the requirement; the measured agreement is ~5e-10
        assert am.phase_margin == pytest.approx(ref["pm"], rel=0.01)
        assert am.crossover == pytest.approx(ref["wc"], rel=0.01)
        assert am.delay_margin == pytest.approx(ref["dm"], rel=0.01)
        assert am.gain_margin == pytest.approx(ref["gm"], rel=0.01)
        assert am.lower_gain_margin == 0.0


def test_coupled_gain_other_loops_closed_agrees_with_scipy_statespace() -> None:
    """A K with cross terms: loop i broken, the other five closed, built as a
    scipy StateSpace here (cont2discrete) and swept here (dfreqresp would go
    through an ill-conditioned 24th-order zpk form)."""
    rng = np.random.default_rng(3)
    sysm = aerman.synthesis.eq30_matrices(1.0)
    A, B = sysm.A, sysm.B
    K = np.zeros((6, 12))
    for i, (p, d) in enumerate([(0, 3), (1, 4), (2, 5), (6, 9), (7, 10), (8, 11)]):
        kp, kd = [X_AXIS, X_AXIS, X_AXIS, ROLL, ROLL, X_AXIS][i]
        K[i, p], K[i, d] = -kp, -kd
    K += 0.02 * rng.standard_normal((6, 12)) * np.abs(K).max(axis=1, keepdims=True)
    tau, dt = 0.02, 1e-3
    mg = loop_margins(A, B, K, dt, tau_rotor=tau, delay_steps=1)
    n, m = 12, 6
    Ac = np.block([[A, B], [np.zeros((m, n)), -np.eye(m) / tau]])
    Bc = np.vstack([np.zeros((n, m)), np.eye(m) / tau])
    Ad, Bd, *_ = ss.cont2discrete((Ac, Bc, np.eye(n + m), np.zeros((n + m, m))), dt)
    # state (plant 18, delay line 6): q ← u, plant driven by q
    Phi = np.block([[Ad, Bd], [np.zeros((m, n + m + m))]])
    Gam = np.vstack([np.zeros((n + m, m)), np.eye(m)])
    Cy = np.hstack([K, np.zeros((m, m + m))])
    for i, am in enumerate(mg.axes):
        others = np.eye(m)
        others[i, i] = 0.0
        sys = ss.StateSpace(Phi + Gam @ others @ Cy, Gam[:, [i]], -Cy[[i]], 0.0, dt=dt)
        w = grid(dt, 20_000)
        z = np.exp(1j * w * dt)
        H = np.concatenate(
            [
                (
                    sys.C
                    @ np.linalg.solve(
                        zc[:, None, None] * np.eye(sys.A.shape[0]) - sys.A,
                        np.broadcast_to(sys.B, (zc.size, *sys.B.shape)),
                    )
                )[:, 0, 0]
                for zc in np.array_split(z, 20)
            ]
        )
        ref = sweep_margins(w, H)
        assert am.phase_margin == pytest.approx(ref["pm"], rel=0.01)
        assert am.delay_margin == pytest.approx(ref["dm"], rel=0.01)
        assert am.gain_margin == pytest.approx(ref["gm"], rel=0.01)


# ---------------------------------------------------------------------------
# (2) analytic cases
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("delay", [0, 1, 3])
def test_discrete_double_integrator_closed_form(delay: int) -> None:
    """ZOH double integrator under u = -(k_p e + k_d ė):
    L(z) = z^-d (k_p dt²(z+1)/2 + k_d dt (z-1)) / (z-1)²  (by hand)."""
    kp, kd, dt = 4.0, 3.0, 0.01

    def L(w: float) -> complex:
        z = complex(np.exp(1j * w * dt))
        return complex(z**-delay * (kp * dt**2 * (z + 1) / 2 + kd * dt * (z - 1)) / (z - 1) ** 2)

    wc = brentq(lambda w: abs(L(w)) - 1.0, 0.1, 100.0, xtol=1e-14)
    pm = math.degrees(np.angle(-L(wc)))
    # phase crossover: at Nyquist (L(-1) = -k_d dt / 2 < 0) without delay
    w_nyq = math.pi / dt
    wp = w_nyq if delay == 0 else first_root(lambda w: L(w).imag, np.linspace(wc, w_nyq, 10_001))
    am = loop_margins(*siso(kp, kd), dt, delay_steps=delay, names=["e"])["e"]
    assert am.crossover == pytest.approx(wc, rel=1e-9)
    assert am.phase_margin == pytest.approx(pm, rel=1e-9)
    assert am.delay_margin == pytest.approx(math.radians(pm) / wc, rel=1e-9)
    assert am.gain_margin == pytest.approx(1.0 / abs(L(wp)), rel=1e-7)


@pytest.mark.parametrize(("kp", "kd", "tau", "delay"), [(1.0, 1.0, 0.0, 0), (*ROLL, 0.02, 1)])
def test_continuous_limit(kp: float, kd: float, tau: float, delay: int) -> None:
    """dt → 0: the sampled loop is the continuous L(s) = (k_p + k_d s) e^{-sT} /
    (s²(τs+1)) with T = (delay + 1/2) dt (the hold is half a sample), up to
    aliasing of relative order (ω dt)²."""
    dt = 1e-4
    T = (delay + 0.5) * dt

    def L(w: float) -> complex:
        s = 1j * w
        return complex((kp + kd * s) * np.exp(-s * T) / (s**2 * (tau * s + 1)))

    wc = brentq(lambda w: abs(L(w)) - 1.0, 0.01, 1e3, xtol=1e-14)
    pm = math.degrees(np.angle(-L(wc)))
    am = loop_margins(*siso(kp, kd), dt, tau_rotor=tau, delay_steps=delay, names=["e"])["e"]
    err = (wc * dt) ** 2  # expected relative discretisation error
    assert am.crossover == pytest.approx(wc, rel=10 * err)
    assert am.phase_margin == pytest.approx(pm, rel=10 * err)
    if tau == 0.0 and delay == 0:
        # textbook: PM = atan(k_d ω_c / k_p), ω_c² = (k_d² + √(k_d⁴ + 4k_p²)) / 2
        w0 = math.sqrt((kd**2 + math.sqrt(kd**4 + 4 * kp**2)) / 2)
        assert am.crossover == pytest.approx(w0, rel=1e-6)
        # the half-sample hold costs ω_c dt / 2 rad of phase
        pm0 = math.degrees(math.atan(kd * w0 / kp) - w0 * dt / 2)
        assert am.phase_margin == pytest.approx(pm0, abs=1e-5)
    else:
        wp = first_root(lambda w: L(w).imag, np.linspace(wc, 1e4, 100_001))
        assert am.gain_margin == pytest.approx(1.0 / abs(L(wp)), rel=10 * (wp * dt) ** 2)


def test_conditionally_stable_lower_gain_margin() -> None:
    """Triple integrator, u = -(k0 x + k1 ẋ + k2 ẍ) with s³+3s²+3s+1 = (s+1)³:
    s³ + g(k2 s² + k1 s + k0) is stable iff g > k0/(k1 k2) = 1/9 (Routh), so the
    lower gain margin is 1/9 in the continuous limit."""
    A = np.diag([1.0, 1.0], 1)
    B = np.array([[0.0], [0.0], [1.0]])
    K = np.array([[-1.0, -3.0, -3.0]])
    dt = 1e-4
    am = loop_margins(A, B, K, dt, delay_steps=0, names=["u"])["u"]
    assert am.lower_gain_margin == pytest.approx(1 / 9, rel=1e-3)  # measured 1.4e-5 off
    assert am.lower_gain_margin_db == pytest.approx(20 * math.log10(1 / 9), rel=1e-3)
    Ad, Bd, *_ = ss.cont2discrete((A, B, np.eye(3), np.zeros((3, 1))), dt)

    def radius(g: float) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(Ad + g * Bd @ K))))

    assert radius(1.01 * am.lower_gain_margin) < 1.0
    assert radius(0.99 * am.lower_gain_margin) > 1.0
    assert radius(0.99 * am.gain_margin) < 1.0
    assert radius(1.01 * am.gain_margin) > 1.0


# ---------------------------------------------------------------------------
# (3) the margins are the distance to the stability boundary
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kp", "kd", "tau", "dt"), [(*ROLL, 0.02, 2.5e-4), (*ROLL, 0.0, 2.5e-4), (*X_AXIS, 0.05, 1e-3)]
)
def test_delay_margin_is_the_stability_boundary(
    kp: float, kd: float, tau: float, dt: float
) -> None:
    """0.9 x / 1.1 x the delay margin as extra samples (each 1.7 % of roll's
    15 ms and 0.9 % of x's 110 ms: fine enough for a 10 % step)."""
    am = loop_margins(*siso(kp, kd), dt, tau_rotor=tau, delay_steps=1, names=["a"])["a"]
    stable = math.floor(0.9 * am.delay_margin / dt)
    unstable = math.ceil(1.1 * am.delay_margin / dt)
    assert siso_closed_radius(kp, kd, tau, dt, 1 + stable) < 1.0
    assert siso_closed_radius(kp, kd, tau, dt, 1 + unstable) > 1.0
    loop_margins(*siso(kp, kd), dt, tau_rotor=tau, delay_steps=1 + stable, names=["a"])
    with pytest.raises(MarginsError, match="unstable"):
        loop_margins(*siso(kp, kd), dt, tau_rotor=tau, delay_steps=1 + unstable, names=["a"])


@pytest.mark.parametrize("tau", [0.0, 0.03])
def test_gain_margin_is_the_stability_boundary(tau: float) -> None:
    kp, kd = ROLL
    dt = 1e-3
    am = loop_margins(*siso(kp, kd), dt, tau_rotor=tau, names=["a"])["a"]
    assert (
        siso_closed_radius(0.99 * am.gain_margin * kp, 0.99 * am.gain_margin * kd, tau, dt, 1) < 1.0
    )
    assert (
        siso_closed_radius(1.01 * am.gain_margin * kp, 1.01 * am.gain_margin * kd, tau, dt, 1) > 1.0
    )


def test_default_design_delay_boundary(paper: Paper) -> None:
    """The whole 6-axis loop at 1 kHz: pitch has the smallest delay margin at
    30 ms (21.74 ms), roll the next (21.91 ms)."""
    model, gains = paper
    mg = design_margins(model, gains, tau_rotor=0.03)
    dm = min(a.delay_margin for a in mg.axes)
    assert mg["pitch"].delay_margin == dm
    design_margins(model, gains, 0.03, delay_steps=1 + math.floor(0.9 * dm / 1e-3))
    design_margins(model, gains, 0.03, delay_steps=1 + 21)  # just below both
    with pytest.raises(MarginsError) as e:
        design_margins(model, gains, 0.03, delay_steps=1 + math.ceil(1.1 * dm / 1e-3))
    assert set(e.value.axes) == {"pitch", "roll"}
    with pytest.raises(MarginsError) as e:
        design_margins(model, gains, 0.03, delay_steps=1 + 22)  # past both 21.74 and 21.91 ms
    assert set(e.value.axes) == {"pitch", "roll"}


# ---------------------------------------------------------------------------
# (4) the default design of the paper platform (docs/margins.md)
# ---------------------------------------------------------------------------
# measured: tau -> axis -> (GM, PM deg, delay margin ms).  The model has no
# time constant, so the design is made for a nominal 30 ms with PM ≥ 30°.
MEASURED = {
    0.02: {
        "x": (126.0, 58.82, 184.87),
        "z": (126.0, 58.82, 184.87),
        "roll": (19.30, 40.31, 26.55),
        "pitch": (19.19, 40.19, 26.37),
        "yaw": (78.10, 54.74, 110.75),
    },
    0.03: {
        "x": (122.1, 55.62, 175.93),
        "z": (122.1, 55.62, 175.93),
        "roll": (16.96, 30.66, 21.91),
        "pitch": (16.85, 30.53, 21.74),
        "yaw": (74.38, 49.92, 102.44),
    },
    0.05: {
        "x": (115.0, 49.47, 159.42),
        "z": (115.0, 49.47, 159.42),
        "roll": (12.40, 17.64, 14.52),
        "pitch": (12.29, 17.51, 14.36),
        "yaw": (67.38, 41.15, 87.77),
    },
}
MISSING = {
    0.02: ("roll", "pitch"),
    0.03: ("roll", "pitch"),
    0.05: ("roll", "pitch", "yaw"),
}


@pytest.mark.parametrize("tau", sorted(MEASURED))
def test_default_design_margins(paper: Paper, tau: float) -> None:
    model, gains = paper
    mg = design_margins(model, gains, tau_rotor=tau)
    assert mg.tau_rotor == tau and mg.delay_steps == 1 and mg.dt == 1e-3
    for name, (gm, pm, dm) in MEASURED[tau].items():
        a = mg[name]
        # 0.2 % / 0.05°: the table is printed to 4 digits; the design is deterministic
        assert a.gain_margin == pytest.approx(gm, rel=2e-3)
        assert a.phase_margin == pytest.approx(pm, abs=0.05)
        assert 1e3 * a.delay_margin == pytest.approx(dm, rel=2e-3)
    assert mg["x"].phase_margin == pytest.approx(mg["y"].phase_margin, rel=1e-9)
    # the default design keeps 30° at 30 ms, not 45° (that needs the model's τ)
    assert mg.missing() == MISSING[tau]
    assert not mg.meets()
    assert mg.meets(phase_deg=17.0, delay_s=0.010)
    assert mg.require(phase_deg=0.0, delay_s=0.0) is mg
    with pytest.raises(MarginsError, match="pitch: phase margin") as e:
        mg.require()
    assert e.value.axes == MISSING[tau]


def test_default_design_ideal_rotors_and_slow_rotors(paper: Paper) -> None:
    model, gains = paper
    mg = design_margins(model, gains)  # the model has no time constant: ideal rotors
    assert mg.tau_rotor == 0.0
    assert mg.meets()
    assert min(a.phase_margin for a in mg.axes) == pytest.approx(64.79, abs=0.05)  # yaw
    assert min(a.delay_margin for a in mg.axes) == pytest.approx(40.94e-3, rel=2e-3)  # pitch
    design_margins(model, gains, tau_rotor=0.08)  # stable up to 100.15 ms
    with pytest.raises(MarginsError, match="roll, pitch") as e:
        design_margins(model, gains, tau_rotor=0.12)
    assert e.value.axes == ("roll", "pitch")
    assert isinstance(e.value, aerman.SynthesisError)


def test_as_dict_and_table(paper: Paper) -> None:
    model, gains = paper
    mg = design_margins(model, gains, tau_rotor=0.02)
    d = mg.as_dict()
    assert d["axes"] == ["x", "y", "z", "roll", "pitch", "yaw"]
    assert d["delay_margin"][4] == mg["pitch"].delay_margin
    assert len(mg.table().splitlines()) == 8


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"tau_rotor": -0.01}, "tau_rotor"),
        ({"tau_rotor": math.nan}, "tau_rotor"),
        ({"dt": 0.0}, "dt"),
        ({"delay_steps": -1}, "delay_steps"),
        ({"delay_steps": 1.5}, "delay_steps"),
    ],
)
def test_refuses_bad_inputs(kw: dict[str, Any], msg: str) -> None:
    args = {"dt": 1e-3, "tau_rotor": 0.0, "delay_steps": 1, **kw}
    with pytest.raises(MarginsError, match=msg):
        loop_margins(*siso(*X_AXIS), **args)
    with pytest.raises(MarginsError, match="shapes"):
        loop_margins(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), 1e-3)


# ---------------------------------------------------------------------------
# (5) the margins in the certificate of aerman.synthesize
# ---------------------------------------------------------------------------
SLOW = ROOT / "examples" / "paper_hexarm_50ms.toml"


@pytest.fixture(scope="module")
def slow() -> Paper:
    model = aerman.load_model(SLOW)
    return model, aerman.synthesize(model)


def _certificate_agrees_with_scipy(gains: Gains) -> None:
    mg = gains.margins
    assert mg is not None
    for (kp, kd), am in zip(eq30_axis_gains(gains.K), mg.axes, strict=True):
        ref = dfreqresp_margins(scipy_siso_loop(kp, kd, mg.tau_rotor, mg.dt, mg.delay_steps), mg.dt)
        # 1 % is the requirement (measured ~1e-9, as for the sweeps above)
        assert am.phase_margin == pytest.approx(ref["pm"], rel=0.01)
        assert am.crossover == pytest.approx(ref["wc"], rel=0.01)
        assert am.delay_margin == pytest.approx(ref["dm"], rel=0.01)
        assert am.gain_margin == pytest.approx(ref["gm"], rel=0.01)


def test_certificate_margins_of_the_default_design(paper: Paper) -> None:
    """No time constant in the model: the certificate holds the margins at a
    nominal 30 ms, ≥ 30° and ≥ 10 ms (roll 30.66°, pitch 30.53° measured),
    and agrees with the scipy.signal sweep."""
    _, gains = paper
    mg, req = gains.margins, gains.margin_requirement
    assert mg is not None and req is not None
    assert (mg.tau_rotor, mg.delay_steps, mg.dt) == (0.03, 1, 1e-3)
    assert (req.phase_deg, req.delay_s) == (30.0, 0.010) and req.source.startswith("nominal")
    assert mg.meets(30.0, 0.010)
    assert min(a.phase_margin for a in mg.axes) == pytest.approx(30.53, abs=0.05)
    _certificate_agrees_with_scipy(gains)


def test_certificate_margins_with_50ms_rotors(slow: Paper) -> None:
    """τ = 50 ms in the model: every axis ≥ 45° and ≥ 10 ms at 50 ms (the
    search narrows roll and pitch, then x and y through the attitude loop;
    measured min 45.2°, x and y 45.8° / 45.2° through it), and the figures
    agree with the scipy.signal sweep."""
    from aerman.synthesis.cascade import cascade_margins

    model, gains = slow
    mg = gains.margins
    assert mg is not None and mg.tau_rotor == 0.05 == model.rotors.time_constant
    assert mg.meets(45.0, 0.010)
    assert 45.0 <= min(a.phase_margin for a in mg.axes) < 47.0  # the search stops near 45°
    scale = gains.constraints["radius_scale"]
    assert all(s < 0.9 for s in scale[3:5]) and all(s < 0.9 for s in scale[:2]), scale
    assert gains.constraints["damping"] == 0.95  # the lagged rules (docs/synthesis.md#lagged)
    casc = cascade_margins(gains.K, 0.05, 1e-3)
    assert all(45.0 <= m.phase_margin < 47.0 and m.delay_margin >= 0.010 for m in casc.values())
    _certificate_agrees_with_scipy(gains)


def test_synthesize_takes_tau_rotor_and_delay_steps(paper: Paper) -> None:
    """tau_rotor overrides the model's; delay_steps enters the loop."""
    model, _ = paper
    g = aerman.synthesize(model, tau_rotor=0.02, delay_steps=2)
    assert g.margins is not None and g.margins.delay_steps == 2
    assert g.margins.tau_rotor == 0.02 and g.margins.meets(45.0, 0.010)
    with pytest.raises(aerman.SynthesisError, match="delay_steps"):
        aerman.synthesize(model, delay_steps=-1)
    with pytest.raises(aerman.SynthesisError, match="tau_rotor"):
        aerman.synthesize(model, tau_rotor=-0.01)


def test_unmeetable_requests_are_refused_naming_the_axis(paper: Paper, slow: Paper) -> None:
    """τ = 0.5 s on the paper platform: no certified design keeps the margins
    (roll and pitch are unstable until narrowed past what Theorem II can
    certify).  A forced bandwidth (the rotor-limit discs given explicitly)
    with 50 ms rotors: refused naming roll and pitch with their margins."""
    model, _ = paper
    with pytest.raises(MarginsError, match="roll") as e:
        aerman.synthesize(model, tau_rotor=0.5)
    assert "roll" in e.value.axes and "pitch" in e.value.axes
    slow_model, _ = slow
    wide = [4.76, 4.76, 4.93, 31.18, 33.50, 5.62]  # the auto discs of the paper platform
    with pytest.raises(MarginsError, match=r"roll: phase margin \d+\.\d+°") as e:
        aerman.synthesize(slow_model, radius=wide)
    assert {"roll", "pitch"} <= set(e.value.axes)
    assert isinstance(e.value, aerman.SynthesisError)


def test_cascade_margin_agrees_with_scipy_and_the_closed_form() -> None:
    """synthesis.cascade against independent code. (1) No delay (dt = 1 µs,
    d = 0): L(s) = (k_d s + k_p)(k_d,a s + k_p,a) / (s² (τ s³ + s² + k_d,a s
    + k_p,a)) by scipy.signal.freqs; phase margin and crossover agree to 1 %
    (measured 6e-6). (2) A very stiff attitude loop with ideal rotors: the
    textbook PD margin of a double integrator, ω_c² = (k_d² + √(k_d⁴ +
    4k_p²))/2, PM = atan(k_d ω_c / k_p), to 0.5 % (measured 2e-5)."""
    from aerman.synthesis.cascade import cascade_margin

    kp, kd, ka, kda, tau = 8.0, 4.0, 35.0, 13.7, 0.05
    m = cascade_margin((kp, kd), (ka, kda), tau, 1e-6, 0)
    num = np.polymul([kd, kp], [kda, ka])
    den = np.polymul([1.0, 0.0, 0.0], [tau, 1.0, kda, ka])
    w = np.logspace(-1, 2, 400_000)
    _, h = ss.freqs(num, den, worN=w)
    i = int(np.nonzero(np.diff(np.sign(np.abs(h) - 1.0)))[0][0])
    wc = w[i]
    pm = 180.0 + math.degrees(float(np.unwrap(np.angle(h))[i]))
    pm = (pm + 180.0) % 360.0 - 180.0
    assert m.crossover == pytest.approx(wc, rel=0.01)
    assert m.phase_margin == pytest.approx(pm, rel=0.01)
    stiff = cascade_margin((kp, kd), (1e6, 2e3), 0.0, 1e-6, 0)
    wc2 = math.sqrt((kd**2 + math.sqrt(kd**4 + 4 * kp**2)) / 2)
    assert stiff.crossover == pytest.approx(wc2, rel=0.005)
    assert stiff.phase_margin == pytest.approx(math.degrees(math.atan(kd * wc2 / kp)), rel=0.005)
