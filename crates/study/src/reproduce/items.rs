//! The compute step of each reproduce item: load the presets, run them, and return the typed
//! results the item's writer turns into files (SI units throughout; the writers convert).

use anyhow::anyhow;
use rayon::prelude::*;
use softswitch_core::metrics::{Verdict, internal_port_loss, throttling_efficiency};
use softswitch_core::preset::Preset;
use softswitch_core::simulate::Outcome;
use softswitch_core::{Case, Circuit, Params, RunReport};

use super::{Inputs, Run, Used, all_cases, plain, traced};
use crate::StudyError;
use crate::protocol;

fn one<T>(mut v: Vec<T>) -> Result<T, StudyError> {
    v.pop().ok_or_else(|| anyhow!("no run").into())
}

/// Fig 2.6: the design model at 60 % command duty, traced over two periods.
pub struct Fig26 {
    /// Presets used.
    pub used: Used,
    /// The case run (the design preset at 60 % duty).
    pub case: Case,
    /// The run, traced over its last two periods.
    pub run: Run,
    /// Start time of the first traced period, s.
    pub t0: f64,
    /// Largest geometric load port area over the trace, m^2.
    pub max_area_load: f64,
    /// Largest geometric tank port area over the trace, m^2.
    pub max_area_tank: f64,
}

/// Compute Fig 2.6.
pub fn fig_2_6(inputs: &Inputs) -> Result<Fig26, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, "design")?;
    let mut case = p.case;
    case.params.duty = 0.6;
    let run = one(traced(&[case], 2)?)?;
    let first = run.rows.first().ok_or_else(|| anyhow!("empty trace"))?;
    let t0 = first.t - first.phase;
    let max_area_load = run.rows.iter().map(|r| r.area_load).fold(0.0, f64::max);
    let max_area_tank = run.rows.iter().map(|r| r.area_tank).fold(0.0, f64::max);
    Ok(Fig26 { used, case, run, t0, max_area_load, max_area_tank })
}

/// One preset run as it is, traced over its last period (Figs 2.9, 4.1, 4.2).
pub struct Profile {
    /// Presets used.
    pub used: Used,
    /// The preset's name.
    pub name: String,
    /// The case run.
    pub case: Case,
    /// The run.
    pub run: Run,
}

/// Compute a profile of preset `name` (Fig 2.9: `design`; Fig 4.1: `control`; Fig 4.2: `baseline`).
pub fn profile(inputs: &Inputs, name: &str) -> Result<Profile, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, name)?;
    let case = p.case;
    let run = one(traced(&[case], 1)?)?;
    Ok(Profile { used, name: p.name, case, run })
}

/// Fig 3.7: the energy lost in the internal piston ports per cycle against their area.
pub struct Fig37 {
    /// Presets used.
    pub used: Used,
    /// The case run (the design preset at 60 % duty).
    pub case: Case,
    /// Its report.
    pub report: RunReport,
    /// The designed internal port area (six 2.54 mm holes), m^2.
    pub designed_area: f64,
    /// The loss at the designed area, J per cycle.
    pub loss_designed: f64,
    /// The loss at the spring-blocked area (the case's `internal_port_area`), J per cycle.
    pub loss_blocked: f64,
    /// (area, mm^2; loss, J per cycle) from 10 to 100 mm^2 in 1 mm^2 steps.
    pub curve: Vec<(f64, f64)>,
}

/// Compute Fig 3.7.
pub fn fig_3_7(inputs: &Inputs) -> Result<Fig37, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, "design")?;
    let mut case = p.case;
    case.params.duty = 0.6;
    let report = one(plain(&[case])?)?.report;
    let (rho, cd) = (case.params.density, case.params.discharge_coefficient);
    let hole = 2.54e-3;
    let designed_area = 6.0 * std::f64::consts::PI / 4.0 * hole * hole;
    let loss = |a: f64| internal_port_loss(&report.period, rho, cd, a);
    let mut curve = Vec::new();
    let mut a_mm2 = 10.0;
    while a_mm2 <= 100.0 + 1e-9 {
        curve.push((a_mm2, loss(a_mm2 / 1e6)));
        a_mm2 += 1.0;
    }
    let loss_designed = loss(designed_area);
    let loss_blocked = loss(case.params.internal_port_area);
    Ok(Fig37 { used, case, report, designed_area, loss_designed, loss_blocked, curve })
}

/// Several presets, each as it is, traced over the last period (Figs 4.3-4.7, Table 4.3).
pub struct Cases {
    /// Presets used.
    pub used: Used,
    /// Preset names, in order.
    pub names: Vec<&'static str>,
    /// The presets.
    pub presets: Vec<Preset>,
    /// Their cases.
    pub cases: Vec<Case>,
    /// Their runs.
    pub runs: Vec<Run>,
}

fn traced_cases(inputs: &Inputs, names: Vec<&'static str>) -> Result<Cases, StudyError> {
    let mut used = Used::default();
    let (presets, cases) = used.load_all(inputs, &names)?;
    let runs = traced(&cases, 1)?;
    Ok(Cases { used, names, presets, cases, runs })
}

/// Compute Figs 4.3-4.7: the baseline, then the ten Table 4.2 cases (high, low of each parameter).
pub fn figs_4_3_4_7(inputs: &Inputs) -> Result<Cases, StudyError> {
    let mut names = vec!["baseline"];
    names.extend(super::table_4_2_cases());
    traced_cases(inputs, names)
}

/// Compute Table 4.3: every case of [`all_cases`], traced, for its spike after t3.
pub fn table_4_3(inputs: &Inputs) -> Result<Cases, StudyError> {
    traced_cases(inputs, all_cases())
}

/// The model presets of Fig 4.10, in order.
pub const FIG_4_10_MODELS: [&str; 4] = ["design", "updated-1", "updated-2", "updated-3"];

/// Fig 4.10: the design model and Updated Models 1-3 at the baseline's operating point.
pub struct Fig410 {
    /// Presets used (the baseline first).
    pub used: Used,
    /// The baseline's parameters (period, duty and pump flow are taken from them).
    pub baseline: Params,
    /// The model presets ([`FIG_4_10_MODELS`]).
    pub names: [&'static str; 4],
    /// Their cases at the baseline's operating point.
    pub cases: Vec<Case>,
    /// Their runs.
    pub runs: Vec<Run>,
}

/// The model presets of Fig 4.10 at the baseline's period, duty and pump flow, not yet run.
pub fn fig_4_10_cases(inputs: &Inputs) -> Result<(Used, Params, Vec<Case>), StudyError> {
    let mut used = Used::default();
    let base = inputs.preset("baseline")?;
    let presets: Vec<Preset> = FIG_4_10_MODELS.iter().map(|n| inputs.preset(n)).collect::<Result<_, StudyError>>()?;
    used.add(&base);
    for p in &presets {
        used.add(p);
    }
    let bp = base.case.params;
    let cases = presets
        .iter()
        .map(|p| {
            let mut c = p.case;
            c.params.period = bp.period;
            c.params.duty = bp.duty;
            c.params.pump_flow = bp.pump_flow;
            c
        })
        .collect();
    Ok((used, bp, cases))
}

/// Compute Fig 4.10.
pub fn fig_4_10(inputs: &Inputs) -> Result<Fig410, StudyError> {
    let (used, baseline, cases) = fig_4_10_cases(inputs)?;
    let runs = traced(&cases, 1)?;
    Ok(Fig410 { used, baseline, names: FIG_4_10_MODELS, cases, runs })
}

/// One protocol's comparison with Table 4.5: the residuals (model minus measured, points) of
/// the valid rows and of every row with a figure, the rows left out and why, and how many valid
/// rows operate properly.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Residuals of the valid rows, points.
    pub valid: Vec<f64>,
    /// Residuals of every row with a figure, points.
    pub every: Vec<f64>,
    /// Rows with a measured efficiency left out, with why ("NAME (not valid)", ...).
    pub left_out: Vec<String>,
    /// Valid rows with a proper verdict.
    pub proper: usize,
}

impl Tally {
    /// Count case `name`'s run `r` against its measured efficiency `measured` (%, if any).
    pub fn count(&mut self, r: &RunReport, measured: Option<f64>, name: &str) {
        if let Some(e) = measured {
            let d = r.period.efficiency * 100.0 - e;
            self.every.push(d);
            if r.valid {
                self.valid.push(d);
            } else {
                self.left_out.push(format!("{name} (not valid)"));
            }
        }
        if r.valid && r.period.verdict == Verdict::Proper {
            self.proper += 1;
        }
    }
}

/// Table 4.5: every case at its command duty, and at its measured flow duty (command duty re-solved).
pub struct Table45 {
    /// Presets used.
    pub used: Used,
    /// Case names ([`all_cases`]).
    pub names: Vec<&'static str>,
    /// Their cases.
    pub cases: Vec<Case>,
    /// Their runs at the command duty.
    pub outs: Vec<Outcome>,
    /// Each case's re-solved run (`None`: no measured flow duty).
    pub resolved: Vec<Option<protocol::Resolved>>,
    /// Per protocol (at the command duty, at the measured flow duty): the comparison with the
    /// measured efficiencies.
    pub tally: [Tally; 2],
    /// Cases whose verdict changes between the protocols: (name, at the command duty, at the
    /// measured flow duty).
    pub changed: Vec<(&'static str, Verdict, Verdict)>,
}

/// Compute Table 4.5 (thesis section 4.1's two protocols).
pub fn table_4_5(inputs: &Inputs) -> Result<Table45, StudyError> {
    let mut used = Used::default();
    let names = all_cases();
    let (_, cases) = used.load_all(inputs, &names)?;
    let outs = plain(&cases)?;
    let m = &inputs.measured;
    let resolved: Vec<Option<protocol::Resolved>> = names
        .par_iter()
        .zip(&cases)
        .map(|(n, c)| m.flow_duty(n).map(|f| protocol::at_flow_duty(c, f.value_pct / 100.0)))
        .collect();
    let mut tally = [Tally::default(), Tally::default()];
    let mut changed = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let r = &outs[i].report;
        let e = m.efficiency(n).map(|e| e.value_pct);
        tally[0].count(r, e, n);
        match &resolved[i] {
            None => {
                if e.is_some() {
                    tally[1].left_out.push(format!("{n} (no measured flow duty)"));
                }
            }
            Some(res) => match &res.found {
                Err(_) => {
                    if e.is_some() {
                        tally[1].left_out.push(format!("{n} (search failed)"));
                    }
                }
                Ok(f) => {
                    let rr = &f.report;
                    tally[1].count(rr, e, n);
                    if rr.period.verdict != r.period.verdict {
                        changed.push((*n, r.period.verdict, rr.period.verdict));
                    }
                }
            },
        }
    }
    Ok(Table45 { used, names, cases, outs, resolved, tally, changed })
}

/// Fig 4.13's command duties: 5 % to 95 % in 2.5 % steps.
pub fn fig_4_13_duties() -> Vec<f64> {
    (0..=36).map(|k| 0.05 + 0.025 * k as f64).collect()
}

/// One command duty of Fig 4.13: the baseline with and without the soft switch.
pub struct DutyPoint {
    /// Command duty (fraction).
    pub duty: f64,
    /// With the soft switch.
    pub soft: Result<Outcome, softswitch_core::Error>,
    /// Without it (`circuit = none`).
    pub none: Result<Outcome, softswitch_core::Error>,
}

/// A run of consecutive command duties where a comparison holds: command duty from, to and the
/// control valve duty from, to (fractions).
pub type Span = (f64, f64, f64, f64);

/// Fig 4.13: efficiency against control valve duty, with and without the soft switch.
pub struct Fig413 {
    /// Presets used.
    pub used: Used,
    /// One point per command duty.
    pub points: Vec<DutyPoint>,
    /// Per comparison (its name): the runs of command duties where it holds (Fig 4.13's withheld
    /// thresholds, ours).
    pub ranges: Vec<(&'static str, Vec<Span>)>,
}

/// Compute Fig 4.13.
pub fn fig_4_13(inputs: &Inputs) -> Result<Fig413, StudyError> {
    let mut used = Used::default();
    let p = used.load(inputs, "baseline")?;
    let duties = fig_4_13_duties();
    let mut cases = Vec::new();
    for &d in &duties {
        for circuit in [Circuit::SoftSwitch, Circuit::NoSoftSwitch] {
            let mut c = p.case;
            c.params.duty = d;
            c.circuit = circuit;
            cases.push(c);
        }
    }
    let mut outs = crate::runner::simulate_many(&cases).into_iter();
    let mut points = Vec::new();
    for &duty in &duties {
        let (Some(soft), Some(none)) = (outs.next(), outs.next()) else { return Err(anyhow!("no run").into()) };
        points.push(DutyPoint { duty, soft, none });
    }
    let ranges = ranges(&points);
    Ok(Fig413 { used, points, ranges })
}

/// The runs of consecutive command duties where each comparison of soft switch and no soft switch holds.
fn ranges(points: &[DutyPoint]) -> Vec<(&'static str, Vec<Span>)> {
    type Better = fn(&RunReport, &RunReport) -> Option<f64>;
    // Each test returns the control valve duty shown for the point when it holds.
    let tests: [(&str, Better); 3] = [
        ("PWM with soft switch above PWM without", |s, n| {
            (s.period.efficiency > n.period.efficiency).then_some(s.period.control_valve_duty)
        }),
        ("throttling above PWM with soft switch", |s, _| {
            (throttling_efficiency(s.period.control_valve_duty) > s.period.efficiency)
                .then_some(s.period.control_valve_duty)
        }),
        ("throttling above PWM without soft switch", |_, n| {
            (throttling_efficiency(n.period.control_valve_duty) > n.period.efficiency)
                .then_some(n.period.control_valve_duty)
        }),
    ];
    let mut all = Vec::new();
    for (name, test) in tests {
        let mut spans = Vec::new();
        let mut run: Option<Span> = None;
        for p in points {
            let d = p.duty;
            let hit = match (&p.soft, &p.none) {
                (Ok(s), Ok(n)) => test(&s.report, &n.report),
                _ => None,
            };
            match (hit, run.as_mut()) {
                (Some(c), Some(r)) => {
                    r.1 = d;
                    r.3 = c;
                }
                (Some(c), None) => run = Some((d, d, c, c)),
                (None, _) => spans.extend(run.take()),
            }
        }
        spans.extend(run.take());
        all.push((name, spans));
    }
    all
}
