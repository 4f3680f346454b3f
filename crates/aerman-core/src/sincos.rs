//! Single-precision `sin`/`cos` and `asin` for the f32 build, in f32
//! arithmetic only: libm's `sincosf` and `asinf` evaluate in double
//! precision, which a Cortex-M4F (single-precision FPU) runs as software
//! routines (`__adddf3`, `__muldf3`, a double `sqrt`: about 3 KiB of the
//! firmware's step). Within 1.5 ulp (sin, cos) and 3 ulp (asin) of the
//! exact values (tests: dense sweeps against the f64 functions).
//! - [`sincos`] for |x| ≤ 5π/4 ([`crate::math::sin_cos`] wraps its argument
//!   to (−π, π] first, so libm's general reduction, `rem_pio2f`, is never
//!   needed): `r = |x| − k π/2` with π/2 split in three f32 parts (Cody and
//!   Waite; `k ≤ 2` so each `k`·part and the first difference are exact),
//!   then Cephes' `sinf`/`cosf` minimax polynomials on |r| ≤ π/4 and the
//!   quadrant's signs. Outside (only NaN reaches here): `(x − x, x − x)`.
//! - [`asin`]: `atan2(x, √((1 − x)(1 + x)))` with libm's `atan2f` (single
//!   precision already, and linked for the attitude's pitch anyway):
//!   musl's `asinf` finishes in double precision, and a dedicated kernel
//!   would be ~400 B more of firmware.
//!
//! [`fmod`] is the remainder `%` of f32 by shift and subtract (musl's
//! `fmodf`): exact like every `fmod`, so equal to `%`, without the 64-bit
//! division routines (about 1.3 KiB) that compiler-builtins' `fmodf` links.

// Constants are written with the digits of their sources.
#![allow(clippy::excessive_precision)]

/// π/2 = `PIO2_1 + PIO2_2 + PIO2_3` (to 1e-23), each an f32.
const PIO2_1: f32 = 1.570_796_370_506_286_6; // 0x3fc90fdb
const PIO2_2: f32 = -4.371_138_828_673_793e-8; // 0xb33bbd2e
const PIO2_3: f32 = -1.715_124_510_005_882e-15; // 0xa6f72ced

/// sin(r + lo) for |r| ≤ π/4 and a tail |lo| ≤ ulp(r) (Cephes `sinf`,
/// the tail added to first order: sin(r + lo) ≈ sin r + lo).
fn k_sin(r: f32, lo: f32) -> f32 {
    let z = r * r;
    let p = ((-1.951_529_589_1e-4 * z + 8.332_160_873_6e-3) * z - 1.666_665_461_1e-1) * z * r;
    r + (p + lo)
}

/// cos(r + lo) for |r| ≤ π/4 (Cephes `cosf`; cos(r + lo) ≈ cos r − r lo).
fn k_cos(r: f32, lo: f32) -> f32 {
    let z = r * r;
    let q =
        (2.443_315_711_809_948e-5 * z - 1.388_731_625_493_765e-3) * z + 4.166_664_568_298_827e-2;
    q * z * z - 0.5 * z - r * lo + 1.0
}

/// `(sin x, cos x)` for |x| ≤ 5π/4 and NaN (module doc).
pub(crate) fn sincos(x: f32) -> (f32, f32) {
    let a = x.abs();
    let ix = a.to_bits();
    let sign = if x.is_sign_negative() { -1.0 } else { 1.0 };
    if ix < 0x3980_0000 {
        // |x| < 2⁻¹²: sin x = x and cos x = 1 in f32.
        return (x, 1.0);
    }
    if ix > 0x407b_53d1 {
        // |x| > 5π/4: only NaN reaches here.
        #[allow(clippy::eq_op)]
        let nan = x - x;
        return (nan, nan);
    }
    // k = 0 up to π/4 (r = x), 1 up to 3π/4, else 2; r + lo = a − k π/2 in
    // (−π/4, π/4]: `a − k PIO2_1` is exact (Sterbenz), the rounding of the
    // next difference is recovered exactly (Fast2Sum) into the tail `lo`.
    let (k, r, lo) = if ix <= 0x3f49_0fda {
        (0.0, x, 0.0)
    } else {
        let k: f32 = if ix <= 0x4016_cbe3 { 1.0 } else { 2.0 };
        let a1 = a - k * PIO2_1;
        let r = a1 - k * PIO2_2;
        (k, r, ((a1 - r) - k * PIO2_2) - k * PIO2_3)
    };
    let (s, c) = (k_sin(r, lo), k_cos(r, lo));
    if k == 0.0 {
        (s, c)
    } else if k == 1.0 {
        (sign * c, -s)
    } else {
        (-sign * s, -c)
    }
}

/// `asin x = atan2(x, √((1 − x)(1 + x)))` (module doc; `1 − x²` without
/// cancellation, `1 − x` being exact near ±1); NaN outside [−1, 1].
pub(crate) fn asin(x: f32) -> f32 {
    let cos2 = (1.0 - x) * (1.0 + x);
    crate::math::atan2(x, crate::math::sqrt(cos2))
}

/// `x % y` (exact; sign of `x`), in 32-bit integers only.
#[allow(clippy::eq_op)] // NaN for NaN, ±∞ or y = 0, as libm
pub(crate) fn fmod(x: f32, y: f32) -> f32 {
    let mut ux = x.to_bits();
    let mut uy = y.to_bits();
    let mut ex = ((ux >> 23) & 0xff) as i32;
    let mut ey = ((uy >> 23) & 0xff) as i32;
    let sx = ux & 0x8000_0000;
    if uy << 1 == 0 || y.is_nan() || ex == 0xff {
        return (x * y) / (x * y);
    }
    if ux << 1 <= uy << 1 {
        if ux << 1 == uy << 1 {
            return 0.0 * x;
        }
        return x;
    }
    // Normalise the significands (subnormals: shift to the implicit bit).
    if ex == 0 {
        let mut i = ux << 9;
        while i >> 31 == 0 {
            ex -= 1;
            i <<= 1;
        }
        ux <<= (1 - ex) as u32;
    } else {
        ux &= u32::MAX >> 9;
        ux |= 1 << 23;
    }
    if ey == 0 {
        let mut i = uy << 9;
        while i >> 31 == 0 {
            ey -= 1;
            i <<= 1;
        }
        uy <<= (1 - ey) as u32;
    } else {
        uy &= u32::MAX >> 9;
        uy |= 1 << 23;
    }
    // x mod y
    while ex > ey {
        let i = ux.wrapping_sub(uy);
        if i >> 31 == 0 {
            if i == 0 {
                return 0.0 * x;
            }
            ux = i;
        }
        ux <<= 1;
        ex -= 1;
    }
    let i = ux.wrapping_sub(uy);
    if i >> 31 == 0 {
        if i == 0 {
            return 0.0 * x;
        }
        ux = i;
    }
    while ux >> 23 == 0 {
        ux <<= 1;
        ex -= 1;
    }
    // Scale the result back.
    if ex > 0 {
        ux -= 1 << 23;
        ux |= (ex as u32) << 23;
    } else {
        ux >>= (1 - ex) as u32;
    }
    f32::from_bits(ux | sx)
}

#[cfg(test)]
mod tests {
    use nalgebra::ComplexField;

    /// Units in the last place of `y` from the exact `want` (f64).
    fn ulps(y: f32, want: f64) -> f64 {
        let w = want as f32;
        let ulp = f32::from_bits(w.abs().to_bits() + 1) - w.abs();
        (f64::from(y) - want).abs() / f64::from(ulp.max(f32::MIN_POSITIVE))
    }

    /// Within 1.5 ulp of the exact sine and cosine (f64) on every 61st f32
    /// in [−π, π] (about 35 million arguments, both signs), the ends, ±0,
    /// subnormals and NaN (measured: 1.15 ulp at most, at 0.823; libm's
    /// double-precision kernels reach 0.5).
    #[test]
    fn sincos_within_1_5_ulp_on_the_wrapped_range() {
        let pi = core::f32::consts::PI;
        let mut worst: f64 = 0.0;
        let mut wx = 0.0f32;
        let mut check = |x: f32| {
            let (s, c) = super::sincos(x);
            let (s0, c0) = <f64 as ComplexField>::sin_cos(f64::from(x));
            let e = ulps(s, s0).max(ulps(c, c0));
            if e > worst {
                worst = e;
                wx = x;
            }
        };
        for x in [
            0.0,
            -0.0,
            pi,
            -pi,
            f32::MIN_POSITIVE,
            1e-40,
            1e-3,
            0.75 * pi,
            0.25 * pi,
        ] {
            check(x);
        }
        let mut bits = 0u32;
        while bits <= pi.to_bits() {
            let x = f32::from_bits(bits);
            check(x);
            check(-x);
            bits += 61;
        }
        assert!(worst <= 1.5, "{worst} ulp at {wx}");
        let (s, c) = super::sincos(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert_eq!(super::sincos(-0.0).0.to_bits(), (-0.0f32).to_bits());
    }

    /// Within 3 ulp of the exact arcsine (f64) on every 31st f32 in
    /// [−1, 1] (about 70 million arguments), the ends and ±0; NaN outside
    /// (measured: 2.38 ulp at most, at 0.0156: libm's `atan2f` and the
    /// rounding of its arguments).
    #[test]
    fn asin_within_3_ulp() {
        let mut worst: f64 = 0.0;
        let mut wx = 0.0f32;
        let mut check = |x: f32| {
            let y = super::asin(x);
            let e = ulps(y, <f64 as ComplexField>::asin(f64::from(x)));
            if e > worst {
                worst = e;
                wx = x;
            }
        };
        for x in [1.0, -1.0, 0.5, -0.5, 0.975, 1e-40, 0.0] {
            check(x);
        }
        let mut bits = 0u32;
        while bits < 1.0f32.to_bits() {
            let x = f32::from_bits(bits);
            check(x);
            check(-x);
            bits += 31;
        }
        assert!(worst <= 3.0, "{worst} ulp at {wx}");
        assert!(super::asin(1.5).is_nan() && super::asin(f32::NAN).is_nan());
        assert_eq!(super::asin(-0.0).to_bits(), (-0.0f32).to_bits());
    }

    /// Bit for bit `%` on 2π and on pseudo-random pairs of every magnitude
    /// (subnormals, zeros, infinities, NaN included).
    #[test]
    fn fmod_equals_rem() {
        let same = |x: f32, y: f32| {
            let (r, r0) = (super::fmod(x, y), x % y);
            r.to_bits() == r0.to_bits() || (r.is_nan() && r0.is_nan())
        };
        let two_pi = 2.0 * core::f32::consts::PI;
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for _ in 0..2_000_000 {
            let (x, y) = (f32::from_bits(next()), f32::from_bits(next()));
            assert!(same(x, y) && same(x, two_pi) && same(y, two_pi), "{x} {y}");
        }
        let special = [
            0.0,
            -0.0,
            1e-45,
            1.0,
            two_pi,
            -two_pi,
            f32::INFINITY,
            f32::NAN,
        ];
        for x in special {
            for y in special {
                assert!(same(x, y), "{x} {y}");
            }
        }
    }
}
