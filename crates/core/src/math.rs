//! How each elementary function is computed, so results are bit-identical on every target.
//!
//! Transcendental functions are `libm`'s everywhere (platform math libraries differ in the last
//! bit). `exp` and `ln`, the hot bulk-modulus term of Eq 2.10, are `libm`'s algorithms inlined
//! here for the inputs the model gives them (plain `f64` operations, no `mul_add`: Rust never
//! contracts to FMA), so they return `libm`'s bits on every target, only faster; the others call
//! `libm`. `sqrt` is correctly rounded by IEEE 754, so the hardware instruction
//! is used: `f64::sqrt` with `std` (one instruction on x86-64 and wasm32). Without `std`, `libm::sqrt`
//! (the SSE2 instruction on x86-64; a correctly rounded software routine elsewhere, since the
//! wasm32 intrinsic is not stable in `core`): the same bits, only slower. The web build uses `std`.
//! The model never calls float methods for these directly.

/// Whether `value` is above `limit` or not a number (a NaN never passes a check): the
/// comparison of every check ([`crate::validity`]) and of the steady-state test's worst change
/// ([`crate::steady`]), here so that neither of the two imports the other for it.
#[inline]
pub fn exceeds(value: f64, limit: f64) -> bool {
    !matches!(value.partial_cmp(&limit), Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal))
}

/// Square root (correctly rounded, hardware instruction).
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
}

// `exp` and `ln` below are the algorithms of `libm` 0.2.16 (`libm::exp`, `libm::log`: FreeBSD
// msun's e_exp.c and e_log.c, i.e. fdlibm), restricted to the inputs the model passes them so
// that they inline without the special-case branches; on those inputs every operation is the
// same IEEE operation in the same order, so the results are `libm`'s bits exactly (checked by
// the tests below). fdlibm's notice, which its licence asks to keep:
//
//   Copyright (C) 2004 by Sun Microsystems, Inc. All rights reserved.
//   Permission to use, copy, modify, and distribute this software is freely granted, provided
//   that this notice is preserved.
//
// The constants are given by their bits, the hexadecimal words fdlibm lists beside each one.

/// ln 2 split in two (fdlibm's `ln2HI`, `ln2LO`): `LN2_HI` has 32 significant bits, so k * `LN2_HI`
/// is exact for the k of both functions.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// The low part of ln 2 (see `LN2_HI`).
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1 / ln 2 (fdlibm's `invln2`, the correctly rounded value).
const INV_LN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
/// fdlibm e_exp.c's coefficients of its Remez fit R(r^2) of r (e^r + 1)/(e^r - 1) on
/// [0, 0.34658] (error below 2^-59).
const EXP_P: [f64; 5] = [
    f64::from_bits(0x3fc5_5555_5555_553e),
    f64::from_bits(0xbf66_c16c_16be_bd93),
    f64::from_bits(0x3f11_566a_af25_de2c),
    f64::from_bits(0xbebb_bd41_c5d2_6bf1),
    f64::from_bits(0x3e66_3769_72be_a4d0),
];
/// fdlibm e_log.c's coefficients Lg1..Lg7 of its Remez fit of (ln(1+f) - 2s)/s, s = f/(2+f).
const LOG_LG: [f64; 7] = [
    f64::from_bits(0x3fe5_5555_5555_5593),
    f64::from_bits(0x3fd9_9999_9997_fa04),
    f64::from_bits(0x3fd2_4924_9422_9359),
    f64::from_bits(0x3fcc_71c5_1d8e_78af),
    f64::from_bits(0x3fc7_4664_96cb_03de),
    f64::from_bits(0x3fc3_9a09_d078_c69f),
    f64::from_bits(0x3fc2_f112_df3e_5244),
];

/// e^x, bit-identical to `libm::exp`: for 2^-28 < |x| < 708.39 (high word of |x| between
/// 0x3e300000 and 0x4086232b, fdlibm's own case limits) fdlibm's reduction x = k ln 2 + r,
/// |r| <= ln 2 / 2, and its rational form of e^r, inlined, scaled by 2^k built from its bits
/// (exact: the result is normal there); other inputs (tiny, huge, infinite, NaN) call
/// `libm::exp`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let hx = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    if !(0x3e30_0001..0x4086_232b).contains(&hx) {
        return libm::exp(x);
    }
    let negative = x < 0.0;
    let (k, hi, lo) = if hx > 0x3fd6_2e42 {
        // |x| > ln 2 / 2
        let k = if hx >= 0x3ff0_a2b2 {
            // |x| >= 1.5 ln 2: round x / ln 2 half away from zero (truncating conversion)
            (INV_LN2 * x + if negative { -0.5 } else { 0.5 }) as i32
        } else if negative {
            -1
        } else {
            1
        };
        let kf = k as f64;
        (k, x - kf * LN2_HI, kf * LN2_LO)
    } else {
        (0, x, 0.0)
    };
    let r = hi - lo;
    let p = &EXP_P;
    let rr = r * r;
    let c = r - rr * (p[0] + rr * (p[1] + rr * (p[2] + rr * (p[3] + rr * p[4]))));
    let y = 1.0 + (r * c / (2.0 - c) - lo + hi);
    if k == 0 {
        y
    } else {
        // 2^k, k in [-1021, 1022], from its biased exponent
        y * f64::from_bits(((k + 1023) as u64) << 52)
    }
}

/// Natural logarithm, bit-identical to `libm::log`: for positive normal finite x, fdlibm's
/// reduction x = 2^k m with m in [sqrt(2)/2, sqrt(2)) from the bits and its polynomial in
/// s = (m - 1)/(m + 1), inlined; other inputs (zero, subnormal, negative, infinite, NaN) call
/// `libm::log`.
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..f64::INFINITY).contains(&x) {
        return libm::log(x);
    }
    let ui = x.to_bits();
    // the high word's offset moves the cut between exponents from 1 to sqrt(2) (fdlibm)
    let hx = ((ui >> 32) as u32) + (0x3ff0_0000 - 0x3fe6_a09e);
    let k = ((hx >> 20) as i32) - 0x3ff;
    let hx = (hx & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits(((hx as u64) << 32) | (ui & 0xffff_ffff));
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let g = &LOG_LG;
    let t1 = w * (g[1] + w * (g[3] + w * g[5]));
    let t2 = z * (g[0] + w * (g[2] + w * (g[4] + w * g[6])));
    let r = t2 + t1;
    let dk = k as f64;
    s * (hfsq + r) + dk * LN2_LO - hfsq + f + dk * LN2_HI
}

/// Arc cosine through `libm`.
#[inline(always)]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// Cosine through `libm`.
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// Floating remainder `x mod y` (exact in IEEE 754).
#[inline(always)]
pub fn fmod(x: f64, y: f64) -> f64 {
    libm::fmod(x, y)
}

/// sqrt(|x|) * sgn(x): the signed square root of the orifice law.
#[inline(always)]
pub fn signed_sqrt(x: f64) -> f64 {
    if x >= 0.0 { sqrt(x) } else { -sqrt(-x) }
}

/// sqrt(|x|) * sgn(x) with a laminar core: for |x| < p (p > 0) the odd cubic
/// sqrt(p) * (5u - u^3) / 4, u = x / p, which matches the root's value and slope at |x| = p and
/// has the finite slope 5 / (4 sqrt(p)) at zero. `sqrt_p` is sqrt(p), precomputed. With p = 0
/// this is exactly [`signed_sqrt`].
#[inline(always)]
pub fn signed_sqrt_laminar(x: f64, p: f64, sqrt_p: f64) -> f64 {
    if x < p && x > -p {
        let u = x / p;
        sqrt_p * (5.0 * u - u * u * u) * 0.25
    } else {
        signed_sqrt(x)
    }
}

/// The slope of [`signed_sqrt_laminar`]: 1 / (2 sqrt|x|) outside the core, sqrt(p) (5 - 3u^2) /
/// (4p) inside it. With p = 0 the slope at |x| < 1 Pa is taken at 1 Pa (it is infinite at 0).
#[inline(always)]
pub fn signed_sqrt_laminar_slope(x: f64, p: f64, sqrt_p: f64) -> f64 {
    if x < p && x > -p {
        let u = x / p;
        sqrt_p * (5.0 - 3.0 * u * u) * 0.25 / p
    } else {
        let a = if x >= 0.0 { x } else { -x };
        0.5 / sqrt(if a > 1.0 { a } else { 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic uniform sample in [0, 1) (64-bit LCG, Knuth's MMIX constants).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn exp_is_libm_bit_for_bit() {
        let mut st = 1;
        for i in 0..600_000 {
            let x = match i % 3 {
                // the whole range, overflow and underflow included
                0 => (uniform(&mut st) * 2.0 - 1.0) * 760.0,
                // densely where Eq 2.10 puts it: ln(P/P0)/gamma + (P0-P)/beta, about -12 .. 13
                1 => (uniform(&mut st) * 2.0 - 1.0) * 20.0,
                // small arguments, across the 2^-28 and ln 2 / 2 case limits
                _ => (uniform(&mut st) * 2.0 - 1.0) * libm::exp2(-30.0 * uniform(&mut st)),
            };
            assert!(same(exp(x), libm::exp(x)), "exp({x:e}) = {:e}, libm {:e}", exp(x), libm::exp(x));
        }
        let ln2 = core::f64::consts::LN_2;
        for x in [
            0.0,
            -0.0,
            1e-300,
            3.7e-9,
            0.5 * ln2,
            -0.5 * ln2,
            1.5 * ln2,
            -1.5 * ln2,
            708.39,
            -708.39,
            708.4,
            709.0,
            -745.0,
            710.0,
            -800.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            for x in [x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits().saturating_sub(1))] {
                assert!(same(exp(x), libm::exp(x)), "exp({x:e})");
            }
        }
    }

    #[test]
    fn ln_is_libm_bit_for_bit() {
        let mut st = 7;
        for i in 0..600_000 {
            let x = match i % 3 {
                // log-uniform over the normal floats
                0 => libm::exp((uniform(&mut st) * 2.0 - 1.0) * 708.0),
                // P/P0 over the model's pressures: 1 Pa / 200 kPa .. 1e10 Pa / 50 kPa
                1 => libm::exp(libm::log(5e-6) + uniform(&mut st) * (libm::log(2e5) - libm::log(5e-6))),
                // near 1 and around the sqrt(2) cut
                _ => [1.0, core::f64::consts::SQRT_2][i % 2] * (1.0 + (uniform(&mut st) * 2.0 - 1.0) * 1e-3),
            };
            assert!(same(ln(x), libm::log(x)), "ln({x:e}) = {:e}, libm {:e}", ln(x), libm::log(x));
        }
        for x in [1.0, 2.0, 0.5, f64::MIN_POSITIVE, f64::MAX, 0.0, -0.0, 1e-310, -1.0, f64::INFINITY, f64::NAN] {
            for x in [x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits().saturating_sub(1))] {
                assert!(same(ln(x), libm::log(x)), "ln({x:e})");
            }
        }
    }
}
