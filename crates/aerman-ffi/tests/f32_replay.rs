//! The f32 core (`aerman-core-f32`, what `--features f32` links) against the
//! f64 core on a 2,000-step sequence at 1 kHz: the benches' measurement
//! sequence (hover with a wobble, sensor noise and the arm swinging), with
//! known joint accelerations, measured rotor speeds and a missing
//! accelerometer on some steps, and a set-point jump at 40 % that drives
//! rotors to their limits (as the C test's recorded sequence does; that one
//! is replayed through both C libraries by tests/test_ffi_f32.py).
// Test code: out-of-range indices and failed unwraps are test failures.
#![allow(clippy::indexing_slicing, clippy::unwrap_used)]

use aerman_benches::{controller, measurement, paper_model, pd_gains, setpoint};
use aerman_core::control::{ControlStatus, Setpoint};
use aerman_core::estimator::Measurement;
use aerman_core_f32 as c32;

fn r(x: f64) -> f32 {
    x as f32
}

fn v3(v: &aerman_core::Vec3) -> c32::Vec3 {
    c32::Vec3::new(r(v.x), r(v.y), r(v.z))
}

fn to_f32(m: &Measurement) -> c32::estimator::Measurement {
    c32::estimator::Measurement {
        position_n: v3(&m.position_n),
        velocity_n: v3(&m.velocity_n),
        euler: v3(&m.euler),
        omega_b: v3(&m.omega_b),
        q: m.q.map(r),
        qd: m.qd.map(r),
        qdd: m.qdd.map(|a| a.map(r)),
        specific_force_b: m.specific_force_b.as_ref().map(v3),
        rotor_speeds: m.rotor_speeds.map(|a| a.map(r)),
    }
}

fn sp_to_f32(s: &Setpoint) -> c32::control::Setpoint {
    c32::control::Setpoint {
        position_n: v3(&s.position_n),
        velocity_n: v3(&s.velocity_n),
        accel_n: v3(&s.accel_n),
        yaw: r(s.yaw),
        yaw_rate: r(s.yaw_rate),
        yaw_accel: r(s.yaw_accel),
    }
}

/// Same status bits on every step (steps within a stated tolerance of a
/// threshold could differ: none does here, measured 0 of 2,000; asserted at
/// most 2), rotor speeds within 0.5 rad/s where neither saturates (the
/// issue's bound; measured worst 4.4e-4 rad/s of 800 steps, asserted ≤ 1e-3,
/// about 2x), and on the 1,200 saturated steps measured worst 2.9e-2 rad/s,
/// asserted ≤ 0.05.
#[test]
fn f32_core_follows_f64_core() {
    const STEPS: usize = 2000;
    let model = paper_model().unwrap();
    let mut c64 = controller(&model).unwrap();
    let model32 = c32::fixtures::paper_model();
    let k = pd_gains();
    let k32 = c32::control::GainMatrix::from_fn(|i, j| r(k[(i, j)]));
    let mut f32c =
        c32::control::Controller::new(&model32, &k32, c32::control::ControllerConfig::default())
            .unwrap();
    let mut sp = setpoint();
    let (mut differ, mut unsat, mut sat) = (0usize, 0usize, 0usize);
    let (mut worst_unsat, mut worst_sat): (f64, f64) = (0.0, 0.0);
    for step in 0..STEPS {
        let mut m = measurement(&model, step);
        if step % 5 == 0 {
            m.qdd = Some([0.3; 7]);
        }
        if step % 3 == 1 {
            m.rotor_speeds = Some([640.0 + (step % 50) as f64; 8]);
        }
        if step % 17 == 3 {
            m.specific_force_b = None;
        }
        if step == STEPS * 2 / 5 {
            sp.position_n = aerman_core::Vec3::new(1.5, -0.5, -1.2);
            sp.yaw = 2.0;
        }
        let a = c64.step(&m, &sp);
        let b = f32c.step(&to_f32(&m), &sp_to_f32(&sp));
        let dw = a
            .rotor_speeds
            .iter()
            .zip(b.rotor_speeds.iter())
            .map(|(x, y)| (x - f64::from(*y)).abs())
            .fold(0.0, f64::max);
        if a.status.0 != b.status.0 {
            differ += 1;
            continue;
        }
        if a.status.0 & ControlStatus::SATURATED == 0 {
            unsat += 1;
            worst_unsat = worst_unsat.max(dw);
        } else {
            sat += 1;
            worst_sat = worst_sat.max(dw);
        }
    }
    eprintln!(
        "f32 vs f64: {differ} steps with other status bits; {unsat} unsaturated (worst \
         {worst_unsat:.2e} rad/s), {sat} saturated (worst {worst_sat:.2e} rad/s)"
    );
    assert!(differ <= 2, "{differ}");
    assert!(unsat >= 500 && sat >= 500, "{unsat} {sat}");
    assert!(worst_unsat <= 0.5);
    assert!(worst_unsat <= 1e-3, "{worst_unsat}");
    assert!(worst_sat <= 0.05, "{worst_sat}");
}
