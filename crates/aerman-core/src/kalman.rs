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
//!
//! The covariance recursion does not depend on the data: with `F`, `Q` and
//! the step's sequence of rows `(h, r)` fixed it converges, and in floating
//! point it reaches a fixed point exactly (the estimator's chains at 1 ms:
//! after 850-1650 steps in f64, 690 in f32). A bank whose posterior `P` after
//! a step equals, bit for bit, the one of the step before is *frozen*: from
//! then on the covariance work is skipped and the step's gains, kept from
//! that step, are reused for the state updates — exactly the arithmetic the
//! unfrozen filter would do (the same prior and rows give the same gains),
//! so the results are bit-identical. Any other row or variance, a missing
//! or extra update, a fault, [`ChainBank::reset`] or
//! [`ChainBank::set_covariance`] thaws it first (its `P` recomputed from the
//! fixed point by the same arithmetic), and it freezes again only on a new
//! exact fixed point. A sensor at a lower rate makes the pattern periodic:
//! such a bank is never frozen. Steps are recorded (a copy of `P` and of
//! the gains) only once the slowest variance, `P[N−1, N−1]`, came out of a
//! step unchanged, so that the converging filter pays little for the check.
//!
//! The covariance kernels (prediction, Joseph update) are compiled once, at
//! four states: a three-state bank's covariance is zero-padded, which keeps
//! its arithmetic bit for bit (see `pad`) and the firmware's code small.
//!
//! Over 400 lines: the frozen bookkeeping stays next to the covariance
//! updates it replays (one arithmetic for both paths); the kernels in
//! `kernels.rs`, tests in `tests.rs`.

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

/// Most scalar updates of one step that a frozen bank replays (the
/// estimator's position chain has four); a step with more is never frozen.
pub const MAX_STEP_UPDATES: usize = 4;

/// One scalar update of a step: the measured state `idx` (`idx == N`: the
/// step's row `h`) and the variance `r`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    idx: u8,
    r: Real,
}

/// Equal bit for bit (not `==`: `-0.0 == 0.0`, `NaN != NaN`).
fn bits_eq(a: &[Real], b: &[Real]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// `M` axes that share one `N`-state chain model and, measured alike at
/// every step, one covariance: the three body rates, the three NED axes, the
/// joints. Each axis keeps its own state; the gain and the covariance
/// update are computed once for all of them, which is exact (the axes'
/// covariances would evolve identically) and `M` times cheaper. A step is
/// one [`ChainBank::predict`] and the updates after it; see the module
/// documentation for the frozen covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainBank<const N: usize, const M: usize> {
    /// State estimate of each axis.
    pub x: [SVector<Real, N>; M],
    /// The covariance and its bookkeeping, at `KN` states whatever `N`
    /// (one body of code for every bank).
    cov: Shared,
}

/// The covariance of a bank of `n ≤ KN` states, zero-padded to `KN × KN`
/// (the padding stays zero: see `mask`), with the frozen bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shared {
    /// The shared covariance; while frozen, the fixed point (the posterior
    /// of every complete step).
    p: Cov,
    /// `F[0, 1] = T` and `F[0, 2] = T²/2` of the chain.
    t: Real,
    h: Real,
    q: Cov,
    p0: Cov,
    /// The posterior of the step before this one.
    p_start: Cov,
    /// This step's applied updates and their gains (while frozen: the
    /// pattern of every step).
    rows: [Row; MAX_STEP_UPDATES],
    gains: [Vec4; MAX_STEP_UPDATES],
    /// The `h` of the recorded row updates (a step with two different rows
    /// is not recorded).
    row_h: Vec4,
    n_rows: usize,
    /// This step is fully recorded in `rows` and `p_start` is valid.
    recorded: bool,
    /// `P[N−1, N−1]` at the start of the last step.
    watch: Real,
    frozen: bool,
    /// While frozen: the updates of this step applied so far.
    at: usize,
}

impl<const M: usize> ChainBank<3, M> {
    /// Chain `[x, ẋ, ẍ]` with jerk PSD `jerk_psd` (units²/s⁵), step `dt` (s),
    /// initial variances `p0_diag`.
    pub fn new(dt: Real, jerk_psd: Real, p0_diag: [Real; 3]) -> Self {
        let (f, q) = chain3(dt, jerk_psd);
        let p0 = SMatrix::<Real, 3, 3>::from_diagonal(&SVector::<Real, 3>::from(p0_diag));
        Self::from_parts(&f, &q, &p0)
    }
}

impl<const M: usize> ChainBank<4, M> {
    /// Chain `[x, ẋ, ẍ]` (jerk PSD `jerk_psd`) plus a bias `b` whose rate
    /// is white with PSD `bias_psd` (units²/s³), step `dt`.
    pub fn with_bias(dt: Real, jerk_psd: Real, bias_psd: Real, p0_diag: [Real; 4]) -> Self {
        let (f3, q3) = chain3(dt, jerk_psd);
        let mut q = SMatrix::<Real, 4, 4>::zeros();
        q.fixed_view_mut::<3, 3>(0, 0).copy_from(&q3);
        if let Some(v) = q.get_mut((3, 3)) {
            *v = bias_psd * dt;
        }
        let p0 = SMatrix::<Real, 4, 4>::from_diagonal(&SVector::<Real, 4>::from(p0_diag));
        Self::from_parts(&f3, &q, &p0)
    }
}

impl<const N: usize, const M: usize> ChainBank<N, M> {
    fn from_parts(
        f: &SMatrix<Real, 3, 3>,
        q: &SMatrix<Real, N, N>,
        p0: &SMatrix<Real, N, N>,
    ) -> Self {
        let p0 = pad(p0);
        let (t, h) = (f.get((0, 1)), f.get((0, 2)));
        Self {
            x: [SVector::zeros(); M],
            cov: Shared {
                p: p0,
                t: t.copied().unwrap_or(0.0),
                h: h.copied().unwrap_or(0.0),
                q: pad(q),
                p0,
                p_start: p0,
                rows: [Row { idx: 0, r: 0.0 }; MAX_STEP_UPDATES],
                gains: [Vec4::zeros(); MAX_STEP_UPDATES],
                row_h: Vec4::zeros(),
                n_rows: 0,
                recorded: false,
                watch: 0.0,
                frozen: false,
                at: 0,
            },
        }
    }

    /// Back to the initial covariance with states `x0` (and not frozen).
    pub fn reset(&mut self, x0: [SVector<Real, N>; M]) {
        self.x = x0;
        self.cov.thaw_to(self.cov.p0);
    }

    /// The covariance now (recomputed from the fixed point in the middle of
    /// a frozen step).
    pub fn covariance(&self) -> SMatrix<Real, N, N> {
        corner(&self.cov.covariance(N))
    }

    /// Replace the covariance (thaws a frozen bank).
    pub fn set_covariance(&mut self, p: SMatrix<Real, N, N>) {
        self.cov.thaw_to(pad(&p));
    }

    /// True while the covariance is frozen at its fixed point.
    pub fn is_frozen(&self) -> bool {
        self.cov.frozen
    }

    /// Time update `x ← F x`, `P ← F P Fᵀ + Q`, using the chain's shape:
    /// `F` is the identity plus `T` and `T²/2` on the first two
    /// super-diagonals of states 0-2 (row and column operations, not two
    /// N×N products); `P` is re-symmetrised, so it stays exactly symmetric.
    /// Starts a step.
    #[inline(always)]
    pub fn predict(&mut self) {
        self.predict_axes(M);
    }

    /// [`ChainBank::predict`] of the covariance and of the first `n` axes'
    /// states only (the others, unused, keep their old values).
    #[cfg_attr(not(aerman_size), inline(always))]
    pub fn predict_axes(&mut self, n: usize) {
        self.cov.predict(N);
        let (t, h) = (self.cov.t, self.cov.h);
        for x in self.x.iter_mut().take(n) {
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
    }

    /// One scalar update, the measured state `idx` (`idx == N`: the row
    /// `h`) with variance `r`, of the first `z.len()` axes: the frozen gain
    /// when it is this step's next update of the pattern, else the
    /// covariance update.
    #[cfg_attr(aerman_size, inline(never))]
    #[cfg_attr(not(aerman_size), inline(always))]
    fn apply(
        &mut self,
        idx: usize,
        h: &SVector<Real, N>,
        r: Real,
        z: &[Real],
    ) -> Result<(), KalmanFault> {
        // A size build (`aerman_size`, see build.rs): one state update after
        // either gain (less code); else one in each branch (the frozen gain
        // stays in registers: fewer instructions). The same arithmetic.
        #[cfg(aerman_size)]
        {
            let k = self.cov.gain(N, idx, h.as_slice(), r)?;
            state_update(&mut self.x, idx, h.as_slice(), &k, z);
        }
        #[cfg(not(aerman_size))]
        if let Some(k) = self.cov.frozen_gain(N, idx, h.as_slice(), r) {
            state_update(&mut self.x, idx, h.as_slice(), &k, z);
        } else {
            let k = self.apply_cov(idx, h, r)?;
            state_update(&mut self.x, idx, h.as_slice(), &k, z);
        }
        Ok(())
    }

    /// [`Shared::apply_cov`] at this bank's size: outside a size build one
    /// copy per size (`n` a constant there: fewer instructions).
    #[cfg(not(aerman_size))]
    #[inline(never)]
    fn apply_cov(
        &mut self,
        idx: usize,
        h: &SVector<Real, N>,
        r: Real,
    ) -> Result<Vec4, KalmanFault> {
        self.cov.apply_cov(N, idx, h.as_slice(), r)
    }

    /// Joseph-form update of every axis with its scalar measurement
    /// `z[m] = h x[m]` (variance `r`); axes beyond `z.len()` are left alone.
    /// Changes nothing and returns [`KalmanFault::InnovationVariance`] when
    /// the innovation variance is not positive or not finite.
    #[inline(always)]
    pub fn update_row(
        &mut self,
        h: &SVector<Real, N>,
        z: &[Real],
        r: Real,
    ) -> Result<(), KalmanFault> {
        self.apply(N, h, r, z)
    }

    /// Joseph-form update of every axis with a direct measurement `z[m]` of
    /// its state `idx` (variance `r`); axes beyond `z.len()` are left alone.
    /// Changes nothing and returns the fault when `idx` is out of range or
    /// the innovation variance is not positive or not finite.
    #[inline(always)]
    pub fn update(&mut self, idx: usize, z: &[Real], r: Real) -> Result<(), KalmanFault> {
        if idx >= N {
            return Err(KalmanFault::StateIndex);
        }
        self.apply(idx, &SVector::zeros(), r, z)
    }
}

/// The bank's covariance work, for a chain of `n` states (`N`, passed in:
/// one body for every bank in the f32 build).
impl Shared {
    /// `P ← p`, not frozen, this step not freezable.
    fn thaw_to(&mut self, p: Cov) {
        self.p = p;
        self.frozen = false;
        self.recorded = false;
        self.n_rows = 0;
        self.at = 0;
    }

    /// The covariance now (see [`ChainBank::covariance`]).
    fn covariance(&self, n: usize) -> Cov {
        if self.frozen && self.at != self.n_rows {
            self.replay(n, self.at)
        } else {
            self.p
        }
    }

    /// The covariance of a frozen bank after the prediction and the first
    /// `upto` updates of the step: the unfrozen arithmetic on the fixed point.
    fn replay(&self, n: usize, upto: usize) -> Cov {
        let mut p = self.p;
        predict_kernel(self.t, self.h, &self.q, &mut p);
        for row in self.rows.iter().take(upto) {
            // These updates succeeded on this same matrix before.
            let _ = update_cov(&mut p, n, row, &self.row_h);
        }
        p
    }

    /// Leave the frozen state in the middle of a step: `P` becomes the
    /// covariance after the updates applied so far, which stay recorded.
    #[cold]
    #[inline(never)]
    fn thaw(&mut self, n: usize) {
        self.p = self.replay(n, self.at);
        self.frozen = false;
        self.n_rows = self.at;
    }

    /// Close the last step and open a new one (freeze when the last step
    /// was recorded and its posterior equals the one before, bit for bit),
    /// then the covariance's time update unless frozen.
    #[cfg_attr(aerman_size, inline(never))]
    #[cfg_attr(not(aerman_size), inline(always))]
    fn predict(&mut self, n: usize) {
        self.begin_step(n);
        if !self.frozen {
            predict_kernel(self.t, self.h, &self.q, &mut self.p);
        }
    }

    #[inline(always)]
    fn begin_step(&mut self, n: usize) {
        if self.frozen {
            if self.at == self.n_rows {
                self.at = 0;
                return;
            }
            // Fewer updates than the pattern: the step ends here.
            self.thaw(n);
        }
        if self.recorded && bits_eq(self.p.as_slice(), self.p_start.as_slice()) {
            self.frozen = true;
            self.at = 0;
            // Rows past the pattern are stale (a longer step recorded
            // before): no update matches them.
            for row in self.rows.iter_mut().skip(self.n_rows) {
                row.idx = u8::MAX;
            }
            return;
        }
        // Record only near convergence: when the last diagonal entry (the
        // slowest state) came out of the last step unchanged.
        let l = n.saturating_sub(1);
        let last = self.p.get((l, l)).copied().unwrap_or(0.0);
        self.recorded = last.to_bits() == self.watch.to_bits();
        self.watch = last;
        if self.recorded {
            self.p_start = self.p;
        }
        self.n_rows = 0;
    }

    /// The gain of one scalar update: frozen, or by the covariance update.
    #[cfg(aerman_size)]
    #[inline(always)]
    fn gain(&mut self, n: usize, idx: usize, h: &[Real], r: Real) -> Result<Vec4, KalmanFault> {
        match self.frozen_gain(n, idx, h, r) {
            Some(k) => Ok(k),
            None => self.apply_cov(n, idx, h, r),
        }
    }

    /// The frozen gain of one scalar update (see [`ChainBank::apply`]) when
    /// it is this step's next update of the pattern.
    #[inline(always)]
    fn frozen_gain(&mut self, n: usize, idx: usize, h: &[Real], r: Real) -> Option<Vec4> {
        if self.frozen {
            if let (Some(row), Some(k)) = (self.rows.get(self.at), self.gains.get(self.at)) {
                if usize::from(row.idx) == idx
                    && row.r.to_bits() == r.to_bits()
                    && (idx < n || bits_eq(self.row_h.as_slice().get(..n).unwrap_or(&[]), h))
                {
                    let k = *k;
                    self.at += 1;
                    return Some(k);
                }
            }
        }
        None
    }

    /// An update off the frozen pattern (`h` as long as the chain): thaw,
    /// update the covariance, record the update (one body for a measured
    /// state and a row; outside a size build inlined in
    /// [`ChainBank::apply_cov`]).
    #[cfg_attr(aerman_size, inline(never))]
    #[cfg_attr(not(aerman_size), inline(always))]
    fn apply_cov(
        &mut self,
        n: usize,
        idx: usize,
        h: &[Real],
        r: Real,
    ) -> Result<Vec4, KalmanFault> {
        let h = &Vec4::from_fn(|a, _| h.get(a).copied().unwrap_or(0.0));
        if self.frozen {
            self.thaw(n);
        }
        let row = Row {
            idx: u8::try_from(idx).map_err(|_| KalmanFault::StateIndex)?,
            r,
        };
        let k = update_cov(&mut self.p, n, &row, h)?;
        if self.recorded {
            self.record(n, idx, h, r, k);
        }
        Ok(k)
    }

    /// Append an applied update to this step's record (or stop recording
    /// the step: too many updates, or a second, different row).
    #[inline(never)]
    fn record(&mut self, n: usize, idx: usize, h: &Vec4, r: Real, k: Vec4) {
        let at = self.n_rows;
        if idx >= n {
            let row_before = self.rows.iter().take(at).any(|rw| usize::from(rw.idx) >= n);
            if !row_before {
                self.row_h = *h;
            } else if !bits_eq(self.row_h.as_slice(), h.as_slice()) {
                self.recorded = false;
                return;
            }
        }
        match (
            self.rows.get_mut(at),
            self.gains.get_mut(at),
            u8::try_from(idx),
        ) {
            (Some(rw), Some(g), Ok(idx)) => {
                *rw = Row { idx, r };
                *g = k;
                self.n_rows += 1;
            }
            _ => self.recorded = false,
        }
    }
}

/// The largest chain: the covariance kernels below are compiled once, for
/// a `KN × KN` covariance; a smaller bank's is padded with zeros (the
/// constructors make banks of three and four states only).
const KN: usize = 4;
/// The kernels' covariance (`KN × KN`).
type Cov = SMatrix<Real, KN, KN>;
/// The kernels' vectors (gains, rows).
type Vec4 = SVector<Real, KN>;

/// `m` in the top-left corner of a zero `KN × KN` matrix. The prediction
/// and the update of a measured state compute each entry of that corner
/// from entries of the corner alone, by the same expression as at size
/// `N`, so a smaller bank's covariance is bit-identical to the `N × N`
/// arithmetic. The row update's sums `P h` and `h · P h` run over `KN`
/// terms (another rounding order below `KN` states; the estimator's row
/// updates are on four-state chains).
fn pad<const N: usize>(m: &SMatrix<Real, N, N>) -> Cov {
    Cov::from_fn(|a, c| m.get((a, c)).copied().unwrap_or(0.0))
}

/// The top-left `N × N` corner of `m`.
fn corner<const N: usize>(m: &Cov) -> SMatrix<Real, N, N> {
    SMatrix::from_fn(|a, c| m.get((a, c)).copied().unwrap_or(0.0))
}

mod kernels;
use kernels::{predict_kernel, state_update, update_cov};

#[cfg(test)]
mod tests;
