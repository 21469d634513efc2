//! Rosenbrock (and W-) formulas of up to six stages in the transformed form of Hairer and Wanner
//! (Solving ODEs II, section IV.7), which needs no matrix-vector product with the Jacobian:
//!
//! (I / (h gamma) - J) u_i = f(y0 + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j,
//! y1 = y0 + sum m_i u_i, error estimate sum e_i u_i.
//!
//! The coefficient sets are the published ones; [`Tableau::from_classical`] converts the
//! classical (alpha_ij, gamma_ij, b, b_hat) form, and the tests check the order conditions.

// Triangular matrix algebra reads best with the indices of the formulas.
#![allow(clippy::needless_range_loop)]
// Coefficients are written with the digits they were published with.
#![allow(clippy::excessive_precision)]

/// Largest number of stages.
pub const MAX_STAGES: usize = 6;

type Row = [f64; MAX_STAGES];
type Square = [[f64; MAX_STAGES]; MAX_STAGES];

/// A Rosenbrock formula in transformed form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tableau {
    /// Number of stages s.
    pub stages: usize,
    /// The diagonal coefficient gamma (the same in every stage).
    pub gamma: f64,
    /// Stage points: `Y_i = y0 + sum_{j<i} a[i][j] u_j`.
    pub a: Square,
    /// Stage couplings `c[i][j]` (divided by h in the stage equation).
    pub c: Square,
    /// Weights of the solution.
    pub m: Row,
    /// Weights of the error estimate (solution minus embedded solution).
    pub e: Row,
    /// Whether stage i needs a new right-hand side (false: its point equals stage i-1's).
    pub new_f: [bool; MAX_STAGES],
    /// Order of the solution.
    pub order: u32,
    /// Order of the embedded solution (the step controller uses err^(-1/(order_low+1))).
    pub order_low: u32,
    /// A W-method keeps its order with any approximation of the Jacobian, so the Jacobian may be
    /// reused over steps; otherwise it must be exact (re-evaluated every step).
    pub w_method: bool,
}

/// Invert a lower-triangular s x s matrix.
fn invert_lower(g: &Square, s: usize) -> Square {
    let mut inv = [[0.0; MAX_STAGES]; MAX_STAGES];
    for i in 0..s {
        inv[i][i] = 1.0 / g[i][i];
        for j in (0..i).rev() {
            let mut sum = 0.0;
            for k in j..i {
                sum += g[i][k] * inv[k][j];
            }
            inv[i][j] = -sum / g[i][i];
        }
    }
    inv
}

impl Tableau {
    /// From the classical form: stage abscissae matrix alpha (strictly lower), the lower
    /// triangular gamma matrix `g` with `gamma` on its diagonal, weights b and embedded b_hat.
    /// a = alpha G^-1, c = diag(1/gamma) - G^-1, m = b G^-1, e = (b - b_hat) G^-1.
    #[allow(clippy::too_many_arguments)]
    pub fn from_classical(
        stages: usize,
        alpha: &Square,
        g: &Square,
        b: &Row,
        b_hat: &Row,
        order: u32,
        order_low: u32,
        w_method: bool,
    ) -> Self {
        let s = stages;
        let gi = invert_lower(g, s);
        let mut t = Tableau {
            stages,
            gamma: g[0][0],
            a: [[0.0; MAX_STAGES]; MAX_STAGES],
            c: [[0.0; MAX_STAGES]; MAX_STAGES],
            m: [0.0; MAX_STAGES],
            e: [0.0; MAX_STAGES],
            new_f: [true; MAX_STAGES],
            order,
            order_low,
            w_method,
        };
        for i in 0..s {
            for j in 0..i {
                let mut sum = 0.0;
                for k in j..i {
                    sum += alpha[i][k] * gi[k][j];
                }
                t.a[i][j] = sum;
                t.c[i][j] = -gi[i][j];
            }
            for k in i..s {
                t.m[i] += b[k] * gi[k][i];
                t.e[i] += (b[k] - b_hat[k]) * gi[k][i];
            }
        }
        for i in 1..s {
            t.new_f[i] = (0..i).any(|j| alpha[i][j] != alpha[i - 1][j]);
        }
        t
    }

    /// Back to the classical form (alpha, G, b, b_hat): G = (diag(1/gamma) - c)^-1, alpha = a G,
    /// b = m G, b_hat = b - e G.
    pub fn to_classical(&self) -> (Square, Square, Row, Row) {
        let s = self.stages;
        let mut gi = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                gi[i][j] = -self.c[i][j];
            }
            gi[i][i] = 1.0 / self.gamma;
        }
        let g = invert_lower(&gi, s);
        let mut alpha = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut b = [0.0; MAX_STAGES];
        let mut b_hat = [0.0; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                for k in j..i {
                    alpha[i][j] += self.a[i][k] * g[k][j];
                }
            }
            for k in i..s {
                b[i] += self.m[k] * g[k][i];
                b_hat[i] -= self.e[k] * g[k][i];
            }
            b_hat[i] += b[i];
        }
        (alpha, g, b, b_hat)
    }
}

/// A 6x6 from a few leading rows.
const fn sq<const R: usize>(rows: [[f64; MAX_STAGES]; R]) -> Square {
    let mut out = [[0.0; MAX_STAGES]; MAX_STAGES];
    let mut i = 0;
    while i < R {
        out[i] = rows[i];
        i += 1;
    }
    out
}

/// ROS34PW2 of Rang and Angermann (BIT 45, 2005): 4 stages, order 3(2), W-method, L-stable,
/// stiffly accurate. Classical coefficients as published.
pub fn ros34pw2() -> Tableau {
    const G: f64 = 4.358_665_215_084_590e-1;
    let alpha = sq([
        [0.0; 6],
        [8.717_330_430_169_180_1e-1, 0.0, 0.0, 0.0, 0.0, 0.0],
        [8.445_706_001_536_942_3e-1, -1.129_906_423_648_418_5e-1, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    ]);
    let g = sq([
        [G, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-8.717_330_430_169_180_1e-1, G, 0.0, 0.0, 0.0, 0.0],
        [-9.033_805_701_304_408_2e-1, 5.418_067_238_809_532_6e-2, G, 0.0, 0.0, 0.0],
        [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 5.452_602_553_351_021_4e-1, G, 0.0, 0.0],
    ]);
    let b = [2.421_238_070_609_534_6e-1, -1.223_250_583_904_514_7, 1.545_260_255_335_102, G, 0.0, 0.0];
    let b_hat = [3.781_090_314_581_936_9e-1, -9.604_229_221_242_317_8e-2, 0.5, 2.179_332_607_542_295e-1, 0.0, 0.0];
    Tableau::from_classical(4, &alpha, &g, &b, &b_hat, 3, 2, true)
}

/// ROS34PW3 of Rang and Angermann (BIT 45, 2005): 4 stages, order 4 with an order-2 embedded
/// solution (order 3 as a
/// W-method), A-stable. Classical coefficients as published.
pub fn ros34pw3() -> Tableau {
    const G: f64 = 1.068_579_021_301_628_9;
    let alpha = sq([
        [0.0; 6],
        [2.515_545_602_062_881_7, 0.0, 0.0, 0.0, 0.0, 0.0],
        [5.077_728_010_314_408_5e-1, 0.75, 0.0, 0.0, 0.0, 0.0],
        [1.395_908_140_427_720_4e-1, -3.311_100_106_541_933_8e-1, 8.204_055_971_271_417_8e-1, 0.0, 0.0, 0.0],
    ]);
    let g = sq([
        [G, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.515_545_602_062_881_7, G, 0.0, 0.0, 0.0, 0.0],
        [-8.799_133_921_710_651_2e-1, -9.601_418_776_619_069_5e-1, G, 0.0, 0.0, 0.0],
        [-4.173_138_937_944_874_1e-1, 4.109_104_703_585_770_3e-1, -1.355_887_320_476_527_6, G, 0.0, 0.0],
    ]);
    let b = [
        2.204_768_128_693_174_7e-1,
        2.782_827_833_118_593_5e-3,
        7.184_478_763_514_006_6e-3,
        7.695_558_805_340_498_9e-1,
        0.0,
        0.0,
    ];
    let b_hat = [3.130_029_728_520_968_8e-1, -2.894_689_524_511_269_2e-1, 9.764_659_795_990_300_3e-1, 0.0, 0.0, 0.0];
    Tableau::from_classical(4, &alpha, &g, &b, &b_hat, 4, 2, true)
}

/// The L-stable 4-stage order-4(3) Rosenbrock method of Hairer and Wanner (the `Ros4` of
/// Sandu et al.'s Rosenbrock suite), transformed form as published; stages 3 and 4 share their
/// point, so 3 right-hand sides per step. Needs the exact Jacobian.
pub fn ros4() -> Tableau {
    let mut t = Tableau {
        stages: 4,
        gamma: 0.572_82,
        a: sq([
            [0.0; 6],
            [2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1.867_943_637_803_922, 0.234_444_971_139_915_6, 0.0, 0.0, 0.0, 0.0],
            [1.867_943_637_803_922, 0.234_444_971_139_915_6, 0.0, 0.0, 0.0, 0.0],
        ]),
        c: sq([
            [0.0; 6],
            [-7.137_615_036_412_31, 0.0, 0.0, 0.0, 0.0, 0.0],
            [2.580_708_087_951_457, 0.651_595_007_644_797_5, 0.0, 0.0, 0.0, 0.0],
            [-2.137_148_994_382_534, -0.321_466_969_123_762_6, -0.694_974_250_178_177_9, 0.0, 0.0, 0.0],
        ]),
        m: [2.255_570_073_418_735, 0.287_049_326_218_679_2, 0.435_317_943_184_018, 1.093_502_252_409_163, 0.0, 0.0],
        e: [
            -0.281_543_193_214_115_5,
            -0.072_761_991_249_389_2,
            -0.108_219_620_149_531_1,
            -1.093_502_252_409_163,
            0.0,
            0.0,
        ],
        new_f: [true, true, true, false, true, true],
        order: 4,
        order_low: 3,
        w_method: false,
    };
    t.new_f[4] = false;
    t.new_f[5] = false;
    t
}

/// RODAS4 of Hairer and Wanner: 6 stages, order 4(3), L-stable, stiffly accurate; transformed
/// form as published (the solution is the last stage point plus u_6, the error estimate u_6).
/// Needs the exact Jacobian.
pub fn rodas4() -> Tableau {
    let a5 = [1.221_224_509_226_641, 6.019_134_481_288_629, 12.537_083_329_320_87, -0.687_886_036_105_895, 0.0, 0.0];
    let mut a6 = a5;
    a6[4] = 1.0;
    Tableau {
        stages: 6,
        gamma: 0.25,
        a: sq([
            [0.0; 6],
            [1.544, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.946_678_528_081_582_6, 0.255_701_169_898_328_4, 0.0, 0.0, 0.0, 0.0],
            [3.314_825_187_068_521, 2.896_124_015_972_201, 0.998_641_913_997_781_7, 0.0, 0.0, 0.0],
            a5,
            a6,
        ]),
        c: sq([
            [0.0; 6],
            [-5.6688, 0.0, 0.0, 0.0, 0.0, 0.0],
            [-2.430_093_356_833_875, -0.206_359_915_709_191_5, 0.0, 0.0, 0.0, 0.0],
            [-0.107_352_905_815_137_5, -9.594_562_251_023_355, -20.470_286_148_096_16, 0.0, 0.0, 0.0],
            [7.496_443_313_967_647, -10.246_804_314_643_52, -33.999_903_528_199_05, 11.708_908_932_061_6, 0.0, 0.0],
            [
                8.083_246_795_921_522,
                -7.981_132_988_064_893,
                -31.521_594_328_743_71,
                16.319_305_431_231_36,
                -6.058_818_238_834_054,
                0.0,
            ],
        ]),
        m: [a6[0], a6[1], a6[2], a6[3], 1.0, 1.0],
        e: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        new_f: [true; 6],
        order: 4,
        order_low: 3,
        w_method: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Classical order conditions up to order 4 (Hairer-Wanner IV, Table 7.1) with
    /// beta = alpha + G; returns the residuals of the conditions of orders 1..=order.
    fn residuals(t: &Tableau, embedded: bool) -> Vec<f64> {
        let (alpha, g, b, b_hat) = t.to_classical();
        let (b, order) = if embedded { (b_hat, t.order_low) } else { (b, t.order) };
        let s = t.stages;
        let gam = t.gamma;
        let beta = |i: usize, j: usize| alpha[i][j] + if j < i { g[i][j] } else { 0.0 };
        let ai: Vec<f64> = (0..s).map(|i| (0..i).map(|j| alpha[i][j]).sum()).collect();
        let bp: Vec<f64> = (0..s).map(|i| (0..i).map(|j| beta(i, j)).sum()).collect();
        let mut r = vec![b.iter().take(s).sum::<f64>() - 1.0];
        if order >= 2 {
            r.push((0..s).map(|i| b[i] * bp[i]).sum::<f64>() - (0.5 - gam));
        }
        if order >= 3 {
            r.push((0..s).map(|i| b[i] * ai[i] * ai[i]).sum::<f64>() - 1.0 / 3.0);
            let mut v = 0.0;
            for i in 0..s {
                for j in 0..i {
                    v += b[i] * beta(i, j) * bp[j];
                }
            }
            r.push(v - (1.0 / 6.0 - gam + gam * gam));
        }
        if order >= 4 {
            r.push((0..s).map(|i| b[i] * ai[i].powi(3)).sum::<f64>() - 0.25);
            let (mut v1, mut v2, mut v3) = (0.0, 0.0, 0.0);
            for i in 0..s {
                for j in 0..i {
                    v1 += b[i] * ai[i] * alpha[i][j] * bp[j];
                    v2 += b[i] * beta(i, j) * ai[j] * ai[j];
                    for k in 0..j {
                        v3 += b[i] * beta(i, j) * beta(j, k) * bp[k];
                    }
                }
            }
            r.push(v1 - (1.0 / 8.0 - gam / 3.0));
            r.push(v2 - (1.0 / 12.0 - gam / 3.0));
            r.push(v3 - (1.0 / 24.0 - gam / 2.0 + 1.5 * gam * gam - gam.powi(3)));
        }
        r
    }

    #[test]
    fn every_tableau_satisfies_its_order_conditions() {
        for (name, t) in [("ros34pw2", ros34pw2()), ("ros34pw3", ros34pw3()), ("ros4", ros4()), ("rodas4", rodas4())] {
            for embedded in [false, true] {
                let r = residuals(&t, embedded);
                let order = if embedded { t.order_low } else { t.order };
                assert_eq!(r.len(), [1, 2, 4, 8][order as usize - 1], "{name}");
                for (k, v) in r.iter().enumerate() {
                    assert!(v.abs() < 1e-9, "{name} (embedded: {embedded}): order condition {k} residual {v:e}");
                }
            }
        }
    }

    #[test]
    fn the_transformation_round_trips() {
        let t = ros34pw2();
        let (alpha, g, b, _) = t.to_classical();
        assert!((alpha[1][0] - 8.717_330_430_169_180_1e-1).abs() < 1e-14);
        assert!((g[3][1] + 1.223_250_583_904_514_7).abs() < 1e-13);
        assert!((b[2] - 1.545_260_255_335_102).abs() < 1e-13);
        // a stiffly accurate method: b equals the last row of beta
        for j in 0..3 {
            assert!((b[j] - (alpha[3][j] + g[3][j])).abs() < 1e-13);
        }
    }

    #[test]
    fn stages_sharing_a_point_share_their_evaluation() {
        assert_eq!(ros4().new_f[..4], [true, true, true, false]);
        assert_eq!(ros34pw2().new_f[..4], [true, true, true, true]);
    }
}
