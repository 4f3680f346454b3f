"""MuJoCo's own URDF compiler as a second reader.

Each published URDF of ``example-robot-data`` (Borinot, Hextilt) is compiled by
``mujoco.MjSpec`` with its ``<visual>`` and ``<collision>`` elements (and so
every mesh reference) removed, fixed links kept as bodies (``fusestatic`` off),
no inertia balancing and no inertia from geoms, so every body's inertia is the
URDF's ``<inertial>``. A free joint is added to the root link, and rotor sites
with site actuators and a gyro at the base (they do not enter the dynamics).

Asserted at random states, to 1e-10 relative (‖a − b‖ ≤ 1e-10 ‖b‖):

- its mass matrix (``mj_fullM``) and bias forces (``qfrc_bias``) equal
  Pinocchio's ``crba`` (symmetrised) and ``nle`` on the same URDF with a free-flyer
  root, joints matched by name, moved to MuJoCo's coordinates;
- the plant aerman builds for ``examples/borinot.toml`` (:mod:`aerman.sim.mjcf`,
  base at O, the UAV body's CoM, Σ_B FRD, world NED) has the same mass matrix
  and bias forces as MuJoCo's own compile of the URDF (base at the base link's
  origin, FLU, world z-up), moved to the URDF's coordinates.

Coordinates. MuJoCo's free joint: qpos ``(p, w, x, y, z)``, qvel ``(ṗ in the
world, ω in the body)``; Pinocchio's free flyer: q ``(p, x, y, z, w)``, v
``(ṗ in the body, ω in the body)``. For two coordinate sets with
``v_a = T(q) v_b``, power equivalence gives ``M_b = Tᵀ M_a T`` and
``b_b = Tᵀ (b_a + M_a Ṫ v_b)``.
"""

from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import aerman
from aerman.sim.mjcf import build_model
from aerman.urdf import FLU_TO_FRD, read_urdf

RTOL = 1e-10
ROOT = Path(__file__).resolve().parents[1]
ROBOTS = Path(
    str(
        importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots"
        )
    )
)
PUBLISHED = {
    "borinot": ROBOTS / "borinot_description/urdf/borinot_flying_arm_2.urdf",
    "hextilt": ROBOTS / "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
}
STATES = 20
# the worst over STATES random states, measured: Pinocchio 1.3e-15, plant 2.5e-16;
# asserted ≤ RTOL and, to catch a regression long before it, ≤ TIGHT (8x margin)
TIGHT = 1e-14


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rel(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def mujoco_from_urdf(path: Path) -> mujoco.MjModel:
    """MuJoCo's compile of the URDF: no visuals, collisions or meshes, fixed
    links kept, inertias as written; a free joint on the root link."""
    text = path.read_text()
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)
    assert "<mesh" not in text and "<mujoco" not in text
    text = re.sub(
        r"(<robot\b[^>]*>)",
        r'\1<mujoco><compiler fusestatic="false" discardvisual="true"'
        r' balanceinertia="false" inertiafromgeom="false"/></mujoco>',
        text,
        count=1,
    )
    spec = mujoco.MjSpec.from_string(text)
    base = spec.worldbody.first_body()
    base.add_freejoint(name="base_free")
    base.add_site(name="imu")
    for i in range(6):
        a = np.pi / 6 + i * np.pi / 3
        base.add_site(name=f"rotor{i + 1}", pos=[0.2 * np.cos(a), 0.2 * np.sin(a), 0.0])
        spec.add_actuator(
            name=f"rotor{i + 1}",
            target=f"rotor{i + 1}",
            trntype=mujoco.mjtTrn.mjTRN_SITE,
            gear=[0.0, 0.0, 1.0, 0.0, 0.0, 0.016 * (-1) ** i],
        )
    spec.add_sensor(
        name="gyro",
        type=mujoco.mjtSensor.mjSENS_GYRO,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="imu",
    )
    m = spec.compile()
    assert np.allclose(m.opt.gravity, [0.0, 0.0, -9.81], rtol=0.0, atol=0.0)
    return m


def dynamics(
    m: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    return full, d.qfrc_bias.copy()


def arm_joints(m: mujoco.MjModel) -> list[Any]:
    return [m.joint(j) for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]


def random_quaternion(rng: np.random.Generator) -> np.ndarray:
    """Unit quaternion (w, x, y, z)."""
    quat = rng.normal(size=4)
    return quat / np.linalg.norm(quat)


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_mujoco_urdf_equals_pinocchio(name: str) -> None:
    path = PUBLISHED[name]
    m = mujoco_from_urdf(path)
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pd = pm.createData()
    assert pm.gravity.linear.tolist() == [0.0, 0.0, -9.81]
    joints = arm_joints(m)
    # the same moving joints in the same order, by name (each revolute, one coordinate)
    assert [j.name for j in joints] == list(pm.names[2:])
    assert m.nv == pm.nv and m.nq == pm.nq
    rng = np.random.default_rng(20261216)
    worst_m = worst_b = 0.0
    for _ in range(STATES):
        quat = random_quaternion(rng)  # (w, x, y, z)
        pos = rng.uniform(-1.0, 1.0, 3)
        v_body, omega = rng.normal(size=3), rng.normal(size=3)
        qp, vp = np.zeros(pm.nq), np.zeros(pm.nv)
        qp[:3], qp[3:6], qp[6] = pos, quat[1:], quat[0]
        vp[:3], vp[3:6] = v_body, omega
        qm, vm = np.zeros(m.nq), np.zeros(m.nv)
        qm[:3], qm[3:7] = pos, quat
        rot = pin.Quaternion(quat[0], *quat[1:]).toRotationMatrix()
        # T: v_mj = T v_pin
        t = np.zeros((m.nv, m.nv))
        t[:3, :3], t[3:6, 3:6] = rot, np.eye(3)
        for j in joints:
            pj = pm.joints[pm.getJointId(j.name)]
            assert pj.nq == 1 and pj.nv == 1
            angle, rate = rng.uniform(-np.pi, np.pi), rng.normal()
            qp[pj.idx_q], vp[pj.idx_v] = angle, rate
            qm[m.jnt_qposadr[j.id]], t[m.jnt_dofadr[j.id], pj.idx_v] = angle, 1.0
        vm[:] = t @ vp
        t_dot_v = np.zeros(m.nv)
        t_dot_v[:3] = rot @ np.cross(omega, v_body)  # Ṙ = R ω̂
        mass_mj, bias_mj = dynamics(m, qm, vm)
        mass_pin = pin.crba(pm, pd, qp)
        mass_pin = np.triu(mass_pin) + np.triu(mass_pin, 1).T
        nle_pin = pin.nle(pm, pd, qp, vp)
        t_inv = np.linalg.inv(t)
        mass_ref = t_inv.T @ mass_pin @ t_inv
        bias_ref = t_inv.T @ nle_pin - mass_ref @ t_dot_v
        worst_m = max(worst_m, rel(mass_mj, mass_ref))
        worst_b = max(worst_b, rel(bias_mj, bias_ref))
    print(f"{name}: M {worst_m:.2e}, bias {worst_b:.2e}")
    assert worst_m <= TIGHT and worst_b <= TIGHT, (worst_m, worst_b)  # TIGHT < RTOL


def test_plant_equals_mujoco_urdf() -> None:
    """aerman's plant of examples/borinot.toml against MuJoCo's own URDF compile.

    URDF coordinates u: base link origin p, ``R_u`` (world z-up), ``(ṗ world,
    ω_u body FLU, q)``. Plant coordinates a: O, ``R_B = D R_u D`` (world NED,
    ``D = diag(1, −1, −1)``), ``(ȯ NED, ω_B = D ω_u, q)``, with
    ``o = D (p + R_u c)``, c = O in the base link's frame. So ``T`` has blocks
    ``D``, ``−D R_u ĉ``, ``D``, 1 and ``Ṫ v = −D R_u ω̂ ĉ ω = D R_u (ω × (ω × c))``.
    """
    path = ROOT / "examples" / "borinot_flying_arm_2.urdf"
    mu = mujoco_from_urdf(path)
    model = aerman.load_model(ROOT / "examples" / "borinot.toml")
    ma = build_model(model)
    platform = read_urdf(path)
    c = np.asarray(platform.origin_in_base_link, dtype=float)
    dd = FLU_TO_FRD
    assert ma.nv == mu.nv == 8
    joints_u = arm_joints(mu)
    joints_a = arm_joints(ma)
    assert len(joints_u) == len(joints_a) == model.n_links
    assert [j.name for j in joints_u] == list(platform.joint_names)
    rng = np.random.default_rng(7)
    worst_m = worst_b = 0.0
    for _ in range(STATES):
        quat = random_quaternion(rng)
        rot = pin.Quaternion(quat[0], *quat[1:]).toRotationMatrix()
        pos, v_world, omega = rng.uniform(-1.0, 1.0, 3), rng.normal(size=3), rng.normal(size=3)
        angles, rates = rng.uniform(-np.pi, np.pi, model.n_links), rng.normal(size=model.n_links)
        qu, vu = np.zeros(mu.nq), np.zeros(mu.nv)
        qu[:3], qu[3:7], vu[:3], vu[3:6] = pos, quat, v_world, omega
        rot_b = dd @ rot @ dd
        qa, va = np.zeros(ma.nq), np.zeros(ma.nv)
        qa[:3] = dd @ (pos + rot @ c)
        quat_b = np.zeros(4)
        mujoco.mju_mat2Quat(quat_b, rot_b.flatten())
        qa[3:7] = quat_b
        t = np.zeros((ma.nv, mu.nv))
        t[:3, :3], t[:3, 3:6], t[3:6, 3:6] = dd, -dd @ rot @ skew(c), dd
        for k, (ju, ja) in enumerate(zip(joints_u, joints_a, strict=True)):
            qu[mu.jnt_qposadr[ju.id]], vu[mu.jnt_dofadr[ju.id]] = angles[k], rates[k]
            qa[ma.jnt_qposadr[ja.id]] = angles[k]
            t[ma.jnt_dofadr[ja.id], mu.jnt_dofadr[ju.id]] = 1.0
        va[:] = t @ vu
        t_dot_v = np.zeros(ma.nv)
        t_dot_v[:3] = dd @ rot @ np.cross(omega, np.cross(omega, c))
        mass_u, bias_u = dynamics(mu, qu, vu)
        mass_a, bias_a = dynamics(ma, qa, va)
        mass_ref = t.T @ mass_a @ t
        bias_ref = t.T @ (bias_a + mass_a @ t_dot_v)
        worst_m = max(worst_m, rel(mass_ref, mass_u))
        worst_b = max(worst_b, rel(bias_ref, bias_u))
    print(f"plant: M {worst_m:.2e}, bias {worst_b:.2e}")
    assert worst_m <= TIGHT and worst_b <= TIGHT, (worst_m, worst_b)  # TIGHT < RTOL
