//! Payload identification through the C ABI equals the core's, bit for bit:
//! `aerman_controller_set_payload`, `identify_payload` in `AermanConfig`,
//! and the stand-alone `AermanPayloadEstimator`; refusals are reported.
//! (f64 build: it compares with the f64 core.)
#![cfg(not(feature = "f32"))]
#![allow(unsafe_code, clippy::indexing_slicing, clippy::unwrap_used)]

mod common;

use aerman_benches::{measurement, paper_model, pd_gains, setpoint};
use aerman_core::control::{Controller, ControllerConfig};
use aerman_core::payload::{PayloadConfig, PayloadEstimator};
use aerman_core::Vec3;
use aerman_ffi::*;

fn no_error() -> AermanError {
    AermanError {
        field: AERMAN_FIELD_NONE,
        link: 0,
        option: AERMAN_CONFIG_OPTION_NONE,
        kind: AERMAN_ERROR_KIND_NONE,
    }
}

fn init_with(config: &AermanConfig) -> Box<AermanController> {
    let model = paper_model().unwrap();
    let mut st = common::zeroed_state();
    let (p, g) = (common::params(&model), common::gains(&pd_gains()));
    let mut err = no_error();
    // SAFETY: every pointer is valid for its type.
    let code = unsafe { aerman_controller_init(&mut *st, &p, &g, config, &mut err) };
    assert_eq!(code, AermanCode::Ok, "{err:?}");
    st
}

#[test]
fn set_payload_equals_the_core() {
    let model = paper_model().unwrap();
    let mut st = common::init(&model);
    let mut core = Controller::new(&model, &pd_gains(), ControllerConfig::default()).unwrap();
    let com = [0.04, -0.02, 0.01];
    let mut err = no_error();
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_set_payload(&mut *st, 0.3, &com, 0, &mut err) };
    assert_eq!(code, AermanCode::Ok);
    core.set_payload(0.3, &Vec3::new(com[0], com[1], com[2]), None)
        .unwrap();
    let sp = common::setpoint(&setpoint());
    for k in 0..200 {
        let m = measurement(&model, k);
        let (_, out) = common::step(&mut st, &common::measurement(&m, 2), &sp);
        assert_eq!(out.rotor_speeds, core.step(&m, &setpoint()).rotor_speeds);
    }
    let mut p = AermanPayload {
        mass: -1.0,
        com: [0.0; 3],
        link: 9,
    };
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { aerman_controller_payload(&*st, &mut p) },
        AermanCode::Ok
    );
    assert_eq!((p.mass, p.link), (0.3, 2));
    // A negative mass is refused by the core and named.
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_set_payload(&mut *st, -0.1, &com, 0, &mut err) };
    assert_eq!(code, AermanCode::InvalidModel);
    assert_eq!(
        (err.field, err.kind),
        (Field::LinkMass as i32, ErrorKind::NotPositive as i32)
    );
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_set_payload(&mut *st, 0.1, &com, 3, &mut err) };
    assert_eq!(code, AermanCode::InvalidModel);
    assert_eq!(err.field, Field::ArmLinks as i32);
}

#[test]
fn identify_payload_in_the_config_equals_the_core() {
    let model = paper_model().unwrap();
    let mut c = common::c_default_config();
    assert_eq!(c.identify_payload, 0);
    c.identify_payload = 1;
    let mut st = init_with(&c);
    let cfg = ControllerConfig {
        identify_payload: true,
        ..ControllerConfig::default()
    };
    let mut core = Controller::new(&model, &pd_gains(), cfg).unwrap();
    let sp = common::setpoint(&setpoint());
    for k in 0..300 {
        let m = measurement(&model, k);
        let (_, out) = common::step(&mut st, &common::measurement(&m, 2), &sp);
        let o = core.step(&m, &setpoint());
        assert_eq!((out.rotor_speeds, out.status), (o.rotor_speeds, o.status.0));
    }
    let mut e = std::mem::MaybeUninit::<AermanPayloadEstimate>::uninit();
    // SAFETY: valid pointers; written in full on OK (asserted).
    let e = unsafe {
        assert_eq!(
            aerman_controller_payload_estimate(&*st, e.as_mut_ptr()),
            AermanCode::Ok
        );
        e.assume_init()
    };
    assert_eq!(e.theta[0], core.payload_estimate().theta.x);
    // A payload option out of range is refused with identification on only.
    c.payload.window = 0.0;
    let mut st2 = common::zeroed_state();
    let (p, g) = (common::params(&model), common::gains(&pd_gains()));
    let mut err = no_error();
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_init(&mut *st2, &p, &g, &c, &mut err) };
    assert_eq!(code, AermanCode::InvalidConfig);
    assert_eq!(err.option, ConfigOption::PayloadWindow as i32);
    c.identify_payload = 0;
    // SAFETY: valid pointers.
    let code = unsafe { aerman_controller_init(&mut *st2, &p, &g, &c, &mut err) };
    assert_eq!(code, AermanCode::Ok);
}

#[test]
fn the_standalone_estimator_equals_the_core() {
    let model = paper_model().unwrap();
    let p = common::params(&model);
    let mut c = std::mem::MaybeUninit::<AermanPayloadConfig>::uninit();
    // SAFETY: valid pointer; written in full on OK (asserted).
    let cfg = unsafe {
        assert_eq!(
            aerman_payload_config_default(c.as_mut_ptr()),
            AermanCode::Ok
        );
        c.assume_init()
    };
    let mut est = Box::new(AermanPayloadEstimator {
        words: [0; AERMAN_PAYLOAD_ESTIMATOR_WORDS],
    });
    let mut out = std::mem::MaybeUninit::<AermanPayloadEstimate>::uninit();
    let m0 = common::measurement(&measurement(&model, 0), 2);
    // SAFETY: valid pointers; a zeroed estimator is not initialised.
    let code = unsafe { aerman_payload_estimator_update(&mut *est, &m0, out.as_mut_ptr()) };
    assert_eq!(code, AermanCode::NotInitialised);
    let mut err = no_error();
    // SAFETY: valid pointers.
    let code = unsafe { aerman_payload_estimator_init(&mut *est, &p, 1e-3, 0, &cfg, &mut err) };
    assert_eq!(code, AermanCode::Ok, "{err:?}");
    let mut core = PayloadEstimator::new(&model, 1e-3, None, PayloadConfig::default()).unwrap();
    for k in 0..300 {
        let mut m = measurement(&model, k);
        m.rotor_speeds = Some([620.0 + k as f64 * 0.01; aerman_core::allocation::MAX_ROTORS]);
        let cm = common::measurement(&m, 2);
        // SAFETY: valid pointers; `out` written on OK (asserted).
        let e = unsafe {
            assert_eq!(
                aerman_payload_estimator_update(&mut *est, &cm, out.as_mut_ptr()),
                AermanCode::Ok
            );
            out.assume_init()
        };
        let want = core.update(&m);
        assert_eq!((e.mass, e.status), (want.mass, want.status.0));
        assert_eq!(e.covariance[5], want.covariance[(1, 1)]);
    }
    // A wrong joint count is refused and named.
    let mut bad = common::measurement(&measurement(&model, 300), 2);
    bad.n_joints = 3;
    // SAFETY: valid pointers; `out` written on OK (asserted).
    let e = unsafe {
        assert_eq!(
            aerman_payload_estimator_update(&mut *est, &bad, out.as_mut_ptr()),
            AermanCode::Ok
        );
        out.assume_init()
    };
    assert_ne!(e.status & AERMAN_PAYLOAD_STATUS_INPUT_REJECTED, 0);
    assert_eq!(e.error_input, AERMAN_INPUT_N_JOINTS);
    // Options are the core's to refuse.
    let zero = AermanPayloadConfig { window: 0.0, ..cfg };
    // SAFETY: valid pointers.
    let code = unsafe { aerman_payload_estimator_init(&mut *est, &p, 1e-3, 0, &zero, &mut err) };
    assert_eq!(code, AermanCode::InvalidConfig);
    assert_eq!(err.option, ConfigOption::PayloadWindow as i32);
    // SAFETY: valid pointers; the failed init marked it uninitialised.
    assert_eq!(
        unsafe { aerman_payload_estimator_reset(&mut *est) },
        AermanCode::NotInitialised
    );
}
