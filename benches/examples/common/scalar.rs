//! The benches' fixtures (`aerman_benches`: the PD gains, the set point,
//! the measurements) in the scalar of the core the including example names
//! as `crate::ac` (`aerman_core` or `aerman_core_f32`), for the examples of
//! both scalars.

use crate::ac::control::{GainMatrix, Setpoint};
use crate::ac::estimator::Measurement;
use crate::ac::{Real, Vec3};

/// `aerman_benches::pd_gains` in this build's scalar.
pub fn pd_gains() -> GainMatrix {
    let (kp, kd, kpa, kda) = (4.0, 4.0, 100.0, 20.0);
    GainMatrix::from_fn(|r, c| match (r, c) {
        (r, c) if r < 3 && c == r => -kp,
        (r, c) if r < 3 && c == r + 3 => -kd,
        (r, c) if r >= 3 && c == r + 3 => -kpa,
        (r, c) if r >= 3 && c == r + 6 => -kda,
        _ => 0.0,
    })
}

/// `aerman_benches::setpoint`: hold 1 m up at yaw 0.1 rad.
pub fn setpoint() -> Setpoint {
    Setpoint {
        position_n: Vec3::new(0.0, 0.0, -1.0),
        yaw: 0.1,
        ..Setpoint::default()
    }
}

pub fn v3(v: &aerman_core::Vec3) -> Vec3 {
    Vec3::new(v.x as Real, v.y as Real, v.z as Real)
}

/// A fixture measurement (f64) in this build's scalar.
pub fn convert(m: &aerman_core::estimator::Measurement) -> Measurement {
    Measurement {
        position_n: v3(&m.position_n),
        velocity_n: v3(&m.velocity_n),
        euler: v3(&m.euler),
        omega_b: v3(&m.omega_b),
        q: m.q.map(|x| x as Real),
        qd: m.qd.map(|x| x as Real),
        qdd: m.qdd.map(|a| a.map(|x| x as Real)),
        specific_force_b: m.specific_force_b.as_ref().map(v3),
        rotor_speeds: m.rotor_speeds.map(|a| a.map(|x| x as Real)),
    }
}
