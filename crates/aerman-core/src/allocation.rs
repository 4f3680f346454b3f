//! Hex-rotor allocation (eq22): rotor speeds ↔ thrust and body torque,
//! with rotor limits and a fixed desaturation order.
//!
//! Layout read from eq22 (NOTES.md): rotor i at `(x_i, y_i)` in Σ_B, thrust
//! `f_i = c_T ω_i²` along `−z_B`, yaw torque `s_i c_τ ω_i²`, so
//! `F_t = Σ f_i`, `τx = −Σ y_i f_i`, `τy = Σ x_i f_i`, `τz = Σ s_i c_τ ω_i²`.
//!
//! | rotor | x | y | s |
//! |---|---|---|---|
//! | 1 | 0 | +d | −1 |
//! | 2 | 0 | −d | +1 |
//! | 3 | +√3/2 d | −d/2 | −1 |
//! | 4 | −√3/2 d | +d/2 | +1 |
//! | 5 | +√3/2 d | +d/2 | +1 |
//! | 6 | −√3/2 d | −d/2 | −1 |
//!
//! Desaturation order when the demand cannot be met within
//! `[min_speed², max_speed²]`: roll and pitch torque are kept first (scaled
//! down only if their spread alone exceeds the range), then thrust (shifted
//! to the nearest feasible value), then yaw torque (scaled down last, since a
//! hex-rotor's yaw authority is small).

use crate::math;
use crate::model::RotorParams;
use crate::{Real, Vec3};
use nalgebra::{SMatrix, SVector};

/// Number of rotors.
pub const N_ROTORS: usize = 6;
/// Rotor speeds (rad/s) or squared speeds, eq22 order.
pub type RotorVec = SVector<Real, N_ROTORS>;

const S3: Real = 0.866_025_403_784_438_6; // √3/2
/// `(x_i/d, y_i/d, s_i)` per rotor.
const LAYOUT: [(Real, Real, Real); N_ROTORS] = [
    (0.0, 1.0, -1.0),
    (0.0, -1.0, 1.0),
    (S3, -0.5, -1.0),
    (-S3, 0.5, 1.0),
    (S3, 0.5, 1.0),
    (-S3, -0.5, -1.0),
];

/// A thrust and body-torque pair: `F_t` (N, along −z_B), `τ` (N m, Σ_B).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    pub thrust: Real,
    pub torque_b: Vec3,
}

/// What allocation could not deliver, as demanded − delivered.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Saturation {
    /// Roll and pitch torque not delivered, N m (Σ_B x, y).
    pub roll_pitch_b: [Real; 2],
    /// Thrust not delivered, N.
    pub thrust: Real,
    /// Yaw torque not delivered, N m.
    pub yaw: Real,
    /// Number of rotors at a limit.
    pub rotors_at_limit: u32,
}

impl Saturation {
    /// True when anything demanded was not delivered.
    pub fn any(&self) -> bool {
        self.roll_pitch_b != [0.0, 0.0] || self.thrust != 0.0 || self.yaw != 0.0
    }
}

/// eq22 and its constrained inverse for one rotor set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator {
    /// eq22: `[F_t; τ] = M ω²`.
    mix: SMatrix<Real, 4, N_ROTORS>,
    /// Minimum-norm right inverse `Mᵀ (M Mᵀ)⁻¹` (from a Cholesky solve).
    pinv: SMatrix<Real, N_ROTORS, 4>,
    u_min: Real,
    u_max: Real,
}

impl Allocator {
    /// Build from validated rotor parameters.
    pub fn new(r: &RotorParams) -> Self {
        let d = r.arm_length;
        let mut mix = SMatrix::<Real, 4, N_ROTORS>::zeros();
        for ((x, y, s), mut c) in LAYOUT.iter().zip(mix.column_iter_mut()) {
            c.copy_from(&nalgebra::Vector4::new(
                r.thrust_coeff,
                -y * d * r.thrust_coeff,
                x * d * r.thrust_coeff,
                s * r.torque_coeff,
            ));
        }
        let mmt = mix * mix.transpose();
        // M Mᵀ is diagonal and positive for this layout with positive
        // coefficients (validated by Model::new), so Cholesky succeeds.
        let pinv = match mmt.cholesky() {
            Some(ch) => ch.solve(&mix).transpose(),
            None => SMatrix::zeros(),
        };
        Self {
            mix,
            pinv,
            u_min: r.min_speed * r.min_speed,
            u_max: r.max_speed * r.max_speed,
        }
    }

    /// eq22: the wrench of the given rotor speeds (rad/s).
    pub fn wrench(&self, speeds: &RotorVec) -> Wrench {
        let u = speeds.component_mul(speeds);
        let w = self.mix * u;
        Wrench {
            thrust: w.x,
            torque_b: Vec3::new(w.y, w.z, w.w),
        }
    }

    /// Largest thrust the rotors can give, N.
    pub fn max_thrust(&self) -> Real {
        self.mix.row(0).sum() * self.u_max
    }

    /// Rotor speeds (rad/s) for a demanded wrench within the rotor limits,
    /// with the documented priorities, and what was not delivered.
    /// Non-finite demands give all rotors at `min_speed` and full deficits.
    pub fn allocate(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let (lo, hi) = (self.u_min, self.u_max);
        let finite = demand.thrust.is_finite() && demand.torque_b.iter().all(|v| v.is_finite());
        if !finite {
            let u = RotorVec::repeat(lo);
            return (u.map(math::sqrt), self.deficit(demand, &u));
        }
        let col = |k: usize| self.pinv.column(k).into_owned();
        let mut rp = col(1) * demand.torque_b.x + col(2) * demand.torque_b.y;
        let thrust_dir = col(0);
        // 1. roll/pitch: fit the spread into the range.
        let spread = rp.max() - rp.min();
        if spread > hi - lo {
            rp *= (hi - lo) / spread;
        }
        // 2. thrust: uniform offset, nearest feasible to the demand. The
        // thrust column of the right inverse is uniform for this layout.
        let per_rotor = thrust_dir.mean() * demand.thrust;
        let c = per_rotor.clamp(lo - rp.min(), hi - rp.max());
        let mut u = rp.add_scalar(c);
        // 3. yaw: largest fraction that fits.
        let yaw = col(3) * demand.torque_b.z;
        let mut alpha: Real = 1.0;
        for (ui, yi) in u.iter().zip(yaw.iter()) {
            if *yi > 0.0 {
                alpha = alpha.min(((hi - ui) / yi).max(0.0));
            } else if *yi < 0.0 {
                alpha = alpha.min(((lo - ui) / yi).max(0.0));
            }
        }
        u += yaw * alpha;
        // Round-off guard: keep strictly inside the limits.
        u = u.map(|v| v.clamp(lo, hi));
        (u.map(math::sqrt), self.deficit(demand, &u))
    }

    fn deficit(&self, demand: &Wrench, u: &RotorVec) -> Saturation {
        let got = self.mix * u;
        let tol = 1e-9 * (1.0 + demand.thrust.abs());
        let clean = |x: Real| if x.abs() <= tol { 0.0 } else { x };
        let at_limit = u
            .iter()
            .filter(|v| **v <= self.u_min * (1.0 + 1e-12) || **v >= self.u_max * (1.0 - 1e-12))
            .count();
        Saturation {
            roll_pitch_b: [
                clean(demand.torque_b.x - got.y),
                clean(demand.torque_b.y - got.z),
            ],
            thrust: clean(demand.thrust - got.x),
            yaw: clean(demand.torque_b.z - got.w),
            rotors_at_limit: at_limit as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::paper;

    #[test]
    fn reproduces_feasible_wrench() {
        let a = Allocator::new(paper().rotors());
        let demand = Wrench {
            thrust: 49.05,
            torque_b: Vec3::new(0.8, -1.2, 0.15),
        };
        let (w, sat) = a.allocate(&demand);
        let got = a.wrench(&w);
        assert!((got.thrust - demand.thrust).abs() < 1e-9);
        assert!((got.torque_b - demand.torque_b).norm() < 1e-9);
        assert!(!sat.any());
    }

    #[test]
    fn yaw_gives_way_first() {
        let m = paper();
        let a = Allocator::new(m.rotors());
        let demand = Wrench {
            thrust: 49.05,
            torque_b: Vec3::new(1.0, 0.5, 5.0),
        };
        let (w, sat) = a.allocate(&demand);
        let got = a.wrench(&w);
        assert!((got.torque_b.x - 1.0).abs() < 1e-9);
        assert!((got.torque_b.y - 0.5).abs() < 1e-9);
        assert!((got.thrust - 49.05).abs() < 1e-9);
        assert!(sat.yaw > 0.0 && got.torque_b.z > 0.0);
        for v in w.iter() {
            assert!(*v >= m.rotors().min_speed - 1e-9 && *v <= m.rotors().max_speed + 1e-9);
        }
    }
}
