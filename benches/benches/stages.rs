//! Criterion benches of each stage of the estimate-and-control step, for the
//! paper's 2-link arm and a 7-link arm (f64; the core has no f32 build).
//!
//! `cargo bench -p aerman-benches` (all), or e.g.
//! `cargo bench -p aerman-benches -- step/paper2`. Not run in CI.
//!
//! Stages:
//! - `kinematics_inertia`: DH forward kinematics with rates and accelerations
//!   (`ArmKinematics::update`) and eq15-eq17 (`InertiaParams::from_kinematics`);
//! - `kalman`: the estimator's filter work, as `DisturbanceEstimator::update`
//!   does it: predict all chains (3 body-rate, 3 position, n joint), the
//!   gyro, motion-capture, accelerometer and encoder updates, and the model
//!   pseudo-measurement updates;
//! - `model_accelerations`: the 6×6 Cholesky solve of the coupled dynamics;
//! - `disturbance`: eq20/eq21 (`Disturbance::compute`, paper and exact form);
//! - `estimator`: the whole `DisturbanceEstimator::update`;
//! - `allocation`: eq22 with limits (`Allocator::allocate`), for a demand
//!   within the limits and (`allocation_saturated`) one that needs the exact
//!   prioritised fallback;
//! - `step`: the whole `Controller::step` (estimator, control law,
//!   allocation). The control law alone is not public in the core; its cost
//!   is `step − estimator`.

use aerman_benches::{controller, measurement, sequence, setpoint, Arm};
use aerman_core::allocation::{Allocator, Wrench};
use aerman_core::arm::ArmKinematics;
use aerman_core::disturbance::{BodyMotion, Disturbance, TauForm};
use aerman_core::dynamics::model_accelerations;
use aerman_core::estimator::{DisturbanceEstimator, EstimatorNoise};
use aerman_core::inertia::InertiaParams;
use aerman_core::kalman::ChainBank;
use aerman_core::nalgebra::SVector;
use aerman_core::rotation::EulerTrig;
use aerman_core::{Vec3, MAX_LINKS};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn stages(c: &mut Criterion) {
    for arm in Arm::ALL {
        let Ok(model) = arm.model() else {
            return;
        };
        let name = arm.name();
        let n = model.n_links();
        let q: Vec<f64> = (0..n).map(|j| 0.3 - 0.2 * j as f64).collect();
        let qd: Vec<f64> = (0..n).map(|j| 0.5 + 0.1 * j as f64).collect();
        let qdd: Vec<f64> = (0..n).map(|j| -1.0 + 0.4 * j as f64).collect();

        let mut kin = ArmKinematics::default();
        c.bench_function(&format!("kinematics_inertia/{name}"), |b| {
            b.iter(|| {
                let r = kin.update(&model, black_box(&q), black_box(&qd), Some(black_box(&qdd)));
                black_box(r.is_ok());
                black_box(InertiaParams::from_kinematics(&model, &kin))
            })
        });

        let noise = EstimatorNoise::default();
        // The estimator's filters: three banks of identically measured axes
        // (body rates and NED axes with a bias state, the joints).
        let mut rate = ChainBank::<4, 3>::with_bias(
            1e-3,
            noise.jerk_angular,
            noise.bias_angular,
            [1e2, 1e2, 1e2, 1.0],
        );
        let mut pos = ChainBank::<4, 3>::with_bias(
            1e-3,
            noise.jerk_linear,
            noise.bias_linear,
            [1e2, 1e2, 1e2, 1.0],
        );
        let mut joints = ChainBank::<3, MAX_LINKS>::new(1e-3, noise.jerk_joint, [1e2; 3]);
        let h_rate = SVector::<f64, 4>::new(0.0, 1.0, 0.0, -1.0);
        let h_pos = SVector::<f64, 4>::new(0.0, 0.0, 1.0, -1.0);
        c.bench_function(&format!("kalman/{name}"), |b| {
            b.iter(|| {
                let z3 = [black_box(0.01); 3];
                let zj = [black_box(0.01); MAX_LINKS];
                rate.predict();
                pos.predict();
                joints.predict();
                let zn = zj.get(..n).unwrap_or(&[]);
                // Every update runs (`&`, not `&&`); the faults are kept.
                let applied = rate.update(0, &z3, 9e-6).is_ok()
                    & rate.update_row(&h_rate, &z3, 0.04).is_ok()
                    & pos.update(0, &z3, 1e-6).is_ok()
                    & pos.update(1, &z3, 1e-4).is_ok()
                    & pos.update(2, &z3, 4e-4).is_ok()
                    & pos.update_row(&h_pos, &z3, 0.04).is_ok()
                    & joints.update(0, zn, 2.5e-7).is_ok()
                    & joints.update(1, zn, 1e-4).is_ok();
                black_box(applied);
                black_box(rate.x[0].x + pos.x[0].x)
            })
        });

        let Ok(()) = kin.update(&model, &q, &qd, Some(&qdd)) else {
            return;
        };
        let ip = InertiaParams::from_kinematics(&model, &kin);
        let rot = EulerTrig::new(&Vec3::new(0.05, -0.03, 0.4)).rotation();
        let w = Vec3::new(0.2, -0.1, 0.05);
        c.bench_function(&format!("model_accelerations/{name}"), |b| {
            b.iter(|| {
                black_box(model_accelerations(
                    &model,
                    black_box(&ip),
                    &rot,
                    black_box(&w),
                    50.0,
                    &Vec3::new(0.1, -0.2, 0.01),
                ))
            })
        });

        let motion = BodyMotion {
            rot_nb: rot,
            omega_b: w,
            omega_dot_b: Vec3::new(0.5, 0.2, -0.1),
            v_dot_n: Vec3::new(0.1, 0.0, -0.2),
        };
        for form in [TauForm::Paper, TauForm::Exact] {
            let f = if form == TauForm::Paper {
                "paper"
            } else {
                "exact"
            };
            c.bench_function(&format!("disturbance_{f}/{name}"), |b| {
                b.iter(|| {
                    black_box(Disturbance::compute(
                        &model,
                        black_box(&ip),
                        black_box(&motion),
                        form,
                    ))
                })
            });
        }

        let seq = sequence(&model, 1000);
        if let Ok(mut est) = DisturbanceEstimator::new(&model, 1e-3, TauForm::Paper, noise) {
            let mut it = seq.iter().cycle();
            c.bench_function(&format!("estimator/{name}"), |b| {
                b.iter(|| {
                    let m = it.next().copied().unwrap_or_else(|| measurement(&model, 0));
                    let mut m = m;
                    m.rotor_speeds = Some([820.0; 8]);
                    black_box(est.update(black_box(&m)).is_ok())
                })
            });
        }

        let alloc = Allocator::new(model.rotors());
        let demand = Wrench {
            thrust: 49.0,
            torque_b: Vec3::new(0.3, -0.2, 0.02),
        };
        c.bench_function(&format!("allocation/{name}"), |b| {
            b.iter(|| black_box(alloc.allocate(black_box(&demand))))
        });
        // A roll/pitch demand the minimum-norm allocation cannot meet within
        // the rotor limits: the exact prioritised fallback runs.
        let hard = Wrench {
            thrust: 49.0,
            torque_b: Vec3::new(-6.0, -3.2, 0.27),
        };
        c.bench_function(&format!("allocation_saturated/{name}"), |b| {
            b.iter(|| black_box(alloc.allocate(black_box(&hard))))
        });

        if let Ok(mut ctl) = controller(&model) {
            let sp = setpoint();
            let mut it = seq.iter().cycle();
            c.bench_function(&format!("step/{name}"), |b| {
                b.iter(|| {
                    let m = it.next().copied().unwrap_or_else(|| measurement(&model, 0));
                    black_box(ctl.step_ref(black_box(&m), &sp).rotor_speeds)
                })
            });
        }
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
