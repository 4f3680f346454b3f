//! Fixed-size linear Kalman filters for the accelerations that are not
//! measured (Section III-B-1): `ω̇_b`, `v̇_b` and `q̈` (hence `r̈_oc`).
//!
//! Each axis (body rate, NED position, joint) has its own filter on an
//! integrator chain `[x, ẋ, ẍ]` driven by white jerk (continuous PSD `s`,
//! discretised exactly for `dt`); the body-rate and position chains carry a
//! fourth state, a random-walk bias `b` of the model-predicted acceleration
//! (what the rigid-body model does not know: payload, a weak rotor, wind).
//! Every measurement is one scalar `z = h x + noise`, so updates are
//! sequential scalar updates in Joseph form,
//! `P⁺ = (I − k h) P (I − k h)ᵀ + k r kᵀ`, which keeps `P` symmetric
//! positive definite without any matrix inverse. The two products are
//! rank-one updates, `B = P − k (h P)`, `P⁺ = B − (B hᵀ) kᵀ + r k kᵀ`: the
//! Joseph form's own arithmetic in O(N²) rather than two N×N products (the
//! expanded `P − k pᵀ − p kᵀ + s k kᵀ` is the same algebra but cancels
//! badly when a precise measurement shrinks a large variance).

use crate::Real;
use nalgebra::{SMatrix, SVector};

/// Why a scalar update was skipped; the filter is then left as it was.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KalmanFault {
    /// The measured state index is outside the chain.
    StateIndex = 1,
    /// The innovation variance `h P hᵀ + r` is not positive or not finite.
    InnovationVariance,
}

/// Three-state filter `[x, ẋ, ẍ]` of one axis.
pub type AxisFilter = ChainBank<3, 1>;
/// Four-state filter `[x, ẋ, ẍ, b]`: the chain plus a random-walk bias.
pub type BiasedAxisFilter = ChainBank<4, 1>;

fn chain3(dt: Real, jerk_psd: Real) -> (SMatrix<Real, 3, 3>, SMatrix<Real, 3, 3>) {
    let (t, t2) = (dt, dt * dt);
    let (t3, t4, t5) = (t2 * dt, t2 * t2, t2 * t2 * dt);
    let f = SMatrix::<Real, 3, 3>::new(1.0, t, 0.5 * t2, 0.0, 1.0, t, 0.0, 0.0, 1.0);
    let q = SMatrix::<Real, 3, 3>::new(
        t5 / 20.0,
        t4 / 8.0,
        t3 / 6.0,
        t4 / 8.0,
        t3 / 3.0,
        t2 / 2.0,
        t3 / 6.0,
        t2 / 2.0,
        t,
    ) * jerk_psd;
    (f, q)
}

/// `M` axes that share one `N`-state chain model and, measured alike at
/// every step, one covariance: the three body rates, the three NED axes, the
/// joints. Each axis keeps its own state; the gain and the covariance
/// update are computed once for all of them, which is exact (the axes'
/// covariances would evolve identically) and `M` times cheaper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainBank<const N: usize, const M: usize> {
    /// State estimate of each axis.
    pub x: [SVector<Real, N>; M],
    /// The shared covariance.
    pub p: SMatrix<Real, N, N>,
    f: SMatrix<Real, N, N>,
    q: SMatrix<Real, N, N>,
    p0: SMatrix<Real, N, N>,
}

impl<const M: usize> ChainBank<3, M> {
    /// Chain `[x, ẋ, ẍ]` with jerk PSD `jerk_psd` (units²/s⁵), step `dt` (s),
    /// initial variances `p0_diag`.
    pub fn new(dt: Real, jerk_psd: Real, p0_diag: [Real; 3]) -> Self {
        let (f, q) = chain3(dt, jerk_psd);
        let p0 = SMatrix::<Real, 3, 3>::from_diagonal(&SVector::<Real, 3>::from(p0_diag));
        Self {
            x: [SVector::zeros(); M],
            p: p0,
            f,
            q,
            p0,
        }
    }
}

impl<const M: usize> ChainBank<4, M> {
    /// Chain `[x, ẋ, ẍ]` (jerk PSD `jerk_psd`) plus a bias `b` whose rate
    /// is white with PSD `bias_psd` (units²/s³), step `dt`.
    pub fn with_bias(dt: Real, jerk_psd: Real, bias_psd: Real, p0_diag: [Real; 4]) -> Self {
        let (f3, q3) = chain3(dt, jerk_psd);
        let mut f = SMatrix::<Real, 4, 4>::identity();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&f3);
        let mut q = SMatrix::<Real, 4, 4>::zeros();
        q.fixed_view_mut::<3, 3>(0, 0).copy_from(&q3);
        if let Some(v) = q.get_mut((3, 3)) {
            *v = bias_psd * dt;
        }
        let p0 = SMatrix::<Real, 4, 4>::from_diagonal(&SVector::<Real, 4>::from(p0_diag));
        Self {
            x: [SVector::zeros(); M],
            p: p0,
            f,
            q,
            p0,
        }
    }
}

impl<const N: usize, const M: usize> ChainBank<N, M> {
    /// Back to the initial covariance with states `x0`.
    pub fn reset(&mut self, x0: [SVector<Real, N>; M]) {
        self.x = x0;
        self.p = self.p0;
    }

    /// Time update `x ← F x`, `P ← F P Fᵀ + Q`, using the chain's shape:
    /// `F` is the identity plus `T` and `T²/2` on the first two
    /// super-diagonals of states 0-2 (row and column operations, not two
    /// N×N products); `P` is re-symmetrised, so it stays exactly symmetric.
    pub fn predict(&mut self) {
        let (Some(&t), Some(&h)) = (self.f.get((0, 1)), self.f.get((0, 2))) else {
            for x in self.x.iter_mut() {
                *x = self.f * *x;
            }
            self.p = self.f * self.p * self.f.transpose() + self.q;
            return;
        };
        for x in self.x.iter_mut() {
            let (x1, x2) = (x.get(1).copied(), x.get(2).copied());
            if let (Some(x1), Some(x2)) = (x1, x2) {
                if let Some(x0) = x.get_mut(0) {
                    *x0 += t * x1 + h * x2;
                }
                if let Some(v) = x.get_mut(1) {
                    *v += t * x2;
                }
            }
        }
        // rows: P ← F P
        let r1 = self.p.row(1).clone_owned();
        let r2 = self.p.row(2).clone_owned();
        let mut row0 = self.p.row_mut(0);
        row0 += r1 * t + r2 * h;
        let mut row1 = self.p.row_mut(1);
        row1 += r2 * t;
        // columns: P ← P Fᵀ
        let c1 = self.p.column(1).clone_owned();
        let c2 = self.p.column(2).clone_owned();
        self.p.column_mut(0).axpy(t, &c1, 1.0);
        self.p.column_mut(0).axpy(h, &c2, 1.0);
        self.p.column_mut(1).axpy(t, &c2, 1.0);
        self.p += self.q;
        self.p = (self.p + self.p.transpose()) * 0.5;
    }

    /// Joseph-form update of every axis with its scalar measurement
    /// `z[m] = h x[m]` (variance `r`); axes beyond `z.len()` are left alone.
    /// Changes nothing and returns [`KalmanFault::InnovationVariance`] when
    /// the innovation variance is not positive or not finite.
    pub fn update_row(
        &mut self,
        h: &SVector<Real, N>,
        z: &[Real],
        r: Real,
    ) -> Result<(), KalmanFault> {
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        if s.is_nan() || s <= 0.0 || s.is_infinite() {
            return Err(KalmanFault::InnovationVariance);
        }
        let k = ph / s;
        for (x, zm) in self.x.iter_mut().zip(z.iter()) {
            let innov = zm - h.dot(x);
            *x += k * innov;
        }
        // B = (I − k hᵀ) P = P − k (P h)ᵀ (P symmetric)
        let mut b = self.p - k * ph.transpose();
        // P⁺ = B (I − h kᵀ) + r k kᵀ
        let bh = b * h;
        b -= bh * k.transpose();
        self.joseph_finish(b, &k, r);
        Ok(())
    }

    /// `P ← B + r k kᵀ`, re-symmetrised.
    fn joseph_finish(&mut self, b: SMatrix<Real, N, N>, k: &SVector<Real, N>, r: Real) {
        let p = b + k * k.transpose() * r;
        self.p = (p + p.transpose()) * 0.5;
    }

    /// Joseph-form update of every axis with a direct measurement `z[m]` of
    /// its state `idx` (variance `r`); axes beyond `z.len()` are left alone.
    /// Changes nothing and returns the fault when `idx` is out of range or
    /// the innovation variance is not positive or not finite.
    pub fn update(&mut self, idx: usize, z: &[Real], r: Real) -> Result<(), KalmanFault> {
        let Some(pii) = self.p.get((idx, idx)) else {
            return Err(KalmanFault::StateIndex);
        };
        let s = pii + r;
        if s.is_nan() || s <= 0.0 || s.is_infinite() {
            return Err(KalmanFault::InnovationVariance);
        }
        let k = self.p.column(idx).into_owned() / s;
        for (x, zm) in self.x.iter_mut().zip(z.iter()) {
            if let Some(xi) = x.get(idx).copied() {
                *x += k * (zm - xi);
            }
        }
        // B = (I − k e_iᵀ) P = P − k P[i, :]
        let mut b = self.p - k * self.p.row(idx);
        // B (I − e_i kᵀ) = B − B[:, i] kᵀ
        let bi = b.column(idx).into_owned();
        b -= bi * k.transpose();
        self.joseph_finish(b, &k, r);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_a_sinusoid_and_its_derivatives() {
        let dt = 1e-3;
        let mut f = AxisFilter::new(dt, 1e4, [1.0, 1.0, 1.0]);
        let w = 2.0;
        let mut err: Real = 0.0;
        for k in 0..5000 {
            let t = k as Real * dt;
            f.predict();
            assert_eq!(f.update(0, &[(w * t).sin()], 1e-8), Ok(()));
            assert_eq!(f.update(1, &[w * (w * t).cos()], 1e-6), Ok(()));
            if t > 1.0 {
                err = err.max((f.x[0][2] + w * w * (w * t).sin()).abs());
            }
        }
        assert!(err < 0.05, "max accel error {err}");
        let sym = (f.p - f.p.transpose()).norm();
        assert!(sym == 0.0);
        // Positive definite: Cholesky succeeds (P's condition number, ~5e10,
        // is beyond what an f32 eigenvalue solver resolves).
        assert!(f.p.cholesky().is_some());
    }

    #[test]
    fn bad_update_changes_nothing() {
        let mut f = AxisFilter::new(1e-3, 1.0, [1.0, 1.0, 1.0]);
        let before = f;
        assert_eq!(f.update(3, &[1.0], 1.0), Err(KalmanFault::StateIndex));
        assert_eq!(
            f.update(0, &[1.0], -10.0),
            Err(KalmanFault::InnovationVariance)
        );
        let h = SVector::<Real, 3>::new(0.0, 1.0, 0.0);
        assert_eq!(
            f.update_row(&h, &[1.0], Real::NAN),
            Err(KalmanFault::InnovationVariance)
        );
        assert_eq!(f, before);
    }
}
