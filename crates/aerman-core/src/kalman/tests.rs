//! The filters' tests: tracking, faults, and the frozen covariance (bit
//! for bit the unfrozen filter under every change of pattern).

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
    let p = f.covariance();
    let sym = (p - p.transpose()).norm();
    assert!(sym == 0.0);
    // Positive definite: Cholesky succeeds (P's condition number, ~5e10,
    // is beyond what an f32 eigenvalue solver resolves).
    assert!(p.cholesky().is_some());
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

/// The position chain of the estimator: four updates a step.
fn bank() -> ChainBank<4, 3> {
    ChainBank::with_bias(1e-3, 1e3, 1e-2, [1e2, 1e2, 1e2, 1.0])
}

/// Cheap deterministic data in [−1, 1].
fn data(k: usize, i: usize) -> Real {
    let x = ((k * 7919 + i * 104_729) % 2003) as Real;
    x / 1001.5 - 1.0
}

/// One step: prediction, then the state updates `idx` with variances
/// `r`, then the row `e2 − e3` unless `row` is false.
fn step(b: &mut ChainBank<4, 3>, k: usize, rs: &[(usize, Real)], row: bool) {
    b.predict();
    for (j, &(idx, r)) in rs.iter().enumerate() {
        let z = [data(k, j), data(k, j + 3), data(k, j + 6)];
        // Faults are part of the pattern under test (and change nothing).
        let _ = b.update(idx, &z, r);
    }
    if row {
        let h = SVector::<Real, 4>::new(0.0, 0.0, 1.0, -1.0);
        let z = [data(k, 9), data(k, 10), data(k, 11)];
        let _ = b.update_row(&h, &z, 0.04);
    }
}

/// The same step on a bank that is never frozen (its covariance set,
/// which thaws it and keeps the step from being recorded).
fn step_unfrozen(b: &mut ChainBank<4, 3>, k: usize, rs: &[(usize, Real)], row: bool) {
    b.set_covariance(b.covariance());
    step(b, k, rs, row);
    assert!(!b.is_frozen());
}

fn assert_same(a: &ChainBank<4, 3>, b: &ChainBank<4, 3>, k: usize) {
    let (pa, pb) = (a.covariance(), b.covariance());
    assert!(
        bits_eq(pa.as_slice(), pb.as_slice()),
        "P differs at step {k}"
    );
    for (xa, xb) in a.x.iter().zip(b.x.iter()) {
        assert!(
            bits_eq(xa.as_slice(), xb.as_slice()),
            "x differs at step {k}"
        );
    }
}

const NOMINAL: [(usize, Real); 3] = [(0, 1e-6), (1, 1e-4), (2, 4e-4)];

/// The covariance reaches its fixed point exactly; frozen, the bank
/// gives bit for bit the unfrozen filter's states and covariance.
#[test]
fn freezes_at_the_fixed_point_bit_identically() {
    let (mut a, mut b) = (bank(), bank());
    let mut frozen_at = None;
    for k in 0..3300 {
        step(&mut a, k, &NOMINAL, true);
        step_unfrozen(&mut b, k, &NOMINAL, true);
        assert_same(&a, &b, k);
        if a.is_frozen() && frozen_at.is_none() {
            frozen_at = Some(k);
        }
    }
    // Measured: frozen from step 1625 in f64, 687 in f32; ~2x margin.
    assert!(frozen_at.is_some_and(|k| k < 3200), "{frozen_at:?}");
    assert!(a.is_frozen());
}

/// A change of variance, a missing, an extra or a failing update, a
/// reset and a lower-rate sensor thaw the bank: the results stay bit
/// for bit those of the unfrozen filter, and it freezes again.
#[test]
fn thaws_on_any_change_of_pattern() {
    type Pattern = dyn Fn(usize) -> ([(usize, Real); 4], usize, bool);
    fn run(
        a: &mut ChainBank<4, 3>,
        b: &mut ChainBank<4, 3>,
        k: &mut usize,
        n: usize,
        rs: &Pattern,
    ) {
        for _ in 0..n {
            let (all, len, row) = rs(*k);
            let upd = all.get(..len).unwrap_or(&[]);
            step(a, *k, upd, row);
            step_unfrozen(b, *k, upd, row);
            assert_same(a, b, *k);
            *k += 1;
        }
    }
    let (mut a, mut b) = (bank(), bank());
    let mut k = 0;
    let nominal = |_| ([(0, 1e-6), (1, 1e-4), (2, 4e-4), (0, 0.0)], 3, true);
    run(&mut a, &mut b, &mut k, 3000, &nominal);
    assert!(a.is_frozen());
    // Another variance of the second update, for one step.
    run(&mut a, &mut b, &mut k, 1, &|_| {
        ([(0, 1e-6), (1, 2e-4), (2, 4e-4), (0, 0.0)], 3, true)
    });
    assert!(!a.is_frozen());
    run(&mut a, &mut b, &mut k, 3000, &nominal);
    assert!(a.is_frozen());
    // The row missing, then an extra update, then a failing one.
    run(&mut a, &mut b, &mut k, 1, &|_| {
        ([(0, 1e-6), (1, 1e-4), (2, 4e-4), (0, 0.0)], 3, false)
    });
    // (the short step ends at the next prediction)
    run(&mut a, &mut b, &mut k, 1, &nominal);
    assert!(!a.is_frozen());
    run(&mut a, &mut b, &mut k, 3000, &nominal);
    assert!(a.is_frozen());
    run(&mut a, &mut b, &mut k, 1, &|_| {
        ([(0, 1e-6), (1, 1e-4), (2, 4e-4), (1, 1e-2)], 4, true)
    });
    assert!(!a.is_frozen());
    run(&mut a, &mut b, &mut k, 3000, &nominal);
    assert!(a.is_frozen());
    run(&mut a, &mut b, &mut k, 1, &|_| {
        ([(0, 1e-6), (1, Real::NAN), (2, 4e-4), (0, 0.0)], 3, true)
    });
    assert!(!a.is_frozen());
    // The covariance in the middle of a frozen step is the unfrozen one.
    run(&mut a, &mut b, &mut k, 3000, &nominal);
    assert!(a.is_frozen());
    a.predict();
    b.set_covariance(b.covariance());
    b.predict();
    assert!(a.update(0, &[0.1, 0.2, 0.3], 1e-6).is_ok());
    assert!(b.update(0, &[0.1, 0.2, 0.3], 1e-6).is_ok());
    assert!(a.is_frozen());
    assert_same(&a, &b, k);
    // Position at a tenth of the rate: never frozen, still exact.
    let slow = |k: usize| {
        let len = if k.is_multiple_of(10) { 3 } else { 0 };
        ([(0, 1e-6), (1, 1e-4), (2, 4e-4), (0, 0.0)], len, true)
    };
    run(&mut a, &mut b, &mut k, 3000, &slow);
    a.reset([SVector::zeros(); 3]);
    b.reset([SVector::zeros(); 3]);
    assert!(!a.is_frozen());
    assert_same(&a, &b, k);
}

/// Two different rows in a step: never frozen (one row `h` is kept per
/// step), and exact; the same row twice: frozen, and exact.
#[test]
fn steps_with_two_rows() {
    let h1 = SVector::<Real, 4>::new(0.0, 0.0, 1.0, -1.0);
    for h2 in [SVector::<Real, 4>::new(0.0, 1.0, 0.0, -1.0), h1] {
        let (mut a, mut b) = (bank(), bank());
        for k in 0..3300 {
            b.set_covariance(b.covariance());
            for f in [&mut a, &mut b] {
                // Four updates: the most a frozen step holds.
                step(f, k, NOMINAL.get(..2).unwrap_or(&[]), true);
                assert!(f.update_row(&h2, &[0.1, 0.2, 0.3], 0.01).is_ok());
            }
            assert_same(&a, &b, k);
        }
        assert_eq!(a.is_frozen(), h2 == h1);
    }
}

/// The `N × N` arithmetic of a three-state chain at its own size (what the
/// banks' padded four-state storage replaces): `P ← F P Fᵀ + Q` by the
/// same kernel at N = 3, then the Joseph update of a measured state.
fn reference_predict(
    f: &SMatrix<Real, 3, 3>,
    q: &SMatrix<Real, 3, 3>,
    p: &mut SMatrix<Real, 3, 3>,
) {
    super::kernels::predict_kernel(f[(0, 1)], f[(0, 2)], q, p);
}

fn reference_update(p: &mut SMatrix<Real, 3, 3>, idx: usize, r: Real) -> SVector<Real, 3> {
    let s = p[(idx, idx)] + r;
    let k = p.column(idx).into_owned() / s;
    let mut b = *p - k * p.row(idx);
    let bi = b.column(idx).into_owned();
    b -= bi * k.transpose();
    let s = b + k * k.transpose() * r;
    *p = (s + s.transpose()) * 0.5;
    k
}

/// A three-state bank (the joints' chain) runs on the four-state kernels
/// with its covariance zero-padded: bit for bit the three-state
/// arithmetic, covariance and states, through convergence and freezing.
#[test]
fn three_state_bank_is_its_own_size_arithmetic() {
    let (dt, psd) = (1e-3, 1e4);
    let mut bank = ChainBank::<3, 2>::new(dt, psd, [1e2, 1e2, 1e2]);
    let (f, q) = chain3(dt, psd);
    let mut p = SMatrix::<Real, 3, 3>::from_diagonal(&SVector::from([1e2, 1e2, 1e2]));
    let mut x = [SVector::<Real, 3>::zeros(); 2];
    let rs = [(0, 1e-6), (1, 1e-4), (2, 1e-2)];
    for k in 0..3000 {
        bank.predict();
        for xm in x.iter_mut() {
            *xm = SVector::<Real, 3>::new(
                xm[0] + (f[(0, 1)] * xm[1] + f[(0, 2)] * xm[2]),
                xm[1] + f[(0, 1)] * xm[2],
                xm[2],
            );
        }
        reference_predict(&f, &q, &mut p);
        for (j, &(idx, r)) in rs.iter().enumerate() {
            let z = [data(k, j), data(k, j + 3)];
            assert!(bank.update(idx, &z, r).is_ok());
            let g = reference_update(&mut p, idx, r);
            for (xm, zm) in x.iter_mut().zip(z) {
                let xi = xm[idx];
                *xm += g * (zm - xi);
            }
        }
        assert!(
            bits_eq(bank.covariance().as_slice(), p.as_slice()),
            "step {k}"
        );
        for (a, b) in bank.x.iter().zip(&x) {
            assert!(bits_eq(a.as_slice(), b.as_slice()), "step {k}");
        }
    }
    assert!(bank.is_frozen());
}

/// An update past the frozen pattern is not replayed from a stale record:
/// frozen on four updates, then on the first three, a step with the fourth
/// again thaws the bank (its old gain belongs to the other fixed point).
#[test]
fn an_extra_update_after_a_shorter_pattern_thaws() {
    // Two state updates, the row, then `extra` (the planner's q̈ of a joint
    // chain, say).
    fn four(b: &mut ChainBank<4, 3>, k: usize, extra: bool) {
        step(b, k, NOMINAL.get(..2).unwrap_or(&[]), true);
        if extra {
            let _ = b.update(2, &[data(k, 12), data(k, 13), data(k, 14)], 4e-4);
        }
    }
    let (mut a, mut b) = (bank(), bank());
    let mut k = 0;
    for (extra, n) in [(true, 3000), (false, 3000), (true, 1)] {
        for _ in 0..n {
            four(&mut a, k, extra);
            b.set_covariance(b.covariance());
            four(&mut b, k, extra);
            assert_same(&a, &b, k);
            k += 1;
        }
        assert_eq!(a.is_frozen(), n > 1, "after {k} steps");
    }
}
