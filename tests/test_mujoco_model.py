"""The generated MuJoCo model and plant against the core model.

Checks: link CoMs and the full mass matrix (composite inertia about O) of the
MJCF against the core's kinematics and an independent numpy DH chain; the
disturbance "measured" from MuJoCo's own accelerations against
``Model.disturbance(exact=True)`` fed with those accelerations; the mount
sensor moved to O; MuJoCo's gyro/accelerometer; the servo; the hover helper.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import aerman
from aerman import _core
from aerman.sim import (
    Delay,
    HoverController,
    Plant,
    SensorNoise,
    allocate,
    allocation_matrix,
    build_mjcf,
    build_model,
    euler_zyx,
    hover_rotor_speeds,
    rotation_zyx,
    rotor_wrench,
)
from aerman.trajectories import experiment1, random_multisine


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


@pytest.fixture(scope="module", params=MODELS)
def any_model(request, paper_model):
    if request.param == "paper":
        return paper_model
    if request.param == "random3":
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


# ---------------------------------------------------------------------------
# the plant's "measured" disturbance against the core model
# ---------------------------------------------------------------------------
def _moving_plant(model, integrator="euler", substeps=1, seed=4):
    traj = random_multisine(duration=5.0, n_joints=model.n_links, seed=seed, ramp=0.0)
    plant = Plant(model, integrator=integrator, substeps=substeps)
    plant.reset(
        position=(0.1, -0.2, -1.0),
        euler=(0.2, -0.15, 1.0),
        velocity=(1.0, 0.2, -0.5),
        body_rate=(0.5, -0.4, 0.8),
        reference=traj,
    )
    u = hover_rotor_speeds(model) * np.array([1.03, 0.97, 1.0, 1.02, 0.98, 1.01])
    return plant, u


@pytest.mark.parametrize("integrator,substeps", [("euler", 1), ("rk4", 2), ("implicitfast", 3)])
def test_measured_disturbance_equals_exact_model(paper_model, integrator, substeps):
    """τ_dis = I_b ω̇ + ω × I_b ω − τ_rotors and F_dis = m_s v̇ + F_t R e3 − m_s g e3
    from MuJoCo's own accelerations equal Model.disturbance(exact=True) fed with
    MuJoCo's q, q̇, q̈, attitude, ω, ω̇, v̇, to 1e-9 of the disturbance scale, at
    every step of a fast arm motion with the UAV rotating; the mount sensor moved
    to O gives the same wrench; MuJoCo's gyro and accelerometer equal ω and f."""
    plant, u = _moving_plant(paper_model, integrator, substeps)
    rows = []
    for _ in range(200):
        s = plant.step(u)
        T = s.truth
        F, tau = paper_model.disturbance(
            T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
        )
        rows.append((T.tau_dis, tau, T.F_dis, F, T.tau_dis_mount, T.F_dis_mount))
        assert np.abs(T.gyro - T.body_rate).max() < 1e-12
        assert np.abs(T.accelerometer - T.specific_force).max() < 1e-12
        assert (
            np.abs(T.specific_force - T.rotation.T @ (T.v_dot - [0, 0, paper_model.gravity])).max()
            < 1e-12
        )
    a = np.array(rows)  # (N, 6, 3)
    tau_scale = np.abs(a[:, 0]).max()
    f_scale = np.abs(a[:, 2]).max()
    assert tau_scale > 0.1 and f_scale > 0.5  # the motion does disturb
    assert np.abs(a[:, 0] - a[:, 1]).max() < 1e-9 * tau_scale
    assert np.abs(a[:, 2] - a[:, 3]).max() < 1e-9 * f_scale
    assert np.abs(a[:, 4] - a[:, 0]).max() < 1e-9 * tau_scale
    assert np.abs(a[:, 5] - a[:, 2]).max() < 1e-9 * f_scale


def test_measured_disturbance_exact_on_random_models():
    """The same agreement (1e-9) on random 1- and 3-link platforms with DH
    offsets, d ≠ 0, full link inertias and a tilted arm base."""
    for model in (_random_model(11, 3), _random_model(5, 1)):
        plant, u = _moving_plant(model, seed=7)
        worst_t = worst_f = scale_t = scale_f = 0.0
        for _ in range(100):
            T = plant.step(u).truth
            F, tau = model.disturbance(
                T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
            )
            worst_t = max(
                worst_t, np.abs(tau - T.tau_dis).max(), np.abs(T.tau_dis_mount - T.tau_dis).max()
            )
            worst_f = max(worst_f, np.abs(F - T.F_dis).max(), np.abs(T.F_dis_mount - T.F_dis).max())
            scale_t = max(scale_t, np.abs(T.tau_dis).max())
            scale_f = max(scale_f, np.abs(T.F_dis).max())
        assert scale_t > 0.01 and scale_f > 0.1
        assert worst_t < 1e-9 * scale_t
        assert worst_f < 1e-9 * scale_f


def test_paper_form_differs_measurably(paper_model):
    """eq21 (exact=False) against the same MuJoCo truth: on this fast motion with
    the UAV rotating its NRMSE is tens of percent on every axis (measured ~0.6,
    0.8, 1.2), far above the exact form's ~1e-14; F_dis (eq20, exact) is the same
    in both forms."""
    plant, u = _moving_plant(paper_model)
    truth, paper = [], []
    for _ in range(300):
        T = plant.step(u).truth
        F2, tau2 = paper_model.disturbance(
            T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=False
        )
        truth.append(T.tau_dis)
        paper.append(tau2)
        assert np.abs(F2 - T.F_dis).max() < 1e-9 * max(1.0, np.abs(T.F_dis).max())
    truth, paper = np.array(truth), np.array(paper)
    nrmse = np.sqrt(((paper - truth) ** 2).mean(0)) / np.sqrt((truth**2).mean(0))
    assert np.all(nrmse > 0.2), nrmse


def test_paper_form_error_on_experiment1(paper_model):
    """On experiment 1 with both joints swinging (1.5 s from t = 26 s) and the UAV
    hovering, eq21 misses the MuJoCo truth by an NRMSE of several percent (x) to
    tens of percent (y, z) (measured 0.042, 0.24, 0.62 over 2 s; over the whole
    50 s run 0.047, 0.103, 0.570), while the exact form agrees to 1e-9."""
    traj = experiment1()
    plant = Plant(paper_model)
    s = plant.reset(reference=lambda t: traj(t + 26.0))
    ctrl = HoverController(paper_model)
    truth, paper, exact = [], [], []
    for _ in range(1500):
        s = plant.step(ctrl(s))
        T = s.truth
        args = (T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot)
        truth.append(T.tau_dis)
        paper.append(paper_model.disturbance(*args, exact=False)[1])
        exact.append(paper_model.disturbance(*args, exact=True)[1])
    truth, paper, exact = map(np.array, (truth, paper, exact))
    rms = np.sqrt((truth**2).mean(0))
    nrmse_paper = np.sqrt(((paper - truth) ** 2).mean(0)) / rms
    assert np.abs(exact - truth).max() < 1e-9 * np.abs(truth).max()
    assert nrmse_paper[0] > 0.02 and nrmse_paper[1] > 0.1 and nrmse_paper[2] > 0.3, nrmse_paper


def test_external_wrench_shows_in_body_disturbance_not_mount(paper_model):
    """An external wrench on the UAV enters τ_dis/F_dis (body accelerations) and
    not the mount pair: the difference is exactly that wrench."""
    plant, u = _moving_plant(paper_model)
    f_ext, t_ext = np.array([1.5, -2.0, 0.7]), np.array([0.3, -0.1, 0.05])
    plant.set_external_wrench(f_ext, t_ext)
    for _ in range(50):
        T = plant.step(u).truth
        assert np.abs(T.tau_dis - T.tau_dis_mount - t_ext).max() < 1e-10
        assert np.abs(T.F_dis - T.F_dis_mount - f_ext).max() < 1e-10


def test_mount_sensor_at_rest_carries_arm_weight(paper_model):
    """Held static (thrust m_s g, rotor torque −m_s r_oc × g e3 from allocate, arm
    still) nothing accelerates, the arm pushes the UAV down with m_man g at the
    mount (Σ_B) and τ_dis is the arm's gravity moment m_s r_oc × g e3."""
    q = np.array([0.7, -0.4])
    ip = paper_model.inertia_params(q, np.zeros(2))
    g, ms = paper_model.gravity, paper_model.mass_total
    moment = ms * np.cross(ip.r_oc, [0.0, 0.0, g])
    w, sat = allocate(paper_model, ms * g, -moment)
    assert not sat
    plant = Plant(paper_model)
    T = plant.reset(q=q, rotor_speeds=w).truth
    assert np.abs(np.concatenate([T.v_dot, T.body_rate_dot, T.qdd])).max() < 1e-9
    assert np.abs(T.mount_force - [0, 0, paper_model.mass_arm * g]).max() < 1e-9
    assert np.abs(T.tau_dis - moment).max() < 1e-9
    assert np.abs(T.tau_dis_mount - moment).max() < 1e-9
    assert np.abs(T.F_dis).max() < 1e-9


# ---------------------------------------------------------------------------
# servo, timing and API
# ---------------------------------------------------------------------------
def test_servo_tracks_reference_and_state_is_one_instant(paper_model):
    """The joints follow the reference (|q − q_ref| < 2e-3 rad on a fast
    multisine, < 2e-4 on experiment 1); q̈ is the servo law at the logged
    instant; t advances by dt exactly; state() is the step's return value."""
    for traj, tol in (
        (random_multisine(duration=2.0, seed=2, ramp=0.0), 2e-3),
        (experiment1(ramp=0.0), 2e-4),
    ):
        plant = Plant(paper_model)
        s = plant.reset(reference=traj)
        u = hover_rotor_speeds(paper_model)
        for k in range(1, 301):
            s = plant.step(u)
            assert s is plant.state()
            assert s.t == pytest.approx(k * 1e-3, abs=1e-12)
            T = s.truth
            assert np.abs(T.q - s.q_ref).max() < tol
            law = s.qdd_ref + plant.kd * (s.qd_ref - T.qd) + plant.kp * (s.q_ref - T.q)
            assert np.abs(T.qdd - law).max() < 1e-9 * max(1.0, np.abs(law).max())
            q_ref, _qd_ref, qdd_ref = traj(s.t)
            assert np.array_equal(q_ref, s.q_ref) and np.array_equal(qdd_ref, s.qdd_ref)


def test_array_reference_is_held_and_reported(paper_model):
    """An array reference is held over the period and reported; a joint at a held
    q_ref with q̇_ref = q̈_ref = 0 stays there."""
    plant = Plant(paper_model, substeps=2)
    q = np.array([0.3, -0.2])
    plant.reset(q=q)
    for _ in range(100):
        s = plant.step(hover_rotor_speeds(paper_model), q, np.zeros(2), np.zeros(2))
    assert np.array_equal(s.q_ref, q)
    assert np.abs(s.truth.q - q).max() < 1e-9


def test_rotor_clipping_and_saturation_flag(paper_model):
    """Commands outside [min_speed, max_speed] are clipped and flagged."""
    plant = Plant(paper_model)
    r = paper_model.rotors
    cmd = np.array([0.0, 2000.0, 500.0, 500.0, 500.0, 500.0])
    T = plant.step(cmd).truth
    assert T.saturated
    assert T.rotor_speeds[0] == r.min_speed and T.rotor_speeds[1] == r.max_speed
    ft, tau = rotor_wrench(paper_model, T.rotor_speeds)
    assert T.thrust == pytest.approx(ft) and np.allclose(T.torque, tau)
    assert not plant.step(hover_rotor_speeds(paper_model)).truth.saturated


def test_bad_inputs_name_the_argument(paper_model):
    """Shapes, NaN and options are checked with the argument's name."""
    plant = Plant(paper_model)
    with pytest.raises(ValueError, match="rotor_speeds"):
        plant.step(np.ones(5))
    with pytest.raises(ValueError, match="rotor_speeds"):
        plant.step([np.nan] * 6)
    with pytest.raises(ValueError, match="q_ref"):
        plant.step(hover_rotor_speeds(paper_model), np.zeros(3))
    with pytest.raises(ValueError, match="qd_ref"):
        plant.step(hover_rotor_speeds(paper_model), experiment1(), np.zeros(2))
    with pytest.raises(ValueError, match="euler"):
        plant.reset(euler=(0.0, 0.0))
    with pytest.raises(ValueError, match="integrator"):
        Plant(paper_model, integrator="verlet")
    with pytest.raises(ValueError, match="substeps"):
        Plant(paper_model, substeps=0)
    with pytest.raises(ValueError, match="reference q"):
        plant.reset(reference=lambda t: (np.zeros(3), np.zeros(3), np.zeros(3)))
    with pytest.raises(ValueError, match=r"SensorNoise\.gyro"):
        SensorNoise(gyro=-1.0)


def test_reset_pose_round_trips(paper_model):
    """reset() puts O at the NED position with the Z-Y-X attitude and rates asked for."""
    plant = Plant(paper_model)
    eul = np.array([0.3, -0.5, 2.5])
    s = plant.reset(
        position=(1, 2, -3), euler=eul, velocity=(0.1, 0.2, 0.3), body_rate=(0.4, 0.5, 0.6)
    )
    assert np.allclose(s.position, [1, 2, -3]) and np.allclose(s.velocity, [0.1, 0.2, 0.3])
    assert np.abs(s.euler - eul).max() < 1e-12
    assert np.abs(euler_zyx(rotation_zyx(eul)) - eul).max() < 1e-12
    assert np.allclose(s.body_rate, [0.4, 0.5, 0.6]) and s.t == 0.0


def test_sensor_noise_is_seeded_and_has_the_asked_spread(paper_model):
    """Noise is reproducible per seed, absent from the truth, and its sample
    standard deviation is within 10 % of the configured one (2000 samples)."""
    noise = SensorNoise.hover_experiment()

    def run(seed):
        plant = Plant(paper_model, noise=noise, seed=seed)
        s = plant.reset(q=[0.2, -0.3])
        errs = {
            k: []
            for k in ("position", "velocity", "euler", "body_rate", "specific_force", "q", "qd")
        }
        u = hover_rotor_speeds(paper_model)
        for _ in range(2000):
            T = s.truth
            for k in errs:
                errs[k].append(getattr(s, k) - getattr(T, k))
            s = plant.step(u)
        return {k: np.array(v) for k, v in errs.items()}

    a, b = run(7), run(7)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    expect = {
        "position": 1e-3,
        "velocity": 0.01,
        "euler": 1e-3,
        "body_rate": 5e-3,
        "specific_force": 0.05,
        "q": 5e-4,
        "qd": 0.01,
    }
    for k, std in expect.items():
        assert np.all(np.abs(a[k].std(0) / std - 1.0) < 0.1), k
    c = run(8)
    assert not np.array_equal(a["q"], c["q"])


def test_delay_returns_the_state_of_k_minus_steps():
    """Delay(steps, x0): the first ``steps`` calls return x0, then call k returns
    the argument of call k − steps; steps = 0 is the identity."""
    d = Delay(3, -1)
    assert [d(k) for k in range(8)] == [-1, -1, -1, 0, 1, 2, 3, 4]
    z = Delay(0, -1)
    assert [z(k) for k in range(3)] == [0, 1, 2]
    with pytest.raises(ValueError, match="steps"):
        Delay(-1, 0)


# ---------------------------------------------------------------------------
# the hover helper
# ---------------------------------------------------------------------------
def test_allocate_inverts_eq22_and_desaturates_yaw_first(paper_model):
    """allocate reproduces (F_t, τ) exactly when it fits; with too much yaw demand
    it keeps thrust, roll and pitch and reduces only yaw."""
    ms, g = paper_model.mass_total, paper_model.gravity
    A = allocation_matrix(paper_model)
    w, sat = allocate(paper_model, ms * g, [0.3, -0.2, 0.1])
    assert not sat
    assert np.abs(A @ (w * w) - [ms * g, 0.3, -0.2, 0.1]).max() < 1e-9
    w, sat = allocate(paper_model, ms * g, [0.3, -0.2, 5.0])
    assert sat
    out = A @ (w * w)
    assert np.abs(out[:3] - [ms * g, 0.3, -0.2]).max() < 1e-9
    assert 0.0 < out[3] < 5.0
    r = paper_model.rotors
    assert np.all(w >= r.min_speed - 1e-9) and np.all(w <= r.max_speed + 1e-9)


def test_hover_controller_holds_position_during_experiment1(paper_model):
    """The hover helper keeps O within 0.1 m and the tilt within 0.1 rad of the
    set point over 3 s of experiment 1, without rotor saturation."""
    plant = Plant(paper_model)
    s = plant.reset(reference=experiment1())
    ctrl = HoverController(paper_model)
    for _ in range(3000):
        s = plant.step(ctrl(s))
        assert not s.truth.saturated
        assert np.abs(s.truth.position).max() < 0.1
        assert np.abs(s.truth.euler[:2]).max() < 0.1


def test_log_row_round_trips_through_the_log_reader(paper_model, tmp_path):
    """PlantState.log_row() follows logio.log_header(n): written with
    write_csv_atomic and read back with read_log, every group is the state's."""
    from aerman.logio import log_header, read_log, write_csv_atomic

    plant = Plant(paper_model, noise=SensorNoise.estimator_experiment(), seed=3)
    s = plant.reset(reference=experiment1())
    states = [s]
    for _ in range(20):
        s = plant.step(hover_rotor_speeds(paper_model) * 1.01)
        states.append(s)
    header = log_header(paper_model.n_links)
    rows = [x.log_row() for x in states]
    assert all(len(r) == len(header) for r in rows)
    path = tmp_path / "log.csv"
    write_csv_atomic(path, header, rows)
    log = read_log(path, paper_model.n_links)

    def pick(f):
        return np.array([f(x) for x in states])

    assert np.array_equal(log.t, pick(lambda x: x.t))
    assert np.array_equal(log.position, pick(lambda x: x.position))
    assert np.array_equal(log.body_rate, pick(lambda x: x.body_rate))
    assert np.array_equal(log.q, pick(lambda x: x.q))
    assert np.array_equal(log.qdd, pick(lambda x: x.qdd_ref))
    assert np.array_equal(log.specific_force, pick(lambda x: x.specific_force))
    assert np.array_equal(log.rotor_speeds, pick(lambda x: x.truth.rotor_speeds))
    assert np.array_equal(log.tau_measured, pick(lambda x: x.truth.tau_dis))
    assert np.array_equal(log.F_measured, pick(lambda x: x.truth.F_dis))
