//! Rotor geometry and rotor health through the C ABI: a quadrotor given as
//! `rotor_count` rotors steps with 4 speeds (the rest 0); the hexarotor
//! without rotors 1-3 reports `AERMAN_LOST_THRUST`, steps with
//! `AERMAN_STATUS_CONTROL_LOST` and `AERMAN_CODE_SAFE_COMMAND`, and is
//! nominal again once every rotor is healthy.
#![cfg(not(feature = "f32"))]
#![allow(unsafe_code)]

mod common;

use aerman_benches::{measurement, paper_model, setpoint};
use aerman_ffi::*;
use common::*;

#[test]
fn health_mask_and_control_lost() {
    let model = paper_model().unwrap();
    let mut st = init(&model);
    let m = common::measurement(&measurement(&model, 0), model.n_links());
    let s = common::setpoint(&setpoint());
    let mut lost = 0u32;
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_set_rotor_health(&mut *st, !0b111, &mut lost) };
    assert_eq!(code, AermanCode::Ok);
    assert_ne!(lost & AERMAN_LOST_THRUST, 0);
    let (code, out) = step(&mut st, &m, &s);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_ne!(out.status & ControlStatus::CONTROL_LOST, 0);
    assert_eq!(out.rotor_count, 6);
    // NULL `lost_axes` is allowed.
    // SAFETY: valid controller pointer, NULL optional output.
    let code =
        unsafe { aerman_controller_set_rotor_health(&mut *st, u32::MAX, std::ptr::null_mut()) };
    assert_eq!(code, AermanCode::Ok);
    let (code, out) = step(&mut st, &m, &s);
    assert_eq!(code, AermanCode::Ok);
    assert_eq!(out.status & ControlStatus::CONTROL_LOST, 0);
}

#[test]
fn quadrotor_geometry_through_the_abi() {
    let model = paper_model().unwrap();
    let mut p = params(&model);
    let a = 0.3 / 2f64.sqrt();
    for (i, (x, y, s)) in [(a, a, 1.0), (-a, -a, 1.0), (a, -a, -1.0), (-a, a, -1.0)]
        .into_iter()
        .enumerate()
    {
        p.rotors[i] = AermanRotor {
            position: [x, y, 0.0],
            spin: s,
            thrust_coeff: 2.0e-5,
            ..AermanRotor::default()
        };
    }
    p.rotor_count = 4;
    let g = gains(&aerman_benches::pd_gains());
    let c = c_default_config();
    let mut st = zeroed_state();
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_init(&mut *st, &p, &g, &c, std::ptr::null_mut()) };
    assert_eq!(code, AermanCode::Ok);
    let m = common::measurement(&measurement(&model, 0), model.n_links());
    let (code, out) = step(&mut st, &m, &common::setpoint(&setpoint()));
    assert_eq!(code, AermanCode::Ok);
    assert_eq!(out.rotor_count, 4);
    assert!(out.rotor_speeds[..4]
        .iter()
        .all(|w| *w >= 150.0 && *w <= 1050.0));
    assert!(out.rotor_speeds[4..].iter().all(|w| *w == 0.0));
    // A rotor count of 3 is refused, naming the field.
    p.rotor_count = 3;
    let mut err = AermanError {
        field: AERMAN_FIELD_NONE,
        link: 0,
        option: AERMAN_CONFIG_OPTION_NONE,
        kind: AERMAN_ERROR_KIND_NONE,
    };
    // SAFETY: valid pointers.
    let code = unsafe { aerman_model_check(&p, &mut err) };
    assert_eq!(code, AermanCode::InvalidModel);
    assert_eq!(err.field, Field::RotorCount as i32);
}
