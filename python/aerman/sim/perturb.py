"""A seeded draw of a model that differs from the one given: the "truth" a
plant is built from when the controller keeps the nominal model
(docs/plant.md#perturb).

The drawn model is made by the normal loader (:class:`aerman.Model` from a
dict), so the core checks it like any model file.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model import Model
from ._checks import FloatArray


def scale_inertia(inertia: Any, factors: Any) -> FloatArray:
    """A rigid body's inertia (kg m²) with its mass distribution stretched per
    principal axis: the principal second moments ``s_i = tr(I)/2 − λ_i``
    (``∫x_i² dm`` >= 0) times ``factors`` (> 0), so ``λ_i' = Σ_{j≠i} f_j s_j``
    (computed as ``I + Q diag(λ' − λ) Qᵀ``: factors of 1 give ``I`` back exactly).

    Every principal moment then changes by a factor between the smallest and the
    largest of ``factors``; the result is symmetric, positive definite and
    satisfies the triangle inequality whenever the input does.  A diagonal
    input stays diagonal (principal axes = the given axes)."""
    a = np.asarray(inertia, dtype=float)
    a = 0.5 * (a + a.T)
    f = np.asarray(factors, dtype=float)
    if np.count_nonzero(a - np.diag(np.diag(a))) == 0:
        lam, axes = np.diag(a).copy(), np.eye(3)
    else:
        lam, axes = np.linalg.eigh(a)
    ds = np.maximum(0.5 * lam.sum() - lam, 0.0) * (f - 1.0)
    dlam = ds.sum() - ds
    out = a + axes @ np.diag(dlam) @ axes.T
    res: FloatArray = 0.5 * (out + out.T)
    return res


def _fraction(name: str, v: Any) -> float:
    if isinstance(v, bool) or not (
        isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v < 1.0
    ):
        raise ValueError(f"{name}: must be a fraction in [0, 1), got {v!r}")
    return float(v)


def perturb(
    model: Any,
    seed: int,
    mass: float = 0.1,
    com: float = 0.005,
    inertia: float = 0.1,
    rotor: float = 0.05,
) -> Model:
    """A seeded perturbed copy of ``model`` (docs/plant.md#perturb).

    Every factor is ``1 + u`` and every offset ``u`` with ``u`` uniform in
    ``[−size, +size]``, drawn from ``numpy.random.default_rng(seed)`` in this
    order: UAV mass (1, ``mass``), UAV inertia (3, ``inertia``, see
    :func:`scale_inertia`); per link: mass (1, ``mass``), CoM (3, ``com``
    metres per component, Σ_j), inertia (3, ``inertia``); then the thrust and
    the torque coefficient (1 each, ``rotor``; common to the six rotors).
    Geometry, gravity, speed range and rotor dynamics stay as they are.
    Fractions are in ``[0, 1)``, ``com`` >= 0 m.  Same seed, same model.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be an integer >= 0, got {seed!r}")
    fm = _fraction("mass", mass)
    fi = _fraction("inertia", inertia)
    fr = _fraction("rotor", rotor)
    if isinstance(com, bool) or not (
        isinstance(com, (int, float)) and math.isfinite(com) and com >= 0.0
    ):
        raise ValueError(f"com: must be a finite number of metres >= 0, got {com!r}")
    rng = np.random.default_rng(int(seed))

    def u(size: float, n: int) -> FloatArray:
        out: FloatArray = rng.uniform(-size, size, n)
        return out

    data = model.to_dict()
    uav = data["uav"]
    uav["mass"] = uav["mass"] * (1.0 + float(u(fm, 1)[0]))
    uav["inertia"] = scale_inertia(uav["inertia"], 1.0 + u(fi, 3)).tolist()
    for lk in data["arm"]["links"]:
        lk["mass"] = lk["mass"] * (1.0 + float(u(fm, 1)[0]))
        lk["com"] = (np.asarray(lk["com"]) + u(float(com), 3)).tolist()
        lk["inertia"] = scale_inertia(lk["inertia"], 1.0 + u(fi, 3)).tolist()
    r = data["rotors"]
    r["thrust_coeff"] = r["thrust_coeff"] * (1.0 + float(u(fr, 1)[0]))
    r["torque_coeff"] = r["torque_coeff"] * (1.0 + float(u(fr, 1)[0]))
    data["name"] = f"{model.name} (perturbed, seed {int(seed)})"
    sizes = f"mass={fm}, com={com}, inertia={fi}, rotor={fr}"
    return Model(data, source=f"<perturb of {model.name}: seed {int(seed)}, {sizes}>")
