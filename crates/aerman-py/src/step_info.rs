//! `aerman.StepInfo`: what one `Controller.step` produced, typed. It keeps
//! the core's `ControlOutput` (a plain copy) and builds numpy arrays only
//! when a field is read, so the step itself does no extra work.

use crate::convert::{input_message, to_np_vec3};
use aerman_core::allocation::Saturation;
use aerman_core::control::{ControlOutput, ControlStatus};
use numpy::PyArray1;
use pyo3::prelude::*;

/// Names of the bits set in `status`, in bit order (the core's list).
pub fn status_names(status: u32) -> Vec<&'static str> {
    ControlStatus::NAMES
        .iter()
        .filter(|(b, _)| status & b != 0)
        .map(|(_, n)| *n)
        .collect()
}

/// What allocation could not deliver (demanded − delivered).
#[pyclass(name = "Saturation", module = "aerman._core", frozen)]
pub struct PySaturation {
    inner: Saturation,
}

#[pymethods]
impl PySaturation {
    /// Roll and pitch torque not delivered, (2,) N m, Σ_B x and y.
    #[getter]
    fn roll_pitch<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.roll_pitch_b)
    }
    /// Thrust not delivered, N.
    #[getter]
    fn thrust(&self) -> f64 {
        self.inner.thrust
    }
    /// Yaw torque not delivered, N m.
    #[getter]
    fn yaw(&self) -> f64 {
        self.inner.yaw
    }
    /// Number of rotors at a speed limit.
    #[getter]
    fn rotors_at_limit(&self) -> u32 {
        self.inner.rotors_at_limit
    }
    /// True when anything demanded was not delivered.
    #[getter]
    fn any(&self) -> bool {
        self.inner.any()
    }
    fn __repr__(&self) -> String {
        let s = &self.inner;
        format!(
            "Saturation(roll_pitch=[{}, {}], thrust={}, yaw={}, rotors_at_limit={})",
            s.roll_pitch_b[0], s.roll_pitch_b[1], s.thrust, s.yaw, s.rotors_at_limit
        )
    }
}

/// The three terms of the eq28 torque, N m, Σ_B; they sum to `StepInfo.torque`.
#[pyclass(name = "TorqueTerms", module = "aerman._core", frozen)]
pub struct PyTorqueTerms {
    out: ControlOutput,
}

#[pymethods]
impl PyTorqueTerms {
    /// `I_b T⁻¹(ν2 − Ṫ ω)`.
    #[getter]
    fn linearising<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.torque_linearising_b)
    }
    /// `ω × I_b ω`.
    #[getter]
    fn gyro<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.torque_gyro_b)
    }
    /// `−τ̂_dis` (zero without compensation).
    #[getter]
    fn compensation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.torque_compensation_b)
    }
}

/// Everything one control step produced (`Controller.last`).
#[pyclass(name = "StepInfo", module = "aerman._core", frozen)]
pub struct PyStepInfo {
    out: ControlOutput,
    n_rotors: usize,
}

impl PyStepInfo {
    pub fn new(out: ControlOutput, n_rotors: usize) -> Self {
        Self { out, n_rotors }
    }
    fn has(&self, bit: u32) -> bool {
        self.out.status.has(bit)
    }
}

#[pymethods]
impl PyStepInfo {
    /// Rotor speeds commanded, (n_rotors,) rad/s, rotor order.
    #[getter]
    fn rotor_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(
            py,
            self.out.rotor_speeds.get(..self.n_rotors).unwrap_or(&[]),
        )
    }
    /// Rotor speeds the rotor model predicts delivered over this step,
    /// (n_rotors,) rad/s, rotor order (the command itself for ideal rotors).
    #[getter]
    fn delivered_speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(
            py,
            self.out
                .delivered_speeds
                .get(..self.n_rotors)
                .unwrap_or(&[]),
        )
    }
    /// Integral contributions used in this step, (4,): x, y, z in m/s²
    /// (NED, added to `nu1`) and yaw in rad/s² (added to `nu2`); zeros
    /// without integral action.
    #[getter]
    fn integral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.out.integral)
    }
    /// `F̂_dis` as estimated, (3,) N, NED.
    #[getter(F_dis_hat)]
    fn f_dis_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.f_dis_hat_n)
    }
    /// `τ̂_dis` as estimated, (3,) N m, Σ_B.
    #[getter]
    fn tau_dis_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.tau_dis_hat_b)
    }
    /// Unmodelled force `F_u`, (3,) N, NED (zero without `reject_unmodelled`).
    #[getter(F_unmodelled)]
    fn f_unmodelled<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.f_unmodelled_n)
    }
    /// Unmodelled torque `τ_u`, (3,) N m, Σ_B (zero without `reject_unmodelled`).
    #[getter]
    fn tau_unmodelled<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.tau_unmodelled_b)
    }
    /// Demanded thrust `F_t`, N.
    #[getter]
    fn thrust(&self) -> f64 {
        self.out.thrust
    }
    /// Demanded body torque (eq28), (3,) N m, Σ_B.
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.torque_b)
    }
    /// The eq28 terms of `torque`.
    #[getter]
    fn torque_terms(&self) -> PyTorqueTerms {
        PyTorqueTerms { out: self.out }
    }
    /// `ν1` of eq32, (3,) m/s², NED.
    #[getter]
    fn nu1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.nu1)
    }
    /// `ν2` of eq32, (3,) rad/s².
    #[getter]
    fn nu2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.nu2)
    }
    /// Desired attitude `Φ_d = (φ_d, θ_d, ψ_d)`, (3,) rad.
    #[getter]
    fn euler_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.euler_d)
    }
    /// `Φ̇_d`, (3,) rad/s.
    #[getter]
    fn euler_rate_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.euler_rate_d)
    }
    /// `Φ̈_d`, (3,) rad/s².
    #[getter]
    fn euler_accel_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np_vec3(py, &self.out.euler_accel_d)
    }
    /// The eq30 error state `x = (e_p, e_v, e_Φ, e_Φ̇)`, (12,), actual − desired.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.out.x)
    }
    /// What allocation did not deliver.
    #[getter]
    fn saturation(&self) -> PySaturation {
        PySaturation {
            inner: self.out.saturation,
        }
    }
    /// Status bits (0 = nominal).
    #[getter]
    fn status(&self) -> u32 {
        self.out.status.0
    }
    /// Names of the status bits set.
    #[getter]
    fn status_flags(&self) -> Vec<&'static str> {
        status_names(self.out.status.0)
    }
    /// Allocation could not deliver the demanded wrench.
    #[getter]
    fn saturated(&self) -> bool {
        self.has(ControlStatus::SATURATED)
    }
    /// The vertical thrust demand was raised to its floor.
    #[getter]
    fn thrust_floor(&self) -> bool {
        self.has(ControlStatus::THRUST_FLOOR)
    }
    /// The desired tilt was limited to `max_tilt`.
    #[getter]
    fn tilt_limited(&self) -> bool {
        self.has(ControlStatus::TILT_LIMITED)
    }
    /// The `asin` argument of `φ_d` was clamped to [−1, 1].
    #[getter]
    fn asin_clamped(&self) -> bool {
        self.has(ControlStatus::ASIN_CLAMPED)
    }
    /// An input was refused; the output is the safe hover command.
    #[getter]
    fn input_rejected(&self) -> bool {
        self.has(ControlStatus::INPUT_REJECTED)
    }
    /// Measured pitch at ±π/2; the output is the safe hover command.
    #[getter]
    fn gimbal_lock(&self) -> bool {
        self.has(ControlStatus::GIMBAL_LOCK)
    }
    /// Something non-finite appeared inside the step; safe hover command.
    #[getter]
    fn numeric_fault(&self) -> bool {
        self.has(ControlStatus::NUMERIC_FAULT)
    }
    /// The estimator skipped a filter update this step; the command was
    /// computed as usual.
    #[getter]
    fn estimator_skipped(&self) -> bool {
        self.has(ControlStatus::ESTIMATOR_SKIPPED)
    }
    /// The refused input and why (`"q: contains NaN or infinite values"`),
    /// or None when nothing was refused.
    #[getter]
    fn error(&self) -> Option<String> {
        self.out.error.map(input_message)
    }
    fn __repr__(&self) -> String {
        format!(
            "StepInfo(thrust={}, status_flags={:?})",
            self.out.thrust,
            status_names(self.out.status.0)
        )
    }
}
