extern crate std;
use super::*;
use crate::allocation::Wrench;
use crate::error::{ErrorKind, Input};
use crate::fixtures::{paper_model, seven_link_model};
use crate::rotation::rotation_zyx;
use std::vec::Vec;

/// A small deterministic generator in [−1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
    }
    fn vec(&mut self, s: Real) -> Vec3 {
        Vec3::new(self.next() * s, self.next() * s, self.next() * s)
    }
}

fn wrench_of(model: &Model, st: &State, f: &Vec3) -> (Vec3, Vec3) {
    let n = model.n_links();
    let mut kin = ArmKinematics::default();
    kin.update(model, &st.q[..n], &st.qd[..n], Some(&st.qdd[..n]))
        .unwrap();
    let ip = InertiaParams::from_kinematics(model, &kin);
    predicted_wrench(model, &ip, &st.rot, &st.w, &st.wd, f)
}

struct State {
    rot: Mat3,
    w: Vec3,
    wd: Vec3,
    q: JointVec,
    qd: JointVec,
    qdd: JointVec,
}

/// The model `with_payload` builds minus the nominal model's wrench is
/// `Φ θ` (+ the quadratic moment) at random states, for every link of two
/// arms. Measured ≤ 2.9e-16 relative (1.3 ε); the bar is 64 ε (1.4e-14).
#[test]
fn regressor_equals_the_with_payload_model() {
    let mut g = Lcg(7);
    for model in [paper_model(), seven_link_model()] {
        let n = model.n_links();
        for link in 1..=n {
            for _ in 0..20 {
                let mass = 0.05 + 0.5 * (g.next() + 1.0);
                let com = g.vec(0.1);
                let heavy = model.with_payload(mass, &com, Some(link)).unwrap();
                let st = State {
                    rot: rotation_zyx(&g.vec(0.8)),
                    w: g.vec(2.0),
                    wd: g.vec(5.0),
                    q: core::array::from_fn(|_| g.next() * 2.0),
                    qd: core::array::from_fn(|_| g.next() * 2.0),
                    qdd: core::array::from_fn(|_| g.next() * 5.0),
                };
                let f = g.vec(3.0) + Vec3::new(0.0, 0.0, -9.81);
                let (f0, t0) = wrench_of(&model, &st, &f);
                let (f1, t1) = wrench_of(&heavy, &st, &f);
                let mut kin = ArmKinematics::default();
                kin.update(&model, &st.q[..n], &st.qd[..n], Some(&st.qdd[..n]))
                    .unwrap();
                let lm = LinkMotion::new(&model, &kin, link - 1, &st.w, &st.wd, &f).unwrap();
                let theta = Theta::new(mass, mass * com.x, mass * com.y, mass * com.z);
                let pred = lm.regressor() * theta;
                let df = f1 - f0 - pred.fixed_rows::<3>(0);
                let dt = t1
                    - t0
                    - pred.fixed_rows::<3>(3)
                    - lm.moment_quadratic(&theta, 0.0, Real::INFINITY);
                let scale = f0.norm() + t0.norm();
                let tol = 64.0 * Real::EPSILON * scale;
                assert!(df.norm() < tol, "force {df} link {link}");
                assert!(dt.norm() < tol, "moment {dt} link {link}");
            }
        }
    }
}

#[test]
fn with_payload_folds_a_point_mass() {
    let m = paper_model();
    let com = Vec3::new(0.05, 0.0, 0.0);
    let h = m.with_payload(0.3, &com, None).unwrap();
    let (l0, l1) = (m.links()[1], h.links()[1]);
    assert!((h.mass_total() - m.mass_total() - 0.3).abs() < crate::tol::scaled(1e-14));
    assert!(
        (l1.com_j * l1.mass - l0.com_j * l0.mass - com * 0.3).norm() < crate::tol::scaled(1e-14)
    );
    assert_eq!(h.links()[0], m.links()[0]);
    assert_eq!(m.with_payload(0.0, &com, Some(2)).unwrap(), m);
    let e = |f, k, j| Err(crate::ModelError::link(f, k, j));
    assert_eq!(
        m.with_payload(-0.1, &com, Some(1)),
        e(crate::Field::LinkMass, ErrorKind::NotPositive, 0)
    );
    assert_eq!(
        m.with_payload(0.1, &Vec3::new(Real::NAN, 0.0, 0.0), None),
        e(crate::Field::LinkCom, ErrorKind::NonFinite, 1)
    );
    assert_eq!(
        m.with_payload(0.1, &com, Some(3)),
        Err(crate::ModelError::new(
            crate::Field::ArmLinks,
            ErrorKind::BadRange
        ))
    );
}

/// A synthetic flight of `truth` (exact): body rates and (with `arm`) the
/// joints move as sinusoids, the thrust holds hover, the specific force and
/// rotor speeds are what `truth` needs for that motion.
fn flight(truth: &Model, dt: Real, steps: usize, arm: bool, known_qdd: bool) -> Vec<Measurement> {
    let n = truth.n_links();
    let alloc = Allocator::new(truth.rotors());
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as Real * dt;
        let (aw, ww) = (Vec3::new(0.3, 0.25, 0.1), Vec3::new(1.3, 1.7, 0.9));
        let w = Vec3::new(
            aw.x * (ww.x * t).sin(),
            aw.y * (ww.y * t).cos(),
            aw.z * (ww.z * t).sin(),
        );
        let wd = Vec3::new(
            aw.x * ww.x * (ww.x * t).cos(),
            -aw.y * ww.y * (ww.y * t).sin(),
            aw.z * ww.z * (ww.z * t).cos(),
        );
        let (mut q, mut qd, mut qdd) = ([0.0; MAX_LINKS], [0.0; MAX_LINKS], [0.0; MAX_LINKS]);
        for j in 0..n {
            let (a, om, q0) = if arm {
                (0.8, 1.1 + 0.4 * j as Real, -0.5 + 0.3 * j as Real)
            } else {
                (0.0, 1.0, -0.5 + 0.3 * j as Real)
            };
            q[j] = q0 + a * (om * t).sin();
            qd[j] = a * om * (om * t).cos();
            qdd[j] = -a * om * om * (om * t).sin();
        }
        let euler = Vec3::new(0.05 * (0.7 * t).sin(), -0.04, 0.3);
        let st = State {
            rot: rotation_zyx(&euler),
            w,
            wd,
            q,
            qd,
            qdd,
        };
        let thrust = truth.mass_total() * truth.gravity();
        let (s, _) = wrench_of(truth, &st, &Vec3::zeros());
        let f = (Vec3::new(0.0, 0.0, -thrust) - s) / truth.mass_total();
        let (_, tau) = wrench_of(truth, &st, &f);
        let (speeds, sat) = alloc.allocate(&Wrench {
            thrust,
            torque_b: tau,
        });
        assert!(!sat.any());
        out.push(Measurement {
            position_n: Vec3::zeros(),
            velocity_n: Vec3::zeros(),
            euler,
            omega_b: w,
            q,
            qd,
            qdd: known_qdd.then_some(qdd),
            specific_force_b: Some(f),
            rotor_speeds: Some(speeds.into()),
        });
    }
    out
}

fn run(model: &Model, data: &[Measurement]) -> PayloadEstimate {
    let mut est = PayloadEstimator::new(model, 1e-3, None, PayloadConfig::default()).unwrap();
    let mut last = None;
    for m in data {
        last = Some(est.update(m));
    }
    last.unwrap()
}

/// No payload, arm moving: the mass stays at zero. Measured |m| ≤ 1.7e-5 kg
/// over the flight (backward differences of ω); the bar is 0.01 kg.
#[test]
fn no_payload_stays_at_zero() {
    let m = paper_model();
    let data = flight(&m, 1e-3, 6000, true, false);
    let mut est = PayloadEstimator::new(&m, 1e-3, None, PayloadConfig::default()).unwrap();
    for d in &data {
        let e = est.update(d);
        assert!(e.mass.abs() < 0.01, "{}", e.mass);
    }

    assert!(
        est.filter()
            .estimate(PayloadStatus::default(), None)
            .converged
    );
}

/// A payload on the paper arm's last link, identified from 8 s of the
/// exact flight (one with the planner's `q̈`, one with it differenced):
/// within 2 % and 2 mm, and converged.
#[test]
fn payload_converges_on_exact_data() {
    let m = paper_model();
    for (mass, com, known) in [
        (0.2, Vec3::new(0.03, 0.02, 0.0), true),
        (0.3, Vec3::new(0.04, -0.02, 0.01), false),
    ] {
        let truth = m.with_payload(mass, &com, None).unwrap();
        let e = run(&m, &flight(&truth, 1e-3, 8000, true, known));
        // Measured (f64): 8.2e-6 kg and 4.5e-5 m; the tight bars hold 2.5x that.
        if Real::EPSILON < 1e-10 {
            assert!((e.mass - mass).abs() < 3e-5, "mass {}", e.mass);
            assert!((e.com - com).norm() < 1.2e-4, "com {}", e.com);
        }
        assert!((e.mass - mass).abs() < 0.02 * mass, "mass {}", e.mass);
        assert!((e.com - com).norm() < 2e-3, "com {}", e.com);
        assert!(e.converged, "{e:?}");
    }
}

/// A NaN, a pitch of ±π/2 and a missing specific force leave the estimate
/// as it was and say why.
#[test]
fn bad_updates_leave_the_estimate_unchanged() {
    let m = paper_model();
    let truth = m
        .with_payload(0.2, &Vec3::new(0.03, 0.0, 0.0), None)
        .unwrap();
    let data = flight(&truth, 1e-3, 500, true, true);
    let mut est = PayloadEstimator::new(&m, 1e-3, None, PayloadConfig::default()).unwrap();
    let mut before = None;
    for d in &data {
        before = Some(est.update(d));
    }
    let before = before.unwrap();
    assert!(before.status.applied());
    let mut bad = data[499];
    bad.omega_b.x = Real::NAN;
    let e = est.update(&bad);
    assert!(e.status.has(PayloadStatus::INPUT_REJECTED));
    assert_eq!(
        e.error,
        Some(InputError::new(Input::BodyRate, ErrorKind::NonFinite))
    );
    assert_eq!((e.theta, e.covariance), (before.theta, before.covariance));
    let mut bad = data[499];
    bad.euler.y = crate::math::consts::FRAC_PI_2;
    let e = est.update(&bad);
    assert!(e.status.has(PayloadStatus::GIMBAL_LOCK));
    assert_eq!((e.theta, e.covariance), (before.theta, before.covariance));
    let mut bad = data[499];
    bad.specific_force_b = None;
    let e = est.update(&bad);
    assert!(e.status.has(PayloadStatus::NO_SPECIFIC_FORCE));
    assert_eq!((e.theta, e.covariance), (before.theta, before.covariance));
}

#[test]
fn options_are_validated() {
    let m = paper_model();
    let bad = |cfg: PayloadConfig| PayloadEstimator::new(&m, 1e-3, None, cfg).err();
    assert_eq!(
        bad(PayloadConfig {
            window: 0.0,
            ..PayloadConfig::default()
        }),
        Some(ConfigError::new(
            ConfigOption::PayloadWindow,
            ErrorKind::NotPositive
        ))
    );
    assert_eq!(
        bad(PayloadConfig {
            rate_tau: Real::NAN,
            ..PayloadConfig::default()
        }),
        Some(ConfigError::new(
            ConfigOption::PayloadRateTau,
            ErrorKind::NonFinite
        ))
    );
    assert_eq!(
        PayloadEstimator::new(&m, 1e-3, Some(3), PayloadConfig::default()).err(),
        Some(ConfigError::new(
            ConfigOption::PayloadLink,
            ErrorKind::BadRange
        ))
    );
}

/// Noisy sensors (gyro 3 mrad/s, accelerometer 0.05 m/s², uniform white)
/// and no payload. Backward differences of such a gyro give `ω̇` noise of
/// ~4 rad/s²; regressed sample by sample they put the mass 0.49 kg off at
/// the end (measured, `regression_tau` 0; asserted > 0.2 kg). The defaults
/// (backward differences, the filtered regression) keep it within 0.12 kg
/// over the flight (the prior's first second) and 5.0 g after 2 s (bars
/// 0.25 kg, 10 g); `rate_tau` 0.02 s with the filtered regression within
/// 0.025 kg and 1.7 g (bars 0.05 kg, 3.5 g). The quadratic moment term
/// at a small noisy mass once fed `s/m` back and diverged to 1e107 kg; it
/// is left out below `COM_MASS_FLOOR`.
#[test]
fn noisy_data_without_a_payload_stays_bounded() {
    let m = paper_model();
    let mut data = flight(&m, 1e-3, 6000, true, true);
    let mut g = Lcg(5);
    for d in data.iter_mut() {
        d.omega_b += g.vec(0.003 * 1.7);
        if let Some(f) = d.specific_force_b.as_mut() {
            *f += g.vec(0.05 * 1.7);
        }
    }
    // (rate_tau, bar over the flight kg, bar after 2 s kg)
    for (rate_tau, bar, late_bar) in [(0.0, 0.25, 0.01), (0.02, 0.05, 3.5e-3)] {
        let cfg = PayloadConfig {
            rate_tau,
            ..PayloadConfig::default()
        };
        let mut est = PayloadEstimator::new(&m, 1e-3, None, cfg).unwrap();
        let (mut worst, mut late): (Real, Real) = (0.0, 0.0);
        for (k, d) in data.iter().enumerate() {
            let e = est.update(d);
            assert!(e.theta.iter().all(|v| v.is_finite()));
            worst = worst.max(e.mass.abs());
            if k > 2000 {
                late = late.max(e.mass.abs());
            }
        }
        assert!(worst < bar && late < late_bar, "{rate_tau}: {worst} {late}");
    }
    let raw = PayloadConfig {
        regression_tau: 0.0,
        ..PayloadConfig::default()
    };
    let mut est = PayloadEstimator::new(&m, 1e-3, None, raw).unwrap();
    let e = data.iter().map(|d| est.update(d)).last().unwrap();
    assert!(e.mass.abs() > 0.2, "{}", e.mass);
}

/// `model` with its thrust and torque coefficients scaled by `scale`.
fn with_rotor_scale(model: &Model, scale: Real) -> Model {
    let r = model.rotors();
    let rotors = crate::RotorParams {
        thrust_coeff: r.thrust_coeff * scale,
        torque_coeff: r.torque_coeff * scale,
        ..*r
    };
    let (p, rot) = (*model.base_position_b(), *model.base_rotation_b());
    Model::new(model.gravity(), *model.uav(), rotors, p, rot, model.links()).unwrap()
}

/// A truth whose rotors give 6 % less thrust than the model's, no payload
/// for the first 3 s, then 0.2 kg grasped, the arm moving throughout. The
/// estimator told nothing reads the thrust deficit as payload; with the
/// model-error baseline over the first 2 s (`baseline_time`) it identifies
/// the payload (measured, f64, 9 s after the grasp: mass 0.5 g off, CoM
/// 1.0 mm off, what the forgetting has left of the time before the grasp;
/// bars 2 % and 2 mm). Without the baseline the mass is 0.26 kg off
/// (asserted > 0.1 kg).
#[test]
fn a_baseline_takes_a_thrust_error_off_the_payload() {
    let m = paper_model();
    let (mass, com) = (0.2, Vec3::new(0.03, 0.02, 0.0));
    let weak = with_rotor_scale(&m, 0.94);
    let before = flight(&weak, 1e-3, 12000, true, true);
    let after = flight(
        &weak.with_payload(mass, &com, None).unwrap(),
        1e-3,
        12000,
        true,
        true,
    );
    let data: Vec<Measurement> = before[..3000]
        .iter()
        .chain(&after[3000..])
        .copied()
        .collect();
    let baseline = PayloadConfig {
        baseline_time: 2.0,
        ..PayloadConfig::default()
    };
    let mut est = PayloadEstimator::new(&m, 1e-3, None, baseline).unwrap();
    let e = data.iter().map(|d| est.update(d)).last().unwrap();
    assert!((e.mass - mass).abs() < 0.02 * mass, "mass {}", e.mass);
    assert!((e.com - com).norm() < 2e-3, "com {}", e.com);
    let plain = run(&m, &data);
    assert!((plain.mass - mass).abs() > 0.1, "mass {}", plain.mass);
    // During the baseline θ is held at the prior and the status says so.
    let mut est = PayloadEstimator::new(&m, 1e-3, None, baseline).unwrap();
    let e = data[..100].iter().map(|d| est.update(d)).last().unwrap();
    assert!(e.status.has(PayloadStatus::BASELINE));
    assert_eq!(e.theta, Theta::zeros());
}

/// The Joseph update's loops and the CoM variances' diagonal give the bits
/// of the nalgebra expressions they replaced, on random covariances.
#[test]
fn loop_kernels_equal_the_matrix_expressions() {
    let mut g = Lcg(11);
    for _ in 0..200 {
        let l = Mat4::from_fn(|_, _| g.next());
        let p = l * l.transpose();
        let (h, r) = (
            SVector::<Real, 4>::from_fn(|_, _| g.next()),
            0.3 + g.next().abs(),
        );
        let k = p * h / (h.dot(&(p * h)) + r);
        let a = Mat4::identity() - k * h.transpose();
        let want = a * p * a.transpose() + k * k.transpose() * r;
        let want = (want + want.transpose()) * 0.5;
        assert_eq!(
            joseph(&p, &k, &h, r).map(Real::to_bits),
            want.map(Real::to_bits)
        );
        let model = paper_model();
        let mut f = PayloadFilter::new(&model, 1e-3, None, PayloadConfig::default()).unwrap();
        f.theta = Theta::new(0.05 + g.next().abs(), g.next(), g.next(), g.next());
        f.p = p;
        let (m, s) = (f.theta.x, Vec3::new(f.theta.y, f.theta.z, f.theta.w));
        let mut jac = SMatrix::<Real, 3, 4>::zeros();
        jac.fixed_view_mut::<3, 1>(0, 0).copy_from(&(-s / (m * m)));
        jac.fixed_view_mut::<3, 3>(0, 1)
            .copy_from(&(Mat3::identity() / m));
        let cov = jac * p * jac.transpose();
        let std = Vec3::new(cov.m11, cov.m22, cov.m33).map(|v| v.max(0.0).sqrt());
        let got = f.estimate(PayloadStatus::default(), None).com_std;
        assert_eq!(got.map(Real::to_bits), std.map(Real::to_bits));
    }
}
