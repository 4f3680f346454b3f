"""Payload identification and the payload model (docs/derivations.md#payload):
``Model.with_payload`` and ``Controller.set_payload`` against a model file
edited by hand, and ``PayloadEstimator`` on synthetic flights computed from
the core's exact model."""

from __future__ import annotations

import copy
import math

import numpy as np
import numpy.typing as npt
import pytest

import aerman
from aerman import Model

Mat = npt.NDArray[np.float64]
DT = 1e-3


def file_with_payload(model: Model, mass: float, com: Mat, link: int) -> Model:
    """The model file with the point mass added to link ``link`` (1-based) by
    hand (numpy): mass, CoM and parallel-axis inertia."""
    data = copy.deepcopy(model.to_dict())
    row = data["arm"]["links"][link - 1]
    m0, c0, i0 = row["mass"], np.array(row["com"]), np.array(row["inertia"])
    m = m0 + mass
    c = (m0 * c0 + mass * np.asarray(com)) / m

    def pa(d: Mat) -> Mat:
        return float(d @ d) * np.eye(3) - np.outer(d, d)

    inertia = i0 + m0 * pa(c0 - c) + mass * pa(np.asarray(com) - c)
    row.update(mass=m, com=c.tolist(), inertia=inertia.tolist())
    return Model(data)


def states(n: int, seed: int = 3) -> list[tuple[Mat, Mat, Mat]]:
    rng = np.random.default_rng(seed)
    return [
        (rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)) for _ in range(10)
    ]


def assert_same_inertia(a: aerman.InertiaParams, b: aerman.InertiaParams) -> None:
    # Measured: equal bit for bit (the core and numpy fold alike); the bar is 1e-12.
    for name in ("r_oc", "r_oc_dot", "r_oc_ddot", "I_man", "I_man_dot", "L_man", "L_man_dot"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("mass", "com", "link"),
    [(0.1, [0.05, 0, 0], None), (0.3, [0.04, -0.02, 0.01], 2), (0.2, [0.03, 0.02, 0], 1)],
)
def test_with_payload_and_set_payload_equal_the_edited_file(
    paper_model: Model, mass: float, com: list[float], link: int | None
) -> None:
    j = paper_model.n_links if link is None else link
    want = file_with_payload(paper_model, mass, np.array(com), j)
    heavy = paper_model.with_payload(mass, com, link)
    assert heavy.mass_total == pytest.approx(paper_model.mass_total + mass, abs=1e-14)
    gains = np.zeros((6, 12))
    ctrl = aerman.Controller(paper_model, gains)
    ctrl.set_payload(mass, com, link)
    assert ctrl.payload is not None and ctrl.payload[2] == j
    for q, qd, qdd in states(paper_model.n_links):
        ref = want.inertia_params(q, qd, qdd)
        assert_same_inertia(heavy.inertia_params(q, qd, qdd), ref)
        assert_same_inertia(ctrl.model.inertia_params(q, qd, qdd), ref)
    ctrl.set_payload(0.0, com)
    assert ctrl.payload is None
    q, qd, qdd = states(paper_model.n_links)[0]
    assert_same_inertia(
        ctrl.model.inertia_params(q, qd, qdd), paper_model.inertia_params(q, qd, qdd)
    )


def test_refused_payloads_and_options(paper_model: Model) -> None:
    with pytest.raises(aerman.ModelError, match="mass"):
        paper_model.with_payload(-0.1, [0, 0, 0])
    with pytest.raises(aerman.ModelError, match=r"arm\.links"):
        paper_model.with_payload(0.1, [0, 0, 0], link=3)
    with pytest.raises(ValueError, match="com"):
        paper_model.with_payload(0.1, [0, 0])
    with pytest.raises(ValueError, match="link"):
        aerman.PayloadEstimator(paper_model, link=3)
    with pytest.raises(ValueError, match=r"payload\.window"):
        aerman.PayloadEstimator(paper_model, window=0.0)
    with pytest.raises(ValueError, match="dt"):
        aerman.PayloadEstimator(paper_model, dt=0.0)


def flight(truth: Model, steps: int, arm: bool = True) -> list[dict[str, Mat]]:
    """A synthetic flight of ``truth`` computed from the core's exact model:
    body rates and joints move as sinusoids, the thrust holds hover, and the
    specific force and rotor speeds are those ``truth`` needs."""
    n = truth.n_links
    ms, g, ib = truth.mass_total, truth.gravity, truth.uav_inertia
    thrust = ms * g
    aw, ww = np.array([0.3, 0.25, 0.1]), np.array([1.3, 1.7, 0.9])
    j = np.arange(n)
    amp, om, q0 = (0.8 if arm else 0.0), 1.1 + 0.4 * j, -0.5 + 0.3 * j
    out = []
    for k in range(steps):
        t = k * DT
        w = aw * np.array([np.sin(ww[0] * t), np.cos(ww[1] * t), np.sin(ww[2] * t)])
        wd = aw * ww * np.array([np.cos(ww[0] * t), -np.sin(ww[1] * t), np.cos(ww[2] * t)])
        q = q0 + amp * np.sin(om * t)
        qd = amp * om * np.cos(om * t)
        qdd = -amp * om * om * np.sin(om * t)
        euler = np.array([0.05 * np.sin(0.7 * t), -0.04, 0.3])
        rot = aerman._core.rotation_zyx(euler)
        f_dis, _ = truth.disturbance(q, qd, qdd, euler, w, wd, np.zeros(3))
        f = (np.array([0.0, 0.0, -thrust]) + rot.T @ f_dis) / ms
        v_dot = rot @ f + np.array([0.0, 0.0, g])
        _, tau_dis = truth.disturbance(q, qd, qdd, euler, w, wd, v_dot)
        tau = ib @ wd + np.cross(w, ib @ w) - tau_dis
        speeds, deficit = aerman.allocate(truth, thrust, tau)
        assert deficit["rotors_at_limit"] == 0
        out.append(
            {
                "position": np.zeros(3),
                "velocity": np.zeros(3),
                "euler": euler,
                "body_rate": w,
                "q": q,
                "qd": qd,
                "qdd": qdd,
                "specific_force": f,
                "rotor_speeds": speeds,
            }
        )
    return out


def run(model: Model, data: list[dict[str, Mat]]) -> list[aerman.PayloadEstimate]:
    est = aerman.PayloadEstimator(model, dt=DT)
    return [est.update(**d) for d in data]


def test_payload_is_identified_on_exact_data(paper_model: Model) -> None:
    mass, com = 0.3, np.array([0.04, -0.02, 0.01])
    truth = paper_model.with_payload(mass, com)
    history = run(paper_model, flight(truth, 6000))
    e = history[-1]
    # The bars (2 %, 2 mm); the core's own test measures 1e-5 kg, 4e-5 m.
    assert abs(e.mass - mass) < 0.02 * mass
    assert np.linalg.norm(e.com - com) < 2e-3
    assert e.converged and e.applied and e.status_flags == []
    assert e.covariance.shape == (4, 4) and np.allclose(e.covariance, e.covariance.T)
    assert e.theta == pytest.approx([mass, *(mass * com)], abs=2e-3)
    assert history[0].status_flags == ["priming"]


def test_no_payload_mass_stays_at_zero(paper_model: Model) -> None:
    history = run(paper_model, flight(paper_model, 3000))
    assert max(abs(e.mass) for e in history) < 0.01


def test_bad_update_leaves_the_estimate_unchanged(paper_model: Model) -> None:
    truth = paper_model.with_payload(0.2, [0.03, 0.0, 0.0])
    data = flight(truth, 300)
    est = aerman.PayloadEstimator(paper_model, dt=DT)
    for d in data:
        good = est.update(**d)
    for key, value, flag in [
        ("body_rate", np.array([np.nan, 0.0, 0.0]), "input_rejected"),
        ("euler", np.array([0.0, np.pi / 2, 0.0]), "gimbal_lock"),
        ("specific_force", np.array([0.0, np.inf, 0.0]), "input_rejected"),
    ]:
        bad = est.update(**(data[-1] | {key: value}))
        assert flag in bad.status_flags and not bad.applied
        assert bad.error is not None
        np.testing.assert_array_equal(bad.theta, good.theta)
        np.testing.assert_array_equal(bad.covariance, good.covariance)
    np.testing.assert_array_equal(est.estimate.theta, good.theta)


def test_controller_identifies_the_payload_of_a_synthetic_flight(paper_model: Model) -> None:
    """``identify_payload=True`` on the measurements of an exact flight of the
    model with the payload (the commands are not fed back): the controller
    applies the identified payload. Measured: 0.004 % and 0.023 mm (ω̇ and q̈
    differenced from the measurement, the filtered regression); the issue's bars
    2 % and 3 mm, and tight ones 0.1 % and 0.1 mm (25x, 4x)."""
    mass, com = 0.3, np.array([0.04, -0.02, 0.01])
    data = flight(paper_model.with_payload(mass, com), 6000)
    ctrl = aerman.Controller(paper_model, np.zeros((6, 12)), identify_payload=True)
    for d in data:
        ctrl.step(
            d["position"],
            d["velocity"],
            d["euler"],
            d["body_rate"],
            d["q"],
            d["qd"],
            np.zeros(3),
            0.3,
            qdd=d["qdd"],
            specific_force=d["specific_force"],
            rotor_speeds=d["rotor_speeds"],
        )
        assert "payload_rejected" not in ctrl.status_flags
    assert ctrl.payload is not None
    m, c, link = ctrl.payload
    e = ctrl.payload_estimate
    assert link == paper_model.n_links and e.converged
    assert abs(m - mass) < 0.02 * mass
    assert np.linalg.norm(c - com) < 3e-3
    assert abs(m - mass) < 1e-3 * mass
    assert np.linalg.norm(c - com) < 1e-4


def test_controller_payload_options(paper_model: Model) -> None:
    gains = np.zeros((6, 12))
    aerman.Controller(
        paper_model, gains, identify_payload=True, payload={"window": 3.0, "use_moment": False}
    )
    with pytest.raises(ValueError, match=r"payload\.mass_rate"):
        aerman.Controller(paper_model, gains, payload={"mass_rate": 0.0})
    for key in ("regression_tau", "baseline_time"):
        aerman.Controller(paper_model, gains, payload={key: 0.0})
        with pytest.raises(ValueError, match=rf"payload\.{key}"):
            aerman.Controller(paper_model, gains, payload={key: -1.0})
    with pytest.raises(ValueError, match=r"payload\.baseline_time"):
        aerman.PayloadEstimator(paper_model, baseline_time=math.nan)
    with pytest.raises(TypeError, match="unknown payload option"):
        aerman.Controller(paper_model, gains, payload={"bogus": 1.0})
    with pytest.raises(ValueError, match="link"):
        aerman.Controller(paper_model, gains, identify_payload=True, payload_link=3)
    with pytest.raises(ValueError, match="link"):
        aerman.Controller(paper_model, gains, payload_link=0)
    with pytest.raises(aerman.ModelError, match="mass"):
        aerman.Controller(paper_model, gains).set_payload(float("nan"), [0, 0, 0])


def test_with_payload_adds_a_point_mass_wrench(paper_model: Model) -> None:
    """Independent of the core's regressor: the rotor wrench of the
    ``with_payload`` model minus the nominal one equals that of a point mass
    ``m_p`` at ``r_p(t)``, ``ΔF = m_p (f + A(r_p))``, ``ΔM = r_p × ΔF`` with
    ``A(r) = ω×(ω×r) + ω̇×r + 2ω×ṙ + r̈`` (docs/derivations.md#payload), its
    path ``r_p(q(t))`` read from a model whose link CoM is the payload's and
    differentiated by central differences. Measured ≤ 2e-9 relative (the
    differences' error); bar 1e-8."""
    mass, com = 0.25, np.array([0.03, -0.04, 0.02])
    heavy = paper_model.with_payload(mass, com)
    data = copy.deepcopy(paper_model.to_dict())
    data["arm"]["links"][-1]["com"] = com.tolist()
    marker = Model(data)  # its last link's CoM is the payload's point
    n = paper_model.n_links
    rng = np.random.default_rng(11)
    ib = paper_model.uav_inertia

    def wrench(m: Model, q: Mat, qd: Mat, qdd: Mat, e: Mat, w: Mat, wd: Mat, f: Mat) -> Mat:
        rot = aerman._core.rotation_zyx(e)
        v_dot = rot @ f + np.array([0.0, 0.0, m.gravity])
        f_dis, tau_dis = m.disturbance(q, qd, qdd, e, w, wd, v_dot)
        return np.concatenate(
            [m.mass_total * f - rot.T @ f_dis, ib @ wd + np.cross(w, ib @ w) - tau_dis]
        )

    for _ in range(5):
        q0, a, om = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(0.5, 2, n)
        t, h = 0.3, 1e-4
        q = q0 + a * np.sin(om * t)
        qd = a * om * np.cos(om * t)
        qdd = -a * om * om * np.sin(om * t)
        r = [marker.link_coms(q0 + a * np.sin(om * s))[-1] for s in (t - h, t, t + h)]
        rp, rd, rdd = r[1], (r[2] - r[0]) / (2 * h), (r[2] - 2 * r[1] + r[0]) / h**2
        e, w, wd = rng.uniform(-0.5, 0.5, 3), rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
        f = rng.uniform(-3, 3, 3) + np.array([0.0, 0.0, -9.81])
        acc = np.cross(w, np.cross(w, rp)) + np.cross(wd, rp) + 2 * np.cross(w, rd) + rdd
        d_force = mass * (f + acc)
        want = np.concatenate([d_force, np.cross(rp, d_force)])
        got = wrench(heavy, q, qd, qdd, e, w, wd, f) - wrench(paper_model, q, qd, qdd, e, w, wd, f)
        assert np.linalg.norm(got - want) < 1e-8 * np.linalg.norm(want)
