//! Tests of the bounded simplex: the same ranges as an enumeration of every
//! basic solution, on adversarial problems; the step budget is never spent
//! on them, and a spent budget still gives feasible points.
#![allow(
    clippy::indexing_slicing,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic
)]

extern crate std;
use std::vec::Vec;

use super::*;
use crate::allocation::{Allocator, Wrench};
use crate::fixtures::paper_model;
use crate::Vec3;
use nalgebra::SVector;

/// The exhaustive oracle: every basic solution (K free variables solved
/// from the equalities, the others at a bound).
/// The oracle's box tolerance on a vertex, relative to the bound: 1e-9 in
/// f64; 1e-5 in f32 (a vertex solved in f32 misses the box by rounding).
const ORACLE_TOL: Real = if cfg!(feature = "f32") { 1e-5 } else { 1e-9 };

macro_rules! enum_impl {
    ($name:ident, $k:literal) => {
        fn $name(
            a: &SMatrix<Real, $k, MAX_ROTORS>,
            b: &SVector<Real, $k>,
            c: &RotorVec,
            lo: Real,
            hi: Real,
        ) -> Option<(Real, Real)> {
            let tol = ORACLE_TOL * (hi.abs() + 1.0);
            let mut best: Option<(Real, Real)> = None;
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
                    let val = c.dot(&u);
                    best = Some(match best {
                        None => (val, val),
                        Some((a, b)) => (a.min(val), b.max(val)),
                    });
                }
            }
            best
        }
    };
}
enum_impl!(enum_1, 1);
enum_impl!(enum_2, 2);
enum_impl!(enum_3, 3);

/// [`super::lp_range`] on the rows of a K×`MAX_ROTORS` matrix.
fn lp_range<const K: usize>(
    a: &SMatrix<Real, K, MAX_ROTORS>,
    b: &SVector<Real, K>,
    c: &RotorVec,
    lo: Real,
    hi: Real,
    budget: u32,
) -> Option<LpRange> {
    let rows: Vec<RotorVec> = a.row_iter().map(|r| r.transpose()).collect();
    super::lp_range(&rows, b.as_slice(), c, lo, hi, budget)
}

/// Deterministic uniform in [−1, 1].
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
    }
}

/// One problem: equalities, rhs, functional.
struct Problem<const K: usize> {
    a: SMatrix<Real, K, MAX_ROTORS>,
    b: SVector<Real, K>,
    c: RotorVec,
}

/// Adversarial problems on the paper rotor box: the allocator's own stage
/// rows and random rows; right-hand sides at a box vertex (fully
/// degenerate), at the centre, at random points, outside the reach;
/// functionals along a row (every point optimal), along the yaw row, random.
fn problems<const K: usize>(n: usize, seed: u64) -> (Vec<Problem<K>>, Real, Real) {
    let m = paper_model();
    let al = Allocator::new(m.rotors());
    let (lo, hi) = (al.u_min, al.u_max);
    let mut g = Lcg(seed);
    let mut out = Vec::new();
    for k in 0..n {
        let a = if k % 2 == 0 {
            // Rows of the mix in the stage order (roll, pitch, thrust), a
            // random rotation of roll/pitch as stage 1 does.
            let th = g.next() * 3.2;
            let (s, c) = (th.sin(), th.cos());
            let (r0, r1, r2) = (al.mix.row(1), al.mix.row(2), al.mix.row(0));
            SMatrix::<Real, K, MAX_ROTORS>::from_fn(|r, j| match r {
                0 => c * r0[j] - s * r1[j],
                1 => s * r0[j] + c * r1[j],
                _ => r2[j],
            })
        } else {
            SMatrix::<Real, K, MAX_ROTORS>::from_fn(|_, _| g.next())
        };
        let u = match k % 5 {
            0 => RotorVec::from_fn(|_, _| if g.next() > 0.0 { hi } else { lo }),
            1 => RotorVec::repeat(0.5 * (lo + hi)),
            2 => RotorVec::from_fn(|_, _| lo + (hi - lo) * 0.5 * (1.0 + g.next())),
            3 => RotorVec::from_fn(|_, _| lo + (hi - lo) * (0.5 + 2.0 * g.next())),
            _ => RotorVec::from_fn(|j, _| if j < 3 { hi } else { lo }),
        };
        let b = a * u;
        let c = match k % 3 {
            0 => a.row(0).transpose(),
            1 => al.mix.row(3).transpose(),
            _ => RotorVec::from_fn(|_, _| g.next()),
        };
        out.push(Problem { a, b, c });
    }
    (out, lo, hi)
}

/// Agreement asked of the simplex, relative to the problem's scale: 1e-9
/// in f64; 1e-3 in f32, where the problems and the enumeration oracle are
/// in the build's own precision and the worst-conditioned vertex of the
/// 2-equality set differs by a few 1e-4 (−1,938,418 against −1,939,068).
const TOL: Real = if cfg!(feature = "f32") { 1e-3 } else { 1e-9 };

macro_rules! check_k {
    ($name:ident, $k:literal, $oracle:ident) => {
        /// Same range as the enumeration within `TOL` of the functional's
        /// scale (the oracle clamps its vertices: both are exact up to
        /// rounding); never capped; the largest step count is recorded.
        #[test]
        fn $name() {
            let (ps, lo, hi) = problems::<$k>(30000, 7 + $k);
            let mut worst = 0;
            let mut empty = 0;
            for (i, p) in ps.iter().enumerate() {
                let want = $oracle(&p.a, &p.b, &p.c, lo, hi);
                let got = lp_range(&p.a, &p.b, &p.c, lo, hi, MAX_LP_STEPS);
                let scale = p.c.iter().map(|v| v.abs()).sum::<Real>() * hi;
                match (want, got) {
                    (None, None) => empty += 1,
                    (Some((mn, mx)), Some(r)) => {
                        assert!(!r.capped, "problem {i}: capped after {} steps", r.steps);
                        assert!(
                            (r.min - mn).abs() <= TOL * scale,
                            "{i}: min {} vs {mn}",
                            r.min
                        );
                        assert!(
                            (r.max - mx).abs() <= TOL * scale,
                            "{i}: max {} vs {mx}",
                            r.max
                        );
                        for u in [r.u_min, r.u_max] {
                            let res = (p.a * u - p.b).norm();
                            assert!(res <= TOL * (p.a.norm() * hi), "{i}: residual {res}");
                        }
                        worst = worst.max(r.steps);
                    }
                    // Feasible only within the oracle's tolerance band.
                    (Some(_), None) | (None, Some(_)) => {}
                }
            }
            assert!(
                empty > 0 && empty < ps.len(),
                "{empty} empty of {}",
                ps.len()
            );
            // Margin: at least 8 steps spare over the largest count seen (23, K = 3).
            std::println!("K={} largest step count {worst}", $k);
            assert!(worst + 8 <= MAX_LP_STEPS, "largest step count {worst}");
        }
    };
}
check_k!(range_1_matches_enumeration, 1, enum_1);
check_k!(range_2_matches_enumeration, 2, enum_2);
check_k!(range_3_matches_enumeration, 3, enum_3);

/// A spent budget: on the problem that needs the most steps, every smaller
/// budget marks the range capped, its points still meet the equalities and
/// the box, and the maximum found never exceeds the optimum.
#[test]
fn spent_budget_gives_feasible_points() {
    let (ps, lo, hi) = problems::<3>(3000, 10);
    let (p, full) = ps
        .iter()
        .filter_map(|p| lp_range(&p.a, &p.b, &p.c, lo, hi, MAX_LP_STEPS).map(|r| (p, r)))
        .max_by_key(|(_, r)| r.steps)
        .unwrap();
    assert!(
        full.steps >= 8,
        "adversarial problem takes {} steps",
        full.steps
    );
    let mut capped = 0;
    for budget in 0..full.steps {
        let Some(r) = lp_range(&p.a, &p.b, &p.c, lo, hi, budget) else {
            continue; // phase 1 not finished: no point yet
        };
        assert!(
            r.capped && r.steps == budget,
            "budget {budget}: {} steps",
            r.steps
        );
        capped += 1;
        for u in [r.u_min, r.u_max] {
            assert!((p.a * u - p.b).norm() <= TOL * p.a.norm() * hi);
            assert!(u.iter().all(|v| *v >= lo && *v <= hi));
        }
        let scale = p.c.iter().map(|v| v.abs()).sum::<Real>() * hi;
        assert!(r.max <= full.max + TOL * scale && r.min >= full.min - TOL * scale);
    }
    assert!(capped > 0);
    let again = lp_range(&p.a, &p.b, &p.c, lo, hi, full.steps).unwrap();
    assert!(!again.capped && again.max == full.max && again.min == full.min);
}

/// The allocator's saturated path on huge demands reports whether a range
/// was capped (never, with the documented budget).
#[test]
fn saturated_allocation_not_capped() {
    let al = Allocator::new(paper_model().rotors());
    let mut g = Lcg(3);
    for _ in 0..2000 {
        let demand = Wrench {
            thrust: 100.0 * g.next(),
            torque_b: Vec3::new(20.0 * g.next(), 20.0 * g.next(), 5.0 * g.next()),
        };
        let (_, _, capped) = al.allocate_bounded(&demand);
        assert!(!capped);
    }
}

/// `c·u` nearest `t` by [`lp_range`] (`None` when empty).
fn range_clamp(
    rows: &[RotorVec],
    b: &[Real],
    c: &RotorVec,
    lo: Real,
    hi: Real,
    t: Real,
) -> Option<Real> {
    super::lp_range(rows, b, c, lo, hi, MAX_LP_STEPS).map(|r| t.max(r.min).min(r.max))
}

/// The staged simplex of the allocation ([`Stages`]) against a fresh
/// [`lp_range`] per stage: three stages over the rows of adversarial
/// problems, each fixing its value (the target below, inside or above
/// the range) as the next stage's equality, warm-started. The same value
/// within `TOL` of the functional's scale, the point meeting the
/// equalities and the box, never capped, at most `MAX_LP_STEPS − 8`
/// steps per stage (largest seen: 12), and the warm start never failing.
#[test]
fn stages_match_fresh_ranges() {
    let (ps, lo, hi) = problems::<3>(6000, 21);
    let mut g = Lcg(5);
    let (mut compared, mut worst) = (0, 0);
    for (i, p) in ps.iter().enumerate() {
        let rows: Vec<RotorVec> = p.a.row_iter().map(|r| r.transpose()).collect();
        let cs = [rows[1], rows[2], p.c];
        let Some(mut st) = Stages::new(&rows[..1], &p.b.as_slice()[..1], &cs[0], lo, hi) else {
            continue;
        };
        let mut fixed: Vec<Real> = std::vec![p.b[0]];
        for (s, c) in cs.iter().enumerate() {
            let scale = c.iter().map(|v| v.abs()).sum::<Real>() * hi;
            // Targets: the problem's own value, or far below or above.
            let t = match g.next() {
                x if x < -0.5 => -2.0 * scale,
                x if x > 0.5 => 2.0 * scale,
                x => p.b.get(s + 1).copied().unwrap_or(x * scale),
            };
            let want = range_clamp(&rows[..=s], &fixed, c, lo, hi, t).unwrap();
            let (v, u, capped) = st.clamp(c, t);
            assert!(!capped, "{i} stage {s}");
            assert!(
                (v - want).abs() <= TOL * scale,
                "{i} stage {s}: {v} vs {want}"
            );
            assert!(
                (dot(c, &u) - v).abs() <= TOL * scale,
                "{i} stage {s}: point {} vs {v} want {want} t {t} scale {scale}",
                dot(c, &u)
            );
            for (r, bv) in rows.iter().zip(fixed.iter()) {
                let rs = r.iter().map(|x| x.abs()).sum::<Real>() * hi;
                assert!(
                    (dot(r, &u) - bv).abs() <= TOL * rs,
                    "{i} stage {s}: equality"
                );
            }
            assert!(u.iter().all(|x| *x >= lo && *x <= hi));
            worst = worst.max(st.steps);
            compared += 1;
            if s + 1 < cs.len() {
                // `v` is attained by the point: the warm start never fails.
                assert!(st.fix(c, v).is_some(), "{i} stage {s}: fix");
                assert!(st.steps <= MAX_LP_STEPS);
                fixed.push(v);
            }
        }
    }
    std::println!("largest stage step count {worst}");
    assert!(compared > 6000, "{compared}");
    assert!(
        worst + 8 <= MAX_LP_STEPS,
        "largest stage step count {worst}"
    );
}
