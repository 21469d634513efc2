//! The analytic Jacobian ([`Model::jacobian`]) against central differences of the right-hand
//! side, at states along adaptive runs of presets that cover every flow path (free and held
//! piston, lock port with and without the internal port in series, both check valves).
#![cfg(feature = "preset")]

use softswitch_core::model::Model;
use softswitch_core::preset::load;
use softswitch_core::simulate::{Observer, Sample};
use softswitch_core::solver::adaptive::{self, Options};
use softswitch_core::state::State;
use std::path::PathBuf;

struct Collect(Vec<(f64, State)>, u64);

impl Observer for Collect {
    fn observe(&mut self, s: &Sample) {
        self.1 += 1;
        if self.1 % 7 == 0 {
            self.0.push((s.t, *s.state));
        }
    }
}

fn check(name: &str) -> usize {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(format!("{name}.toml"));
    let case = load(&p).unwrap_or_else(|e| panic!("{e}")).case;
    let opts = Options::from_case(&case);
    let mut states = Collect(Vec::new(), 0);
    adaptive::simulate_with(&case, &opts, &mut states).unwrap();
    let mut model = Model::new(&case).unwrap();
    model.c.laminar_pressure = opts.laminar_pressure;
    model.c.sqrt_laminar_pressure = opts.laminar_pressure.sqrt();
    let c = &model.c;
    let p = c.load_pressure;
    let nominal = [
        c.spool_stroke,
        p,
        p,
        c.max_displacement,
        c.max_displacement / 1e-3,
        c.load_disc.max_lift,
        c.load_disc.max_lift / 1e-3,
        c.tank_disc.max_lift,
        c.tank_disc.max_lift / 1e-3,
    ];
    let mut checked = 0;
    for (t, y) in &states.0 {
        let j = model.jacobian(y);
        let y0 = y.to_array();
        // central, forward and backward differences: at a kink (a stop, a leakage length's branch,
        // the lock port edge) the analytic derivative is the one of the branch the state is on,
        // which one of the one-sided differences sees
        let mut diffs = [[[0.0; State::LEN]; State::LEN]; 3];
        let f0 = model.rhs(*t, y).0.to_array();
        for col in 1..State::LEN {
            let d = 1e-7 * nominal[col].max(y0[col].abs());
            let (mut up, mut down) = (y0, y0);
            up[col] += d;
            down[col] -= d;
            let fu = model.rhs(*t, &State::from_array(up)).0.to_array();
            let fdn = model.rhs(*t, &State::from_array(down)).0.to_array();
            for row in 0..State::LEN {
                diffs[0][row][col] = (fu[row] - fdn[row]) / (2.0 * d);
                diffs[1][row][col] = (fu[row] - f0[row]) / d;
                diffs[2][row][col] = (f0[row] - fdn[row]) / d;
            }
        }
        // compare in nominal units: entry (r, c) times nominal_c / nominal_r
        for row in 0..State::LEN {
            let scaled = |m: &[[f64; State::LEN]; State::LEN], col: usize| m[row][col] * nominal[col] / nominal[row];
            let row_max = (0..State::LEN).map(|col| scaled(&diffs[0], col).abs()).fold(0.0, f64::max);
            for col in 1..State::LEN {
                let a = scaled(&j, col);
                let close = |m: &[[f64; State::LEN]; State::LEN], rel: f64| {
                    let f = scaled(m, col);
                    (a - f).abs() <= rel * f.abs() + 1e-9 * row_max + 1e-9
                };
                // a strongly curved entry (the lock port just open): the derivative lies between the
                // one-sided differences
                let (fw, bw) = (scaled(&diffs[1], col), scaled(&diffs[2], col));
                let between = a >= fw.min(bw) - 1e-9 && a <= fw.max(bw) + 1e-9;
                assert!(
                    close(&diffs[0], 1e-4) || close(&diffs[1], 2e-4) || close(&diffs[2], 2e-4) || between,
                    "{name} at t = {t}: d f[{row}] / d y[{col}]: analytic {} against differences {} / {} / {}\nstate {y}",
                    j[row][col],
                    diffs[0][row][col],
                    diffs[1][row][col],
                    diffs[2][row][col]
                );
            }
        }
        checked += 1;
    }
    checked
}

#[test]
fn analytic_jacobian_matches_differences_on_the_baseline() {
    assert!(check("baseline") > 100);
}

#[test]
fn analytic_jacobian_matches_differences_with_the_internal_port_in_series() {
    assert!(check("updated-3") > 100);
}

#[test]
fn analytic_jacobian_matches_differences_on_the_design_and_control_circuits() {
    assert!(check("design") > 100);
    assert!(check("control") > 50);
}
