//! The exact solvers of the saturated allocation: the null space of the
//! effectiveness matrix and the range of a linear functional over the box of squared
//! speeds cut by equalities, by enumerating the basic solutions (no
//! iteration, no tolerance on convergence).

use super::{dot, RotorVec, MAX_ROTORS};
use crate::{math, Real};
use nalgebra::{SMatrix, SVector};

/// An orthonormal basis of the null space of `mix` over the healthy
/// rotors (bit i of `health`), at most 4 vectors, and their number:
/// Gram-Schmidt of the healthy rotors' unit vectors against the
/// orthonormalised rows, taking them in order of their residuals.
pub(super) fn null_space(
    mix: &SMatrix<Real, 4, MAX_ROTORS>,
    health: u32,
) -> (SMatrix<Real, MAX_ROTORS, 4>, usize) {
    let norm = |v: &RotorVec| math::sqrt(dot(v, v));
    let mut basis: [RotorVec; MAX_ROTORS] = [RotorVec::zeros(); MAX_ROTORS];
    let mut nb = 0usize;
    let push = |v: RotorVec, basis: &mut [RotorVec; MAX_ROTORS], nb: &mut usize| {
        let mut w = v;
        for b in basis.iter().take(*nb) {
            w -= b * dot(b, &w);
        }
        let n = norm(&w);
        if n > crate::tol::RESIDUAL * norm(&v).max(Real::MIN_POSITIVE) {
            if let Some(slot) = basis.get_mut(*nb) {
                *slot = w / n;
                *nb += 1;
            }
            true
        } else {
            false
        }
    };
    for row in mix.row_iter() {
        push(row.transpose(), &mut basis, &mut nb);
    }
    let rows = nb;
    let healthy = |i: usize| (health >> i) & 1 == 1;
    let wanted = (0..MAX_ROTORS)
        .filter(|i| healthy(*i))
        .count()
        .saturating_sub(rows);
    let mut out = SMatrix::<Real, MAX_ROTORS, 4>::zeros();
    let mut found = 0usize;
    // Try the healthy unit vectors in order of their residual after the rows.
    let mut order: [(Real, usize); MAX_ROTORS] = [(0.0, 0); MAX_ROTORS];
    for (i, o) in order.iter_mut().enumerate() {
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let mut w = e;
        for b in basis.iter().take(rows) {
            w -= b * dot(b, &w);
        }
        *o = (if healthy(i) { norm(&w) } else { -1.0 }, i);
    }
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    for &(r, i) in order.iter() {
        if found == wanted.min(4) || r < 0.0 {
            break;
        }
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let before = nb;
        if push(e, &mut basis, &mut nb) {
            if let Some(b) = basis.get(before) {
                out.column_mut(found).copy_from(b);
            }
            found += 1;
        }
    }
    (out, found)
}

/// Smallest and largest value of a linear functional over a polytope, with
/// the squared-speed vectors that attain them.
#[derive(Debug, Clone, Copy)]
pub(super) struct LpRange {
    pub(super) min: Real,
    pub(super) u_min: RotorVec,
    pub(super) max: Real,
    pub(super) u_max: RotorVec,
}

/// `lp_range_K(a, b, c, lo, hi)`: the range of `c·u` over
/// `{u : a u = b, lo ≤ u ≤ hi}` (`a` is K×`MAX_ROTORS`), by enumerating basic solutions:
/// K free variables solved from the equalities, the others at a bound.
/// `None` when the set is empty.
macro_rules! lp_range_impl {
    ($name:ident, $k:literal) => {
        pub(super) fn $name(
            a: &SMatrix<Real, $k, MAX_ROTORS>,
            b: &SVector<Real, $k>,
            c: &RotorVec,
            lo: Real,
            hi: Real,
        ) -> Option<LpRange> {
            let tol = crate::tol::RESIDUAL * (hi.abs() + 1.0);
            let mut best: Option<LpRange> = None;
            for free_mask in 0u32..(1 << MAX_ROTORS) {
                if free_mask.count_ones() != $k {
                    continue;
                }
                let mut free = [0usize; $k];
                let mut bound = [0usize; MAX_ROTORS];
                let (mut nf, mut nb) = (0usize, 0usize);
                for j in 0..MAX_ROTORS {
                    let slot = if (free_mask >> j) & 1 == 1 {
                        nf += 1;
                        free.get_mut(nf - 1)
                    } else {
                        nb += 1;
                        bound.get_mut(nb - 1)
                    };
                    if let Some(s) = slot {
                        *s = j;
                    }
                }
                let af = SMatrix::<Real, $k, $k>::from_fn(|r, cc| {
                    free.get(cc)
                        .and_then(|&j| a.get((r, j)).copied())
                        .unwrap_or(0.0)
                });
                let lu = af.lu();
                if !lu.is_invertible() {
                    continue;
                }
                for bound_mask in 0u32..(1 << nb) {
                    let mut u = RotorVec::zeros();
                    for (bi, &j) in bound.iter().take(nb).enumerate() {
                        if let Some(x) = u.get_mut(j) {
                            *x = if (bound_mask >> bi) & 1 == 1 { hi } else { lo };
                        }
                    }
                    let Some(uf) = lu.solve(&(b - a * u)) else {
                        continue;
                    };
                    let inside = uf.iter().all(|v| *v >= lo - tol && *v <= hi + tol);
                    if !inside {
                        continue;
                    }
                    for (v, &j) in uf.iter().zip(free.iter()) {
                        if let Some(x) = u.get_mut(j) {
                            *x = math::clamp(*v, lo, hi);
                        }
                    }
                    let val = dot(c, &u);
                    best = Some(match best {
                        None => LpRange {
                            min: val,
                            u_min: u,
                            max: val,
                            u_max: u,
                        },
                        Some(mut r) => {
                            if val < r.min {
                                r.min = val;
                                r.u_min = u;
                            }
                            if val > r.max {
                                r.max = val;
                                r.u_max = u;
                            }
                            r
                        }
                    });
                }
            }
            best
        }
    };
}
lp_range_impl!(lp_range_1, 1);
lp_range_impl!(lp_range_2, 2);
lp_range_impl!(lp_range_3, 3);
