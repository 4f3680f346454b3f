"""From URDF links and joints to :class:`UrdfPlatform`: the kinematic tree, the
rigid bodies (links joined by fixed joints, folded), the arm chain and its
general-joint placements. Conventions: docs/platforms.md#urdf.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._core import MAX_LINKS
from ._xml import MOVING_TYPES, Mat, RawJoint, RawLink, UrdfError, parse
from .platform import UrdfLink, UrdfPlatform

#: ^B R_L = ^L R_B: REP-103 FLU base-link axes to FRD (a rotation by π about x).
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])


def axis_to_z(axis: Mat) -> Mat:
    """The rotation A with ``A e_z = axis`` (unit): for ``axis_z ≥ 0`` the
    smallest rotation taking +z to the axis; for ``axis_z < 0``, ``Rx(π)`` times
    the smallest rotation taking +z to ``Rx(π) axis`` (so ``0 0 -1`` gives
    exactly ``Rx(π) = diag(1, −1, −1)``)."""
    if axis[2] < 0.0:
        return FLU_TO_FRD @ axis_to_z(FLU_TO_FRD @ axis)
    x, y, c = float(axis[0]), float(axis[1]), float(axis[2])
    # Rodrigues about v = e_z × axis = (−y, x, 0): R = 1 + [v]× + [v]×² / (1 + c).
    k = 1.0 / (1.0 + c)
    return np.array(
        [
            [1.0 - k * x * x, -k * x * y, x],
            [-k * x * y, 1.0 - k * y * y, y],
            [-x, -y, c],
        ]
    )


def fold(parts: list[tuple[Mat, Mat, RawLink]]) -> tuple[float, Mat, Mat]:
    """Mass, CoM and inertia about the CoM of rigidly joined links, each given
    with its frame ``(R, p)`` in a common frame G (all in G; parallel-axis
    theorem). A massless body has its CoM at G's origin."""
    mass = sum(lk.mass for _, _, lk in parts)
    coms = [r @ lk.com + p for r, p, lk in parts]
    com = np.zeros(3)
    massive = [c for (_, _, lk), c in zip(parts, coms, strict=True) if lk.mass > 0.0]
    if len(massive) == 1:  # one link with mass: its CoM exactly
        com = massive[0]
    elif massive:
        com = sum((lk.mass * c for (_, _, lk), c in zip(parts, coms, strict=True)), com) / mass
    inertia = np.zeros((3, 3))
    for (r, _, lk), c in zip(parts, coms, strict=True):
        d = c - com
        inertia += r @ lk.inertia @ r.T + lk.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, 0.5 * (inertia + inertia.T)


@dataclass
class _Body:
    """Links joined by fixed joints; each link's frame in the body's root link."""

    root: str
    joint: RawJoint | None  # the moving joint into this body (None: the URDF root)
    parent: int  # index of the parent body, −1 for the root body
    frames: dict[str, tuple[Mat, Mat]] = field(default_factory=dict)
    children: list[int] = field(default_factory=list)


def _tree(
    file: str, links: dict[str, RawLink], joints: list[RawJoint]
) -> tuple[str, dict[str, list[RawJoint]]]:
    """The root link and each link's child joints; refuses unknown links, loops
    and a second root."""
    parent_joint: dict[str, RawJoint] = {}
    children: dict[str, list[RawJoint]] = {name: [] for name in links}
    for j in joints:
        for end, what in ((j.parent, "parent"), (j.child, "child")):
            if end not in links:
                raise UrdfError(file, f"joint {j.name!r}", f"unknown {what} link {end!r}")
        if j.parent == j.child:
            raise UrdfError(file, f"joint {j.name!r}", f"joins link {j.child!r} to itself (a loop)")
        if j.child in parent_joint:
            raise UrdfError(
                file,
                f"joint {j.name!r}",
                f"link {j.child!r} is already the child of joint "
                f"{parent_joint[j.child].name!r} (a loop)",
            )
        parent_joint[j.child] = j
        children[j.parent].append(j)
    roots = [name for name in links if name not in parent_joint]
    if not links:
        raise UrdfError(file, "", "no <link>")
    if len(roots) > 1:
        raise UrdfError(file, "", f"more than one root link: {', '.join(map(repr, roots))}")
    if not roots:
        raise _loop(file, next(iter(links)), parent_joint)
    reached = {roots[0]}
    stack = [roots[0]]
    while stack:
        for j in children[stack.pop()]:
            reached.add(j.child)
            stack.append(j.child)
    for name in links:
        if name not in reached:  # every link has one parent, so an unreached one is in a loop
            raise _loop(file, name, parent_joint)
    return roots[0], children


def _loop(file: str, start: str, parent_joint: dict[str, RawJoint]) -> UrdfError:
    """The error for the loop above link ``start``: walk up until a link repeats."""
    walk = [start]
    while parent_joint[walk[-1]].parent not in walk:
        walk.append(parent_joint[walk[-1]].parent)
    first = walk.index(parent_joint[walk[-1]].parent)
    loop = walk[first:]
    return UrdfError(
        file,
        f"joint {parent_joint[loop[-1]].name!r}",
        f"closes a loop through the links {', '.join(map(repr, reversed(loop)))}",
    )


def _bodies(root: str, children: dict[str, list[RawJoint]]) -> list[_Body]:
    """The rigid bodies, the root body first, parents before children."""
    bodies = [_Body(root, None, -1)]
    bodies[0].frames[root] = (np.eye(3), np.zeros(3))
    stack = [(0, root)]
    while stack:
        b, name = stack.pop()
        rot, pos = bodies[b].frames[name]
        for j in children[name]:
            if j.type in MOVING_TYPES:
                bodies.append(_Body(j.child, j, b))
                bodies[-1].frames[j.child] = (np.eye(3), np.zeros(3))
                bodies[b].children.append(len(bodies) - 1)
                stack.append((len(bodies) - 1, j.child))
            else:
                bodies[b].frames[j.child] = (rot @ j.rotation, rot @ j.translation + pos)
                stack.append((b, j.child))
    return bodies


def _joint(bodies: list[_Body], b: int) -> RawJoint:
    """The moving joint into body b (b > 0)."""
    j = bodies[b].joint
    if j is None:
        raise RuntimeError("the root body has no joint")
    return j


def _moving_joints(bodies: list[_Body], b: int) -> list[str]:
    """The moving joints into body b and every body below it."""
    out = [_joint(bodies, b).name]
    for c in bodies[b].children:
        out.extend(_moving_joints(bodies, c))
    return out


def read_urdf(path: str | Path, base_link: str | None = None) -> UrdfPlatform:
    """Read a URDF aerial manipulator (docs/platforms.md#urdf).

    ``base_link`` (default: the URDF root) is the UAV's base link; it must be
    joined to the root by fixed joints only. Σ_B: the base link's axes with y, z
    negated (FLU → FRD), origin O at the CoM of the UAV's rigid body (the base
    link and every link fixed to it). Each moving joint becomes a placement and a
    rotation about its local z (its axis rotated onto +z, :func:`axis_to_z`),
    with the URDF's sign of q. Raises :class:`UrdfError` naming the file and the
    link or joint.
    """
    path = Path(path)
    file = str(path)
    name, raw_links, joints = parse(path)
    links = {lk.name: lk for lk in raw_links}
    root, children = _tree(file, links, joints)
    bodies = _bodies(root, children)
    base = root if base_link is None else base_link
    if base not in links:
        raise UrdfError(file, f"link {base!r}", "the base link is not in the file")
    if base not in bodies[0].frames:
        b = next(i for i, bd in enumerate(bodies) if base in bd.frames)
        while bodies[b].parent > 0:
            b = bodies[b].parent
        raise UrdfError(
            file,
            f"joint {_joint(bodies, b).name!r}",
            f"moves base link {base!r} relative to the root link {root!r}; "
            "the base link must be fixed to the root",
        )

    def subtree_mass(b: int) -> float:
        own = sum(links[k].mass for k in bodies[b].frames)
        return own + sum(subtree_mass(c) for c in bodies[b].children)

    # The UAV's body, in the base link's frame, then Σ_B.
    rb, pb = bodies[0].frames[base]
    in_base = {k: (rb.T @ r, rb.T @ (p - pb)) for k, (r, p) in bodies[0].frames.items()}
    m_b, c0, i_b = fold([(r, p, links[k]) for k, (r, p) in in_base.items()])
    if not m_b > 0.0:
        raise UrdfError(file, f"link {base!r}", "the UAV's rigid body has no mass")
    prev_rot, prev_pos = FLU_TO_FRD, -FLU_TO_FRD @ c0  # the frame before joint 1, in base link
    frame_of = {k: (prev_rot @ r, prev_rot @ p + prev_pos) for k, (r, p) in in_base.items()}

    chain: list[UrdfLink] = []
    dropped: list[str] = []
    b = 0
    while True:
        carrying = []
        for c in bodies[b].children:
            if subtree_mass(c) > 0.0:
                carrying.append(c)
            else:
                dropped.extend(_moving_joints(bodies, c))
        if len(carrying) > 1:
            names = [_joint(bodies, c).name for c in carrying]
            raise UrdfError(
                file,
                f"joint {names[1]!r}",
                f"the arm is not a chain: the body of link {bodies[b].root!r} carries "
                f"the moving joints {', '.join(map(repr, names))}, each with mass below it",
            )
        if not carrying:
            break
        b = carrying[0]
        j = _joint(bodies, b)
        if len(chain) == MAX_LINKS:
            raise UrdfError(
                file, f"joint {j.name!r}", f"more than MAX_LINKS = {MAX_LINKS} moving joints"
            )
        rp, pp = frame_of[j.parent]  # the parent link in the previous joint frame
        a = axis_to_z(j.axis)
        mass, com, inertia = fold([(r, p, links[k]) for k, (r, p) in bodies[b].frames.items()])
        chain.append(
            UrdfLink(
                joint=j.name,
                urdf_links=tuple(bodies[b].frames),
                rotation=rp @ j.rotation @ a,
                translation=rp @ j.translation + pp,
                mass=mass,
                com=a.T @ com,
                inertia=a.T @ inertia @ a,
                lower=j.lower,
                upper=j.upper,
            )
        )
        frame_of = {k: (a.T @ r, a.T @ p) for k, (r, p) in bodies[b].frames.items()}
    return UrdfPlatform(
        name=name,
        file=file,
        base_link=base,
        uav_mass=m_b,
        uav_inertia=FLU_TO_FRD @ i_b @ FLU_TO_FRD,
        uav_links=tuple(bodies[0].frames),
        origin_in_base_link=c0,
        links=tuple(chain),
        dropped_joints=tuple(dropped),
    )
