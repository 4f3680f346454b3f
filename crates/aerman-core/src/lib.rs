//! # aerman-core
//!
//! The model, estimator and controller of an aerial manipulator (a hex-rotor
//! carrying a serial arm) after Zhang et al., "Robust Control of An Aerial
//! Manipulator Based on A Variable Inertia Parameters Model". `no_std`, no
//! heap: every type has a fixed size, every step works in caller-owned memory.
//!
//! ## Frames and units (stated once; names carry them; `docs/derivations.md#frames`)
//! - `Σ_I` is NED: x north, y east, z down; gravity is `+g e3`. Suffix `_n`.
//! - `Σ_B` is FRD: x forward (head), y right, z down, origin `O` at the UAV's
//!   own centre of mass (not the system's). Suffix `_b`.
//! - Euler angles `Φ = (φ roll, θ pitch, ψ yaw)`, Z-Y-X:
//!   `R = Rz(ψ) Ry(θ) Rx(φ)` maps `Σ_B` vectors into `Σ_I` (eq18).
//!   `Φ̇ = T(Φ) ω_b`; `T` is singular at `θ = ±π/2`.
//! - Arm: standard DH with revolute joints,
//!   `T_{j-1,j} = Rz(q_j + offset_j) Tz(d_j) Tx(a_j) Rx(α_j)`, after a fixed
//!   base pose `^B T_0`. Quantities of link `j` are relative to `Σ_B`.
//! - SI units throughout: m, s, kg, rad, N, N m.
//!
//! Equation numbers (`eqN`) are the paper's; where the print is wrong the
//! doc comment says what is implemented instead.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod allocation;
pub mod arm;
mod cholesky;
pub mod control;
pub mod disturbance;
pub mod dynamics;
pub mod error;
pub mod estimator;
pub mod filter;
#[cfg(feature = "fixtures")]
pub mod fixtures;
pub mod inertia;
pub mod kalman;
pub mod model;
pub mod payload;
pub mod rotation;
pub mod rotor;
#[cfg(feature = "f32")]
mod sincos;
pub mod validate;

pub use error::{ConfigError, ConfigOption, ErrorKind, Field, Input, InputError, ModelError};
pub use model::{LinkParams, Model, Placement, RotorParams, UavParams};

/// The float type of the core: `f64` here; `f32` in the twin package
/// `aerman-core-f32`, compiled from this same source with its feature `f32`
/// (a feature of this package would be unified across a workspace build and
/// turn every dependant, the Python extension too, single precision).
#[cfg(not(feature = "f32"))]
pub type Real = f64;
/// The float type of the core: `f32` (the twin package `aerman-core-f32`).
#[cfg(feature = "f32")]
pub type Real = f32;
/// Largest number of arm links a [`Model`] can hold.
pub const MAX_LINKS: usize = 7;

pub use nalgebra;
/// 3-vector.
pub type Vec3 = nalgebra::Vector3<Real>;
/// 3x3 matrix.
pub type Mat3 = nalgebra::Matrix3<Real>;

/// Tolerances of the core relative to the precision of [`Real`]: each is
/// its f64 value in the f64 build (so f64 results are unchanged) and a
/// multiple of `Real::EPSILON` for the same role in the f32 build.
pub mod tol {
    use crate::Real;

    /// Relative residual under which a solve, a bound or a deficit counts
    /// as met (f64: 1e-9, about 4.5e6 ε; f32: 1024 ε ≈ 1.2e-4).
    pub const RESIDUAL: Real = if cfg!(feature = "f32") {
        1024.0 * Real::EPSILON
    } else {
        1e-9
    };
    /// Relative band of a near-singular determinant, a rotor at its limit
    /// and the inertia's triangle inequality (f64: 1e-12; f32: 8 ε ≈ 9.5e-7).
    pub const TIGHT: Real = if cfg!(feature = "f32") {
        8.0 * Real::EPSILON
    } else {
        1e-12
    };

    /// A test tolerance written for f64, as the same number of units in the
    /// last place of [`Real`] (× 2²⁹ = f32 ε / f64 ε in the f32 build).
    #[cfg(test)]
    pub(crate) fn scaled(t64: Real) -> Real {
        if cfg!(feature = "f32") {
            t64 * 536_870_912.0
        } else {
            t64
        }
    }
}

/// Scalar math that works in `no_std` (through nalgebra's `libm` feature),
/// called by path so that std's inherent methods never shadow it.
pub mod math {
    use crate::Real;
    use nalgebra::{ComplexField, RealField};

    /// Constants (`PI`, `FRAC_PI_2`, ...) of type [`Real`].
    #[cfg(feature = "f32")]
    pub use core::f32::consts;
    /// Constants (`PI`, `FRAC_PI_2`, ...) of type [`Real`].
    #[cfg(not(feature = "f32"))]
    pub use core::f64::consts;

    /// `(sin x, cos x)`. In the f32 build `x` is first wrapped to
    /// (−π, π] when outside it, so single-precision trigonometry only sees
    /// small arguments, then evaluated in single precision only
    /// (`sincos.rs`, within 1.5 ulp). (libm reduces any argument exactly, so
    /// the wrap changes only last bits; the f64 build skips it and keeps its
    /// results.)
    pub fn sin_cos(x: Real) -> (Real, Real) {
        let x = if cfg!(feature = "f32") && abs(x) > consts::PI {
            wrap_pi(x)
        } else {
            x
        };
        #[cfg(feature = "f32")]
        return crate::sincos::sincos(x);
        #[cfg(not(feature = "f32"))]
        match sin_cos_small(x) {
            Some(sc) => sc,
            None => <Real as ComplexField>::sin_cos(x),
        }
    }
    /// libm's `sincos` (FreeBSD's `__kernel_sin`, `__kernel_cos` and the
    /// one-step reduction of `__rem_pio2` by ±π/2 or ±π) for |x| ≲ 5π/4,
    /// operation for operation, so bit for bit; `None` beyond and near ±π/2,
    /// ±π (libm's multi-step reduction). Inlined: a call would spill every
    /// live float register of the caller (the arm's chain).
    #[cfg(not(feature = "f32"))]
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn sin_cos_small(x: Real) -> Option<(Real, Real)> {
        const PIO2_1: Real = 1.57079632673412561417e+00;
        const PIO2_1T: Real = 6.07710050650619224932e-11;
        // The high word of |x|, as libm compares it.
        let ix = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
        if ix <= 0x3fe9_21fb {
            if ix < 0x3e46_a09e {
                // |x| < 2⁻²⁷ √2.
                return Some((x, 1.0));
            }
            return Some((k_sin(x, 0.0, false), k_cos(x, 0.0)));
        }
        if ix > 0x400f_6a7a || (ix & 0xf_ffff) == 0x9_21fb {
            return None;
        }
        // x − n π/2 = y0 + y1 with n = ±1 up to 3π/4, else ±2 (n mod 4).
        let (n, y0, y1) = match (ix <= 0x4002_d97c, x.is_sign_negative()) {
            (true, false) => {
                let z = x - PIO2_1;
                let y0 = z - PIO2_1T;
                (1, y0, (z - y0) - PIO2_1T)
            }
            (true, true) => {
                let z = x + PIO2_1;
                let y0 = z + PIO2_1T;
                (3, y0, (z - y0) + PIO2_1T)
            }
            (false, false) => {
                let z = x - 2.0 * PIO2_1;
                let y0 = z - 2.0 * PIO2_1T;
                (2, y0, (z - y0) - 2.0 * PIO2_1T)
            }
            (false, true) => {
                let z = x + 2.0 * PIO2_1;
                let y0 = z + 2.0 * PIO2_1T;
                (2, y0, (z - y0) + 2.0 * PIO2_1T)
            }
        };
        let (s, c) = (k_sin(y0, y1, true), k_cos(y0, y1));
        Some(match n {
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        })
    }
    /// FreeBSD's `__kernel_sin(x, y, iy)`: sin(x + y) for |x| ≤ π/4, the
    /// tail `y` used when `tail`.
    #[cfg(not(feature = "f32"))]
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn k_sin(x: Real, y: Real, tail: bool) -> Real {
        const S1: Real = -1.66666666666666324348e-01;
        const S2: Real = 8.33333333332248946124e-03;
        const S3: Real = -1.98412698298579493134e-04;
        const S4: Real = 2.75573137070700676789e-06;
        const S5: Real = -2.50507602534068634195e-08;
        const S6: Real = 1.58969099521155010221e-10;
        let z = x * x;
        let w = z * z;
        let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        let v = z * x;
        if tail {
            x - ((z * (0.5 * y - v * r) - y) - v * S1)
        } else {
            x + v * (S1 + z * r)
        }
    }
    /// FreeBSD's `__kernel_cos(x, y)`: cos(x + y) for |x| ≤ π/4.
    #[cfg(not(feature = "f32"))]
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn k_cos(x: Real, y: Real) -> Real {
        const C1: Real = 4.16666666666666019037e-02;
        const C2: Real = -1.38888888888741095749e-03;
        const C3: Real = 2.48015872894767294178e-05;
        const C4: Real = -2.75573143513906633035e-07;
        const C5: Real = 2.08757232129817482790e-09;
        const C6: Real = -1.13596475577881948265e-11;
        let z = x * x;
        let w = z * z;
        let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        w + (((1.0 - w) - hz) + (z * r - x * y))
    }
    /// The inlined kernels equal the library's `sin_cos` bit for bit: a
    /// dense sweep of [−5π/4, 5π/4], the thresholds, zeros and subnormals.
    #[cfg(all(test, not(feature = "f32")))]
    #[test]
    fn sin_cos_small_is_the_library_sin_cos() {
        let lib = <Real as ComplexField>::sin_cos;
        let edge = [
            0.0,
            -0.0,
            1e-310,
            -1e-310,
            1e-9,
            1.0e-8,
            1.4901161193847656e-8,
        ];
        let n = 1_000_000;
        let wide = 5.0 * consts::FRAC_PI_4;
        let sweep = (0..=n).map(|i| wide * (2.0 * i as Real / n as Real - 1.0));
        let bounds = [
            0x3fe9_21fb,
            0x4002_d97c,
            0x400f_6a7a,
            0x3ff9_21fb,
            0x4009_21fb,
        ]
        .map(|hi: u64| f64::from_bits((hi << 32) | 0xffff_ffff));
        let near = [
            consts::FRAC_PI_4,
            consts::FRAC_PI_2,
            consts::PI,
            3.0 * consts::FRAC_PI_4,
        ];
        let specials = bounds.into_iter().chain(near).flat_map(|b| [b, -b]);
        let mut taken = 0;
        for x in sweep.chain(edge).chain(specials) {
            if let Some((s, c)) = sin_cos_small(x) {
                let (ls, lc) = lib(x);
                assert_eq!(
                    (s.to_bits(), c.to_bits()),
                    (ls.to_bits(), lc.to_bits()),
                    "{x:e}"
                );
                taken += 1;
            }
        }
        // Every argument but those within about 2⁻¹⁰ of ±π/2 and ±π.
        assert!(taken > n - n / 100, "{taken}");
        assert_eq!(sin_cos_small(4.0), None);
    }
    /// [`crate::validate::all_finite`] of `xs` without a branch per entry:
    /// `x · 0` is zero for a finite `x` and NaN for ±∞ or NaN, so the sum
    /// of the products is zero exactly when every entry is finite.
    #[inline(always)]
    pub(crate) fn all_finite<'a>(xs: impl IntoIterator<Item = &'a Real>) -> bool {
        xs.into_iter().fold(0.0, |sum: Real, x| sum + x * 0.0) == 0.0
    }
    #[cfg(test)]
    #[test]
    fn all_finite_is_the_validate_rule() {
        let odd = [Real::INFINITY, Real::NEG_INFINITY, Real::NAN];
        let fine = [
            0.0,
            -0.0,
            Real::MAX,
            Real::MIN,
            Real::MIN_POSITIVE * 0.5,
            1.0,
        ];
        for bad in odd {
            for pos in 0..fine.len() {
                let mut v = fine;
                v[pos] = bad;
                assert!(!all_finite(&v) && !crate::validate::all_finite(&v));
            }
        }
        assert!(all_finite(&fine) && crate::validate::all_finite(&fine));
        assert!(all_finite(&[]));
    }
    /// An angle (rad) wrapped to (−π, π]; exactly `a` inside that interval.
    pub fn wrap_pi(a: Real) -> Real {
        // Already in (−π, π]: the remainder below would return `a` itself.
        if a > -consts::PI && a <= consts::PI {
            return a;
        }
        let two_pi = 2.0 * consts::PI;
        #[cfg(feature = "f32")]
        let mut x = crate::sincos::fmod(a, two_pi);
        #[cfg(not(feature = "f32"))]
        let mut x = a % two_pi;
        if x > consts::PI {
            x -= two_pi;
        } else if x <= -consts::PI {
            x += two_pi;
        }
        x
    }
    /// `√x`.
    pub fn sqrt(x: Real) -> Real {
        <Real as ComplexField>::sqrt(x)
    }
    /// `|x|`.
    pub fn abs(x: Real) -> Real {
        <Real as ComplexField>::abs(x)
    }
    /// `asin x` (the f32 build: in single precision only, `sincos.rs`).
    pub fn asin(x: Real) -> Real {
        #[cfg(feature = "f32")]
        return crate::sincos::asin(x);
        #[cfg(not(feature = "f32"))]
        <Real as ComplexField>::asin(x)
    }
    /// `x` limited to `[lo, hi]` without ever panicking (`Real::clamp`
    /// panics when `lo > hi` or a bound is NaN): if the bounds cross, their
    /// midpoint; a NaN `x` stays NaN for the caller to catch.
    pub fn clamp(x: Real, lo: Real, hi: Real) -> Real {
        if lo <= hi {
            x.max(lo).min(hi)
        } else {
            0.5 * (lo + hi)
        }
    }
    /// `e^x`.
    pub fn exp(x: Real) -> Real {
        <Real as ComplexField>::exp(x)
    }
    /// `m v` (nalgebra's product), out of line in a size build
    /// (`aerman_size`, opt-level "s"/"z": firmware): a step multiplies a
    /// dozen 3×3 matrices by vectors, and firmware links one copy; inlined
    /// otherwise, where speed counts more.
    #[cfg_attr(aerman_size, inline(never))]
    pub(crate) fn mat_vec(m: &crate::Mat3, v: &crate::Vec3) -> crate::Vec3 {
        m * v
    }
    /// `a b` (nalgebra's product), out of line in a size build as
    /// [`mat_vec`]: one copy of the 27 products instead of one per use.
    #[cfg_attr(aerman_size, inline(never))]
    pub(crate) fn mat_mul(a: &crate::Mat3, b: &crate::Mat3) -> crate::Mat3 {
        a * b
    }
    /// `atan2(y, x)`.
    pub fn atan2(y: Real, x: Real) -> Real {
        <Real as RealField>::atan2(y, x)
    }
}
