//! The physical-inertia test of `check_inertia` in closed form, without an
//! eigen-decomposition (an iterative solver and its panic paths are several
//! KiB of firmware code).
//!
//! A symmetric `I` with principal moments `λ₁, λ₂, λ₃` is physical when
//! every `λᵢ > 0` and each is at most the sum of the other two, i.e.
//! `λ_max ≤ tr(I)/2`. With the relative band `τ` (`tol::TIGHT`) of the
//! triangle inequality, `tr(I) ≥ 2 λ_max (1 − τ)`, that is `λ_max ≤ c` with
//! `c = tr(I) / (2 (1 − τ))`. Hence:
//! - `λᵢ > 0` ⟺ `I ≻ 0`;
//! - `λ_max ≤ c` ⟺ `S = c 1 − I ⪰ 0` (the eigenvalues of `S` are `c − λᵢ`;
//!   for `c = tr(I)/2`, `S = ∫ r rᵀ dm`, the second moment of the mass).
//!
//! Both are tested by Sylvester's criterion after one step of symmetric
//! elimination on the largest diagonal entry `p` (a principal reordering,
//! which changes no eigenvalue): `A ≻ 0` (`⪰ 0`) ⟺ `p > 0` and the 2×2
//! Schur complement `T = A₂₂ − a aᵀ / p` has `t₁₁, t₂₂, det T > 0` (`≥ 0`).
//! Pivoting on the largest diagonal keeps the elimination backward stable
//! for a (semi)definite matrix, so a thin plate (`λ₃ = λ₁ + λ₂`, `S`
//! singular) is decided as accurately as by its eigenvalues.

use crate::{Mat3, Real};

/// A symmetric 3×3 matrix as its diagonal `(a11, a22, a33)` and its upper
/// triangle `(a12, a13, a23)`.
type Sym = ([Real; 3], [Real; 3]);

/// Whether the symmetric `a` is positive definite (`strict`) or positive
/// semidefinite (module doc).
fn definite(a: &Sym, strict: bool) -> bool {
    let ([a11, a22, a33], [a12, a13, a23]) = *a;
    // Rows/columns reordered so that the largest diagonal entry comes first:
    // (p, a1, a2) the pivot's column below it, (b11, b12, b22) the rest.
    let (p, a1, a2, b11, b12, b22) = if a11 >= a22 && a11 >= a33 {
        (a11, a12, a13, a22, a23, a33)
    } else if a22 >= a33 {
        (a22, a12, a23, a11, a13, a33)
    } else {
        (a33, a13, a23, a11, a12, a22)
    };
    if p.is_nan() || p < 0.0 || (strict && p == 0.0) {
        return false;
    }
    if p == 0.0 {
        // Semidefinite with a zero diagonal: the zero matrix only.
        return a1 == 0.0 && a2 == 0.0 && b12 == 0.0;
    }
    let t11 = b11 - a1 * a1 / p;
    let t22 = b22 - a2 * a2 / p;
    let t12 = b12 - a1 * a2 / p;
    let det = t11 * t22 - t12 * t12;
    if strict {
        t11 > 0.0 && t22 > 0.0 && det > 0.0
    } else {
        t11 >= 0.0 && t22 >= 0.0 && det >= 0.0
    }
}

/// Whether the finite `i`, symmetrised (`(I + Iᵀ)/2`), is a physical
/// inertia: positive definite with the triangle inequality of its principal
/// moments to the band `tol::TIGHT` (`tr ≥ 2 λ_max (1 − τ)`; module doc).
/// Scaled by its largest entry first, so no product over- or underflows.
pub(super) fn physical(i: &Mat3) -> bool {
    let avg = |a: Real, b: Real| (a + b) * 0.5;
    let d = [avg(i.m11, i.m11), avg(i.m22, i.m22), avg(i.m33, i.m33)];
    let o = [avg(i.m12, i.m21), avg(i.m13, i.m31), avg(i.m23, i.m32)];
    let amax = |v: &[Real; 3]| v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    let scale = amax(&d).max(amax(&o)).max(Real::MIN_POSITIVE);
    let k = 1.0 / scale;
    let a = (d.map(|v| v * k), o.map(|v| v * k));
    if !definite(&a, true) {
        return false;
    }
    let [a11, a22, a33] = a.0;
    let c = (a11 + a22 + a33) / (2.0 * (1.0 - crate::tol::TIGHT));
    definite(&(a.0.map(|v| c - v), a.1.map(|v| -v)), false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rotation_zyx;
    use crate::tol::TIGHT;
    use crate::Vec3;

    /// The decision of the eigenvalue form this test replaced:
    /// `λ_min > 0` and `tr ≥ 2 λ_max (1 − τ)`.
    fn by_eigen(sym: &Mat3) -> bool {
        let eig = sym.symmetric_eigenvalues();
        let lo = eig.min();
        let hi = eig.max();
        !(lo.is_nan() || lo <= 0.0 || sym.trace() < 2.0 * hi * (1.0 - TIGHT))
    }

    /// Distance of `sym` from the decision boundary, relative to its size:
    /// the smaller of `λ_min / λ_max` and `|tr − 2 λ_max (1 − τ)| / tr`.
    fn margin(sym: &Mat3) -> Real {
        let eig = sym.symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        let t = sym.trace();
        let pd = (lo / hi.abs().max(Real::MIN_POSITIVE)).abs();
        pd.min((t - 2.0 * hi * (1.0 - TIGHT)).abs() / t.abs().max(Real::MIN_POSITIVE))
    }

    /// xorshift64*: a fixed pseudo-random sequence in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> Real {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let u = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            (u as f64 / (1u64 << 53) as f64) as Real
        }
    }

    fn rotated(moments: Vec3, rng: &mut Rng) -> Mat3 {
        let pi = crate::math::consts::PI;
        let e = Vec3::new(
            (2.0 * rng.next() - 1.0) * pi,
            (rng.next() - 0.5) * pi,
            (2.0 * rng.next() - 1.0) * pi,
        );
        let r = rotation_zyx(&e);
        let m = r * Mat3::from_diagonal(&moments) * r.transpose();
        (m + m.transpose()) * 0.5
    }

    #[test]
    fn same_decision_as_the_eigenvalues_on_random_inertias() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut accepted, mut refused, mut near) = (0, 0, 0);
        for k in 0..20_000 {
            // Moments across both boundaries: the third from below |λ₁ − λ₂|
            // to above λ₁ + λ₂, some negative or zero; scales 1e-6..1e2.
            let scale = [1e-6, 1e-3, 1.0, 1e2][k % 4];
            let l1 = rng.next() * scale;
            let l2 = rng.next() * scale;
            let l3 = if k % 7 == 0 {
                -rng.next() * scale * 0.1
            } else {
                (1.2 * rng.next() - 0.1) * (l1 + l2) * 1.2
            };
            let sym = rotated(Vec3::new(l1, l2, l3), &mut rng);
            // Within 100 τ of the boundary (rounding decides): not compared.
            if margin(&sym) < 100.0 * TIGHT {
                near += 1;
                continue;
            }
            let want = by_eigen(&sym);
            assert_eq!(physical(&sym), want, "{sym}");
            if want {
                accepted += 1;
            } else {
                refused += 1;
            }
        }
        // Both outcomes well represented; the skipped band is thin
        // (measured: 0 cases in f64, 17 of 20,000 in f32; bound 1 %).
        assert!(accepted > 5_000 && refused > 5_000, "{accepted} {refused}");
        assert!(near < 200, "{near}");
    }

    #[test]
    fn same_decision_on_edge_cases() {
        let mut rng = Rng(7);
        let diag = |a: Real, b: Real, c: Real| Mat3::from_diagonal(&Vec3::new(a, b, c));
        let cases = [
            (diag(1.0, 2.0, 3.0), true),         // flat plate: λ₃ = λ₁ + λ₂
            (diag(2.0, 2.0, 2.0), true),         // sphere
            (diag(1.0, 1.0, 1.0) * 1e-30, true), // tiny
            (diag(1.0, 1.0, 1.0) * 1e30, true),  // huge
            (diag(0.0, 1.0, 1.0), false),        // rod: λ₁ = 0
            (diag(1.0, 1.0, 2.1), false),        // triangle violated
            (diag(1.0, 1.0, 2.0 + 1e-3), false), // just outside
            (diag(1.0, 1.0, -1.0), false),       // indefinite
            (Mat3::zeros(), false),              // zero
            (-diag(1.0, 1.0, 1.0), false),       // negative
            (diag(3.0, 1.0, 2.0), true),         // plate, other order
            (diag(3.0, 1.0, 2.0 - 1e-3), false), // just outside
        ];
        for (m, want) in cases {
            assert_eq!(by_eigen(&m), want, "eigen {m}");
            assert_eq!(physical(&m), want, "closed form {m}");
        }
        // Thin plates and spheres at random orientations: both accept.
        for _ in 0..2_000 {
            let a = 0.1 + rng.next();
            let b = 0.1 + rng.next();
            for moments in [Vec3::new(a, b, a + b), Vec3::new(a, a, a)] {
                let m = rotated(moments, &mut rng);
                assert!(by_eigen(&m), "eigen {m}");
                assert!(physical(&m), "closed form {m}");
            }
        }
    }
}
