//! Rotor speed dynamics (`docs/derivations.md#lag`): each rotor's speed
//! follows its command through a first-order lag with time constant
//! `τ_m` ([`RotorParams::time_constant`], s) and a slew limit `s`
//! ([`RotorParams::slew_rate`], rad/s²), discretised per control step `dt`
//! with the command `ω_c` held over the step:
//!
//! 1. lag, exact for a held command: `ω' = ω_c + (ω − ω_c) e^{−dt/τ_m}`
//!    (`τ_m = 0`: `ω' = ω_c`);
//! 2. then the slew limit on the step: `ω⁺ = ω + clamp(ω' − ω, −s dt, s dt)`.
//!
//! `ω⁺` is the speed delivered over the step the command `ω_c` is issued
//! for (so ideal rotors deliver the command itself, as before this model).
//! The controller predicts it from its own commands when the measurement
//! carries no rotor speeds, and feeds the prediction (not the command) to
//! the estimator's model.

use crate::allocation::MAX_ROTORS as N_ROTORS;
use crate::model::RotorParams;
use crate::{math, Real};

/// The discrete rotor model of one control step (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorLag {
    /// `e^{−dt/τ_m}` (0 for ideal rotors).
    decay: Real,
    /// Largest change per step `s dt`, rad/s (`+∞` without a limit).
    max_change: Real,
}

impl RotorLag {
    /// The model of `rotors` for a step of `dt` s (`dt > 0`, as every
    /// validated option).
    pub fn new(rotors: &RotorParams, dt: Real) -> Self {
        let decay = if rotors.time_constant > 0.0 {
            math::exp(-dt / rotors.time_constant)
        } else {
            0.0
        };
        Self {
            decay,
            max_change: rotors.slew_rate * dt,
        }
    }

    /// True when the model delivers every command at once (no lag, no
    /// slew limit): then [`RotorLag::step`] returns the command.
    pub fn is_ideal(&self) -> bool {
        self.decay == 0.0 && self.max_change == Real::INFINITY
    }

    /// `e^{−dt/τ_m}`.
    pub fn decay(&self) -> Real {
        self.decay
    }

    /// The speeds delivered over the step (rad/s, rotor order) from the
    /// speeds `speeds` delivered over the previous one and the command.
    pub fn step(&self, speeds: &[Real; N_ROTORS], command: &[Real; N_ROTORS]) -> [Real; N_ROTORS] {
        if self.is_ideal() {
            return *command;
        }
        let mut out = *command;
        for ((o, w), c) in out.iter_mut().zip(speeds.iter()).zip(command.iter()) {
            let lagged = c + (w - c) * self.decay;
            *o = w + math::clamp(lagged - w, -self.max_change, self.max_change);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::paper_rotors;

    #[test]
    fn ideal_rotors_deliver_the_command() {
        let lag = RotorLag::new(&paper_rotors(), 1e-3);
        assert!(lag.is_ideal());
        let c = [400.0, 500.0, 600.0, 700.0, 800.0, 900.0, 0.0, 0.0];
        assert_eq!(lag.step(&[0.0; N_ROTORS], &c), c);
    }

    /// A step response against the closed form `1 − e^{−t/τ}` after `n`
    /// steps (the discretisation is exact for a held command: to round-off,
    /// 1e-9 of the 500 rad/s step), and the slew limit bounding the change.
    #[test]
    fn lag_and_slew_limit() {
        let r = RotorParams {
            time_constant: 0.05,
            ..paper_rotors()
        };
        let dt = 1e-3;
        let lag = RotorLag::new(&r, dt);
        let (w0, wc) = (400.0, 900.0);
        let mut w = [w0; N_ROTORS];
        for _ in 0..30 {
            w = lag.step(&w, &[wc; N_ROTORS]);
        }
        let want = wc + (w0 - wc) * math::exp(-30.0 * dt / 0.05);
        assert!(
            (w[0] - want).abs() < crate::tol::scaled(1e-9),
            "{} vs {want}",
            w[0]
        );
        let slewed = RotorLag::new(
            &RotorParams {
                slew_rate: 2000.0,
                ..r
            },
            dt,
        );
        // The lag alone would move 500 (1 − e^{−0.02}) ≈ 9.9 rad/s; the
        // limit allows 2 rad/s.
        let w1 = slewed.step(&[w0; N_ROTORS], &[wc; N_ROTORS]);
        assert!((w1[0] - (w0 + 2.0)).abs() < crate::tol::scaled(1e-12));
        let w2 = slewed.step(&[w0; N_ROTORS], &[w0 - 1.0; N_ROTORS]);
        assert!(w2[0] < w0 && w2[0] > w0 - 1.0);
    }
}
