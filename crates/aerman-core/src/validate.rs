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

/// [`all_finite`] out of line, for the checks off the nominal step (the
/// payload's update and fold, the model's link checks): one copy in
/// firmware, no call where the step's own checks run.
#[inline(never)]
pub(crate) fn all_finite_outlined(x: &[Real]) -> bool {
    all_finite(x)
}

/// Finite, naming the input.
pub(crate) fn check_finite(input: Input, x: &[Real]) -> Result<(), InputError> {
    if all_finite(x) {
        Ok(())
    } else {
        Err(InputError::new(input, ErrorKind::NonFinite))
    }
}

/// Finite and within ±[`INPUT_LIMIT`]. Out of line in a size build
/// (`aerman_size`, firmware: one copy linked); else inlined.
#[cfg_attr(aerman_size, inline(never))]
pub(crate) fn check_input(input: Input, x: &[Real]) -> Result<(), InputError> {
    // One branch-free pass for the common case (NaN fails `<=`); the error
    // is then named by the checks in their order.
    if x.iter().fold(true, |a, v| a & (v.abs() <= INPUT_LIMIT)) {
        return Ok(());
    }
    check_finite(input, x)?;
    Err(InputError::new(input, ErrorKind::BadRange))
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
        if self.all_in_range(n) {
            return Ok(());
        }
        self.check_each(n)
    }

    /// True when every value is within ±[`INPUT_LIMIT`] (so finite: NaN
    /// compares false) and every rotor speed is non-negative: one
    /// branch-free pass, the common case of [`Measurement::check`].
    fn all_in_range(&self, n: usize) -> bool {
        let ok = |x: &[Real]| x.iter().fold(true, |a, v| a & (v.abs() <= INPUT_LIMIT));
        // The four state vectors: one pass over their twelve values in a
        // size build (one loop body), else four unrolled ones.
        #[cfg(aerman_size)]
        let state = {
            let (p, v, e, w) = (
                &self.position_n,
                &self.velocity_n,
                &self.euler,
                &self.omega_b,
            );
            ok(&[p.x, p.y, p.z, v.x, v.y, v.z, e.x, e.y, e.z, w.x, w.y, w.z])
        };
        #[cfg(not(aerman_size))]
        let state = ok(self.position_n.as_slice())
            & ok(self.velocity_n.as_slice())
            & ok(self.euler.as_slice())
            & ok(self.omega_b.as_slice());
        let mut all =
            state & ok(self.q.get(..n).unwrap_or(&[])) & ok(self.qd.get(..n).unwrap_or(&[]));
        if let Some(a) = &self.qdd {
            all &= ok(a.get(..n).unwrap_or(&[]));
        }
        if let Some(f) = &self.specific_force_b {
            all &= ok(f.as_slice());
        }
        if let Some(w) = &self.rotor_speeds {
            all &= w
                .iter()
                .fold(true, |a, v| a & (*v >= 0.0) & (*v <= INPUT_LIMIT));
        }
        all
    }

    /// [`Measurement::check`] input by input, naming the first refused.
    fn check_each(&self, n: usize) -> Result<(), InputError> {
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

    /// The fast path accepts exactly what the per-input checks accept
    /// (both directions), on edge values put in every slot in turn and on
    /// random mixtures of them, with and without the optional inputs.
    #[test]
    fn fast_path_agrees_with_each_check() {
        use crate::allocation::MAX_ROTORS;
        use crate::{Vec3, MAX_LINKS};
        let lim = INPUT_LIMIT;
        let edges = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            lim,
            -lim,
            lim * (1.0 + Real::EPSILON),
            -lim * (1.0 + Real::EPSILON),
            Real::NAN,
            -Real::NAN,
            Real::INFINITY,
            Real::NEG_INFINITY,
            Real::MAX,
            Real::MIN_POSITIVE,
            -Real::MIN_POSITIVE,
        ];
        let base = Measurement {
            qdd: Some([0.0; MAX_LINKS]),
            specific_force_b: Some(Vec3::zeros()),
            rotor_speeds: Some([0.0; MAX_ROTORS]),
            ..Measurement::default()
        };
        // Slots: 4 x 3 vectors, q, qd, qdd (MAX_LINKS each), f (3), rotors.
        let n_slots = 12 + 3 * MAX_LINKS + 3 + MAX_ROTORS;
        let set = |m: &mut Measurement, slot: usize, v: Real| {
            let mut i = slot;
            for x in [
                &mut m.position_n,
                &mut m.velocity_n,
                &mut m.euler,
                &mut m.omega_b,
            ] {
                if let Some(e) = x.as_mut_slice().get_mut(i) {
                    *e = v;
                    return;
                }
                i = i.wrapping_sub(3);
            }
            for x in [&mut m.q, &mut m.qd] {
                if let Some(e) = x.get_mut(i) {
                    *e = v;
                    return;
                }
                i = i.wrapping_sub(MAX_LINKS);
            }
            if let Some(e) = m.qdd.as_mut().and_then(|a| a.get_mut(i)) {
                *e = v;
                return;
            }
            i = i.wrapping_sub(MAX_LINKS);
            if let Some(e) = m
                .specific_force_b
                .as_mut()
                .and_then(|f| f.as_mut_slice().get_mut(i))
            {
                *e = v;
                return;
            }
            i = i.wrapping_sub(3);
            if let Some(e) = m.rotor_speeds.as_mut().and_then(|w| w.get_mut(i)) {
                *e = v;
            }
        };
        let agree = |m: &Measurement, count: &mut [usize; 2]| {
            for n in [1, 3, MAX_LINKS] {
                let fast = m.all_in_range(n);
                let each = m.check_each(n);
                assert_eq!(fast, each.is_ok(), "fast {fast}, each {each:?}");
                assert_eq!(m.check(n), each);
                if let Some(c) = count.get_mut(usize::from(fast)) {
                    *c += 1;
                }
            }
        };
        let mut count = [0usize; 2];
        for optional in [true, false] {
            let mut b = base;
            if !optional {
                b.qdd = None;
                b.specific_force_b = None;
                b.rotor_speeds = None;
            }
            for slot in 0..n_slots {
                for v in edges {
                    let mut m = b;
                    set(&mut m, slot, v);
                    agree(&m, &mut count);
                }
            }
            // Random mixtures: mostly valid, a few edge values per input.
            let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
            for _ in 0..4000 {
                let mut m = b;
                for slot in 0..n_slots {
                    seed = seed
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    let r = (seed >> 33) as usize;
                    let v = if r.is_multiple_of(64) {
                        edges.get((r / 64) % edges.len()).copied().unwrap_or(0.0)
                    } else {
                        ((r % 2001) as Real - 1000.0) * 1e-2
                    };
                    set(&mut m, slot, v);
                }
                agree(&m, &mut count);
            }
        }
        // Both outcomes were exercised many times (measured: thousands each).
        assert!(count[0] > 1000 && count[1] > 1000, "{count:?}");
    }
}
