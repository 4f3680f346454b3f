"""aerman.urdf: conventions, refusals and the model-file tables.

Agreement with Pinocchio's URDF parser is in tests/test_urdf_pinocchio.py; here:
the rotation that puts a joint axis on +z, the frame and sign conventions on
small hand-made URDFs, every refusal naming the file and the link or joint, the
``base_link`` option, the shipped copy of Borinot, and ``to_model_dict``.
"""

from __future__ import annotations

import importlib.metadata
import math
from pathlib import Path

import numpy as np
import pytest

from aerman import MAX_LINKS
from aerman.urdf import FLU_TO_FRD, UrdfError, axis_to_z, read_urdf

ROOT = Path(__file__).resolve().parent.parent
INSTALLED_BORINOT = Path(
    str(
        importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots/borinot_description/urdf/"
            "borinot_flying_arm_2.urdf"
        )
    )
)
BASE = (
    '<link name="base"><inertial><origin xyz="0.01 0.02 0.03"/><mass value="2"/>'
    '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>'
)
LINK1 = (
    '<link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>'
    '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial></link>'
)
JOINT1 = (
    '<joint name="j1" type="revolute"><origin xyz="0 0 -0.1"/><parent link="base"/>'
    '<child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>'
)


def write(tmp_path: Path, body: str, name: str = "robot.urdf") -> Path:
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="t">{body}</robot>\n')
    return path


@pytest.mark.parametrize(
    "axis",
    [
        (0, 0, 1),
        (0, 0, -1),
        (1, 0, 0),
        (-1, 0, 0),
        (0, 1, 0),
        (0, -1, 0),
        (0.6, 0, -0.8),
        (1e-9, 0, -1),
        (0.3, -0.4, 0.5),
    ],
)
def test_axis_to_z_is_a_rotation_onto_the_axis(axis):
    a = np.array(axis, float) / np.linalg.norm(axis)
    r = axis_to_z(a)
    assert np.abs(r @ r.T - np.eye(3)).max() <= 4e-16 * 4  # 4 ulp-scale margin
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-15)
    assert np.abs(r[:, 2] - a).max() <= 1e-16 * 4


def test_axis_to_z_of_the_coordinate_axes_is_exact():
    """+z gives the identity and −z a rotation by π about x, exactly."""
    assert np.array_equal(axis_to_z(np.array([0.0, 0.0, 1.0])), np.eye(3))
    assert np.array_equal(axis_to_z(np.array([0.0, 0.0, -1.0])), np.diag([1.0, -1.0, -1.0]))
    assert np.array_equal(
        axis_to_z(np.array([1.0, 0.0, 0.0])),
        np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    )


def test_base_frame_is_frd_at_the_uav_body_com(tmp_path):
    """Σ_B = base link axes with y, z negated, origin at the CoM; m_b, I_b
    folded with a fixed, massive link (parallel-axis theorem)."""
    battery = (
        '<link name="battery"><inertial><mass value="1"/>'
        '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
        '<joint name="jb" type="fixed"><origin xyz="0 0 -0.3"/><parent link="base"/>'
        '<child link="battery"/></joint>'
    )
    p = read_urdf(write(tmp_path, BASE + battery + LINK1 + JOINT1))
    c0 = (2 * np.array([0.01, 0.02, 0.03]) + np.array([0.0, 0.0, -0.3])) / 3
    assert p.uav_mass == 3.0
    assert np.allclose(p.origin_in_base_link, c0, rtol=0, atol=1e-16)
    d_base, d_bat = np.array([0.01, 0.02, 0.03]) - c0, np.array([0, 0, -0.3]) - c0
    pa = lambda d, m: m * (d @ d * np.eye(3) - np.outer(d, d))  # noqa: E731
    i_flu = np.diag([0.021, 0.031, 0.041]) + pa(d_base, 2.0) + pa(d_bat, 1.0)
    assert np.allclose(p.uav_inertia, FLU_TO_FRD @ i_flu @ FLU_TO_FRD, rtol=1e-14, atol=0)
    assert p.uav_links == ("base", "battery")
    # Joint 1 sits 0.1 m below the base origin (FLU z) = 0.1 m further down in FRD z.
    lk = p.links[0]
    assert np.allclose(lk.translation, FLU_TO_FRD @ (np.array([0, 0, -0.1]) - c0), atol=1e-16)


def test_joint_sign_follows_the_urdf(tmp_path):
    """Axis 0 0 −1 turned by q rotates the child by −q about the URDF z: a link
    CoM on the child's x axis moves towards −y (FLU), i.e. +y in FRD."""
    p = read_urdf(write(tmp_path, BASE + LINK1 + JOINT1.replace('"0 0 1"', '"0 0 -1"')))
    assert np.array_equal(p.links[0].rotation @ np.array([0, 0, 1.0]), FLU_TO_FRD @ [0, 0, -1.0])
    q = 0.3
    com = p.link_coms([q])[0]
    c0 = p.origin_in_base_link
    expected_flu = np.array([0.1 * math.cos(-q), 0.1 * math.sin(-q), -0.1])
    assert np.allclose(com, FLU_TO_FRD @ (expected_flu - c0), rtol=0, atol=1e-16)


def test_limits_and_continuous(tmp_path):
    cont = JOINT1.replace('type="revolute"', 'type="continuous"')
    p = read_urdf(write(tmp_path, BASE + LINK1 + cont))
    assert (p.links[0].lower, p.links[0].upper) == (-math.inf, math.inf)
    p = read_urdf(write(tmp_path, BASE + LINK1 + JOINT1))
    assert (p.links[0].lower, p.links[0].upper) == (-1.0, 1.0)


def _joint(name: str, parent: str, child: str) -> str:
    return (
        f'<joint name="{name}" type="revolute"><origin xyz="0 0 -0.1"/><parent link="{parent}"/>'
        f'<child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>'
    )


def _chain(n: int) -> str:
    body = BASE
    for k in range(1, n + 1):
        body += LINK1.replace('"l1"', f'"l{k}"')
        body += _joint(f"j{k}", "base" if k == 1 else f"l{k - 1}", f"l{k}")
    return body


def test_max_links_chain_is_accepted(tmp_path):
    p = read_urdf(write(tmp_path, _chain(MAX_LINKS)))
    assert p.joint_names == [f"j{k}" for k in range(1, MAX_LINKS + 1)]


NOT_PD = LINK1.replace('ixx="1e-4"', 'ixx="-1e-4"')
TRIANGLE = LINK1.replace('ixx="1e-4"', 'ixx="5e-4"')
BAD = {
    "not XML": ("<robot><link name='a'>", "", "not an XML file"),
    "not a robot": (None, "", "not <robot>"),
    "non-PD inertia": (BASE + NOT_PD + JOINT1, "link 'l1'", "not positive definite"),
    "triangle inequality": (BASE + TRIANGLE + JOINT1, "link 'l1'", "triangle inequality"),
    "missing inertia": (
        BASE + '<link name="l1"><inertial><mass value="0.5"/></inertial></link>' + JOINT1,
        "link 'l1'",
        "no <inertia>",
    ),
    "negative mass": (
        BASE + LINK1.replace('value="0.5"', 'value="-0.5"') + JOINT1,
        "link 'l1'",
        "negative mass",
    ),
    "massless with inertia": (
        BASE + LINK1.replace('value="0.5"', 'value="0"') + JOINT1,
        "link 'l1'",
        "zero mass but a non-zero inertia",
    ),
    "bad number": (
        BASE + LINK1.replace('"0.1 0 0"', '"0.1 zero 0"') + JOINT1,
        "link 'l1'",
        "is not a number",
    ),
    "unknown parent": (
        BASE + LINK1 + JOINT1.replace('link="base"', 'link="frame"'),
        "joint 'j1'",
        "unknown parent link 'frame'",
    ),
    "unknown child": (BASE + JOINT1, "joint 'j1'", "unknown child link 'l1'"),
    "prismatic": (
        BASE + LINK1 + JOINT1.replace("revolute", "prismatic"),
        "joint 'j1'",
        "prismatic joints are not supported",
    ),
    "planar": (
        BASE + LINK1 + JOINT1.replace("revolute", "planar"),
        "joint 'j1'",
        "planar joints are not supported",
    ),
    "floating": (
        BASE + LINK1 + JOINT1.replace("revolute", "floating"),
        "joint 'j1'",
        "floating joints are not supported",
    ),
    "zero axis": (
        BASE + LINK1 + JOINT1.replace('"0 0 1"', '"0 0 0"'),
        "joint 'j1'",
        "is not a direction",
    ),
    "revolute without limit": (
        BASE + LINK1 + JOINT1.replace('<limit lower="-1" upper="1"/>', ""),
        "joint 'j1'",
        "needs a <limit>",
    ),
    "loop (two parents)": (
        _chain(2) + _joint("jx", "base", "l2"),
        "joint 'jx'",
        "already the child of joint 'j2' (a loop)",
    ),
    "loop (cycle off the tree)": (
        BASE
        + LINK1
        + LINK1.replace('"l1"', '"l2"')
        + _joint("j1", "l2", "l1")
        + _joint("j2", "l1", "l2"),
        "joint 'j",
        "closes a loop",
    ),
    "loop (no root)": (
        LINK1 + LINK1.replace('"l1"', '"l2"') + _joint("j1", "l2", "l1") + _joint("j2", "l1", "l2"),
        "joint 'j",
        "closes a loop through the links",
    ),
    "self loop": (BASE + JOINT1.replace('"l1"', '"base"'), "joint 'j1'", "to itself"),
    "two roots": (BASE + LINK1, "", "more than one root link"),
    "duplicate link": (BASE + BASE, "link 'base'", "two links have this name"),
    "not a chain": (
        BASE + LINK1 + LINK1.replace('"l1"', '"l2"') + JOINT1 + _joint("j2", "base", "l2"),
        "joint 'j2'",
        "not a chain",
    ),
    "too many joints": (_chain(MAX_LINKS + 1), f"joint 'j{MAX_LINKS + 1}'", "MAX_LINKS"),
    "massless UAV": (
        BASE.replace('value="2"', 'value="0"')
        .replace('"0.02"', '"0"')
        .replace('"0.03"', '"0"')
        .replace('"0.04"', '"0"')
        + LINK1
        + JOINT1,
        "link 'base'",
        "no mass",
    ),
    "mimic": (
        BASE + LINK1 + JOINT1.replace("</joint>", '<mimic joint="j0"/></joint>'),
        "joint 'j1'",
        "mimic",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_urdf_is_refused_naming_file_and_element(case, tmp_path):
    body, element, message = BAD[case]
    path = tmp_path / "bad.urdf"
    if body is None:
        path.write_text('<?xml version="1.0"?><sdf version="1.6"/>')
    elif case == "not XML":
        path.write_text(body)
    else:
        path = write(tmp_path, body, "bad.urdf")
    with pytest.raises(UrdfError) as exc:
        read_urdf(path)
    text = str(exc.value)
    assert text.startswith(f"{path}: "), text
    assert element in text and message in text, text
    assert exc.value.file == str(path)
    assert isinstance(exc.value, ValueError)


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(UrdfError, match="cannot be read"):
        read_urdf(tmp_path / "absent.urdf")


def test_massless_links_and_branches(tmp_path):
    """A link without <inertial> is massless; a moving branch with no mass below
    it is dropped (named in dropped_joints); a massive fixed branch is folded."""
    tool = (
        '<link name="tool"/><joint name="jt" type="fixed"><parent link="l1"/>'
        '<child link="tool"/></joint>'
    )
    cam = (
        '<link name="cam"/><joint name="jc" type="continuous"><parent link="base"/>'
        '<child link="cam"/><axis xyz="0 1 0"/></joint>'
    )
    p = read_urdf(write(tmp_path, BASE + LINK1 + JOINT1 + tool + cam))
    assert p.joint_names == ["j1"] and p.dropped_joints == ("jc",)
    assert p.links[0].urdf_links == ("l1", "tool") and p.links[0].mass == 0.5


def test_base_link_fixed_below_a_massless_root(tmp_path):
    """base_link chooses the UAV's frame; a root fixed to it joins its body."""
    root = (
        '<link name="footprint"/><joint name="jf" type="fixed">'
        '<origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 1.0"/>'
        '<parent link="footprint"/><child link="base"/></joint>'
    )
    a = read_urdf(write(tmp_path, BASE + LINK1 + JOINT1, "a.urdf"))
    b = read_urdf(write(tmp_path, root + BASE + LINK1 + JOINT1, "b.urdf"), base_link="base")
    assert b.base_link == "base" and set(b.uav_links) == {"footprint", "base"}
    for x, y in [
        (a.uav_inertia, b.uav_inertia),
        (a.origin_in_base_link, b.origin_in_base_link),
        (a.links[0].rotation, b.links[0].rotation),
        (a.links[0].translation, b.links[0].translation),
    ]:
        assert np.allclose(x, y, rtol=0, atol=1e-15)
    with pytest.raises(UrdfError, match="link 'nope'"):
        read_urdf(write(tmp_path, BASE + LINK1 + JOINT1), base_link="nope")
    with pytest.raises(UrdfError, match="joint 'j1': moves base link 'l1'"):
        read_urdf(write(tmp_path, BASE + LINK1 + JOINT1), base_link="l1")


def test_shipped_borinot_copy_equals_the_installed_urdf():
    """examples/ holds Borinot with a licence header only; both read the same."""
    shipped = read_urdf(ROOT / "examples" / "borinot_flying_arm_2.urdf")
    installed = read_urdf(INSTALLED_BORINOT)
    assert shipped.to_model_dict() == installed.to_model_dict()
    assert (ROOT / "examples" / "LICENSE.example-robot-data").read_text().count("BSD 2-Clause") == 1
    # The base link origin is not at the UAV's CoM (the inertial origin of the base link).
    assert shipped.origin_in_base_link.tolist() == [0.0, 0.00244, 0.0202]
    assert shipped.joint_names == ["flying_arm_2__j_bl_link1", "flying_arm_2__j_link1_link2"]
    assert shipped.links[1].urdf_links == ("flying_arm_2__link2", "flying_arm_2__ee")


def test_to_model_dict_holds_the_general_joints():
    p = read_urdf(ROOT / "examples" / "borinot_flying_arm_2.urdf")
    d = p.to_model_dict()
    assert set(d) == {"name", "uav", "arm"} and set(d["arm"]) == {"links"}
    assert d["uav"] == {"mass": 2.647, "inertia": p.uav_inertia.tolist()}
    for lk, row in zip(p.links, d["arm"]["links"], strict=True):
        assert set(row) == {"placement", "mass", "com", "inertia"}
        r = np.array(row["placement"]["rotation"])
        assert np.abs(r.T @ r - np.eye(3)).max() <= 1e-15 and np.linalg.det(r) > 0
        assert row["placement"]["translation"] == lk.translation.tolist()
        assert row["com"] == lk.com.tolist() and row["inertia"] == lk.inertia.tolist()
        assert all(isinstance(x, float) for x in row["com"])


def test_forward_kinematics_rejects_bad_q():
    p = read_urdf(ROOT / "examples" / "borinot_flying_arm_2.urdf")
    with pytest.raises(ValueError, match=r"q: expected shape \(2,\)"):
        p.link_coms([0.0])
    with pytest.raises(ValueError, match="not finite"):
        p.r_oc([0.0, math.nan])


def test_to_toml_round_trips_through_tomllib():
    """The written model file reads back to to_model_dict() exactly (numbers by
    repr), with the [rotors] table copied in or a comment saying it is absent."""
    import tomllib

    from aerman.urdf import to_toml

    p = read_urdf(ROOT / "examples" / "borinot_flying_arm_2.urdf")
    text = to_toml(p)
    assert "# No [rotors] table" in text and "[rotors]" not in text.replace("# No [rotors]", "")
    assert tomllib.loads(text) == p.to_model_dict()
    rotors = {
        "thrust_coeff": 1.2e-5,
        "rotor": [{"position": [0.185, 0.0, 0.0], "spin": 1}, {"position": [0.0, 0.185, 0.0]}],
    }
    back = tomllib.loads(to_toml(p, rotors))
    assert back.pop("rotors") == rotors and back == p.to_model_dict()
    assert (
        "# joint 'flying_arm_2__j_link1_link2': links flying_arm_2__link2, flying_arm_2__ee" in text
    )
    with pytest.raises(ValueError, match=r"rotors.thrust_coeff: nan is not finite"):
        to_toml(p, {"thrust_coeff": math.nan})


def test_the_rotation_about_the_joint_axis_does_not_change_results(monkeypatch):
    """Any A with A e_z = axis gives the same kinematics: axis_to_z followed by
    an extra turn about z changes the link data but no Σ_B quantity (to 2e-16:
    rounding, measured 5.6e-17)."""
    from aerman.urdf import _build

    path = ROOT / "examples" / "borinot_flying_arm_2.urdf"
    q = np.array([0.4, -1.1])
    a = read_urdf(path)
    c, s = math.cos(0.7), math.sin(0.7)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    monkeypatch.setattr(_build, "axis_to_z", lambda axis: axis_to_z(axis) @ turn)
    b = read_urdf(path)
    assert np.abs(a.links[0].com - b.links[0].com).max() > 1e-3  # the link data did change
    for f in ("link_coms", "com_jacobians", "r_oc", "inertia_arm"):
        x, y = getattr(a, f)(q), getattr(b, f)(q)
        assert np.abs(x - y).max() <= 2e-16 * max(1.0, np.abs(y).max()), f
