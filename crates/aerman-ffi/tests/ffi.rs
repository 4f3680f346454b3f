//! The C ABI against the core it wraps, and its refusals. One file over 400
//! lines: every test drives the same init/step/diagnostics cycle through the
//! shared helpers of `common`, and splitting it would split that cycle.
// Bit-for-bit against the f64 core and f64 fuzz values: the f64 ABI only
// (the f32 core is compared with the f64 one in tests/f32_replay.rs).
#![cfg(not(feature = "f32"))]
#![allow(unsafe_code)]

mod common;

use aerman_benches::{controller, measurement, paper_model, pd_gains, setpoint, seven_link_model};
use aerman_ffi::*;
use common::*;
use std::mem::MaybeUninit;
use std::ptr;

fn no_error() -> AermanError {
    AermanError {
        field: AERMAN_FIELD_NONE,
        link: 7,
        option: AERMAN_CONFIG_OPTION_NONE,
        kind: AERMAN_ERROR_KIND_NONE,
    }
}

/// Init a fresh state with the given inputs; returns the code and error.
fn try_init(
    p: &AermanModelParams,
    g: &AermanGains,
    c: &AermanConfig,
) -> (AermanCode, AermanError, Box<AermanController>) {
    let mut st = zeroed_state();
    let mut err = no_error();
    // SAFETY: valid pointers for their types.
    let code = unsafe { aerman_controller_init(&mut *st, p, g, c, &mut err) };
    (code, err, st)
}

/// Every step output and diagnostic of the FFI equals, bit for bit, the
/// core `Controller` run on the same sequence (2-link and 7-link arms).
/// The seven-link arm as general joints (placements), base at Σ_B.
fn placed_seven() -> Result<aerman_core::Model, aerman_core::ModelError> {
    use aerman_core::fixtures as fx;
    let links = fx::dh_to_placements(
        &fx::paper_base_position(),
        &fx::paper_base_rotation(),
        &fx::seven_links(),
    );
    aerman_core::Model::new(
        fx::GRAVITY,
        fx::paper_uav(),
        fx::paper_rotors(),
        aerman_core::Vec3::zeros(),
        aerman_core::Mat3::identity(),
        &links,
    )
}

#[test]
fn ffi_step_equals_core_step() {
    for model in [
        paper_model().unwrap(),
        seven_link_model().unwrap(),
        placed_seven().unwrap(),
    ] {
        let n = model.n_links();
        let mut core = controller(&model).unwrap();
        let mut st = init(&model);
        let sp = setpoint();
        let csp = common::setpoint(&sp);
        for k in 0..500 {
            let mut m = measurement(&model, k);
            if k % 7 == 3 {
                m.rotor_speeds = Some([700.0 + k as f64 * 0.1; 8]);
            }
            if k % 11 == 5 {
                m.qdd = Some([0.3; 7]);
            }
            if k % 13 == 0 {
                m.specific_force_b = None;
            }
            let want = core.step(&m, &sp);
            let (code, got) = step(&mut st, &common::measurement(&m, n), &csp);
            assert_eq!(code, AermanCode::Ok);
            assert_eq!(got.rotor_speeds, want.rotor_speeds, "step {k}");
            assert_eq!(got.status, want.status.0);
            let mut d = MaybeUninit::<AermanDiagnostics>::uninit();
            // SAFETY: valid pointers; written fully on OK (asserted).
            let d = unsafe {
                assert_eq!(
                    aerman_controller_diagnostics(&*st, d.as_mut_ptr()),
                    AermanCode::Ok
                );
                d.assume_init()
            };
            assert_eq!(d.rotor_speeds, want.rotor_speeds);
            assert_eq!(d.hover_speeds, *core.hover_speeds());
            assert_eq!(d.nu1, a3(&want.nu1));
            assert_eq!(d.nu2, a3(&want.nu2));
            assert_eq!(d.euler_d, a3(&want.euler_d));
            assert_eq!(d.thrust, want.thrust);
            assert_eq!(d.torque, a3(&want.torque_b));
            assert_eq!(d.f_dis_hat, a3(&want.f_dis_hat_n));
            assert_eq!(d.tau_dis_hat, a3(&want.tau_dis_hat_b));
            assert_eq!(d.x, want.x);
            assert_eq!(d.saturation, want.saturation);
            assert_eq!(d.delivered_speeds, want.delivered_speeds);
            assert_eq!(d.integral, want.integral);
            assert_eq!((d.status, d.error_input), (got.status, got.error_input));
        }
    }
}

/// Refused inputs give the core's safe hover command with
/// `AERMAN_CODE_SAFE_COMMAND`, name the input, and the controller goes on.
#[test]
fn bad_inputs_give_the_safe_command() {
    let model = paper_model().unwrap();
    let core = controller(&model).unwrap();
    let hover = *core.hover_speeds();
    let mut st = init(&model);
    let csp = common::setpoint(&setpoint());
    let good = common::measurement(&measurement(&model, 0), 2);
    assert_eq!(step(&mut st, &good, &csp).0, AermanCode::Ok);

    let mut m = good;
    m.velocity[1] = f64::NAN;
    let (code, out) = step(&mut st, &m, &csp);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_eq!(out.rotor_speeds, hover);
    assert_ne!(out.status & ControlStatus::INPUT_REJECTED, 0);
    assert_eq!(
        (out.error_input, out.error_kind),
        (Input::Velocity as i32, ErrorKind::NonFinite as i32)
    );

    let mut m = good;
    m.n_joints = 3;
    let (code, out) = step(&mut st, &m, &csp);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_eq!(out.rotor_speeds, hover);
    assert_eq!(
        (out.error_input, out.error_kind),
        (AERMAN_INPUT_N_JOINTS, ErrorKind::WrongLength as i32)
    );

    let mut m = good;
    m.euler[1] = std::f64::consts::FRAC_PI_2;
    let (code, out) = step(&mut st, &m, &csp);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_ne!(out.status & ControlStatus::GIMBAL_LOCK, 0);

    let mut sp = csp;
    sp.yaw = f64::INFINITY;
    let (code, out) = step(&mut st, &good, &sp);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_eq!(out.error_input, Input::Setpoint as i32);

    let mut m = good;
    m.has_rotor_speeds = 1;
    m.rotor_speeds = [-1.0; 8];
    let (code, out) = step(&mut st, &m, &csp);
    assert_eq!(code, AermanCode::SafeCommand);
    assert_eq!(
        (out.error_input, out.error_kind),
        (Input::RotorSpeeds as i32, ErrorKind::NotPositive as i32)
    );

    for k in 1..50 {
        let m = common::measurement(&measurement(&model, k), 2);
        let (code, out) = step(&mut st, &m, &csp);
        assert_eq!(code, AermanCode::Ok);
        assert_eq!(out.status, 0);
    }
}

/// Model, gain and option errors are reported with the field, link or
/// option they are about, and leave the state uninitialised.
#[test]
fn init_refuses_bad_parameters() {
    let model = paper_model().unwrap();
    let p0 = params(&model);
    let g0 = gains(&pd_gains());
    let c0 = c_default_config();
    assert_eq!(try_init(&p0, &g0, &c0).0, AermanCode::Ok);

    let mut p = p0;
    p.links[1].mass = -0.1;
    let (code, err, mut st) = try_init(&p, &g0, &c0);
    assert_eq!(code, AermanCode::InvalidModel);
    assert_eq!(
        (err.field, err.link, err.kind),
        (Field::LinkMass as i32, 1, ErrorKind::NotPositive as i32)
    );
    let csp = common::setpoint(&setpoint());
    let m = common::measurement(&measurement(&model, 0), 2);
    let mut out = MaybeUninit::<AermanOutput>::uninit();
    // SAFETY: valid pointers; the state is not initialised, which the
    // function detects from the magic word.
    let code = unsafe { aerman_controller_step(&mut *st, &m, &csp, out.as_mut_ptr()) };
    assert_eq!(code, AermanCode::NotInitialised);

    for n in [0, 8, u32::MAX] {
        let mut p = p0;
        p.n_links = n;
        let (code, err, _) = try_init(&p, &g0, &c0);
        assert_eq!(code, AermanCode::InvalidModel);
        assert_eq!(
            (err.field, err.kind),
            (Field::ArmLinks as i32, ErrorKind::BadCount as i32)
        );
    }
    let mut p = p0;
    p.uav_inertia[1] = 0.01;
    let (_, err, _) = try_init(&p, &g0, &c0);
    assert_eq!(
        (err.field, err.link, err.kind),
        (Field::UavInertia as i32, -1, ErrorKind::NotSymmetric as i32)
    );
    let mut p = p0;
    p.base_rotation[0] = 2.0;
    assert_eq!(
        try_init(&p, &g0, &c0).1.field,
        Field::ArmBaseRotation as i32
    );
    // A placement is read only with has_placement set, then checked.
    let mut p = p0;
    p.links[1].placement_rotation = [2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    assert_eq!(try_init(&p, &g0, &c0).0, AermanCode::Ok);
    p.links[1].has_placement = 1;
    let (_, err, _) = try_init(&p, &g0, &c0);
    assert_eq!(
        (err.field, err.link, err.kind),
        (
            Field::LinkPlacementRotation as i32,
            1,
            ErrorKind::NotRotation as i32
        )
    );

    let mut g = g0;
    g.k[40] = f64::NAN;
    let (code, err, _) = try_init(&p0, &g, &c0);
    assert_eq!(code, AermanCode::InvalidGains);
    assert_eq!(
        (err.option, err.kind),
        (ConfigOption::Gains as i32, ErrorKind::NonFinite as i32)
    );

    type Case = (fn(&mut AermanConfig), ConfigOption, ErrorKind);
    let cases: [Case; 14] = [
        (|c| c.dt = 0.0, ConfigOption::Dt, ErrorKind::BadRange),
        (|c| c.dt = f64::NAN, ConfigOption::Dt, ErrorKind::NonFinite),
        (
            |c| c.max_tilt = 2.0,
            ConfigOption::MaxTilt,
            ErrorKind::BadRange,
        ),
        (
            |c| c.max_tilt = f64::NAN,
            ConfigOption::MaxTilt,
            ErrorKind::NonFinite,
        ),
        (
            |c| c.derivative_tau = -1.0,
            ConfigOption::DerivativeTau,
            ErrorKind::BadRange,
        ),
        (
            |c| c.accel_tau = f64::INFINITY,
            ConfigOption::AccelTau,
            ErrorKind::NonFinite,
        ),
        (
            |c| c.max_position_error = 0.0,
            ConfigOption::MaxPositionError,
            ErrorKind::NotPositive,
        ),
        (
            |c| c.max_position_error = f64::NAN,
            ConfigOption::MaxPositionError,
            ErrorKind::NonFinite,
        ),
        (
            |c| c.delay_steps = 33,
            ConfigOption::DelaySteps,
            ErrorKind::BadRange,
        ),
        (
            |c| c.noise.gyro = 0.0,
            ConfigOption::NoiseGyro,
            ErrorKind::NotPositive,
        ),
        (
            |c| c.noise.bias_linear = f64::NAN,
            ConfigOption::NoiseBiasLinear,
            ErrorKind::NonFinite,
        ),
        (
            |c| c.integral_gain = 1.0,
            ConfigOption::IntegralGain,
            ErrorKind::BadRange,
        ),
        (
            |c| c.rotor_lead_tau = f64::NAN,
            ConfigOption::RotorLeadTau,
            ErrorKind::NonFinite,
        ),
        (
            |c| c.unmodelled_torque_fraction = 1.5,
            ConfigOption::UnmodelledTorqueFraction,
            ErrorKind::BadRange,
        ),
    ];
    for (f, option, kind) in cases {
        let mut c = c0;
        f(&mut c);
        let (code, err, _) = try_init(&p0, &g0, &c);
        assert_eq!(code, AermanCode::InvalidConfig, "{option:?}");
        assert_eq!(
            (err.field, err.option, err.kind),
            (AERMAN_FIELD_NONE, option as i32, kind as i32)
        );
    }

    let mut err = no_error();
    // SAFETY: valid pointers.
    assert_eq!(unsafe { aerman_model_check(&p0, &mut err) }, AermanCode::Ok);
    assert_eq!(err.field, AERMAN_FIELD_NONE);
    let mut p = p0;
    p.rotor_min_speed = 2000.0;
    // SAFETY: valid pointers; a NULL error pointer is allowed.
    assert_eq!(
        unsafe { aerman_model_check(&p, ptr::null_mut()) },
        AermanCode::InvalidModel
    );
    // SAFETY: valid pointers.
    unsafe { aerman_model_check(&p, &mut err) };
    assert_eq!(
        (err.field, err.kind),
        (Field::RotorMaxSpeed as i32, ErrorKind::BadRange as i32)
    );
}

/// NULL and misaligned pointers are refused by every function before
/// anything is read or written.
#[test]
fn null_and_misaligned_pointers_are_refused() {
    let model = paper_model().unwrap();
    let p = params(&model);
    let g = gains(&pd_gains());
    let c = c_default_config();
    let m = common::measurement(&measurement(&model, 0), 2);
    let sp = common::setpoint(&setpoint());
    let mut st = init(&model);
    let mut out = MaybeUninit::<AermanOutput>::uninit();
    let mut diag = MaybeUninit::<AermanDiagnostics>::uninit();
    let null = AermanCode::NullPointer;
    // SAFETY: every non-null pointer is valid; the functions must refuse the
    // NULL ones without dereferencing them.
    unsafe {
        assert_eq!(aerman_config_default(ptr::null_mut()), null);
        assert_eq!(aerman_model_check(ptr::null(), ptr::null_mut()), null);
        let s: *mut AermanController = &mut *st;
        assert_eq!(
            aerman_controller_init(ptr::null_mut(), &p, &g, &c, ptr::null_mut()),
            null
        );
        assert_eq!(
            aerman_controller_init(s, ptr::null(), &g, &c, ptr::null_mut()),
            null
        );
        assert_eq!(
            aerman_controller_init(s, &p, ptr::null(), &c, ptr::null_mut()),
            null
        );
        assert_eq!(
            aerman_controller_init(s, &p, &g, ptr::null(), ptr::null_mut()),
            null
        );
        let o = out.as_mut_ptr();
        assert_eq!(aerman_controller_step(ptr::null_mut(), &m, &sp, o), null);
        assert_eq!(aerman_controller_step(s, ptr::null(), &sp, o), null);
        assert_eq!(aerman_controller_step(s, &m, ptr::null(), o), null);
        assert_eq!(aerman_controller_step(s, &m, &sp, ptr::null_mut()), null);
        assert_eq!(
            aerman_controller_diagnostics(ptr::null(), diag.as_mut_ptr()),
            null
        );
        assert_eq!(aerman_controller_diagnostics(s, ptr::null_mut()), null);
        assert_eq!(aerman_controller_reset(ptr::null_mut()), null);
        // A failed init call above must not have touched the state.
        assert_eq!(aerman_controller_step(s, &m, &sp, o), AermanCode::Ok);
        assert_eq!(aerman_controller_reset(s), AermanCode::Ok);

        // Misaligned: an 8-byte-aligned buffer offset by 4 bytes.
        let mut buf = vec![0u64; AERMAN_CONTROLLER_WORDS + 2];
        let bad = buf.as_mut_ptr().cast::<u8>().add(4);
        let mis = AermanCode::Misaligned;
        assert_eq!(
            aerman_controller_init(bad.cast(), &p, &g, &c, ptr::null_mut()),
            mis
        );
        assert_eq!(aerman_controller_step(bad.cast(), &m, &sp, o), mis);
        assert_eq!(aerman_controller_step(s, bad.cast(), &sp, o), mis);
        assert_eq!(aerman_controller_step(s, &m, &sp, bad.cast()), mis);
        assert_eq!(aerman_controller_reset(bad.cast()), mis);
        assert_eq!(aerman_config_default(bad.cast()), mis);
        // Zeroed memory is not an initialised controller.
        let zero = buf.as_mut_ptr().cast::<AermanController>();
        assert_eq!(
            aerman_controller_step(zero, &m, &sp, o),
            AermanCode::NotInitialised
        );
        assert_eq!(aerman_controller_reset(zero), AermanCode::NotInitialised);
    }
}

/// A byte copy of the state is an independent controller that continues
/// exactly as the original (the state holds no pointers).
#[test]
fn state_copies_continue_identically() {
    let model = seven_link_model().unwrap();
    let mut a = init(&model);
    let csp = common::setpoint(&setpoint());
    for k in 0..100 {
        step(
            &mut a,
            &common::measurement(&measurement(&model, k), 7),
            &csp,
        );
    }
    let mut b = zeroed_state();
    // SAFETY: both are valid, distinct buffers of AERMAN_CONTROLLER_SIZE bytes.
    unsafe { ptr::copy_nonoverlapping(&*a, &mut *b, 1) };
    for k in 100..200 {
        let m = common::measurement(&measurement(&model, k), 7);
        assert_eq!(step(&mut a, &m, &csp).1, step(&mut b, &m, &csp).1);
    }
}

/// The default configuration equals the core's defaults, and the state
/// buffer holds the Rust state with less than 50 % slack (keep
/// AERMAN_CONTROLLER_SIZE honest for firmware budgets).
#[test]
fn defaults_and_sizes() {
    let c = c_default_config();
    let d = aerman_core::control::ControllerConfig::default();
    assert_eq!(c.dt, d.dt);
    assert_eq!(c.compensate != 0, d.compensate);
    assert_eq!(c.max_tilt, d.max_tilt);
    assert_eq!(c.derivative_tau, d.derivative_tau);
    assert_eq!(c.accel_tau, d.accel_tau);
    // 0: the model's default (off for the paper's ideal rotors).
    assert_eq!(c.reject_unmodelled, 0);
    assert!(!d.reject_unmodelled);
    assert_eq!((c.tilt_integral, c.unmodelled_torque_fraction), (0, 0.0));
    assert_eq!(c.delay_steps, d.delay_steps);
    assert_eq!(c.max_position_error, d.max_position_error);
    assert_eq!(c.noise, d.noise);
    assert_eq!(c.integral_gain, d.integral_gain);
    assert_eq!(c.integral_limit, d.integral_limit);
    assert_eq!(
        c.exact != 0,
        d.form == aerman_core::disturbance::TauForm::Exact
    );
    assert!(state_size() <= AERMAN_CONTROLLER_SIZE);
    assert!(
        state_size() * 4 > AERMAN_CONTROLLER_SIZE * 3,
        "{}",
        state_size()
    );
    assert_eq!(
        std::mem::size_of::<AermanController>(),
        AERMAN_CONTROLLER_SIZE
    );
    assert_eq!(
        std::mem::align_of::<AermanController>(),
        AERMAN_CONTROLLER_ALIGN
    );
}

/// The appended rotor fields: zero means ideal rotors without a slew limit
/// (the core's `+∞`), a lagged model flies as the core's, and the core's
/// refusals are named. The appended integral options: zero means no
/// integral (eq32 as printed), an out-of-range gain is refused.
#[test]
fn rotor_dynamics_and_integral_fields() {
    let model = paper_model().unwrap();
    let p0 = params(&model);
    assert_eq!((p0.rotor_time_constant, p0.rotor_slew_rate), (0.0, 0.0));
    let g0 = gains(&pd_gains());
    let c0 = c_default_config();
    let rotors = aerman_core::RotorParams {
        time_constant: 0.04,
        slew_rate: 3.0e4,
        ..*model.rotors()
    };
    let lagged = aerman_core::Model::new(
        model.gravity(),
        *model.uav(),
        rotors,
        *model.base_position_b(),
        *model.base_rotation_b(),
        model.links(),
    )
    .unwrap();
    // The C default (0) is the core's default for the model: a lagged one
    // leaves out the ω̇_b terms (`ControllerConfig::for_model`).
    let cfg = aerman_core::control::ControllerConfig::for_model(&lagged);
    assert!(!cfg.compensate_angular_acceleration);
    let mut core = aerman_core::control::Controller::new(&lagged, &pd_gains(), cfg).unwrap();
    let mut st = init(&lagged);
    let csp = common::setpoint(&setpoint());
    for k in 0..200 {
        let m = measurement(&lagged, k);
        let want = core.step(&m, &setpoint());
        let (_, got) = step(&mut st, &common::measurement(&m, 2), &csp);
        assert_eq!(got.rotor_speeds, want.rotor_speeds, "step {k}");
    }
    // 2: the paper's ω̇_b terms whatever the rotors; a negative
    // rotor_lead_tau: no lead (the paper's command); 2: no observer and no
    // tilt integral.
    let mut c2 = c0;
    c2.skip_angular_acceleration = 2;
    c2.rotor_lead_tau = -1.0;
    c2.reject_unmodelled = 2;
    c2.tilt_integral = 2;
    let (code, _, mut st2) = try_init(&params(&lagged), &g0, &c2);
    assert_eq!(code, AermanCode::Ok);
    let paper_cfg = aerman_core::control::ControllerConfig::default();
    assert!(paper_cfg.compensate_angular_acceleration);
    let mut paper = aerman_core::control::Controller::new(&lagged, &pd_gains(), paper_cfg).unwrap();
    for k in 0..200 {
        let m = measurement(&lagged, k);
        let want = paper.step(&m, &setpoint());
        let (_, got) = step(&mut st2, &common::measurement(&m, 2), &csp);
        assert_eq!(got.rotor_speeds, want.rotor_speeds, "step {k}");
    }
    let refused = |p: &AermanModelParams| {
        let (code, err, _) = try_init(p, &g0, &c0);
        assert_eq!(code, AermanCode::InvalidModel);
        (err.field, err.kind)
    };
    let mut p = p0;
    p.rotor_slew_rate = -1.0;
    assert_eq!(
        refused(&p),
        (Field::RotorSlewRate as i32, ErrorKind::NotPositive as i32)
    );
    let mut p = p0;
    p.rotor_time_constant = -0.01;
    assert_eq!(
        refused(&p),
        (
            Field::RotorTimeConstant as i32,
            ErrorKind::NotPositive as i32
        )
    );
    let mut c = c0;
    c.integral_gain = 0.0;
    c.integral_limit = 0.0;
    assert_eq!(try_init(&p0, &g0, &c).0, AermanCode::Ok);
    // An integral gain of 1, a NaN lead and more than all of the observer's
    // torque are the core's refusals, named: `init_refuses_bad_parameters`.
}

/// `reject_unmodelled`, `tilt_integral` and `unmodelled_torque_fraction`
/// are the core's options: 0 = the model's default (the paper's model: off,
/// off, 1), 2 = off, other = on; the C step equals that core controller
/// bit for bit.
#[test]
fn observer_and_tilt_integral_map_to_the_core_options() {
    use aerman_core::control::{Controller, ControllerConfig};
    let model = paper_model().unwrap();
    let csp = common::setpoint(&setpoint());
    for (ru, ti, frac, want_cfg) in [
        (0, 0, 0.0, ControllerConfig::default()),
        (
            2,
            2,
            -1.0,
            ControllerConfig {
                unmodelled_torque_fraction: 0.0,
                ..ControllerConfig::default()
            },
        ),
        (
            1,
            1,
            0.5,
            ControllerConfig {
                reject_unmodelled: true,
                tilt_integral: true,
                unmodelled_torque_fraction: 0.5,
                ..ControllerConfig::default()
            },
        ),
    ] {
        let mut c = c_default_config();
        (
            c.reject_unmodelled,
            c.tilt_integral,
            c.unmodelled_torque_fraction,
        ) = (ru, ti, frac);
        let (code, _, mut st) = try_init(&params(&model), &gains(&pd_gains()), &c);
        assert_eq!(code, AermanCode::Ok);
        let mut core = Controller::new(&model, &pd_gains(), want_cfg).unwrap();
        for k in 0..100 {
            let m = measurement(&model, k);
            let want = core.step(&m, &setpoint());
            let (_, got) = step(&mut st, &common::measurement(&m, 2), &csp);
            assert_eq!(
                got.rotor_speeds, want.rotor_speeds,
                "{ru} {ti} {frac}: step {k}"
            );
        }
    }
}

/// `skip_angular_acceleration` is the core's
/// `compensate_angular_acceleration = false`: the C step equals that core
/// controller bit for bit and differs from the default one.
#[test]
fn skip_angular_acceleration_maps_to_the_core_option() {
    use aerman_core::control::{Controller, ControllerConfig};
    let model = paper_model().unwrap();
    let mut c = c_default_config();
    assert_eq!(c.skip_angular_acceleration, 0);
    c.skip_angular_acceleration = 1;
    let (code, _, mut st) = try_init(&params(&model), &gains(&pd_gains()), &c);
    assert_eq!(code, AermanCode::Ok);
    let cfg = ControllerConfig {
        compensate_angular_acceleration: false,
        ..ControllerConfig::default()
    };
    let mut core = Controller::new(&model, &pd_gains(), cfg).unwrap();
    let mut paper = Controller::new(&model, &pd_gains(), ControllerConfig::default()).unwrap();
    let csp = common::setpoint(&setpoint());
    let mut differs = false;
    for k in 0..200 {
        let m = measurement(&model, k);
        let want = core.step(&m, &setpoint());
        differs |= paper.step(&m, &setpoint()).rotor_speeds != want.rotor_speeds;
        let (_, got) = step(&mut st, &common::measurement(&m, 2), &csp);
        assert_eq!(got.rotor_speeds, want.rotor_speeds, "step {k}");
    }
    assert!(differs);
}
