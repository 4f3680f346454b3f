//! Lost axes and the minimum-norm stages of the allocation (a null space
//! of two dimensions, six healthy rotors, and the general one).
//!
//! **Rank test** (`docs/platforms.md#health`): each row of the
//! effectiveness matrix (`F_t, τx, τy, τz`) is divided by its norm over
//! all rotors of the geometry, then restricted to the healthy rotors and
//! orthogonalised in priority order (roll, pitch, thrust, yaw) against the
//! rows kept before it. An axis is lost when the norm of its residual is
//! below [`RANK_TOL`]: no setting of the healthy rotors moves it
//! independently of the axes of higher priority (a healthy row has norm 1).
//! Nothing is then inverted.

use super::{affine, dot, in_box, Allocator, RotorVec, MAX_ROTORS};
use crate::{math, Real};
use nalgebra::{SMatrix, SVector};

/// Roll torque `τx` cannot be delivered.
pub const ROLL: u32 = 1;
/// Pitch torque `τy` cannot be delivered.
pub const PITCH: u32 = 1 << 1;
/// Thrust `F_t` cannot be delivered.
pub const THRUST: u32 = 1 << 2;
/// Yaw torque `τz` cannot be delivered.
pub const YAW: u32 = 1 << 3;
/// Every bit with its name, in bit order.
pub const NAMES: [(u32, &str); 4] = [
    (ROLL, "roll"),
    (PITCH, "pitch"),
    (THRUST, "thrust"),
    (YAW, "yaw"),
];
/// Smallest residual norm of a normalised effectiveness row (module docs):
/// an effectiveness matrix with a condition number above ~1/RANK_TOL in
/// the normalised rows counts as rank deficient.
pub const RANK_TOL: Real = 1e-3;

/// The axes lost by the rank test (module docs) for the healthy matrix
/// `mix` of the geometry `full`.
pub(super) fn structural(
    full: &SMatrix<Real, 4, MAX_ROTORS>,
    mix: &SMatrix<Real, 4, MAX_ROTORS>,
) -> u32 {
    // (row of M, bit) in priority order.
    let order = [(1usize, ROLL), (2, PITCH), (0, THRUST), (3, YAW)];
    let mut kept: [RotorVec; 4] = [RotorVec::zeros(); 4];
    let mut nk = 0usize;
    let mut lost = 0u32;
    for (row, bit) in order {
        let f: RotorVec = full.row(row).transpose();
        let scale = math::sqrt(dot(&f, &f));
        let mut w: RotorVec = mix.row(row).transpose();
        if scale > 0.0 {
            w /= scale;
        }
        for b in kept.iter().take(nk) {
            w -= b * dot(b, &w);
        }
        let n = math::sqrt(dot(&w, &w));
        if n.is_nan() || n < RANK_TOL {
            lost |= bit;
            continue;
        }
        if let Some(slot) = kept.get_mut(nk) {
            *slot = w / n;
            nk += 1;
        }
    }
    lost
}

impl Allocator {
    /// `argmin ‖u‖` over `{u : M u = b, lo ≤ u ≤ hi}` for a two-dimensional
    /// null space (six healthy rotors). With `u = u_p + N z` (`u_p` the
    /// minimum-norm solution, `N` the null-space basis),
    /// `‖u‖² = ‖u_p‖² + ‖z‖²`, so this is the point of a polygon in the
    /// plane nearest the origin: the origin itself, the foot of the
    /// perpendicular on one of the 12 edge lines, or a vertex of two. When
    /// the origin is outside, the nearest point lies on a line whose
    /// half-plane excludes the origin (KKT: `‖z*‖² = −Σ λ_i c_i` with
    /// `λ ≥ 0` over the active lines `a_i·z ≤ c_i`), so only those lines'
    /// feet and the vertices on them are candidates; a feasible foot on such
    /// a line is the answer at once (the nearest point of its half-plane).
    pub(super) fn min_norm_feasible(&self, b: &nalgebra::Vector4<Real>) -> Option<RotorVec> {
        let (lo, hi) = (self.u_min, self.u_max);
        let tol = crate::tol::RESIDUAL * (hi.abs() + 1.0);
        let up = self.min_norm(b);
        let n = &self.null.fixed_columns::<2>(0).into_owned();
        let health = self.health;
        let healthy = |i: usize| (health >> i) & 1 == 1;
        // Half-planes a·z ≤ c of the healthy rotors: N_i z ≤ hi − u_p,i and
        // −N_i z ≤ u_p,i − lo; with ‖a‖ (c < 0: the origin is outside).
        // Only the healthy rotors' lines, in rotor order (a failed rotor's
        // zero line gives no candidate: no foot, no intersection).
        let mut lines = [(nalgebra::Vector2::<Real>::zeros(), 0.0, 0.0); 2 * MAX_ROTORS];
        let mut nl = 0usize;
        for (i, (u, row)) in up.iter().zip(n.row_iter()).enumerate() {
            let a = row.transpose();
            let na = a.norm();
            if healthy(i) {
                if let Some([upper, lower]) = lines.get_mut(nl..nl + 2) {
                    *upper = (a, hi - u, na);
                    *lower = (-a, u - lo, na);
                }
                nl += 2;
            }
        }
        let lines = lines.get(..nl).unwrap_or(&[]);
        let feasible =
            |z: &nalgebra::Vector2<Real>| in_box(&affine(&up, n, z), health, lo, hi, tol);
        if feasible(&nalgebra::Vector2::zeros()) {
            return Some(up);
        }
        for (a, c, na) in lines.iter() {
            if *c < 0.0 && *na > 1e-12 {
                let z = a * (c / (na * na));
                if z.iter().all(|v| v.is_finite()) && feasible(&z) {
                    return Some(affine(&up, n, &z));
                }
            }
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
        for (k, (a1, c1, n1)) in lines.iter().enumerate() {
            for (a2, c2, n2) in lines.iter().skip(k + 1) {
                if *c1 >= 0.0 && *c2 >= 0.0 {
                    continue;
                }
                let det = a1.x * a2.y - a1.y * a2.x;
                if det.abs() > crate::tol::TIGHT * (n1 * n2).max(Real::MIN_POSITIVE) {
                    consider(nalgebra::Vector2::new(
                        (c1 * a2.y - c2 * a1.y) / det,
                        (a1.x * c2 - a2.x * c1) / det,
                    ));
                }
            }
        }
        best.map(|z| affine(&up, n, &z))
    }
}

/// `argmin ‖u‖` over `{u = u_p + N z, lo ≤ u_i ≤ hi for the healthy i}`
/// for a null space of any dimension `k ≤ 4` (`N` its first `k` columns):
/// the point nearest the origin of a polytope in `z`, which is the
/// projection of the origin on the affine hull of its active constraints.
/// Every set of at most `k` of the `2 × healthy` constraint planes is
/// tried; the feasible projection of least norm is the minimiser.
pub(super) fn min_norm_feasible(
    up: &RotorVec,
    null: &SMatrix<Real, MAX_ROTORS, 4>,
    k: usize,
    health: u32,
    lo: Real,
    hi: Real,
) -> Option<RotorVec> {
    let tol = crate::tol::RESIDUAL * (hi.abs() + 1.0);
    // Planes a·z = c (a the rotor's null-space row; c = bound − u_p,i).
    let mut planes = [(SVector::<Real, 4>::zeros(), 0.0); 2 * MAX_ROTORS];
    let mut np = 0usize;
    for i in 0..MAX_ROTORS {
        if (health >> i) & 1 == 0 {
            continue;
        }
        let mut a: SVector<Real, 4> = null.row(i).transpose();
        for (j, v) in a.iter_mut().enumerate() {
            if j >= k {
                *v = 0.0;
            }
        }
        let u = up.get(i).copied().unwrap_or(0.0);
        for c in [hi - u, lo - u] {
            if let Some(p) = planes.get_mut(np) {
                *p = (a, c);
                np += 1;
            }
        }
    }
    let feasible = |z: &SVector<Real, 4>| in_box(&affine(up, null, z), health, lo, hi, tol);
    let mut best: Option<SVector<Real, 4>> = None;
    // The subsets of at most k planes in increasing mask order: a mask of
    // more than k skips to the next one without its lowest bit's tail
    // (every mask in between has more bits still).
    let end = 1u32 << np;
    let mut next = 0u32;
    while next < end {
        let mask = next;
        let m = mask.count_ones() as usize;
        if m > k {
            next = mask + (mask & mask.wrapping_neg());
            continue;
        }
        next = mask + 1;
        // z = Aᵀ λ with (A Aᵀ) λ = c, padded to 4×4 by the identity.
        let mut g = SMatrix::<Real, 4, 4>::identity();
        let mut c = SVector::<Real, 4>::zeros();
        let mut rows = [SVector::<Real, 4>::zeros(); 4];
        let mut r = 0usize;
        for (p, (a, ci)) in planes.iter().take(np).enumerate() {
            if (mask >> p) & 1 == 1 {
                if let (Some(row), Some(cv)) = (rows.get_mut(r), c.get_mut(r)) {
                    *row = *a;
                    *cv = *ci;
                }
                r += 1;
            }
        }
        for (i, ri) in rows.iter().take(m).enumerate() {
            for (j, rj) in rows.iter().take(m).enumerate() {
                if let Some(x) = g.get_mut((i, j)) {
                    *x = ri.dot(rj);
                }
            }
        }
        let Some(lambda) = crate::cholesky::solve(&g, &c) else {
            continue;
        };
        let mut z = SVector::<Real, 4>::zeros();
        for (a, l) in rows.iter().zip(lambda.iter()).take(m) {
            z += a * *l;
        }
        if z.iter().all(|v| v.is_finite())
            && feasible(&z)
            && best.is_none_or(|b| z.norm_squared() < b.norm_squared())
        {
            best = Some(z);
        }
    }
    best.map(|z| affine(up, null, &z))
}
