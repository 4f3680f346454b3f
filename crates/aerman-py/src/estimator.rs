//! `aerman.DisturbanceEstimator`: the core's Kalman filters and eq20/eq21.

use crate::convert::{err_config, err_input, to_np_vec3, vec3_arg, ArrayArg, JointArg};
use crate::{core_model, Vec3Pair};
use aerman_core::allocation::MAX_ROTORS;
use aerman_core::disturbance::TauForm;
use aerman_core::estimator::{DisturbanceEstimator, Estimate, EstimatorNoise, Measurement};
use aerman_core::{Real, MAX_LINKS};
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Noise fields by keyword name; their values are checked by the core.
pub fn noise_from_kwargs(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<EstimatorNoise> {
    let mut n = EstimatorNoise::default();
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            let key: String = k.extract()?;
            let val: f64 = v
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("noise.{key}: expected a number")))?;
            let slot = match key.as_str() {
                "gyro" => &mut n.gyro,
                "accel" => &mut n.accel,
                "position" => &mut n.position,
                "velocity" => &mut n.velocity,
                "encoder" => &mut n.encoder,
                "joint_rate" => &mut n.joint_rate,
                "model_omega_dot" => &mut n.model_omega_dot,
                "model_v_dot" => &mut n.model_v_dot,
                "jerk_angular" => &mut n.jerk_angular,
                "jerk_linear" => &mut n.jerk_linear,
                "jerk_joint" => &mut n.jerk_joint,
                "bias_angular" => &mut n.bias_angular,
                "bias_linear" => &mut n.bias_linear,
                other => {
                    return Err(PyTypeError::new_err(format!(
                    "unknown noise parameter {other:?} (known: gyro, accel, position, velocity, \
                         encoder, joint_rate, model_omega_dot, model_v_dot, jerk_angular, \
                         jerk_linear, jerk_joint, bias_angular, bias_linear)"
                )))
                }
            };
            *slot = val;
        }
    }
    Ok(n)
}

pub fn noise_dict<'py>(py: Python<'py>, n: &EstimatorNoise) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("gyro", n.gyro),
        ("accel", n.accel),
        ("position", n.position),
        ("velocity", n.velocity),
        ("encoder", n.encoder),
        ("joint_rate", n.joint_rate),
        ("model_omega_dot", n.model_omega_dot),
        ("model_v_dot", n.model_v_dot),
        ("jerk_angular", n.jerk_angular),
        ("jerk_linear", n.jerk_linear),
        ("jerk_joint", n.jerk_joint),
        ("bias_angular", n.bias_angular),
        ("bias_linear", n.bias_linear),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn joint_fixed(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<[Real; MAX_LINKS]> {
    let a = JointArg::extract(name, obj, n)?;
    let mut out = [0.0; MAX_LINKS];
    for (d, s) in out.iter_mut().zip(a.as_slice()) {
        *d = *s;
    }
    Ok(out)
}

/// Build a core measurement from Python arguments (shapes checked).
#[allow(clippy::too_many_arguments)]
pub fn measurement(
    n: usize,
    n_rotors: usize,
    position: &Bound<'_, PyAny>,
    velocity: &Bound<'_, PyAny>,
    euler: &Bound<'_, PyAny>,
    body_rate: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: &Bound<'_, PyAny>,
    qdd: Option<&Bound<'_, PyAny>>,
    specific_force: Option<&Bound<'_, PyAny>>,
    rotor_speeds: Option<&Bound<'_, PyAny>>,
) -> PyResult<Measurement> {
    let rotor_speeds = match rotor_speeds {
        Some(obj) => {
            let mut w = [0.0; MAX_ROTORS];
            let head = w.get_mut(..n_rotors).unwrap_or(&mut []);
            if !crate::convert::copy_f64_vector(obj, head) {
                let a: ArrayArg<'_> = crate::convert::array_arg("rotor_speeds", obj)?;
                crate::convert::check_shape("rotor_speeds", &a, &[n_rotors])?;
                for (d, s) in w.iter_mut().zip(a.as_array().iter()) {
                    *d = *s;
                }
            }
            Some(w)
        }
        None => None,
    };
    Ok(Measurement {
        position_n: vec3_arg("position", position)?,
        velocity_n: vec3_arg("velocity", velocity)?,
        euler: vec3_arg("euler", euler)?,
        omega_b: vec3_arg("body_rate", body_rate)?,
        q: joint_fixed("q", q, n)?,
        qd: joint_fixed("qd", qd, n)?,
        qdd: qdd.map(|a| joint_fixed("qdd", a, n)).transpose()?,
        specific_force_b: specific_force
            .map(|f| vec3_arg("specific_force", f))
            .transpose()?,
        rotor_speeds,
    })
}

/// The last estimate, as numpy arrays.
#[pyclass(name = "Estimate", module = "aerman._core", frozen)]
pub struct PyEstimate {
    pub(crate) inner: Estimate,
    pub(crate) n: usize,
}

fn joints<'py>(py: Python<'py>, v: &[Real; MAX_LINKS], n: usize) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.get(..n).unwrap_or(&[]))
}

#[pymethods]
impl PyEstimate {
    /// `F̂_dis`, NED, N.
    #[getter(F_dis)]
    fn f_dis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.disturbance.f_dis_n)
    }
    /// `τ̂_dis`, Σ_B, N m.
    #[getter]
    fn tau_dis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.disturbance.tau_dis_b)
    }
    /// Filtered `ω_b`, rad/s.
    #[getter]
    fn body_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.omega_b)
    }
    /// `ω̇_b` estimate, rad/s².
    #[getter]
    fn body_rate_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.omega_dot_b)
    }
    /// `v̇_b` estimate (NED), m/s².
    #[getter]
    fn v_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.v_dot_n)
    }
    /// Joint accelerations used (known or estimated), rad/s².
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        joints(py, &self.inner.qdd, self.n)
    }
    /// `r̈_oc` at the estimate, m/s².
    #[getter]
    fn r_oc_ddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.inertia.r_oc_ddot_b)
    }
    /// Model-predicted `ω̇_b` (None without rotor speeds).
    #[getter]
    fn model_body_rate_dot<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.model_omega_dot_b.map(|v| to_np_vec3(py, &v))
    }
    /// Angular acceleration the model does not explain (bias state), rad/s².
    #[getter]
    fn unmodelled_body_rate_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.unmodelled_omega_dot_b)
    }
    /// Linear acceleration (NED) the model does not explain, m/s².
    #[getter]
    fn unmodelled_v_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.unmodelled_v_dot_n)
    }
    /// Bits of the filter updates skipped this step (0 = every update
    /// applied; a skipped update left its filter as the prediction made it).
    #[getter]
    fn skipped(&self) -> u32 {
        self.inner.skipped.0
    }
    /// τ̂_dis terms: dict of name → (3,) N m.
    fn tau_terms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let t = &self.inner.disturbance;
        d.set_item("inertial", to_np_vec3(py, &t.tau_inertial_b))?;
        d.set_item("gyroscopic", to_np_vec3(py, &t.tau_gyro_b))?;
        d.set_item("inertia_rate", to_np_vec3(py, &t.tau_inertia_rate_b))?;
        d.set_item("gravity", to_np_vec3(py, &t.tau_gravity_b))?;
        d.set_item("momentum", to_np_vec3(py, &t.tau_momentum_b))?;
        Ok(d)
    }
}

/// Kalman filters for `ω̇_b`, `v̇_b`, `q̈`, then `F̂_dis`, `τ̂_dis`.
#[pyclass(name = "DisturbanceEstimator", module = "aerman._core")]
pub struct PyDisturbanceEstimator {
    inner: DisturbanceEstimator,
    last: Option<Estimate>,
}

#[pymethods]
impl PyDisturbanceEstimator {
    #[new]
    #[pyo3(signature = (model, dt=0.001, exact=true, **noise))]
    fn new(
        model: &Bound<'_, PyAny>,
        dt: f64,
        exact: bool,
        noise: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let m = core_model(model)?;
        let noise = noise_from_kwargs(noise)?;
        let form = if exact {
            TauForm::Exact
        } else {
            TauForm::Paper
        };
        let inner = DisturbanceEstimator::new(&m, dt, form, noise).map_err(err_config)?;
        Ok(Self { inner, last: None })
    }

    /// One step at `dt`; returns (F̂_dis NED [N], τ̂_dis Σ_B [N m]).
    #[pyo3(signature = (position, velocity, euler, body_rate, q, qd, qdd=None,
        specific_force=None, rotor_speeds=None))]
    #[allow(clippy::too_many_arguments)]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        position: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
        euler: &Bound<'py, PyAny>,
        body_rate: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: Option<&Bound<'py, PyAny>>,
        specific_force: Option<&Bound<'py, PyAny>>,
        rotor_speeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Vec3Pair<'py>> {
        let n = self.inner.model().n_links();
        let m = measurement(
            n,
            self.inner.model().rotors().count(),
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
        let est = self.inner.update(&m).map_err(err_input)?;
        self.last = Some(est);
        Ok((
            to_np_vec3(py, &est.disturbance.f_dis_n),
            to_np_vec3(py, &est.disturbance.tau_dis_b),
        ))
    }

    /// Forget the filter state.
    fn reset(&mut self) {
        self.inner.reset();
        self.last = None;
    }

    /// The last estimate in full (None before the first update).
    #[getter]
    fn last(&self) -> Option<PyEstimate> {
        self.last.map(|e| PyEstimate {
            inner: e,
            n: self.inner.model().n_links(),
        })
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    #[getter]
    fn exact(&self) -> bool {
        self.inner.form() == TauForm::Exact
    }

    /// The noise parameters in use.
    #[getter]
    fn noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        noise_dict(py, self.inner.noise())
    }
}
