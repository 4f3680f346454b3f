"""A grasp in the MuJoCo plant (aerman.sim.Plant.grasp, docs/grasp.md#plant):
the last link's mass, CoM and inertia change in one step, exactly as if the
payload had been in the model file.

The folded link is computed here independently (numpy parallel axis, in Σ_j,
and the body frame of the MJCF: DH frame j−1 turned by q_j, CoM at
``p + R c``), not by the code under test.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import aerman
from aerman.sim import Plant, hover_rotor_speeds

PAYLOADS = [
    (0.1, (0.05, 0.0, 0.0)),
    (0.2, (0.03, 0.02, 0.0)),
    (0.3, (0.04, -0.02, 0.01)),
]


def _folded_dict(model, mass, com, j):
    """The model file's tables with the payload folded into link j (1-based), by hand."""
    d = model.to_dict()
    lk = d["arm"]["links"][j - 1]
    m, c, i_c = lk["mass"], np.array(lk["com"]), np.array(lk["inertia"])
    cp = np.array(com, float)
    mt = m + mass
    cn = (m * c + mass * cp) / mt
    a, b = c - cn, cp - cn
    i_n = (
        i_c + m * (a @ a * np.eye(3) - np.outer(a, a)) + mass * (b @ b * np.eye(3) - np.outer(b, b))
    )
    lk["mass"], lk["com"], lk["inertia"] = mt, cn.tolist(), i_n.tolist()
    return d


def _body_frame(lk):
    """(p, R) of DH frame j in MuJoCo body j: Rz(θ_off) Tz(d) Tx(a) Rx(α)."""
    ct, st = math.cos(lk.theta_offset), math.sin(lk.theta_offset)
    ca, sa = math.cos(lk.alpha), math.sin(lk.alpha)
    rz = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    return rz @ np.array([lk.a, 0.0, lk.d]), rz @ rx


def _full_inertia(mj, b):
    """Body b's inertia about its CoM in body coordinates, from MuJoCo's principal form."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, mj.body_iquat[b])
    r = r.reshape(3, 3)
    return r @ np.diag(mj.body_inertia[b]) @ r.T


@pytest.mark.parametrize(("mass", "com"), PAYLOADS)
def test_grasp_changes_mass_com_and_inertia_like_the_folded_file(paper_model, mass, com):
    """After the grasp: total mass + m_p; link CoM in Σ_j and in the body as computed
    by hand; the body's inertial equals that of a plant built from the folded file
    (to 1e-12: both come from the same principal-axis compilation)."""
    n = paper_model.n_links
    plant = Plant(paper_model)
    b = mujoco.mj_name2id(plant.mj_model, mujoco.mjtObj.mjOBJ_BODY, f"link{n}")
    total0 = float(plant.mj_model.body_mass.sum())
    plant.grasp(mass, com)
    mj = plant.mj_model
    assert float(mj.body_mass.sum()) == pytest.approx(total0 + mass, abs=1e-12)
    assert float(mj.body_subtreemass[1]) == pytest.approx(total0 + mass, abs=1e-12)  # the uav
    assert plant.model.mass_total == pytest.approx(paper_model.mass_total + mass, abs=1e-12)
    lk0 = paper_model.links[n - 1]
    c_expected = (lk0.mass * lk0.com + mass * np.array(com)) / (lk0.mass + mass)
    np.testing.assert_allclose(plant.model.links[n - 1].com, c_expected, atol=1e-15)
    p, r = _body_frame(lk0)
    np.testing.assert_allclose(mj.body_ipos[b], p + r @ c_expected, atol=1e-14)
    assert float(mj.body_mass[b]) == pytest.approx(lk0.mass + mass, abs=1e-15)
    ref = Plant(aerman.Model(_folded_dict(paper_model, mass, com, n)))
    np.testing.assert_allclose(mj.body_ipos[b], ref.mj_model.body_ipos[b], atol=1e-15)
    np.testing.assert_allclose(_full_inertia(mj, b), _full_inertia(ref.mj_model, b), atol=1e-12)
    # and the hand-made inertia in body coordinates (R I' Rᵀ)
    i_hand = np.array(_folded_dict(paper_model, mass, com, n)["arm"]["links"][n - 1]["inertia"])
    np.testing.assert_allclose(_full_inertia(mj, b), r @ i_hand @ r.T, atol=1e-12)


def test_grasped_plant_flies_like_the_plant_built_with_the_payload(paper_model):
    """Grasp at t = 0.05 s, then 200 steps under the same rotor commands and joint
    reference: the states equal those of a plant built with the payload in the file
    and started from the grasping plant's state (mj_setConst and the re-evaluated
    first instant leave nothing stale; agreement to 1e-9, measured <= 2e-16)."""
    mass, com = PAYLOADS[2]
    folded = aerman.Model(_folded_dict(paper_model, mass, com, paper_model.n_links))
    q0 = np.array([0.3, -0.4])

    def hold(t):
        return q0, np.zeros(2), np.zeros(2)

    w = hover_rotor_speeds(paper_model) * 1.01
    a = Plant(paper_model)
    a.reset(position=(0.0, 0.0, -1.0), reference=hold)
    for _ in range(50):
        s = a.step(w)
    a.grasp(mass, com)
    T = s.truth
    b = Plant(folded)
    b.reset(T.position, T.euler, T.velocity, T.body_rate, T.q, T.qd, hold, rotor_speeds=w)
    for _ in range(200):
        sa, sb = a.step(w), b.step(w)
    for f in ("position", "velocity", "euler", "body_rate", "q", "qd", "v_dot", "F_dis"):
        np.testing.assert_allclose(getattr(sa.truth, f), getattr(sb.truth, f), atol=1e-9, err_msg=f)
    # the grasp shows: under the same commands the heavier plant sinks (NED z grows) faster
    c = Plant(paper_model)
    c.reset(position=(0.0, 0.0, -1.0), reference=hold)
    for _ in range(250):
        sc = c.step(w)
    assert sa.truth.velocity[2] > sc.truth.velocity[2] + 1e-3


def test_grasp_refuses_bad_arguments(paper_model):
    plant = Plant(paper_model)
    with pytest.raises(ValueError, match="mass"):
        plant.grasp(-0.1, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="link"):
        plant.grasp(0.1, (0.0, 0.0, 0.0), link=3)
    with pytest.raises(ValueError, match="com"):
        plant.grasp(0.1, (0.0, math.nan, 0.0))
