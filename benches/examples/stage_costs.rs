//! The stages of the estimate-and-control step, each in its own
//! `#[inline(never)]` function `stage_<name>`, called `--calls N` times on
//! the inputs of `benches/benches/stages.rs`, so that callgrind's inclusive
//! cost of each function divided by N is the stage's instruction count:
//!
//! ```text
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/examples/stage_costs --arm paper --calls 1000 [--warmup 2000]
//! callgrind_annotate --inclusive=yes cg.out | grep stage_
//! ```
//! (`benches/compare.py` does that and prints the table.) Stages: DH
//! kinematics and eq15-eq17 (`kinematics_inertia`), the Kalman filter work of
//! the estimator (`kalman`), the coupled dynamics solve
//! (`model_accelerations`), eq20/eq21 (`disturbance`), the whole estimator
//! (`estimator`, which contains the four before; `estimator_transient`),
//! allocation within the limits (`allocation`) and saturated
//! (`allocation_saturated`), and the whole step, `Controller::step_ref`
//! (the output by reference, not copied) (`step`;
//! `step_transient`); the control law (eq32 position loop, eq24, eq28
//! attitude) is not public alone: it is `step − estimator − allocation`.
//!
//! The stateful stages (Kalman banks, estimator, step) first run `--warmup`
//! calls (default 2000) outside the `stage_` functions, so that their rows
//! are the nominal step: the Kalman banks' covariances frozen at their fixed
//! point (`aerman_core::kalman`, after 850-1650 steps). Three rows keep the
//! cost before that visible: `kalman_unfrozen` (the same banks, thawed
//! before every call by `set_covariance`, outside the stage: the covariance
//! work at the fixed point), and `estimator_transient` / `step_transient`
//! (every call on a copy, made outside the stage, of the estimator or
//! controller after 100 steps, given step 101's measurement: filters
//! converging, nothing frozen).

use aerman_benches::{controller, sequence, setpoint, Arm};
use aerman_core::allocation::{Allocator, Wrench, MAX_ROTORS};
use aerman_core::arm::ArmKinematics;
use aerman_core::control::Controller;
use aerman_core::disturbance::{BodyMotion, Disturbance, TauForm};
use aerman_core::dynamics::model_accelerations;
use aerman_core::estimator::{DisturbanceEstimator, EstimatorNoise, Measurement};
use aerman_core::inertia::InertiaParams;
use aerman_core::kalman::ChainBank;
use aerman_core::nalgebra::SVector;
use aerman_core::rotation::EulerTrig;
use aerman_core::{Model, Vec3, MAX_LINKS};
use std::hint::black_box;
use std::process::ExitCode;

#[inline(never)]
fn stage_kinematics_inertia(
    model: &Model,
    kin: &mut ArmKinematics,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> f64 {
    let ok = kin
        .update(model, black_box(q), black_box(qd), Some(black_box(qdd)))
        .is_ok();
    let ip = InertiaParams::from_kinematics(model, kin);
    black_box(ok);
    ip.r_oc_b.x
}

#[derive(Clone, Copy)]
struct Banks {
    rate: ChainBank<4, 3>,
    pos: ChainBank<4, 3>,
    joints: ChainBank<3, MAX_LINKS>,
}

#[inline(never)]
fn stage_kalman(b: &mut Banks, n: usize) -> f64 {
    kalman_work(b, n)
}

#[inline(never)]
fn stage_kalman_unfrozen(b: &mut Banks, n: usize) -> f64 {
    kalman_work(b, n) + 1.0
}

/// Thaw the banks (their covariance unchanged).
fn thaw(b: &mut Banks) {
    b.rate.set_covariance(b.rate.covariance());
    b.pos.set_covariance(b.pos.covariance());
    b.joints.set_covariance(b.joints.covariance());
}

/// One step of the estimator's Kalman work on the banks.
#[inline(always)]
fn kalman_work(b: &mut Banks, n: usize) -> f64 {
    let h_rate = SVector::<f64, 4>::new(0.0, 1.0, 0.0, -1.0);
    let h_pos = SVector::<f64, 4>::new(0.0, 0.0, 1.0, -1.0);
    let z3 = [black_box(0.01); 3];
    let zj = [black_box(0.01); MAX_LINKS];
    b.rate.predict();
    b.pos.predict();
    b.joints.predict();
    let zn = zj.get(..n).unwrap_or(&[]);
    let applied = b.rate.update(0, &z3, 9e-6).is_ok()
        & b.rate.update_row(&h_rate, &z3, 0.04).is_ok()
        & b.pos.update(0, &z3, 1e-6).is_ok()
        & b.pos.update(1, &z3, 1e-4).is_ok()
        & b.pos.update(2, &z3, 4e-4).is_ok()
        & b.pos.update_row(&h_pos, &z3, 0.04).is_ok()
        & b.joints.update(0, zn, 2.5e-7).is_ok()
        & b.joints.update(1, zn, 1e-4).is_ok();
    black_box(applied);
    b.rate.x[0].x + b.pos.x[0].x
}

#[inline(never)]
fn stage_model_accelerations(
    model: &Model,
    ip: &InertiaParams,
    rot: &aerman_core::Mat3,
    w: &Vec3,
) -> f64 {
    let r = model_accelerations(
        model,
        black_box(ip),
        rot,
        black_box(w),
        50.0,
        &Vec3::new(0.1, -0.2, 0.01),
    );
    black_box(&r);
    0.0
}

#[inline(never)]
fn stage_disturbance(model: &Model, ip: &InertiaParams, motion: &BodyMotion) -> f64 {
    let d = Disturbance::compute(model, black_box(ip), black_box(motion), TauForm::Paper);
    d.tau_dis_b.x
}

#[inline(never)]
fn stage_estimator(est: &mut DisturbanceEstimator, m: &Measurement) -> bool {
    est.update(black_box(m)).is_ok()
}

#[inline(never)]
fn stage_estimator_transient(est: &mut DisturbanceEstimator, m: &Measurement) -> f64 {
    est.update(black_box(m)).map_or(0.0, |e| e.omega_dot_b.x)
}

#[inline(never)]
fn stage_allocation(a: &Allocator, w: &Wrench) -> f64 {
    a.allocate(black_box(w)).0.iter().sum()
}

#[inline(never)]
fn stage_allocation_saturated(a: &Allocator, w: &Wrench) -> f64 {
    a.allocate(black_box(w)).0.iter().sum::<f64>() + 1.0
}

#[inline(never)]
fn stage_step(c: &mut Controller, m: &Measurement) -> f64 {
    c.step_ref(black_box(m), &setpoint())
        .rotor_speeds
        .iter()
        .sum()
}

#[inline(never)]
fn stage_step_transient(c: &mut Controller, m: &Measurement) -> f64 {
    c.step_ref(black_box(m), &setpoint())
        .rotor_speeds
        .iter()
        .sum::<f64>()
        + 1.0
}

/// The measurement of call `k` (the sequence cycled).
fn meas_at(seq: &[Measurement], k: usize) -> Measurement {
    seq.get(k % seq.len().max(1)).copied().unwrap_or_default()
}

/// `m` with the rotor speeds the estimator stages are given.
fn with_speeds(m: &Measurement) -> Measurement {
    Measurement {
        rotor_speeds: Some([820.0; MAX_ROTORS]),
        ..*m
    }
}

fn main() -> ExitCode {
    let mut arm = Arm::Paper;
    let mut calls = 1000usize;
    let mut warmup = 2000usize;
    let mut it = std::env::args().skip(1);
    while let Some(f) = it.next() {
        match (f.as_str(), it.next()) {
            ("--arm", Some(v)) => match Arm::parse(&v) {
                Some(a) => arm = a,
                None => {
                    eprintln!("stage_costs: unknown arm {v:?}");
                    return ExitCode::from(2);
                }
            },
            ("--calls", Some(v)) => match v.parse() {
                Ok(n) => calls = n,
                Err(e) => {
                    eprintln!("stage_costs: --calls: {e}");
                    return ExitCode::from(2);
                }
            },
            ("--warmup", Some(v)) => match v.parse() {
                Ok(n) => warmup = n,
                Err(e) => {
                    eprintln!("stage_costs: --warmup: {e}");
                    return ExitCode::from(2);
                }
            },
            _ => {
                eprintln!("stage_costs: usage: [--arm paper|seven] [--calls N] [--warmup W]");
                return ExitCode::from(2);
            }
        }
    }
    let Ok(model) = arm.model() else {
        return ExitCode::FAILURE;
    };
    let n = model.n_links();
    let q: Vec<f64> = (0..n).map(|j| 0.3 - 0.2 * j as f64).collect();
    let qd: Vec<f64> = (0..n).map(|j| 0.5 + 0.1 * j as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|j| -1.0 + 0.4 * j as f64).collect();
    let noise = EstimatorNoise::default();
    let mut banks = Banks {
        rate: ChainBank::<4, 3>::with_bias(
            1e-3,
            noise.jerk_angular,
            noise.bias_angular,
            [1e2, 1e2, 1e2, 1.0],
        ),
        pos: ChainBank::<4, 3>::with_bias(
            1e-3,
            noise.jerk_linear,
            noise.bias_linear,
            [1e2, 1e2, 1e2, 1.0],
        ),
        joints: ChainBank::<3, MAX_LINKS>::new(1e-3, noise.jerk_joint, [1e2; 3]),
    };
    let mut kin = ArmKinematics::default();
    if kin.update(&model, &q, &qd, Some(&qdd)).is_err() {
        return ExitCode::FAILURE;
    }
    let ip = InertiaParams::from_kinematics(&model, &kin);
    let rot = EulerTrig::new(&Vec3::new(0.05, -0.03, 0.4)).rotation();
    let w = Vec3::new(0.2, -0.1, 0.05);
    let motion = BodyMotion {
        rot_nb: rot,
        omega_b: w,
        omega_dot_b: Vec3::new(0.5, 0.2, -0.1),
        v_dot_n: Vec3::new(0.1, 0.0, -0.2),
    };
    let seq = sequence(&model, 1000);
    let (Ok(mut est), Ok(mut ctl)) = (
        DisturbanceEstimator::new(&model, 1e-3, TauForm::Paper, noise),
        controller(&model),
    ) else {
        return ExitCode::FAILURE;
    };
    let alloc = Allocator::new(model.rotors());
    let easy = Wrench {
        thrust: 49.0,
        torque_b: Vec3::new(0.3, -0.2, 0.02),
    };
    let hard = Wrench {
        thrust: 49.0,
        torque_b: Vec3::new(-6.0, -3.2, 0.27),
    };
    let mut sum = 0.0;
    // The transient copies: 100 steps in, nothing frozen yet.
    let (mut est_early, mut ctl_early) = (est, ctl);
    for k in 0..100 {
        let m = meas_at(&seq, k);
        sum += f64::from(u8::from(est_early.update(&with_speeds(&m)).is_ok()));
        sum += ctl_early
            .step(&m, &setpoint())
            .rotor_speeds
            .iter()
            .sum::<f64>();
    }
    // Their next measurement (each call repeats step 101).
    let m_early = meas_at(&seq, 100);
    // Warm-up, outside the `stage_` functions.
    let mut unfrozen = banks;
    for k in 0..warmup {
        let m = meas_at(&seq, k);
        sum += kalman_work(&mut banks, n) + kalman_work(&mut unfrozen, n);
        sum += f64::from(u8::from(est.update(&with_speeds(&m)).is_ok()));
        sum += ctl.step(&m, &setpoint()).rotor_speeds.iter().sum::<f64>();
    }
    let mut kin2 = ArmKinematics::default();
    for k in 0..calls {
        let m = meas_at(&seq, warmup + k);
        let me = with_speeds(&m);
        sum += stage_kinematics_inertia(&model, &mut kin2, &q, &qd, &qdd);
        sum += stage_kalman(&mut banks, n);
        thaw(&mut unfrozen);
        sum += stage_kalman_unfrozen(&mut unfrozen, n);
        sum += stage_model_accelerations(&model, &ip, &rot, &w);
        sum += stage_disturbance(&model, &ip, &motion);
        sum += f64::from(u8::from(stage_estimator(&mut est, &me)));
        let mut e = est_early;
        sum += stage_estimator_transient(&mut e, &with_speeds(&m_early));
        sum += stage_allocation(&alloc, &easy);
        sum += stage_allocation_saturated(&alloc, &hard);
        sum += stage_step(&mut ctl, &m);
        let mut c = ctl_early;
        sum += stage_step_transient(&mut c, &m_early);
    }
    println!(
        "arm={} calls={calls} warmup={warmup} checksum={sum:?}",
        arm.name()
    );
    ExitCode::SUCCESS
}
