"""The Theorem II LMI at a fixed λ, in conic form, solved by Clarabel.

With ``X = P⁻¹`` and ``W = K X`` the Riccati inequality eq31 is, by a Schur
complement, the LMI (convex in X, W and μ = γ² for a fixed λ;
docs/derivations.md#lmi)

    ⎡ AX+XAᵀ+BW+WᵀBᵀ+EEᵀ/λ   D     XCᵀ   √λ XFᵀ ⎤
    ⎢ Dᵀ                     −μI    0      0     ⎥  ⪯ 0 .
    ⎢ CX                      0    −I      0     ⎥
    ⎣ √λ FX                   0     0     −I     ⎦

Every matrix inequality is written as an affine matrix ``G(v) ⪰ 0`` of the
decision variables v, stored as (n+1, p, q) coefficients (slot 0 the
constant), split into its independent diagonal blocks and passed to Clarabel
as PSD triangle cones.  The pole regions of :class:`Regions` are LMIs in the
same X and W (Chilali & Gahinet 1996).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import clarabel
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from .errors import SynthesisError
from .plant import N_INPUTS, N_STATES, eq30_matrices
from .regions import Groups, Regions, structure_groups

Mat = npt.NDArray[np.float64]
Idx = npt.NDArray[np.int_]

# Numerical margins of the conic problem (see docs/synthesis.md).
_EPS_STATE = 1e-7  # strictness of the Riccati block: ... ⪯ −ε I
_EPS_X = 1e-9  # X ⪰ ε I
_REGION_SHRINK = 1e-5  # regions are imposed this much (relatively) inside


def _svec_pattern(n: int) -> tuple[Idx, Idx, Mat]:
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

    def __init__(self, groups: Groups, with_beta: bool):
        self.groups = groups
        self.x_slots: list[tuple[int, int, int]] = []  # (var, i, j) for X (i ≤ j)
        self.w_slots: list[tuple[int, int, int]] = []  # (var, row, col) for W
        k = 0
        for idx, _ in groups:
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

    def affine_X(self) -> Mat:
        """(n+1, 12, 12): X = Σ_k x_k X_k (slot 0 is the constant term)."""
        out = np.zeros((self.n + 1, N_STATES, N_STATES))
        for k, i, j in self.x_slots:
            out[k + 1, i, j] = 1.0
            out[k + 1, j, i] = 1.0
        return out

    def affine_W(self) -> Mat:
        out = np.zeros((self.n + 1, N_INPUTS, N_STATES))
        for k, r, c in self.w_slots:
            out[k + 1, r, c] = 1.0
        return out

    def unit(self, k: int, n: int) -> Mat:
        out = np.zeros((self.n + 1, n, n))
        out[k + 1] = np.eye(n)
        return out

    def const(self, M: Mat) -> Mat:
        out = np.zeros((self.n + 1, *M.shape))
        out[0] = M
        return out

    def zeros(self, p: int, q: int) -> Mat:
        return np.zeros((self.n + 1, p, q))


def _sym(M: Mat) -> Mat:
    return M + np.swapaxes(M, -1, -2)


def _blocks(rows: list[list[Mat]]) -> Mat:
    """Assemble an affine block matrix from (n+1, p, q) pieces."""
    return np.concatenate([np.concatenate(r, axis=2) for r in rows], axis=1)


def _split_blocks(G: Mat) -> list[Mat]:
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
                    stack.append(int(j))
        parts.append(sorted(comp))
    return [G[:, c][:, :, c] for c in parts]


@dataclass
class LMISolution:
    """The raw result of one conic solve (no certificate)."""

    status: str
    lam: float
    mu: float
    X: Mat
    W: Mat
    K: Mat
    solve_time: float
    iterations: int

    @property
    def gamma(self) -> float:
        return math.sqrt(max(self.mu, 0.0))


def _region_cones(
    v: _Vars, Xa: Mat, Wa: Mat, AXBW: Mat, groups: Groups, regions: Regions
) -> list[tuple[str, Mat]]:
    """X ⪰ εI per block, the pole regions and the LMI gain bound, as G ⪰ 0."""
    cones: list[tuple[str, Mat]] = []
    for gi, (idx, _) in enumerate(groups):
        Xg = Xa[:, idx][:, :, idx]
        cones.append((f"X[{gi}]", Xg - v.const(_EPS_X * np.eye(len(idx)))))
    for gi, ((idx, inp), gv) in enumerate(zip(groups, regions.group_values(groups), strict=True)):
        Xg = Xa[:, idx][:, :, idx]
        Mg = AXBW[:, idx][:, :, idx]
        Mt = np.swapaxes(Mg, 1, 2)
        n = len(idx)
        if gv["decay"] is not None:
            al = gv["decay"] * (1 + _REGION_SHRINK) + _REGION_SHRINK
            cones.append((f"decay[{gi}]", -(_sym(Mg) + 2 * al * Xg)))
        if gv["radius"] is not None:
            r = gv["radius"] * (1 - _REGION_SHRINK)
            cones.append((f"disc[{gi}]", _blocks([[r * Xg, -Mg], [-Mt, r * Xg]])))
        if gv["damping"] is not None:
            zeta = min(gv["damping"] * (1 + _REGION_SHRINK), 1.0 - 1e-12)
            th = math.acos(zeta)
            s, c = math.sin(th), math.cos(th)
            sector = _blocks([[s * (Mg + Mt), c * (Mg - Mt)], [c * (Mt - Mg), s * (Mg + Mt)]])
            cones.append((f"sector[{gi}]", -sector))
        if regions.kmax is not None and regions.kmax_lmi:
            # ‖K_g‖₂ ≤ ‖W_g‖₂ ‖X_g⁻¹‖₂ ≤ kmax β / β with X_g ⪰ βI, ‖W_g‖₂ ≤ kmax β.
            bu = v.unit(v.beta[gi], n)
            cones.append((f"xbeta[{gi}]", Xg - bu))
            Wg = Wa[:, inp][:, :, idx]
            kb = regions.kmax * (1 - _REGION_SHRINK)
            bound = _blocks(
                [[kb * v.unit(v.beta[gi], len(inp)), Wg], [np.swapaxes(Wg, 1, 2), kb * bu]]
            )
            cones.append((f"kbound[{gi}]", bound))
    return cones


def solve_lmi(
    sigma: float, lam: float, structure: str = "axis", regions: Regions | None = None
) -> LMISolution:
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

    # Theorem II (eq31 via Schur complements), negated: G = −L − ε diag(I,0) ⪰ 0.
    sl = math.sqrt(lam)
    top = _sym(AXBW) + v.const(E @ E.T / lam)
    XC = np.einsum("kij,lj->kil", Xa, C)  # X Cᵀ
    XF = np.einsum("kij,lj->kil", Xa, F) * sl  # √λ X Fᵀ
    z = v.zeros
    L = _blocks(
        [
            [top, v.const(D), XC, XF],
            [v.const(D.T), -v.unit(v.mu, N_INPUTS), z(6, 4), z(6, 3)],
            [np.swapaxes(XC, 1, 2), z(4, 6), -v.const(np.eye(4)), z(4, 3)],
            [np.swapaxes(XF, 1, 2), z(3, 6), z(3, 4), -v.const(np.eye(3))],
        ]
    )
    margin = np.zeros((25, 25))
    margin[:12, :12] = _EPS_STATE * np.eye(12)
    cones = [("riccati", -L - v.const(margin))]
    cones += _region_cones(v, Xa, Wa, AXBW, groups, regions)

    rows_b, rows_A, specs = [], [], []
    for G in [piece for _, G0 in cones for piece in _split_blocks(G0)]:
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
        raise SynthesisError(
            f"Clarabel status {status} at λ = {float(lam)!r} (structure {structure!r})",
            status=status,
        )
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
                status="SolvedButXNotPositiveDefinite",
            )
        Wg = W[np.ix_(inp, idx)]
        K[np.ix_(inp, idx)] = np.linalg.solve(Xg, Wg.T).T
    return LMISolution(
        status=status,
        lam=float(lam),
        mu=float(sol.x[v.mu]),
        X=X,
        W=W,
        K=K,
        solve_time=elapsed,
        iterations=int(sol.iterations),
    )
