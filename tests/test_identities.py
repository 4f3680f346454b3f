"""Identities the Rust core must satisfy, checked from first principles.

* ṙ_oc, r̈_oc, İ_man and L̇_man equal central finite differences of r_oc,
  ṙ_oc, I_man and L_man along a smooth joint trajectory q(t).
* I_man is symmetric positive semi-definite, its trace is Σ tr I_j + 2 Σ m_j |p_cj|²
  and its smallest eigenvalue is at least Σ λ_min(I_j).
* F_dis (eq20) is −m_s times the inertial acceleration of the system CoM
  relative to O, obtained by finite differences of R(t) r_oc(q(t)) while the
  UAV turns with a known ω(t), ω̇(t) about its fixed origin.
* The exact τ_dis is the moment about O the arm exerts on the UAV, obtained from
  the arm's angular momentum about the moving point O (see
  :func:`test_exact_tau_dis_is_rate_of_arm_angular_momentum`).

The quantity under test always comes from the Rust API; the numpy reference is
used only for the link orientations ^B R_j, which the API does not expose.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import aerman
from reference import E3, RefModel, euler_zyx, skew
from strategies import assert_close, model_dicts, scales, states


def expm_so3(v: np.ndarray) -> np.ndarray:
    """exp(Skew(v)) by Rodrigues' formula."""
    th = float(np.linalg.norm(v))
    k = skew(v)
    if th < 1e-8:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + np.sin(th) / th * k + (1.0 - np.cos(th)) / th**2 * k @ k


def d1(f, h: float):
    """4th-order central first derivative at 0."""
    return (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)


def d2(f, h: float):
    """4th-order central second derivative at 0."""
    return (-f(2 * h) + 16 * f(h) - 30 * f(0.0) + 16 * f(-h) - f(-2 * h)) / (12 * h * h)


class JointTrajectory:
    """q(t) = q0 + A sin(k t + φ), with its exact rates."""

    def __init__(self, q0, amp, freq, phase):
        self.q0, self.amp, self.freq, self.phase = map(np.asarray, (q0, amp, freq, phase))

    def q(self, t):
        return self.q0 + self.amp * np.sin(self.freq * t + self.phase)

    def qd(self, t):
        return self.amp * self.freq * np.cos(self.freq * t + self.phase)

    def qdd(self, t):
        return -self.amp * self.freq**2 * np.sin(self.freq * t + self.phase)

    @property
    def rate(self) -> float:
        return float(np.max(np.abs(self.freq))) + 1e-3


class Attitude:
    """R(t) = R0 exp(Skew(a) t²/2) exp(Skew(b) t).

    Its body rate (Rᵀ Ṙ = Skew(ω)) is ω(t) = exp(Skew(b) t)ᵀ a t + b, so at t = 0
    ω = b and ω̇ = a exactly.
    """

    def __init__(self, r0, a, b):
        self.r0, self.a, self.b = np.asarray(r0), np.asarray(a), np.asarray(b)

    def R(self, t):
        return self.r0 @ expm_so3(self.a * t * t / 2) @ expm_so3(self.b * t)

    def omega(self, t):
        return expm_so3(self.b * t).T @ self.a * t + self.b


@st.composite
def cases(draw, max_links: int = aerman.MAX_LINKS):
    data = draw(model_dicts(1, max_links))
    n = len(data["arm"]["links"])
    s = draw(states(n))
    f = lambda lo, hi: np.array(draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n)))  # noqa: E731
    traj = JointTrajectory(s.q, f(-1.5, 1.5), f(0.2, 4.0), f(-np.pi, np.pi))
    return data, s, traj


def _model(data):
    return aerman.Model(data, source="<hypothesis>")


@given(cases())
def test_rates_match_finite_differences(case):
    """ṙ_oc, r̈_oc (eq15, docs/derivations.md#eq17), İ_man (eq17 corrected) and L̇_man equal 4th-order
    central differences of r_oc, ṙ_oc, I_man and L_man along q(t)."""
    data, s, tr = case
    model = _model(data)
    sc = scales(data, s)
    h = 2e-3 / tr.rate
    p = lambda t: model.inertia_params(tr.q(t), tr.qd(t))  # noqa: E731
    now = model.inertia_params(tr.q(0.0), tr.qd(0.0), tr.qdd(0.0))
    rtol = 1e-7
    assert_close(now.r_oc_dot, d1(lambda t: p(t).r_oc, h), sc["velocity"], rtol, "r_oc_dot")
    assert_close(
        now.r_oc_ddot, d1(lambda t: p(t).r_oc_dot, h), sc["acceleration"], rtol, "r_oc_ddot"
    )
    assert_close(now.I_man_dot, d1(lambda t: p(t).I_man, h), sc["inertia_dot"], rtol, "I_man_dot")
    assert_close(now.L_man_dot, d1(lambda t: p(t).L_man, h), sc["momentum_dot"], rtol, "L_man_dot")


@given(cases())
def test_link_velocities_match_finite_differences(case):
    """J_vj q̇ (eq14) equals the finite-difference velocity of the link CoMs."""
    data, s, tr = case
    model = _model(data)
    sc = scales(data, s)
    h = 2e-3 / tr.rate
    v = np.einsum("jrk,k->jr", model.com_jacobians(tr.q(0.0))[:, :3], tr.qd(0.0))
    fd = d1(lambda t: model.link_coms(tr.q(t)), h)
    assert_close(v, fd, sc["velocity"], 1e-7, "v_cj")


@given(cases())
def test_I_man_symmetric_psd(case):
    """I_man (eq16) is symmetric PSD; tr I_man = Σ tr I_j + 2 Σ m_j |p_cj|²; and
    λ_min(I_man) ≥ Σ λ_min(I_j) (the point-mass part is PSD)."""
    data, s, _ = case
    model = _model(data)
    links = data["arm"]["links"]
    im = model.inertia_params(s.q, s.qd).I_man
    norm = float(np.linalg.norm(im))
    assert np.abs(im - im.T).max() <= 1e-14 * norm
    eig = np.linalg.eigvalsh(0.5 * (im + im.T))
    assert eig.min() >= -1e-13 * norm
    lam_links = sum(float(np.linalg.eigvalsh(np.array(lk["inertia"])).min()) for lk in links)
    assert eig.min() >= lam_links * (1 - 1e-9) - 1e-13 * norm
    coms = model.link_coms(s.q)
    trace = sum(
        np.trace(lk["inertia"]) + 2 * lk["mass"] * coms[j] @ coms[j] for j, lk in enumerate(links)
    )
    assert abs(np.trace(im) - trace) <= 1e-12 * trace


@given(cases(), st.booleans())
def test_F_dis_is_minus_ms_times_com_acceleration(case, exact):
    """eq20 is exact: F_dis = −m_s d²/dt² (R(t) ^B r_oc(q(t))) with the UAV's origin O
    fixed in Σ_I, where the system CoM relative to O is R Σ m_j p_cj / m_s
    (the UAV's own mass sits at O). Both forms of τ share the same F_dis."""
    data, s, tr = case
    model = _model(data)
    sc = scales(data, s)
    att = Attitude(euler_zyx(s.euler), s.body_rate_dot, s.body_rate)
    masses = np.array([lk["mass"] for lk in data["arm"]["links"]])
    ms = model.mass_total

    def com(t):
        return att.R(t) @ (masses @ model.link_coms(tr.q(t))) / ms

    h = 2e-3 / (tr.rate + float(np.abs(s.body_rate).sum()) + 1.0)
    want = -ms * d2(com, h)
    f, _ = model.disturbance(
        tr.q(0.0),
        tr.qd(0.0),
        tr.qdd(0.0),
        s.euler,
        s.body_rate,
        s.body_rate_dot,
        s.v_dot,
        exact=exact,
    )
    assert_close(f, want, sc["force"], 1e-6, "F_dis")


@given(cases())
def test_exact_tau_dis_is_rate_of_arm_angular_momentum(case):
    """Exact τ_dis = moment about O of the arm on the UAV, in Σ_B.

    With ρ_j = R p_cj the link CoMs relative to O in Σ_I, the arm's angular
    momentum about the moving point O, from velocities relative to O, is
    ``H = Σ_j m_j ρ_j × ρ̇_j + Q_j I_j Q_jᵀ Ω_j`` (Q_j = R ^B R_j, Ω_j = R (ω + ω_j)).
    In the frame translating with O the arm feels gravity m_j g e3, the
    pseudo-force −m_j v̇_b and the UAV's wrench; so the moment of the UAV on the arm
    about O is ``Ḣ − Σ_j ρ_j × m_j (g e3 − v̇_b)``, and by action and reaction

        ``τ_dis = Rᵀ (Σ_j m_j ρ_j × (g e3 − v̇_b) − Ḣ)``.

    Ḣ comes from a 4th-order central difference in time, along q(t) and an
    attitude with ω(0) = ω_b, ω̇(0) = ω̇_b. The UAV's inertia does not enter.
    """
    data, s, tr = case
    model = _model(data)
    ref = RefModel.from_dict(data)
    sc = scales(data, s)
    att = Attitude(euler_zyx(s.euler), s.body_rate_dot, s.body_rate)
    links = data["arm"]["links"]
    masses = np.array([lk["mass"] for lk in links])
    inertias = [np.array(lk["inertia"]) for lk in links]

    def momentum(t):
        q, qd = tr.q(t), tr.qd(t)
        r, w = att.R(t), att.omega(t)
        p = model.link_coms(q)
        jqd = np.einsum("jrk,k->jr", model.com_jacobians(q), qd)
        rot = [fr[:3, :3] for fr in ref.frames(q)[1:]]
        h = np.zeros(3)
        for j in range(len(links)):
            rho = r @ p[j]
            rho_dot = r @ (np.cross(w, p[j]) + jqd[j, :3])
            qj = r @ rot[j]
            big_omega = r @ (w + jqd[j, 3:])
            h += masses[j] * np.cross(rho, rho_dot) + qj @ inertias[j] @ qj.T @ big_omega
        return h

    hstep = 2e-3 / (tr.rate + float(np.abs(s.body_rate).sum()) + 1.0)
    r0 = att.R(0.0)
    p0 = model.link_coms(tr.q(0.0))
    g = model.gravity * E3
    gravity_and_frame = sum(
        masses[j] * np.cross(r0 @ p0[j], g - s.v_dot) for j in range(len(links))
    )
    want = r0.T @ (gravity_and_frame - d1(momentum, hstep))
    _, tau = model.disturbance(
        tr.q(0.0),
        tr.qd(0.0),
        tr.qdd(0.0),
        s.euler,
        s.body_rate,
        s.body_rate_dot,
        s.v_dot,
        exact=True,
    )
    assert_close(tau, want, sc["torque"], 1e-6, "tau_dis exact")


@given(cases(max_links=1))
def test_eq9_is_exact_for_a_single_point_mass_link(case):
    """For one link whose inertia about its CoM is negligible, eq9's
    L_man ≈ (m_s²/m_man) r_oc × ṙ_oc is exact, so both τ_dis forms agree."""
    data, s, _ = case
    data["arm"]["links"][0]["inertia"] = (1e-12 * np.eye(3)).tolist()
    model = _model(data)
    sc = scales(data, s)
    _, t_approx = model.disturbance(*s.args(), exact=False)
    _, t_exact = model.disturbance(*s.args(), exact=True)
    assert_close(t_approx, t_exact, sc["torque"], 1e-9, "tau approx vs exact")
