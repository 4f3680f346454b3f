//! The controller's side of the rotor model ([`crate::rotor`]): the lead
//! on the allocated speeds, the lag model run on what is sent, and the
//! history of the predicted delivered speeds the estimator is fed from
//! (`docs/derivations.md#lag`, `docs/derivations.md#lead`).

use super::MAX_DELAY_STEPS;
use crate::allocation::MAX_ROTORS;
use crate::model::RotorParams;
use crate::rotor::{RotorLag, RotorLead};
use crate::Real;

/// Lead, lag model and the past predicted delivered speeds, rad/s.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RotorCommands {
    lag: RotorLag,
    lead: RotorLead,
    /// Predicted delivered speeds of the last step (the hover speeds
    /// before the first, as a plant starting in hover).
    delivered: [Real; MAX_ROTORS],
    /// Past predicted delivered speeds, newest at `head`; `len` valid.
    history: [[Real; MAX_ROTORS]; MAX_DELAY_STEPS + 1],
    head: usize,
    len: usize,
}

impl RotorCommands {
    /// For `rotors` at a step of `dt` s, the lead `tau_lead` s (0 = off),
    /// starting at the speeds `hover`.
    pub(crate) fn new(
        rotors: &RotorParams,
        dt: Real,
        tau_lead: Real,
        hover: [Real; MAX_ROTORS],
    ) -> Self {
        Self {
            lag: RotorLag::new(rotors, dt),
            lead: RotorLead::new(rotors, dt, tau_lead),
            delivered: hover,
            history: [[0.0; MAX_ROTORS]; MAX_DELAY_STEPS + 1],
            head: 0,
            len: 0,
        }
    }

    /// Forget the history; the rotors start again at `hover`.
    pub(crate) fn reset(&mut self, hover: [Real; MAX_ROTORS]) {
        self.len = 0;
        self.delivered = hover;
    }

    /// The predicted speeds delivered `back` steps before the latest step
    /// (the ones a measurement that late saw), or the oldest kept if the
    /// history is shorter; `None` before the first step.
    pub(crate) fn delivered_at(&self, back: usize) -> Option<[Real; MAX_ROTORS]> {
        if self.len == 0 {
            return None;
        }
        let back = back.min(self.len - 1);
        let idx = wrap_history(self.head + MAX_DELAY_STEPS + 1 - back);
        self.history.get(idx).copied()
    }

    /// The command for the allocated speeds `desired`: the lead on the
    /// model's own prediction (never a measured speed).
    pub(crate) fn lead(&self, desired: &[Real; MAX_ROTORS]) -> [Real; MAX_ROTORS] {
        self.lead.command(&self.delivered, desired)
    }

    /// Pass what is sent through the rotor model and keep the delivered
    /// speeds it predicts (returned).
    pub(crate) fn remember(&mut self, command: &[Real; MAX_ROTORS]) -> [Real; MAX_ROTORS] {
        let speeds = self.lag.step(&self.delivered, command);
        self.delivered = speeds;
        self.head = wrap_history(self.head + 1);
        if let Some(slot) = self.history.get_mut(self.head) {
            *slot = speeds;
        }
        self.len = (self.len + 1).min(MAX_DELAY_STEPS + 1);
        speeds
    }
}

/// `i mod (MAX_DELAY_STEPS + 1)` for `i < 2 (MAX_DELAY_STEPS + 1)` (a
/// history index plus at most one length): one compare, not a division.
fn wrap_history(i: usize) -> usize {
    if i > MAX_DELAY_STEPS {
        i - (MAX_DELAY_STEPS + 1)
    } else {
        i
    }
}
