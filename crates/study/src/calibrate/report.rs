//! The output folder of a calibration: `summary.md`, `parameters.csv`, `singular-values.csv`,
//! `cases.csv`, `leave-one-out.csv`, `calibrated.toml` (the reference case at the fitted
//! values, a full preset) and the plot of the residuals (through the front end).
//!
//! Every figure is written from the calibration's results in case order, so the files are the
//! same bytes whatever the thread count and after a resume.

use super::eval::CaseRun;
use super::spec::CalibrateSpec;
use super::{Calibration, fit};
use crate::StudyError;
use crate::robust::report::write_csv;
use anyhow::Result;
use softswitch_core::metrics::Verdict;
use std::fmt::Write as _;
use std::path::Path;

/// z of a two-sided 95 % interval under the normal approximation of the fit's errors.
pub const Z95: f64 = 1.96;

/// Whether a verdict agrees with the operation Table 4.3's row gives the case (thesis section
/// 4.1): "Baseline" is proper operation, "Early Unlock" and "Late Unlock" are those verdicts, a
/// "Not late" row is anything but a late unlock; other rows (the locked control) are not judged.
pub fn agrees(thesis_row: &str, v: Verdict) -> Option<bool> {
    let row = thesis_row.to_ascii_lowercase();
    if row.starts_with("baseline") {
        Some(v == Verdict::Proper)
    } else if row.starts_with("early") {
        Some(v == Verdict::EarlyUnlock)
    } else if row.starts_with("late") {
        Some(v == Verdict::LateUnlock)
    } else if row.starts_with("not late") {
        Some(matches!(v, Verdict::Proper | Verdict::EarlyUnlock))
    } else {
        None
    }
}

/// (agreeing, judged) verdicts of `runs` (one per case, `None` where not run).
pub fn verdict_agreement(spec: &CalibrateSpec, runs: &[Option<&CaseRun>]) -> (usize, usize) {
    let mut n = (0, 0);
    for (c, r) in spec.cases.iter().zip(runs) {
        let (Some(row), Some(r)) = (&c.thesis_row, r) else { continue };
        if let Some(a) = r.verdict.and_then(|v| agrees(row, v)) {
            n.1 += 1;
            n.0 += usize::from(a);
        } else if !r.ok() && agrees(row, Verdict::Proper).is_some() {
            n.1 += 1; // a failed run is judged and disagrees
        }
    }
    n
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

fn num(x: f64, digits: usize) -> String {
    if x.is_finite() { format!("{x:.digits$}") } else { "inf".into() }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or(String::new(), |x| num(x, digits))
}

/// Efficiency error of a run against a measurement, points (`None` for a failed run).
fn eff_err(r: &CaseRun, measured: Option<f64>) -> Option<f64> {
    measured.filter(|_| r.ok()).map(|m| r.efficiency * 100.0 - m)
}

/// Spike error of a run against a measurement, MPa.
fn spike_err(r: &CaseRun, measured: Option<f64>) -> Option<f64> {
    match (measured, r.spike_pa) {
        (Some(m), Some(p)) if r.ok() => Some(p * 1e-6 - m),
        _ => None,
    }
}

/// The headline figures of a calibration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Headline {
    /// Efficiency RMS over the cases, points: at the start, after the fit.
    pub efficiency_rms: [Option<f64>; 2],
    /// Spike RMS over the cases, MPa: at the start, after the fit.
    pub spike_rms: [Option<f64>; 2],
    /// Leave-one-out efficiency RMS, points: the model's predictions, the mean of the others.
    pub loo_efficiency_rms: [Option<f64>; 2],
    /// Leave-one-out spike RMS, MPa: the model's predictions, the mean of the others.
    pub loo_spike_rms: [Option<f64>; 2],
    /// Verdict agreement (agreeing, judged): at the start, after the fit, predicted.
    pub verdicts: [(usize, usize); 3],
}

/// Each case's left-out prediction (`None` for a case not left out), in case order.
fn predictions<'c>(spec: &CalibrateSpec, cal: &'c Calibration) -> Vec<Option<&'c CaseRun>> {
    let mut predicted = vec![None; spec.cases.len()];
    for l in &cal.left_out {
        predicted[l.case] = Some(&l.prediction);
    }
    predicted
}

/// The mean of the other cases' measurements of case `i` (the predictor that ignores the model).
fn mean_of_others(values: &[Option<f64>], i: usize) -> Option<f64> {
    let others: Vec<f64> = values.iter().enumerate().filter(|(j, _)| *j != i).filter_map(|(_, v)| *v).collect();
    (!others.is_empty()).then(|| others.iter().sum::<f64>() / others.len() as f64)
}

/// The headline figures of `cal`.
pub fn headline(spec: &CalibrateSpec, cal: &Calibration) -> Headline {
    let effs: Vec<Option<f64>> = spec.cases.iter().map(|c| c.efficiency_pct).collect();
    let spikes: Vec<Option<f64>> = spec.cases.iter().map(|c| c.spike_mpa).collect();
    let over = |runs: &[CaseRun], f: &dyn Fn(&CaseRun, usize) -> Option<f64>| -> Option<f64> {
        rms(&runs.iter().enumerate().filter_map(|(i, r)| f(r, i)).collect::<Vec<_>>())
    };
    let e = |r: &CaseRun, i: usize| eff_err(r, effs[i]);
    let s = |r: &CaseRun, i: usize| spike_err(r, spikes[i]);
    let loo_e: Vec<f64> = cal.left_out.iter().filter_map(|l| eff_err(&l.prediction, effs[l.case])).collect();
    let loo_s: Vec<f64> = cal.left_out.iter().filter_map(|l| spike_err(&l.prediction, spikes[l.case])).collect();
    let base_e: Vec<f64> =
        cal.left_out.iter().filter_map(|l| Some(mean_of_others(&effs, l.case)? - effs[l.case]?)).collect();
    let base_s: Vec<f64> =
        cal.left_out.iter().filter_map(|l| Some(mean_of_others(&spikes, l.case)? - spikes[l.case]?)).collect();
    let predicted = predictions(spec, cal);
    Headline {
        efficiency_rms: [over(&cal.before, &e), over(&cal.after, &e)],
        spike_rms: [over(&cal.before, &s), over(&cal.after, &s)],
        loo_efficiency_rms: [rms(&loo_e), rms(&base_e)],
        loo_spike_rms: [rms(&loo_s), rms(&base_s)],
        verdicts: [
            verdict_agreement(spec, &cal.before.iter().map(Some).collect::<Vec<_>>()),
            verdict_agreement(spec, &cal.after.iter().map(Some).collect::<Vec<_>>()),
            verdict_agreement(spec, &predicted),
        ],
    }
}

/// A run's verdict as written: the name, NOT VALID when it failed a check, FAILED with why.
fn verdict_cell(r: &CaseRun) -> String {
    match &r.error {
        Some(e) => format!("FAILED: {}", e.replace(['\n', '\r'], " ")),
        None => {
            let name = r.verdict.map_or("", |v| v.name());
            if r.valid { name.to_string() } else { format!("{name} (NOT VALID)") }
        }
    }
}

/// What the plot of a calibration shows: per case, the measured efficiency and the model's at
/// the start, after the fit and predicted with the case left out (%).
pub struct PlotData {
    /// Case names.
    pub cases: Vec<String>,
    /// Measured efficiency, %.
    pub measured: Vec<Option<f64>>,
    /// Model at the start, after the fit, and predicted (left out), %.
    pub model: [Vec<Option<f64>>; 3],
}

/// Write the output folder.
pub fn write(spec: &CalibrateSpec, cal: &Calibration, out: &Path, front: &dyn crate::Front) -> Result<(), StudyError> {
    let st = &cal.statistics;
    let names: Vec<&str> = spec.parameters.iter().map(|p| p.key.as_str()).collect();

    // parameters.csv
    let mut rows = Vec::new();
    for (j, p) in spec.parameters.iter().enumerate() {
        let x = cal.fit.x[j];
        let se = st.std_error[j];
        let at_bound = cal.fit.u[j] <= 0.0 || cal.fit.u[j] >= 1.0;
        rows.push(vec![
            p.key.clone(),
            p.spec.unit.to_string(),
            num(p.min, 6),
            num(p.max, 6),
            num(p.start, 6),
            num(x, 6),
            num(se, 6),
            num(x - Z95 * se, 6),
            num(x + Z95 * se, 6),
            at_bound.to_string(),
            p.source.clone(),
        ]);
    }
    let header =
        ["key", "unit", "min", "max", "start", "fitted", "std_error", "ci95_low", "ci95_high", "at_bound", "source"];
    write_csv(&out.join("parameters.csv"), &header.map(String::from), &rows)?;

    // singular-values.csv
    let mut header = vec!["index".to_string(), "singular_value".to_string()];
    header.extend(names.iter().map(|n| format!("direction_{n}")));
    let rows: Vec<Vec<String>> = st
        .singular_values
        .iter()
        .zip(&st.directions)
        .enumerate()
        .map(|(k, (s, d))| {
            let mut r = vec![(k + 1).to_string(), num(*s, 6)];
            r.extend(d.iter().map(|v| num(*v, 4)));
            r
        })
        .collect();
    write_csv(&out.join("singular-values.csv"), &header, &rows)?;

    // cases.csv
    let effs: Vec<Option<f64>> = spec.cases.iter().map(|c| c.efficiency_pct).collect();
    let spikes: Vec<Option<f64>> = spec.cases.iter().map(|c| c.spike_mpa).collect();
    let mut rows = Vec::new();
    let predicted = predictions(spec, cal);
    for (i, c) in spec.cases.iter().enumerate() {
        let mut r = vec![
            c.name.clone(),
            c.thesis_row.clone().unwrap_or_default(),
            opt(c.efficiency_pct, 2),
            opt(c.spike_mpa, 2),
            opt(c.flow_duty.map(|f| f * 100.0), 1),
        ];
        for run in [Some(&cal.before[i]), Some(&cal.after[i]), predicted[i]] {
            match run {
                Some(run) => r.extend([
                    opt(run.ok().then_some(run.duty * 100.0), 3),
                    opt(run.ok().then_some(run.flow_duty * 100.0), 3),
                    opt(run.ok().then_some(run.efficiency * 100.0), 3),
                    opt(run.spike_pa.filter(|_| run.ok()).map(|p| p * 1e-6), 3),
                    verdict_cell(run),
                ]),
                None => r.extend(std::iter::repeat_n(String::new(), 5)),
            }
        }
        r.push(opt(predicted[i].and(mean_of_others(&effs, i)), 2));
        r.push(opt(predicted[i].and(mean_of_others(&spikes, i)), 2));
        rows.push(r);
    }
    let mut header: Vec<String> =
        ["case", "thesis row (Table 4.3)", "measured efficiency (%)", "measured spike (MPa)", "measured flow duty (%)"]
            .map(String::from)
            .to_vec();
    for stage in ["start", "fitted", "left out"] {
        for what in ["command duty (%)", "flow duty (%)", "efficiency (%)", "spike (MPa)", "verdict"] {
            header.push(format!("{stage}: {what}"));
        }
    }
    header.extend(["mean of the others: efficiency (%)", "mean of the others: spike (MPa)"].map(String::from));
    write_csv(&out.join("cases.csv"), &header, &rows)?;

    // leave-one-out.csv
    let mut header: Vec<String> = vec!["left out".into()];
    header.extend(names.iter().map(|n| n.to_string()));
    header.extend(
        [
            "predicted - measured efficiency (points)",
            "mean of the others - measured efficiency (points)",
            "predicted - measured spike (MPa)",
            "mean of the others - measured spike (MPa)",
            "termination",
            "evaluations",
        ]
        .map(String::from),
    );
    let rows: Vec<Vec<String>> = cal
        .left_out
        .iter()
        .map(|l| {
            let mut r = vec![spec.cases[l.case].name.clone()];
            r.extend(l.fit.x.iter().map(|v| num(*v, 6)));
            r.push(opt(eff_err(&l.prediction, effs[l.case]), 3));
            r.push(opt(mean_of_others(&effs, l.case).zip(effs[l.case]).map(|(m, e)| m - e), 3));
            r.push(opt(spike_err(&l.prediction, spikes[l.case]), 3));
            r.push(opt(mean_of_others(&spikes, l.case).zip(spikes[l.case]).map(|(m, e)| m - e), 3));
            r.push(l.fit.termination.clone());
            r.push(l.fit.evaluations.to_string());
            r
        })
        .collect();
    write_csv(&out.join("leave-one-out.csv"), &header, &rows)?;

    // calibrated.toml: the reference case at the fitted values
    let reference = &spec.cases[spec.reference];
    let case = super::eval::case_at(spec, spec.reference, &cal.fit.x);
    let header = format!(
        "Calibrated by `softswitch calibrate {}`: case {} at the values fitted to {} case(s) for {} \
         (protocol {}, efficiency sigma {} points, spike sigma {} MPa{}).\n\
         Fit: {}, {} evaluations. Intervals, singular values and leave-one-out predictions: the \
         calibration's summary.md.",
        spec.file.display(),
        reference.name,
        spec.cases.len(),
        names.join(", "),
        spec.protocol.name(),
        spec.efficiency_sigma_pct,
        spec.spike_sigma_mpa,
        if spec.set.is_empty() { String::new() } else { format!("; set {}", spec.set.join(", ")) },
        cal.fit.termination,
        cal.fit.evaluations
    );
    std::fs::write(out.join("calibrated.toml"), softswitch_core::preset::to_toml(&case, &header))?;

    std::fs::write(out.join("summary.md"), summary(spec, cal))?;

    let pct = |r: &CaseRun| r.ok().then_some(r.efficiency * 100.0);
    let data = PlotData {
        cases: spec.cases.iter().map(|c| c.name.clone()).collect(),
        measured: effs,
        model: [
            cal.before.iter().map(pct).collect(),
            cal.after.iter().map(pct).collect(),
            predicted.iter().map(|r| r.and_then(pct)).collect(),
        ],
    };
    front.calibrate_plots(&data, out)?;
    Ok(())
}

/// The summary page.
pub fn summary(spec: &CalibrateSpec, cal: &Calibration) -> String {
    let h = headline(spec, cal);
    let st = &cal.statistics;
    let mut s = String::new();
    let _ = writeln!(s, "# Calibration: {}\n", spec.file.display());
    let _ = writeln!(
        s,
        "{} case(s) from `{}`, protocol `{}` (thesis section 4.1), efficiency sigma {} points, spike sigma {} MPa{}; {} time series. Fit: Levenberg-Marquardt over the parameters' fractions of their bounds, forward differences of {} % of the bounds; {} ({} evaluations, cost {}).\n",
        spec.cases.len(),
        spec.data.file_name().map_or(String::new(), |f| f.to_string_lossy().to_string()),
        spec.protocol.name(),
        spec.efficiency_sigma_pct,
        spec.spike_sigma_mpa,
        if spec.spike_sigma_mpa > 0.0 { "" } else { " (spikes reported, not fitted)" },
        spec.series.len(),
        fit::FD_STEP * 100.0,
        cal.fit.termination,
        cal.fit.evaluations,
        num(cal.fit.cost(), 4)
    );
    if !spec.set.is_empty() {
        let _ = writeln!(s, "Applied to every case first: `{}`.\n", spec.set.join("`, `"));
    }
    let _ = writeln!(s, "## Headline\n");
    let _ = writeln!(s, "| figure | at the start | fitted | left out (predicted) | mean of the others |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (figure, at, loo) in [
        ("efficiency RMS (points)", h.efficiency_rms, h.loo_efficiency_rms),
        ("spike RMS (MPa)", h.spike_rms, h.loo_spike_rms),
    ] {
        let _ = writeln!(
            s,
            "| {figure} | {} | {} | {} | {} |",
            opt(at[0], 2),
            opt(at[1], 2),
            opt(loo[0], 2),
            opt(loo[1], 2)
        );
    }
    let v = |x: (usize, usize)| format!("{}/{}", x.0, x.1);
    let _ = writeln!(
        s,
        "| verdicts agreeing with Table 4.3's rows | {} | {} | {} | |\n",
        v(h.verdicts[0]),
        v(h.verdicts[1]),
        v(h.verdicts[2])
    );
    let _ = writeln!(
        s,
        "\"Left out\": each case with a measured efficiency fitted without it (from the same start as the fit of every case) and then predicted; \"mean of the others\": the prediction that ignores the model. A calibration earns its place where the first is below the second.\n"
    );
    let _ = writeln!(s, "## Parameters\n");
    let _ = writeln!(s, "| key | unit | bounds | start | fitted | approx. 95 % interval | source |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (j, p) in spec.parameters.iter().enumerate() {
        let x = cal.fit.x[j];
        let se = st.std_error[j];
        let bound = if cal.fit.u[j] <= 0.0 || cal.fit.u[j] >= 1.0 { " (at a bound)" } else { "" };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} - {} | {} | {}{bound} | {} - {} | {} |",
            p.key,
            p.spec.unit,
            p.min,
            p.max,
            num(p.start, 4),
            num(x, 4),
            num(x - Z95 * se, 4),
            num(x + Z95 * se, 4),
            p.source
        );
    }
    let _ = writeln!(
        s,
        "\nIntervals: x ± {Z95} standard errors from s² (JᵀJ)⁻¹ with s² = cost / (m - n) = {} ({} degrees of freedom{}), a linearisation at the answer; an interval that crosses a bound or is `inf` means the data do not pin that parameter.\n",
        num(st.variance_factor, 4),
        st.dof,
        if st.dof > 0 { "" } else { ": none, so s² = 1 and the sigmas are taken as given" }
    );
    let _ = writeln!(s, "## What the data pin down\n");
    let _ = writeln!(
        s,
        "Singular values of the Jacobian over the parameters' fractions of their bounds (a residual change, in sigmas, per full-range move along the direction); a small one is a combination the data cannot tell apart.\n"
    );
    let _ = write!(s, "| singular value |");
    for p in &spec.parameters {
        let _ = write!(s, " `{}` |", p.key);
    }
    let _ = writeln!(s, "\n|---|{}", "---|".repeat(spec.parameters.len()));
    for (sv, d) in st.singular_values.iter().zip(&st.directions) {
        let _ = write!(s, "| {} |", num(*sv, 3));
        for x in d {
            let _ = write!(s, " {} |", num(*x, 3));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\n## Cases\n");
    let _ = writeln!(
        s,
        "| case | measured eff (%) | start | fitted | left out | measured spike (MPa) | start | fitted | left out | verdict fitted | verdict left out |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    let predicted = predictions(spec, cal);
    let eff = |r: Option<&CaseRun>| r.filter(|r| r.ok()).map_or("-".into(), |r| num(r.efficiency * 100.0, 2));
    let spk =
        |r: Option<&CaseRun>| r.and_then(|r| r.spike_pa.filter(|_| r.ok())).map_or("-".into(), |p| num(p * 1e-6, 2));
    for (i, c) in spec.cases.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.name,
            opt(c.efficiency_pct, 1),
            eff(Some(&cal.before[i])),
            eff(Some(&cal.after[i])),
            eff(predicted[i]),
            opt(c.spike_mpa, 2),
            spk(Some(&cal.before[i])),
            spk(Some(&cal.after[i])),
            spk(predicted[i]),
            verdict_cell(&cal.after[i]),
            predicted[i].map_or("-".into(), verdict_cell)
        );
    }
    let invalid = cal.after.iter().filter(|r| r.ok() && !r.valid).count();
    if invalid > 0 {
        let _ = writeln!(
            s,
            "\n{invalid} fitted run(s) failed a validity check (NOT VALID above): their figures enter the fit and are shown, flagged."
        );
    }
    let w = &cal.work;
    let _ = writeln!(
        s,
        "\n## Work\n\n{} distinct case runs (a resumed journal's included): {} simulations, {} periods, {} solver steps, {} Jacobians, {} LU factorisations; {} per case run.",
        cal.runs,
        w.simulations,
        w.periods,
        w.steps,
        w.jacobians,
        w.lu_factorizations,
        num(w.simulations as f64 / cal.runs.max(1) as f64, 2)
    );
    s
}
