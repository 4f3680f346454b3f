//! The `#[repr(C)]` types of the C ABI.
//!
//! Inputs ([`AermanModelParams`], [`AermanGains`], [`AermanConfig`],
//! [`AermanMeasurement`], [`AermanSetpoint`]) hold only `AermanReal` (`double`; `float` with the
//! feature `f32`) and
//! `uint32_t`, so every bit pattern is a valid input; flags are `uint32_t`
//! (0 = false, anything else = true). Outputs report errors with the core's
//! own enums ([`Field`], [`Input`], [`ConfigOption`], [`ErrorKind`], named
//! `AermanField`, ... in C) stored as `int32_t`, so that 0 can mean "none"
//! (the core's values start at 1).

use aerman_core::control::{Controller, MAX_DELAY_STEPS};
/// The scalar of every real number in this ABI (`AermanReal` in C): `f64`,
/// or `f32` with the feature `f32`.
pub use aerman_core::Real;
use core::mem::{align_of, size_of};

pub use aerman_core::allocation::Saturation;
pub use aerman_core::control::ControlStatus;
pub use aerman_core::estimator::EstimatorNoise;
pub use aerman_core::{ConfigOption, ErrorKind, Field, Input};

/// Largest number of arm links (the size of the joint arrays).
pub const AERMAN_MAX_LINKS: usize = 7;
/// Largest number of rotors (the size of the rotor arrays; a model uses
/// its rotor count of them, the rest are zero).
pub const AERMAN_MAX_ROTORS: usize = 8;
/// `lost_axes` bit: roll torque cannot be delivered.
pub const AERMAN_LOST_ROLL: u32 = aerman_core::allocation::lost::ROLL;
/// `lost_axes` bit: pitch torque cannot be delivered.
pub const AERMAN_LOST_PITCH: u32 = aerman_core::allocation::lost::PITCH;
/// `lost_axes` bit: hover thrust cannot be delivered.
pub const AERMAN_LOST_THRUST: u32 = aerman_core::allocation::lost::THRUST;
/// `lost_axes` bit: yaw torque cannot be delivered.
pub const AERMAN_LOST_YAW: u32 = aerman_core::allocation::lost::YAW;
/// Largest `AermanConfig.delay_steps`.
pub const AERMAN_MAX_DELAY_STEPS: usize = 32;
/// Size in bytes of an `AermanController` (checked at compile time to hold
/// the Rust state). (The headers write it from `cbindgen.toml`: it differs
/// between the f64 and the f32 build.)
#[cfg(not(feature = "f32"))]
pub const AERMAN_CONTROLLER_SIZE: usize = 16384;
/// Size in bytes of an `AermanController` in the f32 build (checked at
/// compile time to hold the Rust state).
#[cfg(feature = "f32")]
pub const AERMAN_CONTROLLER_SIZE: usize = 8192;
/// Required alignment in bytes of an `AermanController`.
pub const AERMAN_CONTROLLER_ALIGN: usize = 8;
/// `AermanController` is this many 64-bit words (hence 8-byte aligned).
pub const AERMAN_CONTROLLER_WORDS: usize = AERMAN_CONTROLLER_SIZE / 8;

/// `AermanError.field`: no model parameter (else an `AermanField`).
pub const AERMAN_FIELD_NONE: i32 = 0;
/// `AermanOutput.error_input`: no input (else an `AermanInput`).
pub const AERMAN_INPUT_NONE: i32 = 0;
/// `AermanOutput.error_input`: `AermanMeasurement.n_joints` differs from the
/// model's link count.
pub const AERMAN_INPUT_N_JOINTS: i32 = 100;
/// `AermanError.option`: no option (else an `AermanConfigOption`).
pub const AERMAN_CONFIG_OPTION_NONE: i32 = 0;
/// `.kind` / `.error_kind`: nothing wrong (else an `AermanErrorKind`).
pub const AERMAN_ERROR_KIND_NONE: i32 = 0;

const _: () = {
    assert!(AERMAN_MAX_LINKS == aerman_core::MAX_LINKS);
    assert!(AERMAN_MAX_ROTORS == aerman_core::allocation::MAX_ROTORS);
    assert!(AERMAN_MAX_DELAY_STEPS == MAX_DELAY_STEPS);
    assert!(size_of::<State>() <= AERMAN_CONTROLLER_SIZE);
    assert!(align_of::<State>() <= AERMAN_CONTROLLER_ALIGN);
    assert!(align_of::<AermanController>() == AERMAN_CONTROLLER_ALIGN);
    assert!(size_of::<AermanController>() == AERMAN_CONTROLLER_SIZE);
};

/// What a function did. Every function returns one.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AermanCode {
    /// Done. For a step: a regular command (status bits may still report
    /// saturation or limits).
    Ok = 0,
    /// A required pointer was NULL; nothing was read or written.
    NullPointer = 1,
    /// A pointer was not aligned for its type; nothing was read or written.
    Misaligned = 2,
    /// The controller was not initialised by `aerman_controller_init` (or
    /// its last init failed).
    NotInitialised = 3,
    /// The model parameters were refused; see `AermanError.field`, `.link`, `.kind`.
    InvalidModel = 4,
    /// The gain matrix holds NaN or infinite values
    /// (`AermanError.option` is `AERMAN_CONFIG_OPTION_GAINS`).
    InvalidGains = 5,
    /// Another option was refused; see `AermanError.option`, `.kind`.
    InvalidConfig = 6,
    /// The step wrote the safe hover command (input refused, gimbal lock or
    /// numeric fault); `AermanOutput.status` and `.error_*` say why.
    SafeCommand = 7,
}

/// Why `aerman_controller_init` or `aerman_model_check` refused its input.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AermanError {
    /// The model parameter (an `AermanField`), for
    /// `AERMAN_CODE_INVALID_MODEL`; else `AERMAN_FIELD_NONE`.
    pub field: i32,
    /// 0-based link index for link fields, else -1.
    pub link: i32,
    /// The option (an `AermanConfigOption`), for `AERMAN_CODE_INVALID_CONFIG`
    /// / `_INVALID_GAINS`; else `AERMAN_CONFIG_OPTION_NONE`.
    pub option: i32,
    /// What is wrong (an `AermanErrorKind`), or `AERMAN_ERROR_KIND_NONE`.
    pub kind: i32,
}

/// One arm link: its joint and rigid-body inertia. The link frame is
/// `T = P Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha)` in the previous link's
/// frame (the arm base for the first link), `P` the placement when
/// `has_placement` is nonzero and the identity otherwise (a zeroed link
/// with a DH row is the DH form; a URDF joint is a placement with the DH
/// row zero).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanLink {
    /// DH `a`, m.
    pub a: Real,
    /// DH `alpha`, rad.
    pub alpha: Real,
    /// DH `d`, m.
    pub d: Real,
    /// Offset added to the joint angle, rad.
    pub theta_offset: Real,
    /// Mass, kg, ≥ 0 (a massless link has a zero inertia).
    pub mass: Real,
    /// CoM in the link frame, m.
    pub com: [Real; 3],
    /// Inertia about the CoM in the link frame, kg m², row-major.
    pub inertia: [Real; 9],
    /// Nonzero: `placement_rotation` and `placement_translation` are used.
    pub has_placement: u32,
    /// Rotation of the placement in the previous link's frame, row-major.
    pub placement_rotation: [Real; 9],
    /// Translation of the placement in the previous link's frame, m.
    pub placement_translation: [Real; 3],
}

/// One rotor of a general geometry (`AermanModelParams.rotor_count` > 0).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AermanRotor {
    /// Hub position in the body frame (FRD), m.
    pub position: [Real; 3],
    /// Unit thrust direction in the body frame; all zero = `[0, 0, -1]`.
    pub axis: [Real; 3],
    /// +1 or -1, the sign of the reaction torque (eq22's s_i); 0 = +1.
    pub spin: Real,
    /// This rotor's `c_T`, N/(rad/s)²; 0 = `rotor_thrust_coeff`.
    pub thrust_coeff: Real,
    /// This rotor's `c_tau`, N m/(rad/s)²; 0 = `rotor_torque_coeff`.
    pub torque_coeff: Real,
}

/// The platform: UAV, rotors (eq22 hexarotor or a general geometry) and
/// arm. Validated by
/// `aerman_controller_init` / `aerman_model_check`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanModelParams {
    /// `g`, m/s² (NED, +z down).
    pub gravity: Real,
    /// UAV mass `m_b`, kg.
    pub uav_mass: Real,
    /// UAV inertia about its CoM in the body frame, kg m², row-major.
    pub uav_inertia: [Real; 9],
    /// Rotor distance `d` from the centre, m.
    pub rotor_arm_length: Real,
    /// `c_T`, N/(rad/s)².
    pub rotor_thrust_coeff: Real,
    /// `c_tau`, N m/(rad/s)².
    pub rotor_torque_coeff: Real,
    /// rad/s.
    pub rotor_min_speed: Real,
    /// rad/s.
    pub rotor_max_speed: Real,
    /// Origin of the arm's base frame in the body frame, m.
    pub base_position: [Real; 3],
    /// Orientation of the arm's base frame in the body frame, row-major.
    pub base_rotation: [Real; 9],
    /// Number of links used, `1..=AERMAN_MAX_LINKS`.
    pub n_links: u32,
    /// Links; entries past `n_links` are ignored.
    pub links: [AermanLink; AERMAN_MAX_LINKS],
    /// Time constant of each rotor's first-order speed lag, s, ≥ 0;
    /// 0 = ideal rotors (the speed is the command).
    pub rotor_time_constant: Real,
    /// Largest rate of change of a rotor's speed, rad/s², > 0; 0 = no limit
    /// (so a zero-initialised struct means ideal rotors).
    pub rotor_slew_rate: Real,
    /// Number of rotors of a general geometry, 4..=`AERMAN_MAX_ROTORS`, in
    /// `rotors`; 0 = the eq22 hexarotor of `rotor_arm_length`.
    pub rotor_count: u32,
    /// The rotors; entries past `rotor_count` are ignored.
    pub rotors: [AermanRotor; AERMAN_MAX_ROTORS],
}

/// State-feedback gain of eq32, row-major 6×12: rows (ν1 x,y,z, ν2 φ,θ,ψ),
/// columns (e_p, e_v, e_Φ, e_Φ̇), each x,y,z / φ,θ,ψ.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanGains {
    pub k: [Real; 72],
}

/// Controller options; `aerman_config_default` fills the defaults. The
/// core checks them (ranges as documented at each field).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanConfig {
    /// Loop step, s, in (0, 1].
    pub dt: Real,
    /// Nonzero: compensate the estimated disturbance (eq24, eq28).
    pub compensate: u32,
    /// Nonzero: exact arm momentum for τ̂_dis; zero: eq21 as in the paper.
    pub exact: u32,
    /// The estimator's noise model (the core's `EstimatorNoise`); every
    /// figure positive and finite.
    pub noise: EstimatorNoise,
    /// Largest desired tilt, rad, in (0, 1.5).
    pub max_tilt: Real,
    /// Time constant of the filtered differences (desired attitude
    /// acceleration, rate of F̂_dis), s, ≥ 0.
    pub derivative_tau: Real,
    /// Time constant of the low-pass on the estimated acceleration fed
    /// forward into the desired attitude rate, s, ≥ 0.
    pub accel_tau: Real,
    /// Also cancel the estimator's unmodelled wrench (bias states, a
    /// disturbance observer) along with F̂_dis, τ̂_dis (needs `compensate`):
    /// 0 (default) = the model's default (`ControllerConfig::for_model`:
    /// off for ideal rotors, on when they lag, docs/reality.md#default),
    /// 2 = off, any other value = on.
    pub reject_unmodelled: u32,
    /// Known measurement latency in steps, ≤ `AERMAN_MAX_DELAY_STEPS`: the
    /// estimator's model is fed the command that was acting then.
    pub delay_steps: u32,
    /// Largest position error fed to the gain, m, > 0 (a far setpoint is
    /// approached at a bounded speed instead of overshooting).
    pub max_position_error: Real,
    /// Integral action on x, y, z and yaw, as a fraction of each axis'
    /// `k_p k_d` of the gain, in [0, 1); 0 = none (the paper's eq32: what a
    /// struct zeroed by hand gets; `aerman_config_default` gives 0.2).
    pub integral_gain: Real,
    /// Largest integral contribution per axis, m/s² (x, y, z) and rad/s²
    /// (yaw), ≥ 0; 0 = no integral. Default 2.0.
    pub integral_limit: Real,
    /// Nonzero: identify a payload inside the step (needs the specific
    /// force) and fly with its converged estimates
    /// (docs/derivations.md#payload); zero (default): as before.
    pub identify_payload: u32,
    /// The link holding the payload, 1-based; 0 = the last.
    pub payload_link: u32,
    /// Options of the estimator and of applying its estimates; read only
    /// with `identify_payload`.
    pub payload: crate::payload::AermanPayloadConfig,
    /// The `ω̇_b` terms of the compensation (the core's
    /// `compensate_angular_acceleration`, docs/reality.md#tried): 0
    /// (default) = the model's default (`ControllerConfig::for_model`:
    /// cancelled, as the paper, unless the rotors lag), 2 = cancelled
    /// always, any other value = not cancelled.
    pub skip_angular_acceleration: u32,
    /// The rotor-lag lead (the core's `rotor_lead_tau`,
    /// docs/derivations.md#lead), s: 0 (default) = the model's default
    /// (`ControllerConfig::for_model`: 0.02 s when the rotors are slower),
    /// negative = off, positive = that time constant.
    pub rotor_lead_tau: Real,
    /// Integral action on roll and pitch too (the core's `tilt_integral`,
    /// docs/derivations.md#tilt-integral): 0 (default) = the model's
    /// default (on when the rotors lag), 2 = off, any other value = on.
    pub tilt_integral: u32,
    /// The fraction of the unmodelled torque cancelled with
    /// `reject_unmodelled` (the core's `unmodelled_torque_fraction`), in
    /// [0, 1]: 0 (default) = the model's default (0.7 when the rotors lag,
    /// else 1), negative = none, positive = that fraction.
    pub unmodelled_torque_fraction: Real,
}

/// What the vehicle measures at one instant.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanMeasurement {
    /// NED position of the UAV's CoM, m.
    pub position: [Real; 3],
    /// NED velocity, m/s.
    pub velocity: [Real; 3],
    /// Euler angles (roll, pitch, yaw), rad.
    pub euler: [Real; 3],
    /// Gyro, body frame, rad/s.
    pub body_rate: [Real; 3],
    /// Joint angles, rad (first `n_joints` used).
    pub q: [Real; AERMAN_MAX_LINKS],
    /// Joint rates, rad/s.
    pub qd: [Real; AERMAN_MAX_LINKS],
    /// Known joint accelerations (planner), rad/s²; used if `has_qdd`.
    pub qdd: [Real; AERMAN_MAX_LINKS],
    /// Accelerometer specific force, body frame, m/s²; used if `has_specific_force`.
    pub specific_force: [Real; 3],
    /// Rotor speeds acting over the last step, rad/s; used if
    /// `has_rotor_speeds`, else the controller's own last command.
    pub rotor_speeds: [Real; AERMAN_MAX_ROTORS],
    /// Number of joints filled in; must equal the model's `n_links`.
    pub n_joints: u32,
    pub has_qdd: u32,
    pub has_specific_force: u32,
    pub has_rotor_speeds: u32,
}

/// Reference of one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AermanSetpoint {
    /// NED position, m.
    pub position: [Real; 3],
    /// NED velocity, m/s.
    pub velocity: [Real; 3],
    /// NED acceleration, m/s².
    pub accel: [Real; 3],
    /// Yaw, rad; its rate (rad/s) and acceleration (rad/s²).
    pub yaw: Real,
    pub yaw_rate: Real,
    pub yaw_accel: Real,
}

/// The command of one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanOutput {
    /// Rotor speeds, rad/s, rotor order, within [min_speed, max_speed] (a
    /// failed rotor at min_speed); entries past `rotor_count` are 0.
    pub rotor_speeds: [Real; AERMAN_MAX_ROTORS],
    /// The model's number of rotors.
    pub rotor_count: u32,
    /// `AERMAN_STATUS_*` bits (0 = nominal).
    pub status: u32,
    /// The refused input (an `AermanInput`, or `AERMAN_INPUT_N_JOINTS`) when
    /// `AERMAN_STATUS_INPUT_REJECTED` (or gimbal lock) is set, else
    /// `AERMAN_INPUT_NONE`.
    pub error_input: i32,
    /// What is wrong with it (an `AermanErrorKind`), or `AERMAN_ERROR_KIND_NONE`.
    pub error_kind: i32,
}

/// Everything the last step produced (all zero before the first step).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanDiagnostics {
    pub rotor_speeds: [Real; AERMAN_MAX_ROTORS],
    /// The safe hover command, rad/s.
    pub hover_speeds: [Real; AERMAN_MAX_ROTORS],
    /// The model's number of rotors.
    pub rotor_count: u32,
    /// Bit i set: rotor i healthy (`aerman_controller_set_rotor_health`).
    pub rotor_health: u32,
    /// `AERMAN_LOST_*` bits: the axes lost at hover with that health.
    pub lost_axes: u32,
    /// Outer-loop virtual input ν1, m/s², NED.
    pub nu1: [Real; 3],
    /// Attitude virtual input ν2, rad/s².
    pub nu2: [Real; 3],
    /// Desired attitude, its rate and acceleration.
    pub euler_d: [Real; 3],
    pub euler_rate_d: [Real; 3],
    pub euler_accel_d: [Real; 3],
    /// Demanded thrust, N.
    pub thrust: Real,
    /// Demanded body torque, N m, and its eq28 terms.
    pub torque: [Real; 3],
    pub torque_linearising: [Real; 3],
    pub torque_gyro: [Real; 3],
    pub torque_compensation: [Real; 3],
    /// Estimated F_dis (NED, N) and τ_dis (body, N m).
    pub f_dis_hat: [Real; 3],
    pub tau_dis_hat: [Real; 3],
    /// What allocation did not deliver (the core's `Saturation`).
    pub saturation: Saturation,
    /// The 12-state error (e_p, e_v, e_Φ, e_Φ̇).
    pub x: [Real; 12],
    /// As in `AermanOutput`.
    pub status: u32,
    pub error_input: i32,
    pub error_kind: i32,
    /// Rotor speeds the rotor model predicts delivered over the step, rad/s
    /// (the command itself for ideal rotors).
    pub delivered_speeds: [Real; AERMAN_MAX_ROTORS],
    /// Integral contributions used in the step: x, y, z in m/s² (NED, in
    /// ν1), yaw in rad/s² (in ν2).
    pub integral: [Real; 4],
}

/// Opaque controller state, allocated by the caller (static, stack or
/// embedded), written only by `aerman_controller_init`. Holds no pointers:
/// copying it copies the controller.
#[repr(C)]
pub struct AermanController {
    /// Opaque: never read or write these words directly.
    pub words: [u64; AERMAN_CONTROLLER_WORDS],
}

/// What lives inside an [`AermanController`].
#[repr(C)]
pub(crate) struct State {
    pub(crate) magic: u64,
    pub(crate) controller: Controller,
}

/// Marks an initialised state ("AERMAN" + layout version), mixed with the
/// size of the Rust state so that a library with another layout refuses it.
pub(crate) const MAGIC: u64 = 0x4145_524D_414E_0001 ^ (size_of::<State>() as u64);
