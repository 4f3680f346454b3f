"""The Python binding's option defaults are the core's (one source)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import aerman
from aerman import _core

PAPER = Path(__file__).resolve().parents[1] / "examples" / "paper_hexarm.toml"

# ControllerConfig::default() in crates/aerman-core/src/control/config.rs;
# the binding passes None for every option left out and fills it from there.
CORE_DEFAULTS = {
    "dt": 0.001,
    "compensate": True,
    "max_tilt": 0.6,
    "derivative_tau": 0.05,
    "accel_tau": 0.02,
    "reject_unmodelled": False,
    "delay_steps": 0,
    "max_position_error": 1.0,
    "integral_gain": 0.2,
    "integral_limit": 2.0,
    "identify_payload": False,
    "compensate_angular_acceleration": True,
}


@cache
def _design() -> tuple[aerman.Model, Any]:
    model = aerman.load_model(PAPER)
    return model, aerman.synthesize(model)


def _controller(**kw: Any) -> _core.Controller:
    model, gains = _design()
    return _core.Controller(model, gains, **kw)


def test_left_out_options_are_the_core_defaults() -> None:
    opts = _controller().options
    for name, value in CORE_DEFAULTS.items():
        assert opts[name] == value, name
    # the binding's own choice: exact τ̂_dis (the core's default is eq21)
    assert opts["exact"] is True


def test_given_options_override_and_integral_false_zeroes_the_gain() -> None:
    opts = _controller(integral_gain=0.3, integral_limit=1.0, dt=0.002).options
    assert (opts["integral_gain"], opts["integral_limit"], opts["dt"]) == (0.3, 1.0, 0.002)
    assert _controller(integral=False).options["integral_gain"] == 0.0


def test_defaults_fly_as_the_explicit_values() -> None:
    a, b = _controller(), _controller(**CORE_DEFAULTS)
    z3, zq = [0.0] * 3, [0.0] * 2  # the paper arm has two joints
    sp = [0.1, -0.05, 0.02]
    for _ in range(20):
        ua = a.step(z3, z3, z3, z3, zq, zq, sp, 0.1)
        ub = b.step(z3, z3, z3, z3, zq, zq, sp, 0.1)
        assert list(ua) == list(ub)


def test_with_lagged_rotors_the_default_leaves_out_the_angular_acceleration() -> None:
    """ControllerConfig::for_model: the ω̇_b terms are compensated only when
    the model's rotors do not lag (the paper's model keeps them, above)."""
    from aerman.experiments import reality as R

    lagged = R.nominal_model(aerman.load_model(PAPER), 0.05)
    ctrl = _core.Controller(lagged, aerman.synthesize(lagged))
    assert ctrl.options["compensate_angular_acceleration"] is False
    assert _controller().options["compensate_angular_acceleration"] is True


def test_the_lag_mismatch_flies_by_default(monkeypatch: Any) -> None:
    """80 ms rotors, model 50 ms, eq21, period 1 (docs/reality.md#tried):
    with the ω̇_b terms compensated and no rotor lead (the paper's form,
    asked for) the flight is lost at 5.35 s; by default (the model lags:
    without them, eq28 with the whole inertia, the 20 ms lead) it is
    airborne."""
    from functools import partial

    from aerman.experiments import reality as R

    base = aerman.load_model(PAPER)
    case = next(c for c in R.cases() if c.name == "truth 80 ms, model 50 ms")
    k = aerman.synthesize(R.nominal_model(base, case.tau_model)).K
    job = R.Job(case, "eq21", 1, 6.5, base.to_dict(), k)
    r = R.fly(job)
    assert r["airborne"]
    # 12.5 mm after 5 s in this 6.5 s flight; bound 2x
    assert r["max_abs_position_after_5s"] < 0.025
    orig = _core.Controller
    # the paper's omega_dot_b terms without the rotor lead: lost at 5.35 s
    paper = partial(orig, compensate_angular_acceleration=True, rotor_lead_tau=0.0)
    monkeypatch.setattr(_core, "Controller", paper)
    assert not R.fly(job)["airborne"]
