"""Integral action of the controller (on by default): the closed-loop poles
of the PID form of eq30 with the default design, and a static thrust
coefficient error removed in the MuJoCo plant."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import aerman
from aerman import _core
from aerman.sim import Plant

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "examples" / "paper_hexarm.toml"
DT = 1e-3
# (row, position column, velocity column) of the axes with integral: x, y, z, ψ.
AXES = [(0, 0, 3), (1, 1, 4), (2, 2, 5), (5, 8, 11)]


@pytest.fixture(scope="module")
def design() -> tuple[aerman.Model, Any]:
    model = aerman.load_model(PAPER)
    return model, aerman.synthesize(model)


def pid_closed_loop(k: np.ndarray, ratio: float) -> np.ndarray:
    """eq30 (two double integrators, ν1 → p, ν2 → Φ) under u = K x plus the
    integral ν_i += −k_I,i ∫e_i on x, y, z, ψ with k_I = ratio k_p k_d as
    documented (k_p = −K[i, pos], k_d = −K[i, vel]): the 16×16 continuous
    closed-loop matrix, state (x, ∫e_p, ∫e_ψ)."""
    a = np.zeros((16, 16))
    a[0:3, 3:6] = np.eye(3)
    a[6:9, 9:12] = np.eye(3)
    a[3:6, 0:12] = k[0:3]
    a[9:12, 0:12] = k[3:6]
    for j, (r, p, v) in enumerate(AXES):
        ki = ratio * k[r, p] * k[r, v]  # (−k_p)(−k_d)
        row = 3 + r if r < 3 else 9 + (r - 3)
        a[row, 12 + j] = -ki
        a[12 + j, p] = 1.0
    return a


def test_default_integral_keeps_the_default_design_stable(design: tuple[Any, Any]) -> None:
    """With the default K of the paper platform and the default
    integral_gain (0.2), every pole of the PID loop is in the left half
    plane with real part below −1.5 /s (measured: −1.57, the position
    axes, with the lag-aware default design); the sampled loop (zero-order
    hold at 1 kHz) is inside the unit circle. The documented bound holds
    too: at 0.95 stable, at 1.05 not (Routh: k_I < k_p k_d for each axis)."""
    _, gains = design
    k = np.asarray(gains.K)
    ev = np.linalg.eigvals(pid_closed_loop(k, 0.2))
    assert ev.real.max() < -1.5, ev
    assert ev.real.max() == pytest.approx(-1.57, abs=0.05)
    from scipy.linalg import expm

    assert np.abs(np.linalg.eigvals(expm(pid_closed_loop(k, 0.2) * DT))).max() < 1.0
    assert np.linalg.eigvals(pid_closed_loop(k, 0.95)).real.max() < 0.0
    assert np.linalg.eigvals(pid_closed_loop(k, 1.05)).real.max() > 0.0
    # The paper's form: the PD poles alone (slowest −2.54 /s with the lag-aware design).
    assert np.linalg.eigvals(pid_closed_loop(k, 0.0)[:12, :12]).real.max() < -2.3


def _truth_with_thrust_scale(scale: float) -> aerman.Model:
    data = tomllib.loads(PAPER.read_text())
    data["rotors"]["thrust_coeff"] *= scale
    return aerman.Model(data, source=f"paper_hexarm, c_T x {scale}")


def _hover_z_offset(nominal: Any, gains: Any, truth: Any, integral: bool, seconds: float) -> float:
    """Fly the MuJoCo plant of ``truth`` at the origin with the controller
    of ``nominal`` (no noise, compensation on); the mean z error (m) over
    the last second."""
    plant = Plant(truth, dt=DT)
    s = plant.reset()
    c = _core.Controller(nominal, gains, dt=DT, integral=integral)
    n = round(seconds / DT)
    z = np.empty(n)
    for k in range(n):
        w = c.step(
            s.position,
            s.velocity,
            s.euler,
            s.body_rate,
            s.q,
            s.qd,
            np.zeros(3),
            0.0,
            qdd=s.qdd_ref,
            specific_force=s.specific_force,
        )
        s = plant.step(w)
        z[k] = s.truth.position[2]
    return float(z[-round(1.0 / DT) :].mean())


def test_integral_removes_a_thrust_coefficient_error(design: tuple[Any, Any]) -> None:
    """The plant's c_T is 5 % above the controller's: without integral the
    vehicle hovers with a static offset above the set point (measured
    −20.3 mm: the 5 % surplus of thrust, 0.05 g, over k_p = 23 /s²;
    asserted beyond 5 mm), with it (default) the offset is gone (measured
    0.03 mm over the 4th second; asserted < 2 mm, the target)."""
    nominal, gains = design
    truth = _truth_with_thrust_scale(1.05)
    off = _hover_z_offset(nominal, gains, truth, integral=False, seconds=4.0)
    on = _hover_z_offset(nominal, gains, truth, integral=True, seconds=4.0)
    assert off < -5e-3, off  # NED: too much thrust climbs (z < 0)
    assert abs(on) < 2e-3, on


def test_integral_options_are_checked(design: tuple[Any, Any]) -> None:
    """integral_gain outside [0, 1) and a negative integral_limit are
    refused by the core, named as the options; integral=False (or gain 0)
    is the paper's eq32: StepInfo.integral stays zero."""
    model, gains = design
    with pytest.raises(ValueError, match=r"integral_gain: must be in \[0, 1\)"):
        _core.Controller(model, gains, integral_gain=1.0)
    with pytest.raises(ValueError, match="integral_limit: must be non-negative"):
        _core.Controller(model, gains, integral_limit=-1.0)
    with pytest.raises(ValueError, match="integral_gain: contains NaN"):
        _core.Controller(model, gains, integral_gain=float("nan"))
    for kw in ({"integral": False}, {"integral_gain": 0.0}):
        c = _core.Controller(model, gains, **kw)
        for _ in range(3):
            c.step(
                [0.1, 0.0, 0.0],
                np.zeros(3),
                np.zeros(3),
                np.zeros(3),
                [0.0, -1.5],
                [0.0, 0.0],
                np.zeros(3),
                0.0,
            )
            assert c.last is not None
            np.testing.assert_array_equal(c.last.integral, np.zeros(4))
