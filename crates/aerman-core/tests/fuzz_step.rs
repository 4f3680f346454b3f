//! Fuzzing the estimate-and-control step with arbitrary floats: NaN, ±inf,
//! ±1e300, subnormals, zero, attitudes at θ = ±π/2, joint angles far out of
//! range, mixed with plausible values. Checks: no panic, rotor speeds finite
//! and within [min_speed, max_speed], and a refused input flagged.
//!
//! Bounded in CI (20 000 steps per model); the long run is
//! `AERMAN_FUZZ_STEPS=1000000 cargo test --release -p aerman-core --test fuzz_step`.

// Test code: the library's no-panic lints do not apply to the harness.
#![allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use aerman_core::allocation::MAX_ROTORS;
use aerman_core::control::{ControlStatus, Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::disturbance::TauForm;
use aerman_core::estimator::{DisturbanceEstimator, EstimatorNoise, Measurement};
use aerman_core::fixtures::{self, paper_platform};
use aerman_core::{LinkParams, Mat3, Model, Real, Vec3, MAX_LINKS};

struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn unit(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }
    /// A float drawn from the awkward set or, half the time, a plausible one.
    fn float(&mut self, plausible: Real) -> Real {
        const SPECIAL: [Real; 12] = [
            Real::NAN,
            Real::INFINITY,
            Real::NEG_INFINITY,
            1e300,
            -1e300,
            5e-324,
            -2.2e-308,
            0.0,
            -0.0,
            core::f64::consts::FRAC_PI_2,
            -core::f64::consts::FRAC_PI_2,
            1e5,
        ];
        match self.next_u64() % 8 {
            0 => SPECIAL[(self.next_u64() % SPECIAL.len() as u64) as usize],
            1 => (2.0 * self.unit() - 1.0) * 1e3,
            _ => (2.0 * self.unit() - 1.0) * plausible,
        }
    }
    fn vec3(&mut self, plausible: Real) -> Vec3 {
        Vec3::new(
            self.float(plausible),
            self.float(plausible),
            self.float(plausible),
        )
    }
}

fn link(a: Real, alpha: Real, mass: Real) -> LinkParams {
    LinkParams {
        placement: None,
        a,
        alpha,
        d: 0.0,
        theta_offset: 0.0,
        mass,
        com_j: Vec3::new(-a / 2.0, 0.0, 0.0),
        inertia_j: Mat3::from_diagonal(&Vec3::new(2e-4, 1.1e-3, 1.1e-3)),
    }
}

/// `n` links of a family on the paper platform; links numbered 7 and up are
/// the same arm as general joints (placements, base at Σ_B).
fn model(n: usize) -> Model {
    if n > MAX_LINKS {
        let dh = model(n - MAX_LINKS);
        let links =
            fixtures::dh_to_placements(dh.base_position_b(), dh.base_rotation_b(), dh.links());
        let placed = links.get(..dh.n_links()).expect("n links");
        return Model::new(
            fixtures::GRAVITY,
            *dh.uav(),
            *dh.rotors(),
            Vec3::zeros(),
            Mat3::identity(),
            placed,
        )
        .expect("valid test model");
    }
    let links: Vec<LinkParams> = (0..n)
        .map(|j| {
            link(
                0.1 + 0.02 * j as Real,
                if j % 2 == 0 { 1.57 } else { 0.0 },
                0.3,
            )
        })
        .collect();
    paper_platform(&links).expect("valid test model")
}

fn gains() -> GainMatrix {
    let mut k = GainMatrix::zeros();
    for i in 0..3 {
        k[(i, i)] = -22.6;
        k[(i, 3 + i)] = -6.8;
        k[(3 + i, 6 + i)] = -560.0;
        k[(3 + i, 9 + i)] = -41.0;
    }
    k
}

fn steps() -> usize {
    std::env::var("AERMAN_FUZZ_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000)
}

fn measurement(rng: &mut Rng) -> Measurement {
    let mut q = [0.0; MAX_LINKS];
    let mut qd = [0.0; MAX_LINKS];
    let mut qdd = [0.0; MAX_LINKS];
    for j in 0..MAX_LINKS {
        q[j] = rng.float(10.0);
        qd[j] = rng.float(3.0);
        qdd[j] = rng.float(20.0);
    }
    let mut rotor = [0.0; MAX_ROTORS];
    for w in rotor.iter_mut() {
        *w = rng.float(1200.0).abs();
    }
    Measurement {
        position_n: rng.vec3(2.0),
        velocity_n: rng.vec3(1.0),
        euler: rng.vec3(1.6),
        omega_b: rng.vec3(2.0),
        q,
        qd,
        qdd: rng.next_u64().is_multiple_of(2).then_some(qdd),
        specific_force_b: rng.next_u64().is_multiple_of(2).then(|| rng.vec3(12.0)),
        rotor_speeds: rng.next_u64().is_multiple_of(3).then_some(rotor),
    }
}

#[test]
fn controller_step_never_panics_and_stays_within_limits() {
    let n = steps();
    for (links, seed) in [(2usize, 1u64), (7, 2), (MAX_LINKS + 5, 3)] {
        let m = model(links);
        let r = *m.rotors();
        let mut rng = Rng(0x2545_F491_4F6C_DD1D ^ seed);
        for (compensate, form) in [(true, TauForm::Exact), (false, TauForm::Paper)] {
            let cfg = ControllerConfig {
                compensate,
                form,
                reject_unmodelled: compensate,
                ..ControllerConfig::default()
            };
            let mut c = Controller::new(&m, &gains(), cfg).expect("valid controller");
            let (mut refused, mut nominal) = (0usize, 0usize);
            for i in 0..n / 2 {
                // Runs of plausible steps between fuzzed ones keep the filters warm.
                let meas = if i % 4 == 0 {
                    measurement(&mut rng)
                } else {
                    Measurement {
                        euler: Vec3::new(0.05, -0.03, 0.2),
                        ..hover(&mut rng)
                    }
                };
                let sp = Setpoint {
                    position_n: rng.vec3(1.0),
                    yaw: rng.float(3.0),
                    ..Setpoint::default()
                };
                let out = c.step(&meas, &sp);
                for w in out.rotor_speeds.into_iter().take(r.count()) {
                    assert!(
                        w.is_finite() && w >= r.min_speed && w <= r.max_speed,
                        "step {i}: rotor speed {w} for {meas:?}"
                    );
                }
                assert!(out.thrust.is_finite());
                if out.status.has(ControlStatus::INPUT_REJECTED)
                    || out.status.has(ControlStatus::GIMBAL_LOCK)
                    || out.status.has(ControlStatus::NUMERIC_FAULT)
                {
                    refused += 1;
                    assert_eq!(&out.rotor_speeds, c.hover_speeds());
                } else {
                    nominal += 1;
                }
            }
            assert!(
                refused > 0 && nominal > 0,
                "{refused} refused, {nominal} nominal"
            );
        }
    }
}

fn hover(rng: &mut Rng) -> Measurement {
    let mut q = [0.0; MAX_LINKS];
    for v in q.iter_mut() {
        *v = 0.3 * (2.0 * rng.unit() - 1.0);
    }
    Measurement {
        position_n: Vec3::new(0.01, -0.02, 0.0),
        velocity_n: Vec3::zeros(),
        euler: Vec3::zeros(),
        omega_b: Vec3::new(0.01, 0.0, -0.01),
        q,
        qd: [0.0; MAX_LINKS],
        qdd: None,
        specific_force_b: Some(Vec3::new(0.0, 0.0, -9.81)),
        rotor_speeds: None,
    }
}

#[test]
fn estimator_update_never_panics_and_refuses_or_stays_finite() {
    let n = steps();
    let m = model(3);
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut est = DisturbanceEstimator::new(&m, 1e-3, TauForm::Exact, EstimatorNoise::default())
        .expect("valid estimator");
    for i in 0..n {
        let meas = measurement(&mut rng);
        // A refused input is fine; an accepted one must give a finite estimate.
        if let Ok(e) = est.update(&meas) {
            let d = e.disturbance;
            assert!(
                d.f_dis_n
                    .iter()
                    .chain(d.tau_dis_b.iter())
                    .all(|v| v.is_finite()),
                "step {i}: non-finite estimate {e:?} for {meas:?}"
            );
        }
    }
}
