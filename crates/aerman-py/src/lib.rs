//! Thin pyo3 bindings of `aerman-core`: float64 numpy in and out, shapes
//! checked here and named in the error, core errors mapped to Python ones.
//! Over 400 lines: the `Model` class (constructor, its array arguments and
//! every model query) lives here whole; the controller, estimator, step
//! result and allocation functions have their own modules.

// Every index below follows a shape check of the same array.
#![allow(clippy::indexing_slicing)]

use aerman_core as core;
use core::arm::ArmKinematics;
use core::disturbance::{BodyMotion, Disturbance, TauForm};
use core::inertia::InertiaParams;
use core::rotation::EulerTrig;
use core::{Mat3, Vec3, MAX_LINKS};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

mod allocation;
mod controller;
mod convert;
mod estimator;
mod payload;
mod step_info;
use convert::{err_input, err_model, mat3_arg, to_np_mat3, to_np_vec3, vec3_arg, JointArg};

/// A pair of 3-vectors returned to Python.
pub(crate) type Vec3Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

create_exception!(
    _core,
    ModelError,
    PyException,
    "A model file or model parameter was refused."
);

/// Validated platform parameters (`aerman-core::Model`).
#[pyclass(name = "Model", module = "aerman._core", frozen)]
pub struct PyModel {
    pub(crate) inner: core::Model,
}

/// Variable inertia parameters at one instant, all in Σ_B about O.
#[pyclass(name = "InertiaParams", module = "aerman._core", frozen)]
pub struct PyInertiaParams {
    inner: InertiaParams,
    has_qdd: bool,
}

#[pymethods]
impl PyInertiaParams {
    /// eq15 `r_oc`, m.
    #[getter]
    fn r_oc<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.r_oc_b)
    }
    /// eq15 `ṙ_oc`, m/s.
    #[getter]
    fn r_oc_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.r_oc_dot_b)
    }
    /// `r̈_oc`, m/s², or None when `qdd` was not given.
    #[getter]
    fn r_oc_ddot<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.has_qdd
            .then(|| to_np_vec3(py, &self.inner.r_oc_ddot_b))
    }
    /// eq16 `I_man^o`, kg m².
    #[getter(I_man)]
    fn i_man<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_np_mat3(py, &self.inner.i_man_b)
    }
    /// eq17 `İ_man^o`, kg m²/s.
    #[getter(I_man_dot)]
    fn i_man_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_np_mat3(py, &self.inner.i_man_dot_b)
    }
    /// Exact relative angular momentum of the arm about O, kg m²/s.
    #[getter(L_man)]
    fn l_man<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.inner.l_man_b)
    }
    /// Its rate of change, N m, or None when `qdd` was not given.
    #[getter(L_man_dot)]
    fn l_man_dot<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.has_qdd
            .then(|| to_np_vec3(py, &self.inner.l_man_dot_b))
    }
    fn __repr__(&self) -> String {
        let r = &self.inner.r_oc_b;
        format!(
            "InertiaParams(r_oc=[{:.6}, {:.6}, {:.6}], ...)",
            r.x, r.y, r.z
        )
    }
}

impl PyModel {
    fn kinematics(
        &self,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<ArmKinematics> {
        let n = self.inner.n_links();
        let q = JointArg::extract("q", q, n)?;
        let qd = match qd {
            Some(v) => JointArg::extract("qd", v, n)?,
            None => JointArg::zeros(n),
        };
        let qdd = qdd.map(|v| JointArg::extract("qdd", v, n)).transpose()?;
        let mut kin = ArmKinematics::default();
        kin.update(
            &self.inner,
            q.as_slice(),
            qd.as_slice(),
            qdd.as_ref().map(|a| a.as_slice()),
        )
        .map_err(err_input)?;
        Ok(kin)
    }
}

#[pymethods]
impl PyModel {
    /// Build from arrays; `aerman.load_model` is the usual way in. With
    /// `placement_rotation` (n, 3, 3) and `placement_translation` (n, 3)
    /// every link has a placement before its joint's rotation
    /// (`docs/platforms.md#joints`); without them the links are DH rows.
    #[new]
    #[pyo3(signature = (*, gravity, uav_mass, uav_inertia, arm_length, thrust_coeff, torque_coeff,
        min_speed, max_speed, base_position, base_rotation, dh, link_mass, link_com, link_inertia,
        placement_rotation=None, placement_translation=None, time_constant=0.0, slew_rate=None,
        rotor_position=None, rotor_axis=None, rotor_spin=None, rotor_thrust_coeff=None,
        rotor_torque_coeff=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        gravity: f64,
        uav_mass: f64,
        uav_inertia: &Bound<'_, PyAny>,
        arm_length: f64,
        thrust_coeff: f64,
        torque_coeff: f64,
        min_speed: f64,
        max_speed: f64,
        base_position: &Bound<'_, PyAny>,
        base_rotation: &Bound<'_, PyAny>,
        dh: &Bound<'_, PyAny>,
        link_mass: &Bound<'_, PyAny>,
        link_com: &Bound<'_, PyAny>,
        link_inertia: &Bound<'_, PyAny>,
        placement_rotation: Option<&Bound<'_, PyAny>>,
        placement_translation: Option<&Bound<'_, PyAny>>,
        time_constant: f64,
        slew_rate: Option<f64>,
        rotor_position: Option<&Bound<'_, PyAny>>,
        rotor_axis: Option<&Bound<'_, PyAny>>,
        rotor_spin: Option<&Bound<'_, PyAny>>,
        rotor_thrust_coeff: Option<&Bound<'_, PyAny>>,
        rotor_torque_coeff: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let dh = convert::array_arg("dh", dh)?;
        let shape = dh.shape().to_vec();
        let n = match shape.as_slice() {
            [n, 4] if (1..=MAX_LINKS).contains(n) => *n,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "dh: expected shape (n, 4) with 1 <= n <= {MAX_LINKS}, got {shape:?}"
                )))
            }
        };
        let mass = convert::array_arg("link_mass", link_mass)?;
        convert::check_shape("link_mass", &mass, &[n])?;
        let com = convert::array_arg("link_com", link_com)?;
        convert::check_shape("link_com", &com, &[n, 3])?;
        let inertia = convert::array_arg("link_inertia", link_inertia)?;
        convert::check_shape("link_inertia", &inertia, &[n, 3, 3])?;
        let mut links = [core::LinkParams::empty(); MAX_LINKS];
        let (dh, mass, com, inertia) = (
            dh.as_array(),
            mass.as_array(),
            com.as_array(),
            inertia.as_array(),
        );
        for (j, l) in links.iter_mut().enumerate().take(n) {
            l.a = dh[[j, 0]];
            l.alpha = dh[[j, 1]];
            l.d = dh[[j, 2]];
            l.theta_offset = dh[[j, 3]];
            l.mass = mass[[j]];
            l.com_j = Vec3::new(com[[j, 0]], com[[j, 1]], com[[j, 2]]);
            l.inertia_j = Mat3::from_fn(|r, c| inertia[[j, r, c]]);
        }
        match (placement_rotation, placement_translation) {
            (None, None) => {}
            (Some(rot), Some(tr)) => {
                let rot = convert::array_arg("placement_rotation", rot)?;
                convert::check_shape("placement_rotation", &rot, &[n, 3, 3])?;
                let tr = convert::array_arg("placement_translation", tr)?;
                convert::check_shape("placement_translation", &tr, &[n, 3])?;
                let (rot, tr) = (rot.as_array(), tr.as_array());
                for (j, l) in links.iter_mut().enumerate().take(n) {
                    l.placement = Some(core::Placement {
                        rotation: Mat3::from_fn(|r, c| rot[[j, r, c]]),
                        translation: Vec3::new(tr[[j, 0]], tr[[j, 1]], tr[[j, 2]]),
                    });
                }
            }
            _ => {
                return Err(PyValueError::new_err(
                    "placement_rotation and placement_translation: give both or neither",
                ))
            }
        }
        let uav = core::UavParams {
            mass: uav_mass,
            inertia_b: mat3_arg("uav_inertia", uav_inertia)?,
        };
        let rotors = core::RotorParams {
            arm_length,
            thrust_coeff,
            torque_coeff,
            min_speed,
            max_speed,
            time_constant,
            slew_rate: slew_rate.unwrap_or(f64::INFINITY),
            geometry: allocation::geometry_args(
                rotor_position,
                rotor_axis,
                rotor_spin,
                rotor_thrust_coeff,
                rotor_torque_coeff,
            )?,
        };
        let inner = core::Model::new(
            gravity,
            uav,
            rotors,
            vec3_arg("base_position", base_position)?,
            mat3_arg("base_rotation", base_rotation)?,
            links.get(..n).unwrap_or(&[]),
        )
        .map_err(err_model)?;
        Ok(Self { inner })
    }

    /// Number of arm links.
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.n_links()
    }
    /// `m_b`, kg.
    #[getter]
    fn mass_uav(&self) -> f64 {
        self.inner.uav().mass
    }
    /// `m_man`, kg.
    #[getter]
    fn mass_arm(&self) -> f64 {
        self.inner.mass_arm()
    }
    /// `m_s`, kg.
    #[getter]
    fn mass_total(&self) -> f64 {
        self.inner.mass_total()
    }
    /// `g`, m/s².
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }
    /// Rotor speed time constant, s (0 = ideal rotors).
    #[getter]
    fn time_constant(&self) -> f64 {
        self.inner.rotors().time_constant
    }
    /// Rotor slew-rate limit, rad/s², or None without a limit.
    #[getter]
    fn slew_rate(&self) -> Option<f64> {
        let s = self.inner.rotors().slew_rate;
        s.is_finite().then_some(s)
    }

    /// eq15-eq17 at joint state (q, qd[, qdd]).
    #[pyo3(signature = (q, qd, qdd=None))]
    fn inertia_params(
        &self,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyInertiaParams> {
        let kin = self.kinematics(q, Some(qd), qdd)?;
        Ok(PyInertiaParams {
            inner: InertiaParams::from_kinematics(&self.inner, &kin),
            has_qdd: qdd.is_some(),
        })
    }

    /// `^B p_cj` for every link, shape (n, 3), m.
    fn link_coms<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kin = self.kinematics(q, None, None)?;
        let n = kin.n;
        let out = PyArray2::<f64>::zeros(py, [n, 3], false);
        {
            let mut w = out.readwrite();
            let mut a = w.as_array_mut();
            for (j, p) in kin.p_c_b.iter().enumerate().take(n) {
                for r in 0..3 {
                    a[[j, r]] = p[r];
                }
            }
        }
        Ok(out)
    }

    /// eq14 CoM Jacobians `^B J_cj`, shape (n, 6, n): rows linear then angular.
    fn com_jacobians<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let kin = self.kinematics(q, None, None)?;
        let n = kin.n;
        let out = PyArray3::<f64>::zeros(py, [n, 6, n], false);
        {
            let mut w = out.readwrite();
            let mut a = w.as_array_mut();
            for j in 0..n {
                let jac = kin.com_jacobian(j);
                for r in 0..6 {
                    for c in 0..n {
                        a[[j, r, c]] = jac[(r, c)];
                    }
                }
            }
        }
        Ok(out)
    }

    /// eq20 with the exact arm momentum (default) or eq21 (`exact=False`):
    /// returns (F_dis in NED, N; τ_dis in Σ_B, N m).
    #[pyo3(signature = (q, qd, qdd, euler, body_rate, body_rate_dot, v_dot, exact=true))]
    #[allow(clippy::too_many_arguments)]
    fn disturbance<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        euler: &Bound<'py, PyAny>,
        body_rate: &Bound<'py, PyAny>,
        body_rate_dot: &Bound<'py, PyAny>,
        v_dot: &Bound<'py, PyAny>,
        exact: bool,
    ) -> PyResult<Vec3Pair<'py>> {
        let kin = self.kinematics(q, Some(qd), Some(qdd))?;
        let euler = convert::finite("euler", vec3_arg("euler", euler)?)?;
        let motion = BodyMotion {
            rot_nb: EulerTrig::new(&euler).rotation(),
            omega_b: convert::finite("body_rate", vec3_arg("body_rate", body_rate)?)?,
            omega_dot_b: convert::finite(
                "body_rate_dot",
                vec3_arg("body_rate_dot", body_rate_dot)?,
            )?,
            v_dot_n: convert::finite("v_dot", vec3_arg("v_dot", v_dot)?)?,
        };
        let ip = InertiaParams::from_kinematics(&self.inner, &kin);
        let form = if exact {
            TauForm::Exact
        } else {
            TauForm::Paper
        };
        let d = Disturbance::compute(&self.inner, &ip, &motion, form);
        Ok((to_np_vec3(py, &d.f_dis_n), to_np_vec3(py, &d.tau_dis_b)))
    }

    /// The model with a point mass `mass` (kg) at `com` (m, in the frame of
    /// the link's `com`) folded into link `link` (1-based, None = the last):
    /// docs/derivations.md#payload.
    #[pyo3(signature = (mass, com, link=None))]
    fn with_payload(
        &self,
        mass: f64,
        com: &Bound<'_, PyAny>,
        link: Option<i64>,
    ) -> PyResult<PyModel> {
        payload::with_payload(&self.inner, mass, com, link).map(payload::py_model)
    }

    /// `(mass kg, com (3,) m, inertia (3, 3) kg m²)` of link `link` (1-based),
    /// in its own frame as in the model file.
    fn link_inertia<'py>(&self, py: Python<'py>, link: i64) -> PyResult<payload::LinkInertia<'py>> {
        payload::link_inertia(py, &self.inner, link)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(n_links={}, mass_total={:.4} kg)",
            self.inner.n_links(),
            self.inner.mass_total()
        )
    }
}

/// The core model behind a Python object: an `aerman._core.Model` or
/// anything with a `.core` attribute holding one (the `aerman.Model` wrapper).
pub(crate) fn core_model(obj: &Bound<'_, PyAny>) -> PyResult<core::Model> {
    if let Ok(m) = obj.cast::<PyModel>() {
        return Ok(m.get().inner);
    }
    if let Ok(inner) = obj.getattr("core") {
        if let Ok(m) = inner.cast::<PyModel>() {
            return Ok(m.get().inner);
        }
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "model: expected an aerman.Model (from aerman.load_model)",
    ))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MAX_LINKS", MAX_LINKS)?;
    m.add("INPUT_LIMIT", aerman_core::validate::INPUT_LIMIT)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add_class::<PyModel>()?;
    m.add_class::<PyInertiaParams>()?;
    m.add_class::<estimator::PyDisturbanceEstimator>()?;
    m.add_class::<estimator::PyEstimate>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<step_info::PyStepInfo>()?;
    m.add_class::<step_info::PySaturation>()?;
    m.add_class::<step_info::PyTorqueTerms>()?;
    m.add_class::<payload::PyPayloadEstimator>()?;
    m.add_class::<payload::PyPayloadEstimate>()?;
    m.add_function(wrap_pyfunction!(allocation::rotor_wrench, m)?)?;
    m.add_function(wrap_pyfunction!(allocation::allocate, m)?)?;
    m.add_function(wrap_pyfunction!(allocation::thrust_attitude, m)?)?;
    m.add_function(wrap_pyfunction!(allocation::rotor_layout, m)?)?;
    m.add_function(wrap_pyfunction!(allocation::rotor_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(allocation::effectiveness, m)?)?;
    m.add("MAX_ROTORS", aerman_core::allocation::MAX_ROTORS)?;
    m.add_function(wrap_pyfunction!(allocation::rotation_zyx, m)?)?;
    Ok(())
}
