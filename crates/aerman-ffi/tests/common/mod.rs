//! Helpers shared by the integration tests: the benches' fixtures in the C
//! ABI's types.
// Test code: out-of-range indices and failed unwraps are test failures.
#![allow(dead_code, unsafe_code, clippy::indexing_slicing, clippy::unwrap_used)]

use aerman_core::control::{GainMatrix, Setpoint};
use aerman_core::estimator::Measurement;
use aerman_core::{Mat3, Model, Vec3};
use aerman_ffi::*;

/// An f64 of the fixtures in the ABI's scalar (`f32` with the feature
/// `f32`: rounded to nearest).
#[allow(clippy::unnecessary_cast)]
pub fn r(x: f64) -> Real {
    x as Real
}

/// An f64 array in the ABI's scalar.
pub fn rs<const N: usize>(a: &[f64; N]) -> [Real; N] {
    a.map(r)
}

pub fn a3(v: &Vec3) -> [Real; 3] {
    [r(v.x), r(v.y), r(v.z)]
}

/// Row-major.
pub fn a9(m: &Mat3) -> [Real; 9] {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for c in 0..3 {
            out[3 * i + c] = r(m[(i, c)]);
        }
    }
    out
}

pub fn params(m: &Model) -> AermanModelParams {
    let empty = AermanLink {
        a: 0.0,
        alpha: 0.0,
        d: 0.0,
        theta_offset: 0.0,
        mass: 0.0,
        com: [0.0; 3],
        inertia: [0.0; 9],
        has_placement: 0,
        placement_rotation: [0.0; 9],
        placement_translation: [0.0; 3],
    };
    let mut links = [empty; AERMAN_MAX_LINKS];
    for (dst, l) in links.iter_mut().zip(m.links()) {
        *dst = AermanLink {
            a: r(l.a),
            alpha: r(l.alpha),
            d: r(l.d),
            theta_offset: r(l.theta_offset),
            mass: r(l.mass),
            com: a3(&l.com_j),
            inertia: a9(&l.inertia_j),
            has_placement: u32::from(l.placement.is_some()),
            placement_rotation: l.placement.map_or([0.0; 9], |p| a9(&p.rotation)),
            placement_translation: l.placement.map_or([0.0; 3], |p| a3(&p.translation)),
        };
    }
    let ro = m.rotors();
    AermanModelParams {
        gravity: r(m.gravity()),
        uav_mass: r(m.uav().mass),
        uav_inertia: a9(&m.uav().inertia_b),
        rotor_arm_length: r(ro.arm_length),
        rotor_thrust_coeff: r(ro.thrust_coeff),
        rotor_torque_coeff: r(ro.torque_coeff),
        rotor_min_speed: r(ro.min_speed),
        rotor_max_speed: r(ro.max_speed),
        base_position: a3(m.base_position_b()),
        base_rotation: a9(m.base_rotation_b()),
        n_links: m.n_links() as u32,
        links,
        rotor_time_constant: r(ro.time_constant),
        rotor_slew_rate: if ro.slew_rate.is_finite() {
            r(ro.slew_rate)
        } else {
            0.0
        },
        rotor_count: 0,
        rotors: [AermanRotor::default(); AERMAN_MAX_ROTORS],
    }
}

pub fn gains(k: &GainMatrix) -> AermanGains {
    let mut g = AermanGains { k: [0.0; 72] };
    for i in 0..6 {
        for c in 0..12 {
            g.k[12 * i + c] = r(k[(i, c)]);
        }
    }
    g
}

pub fn measurement(m: &Measurement, n: usize) -> AermanMeasurement {
    AermanMeasurement {
        position: a3(&m.position_n),
        velocity: a3(&m.velocity_n),
        euler: a3(&m.euler),
        body_rate: a3(&m.omega_b),
        q: rs(&m.q),
        qd: rs(&m.qd),
        qdd: rs(&m.qdd.unwrap_or([0.0; AERMAN_MAX_LINKS])),
        specific_force: m.specific_force_b.map(|f| a3(&f)).unwrap_or([0.0; 3]),
        rotor_speeds: rs(&m.rotor_speeds.unwrap_or([0.0; AERMAN_MAX_ROTORS])),
        n_joints: n as u32,
        has_qdd: m.qdd.is_some() as u32,
        has_specific_force: m.specific_force_b.is_some() as u32,
        has_rotor_speeds: m.rotor_speeds.is_some() as u32,
    }
}

pub fn setpoint(s: &Setpoint) -> AermanSetpoint {
    AermanSetpoint {
        position: a3(&s.position_n),
        velocity: a3(&s.velocity_n),
        accel: a3(&s.accel_n),
        yaw: r(s.yaw),
        yaw_rate: r(s.yaw_rate),
        yaw_accel: r(s.yaw_accel),
    }
}

pub fn c_default_config() -> AermanConfig {
    let mut c = std::mem::MaybeUninit::<AermanConfig>::uninit();
    // SAFETY: a valid, writable out-pointer; `aerman_config_default`
    // initialises it fully when it returns OK (asserted).
    unsafe {
        assert_eq!(aerman_config_default(c.as_mut_ptr()), AermanCode::Ok);
        c.assume_init()
    }
}

/// A zeroed (not initialised) controller state on the heap.
pub fn zeroed_state() -> Box<AermanController> {
    Box::new(AermanController {
        words: [0; AERMAN_CONTROLLER_WORDS],
    })
}

/// A controller initialised for `model` with the PD gains and the defaults.
pub fn init(model: &Model) -> Box<AermanController> {
    let mut st = zeroed_state();
    let p = params(model);
    let g = gains(&aerman_benches::pd_gains());
    let c = c_default_config();
    let mut err = AermanError {
        field: AERMAN_FIELD_NONE,
        link: 0,
        option: AERMAN_CONFIG_OPTION_NONE,
        kind: AERMAN_ERROR_KIND_NONE,
    };
    // SAFETY: every pointer is valid for its type.
    let code = unsafe { aerman_controller_init(&mut *st, &p, &g, &c, &mut err) };
    assert_eq!(code, AermanCode::Ok, "{err:?}");
    st
}

/// One FFI step.
pub fn step(
    st: &mut AermanController,
    m: &AermanMeasurement,
    s: &AermanSetpoint,
) -> (AermanCode, AermanOutput) {
    let mut out = std::mem::MaybeUninit::<AermanOutput>::uninit();
    // SAFETY: valid pointers; `out` is fully written whenever the code is
    // OK or SAFE_COMMAND (the only codes for valid pointers, asserted).
    unsafe {
        let code = aerman_controller_step(st, m, s, out.as_mut_ptr());
        assert!(
            matches!(code, AermanCode::Ok | AermanCode::SafeCommand),
            "{code:?}"
        );
        (code, out.assume_init())
    }
}
