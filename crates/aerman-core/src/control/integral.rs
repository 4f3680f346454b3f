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
//!
//! Roll and pitch (`ControllerConfig::tilt_integral`, on by default when
//! the model's rotors lag): `ȧ_i = −k_I,i e_i` on the attitude error
//! `e_φ`, `e_θ` of eq30 with `k_I,i = integral_gain · k_p,i k_d,i` of the
//! attitude rows, added to `ν2` (rad/s²), clamped to `±integral_limit`,
//! frozen while the axis is saturated in the direction it would push. A
//! static torque error (the arm's gravity torque compensated through
//! rotors whose thrust coefficient is off) then vanishes inside the
//! attitude loop instead of tilting the vehicle until the position
//! integral pulls it back (`docs/derivations.md#tilt-integral`).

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
    /// `k_I,i dt` of `x, y, z, ψ, φ, θ` (roll and pitch zero without the
    /// tilt integral).
    gain_dt: [Real; 6],
    /// `integral_limit`.
    limit: Real,
    /// Enabled: some gain and the limit positive.
    on: bool,
    /// `a_i`: m/s² (`x, y, z`), rad/s² (`ψ, φ, θ`).
    state: [Real; 6],
}

/// The tilt integral's gain relative to `integral_gain`: roll and pitch get
/// `k_I = TILT_INTEGRAL_SCALE · integral_gain · k_p k_d` of their attitude
/// rows (`docs/derivations.md#tilt-integral`: 0.4 at the default 0.2, the
/// fastest round multiple that keeps the whole tilt loop of the 50 ms
/// design ≥ 45°).
pub const TILT_INTEGRAL_SCALE: Real = 2.0;

/// `integral_gain · k_p k_d dt` of K's row `r` with the position column `p`
/// and the velocity column `v`; 0 without a positive PD pair.
fn relative_gain(k: &GainMatrix, (r, p, v): (usize, usize, usize), ratio: Real, dt: Real) -> Real {
    let (kp, kd) = (
        -k.get((r, p)).copied().unwrap_or(0.0),
        -k.get((r, v)).copied().unwrap_or(0.0),
    );
    if kp > 0.0 && kd > 0.0 {
        ratio * kp * kd * dt
    } else {
        0.0
    }
}

impl Integral {
    /// For the gain `K`, the relative gain and limit of
    /// `ControllerConfig::integral_gain`/`integral_limit`, the step `dt`
    /// and the roll and pitch rows' relative gain
    /// `ControllerConfig::tilt_integral_ratio` (0 = no tilt integral).
    pub fn new(k: &GainMatrix, ratio: Real, limit: Real, dt: Real, tilt_ratio: Real) -> Self {
        // (row, position column, velocity column) of x, y, z, ψ.
        let cols = [(0, 0, 3), (1, 1, 4), (2, 2, 5), (5, 8, 11)];
        let mut gain_dt = [0.0; 6];
        for (g, c) in gain_dt.iter_mut().zip(cols) {
            *g = relative_gain(k, c, ratio, dt);
        }
        // Roll and pitch: the attitude rows.
        if tilt_ratio > 0.0 {
            for (g, c) in gain_dt.iter_mut().skip(4).zip([(3, 6, 9), (4, 7, 10)]) {
                *g = relative_gain(k, c, tilt_ratio, dt);
            }
        }
        Self {
            gain_dt,
            limit,
            on: limit > 0.0 && gain_dt.iter().any(|g| *g > 0.0),
            state: [0.0; 6],
        }
    }

    /// True when the tilt integral acts.
    #[cfg(test)]
    fn tilt_on(&self) -> bool {
        self.on && self.gain_dt.iter().skip(4).any(|g| *g > 0.0)
    }

    /// `(a_φ, a_θ)`, rad/s², added to `ν2` (zero without the tilt integral).
    pub fn tilt(&self) -> [Real; 2] {
        let [.., roll, pitch] = self.state;
        [roll, pitch]
    }

    /// True when the integral acts.
    pub fn on(&self) -> bool {
        self.on
    }

    /// `a` of `x, y, z` (m/s², NED) and of `ψ` (rad/s²).
    pub fn contribution(&self) -> (Vec3, Real) {
        let [x, y, z, yaw, ..] = self.state;
        (Vec3::new(x, y, z), yaw)
    }

    /// The state `(a_x, a_y, a_z, a_ψ)`.
    pub fn state(&self) -> [Real; 4] {
        let [x, y, z, yaw, ..] = self.state;
        [x, y, z, yaw]
    }

    /// Forget the state.
    pub fn reset(&mut self) {
        self.state = [0.0; 6];
    }

    /// Integrate one step of the errors `e_p` (m, NED), `e_ψ` and
    /// `e_tilt = (e_φ, e_θ)` (rad) unless the step's limits say otherwise
    /// (module docs; roll and pitch freeze while that axis is saturated in
    /// the direction the step would push: `saturation.roll_pitch_b`,
    /// demanded − delivered, N m, Σ_B).
    pub fn update(&mut self, e_p: &Vec3, e_yaw: Real, e_tilt: [Real; 2], lim: &StepLimits) {
        if !self.on {
            return;
        }
        let [e_roll, e_pitch] = e_tilt;
        let e = [e_p.x, e_p.y, e_p.z, e_yaw, e_roll, e_pitch];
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
                3 => sat.yaw * da > 0.0,
                _ => sat.roll_pitch_b.get(i - 4).is_some_and(|s| s * da > 0.0),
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
        let mut it = Integral::new(&pd_gains(), 0.2, 5.0, dt, 0.0);
        assert!(it.on());
        for _ in 0..10 {
            it.update(&Vec3::new(0.01, -0.02, 0.03), 0.1, [0.0; 2], &free());
        }
        let want = |kp: Real, kd: Real, e: Real| -0.2 * kp * kd * e * dt * 10.0;
        let s = it.state();
        assert!((s[0] - want(20.0, 5.0, 0.01)).abs() < crate::tol::scaled(1e-15));
        assert!((s[2] - want(20.0, 5.0, 0.03)).abs() < crate::tol::scaled(1e-15));
        assert!((s[3] - want(300.0, 30.0, 0.1)).abs() < crate::tol::scaled(1e-14));
        for _ in 0..100_000 {
            it.update(&Vec3::new(1.0, 1.0, 1.0), 1.0, [0.0; 2], &free());
        }
        assert_eq!(it.state(), [-5.0; 4]);
        assert!(!Integral::new(&pd_gains(), 0.0, 0.5, dt, 0.0).on());
        assert!(!Integral::new(&pd_gains(), 0.2, 0.0, dt, TILT_INTEGRAL_SCALE * 0.2).on());
    }

    /// The tilt integral: roll and pitch integrate `−k_I e` with
    /// `k_I = TILT_INTEGRAL_SCALE · ratio · k_p k_d` of the attitude rows
    /// (to round-off), clamp at the limit, and stay at zero without the
    /// option; the position and yaw axes are the same either way.
    #[test]
    fn tilt_integrates_and_clamps() {
        let dt = 1e-3;
        let mut off = Integral::new(&pd_gains(), 0.2, 5.0, dt, 0.0);
        let mut on = Integral::new(&pd_gains(), 0.2, 5.0, dt, TILT_INTEGRAL_SCALE * 0.2);
        assert!(!off.tilt_on() && on.tilt_on());
        for _ in 0..10 {
            for it in [&mut off, &mut on] {
                it.update(&Vec3::new(0.01, -0.02, 0.03), 0.1, [0.0; 2], &free());
                it.update(&Vec3::zeros(), 0.0, [0.02, -0.01], &free());
            }
        }
        assert_eq!(off.tilt(), [0.0; 2]);
        assert_eq!(off.state(), on.state());
        let want = |e: Real| -TILT_INTEGRAL_SCALE * 0.2 * 300.0 * 30.0 * e * dt * 10.0;
        let [a, b] = on.tilt();
        assert!((a - want(0.02)).abs() < crate::tol::scaled(1e-14), "{a}");
        assert!((b - want(-0.01)).abs() < crate::tol::scaled(1e-14), "{b}");
        for _ in 0..100_000 {
            on.update(&Vec3::zeros(), 0.0, [1.0, -1.0], &free());
        }
        assert_eq!(on.tilt(), [-5.0, 5.0]);
        on.reset();
        assert_eq!(on.tilt(), [0.0; 2]);
    }

    /// A saturated roll (pitch) freezes that axis in the direction that
    /// would ask for more of the torque not delivered, and only that axis.
    #[test]
    fn tilt_freezes_only_into_a_saturation() {
        let mut it = Integral::new(&pd_gains(), 0.2, 1.0, 1e-3, TILT_INTEGRAL_SCALE * 0.2);
        // Roll short by a positive torque (demanded − delivered > 0): a
        // negative error makes a_φ grow positive: frozen; pitch free.
        let sat = StepLimits {
            saturation: Saturation {
                roll_pitch_b: [0.5, 0.0],
                ..Saturation::default()
            },
            ..free()
        };
        it.update(&Vec3::zeros(), 0.0, [-0.1, -0.1], &sat);
        let [a, b] = it.tilt();
        assert_eq!(a, 0.0);
        assert!(b > 0.0);
        // ... but back out of it, roll integrates.
        it.update(&Vec3::zeros(), 0.0, [0.1, 0.0], &sat);
        assert!(it.tilt()[0] < 0.0);
    }

    /// Each limit freezes only the axes it concerns, in the direction that
    /// pushes further into it.
    #[test]
    fn conditional_integration() {
        let mut it = Integral::new(&pd_gains(), 0.2, 1.0, 1e-3, 0.0);
        // Vehicle above the set point (e_z < 0): a_z grows positive (more
        // downward acceleration, less thrust): frozen by the thrust floor.
        let mut lim = free();
        lim.status = ControlStatus(ControlStatus::THRUST_FLOOR);
        it.update(&Vec3::new(0.0, 0.0, -0.1), 0.0, [0.0; 2], &lim);
        assert_eq!(it.state()[2], 0.0);
        // ... but not the other way.
        it.update(&Vec3::new(0.0, 0.0, 0.1), 0.0, [0.0; 2], &lim);
        assert!(it.state()[2] < 0.0);
        it.reset();
        // Thrust saturated high (deficit > 0): more thrust (a_z < 0) frozen.
        let mut lim = free();
        lim.saturation.thrust = 3.0;
        it.update(&Vec3::new(0.0, 0.0, 0.1), 0.0, [0.0; 2], &lim);
        assert_eq!(it.state()[2], 0.0);
        // Tilt limit with f_x > 0: e_x > 0 makes a_x < 0 and f_x larger.
        let mut lim = free();
        lim.status = ControlStatus(ControlStatus::TILT_LIMITED);
        lim.f.x = 10.0;
        it.update(&Vec3::new(0.1, 0.1, 0.0), 0.0, [0.0; 2], &lim);
        let s = it.state();
        assert_eq!(s[0], 0.0);
        assert!(s[1] < 0.0, "y has no horizontal force: free");
        // Yaw saturated with a positive deficit: a_ψ > 0 frozen.
        let mut lim = free();
        lim.saturation.yaw = 0.1;
        it.update(&Vec3::zeros(), -0.1, [0.0; 2], &lim);
        assert_eq!(it.state()[3], 0.0);
        // A bounded position error: no position axis integrates, yaw does.
        it.reset();
        let mut lim = free();
        lim.position_bounded = true;
        it.update(&Vec3::new(0.5, -0.5, 0.5), 0.1, [0.0; 2], &lim);
        let s = it.state();
        assert_eq!(&s[..3], &[0.0; 3]);
        assert!(s[3] < 0.0);
    }
}
