//! `aerman.Controller`: estimator, eq32/eq24/eq28 and allocation in Rust.

use crate::convert::{array_arg, check_shape, err_config, vec3_arg};
use crate::core_model;
use crate::estimator::{measurement, noise_from_kwargs};
use crate::step_info::{status_names, PyStepInfo};
use aerman_core::control::{Controller, ControllerConfig, GainMatrix, Setpoint};
use aerman_core::disturbance::TauForm;
use aerman_core::Vec3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn gain_matrix(gains: &Bound<'_, PyAny>) -> PyResult<GainMatrix> {
    let k_obj = match gains.getattr("K") {
        Ok(k) => k,
        Err(_) => gains.clone(),
    };
    let a = array_arg("gains.K", &k_obj)?;
    check_shape("gains.K", &a, &[6, 12])?;
    let v = a.as_array();
    Ok(GainMatrix::from_fn(|r, c| v[[r, c]]))
}

/// An optional 3-vector argument; absent means zero.
/// The names of [`aerman_core::allocation::lost`] bits.
pub fn lost_names(bits: u32) -> Vec<&'static str> {
    aerman_core::allocation::lost::NAMES
        .iter()
        .filter(|(b, _)| bits & b != 0)
        .map(|(_, n)| *n)
        .collect()
}

fn vec3_or_zero(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec3> {
    obj.map_or(Ok(Vec3::zeros()), |o| vec3_arg(name, o))
}

/// The hierarchical controller of the paper with disturbance compensation
/// and, beyond the paper and on by default, integral action on x, y, z and
/// yaw (`integral_gain`: a fraction of each axis' k_p k_d, in [0, 1);
/// `integral_limit`: m/s², rad/s² for yaw; `integral=False` is eq32 as
/// printed). With rotors of a time constant in the model, the estimator is
/// fed the rotor speeds the lag predicts unless `rotor_speeds` are given.
/// Options left out take the core's defaults for the model
/// (`ControllerConfig::for_model`: with lagged rotors,
/// `compensate_angular_acceleration` is false; docs/reality.md#default).
/// Options are checked by the core; a refused one is named in the error.
#[pyclass(name = "Controller", module = "aerman._core")]
pub struct PyController {
    inner: Controller,
    /// False before the first step and after `reset` (`last` is None).
    stepped: bool,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (model, gains, dt=None, compensate=None, exact=true, max_tilt=None,
        derivative_tau=None, accel_tau=None, reject_unmodelled=None, delay_steps=None,
        max_position_error=None, integral=true, integral_gain=None, integral_limit=None,
        identify_payload=None, payload_link=None, payload=None, compensate_angular_acceleration=None,
        rotor_lead_tau=None, tilt_integral=None, unmodelled_torque_fraction=None, **noise))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        dt: Option<f64>,
        compensate: Option<bool>,
        exact: bool,
        max_tilt: Option<f64>,
        derivative_tau: Option<f64>,
        accel_tau: Option<f64>,
        reject_unmodelled: Option<bool>,
        delay_steps: Option<u32>,
        max_position_error: Option<f64>,
        integral: bool,
        integral_gain: Option<f64>,
        integral_limit: Option<f64>,
        identify_payload: Option<bool>,
        payload_link: Option<i64>,
        payload: Option<&Bound<'_, PyDict>>,
        compensate_angular_acceleration: Option<bool>,
        rotor_lead_tau: Option<f64>,
        tilt_integral: Option<bool>,
        unmodelled_torque_fraction: Option<f64>,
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
        // Every option left out takes the core's default for this model
        // (`ControllerConfig::for_model`): one source.
        let d = ControllerConfig::for_model(&m);
        let cfg = ControllerConfig {
            dt: dt.unwrap_or(d.dt),
            compensate: compensate.unwrap_or(d.compensate),
            reject_unmodelled: reject_unmodelled.unwrap_or(d.reject_unmodelled),
            unmodelled_torque_fraction: unmodelled_torque_fraction
                .unwrap_or(d.unmodelled_torque_fraction),
            delay_steps: delay_steps.unwrap_or(d.delay_steps),
            form: if exact {
                TauForm::Exact
            } else {
                TauForm::Paper
            },
            compensate_angular_acceleration: compensate_angular_acceleration
                .unwrap_or(d.compensate_angular_acceleration),
            rotor_lead_tau: rotor_lead_tau.unwrap_or(d.rotor_lead_tau),
            noise: noise_from_kwargs(noise)?,
            max_tilt: max_tilt.unwrap_or(d.max_tilt),
            max_position_error: max_position_error.unwrap_or(d.max_position_error),
            derivative_tau: derivative_tau.unwrap_or(d.derivative_tau),
            accel_tau: accel_tau.unwrap_or(d.accel_tau),
            integral_gain: if integral {
                integral_gain.unwrap_or(d.integral_gain)
            } else {
                0.0
            },
            integral_limit: integral_limit.unwrap_or(d.integral_limit),
            tilt_integral: tilt_integral.unwrap_or(d.tilt_integral),
            identify_payload: identify_payload.unwrap_or(d.identify_payload),
            payload_link: crate::payload::link_number(payload_link)?,
            payload: crate::payload::options_from_dict(payload)?.0,
            payload_limits: crate::payload::options_from_dict(payload)?.1,
        };
        let inner = Controller::new(&m, &k, cfg).map_err(err_config)?;
        Ok(Self {
            inner,
            stepped: false,
        })
    }

    /// One estimate-and-control step; returns rotor speeds (6,) in rad/s,
    /// eq22 order. The set point's velocity (m/s) and acceleration (m/s²),
    /// NED, and its yaw rate (rad/s) and acceleration (rad/s²) feed eq32
    /// forward; absent means zero. Bad input gives the safe hover command
    /// and a status.
    #[pyo3(signature = (position, velocity, euler, body_rate, q, qd, setpoint_position,
        setpoint_yaw, qdd=None, specific_force=None, rotor_speeds=None, *,
        setpoint_velocity=None, setpoint_acceleration=None, setpoint_yaw_rate=0.0,
        setpoint_yaw_acceleration=0.0))]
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
        setpoint_velocity: Option<&Bound<'py, PyAny>>,
        setpoint_acceleration: Option<&Bound<'py, PyAny>>,
        setpoint_yaw_rate: f64,
        setpoint_yaw_acceleration: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.inner.model().n_links();
        let nr = self.inner.model().rotors().count();
        let m = measurement(
            n,
            nr,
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
            velocity_n: vec3_or_zero("setpoint_velocity", setpoint_velocity)?,
            accel_n: vec3_or_zero("setpoint_acceleration", setpoint_acceleration)?,
            yaw: setpoint_yaw,
            yaw_rate: setpoint_yaw_rate,
            yaw_accel: setpoint_yaw_acceleration,
        };
        let out = self.inner.step_ref(&m, &sp);
        self.stepped = true;
        Ok(PyArray1::from_slice(
            py,
            out.rotor_speeds.get(..nr).unwrap_or(&[]),
        ))
    }

    /// Mark failed rotors: one bool per rotor, True = healthy. Allocation
    /// and the estimator drop the failed ones (commanded at min_speed), the
    /// hover command is recomputed; returns the names of the axes lost at
    /// hover ("roll", "pitch", "thrust", "yaw"). When roll, pitch or
    /// thrust is lost every step reports `control_lost` with the safe
    /// command.
    fn set_rotor_health(&mut self, healthy: Vec<bool>) -> PyResult<Vec<&'static str>> {
        let nr = self.inner.model().rotors().count();
        if healthy.len() != nr {
            return Err(PyValueError::new_err(format!(
                "healthy: expected {nr} bools (one per rotor), got {}",
                healthy.len()
            )));
        }
        let mask = healthy
            .iter()
            .enumerate()
            .fold(0u32, |m, (i, h)| if *h { m | (1 << i) } else { m });
        Ok(lost_names(self.inner.set_rotor_health(mask)))
    }

    /// One bool per rotor, True = healthy.
    #[getter]
    fn rotor_health(&self) -> Vec<bool> {
        let h = self.inner.rotor_health();
        (0..self.inner.model().rotors().count())
            .map(|i| (h >> i) & 1 == 1)
            .collect()
    }

    /// Names of the axes lost at hover with the current rotor health.
    #[getter]
    fn lost_axes(&self) -> Vec<&'static str> {
        lost_names(self.inner.lost_axes())
    }

    /// Fly with a point mass `mass` (kg) at `com` (m, in the frame of link
    /// `link`'s `com`; 1-based, None = the last): from the next step the
    /// controller uses exactly `model.with_payload(mass, com, link)` of the
    /// model it was built with; `mass=0` returns to it.
    #[pyo3(signature = (mass, com, link=None))]
    fn set_payload(
        &mut self,
        mass: f64,
        com: &Bound<'_, PyAny>,
        link: Option<i64>,
    ) -> PyResult<()> {
        let c = vec3_arg("com", com)?;
        self.inner
            .set_payload(mass, &c, crate::payload::link_arg(link)?)
            .map_err(crate::convert::err_model)
    }

    /// The payload in use, `(mass kg, com (3,) m, link 1-based)`, or None.
    #[getter]
    fn payload<'py>(&self, py: Python<'py>) -> Option<(f64, Bound<'py, PyArray1<f64>>, usize)> {
        self.inner
            .payload()
            .map(|(m, c, l)| (m, crate::convert::to_np_vec3(py, &c), l))
    }

    /// The payload estimator's estimate now (`identify_payload`; the prior
    /// without it), relative to the nominal model.
    #[getter]
    fn payload_estimate(&self) -> crate::payload::PyPayloadEstimate {
        crate::payload::PyPayloadEstimate::new(self.inner.payload_estimate())
    }

    /// The model in use (with the payload), an `aerman._core.Model`.
    #[getter]
    fn model(&self) -> crate::PyModel {
        crate::payload::py_model(*self.inner.model())
    }

    /// The model the controller was built with (without the payload).
    #[getter]
    fn nominal_model(&self) -> crate::PyModel {
        crate::payload::py_model(self.inner.nominal_model())
    }

    /// Forget all state.
    fn reset(&mut self) {
        self.inner.reset();
        self.stepped = false;
    }

    /// Status bits of the last step (0 = nominal).
    #[getter]
    fn status(&self) -> u32 {
        if self.stepped {
            self.inner.last().status.0
        } else {
            0
        }
    }

    /// Names of the status bits set in the last step.
    #[getter]
    fn status_flags(&self) -> Vec<&'static str> {
        status_names(self.status())
    }

    /// The safe hover command, rad/s, one per rotor.
    #[getter]
    fn hover_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let nr = self.inner.model().rotors().count();
        PyArray1::from_slice(py, self.inner.hover_speeds().get(..nr).unwrap_or(&[]))
    }

    /// The gain matrix in use, (6, 12).
    /// The scalar options in force (the core's defaults where not given):
    /// dt (s), compensate, exact, max_tilt (rad), derivative_tau and
    /// accel_tau (s), reject_unmodelled, unmodelled_torque_fraction,
    /// delay_steps, max_position_error (m),
    /// integral_gain, integral_limit (m/s²), tilt_integral (integral action
    /// on roll and pitch, docs/derivations.md#tilt-integral),
    /// tilt_integral_ratio (its gain relative to the attitude rows' k_p k_d,
    /// 0 when it does not act), identify_payload,
    /// compensate_angular_acceleration, whole_inertia (eq28 multiplies ν2
    /// by the whole vehicle's inertia, docs/derivations.md#whole-inertia),
    /// rotor_lead_tau (s, 0 = off) and rotor_time_constant_effective (s:
    /// the lag the delivered speeds follow the allocated ones with,
    /// docs/derivations.md#lead).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let o = PyDict::new(py);
        o.set_item("dt", c.dt)?;
        o.set_item("compensate", c.compensate)?;
        o.set_item("exact", matches!(c.form, TauForm::Exact))?;
        o.set_item("max_tilt", c.max_tilt)?;
        o.set_item("derivative_tau", c.derivative_tau)?;
        o.set_item("accel_tau", c.accel_tau)?;
        o.set_item("reject_unmodelled", c.reject_unmodelled)?;
        o.set_item("unmodelled_torque_fraction", c.unmodelled_torque_fraction)?;
        o.set_item("delay_steps", c.delay_steps)?;
        o.set_item("max_position_error", c.max_position_error)?;
        o.set_item("integral_gain", c.integral_gain)?;
        o.set_item("integral_limit", c.integral_limit)?;
        o.set_item("tilt_integral", c.tilt_integral)?;
        o.set_item("tilt_integral_ratio", c.tilt_integral_ratio())?;
        o.set_item("identify_payload", c.identify_payload)?;
        o.set_item(
            "compensate_angular_acceleration",
            c.compensate_angular_acceleration,
        )?;
        o.set_item("whole_inertia", c.whole_inertia())?;
        o.set_item("rotor_lead_tau", c.rotor_lead_tau)?;
        o.set_item(
            "rotor_time_constant_effective",
            aerman_core::rotor::effective_time_constant(
                self.inner.model().rotors().time_constant,
                c.rotor_lead_tau,
            ),
        )?;
        Ok(o)
    }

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
    fn last(&self) -> Option<PyStepInfo> {
        let nr = self.inner.model().rotors().count();
        self.stepped
            .then(|| PyStepInfo::new(*self.inner.last(), nr))
    }
}
