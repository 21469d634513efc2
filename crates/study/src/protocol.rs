//! Section 4.1's comparison protocol: the model run at the measured flow duty.
//!
//! The rig's command duty was adjusted until the flow duty held near 30 % (thesis section 4.1,
//! Table 4.2); at Table 4.2's command duties the model delivers less. This module re-solves the
//! command duty of a case so that the model delivers the flow duty the rig delivered, with the
//! study crate's duty search ([`find_duty`]), and computes the residual statistics of a protocol.
//! It computes only; the table item writes the results.

use crate::sweep::exec::{DutyGuess, Found, find_duty};
use crate::sweep::spec::Target;
use crate::work::Work;
use softswitch_core::Case;

/// Tolerance on the flow duty of the re-solved run (fraction, 0.05 percentage points): half the
/// last digit of the measured flow duties, which Tables 4.1 and 4.2 print to 0.1 %.
pub const TOLERANCE: f64 = 5e-4;

/// One case re-solved to a measured flow duty: the run found, or why the search failed, and the
/// runs it made either way.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The run at the re-solved command duty, or the search's error.
    pub found: Result<Found, String>,
    /// Every run of the search, a failed one's too.
    pub work: Work,
}

/// Thesis section 4.1 (Table 4.2): the command duty at which `case` delivers flow duty
/// `flow_duty` (fraction), found by [`find_duty`] starting from the case's own command duty.
///
/// Starting there is the model's version of what the rig's operator did: adjust the duty from
/// the setting in use until the flow duty matched. Where flow duty is not monotone in duty the
/// search finds the crossing it reaches first from there (docs/reproduce.md).
pub fn at_flow_duty(case: &Case, flow_duty: f64) -> Resolved {
    let target = Target::new(flow_duty, TOLERANCE);
    let work = std::cell::Cell::new(Work::default());
    let guess = DutyGuess { duty: case.params.duty, slope: None };
    let found = find_duty(case, &target, &crate::runner::never, Some(guess), &work);
    Resolved { found, work: work.get() }
}

/// Residual statistics of one protocol over the cases it compares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    /// Cases compared.
    pub n: usize,
    /// Root mean square of model minus measured.
    pub rms: f64,
    /// Mean of model minus measured.
    pub mean: f64,
    /// Largest |model minus measured|.
    pub max_abs: f64,
}

/// The statistics of these residuals, or `None` when there are none.
pub fn stats(residuals: &[f64]) -> Option<Stats> {
    if residuals.is_empty() {
        return None;
    }
    let n = residuals.len();
    let sq: f64 = residuals.iter().map(|r| r * r).sum();
    let mean = residuals.iter().sum::<f64>() / n as f64;
    let max_abs = residuals.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
    Some(Stats { n, rms: (sq / n as f64).sqrt(), mean, max_abs })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preset(name: &str) -> Case {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../presets/{name}.toml"));
        softswitch_core::preset::load(&p).unwrap().case
    }

    #[test]
    fn statistics_of_known_residuals() {
        let s = stats(&[3.0, -4.0]).unwrap();
        assert_eq!(s.n, 2);
        assert!((s.rms - (12.5_f64).sqrt()).abs() < 1e-12, "{s:?}");
        assert!((s.mean + 0.5).abs() < 1e-12, "{s:?}");
        assert_eq!(s.max_abs, 4.0);
        assert_eq!(stats(&[]), None);
    }

    /// The control case (piston locked: a few cheap runs) re-solved to Table 4.1's measured
    /// 30.3 %: the run found delivers it within the tolerance, at a duty other than the preset's
    /// (where the model delivers less), and the search counted every run it made.
    #[test]
    fn the_resolved_run_delivers_the_measured_flow_duty() {
        let case = preset("control");
        let at_command = softswitch_core::simulate::simulate(&case).unwrap().report.period.flow_duty;
        let r = at_flow_duty(&case, 0.303);
        let f = r.found.as_ref().unwrap();
        assert!((f.report.period.flow_duty - 0.303).abs() <= TOLERANCE, "flow duty {}", f.report.period.flow_duty);
        assert!((at_command - 0.303).abs() > TOLERANCE, "the preset already delivers {at_command}");
        assert!(f.duty > case.params.duty, "less flow at the preset's duty, so the duty found is higher");
        assert_eq!(r.work.simulations, u64::from(f.evaluations));
        // the run found is a plain run of the case at that duty
        let mut c = case;
        c.params.duty = f.duty;
        let again = softswitch_core::simulate::simulate(&c).unwrap().report;
        assert_eq!(again.period.flow_duty, f.report.period.flow_duty);
        assert_eq!(again.period.efficiency, f.report.period.efficiency);
    }

    /// A flow duty no command duty reaches is a failed search, with its runs counted.
    #[test]
    fn an_unreachable_flow_duty_fails_with_its_runs_counted() {
        let r = at_flow_duty(&preset("control"), 0.99);
        let e = r.found.as_ref().expect_err("0.99 is out of reach");
        assert!(e.contains("not bracketed"), "{e}");
        assert!(r.work.simulations >= 2, "{:?}", r.work);
    }
}
