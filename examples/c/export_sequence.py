"""Write a model, a gain matrix, controller options and a recorded measurement
sequence as plain numbers for the C replay program (aerman_replay.c).

    python examples/c/export_sequence.py [OUT] [--model examples/paper_hexarm.toml]
                                         [--steps 2000] [--seed 1]

Every float is written as Python's ``repr`` (the shortest string that reads
back to the same double), so the C side's ``strtod``/``scanf`` gets exactly
the values the Python ``aerman.Controller`` gets. ``nan``/``inf`` are written
as such (C99 ``scanf`` reads them).

File format (whitespace-separated tokens; matrices row-major)::

    aerman-sequence 2
    model  gravity uav_mass uav_inertia[9] arm_length thrust_coeff torque_coeff
           min_speed max_speed time_constant slew_rate base_position[3]
           base_rotation[9] n_links                      (slew_rate 0 = no limit)
    link   a alpha d theta_offset mass com[3] inertia[9]          (n_links lines)
    gains  K[72]
    config dt compensate exact reject_unmodelled max_tilt noise[13] (noise in NOISE order)
           integral_gain integral_limit
    steps  N
    step   position[3] velocity[3] euler[3] body_rate[3] q[n] qd[n]
           has_qdd qdd[n] has_specific_force specific_force[3]
           has_rotor_speeds rotor_speeds[6] setpoint_position[3] setpoint_yaw
                                                                  (N lines)

The options not in the file (derivative_tau, accel_tau) take the core's
defaults on both sides, as ``aerman.Controller`` does.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_MODEL = ROOT / "examples" / "paper_hexarm.toml"

# Noise keywords of aerman.Controller, in the file's (and AermanNoise's) order.
NOISE = (
    "gyro",
    "accel",
    "position",
    "velocity",
    "encoder",
    "joint_rate",
    "model_omega_dot",
    "model_v_dot",
    "jerk_angular",
    "jerk_linear",
    "jerk_joint",
    "bias_angular",
    "bias_linear",
)


@dataclass
class Step:
    """One recorded step: the arguments of ``aerman.Controller.step``."""

    position: np.ndarray
    velocity: np.ndarray
    euler: np.ndarray
    body_rate: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray | None
    specific_force: np.ndarray | None
    rotor_speeds: np.ndarray | None
    setpoint_position: np.ndarray
    setpoint_yaw: float

    def kwargs(self) -> dict:
        return {
            "position": self.position,
            "velocity": self.velocity,
            "euler": self.euler,
            "body_rate": self.body_rate,
            "q": self.q,
            "qd": self.qd,
            "setpoint_position": self.setpoint_position,
            "setpoint_yaw": self.setpoint_yaw,
            "qdd": self.qdd,
            "specific_force": self.specific_force,
            "rotor_speeds": self.rotor_speeds,
        }


@dataclass
class Recording:
    """Everything the C program needs, and what the Python side ran."""

    model: object
    gains: np.ndarray
    dt: float
    compensate: bool
    exact: bool
    reject_unmodelled: bool
    max_tilt: float
    noise: dict
    steps: list[Step]
    integral_gain: float = 0.2
    integral_limit: float = 2.0

    def controller(self):
        """The Python controller that the C program must reproduce."""
        import aerman

        return aerman.Controller(
            self.model,
            self.gains,
            dt=self.dt,
            compensate=self.compensate,
            exact=self.exact,
            reject_unmodelled=self.reject_unmodelled,
            max_tilt=self.max_tilt,
            integral_gain=self.integral_gain,
            integral_limit=self.integral_limit,
            **self.noise,
        )


def pd_gains(
    kp: float = 4.0, kd: float = 4.0, kp_att: float = 100.0, kd_att: float = 20.0
) -> np.ndarray:
    """Per-axis PD gain of eq32: ν1 = −kp e_p − kd e_v, ν2 = −kp' e_Φ − kd' e_Φ̇."""
    k = np.zeros((6, 12))
    for i in range(3):
        k[i, i], k[i, 3 + i] = -kp, -kd
        k[3 + i, 6 + i], k[3 + i, 9 + i] = -kp_att, -kd_att
    return k


def record(
    model=None,
    steps: int = 2000,
    seed: int = 1,
    exact: bool = False,
    reject_unmodelled: bool = False,
) -> Recording:
    """A deterministic 1 kHz sequence near hover: a slow wobble with sensor
    noise, the arm swinging, a setpoint jump in position and yaw at 40 % (which
    drives rotors to their limits), known joint accelerations on some steps, the
    accelerometer missing on some, measured rotor speeds on others, and one
    refused (NaN) and one gimbal-locked measurement."""
    import aerman

    if model is None:
        model = aerman.load_model(DEFAULT_MODEL)
    n = model.n_links
    rng = np.random.default_rng(seed)
    dt = 1e-3
    hover = math.sqrt(model.mass_total * model.gravity / (6 * model.rotors.thrust_coeff))
    out = []
    for k in range(steps):
        t = k * dt
        w = 1.0 + 0.3 * np.arange(n)
        q = 0.4 * np.sin(w * t) - np.where(np.arange(n) == 1, 1.0, 0.0)
        qd = 0.4 * w * np.cos(w * t) + 0.01 * rng.standard_normal(n)
        qdd = -0.4 * w * w * np.sin(w * t) if k % 5 == 0 else None
        position = np.array(
            [0.02 * np.sin(0.7 * t), -0.01 * np.cos(0.5 * t), -1.0 + 0.01 * np.sin(0.9 * t)]
        ) + 1e-3 * rng.standard_normal(3)
        velocity = np.array(
            [0.014 * np.cos(0.7 * t), 0.005 * np.sin(0.5 * t), 0.009 * np.cos(0.9 * t)]
        ) + 1e-2 * rng.standard_normal(3)
        euler = np.array(
            [0.02 * np.sin(1.1 * t), -0.015 * np.cos(1.3 * t), 0.1 + 0.01 * np.sin(0.3 * t)]
        )
        body_rate = np.array(
            [0.022 * np.cos(1.1 * t), 0.0195 * np.sin(1.3 * t), 0.003 * np.cos(0.3 * t)]
        ) + 3e-3 * rng.standard_normal(3)
        sf = (
            None
            if k % 17 == 3
            else (np.array([0.0, 0.0, -model.gravity]) + 2e-2 * rng.standard_normal(3))
        )
        rs = hover + 5.0 * rng.standard_normal(6) if k % 3 == 1 else None
        sp = np.array([0.0, 0.0, -1.0]) if k < 0.4 * steps else np.array([1.5, -0.5, -1.2])
        if k == steps // 4:
            velocity[1] = math.nan
        if k == steps // 4 + 10:
            euler[1] = math.pi / 2
        yaw = 0.1 if k < 0.4 * steps else 2.0
        out.append(Step(position, velocity, euler, body_rate, q, qd, qdd, sf, rs, sp, yaw))
    noise = {
        "gyro": 3e-3,
        "accel": 2e-2,
        "position": 1e-3,
        "velocity": 1e-2,
        "encoder": 5e-4,
        "joint_rate": 1e-2,
        "model_omega_dot": 0.2,
        "model_v_dot": 0.2,
        "jerk_angular": 1e3,
        "jerk_linear": 1e3,
        "jerk_joint": 1e3,
        "bias_angular": 2.0,
        "bias_linear": 0.5,
    }
    return Recording(model, pd_gains(), dt, True, exact, reject_unmodelled, 0.6, noise, out)


def _f(x: float) -> str:
    return repr(float(x))


def _fs(xs) -> str:
    return " ".join(_f(x) for x in np.asarray(xs, float).ravel())


def write(rec: Recording, path: str | Path) -> Path:
    """Write ``rec`` in the format of the module docstring."""
    m = rec.model
    r = m.rotors
    lines = [
        "aerman-sequence 2",
        " ".join(
            [
                "model",
                _f(m.gravity),
                _f(m.mass_uav),
                _fs(m.uav_inertia),
                _f(r.arm_length),
                _f(r.thrust_coeff),
                _f(r.torque_coeff),
                _f(r.min_speed),
                _f(r.max_speed),
                _f(m.core.time_constant),
                _f(m.core.slew_rate or 0.0),
                _fs(m.base_position),
                _fs(m.base_rotation),
                str(m.n_links),
            ]
        ),
    ]
    for lk in m.links:
        lines.append(
            " ".join(
                [
                    "link",
                    _f(lk.a),
                    _f(lk.alpha),
                    _f(lk.d),
                    _f(lk.theta_offset),
                    _f(lk.mass),
                    _fs(lk.com),
                    _fs(lk.inertia),
                ]
            )
        )
    lines.append("gains " + _fs(rec.gains))
    lines.append(
        " ".join(
            [
                "config",
                _f(rec.dt),
                str(int(rec.compensate)),
                str(int(rec.exact)),
                str(int(rec.reject_unmodelled)),
                _f(rec.max_tilt),
                _fs([rec.noise[k] for k in NOISE]),
                _f(rec.integral_gain),
                _f(rec.integral_limit),
            ]
        )
    )
    lines.append(f"steps {len(rec.steps)}")
    n = m.n_links
    for s in rec.steps:
        opt = lambda v, size: ("1 " + _fs(v)) if v is not None else ("0 " + _fs(np.zeros(size)))  # noqa: E731
        lines.append(
            " ".join(
                [
                    "step",
                    _fs(s.position),
                    _fs(s.velocity),
                    _fs(s.euler),
                    _fs(s.body_rate),
                    _fs(s.q),
                    _fs(s.qd),
                    opt(s.qdd, n),
                    opt(s.specific_force, 3),
                    opt(s.rotor_speeds, 6),
                    _fs(s.setpoint_position),
                    _f(s.setpoint_yaw),
                ]
            )
        )
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", default="sequence.txt")
    ap.add_argument("--model", default=str(DEFAULT_MODEL))
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--exact", action="store_true", help="exact arm momentum for tau_dis")
    ap.add_argument("--reject-unmodelled", action="store_true")
    a = ap.parse_args(argv)
    import aerman

    rec = record(aerman.load_model(a.model), a.steps, a.seed, a.exact, a.reject_unmodelled)
    print(write(rec, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
