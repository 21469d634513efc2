//! One case run at one set of parameter values: its efficiency, flow duty, spike and verdict,
//! and the model's signals at the sample times of the case's time series.

use super::spec::{CalibrateSpec, Protocol, SIGNALS};
use crate::runner::{Stop, StopWhen};
use crate::spike::SpikeObserver;
use crate::sweep::exec::{DutyGuess, find_duty};
use crate::sweep::spec::Target;
use crate::work::Work;
use serde::{Deserialize, Serialize};
use softswitch_core::RunReport;
use softswitch_core::metrics::Verdict;
use softswitch_core::simulate::{Observer, Sample, simulate_with};
use softswitch_core::trace::TraceRow;

/// Tolerance of the flow-duty protocol's duty search in a calibration (fraction, 0.002
/// percentage points): 25 times tighter than `reproduce`'s, so that the search's own scatter
/// (efficiency moves with the duty found, 1-2 points per point of flow duty near 30 %, Fig 4.13)
/// stays near 0.004 points, well below the 0.1 points and more a finite-difference step of a
/// parameter makes (our choice).
pub const FLOW_DUTY_TOLERANCE: f64 = 2e-5;

/// What the model gives for one case at one set of parameter values: with the instrument model
/// on (`instrument = true`), the figures as the rig's instruments read them (`as_measured`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseRun {
    /// Command duty run (the preset's, or the one re-solved by the flow-duty protocol).
    pub duty: f64,
    /// Efficiency (Eq 4.1), fraction.
    pub efficiency: f64,
    /// Flow duty, fraction.
    pub flow_duty: f64,
    /// Switched-volume pressure spike (Table 4.3's measure), Pa.
    pub spike_pa: Option<f64>,
    /// The run's verdict (`None` for a failed run).
    pub verdict: Option<Verdict>,
    /// Whether the run passed every validity check.
    pub valid: bool,
    /// Per time series of the case, per fitted column: the model's values at the samples, SI.
    pub series: Vec<Vec<Vec<f64>>>,
    /// Why the run (or its duty search) failed; the figures above are then meaningless.
    pub error: Option<String>,
    /// The runs made.
    pub work: Work,
}

impl CaseRun {
    /// Whether the run gave figures.
    pub fn ok(&self) -> bool {
        self.error.is_none()
    }
}

/// The case `i` of `spec` with the parameters at `x` (key units, in the order of
/// `spec.parameters`).
pub fn case_at(spec: &CalibrateSpec, i: usize, x: &[f64]) -> softswitch_core::Case {
    let mut case = spec.cases[i].case;
    for (p, v) in spec.parameters.iter().zip(x) {
        (p.spec.set)(&mut case, v * p.spec.scale);
    }
    case
}

/// Run case `i` of `spec` at parameter values `x` (key units) under the spec's protocol; the
/// flow-duty protocol's search starts at `memory` (the duty found for this case at nearby
/// parameter values) or, without it, at the case's own command duty. The search lands on the
/// same grid duty from either start wherever flow duty is monotone near the target
/// ([`find_duty`]), so memory saves runs, not answers.
pub fn run_case(spec: &CalibrateSpec, i: usize, x: &[f64], stop: Stop, memory: Option<f64>) -> CaseRun {
    let data = &spec.cases[i];
    let mut case = case_at(spec, i, x);
    let work = std::cell::Cell::new(Work::default());
    let failed = |e: String, work: Work| CaseRun { error: Some(e), work, ..CaseRun::default() };
    if let (Protocol::FlowDuty, Some(fd)) = (spec.protocol, data.flow_duty) {
        let target = Target::new(fd, FLOW_DUTY_TOLERANCE);
        let guess = DutyGuess { duty: memory.unwrap_or(case.params.duty), slope: None };
        match find_duty(&case, &target, stop, Some(guess), &work) {
            Ok(f) => case.params.duty = f.duty,
            Err(e) => return failed(format!("flow duty {:.1} % not reached: {e}", fd * 100.0), work.get()),
        }
    }
    let mut obs = CalibrationObserver {
        spike: SpikeObserver::default(),
        series: spec
            .series
            .iter()
            .filter(|s| s.case == i)
            .map(|s| Sampler::new(s.phase_s.clone(), s.columns.iter().map(|c| c.0).collect(), case.params.period))
            .collect(),
        stop,
    };
    let run = simulate_with(&case, &mut obs);
    let mut w = work.get();
    match run {
        Ok(out) => {
            w.add(Work::of_run(&out));
            let r: &RunReport = &out.report;
            // with the instrument model on, the rig's readings are what the measurements are
            // compared with (section 4.1 computes Eq 4.1 and Table 4.3 from them)
            let (efficiency, flow_duty, spike_pa) = match &r.period.as_measured {
                Some(m) => (m.efficiency, m.flow_duty, Some(m.pressure_spike_pa)),
                None => (r.period.efficiency, r.period.flow_duty, obs.spike.last()),
            };
            CaseRun {
                duty: case.params.duty,
                efficiency,
                flow_duty,
                spike_pa,
                verdict: Some(r.period.verdict),
                valid: r.valid,
                series: obs.series.into_iter().map(|s| s.last).collect(),
                error: None,
                work: w,
            }
        }
        Err(e) => {
            w.simulations += 1;
            failed(e.to_string(), w)
        }
    }
}

/// The spike observer plus one sampler per time series of the case, and the caller's stop.
struct CalibrationObserver<'a> {
    spike: SpikeObserver,
    series: Vec<Sampler>,
    stop: Stop<'a>,
}

impl Observer for CalibrationObserver<'_> {
    fn observe(&mut self, s: &Sample) {
        self.spike.observe(s);
        if !self.series.is_empty() {
            let row = TraceRow::from_sample(s);
            let signals = [row.p_switch, row.x_piston, row.q_pump, row.q_valve_load];
            for sampler in &mut self.series {
                sampler.observe(s.period, s.phase, &signals);
            }
        }
    }

    fn period_done(&mut self, period: u32, report: &RunReport) {
        self.spike.period_done(period, report);
        for s in &mut self.series {
            s.period_done();
        }
    }

    fn stop_requested(&mut self) -> bool {
        StopWhen(self.stop).stop_requested()
    }
}

/// The model's signals at given phases of each period, linearly interpolated between the
/// solver's steps (the thesis Euler's fixed steps, the adaptive solver's accepted steps).
struct Sampler {
    phases: Vec<f64>,
    columns: Vec<usize>,
    period_s: f64,
    /// The previous step: (period, phase, the four signals of [`SIGNALS`]).
    prev: Option<(u32, f64, [f64; 4])>,
    /// Next sample to fill in the current period.
    next: usize,
    current: Vec<Vec<f64>>,
    last: Vec<Vec<f64>>,
}

impl Sampler {
    fn new(phases: Vec<f64>, columns: Vec<usize>, period_s: f64) -> Self {
        let n = columns.len();
        Sampler {
            phases,
            columns,
            period_s,
            prev: None,
            next: 0,
            current: vec![Vec::new(); n],
            last: vec![Vec::new(); n],
        }
    }

    fn observe(&mut self, period: u32, phase: f64, signals: &[f64; SIGNALS.len()]) {
        if let Some((p0, mut ph0, s0)) = self.prev {
            if p0 != period {
                ph0 -= self.period_s;
            }
            while self.next < self.phases.len() && self.phases[self.next] <= phase {
                let t = self.phases[self.next];
                let w = if phase > ph0 { ((t - ph0) / (phase - ph0)).clamp(0.0, 1.0) } else { 1.0 };
                for (c, &k) in self.columns.iter().enumerate() {
                    self.current[c].push(s0[k] + w * (signals[k] - s0[k]));
                }
                self.next += 1;
            }
        }
        self.prev = Some((period, phase, *signals));
    }

    /// A period ended: samples after its last step take the last step's values.
    fn period_done(&mut self) {
        if let Some((_, _, s)) = self.prev {
            while self.next < self.phases.len() {
                for (c, &k) in self.columns.iter().enumerate() {
                    self.current[c].push(s[k]);
                }
                self.next += 1;
            }
        }
        self.last = std::mem::replace(&mut self.current, vec![Vec::new(); self.columns.len()]);
        self.next = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples between steps are interpolated; a sample at phase 0 falls between the previous
    /// period's last step and the new period's first; samples past the last step take its values.
    #[test]
    fn the_sampler_interpolates_within_and_across_periods() {
        let mut s = Sampler::new(vec![0.0, 0.25, 0.95], vec![0, 3], 1.0);
        let sig = |v: f64| [v, 0.0, 0.0, 10.0 * v];
        s.observe(0, 0.5, &sig(5.0));
        s.observe(0, 0.9, &sig(9.0));
        s.period_done();
        s.observe(1, 0.1, &sig(1.0));
        s.observe(1, 0.5, &sig(5.0));
        s.period_done();
        // phase 0 lies between 0.9 - 1.0 = -0.1 (value 9) and 0.1 (value 1): halfway, 5
        assert_eq!(s.last[0].len(), 3);
        assert!((s.last[0][0] - 5.0).abs() < 1e-12, "{:?}", s.last);
        assert!((s.last[0][1] - 2.5).abs() < 1e-12, "{:?}", s.last);
        assert_eq!(s.last[0][2], 5.0, "past the last step: its value");
        assert!((s.last[1][1] - 25.0).abs() < 1e-12, "second column scaled: {:?}", s.last);
    }
}
