"""Hypothesis strategies: random physically valid platforms and random states.

Platforms are dicts with the model-file (TOML) schema, so they go through the
same validation as files (``aerman.Model(data)``). Inertia tensors are full
(non-diagonal): a random rotation times positive principal moments that satisfy
the triangle inequality strictly, as every rigid body's do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

import aerman
from reference import euler_zyx

MAX_LINKS = aerman.MAX_LINKS


def _f(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


@st.composite
def rotations(draw) -> np.ndarray:
    """Proper rotations (all of SO(3) is reached through Z-Y-X angles)."""
    e = (
        draw(_f(-math.pi, math.pi)),
        draw(_f(-math.pi / 2, math.pi / 2)),
        draw(_f(-math.pi, math.pi)),
    )
    return euler_zyx(e)


@st.composite
def inertia_tensors(draw, lo: float = 1e-5, hi: float = 5e-2) -> np.ndarray:
    """Q diag(p) Qᵀ with p > 0 and each p_i strictly below the sum of the other two."""
    p1 = draw(_f(lo, hi))
    p2 = draw(_f(lo, hi))
    t = draw(_f(0.05, 0.95))
    low, high = abs(p1 - p2), p1 + p2
    p3 = low + t * (high - low)
    q = draw(rotations())
    m = q @ np.diag([p1, p2, p3]) @ q.T
    return 0.5 * (m + m.T)


def _vec(lo: float, hi: float, n: int = 3):
    return st.lists(_f(lo, hi), min_size=n, max_size=n)


@st.composite
def link_dicts(draw) -> dict:
    dh = {
        "a": draw(_f(-0.5, 0.5)),
        "alpha": draw(_f(-math.pi, math.pi)),
        "d": draw(_f(-0.3, 0.3)),
        "theta_offset": draw(_f(-math.pi, math.pi)),
    }
    return {
        "dh": dh,
        "mass": draw(_f(0.01, 2.0)),
        "com": draw(_vec(-0.3, 0.3)),
        "inertia": draw(inertia_tensors()).tolist(),
    }


@st.composite
def model_dicts(draw, min_links: int = 1, max_links: int = MAX_LINKS) -> dict:
    """A complete platform dict (TOML schema) with a random arm of n links."""
    n = draw(st.integers(min_links, max_links))
    return {
        "name": "random",
        "gravity": draw(_f(1.0, 20.0)),
        "uav": {"mass": draw(_f(0.5, 10.0)), "inertia": draw(inertia_tensors(1e-3, 0.5)).tolist()},
        "rotors": {
            "arm_length": 0.45,
            "thrust_coeff": 1.2e-5,
            "torque_coeff": 2.0e-7,
            "min_speed": 150.0,
            "max_speed": 1050.0,
        },
        "arm": {
            "base_position": draw(_vec(-0.3, 0.3)),
            "base_rotation": draw(rotations()).tolist(),
            "links": [draw(link_dicts()) for _ in range(n)],
        },
    }


@dataclass
class State:
    """Joint state of the arm and body state of the UAV."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    euler: np.ndarray  # (roll, pitch, yaw), |pitch| < π/2
    body_rate: np.ndarray  # ω_b in Σ_B
    body_rate_dot: np.ndarray  # ω̇_b in Σ_B
    v_dot: np.ndarray  # UAV acceleration in NED

    def args(self):
        return (
            self.q,
            self.qd,
            self.qdd,
            self.euler,
            self.body_rate,
            self.body_rate_dot,
            self.v_dot,
        )


@st.composite
def states(draw, n: int) -> State:
    arr = lambda lo, hi, k: np.array(draw(_vec(lo, hi, k)))  # noqa: E731
    return State(
        q=arr(-math.pi, math.pi, n),
        qd=arr(-3.0, 3.0, n),
        qdd=arr(-10.0, 10.0, n),
        euler=np.array(
            [draw(_f(-math.pi, math.pi)), draw(_f(-1.4, 1.4)), draw(_f(-math.pi, math.pi))]
        ),
        body_rate=arr(-3.0, 3.0, 3),
        body_rate_dot=arr(-10.0, 10.0, 3),
        v_dot=arr(-10.0, 10.0, 3),
    )


@st.composite
def models_and_states(draw, min_links: int = 1, max_links: int = MAX_LINKS):
    """(model dict, State) with the state sized for the model's arm."""
    data = draw(model_dicts(min_links, max_links))
    return data, draw(states(len(data["arm"]["links"])))


# ---------------------------------------------------------------------------
# tolerances: natural magnitudes of each quantity, for an absolute floor
# ---------------------------------------------------------------------------
def scales(data: dict, s: State) -> dict[str, float]:
    """Magnitudes the floating-point error of each quantity scales with.

    Errors in sums of terms that cancel are relative to the terms, not to the
    result, so each quantity gets a floor built from the platform's length,
    mass and inertia scales and the state's rates.
    """
    arm = data["arm"]
    length = (
        float(np.linalg.norm(arm["base_position"]))
        + sum(
            abs(lk["dh"]["a"]) + abs(lk["dh"]["d"]) + float(np.linalg.norm(lk["com"]))
            for lk in arm["links"]
        )
        + 1e-3
    )
    m_arm = sum(lk["mass"] for lk in arm["links"])
    m_s = data["uav"]["mass"] + m_arm
    inertia = m_arm * length**2 + sum(float(np.abs(lk["inertia"]).sum()) for lk in arm["links"])
    w = float(np.abs(s.qd).sum()) + 1e-6  # rad/s; the small floors avoid 0/0 at rest
    wdd = w * w + float(np.abs(s.qdd).sum()) + 1e-6
    wb = float(np.abs(s.body_rate).sum())
    wbd = float(np.abs(s.body_rate_dot).sum())
    g = data.get("gravity", 9.81) + float(np.abs(s.v_dot).sum())
    frame = (wb + w) ** 2 + wbd + wdd
    return {
        "position": length,
        "velocity": length * w,
        "acceleration": length * wdd,
        "inertia": inertia,
        "inertia_dot": inertia * w,
        "momentum": inertia * w,
        "momentum_dot": inertia * wdd,
        "force": m_s * length * frame,
        "torque": inertia * frame * (1.0 + m_s / m_arm) + m_s * length * g,
    }


def rel_err(actual, expected, floor: float) -> float:
    """‖a − b‖ / (‖b‖ + floor) (Frobenius norm for matrices)."""
    a = np.asarray(actual, float)
    b = np.asarray(expected, float)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + floor))


def assert_close(actual, expected, floor: float, rtol: float = 1e-9, what: str = ""):
    """Assert ‖a − b‖ ≤ rtol (‖b‖ + floor), with a readable failure message."""
    a = np.asarray(actual, float)
    b = np.asarray(expected, float)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    assert np.all(np.isfinite(a)), f"{what}: non-finite result {a}"
    err = rel_err(a, b, floor)
    assert err <= rtol, (
        f"{what}: relative error {err:.3e} > {rtol:.1e}\nactual   = {a!r}\nexpected = {b!r}"
    )
