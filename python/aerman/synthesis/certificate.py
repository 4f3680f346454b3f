"""The certificate: checks of a gain computed independently of the solver.

A+BK Hurwitz, its zero-order-hold discretisation at the loop rate Schur,
the H∞ norm from Δ to y (Hamiltonian bisection) at most γ, the whole
Theorem II bound, eq31 at ``P = X⁻¹``, the declared structure of K and the
poles of each block in its regions.  Nothing is returned by
:func:`aerman.synthesize` or read by :func:`aerman.load_gains` without it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla

from .errors import SynthesisError
from .plant import AXES, N_INPUTS, N_STATES, Eq30, eq30_matrices
from .regions import Regions, structure_groups

Mat = npt.NDArray[np.float64]
CMat = npt.NDArray[np.complex128]

_CERT_RTOL = 1e-6  # relative tolerance of the certificate checks


def _fail(check: str, msg: str) -> SynthesisError:
    return SynthesisError(f"certificate: {check}: {msg}")


def check_hurwitz(A_cl: Mat) -> float:
    """Max real part of the eigenvalues of A+BK; raises unless all < 0."""
    ev = np.linalg.eigvals(A_cl)
    worst = float(np.max(ev.real))
    scale = max(1.0, float(np.max(np.abs(ev))))
    if not np.all(np.isfinite(ev)) or worst >= -1e-12 * scale:
        raise _fail("hurwitz", f"A+BK is not Hurwitz: max Re(eig) = {worst!r}")
    return worst


def zoh(A: Mat, B: Mat, dt: float) -> tuple[Mat, Mat]:
    """Zero-order-hold discretisation: expm([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    Phi = sla.expm(M * dt)
    return Phi[:n, :n], Phi[:n, n:]


def check_schur(A: Mat, B: Mat, K: Mat, loop_rate: float) -> float:
    """Spectral radius of Ad + Bd K (state feedback sampled and held at the
    loop rate in Hz, no extra delay); raises unless < 1."""
    if not (math.isfinite(loop_rate) and loop_rate > 0):
        raise SynthesisError(f"loop_rate: must be a positive rate in Hz, got {loop_rate!r}")
    Ad, Bd = zoh(A, B, 1.0 / loop_rate)
    rho = float(np.max(np.abs(np.linalg.eigvals(Ad + Bd @ K))))
    if not math.isfinite(rho) or rho >= 1.0 - 1e-12:
        raise _fail(
            "schur",
            f"the ZOH closed loop at {loop_rate!r} Hz is not Schur: spectral radius {rho!r}",
        )
    return rho


def _sigma_max(A: Mat, B: Mat, C: Mat, w: float) -> float:
    n = A.shape[0]
    G: CMat = C @ np.linalg.solve(1j * w * np.eye(n) - A, B.astype(complex))
    return float(np.linalg.norm(G, 2))


def hinf_norm(A: Mat, B: Mat, C: Mat, rtol: float = 1e-9, max_iter: int = 200) -> float:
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
    ev = np.linalg.eigvals(A)
    if np.max(ev.real) >= 0:
        raise SynthesisError(
            f"hinf_norm: A is not Hurwitz (max Re(eig) = {np.max(ev.real)!r}); "
            "the H∞ norm is not defined"
        )
    if not np.any(B) or not np.any(C):
        return 0.0
    cands = [0.0] + [abs(float(e.imag)) for e in ev] + [abs(complex(e)) for e in ev]
    lb = max(_sigma_max(A, B, C, w) for w in cands)
    BB = B @ B.T
    CC = C.T @ C

    def crossing(g: float) -> float:
        """Largest σ_max found at verified imaginary-axis candidates of H(g)
        (0 if there is none)."""
        H = np.block([[A, BB / g**2], [-CC, -A.T]])
        lam = np.linalg.eigvals(H)
        tol = 1e-6 * max(1.0, float(np.max(np.abs(lam))))
        ws = np.sort(np.unique(np.abs(lam[np.abs(lam.real) <= tol].imag)))
        if ws.size == 0:
            return 0.0
        pts = list(ws) + list(0.5 * (ws[1:] + ws[:-1]))
        found = max(_sigma_max(A, B, C, float(w)) for w in pts)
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


def riccati_lhs(sysm: Eq30, K: Mat, P: Mat, gamma: float, lam: float) -> tuple[Mat, float]:
    """Left side of eq31 at (K, P) and a scale (sum of the term norms)."""
    A_cl = sysm.A + sysm.B @ K
    PD = P @ sysm.D
    PE = P @ sysm.E
    terms = [
        P @ A_cl + A_cl.T @ P,
        PD @ PD.T / gamma**2,
        PE @ PE.T / lam,
        sysm.C.T @ sysm.C,
        lam * sysm.F.T @ sysm.F,
    ]
    R: Mat = sum(terms[1:], terms[0])
    R = 0.5 * (R + R.T)
    return R, float(sum(np.linalg.norm(t, 2) for t in terms))


def check_riccati(
    sysm: Eq30, K: Mat, P: npt.ArrayLike, gamma: float, lam: float, rtol: float = 1e-9
) -> float:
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
        raise _fail(
            "riccati",
            f"eq31 does not hold at P = X⁻¹: max eig {worst!r} "
            f"(tolerance {rtol * scale!r}) for γ = {gamma!r}, λ = {lam!r}",
        )
    return worst


def check_regions(
    A_cl: Mat, structure: str, regions: Regions, rtol: float = _CERT_RTOL
) -> npt.NDArray[np.complex128]:
    """K has the declared structure, and the poles of each block lie in its
    regions. Returns the poles (sorted)."""
    groups = structure_groups(structure)
    mask = np.zeros((N_STATES, N_STATES), bool)
    for idx, _ in groups:
        mask[np.ix_(idx, idx)] = True
    off = np.abs(A_cl[~mask]).max() if (~mask).any() else 0.0
    if off > 0:
        raise _fail(
            "structure",
            f"A+BK couples blocks of structure {structure!r} (max off-block entry {off!r})",
        )
    poles: list[complex] = []
    for (idx, inp), gv in zip(groups, regions.group_values(groups), strict=True):
        p = np.linalg.eigvals(A_cl[np.ix_(idx, idx)])
        poles.extend(p)
        names = "/".join(AXES[i] for i in inp)
        decay, radius, damping = gv["decay"], gv["radius"], gv["damping"]
        if decay is not None and np.max(p.real) > -decay * (1 - rtol):
            raise _fail("decay", f"{names}: pole with Re = {np.max(p.real)!r} > −{decay!r}")
        if radius is not None and np.max(np.abs(p)) > radius * (1 + rtol):
            raise _fail("disc", f"{names}: pole with |s| = {np.max(np.abs(p))!r} > {radius!r}")
        if damping is not None:
            zeta = -p.real / np.maximum(np.abs(p), 1e-300)
            if np.min(zeta) < damping * (1 - rtol):
                raise _fail(
                    "damping",
                    f"{names}: pole with damping ratio {np.min(zeta)!r} < {damping!r}",
                )
    return np.array(sorted(poles, key=lambda s: (s.real, s.imag)))


def certify(
    K: npt.ArrayLike,
    P: Mat,
    gamma: float,
    lam: float,
    sigma: float,
    loop_rate: float,
    structure: str = "full",
    regions: Regions | None = None,
    rtol: float = _CERT_RTOL,
) -> dict[str, Any]:
    """All certificate checks; raises :class:`SynthesisError` naming the first
    that fails.  Returns the measured figures (``poles`` among them)."""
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
    robust = hinf_norm(
        A_cl, np.hstack([sysm.D / gamma, sysm.E / sl]), np.vstack([sysm.C, sl * sysm.F])
    )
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
