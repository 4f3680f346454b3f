//! Tests of the composed controller.

use super::*;
use crate::fixtures::paper_model as paper;
use crate::rotation::rotation_zyx;

fn hover_measurement() -> Measurement {
    Measurement {
        position_n: Vec3::zeros(),
        velocity_n: Vec3::zeros(),
        euler: Vec3::zeros(),
        omega_b: Vec3::zeros(),
        q: [0.0, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0],
        qd: [0.0; crate::MAX_LINKS],
        qdd: None,
        specific_force_b: Some(Vec3::new(0.0, 0.0, -9.81)),
        rotor_speeds: None,
    }
}

#[test]
fn bad_input_gives_safe_output_and_status() {
    let m = paper();
    let mut c = Controller::new(&m, &GainMatrix::zeros(), ControllerConfig::default()).unwrap();
    let mut meas = hover_measurement();
    meas.velocity_n.x = Real::NAN;
    let out = c.step(&meas, &Setpoint::default());
    assert!(out.status.has(ControlStatus::INPUT_REJECTED));
    assert_eq!(out.rotor_speeds, *c.hover_speeds());
    meas.velocity_n.x = 0.0;
    meas.euler.y = crate::math::consts::FRAC_PI_2;
    let out = c.step(&meas, &Setpoint::default());
    assert!(out.status.has(ControlStatus::GIMBAL_LOCK));
    for w in out.rotor_speeds.into_iter().take(m.rotors().count()) {
        assert!(w >= m.rotors().min_speed && w <= m.rotors().max_speed);
    }
}

#[test]
fn level_hover_demands_weight() {
    let m = paper();
    let cfg = ControllerConfig {
        compensate: false,
        ..ControllerConfig::default()
    };
    let mut c = Controller::new(&m, &GainMatrix::zeros(), cfg).unwrap();
    let out = c.step(&hover_measurement(), &Setpoint::default());
    assert_eq!(out.status, ControlStatus::default());
    assert!((out.thrust - m.mass_total() * m.gravity()).abs() < crate::tol::scaled(1e-9));
    assert!(out.torque_b.norm() < crate::tol::scaled(1e-12));
}

/// `T(Φ)` of `Φ̇ = T ω_b` (Z-Y-X), written out here from its definition.
fn euler_rate_matrix(euler: &Vec3) -> Mat3 {
    let (sf, cf) = crate::math::sin_cos(euler.x);
    let (st, ct) = crate::math::sin_cos(euler.y);
    let tt = st / ct;
    Mat3::new(1.0, sf * tt, cf * tt, 0.0, cf, -sf, 0.0, sf / ct, cf / ct)
}

/// eq32 and eq24 at a known state, computed here independently of the
/// controller: on the first step the previous reference is level at the
/// set point's yaw and at rest, so `x` of the outer loop is known from the
/// measurement and the set point alone; `ν1 = K₁ x + p̈_d`, the thrust
/// vector `F_t R(Φ_d) e3 = m_s g e3 − m_s ν1` (no compensation), and
/// `ν2 = K₂ x + Φ̈_d` with `Φ̈_d = (0, 0, ψ̈_d)`. Tolerances: a few ulps of
/// the magnitudes (|ν| ~ 1, |f| ~ 50 N).
#[test]
fn nu_is_k_x_plus_feed_forward() {
    let m = paper();
    let k = GainMatrix::from_fn(|r, c| {
        let sign = if (r + c) % 3 == 0 { 1.0 } else { -1.0 };
        sign * 0.1 * (1.0 + r as Real + 0.5 * c as Real)
    });
    let cfg = ControllerConfig {
        compensate: false,
        max_tilt: 1.4,
        max_position_error: 1e3,
        ..ControllerConfig::default()
    };
    let mut c = Controller::new(&m, &k, cfg).unwrap();
    let meas = Measurement {
        position_n: Vec3::new(0.1, -0.2, 0.05),
        velocity_n: Vec3::new(0.05, 0.02, -0.01),
        euler: Vec3::new(0.02, -0.03, 0.1),
        omega_b: Vec3::new(0.01, 0.02, -0.03),
        ..hover_measurement()
    };
    let sp = Setpoint {
        position_n: Vec3::zeros(),
        velocity_n: Vec3::new(0.01, 0.0, 0.0),
        accel_n: Vec3::new(0.1, -0.05, 0.02),
        yaw: 0.05,
        yaw_rate: 0.1,
        yaw_accel: 0.2,
    };
    let out = c.step(&meas, &sp);
    assert_eq!(out.status, ControlStatus::default());
    let t = euler_rate_matrix(&meas.euler);
    let euler_rate = t * meas.omega_b;
    let x_of = |euler_d: &Vec3, rate_d: &Vec3| {
        let mut x = SVector::<Real, 12>::zeros();
        let rows = [
            meas.position_n - sp.position_n,
            meas.velocity_n - sp.velocity_n,
            meas.euler - euler_d,
            euler_rate - rate_d,
        ];
        for (i, v) in rows.iter().enumerate() {
            for j in 0..3 {
                x[3 * i + j] = v[j];
            }
        }
        x
    };
    let x_prev = x_of(&Vec3::new(0.0, 0.0, sp.yaw), &Vec3::zeros());
    let mut nu1 = sp.accel_n;
    let mut nu2 = Vec3::new(0.0, 0.0, sp.yaw_accel);
    let x = x_of(&out.euler_d, &out.euler_rate_d);
    for r in 0..3 {
        for j in 0..12 {
            nu1[r] += k[(r, j)] * x_prev[j];
            nu2[r] += k[(3 + r, j)] * x[j];
        }
    }
    assert!(
        (out.nu1 - nu1).norm() < crate::tol::scaled(1e-14),
        "{} vs {}",
        out.nu1,
        nu1
    );
    assert!(
        (out.nu2 - nu2).norm() < crate::tol::scaled(1e-13),
        "{} vs {}",
        out.nu2,
        nu2
    );
    assert_eq!(out.euler_accel_d, Vec3::new(0.0, 0.0, sp.yaw_accel));
    let ms = m.mass_total();
    let f = Vec3::new(0.0, 0.0, ms * m.gravity()) - nu1 * ms;
    let thrust_vector = rotation_zyx(&out.euler_d) * Vec3::new(0.0, 0.0, out.thrust);
    assert!(
        (thrust_vector - f).norm() < crate::tol::scaled(1e-12),
        "{thrust_vector} vs {f}"
    );
    assert_eq!(out.euler_d.z, sp.yaw);
}

/// Rotor health: the paper hexarotor without rotor 1 keeps every axis by
/// rank and commands it at min_speed; without rotors 1 and 2 (opposite)
/// the yaw row is the roll row's multiple (yaw lost, still flying);
/// without rotors 1, 2 and 3 hover needs a rotor below min_speed:
/// `control_lost` and the safe command every step; all healthy again
/// restores the nominal step.
#[test]
fn rotor_health_and_control_lost() {
    let m = paper();
    let mut c = Controller::new(&m, &GainMatrix::zeros(), ControllerConfig::default()).unwrap();
    let lost = c.set_rotor_health(!1);
    assert_eq!(lost & (lost::ROLL | lost::PITCH | lost::THRUST), 0);
    let out = c.step(&hover_measurement(), &Setpoint::default());
    assert!(!out.status.has(ControlStatus::CONTROL_LOST));
    assert_eq!(out.rotor_speeds[0], m.rotors().min_speed);
    assert_eq!(c.set_rotor_health(!0b11), lost::YAW);
    let out = c.step(&hover_measurement(), &Setpoint::default());
    assert!(!out.status.has(ControlStatus::CONTROL_LOST));
    let lost = c.set_rotor_health(!0b111);
    assert_ne!(lost & lost::THRUST, 0);
    let out = c.step(&hover_measurement(), &Setpoint::default());
    assert!(out.status.has(ControlStatus::CONTROL_LOST));
    assert_eq!(out.rotor_speeds, *c.hover_speeds());
    assert_eq!(c.set_rotor_health(u32::MAX), c.lost_axes());
    let out = c.step(&hover_measurement(), &Setpoint::default());
    assert!(!out.status.has(ControlStatus::CONTROL_LOST));
}

/// `set_payload` makes the controller's model exactly the nominal model
/// with the payload (bit for bit), replaces a previous payload, and
/// `mass = 0` gives the nominal model back; a refused payload changes
/// nothing.
#[test]
fn set_payload_uses_the_with_payload_model() {
    let m = paper();
    let mut c = Controller::new(&m, &GainMatrix::zeros(), ControllerConfig::default()).unwrap();
    let com = Vec3::new(0.04, -0.02, 0.01);
    c.set_payload(0.3, &com, None).unwrap();
    assert_eq!(*c.model(), m.with_payload(0.3, &com, None).unwrap());
    assert_eq!(c.nominal_model(), m);
    assert_eq!(c.payload().map(|p| (p.0, p.2)), Some((0.3, 2)));
    let hover = *c.hover_speeds();
    let c2 = Vec3::new(0.05, 0.0, 0.0);
    c.set_payload(0.1, &c2, Some(1)).unwrap();
    assert_eq!(*c.model(), m.with_payload(0.1, &c2, Some(1)).unwrap());
    assert!(c.set_payload(-1.0, &c2, None).is_err());
    assert!(c.set_payload(0.1, &c2, Some(3)).is_err());
    assert_eq!(*c.model(), m.with_payload(0.1, &c2, Some(1)).unwrap());
    c.set_payload(0.0, &c2, None).unwrap();
    assert_eq!(*c.model(), m);
    assert!(c.payload().is_none());
    // The hover command carries the payload's weight.
    let w = Allocator::new(m.rotors()).wrench(&hover.into());
    assert!((w.thrust - (m.mass_total() + 0.3) * m.gravity()).abs() < crate::tol::scaled(1e-9));
}

/// The paper platform with rotors of time constant `tau` (s) and a slew
/// limit `slew` (rad/s²).
fn slewed(tau: Real, slew: Real) -> Model {
    let m = paper();
    let rotors = crate::RotorParams {
        time_constant: tau,
        slew_rate: slew,
        ..*m.rotors()
    };
    Model::new(
        m.gravity(),
        *m.uav(),
        rotors,
        *m.base_position_b(),
        *m.base_rotation_b(),
        m.links(),
    )
    .unwrap()
}

/// `point(m, d) = m (|d|² 1 − d dᵀ)`: a point mass's inertia about a point
/// `d` away, kg m².
fn point(m: Real, d: &Vec3) -> Mat3 {
    (Mat3::identity() * d.norm_squared() - d * d.transpose()) * m
}

/// docs/derivations.md#whole-inertia: without the `ω̇_b` terms eq28's
/// linearising torque is `I_C ν2` at level hover at rest (`T = 1`,
/// `Ṫ = 0`, `ω = 0`), with `I_C` built here independently, about the
/// system CoM C from each body's own inertia: the UAV's `I_b` shifted from
/// O, each link's `R_j I_j R_jᵀ` shifted from its CoM. With the terms on
/// (the paper) it is `I_b ν2`. To round-off (1e-12 of ~0.1 N m).
#[test]
fn eq28_uses_the_whole_inertia_without_the_angular_acceleration_terms() {
    let m = paper();
    let k = GainMatrix::from_fn(|r, c| if c == r + 6 { -4.0 } else { 0.0 });
    let meas = Measurement {
        euler: Vec3::new(0.05, -0.04, 0.0),
        ..hover_measurement()
    };
    let n = m.n_links();
    let mut kin = crate::arm::ArmKinematics::default();
    kin.update(&m, &meas.q[..n], &meas.qd[..n], None).unwrap();
    let ms = m.mass_total();
    let r_oc = kin
        .p_c_b
        .iter()
        .zip(m.links())
        .fold(Vec3::zeros(), |a, (p, l)| a + p * l.mass)
        / ms;
    let mut i_c = m.uav().inertia_b + point(m.uav().mass, &r_oc);
    for ((p, i), l) in kin.p_c_b.iter().zip(kin.inertia_b.iter()).zip(m.links()) {
        i_c += i + point(l.mass, &(p - r_oc));
    }
    for (caa, inertia) in [(false, i_c), (true, m.uav().inertia_b)] {
        let cfg = ControllerConfig {
            compensate: false,
            compensate_angular_acceleration: caa,
            ..ControllerConfig::default()
        };
        let mut c = Controller::new(&m, &k, cfg).unwrap();
        let out = c.step(&meas, &Setpoint::default());
        let t_inv = euler_rate_matrix(&meas.euler).try_inverse().unwrap();
        let want = inertia * (t_inv * out.nu2);
        assert!(
            (out.torque_linearising_b - want).norm() < crate::tol::scaled(1e-12),
            "{} vs {want}",
            out.torque_linearising_b
        );
    }
}

/// docs/derivations.md#lead: with the model's default lead (20 ms on
/// 50 ms rotors, and a slew limit of 200 rad/s² that the lead's larger
/// steps reach) the controller sends `ω_c ≠ ω_d`, and its prediction of
/// the delivered speeds is the lag and slew limit of what it sent (the
/// lag's `1 − e^{−dt/τ}` and the clamp written out here), step for step,
/// while the set point moves (to round-off, 1e-9 of ~500 rad/s). Without
/// the lead the same steps send other speeds.
#[test]
fn the_prediction_lags_what_is_sent() {
    let slew = 200.0;
    let m = slewed(0.05, slew);
    let k = GainMatrix::from_fn(|r, c| if c == r || c == r + 6 { -2.0 } else { 0.0 });
    let cfg = ControllerConfig::for_model(&m);
    assert_eq!(cfg.rotor_lead_tau, 0.02);
    let mut c = Controller::new(&m, &k, cfg).unwrap();
    let mut plain = Controller::new(
        &m,
        &k,
        ControllerConfig {
            rotor_lead_tau: 0.0,
            ..cfg
        },
    )
    .unwrap();
    let a = 1.0 - crate::math::exp(-cfg.dt / 0.05);
    let mut w = *c.hover_speeds();
    let mut differs = false;
    let mut slewed_steps = 0;
    for i in 0..200 {
        let sp = Setpoint {
            position_n: Vec3::new(0.1 * (i / 50) as Real, 0.0, 0.0),
            ..Setpoint::default()
        };
        let out = c.step(&hover_measurement(), &sp);
        for (wi, ci) in w.iter_mut().zip(out.rotor_speeds.iter()) {
            let step = (ci - *wi) * a;
            slewed_steps += usize::from(step.abs() > slew * cfg.dt);
            *wi += step.clamp(-slew * cfg.dt, slew * cfg.dt);
        }
        for (p, d) in w.iter().zip(out.delivered_speeds.iter()) {
            assert!((p - d).abs() < crate::tol::scaled(1e-9), "{p} vs {d}");
        }
        differs |= plain.step(&hover_measurement(), &sp).rotor_speeds != out.rotor_speeds;
    }
    assert!(differs);
    assert!(slewed_steps > 0, "the slew limit was never reached");
}
