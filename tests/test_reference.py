"""The Rust core (through ``aerman.Model``) against the independent numpy reference.

Every quantity of eq14-eq21 is compared to ``tests/reference.py`` to 1e-9
relative (‖a − b‖ ≤ 1e-9 (‖b‖ + floor), the floor being the quantity's natural
magnitude, see ``strategies.scales``) over random arms of 1..MAX_LINKS links
with random DH rows, masses, CoMs, full inertia tensors and base poses, and
random joint and body states. The last tests check the reference itself
against the printed eq18 and against finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import aerman
from reference import RefModel, euler_zyx
from strategies import assert_close, models_and_states, scales

RTOL = 1e-9


def _build(data):
    return aerman.Model(data, source="<hypothesis>"), RefModel.from_dict(data)


@given(models_and_states())
def test_mass_properties(case):
    """n_links, m_man and m_s equal the sums of the dict's masses."""
    data, _ = case
    model, ref = _build(data)
    assert model.n_links == ref.n
    assert model.mass_arm == pytest.approx(ref.mass_arm, rel=1e-15)
    assert model.mass_total == pytest.approx(ref.mass_total, rel=1e-15)
    assert model.mass_uav == data["uav"]["mass"]


@given(models_and_states())
def test_link_coms_match_reference(case):
    """^B p_cj = ^B o_j + ^B R_j ^j p_cj (eq14 corrected) against the reference FK."""
    data, s = case
    model, ref = _build(data)
    sc = scales(data, s)
    got = model.link_coms(s.q)
    assert got.shape == (ref.n, 3)
    assert_close(got, ref.state(s.q, s.qd).coms, sc["position"], RTOL, "link_coms")


@given(models_and_states())
def test_com_jacobians_match_reference(case):
    """eq14 ^B J_cj (n, 6, n), linear rows then angular, against the reference."""
    data, s = case
    model, ref = _build(data)
    sc = scales(data, s)
    got = model.com_jacobians(s.q)
    assert got.shape == (ref.n, 6, ref.n)
    expected = ref.state(s.q, s.qd).jacobians
    for j in range(ref.n):
        assert_close(got[j, :3], expected[j, :3], sc["position"], RTOL, f"J_v{j + 1}")
        assert_close(got[j, 3:], expected[j, 3:], 1.0, RTOL, f"J_w{j + 1}")


@given(models_and_states())
def test_inertia_params_match_reference(case):
    """eq15-eq17 and the exact L_man, L̇_man against the reference (with q̈)."""
    data, s = case
    model, ref = _build(data)
    sc = scales(data, s)
    p = model.inertia_params(s.q, s.qd, s.qdd)
    r = ref.state(s.q, s.qd, s.qdd)
    assert_close(p.r_oc, r.r_oc, sc["position"], RTOL, "r_oc")
    assert_close(p.r_oc_dot, r.r_oc_dot, sc["velocity"], RTOL, "r_oc_dot")
    assert_close(p.r_oc_ddot, r.r_oc_ddot, sc["acceleration"], RTOL, "r_oc_ddot")
    assert_close(p.I_man, r.I_man, sc["inertia"], RTOL, "I_man")
    assert_close(p.I_man_dot, r.I_man_dot, sc["inertia_dot"], RTOL, "I_man_dot")
    assert_close(p.L_man, r.L_man, sc["momentum"], RTOL, "L_man")
    assert_close(p.L_man_dot, r.L_man_dot, sc["momentum_dot"], RTOL, "L_man_dot")


@given(models_and_states(max_links=3))
def test_inertia_params_without_qdd(case):
    """Without q̈, r̈_oc and L̇_man are None and the rest is unchanged."""
    data, s = case
    model, ref = _build(data)
    sc = scales(data, s)
    p = model.inertia_params(s.q, s.qd)
    assert p.r_oc_ddot is None
    assert p.L_man_dot is None
    r = ref.state(s.q, s.qd)
    assert_close(p.r_oc, r.r_oc, sc["position"], RTOL, "r_oc")
    assert_close(p.r_oc_dot, r.r_oc_dot, sc["velocity"], RTOL, "r_oc_dot")
    assert_close(p.I_man, r.I_man, sc["inertia"], RTOL, "I_man")
    assert_close(p.I_man_dot, r.I_man_dot, sc["inertia_dot"], RTOL, "I_man_dot")
    assert_close(p.L_man, r.L_man, sc["momentum"], RTOL, "L_man")


@given(models_and_states(), st.booleans())
def test_disturbance_matches_reference(case, exact):
    """eq20 F_dis (NED) and τ_dis (Σ_B), eq21 via eq9 or exact, against the reference."""
    data, s = case
    model, ref = _build(data)
    sc = scales(data, s)
    f, tau = model.disturbance(*s.args(), exact=exact)
    f_ref, tau_ref = ref.disturbance(*s.args(), exact=exact)
    assert f.shape == (3,) and tau.shape == (3,)
    assert_close(f, f_ref, sc["force"], RTOL, "F_dis")
    assert_close(tau, tau_ref, sc["torque"], RTOL, f"tau_dis (exact={exact})")


@given(models_and_states())
def test_disturbance_default_is_exact(case):
    """``exact`` defaults to True: the default call equals the exact form."""
    data, s = case
    model, _ = _build(data)
    f0, t0 = model.disturbance(*s.args())
    f1, t1 = model.disturbance(*s.args(), exact=True)
    np.testing.assert_array_equal(f0, f1)
    np.testing.assert_array_equal(t0, t1)


def test_paper_model_matches_reference(paper_model):
    """The shipped paper platform at a fixed state, through load_model."""
    import tomllib

    from conftest import PAPER_MODEL

    ref = RefModel.from_dict(tomllib.loads(PAPER_MODEL.read_text()))
    q, qd, qdd = [0.4, -0.7], [1.1, -0.6], [2.0, 3.0]
    args = (q, qd, qdd, [0.1, -0.2, 0.3], [0.2, -0.1, 0.4], [1.0, -2.0, 0.5], [0.3, 0.2, -1.0])
    p = paper_model.inertia_params(q, qd, qdd)
    r = ref.state(q, qd, qdd)
    for name in ("r_oc", "r_oc_dot", "r_oc_ddot", "I_man", "I_man_dot", "L_man", "L_man_dot"):
        np.testing.assert_allclose(
            getattr(p, name), getattr(r, name), rtol=1e-12, atol=1e-15, err_msg=name
        )
    for exact in (False, True):
        got = paper_model.disturbance(*args, exact=exact)
        want = ref.disturbance(*args, exact=exact)
        np.testing.assert_allclose(got[0], want[0], rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(got[1], want[1], rtol=1e-12, atol=1e-13)


# ---------------------------------------------------------------------------
# the reference itself
# ---------------------------------------------------------------------------
@given(st.tuples(*[st.floats(-math.pi, math.pi)] * 3))
def test_reference_euler_is_eq18(e):
    """The reference's Rz(ψ)Ry(θ)Rx(φ) equals the matrix printed as eq18."""
    phi, th, psi = e
    c, s = math.cos, math.sin
    printed = np.array(
        [
            [
                c(th) * c(psi),
                s(phi) * s(th) * c(psi) - c(phi) * s(psi),
                c(phi) * s(th) * c(psi) + s(phi) * s(psi),
            ],
            [
                c(th) * s(psi),
                s(phi) * s(th) * s(psi) + c(phi) * c(psi),
                c(phi) * s(th) * s(psi) - s(phi) * c(psi),
            ],
            [-s(th), s(phi) * c(th), c(phi) * c(th)],
        ]
    )
    np.testing.assert_allclose(euler_zyx(e), printed, atol=1e-15)


@given(models_and_states(max_links=4))
def test_reference_jdot_matches_finite_difference(case):
    """The reference's analytic J̇ q̇ equals a 4th-order central difference of J along q + t q̇."""
    data, s = case
    ref = RefModel.from_dict(data)
    sc = scales(data, s)
    h = 1e-3
    jac = lambda t: ref.state(s.q + t * s.qd, s.qd).jacobians  # noqa: E731
    jdot = (-jac(2 * h) + 8 * jac(h) - 8 * jac(-h) + jac(-2 * h)) / (12 * h)
    fd = np.einsum("jrk,k->jr", jdot, s.qd)
    an = ref.state(s.q, s.qd).jdot_qd
    assert_close(an[:, :3], fd[:, :3], sc["acceleration"], 1e-8, "Jdot_v qd")
    assert_close(an[:, 3:], fd[:, 3:], float(np.abs(s.qd).sum()) ** 2 + 1e-3, 1e-8, "Jdot_w qd")
