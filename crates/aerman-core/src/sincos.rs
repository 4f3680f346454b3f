//! `sincosf` for arguments in [−π, π] (f32 build only), bit for bit the
//! small-argument branches of the `libm` crate's `sincosf` (FreeBSD
//! `s_sinf.c` / `k_sinf.c` / `k_cosf.c`: the polynomials in double
//! precision, as libm evaluates them). [`crate::math::sin_cos`] wraps its
//! argument to (−π, π] first, so libm's general argument reduction
//! (`rem_pio2f`, `rem_pio2_large`: about 3 KiB on a Cortex-M) is never
//! run; calling this instead keeps it out of the firmware image.
//! Outside |x| ≤ 5π/4 (only NaN reaches here) the result is `(x − x, x − x)`.
//! [`fmod`] is the remainder `%` of f32 by shift and subtract (musl's
//! `fmodf`): exact like every `fmod`, so equal to `%`, without the 64-bit
//! division routines (about 1.3 KiB) that compiler-builtins' `fmodf` links.

// The kernels are the double-precision polynomials of libm's f32 sine and
// cosine: the wider type is the algorithm, not the crate's scalar.
#![allow(clippy::excessive_precision)]

const S1: f64 = -0.166666666416265235595;
const S2: f64 = 0.0083333293858894631756;
const S3: f64 = -0.000198393348360966317347;
const S4: f64 = 0.0000027183114939898219064;
const C0: f64 = -0.499999997251031003120;
const C1: f64 = 0.0416666233237390631894;
const C2: f64 = -0.00138867637746099294692;
const C3: f64 = 0.0000243904487962774090654;
/// π/2 and π rounded to double precision.
const S1PIO2: f64 = core::f64::consts::FRAC_PI_2;
const S2PIO2: f64 = 2.0 * S1PIO2;

/// sin(x) for |x| ≤ π/4 (|x| as f64).
fn k_sinf(x: f64) -> f32 {
    let z = x * x;
    let w = z * z;
    let r = S3 + z * S4;
    let s = z * x;
    ((x + s * (S1 + z * S2)) + s * w * r) as f32
}

/// cos(x) for |x| ≤ π/4.
fn k_cosf(x: f64) -> f32 {
    let z = x * x;
    let w = z * z;
    let r = C2 + z * C3;
    (((1.0 + z * C0) + w * C1) + (w * z) * r) as f32
}

/// `(sin x, cos x)`, equal to `libm::sincosf(x)` for |x| ≤ 5π/4 and NaN.
pub(crate) fn sincos(x: f32) -> (f32, f32) {
    let ix = x.to_bits() & 0x7fff_ffff;
    let sign = (x.to_bits() >> 31) != 0;
    let xd = f64::from(x);
    if ix <= 0x3f49_0fda {
        // |x| ~<= π/4; below 2⁻¹² sin x = x, cos x = 1 in f32.
        if ix < 0x3980_0000 {
            return (x, 1.0);
        }
        return (k_sinf(xd), k_cosf(xd));
    }
    if ix <= 0x407b_53d1 {
        // |x| ~<= 5π/4
        if ix <= 0x4016_cbe3 {
            // |x| ~<= 3π/4
            if sign {
                return (-k_cosf(xd + S1PIO2), k_sinf(xd + S1PIO2));
            }
            return (k_cosf(S1PIO2 - xd), k_sinf(S1PIO2 - xd));
        }
        if sign {
            return (-k_sinf(xd + S2PIO2), -k_cosf(xd + S2PIO2));
        }
        return (-k_sinf(xd - S2PIO2), -k_cosf(xd - S2PIO2));
    }
    // NaN in, NaN out (as libm: x − x).
    #[allow(clippy::eq_op)]
    let nan = x - x;
    (nan, nan)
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

    /// Bit for bit libm's `sincosf` on every 61st f32 in [−π, π] (about
    /// 35 million arguments, both signs), the ends, ±0 and NaN.
    #[test]
    fn equals_libm_on_the_wrapped_range() {
        let pi = core::f32::consts::PI;
        let same = |x: f32| {
            let (s, c) = super::sincos(x);
            let (s0, c0) = <f32 as ComplexField>::sin_cos(x);
            (s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits())
                || (x.is_nan() && s.is_nan() && c.is_nan() && s0.is_nan())
        };
        for x in [0.0, -0.0, pi, -pi, f32::NAN, f32::MIN_POSITIVE, 1e-40] {
            assert!(same(x), "{x}");
        }
        let mut bits = 0u32;
        while bits <= pi.to_bits() {
            let x = f32::from_bits(bits);
            assert!(same(x) && same(-x), "{x}");
            bits += 61;
        }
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
