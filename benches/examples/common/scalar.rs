//! The benches' fixtures (`aerman_benches`: the PD gains, the set point,
//! the measurements) in the scalar of the core the including example names
//! as `crate::ac` (`aerman_core` or `aerman_core_f32`), for the examples of
//! both scalars.

use crate::ac::control::{GainMatrix, Setpoint};
use crate::ac::estimator::Measurement;
use crate::ac::{Real, Vec3};

/// `aerman_benches::pd_gains` in this build's scalar (every gain exact in
/// f32).
pub fn pd_gains() -> GainMatrix {
    aerman_benches::pd_gains().map(|x| x as Real)
}

/// `aerman_benches::setpoint`: hold 1 m up at yaw 0.1 rad.
pub fn setpoint() -> Setpoint {
    Setpoint {
        position_n: Vec3::new(0.0, 0.0, -1.0),
        yaw: 0.1,
        ..Setpoint::default()
    }
}

/// An f64 vector in this build's scalar.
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
