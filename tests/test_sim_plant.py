"""The MuJoCo plant: the disturbance "measured" from MuJoCo's own
accelerations against ``Model.disturbance(exact=True)``, the mount sensor
moved to O, the servo, references, rotor clipping, sensors and delay."""

from __future__ import annotations

import numpy as np
import pytest

from aerman.sim import (
    Delay,
    HoverController,
    Plant,
    SensorNoise,
    allocate,
    euler_zyx,
    hover_rotor_speeds,
    rotation_zyx,
    rotor_wrench,
)
from aerman.trajectories import experiment1, random_multisine
from sim_support import (
    MODELS,
    _random_model,
    model_for,
)


@pytest.fixture(scope="module", params=MODELS)
def any_model(request, paper_model):
    return model_for(request.param, paper_model)


# ---------------------------------------------------------------------------
# the plant's "measured" disturbance against the core model
# ---------------------------------------------------------------------------
def _moving_plant(model, integrator="euler", substeps=1, seed=4):
    traj = random_multisine(duration=5.0, n_joints=model.n_links, seed=seed, ramp=0.0)
    plant = Plant(model, integrator=integrator, substeps=substeps)
    plant.reset(
        position=(0.1, -0.2, -1.0),
        euler=(0.2, -0.15, 1.0),
        velocity=(1.0, 0.2, -0.5),
        body_rate=(0.5, -0.4, 0.8),
        reference=traj,
    )
    u = hover_rotor_speeds(model) * np.array([1.03, 0.97, 1.0, 1.02, 0.98, 1.01])
    return plant, u


@pytest.mark.parametrize("integrator,substeps", [("euler", 1), ("rk4", 2), ("implicitfast", 3)])
def test_measured_disturbance_equals_exact_model(paper_model, integrator, substeps):
    """τ_dis = I_b ω̇ + ω × I_b ω − τ_rotors and F_dis = m_s v̇ + F_t R e3 − m_s g e3
    from MuJoCo's own accelerations equal Model.disturbance(exact=True) fed with
    MuJoCo's q, q̇, q̈, attitude, ω, ω̇, v̇, to 1e-9 of the disturbance scale, at
    every step of a fast arm motion with the UAV rotating; the mount sensor moved
    to O gives the same wrench; MuJoCo's gyro and accelerometer equal ω and f."""
    plant, u = _moving_plant(paper_model, integrator, substeps)
    rows = []
    for _ in range(200):
        s = plant.step(u)
        T = s.truth
        F, tau = paper_model.disturbance(
            T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
        )
        rows.append((T.tau_dis, tau, T.F_dis, F, T.tau_dis_mount, T.F_dis_mount))
        assert np.abs(T.gyro - T.body_rate).max() < 1e-12
        assert np.abs(T.accelerometer - T.specific_force).max() < 1e-12
        assert (
            np.abs(T.specific_force - T.rotation.T @ (T.v_dot - [0, 0, paper_model.gravity])).max()
            < 1e-12
        )
    a = np.array(rows)  # (N, 6, 3)
    tau_scale = np.abs(a[:, 0]).max()
    f_scale = np.abs(a[:, 2]).max()
    assert tau_scale > 0.1 and f_scale > 0.5  # the motion does disturb
    assert np.abs(a[:, 0] - a[:, 1]).max() < 1e-9 * tau_scale
    assert np.abs(a[:, 2] - a[:, 3]).max() < 1e-9 * f_scale
    assert np.abs(a[:, 4] - a[:, 0]).max() < 1e-9 * tau_scale
    assert np.abs(a[:, 5] - a[:, 2]).max() < 1e-9 * f_scale


def test_measured_disturbance_exact_on_random_models():
    """The same agreement (1e-9) on random 1- and 3-link platforms with DH
    offsets, d ≠ 0, full link inertias and a tilted arm base."""
    for model in (_random_model(11, 3), _random_model(5, 1)):
        plant, u = _moving_plant(model, seed=7)
        worst_t = worst_f = scale_t = scale_f = 0.0
        for _ in range(100):
            T = plant.step(u).truth
            F, tau = model.disturbance(
                T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=True
            )
            worst_t = max(
                worst_t, np.abs(tau - T.tau_dis).max(), np.abs(T.tau_dis_mount - T.tau_dis).max()
            )
            worst_f = max(worst_f, np.abs(F - T.F_dis).max(), np.abs(T.F_dis_mount - T.F_dis).max())
            scale_t = max(scale_t, np.abs(T.tau_dis).max())
            scale_f = max(scale_f, np.abs(T.F_dis).max())
        assert scale_t > 0.01 and scale_f > 0.1
        assert worst_t < 1e-9 * scale_t
        assert worst_f < 1e-9 * scale_f


def test_paper_form_differs_measurably(paper_model):
    """eq21 (exact=False) against the same MuJoCo truth: on this fast motion with
    the UAV rotating its NRMSE is tens of percent on every axis (measured ~0.6,
    0.8, 1.2), far above the exact form's ~1e-14; F_dis (eq20, exact) is the same
    in both forms."""
    plant, u = _moving_plant(paper_model)
    truth, paper = [], []
    for _ in range(300):
        T = plant.step(u).truth
        F2, tau2 = paper_model.disturbance(
            T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot, exact=False
        )
        truth.append(T.tau_dis)
        paper.append(tau2)
        assert np.abs(F2 - T.F_dis).max() < 1e-9 * max(1.0, np.abs(T.F_dis).max())
    truth, paper = np.array(truth), np.array(paper)
    nrmse = np.sqrt(((paper - truth) ** 2).mean(0)) / np.sqrt((truth**2).mean(0))
    assert np.all(nrmse > 0.2), nrmse


def test_paper_form_error_on_experiment1(paper_model):
    """On experiment 1 with both joints swinging (1.5 s from t = 26 s) and the UAV
    hovering, eq21 misses the MuJoCo truth by an NRMSE of several percent (x) to
    tens of percent (y, z) (measured 0.042, 0.24, 0.62 over 2 s; over the whole
    50 s run 0.047, 0.103, 0.570), while the exact form agrees to 1e-9."""
    traj = experiment1()
    plant = Plant(paper_model)
    s = plant.reset(reference=lambda t: traj(t + 26.0))
    ctrl = HoverController(paper_model)
    truth, paper, exact = [], [], []
    for _ in range(1500):
        s = plant.step(ctrl(s))
        T = s.truth
        args = (T.q, T.qd, T.qdd, T.euler, T.body_rate, T.body_rate_dot, T.v_dot)
        truth.append(T.tau_dis)
        paper.append(paper_model.disturbance(*args, exact=False)[1])
        exact.append(paper_model.disturbance(*args, exact=True)[1])
    truth, paper, exact = map(np.array, (truth, paper, exact))
    rms = np.sqrt((truth**2).mean(0))
    nrmse_paper = np.sqrt(((paper - truth) ** 2).mean(0)) / rms
    assert np.abs(exact - truth).max() < 1e-9 * np.abs(truth).max()
    assert nrmse_paper[0] > 0.02 and nrmse_paper[1] > 0.1 and nrmse_paper[2] > 0.3, nrmse_paper


def test_external_wrench_shows_in_body_disturbance_not_mount(paper_model):
    """An external wrench on the UAV enters τ_dis/F_dis (body accelerations) and
    not the mount pair: the difference is exactly that wrench."""
    plant, u = _moving_plant(paper_model)
    f_ext, t_ext = np.array([1.5, -2.0, 0.7]), np.array([0.3, -0.1, 0.05])
    plant.set_external_wrench(f_ext, t_ext)
    for _ in range(50):
        T = plant.step(u).truth
        assert np.abs(T.tau_dis - T.tau_dis_mount - t_ext).max() < 1e-10
        assert np.abs(T.F_dis - T.F_dis_mount - f_ext).max() < 1e-10


def test_mount_sensor_at_rest_carries_arm_weight(paper_model):
    """Held static (thrust m_s g, rotor torque −m_s r_oc × g e3 from allocate, arm
    still) nothing accelerates, the arm pushes the UAV down with m_man g at the
    mount (Σ_B) and τ_dis is the arm's gravity moment m_s r_oc × g e3."""
    q = np.array([0.7, -0.4])
    ip = paper_model.inertia_params(q, np.zeros(2))
    g, ms = paper_model.gravity, paper_model.mass_total
    moment = ms * np.cross(ip.r_oc, [0.0, 0.0, g])
    w, sat = allocate(paper_model, ms * g, -moment)
    assert not sat
    plant = Plant(paper_model)
    T = plant.reset(q=q, rotor_speeds=w).truth
    assert np.abs(np.concatenate([T.v_dot, T.body_rate_dot, T.qdd])).max() < 1e-9
    assert np.abs(T.mount_force - [0, 0, paper_model.mass_arm * g]).max() < 1e-9
    assert np.abs(T.tau_dis - moment).max() < 1e-9
    assert np.abs(T.tau_dis_mount - moment).max() < 1e-9
    assert np.abs(T.F_dis).max() < 1e-9


# ---------------------------------------------------------------------------
# servo, timing and API
# ---------------------------------------------------------------------------
def test_servo_tracks_reference_and_state_is_one_instant(paper_model):
    """The joints follow the reference (|q − q_ref| < 2e-3 rad on a fast
    multisine, < 2e-4 on experiment 1); q̈ is the servo law at the logged
    instant; t advances by dt exactly; state() is the step's return value."""
    for traj, tol in (
        (random_multisine(duration=2.0, seed=2, ramp=0.0), 2e-3),
        (experiment1(ramp=0.0), 2e-4),
    ):
        plant = Plant(paper_model)
        s = plant.reset(reference=traj)
        u = hover_rotor_speeds(paper_model)
        for k in range(1, 301):
            s = plant.step(u)
            assert s is plant.state()
            assert s.t == pytest.approx(k * 1e-3, abs=1e-12)
            T = s.truth
            assert np.abs(T.q - s.q_ref).max() < tol
            law = s.qdd_ref + plant.kd * (s.qd_ref - T.qd) + plant.kp * (s.q_ref - T.q)
            assert np.abs(T.qdd - law).max() < 1e-9 * max(1.0, np.abs(law).max())
            q_ref, _qd_ref, qdd_ref = traj(s.t)
            assert np.array_equal(q_ref, s.q_ref) and np.array_equal(qdd_ref, s.qdd_ref)


def test_array_reference_is_held_and_reported(paper_model):
    """An array reference is held over the period and reported; a joint at a held
    q_ref with q̇_ref = q̈_ref = 0 stays there."""
    plant = Plant(paper_model, substeps=2)
    q = np.array([0.3, -0.2])
    plant.reset(q=q)
    for _ in range(100):
        s = plant.step(hover_rotor_speeds(paper_model), q, np.zeros(2), np.zeros(2))
    assert np.array_equal(s.q_ref, q)
    assert np.abs(s.truth.q - q).max() < 1e-9


def test_rotor_clipping_and_saturation_flag(paper_model):
    """Commands outside [min_speed, max_speed] are clipped and flagged."""
    plant = Plant(paper_model)
    r = paper_model.rotors
    cmd = np.array([0.0, 2000.0, 500.0, 500.0, 500.0, 500.0])
    T = plant.step(cmd).truth
    assert T.saturated
    assert T.rotor_speeds[0] == r.min_speed and T.rotor_speeds[1] == r.max_speed
    ft, tau = rotor_wrench(paper_model, T.rotor_speeds)
    assert T.thrust == pytest.approx(ft) and np.allclose(T.torque, tau)
    assert not plant.step(hover_rotor_speeds(paper_model)).truth.saturated


def test_bad_inputs_name_the_argument(paper_model):
    """Shapes, NaN and options are checked with the argument's name."""
    plant = Plant(paper_model)
    with pytest.raises(ValueError, match="rotor_speeds"):
        plant.step(np.ones(5))
    with pytest.raises(ValueError, match="rotor_speeds"):
        plant.step([np.nan] * 6)
    with pytest.raises(ValueError, match="q_ref"):
        plant.step(hover_rotor_speeds(paper_model), np.zeros(3))
    with pytest.raises(ValueError, match="qd_ref"):
        plant.step(hover_rotor_speeds(paper_model), experiment1(), np.zeros(2))
    with pytest.raises(ValueError, match="euler"):
        plant.reset(euler=(0.0, 0.0))
    with pytest.raises(ValueError, match="integrator"):
        Plant(paper_model, integrator="verlet")
    with pytest.raises(ValueError, match="substeps"):
        Plant(paper_model, substeps=0)
    with pytest.raises(ValueError, match="reference q"):
        plant.reset(reference=lambda t: (np.zeros(3), np.zeros(3), np.zeros(3)))
    with pytest.raises(ValueError, match=r"SensorNoise\.gyro"):
        SensorNoise(gyro=-1.0)


def test_reset_pose_round_trips(paper_model):
    """reset() puts O at the NED position with the Z-Y-X attitude and rates asked for."""
    plant = Plant(paper_model)
    eul = np.array([0.3, -0.5, 2.5])
    s = plant.reset(
        position=(1, 2, -3), euler=eul, velocity=(0.1, 0.2, 0.3), body_rate=(0.4, 0.5, 0.6)
    )
    assert np.allclose(s.position, [1, 2, -3]) and np.allclose(s.velocity, [0.1, 0.2, 0.3])
    assert np.abs(s.euler - eul).max() < 1e-12
    assert np.abs(euler_zyx(rotation_zyx(eul)) - eul).max() < 1e-12
    assert np.allclose(s.body_rate, [0.4, 0.5, 0.6]) and s.t == 0.0


def test_sensor_noise_is_seeded_and_has_the_asked_spread(paper_model):
    """Noise is reproducible per seed, absent from the truth, and its sample
    standard deviation is within 10 % of the configured one (2000 samples)."""
    noise = SensorNoise.hover_experiment()

    def run(seed):
        plant = Plant(paper_model, noise=noise, seed=seed)
        s = plant.reset(q=[0.2, -0.3])
        errs = {
            k: []
            for k in ("position", "velocity", "euler", "body_rate", "specific_force", "q", "qd")
        }
        u = hover_rotor_speeds(paper_model)
        for _ in range(2000):
            T = s.truth
            for k in errs:
                errs[k].append(getattr(s, k) - getattr(T, k))
            s = plant.step(u)
        return {k: np.array(v) for k, v in errs.items()}

    a, b = run(7), run(7)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    expect = {
        "position": 1e-3,
        "velocity": 0.01,
        "euler": 1e-3,
        "body_rate": 5e-3,
        "specific_force": 0.05,
        "q": 5e-4,
        "qd": 0.01,
    }
    for k, std in expect.items():
        assert np.all(np.abs(a[k].std(0) / std - 1.0) < 0.1), k
    c = run(8)
    assert not np.array_equal(a["q"], c["q"])


def test_delay_returns_the_state_of_k_minus_steps():
    """Delay(steps, x0): the first ``steps`` calls return x0, then call k returns
    the argument of call k − steps; steps = 0 is the identity."""
    d = Delay(3, -1)
    assert [d(k) for k in range(8)] == [-1, -1, -1, 0, 1, 2, 3, 4]
    z = Delay(0, -1)
    assert [z(k) for k in range(3)] == [0, 1, 2]
    with pytest.raises(ValueError, match="steps"):
        Delay(-1, 0)
