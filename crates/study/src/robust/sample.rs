//! The builds of a robust study: Owen-scrambled Sobol points (`sobol_burley`, seeded) mapped per
//! key onto its tolerance, all drawn up front so no draw depends on the thread that runs it.

use super::spec::{Dist, Tolerance};
use softswitch_core::Case;
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::keys::spec as key_spec;

/// Largest Sobol dimension `sobol_burley` 0.5 offers (its crate docs: 256 dimensions).
pub const MAX_DIMENSION: usize = 256;

/// Polynomial coefficients of Acklam's rational approximation of the normal quantile
/// (P. J. Acklam, "An algorithm for computing the inverse normal cumulative distribution
/// function", 2003; relative error below 1.15e-9 before the refinement step).
const A: [f64; 6] = [
    -3.969683028665376e+01,
    2.209460984245205e+02,
    -2.759285104469687e+02,
    1.38357751867269e+02,
    -3.066479806614716e+01,
    2.506628277459239e+00,
];
const B: [f64; 5] = [
    -5.447609879822406e+01,
    1.615858368580409e+02,
    -1.556989798598866e+02,
    6.680131188771972e+01,
    -1.328068155288572e+01,
];
const C: [f64; 6] = [
    -7.784894002430293e-03,
    -3.223964580411365e-01,
    -2.400758277161838e+00,
    -2.549732539343734e+00,
    4.374664141464968e+00,
    2.938163982698783e+00,
];
const D: [f64; 4] = [7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00];
/// Where Acklam's central region ends (his `p_low`).
const P_LOW: f64 = 0.02425;

/// The standard normal CDF, Φ(z) = erfc(-z/√2)/2 (libm's erfc, for the same bits on every target).
pub fn norm_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / core::f64::consts::SQRT_2)
}

/// The standard normal quantile Φ⁻¹(p) for 0 < p < 1: Acklam's approximation refined by one
/// Halley step on Φ (the refinement Acklam gives), close to full double precision.
pub fn norm_quantile(p: f64) -> f64 {
    if p.is_nan() || p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let x = if p < P_LOW {
        tail((-2.0 * libm::log(p)).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * libm::log(1.0 - p)).sqrt())
    };
    // one Halley step: e = Φ(x) - p, u = e √(2π) exp(x²/2)
    let e = norm_cdf(x) - p;
    let u = e * (2.0 * core::f64::consts::PI).sqrt() * libm::exp(0.5 * x * x);
    let refined = x - u / (1.0 + 0.5 * x * u);
    if refined.is_finite() { refined } else { x }
}

/// The Sobol dimension of a key: its place in `softswitch keys`, so two files with the same
/// toleranced keys draw the same unit-cube points whatever order they list them in.
pub fn dimension(key: &str) -> Option<usize> {
    PARAM_SPECS.iter().position(|s| s.key == key).filter(|&d| d < MAX_DIMENSION)
}

/// The unit-cube coordinate of build `build` for key `key` (seeded Owen-scrambled Sobol).
pub fn unit(build: usize, key: &str, seed: u32) -> f64 {
    let d = dimension(key).unwrap_or(0) as u32;
    f64::from(sobol_burley::sample(build as u32, d, seed))
}

/// Map a unit coordinate `u` in [0, 1) onto a tolerance (key units). Uniform: linear over the
/// band; normal: inverse CDF of the normal truncated to the key's range; values: `floor(u n)`.
pub fn map(t: &Tolerance, u: f64) -> f64 {
    match &t.dist {
        Dist::Uniform { half } => {
            if *half == 0.0 {
                t.nominal
            } else {
                // inside the key's range (checked at parse time); the clamp only guards rounding
                let (lo, hi) = t.spec().map_or((f64::NEG_INFINITY, f64::INFINITY), |s| (s.min, s.max));
                (t.nominal + half * (2.0 * u - 1.0)).clamp(lo, hi)
            }
        }
        Dist::Normal { sigma } => {
            if *sigma == 0.0 {
                return t.nominal;
            }
            let (lo, hi) = t.spec().map_or((f64::NEG_INFINITY, f64::INFINITY), |s| (s.min, s.max));
            let (pa, pb) = (norm_cdf((lo - t.nominal) / sigma), norm_cdf((hi - t.nominal) / sigma));
            // keep p inside (0, 1): the quantile of 0 or 1 is infinite
            let p = (pa + u * (pb - pa)).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON);
            (t.nominal + sigma * norm_quantile(p)).clamp(lo, hi)
        }
        Dist::Values(v) => {
            let n = v.len();
            let i = ((u * n as f64).floor() as usize).min(n.saturating_sub(1));
            v.get(i).copied().unwrap_or(t.nominal)
        }
    }
}

/// Every build's unit-cube point: `units[build][tolerance]`, each coordinate in [0, 1). These
/// are the common random numbers: `optimize` draws them once and maps them around each
/// searched design ([`map`] of [`Tolerance::around`](super::spec::Tolerance::around)).
pub fn draw_units(tolerances: &[Tolerance], n: usize, seed: u32) -> Vec<Vec<f64>> {
    (0..n).map(|b| tolerances.iter().map(|t| unit(b, &t.key, seed)).collect()).collect()
}

/// Every build's values (key units): `draws[build][tolerance]`.
pub fn draw(tolerances: &[Tolerance], n: usize, seed: u32) -> Vec<Vec<f64>> {
    draw_units(tolerances, n, seed)
        .iter()
        .map(|u| tolerances.iter().zip(u).map(|(t, &x)| map(t, x)).collect())
        .collect()
}

/// The case with key `key` at `x` (key units); the design's own SI value is kept when `x` is its
/// nominal value, so a zero-width tolerance gives exactly the nominal design.
pub fn with_value(case: &mut Case, key: &str, nominal: Option<f64>, x: f64) {
    if nominal == Some(x) {
        return;
    }
    if let Some(s) = key_spec(key) {
        (s.set)(case, x * s.scale);
    }
}

/// The `p` quantile (0..1) of sorted values, linear between order statistics (Hyndman and Fan's
/// type 7, the default of R and numpy).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tol(key: &str, dist: Dist) -> Tolerance {
        let s = softswitch_core::keys::spec(key).unwrap();
        Tolerance { key: key.into(), unit: s.unit, nominal: 27.3, dist, written: String::new(), share: None }
    }

    #[test]
    fn draws_are_deterministic_for_a_seed_and_differ_between_seeds() {
        let t = vec![tol("preload_n", Dist::Uniform { half: 5.0 }), tol("piston_mass_g", Dist::Normal { sigma: 1.0 })];
        assert_eq!(draw(&t, 16, 7), draw(&t, 16, 7));
        assert_ne!(draw(&t, 16, 7), draw(&t, 16, 8));
        // a prefix of a longer run: build i does not depend on how many builds are drawn
        assert_eq!(draw(&t, 8, 7)[..], draw(&t, 16, 7)[..8]);
    }

    #[test]
    fn uniform_marginals_stay_in_their_band_and_fill_it() {
        let t = vec![tol("preload_n", Dist::Uniform { half: 5.0 })];
        let d = draw(&t, 256, 3);
        let xs: Vec<f64> = d.iter().map(|b| b[0]).collect();
        assert!(xs.iter().all(|&x| (22.3..=32.3).contains(&x)), "{xs:?}");
        // space filling: every tenth of the band gets 256/10 ± 3 points (Sobol, not random)
        for k in 0..10 {
            let lo = 22.3 + k as f64;
            let n = xs.iter().filter(|&&x| x >= lo && x < lo + 1.0).count();
            assert!((22..=29).contains(&n), "bin {k}: {n}");
        }
    }

    #[test]
    fn values_are_picked_equally_and_zero_width_is_the_nominal() {
        let t = vec![
            tol("preload_n", Dist::Values(vec![1.0, 2.0, 3.0, 4.0])),
            tol("piston_mass_g", Dist::Uniform { half: 0.0 }),
        ];
        let d = draw(&t, 64, 1);
        for v in [1.0, 2.0, 3.0, 4.0] {
            assert_eq!(d.iter().filter(|b| b[0] == v).count(), 16, "{v}");
        }
        assert!(d.iter().all(|b| b[1] == 27.3));
    }

    #[test]
    fn the_normal_quantile_matches_known_values() {
        // Φ⁻¹ at 0.5, 0.975, 0.995, 0.8413447460685429 (Φ(1)) and 1e-10 (tables, e.g. Abramowitz & Stegun 26.2)
        let cases = [
            (0.5, 0.0),
            (0.975, 1.959963984540054),
            (0.995, 2.5758293035489004),
            (0.8413447460685429, 1.0),
            (1e-10, -6.361340902404056),
        ];
        for (p, z) in cases {
            let q = norm_quantile(p);
            assert!((q - z).abs() < 1e-9 * z.abs().max(1.0), "Φ⁻¹({p}) = {q}, expected {z}");
        }
        for z in [-3.0, -0.5, 0.25, 2.0] {
            assert!((norm_quantile(norm_cdf(z)) - z).abs() < 1e-12, "{z}");
        }
    }

    #[test]
    fn a_truncated_normal_stays_in_the_key_range() {
        let mut t = tol("preload_n", Dist::Normal { sigma: 50.0 });
        t.nominal = 1.0;
        let s = t.spec().unwrap();
        let d = draw(std::slice::from_ref(&t), 128, 2);
        assert!(d.iter().all(|b| b[0] >= s.min && b[0] <= s.max));
    }
}
