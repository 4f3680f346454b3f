"""Reading a URDF file into plain link and joint records, element by element.

Only what the dynamics needs is read: each link's ``<inertial>`` and each
joint's type, ``<origin>``, ``<axis>``, ``<parent>``, ``<child>`` and
``<limit>``. Visuals, collisions, meshes, materials, transmissions and Gazebo
tags are ignored. Every refusal is a :class:`UrdfError` naming the file and the
link or joint. Conventions: docs/platforms.md#urdf.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

Mat = npt.NDArray[np.float64]

#: Joint types the reader accepts; ``fixed`` joints are folded into their parent.
MOVING_TYPES = ("revolute", "continuous")
KNOWN_TYPES = ("revolute", "continuous", "fixed", "prismatic", "planar", "floating")


class UrdfError(ValueError):
    """A URDF file the reader refuses: ``file`` and ``element`` (``"joint 'j1'"``,
    ``"link 'base'"`` or ``""`` for the whole file) name where."""

    def __init__(self, file: str, element: str, message: str) -> None:
        self.file = file
        self.element = element
        where = f"{file}: {element}: " if element else f"{file}: "
        super().__init__(where + message)


@dataclass(frozen=True)
class RawLink:
    """A URDF link's inertial: mass (kg), CoM and inertia about the CoM, both in
    the link frame (m, kg m²). A link without ``<inertial>`` is massless."""

    name: str
    mass: float
    com: Mat  # (3,)
    inertia: Mat  # (3, 3)


@dataclass(frozen=True)
class RawJoint:
    """A URDF joint: child frame at q = 0 in the parent frame is (rotation,
    translation); ``axis`` (unit, child frame) for moving joints."""

    name: str
    type: str
    parent: str
    child: str
    rotation: Mat  # (3, 3)
    translation: Mat  # (3,)
    axis: Mat  # (3,)
    lower: float
    upper: float


def rpy_matrix(rpy: Mat) -> Mat:
    """URDF ``rpy``: fixed-axis roll, pitch, yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


class _Reader:
    """Number and element access that names the file and element on failure."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, element: str, message: str) -> UrdfError:
        return UrdfError(self.file, element, message)

    def number(self, text: str | None, element: str, what: str) -> float:
        if text is None:
            raise self.fail(element, f"{what} is missing")
        try:
            x = float(text)
        except ValueError:
            raise self.fail(element, f"{what} = {text!r} is not a number") from None
        if not math.isfinite(x):
            raise self.fail(element, f"{what} = {text!r} is not finite")
        return x

    def vec3(self, text: str | None, element: str, what: str, default: float = 0.0) -> Mat:
        if text is None:
            return np.full(3, default)
        parts = text.split()
        if len(parts) != 3:
            raise self.fail(element, f"{what} = {text!r} needs three numbers")
        return np.array([self.number(p, element, what) for p in parts])

    def origin(self, parent: ET.Element, element: str, what: str) -> tuple[Mat, Mat]:
        o = parent.find("origin")
        if o is None:
            return np.eye(3), np.zeros(3)
        xyz = self.vec3(o.get("xyz"), element, f"{what}origin xyz")
        rpy = self.vec3(o.get("rpy"), element, f"{what}origin rpy")
        return rpy_matrix(rpy), xyz

    def link(self, e: ET.Element) -> RawLink:
        name = e.get("name")
        if not name:
            raise self.fail("", "a <link> has no name")
        where = f"link {name!r}"
        inertial = e.find("inertial")
        if inertial is None:
            return RawLink(name, 0.0, np.zeros(3), np.zeros((3, 3)))
        rot, com = self.origin(inertial, where, "inertial ")
        m_el = inertial.find("mass")
        if m_el is None:
            raise self.fail(where, "<inertial> has no <mass>")
        mass = self.number(m_el.get("value"), where, "mass value")
        if mass < 0.0:
            raise self.fail(where, f"negative mass {mass!r} kg")
        i_el = inertial.find("inertia")
        if i_el is None:
            if mass > 0.0:
                raise self.fail(where, f"mass {mass!r} kg but no <inertia>")
            return RawLink(name, 0.0, com, np.zeros((3, 3)))
        v = {k: self.number(i_el.get(k), where, f"inertia {k}") for k in _INERTIA_KEYS}
        inertia_c = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        check_inertia(self, where, mass, inertia_c)
        return RawLink(name, mass, com, rot @ inertia_c @ rot.T)

    def joint(self, e: ET.Element) -> RawJoint:
        name = e.get("name")
        if not name:
            raise self.fail("", "a <joint> has no name")
        where = f"joint {name!r}"
        jtype = e.get("type")
        if jtype not in KNOWN_TYPES:
            raise self.fail(where, f"unknown joint type {jtype!r}")
        if jtype not in (*MOVING_TYPES, "fixed"):
            raise self.fail(
                where, f"{jtype} joints are not supported (only revolute, continuous and fixed)"
            )
        if e.find("mimic") is not None:
            raise self.fail(where, "mimic joints are not supported")
        ends = []
        for tag in ("parent", "child"):
            el = e.find(tag)
            link = el.get("link") if el is not None else None
            if not link:
                raise self.fail(where, f"<{tag} link=...> is missing")
            ends.append(link)
        rot, xyz = self.origin(e, where, "")
        axis = np.array([1.0, 0.0, 0.0])
        lower, upper = -math.inf, math.inf
        if jtype in MOVING_TYPES:
            a_el = e.find("axis")
            if a_el is not None:
                axis = self.vec3(a_el.get("xyz"), where, "axis xyz", default=math.nan)
            norm = float(np.linalg.norm(axis))
            if not norm > 0.0:
                raise self.fail(where, f"axis {axis.tolist()} is not a direction")
            axis = axis / norm
            if jtype == "revolute":
                lim = e.find("limit")
                if lim is None:
                    raise self.fail(where, "a revolute joint needs a <limit>")
                lower = self.number(lim.get("lower", "0"), where, "limit lower")
                upper = self.number(lim.get("upper", "0"), where, "limit upper")
                if lower > upper:
                    raise self.fail(where, f"limit lower {lower!r} > upper {upper!r}")
        return RawJoint(name, jtype, ends[0], ends[1], rot, xyz, axis, lower, upper)


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_inertia(r: _Reader, where: str, mass: float, inertia: Mat) -> None:
    """A link with mass needs a physical inertia: positive definite and, as the
    core requires, ``tr(I) ≥ 2 λ_max`` (the triangle inequality of the principal
    moments, to a relative 1e-12). A massless link needs a zero inertia."""
    if mass == 0.0:
        if np.any(inertia != 0.0):
            raise r.fail(where, "zero mass but a non-zero inertia")
        return
    eig = np.linalg.eigvalsh(inertia)
    if not eig[0] > 0.0:
        raise r.fail(
            where,
            f"mass {mass!r} kg but the inertia is not positive definite "
            f"(smallest eigenvalue {eig[0]:.6g} kg m²)",
        )
    if np.trace(inertia) < 2.0 * eig[2] * (1.0 - 1e-12):
        raise r.fail(
            where,
            f"the principal moments {eig.tolist()} kg m² break the triangle inequality",
        )


def parse(path: Path) -> tuple[str, list[RawLink], list[RawJoint]]:
    """The robot name, its links and its joints, in file order."""
    file = str(path)
    r = _Reader(file)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise r.fail("", f"not an XML file ({exc})") from None
    except OSError as exc:
        raise r.fail("", f"cannot be read ({exc.strerror})") from None
    if root.tag != "robot":
        raise r.fail("", f"the root element is <{root.tag}>, not <robot>")
    links = [r.link(e) for e in root.findall("link")]
    joints = [r.joint(e) for e in root.findall("joint")]
    seen: set[str] = set()
    for kind, names in (("link", [k.name for k in links]), ("joint", [j.name for j in joints])):
        seen.clear()
        for n in names:
            if n in seen:
                raise r.fail(f"{kind} {n!r}", f"two {kind}s have this name")
            seen.add(n)
    return root.get("name", path.stem), links, joints
