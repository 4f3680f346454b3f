//! `aerman.Controller`: estimator, eq32/eq24/eq28 and allocation in Rust.

use crate::convert::{
    array_arg, check_shape, err_config, input_name, kind_text, to_np_vec3, vec3_arg,
};
use crate::core_model;
use crate::estimator::{measurement, noise_from_kwargs};
use aerman_core::control::{
    ControlOutput, ControlStatus, Controller, ControllerConfig, GainMatrix, Setpoint,
};
use aerman_core::disturbance::TauForm;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

const STATUS_NAMES: [(u32, &str); 7] = [
    (ControlStatus::SATURATED, "saturated"),
    (ControlStatus::THRUST_FLOOR, "thrust_floor"),
    (ControlStatus::TILT_LIMITED, "tilt_limited"),
    (ControlStatus::ASIN_CLAMPED, "asin_clamped"),
    (ControlStatus::INPUT_REJECTED, "input_rejected"),
    (ControlStatus::GIMBAL_LOCK, "gimbal_lock"),
    (ControlStatus::NUMERIC_FAULT, "numeric_fault"),
];

fn gain_matrix(gains: &Bound<'_, PyAny>) -> PyResult<GainMatrix> {
    let k_obj = match gains.getattr("K") {
        Ok(k) => k,
        Err(_) => gains.clone(),
    };
    let a = array_arg("gains.K", &k_obj)?;
    check_shape("gains.K", &a, &[6, 12])?;
    let v = a.as_array();
    let k = GainMatrix::from_fn(|r, c| v[[r, c]]);
    if k.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(
            "gains.K: contains NaN or infinite values",
        ));
    }
    Ok(k)
}

/// The hierarchical controller of the paper with disturbance compensation.
#[pyclass(name = "Controller", module = "aerman._core")]
pub struct PyController {
    inner: Controller,
    last: Option<ControlOutput>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (model, gains, dt=0.001, compensate=true, exact=false, max_tilt=0.6,
        derivative_tau=0.05, accel_tau=0.02, reject_unmodelled=false, delay_steps=0,
        max_position_error=1.0, **noise))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        dt: f64,
        compensate: bool,
        exact: bool,
        max_tilt: f64,
        derivative_tau: f64,
        accel_tau: f64,
        reject_unmodelled: bool,
        delay_steps: u32,
        max_position_error: f64,
        noise: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let m = core_model(model)?;
        if let (Ok(gh), Ok(mh)) = (gains.getattr("model_sha256"), model.getattr("sha256")) {
            let (gh, mh): (String, String) = (gh.extract()?, mh.extract()?);
            if gh != mh {
                return Err(PyValueError::new_err(format!(
                    "gains: made for another model (model.sha256 {}... in the gains, {}... for this model)",
                    gh.get(..12).unwrap_or(&gh),
                    mh.get(..12).unwrap_or(&mh)
                )));
            }
        }
        let k = gain_matrix(gains)?;
        if !(max_tilt.is_finite() && max_tilt > 0.0 && max_tilt < 1.5) {
            return Err(PyValueError::new_err(format!(
                "max_tilt: must be in (0, 1.5) rad, got {max_tilt}"
            )));
        }
        let cfg = ControllerConfig {
            dt,
            compensate,
            reject_unmodelled,
            delay_steps,
            form: if exact {
                TauForm::Exact
            } else {
                TauForm::Paper
            },
            noise: noise_from_kwargs(noise)?,
            max_tilt,
            max_position_error,
            derivative_tau,
            accel_tau,
        };
        if !(max_position_error.is_finite() && max_position_error > 0.0) {
            return Err(PyValueError::new_err(format!(
                "max_position_error: must be a positive number of metres, got {max_position_error}"
            )));
        }
        for (name, v) in [("derivative_tau", derivative_tau), ("accel_tau", accel_tau)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PyValueError::new_err(format!(
                    "{name}: must be a non-negative number of seconds, got {v}"
                )));
            }
        }
        if delay_steps as usize > aerman_core::control::MAX_DELAY_STEPS {
            return Err(PyValueError::new_err(format!(
                "delay_steps: at most {} steps, got {delay_steps}",
                aerman_core::control::MAX_DELAY_STEPS
            )));
        }
        let inner = Controller::new(&m, &k, cfg).map_err(err_config)?;
        Ok(Self { inner, last: None })
    }

    /// One estimate-and-control step; returns rotor speeds (6,) in rad/s,
    /// eq22 order. Bad input gives the safe hover command and a status.
    #[pyo3(signature = (position, velocity, euler, body_rate, q, qd, setpoint_position,
        setpoint_yaw, qdd=None, specific_force=None, rotor_speeds=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        euler: &Bound<'py, PyAny>,
        body_rate: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        setpoint_position: &Bound<'py, PyAny>,
        setpoint_yaw: f64,
        qdd: Option<&Bound<'py, PyAny>>,
        specific_force: Option<&Bound<'py, PyAny>>,
        rotor_speeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.inner.model().n_links();
        let m = measurement(
            n,
            position,
            velocity,
            euler,
            body_rate,
            q,
            qd,
            qdd,
            specific_force,
            rotor_speeds,
        )?;
        let sp = Setpoint {
            position_n: vec3_arg("setpoint_position", setpoint_position)?,
            yaw: setpoint_yaw,
            ..Setpoint::default()
        };
        let out = self.inner.step(&m, &sp);
        self.last = Some(out);
        Ok(PyArray1::from_slice(py, &out.rotor_speeds))
    }

    /// Forget all state.
    fn reset(&mut self) {
        self.inner.reset();
        self.last = None;
    }

    /// Status bits of the last step (0 = nominal).
    #[getter]
    fn status(&self) -> u32 {
        self.last.map(|o| o.status.0).unwrap_or(0)
    }

    /// Names of the status bits set in the last step.
    #[getter]
    fn status_flags(&self) -> Vec<&'static str> {
        let s = self.status();
        STATUS_NAMES
            .iter()
            .filter(|(b, _)| s & b != 0)
            .map(|(_, n)| *n)
            .collect()
    }

    /// The safe hover command, rad/s.
    #[getter]
    fn hover_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.hover_speeds())
    }

    /// The gain matrix in use, (6, 12).
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let k = self.inner.gains();
        let out = PyArray2::<f64>::zeros(py, [6, 12], false);
        {
            let mut w = out.readwrite();
            let mut a = w.as_array_mut();
            for r in 0..6 {
                for c in 0..12 {
                    a[[r, c]] = k[(r, c)];
                }
            }
        }
        out
    }

    /// Everything the last step produced (None before the first step).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("rotor_speeds", PyArray1::from_slice(py, &o.rotor_speeds))?;
        d.set_item("status", o.status.0)?;
        d.set_item(
            "error",
            o.error
                .map(|e| format!("{}: {}", input_name(e.input), kind_text(e.kind))),
        )?;
        d.set_item("F_hat", to_np_vec3(py, &o.f_dis_hat_n))?;
        d.set_item("tau_hat", to_np_vec3(py, &o.tau_dis_hat_b))?;
        d.set_item("F_unmodelled", to_np_vec3(py, &o.f_unmodelled_n))?;
        d.set_item("tau_unmodelled", to_np_vec3(py, &o.tau_unmodelled_b))?;
        d.set_item("thrust", o.thrust)?;
        d.set_item("torque", to_np_vec3(py, &o.torque_b))?;
        d.set_item(
            "torque_linearising",
            to_np_vec3(py, &o.torque_linearising_b),
        )?;
        d.set_item("torque_gyro", to_np_vec3(py, &o.torque_gyro_b))?;
        d.set_item(
            "torque_compensation",
            to_np_vec3(py, &o.torque_compensation_b),
        )?;
        d.set_item("nu1", to_np_vec3(py, &o.nu1))?;
        d.set_item("nu2", to_np_vec3(py, &o.nu2))?;
        d.set_item("euler_d", to_np_vec3(py, &o.euler_d))?;
        d.set_item("euler_rate_d", to_np_vec3(py, &o.euler_rate_d))?;
        d.set_item("euler_accel_d", to_np_vec3(py, &o.euler_accel_d))?;
        d.set_item("x", PyArray1::from_slice(py, &o.x))?;
        let s = PyDict::new(py);
        s.set_item(
            "roll_pitch",
            PyArray1::from_slice(py, &o.saturation.roll_pitch_b),
        )?;
        s.set_item("thrust", o.saturation.thrust)?;
        s.set_item("yaw", o.saturation.yaw)?;
        s.set_item("rotors_at_limit", o.saturation.rotors_at_limit)?;
        d.set_item("saturation", s)?;
        Ok(Some(d))
    }
}
