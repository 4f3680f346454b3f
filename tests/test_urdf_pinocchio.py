"""aerman.urdf against Pinocchio's own URDF parser.

Each URDF is read by :func:`aerman.urdf.read_urdf` and by
``pinocchio.buildModelFromUrdf(path, JointModelFreeFlyer())``; the free flyer is
held at the identity, so Pinocchio's world is the base link's URDF frame (FLU,
origin at the link origin). Its quantities are moved to Σ_B with
``p_B = diag(1, −1, −1) (p − O)``, O the UAV body's CoM. Asserted, to 1e-10
relative (‖a − b‖ ≤ 1e-10 (‖b‖ + floor), floor the arm's reach or inertia
scale), the tolerance the core will be held to; the numpy reader's own worst
error is also asserted, ≤ 1e-14 (measured 1.2e-15):

- m_b, I_b and O against the free flyer's body inertia ``model.inertias[1]``
  (Pinocchio merges fixed links into it);
- each link's mass against Pinocchio's merged body of its joint;
- link CoMs against ``data.oMi[j] * inertias[j].lever``;
- CoM Jacobians against the joint Jacobians (LOCAL_WORLD_ALIGNED) shifted to
  the CoM, ``J_v − [p_c − o]× J_ω``;
- r_oc and I_man against CRBA's top-left 6×6 block (the whole system's spatial
  inertia at the base frame): total mass, CoM lever → r_oc; rotational block
  moved from the base origin to O, minus I_b → I_man.

On the published robots of ``example-robot-data`` (Borinot, Hextilt) and on
random chains written by the test (random placements, axes including negative
and oblique ones, physical inertias, fixed links with and without mass, links
without ``<inertial>``, continuous joints, a massless moving branch).
"""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from aerman import MAX_LINKS
from aerman.urdf import FLU_TO_FRD, UrdfPlatform, read_urdf

RTOL = 1e-10  # the tolerance the core will be held to on these platforms
READER_RTOL = 1e-14  # this numpy reader: measured 1.2e-15 worst over all cases, 8x margin
D = FLU_TO_FRD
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


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rel(a, b, floor: float) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + floor))


def scales(p: UrdfPlatform) -> tuple[float, float]:
    """Floors: the arm's reach (m) and its inertia scale (kg m²)."""
    reach = sum(float(np.linalg.norm(lk.translation) + np.linalg.norm(lk.com)) for lk in p.links)
    inertia = p.mass_arm * reach**2 + sum(float(np.abs(lk.inertia).sum()) for lk in p.links)
    return reach, inertia


def pinocchio_reference(path: Path, p: UrdfPlatform, q: np.ndarray, rng) -> dict:
    """Pinocchio's quantities at the arm angles q (dropped joints at random
    angles), in Σ_B, about O."""
    pm = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    pd = pm.createData()
    qp = pin.neutral(pm)
    angles = {name: float(v) for name, v in zip(p.joint_names, q, strict=True)}
    angles.update({name: rng.uniform(-3, 3) for name in p.dropped_joints})
    assert pm.njoints - 2 == len(angles), "every other URDF joint is fixed"
    for name, v in angles.items():
        jm = pm.joints[pm.getJointId(name)]
        if jm.nq == 2:  # continuous joint: (cos q, sin q)
            qp[jm.idx_q : jm.idx_q + 2] = (math.cos(v), math.sin(v))
        else:
            qp[jm.idx_q] = v
    pin.computeJointJacobians(pm, pd, qp)  # also the forward kinematics
    base = pm.inertias[1]
    o = base.lever.copy()
    ids = [pm.getJointId(name) for name in p.joint_names]
    cols = [pm.joints[j].idx_v for j in ids]
    coms, jacs, masses = [], np.zeros((p.n, 6, p.n)), []
    for k, jid in enumerate(ids):
        pc = pd.oMi[jid].act(pm.inertias[jid].lever)
        coms.append(D @ (pc - o))
        masses.append(pm.inertias[jid].mass)
        jj = np.asarray(pin.getJointJacobian(pm, pd, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        jv = jj[:3] - skew(pc - pd.oMi[jid].translation) @ jj[3:]
        jacs[k, :3] = D @ jv[:, cols]
        jacs[k, 3:] = D @ jj[3:, cols]
    m = pin.crba(pm, pd, qp)
    ms = m[0, 0]
    s = m[3:6, :3] / ms  # [c]×, c the system CoM in the base frame
    c = np.array([s[2, 1], s[0, 2], s[1, 0]])
    i_o = m[3:6, 3:6] - ms * skew(c).T @ skew(c) + ms * skew(c - o).T @ skew(c - o)
    i_b = D @ base.inertia @ D
    return {
        "m_b": base.mass,
        "I_b": i_b,
        "O": o,
        "masses": np.array(masses),
        "m_s": ms,
        "coms": np.array(coms),
        "jacs": jacs,
        "r_oc": D @ (c - o),
        "I_man": D @ i_o @ D - i_b,
        "s_antisym": float(np.abs(s + s.T).max()),
    }


def check_against_pinocchio(path: Path, p: UrdfPlatform, rng, n_states: int = 3) -> float:
    """Assert every quantity at n_states random q; return the largest error."""
    reach, inertia = scales(p)
    worst = 0.0
    for _ in range(n_states):
        q = rng.uniform(-math.pi, math.pi, p.n)
        ref = pinocchio_reference(path, p, q, rng)
        assert ref["s_antisym"] <= 1e-12 * reach
        errs = {
            "m_b": abs(p.uav_mass - ref["m_b"]) / ref["m_b"],
            "I_b": rel(p.uav_inertia, ref["I_b"], 0.0),
            "O": rel(p.origin_in_base_link, ref["O"], reach),
            "link masses": rel([lk.mass for lk in p.links], ref["masses"], p.mass_total),
            "m_s": abs(p.mass_total - ref["m_s"]) / ref["m_s"],
            "link CoMs": rel(p.link_coms(q), ref["coms"], reach),
            "CoM Jacobians (linear)": rel(p.com_jacobians(q)[:, :3], ref["jacs"][:, :3], reach),
            "CoM Jacobians (angular)": rel(p.com_jacobians(q)[:, 3:], ref["jacs"][:, 3:], 1.0),
            "r_oc": rel(p.r_oc(q), ref["r_oc"], reach),
            "I_man": rel(p.inertia_arm(q), ref["I_man"], inertia),
        }
        for what, e in errs.items():
            assert e <= RTOL, f"{path.name}: {what}: relative error {e:.3e} at q = {q.tolist()}"
        worst = max(worst, *errs.values())
    return worst


@pytest.mark.parametrize("robot", sorted(PUBLISHED))
def test_published_robots_match_pinocchio(robot):
    path = PUBLISHED[robot]
    p = read_urdf(path)
    assert p.n == {"borinot": 2, "hextilt": 5}[robot]
    assert check_against_pinocchio(path, p, np.random.default_rng(7), n_states=10) <= READER_RTOL


# --- random URDF chains -------------------------------------------------------


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def _inertial(rng, kind: str, scale: float) -> str:
    """``massive``: random mass, CoM, rpy and a physical inertia (principal
    moments from non-negative second moments); ``zero``: mass 0 and zero
    inertia; ``none``: no <inertial> at all."""
    if kind == "none":
        return ""
    if kind == "zero":
        return (
            f'<inertial><origin xyz="{_vec(rng.uniform(-0.1, 0.1, 3))}"/><mass value="0"/>'
            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
        )
    mass = rng.uniform(0.05, 1.0) * scale
    sx, sy, sz = rng.uniform(0.05, 1.0, 3) * 1e-3 * scale
    r = _random_rotation(rng)
    i = r @ np.diag([sy + sz, sx + sz, sx + sy]) @ r.T
    return (
        f'<inertial><origin xyz="{_vec(rng.uniform(-0.2, 0.2, 3))}" '
        f'rpy="{_vec(rng.uniform(-math.pi, math.pi, 3))}"/><mass value="{_f(mass)}"/>'
        f'<inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}" '
        f'iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/></inertial>'
    )


def _axis(rng) -> np.ndarray:
    choice = rng.integers(4)
    if choice < 3:  # ±x, ±y, ±z
        a = np.zeros(3)
        a[rng.integers(3)] = rng.choice([-1.0, 1.0])
        return a
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def random_urdf(rng, n_moving: int) -> tuple[str, list[str], list[str]]:
    """A random aerial-manipulator URDF with n_moving arm joints: the XML, the
    arm joint names base to tip, and the joints of a massless moving branch."""
    links, joints = [], []
    counter = iter(range(1000))

    def link(kind: str, scale: float = 1.0) -> str:
        name = f"l{next(counter)}"
        links.append(f'<link name="{name}">{_inertial(rng, kind, scale)}</link>')
        return name

    def joint(jtype: str, parent: str, child: str) -> str:
        name = f"j_{parent}_{child}"
        xyz = _vec(rng.uniform(-0.3, 0.3, 3))
        rpy = _vec(rng.uniform(-math.pi, math.pi, 3))
        extra = ""
        if jtype != "fixed":
            extra = f'<axis xyz="{_vec(_axis(rng))}"/>'
            if jtype == "revolute":
                extra += '<limit lower="-3" upper="3" effort="1" velocity="1"/>'
        joints.append(
            f'<joint name="{name}" type="{jtype}"><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<parent link="{parent}"/><child link="{child}"/>{extra}</joint>'
        )
        return name

    def fixed_extras(body: str) -> list[str]:
        """0 to 2 links fixed to body (a chain or a branch); returns all of them."""
        out = [body]
        for _ in range(rng.integers(3)):
            kind = ["massive", "zero", "none"][rng.integers(3)]
            out.append(link(kind, 0.5))
            joint("fixed", out[rng.integers(len(out) - 1)], out[-1])
        return out

    body = fixed_extras(link("massive", 3.0))
    arm, dropped = [], []
    for k in range(n_moving):
        tip = k == n_moving - 1
        kind = "massive" if tip else ["massive", "massive", "zero", "none"][rng.integers(4)]
        child = link(kind)
        arm.append(
            joint(["revolute", "continuous"][rng.integers(2)], body[rng.integers(len(body))], child)
        )
        body = fixed_extras(child)
    if rng.integers(2):  # a massless moving branch somewhere: dropped by the reader
        child = link(["zero", "none"][rng.integers(2)])
        dropped.append(joint("continuous", body[0], child))
    rng.shuffle(links)
    rng.shuffle(joints)
    xml = (
        '<?xml version="1.0"?>\n<robot name="random">\n'
        + "\n".join(links + joints)
        + "\n</robot>\n"
    )
    return xml, arm, dropped


@pytest.mark.parametrize("seed", range(4 * MAX_LINKS))
def test_random_chains_match_pinocchio(seed, tmp_path):
    rng = np.random.default_rng(1000 + seed)
    n = 1 + seed % MAX_LINKS
    xml, arm, dropped = random_urdf(rng, n)
    path = tmp_path / f"random_{seed}.urdf"
    path.write_text(xml)
    p = read_urdf(path)
    assert p.joint_names == arm
    assert list(p.dropped_joints) == dropped
    assert check_against_pinocchio(path, p, rng) <= READER_RTOL
