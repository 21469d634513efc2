//! The work a study did, counted: simulations, periods, solver steps, Jacobians and LU
//! factorisations. Every row of a simulated circuit carries its point's counts (the `work_*`
//! columns) and every summary gives their totals and means per point, so a change of method
//! shows up as a change of work, not only of wall time.

use serde::{Deserialize, Serialize};
use softswitch_core::simulate::Outcome;

/// Work counters of one point, or summed over many.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Work {
    /// Runs to cyclic steady state (a target-flow-duty search makes several per point).
    pub simulations: u64,
    /// Periods simulated over those runs.
    pub periods: u64,
    /// Solver steps: accepted steps plus the steps of the thesis solver's step check (a rerun at twice its step).
    pub steps: u64,
    /// Jacobian evaluations (adaptive solver; 0 for the thesis Euler solver).
    pub jacobians: u64,
    /// LU factorisations (adaptive solver; 0 for the thesis Euler solver).
    pub lu_factorizations: u64,
}

/// The row columns of the counters, in [`Work`] field order.
pub const COLUMNS: [&str; 5] =
    ["work_simulations", "work_periods", "work_steps", "work_jacobians", "work_lu_factorizations"];

impl Work {
    /// The work of one run.
    pub fn of_run(o: &Outcome) -> Work {
        Work {
            simulations: 1,
            periods: u64::from(o.report.periods_simulated),
            steps: o.stats.steps + o.stats.check_steps,
            jacobians: o.stats.jacobians,
            lu_factorizations: o.stats.lu_factorizations,
        }
    }

    /// Add `other` to these counts.
    pub fn add(&mut self, other: Work) {
        self.simulations += other.simulations;
        self.periods += other.periods;
        self.steps += other.steps;
        self.jacobians += other.jacobians;
        self.lu_factorizations += other.lu_factorizations;
    }

    /// The sum of many.
    pub fn sum(all: impl IntoIterator<Item = Work>) -> Work {
        let mut w = Work::default();
        for x in all {
            w.add(x);
        }
        w
    }

    /// The counts in [`COLUMNS`] order.
    pub fn values(&self) -> [u64; 5] {
        [self.simulations, self.periods, self.steps, self.jacobians, self.lu_factorizations]
    }

    /// The row cells of these counts.
    pub fn cells(&self) -> Vec<(String, String)> {
        COLUMNS.iter().zip(self.values()).map(|(c, v)| (c.to_string(), v.to_string())).collect()
    }

    /// Counts read from a row's cells (`cell(column)`; a missing or unreadable cell counts 0).
    pub fn from_cells<'a>(cell: impl Fn(&str) -> Option<&'a str>) -> Work {
        let n = |c: &str| cell(c).and_then(|t| t.parse::<u64>().ok()).unwrap_or(0);
        Work {
            simulations: n(COLUMNS[0]),
            periods: n(COLUMNS[1]),
            steps: n(COLUMNS[2]),
            jacobians: n(COLUMNS[3]),
            lu_factorizations: n(COLUMNS[4]),
        }
    }

    /// One summary sentence: the totals over `points` points, the means per point and the
    /// periods per simulation.
    pub fn sentence(&self, points: usize) -> String {
        let per = |v: u64| if points == 0 { 0.0 } else { v as f64 / points as f64 };
        let per_sim = if self.simulations == 0 { 0.0 } else { self.periods as f64 / self.simulations as f64 };
        format!(
            "Work: {} simulations, {} periods, {} solver steps, {} Jacobians, {} LU factorisations over {points} \
             points; per point {:.2} simulations, {:.2} periods, {:.0} steps, {:.0} Jacobians, {:.0} LU \
             factorisations; {:.2} periods per simulation.",
            self.simulations,
            self.periods,
            self.steps,
            self.jacobians,
            self.lu_factorizations,
            per(self.simulations),
            per(self.periods),
            per(self.steps),
            per(self.jacobians),
            per(self.lu_factorizations),
            per_sim
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_read_back_from_their_cells_and_add() {
        let w = Work { simulations: 3, periods: 4, steps: 500, jacobians: 7, lu_factorizations: 9 };
        let cells = w.cells();
        let back = Work::from_cells(|c| cells.iter().find(|(k, _)| k == c).map(|(_, v)| v.as_str()));
        assert_eq!(back, w);
        let two = Work::sum([w, back]);
        assert_eq!(two.values(), [6, 8, 1000, 14, 18]);
        assert!(two.sentence(2).contains("per point 3.00 simulations, 4.00 periods"), "{}", two.sentence(2));
        assert!(two.sentence(2).contains("1.33 periods per simulation"), "{}", two.sentence(2));
    }
}
