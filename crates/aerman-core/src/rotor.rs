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
//!
//! [`RotorLead`] shapes the command so that the delivered speeds follow the
//! allocated ones through a faster lag `τ_L < τ_m`
//! (`docs/derivations.md#lead`).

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

/// The rotor-lag lead (`docs/derivations.md#lead`): the command
/// `ω_c = clamp(ω̂ + G (ω_d − ω̂), min_speed, max_speed)` with `ω_d` the
/// allocated speeds, `ω̂` the speeds the model predicts delivered over the
/// previous step (the lag's state) and
/// `G = (1 − e^{−dt/τ_L}) / (1 − e^{−dt/τ_m})`; with truth = model, no
/// clamp and no slew limit the delivered speeds are then exactly the
/// `τ_L` lag of `ω_d`. `G = 1` (the allocated speeds as they are) unless
/// `0 < τ_L < τ_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorLead {
    /// `G`, ≥ 1.
    gain: Real,
    /// The rotor limits, rad/s.
    min_speed: Real,
    max_speed: Real,
    /// The rotor count (slots past it are left at 0).
    count: usize,
}

/// The time constant the delivered speeds follow the allocated ones with,
/// s: `tau_lead` when the lead is on (`0 < tau_lead < time_constant`),
/// else the rotors' own `time_constant` (`docs/derivations.md#lead`).
pub fn effective_time_constant(time_constant: Real, tau_lead: Real) -> Real {
    if tau_lead > 0.0 && tau_lead < time_constant {
        tau_lead
    } else {
        time_constant
    }
}

impl RotorLead {
    /// The lead of `tau_lead` s (0 = off) for `rotors` at a step of `dt` s
    /// (`dt > 0`, `tau_lead ≥ 0` as validated options): one `exp` here,
    /// none per step.
    pub fn new(rotors: &RotorParams, dt: Real, tau_lead: Real) -> Self {
        let decay = RotorLag::new(rotors, dt).decay();
        let tau = effective_time_constant(rotors.time_constant, tau_lead);
        let gain = if tau < rotors.time_constant {
            (1.0 - math::exp(-dt / tau_lead)) / (1.0 - decay)
        } else {
            1.0
        };
        Self {
            gain,
            min_speed: rotors.min_speed,
            max_speed: rotors.max_speed,
            count: rotors.count().min(N_ROTORS),
        }
    }

    /// `G` (1 = no lead).
    pub fn gain(&self) -> Real {
        self.gain
    }

    /// The command for the allocated speeds `desired` (rad/s) given the
    /// speeds `delivered` the model predicts for the previous step (never
    /// measured ones: a late measurement in a loop of gain `G > 1` is not
    /// safe).
    pub fn command(
        &self,
        delivered: &[Real; N_ROTORS],
        desired: &[Real; N_ROTORS],
    ) -> [Real; N_ROTORS] {
        if self.gain == 1.0 {
            return *desired;
        }
        let mut out = *desired;
        for (o, w) in out.iter_mut().zip(delivered.iter()).take(self.count) {
            let c = w + (*o - w) * self.gain;
            *o = math::clamp(c, self.min_speed, self.max_speed);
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

    /// `docs/derivations.md#lead`: a recorded sequence of allocated speeds
    /// through the lead and the `τ_m = 50 ms` lag equals the `τ_L = 20 ms`
    /// lag of the same sequence, step for step, to round-off (1e-9 of
    /// ~500 rad/s; measured ~1e-13 in f64). The sequence stays inside the
    /// limits after the lead (steps of ±20 rad/s around 500).
    #[test]
    fn lead_makes_the_lag_of_tau_lead() {
        let dt = 1e-3;
        let model = RotorParams {
            time_constant: 0.05,
            ..paper_rotors()
        };
        let lead = RotorLead::new(&model, dt, 0.02);
        let want_gain = (1.0 - math::exp(-dt / 0.02)) / (1.0 - math::exp(-dt / 0.05));
        assert!((lead.gain() - want_gain).abs() < crate::tol::scaled(1e-12));
        let lag_m = RotorLag::new(&model, dt);
        let lag_l = RotorLag::new(
            &RotorParams {
                time_constant: 0.02,
                ..model
            },
            dt,
        );
        let n = model.count();
        let mut w = [0.0; N_ROTORS];
        for slot in w.iter_mut().take(n) {
            *slot = 500.0;
        }
        let mut w_ref = w;
        let mut worst: Real = 0.0;
        for k in 0..400 {
            let mut desired = [0.0; N_ROTORS];
            for (i, d) in desired.iter_mut().enumerate().take(n) {
                let phase = (k / 37 + i) % 3;
                *d = 480.0 + 20.0 * phase as Real;
            }
            let c = lead.command(&w, &desired);
            assert!(c
                .iter()
                .take(n)
                .all(|v| *v > model.min_speed && *v < model.max_speed));
            w = lag_m.step(&w, &c);
            w_ref = lag_l.step(&w_ref, &desired);
            for (a, b) in w.iter().zip(w_ref.iter()) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < crate::tol::scaled(1e-9), "{worst}");
    }

    /// No lead when it would not be faster, or off, or the rotors are
    /// ideal: the allocated speeds pass unchanged. The lead's command is
    /// clamped into the rotor limits.
    #[test]
    fn lead_off_and_clamped() {
        let dt = 1e-3;
        let lagged = RotorParams {
            time_constant: 0.05,
            ..paper_rotors()
        };
        let d = [600.0; N_ROTORS];
        let w = [100.0; N_ROTORS];
        for lead in [
            RotorLead::new(&lagged, dt, 0.0),
            RotorLead::new(&lagged, dt, 0.05),
            RotorLead::new(&lagged, dt, 0.08),
            RotorLead::new(&paper_rotors(), dt, 0.02),
        ] {
            assert_eq!(lead.gain(), 1.0);
            assert_eq!(lead.command(&w, &d), d);
        }
        let lead = RotorLead::new(&lagged, dt, 0.02);
        let c = lead.command(&[lagged.min_speed; N_ROTORS], &[lagged.max_speed; N_ROTORS]);
        let n = lagged.count();
        assert!(c.iter().take(n).all(|v| *v == lagged.max_speed));
        assert!(c.iter().skip(n).all(|v| *v == lagged.max_speed));
    }
}
