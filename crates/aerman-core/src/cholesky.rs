//! `A X = B` for a small symmetric positive definite `A` by its Cholesky
//! factor `A = L Lᵀ`, operation for operation as nalgebra's
//! `a.cholesky()?.solve(b)` (so results are bit-identical), but without its
//! dimension assertions, whose formatted panic messages pulled `core::fmt`
//! into the firmware's step. One non-generic kernel over column-major
//! slices serves every size (a monomorphisation per size would repeat it).

use crate::{math, Real};
use nalgebra::SMatrix;

/// `X` with `A X = B`, or `None` when a pivot of the factorisation is zero,
/// negative or NaN (`A` not numerically positive definite). Only the lower
/// triangle of `A` is read. For `N < 8` (nalgebra's dot product sums in
/// another order from 8 terms on; the core solves 4×4 and 6×6).
pub(crate) fn solve<const N: usize, const C: usize>(
    a: &SMatrix<Real, N, N>,
    b: &SMatrix<Real, N, C>,
) -> Option<SMatrix<Real, N, C>> {
    let mut l = *a;
    factor(l.as_mut_slice(), N)?;
    let mut x = *b;
    for col in x.as_mut_slice().chunks_exact_mut(N) {
        substitute(l.as_slice(), N, col)?;
    }
    Some(x)
}

/// `l` (n×n, column-major) overwritten in its lower triangle by `L`
/// (nalgebra's left-looking column order: column `j` less `L_jk` times
/// column `k` for `k < j`, then divided by the square root of its pivot).
fn factor(l: &mut [Real], n: usize) -> Option<()> {
    for j in 0..n {
        // Columns left of `j` are final; column `j` is updated in place.
        let (done, rest) = l.split_at_mut_checked(j * n)?;
        let col_j = rest.get_mut(..n)?;
        for col_k in done.chunks_exact(n) {
            let f = *col_k.get(j)?;
            for (y, lik) in col_j.get_mut(j..)?.iter_mut().zip(col_k.get(j..)?) {
                *y -= f * lik;
            }
        }
        let d = *col_j.get(j)?;
        if d <= 0.0 || d.is_nan() {
            return None;
        }
        let s = math::sqrt(d);
        for (i, y) in col_j.get_mut(j..)?.iter_mut().enumerate() {
            *y = if i == 0 { s } else { *y / s };
        }
    }
    Some(())
}

/// `b` overwritten by `(L Lᵀ)⁻¹ b`: forward substitution with `L`, then
/// back substitution with `Lᵀ` (each dot product summed from 0 upwards).
/// Column `i` of `L` serves both sweeps' step `i`, so each step checks one
/// slice, not every entry.
fn substitute(l: &[Real], n: usize, b: &mut [Real]) -> Option<()> {
    let b = b.get_mut(..n)?;
    for (i, col) in l.chunks_exact(n).enumerate() {
        let (head, tail) = b.split_at_mut_checked(i + 1)?;
        let bi = head.last_mut()?;
        let coeff = *bi / *col.get(i)?;
        *bi = coeff;
        for (y, lri) in tail.iter_mut().zip(col.get(i + 1..)?) {
            *y -= coeff * lri;
        }
    }
    for (i, col) in l.chunks_exact(n).enumerate().rev() {
        let (head, tail) = b.split_at_mut_checked(i + 1)?;
        let mut dot = 0.0;
        for (lki, bk) in col.get(i + 1..)?.iter().zip(tail.iter()) {
            dot += lki * bk;
        }
        let bi = head.last_mut()?;
        *bi = (*bi - dot) / *col.get(i)?;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    /// Bit for bit nalgebra's `cholesky().solve()` on SPD systems of the
    /// core's sizes, and `None` exactly where nalgebra's factor fails.
    #[test]
    fn equals_nalgebra_bit_for_bit() {
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as Real / (1u64 << 53) as Real - 0.5
        };
        for trial in 0..500 {
            let g = SMatrix::<Real, 6, 6>::from_fn(|_, _| next());
            let mut a = g * g.transpose();
            if trial % 5 == 0 {
                a[(3, 3)] = -a[(3, 3)]; // not positive definite
            }
            let b = SVector::<Real, 6>::from_fn(|_, _| next());
            let want = a.cholesky().map(|c| c.solve(&b));
            assert_eq!(solve(&a, &b), want, "{a}");
            let a4 = a.fixed_view::<4, 4>(0, 0).into_owned();
            let b4 = SMatrix::<Real, 4, 8>::from_fn(|_, _| next());
            assert_eq!(solve(&a4, &b4), a4.cholesky().map(|c| c.solve(&b4)));
        }
        let z = SMatrix::<Real, 4, 4>::zeros();
        assert_eq!(solve(&z, &SVector::<Real, 4>::zeros()), None);
    }
}
