//! The position loop: eq32's rows for `ν1 = K₁ x + p̈_d` (NED, m/s²) with
//! the position error bounded, and eq24's force demand
//! `f = m_s g e3 + F̂ − m_s ν1` (NED, N) with a thrust floor and a tilt limit.

use super::{ControlStatus, GainMatrix};
use crate::{math, Real, Vec3};
use nalgebra::SVector;

/// The force demand of eq24 after its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ForceDemand {
    /// `f`, N, NED.
    pub f: Vec3,
    /// The tilt limit acted on `f`.
    pub tilt_limited: bool,
    /// `THRUST_FLOOR` and `TILT_LIMITED` as they apply.
    pub status: ControlStatus,
}

/// Mass, gravity and the limits of the outer loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PositionLoop {
    /// `m_s`, kg.
    mass: Real,
    /// `g`, m/s².
    gravity: Real,
    /// `tan(max_tilt)`, once.
    tan_max_tilt: Real,
    /// Largest `‖e_p‖` fed to `K`, m.
    max_position_error: Real,
}

impl PositionLoop {
    /// For a system of mass `mass` (kg) under `gravity` (m/s²), a tilt
    /// limit `max_tilt` (rad) and a bound on the position error (m).
    pub fn new(mass: Real, gravity: Real, max_tilt: Real, max_position_error: Real) -> Self {
        Self {
            mass,
            gravity,
            tan_max_tilt: {
                let (s, c) = math::sin_cos(max_tilt);
                s / c
            },
            max_position_error,
        }
    }

    /// A new system mass `m_s` (kg): a payload (`Controller::set_payload`).
    pub fn set_mass(&mut self, mass: Real) {
        self.mass = mass;
    }

    /// `(e_p, e_v)` of eq30, NED, m and m/s, `e_p` scaled down to
    /// `max_position_error` (`ControllerConfig::max_position_error`), and
    /// whether it was.
    pub fn errors(&self, p_n: &Vec3, v_n: &Vec3, p_d: &Vec3, v_d: &Vec3) -> (Vec3, Vec3, bool) {
        let mut e_p = p_n - p_d;
        let e_norm = e_p.norm();
        let bounded = e_norm > self.max_position_error;
        if bounded {
            e_p *= self.max_position_error / e_norm;
        }
        (e_p, v_n - v_d, bounded)
    }

    /// eq24 with `f_z` raised to `0.1 m_s g` at least and the horizontal
    /// part scaled down to `f_z tan(max_tilt)`.
    pub fn force(&self, f_hat: &Vec3, nu1: &Vec3) -> ForceDemand {
        let (ms, g) = (self.mass, self.gravity);
        let mut status = ControlStatus::default();
        let mut f = Vec3::new(0.0, 0.0, ms * g) + f_hat - nu1 * ms;
        let f_floor = 0.1 * ms * g;
        if f.z < f_floor {
            f.z = f_floor;
            status.set(ControlStatus::THRUST_FLOOR);
        }
        let horiz = math::sqrt(f.x * f.x + f.y * f.y);
        let max_h = f.z * self.tan_max_tilt;
        let tilt_limited = horiz > max_h;
        if tilt_limited {
            let s = max_h / horiz;
            f.x *= s;
            f.y *= s;
            status.set(ControlStatus::TILT_LIMITED);
        }
        ForceDemand {
            f,
            tilt_limited,
            status,
        }
    }
}

/// eq32's translational rows: `ν1 = K₁ x + p̈_d`, m/s², NED.
pub(crate) fn nu1(k: &GainMatrix, x: &SVector<Real, 12>, accel_d: &Vec3) -> Vec3 {
    k1_times(k, x) + accel_d
}

/// `K₁ x` (the translational rows of the gains; also `ν̇1 = K₁ ẋ` of the
/// attitude reference), out of line in a size build (`aerman_size`,
/// firmware: one copy linked); else inlined.
#[cfg_attr(aerman_size, inline(never))]
pub(crate) fn k1_times(k: &GainMatrix, x: &SVector<Real, 12>) -> Vec3 {
    k.fixed_rows::<3>(0) * x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_demand_limits() {
        let pl = PositionLoop::new(5.0, 9.81, 0.5, 1.0);
        // Level hover: the weight, no limit.
        let d = pl.force(&Vec3::zeros(), &Vec3::zeros());
        assert_eq!(d.f, Vec3::new(0.0, 0.0, 5.0 * 9.81));
        assert_eq!(d.status, ControlStatus::default());
        // Free fall demanded: the floor; sideways: the tilt limit.
        let d = pl.force(&Vec3::zeros(), &Vec3::new(3.0, 0.0, 20.0));
        assert!(d.status.has(ControlStatus::THRUST_FLOOR));
        assert!(d.status.has(ControlStatus::TILT_LIMITED));
        assert!((d.f.x.abs() / d.f.z - math::sin_cos(0.5).0 / math::sin_cos(0.5).1).abs() < 1e-12);
        let (e_p, _, bounded) = pl.errors(
            &Vec3::new(10.0, 0.0, 0.0),
            &Vec3::zeros(),
            &Vec3::zeros(),
            &Vec3::zeros(),
        );
        assert!((e_p.norm() - 1.0).abs() < 1e-15);
        assert!(bounded);
    }
}
