"""Gain synthesis for the robust H∞ controller of Theorem II (eq30, eq31).

The error system of eq30 (12 states ``x = (e_p, e_v, e_Φ, e_Φ̇)``, 6 inputs
``u = (ν1 − p̈_d, ν2 − Φ̈_d)``) is

    ẋ = A x + B u + E δ(e_Φ) + D Δ,   y = C x,   ‖δ‖ ≤ ‖F x‖,  F = [0 0 σI 0].

With ``X = P⁻¹`` and ``W = K X`` the Riccati inequality eq31 is, by a Schur
complement, the LMI (convex in X, W and μ = γ² for a fixed λ)

    ⎡ AX+XAᵀ+BW+WᵀBᵀ+EEᵀ/λ   D     XCᵀ   √λ XFᵀ ⎤
    ⎢ Dᵀ                     −μI    0      0     ⎥  ⪯ 0 .
    ⎢ CX                      0    −I      0     ⎥
    ⎣ √λ FX                   0     0     −I     ⎦

It is built in conic form and solved by Clarabel directly (PSD triangle
cones).  μ is minimised for each λ; λ is searched in one dimension (a
grid in log λ, then golden-section refinement).

As printed the problem has no minimum (``D = B``: more gain always lowers
γ), so the default design adds what makes K implementable: a per-axis
structure (X and W block-diagonal over the six axis pairs, so
``K = W X⁻¹`` is a decoupled PD law per axis) and LMI pole regions per axis
(decay rate, disc radius, damping sector; Chilali & Gahinet 1996) whose
radii come from the rotor limits of the model.  An optional bound on ‖K‖₂
is available too.

Nothing is returned without a certificate computed independently of the
solver (:func:`certify`): A+BK Hurwitz, its zero-order-hold discretisation
at the loop rate Schur, the H∞ norm from Δ to y (Hamiltonian bisection) at
most γ, and eq31 at ``P = X⁻¹``.

Sign convention (the core controller relies on it): ``u = K x`` with
``e = actual − desired``, so K is negative feedback, e.g. the x-axis block
is ``[−k_p, −k_d]``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import clarabel
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.optimize import linprog

N_STATES = 12
N_INPUTS = 6
N_OUTPUTS = 4
STATE_NAMES = ("e_x", "e_y", "e_z", "e_vx", "e_vy", "e_vz",
               "e_phi", "e_theta", "e_psi", "e_dphi", "e_dtheta", "e_dpsi")
INPUT_NAMES = ("u_x", "u_y", "u_z", "u_phi", "u_theta", "u_psi")
OUTPUT_NAMES = ("e_x", "e_y", "e_z", "e_psi")
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
STRUCTURES = ("axis", "loop", "full")

# ---- documented design constants of the default ("practical") design ------
#: Tilt limit used for the horizontal acceleration authority (and by the
#: sampled k1 of ``sigma="hover"``), rad.
TILT_MAX = math.radians(30.0)
#: Position error (m) at which the proportional term alone may demand the
#: full acceleration authority of the axis.
E_REF_POSITION = 0.25
#: Attitude error (rad) at which the proportional term alone may demand the
#: full angular acceleration authority of the axis (≈ 5.7°).
E_REF_ATTITUDE = 0.1
#: Time-scale separation: the fastest position pole is at least this many
#: times slower than the slowest roll/pitch pole (the attitude loop has to
#: track the desired attitude the position loop commands).
LOOP_SEPARATION = 3.0
#: Loop-rate cap on every disc: |s| ≤ 2π f / SAMPLES_PER_RAD (sampling at
#: least ~30 times the closed-loop bandwidth keeps the ZOH phase lag small).
SAMPLES_PER_RAD = 30.0
#: Default minimum damping ratio of every closed-loop pole (no resonant
#: peak for a damped double integrator at ζ ≥ 1/√2).
DAMPING = 1.0 / math.sqrt(2.0)
#: Default decay rate of each axis (x, y, z, roll, pitch, yaw) as a fraction
#: of its disc radius: roll and pitch are kept in a narrower band so the
#: inner loop is definitely faster than the outer one.
DECAY_FRACTIONS = (0.25, 0.25, 0.25, 0.5, 0.5, 0.25)
#: Global bound ‖(R_d − R) e3‖ ≤ K1_BOUND ‖e_Φ‖ (see :func:`sigma_value`).
K1_BOUND = math.sqrt(3.0)
#: The appendix's constant (Theorem I): k1 ≤ √13.
K1_APPENDIX = math.sqrt(13.0)

#: λ search range (decades) and refinement tolerance (decades).
LAM_DECADES = (-6.0, 6.0)
LAM_TOL_DECADES = 0.01
#: Solved λ candidates (best γ first) tried against the certificate.
MAX_CERTIFY_TRIES = 3

# Numerical margins of the conic problem (see docs/synthesis.md).
_EPS_STATE = 1e-7      # strictness of the Riccati block: ... ⪯ −ε I
_EPS_X = 1e-9          # X ⪰ ε I
_REGION_SHRINK = 1e-6  # regions are imposed this much (relatively) inside
_CERT_RTOL = 1e-6      # relative tolerance of the certificate checks


class SynthesisError(Exception):
    """Synthesis failed: ill-posed options, infeasible LMI, solver failure
    or a certificate check that did not pass (the message names it).
    ``status`` is the solver status of a failed solve, if any."""

    def __init__(self, message: str, status: str | None = None):
        super().__init__(message)
        self.status = status


# ---------------------------------------------------------------------------
# eq30 and the constants of Theorem I
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Eq30:
    """The matrices of eq30 (and F of Theorem I) for a given σ."""

    A: np.ndarray  # (12, 12)
    B: np.ndarray  # (12, 6)
    E: np.ndarray  # (12, 3)  δ enters the velocity error
    D: np.ndarray  # (12, 6)  = B (matched disturbance)
    C: np.ndarray  # (4, 12)  e_p and e_ψ (state 9, index 8)
    F: np.ndarray  # (3, 12)  [0 0 σI 0]
    sigma: float


def eq30_matrices(sigma: float) -> Eq30:
    """A, B, E, D = B, C, F of eq30 / Theorem I."""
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


def _rotor_allocation(model) -> np.ndarray:
    """(4, 6) map from rotor thrusts f_i to (F_t, τx, τy, τz), eq22 layout
    (NOTES.md): τx = −Σ y_i f_i, τy = Σ x_i f_i, τz = Σ s_i (c_τ/c_T) f_i."""
    r = model.rotors
    d = r.arm_length
    h = math.sqrt(3.0) / 2.0 * d
    x = np.array([0.0, 0.0, h, -h, h, -h])
    y = np.array([d, -d, -d / 2, d / 2, d / 2, -d / 2])
    s = np.array([-1.0, 1.0, -1.0, 1.0, 1.0, -1.0])
    return np.vstack([np.ones(6), -y, x, s * r.torque_coeff / r.thrust_coeff])


def actuator_authority(model) -> dict[str, float]:
    """Acceleration authority of each axis at hover, from the rotor limits.

    Roll, pitch, yaw: the largest angular acceleration (rad/s²) that can be
    produced in both directions about the axis with the total thrust held at
    hover and the two other torques zero, every rotor within
    [min_speed, max_speed] (a linear program over the rotor thrusts).
    z: the smaller of the up and down accelerations with zero torque.
    x, y: g tan(tilt) with the tilt limited by TILT_MAX and by the thrust
    needed to hold altitude when tilted (m/s²).
    """
    r = model.rotors
    f_min = r.thrust_coeff * r.min_speed ** 2
    f_max = r.thrust_coeff * r.max_speed ** 2
    m_s = model.mass_total
    g = model.gravity
    weight = m_s * g
    if not (6 * f_min < weight < 6 * f_max):
        raise SynthesisError(
            f"model {model.name!r}: cannot hover: weight {weight:.4g} N outside the rotor "
            f"thrust range [{6 * f_min:.4g}, {6 * f_max:.4g}] N")
    M = _rotor_allocation(model)
    inertia = np.diag(model.uav_inertia)
    out: dict[str, float] = {}
    for k, axis in ((1, "roll"), (2, "pitch"), (3, "yaw")):
        a_eq = np.delete(M, k, axis=0)
        b_eq = np.array([weight, 0.0, 0.0])
        best = math.inf
        for sign in (1.0, -1.0):
            res = linprog(-sign * M[k], A_eq=a_eq, b_eq=b_eq, bounds=[(f_min, f_max)] * 6,
                          method="highs")
            if res.status != 0:
                raise SynthesisError(f"model {model.name!r}: {axis} authority LP failed: "
                                     f"{res.message}")
            best = min(best, sign * float(M[k] @ res.x))
        out[axis] = float(best / inertia[k - 1])
    up = (6 * f_max - weight) / m_s
    down = (weight - 6 * f_min) / m_s
    out["z"] = min(up, down)
    tilt = min(TILT_MAX, math.acos(weight / (6 * f_max)))
    out["x"] = out["y"] = g * math.tan(tilt)
    return {a: out[a] for a in AXES}


def _tilt_limited_k1(samples: int = 20000, seed: int = 0) -> float:
    """Sampled max of ‖(R_d − R)e3‖/‖e_Φ‖ over attitudes tilted ≤ TILT_MAX
    (yaw errors up to TILT_MAX). A sample, not a bound."""
    rng = np.random.default_rng(seed)

    def draw(n):
        out = np.empty((0, 2))
        while len(out) < n:
            a = rng.uniform(-TILT_MAX, TILT_MAX, (2 * n, 2))
            ok = np.cos(a[:, 0]) * np.cos(a[:, 1]) >= math.cos(TILT_MAX)
            out = np.vstack([out, a[ok]])
        return out[:n]

    def b3(phi, th, psi):  # R(Φ) e3 for Z-Y-X Euler angles
        return np.stack([np.cos(phi) * np.sin(th) * np.cos(psi) + np.sin(phi) * np.sin(psi),
                         np.cos(phi) * np.sin(th) * np.sin(psi) - np.sin(phi) * np.cos(psi),
                         np.cos(phi) * np.cos(th)], axis=-1)

    d, x = draw(samples), draw(samples)
    psi_d = rng.uniform(-math.pi, math.pi, samples)
    e_psi = rng.uniform(-TILT_MAX, TILT_MAX, samples)
    h = b3(d[:, 0], d[:, 1], psi_d) - b3(x[:, 0], x[:, 1], psi_d + e_psi)
    e = np.column_stack([x - d, e_psi])
    return float(np.max(np.linalg.norm(h, axis=1) / np.linalg.norm(e, axis=1)))


def sigma_value(model, kind: str | float = "bound") -> tuple[float, str]:
    """σ of Theorem I, ``‖δ(e_Φ)‖ ≤ σ ‖e_Φ‖``. Returns (σ, description).

    ``"bound"`` (default): σ = √3 k2 / m_s with k2 = 6 c_T ω_max² the maximum
    total thrust.  √3 is a global bound: ‖(R_d − R)e3‖ is the chord between
    two unit vectors, at most the rotation angle between R_d and R, which
    by the triangle inequality of the bi-invariant metric on SO(3) (change
    φ, θ, ψ one at a time) is at most |e_φ| + |e_θ| + |e_ψ| ≤ √3 ‖e_Φ‖.
    ``"appendix"``: the paper's k1 = √13 with the same k2.
    ``"hover"``: k1 sampled over tilts ≤ TILT_MAX, at hover thrust
    (σ = k1 g); not a bound.  A number is used as given.
    """
    r = model.rotors
    k2 = 6.0 * r.thrust_coeff * r.max_speed ** 2
    m_s = model.mass_total
    if isinstance(kind, (int, float)) and not isinstance(kind, bool):
        s = float(kind)
        if not (math.isfinite(s) and s >= 0):
            raise SynthesisError(f"sigma must be finite and ≥ 0, got {kind!r}")
        return s, "given"
    if kind == "bound":
        return K1_BOUND * k2 / m_s, f"sqrt(3) * k2 / m_s, k2 = 6 c_T w_max^2 = {k2!r} N"
    if kind == "appendix":
        return K1_APPENDIX * k2 / m_s, f"sqrt(13) * k2 / m_s, k2 = 6 c_T w_max^2 = {k2!r} N"
    if kind == "hover":
        k1 = _tilt_limited_k1()
        return k1 * model.gravity, f"sampled k1 = {k1!r} (tilt <= 30 deg) at hover thrust"
    raise SynthesisError(
        f"sigma: expected a number or one of 'bound', 'appendix', 'hover', got {kind!r}")


def default_regions(model, loop_rate: float = 1000.0,
                    radius_cap: float = math.inf) -> dict[str, Any]:
    """Per-axis pole regions of the default design, from the rotor limits.

    Disc radius of an attitude axis: r = sqrt(a / E_REF_ATTITUDE), where a is
    its authority (:func:`actuator_authority`): a PD loop whose poles lie in
    |s| ≤ r has k_p ≤ r², so the proportional demand at the reference error
    stays within the authority.  Every disc is capped at
    2π f_loop / SAMPLES_PER_RAD and at ``radius_cap``.  Decay rates are
    DECAY_FRACTIONS × r.  The position discs use E_REF_POSITION and are
    further capped at min(α_roll, α_pitch) / LOOP_SEPARATION, so the fastest
    position pole is LOOP_SEPARATION times slower than the slowest roll and
    pitch poles.  Minimum damping ratio DAMPING everywhere.
    """
    auth = actuator_authority(model)
    cap = min(2.0 * math.pi * loop_rate / SAMPLES_PER_RAD, radius_cap)
    radius = {}
    for a in ("roll", "pitch", "yaw"):
        radius[a] = min(math.sqrt(auth[a] / E_REF_ATTITUDE), cap)
    frac = dict(zip(AXES, DECAY_FRACTIONS))
    inner_decay = min(frac[a] * radius[a] for a in ("roll", "pitch"))
    outer_cap = inner_decay / LOOP_SEPARATION
    for a in ("x", "y", "z"):
        radius[a] = min(math.sqrt(auth[a] / E_REF_POSITION), cap, outer_cap)
    r = [radius[a] for a in AXES]
    return {
        "radius": r,
        "decay": [f * v for f, v in zip(DECAY_FRACTIONS, r)],
        "damping": DAMPING,
        "authority": [auth[a] for a in AXES],
    }


# ---------------------------------------------------------------------------
# Structure of X, W (and hence K = W X⁻¹)
# ---------------------------------------------------------------------------
def structure_groups(structure: str) -> list[tuple[list[int], list[int]]]:
    """(state indices, input indices) of each diagonal block of X and W.

    ``"axis"``: six blocks (e_p_i, e_v_i) ↔ u_i and (e_Φ_j, e_Φ̇_j) ↔ u_{3+j};
    K is a PD law per axis.  ``"loop"``: outer (e_p, e_v) ↔ ν1 and inner
    (e_Φ, e_Φ̇) ↔ ν2 blocks.  ``"full"``: no structure (the printed problem).
    """
    if structure == "axis":
        return [([i, 3 + i], [i]) for i in range(3)] + \
               [([6 + j, 9 + j], [3 + j]) for j in range(3)]
    if structure == "loop":
        return [(list(range(0, 6)), [0, 1, 2]), (list(range(6, 12)), [3, 4, 5])]
    if structure == "full":
        return [(list(range(12)), list(range(6)))]
    raise SynthesisError(f"structure: expected one of {', '.join(STRUCTURES)}, got {structure!r}")


def _svec_pattern(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clarabel's PSD-triangle vectorisation: the upper triangle column by
    column, off-diagonal entries scaled by √2."""
    rows, cols = [], []
    for j in range(n):
        for i in range(j + 1):
            rows.append(i)
            cols.append(j)
    r, c = np.array(rows), np.array(cols)
    scale = np.where(r == c, 1.0, math.sqrt(2.0))
    return r, c, scale


class _Vars:
    """Decision variables: X and W block entries per group, μ, then β_g."""

    def __init__(self, groups, with_beta: bool):
        self.groups = groups
        self.x_slots: list[tuple[int, int, int]] = []   # (var, i, j) for X (i ≤ j)
        self.w_slots: list[tuple[int, int, int]] = []   # (var, row, col) for W
        k = 0
        for idx, inp in groups:
            for a in range(len(idx)):
                for b in range(a, len(idx)):
                    self.x_slots.append((k, idx[a], idx[b]))
                    k += 1
        for idx, inp in groups:
            for r in inp:
                for c in idx:
                    self.w_slots.append((k, r, c))
                    k += 1
        self.mu = k
        k += 1
        self.beta = list(range(k, k + len(groups))) if with_beta else []
        k += len(self.beta)
        self.n = k

    def affine_X(self) -> np.ndarray:
        """(n+1, 12, 12): X = Σ_k x_k X_k (slot 0 is the constant term)."""
        out = np.zeros((self.n + 1, N_STATES, N_STATES))
        for k, i, j in self.x_slots:
            out[k + 1, i, j] = 1.0
            out[k + 1, j, i] = 1.0
        return out

    def affine_W(self) -> np.ndarray:
        out = np.zeros((self.n + 1, N_INPUTS, N_STATES))
        for k, r, c in self.w_slots:
            out[k + 1, r, c] = 1.0
        return out

    def unit(self, k: int, n: int) -> np.ndarray:
        out = np.zeros((self.n + 1, n, n))
        out[k + 1] = np.eye(n)
        return out

    def const(self, M: np.ndarray) -> np.ndarray:
        out = np.zeros((self.n + 1,) + M.shape)
        out[0] = M
        return out


def _sym(M: np.ndarray) -> np.ndarray:
    return M + np.swapaxes(M, -1, -2)


def _blocks(rows: list[list[np.ndarray]]) -> np.ndarray:
    """Assemble an affine block matrix from (n+1, p, q) pieces."""
    return np.concatenate([np.concatenate(r, axis=2) for r in rows], axis=1)


def _split_blocks(G: np.ndarray) -> list[np.ndarray]:
    """Split an affine symmetric matrix into the diagonal blocks of its
    sparsity pattern (connected components over all coefficients): a
    block-diagonal matrix, up to a permutation, is PSD iff every block is."""
    n = G.shape[1]
    pattern = np.any(G != 0.0, axis=0)
    seen = np.zeros(n, bool)
    parts = []
    for start in range(n):
        if seen[start]:
            continue
        comp, stack = [], [start]
        seen[start] = True
        while stack:
            i = stack.pop()
            comp.append(i)
            for j in np.nonzero(pattern[i])[0]:
                if not seen[j]:
                    seen[j] = True
                    stack.append(j)
        parts.append(sorted(comp))
    return [G[:, c][:, :, c] for c in parts]


def _per_axis(value, name: str) -> list[float] | None:
    """Scalar or 6 values (x, y, z, roll, pitch, yaw) → list of 6, or None."""
    if value is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        vals = [float(value)] * 6
    else:
        try:
            vals = [float(v) for v in value]
        except (TypeError, ValueError):
            raise SynthesisError(f"{name}: expected a number or 6 numbers "
                                 f"(x, y, z, roll, pitch, yaw), got {value!r}") from None
        if len(vals) != 6:
            raise SynthesisError(f"{name}: expected 6 values (x, y, z, roll, pitch, yaw), "
                                 f"got {len(vals)}")
    for a, v in zip(AXES, vals):
        if not math.isfinite(v):
            raise SynthesisError(f"{name}: {a} value is not finite ({v!r})")
    return vals


@dataclass
class Regions:
    """Pole regions per axis (None = not imposed) and the gain bound.

    ``decay`` and ``radius`` hold 6 values (x, y, z, roll, pitch, yaw); a
    block of X coupling several axes gets the strictest of its axes' values.
    ``kmax`` bounds max |K_ij|.  With the 'axis' structure it is imposed
    exactly through the disc (``kmax_lmi`` False, see :func:`resolve_regions`);
    otherwise by the LMI bound ‖K‖₂ ≤ kmax (``kmax_lmi`` True).
    """

    decay: list[float] | None = None     # Re s ≤ −α
    radius: list[float] | None = None    # |s| ≤ r
    damping: float | None = None         # ζ ≥ ζ_min (conic sector)
    kmax: float | None = None            # max |K_ij| ≤ kmax
    kmax_lmi: bool = False

    def validate(self, groups=None) -> None:
        if self.decay is not None:
            for a, v in zip(AXES, self.decay):
                if v < 0:
                    raise SynthesisError(f"decay: {a}: a decay rate must be ≥ 0, got {v!r}")
        if self.radius is not None:
            for a, v in zip(AXES, self.radius):
                if v <= 0:
                    raise SynthesisError(f"radius: {a}: a disc radius must be > 0, got {v!r}")
        if self.damping is not None:
            if not (0.0 < self.damping < 1.0):
                raise SynthesisError(f"damping: the minimum damping ratio must be in (0, 1), "
                                     f"got {self.damping!r}")
        if self.kmax is not None:
            if not (math.isfinite(self.kmax) and self.kmax > 0):
                raise SynthesisError(f"kmax: must be a positive number, got {self.kmax!r}")
        if self.decay is not None and self.radius is not None:
            for (_, inp), gv in zip(groups or structure_groups("axis"),
                                    self.group_values(groups or structure_groups("axis"))):
                if gv["radius"] <= gv["decay"]:
                    names = "/".join(AXES[i] for i in inp)
                    raise SynthesisError(
                        f"radius: {names}: the disc |s| ≤ {gv['radius']!r} does not reach the "
                        f"decay half-plane Re s ≤ −{gv['decay']!r}: the region is empty")

    def group_values(self, groups) -> list[dict[str, float | None]]:
        """The strictest value over the axes of each group (its input axes)."""
        out = []
        for _, inp in groups:
            g: dict[str, float | None] = {}
            g["decay"] = None if self.decay is None else max(self.decay[i] for i in inp)
            g["radius"] = None if self.radius is None else min(self.radius[i] for i in inp)
            g["damping"] = self.damping
            out.append(g)
        return out


@dataclass
class LMISolution:
    """The raw result of one conic solve (no certificate)."""

    status: str
    lam: float
    mu: float
    X: np.ndarray
    W: np.ndarray
    K: np.ndarray
    solve_time: float
    iterations: int

    @property
    def gamma(self) -> float:
        return math.sqrt(max(self.mu, 0.0))


def solve_lmi(sigma: float, lam: float, structure: str = "axis",
              regions: Regions | None = None) -> LMISolution:
    """One Clarabel solve of the Theorem II LMI at fixed λ: minimise μ = γ².

    Raises :class:`SynthesisError` if the solver does not report Solved.
    """
    if not (isinstance(lam, (int, float)) and math.isfinite(lam) and lam > 0):
        raise SynthesisError(f"lam: λ must be a positive number, got {lam!r}")
    regions = regions or Regions()
    groups = structure_groups(structure)
    regions.validate(groups)
    sysm = eq30_matrices(sigma)
    v = _Vars(groups, with_beta=regions.kmax is not None and regions.kmax_lmi)
    Xa = v.affine_X()
    Wa = v.affine_W()
    A, B, C, D, E, F = sysm.A, sysm.B, sysm.C, sysm.D, sysm.E, sysm.F
    AXBW = np.einsum("ij,kjl->kil", A, Xa) + np.einsum("ij,kjl->kil", B, Wa)
    cones: list[tuple[str, np.ndarray]] = []   # (name, affine G with G ⪰ 0)

    # Theorem II (eq31 via Schur complements), negated: G = −L − ε diag(I,0) ⪰ 0.
    sl = math.sqrt(lam)
    top = _sym(AXBW) + v.const(E @ E.T / lam)
    XC = np.einsum("kij,lj->kil", Xa, C)          # X Cᵀ
    XF = np.einsum("kij,lj->kil", Xa, F) * sl      # √λ X Fᵀ
    z = lambda p, q: np.zeros((v.n + 1, p, q))  # noqa: E731
    L = _blocks([
        [top, v.const(D), XC, XF],
        [v.const(D.T), -v.unit(v.mu, N_INPUTS), z(6, 4), z(6, 3)],
        [np.swapaxes(XC, 1, 2), z(4, 6), -v.const(np.eye(4)), z(4, 3)],
        [np.swapaxes(XF, 1, 2), z(3, 6), z(3, 4), -v.const(np.eye(3))],
    ])
    margin = np.zeros((25, 25))
    margin[:12, :12] = _EPS_STATE * np.eye(12)
    cones.append(("riccati", -L - v.const(margin)))

    for gi, (idx, inp) in enumerate(groups):
        Xg = Xa[:, idx][:, :, idx]
        n = len(idx)
        cones.append((f"X[{gi}]", Xg - v.const(_EPS_X * np.eye(n))))
    for gi, ((idx, inp), gv) in enumerate(zip(groups, regions.group_values(groups))):
        Xg = Xa[:, idx][:, :, idx]
        Mg = AXBW[:, idx][:, :, idx]
        n = len(idx)
        if gv["decay"] is not None:
            al = gv["decay"] * (1 + _REGION_SHRINK) + _REGION_SHRINK
            cones.append((f"decay[{gi}]", -(_sym(Mg) + 2 * al * Xg)))
        if gv["radius"] is not None:
            r = gv["radius"] * (1 - _REGION_SHRINK)
            Mt = np.swapaxes(Mg, 1, 2)
            cones.append((f"disc[{gi}]", _blocks([[r * Xg, -Mg], [-Mt, r * Xg]])))
        if gv["damping"] is not None:
            zeta = min(gv["damping"] * (1 + _REGION_SHRINK), 1.0 - 1e-12)
            th = math.acos(zeta)
            s, c = math.sin(th), math.cos(th)
            Mt = np.swapaxes(Mg, 1, 2)
            cones.append((f"sector[{gi}]",
                          -_blocks([[s * (Mg + Mt), c * (Mg - Mt)],
                                    [c * (Mt - Mg), s * (Mg + Mt)]])))
        if regions.kmax is not None and regions.kmax_lmi:
            # ‖K_g‖₂ ≤ ‖W_g‖₂ ‖X_g⁻¹‖₂ ≤ kmax β / β with X_g ⪰ βI, ‖W_g‖₂ ≤ kmax β.
            bu = v.unit(v.beta[gi], n)
            cones.append((f"xbeta[{gi}]", Xg - bu))
            Wg = Wa[:, inp][:, :, idx]
            m = len(inp)
            kb = regions.kmax * (1 - _REGION_SHRINK)
            cones.append((f"kbound[{gi}]",
                          _blocks([[kb * v.unit(v.beta[gi], m), Wg],
                                   [np.swapaxes(Wg, 1, 2), kb * bu]])))

    rows_b, rows_A, specs = [], [], []
    for _, G in [(nm, piece) for nm, G0 in cones for piece in _split_blocks(G0)]:
        n = G.shape[1]
        r, c, scale = _svec_pattern(n)
        flat = G[:, r, c] * scale
        rows_b.append(flat[0])
        rows_A.append(-flat[1:].T)
        specs.append(clarabel.PSDTriangleConeT(n))
    b = np.concatenate(rows_b)
    Acon = sp.csc_matrix(np.vstack(rows_A))
    q = np.zeros(v.n)
    q[v.mu] = 1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    t0 = time.perf_counter()
    solver = clarabel.DefaultSolver(sp.csc_matrix((v.n, v.n)), q, Acon, b, specs, st)
    sol = solver.solve()
    elapsed = time.perf_counter() - t0
    status = str(sol.status).split(".")[-1]
    if sol.status != clarabel.SolverStatus.Solved:
        raise SynthesisError(f"Clarabel status {status} at λ = {float(lam)!r} "
                             f"(structure {structure!r})", status=status)
    x = np.concatenate([[1.0], np.asarray(sol.x)])
    X = np.einsum("k,kij->ij", x, Xa)
    W = np.einsum("k,kij->ij", x, Wa)
    K = np.zeros((N_INPUTS, N_STATES))
    for idx, inp in groups:
        Xg = X[np.ix_(idx, idx)]
        xmin = float(np.min(np.linalg.eigvalsh(0.5 * (Xg + Xg.T))))
        if not xmin >= 0.5 * _EPS_X:
            raise SynthesisError(
                f"Clarabel status Solved but X is not positive definite (min eig {xmin!r}, "
                f"required ≥ {_EPS_X!r}) at λ = {float(lam)!r}: numerically unreliable",
                status="SolvedButXNotPositiveDefinite")
        Wg = W[np.ix_(inp, idx)]
        K[np.ix_(inp, idx)] = np.linalg.solve(Xg, Wg.T).T
    return LMISolution(status=status, lam=float(lam), mu=float(sol.x[v.mu]), X=X, W=W, K=K,
                       solve_time=elapsed, iterations=int(sol.iterations))


# ---------------------------------------------------------------------------
# Certificate: checks computed independently of the solver
# ---------------------------------------------------------------------------
def _fail(check: str, msg: str) -> SynthesisError:
    return SynthesisError(f"certificate: {check}: {msg}")


def check_hurwitz(A_cl: np.ndarray) -> float:
    """Max real part of the eigenvalues of A+BK; raises unless all < 0."""
    ev = np.linalg.eigvals(A_cl)
    worst = float(np.max(ev.real))
    scale = max(1.0, float(np.max(np.abs(ev))))
    if not np.all(np.isfinite(ev)) or worst >= -1e-12 * scale:
        raise _fail("hurwitz", f"A+BK is not Hurwitz: max Re(eig) = {worst!r}")
    return worst


def zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation: expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    Phi = sla.expm(M * dt)
    return Phi[:n, :n], Phi[:n, n:]


def check_schur(A: np.ndarray, B: np.ndarray, K: np.ndarray, loop_rate: float) -> float:
    """Spectral radius of Ad + Bd K (state feedback sampled and held at the
    loop rate, no extra delay); raises unless < 1."""
    if not (math.isfinite(loop_rate) and loop_rate > 0):
        raise SynthesisError(f"loop_rate: must be a positive rate in Hz, got {loop_rate!r}")
    Ad, Bd = zoh(A, B, 1.0 / loop_rate)
    rho = float(np.max(np.abs(np.linalg.eigvals(Ad + Bd @ K))))
    if not math.isfinite(rho) or rho >= 1.0 - 1e-12:
        raise _fail("schur", f"the ZOH closed loop at {loop_rate!r} Hz is not Schur: "
                             f"spectral radius {rho!r}")
    return rho


def _sigma_max(A, B, C, w: float) -> float:
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B.astype(complex))
    return float(np.linalg.norm(G, 2))


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, rtol: float = 1e-9,
              max_iter: int = 200) -> float:
    """H∞ norm of the stable, strictly proper system (A, B, C), by bisection
    on γ with the Hamiltonian test.

    For A Hurwitz, ‖C(sI − A)⁻¹B‖∞ < γ iff H(γ) = [[A, BBᵀ/γ²], [−CᵀC, −Aᵀ]]
    has no eigenvalue on the imaginary axis.  Each candidate imaginary
    eigenvalue jω is verified by evaluating σ_max(G(jω)) there and between
    consecutive candidates, which also raises the lower bound.  Returns the
    upper end of the final bracket (relative width ≤ rtol).  Raises
    :class:`SynthesisError` if A is not Hurwitz: a norm of an unstable
    system proves nothing.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    C = np.asarray(C, float)
    n = A.shape[0]
    ev = np.linalg.eigvals(A)
    if np.max(ev.real) >= 0:
        raise SynthesisError(f"hinf_norm: A is not Hurwitz (max Re(eig) = {np.max(ev.real)!r}); "
                             "the H∞ norm is not defined")
    if not np.any(B) or not np.any(C):
        return 0.0
    cands = [0.0] + [abs(float(e.imag)) for e in ev] + [abs(complex(e)) for e in ev]
    lb = max(_sigma_max(A, B, C, w) for w in cands)
    BB = B @ B.T
    CC = C.T @ C

    def crossing(g: float) -> float:
        """Largest σ_max found at verified imaginary-axis candidates of H(g)
        (0 if there is none)."""
        H = np.block([[A, BB / g ** 2], [-CC, -A.T]])
        lam = np.linalg.eigvals(H)
        tol = 1e-6 * max(1.0, float(np.max(np.abs(lam))))
        ws = np.sort(np.unique(np.abs(lam[np.abs(lam.real) <= tol].imag)))
        if ws.size == 0:
            return 0.0
        pts = list(ws) + list(0.5 * (ws[1:] + ws[:-1]))
        found = max(_sigma_max(A, B, C, w) for w in pts)
        return found if found >= g * (1 - 1e-9) else 0.0

    ub = 2.0 * lb
    for _ in range(200):
        f = crossing(ub)
        if f == 0.0:
            break
        lb = max(lb, f)
        ub = 2.0 * max(ub, lb)
    else:  # pragma: no cover - would need an unbounded norm
        raise SynthesisError("hinf_norm: no upper bound found")
    for _ in range(max_iter):
        if ub - lb <= rtol * ub:
            break
        g = 0.5 * (lb + ub)
        f = crossing(g)
        if f > 0.0:
            lb = max(lb, f)
        else:
            ub = g
    return ub


def riccati_lhs(sysm: Eq30, K: np.ndarray, P: np.ndarray, gamma: float,
                lam: float) -> tuple[np.ndarray, float]:
    """Left side of eq31 at (K, P) and a scale (sum of the term norms)."""
    A_cl = sysm.A + sysm.B @ K
    PD = P @ sysm.D
    PE = P @ sysm.E
    terms = [P @ A_cl + A_cl.T @ P, PD @ PD.T / gamma ** 2, PE @ PE.T / lam,
             sysm.C.T @ sysm.C, lam * sysm.F.T @ sysm.F]
    R = sum(terms)
    R = 0.5 * (R + R.T)
    return R, float(sum(np.linalg.norm(t, 2) for t in terms))


def check_riccati(sysm: Eq30, K, P, gamma, lam, rtol: float = 1e-9) -> float:
    """Max eigenvalue of eq31's left side at P (must be ≤ rtol × scale), and
    P symmetric positive definite."""
    P = np.asarray(P, float)
    if np.abs(P - P.T).max() > 1e-9 * np.abs(P).max():
        raise _fail("riccati", "P is not symmetric")
    pmin = float(np.min(np.linalg.eigvalsh(0.5 * (P + P.T))))
    if pmin <= 0:
        raise _fail("riccati", f"P is not positive definite (min eig {pmin!r})")
    R, scale = riccati_lhs(sysm, K, P, gamma, lam)
    worst = float(np.max(np.linalg.eigvalsh(R)))
    if worst > rtol * scale:
        raise _fail("riccati", f"eq31 does not hold at P = X⁻¹: max eig {worst!r} "
                               f"(tolerance {rtol * scale!r}) for γ = {gamma!r}, λ = {lam!r}")
    return worst


def check_regions(A_cl: np.ndarray, structure: str, regions: Regions,
                  rtol: float = _CERT_RTOL) -> np.ndarray:
    """K has the declared structure, and the poles of each block lie in its
    regions. Returns the poles (sorted)."""
    groups = structure_groups(structure)
    mask = np.zeros((N_STATES, N_STATES), bool)
    for idx, _ in groups:
        mask[np.ix_(idx, idx)] = True
    off = np.abs(A_cl[~mask]).max() if (~mask).any() else 0.0
    if off > 0:
        raise _fail("structure", f"A+BK couples blocks of structure {structure!r} "
                                 f"(max off-block entry {off!r})")
    poles = []
    for (idx, inp), gv in zip(groups, regions.group_values(groups)):
        p = np.linalg.eigvals(A_cl[np.ix_(idx, idx)])
        poles.extend(p)
        names = "/".join(AXES[i] for i in inp)
        if gv["decay"] is not None and np.max(p.real) > -gv["decay"] * (1 - rtol):
            raise _fail("decay", f"{names}: pole with Re = {np.max(p.real)!r} > −{gv['decay']!r}")
        if gv["radius"] is not None and np.max(np.abs(p)) > gv["radius"] * (1 + rtol):
            raise _fail("disc", f"{names}: pole with |s| = {np.max(np.abs(p))!r} "
                                f"> {gv['radius']!r}")
        if gv["damping"] is not None:
            zeta = -p.real / np.maximum(np.abs(p), 1e-300)
            if np.min(zeta) < gv["damping"] * (1 - rtol):
                raise _fail("damping", f"{names}: pole with damping ratio {np.min(zeta)!r} "
                                       f"< {gv['damping']!r}")
    return np.array(sorted(poles, key=lambda s: (s.real, s.imag)))


def certify(K: np.ndarray, P: np.ndarray, gamma: float, lam: float, sigma: float,
            loop_rate: float, structure: str = "full", regions: Regions | None = None,
            rtol: float = _CERT_RTOL) -> dict[str, Any]:
    """All certificate checks; raises :class:`SynthesisError` naming the first
    that fails.  Returns the measured figures."""
    K = np.asarray(K, float)
    if K.shape != (N_INPUTS, N_STATES) or not np.all(np.isfinite(K)):
        raise _fail("K", f"expected a finite ({N_INPUTS}, {N_STATES}) matrix, got shape {K.shape}")
    if not (math.isfinite(gamma) and gamma > 0):
        raise _fail("gamma", f"γ must be positive and finite, got {gamma!r}")
    if not (math.isfinite(lam) and lam > 0):
        raise _fail("lam", f"λ must be positive and finite, got {lam!r}")
    sysm = eq30_matrices(sigma)
    A_cl = sysm.A + sysm.B @ K
    out: dict[str, Any] = {}
    out["max_real"] = check_hurwitz(A_cl)
    out["zoh_spectral_radius"] = check_schur(sysm.A, sysm.B, K, loop_rate)
    hinf = hinf_norm(A_cl, sysm.D, sysm.C)
    if hinf > gamma * (1 + rtol):
        raise _fail("hinf", f"H∞ norm from Δ to y is {hinf!r} > γ = {gamma!r}")
    out["hinf_norm"] = hinf
    # The whole Theorem II bound: ‖[C; √λF](sI − A_cl)⁻¹[D/γ, E/√λ]‖∞ ≤ 1.
    sl = math.sqrt(lam)
    robust = hinf_norm(A_cl, np.hstack([sysm.D / gamma, sysm.E / sl]),
                       np.vstack([sysm.C, sl * sysm.F]))
    if robust > 1 + rtol:
        raise _fail("robust_hinf", f"scaled norm of the Theorem II system is {robust!r} > 1")
    out["robust_hinf_norm"] = robust
    out["riccati_max_eig"] = check_riccati(sysm, K, P, gamma, lam)
    regions = regions or Regions()
    if regions.kmax is not None:
        kn = float(np.max(np.abs(K)))
        if kn > regions.kmax * (1 + rtol):
            raise _fail("kmax", f"max |K_ij| = {kn!r} > kmax = {regions.kmax!r}")
    out["poles"] = check_regions(A_cl, structure, regions, rtol)
    return out


# ---------------------------------------------------------------------------
# λ search and the public entry point
# ---------------------------------------------------------------------------
def _golden(f: Callable[[float], float], a: float, b: float, tol: float) -> tuple[float, float]:
    """Golden-section minimisation of f on [a, b] (f may be +inf)."""
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    c = b - ratio * (b - a)
    d = a + ratio * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    return (c, fc) if fc <= fd else (d, fd)


def search_lambda(solve: Callable[[float], LMISolution],
                  decades: tuple[float, float] = LAM_DECADES,
                  step: float = 1.0, tol: float = LAM_TOL_DECADES
                  ) -> tuple[LMISolution, dict[str, Any]]:
    """Minimise γ over λ in one dimension.

    A scan of log10 λ upwards from ``decades[0]`` in ``step``-decade steps
    stops at the first feasible point whose γ exceeds the best so far (γ(λ)
    is unimodal on its feasible interval in every case met; it grows like
    √λ for large λ); golden-section refinement to ``tol`` decades then runs
    on the two steps around the best point.  If no scan point is feasible
    the scan is repeated with a quarter of the step.  λ where the solver
    does not report Solved count as infeasible.
    """
    cache: dict[float, LMISolution | None] = {}
    statuses: dict[str, int] = {}

    def gamma_at(t: float) -> float:
        if t not in cache:
            try:
                cache[t] = solve(10.0 ** t)
            except SynthesisError as e:
                key = e.status or str(e)
                statuses[key] = statuses.get(key, 0) + 1
                cache[t] = None
        s = cache[t]
        return math.inf if s is None else s.gamma

    lo, hi = decades
    best_t = None
    for st in (step, step / 4.0):
        n = int(round((hi - lo) / st))
        grid = [lo + k * (hi - lo) / n for k in range(n + 1)]
        best_v = math.inf
        for t in grid:
            v = gamma_at(t)
            if v < best_v:
                best_t, best_v = t, v
            elif math.isfinite(v) and math.isfinite(best_v):
                break
        if best_t is not None:
            break
    if best_t is None:
        causes = ", ".join(f"{k} ×{v}" for k, v in statuses.items())
        raise SynthesisError(
            f"the LMI is infeasible for every λ in [1e{lo:g}, 1e{hi:g}] (Clarabel: {causes}): "
            "the pole regions, gain bound and σ admit no certified gain; relax radius, "
            "decay, damping or kmax, or lower sigma")
    _golden(gamma_at, max(best_t - st, lo), min(best_t + st, hi), tol)
    solved = sorted((s for s in cache.values() if s is not None), key=lambda s: s.gamma)
    info = {"solves": len(cache), "infeasible": sum(1 for s in cache.values() if s is None),
            "range": [10.0 ** lo, 10.0 ** hi], "candidates": solved}
    return solved[0], info


def resolve_regions(model, structure: str = "axis", decay: Any = "auto",
                    radius: Any = "auto", damping: Any = "auto", kmax: float | None = None,
                    loop_rate: float = 1000.0) -> tuple[Regions, dict[str, Any]]:
    """Turn the options of :func:`synthesize` into :class:`Regions`.

    'auto' values come from :func:`default_regions`.  With ``kmax`` and the
    'axis' structure every disc is capped at min(√kmax, kmax/2): a PD loop
    ``ë = k_p e + k_d ė`` with both poles in |s| ≤ r has |k_p| = |s1 s2| ≤ r²
    and |k_d| = |s1 + s2| ≤ 2r, so max |K_ij| ≤ kmax exactly.  Other
    structures use the LMI bound ‖K‖₂ ≤ kmax (conservative).  An 'auto' decay
    is DECAY_FRACTIONS times the radius of the block the axis belongs to (the
    strictest radius of the block's axes).
    """
    groups = structure_groups(structure)
    for name, val in (("decay", decay), ("radius", radius), ("damping", damping)):
        if isinstance(val, str) and val != "auto":
            raise SynthesisError(f"{name}: expected 'auto', None, or numbers, got {val!r}")
    if kmax is not None and (isinstance(kmax, bool) or not isinstance(kmax, (int, float))
                             or not math.isfinite(kmax) or kmax <= 0):
        raise SynthesisError(f"kmax: must be a positive number, got {kmax!r}")
    rcap = math.inf
    if kmax is not None and structure == "axis":
        rcap = min(math.sqrt(kmax), kmax / 2.0)
    auto = default_regions(model, loop_rate, rcap)
    if isinstance(radius, str):
        rad = auto["radius"]
    else:
        rad = _per_axis(radius, "radius")
        if math.isfinite(rcap):
            rad = [rcap] * 6 if rad is None else [min(r, rcap) for r in rad]
    if isinstance(decay, str):
        base = rad if rad is not None else auto["radius"]
        dec = [0.0] * 6
        for _, inp in groups:
            rg = min(base[i] for i in inp)
            for i in inp:
                dec[i] = DECAY_FRACTIONS[i] * rg
    else:
        dec = _per_axis(decay, "decay")
    if isinstance(damping, str):
        damp = auto["damping"]
    elif damping is None:
        damp = None
    elif isinstance(damping, bool) or not isinstance(damping, (int, float)):
        raise SynthesisError(f"damping: expected a number in (0, 1), 'auto' or None, "
                             f"got {damping!r}")
    else:
        damp = float(damping)
    reg = Regions(decay=dec, radius=rad, damping=damp,
                  kmax=None if kmax is None else float(kmax),
                  kmax_lmi=kmax is not None and structure != "axis")
    reg.validate(groups)
    used_auto = any(isinstance(v, str) for v in (decay, radius, damping))
    return reg, (auto if used_auto else {})


def synthesize(model, *, lam: float | None = None, sigma: str | float = "bound",
               decay: Any = "auto", radius: Any = "auto", damping: Any = "auto",
               kmax: float | None = None, structure: str = "axis",
               loop_rate: float = 1000.0) -> "Gains":
    """Certified gain K for eq30 (Theorem II), the practical design by default.

    Options: ``lam`` (λ > 0, or None to search), ``sigma`` (a number or
    'bound' | 'appendix' | 'hover', see :func:`sigma_value`), ``decay``,
    ``radius`` (a number or 6 per-axis values x, y, z, roll, pitch, yaw;
    'auto' = :func:`default_regions`; None = not imposed), ``damping``
    (minimum damping ratio ζ, 'auto' or None), ``kmax`` (bound on max |K_ij|,
    see :func:`resolve_regions`),
    ``structure`` ('axis' | 'loop' | 'full'), ``loop_rate`` (Hz, for the
    sampled-loop check and the 'auto' radius cap).
    """
    from .gains import Gains

    t0 = time.perf_counter()
    if not (isinstance(loop_rate, (int, float)) and math.isfinite(loop_rate) and loop_rate > 0):
        raise SynthesisError(f"loop_rate: must be a positive rate in Hz, got {loop_rate!r}")
    structure_groups(structure)  # validates
    if lam is not None and not (isinstance(lam, (int, float)) and not isinstance(lam, bool)
                                and math.isfinite(lam) and lam > 0):
        raise SynthesisError(f"lam: λ must be a positive number or None (search), got {lam!r}")
    sig, sig_source = sigma_value(model, sigma)
    regions, auto = resolve_regions(model, structure, decay, radius, damping, kmax, loop_rate)

    def solve(lm: float) -> LMISolution:
        return solve_lmi(sig, lm, structure, regions)

    if lam is None:
        _, info = search_lambda(solve)
        candidates = info["candidates"]
    else:
        candidates = [solve(float(lam))]
        info = {"solves": 1, "infeasible": 0, "range": [float(lam), float(lam)]}
    solve_time = time.perf_counter() - t0
    # Certify the best solution; should the solver's best fail a check, the
    # next best λ already solved is tried (at most MAX_CERTIFY_TRIES), and the
    # rejections are recorded in the constraints.  Nothing uncertified is
    # ever returned.
    rejected: list[str] = []
    first_error: SynthesisError | None = None
    for best in candidates[:MAX_CERTIFY_TRIES]:
        X = 0.5 * (best.X + best.X.T)
        P = np.zeros_like(X)
        for idx, _ in structure_groups(structure):
            P[np.ix_(idx, idx)] = np.linalg.solve(X[np.ix_(idx, idx)], np.eye(len(idx)))
        P = 0.5 * (P + P.T)
        try:
            cert = certify(best.K, P, best.gamma, best.lam, sig, loop_rate, structure, regions)
            break
        except SynthesisError as e:
            first_error = first_error or e
            rejected.append(f"lam = {best.lam!r}: {e}")
    else:
        msg = str(first_error)
        if len(rejected) > 1:
            msg += f" (and {len(rejected) - 1} more solved λ failed the certificate)"
        raise SynthesisError(msg + "; the solver's solutions do not hold up: the constraints "
                             "are too tight (or too loose to be implementable) for "
                             f"σ = {sig:.6g}")
    constraints: dict[str, Any] = {
        "structure": structure,
        "sigma_source": sig_source if not isinstance(sigma, str) else f"{sigma}: {sig_source}",
        "loop_rate": float(loop_rate),
        "lam_search": "search" if lam is None else "fixed",
        "lam_range": info["range"],
        "solves": info["solves"],
    }
    if regions.decay is not None:
        constraints["decay"] = list(regions.decay)
    if regions.radius is not None:
        constraints["radius"] = list(regions.radius)
    if regions.damping is not None:
        constraints["damping"] = regions.damping
    if regions.kmax is not None:
        constraints["kmax"] = regions.kmax
        constraints["kmax_method"] = "lmi" if regions.kmax_lmi else "radius"
    if rejected:
        constraints["rejected"] = rejected
    if auto:
        constraints["authority"] = [float(a) for a in auto["authority"]]
    return Gains(K=best.K, gamma=best.gamma, lam=best.lam, sigma=sig, P=P, X=X,
                 constraints=constraints, poles=cert["poles"], hinf_norm=cert["hinf_norm"],
                 solve_time=solve_time, model_sha256=model.sha256, model_name=model.name,
                 certificate={k: v for k, v in cert.items() if k != "poles"})
