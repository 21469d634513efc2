//! How each elementary function is computed, so results are bit-identical on every target.
//!
//! Transcendental functions go through the `libm` crate everywhere (platform math libraries
//! differ in the last bit). `sqrt` is correctly rounded by IEEE 754, so the hardware instruction
//! is used: `f64::sqrt` with `std` (one instruction on x86-64 and wasm32). Without `std`, `libm::sqrt`
//! (the SSE2 instruction on x86-64; a correctly rounded software routine elsewhere, since the
//! wasm32 intrinsic is not stable in `core`): the same bits, only slower. The web build uses `std`.
//! The model never calls float methods for these directly.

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

/// e^x through `libm`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// Natural logarithm through `libm`.
#[inline(always)]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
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
