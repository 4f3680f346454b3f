//! The `extern "C"` functions. Each checks its pointers (`checks`), converts
//! (`convert`) and returns an [`AermanCode`]; none allocates or unwinds.

use crate::checks::{
    check_optional_out, check_out, code_of, finish_init, read_in, state, state_mut,
    write_optional_out, write_out,
};
use crate::convert::{
    controller_from_params, default_config, diagnostics, model_from_params, step_controller,
    NO_ERROR,
};
use crate::types::*;
use core::ptr;

/// Fill `out` with the core's default options (dt = 1 ms, compensation on,
/// eq21 momentum, the default noise model, max tilt 0.6 rad, the default
/// filter time constants).
///
/// # Safety
/// `out` must be NULL or point to writable memory for an `AermanConfig`.
#[no_mangle]
pub unsafe extern "C" fn aerman_config_default(out: *mut AermanConfig) -> AermanCode {
    take!(check_out(out));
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
    take!(check_optional_out(error));
    // SAFETY: `model` is checked by `read_in`, readable by the contract.
    let p = take!(unsafe { read_in(model) });
    let (code, err) = match model_from_params(&p) {
        Ok(_) => (AermanCode::Ok, NO_ERROR),
        Err(e) => (AermanCode::InvalidModel, e),
    };
    // SAFETY: `error` passed `check_optional_out`, writable by the contract.
    unsafe { write_optional_out(error, err) };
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
    let st = ctrl.cast::<State>();
    take!(check_out(st));
    take!(check_optional_out(error));
    // SAFETY: checked by `read_in`, readable by the contract.
    let p = take!(unsafe { read_in(model) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let g = take!(unsafe { read_in(gains) });
    // SAFETY: checked by `read_in`, readable by the contract.
    let c = take!(unsafe { read_in(config) });
    let built = controller_from_params(&p, &g, &c).map(|controller| State {
        magic: MAGIC,
        controller,
    });
    // SAFETY: `st` passed `check_out` for `State` (non-null, aligned) and is
    // writable for AERMAN_CONTROLLER_SIZE ≥ size_of::<State>() bytes by the
    // contract; `error` passed `check_optional_out`.
    unsafe { finish_init(st, ptr::addr_of_mut!((*st).magic), built, error) }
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
    take!(check_out(out));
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
    take!(check_out(out));
    // SAFETY: `ctrl` is checked by `state`, readable by the contract.
    let d = diagnostics(&take!(unsafe { state(ctrl) }).controller);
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

/// Mark failed rotors: bit i of `healthy` set = rotor i healthy (bits past
/// the rotor count ignored; `0xFFFFFFFF` = all healthy). Allocation and the
/// estimator drop failed rotors (commanded at min_speed), the hover command
/// is recomputed, and `lost_axes` (optional, may be NULL) receives the
/// `AERMAN_LOST_*` bits of the axes lost at hover. When roll, pitch or
/// thrust is lost, every step returns `AERMAN_CODE_SAFE_COMMAND` with
/// `AERMAN_STATUS_CONTROL_LOST`.
///
/// # Safety
/// As for `aerman_controller_step`; `lost_axes` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn aerman_controller_set_rotor_health(
    ctrl: *mut AermanController,
    healthy: u32,
    lost_axes: *mut u32,
) -> AermanCode {
    take!(check_optional_out(lost_axes));
    // SAFETY: `ctrl` is checked by `state_mut` and unaliased by the contract.
    let st = take!(unsafe { state_mut(ctrl) });
    let lost = st.controller.set_rotor_health(healthy);
    // SAFETY: `lost_axes` passed `check_optional_out`.
    unsafe { write_optional_out(lost_axes, lost) };
    AermanCode::Ok
}
