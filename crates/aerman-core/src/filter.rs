//! First-order discrete filters of the controller's reference (the rate of
//! `F̂_dis`, `Φ̈_d`, the `v̇_b` of the feed-forward): a low-pass and a
//! filtered difference built on it.

use crate::Real;
use nalgebra::SMatrix;

/// What a filtered value must support: a fixed array of [`Real`] (a
/// scalar, a vector, a matrix), filtered entry by entry by one kernel
/// whatever its shape.
pub trait Signal: Copy {
    /// The entries.
    fn reals(&self) -> &[Real];
    /// The entries, writable.
    fn reals_mut(&mut self) -> &mut [Real];
}

impl Signal for Real {
    fn reals(&self) -> &[Real] {
        core::slice::from_ref(self)
    }
    fn reals_mut(&mut self) -> &mut [Real] {
        core::slice::from_mut(self)
    }
}

impl<const R: usize, const C: usize> Signal for SMatrix<Real, R, C> {
    fn reals(&self) -> &[Real] {
        self.as_slice()
    }
    fn reals_mut(&mut self) -> &mut [Real] {
        self.as_mut_slice()
    }
}

/// `y ← y + (x − y)·gain`, entry by entry.
#[inline(always)]
fn low_pass(y: &mut [Real], x: &[Real], gain: Real) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += (xi - *yi) * gain;
    }
}

/// `d ← (d − prev)/dt`, entry by entry.
#[inline(always)]
fn difference(d: &mut [Real], prev: &[Real], dt: Real) {
    for (di, pi) in d.iter_mut().zip(prev) {
        *di = (*di - pi) / dt;
    }
}

/// First-order discrete low-pass `y ← y + (x − y)·dt/(τ + dt)` (backward
/// Euler of `τ ẏ = x − y`). `τ = 0` passes the input through. Built
/// uninitialised ([`LowPass::new`]: the first input is taken as it is) or
/// at a value ([`LowPass::starting_at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass<T> {
    /// `dt/(τ + dt)`; 1 for `τ = 0`.
    gain: Real,
    /// The output; `None` until the first input.
    y: Option<T>,
}

impl<T: Signal> LowPass<T> {
    /// Time constant `tau` (s, ≥ 0) at step `dt` (s, > 0), uninitialised.
    pub fn new(tau: Real, dt: Real) -> Self {
        let gain = if tau > 0.0 { dt / (tau + dt) } else { 1.0 };
        Self { gain, y: None }
    }

    /// As [`LowPass::new`], with the output starting at `y0`.
    pub fn starting_at(tau: Real, dt: Real, y0: T) -> Self {
        Self {
            y: Some(y0),
            ..Self::new(tau, dt)
        }
    }

    /// Filter one input; returns the new output.
    pub fn update(&mut self, x: T) -> T {
        let y = match self.y {
            Some(mut y) if self.gain != 1.0 => {
                low_pass(y.reals_mut(), x.reals(), self.gain);
                y
            }
            _ => x,
        };
        self.y = Some(y);
        y
    }

    /// The output, `None` while uninitialised.
    pub fn value(&self) -> Option<T> {
        self.y
    }

    /// Back to the state [`LowPass::new`] or [`LowPass::starting_at`] left:
    /// uninitialised, or at `y0`.
    pub fn reset(&mut self, y0: Option<T>) {
        self.y = y0;
    }
}

/// A derivative by filtered differences: `(x_k − x_{k−1})/dt` through a
/// [`LowPass`] whose output starts at `zero` (the first step has no
/// difference and leaves it there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredRate<T> {
    dt: Real,
    zero: T,
    prev: Option<T>,
    rate: LowPass<T>,
}

impl<T: Signal> FilteredRate<T> {
    /// Time constant `tau` (s, ≥ 0) at step `dt` (s, > 0); `zero` is the
    /// rate before the second input.
    pub fn new(tau: Real, dt: Real, zero: T) -> Self {
        Self {
            dt,
            zero,
            prev: None,
            rate: LowPass::starting_at(tau, dt, zero),
        }
    }

    /// Take `x_k`; returns the filtered rate.
    pub fn update(&mut self, x: T) -> T {
        let rate = match self.prev {
            Some(prev) => {
                let mut d = x;
                difference(d.reals_mut(), prev.reals(), self.dt);
                self.rate.update(d)
            }
            None => self.rate.value().unwrap_or(self.zero),
        };
        self.prev = Some(x);
        rate
    }

    /// Forget the inputs: the rate is `zero` again.
    pub fn reset(&mut self) {
        self.prev = None;
        self.rate.reset(Some(self.zero));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_pass_steps_toward_the_input() {
        let mut f = LowPass::new(0.09, 0.01);
        assert_eq!(f.value(), None);
        assert_eq!(f.update(2.0), 2.0);
        // gain 0.01/0.1 = 0.1: 2 + (12 − 2)·0.1 = 3 (to round-off).
        assert!((f.update(12.0) - 3.0).abs() < 1e-12);
        let mut through = LowPass::starting_at(0.0, 0.01, 5.0);
        assert_eq!(through.update(-1.25), -1.25);
    }

    #[test]
    fn filtered_rate_of_a_ramp() {
        let mut r = FilteredRate::new(0.0, 0.5, 0.0);
        assert_eq!(r.update(1.0), 0.0);
        assert_eq!(r.update(2.0), 2.0);
        r.reset();
        assert_eq!(r.update(7.0), 0.0);
    }
}
