"""One source for the eq22 rotor layout and the Z-Y-X rotation: the core.

``aerman._core.rotor_layout`` and ``aerman._core.rotation_zyx`` are the rules
the package calls (the allocator, the simulator and the gain synthesis use
them). They are checked here against numpy written from the equations, not
from the code:

* eq22 (docs/derivations.md#eq22): six rotors 60° apart on a circle of radius
  ``d`` in the x-y plane of Σ_B, rotor 1 on +y_B, at azimuths 90°, 270°, −30°,
  150°, 30°, 210° for rotors 1-6; neighbours on the circle spin in opposite
  directions, rotor 1 with reaction-torque sign −1. The rotor wrench is
  ``F_t = c_T Σ ω²`` (along −z_B), ``τx = −c_T Σ y ω²``, ``τy = c_T Σ x ω²``,
  ``τz = c_τ Σ s ω²``;
* eq18 (docs/derivations.md#frames): ``R = Rz(ψ) Ry(θ) Rx(φ)`` as a product of
  the three elementary rotations.
"""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import aerman
from aerman import _core
from conftest import PAPER_MODEL

AZIMUTH_DEG = np.array([90.0, 270.0, -30.0, 150.0, 30.0, 210.0])
SPIN = np.array([-1.0, 1.0, -1.0, 1.0, 1.0, -1.0])


def eq22_layout(d: float) -> np.ndarray:
    """(6, 3) rows (x_i, y_i, s_i) from the azimuths and spins above."""
    a = np.radians(AZIMUTH_DEG)
    return np.column_stack([d * np.cos(a), d * np.sin(a), SPIN])


def elementary_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rz(ψ) Ry(θ) Rx(φ), each a right-handed rotation about its axis."""
    c, s = math.cos, math.sin
    rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def model_with_arm_length(d: float) -> aerman.Model:
    data = tomllib.loads(PAPER_MODEL.read_text())
    data = copy.deepcopy(data)
    data["rotors"]["arm_length"] = d
    return aerman.Model(data)


@pytest.fixture(scope="module")
def model() -> aerman.Model:
    return aerman.load_model(PAPER_MODEL)


def test_eq22_reading_is_a_hexarotor():
    """The numpy reading itself: every rotor at radius d, azimuths 60° apart,
    spins alternating around the circle, no net position or spin."""
    lay = eq22_layout(0.3)
    np.testing.assert_allclose(np.hypot(lay[:, 0], lay[:, 1]), 0.3, rtol=1e-15)
    order = np.argsort(np.mod(AZIMUTH_DEG, 360.0))
    np.testing.assert_allclose(np.diff(np.mod(AZIMUTH_DEG, 360.0)[order]), 60.0)
    spins = SPIN[order]
    assert np.all(spins[1:] == -spins[:-1]) and spins[0] == -spins[-1]
    np.testing.assert_allclose(lay.sum(axis=0), 0.0, atol=1e-15)


@pytest.mark.parametrize("d", [None, 0.12, 0.5, 1.7])
def test_rotor_layout_is_eq22(model, d):
    """aerman._core.rotor_layout(model) is the eq22 layout of the model's
    arm length, to 1e-15 max(d, 1) (measured at most 3.1e-16, at d = 1.7:
    the numpy cos/sin of the azimuths round differently), for the paper
    model (d = None) and three other arm lengths; it accepts the package's
    Model and the core Model alike."""
    m = model if d is None else model_with_arm_length(d)
    d = m.rotors.arm_length
    got = _core.rotor_layout(m)
    assert got.shape == (6, 3) and got.dtype == np.float64
    np.testing.assert_allclose(got, eq22_layout(d), rtol=0, atol=1e-15 * max(d, 1.0))
    np.testing.assert_array_equal(_core.rotor_layout(m.core), got)


@given(w=st.lists(st.floats(0.0, 1500.0), min_size=6, max_size=6).map(np.array))
def test_rotor_wrench_uses_the_layout(model, w):
    """The allocator's eq22 wrench (aerman.rotor_wrench) of any rotor speeds
    equals the wrench of the numpy layout to 1e-12 of its thrust."""
    r = model.rotors
    lay = eq22_layout(r.arm_length)
    f = r.thrust_coeff * w**2
    want_t = f.sum()
    want_tau = np.array(
        [-(lay[:, 1] * f).sum(), (lay[:, 0] * f).sum(), r.torque_coeff * (lay[:, 2] * w**2).sum()]
    )
    thrust, tau = aerman.rotor_wrench(model, w)
    scale = 1.0 + want_t
    assert thrust == pytest.approx(want_t, rel=1e-12, abs=1e-12)
    np.testing.assert_allclose(tau, want_tau, rtol=0, atol=1e-12 * scale)


angle = st.floats(-10.0, 10.0, allow_nan=False)


@given(phi=angle, theta=angle, psi=angle)
def test_rotation_zyx_is_eq18(phi, theta, psi):
    """aerman._core.rotation_zyx((φ, θ, ψ)) equals the numpy product
    Rz(ψ) Ry(θ) Rx(φ) to 1e-15 per entry (entries are at most 1; measured at
    most 3.3e-16 over 2·10⁴ random angles) and is a proper rotation."""
    got = _core.rotation_zyx(np.array([phi, theta, psi]))
    assert got.shape == (3, 3) and got.dtype == np.float64
    np.testing.assert_allclose(got, elementary_zyx(phi, theta, psi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(got @ got.T, np.eye(3), rtol=0, atol=1e-14)
    assert np.linalg.det(got) == pytest.approx(1.0, abs=1e-14)


def test_rotation_zyx_accepts_lists_and_refuses_bad_input():
    """A list is accepted; a wrong shape or a NaN is refused naming euler."""
    np.testing.assert_array_equal(_core.rotation_zyx([0.0, 0.0, 0.0]), np.eye(3))
    with pytest.raises(ValueError, match=r"^euler: expected shape \(3,\)"):
        _core.rotation_zyx(np.zeros(4))
    with pytest.raises(ValueError, match=r"^euler: contains NaN"):
        _core.rotation_zyx([math.nan, 0.0, 0.0])


def test_rotor_layout_refuses_what_is_not_a_model():
    """Anything but a model is refused with TypeError naming the argument."""
    with pytest.raises(TypeError, match=r"^model:"):
        _core.rotor_layout("examples/paper_hexarm.toml")
