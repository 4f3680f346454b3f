//! The covariance and state kernels of [`super::ChainBank`], at `KN`
//! states (see the module documentation of `kalman`).

use super::{Cov, KalmanFault, Row, Vec4, KN};
use crate::Real;
use nalgebra::{SMatrix, SVector};

/// `P ← F P Fᵀ + Q`, re-symmetrised, with `F` the identity plus `t` and
/// `h = t²/2` on the first two super-diagonals of states 0-2; `N` ≥ 3 (the
/// banks use the padded `Cov`, the tests a chain at its own size).
#[cfg_attr(aerman_size, inline(never))]
#[cfg_attr(not(aerman_size), inline(always))]
pub(super) fn predict_kernel<const N: usize>(
    t: Real,
    h: Real,
    q: &SMatrix<Real, N, N>,
    p: &mut SMatrix<Real, N, N>,
) {
    // rows: P ← F P
    let r1 = p.row(1).clone_owned();
    let r2 = p.row(2).clone_owned();
    let mut row0 = p.row_mut(0);
    row0 += r1 * t + r2 * h;
    let mut row1 = p.row_mut(1);
    row1 += r2 * t;
    // columns: P ← P Fᵀ
    let c1 = p.column(1).clone_owned();
    let c2 = p.column(2).clone_owned();
    p.column_mut(0).axpy(t, &c1, 1.0);
    p.column_mut(0).axpy(h, &c2, 1.0);
    p.column_mut(1).axpy(t, &c2, 1.0);
    *p += q;
    *p = (*p + p.transpose()) * 0.5;
}

/// `x[m] ← x[m] + k (z[m] − h x[m])` for the axes with a measurement
/// (inlined in `ChainBank::apply`, one per bank size).
#[inline(always)]
pub(super) fn state_update<const N: usize, const M: usize>(
    xs: &mut [SVector<Real, N>; M],
    idx: usize,
    h: &[Real],
    k: &Vec4,
    z: &[Real],
) {
    for (x, zm) in xs.iter_mut().zip(z.iter()) {
        axis_update(x.as_mut_slice(), idx, h, k, *zm);
    }
}

/// `x ← x + k (z − h x)` of one axis of `x.len()` states, `h x = x[idx]`
/// when `idx` is a state.
#[inline(always)]
fn axis_update(x: &mut [Real], idx: usize, h: &[Real], k: &Vec4, z: Real) {
    let hx = if idx < x.len() {
        x.get(idx).copied().unwrap_or(0.0)
    } else {
        dot(h, x)
    };
    let innov = z - hx;
    for (xi, ki) in x.iter_mut().zip(k.iter()) {
        *xi += ki * innov;
    }
}

/// `h · x` over `x.len()` terms, summed in nalgebra's order for that
/// length (bit for bit its `dot`: pairs at four, left to right else).
#[inline(always)]
fn dot(h: &[Real], x: &[Real]) -> Real {
    if let ([h0, h1, h2, h3], [x0, x1, x2, x3]) = (h, x) {
        return (h0 * x0 + h2 * x2) + (h1 * x1 + h3 * x3);
    }
    let mut t = h.iter().zip(x).map(|(a, b)| a * b);
    let first = t.next().unwrap_or(0.0);
    t.fold(first, |s, v| s + v)
}

/// The Joseph-form covariance update of one update (`row`) of a chain of
/// `n` states: a direct measurement of state `idx < n`, else the row `h`
/// (variance `r`); the gain `k`, or the fault with `p` unchanged. One body
/// for both: `k = c / s` and `B = P − k vᵀ` with `c`, `v` the column and
/// the row `idx` of `P` and `s = P[i, i] + r` (a state), or `c = v = P h`
/// and `s = h · P h + r` (a row, `P` symmetric); then
/// `P⁺ = B − w kᵀ + r k kᵀ` with `w = B[:, i]`, or `B h`.
#[cfg_attr(aerman_size, inline(never))]
#[cfg_attr(not(aerman_size), inline(always))]
pub(super) fn update_cov(p: &mut Cov, n: usize, row: &Row, h: &Vec4) -> Result<Vec4, KalmanFault> {
    let (idx, r) = (usize::from(row.idx), row.r);
    let state = idx < n;
    // Column and row `idx` by `from_fn`, not views (no bound to panic on).
    let (c, v, s) = if state {
        let Some(&pii) = p.get((idx, idx)) else {
            return Err(KalmanFault::StateIndex);
        };
        let c = Vec4::from_fn(|a, _| p.get((a, idx)).copied().unwrap_or(0.0));
        let v = Vec4::from_fn(|j, _| p.get((idx, j)).copied().unwrap_or(0.0));
        (c, v, pii + r)
    } else {
        let ph = *p * h;
        (ph, ph, h.dot(&ph) + r)
    };
    if !(s > 0.0 && s < Real::INFINITY) {
        return Err(KalmanFault::InnovationVariance);
    }
    let k = c / s;
    // B = (I − k hᵀ) P
    let mut b = *p - k * v.transpose();
    // P⁺ = B (I − h kᵀ) + r k kᵀ
    let w = if state {
        Vec4::from_fn(|a, _| b.get((a, idx)).copied().unwrap_or(0.0))
    } else {
        b * h
    };
    b -= w * k.transpose();
    joseph_finish(p, b, &k, r, n);
    Ok(k)
}

/// `P ← B + r k kᵀ`, re-symmetrised, and zero outside the top-left `n × n`
/// corner (the padding, zero already when `P` is finite).
#[inline(always)]
fn joseph_finish(p: &mut Cov, b: Cov, k: &Vec4, r: Real, n: usize) {
    let s = b + k * k.transpose() * r;
    *p = (s + s.transpose()) * 0.5;
    for a in n..KN {
        for c in 0..KN {
            if let Some(v) = p.get_mut((a, c)) {
                *v = 0.0;
            }
            if let Some(v) = p.get_mut((c, a)) {
                *v = 0.0;
            }
        }
    }
}
