//! Argument conversion at the Python boundary: every shape is checked and
//! the argument named in the error.

use aerman_core::{
    ConfigError, ConfigOption, ErrorKind, Field, Input, InputError, Mat3,
    ModelError as CoreModelError, Vec3,
};
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Any array-like of numbers, as float64.
pub fn array_arg<'py>(name: &str, obj: &Bound<'py, PyAny>) -> PyResult<ArrayArg<'py>> {
    obj.extract::<ArrayArg<'py>>()
        .map_err(|_| PyValueError::new_err(format!("{name}: expected an array of numbers")))
}

pub fn check_shape(name: &str, a: &ArrayArg<'_>, shape: &[usize]) -> PyResult<()> {
    if a.shape() == shape {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: expected shape {}, got {}",
            fmt_shape(shape),
            fmt_shape(a.shape())
        )))
    }
}

fn fmt_shape(s: &[usize]) -> String {
    match s {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Fast path: a 1-D float64 numpy array of length `n`, copied into `out`.
/// Returns false for anything else (then `out` may be partly written; the
/// callers overwrite it through the general array-like conversion). Reads
/// element by element (`get_owned`, any strides) instead of through a
/// read-only borrow: numpy's borrow tracking costs more than copying the
/// at most 7 numbers.
pub fn copy_f64_vector(obj: &Bound<'_, PyAny>, out: &mut [f64]) -> bool {
    let Ok(arr) = obj.cast::<PyArray1<f64>>() else {
        return false;
    };
    if arr.len() != out.len() {
        return false;
    }
    for (i, o) in out.iter_mut().enumerate() {
        match arr.get_owned([i]) {
            Some(v) => *o = v,
            None => return false,
        }
    }
    true
}

pub fn vec3_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    let mut buf = [0.0; 3];
    if copy_f64_vector(obj, &mut buf) {
        return Ok(Vec3::from(buf));
    }
    let a = array_arg(name, obj)?;
    check_shape(name, &a, &[3])?;
    let v = a.as_array();
    Ok(Vec3::new(v[[0]], v[[1]], v[[2]]))
}

pub fn mat3_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Mat3> {
    let a = array_arg(name, obj)?;
    check_shape(name, &a, &[3, 3])?;
    let v = a.as_array();
    Ok(Mat3::from_fn(|r, c| v[[r, c]]))
}

pub fn finite(name: &str, v: Vec3) -> PyResult<Vec3> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{name}: contains NaN or infinite values"
        )))
    }
}

/// A joint-space vector of the model's length, copied to a fixed buffer.
pub struct JointArg {
    buf: [f64; aerman_core::MAX_LINKS],
    n: usize,
}

impl JointArg {
    pub fn zeros(n: usize) -> Self {
        Self {
            buf: [0.0; aerman_core::MAX_LINKS],
            n,
        }
    }
    pub fn extract(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Self> {
        let mut out = Self::zeros(n);
        if let Some(dst) = out.buf.get_mut(..n) {
            if copy_f64_vector(obj, dst) {
                return Ok(out);
            }
        }
        let a = array_arg(name, obj)?;
        check_shape(name, &a, &[n])?;
        for (dst, src) in out.buf.iter_mut().zip(a.as_array().iter()) {
            *dst = *src;
        }
        Ok(out)
    }
    pub fn as_slice(&self) -> &[f64] {
        self.buf.get(..self.n).unwrap_or(&[])
    }
}

pub fn to_np_vec3<'py>(py: Python<'py>, v: &Vec3) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

pub fn to_np_mat3<'py>(py: Python<'py>, m: &Mat3) -> Bound<'py, PyArray2<f64>> {
    let rows = [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ];
    let out = PyArray2::<f64>::zeros(py, [3, 3], false);
    {
        let mut w = out.readwrite();
        let mut a = w.as_array_mut();
        for (r, row) in rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                a[[r, c]] = *v;
            }
        }
    }
    out
}

pub fn input_name(i: Input) -> &'static str {
    match i {
        Input::Q => "q",
        Input::Qd => "qd",
        Input::Qdd => "qdd",
        Input::Euler => "euler",
        Input::BodyRate => "body_rate",
        Input::BodyRateDot => "body_rate_dot",
        Input::VDot => "v_dot",
        Input::Position => "position",
        Input::Velocity => "velocity",
        Input::SpecificForce => "specific_force",
        Input::RotorSpeeds => "rotor_speeds",
        Input::Setpoint => "setpoint",
        Input::Dt => "dt",
        Input::Noise => "noise",
        Input::State => "state",
    }
}

pub fn kind_text(k: ErrorKind) -> &'static str {
    match k {
        ErrorKind::NonFinite => "contains NaN or infinite values",
        ErrorKind::NotPositive => "must be positive",
        ErrorKind::NotSymmetric => "must be symmetric",
        ErrorKind::NotPositiveDefinite => {
            "must be positive definite and satisfy the triangle inequality of principal moments"
        }
        ErrorKind::NotRotation => "must be a proper rotation matrix (orthonormal, det +1)",
        ErrorKind::BadCount => "must hold between 1 and MAX_LINKS links",
        ErrorKind::WrongLength => "has the wrong length for the model",
        ErrorKind::BadRange => "must be greater than the lower limit",
        ErrorKind::GimbalLock => "pitch is at +-pi/2, where T(Phi) is singular",
        ErrorKind::NotUnit => "must be a unit vector (axis) or +1/-1 (spin)",
    }
}

/// A refused input as `"name: what is wrong"`.
pub fn input_message(e: InputError) -> String {
    let text = match (e.input, e.kind) {
        (Input::Dt, ErrorKind::BadRange) => "out of range: must be in (0, 1] s",
        (_, ErrorKind::BadRange) => "out of range: every value must satisfy |x| <= 1e6",
        (_, k) => kind_text(k),
    };
    format!("{}: {}", input_name(e.input), text)
}

pub fn err_input(e: InputError) -> PyErr {
    PyValueError::new_err(input_message(e))
}

/// The keyword-argument name of a controller or estimator option.
pub fn option_name(o: ConfigOption) -> &'static str {
    match o {
        ConfigOption::Dt => "dt",
        ConfigOption::Gains => "gains.K",
        ConfigOption::MaxTilt => "max_tilt",
        ConfigOption::MaxPositionError => "max_position_error",
        ConfigOption::DerivativeTau => "derivative_tau",
        ConfigOption::AccelTau => "accel_tau",
        ConfigOption::DelaySteps => "delay_steps",
        ConfigOption::NoiseGyro => "noise.gyro",
        ConfigOption::NoiseAccel => "noise.accel",
        ConfigOption::NoisePosition => "noise.position",
        ConfigOption::NoiseVelocity => "noise.velocity",
        ConfigOption::NoiseEncoder => "noise.encoder",
        ConfigOption::NoiseJointRate => "noise.joint_rate",
        ConfigOption::NoiseModelOmegaDot => "noise.model_omega_dot",
        ConfigOption::NoiseModelVDot => "noise.model_v_dot",
        ConfigOption::NoiseJerkAngular => "noise.jerk_angular",
        ConfigOption::NoiseJerkLinear => "noise.jerk_linear",
        ConfigOption::NoiseJerkJoint => "noise.jerk_joint",
        ConfigOption::NoiseBiasAngular => "noise.bias_angular",
        ConfigOption::NoiseBiasLinear => "noise.bias_linear",
        ConfigOption::IntegralGain => "integral_gain",
        ConfigOption::IntegralLimit => "integral_limit",
        ConfigOption::PayloadWindow => "payload.window",
        ConfigOption::PayloadForceNoise => "payload.force_noise",
        ConfigOption::PayloadMomentNoise => "payload.moment_noise",
        ConfigOption::PayloadRateTau => "payload.rate_tau",
        ConfigOption::PayloadMassStd => "payload.mass_std",
        ConfigOption::PayloadComStd => "payload.com_std",
        ConfigOption::PayloadHoldTime => "payload.hold_time",
        ConfigOption::PayloadRegressionTau => "payload.regression_tau",
        ConfigOption::PayloadBaselineTime => "payload.baseline_time",
        ConfigOption::PayloadLink => "link",
        ConfigOption::PayloadMassRate => "payload.mass_rate",
        ConfigOption::PayloadMomentRate => "payload.moment_rate",
        ConfigOption::PayloadMaxMassFraction => "payload.max_mass_fraction",
        ConfigOption::PayloadMaxRadius => "payload.max_radius",
        ConfigOption::PayloadMinMass => "payload.min_mass",
        ConfigOption::RotorLeadTau => "rotor_lead_tau",
        ConfigOption::UnmodelledTorqueFraction => "unmodelled_torque_fraction",
    }
}

/// A refused option, as `ValueError("option: what is wrong")`.
pub fn err_config(e: ConfigError) -> PyErr {
    let text = match (e.option, e.kind) {
        (ConfigOption::Dt, ErrorKind::BadRange) => "out of range: must be in (0, 1] s",
        (ConfigOption::MaxTilt, ErrorKind::BadRange) => "must be in (0, 1.5) rad",
        (ConfigOption::DelaySteps, ErrorKind::BadRange) => {
            "must be at most MAX_DELAY_STEPS (32) steps"
        }
        (
            ConfigOption::DerivativeTau | ConfigOption::AccelTau | ConfigOption::RotorLeadTau,
            ErrorKind::BadRange,
        ) => "must be a non-negative number of seconds",
        (ConfigOption::UnmodelledTorqueFraction, ErrorKind::BadRange) => "must be in [0, 1]",
        (ConfigOption::IntegralGain, ErrorKind::BadRange) => {
            "must be in [0, 1) (a fraction of k_p k_d per axis)"
        }
        (ConfigOption::IntegralLimit, ErrorKind::BadRange) => "must be non-negative",
        (ConfigOption::PayloadLink, ErrorKind::BadRange) => {
            "must be a link number in 1..=n_links (None = the last)"
        }
        (_, k) => kind_text(k),
    };
    PyValueError::new_err(format!("{}: {}", option_name(e.option), text))
}

/// The model-file path of a field (as in the TOML schema).
pub fn field_path(e: &CoreModelError) -> String {
    let link = |leaf: &str| format!("arm.links[{}].{leaf}", e.link);
    let rotor = |leaf: &str| format!("rotors.rotor[{}].{leaf}", e.link);
    match e.field {
        Field::Gravity => "gravity".into(),
        Field::UavMass => "uav.mass".into(),
        Field::UavInertia => "uav.inertia".into(),
        Field::RotorArmLength => "rotors.arm_length".into(),
        Field::RotorThrustCoeff if e.link >= 0 => rotor("thrust_coeff"),
        Field::RotorTorqueCoeff if e.link >= 0 => rotor("torque_coeff"),
        Field::RotorThrustCoeff => "rotors.thrust_coeff".into(),
        Field::RotorTorqueCoeff => "rotors.torque_coeff".into(),
        Field::RotorMinSpeed => "rotors.min_speed".into(),
        Field::RotorMaxSpeed => "rotors.max_speed".into(),
        Field::ArmBasePosition => "arm.base_position".into(),
        Field::ArmBaseRotation => "arm.base_rotation".into(),
        Field::ArmLinks => "arm.links".into(),
        Field::LinkDh => link("dh"),
        Field::LinkMass => link("mass"),
        Field::LinkCom => link("com"),
        Field::LinkInertia => link("inertia"),
        Field::LinkPlacementRotation => link("placement.rotation"),
        Field::LinkPlacementTranslation => link("placement.translation"),
        Field::RotorTimeConstant => "rotors.time_constant".into(),
        Field::RotorSlewRate => "rotors.slew_rate".into(),
        Field::RotorCount => "rotors.rotor".into(),
        Field::RotorPosition => rotor("position"),
        Field::RotorAxis => rotor("axis"),
        Field::RotorSpin => rotor("spin"),
    }
}

pub fn err_model(e: CoreModelError) -> PyErr {
    let text = match (e.field, e.kind) {
        (Field::LinkMass, ErrorKind::NotPositive) => {
            "must not be negative, and positive for a link with inertia (a massless link \
             has a zero inertia)"
        }
        (Field::RotorTimeConstant, ErrorKind::NotPositive) => {
            "must be non-negative (0 = ideal rotors)"
        }
        (Field::RotorCount, _) => "must hold between 4 and MAX_ROTORS rotors",
        (Field::RotorSlewRate, ErrorKind::NonFinite) => {
            "must be a positive number (None = no limit)"
        }
        (_, k) => kind_text(k),
    };
    super::ModelError::new_err(format!("{}: {}", field_path(&e), text))
}
