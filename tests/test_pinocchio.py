"""Cross-checks of the Rust core against Pinocchio on random arms.

The arm is built as a Pinocchio model with the UAV body as the fixed base
(Pinocchio's world = Σ_B): revolute-Z joints, the first placed at the base pose
^B T_0, joint j+1 placed at the constant part Rz(offset_j) Tz(d_j) Tx(a_j) Rx(alpha_j)
of link j's DH transform (so joint j's motion supplies Rz(q_j)), each link's
spatial inertia attached to its joint, and an operational frame at each link CoM.

Asserted to 1e-10 relative (norm-based, with the quantity's natural magnitude as
floor): link CoMs, CoM Jacobians (LOCAL_WORLD_ALIGNED frames at the CoMs), the
arm's composite inertia about O (CRBA, WORLD convention: oYcrb[0], rotational
block about the world origin) against I_man, the arm's CoM against r_oc m_s / m_man, and, from
Pinocchio's centroidal momentum and its time variation, ṙ_oc, r̈_oc, L_man, L̇_man.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

import aerman
from reference import dh_transform
from strategies import assert_close, models_and_states, scales

pin = pytest.importorskip("pinocchio")

RTOL = 1e-10


def build_pinocchio(data: dict):
    """A pin.Model of the arm on a fixed base (world = Σ_B) and the CoM frame ids."""
    arm = data["arm"]
    pm = pin.Model()
    parent = 0
    placement = pin.SE3(
        np.array(arm["base_rotation"], float), np.array(arm["base_position"], float)
    )
    frames = []
    for j, lk in enumerate(arm["links"]):
        jid = pm.addJoint(parent, pin.JointModelRZ(), placement, f"joint{j + 1}")
        dh = lk["dh"]
        t = dh_transform(dh.get("theta_offset", 0.0), dh["d"], dh["a"], dh["alpha"])
        link_in_joint = pin.SE3(t[:3, :3], t[:3, 3])
        body = pin.Inertia(lk["mass"], np.array(lk["com"], float), np.array(lk["inertia"], float))
        pm.appendBodyToJoint(jid, link_in_joint.act(body), pin.SE3.Identity())
        com_frame = link_in_joint * pin.SE3(np.eye(3), np.array(lk["com"], float))
        frames.append(pm.addFrame(pin.Frame(f"com{j + 1}", jid, com_frame, pin.FrameType.OP_FRAME)))
        parent, placement = jid, link_in_joint
    return pm, frames


@given(models_and_states())
def test_coms_and_jacobians_match_pinocchio(case):
    """Link CoMs and CoM Jacobians (eq14) equal Pinocchio's CoM frames
    (placements and LOCAL_WORLD_ALIGNED frame Jacobians)."""
    data, s = case
    model = aerman.Model(data, source="<hypothesis>")
    sc = scales(data, s)
    pm, frames = build_pinocchio(data)
    pd = pm.createData()
    pin.computeJointJacobians(pm, pd, s.q)
    pin.updateFramePlacements(pm, pd)
    coms = model.link_coms(s.q)
    jacs = model.com_jacobians(s.q)
    for j, fid in enumerate(frames):
        assert_close(coms[j], pd.oMf[fid].translation, sc["position"], RTOL, f"p_c{j + 1}")
        jp = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        jp = np.asarray(jp).reshape(6, pm.nv)  # eigenpy returns (6,) for one joint
        assert_close(jacs[j, :3], jp[:3], sc["position"], RTOL, f"J_v{j + 1}")
        assert_close(jacs[j, 3:], jp[3:], 1.0, RTOL, f"J_w{j + 1}")


@given(models_and_states())
def test_composite_inertia_and_com_match_pinocchio(case):
    """I_man (eq16) equals the rotational block about the origin of CRBA's
    composite inertia of the whole arm in the world frame (oYcrb[0]), and
    r_oc m_s / m_man equals Pinocchio's arm CoM (m_man equals its total mass)."""
    data, s = case
    model = aerman.Model(data, source="<hypothesis>")
    sc = scales(data, s)
    pm, _ = build_pinocchio(data)
    pd = pm.createData()
    pin.crba(pm, pd, s.q, pin.Convention.WORLD)  # WORLD fills oYcrb, down to the universe
    ycrb = pd.oYcrb[0]
    p = model.inertia_params(s.q, s.qd)
    assert ycrb.mass == pytest.approx(model.mass_arm, rel=1e-14)
    assert_close(p.I_man, ycrb.matrix()[3:, 3:], sc["inertia"], RTOL, "I_man")
    com = pin.centerOfMass(pm, pd, s.q)
    assert_close(p.r_oc * model.mass_total / model.mass_arm, com, sc["position"], RTOL, "arm CoM")
    assert_close(ycrb.lever, com, sc["position"], RTOL, "oYcrb[0] lever")


@given(models_and_states())
def test_momentum_and_rates_match_pinocchio(case):
    """ṙ_oc, r̈_oc, L_man and L̇_man from Pinocchio's centroidal momentum h_G and its
    time variation: with c the arm CoM and m_man its mass,
    ``L_man = k_G + c × l``, ``L̇_man = k̇_G + c × l̇`` (l = m_man ċ), and
    ``m_s ṙ_oc = l``, ``m_s r̈_oc = l̇``."""
    data, s = case
    model = aerman.Model(data, source="<hypothesis>")
    sc = scales(data, s)
    pm, _ = build_pinocchio(data)
    pd = pm.createData()
    pin.computeCentroidalMomentumTimeVariation(pm, pd, s.q, s.qd, s.qdd)
    c = pd.com[0].copy()
    hg, dhg = pd.hg, pd.dhg
    ms = model.mass_total
    p = model.inertia_params(s.q, s.qd, s.qdd)
    assert_close(p.r_oc_dot * ms, hg.linear, sc["velocity"] * ms, RTOL, "m_s r_oc_dot")
    assert_close(p.r_oc_ddot * ms, dhg.linear, sc["acceleration"] * ms, RTOL, "m_s r_oc_ddot")
    assert_close(p.L_man, hg.angular + np.cross(c, hg.linear), sc["momentum"], RTOL, "L_man")
    assert_close(
        p.L_man_dot, dhg.angular + np.cross(c, dhg.linear), sc["momentum_dot"], RTOL, "L_man_dot"
    )
