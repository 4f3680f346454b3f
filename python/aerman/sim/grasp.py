"""A grasp in the MuJoCo plant: a link's mass properties change in one step.

A payload is a point mass ``m_p`` at ``c_p`` (m) in the frame in which the
link's ``com`` is given, Σ_j (the link's DH frame, or its general-joint
frame).  Folded into link j by the parallel-axis theorem:

    m' = m + m_p,    c' = (m c + m_p c_p) / m',
    I' = I + m S(c − c') + m_p S(c_p − c'),    S(r) = |r|² 1 − r rᵀ,

with ``I`` and ``I'`` about the link's CoM, in Σ_j (docs/grasp.md#plant).

At run time the plant's MuJoCo model takes the body's inertial fields
(``body_mass``, ``body_ipos``, ``body_iquat``, ``body_inertia``) from the
compiled model of the folded platform (:func:`fold_payload`), so a plant
that grasps is exactly, field for field, the plant built with the payload
from the start; ``mj_setConst`` then recomputes the model constants derived
from the masses (subtree masses, ``dof_M0``, inverse weights) on a scratch
``MjData``, so the flight's state is not touched.  This is exact rigid-body
dynamics of the new body; welding a separate payload body would change the
model's size (``nbody``) and could not be done between two steps of one
``MjData``.  The positions and velocities are kept: the payload takes the
link's velocity at once (grasp it while the arm is still).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from ._checks import FloatArray, vec
from .mjcf import build_spec

#: The MuJoCo inertial fields of a body that a grasp changes.
INERTIAL_FIELDS = ("body_mass", "body_ipos", "body_iquat", "body_inertia")


def link_index(model: Any, link: int | None) -> int:
    """The 1-based link index ``link`` checked against ``model`` (None: the last)."""
    n = int(model.n_links)
    if link is None:
        return n
    if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= n:
        raise ValueError(f"link: must be an integer in 1..{n} (1-based, as q1..qn), got {link!r}")
    return int(link)


def _shift(mass: float, r: FloatArray) -> FloatArray:
    """``m (|r|² 1 − r rᵀ)``: the parallel-axis term of a mass at offset ``r``."""
    out: FloatArray = mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return out


def fold_payload(model: Any, mass: float, com: Any, link: int | None = None) -> Any:
    """``model`` (an :class:`aerman.Model`) with a point mass ``mass`` (kg, >= 0)
    at ``com`` (m, Σ_j of link ``link``, 1-based, default the last) folded into
    that link (module docstring).  A new model, loaded and checked like a file."""
    from ..model import Model

    if isinstance(mass, bool) or not (
        isinstance(mass, (int, float)) and math.isfinite(mass) and mass >= 0.0
    ):
        raise ValueError(f"mass: must be a finite number of kg >= 0, got {mass!r}")
    c_p = vec(com, 3, "com")
    j = link_index(model, link)
    data = model.to_dict()
    lk = data["arm"]["links"][j - 1]
    m = float(lk["mass"])
    c = np.asarray(lk["com"], dtype=float)
    inertia = np.asarray(lk["inertia"], dtype=float)
    mt = m + float(mass)
    c_new = (m * c + float(mass) * c_p) / mt
    i_new = inertia + _shift(m, c - c_new) + _shift(float(mass), c_p - c_new)
    lk["mass"] = mt
    lk["com"] = c_new.tolist()
    lk["inertia"] = (0.5 * (i_new + i_new.T)).tolist()
    where = f"link {j}, com {c_p.tolist()} m"
    return Model(data, source=f"{model.source} + payload {float(mass):g} kg ({where})")


def set_link_inertial(mj_model: mujoco.MjModel, folded: Any, link: int) -> None:
    """Give body ``link<link>`` of the running ``mj_model`` the inertial fields
    of the same body in the compiled model of ``folded`` (same geometry), then
    recompute the mass-derived constants on a scratch ``MjData``."""
    src = build_spec(folded, timestep=float(mj_model.opt.timestep)).compile()
    name = f"link{link}"
    b = int(mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, name))
    b_src = int(mujoco.mj_name2id(src, mujoco.mjtObj.mjOBJ_BODY, name))
    if b < 0 or b_src < 0:
        raise ValueError(f"link: the MuJoCo model has no body {name!r}")
    for f in INERTIAL_FIELDS:
        getattr(mj_model, f)[b] = getattr(src, f)[b_src]
    mujoco.mj_setConst(mj_model, mujoco.MjData(mj_model))
