//! The body of the `stage_costs` examples, in the scalar of the core the
//! including file names as `super::ac` (`aerman_core` or `aerman_core_f32`);
//! see `stage_costs.rs` for the stages and how to read them.

use super::ac::allocation::{Allocator, Wrench, MAX_ROTORS};
use super::ac::arm::ArmKinematics;
use super::ac::control::{Controller, ControllerConfig};
use super::ac::disturbance::{BodyMotion, Disturbance, TauForm};
use super::ac::dynamics::model_accelerations;
use super::ac::estimator::{DisturbanceEstimator, EstimatorNoise, Measurement};
use super::ac::inertia::InertiaParams;
use super::ac::kalman::ChainBank;
use super::ac::nalgebra::SVector;
use super::ac::rotation::EulerTrig;
use super::ac::{fixtures, Mat3, Model, Real, Vec3, MAX_LINKS};
use aerman_benches::{sequence, Arm};
use std::hint::black_box;
use std::process::ExitCode;

#[path = "scalar.rs"]
mod scalar;
use scalar::{convert, pd_gains, setpoint};

#[inline(never)]
fn stage_kinematics_inertia(
    model: &Model,
    kin: &mut ArmKinematics,
    q: &[Real],
    qd: &[Real],
    qdd: &[Real],
) -> Real {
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
fn stage_kalman(b: &mut Banks, n: usize) -> Real {
    kalman_work(b, n)
}

#[inline(never)]
fn stage_kalman_unfrozen(b: &mut Banks, n: usize) -> Real {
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
fn kalman_work(b: &mut Banks, n: usize) -> Real {
    let h_rate = SVector::<Real, 4>::new(0.0, 1.0, 0.0, -1.0);
    let h_pos = SVector::<Real, 4>::new(0.0, 0.0, 1.0, -1.0);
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
fn stage_model_accelerations(model: &Model, ip: &InertiaParams, rot: &Mat3, w: &Vec3) -> Real {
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
fn stage_disturbance(model: &Model, ip: &InertiaParams, motion: &BodyMotion) -> Real {
    let d = Disturbance::compute(model, black_box(ip), black_box(motion), TauForm::Paper);
    d.tau_dis_b.x
}

#[inline(never)]
fn stage_estimator(est: &mut DisturbanceEstimator, m: &Measurement) -> bool {
    est.update(black_box(m)).is_ok()
}

#[inline(never)]
fn stage_estimator_transient(est: &mut DisturbanceEstimator, m: &Measurement) -> Real {
    est.update(black_box(m)).map_or(0.0, |e| e.omega_dot_b.x)
}

#[inline(never)]
fn stage_allocation(a: &Allocator, w: &Wrench) -> Real {
    a.allocate(black_box(w)).0.iter().sum()
}

#[inline(never)]
fn stage_allocation_saturated(a: &Allocator, w: &Wrench) -> Real {
    a.allocate(black_box(w)).0.iter().sum::<Real>() + 1.0
}

#[inline(never)]
fn stage_step(c: &mut Controller, m: &Measurement) -> Real {
    c.step_ref(black_box(m), &setpoint())
        .rotor_speeds
        .iter()
        .sum()
}

#[inline(never)]
fn stage_step_transient(c: &mut Controller, m: &Measurement) -> Real {
    c.step_ref(black_box(m), &setpoint())
        .rotor_speeds
        .iter()
        .sum::<Real>()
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

pub fn main(prog: &str) -> ExitCode {
    let mut arm = Arm::Paper;
    let mut calls = 1000usize;
    let mut warmup = 2000usize;
    let mut it = std::env::args().skip(1);
    while let Some(f) = it.next() {
        match (f.as_str(), it.next()) {
            ("--arm", Some(v)) => match Arm::parse(&v) {
                Some(a) => arm = a,
                None => {
                    eprintln!("{prog}: unknown arm {v:?}");
                    return ExitCode::from(2);
                }
            },
            ("--calls", Some(v)) => match v.parse() {
                Ok(n) => calls = n,
                Err(e) => {
                    eprintln!("{prog}: --calls: {e}");
                    return ExitCode::from(2);
                }
            },
            ("--warmup", Some(v)) => match v.parse() {
                Ok(n) => warmup = n,
                Err(e) => {
                    eprintln!("{prog}: --warmup: {e}");
                    return ExitCode::from(2);
                }
            },
            _ => {
                eprintln!("{prog}: usage: [--arm paper|seven] [--calls N] [--warmup W]");
                return ExitCode::from(2);
            }
        }
    }
    let Ok(model64) = arm.model() else {
        return ExitCode::FAILURE;
    };
    let model = match arm {
        Arm::Paper => fixtures::paper_model(),
        Arm::Seven => fixtures::seven_link_model(),
    };
    let n = model.n_links();
    let q: Vec<Real> = (0..n).map(|j| 0.3 - 0.2 * j as Real).collect();
    let qd: Vec<Real> = (0..n).map(|j| 0.5 + 0.1 * j as Real).collect();
    let qdd: Vec<Real> = (0..n).map(|j| -1.0 + 0.4 * j as Real).collect();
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
    let seq: Vec<Measurement> = sequence(&model64, 1000).iter().map(convert).collect();
    let (Ok(mut est), Ok(mut ctl)) = (
        DisturbanceEstimator::new(&model, 1e-3, TauForm::Paper, noise),
        Controller::new(&model, &pd_gains(), ControllerConfig::for_model(&model)),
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
    let mut sum: Real = 0.0;
    // The transient copies: 100 steps in, nothing frozen yet.
    let (mut est_early, mut ctl_early) = (est, ctl);
    for k in 0..100 {
        let m = meas_at(&seq, k);
        sum += Real::from(u8::from(est_early.update(&with_speeds(&m)).is_ok()));
        sum += ctl_early
            .step(&m, &setpoint())
            .rotor_speeds
            .iter()
            .sum::<Real>();
    }
    // Their next measurement (each call repeats step 101).
    let m_early = meas_at(&seq, 100);
    // Warm-up, outside the `stage_` functions.
    let mut unfrozen = banks;
    for k in 0..warmup {
        let m = meas_at(&seq, k);
        sum += kalman_work(&mut banks, n) + kalman_work(&mut unfrozen, n);
        sum += Real::from(u8::from(est.update(&with_speeds(&m)).is_ok()));
        sum += ctl.step(&m, &setpoint()).rotor_speeds.iter().sum::<Real>();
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
        sum += Real::from(u8::from(stage_estimator(&mut est, &me)));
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
