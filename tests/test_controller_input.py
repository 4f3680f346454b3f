"""What ``aerman.Controller`` refuses: bad numbers never raise and give finite
speeds within the rotor limits with a status flag; bad shapes, options and
gains raise ValueError (unknown keywords TypeError) naming the argument, with
the core's wording for options."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import aerman
from conftest import PAPER_MODEL
from control_support import finite, pd_gains
from reference import E3


@pytest.fixture(scope="module")
def model():
    return aerman.load_model(PAPER_MODEL)


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------
wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            math.nan,
            math.inf,
            -math.inf,
            1e300,
            -1e300,
            5e-324,
            0.0,
            1e6,
            -1e6,
            math.pi / 2,
            -math.pi / 2,
        ]
    ),
    finite(-2.0, 2.0),
)


def wild_vec(n=3):
    return st.lists(wild, min_size=n, max_size=n).map(lambda v: np.array(v, float))


@given(
    position=wild_vec(),
    velocity=wild_vec(),
    euler=wild_vec(),
    body_rate=wild_vec(),
    q=wild_vec(2),
    qd=wild_vec(2),
    sp=wild_vec(),
    yaw=wild,
    sf=st.none() | wild_vec(),
    rs=st.none() | wild_vec(6),
    qdd=st.none() | wild_vec(2),
    compensate=st.booleans(),
)
@settings(max_examples=200)
def test_fuzzed_step_never_raises_and_is_safe(
    model, position, velocity, euler, body_rate, q, qd, sp, yaw, sf, rs, qdd, compensate
):
    """Arbitrary floats (NaN, ±inf, ±1e300, subnormals, θ = ±π/2) in every
    numeric input: step() never raises, and returns finite rotor speeds within
    [min_speed, max_speed]. A non-finite or beyond-1e6 value sets
    input_rejected and the output is the hover command; otherwise a pitch with
    |cos θ| < 1e-6 sets gimbal_lock and the output is the hover command."""
    c = aerman.Controller(model, pd_gains(), compensate=compensate)
    good = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
        specific_force=-9.81 * E3,
    )
    c.step(**good)
    kw = dict(
        position=position,
        velocity=velocity,
        euler=euler,
        body_rate=body_rate,
        q=q,
        qd=qd,
        setpoint_position=sp,
        setpoint_yaw=yaw,
        specific_force=sf,
        rotor_speeds=rs,
        qdd=qdd,
    )
    out = c.step(**kw)
    lo, hi = model.rotors.min_speed, model.rotors.max_speed
    assert out.shape == (6,)
    assert np.all(np.isfinite(out)), out
    assert np.all((out >= lo) & (out <= hi)), out
    np.testing.assert_array_equal(out, c.last.rotor_speeds)
    vals = [v for v in kw.values() if v is not None]
    flat = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in vals])
    bad = (
        (not np.all(np.isfinite(flat)))
        or np.abs(flat).max() > 1e6
        or (rs is not None and np.any(rs < 0))
    )
    if bad:
        assert "input_rejected" in c.status_flags, (c.status_flags, kw)
        assert c.last.error is not None
        np.testing.assert_array_equal(out, c.hover_speeds)
    elif abs(math.cos(euler[1])) < 1e-6:
        assert "gimbal_lock" in c.status_flags, (c.status_flags, kw)
        np.testing.assert_array_equal(out, c.hover_speeds)
    # the controller is usable afterwards
    out = c.step(**good)
    assert np.all(np.isfinite(out)) and "input_rejected" not in c.status_flags


@pytest.mark.parametrize(
    "arg,bad,flag",
    [
        ("position", [math.nan, 0, 0], "input_rejected"),
        ("velocity", [0, math.inf, 0], "input_rejected"),
        ("body_rate", [0, 0, 1e300], "input_rejected"),
        ("q", [-math.inf, 0], "input_rejected"),
        ("setpoint_position", [0, math.nan, 0], "input_rejected"),
        ("setpoint_velocity", [0, 0, math.inf], "input_rejected"),
        ("setpoint_acceleration", [1e300, 0, 0], "input_rejected"),
        ("setpoint_yaw_rate", math.nan, "input_rejected"),
        ("setpoint_yaw_acceleration", -math.inf, "input_rejected"),
        ("setpoint_yaw", math.nan, "input_rejected"),
        ("setpoint_yaw", 1e300, "input_rejected"),
        ("euler", [0.0, math.pi / 2, 0.0], "gimbal_lock"),
        ("euler", [0.3, -math.pi / 2, 1.0], "gimbal_lock"),
    ],
)
def test_bad_numbers_give_safe_output_and_flag(model, arg, bad, flag):
    """Each bad number gives the hover command (finite, within the rotor
    limits), its status flag, and no exception; an input refusal names the
    input in .last.error (gimbal lock names euler)."""
    c = aerman.Controller(model, pd_gains())
    kw = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
    )
    kw[arg] = np.array(bad, float) if isinstance(bad, list) else bad
    out = c.step(**kw)
    assert flag in c.status_flags
    np.testing.assert_array_equal(out, c.hover_speeds)
    lo, hi = model.rotors.min_speed, model.rotors.max_speed
    assert np.all((out >= lo) & (out <= hi))
    if flag == "input_rejected":
        name = "setpoint" if arg.startswith("setpoint") else arg
        assert c.last.error.startswith(f"{name}:"), c.last.error
        assert c.last.input_rejected
    else:
        assert c.last.gimbal_lock and c.last.error.startswith("euler:"), c.last.error


@pytest.mark.parametrize(
    "arg,value",
    [
        ("position", np.zeros(2)),
        ("velocity", np.zeros(4)),
        ("euler", np.zeros((3, 1))),
        ("body_rate", np.zeros(0)),
        ("q", np.zeros(3)),
        ("qd", np.zeros(1)),
        ("setpoint_position", np.zeros(2)),
        ("qdd", np.zeros(3)),
        ("specific_force", np.zeros(4)),
        ("rotor_speeds", np.zeros(7)),
        ("q", "abc"),
        ("setpoint_velocity", np.zeros(2)),
        ("setpoint_acceleration", np.zeros((1, 3))),
        ("setpoint_velocity", "abc"),
    ],
)
def test_wrong_shape_raises_naming_argument(model, arg, value):
    """Shapes are programming errors, not sensor faults: ValueError starting
    with the argument's name."""
    c = aerman.Controller(model, pd_gains())
    kw = dict(
        position=np.zeros(3),
        velocity=np.zeros(3),
        euler=np.zeros(3),
        body_rate=np.zeros(3),
        q=np.array([0.0, -1.5]),
        qd=np.zeros(2),
        setpoint_position=np.zeros(3),
        setpoint_yaw=0.0,
    )
    kw[arg] = value
    with pytest.raises(ValueError, match=rf"^{arg}:"):
        c.step(**kw)


def test_gains_for_another_model_refused(model):
    """A gains object whose model_sha256 differs from the model's sha256 is
    refused (ValueError saying it was made for another model); the same K with
    the right hash is accepted."""

    class G:
        K = pd_gains()
        model_sha256 = "0" * 64

    with pytest.raises(ValueError, match=r"another model"):
        aerman.Controller(model, G())
    G.model_sha256 = model.sha256
    aerman.Controller(model, G())


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_gain_with_non_finite_entry_refused(model, bad):
    """K with a NaN or infinite entry is refused naming gains.K."""
    k = pd_gains()
    k[4, 7] = bad
    with pytest.raises(ValueError, match=r"^gains\.K:.*NaN"):
        aerman.Controller(model, k)


@pytest.mark.parametrize("shape", [(12, 6), (6, 11), (72,)])
def test_gain_with_wrong_shape_refused(model, shape):
    """K of the wrong shape is refused naming gains.K and the expected shape."""
    with pytest.raises(ValueError, match=r"^gains\.K: expected shape \(6, 12\)"):
        aerman.Controller(model, np.zeros(shape))


@pytest.mark.parametrize(
    "kw,message",
    [
        ({"max_tilt": 0.0}, "max_tilt: must be in (0, 1.5) rad"),
        ({"max_tilt": 2.0}, "max_tilt: must be in (0, 1.5) rad"),
        ({"max_tilt": math.nan}, "max_tilt: contains NaN or infinite values"),
        ({"max_position_error": 0.0}, "max_position_error: must be positive"),
        ({"max_position_error": math.inf}, "max_position_error: contains NaN or infinite values"),
        ({"derivative_tau": -1.0}, "derivative_tau: must be a non-negative number of seconds"),
        ({"accel_tau": math.inf}, "accel_tau: contains NaN or infinite values"),
        ({"accel_tau": -0.1}, "accel_tau: must be a non-negative number of seconds"),
        ({"delay_steps": 33}, "delay_steps: must be at most MAX_DELAY_STEPS (32) steps"),
        ({"dt": 0.0}, "dt: out of range: must be in (0, 1] s"),
        ({"dt": -1e-3}, "dt: out of range: must be in (0, 1] s"),
        ({"dt": math.nan}, "dt: contains NaN or infinite values"),
        ({"gyro": -1.0}, "noise.gyro: must be positive"),
        ({"bias_linear": math.inf}, "noise.bias_linear: contains NaN or infinite values"),
    ],
)
def test_bad_options_refused(model, kw, message):
    """Out-of-range options raise ValueError with the core's message, which
    starts with the option's name (noise figures as ``noise.<name>``)."""
    with pytest.raises(ValueError) as info:
        aerman.Controller(model, pd_gains(), **kw)
    assert str(info.value) == message


def test_largest_delay_accepted(model):
    """delay_steps = MAX_DELAY_STEPS (32) is accepted, one more is not (above)."""
    aerman.Controller(model, pd_gains(), delay_steps=32)


def test_unknown_option_refused(model):
    """An unknown keyword (here a noise name typo) raises TypeError naming it."""
    with pytest.raises(TypeError, match=r"gyr0"):
        aerman.Controller(model, pd_gains(), gyr0=1e-3)
