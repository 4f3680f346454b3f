//! eq22 allocation and the eq24 thrust/attitude extraction, for tests and
//! tools (the controller calls the same core functions).

use crate::convert::{array_arg, check_shape, to_np_vec3, vec3_arg};
use crate::core_model;
use aerman_core::allocation::{rotor_layout as core_rotor_layout, Allocator, RotorVec, Wrench};
use aerman_core::control::thrust_attitude as core_thrust_attitude;
use aerman_core::rotation::rotation_zyx as core_rotation_zyx;
use numpy::PyArray1;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// eq22: (thrust N, torque (3,) N m in Σ_B) of rotor speeds (6,) rad/s.
#[pyfunction]
pub fn rotor_wrench<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    rotor_speeds: &Bound<'py, PyAny>,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let m = core_model(model)?;
    let a = array_arg("rotor_speeds", rotor_speeds)?;
    check_shape("rotor_speeds", &a, &[6])?;
    let v = a.as_array();
    let speeds = RotorVec::from_fn(|i, _| v[[i]]);
    if speeds.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(
            "rotor_speeds: contains NaN or infinite values",
        ));
    }
    let w = Allocator::new(m.rotors()).wrench(&speeds);
    Ok((w.thrust, to_np_vec3(py, &w.torque_b)))
}

/// Rotor speeds (6,) for a demanded thrust and torque within the rotor
/// limits (roll/pitch first, then thrust, then yaw), and a dict of what was
/// not delivered.
#[pyfunction]
pub fn allocate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    thrust: f64,
    torque: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
    let m = core_model(model)?;
    let demand = Wrench {
        thrust,
        torque_b: vec3_arg("torque", torque)?,
    };
    let (speeds, sat) = Allocator::new(m.rotors()).allocate(&demand);
    let d = PyDict::new(py);
    d.set_item("roll_pitch", PyArray1::from_slice(py, &sat.roll_pitch_b))?;
    d.set_item("thrust", sat.thrust)?;
    d.set_item("yaw", sat.yaw)?;
    d.set_item("rotors_at_limit", sat.rotors_at_limit)?;
    Ok((PyArray1::from_slice(py, speeds.as_slice()), d))
}

/// eq24 solved: `(F_t, φ_d, θ_d)` with `F_t R(φ_d, θ_d, ψ_d) e3 = f`
/// (`f` in NED, N, `f_z > 0`).
#[pyfunction]
pub fn thrust_attitude(f: &Bound<'_, PyAny>, yaw: f64) -> PyResult<(f64, f64, f64)> {
    let f = vec3_arg("f", f)?;
    if !(f.iter().all(|x| x.is_finite()) && yaw.is_finite()) {
        return Err(PyValueError::new_err(
            "f, yaw: contain NaN or infinite values",
        ));
    }
    if f.z <= 0.0 {
        return Err(PyValueError::new_err(
            "f: the vertical component must be positive (NED: thrust up)",
        ));
    }
    let (ft, phi, theta, _) = core_thrust_attitude(&f, yaw);
    Ok((ft, phi, theta))
}

/// eq22 rotor layout of a model: (6, 3) rows `(x_i, y_i, s_i)`, position in
/// Σ_B (m) and the sign of the reaction torque. The package takes the
/// layout from here, never from a copy.
#[pyfunction]
pub fn rotor_layout<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = core_model(model)?;
    let rows: Vec<Vec<f64>> = core_rotor_layout(m.rotors().arm_length)
        .iter()
        .map(|r| r.to_vec())
        .collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

/// eq18: `R = Rz(ψ) Ry(θ) Rx(φ)` (3, 3), mapping Σ_B vectors into NED, for
/// `euler = (φ, θ, ψ)` rad.
#[pyfunction]
pub fn rotation_zyx<'py>(
    py: Python<'py>,
    euler: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let e = vec3_arg("euler", euler)?;
    if !e.iter().all(|x| x.is_finite()) {
        return Err(PyValueError::new_err(
            "euler: contains NaN or infinite values",
        ));
    }
    let r = core_rotation_zyx(&e);
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| r[(i, j)]).collect())
        .collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}
