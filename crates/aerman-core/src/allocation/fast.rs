//! The fast path (uniform thrust column: eq22 and every symmetric layout)
//! and an a-priori bound on its wrench residual when it clamps and scales
//! nothing: then `u = P' b` up to rounding, with `P'` the right
//! inverse whose thrust column is replaced by its mean (the uniform shift),
//! and the deficit `b − M u` is only rounding. When the bound is within the
//! deficit's tolerance the deficit is exactly zero, so it need not be
//! computed (the result is the same bits).

use super::{clamp_all, Allocator, RotorVec, Saturation, Wrench, MAX_ROTORS};
use crate::{math, Real};
use nalgebra::SMatrix;

/// `(k_b, k_u)` such that, for a fast-path `u` in the box `[0, u_max]`
/// computed without clamping or scaling, every entry of the deficit
/// computed by `Allocator::deficit` is at most `k_b · |b| + k_u` (N, N m),
/// `b = [F_t; τ]` (`k_b` per entry of `b`: the thrust's is the largest).
/// Rounding (unit `ε/2`, Higham's `γ_n ≤ n ε` for the sizes here):
/// `|b − M û| ≤ |I − M P'| |b| + |M| |δ| + γ₈ |M| |û|` with the fast
/// path's `|δ| ≤ γ₄ |P'| |b|`, the computed `I − M P'` off by
/// `γ₈ |M| |P'|`, and the final subtraction; everything doubled for margin.
pub(super) fn fast_path_bound(
    mix: &SMatrix<Real, 4, MAX_ROTORS>,
    pinv: &SMatrix<Real, MAX_ROTORS, 4>,
    thrust_mean: Real,
    u_max: Real,
) -> ([Real; 4], Real) {
    let eps = Real::EPSILON;
    let mut p = *pinv;
    p.column_mut(0).fill(thrust_mean);
    let e = SMatrix::<Real, 4, 4>::identity() - mix * p;
    let abs_mp = mix.abs() * p.abs();
    let c = (e.abs() + abs_mp * (24.0 * eps)) * (2.0 * (1.0 + 16.0 * eps));
    let k_b = core::array::from_fn(|l| c.column(l).max());
    let row_abs = mix.abs().column_sum().max();
    let k_u = 32.0 * eps * row_abs * u_max.abs();
    (k_b, k_u)
}

impl Allocator {
    /// Minimum-norm allocation with a uniform thrust shift and a yaw scale;
    /// exact whenever it reports no saturation.
    pub(super) fn allocate_fast(&self, demand: &Wrench) -> (RotorVec, Saturation) {
        let (u, exact) = self.fast_u(demand);
        let sat = if exact {
            Saturation {
                rotors_at_limit: self.at_limit(&u),
                ..Saturation::default()
            }
        } else {
            self.deficit(demand, &u)
        };
        (self.speeds(&u), sat)
    }

    /// The squared speeds of [`Self::allocate_fast`], and whether nothing
    /// was clamped or scaled with the rounding bound within the deficit's
    /// tolerance: then the deficit is exactly zero (`fast_path_bound`).
    pub(super) fn fast_u(&self, demand: &Wrench) -> (RotorVec, bool) {
        let (lo, hi) = (self.u_min, self.u_max);
        let col = |k: usize| self.pinv.column(k);
        let mut rp = col(1) * demand.torque_b.x + col(2) * demand.torque_b.y;
        // 1. roll/pitch: fit the spread into the range.
        let (mut rp_min, mut rp_max) = self.min_max_active(&rp);
        let spread = rp_max - rp_min;
        let scaled = spread > hi - lo;
        if scaled {
            rp *= (hi - lo) / spread;
            // Unscaled, `rp` and so its range are unchanged.
            (rp_min, rp_max) = self.min_max_active(&rp);
        }
        // 2. thrust: uniform offset, nearest feasible to the demand. The
        // thrust column of the right inverse is uniform (`uniform`).
        let per_rotor = self.thrust_mean * demand.thrust;
        let c = math::clamp(per_rotor, lo - rp_min, hi - rp_max);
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
        let exact = !scaled && c == per_rotor && alpha == 1.0 && {
            let ([k_t, k_x, k_y, k_z], k_u) = self.exact_bound;
            let t = &demand.torque_b;
            let bound =
                k_t * demand.thrust.abs() + k_x * t.x.abs() + k_y * t.y.abs() + k_z * t.z.abs();
            let inside = u.iter().fold(true, |a, v| a & (*v >= lo) & (*v <= hi));
            inside && bound + k_u <= self.deficit_tol(demand)
        };
        if exact {
            return (u, true);
        }
        // Round-off guard: keep strictly inside the limits.
        (clamp_all(&u, lo, hi), false)
    }
}
