"""Gain synthesis (Theorem II, eq30/eq31), the package aerman.synthesis: the
plant and authority, the conic build, the certificate, the λ search, and
`aerman synth`.  The gains file and its exports: tests/test_gains.py.
Over 400 lines: the synthesis package is tested as one pipeline, stage by stage.

Run alone: ``pytest tests/test_synthesis.py`` (about 10 s).  The cvxpy
comparison runs when cvxpy is installed (test extra).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from scipy.signal import cont2discrete

import aerman
from aerman import synthesis as syn
from aerman.gains import load_gains
from conftest import PAPER_MODEL


@pytest.fixture(scope="module")
def default_gains(paper_model):
    return aerman.synthesize(paper_model)


def _eq30_by_hand(sigma):
    """eq30 typed in from the paper, block by block."""
    Z, I = np.zeros((3, 3)), np.eye(3)
    A = np.block([[Z, I, Z, Z], [Z, Z, Z, Z], [Z, Z, Z, I], [Z, Z, Z, Z]])
    B = np.block([[Z, Z], [I, Z], [Z, Z], [Z, I]])
    E = np.vstack([Z, I, Z, Z])
    C = np.zeros((4, 12))
    C[:3, :3] = I
    C[3, 8] = 1.0  # e_psi
    F = np.hstack([Z, Z, sigma * I, Z])
    return A, B, E, C, F


def _axis_pd(g):
    """(k_p, k_d) of each axis from a per-axis K."""
    out = []
    for idx, inp in syn.structure_groups("axis"):
        out.append((g.K[inp[0], idx[0]], g.K[inp[0], idx[1]]))
    return out


# ---- building blocks -----------------------------------------------------
def test_eq30_matrices_match_the_paper():
    """A, B, D = B, E, C (e_p and e_psi), F = [0 0 σI 0] against eq30 typed in by hand."""
    m = syn.eq30_matrices(7.5)
    A, B, E, C, F = _eq30_by_hand(7.5)
    for got, want in ((m.A, A), (m.B, B), (m.D, B), (m.E, E), (m.C, C), (m.F, F)):
        np.testing.assert_array_equal(got, want)


def test_svec_is_clarabels_scaled_upper_triangle():
    """svec stacks the upper triangle column by column with √2 off the diagonal,
    so <svec A, svec B> = tr(AB) (the isometry Clarabel's PSD cone assumes)."""
    r, c, scale = syn._svec_pattern(3)
    assert list(zip(r, c, strict=True)) == [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]
    rng = np.random.default_rng(1)
    P = rng.normal(size=(3, 3))
    Q = rng.normal(size=(3, 3))
    P, Q = P + P.T, Q + Q.T
    sp, sq = P[r, c] * scale, Q[r, c] * scale
    assert math.isclose(sp @ sq, np.trace(P @ Q), rel_tol=1e-12)


def test_yaw_authority_matches_the_closed_form(paper_model):
    """Yaw: raise the three + spinning rotors and lower the three − ones by the
    same thrust (roll, pitch and total thrust unchanged), so the authority is
    6 (c_τ/c_T) min(f_max − f_h, f_h − f_min) / I_zz."""
    r = paper_model.rotors
    f_min, f_max = r.thrust_coeff * r.min_speed**2, r.thrust_coeff * r.max_speed**2
    f_h = paper_model.mass_total * paper_model.gravity / 6
    want = 6 * r.torque_coeff / r.thrust_coeff * min(f_max - f_h, f_h - f_min)
    got = syn.actuator_authority(paper_model)["yaw"] * paper_model.uav_inertia[2, 2]
    assert math.isclose(got, want, rel_tol=1e-9)


def _R(phi, th, psi):
    cf, sf, ct, stt, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(th),
        np.sin(th),
        np.cos(psi),
        np.sin(psi),
    )
    Rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
    Ry = np.array([[ct, 0, stt], [0, 1, 0], [-stt, 0, ct]])
    Rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    return Rz @ Ry @ Rx


angle = st.floats(-math.pi, math.pi)


@given(st.tuples(angle, angle, angle), st.tuples(angle, angle, angle))
def test_k1_sqrt3_bounds_the_thrust_direction_error(phi_d, e):
    """‖(R_d − R) e3‖ ≤ √3 ‖e_Φ‖ for any attitudes (Z-Y-X), the bound behind
    the default σ = √3 k2 / m_s."""
    d = np.array(phi_d)
    x = d + np.array(e)
    h = (_R(*d) - _R(*x))[:, 2]
    assert np.linalg.norm(h) <= syn.K1_BOUND * np.linalg.norm(e) + 1e-12


def test_sigma_choices(paper_model):
    """'bound' = √3 k2/m_s and 'appendix' = √13 k2/m_s with k2 = 6 c_T ω_max²;
    the sampled 'hover' value lies below the bound; numbers pass through."""
    r = paper_model.rotors
    k2 = 6 * r.thrust_coeff * r.max_speed**2
    m_s = paper_model.mass_total
    assert math.isclose(syn.sigma_value(paper_model, "bound")[0], math.sqrt(3) * k2 / m_s)
    assert math.isclose(syn.sigma_value(paper_model, "appendix")[0], math.sqrt(13) * k2 / m_s)
    hover = syn.sigma_value(paper_model, "hover")[0]
    assert paper_model.gravity < hover < math.sqrt(3) * paper_model.gravity
    assert syn.sigma_value(paper_model, 4.5)[0] == 4.5


# ---- the independent H∞ norm ----------------------------------------------
def test_hinf_norm_of_a_resonance_matches_the_closed_form():
    """1/(s² + 2ζω s + ω²) peaks at 1/(2ζω²√(1−ζ²)); a sharp peak a coarse
    sweep would miss."""
    z, w = 0.01, 3.0
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    want = 1.0 / (2 * z * w * w * math.sqrt(1 - z * z))
    assert math.isclose(syn.hinf_norm(A, B, C), want, rel_tol=1e-8)


def test_hinf_norm_matches_a_brute_force_sweep():
    """Random stable 6-state, 2-input, 3-output system: a dense frequency sweep
    refined at its maximum is a lower bound within 1e-6 of the bisection."""
    rng = np.random.default_rng(7)
    A = rng.normal(size=(6, 6))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(6)
    B = rng.normal(size=(6, 2))
    C = rng.normal(size=(3, 6))

    def sv(w):
        return np.linalg.norm(C @ np.linalg.solve(1j * w * np.eye(6) - A, B), 2)

    ws = np.concatenate([[0.0], np.logspace(-3, 3, 6000)])
    vals = np.array([sv(w) for w in ws])
    k = int(np.argmax(vals))
    lo, hi = ws[max(k - 1, 0)], ws[min(k + 1, len(ws) - 1)]
    res = minimize_scalar(
        lambda w: -sv(w), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}
    )
    sweep = max(vals[k], -res.fun)
    got = syn.hinf_norm(A, B, C)
    assert sweep <= got * (1 + 1e-9)
    assert got <= sweep * (1 + 1e-6)


def test_hinf_norm_refuses_an_unstable_system():
    """A norm of an unstable system proves nothing: refused."""
    with pytest.raises(syn.SynthesisError, match="not Hurwitz"):
        syn.hinf_norm(np.array([[0.1]]), np.array([[1.0]]), np.array([[1.0]]))


# ---- the default design and its certificate ------------------------------
def test_default_design_is_certified(default_gains, paper_model):
    """The default design: K (6, 12) per axis with u = K x negative feedback;
    A+BK Hurwitz; the ZOH loop at 1 kHz Schur (scipy.signal.cont2discrete,
    not the module's own expm); the H∞ norm ≤ γ; eq31 ≤ 0 at P; the poles
    in the per-axis regions (roots of s² − k_d s − k_p)."""
    g = default_gains
    assert g.K.shape == (6, 12) and g.P.shape == (12, 12) and g.X.shape == (12, 12)
    A, B, E, C, F = _eq30_by_hand(g.sigma)
    Acl = A + B @ g.K
    assert np.max(np.linalg.eigvals(Acl).real) < 0
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(12), np.zeros((12, 6))), 1e-3, method="zoh")
    assert np.max(np.abs(np.linalg.eigvals(Ad + Bd @ g.K))) < 1
    assert g.hinf_norm <= g.gamma
    PB = g.P @ B
    PE = g.P @ E
    ric = (
        g.P @ Acl
        + Acl.T @ g.P
        + PB @ PB.T / g.gamma**2
        + PE @ PE.T / g.lam
        + C.T @ C
        + g.lam * F.T @ F
    )
    assert np.max(np.linalg.eigvalsh(0.5 * (ric + ric.T))) <= 0
    assert np.min(np.linalg.eigvalsh(g.P)) > 0
    np.testing.assert_allclose(g.P @ g.X, np.eye(12), atol=1e-8)
    c = g.constraints
    for (kp, kd), r, a in zip(_axis_pd(g), c["radius"], c["decay"], strict=True):
        assert kp < 0 and kd < 0  # negative feedback: e = actual − desired
        s = np.roots([1.0, -kd, -kp])
        assert np.max(np.abs(s)) <= r * (1 + 1e-6)
        assert np.max(s.real) <= -a * (1 - 1e-6)
        assert np.min(-s.real / np.abs(s)) >= c["damping"] * (1 - 1e-6)
    mask = np.zeros((6, 12), bool)
    for idx, inp in syn.structure_groups("axis"):
        mask[np.ix_(inp, idx)] = True
    assert not np.any(g.K[~mask])
    assert g.model_sha256 == paper_model.sha256 and g.model_name == paper_model.name
    assert c["solves"] <= 30


def test_lambda_search_finds_the_minimum(default_gains, paper_model):
    """γ(λ) has an interior minimum for the default design (its regions as
    narrowed by the margin search), and the search lands on it: 0.05 decade
    (five times the search tolerance) on either side the LMI still solves (a
    failed solve fails the test) and γ is larger, by 5.4 % below and 5.4 %
    above as measured; asserted ≥ 2 %.  0.3 decade below the solver no longer
    reports Solved (AlmostSolved here): the minimum lies close to the
    feasibility edge, which is why the step matters."""
    g = default_gains
    reg, _ = syn.resolve_regions(paper_model, scale=g.constraints["radius_scale"])
    for lam in (g.lam * 10**-0.05, g.lam * 10**0.05):
        other = syn.solve_lmi(g.sigma, lam, "axis", reg).gamma
        assert other >= g.gamma * 1.02, (lam, other, g.gamma)
    with pytest.raises(syn.SynthesisError, match=r"Infeasible|AlmostSolved"):
        syn.solve_lmi(g.sigma, g.lam * 10**-0.3, "axis", reg)


def test_lambda_search_reports_failed_solves():
    """search_lambda on a solver that fails everywhere raises and counts the
    failures by status; one feasible point is found and refined around."""

    def never(lam):
        raise syn.SynthesisError("no", status="PrimalInfeasible")

    with pytest.raises(syn.SynthesisError, match=r"infeasible for every λ.*PrimalInfeasible ×"):
        syn.search_lambda(never)
    calls = []

    def bowl(lam):  # feasible on [1e-2, 1e2] only, γ minimal at λ = 1
        calls.append(lam)
        t = math.log10(lam)
        if abs(t) > 2:
            raise syn.SynthesisError("no", status="PrimalInfeasible")
        return syn.LMISolution(
            "Solved",
            lam,
            (1 + t * t) ** 2,
            np.eye(12),
            np.zeros((6, 12)),
            np.zeros((6, 12)),
            0.0,
            0,
        )

    best, info = syn.search_lambda(bowl)
    assert abs(math.log10(best.lam)) <= syn.LAM_TOL_DECADES
    assert info["infeasible"] >= 1 and info["solves"] == len(set(calls))


def test_rotor_allocation_takes_the_cores_eq22_layout(paper_model):
    """The thrust/torque map of the authority LP is built from
    aerman._core.rotor_layout (one source for eq22); checked against the
    layout typed in here from the paper (rotors 1..6 at 90°, −90°, −30°,
    150°, 30°, −150°, spins −, +, −, +, +, −)."""
    d = paper_model.rotors.arm_length
    h = math.sqrt(3.0) / 2.0 * d
    x = [0.0, 0.0, h, -h, h, -h]
    y = [d, -d, -d / 2, d / 2, d / 2, -d / 2]
    s = np.array([-1.0, 1.0, -1.0, 1.0, 1.0, -1.0])
    r = paper_model.rotors
    want = np.vstack([np.ones(6), -np.array(y), x, s * r.torque_coeff / r.thrust_coeff])
    np.testing.assert_allclose(syn.rotor_allocation(paper_model), want, rtol=0, atol=1e-15)
    layout = aerman._core.rotor_layout(paper_model.core)
    np.testing.assert_array_equal(syn.rotor_allocation(paper_model)[2], layout[:, 0])


def test_geometry_comes_from_the_core(paper_model, monkeypatch):
    """One source for eq22 and for the Z-Y-X rotation: replacing
    aerman._core.rotor_layout and aerman._core.rotation_zyx changes what the
    synthesis computes (twice the arm moments; k1 = 0 for a constant R)."""
    from aerman.synthesis import plant

    real = syn.rotor_allocation(paper_model)
    layout = aerman._core.rotor_layout(paper_model.core)
    monkeypatch.setattr(aerman._core, "rotor_layout", lambda m: layout * [2.0, 2.0, 1.0])
    np.testing.assert_array_equal(syn.rotor_allocation(paper_model)[1:3], 2.0 * real[1:3])
    assert plant._tilt_limited_k1(samples=50) > 0.5
    monkeypatch.setattr(aerman._core, "rotation_zyx", lambda e: np.eye(3))
    assert plant._tilt_limited_k1(samples=50) == 0.0


def test_certify_fails_on_an_unstable_K(default_gains):
    """Positive feedback (the default K with its sign flipped) is not Hurwitz."""
    g = default_gains
    m = syn.eq30_matrices(g.sigma)
    with pytest.raises(syn.SynthesisError, match="hurwitz"):
        syn.check_hurwitz(m.A - m.B @ g.K)
    with pytest.raises(syn.SynthesisError, match="hurwitz"):
        syn.certify(-g.K, g.P, g.gamma, g.lam, g.sigma, 1000.0, "axis")


def test_certify_fails_on_a_K_that_is_not_schur_at_1khz(default_gains):
    """k_p = 4e6, k_d = 4e3 per axis: double poles at −2000, stable in
    continuous time, unstable when sampled and held at 1 kHz."""
    K = np.zeros((6, 12))
    for idx, inp in syn.structure_groups("axis"):
        K[inp[0], idx[0]], K[inp[0], idx[1]] = -4e6, -4e3
    m = syn.eq30_matrices(default_gains.sigma)
    assert syn.check_hurwitz(m.A + m.B @ K) < 0
    with pytest.raises(syn.SynthesisError, match="schur"):
        syn.check_schur(m.A, m.B, K, 1000.0)
    assert syn.check_schur(m.A, m.B, K, 1e5) < 1  # fine at 100 kHz
    with pytest.raises(syn.SynthesisError, match="schur"):
        syn.certify(K, default_gains.P, 1.0, default_gains.lam, default_gains.sigma, 1000.0)


def test_certify_fails_when_gamma_is_too_small_for_K(default_gains):
    """γ below the H∞ norm of the K: the H∞ check and eq31 both fail."""
    g = default_gains
    small = 0.5 * g.hinf_norm
    with pytest.raises(syn.SynthesisError, match="hinf"):
        syn.certify(g.K, g.P, small, g.lam, g.sigma, 1000.0, "axis")
    with pytest.raises(syn.SynthesisError, match="riccati"):
        syn.check_riccati(syn.eq30_matrices(g.sigma), g.K, g.P, small, g.lam)


def test_certify_fails_on_a_wrong_P(default_gains):
    """eq31 does not hold at P = I for the default K."""
    g = default_gains
    with pytest.raises(syn.SynthesisError, match="riccati"):
        syn.check_riccati(syn.eq30_matrices(g.sigma), g.K, np.eye(12), g.gamma, g.lam)


def test_certify_fails_outside_the_pole_regions(default_gains):
    """The default K checked against a disc smaller than its fastest pole."""
    g = default_gains
    tight = syn.Regions(radius=[0.5 * float(np.max(np.abs(g.poles)))] * 6)
    with pytest.raises(syn.SynthesisError, match="disc"):
        syn.certify(g.K, g.P, g.gamma, g.lam, g.sigma, 1000.0, "axis", tight)


def test_printed_problem_gives_huge_gains(paper_model):
    """The LMI as printed (no structure, no regions) has no minimum since D = B:
    the solver returns γ ≈ 0.004 with max |K| ~ 1e5 at λ = 1 (measured 0.0037
    and 1.2e5; docs/derivations.md#lmi), and at λ = 100 a K that is not Schur
    at 1 kHz, which synthesize refuses."""
    sigma = syn.sigma_value(paper_model)[0]
    raw = syn.solve_lmi(sigma, 1.0, "full", None)
    assert raw.gamma < 0.01
    assert np.max(np.abs(raw.K)) > 1e4
    with pytest.raises(syn.SynthesisError, match="schur"):
        aerman.synthesize(
            paper_model, structure="full", radius=None, decay=None, damping=None, lam=100.0
        )


def test_kmax_bounds_the_gains(paper_model):
    """kmax = 100 (axis structure, imposed through the discs) gives max |K| ≤ 100
    and a larger γ than the default."""
    g = aerman.synthesize(paper_model, kmax=100.0)
    assert g.max_abs_gain <= 100.0
    assert g.constraints["kmax_method"] == "radius"
    assert g.gamma > 0.07


def test_loop_structure_with_the_lmi_gain_bound(paper_model):
    """Outer/inner blocks with ‖K‖₂ ≤ 300 by the LMI bound at a fixed λ:
    certified, no position-attitude coupling in K, max |K| ≤ 300."""
    g = aerman.synthesize(paper_model, structure="loop", lam=0.004, kmax=300.0)
    assert g.constraints["kmax_method"] == "lmi"
    assert g.max_abs_gain <= 300.0
    assert not np.any(g.K[:3, 6:]) and not np.any(g.K[3:, :6])


@pytest.mark.parametrize(
    "options, field",
    [
        ({"decay": -1.0}, "decay"),
        ({"radius": 2.0, "decay": 3.0}, "radius"),
        ({"lam": 0.0}, "lam"),
        ({"lam": -1.0}, "lam"),
        ({"lam": float("nan")}, "lam"),
        ({"damping": 1.5}, "damping"),
        ({"structure": "diagonal"}, "structure"),
        ({"sigma": "large"}, "sigma"),
        ({"sigma": -1.0}, "sigma"),
        ({"loop_rate": 0.0}, "loop_rate"),
        ({"kmax": 0.0}, "kmax"),
        ({"radius": [1.0, 2.0]}, "radius"),
        ({"radius": "big"}, "radius"),
        ({"lam": 1e-5}, "PrimalInfeasible"),
    ],
)
def test_ill_posed_options_name_the_cause(paper_model, options, field):
    """Bad or infeasible options raise SynthesisError naming the option or status."""
    with pytest.raises(syn.SynthesisError, match=field):
        aerman.synthesize(paper_model, **options)


def test_infeasible_for_every_lambda_says_so(paper_model):
    """σ = 1e4 with every pole in |s| ≤ 1: no λ gives a solution."""
    with pytest.raises(syn.SynthesisError, match="infeasible for every λ"):
        aerman.synthesize(paper_model, sigma=1e4, radius=1.0)


def test_matches_cvxpy_on_one_lmi(paper_model):
    """The same LMI (axis structure, default regions, λ = 0.01) built by cvxpy
    from the matrix expressions gives the same optimal μ = γ²."""
    cp = pytest.importorskip("cvxpy")
    sigma = syn.sigma_value(paper_model)[0]
    reg, _ = syn.resolve_regions(paper_model)
    lam = 0.01
    mine = syn.solve_lmi(sigma, lam, "axis", reg)
    A, B, E, C, F = _eq30_by_hand(sigma)
    groups = syn.structure_groups("axis")
    X = cp.Variable((12, 12), symmetric=True)
    W = cp.Variable((6, 12))
    mu = cp.Variable()
    xmask = np.ones((12, 12))
    wmask = np.ones((6, 12))
    for idx, inp in groups:
        xmask[np.ix_(idx, idx)] = 0
        wmask[np.ix_(inp, idx)] = 0
    cons = [cp.multiply(xmask, X) == 0, cp.multiply(wmask, W) == 0]
    M = A @ X + B @ W
    Z = np.zeros
    L = cp.bmat(
        [
            [M + M.T + E @ E.T / lam, B, X @ C.T, math.sqrt(lam) * X @ F.T],
            [B.T, -mu * np.eye(6), Z((6, 4)), Z((6, 3))],
            [C @ X, Z((4, 6)), -np.eye(4), Z((4, 3))],
            [math.sqrt(lam) * F @ X, Z((3, 6)), Z((3, 4)), -np.eye(3)],
        ]
    )
    cons.append(0.5 * (L + L.T) << 0)
    for (idx, _inp), gv in zip(groups, reg.group_values(groups), strict=True):
        Xg = X[idx][:, idx]
        Mg = M[idx][:, idx]
        cons.append(Xg >> 1e-9 * np.eye(2))
        cons.append(Mg + Mg.T + 2 * gv["decay"] * Xg << 0)
        disc = cp.bmat([[-gv["radius"] * Xg, Mg], [Mg.T, -gv["radius"] * Xg]])
        cons.append(0.5 * (disc + disc.T) << 0)
        th = math.acos(gv["damping"])
        sec = cp.bmat(
            [
                [math.sin(th) * (Mg + Mg.T), math.cos(th) * (Mg - Mg.T)],
                [math.cos(th) * (Mg.T - Mg), math.sin(th) * (Mg + Mg.T)],
            ]
        )
        cons.append(0.5 * (sec + sec.T) << 0)
    prob = cp.Problem(cp.Minimize(mu), cons)
    prob.solve(solver=cp.CLARABEL)
    assert prob.status == "optimal"
    assert math.isclose(mine.mu, mu.value, rel_tol=1e-4)


# ---- CLI ------------------------------------------------------------------
def test_cli_synth_writes_the_files(tmp_path, capsys, paper_model):
    """`aerman synth` prints γ, λ, σ, max |K|, the poles and the solve time and
    writes a gains file that loads for the model, plus the header and Rust file."""
    from aerman.cli import main

    out, h, rs = tmp_path / "g.toml", tmp_path / "g.h", tmp_path / "g.rs"
    rc = main(["synth", str(PAPER_MODEL), "-o", str(out), "--header", str(h), "--rust", str(rs)])
    text = capsys.readouterr().out
    assert rc == 0
    for word in ("gamma", "lambda", "sigma", "max |K|", "max Re", "max |s|", "solve time"):
        assert word in text
    g = load_gains(out, paper_model)  # the exports are those of the certified file
    assert h.read_text() == g.to_c_header()
    assert rs.read_text() == g.to_rust()


def test_cli_synth_reports_bad_options(tmp_path, capsys):
    """An empty region (disc inside the decay half-plane) exits with status 2."""
    from aerman.cli import main

    rc = main(
        ["synth", str(PAPER_MODEL), "-o", str(tmp_path / "g.toml"), "--radius", "3", "--decay", "5"]
    )
    assert rc == 2
    assert "region is empty" in capsys.readouterr().err
    assert not (tmp_path / "g.toml").exists()


def test_cli_synth_prints_the_margins(tmp_path, capsys):
    """`aerman synth` prints the margins table, the rotor lag and the delay it
    was computed for and where each loop is broken; a time constant that
    cannot be met exits with status 2 naming the axis."""
    from aerman.cli import main

    out = tmp_path / "g.toml"
    assert main(["synth", str(PAPER_MODEL), "-o", str(out), "--tau", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "rotor lag tau = 50 ms (given tau_rotor), 1 step(s) of delay" in text
    assert "broken at the plant input of its axis, the other loops closed" in text
    assert "required: phase >= 45 deg, delay >= 10 ms" in text
    assert "| roll |" in text and "delay margin (ms)" in text
    rc = main(["synth", str(PAPER_MODEL), "-o", str(tmp_path / "h.toml"), "--tau", "0.5"])
    assert rc == 2
    assert "roll" in capsys.readouterr().err
    assert not (tmp_path / "h.toml").exists()
