"""Margins of the tilt loops with the horizontal loop, the arm and the
reference filters closed (aerman.synthesis.wholeloop): agreement with an
independent scipy.signal sweep, and the controller part of the linear loop
against the core controller's own frequency response."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.signal as ss

import aerman
from aerman import _core
from aerman.experiments import reality as R
from aerman.synthesis.wholeloop import (
    TILT,
    controller_whole_loop,
    tilt_loop,
    tilt_parameters,
    whole_loop_margins,
)

#: The tilt integral's factor, written from docs/derivations.md#tilt-integral
#: (``k_I = 2 · integral_gain · k_p k_d`` of the attitude rows), not read from
#: the code under test.
TILT_INTEGRAL_SCALE = 2.0

PAPER = Path(__file__).resolve().parents[1] / "examples" / "paper_hexarm.toml"
DT = 1e-3


@pytest.fixture(scope="module")
def lagged() -> tuple[Any, Any, dict[str, Any]]:
    model = R.nominal_model(aerman.load_model(PAPER), 0.05)
    gains = aerman.synthesize(model)
    return model, gains, _core.Controller(model, gains).options


def _scipy_margins(
    A: Any, B: Any, K: Any, tau: float, lead: tuple[float, float] | None = None
) -> dict[str, float]:
    """The loop with the lag, ZOH (scipy cont2discrete) and one sample of
    delay, swept here on a fine grid; crossings by linear interpolation.
    ``lead = (τ_m, τ_L)``: in series, the rotor lead as its transfer function
    written out here, ``c/u = G / (1 − (1 − G) L_m(z))`` with the internal
    model ``L_m = (1 − a_m) z⁻¹ / (1 − a_m z⁻¹)`` (docs/derivations.md#lead)."""
    n = A.shape[0]
    Ac = np.block([[A, B], [np.zeros((1, n)), -np.ones((1, 1)) / tau]])
    Bc = np.vstack([np.zeros((n, 1)), np.ones((1, 1)) / tau])
    Cc = np.hstack([K, np.zeros((1, 1))])
    Ad, Bd, Cd, *_ = ss.cont2discrete((Ac, Bc, Cc, np.zeros((1, 1))), DT, method="zoh")
    w = np.logspace(-1, math.log10(math.pi / DT * (1 - 1e-7)), 200_000)
    z = np.exp(1j * w * DT)
    H = np.concatenate(
        [
            -(Cd @ np.linalg.solve(zc[:, None, None] * np.eye(n + 1) - Ad, Bd))[:, 0, 0] / zc
            for zc in np.array_split(z, 50)
        ]
    )
    if lead is not None:
        a_m, a_l = math.exp(-DT / lead[0]), math.exp(-DT / lead[1])
        gain = (1 - a_l) / (1 - a_m)
        zi = 1 / z
        H = H * gain / (1 - (1 - gain) * (1 - a_m) * zi / (1 - a_m * zi))
    lm = np.log(np.abs(H))
    ks = np.flatnonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))
    pms, dms = [], []
    for k in ks:
        t = lm[k] / (lm[k] - lm[k + 1])
        wc = w[k] + t * (w[k + 1] - w[k])
        Hc = H[k] + t * (H[k + 1] - H[k])
        pm = math.degrees(float(np.angle(-Hc)))
        pms.append(pm)
        dms.append(math.radians(pm % 360.0) / wc)
    return {"pm": pms[int(np.argmin(np.abs(pms)))], "dm": min(dms)}


def test_whole_loop_margins_agree_with_scipy_signal_sweep(lagged: Any) -> None:
    """The 50 ms design, K unchanged, the controller as built by default
    (eq28 with the whole inertia: authority 1; the 20 ms rotor lead: the
    loop sees an exact 20 ms lag; the tilt integral of 2 x integral_gain;
    docs/derivations.md#whole-inertia, #lead, #tilt-integral): phase and
    delay margins of roll and pitch agree to 1 % with the sweep built here
    (measured 47.0° / 69.5 ms, ≥ 45° / 10 ms required and stored by the
    synthesis). Without the tilt integral: 51.5° / 71.6 ms; the controller
    before all three (I_b only, b = 0.586; the raw 50 ms lag; no tilt
    integral) also agrees: 22.0° / 45.8 ms. The sweep's loop carries the
    integral as a state of its own, built here from the core's rule."""
    model, gains, opts = lagged
    assert opts["whole_inertia"] is True and opts["rotor_time_constant_effective"] == 0.02
    assert opts["tilt_integral"] is True and opts["integral_gain"] == 0.2
    assert opts["tilt_integral_ratio"] == TILT_INTEGRAL_SCALE * 0.2
    td, ta = opts["derivative_tau"], opts["accel_tau"]
    K = np.asarray(gains.K)
    ratio = TILT_INTEGRAL_SCALE * opts["integral_gain"]
    cases = (
        (True, 0.02, ratio, 47.0, 0.0695),
        (True, 0.02, 0.0, 51.5, 0.0716),
        (False, 0.05, 0.0, 22.0, 0.0458),
    )
    for whole, tau, integral, pm, dm in cases:
        mg = whole_loop_margins(model, gains.K, td, ta, tau, whole_inertia=whole, integral=integral)
        par = tilt_parameters(model, whole_inertia=whole)
        for name, (r, cp, cv, ra, ca, cav, *_) in TILT.items():
            A, B, Kl = tilt_loop(
                (K[r, cp], K[r, cv]), (K[ra, ca], K[ra, cav]), model.gravity, *par[name], td, ta
            )
            if integral > 0.0:
                A, B, Kl = _with_tilt_integral(
                    A, B, Kl, integral * K[ra, ca] * K[ra, cav], (K[r, cp], K[r, cv]), model.gravity
                )
            ref = _scipy_margins(A, B, Kl, tau)
            assert mg[name].phase_margin == pytest.approx(ref["pm"], rel=0.01)
            assert mg[name].delay_margin == pytest.approx(ref["dm"], rel=0.01)
        assert mg["roll"].phase_margin == pytest.approx(pm, abs=0.1)
        assert mg["roll"].delay_margin == pytest.approx(dm, rel=0.01)
        if integral > 0.0:
            # what `aerman synth` prints and the gains file stores: the
            # controller as built, read from its options
            assert controller_whole_loop(model, gains.K) == mg
            assert gains.whole_loop == mg
            assert not mg.missing(45.0, 0.010)
        elif whole:  # the same controller with the option off: the old figures
            assert controller_whole_loop(model, gains.K, tilt_integral=False) == mg


def _with_tilt_integral(
    A: Any, B: Any, Kl: Any, k_i: float, pd: tuple[float, float], g: float
) -> Any:
    """The loop of tilt_loop with the core's tilt integral appended as a
    state, written out here: ȧ = −k_I (φ − φ_d), φ_d = (k_p y + k_d ẏ) / g
    (``pd``: K's (k_p, k_d) of ν1), u += a."""
    e_att = np.zeros(A.shape[0])
    e_att[2] = 1.0
    e_att[0] -= pd[0] / g
    e_att[1] -= pd[1] / g
    n = A.shape[0]
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[n, :n] = -k_i * e_att
    B2 = np.vstack([B, np.zeros((1, 1))])
    K2 = np.hstack([Kl, np.ones((1, 1))])
    return A2, B2, K2


def _core_response(model: Any, gains: Any, w: float, lever: float) -> complex:
    """ν2_roll / φ of the core controller (compensation off) for a rocking
    φ = A sin ωt of the still vehicle, its O moving as ÿ_O = g φ + h φ̈."""
    ctrl = _core.Controller(model, gains, dt=DT, compensate=False)
    g, amp = model.gravity, 1e-3
    n0, n1 = 2000, round(4 * 2 * math.pi / w / DT)
    t = np.arange(n0 + n1) * DT
    rows = []
    for k, tk in enumerate(t):
        s, c = math.sin(w * tk), math.cos(w * tk)
        y_amp = -(g - lever * w * w) * amp / w**2
        f_y = -lever * amp * w * w * s  # the accelerometer at O: h φ̈
        ctrl.step(
            [0, y_amp * s, 0],
            [0, y_amp * w * c, 0],
            [amp * s, 0, 0],
            [amp * w * c, 0, 0],
            [0, 0],
            [0, 0],
            [0, 0, 0],
            0.0,
            specific_force=[0, f_y, -g],
        )
        if k >= n0:
            last = ctrl.last
            assert last is not None
            rows.append(last.nu2[0])
    tt = t[n0:]
    basis = np.stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt)], 1)
    coef = np.linalg.lstsq(basis, np.array(rows), rcond=None)[0]
    return complex(coef[0], coef[1]) / amp


def test_the_linear_controller_is_the_core_controller(lagged: Any) -> None:
    """At 8 and 12 rad/s (about the tilt crossover), the core's ν2 for the
    rocking motion equals the linear loop's controller, u = K ξ with its
    filters and the tilt integral (−k_I e_φ / s, k_I = 2 x integral_gain x
    k_a k_da) in steady state, to 2 % in magnitude and 2° in phase
    (measured: 0.07 % / 0.20° at 8 rad/s, 0.08 % / 0.07° at 12; the core's
    filters and integral are discrete, the model's continuous; the model
    without the integral is off by 16 % / 4.0° at 8 rad/s)."""
    model, gains, opts = lagged
    K = np.asarray(gains.K)
    h, _b = tilt_parameters(model)["roll"]
    g, td, ta = model.gravity, opts["derivative_tau"], opts["accel_tau"]
    kp, kd, ka, kda = K[1, 1], K[1, 4], K[3, 6], K[3, 9]
    for w in (8.0, 12.0):
        s = 1j * w
        phi = 1.0  # complex amplitude
        y = (g - h * w * w) * phi / s**2
        acc = (g + h * s * s) * phi
        rate_d = (kp * s * y + kd * acc / (ta * s + 1)) / g
        want = ka * (phi - (kp * y + kd * s * y) / g) + kda * (s * phi - rate_d)
        want += s * rate_d / (td * s + 1)
        k_i = TILT_INTEGRAL_SCALE * opts["integral_gain"] * ka * kda
        want += -k_i * (phi - (kp * y + kd * s * y) / g) / s
        got = _core_response(model, gains, w, h)
        assert abs(got) == pytest.approx(abs(want), rel=0.02)
        assert math.degrees(abs(np.angle(got / want))) < 2.0


@pytest.fixture(scope="module")
def rule_design(lagged: Any) -> Any:
    """The opt-in whole-loop rule on the 50 ms model (about 30 s: 35 designs)."""
    model, _, _ = lagged
    return aerman.synthesize(model, rule="whole-loop")


def test_whole_loop_rule_meets_the_bounds_by_an_independent_sweep(
    lagged: Any, rule_design: Any
) -> None:
    """The rule's roll and pitch margins of the whole tilt loop of the
    controller as built (whole inertia, the 20 ms lead) with the filters it
    stores and the tilt integral agree to 1 % with the scipy.signal sweep and
    meet 45° / 10 ms (measured 54.9° / 88.0 ms); eq30's certificate margins still meet them
    (measured min 49.9°, 93.7 ms). With the default design now meeting the
    bounds itself the rule is an alternative (softer, faster filters), not
    the only way to them."""
    model, _, _ = lagged
    g = rule_design
    opts = g.controller_options
    assert opts == {"derivative_tau": 0.01, "accel_tau": 0.005}
    K = np.asarray(g.K)
    par = tilt_parameters(model, whole_inertia=True)
    assert g.constraints["tau_effective"] == 0.02
    assert g.whole_loop is not None and g.margins is not None
    for name, (r, cp, cv, ra, ca, cav, *_) in TILT.items():
        A, B, Kl = tilt_loop(
            (K[r, cp], K[r, cv]),
            (K[ra, ca], K[ra, cav]),
            model.gravity,
            *par[name],
            opts["derivative_tau"],
            opts["accel_tau"],
        )
        k_i = g.constraints["tilt_integral"] * K[ra, ca] * K[ra, cav]
        A, B, Kl = _with_tilt_integral(A, B, Kl, k_i, (K[r, cp], K[r, cv]), model.gravity)
        ref = _scipy_margins(A, B, Kl, 0.02)
        assert g.whole_loop[name].phase_margin == pytest.approx(ref["pm"], rel=0.01)
        assert g.whole_loop[name].delay_margin == pytest.approx(ref["dm"], rel=0.01)
        assert ref["pm"] >= 45.0 and ref["dm"] >= 0.010
    assert not g.margins.missing(45.0, 0.010)
    assert g.constraints["tilt_integral"] == TILT_INTEGRAL_SCALE * 0.2
    assert g.whole_loop["roll"].phase_margin == pytest.approx(54.9, abs=0.5)
    assert g.constraints["rule"] == "whole-loop"
    # the same loop from the model: what the file's tilt parameters reproduce
    assert controller_whole_loop(model, g.K, **opts) == g.whole_loop


def test_whole_loop_rule_gains_file_round_trip(rule_design: Any, tmp_path: Path) -> None:
    """The file stores the whole-loop margins under [certificate.margins]
    and the filters in [constraints]; load_gains recomputes them and refuses
    an edited value."""
    path = rule_design.save(tmp_path / "g.toml")
    text = path.read_text()
    assert "whole_loop_phase_margin_deg = [" in text and "derivative_tau = 0.01" in text
    back = aerman.load_gains(path)
    assert back.whole_loop == rule_design.whole_loop
    assert back.controller_options == rule_design.controller_options
    pm = rule_design.whole_loop["roll"].phase_margin
    edited = text.replace(
        f"whole_loop_phase_margin_deg = [{pm!r}", "whole_loop_phase_margin_deg = [50.0"
    )
    assert edited != text
    (tmp_path / "e.toml").write_text(edited)
    with pytest.raises(aerman.GainsFileError, match="whole_loop_phase_margin_deg"):
        aerman.load_gains(tmp_path / "e.toml")


def test_whole_loop_rule_needs_a_lagged_model_and_auto_regions(lagged: Any) -> None:
    from aerman.synthesis import SynthesisError

    model, _, _ = lagged
    with pytest.raises(SynthesisError, match="rotor time constant"):
        aerman.synthesize(aerman.load_model(PAPER), rule="whole-loop")
    with pytest.raises(SynthesisError, match="'auto'"):
        aerman.synthesize(model, rule="whole-loop", damping=0.9)
    with pytest.raises(SynthesisError, match="rule"):
        aerman.synthesize(model, rule="nope")


def test_the_default_design_stores_and_requires_the_whole_loop(lagged: Any, tmp_path: Path) -> None:
    """A lagged model's default design stores the whole tilt loop's margins of
    the controller as built under [certificate.margins] with what recomputes
    them (the lever, authority 1, the effective 20 ms lag), load_gains checks
    them again, and the design hands no options to the controller (its
    defaults are the ones the margins were computed for)."""
    _, gains, _ = lagged
    text = gains.save(tmp_path / "g.toml").read_text()
    assert "whole_loop_delay_margin = [" in text and "tau_effective = 0.02" in text
    back = aerman.load_gains(tmp_path / "g.toml")
    assert back.whole_loop == gains.whole_loop
    assert back.controller_options == {}
    assert gains.constraints["authority_ratio"] == [1.0, 1.0]
    # the paper's model (no lag) has none
    assert aerman.synthesize(aerman.load_model(PAPER)).whole_loop is None


def test_fast_rotors_narrow_the_attitude_for_the_whole_loop() -> None:
    """10 ms rotors: no lead (the rotors are faster than 20 ms); the eq30
    design alone left the whole tilt loop (then without the tilt integral) at
    42.8° / 6.1 ms, so the search narrows roll and pitch until it meets
    45° / 10 ms (measured with the tilt integral 56.2° / 10.1 ms, roll and
    pitch discs × 0.763 / 0.712)."""
    model = R.nominal_model(aerman.load_model(PAPER), 0.01)
    g = aerman.synthesize(model)
    assert g.whole_loop is not None and g.margins is not None
    assert not g.whole_loop.missing(45.0, 0.010)
    assert not g.margins.missing(45.0, 0.010)
    assert g.constraints["tau_effective"] == 0.01
    assert g.constraints["radius_scale"][3] < 1.0


def test_a_slower_truth_than_the_model_through_the_lead(lagged: Any) -> None:
    """mismatch_whole_loop: the lead, its internal rotor model (50 ms) and the
    true lag as states of their own. Truth = model: the effective 20 ms lag
    of controller_whole_loop to 1e-4 (measured 3.5e-5: the lead is exact at
    the samples, the hold's intra-step shape differs). Truth 80 ms (the
    reality experiment's mismatch case): agrees to 1 % with the sweep with
    the lead's transfer function and the tilt integral; measured roll
    29.6° / 48.8 ms (the lead over-drives slower rotors: 45° holds up to a
    52 ms truth, 45.7°, 45.0° at 53 ms; without the tilt integral 34.1° / 52.8 ms
    at 80 ms)."""
    from aerman.synthesis.wholeloop import mismatch_whole_loop

    model, gains, opts = lagged
    same = mismatch_whole_loop(model, gains.K, 0.05)
    for a, b in zip(same.axes, controller_whole_loop(model, gains.K).axes, strict=True):
        assert a.phase_margin == pytest.approx(b.phase_margin, rel=1e-4)
        assert a.delay_margin == pytest.approx(b.delay_margin, rel=1e-4)
    slow = mismatch_whole_loop(model, gains.K, 0.08)
    K = np.asarray(gains.K)
    par = tilt_parameters(model, whole_inertia=True)
    td, ta = opts["derivative_tau"], opts["accel_tau"]
    for name, (r, cp, cv, ra, ca, cav, *_) in TILT.items():
        A, B, Kl = tilt_loop(
            (K[r, cp], K[r, cv]), (K[ra, ca], K[ra, cav]), model.gravity, *par[name], td, ta
        )
        k_i = TILT_INTEGRAL_SCALE * opts["integral_gain"] * K[ra, ca] * K[ra, cav]
        A, B, Kl = _with_tilt_integral(A, B, Kl, k_i, (K[r, cp], K[r, cv]), model.gravity)
        ref = _scipy_margins(A, B, Kl, 0.08, lead=(0.05, 0.02))
        assert slow[name].phase_margin == pytest.approx(ref["pm"], rel=0.01)
        assert slow[name].delay_margin == pytest.approx(ref["dm"], rel=0.01)
    assert slow["roll"].phase_margin == pytest.approx(29.6, abs=0.2)
    assert slow["roll"].delay_margin == pytest.approx(0.0488, rel=0.01)
    assert slow.tau_rotor == 0.08
