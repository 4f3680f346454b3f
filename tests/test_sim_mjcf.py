"""The MuJoCo model built by aerman.sim (MjSpec) against the core model:
link CoMs, the mass matrix (composite inertia about O) against the core and
an independent numpy DH chain, the rotor actuators (eq22), the spec against an
XML oracle."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import aerman
import aerman.urdf
from aerman import _core
from aerman.sim import (
    allocation_matrix,
    build_mjcf,
    build_model,
    rotation_zyx,
    rotor_wrench,
)
from sim_support import (
    MODELS,
    _dh_chain,
    _mass_matrix_numpy,
    _mj,
    _place,
    _skew,
    model_for,
)


@pytest.fixture(scope="module", params=MODELS)
def any_model(request, paper_model):
    return model_for(request.param, paper_model)


# ---------------------------------------------------------------------------
# the MJCF against the core model
# ---------------------------------------------------------------------------
def test_link_coms_and_frames_match_core(any_model):
    """MuJoCo's link CoMs (body xipos) and DH frames (sites), moved into Σ_B,
    equal Model.link_coms(q) and an independent numpy DH chain, to 1e-12 m,
    with the UAV at a random pose."""
    m, d = _mj(any_model)
    rng = np.random.default_rng(1)
    uav = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "uav")
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, any_model.n_links)
        pos, eul = rng.normal(size=3), rng.uniform(-1, 1, 3)
        _place(m, d, any_model, pos, eul, q)
        R = d.xmat[uav].reshape(3, 3)
        assert np.abs(R - rotation_zyx(eul)).max() < 1e-12
        coms = np.array(
            [
                R.T @ (d.xipos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{j}")] - pos)
                for j in range(1, any_model.n_links + 1)
            ]
        )
        assert np.abs(coms - any_model.link_coms(q)).max() < 1e-12
        for j, ((rj, oj), _) in enumerate(_dh_chain(any_model, q), start=1):
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"frame{j}")
            assert np.abs(R.T @ (d.site_xpos[sid] - pos) - oj).max() < 1e-12
            assert np.abs(R.T @ d.site_xmat[sid].reshape(3, 3) - rj).max() < 1e-12


def test_mass_matrix_matches_core_composite_inertia(any_model):
    """MuJoCo's mass matrix: total mass m_s, the cross block −m_s R [r_oc]×, the
    rotational block I_b + I_man (about O, Σ_B) from Model.inertia_params, and
    every entry against a numpy DH/Jacobian construction, to 1e-10; the subtree
    CoM equals p + R r_oc."""
    m, d = _mj(any_model)
    rng = np.random.default_rng(2)
    uav = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "uav")
    M = np.zeros((m.nv, m.nv))
    assert abs(m.body_subtreemass[uav] - any_model.mass_total) < 1e-12
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, any_model.n_links)
        pos, eul = rng.normal(size=3), rng.uniform(-1, 1, 3)
        _place(m, d, any_model, pos, eul, q)
        mujoco.mj_fullM(m, d, M)
        R = rotation_zyx(eul)
        ip = any_model.inertia_params(q, np.zeros(any_model.n_links))
        ms = any_model.mass_total
        scale = np.abs(M).max()
        assert np.abs(M[:3, :3] - ms * np.eye(3)).max() < 1e-10 * scale
        assert np.abs(M[:3, 3:6] + ms * R @ _skew(ip.r_oc)).max() < 1e-10 * scale
        assert np.abs(M[3:6, 3:6] - (any_model.uav_inertia + ip.I_man)).max() < 1e-10 * scale
        assert np.abs(M - _mass_matrix_numpy(any_model, q, R)).max() < 1e-10 * scale
        assert np.abs(d.subtree_com[uav] - (pos + R @ ip.r_oc)).max() < 1e-12


def test_rotor_actuators_reproduce_eq22(paper_model):
    """The six site actuators give the UAV the generalized force of eq22:
    −F_t e3 (in NED via R) and τ = A ω² about O, at a random attitude."""
    m, d = _mj(paper_model)
    rng = np.random.default_rng(3)
    eul = rng.uniform(-1, 1, 3)
    _place(m, d, paper_model, np.zeros(3), eul, np.zeros(paper_model.n_links))
    w = rng.uniform(200, 1000, 6)
    d.ctrl[:6] = paper_model.rotors.thrust_coeff * w * w
    d.ctrl[6:] = 0.0
    mujoco.mj_forward(m, d)
    ft, tau = rotor_wrench(paper_model, w)
    R = rotation_zyx(eul)
    assert np.abs(d.qfrc_actuator[:3] - R @ np.array([0, 0, -ft])).max() < 1e-10 * ft
    assert np.abs(d.qfrc_actuator[3:6] - tau).max() < 1e-12 * ft
    assert np.abs(d.qfrc_actuator[6:]).max() < 1e-12 * ft


def test_allocation_matrix_is_eq22_as_printed(paper_model):
    """allocation_matrix (the plant's rotor wrench) is eq22's matrix typed from the
    paper's LaTeX, and its wrench is the core's rotor_wrench."""
    r = paper_model.rotors
    d, ct, cq = r.arm_length, r.thrust_coeff, r.torque_coeff
    h = math.sqrt(3.0) / 2.0
    eq22 = np.array(
        [
            [ct, ct, ct, ct, ct, ct],
            [-d * ct, d * ct, 0.5 * d * ct, -0.5 * d * ct, -0.5 * d * ct, 0.5 * d * ct],
            [0, 0, h * d * ct, -h * d * ct, h * d * ct, -h * d * ct],
            [-cq, cq, -cq, cq, cq, -cq],
        ]
    )
    assert np.abs(allocation_matrix(paper_model) - eq22).max() < 1e-18
    w = np.random.default_rng(9).uniform(150, 1050, 6)
    ft, tau = aerman.rotor_wrench(paper_model, w)
    out = allocation_matrix(paper_model) @ (w * w)
    assert ft == pytest.approx(out[0], rel=1e-12)
    assert np.allclose(tau, out[1:], rtol=0, atol=1e-12)


def test_sim_takes_layout_and_rotation_from_the_core(any_model):
    """One source: the MuJoCo rotor sites and actuator yaw gears, and the sim's
    allocation matrix, are built from ``aerman._core.rotor_layout`` (bit for bit);
    ``aerman.sim.rotation_zyx`` is ``aerman._core.rotation_zyx``."""
    layout = np.asarray(_core.rotor_layout(any_model))
    m, _ = _mj(any_model)
    r = any_model.rotors
    for i, (x, y, s) in enumerate(layout, start=1):
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rotor{i}")
        assert np.array_equal(m.site_pos[sid], [x, y, 0.0])
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"rotor{i}")
        assert m.actuator_gear[aid, 5] == s * (r.torque_coeff / r.thrust_coeff)
    a = allocation_matrix(any_model)
    assert np.array_equal(a[1], -r.thrust_coeff * layout[:, 1])
    assert np.array_equal(a[2], r.thrust_coeff * layout[:, 0])
    assert np.array_equal(a[3], r.torque_coeff * layout[:, 2])
    eul = [0.3, -0.7, 2.1]
    assert np.array_equal(rotation_zyx(eul), _core.rotation_zyx(eul))


# ---------------------------------------------------------------------------
# the MjSpec build against an XML build of the same model
# ---------------------------------------------------------------------------
_PAPER_LAYOUT = [
    (0.0, 1.0, -1.0),
    (0.0, -1.0, 1.0),
    (math.sqrt(3.0) / 2.0, -0.5, -1.0),
    (-math.sqrt(3.0) / 2.0, 0.5, 1.0),
    (math.sqrt(3.0) / 2.0, 0.5, 1.0),
    (-math.sqrt(3.0) / 2.0, -0.5, -1.0),
]  # eq22 as printed: x/d, y/d, spin


def _xml_model(model):
    """The model written as MJCF text (17 significant digits) with numpy DH maths
    and the layout typed from eq22: the XML build the MjSpec one replaced."""

    def v(x):
        return " ".join(f"{float(e):.17g}" for e in np.ravel(x))

    def quat(r):
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=float).ravel())
        return v(q)

    def full(i):
        i = 0.5 * (i + i.T)
        return v([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])

    d, rot = model.rotors.arm_length, model.rotors
    w = [
        f'<mujoco><compiler angle="radian" inertiafromgeom="false" autolimits="true"/>'
        f'<option timestep="0.001" gravity="0 0 {v(model.gravity)}"><flag contact="disable"/>'
        '</option><worldbody><body name="uav"><freejoint name="uav_free"/>'
        f'<inertial pos="0 0 0" mass="{v(model.mass_uav)}" '
        f'fullinertia="{full(model.uav_inertia)}"/>'
        '<site name="imu"/>'
    ]
    w += [
        f'<site name="rotor{i}" pos="{v([x * d, y * d, 0.0])}"/>'
        for i, (x, y, _) in enumerate(_PAPER_LAYOUT, start=1)
    ]
    w.append(
        f'<body name="arm_base" pos="{v(model.base_position)}" '
        f'quat="{quat(model.base_rotation)}"><site name="mount"/>'
    )
    pos, q = np.zeros(3), "1 0 0 0"
    for j, lk in enumerate(model.links, start=1):
        ct, st = math.cos(lk.theta_offset), math.sin(lk.theta_offset)
        ca, sa = math.cos(lk.alpha), math.sin(lk.alpha)
        rz = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
        r = rz @ np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
        p = rz @ np.array([lk.a, 0.0, lk.d])
        com = p + r @ lk.com
        w.append(
            f'<body name="link{j}" pos="{v(pos)}" quat="{q}">'
            f'<joint name="joint{j}" type="hinge" axis="0 0 1"/>'
            f'<inertial pos="{v(com)}" mass="{v(lk.mass)}" '
            f'fullinertia="{full(r @ lk.inertia @ r.T)}"/>'
            f'<site name="frame{j}" pos="{v(p)}" quat="{quat(r)}"/>'
            f'<site name="com{j}" pos="{v(com)}"/>'
        )
        pos, q = p, quat(r)
    w.append("</body>" * (model.n_links + 2) + "</worldbody><actuator>")
    ratio = rot.torque_coeff / rot.thrust_coeff
    w += [
        f'<general name="rotor{i}" site="rotor{i}" gear="0 0 -1 0 0 {v(s * ratio)}"/>'
        for i, (_, _, s) in enumerate(_PAPER_LAYOUT, start=1)
    ]
    w += [
        f'<motor name="motor{j}" joint="joint{j}" gear="1"/>' for j in range(1, model.n_links + 1)
    ]
    w.append(
        '</actuator><sensor><force name="mount_force" site="mount"/>'
        '<torque name="mount_torque" site="mount"/><gyro name="gyro" site="imu"/>'
        '<accelerometer name="accelerometer" site="imu"/></sensor></mujoco>'
    )
    return mujoco.MjModel.from_xml_string("".join(w))


def test_spec_matches_the_xml_build(any_model):
    """The MjSpec model compiles to the XML build's: body masses, inertias (principal,
    and iquat up to sign), CoMs, body poses, site poses, actuator gears and the mass
    matrix at random poses, to 1e-12: an equality up to rounding (measured: bit-equal
    fields on the paper platform; on the random ones at most 6e-17 in a quaternion,
    5e-18 m in a position, 4e-18 of max|M| in M, |q_a·q_b| = 1 − 5e-15 for iquat)."""
    a, b = _xml_model(any_model), build_model(any_model)
    for field in (
        "body_mass",
        "body_inertia",
        "body_ipos",
        "body_pos",
        "body_quat",
        "site_pos",
        "site_quat",
        "actuator_gear",
    ):
        x, y = getattr(a, field), getattr(b, field)
        assert x.shape == y.shape and np.abs(x - y).max() < 1e-12, field
    iq = np.abs(np.einsum("ij,ij->i", a.body_iquat, b.body_iquat))  # q and -q are one rotation
    assert np.abs(iq - 1.0).max() < 1e-12
    assert [a.body(i).name for i in range(a.nbody)] == [b.body(i).name for i in range(b.nbody)]
    da, db = mujoco.MjData(a), mujoco.MjData(b)
    rng = np.random.default_rng(21)
    Ma, Mb = np.zeros((a.nv, a.nv)), np.zeros((b.nv, b.nv))
    for _ in range(5):
        _place(
            a,
            da,
            any_model,
            rng.normal(size=3),
            rng.uniform(-1, 1, 3),
            rng.uniform(-math.pi, math.pi, any_model.n_links),
        )
        db.qpos[:] = da.qpos
        mujoco.mj_forward(b, db)
        mujoco.mj_fullM(a, da, Ma)
        mujoco.mj_fullM(b, db, Mb)
        assert np.abs(Ma - Mb).max() < 1e-12 * np.abs(Ma).max()


def test_build_mjcf_writes_a_loadable_model(paper_model):
    """build_mjcf's XML (for a viewer; MuJoCo prints it rounded) loads and has
    the same bodies, joints, actuators and sensors."""
    a = mujoco.MjModel.from_xml_string(build_mjcf(paper_model))
    b = build_model(paper_model)
    assert (a.nbody, a.njnt, a.nu, a.nsensor, a.nsite) == (
        b.nbody,
        b.njnt,
        b.nu,
        b.nsensor,
        b.nsite,
    )
    assert np.abs(a.body_mass - b.body_mass).max() < 1e-5 * b.body_mass.max()


def test_build_mjcf_rejects_bad_options(paper_model):
    """Bad integrator/timestep names the argument."""
    with pytest.raises(ValueError, match="integrator"):
        build_mjcf(paper_model, integrator="leapfrog")
    with pytest.raises(ValueError, match="timestep"):
        build_mjcf(paper_model, timestep=0.0)


def _borinot():
    """Borinot (a published URDF, general joints) with a hexarotor table."""
    from conftest import PAPER_MODEL

    root = PAPER_MODEL.parent
    p = aerman.urdf.read_urdf(root / "borinot_flying_arm_2.urdf")
    rotors = {
        "arm_length": 0.185,
        "thrust_coeff": 1.2e-5,
        "torque_coeff": 2.0e-7,
        "min_speed": 100.0,
        "max_speed": 1000.0,
    }
    return aerman.Model(p.to_model_dict() | {"rotors": rotors}, source="borinot")


def test_placement_arm_compiles_to_the_core_model():
    """An arm of general joints (Borinot's URDF): MuJoCo's link CoMs, total mass
    and composite inertia equal the core's link_coms, m_s, r_oc and I_b + I_man
    (the core is checked against Pinocchio's URDF parser in test_urdf_core),
    to 1e-12 m and 1e-10 of max|M|, at random poses and joint angles."""
    model = _borinot()
    assert model.placements
    m, d = _mj(model)
    rng = np.random.default_rng(3)
    uav = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "uav")
    M = np.zeros((m.nv, m.nv))
    assert abs(m.body_subtreemass[uav] - model.mass_total) < 1e-12
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, model.n_links)
        pos, eul = rng.normal(size=3), rng.uniform(-1, 1, 3)
        _place(m, d, model, pos, eul, q)
        R = d.xmat[uav].reshape(3, 3)
        coms = np.array(
            [
                R.T @ (d.xipos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"link{j}")] - pos)
                for j in range(1, model.n_links + 1)
            ]
        )
        assert np.abs(coms - model.link_coms(q)).max() < 1e-12
        mujoco.mj_fullM(m, d, M)
        ip = model.inertia_params(q, np.zeros(model.n_links))
        scale = np.abs(M).max()
        assert np.abs(M[3:6, 3:6] - (model.uav_inertia + ip.I_man)).max() < 1e-10 * scale
        assert np.abs(M[:3, 3:6] + model.mass_total * R @ _skew(ip.r_oc)).max() < 1e-10 * scale
