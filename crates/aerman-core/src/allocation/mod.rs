//! Hex-rotor allocation (eq22): rotor speeds ↔ thrust and body torque,
//! with rotor limits and a fixed desaturation order.
//!
//! Layout read from eq22 (`docs/derivations.md#eq22`): rotor i at `(x_i, y_i)` in Σ_B, thrust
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
//! `[min_speed², max_speed²]`, exact over the whole box of squared speeds:
//! 1. roll and pitch torque: the demanded vector if any rotor setting gives
//!    it, else the largest fraction of it in the same direction;
//! 2. thrust: the feasible value nearest the demand, given 1;
//! 3. yaw torque (last: a hex-rotor's yaw authority is small): the feasible
//!    value nearest the demand, given 1 and 2.
//!
//! The common case costs one minimum-norm solution: when it fits the limits
//! it delivers everything and is returned. Otherwise each stage is a small
//! linear program over the six squared speeds (k ≤ 3 equalities), solved by
//! a bounded-variable simplex with a fixed step budget (`lp::MAX_LP_STEPS`
//! per range; `Allocator::allocate_bounded` says when it ran out), then the least-norm
//! point of the last stage's set (at most 79 candidate points).

mod lp;

use crate::math;
use crate::model::RotorParams;
use crate::{Real, Vec3};
use lp::{lp_range_1, lp_range_2, lp_range_3, null_space};
use nalgebra::{SMatrix, SVector};

/// Number of rotors.
pub const N_ROTORS: usize = 6;
/// Relative tolerance of "delivered" and "within the limits": `1e-9`, or
/// `64 ε` where the precision is coarser (f32: 7.6e-6).
const REL_TOL: Real = if 64.0 * Real::EPSILON > 1e-9 {
    64.0 * Real::EPSILON
} else {
    1e-9
};
/// Rotor speeds (rad/s) or squared speeds, eq22 order.
pub type RotorVec = SVector<Real, N_ROTORS>;

// The f64 digits; the f32 build rounds them.
#[allow(clippy::excessive_precision)]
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

/// eq22 layout for rotor distance `d` (m): per rotor `[x_i, y_i, s_i]`,
/// position in Σ_B (m) and the sign of its reaction (yaw) torque. The one
/// source of the layout: the allocator, the bindings and the simulator use it.
pub fn rotor_layout(d: Real) -> [[Real; 3]; N_ROTORS] {
    LAYOUT.map(|(x, y, s)| [x * d, y * d, s])
}

/// A thrust and body-torque pair: `F_t` (N, along −z_B), `τ` (N m, Σ_B).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// `F_t`, N, along −z_B.
    pub thrust: Real,
    /// `τ`, N m, Σ_B.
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
    /// Orthonormal basis of the null space of `M` (6 − 4 = 2 columns).
    null: SMatrix<Real, N_ROTORS, 2>,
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
            null: null_space(&mix),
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
        let (w, sat, _) = self.allocate_bounded(demand);
        (w, sat)
    }

    /// [`Self::allocate`], and whether the exact solver spent its step
    /// budget (`lp::MAX_LP_STEPS` per stage): then the speeds are the best
    /// feasible point it reached, not the prioritised optimum.
    pub fn allocate_bounded(&self, demand: &Wrench) -> (RotorVec, Saturation, bool) {
        let finite = demand.thrust.is_finite() && demand.torque_b.iter().all(|v| v.is_finite());
        if !finite {
            let u = RotorVec::repeat(self.u_min);
            return (u.map(math::sqrt), self.deficit(demand, &u), false);
        }
        let (w, sat) = self.allocate_fast(demand);
        if !sat.any() {
            return (w, sat, false);
        }
        match self.allocate_exact(demand) {
            Some((u, capped)) => (u.map(math::sqrt), self.deficit(demand, &u), capped),
            None => (w, sat, false),
        }
    }

    /// Minimum-norm allocation with a uniform thrust shift and a yaw scale;
    /// exact whenever it reports no saturation.
    fn allocate_fast(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let (lo, hi) = (self.u_min, self.u_max);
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
        let c = math::clamp(per_rotor, lo - rp.min(), hi - rp.max());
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
        u = u.map(|v| math::clamp(v, lo, hi));
        (u.map(math::sqrt), self.deficit(demand, &u))
    }

    /// The three prioritised stages as exact linear programs (module docs).
    /// Also whether a stage's step budget ran out.
    fn allocate_exact(&self, demand: &Wrench) -> Option<(RotorVec, bool)> {
        let (lo, hi) = (self.u_min, self.u_max);
        let row = |k: usize| -> RotorVec { self.mix.row(k).transpose() };
        let (r_roll, r_pitch, r_thrust, r_yaw) = (row(1), row(2), row(0), row(3));
        let d = nalgebra::Vector2::new(demand.torque_b.x, demand.torque_b.y);
        let dn = d.norm();
        // 1. roll/pitch: largest fraction of d along its own direction.
        let mut r1_capped = false;
        let target = if dn > 0.0 {
            let (ux, uy) = (d.x / dn, d.y / dn);
            let along = r_roll * ux + r_pitch * uy;
            let across = r_roll * (-uy) + r_pitch * ux;
            let a1 = SMatrix::<Real, 1, N_ROTORS>::from_rows(&[across.transpose()]);
            let r1 = lp_range_1(&a1, &nalgebra::Vector1::new(0.0), &along, lo, hi)?;
            r1_capped = r1.capped;
            d * (r1.max / dn).min(1.0)
        } else {
            nalgebra::Vector2::zeros()
        };
        // 2. thrust nearest the demand.
        let a2 =
            SMatrix::<Real, 2, N_ROTORS>::from_rows(&[r_roll.transpose(), r_pitch.transpose()]);
        let r2 = lp_range_2(&a2, &target, &r_thrust, lo, hi)?;
        let thrust = math::clamp(demand.thrust, r2.min, r2.max);
        // 3. yaw nearest the demand: a convex combination of the two extremes.
        let a3 = SMatrix::<Real, 3, N_ROTORS>::from_rows(&[
            r_roll.transpose(),
            r_pitch.transpose(),
            r_thrust.transpose(),
        ]);
        let b3 = Vec3::new(target.x, target.y, thrust);
        let r3 = lp_range_3(&a3, &b3, &r_yaw, lo, hi)?;
        let yaw = math::clamp(demand.torque_b.z, r3.min, r3.max);
        // 4. Among the settings that deliver all four, the smallest ‖ω²‖:
        // unique, so the command moves continuously with the demand (the
        // LP vertices above can flip between equally good ones).
        let b4 = nalgebra::Vector4::new(thrust, target.x, target.y, yaw);
        let fallback = {
            let span = r3.max - r3.min;
            let s = if span > 0.0 {
                (yaw - r3.min) / span
            } else {
                0.0
            };
            r3.u_min + (r3.u_max - r3.u_min) * s
        };
        let u = self.min_norm_feasible(&b4).unwrap_or(fallback);
        let capped = r2.capped || r3.capped || r1_capped;
        Some((u.map(|v| math::clamp(v, lo, hi)), capped))
    }

    /// `argmin ‖u‖` over `{u : M u = b, lo ≤ u ≤ hi}`. With `u = u_p + N z`
    /// (`u_p` the minimum-norm solution, `N` the null-space basis),
    /// `‖u‖² = ‖u_p‖² + ‖z‖²`, so this is the point of a polygon in the
    /// plane nearest the origin: the origin itself, the foot of the
    /// perpendicular on one of the 12 edge lines, or a vertex of two. When
    /// the origin is outside, the nearest point lies on a line whose
    /// half-plane excludes the origin (KKT: `‖z*‖² = −Σ λ_i c_i` with
    /// `λ ≥ 0` over the active lines), so only those lines' feet and the
    /// vertices on them are candidates; a feasible foot on such a line is
    /// the answer at once (the nearest point of its half-plane).
    fn min_norm_feasible(&self, b: &nalgebra::Vector4<Real>) -> Option<RotorVec> {
        let (lo, hi) = (self.u_min, self.u_max);
        let tol = REL_TOL * (hi.abs() + 1.0);
        let up = self.pinv * b;
        let n = &self.null;
        // Lines a·z ≤ c: for rotor i, N_i z ≤ hi − u_p,i and −N_i z ≤ u_p,i − lo;
        // with ‖a‖ and whether the origin violates it (c < 0).
        let mut lines = [(nalgebra::Vector2::<Real>::zeros(), 0.0, 0.0); 2 * N_ROTORS];
        for (i, (l, u)) in lines.chunks_mut(2).zip(up.iter()).enumerate() {
            let a = n.row(i).transpose();
            let na = a.norm();
            if let [upper, lower] = l {
                *upper = (a, hi - u, na);
                *lower = (-a, u - lo, na);
            }
        }
        let feasible = |z: &nalgebra::Vector2<Real>| {
            let u = up + n * z;
            u.iter().all(|v| *v >= lo - tol && *v <= hi + tol)
        };
        if feasible(&nalgebra::Vector2::zeros()) {
            return Some(up);
        }
        let mut best: Option<nalgebra::Vector2<Real>> = None;
        let mut consider = |z: nalgebra::Vector2<Real>| {
            if z.iter().all(|v| v.is_finite())
                && best.is_none_or(|b| z.norm_squared() < b.norm_squared())
                && feasible(&z)
            {
                best = Some(z);
            }
        };
        for (a, c, na) in lines.iter() {
            if *c < 0.0 && *na > 1e-12 {
                let z = a * (c / (na * na));
                if z.iter().all(|v| v.is_finite()) && feasible(&z) {
                    return Some(up + n * z);
                }
            }
        }
        for (k, (a1, c1, n1)) in lines.iter().enumerate() {
            for (a2, c2, n2) in lines.iter().skip(k + 1) {
                if *c1 >= 0.0 && *c2 >= 0.0 {
                    continue;
                }
                let det = a1.x * a2.y - a1.y * a2.x;
                if det.abs() > 1e-12 * (n1 * n2).max(Real::MIN_POSITIVE) {
                    consider(nalgebra::Vector2::new(
                        (c1 * a2.y - c2 * a1.y) / det,
                        (a1.x * c2 - a2.x * c1) / det,
                    ));
                }
            }
        }
        best.map(|z| up + n * z)
    }

    fn deficit(&self, demand: &Wrench, u: &RotorVec) -> Saturation {
        let got = self.mix * u;
        let tol = REL_TOL * (1.0 + demand.thrust.abs());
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
mod tests;
