//! The rotors of a model (`docs/platforms.md#rotors`): eq22's hexarotor
//! from one `arm_length`, or 4..=[`MAX_ROTORS`] rotors each with its
//! position, axis, spin and optional coefficients; their one validation.

use super::positive;
use crate::allocation::MAX_ROTORS;
use crate::error::{ErrorKind, Field, ModelError};
use crate::validate::all_finite;
use crate::{Real, Vec3};

/// One rotor of a general geometry (`docs/platforms.md#rotors`): thrust
/// `c_T ω² a` along `axis_b` at `position_b`, reaction torque
/// `−spin c_τ ω² a` (for `a = −z_B`: `spin c_τ ω²` about `z_B`, eq22's `s_i`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    /// Hub position in Σ_B, m.
    pub position_b: Vec3,
    /// Unit thrust direction `a` in Σ_B (`[0, 0, −1]` for eq22).
    pub axis_b: Vec3,
    /// ±1, the sign of the reaction torque as eq22's `s_i`.
    pub spin: Real,
    /// This rotor's `c_T`, N/(rad/s)²; `None` = [`RotorParams::thrust_coeff`].
    pub thrust_coeff: Option<Real>,
    /// This rotor's `c_τ`, N m/(rad/s)²; `None` = [`RotorParams::torque_coeff`].
    pub torque_coeff: Option<Real>,
}

impl Rotor {
    /// A zero placeholder for the unused slots.
    pub const fn empty() -> Self {
        Self {
            position_b: Vec3::new(0.0, 0.0, 0.0),
            axis_b: Vec3::new(0.0, 0.0, -1.0),
            spin: 1.0,
            thrust_coeff: None,
            torque_coeff: None,
        }
    }
}

/// Rotors `0..count` of a general geometry, 4..=[`MAX_ROTORS`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorGeometry {
    /// The rotors; slots past `count` are ignored.
    pub rotors: [Rotor; MAX_ROTORS],
    /// Number of rotors.
    pub count: usize,
}

impl RotorGeometry {
    /// The geometry of the given rotors (at most [`MAX_ROTORS`] kept; the
    /// count is checked by [`super::Model::new`]).
    pub fn from_slice(rotors: &[Rotor]) -> Self {
        let mut out = [Rotor::empty(); MAX_ROTORS];
        for (o, r) in out.iter_mut().zip(rotors.iter()) {
            *o = *r;
        }
        Self {
            rotors: out,
            count: rotors.len(),
        }
    }
    /// The rotors in use.
    pub fn as_slice(&self) -> &[Rotor] {
        self.rotors.get(..self.count).unwrap_or(&[])
    }
}

/// The rotors: eq22's hexarotor from `arm_length` (layout in
/// `allocation::rotor_layout`), or a general [`RotorGeometry`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorParams {
    /// `d`, m (eq22; ignored when `geometry` is given).
    pub arm_length: Real,
    /// `c_T`, N/(rad/s)² (every rotor without its own).
    pub thrust_coeff: Real,
    /// `c_τ`, N m/(rad/s)² (every rotor without its own).
    pub torque_coeff: Real,
    /// rad/s.
    pub min_speed: Real,
    /// rad/s.
    pub max_speed: Real,
    /// Time constant `τ_m` of each rotor's first-order speed lag, s, ≥ 0;
    /// 0 = ideal rotors (the speed is the command). [`crate::rotor`].
    pub time_constant: Real,
    /// Largest rate of change of a rotor's speed, rad/s², > 0;
    /// `Real::INFINITY` = no limit. [`crate::rotor`].
    pub slew_rate: Real,
    /// Per-rotor geometry; `None` = eq22's hexarotor of `arm_length`.
    pub geometry: Option<RotorGeometry>,
}

impl RotorParams {
    /// Number of rotors (6 for eq22).
    pub fn count(&self) -> usize {
        match &self.geometry {
            Some(g) => g.count.min(MAX_ROTORS),
            None => 6,
        }
    }
    /// Every rotor with its coefficients resolved (`Some`): eq22's layout
    /// of `arm_length` (`allocation::rotor_layout`) or the geometry.
    pub fn resolved(&self) -> RotorGeometry {
        let mut g = match &self.geometry {
            Some(g) => *g,
            None => {
                let mut g = RotorGeometry::from_slice(&[]);
                for (slot, [x, y, s]) in g
                    .rotors
                    .iter_mut()
                    .zip(crate::allocation::rotor_layout(self.arm_length))
                {
                    slot.position_b = Vec3::new(x, y, 0.0);
                    slot.spin = s;
                }
                g.count = 6;
                g
            }
        };
        for r in g.rotors.iter_mut() {
            r.thrust_coeff = Some(r.thrust_coeff.unwrap_or(self.thrust_coeff));
            r.torque_coeff = Some(r.torque_coeff.unwrap_or(self.torque_coeff));
        }
        g
    }
}

/// Each rotor of a geometry: 4..=[`MAX_ROTORS`] of them, finite positions,
/// unit axes (to 1e-6), spin ±1, positive coefficients where given.
pub(super) fn check_geometry(g: &RotorGeometry) -> Result<(), ModelError> {
    if g.count < 4 || g.count > MAX_ROTORS {
        return Err(ModelError::new(Field::RotorCount, ErrorKind::BadCount));
    }
    for (i, r) in g.as_slice().iter().enumerate() {
        if !all_finite(r.position_b.as_slice()) {
            return Err(ModelError::link(
                Field::RotorPosition,
                ErrorKind::NonFinite,
                i,
            ));
        }
        if !all_finite(r.axis_b.as_slice()) {
            return Err(ModelError::link(Field::RotorAxis, ErrorKind::NonFinite, i));
        }
        let n2 = r.axis_b.iter().fold(0.0, |s: Real, v| s + v * v);
        if (n2 - 1.0).abs() > 2e-6 {
            return Err(ModelError::link(Field::RotorAxis, ErrorKind::NotUnit, i));
        }
        if r.spin != 1.0 && r.spin != -1.0 {
            return Err(ModelError::link(Field::RotorSpin, ErrorKind::NotUnit, i));
        }
        if let Some(c) = r.thrust_coeff {
            positive(c, Field::RotorThrustCoeff, Some(i))?;
        }
        if let Some(c) = r.torque_coeff {
            positive(c, Field::RotorTorqueCoeff, Some(i))?;
        }
    }
    Ok(())
}
