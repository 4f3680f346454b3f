"""The core's model built from a URDF against aerman.urdf's kinematics and Pinocchio.

``read_urdf(...).to_model_dict()`` with a ``[rotors]`` table is a model file
with general joints (``placement = { rotation, translation }``). On Borinot,
Hextilt (``example-robot-data``) and random chains (random placements and
axes, fixed and massless links, continuous joints, 1 to MAX_LINKS joints):

- ``aerman.Model`` reproduces the numpy kinematics of
  :class:`aerman.urdf.UrdfPlatform` to 1e-12 relative (masses, link CoMs, CoM
  Jacobians, r_oc, I_man) and Pinocchio's (``pinocchio_reference`` of
  tests/test_urdf_pinocchio.py), within the tolerances below;
- ṙ_oc and İ_man equal central differences of r_oc and I_man along
  ``q + t q̇`` (h = 1e-5, relative to the scale times max|q̇|);
- the exact F_dis, τ_dis equal the base wrench of Pinocchio's RNEA on the
  free-flyer model at random (q, q̇, q̈), attitude, body rate, angular and
  linear accelerations (docs/platforms.md#rnea):
  ``F_dis = m_s v̇ − m_s g e3 − R f_B`` and ``τ_dis = I_b ω̇ + ω × I_b ω − τ_B``.

A ``[urdf]`` model file reads the same platform.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import aerman
from aerman import MAX_LINKS
from aerman._core import rotation_zyx
from aerman.urdf import FLU_TO_FRD, UrdfPlatform, read_urdf
from test_urdf_pinocchio import PUBLISHED, pinocchio_reference, random_urdf, rel, scales

# Measured worst over every case here (docs/platforms.md#rnea): reader 1.6e-16,
# Pinocchio kinematics 1.1e-15, F_dis 2.7e-15, τ_dis 5.3e-16 (with the floors
# below; 4.5e-14 / 1.1e-14 without), differences 1.6e-10. The required bound
# is 1e-12 (reader) and 1e-10 (Pinocchio); asserted nearer the measurement.
RTOL = 1e-15  # core against the numpy reader: 6x the measured worst
PIN_RTOL = 1e-14  # core against Pinocchio: 4x the measured worst
FD_RTOL = 3e-10  # central differences, h = 1e-5 (O(h²) truncation): 2x
GRAVITY = 9.81
ROTORS = {  # any valid table: rotors do not enter the kinematics
    "arm_length": 0.185,
    "thrust_coeff": 1.2e-5,
    "torque_coeff": 2.0e-7,
    "min_speed": 100.0,
    "max_speed": 1000.0,
}


def core_model(p: UrdfPlatform, path) -> aerman.Model:
    data = p.to_model_dict() | {"rotors": dict(ROTORS), "gravity": GRAVITY}
    return aerman.Model(data, source=str(path))


def rnea_disturbance(path, p: UrdfPlatform, state: dict, rng) -> tuple[np.ndarray, np.ndarray]:
    """F_dis (NED) and τ_dis (Σ_B, about O) from Pinocchio's RNEA base wrench.

    Pinocchio's free flyer is the base link frame L (FLU, at the link origin);
    ``^B M_L = (D, −D c)`` with D = diag(1, −1, −1) and c = O in L. Twists and
    spatial accelerations at O in Σ_B are moved to L by ``^L M_B``, the base
    wrench back to O in Σ_B by ``^B M_L``.
    """
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pm.gravity = pin.Motion(np.array([0.0, 0.0, GRAVITY]), np.zeros(3))  # world is NED
    pd = pm.createData()
    b_m_l = pin.SE3(FLU_TO_FRD, -FLU_TO_FRD @ p.origin_in_base_link)
    l_m_b = b_m_l.inverse()
    rot = np.asarray(rotation_zyx(state["euler"]))
    n_m_b = pin.SE3(rot, rng.uniform(-1, 1, 3))
    n_m_l = n_m_b * b_m_l
    q, v, a = pin.neutral(pm), np.zeros(pm.nv), np.zeros(pm.nv)
    q[:3] = n_m_l.translation
    q[3:7] = pin.Quaternion(n_m_l.rotation).coeffs()  # x, y, z, w
    w = state["body_rate"]
    v_b = rot.T @ state["v_n"]  # velocity of O, Σ_B
    twist = l_m_b.act(pin.Motion(v_b, w))
    # d/dt of the body-frame velocity of O: the spatial acceleration at O.
    acc = l_m_b.act(pin.Motion(rot.T @ state["v_dot"] - np.cross(w, v_b), state["body_rate_dot"]))
    v[:6], a[:6] = twist.vector, acc.vector
    motion = zip(state["q"], state["qd"], state["qdd"], strict=True)
    arm = dict(zip(p.joint_names, motion, strict=True))
    for name in p.dropped_joints:  # massless: any motion
        arm[name] = tuple(rng.uniform(-2, 2, 3))
    for name, (qj, qdj, qddj) in arm.items():
        jm = pm.joints[pm.getJointId(name)]
        if jm.nq == 2:  # continuous joint: (cos q, sin q)
            q[jm.idx_q : jm.idx_q + 2] = (math.cos(qj), math.sin(qj))
        else:
            q[jm.idx_q] = qj
        v[jm.idx_v], a[jm.idx_v] = qdj, qddj
    tau = pin.rnea(pm, pd, q, v, a)
    wrench = b_m_l.act(pin.Force(tau[:3], tau[3:6]))  # at O, Σ_B
    ms = p.mass_total
    f_dis = ms * state["v_dot"] - ms * np.array([0.0, 0.0, GRAVITY]) - rot @ wrench.linear
    i_b = p.uav_inertia
    tau_dis = i_b @ state["body_rate_dot"] + np.cross(w, i_b @ w) - wrench.angular
    return f_dis, tau_dis


def random_state(rng, n: int) -> dict:
    return {
        "q": rng.uniform(-math.pi, math.pi, n),
        "qd": rng.uniform(-3, 3, n),
        "qdd": rng.uniform(-10, 10, n),
        "euler": np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-3, 3)]),
        "body_rate": rng.uniform(-2, 2, 3),
        "body_rate_dot": rng.uniform(-5, 5, 3),
        "v_n": rng.uniform(-2, 2, 3),
        "v_dot": rng.uniform(-5, 5, 3),
    }


def check_core(path, seed: int) -> None:
    p = read_urdf(path)
    model = core_model(p, path)
    reach, inertia = scales(p)
    assert model.n_links == p.n
    assert model.mass_arm == pytest.approx(p.mass_arm, rel=RTOL)
    assert model.mass_total == pytest.approx(p.mass_total, rel=RTOL)
    rng = np.random.default_rng(seed)
    ms = p.mass_total
    for _ in range(3):
        s = random_state(rng, p.n)
        q, qd = s["q"], s["qd"]
        ip = model.inertia_params(q, qd)
        ref = pinocchio_reference(path, p, q, rng)
        errs = {
            "link CoMs": rel(model.link_coms(q), p.link_coms(q), reach),
            "CoM Jacobians (linear)": rel(
                model.com_jacobians(q)[:, :3], p.com_jacobians(q)[:, :3], reach
            ),
            "CoM Jacobians (angular)": rel(
                model.com_jacobians(q)[:, 3:], p.com_jacobians(q)[:, 3:], 1.0
            ),
            "r_oc": rel(ip.r_oc, p.r_oc(q), reach),
            "I_man": rel(ip.I_man, p.inertia_arm(q), inertia),
        }
        for what, e in errs.items():
            assert e <= RTOL, f"{path}: {what} against the reader: relative error {e:.3e}"
        pin_errs = {
            "link CoMs": rel(model.link_coms(q), ref["coms"], reach),
            "CoM Jacobians": rel(model.com_jacobians(q), ref["jacs"], reach),
            "r_oc": rel(ip.r_oc, ref["r_oc"], reach),
            "I_man": rel(ip.I_man, ref["I_man"], inertia),
        }
        h = 1e-5
        ipp, ipm = (model.inertia_params(q + sg * h * qd, qd) for sg in (1.0, -1.0))
        qd_scale = float(np.abs(qd).max())
        fd_errs = {
            "r_oc_dot": rel(ip.r_oc_dot, (ipp.r_oc - ipm.r_oc) / (2 * h), reach * qd_scale),
            "I_man_dot": rel(ip.I_man_dot, (ipp.I_man - ipm.I_man) / (2 * h), inertia * qd_scale),
        }
        for what, e in fd_errs.items():
            assert e <= FD_RTOL, f"{path}: {what} against differences: relative error {e:.3e}"
        f_core, t_core = model.disturbance(
            q,
            qd,
            s["qdd"],
            s["euler"],
            s["body_rate"],
            s["body_rate_dot"],
            s["v_dot"],
            exact=True,
        )
        f_pin, t_pin = rnea_disturbance(path, p, s, rng)
        pin_errs["F_dis"] = rel(f_core, f_pin, ms * GRAVITY)
        pin_errs["τ_dis"] = rel(t_core, t_pin, ms * GRAVITY * reach)
        for what, e in pin_errs.items():
            assert e <= PIN_RTOL, f"{path}: {what} against Pinocchio: relative error {e:.3e}"


@pytest.mark.parametrize("robot", sorted(PUBLISHED))
def test_core_matches_urdf_kinematics_on_published_robots(robot):
    check_core(PUBLISHED[robot], 3)


@pytest.mark.parametrize("seed", range(2 * MAX_LINKS))
def test_core_matches_urdf_kinematics_on_random_chains(seed, tmp_path):
    rng = np.random.default_rng(2000 + seed)
    xml, _, _ = random_urdf(rng, 1 + seed % MAX_LINKS)
    path = tmp_path / "random.urdf"
    path.write_text(xml)
    check_core(path, seed)


def test_urdf_table_reads_the_same_platform(tmp_path):
    """``[urdf] file`` relative to the model file, merged with its [rotors]."""
    src = PUBLISHED["borinot"]
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "b.urdf").write_text(src.read_text())
    rotors = "\n".join(f"{k} = {v!r}" for k, v in ROTORS.items())
    text = f'gravity = 9.81\n[urdf]\nfile = "robots/b.urdf"\n[rotors]\n{rotors}\n'
    (tmp_path / "m.toml").write_text(text)
    m = aerman.load_model(tmp_path / "m.toml")
    direct = core_model(read_urdf(src), src)
    assert m.urdf_file == tmp_path / "robots" / "b.urdf"
    assert m.name == "m"
    q = np.array([0.3, -1.2])
    np.testing.assert_array_equal(m.link_coms(q), direct.link_coms(q))
    np.testing.assert_array_equal(m.com_jacobians(q), direct.com_jacobians(q))
    assert m.mass_total == direct.mass_total
    # The identity of the model covers the URDF: another URDF, another hash.
    (tmp_path / "robots" / "b.urdf").write_text(src.read_text() + "\n")
    assert aerman.load_model(tmp_path / "m.toml").sha256 != m.sha256
