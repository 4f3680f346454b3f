"""Shared helpers of the simulator tests: an independent numpy DH chain and
mass matrix, random platforms, and placing a MuJoCo model at a state."""

from __future__ import annotations

import math

import mujoco
import numpy as np

import aerman
from aerman.sim import (
    build_model,
    rotation_zyx,
)


# ---------------------------------------------------------------------------
# helpers: an independent numpy DH chain and random platforms
# ---------------------------------------------------------------------------
def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _dh_chain(model, q):
    """Per link: (^B R_j, ^B o_j) of DH frame j, and (^B R_{j-1}, ^B o_{j-1}) of its joint frame."""
    rot, pos = np.array(model.base_rotation), np.array(model.base_position)
    out = []
    for lk, qj in zip(model.links, q, strict=False):
        th = qj + lk.theta_offset
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(lk.alpha), math.sin(lk.alpha)
        r = np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])
        p = np.array([lk.a * ct, lk.a * st, lk.d])
        prev = (rot, pos)
        pos = pos + rot @ p
        rot = rot @ r
        out.append(((rot, pos), prev))
    return out


def _mass_matrix_numpy(model, q, rot_nb):
    """Mass matrix in MuJoCo's free-joint coordinates (v NED, ω Σ_B, q̇), from the DH chain."""
    n = model.n_links
    nv = 6 + n
    M = np.zeros((nv, nv))
    M[:3, :3] += model.mass_uav * np.eye(3)
    M[3:6, 3:6] += model.uav_inertia
    chain = _dh_chain(model, q)
    for j, (lk, ((rj, oj), _)) in enumerate(zip(model.links, chain, strict=False)):
        p = oj + rj @ lk.com
        jv = np.zeros((3, n))
        jw = np.zeros((3, n))
        for k in range(j + 1):
            (_, (rk, ok)) = chain[k]
            z = rk[:, 2]
            jw[:, k] = z
            jv[:, k] = np.cross(z, p - ok)
        Jv = np.hstack([np.eye(3), -rot_nb @ _skew(p), rot_nb @ jv])
        Jw = np.hstack([np.zeros((3, 3)), np.eye(3), jw])
        ib = rj @ lk.inertia @ rj.T
        M += lk.mass * Jv.T @ Jv + Jw.T @ ib @ Jw
    return M


def _box_inertia(rng, mass):
    dims = rng.uniform(0.02, 0.3, 3)
    x, y, z = dims
    diag = mass / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
    a = rng.normal(size=(3, 3))
    qm, _ = np.linalg.qr(a)
    if np.linalg.det(qm) < 0:
        qm[:, 0] *= -1
    return qm @ np.diag(diag) @ qm.T


def _random_model(seed: int, n_links: int):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(3, 3))
    base_rot, _ = np.linalg.qr(a)
    if np.linalg.det(base_rot) < 0:
        base_rot[:, 0] *= -1
    links = []
    for _ in range(n_links):
        mass = float(rng.uniform(0.1, 0.6))
        links.append(
            {
                "dh": {
                    "a": float(rng.uniform(-0.3, 0.3)),
                    "alpha": float(rng.uniform(-3, 3)),
                    "d": float(rng.uniform(-0.2, 0.2)),
                    "theta_offset": float(rng.uniform(-3, 3)),
                },
                "mass": mass,
                "com": rng.uniform(-0.15, 0.15, 3).tolist(),
                "inertia": _box_inertia(rng, mass).tolist(),
            }
        )
    data = {
        "name": f"random-{seed}",
        "gravity": 9.81,
        "uav": {"mass": float(rng.uniform(2, 6)), "inertia": _box_inertia(rng, 4.0).tolist()},
        "rotors": {
            "arm_length": 0.4,
            "thrust_coeff": 1.2e-5,
            "torque_coeff": 2e-7,
            "min_speed": 100.0,
            "max_speed": 1200.0,
        },
        "arm": {
            "base_position": rng.uniform(-0.1, 0.1, 3).tolist(),
            "base_rotation": base_rot.tolist(),
            "links": links,
        },
    }
    return aerman.Model(data, source=f"<random {seed}>")


MODELS = ["paper", "random3", "random1"]


def model_for(param, paper_model):
    if param == "paper":
        return paper_model
    if param == "random3":
        return _random_model(11, 3)
    return _random_model(5, 1)


def _mj(model):
    m = build_model(model)
    return m, mujoco.MjData(m)


def _place(m, d, model, pos, euler, q):
    d.qpos[:3] = pos
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation_zyx(euler).ravel())
    d.qpos[3:7] = quat
    d.qpos[7:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)


def lagged_model(
    model: aerman.Model, time_constant: float, slew_rate: float | None = None
) -> aerman.Model:
    """``model`` loaded again with ``rotors.time_constant`` (s) and
    ``rotors.slew_rate`` (rad/s², None = unlimited) set, as a model file with
    those optional fields gives them."""
    data = model.to_dict()
    data["rotors"]["time_constant"] = time_constant
    data["rotors"].pop("slew_rate", None)
    if slew_rate is not None:
        data["rotors"]["slew_rate"] = slew_rate
    return aerman.Model(data, source=f"{model.source} with {time_constant:g} s rotors")
