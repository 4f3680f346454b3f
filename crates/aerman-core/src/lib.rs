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
        <Real as ComplexField>::sin_cos(x)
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
    /// `m v` (nalgebra's product), out of line in the f32 (firmware) build: a
    /// step multiplies a dozen 3×3 matrices by vectors, and firmware links
    /// one copy; inlined in f64, where speed on the host counts more.
    #[cfg_attr(feature = "f32", inline(never))]
    pub(crate) fn mat_vec(m: &crate::Mat3, v: &crate::Vec3) -> crate::Vec3 {
        m * v
    }
    /// `a b` (nalgebra's product), out of line in the f32 (firmware) build
    /// as [`mat_vec`]: one copy of the 27 products instead of one per use.
    #[cfg_attr(feature = "f32", inline(never))]
    pub(crate) fn mat_mul(a: &crate::Mat3, b: &crate::Mat3) -> crate::Mat3 {
        a * b
    }
    /// `atan2(y, x)`.
    pub fn atan2(y: Real, x: Real) -> Real {
        <Real as RealField>::atan2(y, x)
    }
}
