//! The attitude reference: the desired roll and pitch that tilt the thrust
//! onto the force demand of eq24 (solved as in `docs/derivations.md#eq27`,
//! not eq27 as printed), its rate fed forward analytically and its
//! acceleration by a filtered difference (`docs/derivations.md#feedforward`).
//!
//! The rate of `Φ_d = Φ_d(f, ψ_d)` follows `ḟ = dF̂/dt − m_s ν̇1` with
//! `ν̇1 = K₁ ẋ` (`p⃛_d = 0`), where `ẋ = (e_v, v̇ − p̈_d, Φ̇ − Φ̇_d, ν2 − Φ̈_d)`
//! takes the previous step's reference and `ν2`, and `v̇` is the estimator's
//! acceleration through a low-pass: `v̇` of O responds at once to the torque
//! (through `ω̇ × r_oc`), so an unfiltered feed-forward would close a one-step
//! loop through the attitude reference.

use super::{GainMatrix, Setpoint};
use crate::filter::{FilteredRate, LowPass};
use crate::{math, Real, Vec3};
use nalgebra::SVector;

/// eq24 solved for thrust and attitude: `F_t R(φ_d, θ_d, ψ_d) e3 = f`
/// (`f` in NED, N; `docs/derivations.md#eq27`). Returns
/// `(F_t in N, φ_d, θ_d in rad, asin clamped)`; `f` must have `f_z > 0`.
pub fn thrust_attitude(f: &Vec3, yaw_d: Real) -> (Real, Real, Real, bool) {
    thrust_attitude_sc(f, math::sin_cos(yaw_d))
}

/// [`thrust_attitude`] with `(sin ψ_d, cos ψ_d)` given.
pub(crate) fn thrust_attitude_sc(f: &Vec3, (sp, cp): (Real, Real)) -> (Real, Real, Real, bool) {
    let ft = f.norm();
    let b = f / ft;
    let s = b.x * sp - b.y * cp;
    let clamped = !(-1.0..=1.0).contains(&s);
    let phi = math::asin(math::clamp(s, -1.0, 1.0));
    let theta = math::atan2(b.x * cp + b.y * sp, b.z);
    (ft, phi, theta, clamped)
}

/// Time derivative of `(φ_d, θ_d)` of [`thrust_attitude`] along `ḟ`, `ψ̇_d`
/// (rad/s; `docs/derivations.md#feedforward`).
pub(crate) fn thrust_attitude_rate(
    f: &Vec3,
    f_dot: &Vec3,
    (sp, cp): (Real, Real),
    yaw_rate: Real,
) -> (Real, Real) {
    let ft = f.norm();
    let b = f / ft;
    let b_dot = (f_dot - b * b.dot(f_dot)) / ft;
    let s = b.x * sp - b.y * cp;
    let s_dot = b_dot.x * sp - b_dot.y * cp + (b.x * cp + b.y * sp) * yaw_rate;
    let c = math::sqrt((1.0 - s * s).max(1e-12));
    let u = b.x * cp + b.y * sp;
    let u_dot = b_dot.x * cp + b_dot.y * sp + (-b.x * sp + b.y * cp) * yaw_rate;
    let w = b.z;
    let w_dot = b_dot.z;
    let den = (u * u + w * w).max(1e-12);
    (s_dot / c, (w * u_dot - u * w_dot) / den)
}

/// The desired attitude of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Desired {
    /// `Φ_d`, rad.
    pub euler: Vec3,
    /// `Φ̇_d`, rad/s.
    pub rate: Vec3,
    /// `Φ̈_d`, rad/s².
    pub accel: Vec3,
}

/// What one step of the reference needs besides the set point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ReferenceInput {
    /// The force demand of eq24 after the floor and the tilt limit, N, NED.
    pub f: Vec3,
    /// The tilt limit acted: the demand's rate is then not fed forward.
    pub tilt_limited: bool,
    /// `F̂` used in eq24, N, NED.
    pub f_hat: Vec3,
    /// The estimator's `v̇_b`, m/s², NED.
    pub v_dot_n: Vec3,
    /// `e_v`, m/s, NED.
    pub e_v: Vec3,
    /// `Φ̇ − Φ̇_d` with the previous `Φ̇_d`, rad/s.
    pub e_rate_prev: Vec3,
}

/// `Φ_d`, `Φ̇_d`, `Φ̈_d` from step to step, in fixed memory.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AttitudeReference {
    mass: Real,
    /// The estimator's `v̇_b` for the feed-forward.
    v_dot: LowPass<Vec3>,
    /// `dF̂/dt`.
    f_hat_rate: FilteredRate<Vec3>,
    /// `Φ̈_d` (roll, pitch; yaw's is the set point's).
    accel: FilteredRate<Vec3>,
    /// The previous step's reference.
    last: Option<Desired>,
    /// The previous step's `ν2`, rad/s².
    nu2_prev: Vec3,
    /// The yaw set point (rad) whose `(sin, cos)` is `yaw_sc`: recomputed
    /// only when the set point changes (bitwise), which it rarely does.
    yaw: Real,
    yaw_sc: (Real, Real),
}

impl AttitudeReference {
    /// System mass `mass` (kg), step `dt` (s), the time constants of the
    /// filtered differences and of the `v̇_b` low-pass (s).
    pub fn new(mass: Real, dt: Real, derivative_tau: Real, accel_tau: Real) -> Self {
        Self {
            mass,
            v_dot: LowPass::new(accel_tau, dt),
            f_hat_rate: FilteredRate::new(derivative_tau, dt, Vec3::zeros()),
            accel: FilteredRate::new(derivative_tau, dt, Vec3::zeros()),
            last: None,
            nu2_prev: Vec3::zeros(),
            yaw: 0.0,
            yaw_sc: math::sin_cos(0.0),
        }
    }

    /// A new system mass `m_s` (kg): a payload (`Controller::set_payload`).
    pub fn set_mass(&mut self, mass: Real) {
        self.mass = mass;
    }

    /// Forget the past steps.
    pub fn reset(&mut self) {
        self.v_dot.reset(None);
        self.f_hat_rate.reset();
        self.accel.reset();
        self.last = None;
        self.nu2_prev = Vec3::zeros();
    }

    /// The previous step's reference; before the first step, level at the
    /// set point's yaw, at rest.
    pub fn previous(&self, yaw: Real) -> Desired {
        self.last.unwrap_or(Desired {
            euler: Vec3::new(0.0, 0.0, yaw),
            ..Desired::default()
        })
    }

    /// One step: the thrust (N) and `Φ_d`, `Φ̇_d`, `Φ̈_d` for the demand
    /// `inp.f`, and whether `asin` was clamped.
    pub fn update(
        &mut self,
        k: &GainMatrix,
        sp: &Setpoint,
        inp: &ReferenceInput,
    ) -> (Real, Desired, bool) {
        let prev = self.previous(sp.yaw);
        if sp.yaw.to_bits() != self.yaw.to_bits() {
            self.yaw = sp.yaw;
            self.yaw_sc = math::sin_cos(sp.yaw);
        }
        let yaw_sc = self.yaw_sc;
        let (thrust, phi_d, theta_d, clamped) = thrust_attitude_sc(&inp.f, yaw_sc);
        let euler = Vec3::new(phi_d, theta_d, sp.yaw);
        // Desired-attitude rate: ḟ = dF̂/dt − m_s ν̇1, ν̇1 = K₁ ẋ (+ p⃛_d = 0).
        let v_dot = self.v_dot.update(inp.v_dot_n);
        let e_vdot = v_dot - sp.accel_n;
        let e_acc = self.nu2_prev - prev.accel;
        let mut xdot = SVector::<Real, 12>::zeros();
        xdot.fixed_rows_mut::<3>(0).copy_from(&inp.e_v);
        xdot.fixed_rows_mut::<3>(3).copy_from(&e_vdot);
        xdot.fixed_rows_mut::<3>(6).copy_from(&inp.e_rate_prev);
        xdot.fixed_rows_mut::<3>(9).copy_from(&e_acc);
        let nu1_dot = super::position::k1_times(k, &xdot);
        let f_hat_rate = self.f_hat_rate.update(inp.f_hat);
        let f_dot = if inp.tilt_limited {
            Vec3::zeros()
        } else {
            f_hat_rate - nu1_dot * self.mass
        };
        let (phi_rate, theta_rate) = thrust_attitude_rate(&inp.f, &f_dot, yaw_sc, sp.yaw_rate);
        let rate = Vec3::new(phi_rate, theta_rate, sp.yaw_rate);
        let mut accel = self.accel.update(rate);
        accel.z = sp.yaw_accel;
        (thrust, Desired { euler, rate, accel }, clamped)
    }

    /// Close the step: keep its reference and the attitude loop's `ν2`.
    pub fn finish(&mut self, desired: Desired, nu2: Vec3) {
        self.last = Some(desired);
        self.nu2_prev = nu2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::EulerTrig;

    #[test]
    fn eq24_identity() {
        let f = Vec3::new(3.0, -7.0, 45.0);
        for yaw in [-2.5, 0.0, 0.4, 3.0] {
            let (ft, phi, theta, clamped) = thrust_attitude(&f, yaw);
            assert!(!clamped);
            let r = EulerTrig::new(&Vec3::new(phi, theta, yaw)).rotation();
            assert!((r * Vec3::new(0.0, 0.0, ft) - f).norm() < crate::tol::scaled(1e-12));
        }
    }

    #[test]
    #[cfg_attr(
        feature = "f32",
        ignore = "central differences with an f64 step: no significant digits in f32"
    )]
    fn attitude_rate_matches_finite_difference() {
        let f = Vec3::new(3.0, -7.0, 45.0);
        let fd = Vec3::new(10.0, 4.0, -3.0);
        let (yaw, yr, h) = (0.7, 0.3, 1e-6);
        let (_, p1, t1, _) = thrust_attitude(&(f + fd * h), yaw + yr * h);
        let (_, p0, t0, _) = thrust_attitude(&(f - fd * h), yaw - yr * h);
        let (pr, tr) = thrust_attitude_rate(&f, &fd, math::sin_cos(yaw), yr);
        assert!(((p1 - p0) / (2.0 * h) - pr).abs() < 1e-7);
        assert!(((t1 - t0) / (2.0 * h) - tr).abs() < 1e-7);
    }
}
