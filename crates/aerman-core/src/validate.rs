//! Every rule on a step's inputs, written once: measurements, set points,
//! joint slices and the loop step `dt`. The options of a controller and an
//! estimator are checked by `ControllerConfig::validate` and
//! `EstimatorNoise::validate` (which use [`validate_dt`]), the model's
//! parameters by `Model::new`. Front ends map the errors; they do not
//! re-check.

use crate::control::Setpoint;
use crate::error::{ConfigError, ConfigOption, ErrorKind, Input, InputError};
use crate::estimator::Measurement;
use crate::model::Model;
use crate::Real;

/// Largest magnitude accepted for any measured value: beyond it products in
/// the filters could overflow, so such an input is refused at the boundary.
pub const INPUT_LIMIT: Real = 1e6;

/// True when every element of `x` is finite.
pub(crate) fn all_finite(x: &[Real]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Finite, naming the input.
pub(crate) fn check_finite(input: Input, x: &[Real]) -> Result<(), InputError> {
    if all_finite(x) {
        Ok(())
    } else {
        Err(InputError::new(input, ErrorKind::NonFinite))
    }
}

/// Finite and within ±[`INPUT_LIMIT`]. Not inlined: a step checks a dozen
/// inputs, and firmware links one copy.
#[inline(never)]
pub(crate) fn check_input(input: Input, x: &[Real]) -> Result<(), InputError> {
    check_finite(input, x)?;
    if x.iter().any(|v| v.abs() > INPUT_LIMIT) {
        return Err(InputError::new(input, ErrorKind::BadRange));
    }
    Ok(())
}

/// A joint-space slice: the model's length and finite entries.
pub(crate) fn check_joint_slice(model: &Model, input: Input, x: &[Real]) -> Result<(), InputError> {
    if x.len() != model.n_links() {
        return Err(InputError::new(input, ErrorKind::WrongLength));
    }
    check_finite(input, x)
}

/// The loop step: finite, in (0, 1] s.
pub fn validate_dt(dt: Real) -> Result<(), ConfigError> {
    if !dt.is_finite() {
        return Err(ConfigError::new(ConfigOption::Dt, ErrorKind::NonFinite));
    }
    if dt <= 0.0 || dt > 1.0 {
        return Err(ConfigError::new(ConfigOption::Dt, ErrorKind::BadRange));
    }
    Ok(())
}

impl Measurement {
    /// Refuse NaN, infinite and out-of-range (±[`INPUT_LIMIT`]) values and
    /// negative rotor speeds, naming the input; `n` is the model's number of
    /// links (joint entries past it are ignored).
    pub fn check(&self, n: usize) -> Result<(), InputError> {
        check_input(Input::Position, self.position_n.as_slice())?;
        check_input(Input::Velocity, self.velocity_n.as_slice())?;
        check_input(Input::Euler, self.euler.as_slice())?;
        check_input(Input::BodyRate, self.omega_b.as_slice())?;
        check_input(Input::Q, self.q.get(..n).unwrap_or(&[]))?;
        check_input(Input::Qd, self.qd.get(..n).unwrap_or(&[]))?;
        if let Some(a) = &self.qdd {
            check_input(Input::Qdd, a.get(..n).unwrap_or(&[]))?;
        }
        if let Some(f) = &self.specific_force_b {
            check_input(Input::SpecificForce, f.as_slice())?;
        }
        if let Some(w) = &self.rotor_speeds {
            check_input(Input::RotorSpeeds, w)?;
            if w.iter().any(|v| *v < 0.0) {
                return Err(InputError::new(Input::RotorSpeeds, ErrorKind::NotPositive));
            }
        }
        Ok(())
    }
}

impl Setpoint {
    /// Refuse NaN, infinite and out-of-range (±[`INPUT_LIMIT`]) values, as
    /// [`Input::Setpoint`].
    pub fn check(&self) -> Result<(), InputError> {
        let vals = [
            self.position_n.x,
            self.position_n.y,
            self.position_n.z,
            self.velocity_n.x,
            self.velocity_n.y,
            self.velocity_n.z,
            self.accel_n.x,
            self.accel_n.y,
            self.accel_n.z,
            self.yaw,
            self.yaw_rate,
            self.yaw_accel,
        ];
        check_input(Input::Setpoint, &vals)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_names() {
        assert_eq!(check_input(Input::Q, &[0.0, -INPUT_LIMIT]), Ok(()));
        assert_eq!(
            check_input(Input::Q, &[0.0, 2.0 * INPUT_LIMIT]),
            Err(InputError::new(Input::Q, ErrorKind::BadRange))
        );
        assert_eq!(
            check_input(Input::Velocity, &[Real::NAN]),
            Err(InputError::new(Input::Velocity, ErrorKind::NonFinite))
        );
        let sp = Setpoint {
            yaw_rate: Real::INFINITY,
            ..Setpoint::default()
        };
        assert_eq!(
            sp.check(),
            Err(InputError::new(Input::Setpoint, ErrorKind::NonFinite))
        );
        assert_eq!(validate_dt(1e-3), Ok(()));
        assert_eq!(
            validate_dt(1.5),
            Err(ConfigError::new(ConfigOption::Dt, ErrorKind::BadRange))
        );
    }
}
