"""``Controller.last``: the typed ``aerman.StepInfo`` of the last step, its
``Saturation`` and eq28 ``TorqueTerms``; flags against the status bits."""

from __future__ import annotations

import numpy as np
import pytest

import aerman
from conftest import PAPER_MODEL
from control_support import pd_gains
from reference import E3


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


STATUS_BITS = {
    "saturated": 1,
    "thrust_floor": 2,
    "tilt_limited": 4,
    "asin_clamped": 8,
    "input_rejected": 16,
    "gimbal_lock": 32,
    "numeric_fault": 64,
}


def test_last_is_typed_step_info(model):
    """Controller.last is None before a step, then an aerman.StepInfo whose
    arrays have their documented shapes, whose torque terms sum to the torque,
    whose saturation is an aerman.Saturation, and whose status flags agree
    with its bits, its per-flag booleans and Controller.status(_flags)."""
    c = aerman.Controller(model, pd_gains(kp=10.0), max_position_error=100.0)
    assert c.last is None
    # a set point 50 m below asks for negative thrust: thrust_floor is set
    c.step(
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.zeros(3),
        np.array([0.0, -1.5]),
        np.zeros(2),
        np.array([0.0, 0.0, 50.0]),
        0.0,
        specific_force=-9.81 * E3,
    )
    last = c.last
    assert isinstance(last, aerman.StepInfo)
    for name, shape in [
        ("rotor_speeds", (6,)),
        ("delivered_speeds", (6,)),
        ("integral", (4,)),
        ("F_dis_hat", (3,)),
        ("tau_dis_hat", (3,)),
        ("F_unmodelled", (3,)),
        ("tau_unmodelled", (3,)),
        ("torque", (3,)),
        ("nu1", (3,)),
        ("nu2", (3,)),
        ("euler_d", (3,)),
        ("euler_rate_d", (3,)),
        ("euler_accel_d", (3,)),
        ("x", (12,)),
    ]:
        v = getattr(last, name)
        assert v.shape == shape and v.dtype == np.float64, name
    t = last.torque_terms
    np.testing.assert_allclose(
        t.linearising + t.gyro + t.compensation, last.torque, rtol=1e-12, atol=1e-12
    )
    sat = last.saturation
    assert isinstance(sat, aerman.Saturation)
    assert sat.roll_pitch.shape == (2,)
    assert isinstance(sat.thrust, float) and isinstance(sat.rotors_at_limit, int)
    assert sat.any == last.saturated
    assert "thrust_floor" in last.status_flags and last.thrust_floor
    assert last.status == sum(STATUS_BITS[f] for f in last.status_flags)
    for flag, bit in STATUS_BITS.items():
        assert getattr(last, flag) == bool(last.status & bit), flag
    assert (last.status, last.status_flags) == (c.status, c.status_flags)
    assert last.error is None
    np.testing.assert_array_equal(last.F_unmodelled, 0.0)  # reject_unmodelled is off
    # ideal rotors deliver the command; the first step's integral is zero
    np.testing.assert_array_equal(last.delivered_speeds, last.rotor_speeds)
    np.testing.assert_array_equal(last.integral, 0.0)


def test_step_info_is_a_snapshot(model):
    """A StepInfo kept from one step is not changed by the next step, and
    reset() forgets the last step (last is None again)."""
    c = aerman.Controller(model, pd_gains())
    args = (np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.array([0.0, -1.5]))
    c.step(*args, np.zeros(2), np.zeros(3), 0.0, specific_force=-9.81 * E3)
    first = c.last
    thrust, nu1 = first.thrust, first.nu1.copy()
    c.step(*args, np.zeros(2), np.array([0.5, 0.0, 0.0]), 0.0, specific_force=-9.81 * E3)
    assert c.last.nu1[0] != nu1[0]  # the second step differs ...
    assert first.thrust == thrust  # ... and the first record does not change
    np.testing.assert_array_equal(first.nu1, nu1)
    c.reset()
    assert c.last is None and c.status == 0 and c.status_flags == []
