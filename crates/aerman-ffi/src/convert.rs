//! Between the C types and the core's: parameters in, commands and
//! diagnostics out, and the core's errors as an [`AermanError`] or the
//! `error_*` codes of an output. Nothing here re-checks what the core
//! checks: the model's physics (`Model::new`), the gains and options
//! (`Controller::new`, `ControllerConfig::validate`) and every step input
//! are refused by the core, and only mapped here.

use crate::checks::link_count;
use crate::types::*;
use aerman_core::control::{ControlOutput, Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::disturbance::TauForm;
use aerman_core::estimator::Measurement;
use aerman_core::model::{Rotor, RotorGeometry};
use aerman_core::{
    ConfigError, LinkParams, Mat3, Model, ModelError, Placement, Real, RotorParams, UavParams,
    Vec3, MAX_LINKS,
};

fn v3(a: &[Real; 3]) -> Vec3 {
    let [x, y, z] = *a;
    Vec3::new(x, y, z)
}

/// Row-major 3×3.
fn m3(a: &[Real; 9]) -> Mat3 {
    let [a00, a01, a02, a10, a11, a12, a20, a21, a22] = *a;
    Mat3::new(a00, a01, a02, a10, a11, a12, a20, a21, a22)
}

fn a3(v: &Vec3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

/// No error: what a successful call writes to its `AermanError`.
pub(crate) const NO_ERROR: AermanError = AermanError {
    field: AERMAN_FIELD_NONE,
    link: -1,
    option: AERMAN_CONFIG_OPTION_NONE,
    kind: AERMAN_ERROR_KIND_NONE,
};

/// A core model error in C: the field, its link and the kind.
pub(crate) fn model_error(e: ModelError) -> AermanError {
    AermanError {
        field: e.field as i32,
        link: e.link,
        kind: e.kind as i32,
        ..NO_ERROR
    }
}

/// A core option error in C, with its code: `InvalidGains` for the gain
/// matrix, `InvalidConfig` for every other option.
fn config_error(e: ConfigError) -> (AermanCode, AermanError) {
    let code = if e.option == ConfigOption::Gains {
        AermanCode::InvalidGains
    } else {
        AermanCode::InvalidConfig
    };
    let err = AermanError {
        option: e.option as i32,
        kind: e.kind as i32,
        ..NO_ERROR
    };
    (code, err)
}

/// The C model parameters as a core [`Model`] (which validates them).
pub fn model_from_params(p: &AermanModelParams) -> Result<Model, AermanError> {
    // More links than the C array holds cannot be read; the core refuses
    // every other count (an empty arm included).
    let Some(n) = link_count(p.n_links) else {
        return Err(AermanError {
            field: Field::ArmLinks as i32,
            kind: ErrorKind::BadCount as i32,
            ..NO_ERROR
        });
    };
    let mut links = [LinkParams::empty(); MAX_LINKS];
    for (dst, src) in links.iter_mut().zip(p.links.iter()) {
        *dst = LinkParams {
            placement: (src.has_placement != 0).then(|| Placement {
                rotation: m3(&src.placement_rotation),
                translation: v3(&src.placement_translation),
            }),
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
            time_constant: p.rotor_time_constant,
            // The C convention: 0 = no limit (the core's +∞).
            slew_rate: if p.rotor_slew_rate == 0.0 {
                Real::INFINITY
            } else {
                p.rotor_slew_rate
            },
            geometry: rotor_geometry(p),
        },
        v3(&p.base_position),
        m3(&p.base_rotation),
        links.get(..n).unwrap_or(&[]),
    )
    .map_err(model_error)
}

/// The defaults of the core (`ControllerConfig::default()`).
pub fn default_config() -> AermanConfig {
    let c = ControllerConfig::default();
    AermanConfig {
        dt: c.dt,
        compensate: u32::from(c.compensate),
        exact: u32::from(c.form == TauForm::Exact),
        noise: c.noise,
        max_tilt: c.max_tilt,
        derivative_tau: c.derivative_tau,
        accel_tau: c.accel_tau,
        // 0 = the model's default, decided at init.
        reject_unmodelled: 0,
        delay_steps: c.delay_steps,
        max_position_error: c.max_position_error,
        integral_gain: c.integral_gain,
        integral_limit: c.integral_limit,
        identify_payload: u32::from(c.identify_payload),
        payload_link: c.payload_link,
        payload: crate::payload::default_payload_config(),
        // 0 = the model's default, decided at init (`ControllerConfig::for_model`).
        skip_angular_acceleration: 0,
        // 0 = the model's default, decided at init.
        rotor_lead_tau: 0.0,
        // 0 = the model's default, decided at init.
        tilt_integral: 0,
        // 0 = the model's default, decided at init.
        unmodelled_torque_fraction: 0.0,
    }
}

/// A C tri-state switch: 0 = `default`, 2 = off, any other value = on.
fn switch(v: u32, default: bool) -> bool {
    match v {
        0 => default,
        2 => false,
        _ => true,
    }
}

/// A C quantity with a model default: 0 = `default`, negative = 0 (none),
/// else as given (the core refuses a NaN or a value out of its range).
fn or_default(v: Real, default: Real) -> Real {
    if v == 0.0 {
        default
    } else if v < 0.0 {
        0.0
    } else {
        v
    }
}

/// The core controller for C parameters, gains and options; the core
/// validates all three.
pub fn controller_from_params(
    p: &AermanModelParams,
    g: &AermanGains,
    c: &AermanConfig,
) -> Result<Controller, (AermanCode, AermanError)> {
    let model = model_from_params(p).map_err(|e| (AermanCode::InvalidModel, e))?;
    let model_default = ControllerConfig::for_model(&model);
    let cfg = ControllerConfig {
        dt: c.dt,
        compensate: c.compensate != 0,
        form: if c.exact != 0 {
            TauForm::Exact
        } else {
            TauForm::Paper
        },
        noise: c.noise,
        max_tilt: c.max_tilt,
        derivative_tau: c.derivative_tau,
        accel_tau: c.accel_tau,
        reject_unmodelled: switch(c.reject_unmodelled, model_default.reject_unmodelled),
        tilt_integral: switch(c.tilt_integral, model_default.tilt_integral),
        unmodelled_torque_fraction: or_default(
            c.unmodelled_torque_fraction,
            model_default.unmodelled_torque_fraction,
        ),
        delay_steps: c.delay_steps,
        max_position_error: c.max_position_error,
        integral_gain: c.integral_gain,
        integral_limit: c.integral_limit,
        // 0: the model's default (`ControllerConfig::for_model`), 2: the
        // paper's terms whatever the rotors, any other: skip them.
        compensate_angular_acceleration: match c.skip_angular_acceleration {
            0 => model_default.compensate_angular_acceleration,
            2 => true,
            _ => false,
        },
        rotor_lead_tau: or_default(c.rotor_lead_tau, model_default.rotor_lead_tau),
        ..model_default
    };
    // The payload options count only with `identify_payload` (a config
    // zeroed by hand, identification off, builds as before them).
    let cfg = if c.identify_payload != 0 {
        let (payload, payload_limits) = crate::payload::payload_options(&c.payload);
        ControllerConfig {
            identify_payload: true,
            payload_link: c.payload_link,
            payload,
            payload_limits,
            ..cfg
        }
    } else {
        cfg
    };
    Controller::new(&model, &GainMatrix::from_row_slice(&g.k), cfg).map_err(config_error)
}

pub(crate) fn measurement(m: &AermanMeasurement) -> Measurement {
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

/// The core's geometry of `rotor_count` rotors (None for 0, the eq22
/// hexarotor); the C zero conventions of `AermanRotor` resolved. The
/// core checks the count and every rotor.
fn rotor_geometry(p: &AermanModelParams) -> Option<RotorGeometry> {
    if p.rotor_count == 0 {
        return None;
    }
    let mut g = RotorGeometry::from_slice(&[]);
    for (dst, src) in g.rotors.iter_mut().zip(p.rotors.iter()) {
        let axis = if src.axis == [0.0; 3] {
            [0.0, 0.0, -1.0]
        } else {
            src.axis
        };
        let coeff = |c: Real| (c != 0.0).then_some(c);
        *dst = Rotor {
            position_b: v3(&src.position),
            axis_b: v3(&axis),
            spin: if src.spin == 0.0 { 1.0 } else { src.spin },
            thrust_coeff: coeff(src.thrust_coeff),
            torque_coeff: coeff(src.torque_coeff),
        };
    }
    g.count = p.rotor_count as usize;
    Some(g)
}

fn output(o: &ControlOutput, count: usize) -> AermanOutput {
    let (error_input, error_kind) = match o.error {
        Some(e) => (e.input as i32, e.kind as i32),
        None => (AERMAN_INPUT_NONE, AERMAN_ERROR_KIND_NONE),
    };
    AermanOutput {
        rotor_speeds: o.rotor_speeds,
        rotor_count: count as u32,
        status: o.status.0,
        error_input,
        error_kind,
    }
}

/// One step of a core controller through the C types: the command and its
/// code. A measurement whose `n_joints` differs from the model gives the
/// safe hover command and leaves the controller as it was (the core's
/// joint arrays have no length to check).
pub fn step_controller(
    c: &mut Controller,
    m: &AermanMeasurement,
    s: &AermanSetpoint,
) -> (AermanOutput, AermanCode) {
    if m.n_joints as usize != c.model().n_links() {
        let out = AermanOutput {
            rotor_speeds: *c.hover_speeds(),
            rotor_count: c.model().rotors().count() as u32,
            status: ControlStatus::INPUT_REJECTED,
            error_input: AERMAN_INPUT_N_JOINTS,
            error_kind: ErrorKind::WrongLength as i32,
        };
        return (out, AermanCode::SafeCommand);
    }
    let rotors = c.model().rotors().count();
    let o = c.step_ref(&measurement(m), &setpoint(s));
    let safe = ControlStatus::INPUT_REJECTED
        | ControlStatus::GIMBAL_LOCK
        | ControlStatus::NUMERIC_FAULT
        | ControlStatus::CONTROL_LOST;
    let code = if o.status.0 & safe != 0 {
        AermanCode::SafeCommand
    } else {
        AermanCode::Ok
    };
    (output(o, rotors), code)
}

/// The diagnostics of a core controller's last step.
pub fn diagnostics(c: &Controller) -> AermanDiagnostics {
    let o = c.last();
    let head = output(o, c.model().rotors().count());
    AermanDiagnostics {
        rotor_speeds: o.rotor_speeds,
        hover_speeds: *c.hover_speeds(),
        rotor_count: head.rotor_count,
        rotor_health: c.rotor_health(),
        lost_axes: c.lost_axes(),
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
        saturation: o.saturation,
        x: o.x,
        status: head.status,
        error_input: head.error_input,
        error_kind: head.error_kind,
        delivered_speeds: o.delivered_speeds,
        integral: o.integral,
    }
}
