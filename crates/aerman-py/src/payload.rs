//! `aerman.PayloadEstimator` and `aerman.PayloadEstimate`: the core's online
//! payload identification (docs/derivations.md#payload), and the helpers
//! behind `Model.with_payload` and `Controller.set_payload`.

use crate::convert::{err_config, err_model, input_message, to_np_mat3, to_np_vec3, vec3_arg};
use crate::estimator::measurement;
use crate::{core_model, PyModel};
use aerman_core::payload::{
    PayloadConfig, PayloadEstimate, PayloadEstimator, PayloadLimits, PayloadStatus,
};
use aerman_core::{Model, Vec3};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Names of the bits set in `status`, in bit order (the core's list).
pub fn payload_status_names(status: u32) -> Vec<&'static str> {
    PayloadStatus::NAMES
        .iter()
        .filter(|(b, _)| status & b != 0)
        .map(|(_, n)| *n)
        .collect()
}

/// A 1-based link number from Python (`None` = the last), before the core
/// checks its range.
pub fn link_arg(link: Option<i64>) -> PyResult<Option<usize>> {
    match link {
        None => Ok(None),
        Some(l) if l >= 1 => Ok(Some(l as usize)),
        Some(_) => Err(PyValueError::new_err(
            "link: must be a link number in 1..=n_links (None = the last)",
        )),
    }
}

/// `Controller(payload_link=...)`: 1-based, None = the last (0 in the core).
pub fn link_number(link: Option<i64>) -> PyResult<u32> {
    match link_arg(link)? {
        None => Ok(0),
        Some(l) => u32::try_from(l).map_err(|_| {
            PyValueError::new_err("payload_link: must be a link number in 1..=n_links")
        }),
    }
}

/// The payload estimator's and the controller's payload options from a
/// dict by name (`Controller(payload={...})`); values checked by the core.
pub fn options_from_dict(
    d: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PayloadConfig, PayloadLimits)> {
    let (mut c, mut l) = (PayloadConfig::default(), PayloadLimits::default());
    let Some(d) = d else {
        return Ok((c, l));
    };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        if key == "use_moment" {
            c.use_moment = v
                .extract()
                .map_err(|_| PyTypeError::new_err("payload.use_moment: expected a bool"))?;
            continue;
        }
        let val: f64 = v
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("payload.{key}: expected a number")))?;
        let slot = match key.as_str() {
            "window" => &mut c.window,
            "force_noise" => &mut c.force_noise,
            "moment_noise" => &mut c.moment_noise,
            "rate_tau" => &mut c.rate_tau,
            "mass_std" => &mut c.mass_std,
            "com_std" => &mut c.com_std,
            "hold_time" => &mut c.hold_time,
            "regression_tau" => &mut c.regression_tau,
            "baseline_time" => &mut c.baseline_time,
            "mass_rate" => &mut l.mass_rate,
            "moment_rate" => &mut l.moment_rate,
            "max_mass_fraction" => &mut l.max_mass_fraction,
            "max_radius" => &mut l.max_radius,
            "min_mass" => &mut l.min_mass,
            other => {
                return Err(PyTypeError::new_err(format!(
                    "unknown payload option {other:?} (known: window, force_noise, \
                     moment_noise, use_moment, rate_tau, mass_std, com_std, hold_time, \
                     regression_tau, baseline_time, mass_rate, moment_rate, max_mass_fraction, max_radius, min_mass)"
                )))
            }
        };
        *slot = val;
    }
    Ok((c, l))
}

/// `Model.with_payload` on the core model (the one source of the rule).
pub fn with_payload(
    model: &Model,
    mass: f64,
    com: &Bound<'_, PyAny>,
    link: Option<i64>,
) -> PyResult<Model> {
    let c: Vec3 = vec3_arg("com", com)?;
    model
        .with_payload(mass, &c, link_arg(link)?)
        .map_err(err_model)
}

/// The payload estimate after one update (typed; arrays built on read).
#[pyclass(name = "PayloadEstimate", module = "aerman._core", frozen)]
pub struct PyPayloadEstimate {
    inner: PayloadEstimate,
}

impl PyPayloadEstimate {
    /// Wrap a core estimate.
    pub fn new(inner: PayloadEstimate) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl PyPayloadEstimate {
    /// `m_p`, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    /// `c_p`, (3,) m, in the frame of the link's `com` (zero while the mass
    /// is below 0.01 kg).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.com)
    }
    /// `θ = (m_p, m_p c_p)`, (4,): kg, kg m.
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.theta.as_slice())
    }
    /// Covariance of `θ`, (4, 4).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = &self.inner.covariance;
        let out = PyArray2::<f64>::zeros(py, [4, 4], false);
        {
            let mut w = out.readwrite();
            let mut a = w.as_array_mut();
            for r in 0..4 {
                for c in 0..4 {
                    if let (Some(d), Some(v)) = (a.get_mut([r, c]), p.get((r, c))) {
                        *d = *v;
                    }
                }
            }
        }
        out
    }
    /// `σ(m_p)`, kg.
    #[getter]
    fn mass_std(&self) -> f64 {
        self.inner.mass_std
    }
    /// `σ(c_p)` per component, (3,) m.
    #[getter]
    fn com_std<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.com_std)
    }
    /// `σ(m_p) ≤ mass_std` and `σ(c_p) ≤ com_std` held for `hold_time`.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged
    }
    /// How long the criterion has held, s.
    #[getter]
    fn converged_for(&self) -> f64 {
        self.inner.converged_for
    }
    /// Status bits (0 = the update was applied).
    #[getter]
    fn status(&self) -> u32 {
        self.inner.status.0
    }
    /// Names of the status bits set.
    #[getter]
    fn status_flags(&self) -> Vec<&'static str> {
        payload_status_names(self.inner.status.0)
    }
    /// True when the update was applied (status 0).
    #[getter]
    fn applied(&self) -> bool {
        self.inner.status.applied()
    }
    /// The refused input as `"name: what is wrong"`, or None.
    #[getter]
    fn error(&self) -> Option<String> {
        self.inner.error.map(input_message)
    }
    fn __repr__(&self) -> String {
        let e = &self.inner;
        format!(
            "PayloadEstimate(mass={:.6}, com=[{:.6}, {:.6}, {:.6}], converged={}, status={})",
            e.mass, e.com.x, e.com.y, e.com.z, e.converged, e.status.0
        )
    }
}

/// Online identification of a payload held by link `link` (1-based, None =
/// the last): mass and CoM (in the frame of that link's `com`) by recursive
/// least squares with forgetting over `θ = (m_p, m_p c_p)`, from the rotor
/// wrench the nominal `model` does not explain (docs/derivations.md#payload).
/// Options are checked by the core.
#[pyclass(name = "PayloadEstimator", module = "aerman._core")]
pub struct PyPayloadEstimator {
    inner: PayloadEstimator,
    last: Option<PayloadEstimate>,
}

#[pymethods]
impl PyPayloadEstimator {
    #[new]
    #[pyo3(signature = (model, dt=0.001, link=None, *, window=2.0, force_noise=0.5,
        moment_noise=0.05, use_moment=true, rate_tau=0.0, mass_std=0.005, com_std=0.005,
        hold_time=0.5, regression_tau=0.05, baseline_time=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &Bound<'_, PyAny>,
        dt: f64,
        link: Option<i64>,
        window: f64,
        force_noise: f64,
        moment_noise: f64,
        use_moment: bool,
        rate_tau: f64,
        mass_std: f64,
        com_std: f64,
        hold_time: f64,
        regression_tau: f64,
        baseline_time: f64,
    ) -> PyResult<Self> {
        let m = core_model(model)?;
        let cfg = PayloadConfig {
            window,
            force_noise,
            moment_noise,
            use_moment,
            rate_tau,
            mass_std,
            com_std,
            hold_time,
            regression_tau,
            baseline_time,
        };
        let link = link_arg(link).map_err(|_| {
            err_config(aerman_core::ConfigError::new(
                aerman_core::ConfigOption::PayloadLink,
                aerman_core::ErrorKind::BadRange,
            ))
        })?;
        let inner = PayloadEstimator::new(&m, dt, link, cfg).map_err(err_config)?;
        Ok(Self { inner, last: None })
    }

    /// One update; `specific_force` (accelerometer at O, Σ_B, m/s²) is
    /// required. Without `rotor_speeds` (rad/s, eq22 order) the last ones
    /// given are used; without `qdd` it is differenced from `qd`. A bad
    /// update leaves the estimate unchanged and says why in its status.
    #[pyo3(signature = (position, velocity, euler, body_rate, q, qd, specific_force,
        rotor_speeds=None, qdd=None))]
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        position: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        euler: &Bound<'_, PyAny>,
        body_rate: &Bound<'_, PyAny>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        specific_force: &Bound<'_, PyAny>,
        rotor_speeds: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyPayloadEstimate> {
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
            Some(specific_force),
            rotor_speeds,
        )?;
        let e = self.inner.update(&m);
        self.last = Some(e);
        Ok(PyPayloadEstimate { inner: e })
    }

    /// Back to the prior (no payload).
    fn reset(&mut self) {
        self.inner.reset();
        self.last = None;
    }

    /// The holding link, 1-based.
    #[getter]
    fn link(&self) -> usize {
        self.inner.filter().link() + 1
    }

    /// The estimate now (the prior before the first update).
    #[getter]
    fn estimate(&self) -> PyPayloadEstimate {
        let e = self.inner.filter().estimate(PayloadStatus::default(), None);
        PyPayloadEstimate {
            inner: self.last.unwrap_or(e),
        }
    }
}

/// A core model wrapped for Python.
pub fn py_model(model: Model) -> PyModel {
    PyModel { inner: model }
}

/// A link's `(mass, com (3,), inertia (3, 3))` for Python.
pub type LinkInertia<'py> = (f64, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// `(mass, com (3,), inertia (3, 3))` of link `link` (1-based) of `model`.
pub fn link_inertia<'py>(py: Python<'py>, model: &Model, link: i64) -> PyResult<LinkInertia<'py>> {
    let j = model.link_index(link_arg(Some(link))?).map_err(err_model)?;
    let l = model
        .links()
        .get(j)
        .ok_or_else(|| PyValueError::new_err("link: out of range"))?;
    Ok((
        l.mass,
        to_np_vec3(py, &l.com_j),
        to_np_mat3(py, &l.inertia_j),
    ))
}
