//! The exact solvers of the saturated allocation: the null space of the
//! eq22 mix and the range of a linear functional over the box of squared
//! speeds cut by equalities, by enumerating the basic solutions (no
//! iteration, no tolerance on convergence).

use super::{RotorVec, N_ROTORS};
use crate::{math, Real};
use nalgebra::{SMatrix, SVector};

/// Two orthonormal vectors orthogonal to the rows of `mix`: Gram-Schmidt of
/// the unit vectors against the orthonormalised rows, keeping the two with
/// the largest residuals.
pub(super) fn null_space(mix: &SMatrix<Real, 4, N_ROTORS>) -> SMatrix<Real, N_ROTORS, 2> {
    let mut basis: [RotorVec; N_ROTORS] = [RotorVec::zeros(); N_ROTORS];
    let mut nb = 0usize;
    let push = |v: RotorVec, basis: &mut [RotorVec; N_ROTORS], nb: &mut usize| {
        let mut w = v;
        for b in basis.iter().take(*nb) {
            w -= b * b.dot(&w);
        }
        let n = w.norm();
        if n > crate::tol::RESIDUAL * v.norm().max(Real::MIN_POSITIVE) {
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
    let mut out = SMatrix::<Real, N_ROTORS, 2>::zeros();
    let mut found = 0usize;
    // Try the unit vectors in order of their residual after the rows.
    let mut order: [(Real, usize); N_ROTORS] = [(0.0, 0); N_ROTORS];
    for (i, o) in order.iter_mut().enumerate() {
        let mut e = RotorVec::zeros();
        if let Some(v) = e.get_mut(i) {
            *v = 1.0;
        }
        let mut w = e;
        for b in basis.iter().take(rows) {
            w -= b * b.dot(&w);
        }
        *o = (w.norm(), i);
    }
    order.sort_unstable_by(|a, b| b.0.total_cmp(&a.0));
    for &(_, i) in order.iter() {
        if found == 2 {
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
    out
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
/// `{u : a u = b, lo ≤ u ≤ hi}` (`a` is K×6), by enumerating basic solutions:
/// K free variables solved from the equalities, the others at a bound.
/// `None` when the set is empty.
macro_rules! lp_range_impl {
    ($name:ident, $k:literal) => {
        pub(super) fn $name(
            a: &SMatrix<Real, $k, N_ROTORS>,
            b: &SVector<Real, $k>,
            c: &RotorVec,
            lo: Real,
            hi: Real,
        ) -> Option<LpRange> {
            let tol = crate::tol::RESIDUAL * (hi.abs() + 1.0);
            let mut best: Option<LpRange> = None;
            for free_mask in 0u32..(1 << N_ROTORS) {
                if free_mask.count_ones() != $k {
                    continue;
                }
                let mut free = [0usize; $k];
                let mut bound = [0usize; N_ROTORS];
                let (mut nf, mut nb) = (0usize, 0usize);
                for j in 0..N_ROTORS {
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
                    let val = c.dot(&u);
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
