"""The plant of the synthesis: eq30's matrices, σ of Theorem I, and the
actuator authority of each axis from the rotor limits.

State ``x = (e_p, e_v, e_Φ, e_Φ̇)`` (12, ``e = actual − desired``, NED and
Z-Y-X Euler angles), input ``u = (ν1 − p̈_d, ν2 − Φ̈_d)`` (6), output
``y = (e_p, e_ψ)`` (4); see docs/derivations.md#eq30.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.optimize import linprog

from .. import _core
from .errors import SynthesisError

if TYPE_CHECKING:
    from ..model import Model

Mat = npt.NDArray[np.float64]

N_STATES = 12
N_INPUTS = 6
N_OUTPUTS = 4
STATE_NAMES = (
    "e_x", "e_y", "e_z", "e_vx", "e_vy", "e_vz",
    "e_phi", "e_theta", "e_psi", "e_dphi", "e_dtheta", "e_dpsi",
)  # fmt: skip
INPUT_NAMES = ("u_x", "u_y", "u_z", "u_phi", "u_theta", "u_psi")
OUTPUT_NAMES = ("e_x", "e_y", "e_z", "e_psi")
AXES = ("x", "y", "z", "roll", "pitch", "yaw")

#: Tilt limit used for the horizontal acceleration authority (and by the
#: sampled k1 of ``sigma="hover"``), rad.
TILT_MAX = math.radians(30.0)
#: Global bound ‖(R_d − R) e3‖ ≤ K1_BOUND ‖e_Φ‖ (see :func:`sigma_value`).
K1_BOUND = math.sqrt(3.0)
#: The appendix's constant (Theorem I): k1 ≤ √13.
K1_APPENDIX = math.sqrt(13.0)


@dataclass(frozen=True)
class Eq30:
    """The matrices of eq30 (and F of Theorem I) for a given σ."""

    A: Mat  # (12, 12)
    B: Mat  # (12, 6)
    E: Mat  # (12, 3)  δ enters the velocity error
    D: Mat  # (12, 6)  = B (matched disturbance)
    C: Mat  # (4, 12)  e_p and e_ψ (state 9, index 8)
    F: Mat  # (3, 12)  [0 0 σI 0]
    sigma: float


def eq30_matrices(sigma: float) -> Eq30:
    """A, B, E, D = B, C, F of eq30 / Theorem I (docs/derivations.md#eq30)."""
    if not (math.isfinite(sigma) and sigma >= 0.0):
        raise SynthesisError(f"sigma must be finite and ≥ 0, got {sigma!r}")
    i3 = np.eye(3)
    A = np.zeros((12, 12))
    A[0:3, 3:6] = i3
    A[6:9, 9:12] = i3
    B = np.zeros((12, 6))
    B[3:6, 0:3] = i3
    B[9:12, 3:6] = i3
    E = np.zeros((12, 3))
    E[3:6, :] = i3
    C = np.zeros((4, 12))
    C[0:3, 0:3] = i3
    C[3, 8] = 1.0
    F = np.zeros((3, 12))
    F[:, 6:9] = sigma * i3
    return Eq30(A=A, B=B, E=E, D=B.copy(), C=C, F=F, sigma=float(sigma))


def rotor_allocation(model: Model) -> Mat:
    """(4, n) map from rotor thrusts f_i (N) to (F_t, τx, τy, τz) (N, N m, Σ_B):
    the core's effectiveness matrix with each column divided by its rotor's
    c_T (docs/platforms.md#rotors). For the eq22 hexarotor (layout
    (x_i, y_i, s_i) of the core, docs/derivations.md#eq22) τx = −Σ y_i f_i,
    τy = Σ x_i f_i, τz = Σ s_i (c_τ/c_T) f_i."""
    r = model.rotors
    if not r.rotor:
        layout = _core.rotor_layout(model.core)
        x, y, s = layout[:, 0], layout[:, 1], layout[:, 2]
        return np.vstack([np.ones(6), -y, x, s * r.torque_coeff / r.thrust_coeff])
    ct = np.asarray(_core.rotor_geometry(model.core)["thrust_coeff"], dtype=float)
    out: Mat = np.asarray(_core.effectiveness(model.core), dtype=float) / ct
    return out


def rotor_thrust_range(model: Model) -> tuple[Mat, Mat]:
    """Each rotor's thrust range (N, (n,) each): ``c_T,i ω_min²``, ``c_T,i ω_max²``."""
    r = model.rotors
    ct = np.asarray(_core.rotor_geometry(model.core)["thrust_coeff"], dtype=float)
    return ct * r.min_speed**2, ct * r.max_speed**2


def actuator_authority(model: Model) -> dict[str, float]:
    """Acceleration authority of each axis at hover, from the rotor limits.

    Roll, pitch, yaw: the largest angular acceleration (rad/s²) that can be
    produced in both directions about the axis with the total thrust held at
    hover and the two other torques zero, every rotor within
    [min_speed, max_speed] (a linear program over the rotor thrusts).
    z: the smaller of the up and down accelerations with zero torque.
    x, y: g tan(tilt) with the tilt limited by TILT_MAX and by the thrust
    needed to hold altitude when tilted (m/s²).
    """
    m_s = model.mass_total
    g = model.gravity
    weight = m_s * g
    M = rotor_allocation(model)
    lo, hi = rotor_thrust_range(model)
    r = model.rotors
    if not r.rotor:  # eq22: the closed forms (bit for bit as before)
        f_min = r.thrust_coeff * r.min_speed**2
        f_max = r.thrust_coeff * r.max_speed**2
        t_min, t_max = 6 * f_min, 6 * f_max
        bounds = [(f_min, f_max)] * 6
    else:
        t_min, t_max = float(M[0] @ lo), float(M[0] @ hi)
        bounds = list(zip(lo.tolist(), hi.tolist(), strict=True))
    if not (t_min < weight < t_max):
        raise SynthesisError(
            f"model {model.name!r}: cannot hover: weight {weight:.4g} N outside the rotor "
            f"thrust range [{t_min:.4g}, {t_max:.4g}] N"
        )
    inertia = np.diag(model.uav_inertia)
    out: dict[str, float] = {}
    for k, axis in ((1, "roll"), (2, "pitch"), (3, "yaw")):
        a_eq = np.delete(M, k, axis=0)
        b_eq = np.array([weight, 0.0, 0.0])
        best = math.inf
        for sign in (1.0, -1.0):
            res = linprog(-sign * M[k], A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
            if res.status != 0:
                raise SynthesisError(
                    f"model {model.name!r}: {axis} authority LP failed: {res.message}"
                )
            best = min(best, sign * float(M[k] @ res.x))
        out[axis] = float(best / inertia[k - 1])
    up = (t_max - weight) / m_s
    down = (weight - t_min) / m_s
    out["z"] = min(up, down)
    tilt = min(TILT_MAX, math.acos(weight / t_max))
    out["x"] = out["y"] = g * math.tan(tilt)
    return {a: out[a] for a in AXES}


def _tilt_limited_k1(samples: int = 20000, seed: int = 0) -> float:
    """Sampled max of ‖(R_d − R)e3‖/‖e_Φ‖ over attitudes tilted ≤ TILT_MAX
    (yaw errors up to TILT_MAX). A sample, not a bound.  R is the core's
    Z-Y-X rotation (:func:`aerman._core.rotation_zyx`)."""
    rng = np.random.default_rng(seed)

    def draw(n: int) -> Mat:
        out = np.empty((0, 2))
        while len(out) < n:
            a = rng.uniform(-TILT_MAX, TILT_MAX, (2 * n, 2))
            ok = np.cos(a[:, 0]) * np.cos(a[:, 1]) >= math.cos(TILT_MAX)
            out = np.vstack([out, a[ok]])
        return out[:n]

    def b3(phi: Mat, th: Mat, psi: Mat) -> Mat:  # R(Φ) e3, Z-Y-X, from the core
        return np.array([_core.rotation_zyx(e)[:, 2] for e in zip(phi, th, psi, strict=True)])

    d, x = draw(samples), draw(samples)
    psi_d = rng.uniform(-math.pi, math.pi, samples)
    e_psi = rng.uniform(-TILT_MAX, TILT_MAX, samples)
    h = b3(d[:, 0], d[:, 1], psi_d) - b3(x[:, 0], x[:, 1], psi_d + e_psi)
    e = np.column_stack([x - d, e_psi])
    return float(np.max(np.linalg.norm(h, axis=1) / np.linalg.norm(e, axis=1)))


def sigma_value(model: Model, kind: str | float = "bound") -> tuple[float, str]:
    """σ of Theorem I, ``‖δ(e_Φ)‖ ≤ σ ‖e_Φ‖`` (1/s²). Returns (σ, description).

    ``"bound"`` (default): σ = √3 k2 / m_s with k2 = 6 c_T ω_max² the maximum
    total thrust.  √3 is a global bound (docs/derivations.md#sigma):
    ‖(R_d − R)e3‖ is the chord between two unit vectors, at most the rotation
    angle between R_d and R, which by the triangle inequality of the
    bi-invariant metric on SO(3) (change φ, θ, ψ one at a time) is at most
    |e_φ| + |e_θ| + |e_ψ| ≤ √3 ‖e_Φ‖.
    ``"appendix"``: the paper's k1 = √13 with the same k2.
    ``"hover"``: k1 sampled over tilts ≤ TILT_MAX, at hover thrust
    (σ = k1 g); not a bound.  A number is used as given.
    """
    k2 = model.max_thrust
    m_s = model.mass_total
    if isinstance(kind, (int, float)) and not isinstance(kind, bool):
        s = float(kind)
        if not (math.isfinite(s) and s >= 0):
            raise SynthesisError(f"sigma must be finite and ≥ 0, got {kind!r}")
        return s, "given"
    if kind == "bound":
        return (
            K1_BOUND * k2 / m_s,
            f"sqrt(3) * k2 / m_s, k2 = {model.n_rotors} c_T w_max^2 = {k2!r} N",
        )
    if kind == "appendix":
        return (
            K1_APPENDIX * k2 / m_s,
            f"sqrt(13) * k2 / m_s, k2 = {model.n_rotors} c_T w_max^2 = {k2!r} N",
        )
    if kind == "hover":
        k1 = _tilt_limited_k1()
        return k1 * model.gravity, f"sampled k1 = {k1!r} (tilt <= 30 deg) at hover thrust"
    raise SynthesisError(
        f"sigma: expected a number or one of 'bound', 'appendix', 'hover', got {kind!r}"
    )
