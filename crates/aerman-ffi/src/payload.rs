//! Payload identification through the C ABI (docs/derivations.md#payload):
//! the options ([`AermanPayloadConfig`], also inside `AermanConfig` for the
//! controller's `identify_payload`), `set_payload` of a controller, and a
//! stand-alone estimator in caller-owned memory ([`AermanPayloadEstimator`],
//! like `AermanController`). The core checks every value.

use crate::checks::{
    check_optional_out, check_out, finish_init, read_in, write_optional_out, write_out,
};
use crate::convert::{measurement, model_error, model_from_params, NO_ERROR};
use crate::types::*;
use aerman_core::payload::{
    PayloadConfig, PayloadEstimate, PayloadEstimator, PayloadLimits, PayloadStatus,
};
use aerman_core::{ConfigError, Vec3};
use core::mem::{align_of, size_of};
use core::ptr;

/// Options of the payload estimator and of applying its estimates (the
/// core's `PayloadConfig` and `PayloadLimits`; docs/derivations.md#payload).
/// `aerman_payload_config_default` fills the defaults.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanPayloadConfig {
    /// Forgetting time constant, s, > 0.
    pub window: Real,
    /// Standard deviation of a force row, N, > 0.
    pub force_noise: Real,
    /// Standard deviation of a moment row, N m, > 0.
    pub moment_noise: Real,
    /// Time constant of the differenced ω̇ and q̈, s, ≥ 0.
    pub rate_tau: Real,
    /// Convergence: σ(m) at most this, kg, > 0.
    pub mass_std: Real,
    /// Convergence: every σ(c) component at most this, m, > 0.
    pub com_std: Real,
    /// Convergence: held this long, s, ≥ 0.
    pub hold_time: Real,
    /// Largest rate of change of the applied mass, kg/s, > 0 (controller).
    pub mass_rate: Real,
    /// Largest rate of change of each component of the applied m c, kg m/s, > 0.
    pub moment_rate: Real,
    /// Largest mass accepted, fraction of the nominal vehicle mass, > 0.
    pub max_mass_fraction: Real,
    /// Largest CoM distance from the link frame's origin accepted, m, > 0.
    pub max_radius: Real,
    /// Dead band: accepted estimates below it are applied as no payload, kg, ≥ 0.
    pub min_mass: Real,
    /// Nonzero: use the moment equation too (the CoM's horizontal
    /// projection at hover); zero: force only.
    pub use_moment: u32,
    /// Unused, keep zero (explicit padding).
    pub reserved: u32,
    /// Filtered regression: the low-pass of residual and regressor alike, s, ≥ 0 (0 = none).
    pub regression_tau: Real,
    /// Model-error baseline: no payload for this long after the start, s, ≥ 0 (0 = none).
    pub baseline_time: Real,
}

/// The core's payload options from the C ones.
pub(crate) fn payload_options(c: &AermanPayloadConfig) -> (PayloadConfig, PayloadLimits) {
    (
        PayloadConfig {
            window: c.window,
            force_noise: c.force_noise,
            moment_noise: c.moment_noise,
            use_moment: c.use_moment != 0,
            rate_tau: c.rate_tau,
            mass_std: c.mass_std,
            com_std: c.com_std,
            hold_time: c.hold_time,
            regression_tau: c.regression_tau,
            baseline_time: c.baseline_time,
        },
        PayloadLimits {
            mass_rate: c.mass_rate,
            moment_rate: c.moment_rate,
            max_mass_fraction: c.max_mass_fraction,
            max_radius: c.max_radius,
            min_mass: c.min_mass,
        },
    )
}

/// The core's default payload options in C.
pub(crate) fn default_payload_config() -> AermanPayloadConfig {
    let (c, l) = (PayloadConfig::default(), PayloadLimits::default());
    AermanPayloadConfig {
        window: c.window,
        force_noise: c.force_noise,
        moment_noise: c.moment_noise,
        rate_tau: c.rate_tau,
        mass_std: c.mass_std,
        com_std: c.com_std,
        hold_time: c.hold_time,
        mass_rate: l.mass_rate,
        moment_rate: l.moment_rate,
        max_mass_fraction: l.max_mass_fraction,
        max_radius: l.max_radius,
        min_mass: l.min_mass,
        use_moment: u32::from(c.use_moment),
        reserved: 0,
        regression_tau: c.regression_tau,
        baseline_time: c.baseline_time,
    }
}

/// A payload estimate (`PayloadEstimate` of the core): θ = (m, m c).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanPayloadEstimate {
    /// Mass, kg.
    pub mass: Real,
    /// CoM in the frame of the link's `com`, m (zero below 0.01 kg).
    pub com: [Real; 3],
    /// θ = (m, m c): kg, kg m.
    pub theta: [Real; 4],
    /// Covariance of θ, row-major 4×4.
    pub covariance: [Real; 16],
    /// σ(m), kg.
    pub mass_std: Real,
    /// σ(c) per component, m.
    pub com_std: [Real; 3],
    /// How long the convergence criterion has held, s.
    pub converged_for: Real,
    /// Nonzero: converged (σ(m), σ(c) below their thresholds for `hold_time`).
    pub converged: u32,
    /// `AERMAN_PAYLOAD_STATUS_*` bits (0 = the update was applied).
    pub status: u32,
    /// The refused input (an `AermanInput`, or `AERMAN_INPUT_N_JOINTS`), else
    /// `AERMAN_INPUT_NONE`.
    pub error_input: i32,
    /// What is wrong with it, or `AERMAN_ERROR_KIND_NONE`.
    pub error_kind: i32,
}

/// Payload update status bits (the core's `PayloadStatus`).
pub const AERMAN_PAYLOAD_STATUS_OK: u32 = PayloadStatus::OK;
/// An input was refused (`error_input`); the estimate is unchanged.
pub const AERMAN_PAYLOAD_STATUS_INPUT_REJECTED: u32 = PayloadStatus::INPUT_REJECTED;
/// Pitch at ±π/2; unchanged.
pub const AERMAN_PAYLOAD_STATUS_GIMBAL_LOCK: u32 = PayloadStatus::GIMBAL_LOCK;
/// A non-finite regressor, residual or innovation; unchanged.
pub const AERMAN_PAYLOAD_STATUS_NUMERIC_FAULT: u32 = PayloadStatus::NUMERIC_FAULT;
/// No specific force (`has_specific_force` zero); unchanged.
pub const AERMAN_PAYLOAD_STATUS_NO_SPECIFIC_FORCE: u32 = PayloadStatus::NO_SPECIFIC_FORCE;
/// No rotor speeds given yet; unchanged.
pub const AERMAN_PAYLOAD_STATUS_NO_ROTOR_SPEEDS: u32 = PayloadStatus::NO_ROTOR_SPEEDS;
/// The first update only primes the differences; unchanged.
pub const AERMAN_PAYLOAD_STATUS_PRIMING: u32 = PayloadStatus::PRIMING;
/// The update went to the model-error baseline (`baseline_time`); unchanged.
pub const AERMAN_PAYLOAD_STATUS_BASELINE: u32 = PayloadStatus::BASELINE;

fn estimate_out(e: &PayloadEstimate) -> AermanPayloadEstimate {
    let (error_input, error_kind) = match e.error {
        Some(x) => (x.input as i32, x.kind as i32),
        None => (AERMAN_INPUT_NONE, AERMAN_ERROR_KIND_NONE),
    };
    let mut covariance = [0.0; 16];
    for (r, row) in covariance.chunks_exact_mut(4).enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = e.covariance.get((r, c)).copied().unwrap_or(0.0);
        }
    }
    AermanPayloadEstimate {
        mass: e.mass,
        com: [e.com.x, e.com.y, e.com.z],
        theta: [e.theta.x, e.theta.y, e.theta.z, e.theta.w],
        covariance,
        mass_std: e.mass_std,
        com_std: [e.com_std.x, e.com_std.y, e.com_std.z],
        converged_for: e.converged_for,
        converged: u32::from(e.converged),
        status: e.status.0,
        error_input,
        error_kind,
    }
}

/// The payload a controller flies with.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AermanPayload {
    /// Mass, kg (0 = the nominal model).
    pub mass: Real,
    /// CoM in the frame of the link's `com`, m.
    pub com: [Real; 3],
    /// The holding link, 1-based; 0 = no payload.
    pub link: u32,
}

/// Size in bytes of an `AermanPayloadEstimator`.
pub const AERMAN_PAYLOAD_ESTIMATOR_SIZE: usize = 6144;
/// `AermanPayloadEstimator` is this many 64-bit words (8-byte aligned).
pub const AERMAN_PAYLOAD_ESTIMATOR_WORDS: usize = AERMAN_PAYLOAD_ESTIMATOR_SIZE / 8;

/// Opaque stand-alone payload estimator, allocated by the caller, written
/// only by `aerman_payload_estimator_init`; holds no pointers.
#[repr(C)]
pub struct AermanPayloadEstimator {
    /// Opaque: never read or write these words directly.
    pub words: [u64; AERMAN_PAYLOAD_ESTIMATOR_WORDS],
}

#[repr(C)]
struct EstimatorState {
    magic: u64,
    estimator: PayloadEstimator,
}

const ESTIMATOR_MAGIC: u64 = 0x4145_524D_5041_0001 ^ (size_of::<EstimatorState>() as u64);

const _: () = {
    assert!(size_of::<EstimatorState>() <= AERMAN_PAYLOAD_ESTIMATOR_SIZE);
    assert!(align_of::<EstimatorState>() <= 8);
    assert!(size_of::<AermanPayloadEstimator>() == AERMAN_PAYLOAD_ESTIMATOR_SIZE);
};

/// The state inside an initialised estimator.
///
/// # Safety
/// A non-null, aligned `est` must point to `AERMAN_PAYLOAD_ESTIMATOR_SIZE`
/// readable and writable bytes; if they carry the magic word they were
/// written by `aerman_payload_estimator_init` (or copied from such bytes)
/// and are not accessed elsewhere while the reference lives.
unsafe fn estimator_mut<'a>(
    est: *mut AermanPayloadEstimator,
) -> Result<&'a mut EstimatorState, AermanCode> {
    let p = est.cast::<EstimatorState>();
    check_out(p)?;
    // SAFETY: non-null and aligned (checked); the first 8 bytes are
    // readable by the contract and any bit pattern is a valid u64.
    let magic = unsafe { ptr::read(ptr::addr_of!((*p).magic)) };
    if magic != ESTIMATOR_MAGIC {
        return Err(AermanCode::NotInitialised);
    }
    // SAFETY: the magic word is only written together with a valid state
    // (see `aerman_payload_estimator_init`), which fits (assertion above).
    Ok(unsafe { &mut *p })
}

fn config_error(e: ConfigError) -> AermanError {
    AermanError {
        option: e.option as i32,
        kind: e.kind as i32,
        ..NO_ERROR
    }
}

/// Fill `out` with the core's default payload options (window 2 s, force
/// 0.5 N, moment 0.05 N m, moment rows on, converged at σ(m) ≤ 5 g and
/// σ(c) ≤ 5 mm for 0.5 s; applied at ≤ 0.2 kg/s and 0.02 kg m/s, up to half
/// the vehicle's mass and 0.5 m, dead band 0.02 kg).
///
/// # Safety
/// `out` must be NULL or point to writable memory for an `AermanPayloadConfig`.
#[no_mangle]
pub unsafe extern "C" fn aerman_payload_config_default(
    out: *mut AermanPayloadConfig,
) -> AermanCode {
    take!(check_out(out));
    // SAFETY: `out` passed `check_out`; writable by the contract.
    unsafe { write_out(out, default_payload_config()) };
    AermanCode::Ok
}

/// Fly with a point mass `mass` (kg) at `com` (m, in the frame of link
/// `link`'s `com`; `link` 1-based, 0 = the last): from the next step the
/// controller uses exactly its nominal model with that payload folded in
/// (`mass` 0 = the nominal model). `AERMAN_CODE_INVALID_MODEL` with `error`
/// filled when refused (a negative or non-finite mass, a non-finite CoM, a
/// link out of range); nothing changes then.
///
/// # Safety
/// `ctrl` as for `aerman_controller_step`; `com` must be NULL or point to 3
/// readable doubles; `error` must be NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_set_payload(
    ctrl: *mut AermanController,
    mass: Real,
    com: *const [Real; 3],
    link: u32,
    error: *mut AermanError,
) -> AermanCode {
    take!(check_optional_out(error));
    // SAFETY: checked by `read_in`, readable by the contract.
    let c = take!(unsafe { read_in(com) });
    // SAFETY: `ctrl` is checked by `state_mut` and unaliased by the contract.
    let st = take!(unsafe { crate::checks::state_mut(ctrl) });
    let link = (link > 0).then_some(link as usize);
    let (code, err) = match st
        .controller
        .set_payload(mass, &Vec3::new(c[0], c[1], c[2]), link)
    {
        Ok(()) => (AermanCode::Ok, NO_ERROR),
        Err(e) => (AermanCode::InvalidModel, model_error(e)),
    };
    // SAFETY: `error` passed `check_optional_out`, writable by the contract.
    unsafe { write_optional_out(error, err) };
    code
}

/// The payload the controller flies with (`link` 0 = none).
///
/// # Safety
/// `ctrl` as for `aerman_controller_diagnostics`; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_payload(
    ctrl: *const AermanController,
    out: *mut AermanPayload,
) -> AermanCode {
    take!(check_out(out));
    // SAFETY: `ctrl` is checked by `state`, readable by the contract.
    let st = take!(unsafe { crate::checks::state(ctrl) });
    let p = match st.controller.payload() {
        Some((mass, c, link)) => AermanPayload {
            mass,
            com: [c.x, c.y, c.z],
            link: link as u32,
        },
        None => AermanPayload {
            mass: 0.0,
            com: [0.0; 3],
            link: 0,
        },
    };
    // SAFETY: `out` passed `check_out`, writable by the contract.
    unsafe { write_out(out, p) };
    AermanCode::Ok
}

/// The controller's payload estimate now (`identify_payload`; the prior
/// without it), relative to its nominal model.
///
/// # Safety
/// As for `aerman_controller_payload`.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_payload_estimate(
    ctrl: *const AermanController,
    out: *mut AermanPayloadEstimate,
) -> AermanCode {
    take!(check_out(out));
    // SAFETY: `ctrl` is checked by `state`, readable by the contract.
    let st = take!(unsafe { crate::checks::state(ctrl) });
    let e = estimate_out(&st.controller.payload_estimate());
    // SAFETY: `out` passed `check_out`, writable by the contract.
    unsafe { write_out(out, e) };
    AermanCode::Ok
}

/// Validate the model, `dt` (s), `link` (1-based, 0 = the last) and the
/// options and initialise `est` (nominal model: without the payload). On
/// failure `est` is marked uninitialised and `error` says what was refused.
///
/// # Safety
/// `est` must be NULL or point to `AERMAN_PAYLOAD_ESTIMATOR_SIZE` writable
/// bytes, 8-byte aligned; `model`, `config` NULL or readable; `error` NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_payload_estimator_init(
    est: *mut AermanPayloadEstimator,
    model: *const AermanModelParams,
    dt: Real,
    link: u32,
    config: *const AermanPayloadConfig,
    error: *mut AermanError,
) -> AermanCode {
    let st = est.cast::<EstimatorState>();
    take!(check_out(st));
    take!(check_optional_out(error));
    // SAFETY: checked by `read_in`, readable by the contract.
    let p = take!(unsafe { read_in(model) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let c = take!(unsafe { read_in(config) });
    let built = model_from_params(&p)
        .map_err(|e| (AermanCode::InvalidModel, e))
        .and_then(|m| {
            let link = (link > 0).then_some(link as usize);
            PayloadEstimator::new(&m, dt, link, payload_options(&c).0)
                .map_err(|e| (AermanCode::InvalidConfig, config_error(e)))
        });
    let built = built.map(|estimator| EstimatorState {
        magic: ESTIMATOR_MAGIC,
        estimator,
    });
    // SAFETY: `st` passed `check_out` (non-null, aligned) and is writable for
    // the state's size by the contract; `error` passed `check_optional_out`.
    unsafe { finish_init(st, ptr::addr_of_mut!((*st).magic), built, error) }
}

/// One update from a measurement (`has_specific_force` required; without
/// `has_rotor_speeds` the last ones given are used; without `has_qdd` q̈ is
/// differenced). `out` is always written; a bad update leaves the estimate
/// unchanged and says why in `out.status`.
///
/// # Safety
/// `est` as at `aerman_payload_estimator_init`, not used concurrently;
/// `meas` NULL or readable; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_payload_estimator_update(
    est: *mut AermanPayloadEstimator,
    meas: *const AermanMeasurement,
    out: *mut AermanPayloadEstimate,
) -> AermanCode {
    take!(check_out(out));
    // SAFETY: checked by `read_in`, readable by the contract.
    let m = take!(unsafe { read_in(meas) });
    // SAFETY: checked by `estimator_mut`, unaliased by the contract.
    let st = take!(unsafe { estimator_mut(est) });
    let e = if m.n_joints as usize != st.estimator.model().n_links() {
        let mut e = estimate_out(
            &st.estimator
                .filter()
                .estimate(PayloadStatus(PayloadStatus::INPUT_REJECTED), None),
        );
        e.error_input = AERMAN_INPUT_N_JOINTS;
        e.error_kind = ErrorKind::WrongLength as i32;
        e
    } else {
        estimate_out(&st.estimator.update(&measurement(&m)))
    };
    // SAFETY: `out` passed `check_out`, writable by the contract.
    unsafe { write_out(out, e) };
    AermanCode::Ok
}

/// Back to the prior (no payload).
///
/// # Safety
/// As for `aerman_payload_estimator_update`.
#[no_mangle]
pub unsafe extern "C" fn aerman_payload_estimator_reset(
    est: *mut AermanPayloadEstimator,
) -> AermanCode {
    // SAFETY: checked by `estimator_mut`, unaliased by the contract.
    let st = take!(unsafe { estimator_mut(est) });
    st.estimator.reset();
    AermanCode::Ok
}
