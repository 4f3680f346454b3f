"""Refused input of the disturbance estimator (``aerman.DisturbanceEstimator``):
bad values, shapes, types and options are refused with an error naming the
argument (the core's option names), and a refused update changes nothing."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import aerman
from conftest import PAPER_MODEL
from reference import E3
from test_estimator import NOISE_DEFAULTS

# ---------------------------------------------------------------------------
# (e) bad input
# ---------------------------------------------------------------------------
ARG_NAMES = ["position", "velocity", "euler", "body_rate", "q", "qd"]


def _good(n):
    return dict(
        position=np.array([0.1, -0.2, -1.0]),
        velocity=np.array([0.01, 0.0, 0.02]),
        euler=np.array([0.02, -0.01, 0.3]),
        body_rate=np.array([0.01, 0.02, -0.03]),
        q=np.array([0.2, -1.1])[:n],
        qd=np.array([0.1, -0.2])[:n],
    )


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e300, -1e300])
@pytest.mark.parametrize("arg", [*ARG_NAMES, "qdd", "specific_force", "rotor_speeds"])
def test_bad_value_is_refused_naming_argument_and_changes_nothing(arg, bad):
    """NaN, ±inf and ±1e300 in any measurement raise ValueError whose message
    starts with the argument's name; the refused update leaves the estimator
    exactly as it was: afterwards its outputs are bit-identical to a twin
    that never saw the bad input, and .last is still the previous estimate."""
    model = aerman.load_model(PAPER_MODEL)
    n = model.n_links
    e = aerman.DisturbanceEstimator(model)
    twin = aerman.DisturbanceEstimator(model)
    optional = {
        "qdd": np.array([0.5, -0.5]),
        "specific_force": -9.81 * E3,
        "rotor_speeds": np.full(6, 560.0),
    }
    rng = np.random.default_rng(5)

    def kw(k):
        d = _good(n)
        d["position"] = d["position"] + 1e-3 * k
        d["body_rate"] = d["body_rate"] + 0.01 * rng.standard_normal(3)
        d.update(optional)
        return d

    for k in range(5):
        m = kw(k)
        e.update(**m)
        twin.update(**m)
    before = e.last
    bad_kw = kw(5)
    v = np.array(bad_kw[arg], dtype=float)
    v[-1] = bad
    bad_kw[arg] = v
    with pytest.raises(ValueError) as info:
        e.update(**bad_kw)
    assert str(info.value).startswith(f"{arg}:"), str(info.value)
    np.testing.assert_array_equal(e.last.body_rate_dot, before.body_rate_dot)
    np.testing.assert_array_equal(e.last.tau_dis, before.tau_dis)
    for k in range(6, 12):
        m = kw(k)
        a = e.update(**m)
        b = twin.update(**m)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(e.last.body_rate_dot, twin.last.body_rate_dot)
        np.testing.assert_array_equal(e.last.v_dot, twin.last.v_dot)
        np.testing.assert_array_equal(e.last.qdd, twin.last.qdd)


@pytest.mark.parametrize("arg", ["q", "body_rate", "specific_force"])
def test_out_of_range_message_says_out_of_range(arg):
    """A huge value (1e300) is refused as out of range: the message names the
    argument and says the value is too large / out of range, not that it must
    exceed a lower limit (which would send a user looking for the wrong fault)."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    kw = _good(model.n_links)
    kw["specific_force"] = -9.81 * E3
    v = np.array(kw[arg], dtype=float)
    v[0] = 1e300
    kw[arg] = v
    with pytest.raises(ValueError) as info:
        e.update(**kw)
    msg = str(info.value)
    assert msg.startswith(f"{arg}:"), msg
    assert re.search(r"range|too large|magnitude|exceed|at most|limit of", msg), msg
    assert "greater than the lower limit" not in msg, msg


def test_negative_rotor_speed_refused():
    """Rotor speeds are magnitudes (eq22 uses ω²); a negative one is refused
    naming rotor_speeds."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    with pytest.raises(ValueError, match=r"^rotor_speeds:"):
        e.update(**_good(2), rotor_speeds=np.array([500.0, 500, 500, 500, 500, -1.0]))
    assert e.last is None


@pytest.mark.parametrize(
    "arg,value",
    [
        ("position", np.zeros(2)),
        ("velocity", np.zeros(4)),
        ("euler", np.zeros((3, 1))),
        ("body_rate", np.zeros(0)),
        ("q", np.zeros(3)),
        ("qd", np.zeros(1)),
        ("qdd", np.zeros(3)),
        ("specific_force", np.zeros(2)),
        ("rotor_speeds", np.zeros(5)),
        ("q", "abc"),
        ("position", [1.0, "x", 2.0]),
    ],
)
def test_wrong_shape_or_type_refused_naming_argument(arg, value):
    """A wrong shape (or non-numeric data) raises ValueError starting with the
    argument's name; for shapes the message gives the expected and actual shape."""
    model = aerman.load_model(PAPER_MODEL)
    e = aerman.DisturbanceEstimator(model)
    kw = _good(model.n_links)
    kw[arg] = value
    with pytest.raises(ValueError) as info:
        e.update(**kw)
    msg = str(info.value)
    assert msg.startswith(f"{arg}:"), msg
    if isinstance(value, np.ndarray):
        assert "expected shape" in msg and str(value.shape) in msg, msg
    assert e.last is None


def test_exact_form_is_the_default():
    """DisturbanceEstimator and Model.disturbance use the exact form unless
    exact=False (eq21) is passed (τ_dis of the two forms differs by 0.025 N m
    at the joint state below; asserted > 0.012, about half)."""
    model = aerman.load_model(PAPER_MODEL)
    assert aerman.DisturbanceEstimator(model).exact
    assert not aerman.DisturbanceEstimator(model, exact=False).exact
    args = (
        [0.3, -1.2],
        [2.0, -1.5],
        [1.0, 3.0],
        np.zeros(3),
        [0.1, -0.2, 0.3],
        np.zeros(3),
        np.zeros(3),
    )
    for a, b in zip(model.disturbance(*args), model.disturbance(*args, exact=True), strict=False):
        np.testing.assert_array_equal(a, b)
    gap = np.abs(model.disturbance(*args)[1] - model.disturbance(*args, exact=False)[1]).max()
    assert gap > 0.012, gap


def test_unknown_noise_kwarg_refused():
    """An unknown noise keyword raises TypeError naming it and listing the known ones."""
    model = aerman.load_model(PAPER_MODEL)
    with pytest.raises(TypeError, match=r"gyroscope.*known: gyro"):
        aerman.DisturbanceEstimator(model, gyroscope=1e-3)


@pytest.mark.parametrize("key", list(NOISE_DEFAULTS))
@pytest.mark.parametrize("value", [0.0, -1e-3, math.nan, math.inf])
def test_non_positive_noise_refused(key, value):
    """Each noise parameter must be positive and finite: ValueError naming it
    as ``noise.<key>``."""
    model = aerman.load_model(PAPER_MODEL)
    with pytest.raises(ValueError, match=rf"^noise\.{key}: (must be positive|contains NaN)"):
        aerman.DisturbanceEstimator(model, **{key: value})


def test_non_numeric_noise_refused():
    """A noise value that is not a number raises TypeError naming the key."""
    model = aerman.load_model(PAPER_MODEL)
    with pytest.raises(TypeError, match=r"^noise\.gyro: expected a number"):
        aerman.DisturbanceEstimator(model, gyro="small")


@pytest.mark.parametrize("dt", [0.0, -1e-3, math.nan, math.inf, 2.0])
def test_bad_dt_refused(dt):
    """dt must be a positive finite step of at most 1 s: ValueError naming dt."""
    model = aerman.load_model(PAPER_MODEL)
    with pytest.raises(ValueError, match=r"^dt:"):
        aerman.DisturbanceEstimator(model, dt=dt)


def test_model_argument_must_be_a_model():
    """Something that is not a model is refused with TypeError or ValueError."""
    with pytest.raises((TypeError, ValueError)):
        aerman.DisturbanceEstimator("examples/paper_hexarm.toml")
