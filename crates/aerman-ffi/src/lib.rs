//! # aerman-ffi
//!
//! The C ABI of `aerman-core` for firmware: one estimate-and-control step of
//! the aerial manipulator (disturbance estimator, eq32/eq24/eq28 control law,
//! eq22 allocation) into six rotor speeds, in memory the caller owns.
//!
//! - Every type crossing the boundary is `#[repr(C)]` plain data. Inputs hold
//!   only `double` and `uint32_t`, so every bit pattern is a valid input;
//!   flags are `uint32_t` (0 = false, anything else = true), not `bool`.
//! - The controller state [`AermanController`] is opaque but caller-allocated
//!   (`AERMAN_CONTROLLER_SIZE` bytes, 8-byte aligned): a static, a stack
//!   variable or a member of a larger struct. It holds no pointers, so it may
//!   be copied with `memcpy` and restored later.
//! - Every function checks its pointers (null or misaligned → a code, nothing
//!   written) and returns an [`AermanCode`]. None allocates, none unwinds, and
//!   bad numbers never abort: the core refuses them and the step returns the
//!   safe hover command with [`AermanCode::SafeCommand`].
//! - In the release profile (`panic = "abort"`) the crate is `#![no_std]`
//!   with its own panic handler, so the static library needs neither an
//!   allocator nor an unwinder; the core is written so that no panic path
//!   exists (the workspace denies `unwrap`, `expect`, `panic` and panicking
//!   indexing). Builds that unwind (tests, the dev profile) link `std`
//!   instead, because a `no_std` crate cannot provide unwinding.
//!
//! Units and frames are those of `aerman-core`: SI, NED inertial frame, FRD
//! body frame at the UAV's centre of mass, Euler Z-Y-X (roll, pitch, yaw).
//! Matrices are row-major.
#![no_std]
// The C ABI needs raw pointers; the workspace denies unsafe code everywhere
// else. Every unsafe block below carries a `// SAFETY:` comment.
#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

#[cfg(panic = "unwind")]
extern crate std;

use aerman_core::control::{
    ControlOutput, ControlStatus, Controller, ControllerConfig, GainMatrix, Setpoint,
    MAX_DELAY_STEPS,
};
use aerman_core::disturbance::TauForm;
use aerman_core::estimator::{EstimatorNoise, Measurement};
use aerman_core::{
    ConfigError, ConfigOption, ErrorKind, Field, Input, LinkParams, Mat3, Model, ModelError,
    RotorParams, UavParams, Vec3, MAX_LINKS,
};
use core::mem::{align_of, size_of};
use core::ptr;

/// Largest number of arm links (the size of the joint arrays).
pub const AERMAN_MAX_LINKS: usize = 7;
/// Number of rotors (eq22 order).
pub const AERMAN_N_ROTORS: usize = 6;
/// Largest `AermanConfig.delay_steps`.
pub const AERMAN_MAX_DELAY_STEPS: usize = 32;
/// Size in bytes of an `AermanController` (checked at compile time to hold
/// the Rust state).
pub const AERMAN_CONTROLLER_SIZE: usize = 12288;
/// Required alignment in bytes of an `AermanController`.
pub const AERMAN_CONTROLLER_ALIGN: usize = 8;
/// `AermanController` is this many 64-bit words (hence 8-byte aligned).
pub const AERMAN_CONTROLLER_WORDS: usize = AERMAN_CONTROLLER_SIZE / 8;

/// `AermanOutput.status` bit: allocation could not deliver the demanded wrench.
pub const AERMAN_STATUS_SATURATED: u32 = 1;
/// Status bit: the vertical thrust demand was raised to its floor.
pub const AERMAN_STATUS_THRUST_FLOOR: u32 = 1 << 1;
/// Status bit: the desired tilt was limited to `max_tilt`.
pub const AERMAN_STATUS_TILT_LIMITED: u32 = 1 << 2;
/// Status bit: the `asin` argument of the desired roll was clamped to [-1, 1].
pub const AERMAN_STATUS_ASIN_CLAMPED: u32 = 1 << 3;
/// Status bit: an input was refused; the output is the safe hover command.
pub const AERMAN_STATUS_INPUT_REJECTED: u32 = 1 << 4;
/// Status bit: measured pitch at ±π/2; the output is the safe hover command.
pub const AERMAN_STATUS_GIMBAL_LOCK: u32 = 1 << 5;
/// Status bit: something non-finite appeared inside the step; the controller
/// reset itself and the output is the safe hover command.
pub const AERMAN_STATUS_NUMERIC_FAULT: u32 = 1 << 6;

const _: () = {
    assert!(AERMAN_MAX_LINKS == MAX_LINKS);
    assert!(AERMAN_N_ROTORS == aerman_core::allocation::N_ROTORS);
    assert!(AERMAN_MAX_DELAY_STEPS == MAX_DELAY_STEPS);
    assert!(size_of::<State>() <= AERMAN_CONTROLLER_SIZE);
    assert!(align_of::<State>() <= AERMAN_CONTROLLER_ALIGN);
    assert!(align_of::<AermanController>() == AERMAN_CONTROLLER_ALIGN);
    assert!(size_of::<AermanController>() == AERMAN_CONTROLLER_SIZE);
    assert!(AERMAN_STATUS_SATURATED == ControlStatus::SATURATED);
    assert!(AERMAN_STATUS_THRUST_FLOOR == ControlStatus::THRUST_FLOOR);
    assert!(AERMAN_STATUS_TILT_LIMITED == ControlStatus::TILT_LIMITED);
    assert!(AERMAN_STATUS_ASIN_CLAMPED == ControlStatus::ASIN_CLAMPED);
    assert!(AERMAN_STATUS_INPUT_REJECTED == ControlStatus::INPUT_REJECTED);
    assert!(AERMAN_STATUS_GIMBAL_LOCK == ControlStatus::GIMBAL_LOCK);
    assert!(AERMAN_STATUS_NUMERIC_FAULT == ControlStatus::NUMERIC_FAULT);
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
    /// The gain matrix holds NaN or infinite values.
    InvalidGains = 5,
    /// The configuration was refused; see `AermanError.input`, `.kind`.
    InvalidConfig = 6,
    /// The step wrote the safe hover command (input refused, gimbal lock or
    /// numeric fault); `AermanOutput.status` and `.error_*` say why.
    SafeCommand = 7,
}

/// Which model parameter an error is about (0 = none).
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AermanField {
    None = 0,
    Gravity = 1,
    UavMass = 2,
    UavInertia = 3,
    RotorArmLength = 4,
    RotorThrustCoeff = 5,
    RotorTorqueCoeff = 6,
    RotorMinSpeed = 7,
    RotorMaxSpeed = 8,
    ArmBasePosition = 9,
    ArmBaseRotation = 10,
    ArmLinks = 11,
    LinkDh = 12,
    LinkMass = 13,
    LinkCom = 14,
    LinkInertia = 15,
}

/// Which input or option an error is about (0 = none).
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AermanInput {
    None = 0,
    Q = 1,
    Qd = 2,
    Qdd = 3,
    Euler = 4,
    BodyRate = 5,
    BodyRateDot = 6,
    VDot = 7,
    Position = 8,
    Velocity = 9,
    SpecificForce = 10,
    RotorSpeeds = 11,
    Setpoint = 12,
    Dt = 13,
    Noise = 14,
    /// The estimator's own state (numeric fault; it was reset).
    State = 15,
    /// `AermanMeasurement.n_joints` differs from the model's link count.
    NJoints = 100,
    /// `AermanConfig.max_tilt`.
    MaxTilt = 101,
    /// `AermanConfig.derivative_tau`.
    DerivativeTau = 102,
    /// `AermanGains.k`.
    Gains = 103,
    /// `AermanConfig.accel_tau`.
    AccelTau = 104,
    /// `AermanConfig.max_position_error`.
    MaxPositionError = 105,
    /// `AermanConfig.delay_steps`.
    DelaySteps = 106,
}

/// What is wrong (0 = nothing).
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AermanErrorKind {
    None = 0,
    /// NaN or infinite.
    NonFinite = 1,
    /// Must be strictly positive.
    NotPositive = 2,
    /// Matrix must be symmetric.
    NotSymmetric = 3,
    /// Matrix must be positive definite (and a physical inertia).
    NotPositiveDefinite = 4,
    /// Matrix must be a proper rotation.
    NotRotation = 5,
    /// Count outside `1..=AERMAN_MAX_LINKS`.
    BadCount = 6,
    /// Length does not match the model.
    WrongLength = 7,
    /// Outside its allowed range (measurements: |x| ≤ 1e6; options as
    /// documented at their fields), or a range whose upper end is not above
    /// its lower end.
    BadRange = 8,
    /// Pitch at ±π/2.
    GimbalLock = 9,
}

/// Why `aerman_controller_init` or `aerman_model_check` refused its input.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AermanError {
    /// The model parameter, for `AERMAN_CODE_INVALID_MODEL`.
    pub field: AermanField,
    /// 0-based link index for link fields, else -1.
    pub link: i32,
    /// The option, for `AERMAN_CODE_INVALID_CONFIG` / `_INVALID_GAINS`.
    pub input: AermanInput,
    pub kind: AermanErrorKind,
}

/// One arm link: standard DH row (`T = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha)`)
/// and rigid-body inertia.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanLink {
    /// DH `a`, m.
    pub a: f64,
    /// DH `alpha`, rad.
    pub alpha: f64,
    /// DH `d`, m.
    pub d: f64,
    /// Offset added to the joint angle, rad.
    pub theta_offset: f64,
    /// Mass, kg.
    pub mass: f64,
    /// CoM in the link frame, m.
    pub com: [f64; 3],
    /// Inertia about the CoM in the link frame, kg m², row-major.
    pub inertia: [f64; 9],
}

/// The platform: UAV, hex-rotor (eq22 layout) and arm. Validated by
/// `aerman_controller_init` / `aerman_model_check`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanModelParams {
    /// `g`, m/s² (NED, +z down).
    pub gravity: f64,
    /// UAV mass `m_b`, kg.
    pub uav_mass: f64,
    /// UAV inertia about its CoM in the body frame, kg m², row-major.
    pub uav_inertia: [f64; 9],
    /// Rotor distance `d` from the centre, m.
    pub rotor_arm_length: f64,
    /// `c_T`, N/(rad/s)².
    pub rotor_thrust_coeff: f64,
    /// `c_tau`, N m/(rad/s)².
    pub rotor_torque_coeff: f64,
    /// rad/s.
    pub rotor_min_speed: f64,
    /// rad/s.
    pub rotor_max_speed: f64,
    /// Origin of the arm's base frame in the body frame, m.
    pub base_position: [f64; 3],
    /// Orientation of the arm's base frame in the body frame, row-major.
    pub base_rotation: [f64; 9],
    /// Number of links used, `1..=AERMAN_MAX_LINKS`.
    pub n_links: u32,
    /// Links; entries past `n_links` are ignored.
    pub links: [AermanLink; AERMAN_MAX_LINKS],
}

/// State-feedback gain of eq32, row-major 6×12: rows (ν1 x,y,z, ν2 φ,θ,ψ),
/// columns (e_p, e_v, e_Φ, e_Φ̇), each x,y,z / φ,θ,ψ.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanGains {
    pub k: [f64; 72],
}

/// Estimator noise model (standard deviations per sample and jerk PSDs);
/// all must be positive and finite.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanNoise {
    /// Gyro, rad/s.
    pub gyro: f64,
    /// Accelerometer, m/s².
    pub accel: f64,
    /// Motion-capture position, m.
    pub position: f64,
    /// Motion-capture velocity, m/s.
    pub velocity: f64,
    /// Joint encoder, rad.
    pub encoder: f64,
    /// Joint rate, rad/s.
    pub joint_rate: f64,
    /// Model-predicted body angular acceleration, rad/s².
    pub model_omega_dot: f64,
    /// Model-predicted linear acceleration, m/s².
    pub model_v_dot: f64,
    /// Angular jerk PSD, rad²/s⁵.
    pub jerk_angular: f64,
    /// Linear jerk PSD, m²/s⁵.
    pub jerk_linear: f64,
    /// Joint jerk PSD, rad²/s⁵.
    pub jerk_joint: f64,
    /// PSD of the rate of the unmodelled angular acceleration, rad²/s⁵.
    pub bias_angular: f64,
    /// PSD of the rate of the unmodelled linear acceleration, m²/s⁵.
    pub bias_linear: f64,
}

/// Controller options; `aerman_config_default` fills the defaults.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanConfig {
    /// Loop step, s, in (0, 1].
    pub dt: f64,
    /// Nonzero: compensate the estimated disturbance (eq24, eq28).
    pub compensate: u32,
    /// Nonzero: exact arm momentum for τ̂_dis; zero: eq21 as in the paper.
    pub exact: u32,
    pub noise: AermanNoise,
    /// Largest desired tilt, rad, in (0, 1.5).
    pub max_tilt: f64,
    /// Time constant of the filtered differences (desired attitude
    /// acceleration, rate of F̂_dis), s, ≥ 0.
    pub derivative_tau: f64,
    /// Time constant of the low-pass on the estimated acceleration fed
    /// forward into the desired attitude rate, s, ≥ 0.
    pub accel_tau: f64,
    /// Nonzero: also cancel the estimator's unmodelled wrench (bias states,
    /// a disturbance observer) along with F̂_dis, τ̂_dis (needs `compensate`).
    pub reject_unmodelled: u32,
    /// Known measurement latency in steps, ≤ `AERMAN_MAX_DELAY_STEPS`: the
    /// estimator's model is fed the command that was acting then.
    pub delay_steps: u32,
    /// Largest position error fed to the gain, m, > 0 (a far setpoint is
    /// approached at a bounded speed instead of overshooting).
    pub max_position_error: f64,
}

/// What the vehicle measures at one instant.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanMeasurement {
    /// NED position of the UAV's CoM, m.
    pub position: [f64; 3],
    /// NED velocity, m/s.
    pub velocity: [f64; 3],
    /// Euler angles (roll, pitch, yaw), rad.
    pub euler: [f64; 3],
    /// Gyro, body frame, rad/s.
    pub body_rate: [f64; 3],
    /// Joint angles, rad (first `n_joints` used).
    pub q: [f64; AERMAN_MAX_LINKS],
    /// Joint rates, rad/s.
    pub qd: [f64; AERMAN_MAX_LINKS],
    /// Known joint accelerations (planner), rad/s²; used if `has_qdd`.
    pub qdd: [f64; AERMAN_MAX_LINKS],
    /// Accelerometer specific force, body frame, m/s²; used if `has_specific_force`.
    pub specific_force: [f64; 3],
    /// Rotor speeds acting over the last step, rad/s; used if
    /// `has_rotor_speeds`, else the controller's own last command.
    pub rotor_speeds: [f64; AERMAN_N_ROTORS],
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
    pub position: [f64; 3],
    /// NED velocity, m/s.
    pub velocity: [f64; 3],
    /// NED acceleration, m/s².
    pub accel: [f64; 3],
    /// Yaw, rad; its rate (rad/s) and acceleration (rad/s²).
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_accel: f64,
}

/// The command of one step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanOutput {
    /// Rotor speeds, rad/s, eq22 order, within [min_speed, max_speed].
    pub rotor_speeds: [f64; AERMAN_N_ROTORS],
    /// `AERMAN_STATUS_*` bits (0 = nominal).
    pub status: u32,
    /// The refused input when `AERMAN_STATUS_INPUT_REJECTED` (or gimbal lock) is set.
    pub error_input: AermanInput,
    pub error_kind: AermanErrorKind,
}

/// Everything the last step produced (all zero before the first step).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanDiagnostics {
    pub rotor_speeds: [f64; AERMAN_N_ROTORS],
    /// The safe hover command, rad/s.
    pub hover_speeds: [f64; AERMAN_N_ROTORS],
    /// Outer-loop virtual input ν1, m/s², NED.
    pub nu1: [f64; 3],
    /// Attitude virtual input ν2, rad/s².
    pub nu2: [f64; 3],
    /// Desired attitude, its rate and acceleration.
    pub euler_d: [f64; 3],
    pub euler_rate_d: [f64; 3],
    pub euler_accel_d: [f64; 3],
    /// Demanded thrust, N.
    pub thrust: f64,
    /// Demanded body torque, N m, and its eq28 terms.
    pub torque: [f64; 3],
    pub torque_linearising: [f64; 3],
    pub torque_gyro: [f64; 3],
    pub torque_compensation: [f64; 3],
    /// Estimated F_dis (NED, N) and τ_dis (body, N m).
    pub f_dis_hat: [f64; 3],
    pub tau_dis_hat: [f64; 3],
    /// Not delivered by allocation: roll/pitch torque, thrust, yaw torque.
    pub saturation_roll_pitch: [f64; 2],
    pub saturation_thrust: f64,
    pub saturation_yaw: f64,
    /// The 12-state error (e_p, e_v, e_Φ, e_Φ̇).
    pub x: [f64; 12],
    pub rotors_at_limit: u32,
    pub status: u32,
    pub error_input: AermanInput,
    pub error_kind: AermanErrorKind,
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
struct State {
    magic: u64,
    controller: Controller,
}

/// Marks an initialised state ("AERMAN" + layout version), mixed with the
/// size of the Rust state so that a library with another layout refuses it.
const MAGIC: u64 = 0x4145_524D_414E_0001 ^ (size_of::<State>() as u64);

// ---------------------------------------------------------------------------
// conversions (safe)
// ---------------------------------------------------------------------------

fn v3(a: &[f64; 3]) -> Vec3 {
    let [x, y, z] = *a;
    Vec3::new(x, y, z)
}

/// Row-major 3×3.
fn m3(a: &[f64; 9]) -> Mat3 {
    let [a00, a01, a02, a10, a11, a12, a20, a21, a22] = *a;
    Mat3::new(a00, a01, a02, a10, a11, a12, a20, a21, a22)
}

fn a3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn field(f: Field) -> AermanField {
    match f {
        Field::Gravity => AermanField::Gravity,
        Field::UavMass => AermanField::UavMass,
        Field::UavInertia => AermanField::UavInertia,
        Field::RotorArmLength => AermanField::RotorArmLength,
        Field::RotorThrustCoeff => AermanField::RotorThrustCoeff,
        Field::RotorTorqueCoeff => AermanField::RotorTorqueCoeff,
        Field::RotorMinSpeed => AermanField::RotorMinSpeed,
        Field::RotorMaxSpeed => AermanField::RotorMaxSpeed,
        Field::ArmBasePosition => AermanField::ArmBasePosition,
        Field::ArmBaseRotation => AermanField::ArmBaseRotation,
        Field::ArmLinks => AermanField::ArmLinks,
        Field::LinkDh => AermanField::LinkDh,
        Field::LinkMass => AermanField::LinkMass,
        Field::LinkCom => AermanField::LinkCom,
        Field::LinkInertia => AermanField::LinkInertia,
    }
}

fn input(i: Input) -> AermanInput {
    match i {
        Input::Q => AermanInput::Q,
        Input::Qd => AermanInput::Qd,
        Input::Qdd => AermanInput::Qdd,
        Input::Euler => AermanInput::Euler,
        Input::BodyRate => AermanInput::BodyRate,
        Input::BodyRateDot => AermanInput::BodyRateDot,
        Input::VDot => AermanInput::VDot,
        Input::Position => AermanInput::Position,
        Input::Velocity => AermanInput::Velocity,
        Input::SpecificForce => AermanInput::SpecificForce,
        Input::RotorSpeeds => AermanInput::RotorSpeeds,
        Input::Setpoint => AermanInput::Setpoint,
        Input::Dt => AermanInput::Dt,
        Input::Noise => AermanInput::Noise,
        Input::State => AermanInput::State,
    }
}

fn kind(k: ErrorKind) -> AermanErrorKind {
    match k {
        ErrorKind::NonFinite => AermanErrorKind::NonFinite,
        ErrorKind::NotPositive => AermanErrorKind::NotPositive,
        ErrorKind::NotSymmetric => AermanErrorKind::NotSymmetric,
        ErrorKind::NotPositiveDefinite => AermanErrorKind::NotPositiveDefinite,
        ErrorKind::NotRotation => AermanErrorKind::NotRotation,
        ErrorKind::BadCount => AermanErrorKind::BadCount,
        ErrorKind::WrongLength => AermanErrorKind::WrongLength,
        ErrorKind::BadRange => AermanErrorKind::BadRange,
        ErrorKind::GimbalLock => AermanErrorKind::GimbalLock,
    }
}

const NO_ERROR: AermanError = AermanError {
    field: AermanField::None,
    link: -1,
    input: AermanInput::None,
    kind: AermanErrorKind::None,
};

fn model_error(e: ModelError) -> AermanError {
    AermanError {
        field: field(e.field),
        link: e.link,
        kind: kind(e.kind),
        ..NO_ERROR
    }
}

fn config_option(o: ConfigOption) -> AermanInput {
    match o {
        ConfigOption::Dt => AermanInput::Dt,
        ConfigOption::Gains => AermanInput::Gains,
        ConfigOption::MaxTilt => AermanInput::MaxTilt,
        ConfigOption::MaxPositionError => AermanInput::MaxPositionError,
        ConfigOption::DerivativeTau => AermanInput::DerivativeTau,
        ConfigOption::AccelTau => AermanInput::AccelTau,
        ConfigOption::DelaySteps => AermanInput::DelaySteps,
        _ => AermanInput::Noise,
    }
}

fn config_error(i: AermanInput, k: AermanErrorKind) -> AermanError {
    AermanError {
        input: i,
        kind: k,
        ..NO_ERROR
    }
}

/// Validate the C model parameters into a core [`Model`].
pub fn model_from_params(p: &AermanModelParams) -> Result<Model, AermanError> {
    let n = p.n_links as usize;
    if n == 0 || n > MAX_LINKS {
        return Err(AermanError {
            field: AermanField::ArmLinks,
            kind: AermanErrorKind::BadCount,
            ..NO_ERROR
        });
    }
    let mut links = [LinkParams::empty(); MAX_LINKS];
    for (dst, src) in links.iter_mut().zip(p.links.iter()) {
        *dst = LinkParams {
            a: src.a,
            alpha: src.alpha,
            d: src.d,
            theta_offset: src.theta_offset,
            mass: src.mass,
            com_j: v3(&src.com),
            inertia_j: m3(&src.inertia),
        };
    }
    Model::new(
        p.gravity,
        UavParams {
            mass: p.uav_mass,
            inertia_b: m3(&p.uav_inertia),
        },
        RotorParams {
            arm_length: p.rotor_arm_length,
            thrust_coeff: p.rotor_thrust_coeff,
            torque_coeff: p.rotor_torque_coeff,
            min_speed: p.rotor_min_speed,
            max_speed: p.rotor_max_speed,
        },
        v3(&p.base_position),
        m3(&p.base_rotation),
        links.get(..n).unwrap_or(&[]),
    )
    .map_err(model_error)
}

// Both directions destructure every field, so a field added to the core's
// noise model fails to compile here until the C struct has it too.
fn noise_to_c(n: &EstimatorNoise) -> AermanNoise {
    let EstimatorNoise {
        gyro,
        accel,
        position,
        velocity,
        encoder,
        joint_rate,
        model_omega_dot,
        model_v_dot,
        jerk_angular,
        jerk_linear,
        jerk_joint,
        bias_angular,
        bias_linear,
    } = *n;
    AermanNoise {
        gyro,
        accel,
        position,
        velocity,
        encoder,
        joint_rate,
        model_omega_dot,
        model_v_dot,
        jerk_angular,
        jerk_linear,
        jerk_joint,
        bias_angular,
        bias_linear,
    }
}

fn noise_from_c(n: &AermanNoise) -> EstimatorNoise {
    let AermanNoise {
        gyro,
        accel,
        position,
        velocity,
        encoder,
        joint_rate,
        model_omega_dot,
        model_v_dot,
        jerk_angular,
        jerk_linear,
        jerk_joint,
        bias_angular,
        bias_linear,
    } = *n;
    EstimatorNoise {
        gyro,
        accel,
        position,
        velocity,
        encoder,
        joint_rate,
        model_omega_dot,
        model_v_dot,
        jerk_angular,
        jerk_linear,
        jerk_joint,
        bias_angular,
        bias_linear,
    }
}

/// The defaults of the core (`ControllerConfig::default()`).
pub fn default_config() -> AermanConfig {
    let c = ControllerConfig::default();
    AermanConfig {
        dt: c.dt,
        compensate: u32::from(c.compensate),
        exact: u32::from(c.form == TauForm::Exact),
        noise: noise_to_c(&c.noise),
        max_tilt: c.max_tilt,
        derivative_tau: c.derivative_tau,
        accel_tau: c.accel_tau,
        reject_unmodelled: u32::from(c.reject_unmodelled),
        delay_steps: c.delay_steps,
        max_position_error: c.max_position_error,
    }
}

/// Validate gains and options and build the core controller.
pub fn controller_from_params(
    p: &AermanModelParams,
    g: &AermanGains,
    c: &AermanConfig,
) -> Result<Controller, (AermanCode, AermanError)> {
    let model = model_from_params(p).map_err(|e| (AermanCode::InvalidModel, e))?;
    if g.k.iter().any(|v| !v.is_finite()) {
        return Err((
            AermanCode::InvalidGains,
            config_error(AermanInput::Gains, AermanErrorKind::NonFinite),
        ));
    }
    let bad_config = |i, k| (AermanCode::InvalidConfig, config_error(i, k));
    if !c.max_tilt.is_finite() {
        return Err(bad_config(AermanInput::MaxTilt, AermanErrorKind::NonFinite));
    }
    if !(c.max_tilt > 0.0 && c.max_tilt < 1.5) {
        return Err(bad_config(AermanInput::MaxTilt, AermanErrorKind::BadRange));
    }
    if !c.derivative_tau.is_finite() {
        return Err(bad_config(
            AermanInput::DerivativeTau,
            AermanErrorKind::NonFinite,
        ));
    }
    if c.derivative_tau < 0.0 {
        return Err(bad_config(
            AermanInput::DerivativeTau,
            AermanErrorKind::BadRange,
        ));
    }
    if !c.max_position_error.is_finite() {
        return Err(bad_config(
            AermanInput::MaxPositionError,
            AermanErrorKind::NonFinite,
        ));
    }
    if c.max_position_error <= 0.0 {
        return Err(bad_config(
            AermanInput::MaxPositionError,
            AermanErrorKind::NotPositive,
        ));
    }
    if c.delay_steps as usize > MAX_DELAY_STEPS {
        return Err(bad_config(
            AermanInput::DelaySteps,
            AermanErrorKind::BadRange,
        ));
    }
    if !c.accel_tau.is_finite() {
        return Err(bad_config(
            AermanInput::AccelTau,
            AermanErrorKind::NonFinite,
        ));
    }
    if c.accel_tau < 0.0 {
        return Err(bad_config(AermanInput::AccelTau, AermanErrorKind::BadRange));
    }
    let k = GainMatrix::from_row_slice(&g.k);
    let cfg = ControllerConfig {
        dt: c.dt,
        compensate: c.compensate != 0,
        form: if c.exact != 0 {
            TauForm::Exact
        } else {
            TauForm::Paper
        },
        noise: noise_from_c(&c.noise),
        max_tilt: c.max_tilt,
        derivative_tau: c.derivative_tau,
        accel_tau: c.accel_tau,
        reject_unmodelled: c.reject_unmodelled != 0,
        delay_steps: c.delay_steps,
        max_position_error: c.max_position_error,
    };
    Controller::new(&model, &k, cfg).map_err(|e: ConfigError| {
        let code = if e.option == ConfigOption::Gains {
            AermanCode::InvalidGains
        } else {
            AermanCode::InvalidConfig
        };
        (code, config_error(config_option(e.option), kind(e.kind)))
    })
}

fn measurement(m: &AermanMeasurement) -> Measurement {
    Measurement {
        position_n: v3(&m.position),
        velocity_n: v3(&m.velocity),
        euler: v3(&m.euler),
        omega_b: v3(&m.body_rate),
        q: m.q,
        qd: m.qd,
        qdd: (m.has_qdd != 0).then_some(m.qdd),
        specific_force_b: (m.has_specific_force != 0).then(|| v3(&m.specific_force)),
        rotor_speeds: (m.has_rotor_speeds != 0).then_some(m.rotor_speeds),
    }
}

fn setpoint(s: &AermanSetpoint) -> Setpoint {
    Setpoint {
        position_n: v3(&s.position),
        velocity_n: v3(&s.velocity),
        accel_n: v3(&s.accel),
        yaw: s.yaw,
        yaw_rate: s.yaw_rate,
        yaw_accel: s.yaw_accel,
    }
}

fn output(o: &ControlOutput) -> AermanOutput {
    let (error_input, error_kind) = match o.error {
        Some(e) => (input(e.input), kind(e.kind)),
        None => (AermanInput::None, AermanErrorKind::None),
    };
    AermanOutput {
        rotor_speeds: o.rotor_speeds,
        status: o.status.0,
        error_input,
        error_kind,
    }
}

/// One step of a core controller through the C types: the command and its
/// code. A measurement whose `n_joints` differs from the model gives the
/// safe hover command and leaves the controller as it was.
pub fn step_controller(
    c: &mut Controller,
    m: &AermanMeasurement,
    s: &AermanSetpoint,
) -> (AermanOutput, AermanCode) {
    if m.n_joints as usize != c.model().n_links() {
        let out = AermanOutput {
            rotor_speeds: *c.hover_speeds(),
            status: ControlStatus::INPUT_REJECTED,
            error_input: AermanInput::NJoints,
            error_kind: AermanErrorKind::WrongLength,
        };
        return (out, AermanCode::SafeCommand);
    }
    let o = c.step(&measurement(m), &setpoint(s));
    let safe =
        ControlStatus::INPUT_REJECTED | ControlStatus::GIMBAL_LOCK | ControlStatus::NUMERIC_FAULT;
    let code = if o.status.0 & safe != 0 {
        AermanCode::SafeCommand
    } else {
        AermanCode::Ok
    };
    (output(&o), code)
}

/// The diagnostics of a core controller's last step.
pub fn diagnostics(c: &Controller) -> AermanDiagnostics {
    let o = c.last();
    let head = output(o);
    AermanDiagnostics {
        rotor_speeds: o.rotor_speeds,
        hover_speeds: *c.hover_speeds(),
        nu1: a3(&o.nu1),
        nu2: a3(&o.nu2),
        euler_d: a3(&o.euler_d),
        euler_rate_d: a3(&o.euler_rate_d),
        euler_accel_d: a3(&o.euler_accel_d),
        thrust: o.thrust,
        torque: a3(&o.torque_b),
        torque_linearising: a3(&o.torque_linearising_b),
        torque_gyro: a3(&o.torque_gyro_b),
        torque_compensation: a3(&o.torque_compensation_b),
        f_dis_hat: a3(&o.f_dis_hat_n),
        tau_dis_hat: a3(&o.tau_dis_hat_b),
        saturation_roll_pitch: o.saturation.roll_pitch_b,
        saturation_thrust: o.saturation.thrust,
        saturation_yaw: o.saturation.yaw,
        x: o.x,
        rotors_at_limit: o.saturation.rotors_at_limit,
        status: head.status,
        error_input: head.error_input,
        error_kind: head.error_kind,
    }
}

/// Size in bytes of the Rust state inside an [`AermanController`].
pub const fn state_size() -> usize {
    size_of::<State>()
}

// ---------------------------------------------------------------------------
// pointer checks
// ---------------------------------------------------------------------------

/// Copy a `T` from a caller pointer after the null and alignment checks.
///
/// # Safety
/// A non-null, aligned `p` must point to readable memory holding a `T`. All
/// input types of this ABI are plain data valid for every bit pattern.
unsafe fn read_in<T>(p: *const T) -> Result<T, AermanCode> {
    if p.is_null() {
        return Err(AermanCode::NullPointer);
    }
    if !p.is_aligned() {
        return Err(AermanCode::Misaligned);
    }
    // SAFETY: non-null and aligned (checked above); readable and holding a
    // valid `T` by this function's contract. Copying (not borrowing) keeps
    // the value valid even if the caller's output buffers overlap it.
    Ok(unsafe { ptr::read(p) })
}

/// Check an output pointer.
fn check_out<T>(p: *mut T) -> Result<(), AermanCode> {
    if p.is_null() {
        Err(AermanCode::NullPointer)
    } else if !p.is_aligned() {
        Err(AermanCode::Misaligned)
    } else {
        Ok(())
    }
}

/// Write `v` through a pointer that passed [`check_out`].
///
/// # Safety
/// `p` must be non-null, aligned and writable for a `T`.
unsafe fn write_out<T>(p: *mut T, v: T) {
    // SAFETY: by this function's contract; `ptr::write` does not read or
    // drop the old contents, which may be uninitialised.
    unsafe { ptr::write(p, v) }
}

/// The state inside an initialised controller.
///
/// # Safety
/// A non-null, 8-byte-aligned `ctrl` must point to `AERMAN_CONTROLLER_SIZE`
/// readable bytes. If they carry the magic word they must have been written
/// by `aerman_controller_init` (or copied from such bytes), not otherwise
/// modified, and not be accessed elsewhere while the returned reference lives.
unsafe fn state<'a>(ctrl: *const AermanController) -> Result<&'a State, AermanCode> {
    if ctrl.is_null() {
        return Err(AermanCode::NullPointer);
    }
    let p = ctrl.cast::<State>();
    if !p.is_aligned() {
        return Err(AermanCode::Misaligned);
    }
    // SAFETY: `p` is non-null and aligned; the first 8 bytes are readable
    // (`AERMAN_CONTROLLER_SIZE` ≥ 8) and any bit pattern is a valid u64.
    let magic = unsafe { ptr::read(ptr::addr_of!((*p).magic)) };
    if magic != MAGIC {
        return Err(AermanCode::NotInitialised);
    }
    // SAFETY: the magic word is only written by `aerman_controller_init`
    // together with a valid `State` (see the contract above), and `State`
    // fits in the buffer (compile-time assertion).
    Ok(unsafe { &*p })
}

/// Mutable variant of [`state`].
///
/// # Safety
/// As for [`state`], and the bytes must be writable.
unsafe fn state_mut<'a>(ctrl: *mut AermanController) -> Result<&'a mut State, AermanCode> {
    // SAFETY: same contract as `state`, which only reads.
    unsafe { state(ctrl)? };
    // SAFETY: `state` checked null, alignment and the magic word; the bytes
    // are writable and unaliased by this function's contract.
    Ok(unsafe { &mut *ctrl.cast::<State>() })
}

/// The value of a `Result<T, AermanCode>`, or return its code.
macro_rules! take {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(code) => return code,
        }
    };
}

fn code_of<T>(r: Result<T, AermanCode>) -> AermanCode {
    match r {
        Ok(_) => AermanCode::Ok,
        Err(c) => c,
    }
}

// ---------------------------------------------------------------------------
// the C ABI
// ---------------------------------------------------------------------------

/// Fill `out` with the core's default options (dt = 1 ms, compensation on,
/// eq21 momentum, the default noise model, max tilt 0.6 rad, the default
/// filter time constants).
///
/// # Safety
/// `out` must be NULL or point to writable memory for an `AermanConfig`.
#[no_mangle]
pub unsafe extern "C" fn aerman_config_default(out: *mut AermanConfig) -> AermanCode {
    if let Err(c) = check_out(out) {
        return c;
    }
    // SAFETY: `out` passed `check_out`; writable by the contract.
    unsafe { write_out(out, default_config()) };
    AermanCode::Ok
}

/// Validate model parameters without building a controller. On
/// `AERMAN_CODE_INVALID_MODEL`, `error` (if not NULL) says which field.
///
/// # Safety
/// `model` must be NULL or point to a readable `AermanModelParams`; `error`
/// must be NULL or point to writable memory for an `AermanError`.
#[no_mangle]
pub unsafe extern "C" fn aerman_model_check(
    model: *const AermanModelParams,
    error: *mut AermanError,
) -> AermanCode {
    if !error.is_null() && !error.is_aligned() {
        return AermanCode::Misaligned;
    }
    // SAFETY: `model` is checked by `read_in`, readable by the contract.
    let p = take!(unsafe { read_in(model) });
    let (code, err) = match model_from_params(&p) {
        Ok(_) => (AermanCode::Ok, NO_ERROR),
        Err(e) => (AermanCode::InvalidModel, e),
    };
    if !error.is_null() {
        // SAFETY: non-null and aligned (checked above), writable by the contract.
        unsafe { write_out(error, err) };
    }
    code
}

/// Validate model, gains and options and initialise `ctrl`. On failure
/// `ctrl` is marked uninitialised and `error` (if not NULL) says what was
/// refused. `ctrl` may be re-initialised at any time.
///
/// # Safety
/// `ctrl` must be NULL or point to `AERMAN_CONTROLLER_SIZE` writable bytes;
/// `model`, `gains`, `config` must be NULL or point to readable values of
/// their types; `error` must be NULL or point to a writable `AermanError`.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_init(
    ctrl: *mut AermanController,
    model: *const AermanModelParams,
    gains: *const AermanGains,
    config: *const AermanConfig,
    error: *mut AermanError,
) -> AermanCode {
    if let Err(c) = check_out(ctrl.cast::<State>()) {
        return c;
    }
    if !error.is_null() && !error.is_aligned() {
        return AermanCode::Misaligned;
    }
    // SAFETY: checked by `read_in`, readable by the contract.
    let p = take!(unsafe { read_in(model) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let g = take!(unsafe { read_in(gains) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let c = take!(unsafe { read_in(config) });
    let (code, err) = match controller_from_params(&p, &g, &c) {
        Ok(controller) => {
            // SAFETY: `ctrl` passed `check_out` for `State` (non-null,
            // aligned), is writable for AERMAN_CONTROLLER_SIZE ≥
            // size_of::<State>() bytes by the contract.
            unsafe {
                write_out(
                    ctrl.cast::<State>(),
                    State {
                        magic: MAGIC,
                        controller,
                    },
                )
            };
            (AermanCode::Ok, NO_ERROR)
        }
        Err((code, e)) => {
            // SAFETY: as above; only the (plain u64) magic word is written,
            // which marks the state uninitialised.
            unsafe { write_out(ptr::addr_of_mut!((*ctrl.cast::<State>()).magic), 0) };
            (code, e)
        }
    };
    if !error.is_null() {
        // SAFETY: non-null and aligned (checked above), writable by the contract.
        unsafe { write_out(error, err) };
    }
    code
}

/// One estimate-and-control step: measurement and setpoint in, rotor speeds
/// out. Returns `AERMAN_CODE_OK` for a regular command and
/// `AERMAN_CODE_SAFE_COMMAND` when `out` holds the safe hover command
/// (refused input, gimbal lock, numeric fault, `n_joints` mismatch); in both
/// cases `out` is written. Pointer errors write nothing and leave the
/// controller unchanged.
///
/// # Safety
/// `ctrl` must be NULL or an `AermanController` as described at
/// `aerman_controller_init`, not used concurrently; `meas` and `setpoint`
/// must be NULL or readable; `out` must be NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_step(
    ctrl: *mut AermanController,
    meas: *const AermanMeasurement,
    setpoint: *const AermanSetpoint,
    out: *mut AermanOutput,
) -> AermanCode {
    if let Err(c) = check_out(out) {
        return c;
    }
    // SAFETY: checked by `read_in`, readable by the contract.
    let m = take!(unsafe { read_in(meas) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let s = take!(unsafe { read_in(setpoint) });
    // SAFETY: `ctrl` is checked by `state_mut` and unaliased by the contract.
    let st = take!(unsafe { state_mut(ctrl) });
    let (o, code) = step_controller(&mut st.controller, &m, &s);
    // SAFETY: `out` passed `check_out`, writable by the contract; the state
    // borrow has ended.
    unsafe { write_out(out, o) };
    code
}

/// Read everything the last step produced.
///
/// # Safety
/// `ctrl` must be NULL or an `AermanController` as described at
/// `aerman_controller_init`; `out` must be NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_diagnostics(
    ctrl: *const AermanController,
    out: *mut AermanDiagnostics,
) -> AermanCode {
    if let Err(c) = check_out(out) {
        return c;
    }
    // SAFETY: `ctrl` is checked by `state`, readable by the contract.
    let d = match unsafe { state(ctrl) } {
        Ok(st) => diagnostics(&st.controller),
        Err(code) => return code,
    };
    // SAFETY: `out` passed `check_out`, writable by the contract.
    unsafe { write_out(out, d) };
    AermanCode::Ok
}

/// Forget all estimator and reference state (keeps model, gains, options).
///
/// # Safety
/// As for `aerman_controller_step`.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_reset(ctrl: *mut AermanController) -> AermanCode {
    // SAFETY: `ctrl` is checked by `state_mut` and unaliased by the contract.
    code_of(unsafe { state_mut(ctrl) }.map(|st| st.controller.reset()))
}

/// The release build is `no_std`: nothing in the step can panic (the
/// workspace lints deny every panicking construct in the core), so this
/// handler is unreachable. If it were ever reached, it parks the CPU rather
/// than unwinding into C.
#[cfg(not(panic = "unwind"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// The prebuilt `core` of hosted targets (e.g. x86_64 Linux) is compiled for
/// unwinding, and its unwind tables name this personality routine. With
/// `panic = "abort"` nothing unwinds, so it is never called; defining it here
/// keeps the static library free of undefined unwinding symbols. (Bare-metal
/// targets ship a `core` built with `panic = "abort"` that names none.)
#[cfg(all(not(panic = "unwind"), not(target_os = "none")))]
#[no_mangle]
extern "C" fn rust_eh_personality() {}
