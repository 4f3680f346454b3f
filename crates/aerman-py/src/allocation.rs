//! Rotor allocation (eq22 or any geometry, with failed rotors) and the eq24
//! thrust/attitude extraction, for tests and tools (the controller calls
//! the same core functions).

use crate::convert::{array_arg, check_shape, to_np_vec3, vec3_arg};
use crate::core_model;
use aerman_core::allocation::{effectiveness as core_effectiveness, Allocator, RotorVec, Wrench};
use aerman_core::control::thrust_attitude as core_thrust_attitude;
use aerman_core::model::{Rotor, RotorGeometry};
use aerman_core::rotation::rotation_zyx as core_rotation_zyx;
use aerman_core::Vec3;
use numpy::PyArray1;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The per-rotor arrays of `Model(...)` as a core geometry (None without
/// `rotor_position`: the eq22 hexarotor). Shapes are checked here, values
/// by the core.
pub fn geometry_args(
    position: Option<&Bound<'_, PyAny>>,
    axis: Option<&Bound<'_, PyAny>>,
    spin: Option<&Bound<'_, PyAny>>,
    thrust_coeff: Option<&Bound<'_, PyAny>>,
    torque_coeff: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<RotorGeometry>> {
    let Some(position) = position else {
        if axis.is_some() || spin.is_some() || thrust_coeff.is_some() || torque_coeff.is_some() {
            return Err(PyValueError::new_err(
                "rotor_axis, rotor_spin, rotor_thrust_coeff, rotor_torque_coeff: need rotor_position",
            ));
        }
        return Ok(None);
    };
    let pos = array_arg("rotor_position", position)?;
    let shape = pos.as_array().shape().to_vec();
    let n = match shape.as_slice() {
        [n, 3] if (4..=aerman_core::allocation::MAX_ROTORS).contains(n) => *n,
        s => {
            return Err(PyValueError::new_err(format!(
                "rotor_position: expected shape (n, 3) with 4 <= n <= {}, got {s:?}",
                aerman_core::allocation::MAX_ROTORS
            )))
        }
    };
    let mut g = RotorGeometry::from_slice(&[Rotor::empty(); 8][..n.min(8)]);
    let p = pos.as_array();
    for (i, r) in g.rotors.iter_mut().enumerate().take(n) {
        r.position_b = Vec3::new(p[[i, 0]], p[[i, 1]], p[[i, 2]]);
    }
    if let Some(axis) = axis {
        let a = array_arg("rotor_axis", axis)?;
        check_shape("rotor_axis", &a, &[n, 3])?;
        let a = a.as_array();
        for (i, r) in g.rotors.iter_mut().enumerate().take(n) {
            r.axis_b = Vec3::new(a[[i, 0]], a[[i, 1]], a[[i, 2]]);
        }
    }
    if let Some(spin) = spin {
        let a = array_arg("rotor_spin", spin)?;
        check_shape("rotor_spin", &a, &[n])?;
        let a = a.as_array();
        for (i, r) in g.rotors.iter_mut().enumerate().take(n) {
            r.spin = a[[i]];
        }
    }
    for (name, arr, thrust) in [
        ("rotor_thrust_coeff", thrust_coeff, true),
        ("rotor_torque_coeff", torque_coeff, false),
    ] {
        if let Some(obj) = arr {
            let a = array_arg(name, obj)?;
            check_shape(name, &a, &[n])?;
            let a = a.as_array();
            for (i, r) in g.rotors.iter_mut().enumerate().take(n) {
                if thrust {
                    r.thrust_coeff = Some(a[[i]]);
                } else {
                    r.torque_coeff = Some(a[[i]]);
                }
            }
        }
    }
    Ok(Some(g))
}

/// The mask of a `healthy` sequence (one bool per rotor; None = all).
fn health_mask(healthy: Option<Vec<bool>>, n: usize) -> PyResult<u32> {
    match healthy {
        None => Ok(u32::MAX),
        Some(h) if h.len() == n => {
            Ok(h.iter()
                .enumerate()
                .fold(0u32, |m, (i, b)| if *b { m | (1 << i) } else { m }))
        }
        Some(h) => Err(PyValueError::new_err(format!(
            "healthy: expected {n} bools (one per rotor), got {}",
            h.len()
        ))),
    }
}

/// (thrust N, torque (3,) N m in Σ_B) of rotor speeds (n_rotors,) rad/s.
#[pyfunction]
pub fn rotor_wrench<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    rotor_speeds: &Bound<'py, PyAny>,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let m = core_model(model)?;
    let nr = m.rotors().count();
    let a = array_arg("rotor_speeds", rotor_speeds)?;
    check_shape("rotor_speeds", &a, &[nr])?;
    let v = a.as_array();
    let speeds = RotorVec::from_fn(|i, _| if i < nr { v[[i]] } else { 0.0 });
    if speeds.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(
            "rotor_speeds: contains NaN or infinite values",
        ));
    }
    let w = Allocator::new(m.rotors()).wrench(&speeds);
    Ok((w.thrust, to_np_vec3(py, &w.torque_b)))
}

/// Rotor speeds (n_rotors,) for a demanded thrust and torque within the
/// rotor limits (roll/pitch first, then thrust, then yaw), and a dict of
/// what was not delivered; `healthy` (one bool per rotor) fails rotors,
/// and the dict's `lost_axes` names the axes lost at hover.
#[pyfunction]
#[pyo3(signature = (model, thrust, torque, healthy=None))]
pub fn allocate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    thrust: f64,
    torque: &Bound<'py, PyAny>,
    healthy: Option<Vec<bool>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
    let m = core_model(model)?;
    let nr = m.rotors().count();
    let mask = health_mask(healthy, nr)?;
    let demand = Wrench {
        thrust,
        torque_b: vec3_arg("torque", torque)?,
    };
    let alloc = Allocator::new(m.rotors()).with_health(mask);
    let (speeds, sat) = alloc.allocate(&demand);
    let d = PyDict::new(py);
    d.set_item("roll_pitch", PyArray1::from_slice(py, &sat.roll_pitch_b))?;
    d.set_item("thrust", sat.thrust)?;
    d.set_item("yaw", sat.yaw)?;
    d.set_item("rotors_at_limit", sat.rotors_at_limit)?;
    let weight = m.mass_total() * m.gravity();
    d.set_item(
        "lost_axes",
        crate::controller::lost_names(alloc.hover_lost(weight)),
    )?;
    Ok((
        PyArray1::from_slice(py, speeds.as_slice().get(..nr).unwrap_or(&[])),
        d,
    ))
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

/// Rotor layout of a model: (n_rotors, 3) rows `(x_i, y_i, s_i)`, hub
/// position in Σ_B (m) and the sign of the reaction torque (eq22's layout
/// for an `arm_length` model). The package takes the layout from here,
/// never from a copy; `rotor_geometry` has the axes and coefficients too.
#[pyfunction]
pub fn rotor_layout<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = core_model(model)?;
    let rows: Vec<Vec<f64>> = m
        .rotors()
        .resolved()
        .as_slice()
        .iter()
        .map(|r| vec![r.position_b.x, r.position_b.y, r.spin])
        .collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

/// Every rotor of a model, resolved: a dict of `position` (n, 3) m and
/// `axis` (n, 3) in Σ_B, `spin` (n,), `thrust_coeff` (n,) N/(rad/s)²,
/// `torque_coeff` (n,) N m/(rad/s)².
#[pyfunction]
pub fn rotor_geometry<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = core_model(model)?;
    let r = m.rotors();
    let g = r.resolved();
    let rows = |f: &dyn Fn(&Rotor) -> Vec3| -> Vec<Vec<f64>> {
        g.as_slice()
            .iter()
            .map(|x| {
                let v = f(x);
                vec![v.x, v.y, v.z]
            })
            .collect()
    };
    let d = PyDict::new(py);
    d.set_item(
        "position",
        PyArray2::from_vec2(py, &rows(&|x| x.position_b))?,
    )?;
    d.set_item("axis", PyArray2::from_vec2(py, &rows(&|x| x.axis_b))?)?;
    let col = |f: &dyn Fn(&Rotor) -> f64| -> Vec<f64> { g.as_slice().iter().map(f).collect() };
    d.set_item("spin", PyArray1::from_vec(py, col(&|x| x.spin)))?;
    d.set_item(
        "thrust_coeff",
        PyArray1::from_vec(py, col(&|x| x.thrust_coeff.unwrap_or(r.thrust_coeff))),
    )?;
    d.set_item(
        "torque_coeff",
        PyArray1::from_vec(py, col(&|x| x.torque_coeff.unwrap_or(r.torque_coeff))),
    )?;
    Ok(d)
}

/// The effectiveness matrix (4, n_rotors): rows `F_t` (N, along −z_B),
/// `τx, τy, τz` (N m, Σ_B) per squared speed (rad/s)²; the columns of
/// failed rotors (`healthy`, one bool per rotor) are zero.
#[pyfunction]
#[pyo3(signature = (model, healthy=None))]
pub fn effectiveness<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    healthy: Option<Vec<bool>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = core_model(model)?;
    let (_, nr) = core_effectiveness(m.rotors());
    let mask = health_mask(healthy, nr)?;
    let mix = *Allocator::new(m.rotors()).with_health(mask).matrix();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..nr).map(|c| mix[(r, c)]).collect())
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
