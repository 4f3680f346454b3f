//! Integral action with anti-windup (beyond the paper, whose eq32 is a
//! pure state feedback): a static error (thrust coefficient, CoM, payload)
//! leaves a constant acceleration the state feedback only balances with an
//! offset; the integral removes it.
//!
//! Per axis `i` of `(x, y, z, ψ)` the contribution `a_i` (m/s², NED, for
//! `x, y, z`, added to `ν1`; rad/s² for `ψ`, added to `ν2`) integrates
//! `ȧ_i = −k_I,i e_i` with `e = (e_p, e_ψ)` of eq30 and is clamped to
//! `±integral_limit`. The gain is relative to the axis' own PD gains of
//! `K`: `k_I,i = integral_gain · k_p,i k_d,i` with `k_p = −K[i, pos]`,
//! `k_d = −K[i, vel]`. For the double integrator of eq30 the PID loop
//! `s³ + k_d s² + k_p s + k_I` is stable for `integral_gain` < 1 (Routh),
//! whatever the design's bandwidth; an axis without a positive PD pair gets
//! no integral.
//!
//! Conditional integration: an axis stops integrating in a step whose
//! command hit a limit that the integration would push further: the thrust
//! floor or thrust saturation (`z`, by the sign of the deficit), the tilt
//! limit (`x, y`, when the step grows the limited horizontal force), a
//! roll/pitch saturation (`x, y`, when `|a_i|` would grow) and yaw
//! saturation (`ψ`, by the sign of the deficit). While the position error
//! is bounded (`max_position_error`: a far set point, approached at a
//! bounded speed) `x, y, z` do not integrate at all: that error is a
//! transient, not an offset.

use super::{ControlStatus, GainMatrix};
use crate::allocation::Saturation;
use crate::{math, Real, Vec3};

/// What the limits of one step were (for conditional integration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepLimits {
    /// Status bits of the step (`THRUST_FLOOR`, `TILT_LIMITED`).
    pub status: ControlStatus,
    /// The eq24 force demand after its limits, N, NED.
    pub f: Vec3,
    /// What allocation did not deliver (demanded − delivered).
    pub saturation: Saturation,
    /// `e_p` was scaled down to `max_position_error`.
    pub position_bounded: bool,
}

/// The integrator of `(x, y, z, ψ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Integral {
    /// `k_I,i dt` per axis.
    gain_dt: [Real; 4],
    /// `integral_limit`.
    limit: Real,
    /// Enabled: some gain and the limit positive.
    on: bool,
    /// `a_i`: m/s² (`x, y, z`), rad/s² (`ψ`).
    state: [Real; 4],
}

impl Integral {
    /// For the gain `K`, the relative gain and limit of
    /// `ControllerConfig::integral_gain`/`integral_limit` and the step `dt`.
    pub fn new(k: &GainMatrix, ratio: Real, limit: Real, dt: Real) -> Self {
        // (row, position column, velocity column) of x, y, z, ψ.
        let cols = [(0, 0, 3), (1, 1, 4), (2, 2, 5), (5, 8, 11)];
        let mut gain_dt = [0.0; 4];
        for (g, (r, p, v)) in gain_dt.iter_mut().zip(cols) {
            let (kp, kd) = (
                -k.get((r, p)).copied().unwrap_or(0.0),
                -k.get((r, v)).copied().unwrap_or(0.0),
            );
            if kp > 0.0 && kd > 0.0 {
                *g = ratio * kp * kd * dt;
            }
        }
        Self {
            gain_dt,
            limit,
            on: limit > 0.0 && gain_dt.iter().any(|g| *g > 0.0),
            state: [0.0; 4],
        }
    }

    /// True when the integral acts.
    pub fn on(&self) -> bool {
        self.on
    }

    /// `a` of `x, y, z` (m/s², NED) and of `ψ` (rad/s²).
    pub fn contribution(&self) -> (Vec3, Real) {
        let [x, y, z, yaw] = self.state;
        (Vec3::new(x, y, z), yaw)
    }

    /// The state `(a_x, a_y, a_z, a_ψ)`.
    pub fn state(&self) -> [Real; 4] {
        self.state
    }

    /// Forget the state.
    pub fn reset(&mut self) {
        self.state = [0.0; 4];
    }

    /// Integrate one step of the errors `e_p` (m, NED) and `e_ψ` (rad)
    /// unless the step's limits say otherwise (module docs).
    pub fn update(&mut self, e_p: &Vec3, e_yaw: Real, lim: &StepLimits) {
        if !self.on {
            return;
        }
        let e = [e_p.x, e_p.y, e_p.z, e_yaw];
        let sat = &lim.saturation;
        let tilt = lim.status.has(ControlStatus::TILT_LIMITED);
        let floor = lim.status.has(ControlStatus::THRUST_FLOOR);
        let roll_pitch = sat.roll_pitch_b != [0.0, 0.0];
        for (i, ((a, g), ei)) in self
            .state
            .iter_mut()
            .zip(self.gain_dt.iter())
            .zip(e.iter())
            .enumerate()
        {
            let da = -g * ei;
            // The force demand changes by −m_s da (eq24).
            let frozen = match i {
                0..=2 if lim.position_bounded => true,
                0 | 1 => {
                    let fi = if i == 0 { lim.f.x } else { lim.f.y };
                    (tilt && -da * fi > 0.0) || (roll_pitch && math::abs(*a + da) > math::abs(*a))
                }
                2 => (floor && da > 0.0) || (sat.thrust * -da > 0.0),
                _ => sat.yaw * da > 0.0,
            };
            if !frozen {
                *a = math::clamp(*a + da, -self.limit, self.limit);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pd_gains() -> GainMatrix {
        let mut k = GainMatrix::zeros();
        for r in 0..3 {
            k[(r, r)] = -20.0;
            k[(r, r + 3)] = -5.0;
            k[(r + 3, r + 6)] = -300.0;
            k[(r + 3, r + 9)] = -30.0;
        }
        k
    }

    fn free() -> StepLimits {
        StepLimits {
            status: ControlStatus::default(),
            f: Vec3::new(0.0, 0.0, 49.0),
            saturation: Saturation::default(),
            position_bounded: false,
        }
    }

    /// `a` integrates `−k_I e` with `k_I = ratio k_p k_d`, to round-off,
    /// and stops at the limit.
    #[test]
    fn integrates_and_clamps() {
        let dt = 1e-3;
        let mut it = Integral::new(&pd_gains(), 0.2, 5.0, dt);
        assert!(it.on());
        for _ in 0..10 {
            it.update(&Vec3::new(0.01, -0.02, 0.03), 0.1, &free());
        }
        let want = |kp: Real, kd: Real, e: Real| -0.2 * kp * kd * e * dt * 10.0;
        let s = it.state();
        assert!((s[0] - want(20.0, 5.0, 0.01)).abs() < crate::tol::scaled(1e-15));
        assert!((s[2] - want(20.0, 5.0, 0.03)).abs() < crate::tol::scaled(1e-15));
        assert!((s[3] - want(300.0, 30.0, 0.1)).abs() < crate::tol::scaled(1e-14));
        for _ in 0..100_000 {
            it.update(&Vec3::new(1.0, 1.0, 1.0), 1.0, &free());
        }
        assert_eq!(it.state(), [-5.0; 4]);
        assert!(!Integral::new(&pd_gains(), 0.0, 0.5, dt).on());
        assert!(!Integral::new(&pd_gains(), 0.2, 0.0, dt).on());
    }

    /// Each limit freezes only the axes it concerns, in the direction that
    /// pushes further into it.
    #[test]
    fn conditional_integration() {
        let mut it = Integral::new(&pd_gains(), 0.2, 1.0, 1e-3);
        // Vehicle above the set point (e_z < 0): a_z grows positive (more
        // downward acceleration, less thrust): frozen by the thrust floor.
        let mut lim = free();
        lim.status = ControlStatus(ControlStatus::THRUST_FLOOR);
        it.update(&Vec3::new(0.0, 0.0, -0.1), 0.0, &lim);
        assert_eq!(it.state()[2], 0.0);
        // ... but not the other way.
        it.update(&Vec3::new(0.0, 0.0, 0.1), 0.0, &lim);
        assert!(it.state()[2] < 0.0);
        it.reset();
        // Thrust saturated high (deficit > 0): more thrust (a_z < 0) frozen.
        let mut lim = free();
        lim.saturation.thrust = 3.0;
        it.update(&Vec3::new(0.0, 0.0, 0.1), 0.0, &lim);
        assert_eq!(it.state()[2], 0.0);
        // Tilt limit with f_x > 0: e_x > 0 makes a_x < 0 and f_x larger.
        let mut lim = free();
        lim.status = ControlStatus(ControlStatus::TILT_LIMITED);
        lim.f.x = 10.0;
        it.update(&Vec3::new(0.1, 0.1, 0.0), 0.0, &lim);
        let s = it.state();
        assert_eq!(s[0], 0.0);
        assert!(s[1] < 0.0, "y has no horizontal force: free");
        // Yaw saturated with a positive deficit: a_ψ > 0 frozen.
        let mut lim = free();
        lim.saturation.yaw = 0.1;
        it.update(&Vec3::zeros(), -0.1, &lim);
        assert_eq!(it.state()[3], 0.0);
        // A bounded position error: no position axis integrates, yaw does.
        it.reset();
        let mut lim = free();
        lim.position_bounded = true;
        it.update(&Vec3::new(0.5, -0.5, 0.5), 0.1, &lim);
        let s = it.state();
        assert_eq!(&s[..3], &[0.0; 3]);
        assert!(s[3] < 0.0);
    }
}
