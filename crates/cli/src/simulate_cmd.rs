//! `softswitch simulate`: one preset to cyclic steady state, report, trace and plots.
//!
//! The pieces are public so the golden tests build exactly what the command writes:
//! [`JsonReport`] (the `--json` / `report.json` document), [`format_table`] (the printed
//! report), [`write_trace_csv`] and the two plots ([`valve_panels`], [`piston_panels`]).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use softswitch_core::Case;
use softswitch_core::RunReport;
use softswitch_core::metrics::PeriodReport;
use softswitch_core::simulate::{NoObserver, simulate_with};
use softswitch_core::trace::{TraceRecorder, TraceRow};

use softswitch_plot::{Panel, Series, save_panels};
pub use softswitch_study::report::{JsonReport, MAX_TRACE_ROWS};
use softswitch_study::{InvalidResult, UsageError};

/// Arguments of `softswitch simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset file (TOML).
    pub preset: PathBuf,
    /// Override a preset key, in the key's units (repeatable), e.g. --set duty=0.55.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write report.json, trace.csv and the plots (PNG + SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the report as JSON (SI units) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Trace sample interval in microseconds of simulated time (trace.csv and plots).
    #[arg(long, value_name = "N", default_value_t = 10.0)]
    pub sample_interval_us: f64,
    /// Also print the solver's work counters in the table.
    #[arg(long)]
    pub stats: bool,
    /// Solver choice (`--solver`, `--dt`, `--rtol`, `--atol`).
    #[command(flatten)]
    pub solver: crate::SolverArgs,
}

impl Args {
    /// The `--set` overrides followed by those the solver flags stand for (so the flags win).
    pub fn overrides(&self) -> Vec<String> {
        self.set.iter().cloned().chain(self.solver.assignments().into_iter().map(|(_, s)| s)).collect()
    }

    /// Load the preset, apply `--set`, then the solver flags; an error names the flag it came from.
    pub fn load(&self) -> Result<(softswitch_core::preset::Preset, Case)> {
        let (preset, mut case) = softswitch_study::load_case(&self.preset, &self.set)?;
        self.solver.apply(&mut case)?;
        Ok((preset, case))
    }
}

/// Names of the proper-operation criteria that failed (empty when none did).
pub fn failing_criteria(r: &PeriodReport) -> Vec<&'static str> {
    let f = &r.failures;
    let mut v = Vec::new();
    if f.early_unlock {
        v.push("early unlock");
    }
    if f.late_unlock {
        v.push("late or no unlock");
    }
    if f.hits_stop {
        v.push("hits stop");
    }
    if f.no_reseat {
        v.push("no reseat");
    }
    v
}

fn ms(x: Option<f64>) -> String {
    match x {
        Some(t) => format!("{:.3} ms", t * 1e3),
        None => "none".to_string(),
    }
}

fn pct(x: f64) -> String {
    format!("{:.2} %", x * 100.0)
}

/// The report as a readable table (thesis units: %, J, MPa, mm, ms).
pub fn format_table(j: &JsonReport, show_stats: bool) -> String {
    let r = &j.report;
    let l = &r.period.ledger;
    let mut s = String::new();
    let mut row = |k: &str, v: String| {
        let _ = writeln!(s, "  {k:<38} {v}");
    };
    let circuit = match j.locked_displacement_m {
        Some(x) => format!("{} at {:.3} mm", j.circuit, x * 1e3),
        None => j.circuit.to_string(),
    };
    let mut out = format!("softswitch simulate: {} ({}), circuit {circuit}\n", j.preset, j.preset_file);
    if !j.overrides.is_empty() {
        let _ = writeln!(out, "overrides: {}", j.overrides.join(" "));
    }
    out.push_str(&validity_block(r));
    out.push_str("\nPerformance (last period)\n");
    row("efficiency (tank-referenced, Eq 4.1)", pct(r.period.efficiency));
    row("efficiency (absolute pressures)", pct(r.period.efficiency_absolute));
    row("efficiency incl. back-volume flow", pct(r.period.efficiency_with_back_flow));
    row("flow duty", pct(r.period.flow_duty));
    row("flow duty incl. back-volume flow", pct(r.period.flow_duty_with_back_flow));
    row("control valve duty (A_l > 0)", pct(r.period.control_valve_duty));
    row("energy to load", format!("{:.4} J", r.period.energy_load_j));
    row("energy from pump", format!("{:.4} J", r.period.energy_pump_j));
    row("pump volume", format!("{:.4} cm^3", r.period.volume_pump_m3 * 1e6));
    row("volume to load (valve)", format!("{:.4} cm^3", r.period.volume_load_m3 * 1e6));
    row("volume to load (back check valve)", format!("{:.4} cm^3", r.period.volume_back_to_load_m3 * 1e6));
    out.push_str(&s);
    s.clear();

    if let Some(ll) = &r.period.load_line {
        out.push_str("\nLoad line (rig option load_line: accumulator and relief valve)\n");
        let mpa = |p: f64| format!("{:.4} MPa", p * 1e-6);
        let mut row = |k: &str, v: String| {
            let _ = writeln!(s, "  {k:<38} {v}");
        };
        row("mean load-line pressure (absolute)", mpa(ll.mean_pressure_pa));
        row("min / max load-line pressure", format!("{} / {}", mpa(ll.min_pressure_pa), mpa(ll.max_pressure_pa)));
        row("load-line ripple (max - min)", format!("{:.2} kPa", ll.ripple_pa * 1e-3));
        row("volume through the load relief valve", format!("{:.4} cm^3", ll.volume_relief_m3 * 1e6));
        out.push_str(&s);
        s.clear();
    }

    if let Some(m) = &r.period.as_measured {
        out.push_str("\nAs measured (instrument model, beside the model's)\n");
        let mut row = |k: &str, measured: String, model: String| {
            let _ = writeln!(s, "  {k:<38} {measured:>12}   model {model}");
        };
        let mpa = |p: f64| format!("{:.3} MPa", p * 1e-6);
        row("efficiency (Eq 4.1 from the readings)", pct(m.efficiency), pct(r.period.efficiency));
        row("flow duty (gear / Coriolis)", pct(m.flow_duty), pct(r.period.flow_duty));
        row("pressure spike after t3 (absolute)", mpa(m.pressure_spike_pa), mpa(m.model_pressure_spike_pa));
        row("peak P_switch (absolute)", mpa(m.peak_switch_pressure_pa), mpa(r.period.peak_switch_pressure_pa));
        row(
            "volume to load (gear meter)",
            format!("{:.4} cm^3", m.volume_load_m3 * 1e6),
            format!("{:.4} cm^3", r.period.volume_load_m3 * 1e6),
        );
        row(
            "pump volume (Coriolis meter)",
            format!("{:.4} cm^3", m.volume_pump_m3 * 1e6),
            format!("{:.4} cm^3", r.period.volume_pump_m3 * 1e6),
        );
        let _ = writeln!(s, "  {:<38} {}", "samples in the period", m.samples);
        out.push_str(&s);
        s.clear();
    }

    if let Some(sp) = &r.period.spool {
        out.push_str("\nDriven spool flow forces (rig option spool_flow_force_coefficient)\n");
        let mut row = |k: &str, v: f64, drive: Option<f64>| {
            let against = drive.map_or(String::new(), |d| format!("   drive {d:.1} N"));
            let _ = writeln!(s, "  {k:<38} {v:>10.3} N{against}");
        };
        row("peak tank port force (toward load)", sp.peak_tank_port_force_n, None);
        row("peak load port force (toward tank)", sp.peak_load_port_force_n, None);
        row("peak opposing a move toward tank", sp.peak_opposing_toward_tank_n, Some(sp.drive_force_tank_n));
        row("peak opposing a move toward load", sp.peak_opposing_toward_load_n, Some(sp.drive_force_load_n));
        let _ = writeln!(s, "  {:<38} {:>10.3} ms", "stalled while commanded to move", sp.stall_time_s * 1e3);
        out.push_str(&s);
        s.clear();
    }

    out.push_str("\nEnergy ledger per period (tank-referenced)\n");
    let pump = l.pump_j;
    let share = |x: f64| if pump != 0.0 { format!("{:>8.3} %", 100.0 * x / pump) } else { String::new() };
    let mut lrow = |k: &str, v: f64| {
        // Rounding residues (e.g. -7e-15 J) print as 0, not -0.000000.
        let v = if v.abs() < 5e-7 { 0.0 } else { v };
        let _ = writeln!(s, "  {k:<38} {v:>12.6} J {}", share(v));
    };
    lrow("from pump", l.pump_j);
    // with the load line (rig option) the load relief valve delivers what the valve fed the line
    lrow(if r.period.load_line.is_some() { "to load via load relief valve" } else { "to load via valve" }, l.load_j);
    lrow("to load via back check valve", l.load_via_back_cv_j);
    lrow("valve load path (throttling)", l.valve_load_path_j);
    lrow("valve tank port (throttling)", l.valve_tank_port_j);
    lrow("back check valves", l.back_check_valves_j);
    lrow("lock port", l.lock_port_j);
    lrow("piston leakage", l.piston_leakage_j);
    lrow("viscous friction", l.viscous_friction_j);
    lrow("piston stops", l.piston_stops_j);
    if l.accumulator_inlet_j != 0.0 {
        lrow("accumulator inlet (throttling)", l.accumulator_inlet_j);
    }
    if l.pump_leakage_j != 0.0 {
        lrow("pump leakage (rig option)", l.pump_leakage_j);
    }
    lrow("change of stored energy", l.stored_change_j);
    lrow("cavitation clamp", l.cavitation_j);
    lrow("closure error", l.closure_error_j);
    out.push_str(&s);
    s.clear();

    out.push_str("\nPressures and piston\n");
    let mut row = |k: &str, v: String| {
        let _ = writeln!(s, "  {k:<38} {v}");
    };
    row("peak P_switch (absolute)", format!("{:.3} MPa", r.period.peak_switch_pressure_pa * 1e-6));
    row("peak P_back (absolute)", format!("{:.3} MPa", r.period.peak_back_pressure_pa * 1e-6));
    row("max piston displacement", format!("{:.3} mm", r.period.max_piston_displacement_m * 1e3));
    let rel = r.period.unlock_relative_s.map(|d| format!(" ({:+.3} ms from t_off + t_d)", d * 1e3)).unwrap_or_default();
    row("unlock time (phase)", format!("{}{rel}", ms(r.period.unlock_time_s)));
    row("reseat time (phase)", ms(r.period.reseat_time_s));
    row("hits stop", if r.period.hits_stop { "yes".into() } else { "no".into() });
    row("cavitation steps", r.period.cavitation_steps.to_string());
    let ev = &r.period.valve_events;
    row(
        "valve events t1..t4 (phase)",
        format!(
            "tank closes {}, load opens {}, load closes {}, tank opens {}",
            ms(ev.tank_close_s),
            ms(ev.load_open_s),
            ms(ev.load_close_s),
            ms(ev.tank_open_s)
        ),
    );
    let fails = failing_criteria(&r.period);
    let verdict = if fails.is_empty() {
        r.period.verdict.describe().to_string()
    } else {
        format!("{} [failing: {}]", r.period.verdict.describe(), fails.join(", "))
    };
    row("verdict", verdict);
    out.push_str(&s);
    s.clear();

    out.push_str("\nRun\n");
    let mut row = |k: &str, v: String| {
        let _ = writeln!(s, "  {k:<38} {v}");
    };
    row("periods simulated", r.periods_simulated.to_string());
    row("steady state reached", if r.steady_state_reached { "yes".into() } else { "NO (period cap reached)".into() });
    let ss = &r.steady_state;
    let crit = |c: &softswitch_core::steady::Criterion| {
        format!("{:.3e} (tolerance {:.1e}, {})", c.value, c.limit, if c.held { "held" } else { "NOT held" })
    };
    row(&format!("  state change ({})", state_component_name(ss.state_component)), crit(&ss.state));
    row("  stored energy change / pump", crit(&ss.stored_energy));
    row("  efficiency change", crit(&ss.efficiency));
    row("  flow duty change", crit(&ss.flow_duty));
    if let Some(e) = r.euler_step_error {
        row("Euler step error estimate", format!("{:.3} pp", e * 100.0));
    }
    row("steps (run / last period)", format!("{} / {}", r.steps, r.period.period_steps));
    row("wall time", format!("{:.3} s", j.wall_time_s));
    if show_stats {
        let st = &j.stats;
        row("solver steps", st.steps.to_string());
        row("rejected steps", st.rejected.to_string());
        row("rhs evaluations", st.rhs_evals.to_string());
        row("jacobians", st.jacobians.to_string());
        row("LU factorisations", st.lu_factorizations.to_string());
        row("events located", st.events.to_string());
        row("check steps (rerun at twice the step)", st.check_steps.to_string());
    }
    out.push_str(&s);
    out
}

/// The state component's name as in JSON (`p_switch`).
fn state_component_name(c: softswitch_core::state::StateComponent) -> String {
    serde_json::to_value(c).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default()
}

/// The validity verdict as printed at the top of the table: nothing for a valid report, else a
/// block that says the figures must not be used, with each failed check.
pub fn validity_block(r: &RunReport) -> String {
    if r.valid {
        return "\nValidity: all checks passed (docs/simulate.md)\n".to_string();
    }
    let mut s = format!(
        "\n*** NOT VALID: {} check(s) failed; the figures below must not be used as results ***\n",
        r.warnings.len()
    );
    for w in r.warnings.iter() {
        let _ = writeln!(s, "  - {}: {:.4e} (limit {:.4e}): {}", w.check.name(), w.value, w.limit, w.check.describe());
    }
    s
}

/// Shortest text that reads back as the same f64 (e.g. `0.5`, `1.25e-7`).
pub fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

/// Write trace rows as CSV with the columns of [`TraceRow::COLUMNS`] the case has
/// ([`TraceRow::columns_for_case`]: its circuit's, and the load line's with that rig option);
/// floats in full precision.
pub fn write_trace_csv(path: &Path, rows: &[TraceRow], case: &Case) -> Result<()> {
    let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let cols = TraceRow::columns_for_case(case);
    let names: Vec<&str> = cols.iter().map(|&i| TraceRow::COLUMNS[i]).collect();
    writeln!(w, "{}", names.join(","))?;
    let mut line = String::new();
    for r in rows {
        line.clear();
        let values = r.values();
        for (n, &i) in cols.iter().enumerate() {
            let v = &values[i];
            if n > 0 {
                line.push(',');
            }
            // period and command are whole numbers
            if i == 2 || i == 3 {
                let _ = write!(line, "{}", *v as i64);
            } else {
                line.push_str(&fmt_f64(*v));
            }
        }
        writeln!(w, "{line}")?;
    }
    w.flush().with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Rows of the last `n` periods of the run (the recorder may hold fewer).
fn last_periods(rows: &[TraceRow], last_period: u32, n: u32) -> Vec<TraceRow> {
    let first = last_period.saturating_sub(n - 1);
    rows.iter().filter(|r| r.period >= first && r.period <= last_period).copied().collect()
}

/// The valve figure (like thesis Fig 2.6): command, spool position and port areas over the
/// rows given (two periods), time in ms from the start of the first of them.
pub fn valve_panels(rows: &[TraceRow], period_s: f64) -> Vec<Panel> {
    let p0 = rows.first().map(|r| r.period).unwrap_or(0);
    let t = |r: &TraceRow| (r.t - p0 as f64 * period_s) * 1e3;
    let series = |label: &str, color: usize, f: &dyn Fn(&TraceRow) -> f64| Series {
        label: label.to_string(),
        points: rows.iter().map(|r| (t(r), f(r))).collect(),
        color,
    };
    let x_label = "time (ms)".to_string();
    vec![
        Panel {
            title: "Valve command (1 = load, 0 = tank)".into(),
            x_label: x_label.clone(),
            y_label: "command".into(),
            series: vec![series("", 6, &|r| r.command)],
            markers: vec![],
            y_range: Some((-0.1, 1.15)),
        },
        Panel {
            title: "Spool position (0 = load port fully open)".into(),
            x_label: x_label.clone(),
            y_label: "spool (um)".into(),
            series: vec![series("", 0, &|r| r.spool * 1e6)],
            markers: vec![],
            y_range: None,
        },
        Panel {
            title: "Valve port areas".into(),
            x_label: x_label.clone(),
            y_label: "area (mm^2)".into(),
            series: vec![
                series("load port", 0, &|r| r.area_load * 1e6),
                series("tank port", 1, &|r| r.area_tank * 1e6),
            ],
            markers: vec![],
            y_range: None,
        },
        Panel {
            title: "Soft switch lock port area".into(),
            x_label,
            y_label: "area (mm^2)".into(),
            series: vec![series("lock port", 2, &|r| r.area_lock * 1e6)],
            markers: vec![],
            y_range: None,
        },
    ]
}

/// The piston figure (like thesis Figs 2.9 and 4.2): piston displacement and both pressures
/// over the rows given (the last period), against the phase in ms, with t1..t4 marked; with the
/// passive piston's displacement when the circuit has one, and a panel of the relief valve's
/// flow when it has a relief valve (the architectures of chapter 1).
pub fn piston_panels(
    rows: &[TraceRow],
    report: &RunReport,
    unlock_distance_m: f64,
    components: &softswitch_core::circuit::Components,
) -> Vec<Panel> {
    let x = |r: &TraceRow| r.phase * 1e3;
    let ev = &report.period.valve_events;
    let markers: Vec<(f64, String)> =
        [(ev.tank_close_s, "t1"), (ev.load_open_s, "t2"), (ev.load_close_s, "t3"), (ev.tank_open_s, "t4")]
            .iter()
            .filter_map(|(t, l)| t.map(|t| (t * 1e3, l.to_string())))
            .collect();
    let piston_markers: Vec<(f64, String)> = markers
        .iter()
        .cloned()
        .chain(report.period.unlock_time_s.map(|t| (t * 1e3, "unlock".to_string())))
        .chain(report.period.reseat_time_s.map(|t| (t * 1e3, "reseat".to_string())))
        .collect();
    let x_label = "time in period (ms)".to_string();
    let mut disp = vec![Series {
        label: "piston displacement".into(),
        points: rows.iter().map(|r| (x(r), r.x_piston * 1e3)).collect(),
        color: 0,
    }];
    if let (Some(a), Some(b)) = (rows.first(), rows.last()) {
        disp.push(Series {
            label: "unlock distance".into(),
            points: vec![(x(a), unlock_distance_m * 1e3), (x(b), unlock_distance_m * 1e3)],
            color: 4,
        });
    }
    // the passive soft switch's piston (circuits passive and dual, chapter 1), on the same axis
    if components.passive_piston.is_free() {
        disp.push(Series {
            label: "passive piston displacement".into(),
            points: rows.iter().map(|r| (x(r), r.x_passive * 1e3)).collect(),
            color: 2,
        });
    }
    let mut panels = vec![
        Panel {
            title: if report.period.verdict == softswitch_core::Verdict::NotApplicable {
                "Soft switch piston (held by the circuit variant)".into()
            } else {
                "Soft switch piston".into()
            },
            x_label: x_label.clone(),
            y_label: "displacement (mm)".into(),
            series: disp,
            markers: piston_markers,
            y_range: None,
        },
        Panel {
            title: "Pressures (absolute)".into(),
            x_label,
            y_label: "pressure (MPa)".into(),
            series: vec![
                Series {
                    label: "P_switch".into(),
                    points: rows.iter().map(|r| (x(r), r.p_switch * 1e-6)).collect(),
                    color: 1,
                },
                Series {
                    label: "P_back".into(),
                    points: rows.iter().map(|r| (x(r), r.p_back * 1e-6)).collect(),
                    color: 2,
                },
            ],
            markers: markers.clone(),
            y_range: None,
        },
    ];
    // the relief valve's flow from the switched volume to tank (circuit relief)
    if components.relief_valve {
        panels.push(Panel {
            title: "Relief valve".into(),
            x_label: "time in period (ms)".into(),
            y_label: "flow to tank (L/min)".into(),
            series: vec![Series {
                label: "Q_relief".into(),
                points: rows.iter().map(|r| (x(r), r.q_relief * 6e4)).collect(),
                color: 5,
            }],
            markers: markers.clone(),
            y_range: None,
        });
    }
    // the accumulator's inlet flow from the switched volume (circuit accumulator)
    if components.accumulator {
        panels.push(Panel {
            title: "Accumulator".into(),
            x_label: "time in period (ms)".into(),
            y_label: "inlet flow (L/min)".into(),
            series: vec![Series {
                label: "Q_accumulator".into(),
                points: rows.iter().map(|r| (x(r), r.q_accumulator * 6e4)).collect(),
                color: 6,
            }],
            markers,
            y_range: None,
        });
    }
    panels
}

/// Run the command.
pub fn run(args: &Args) -> Result<()> {
    let interval_us = args.sample_interval_us;
    if !(interval_us.is_finite() && interval_us > 0.0) {
        return Err(
            UsageError(format!("--sample-interval-us {interval_us}: allowed a number of microseconds > 0")).into()
        );
    }
    let overrides = args.overrides();
    let (preset, case) = args.load()?;
    // a longer interval leaves periods without a row: an empty trace.csv and empty plots
    let period_us = case.params.period * 1e6;
    if interval_us > period_us {
        return Err(UsageError(format!(
            "--sample-interval-us {interval_us}: allowed 0 < X <= {period_us} (the period, us): the trace needs at \
             least one row per period"
        ))
        .into());
    }

    let mut interval = interval_us * 1e-6;
    let keep = 2u32;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| UsageError(format!("--out {}: cannot create the folder: {e}", dir.display())))?;
        let rows = keep as f64 * case.params.period / interval;
        if rows > MAX_TRACE_ROWS {
            interval = keep as f64 * case.params.period / MAX_TRACE_ROWS;
            eprintln!(
                "note: sample interval widened to {:.3} us to keep trace.csv under {} rows",
                interval * 1e6,
                MAX_TRACE_ROWS as u64
            );
        }
    }

    let start = Instant::now();
    let (outcome, recorder) = if args.out.is_some() {
        let mut rec = TraceRecorder::new(interval, keep as usize);
        let o = simulate_with(&case, &mut rec);
        (o, Some(rec))
    } else {
        (simulate_with(&case, &mut NoObserver), None)
    };
    let wall = start.elapsed().as_secs_f64();
    let outcome = outcome.with_context(|| format!("simulation of {} failed", args.preset.display()))?;
    let doc = JsonReport::new(&preset.name, &args.preset, &overrides, &case, &outcome, wall);

    if args.json {
        println!("{}", doc.to_json()?);
    } else {
        print!("{}", format_table(&doc, args.stats));
    }

    if let (Some(dir), Some(rec)) = (&args.out, recorder) {
        write_outputs(dir, &doc, &case, &rec.rows())?;
        if !args.json {
            println!("\nwrote {}: report.json, case.toml, trace.csv, valve.png/.svg, piston.png/.svg", dir.display());
        }
    }
    if !doc.report.valid {
        let checks: Vec<&str> = doc.report.warnings.iter().map(|w| w.check.name()).collect();
        return Err(InvalidResult(checks.join(", ")).into());
    }
    Ok(())
}

/// Write report.json, case.toml (the resolved case), trace.csv and the two plots into `dir`.
pub fn write_outputs(dir: &Path, doc: &JsonReport, case: &Case, rows: &[TraceRow]) -> Result<()> {
    let write = |name: &str, text: &str| -> Result<()> {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
    };
    write("report.json", &(doc.to_json()? + "\n"))?;
    let header = format!(
        "Resolved case of `softswitch simulate {}{}{}` (every key, thesis units).",
        doc.preset_file,
        if doc.overrides.is_empty() { "" } else { " --set " },
        doc.overrides.join(" --set ")
    );
    write("case.toml", &softswitch_core::preset::to_toml(case, &header))?;
    let last = doc.report.periods_simulated.saturating_sub(1);
    let two = last_periods(rows, last, 2);
    write_trace_csv(&dir.join("trace.csv"), &two, case)?;
    let title = format!("{}: valve over two periods", doc.preset);
    save_panels(&dir.join("valve"), &title, &valve_panels(&two, case.params.period), 1000, 220)?;
    let one = last_periods(rows, last, 1);
    let title = format!(
        "{}: soft switch over the last period (efficiency {:.1} %, {})",
        doc.preset,
        doc.report.period.efficiency * 100.0,
        doc.report.period.verdict.name()
    );
    save_panels(
        &dir.join("piston"),
        &title,
        &piston_panels(&one, &doc.report, case.params.unlock_distance(), &case.circuit.components()),
        1000,
        340,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use softswitch_core::Verdict;
    use softswitch_core::simulate::Outcome;
    use std::sync::OnceLock;

    /// One short real run (design model, two periods), shared by the tests.
    fn run() -> &'static (Case, Outcome) {
        static RUN: OnceLock<(Case, Outcome)> = OnceLock::new();
        RUN.get_or_init(|| {
            let mut case = Case::default();
            case.settings.max_periods = 2;
            let o = simulate_with(&case, &mut NoObserver).expect("design simulates");
            (case, o)
        })
    }

    fn doc() -> JsonReport {
        let (case, o) = run();
        JsonReport::new("design", Path::new("presets/design.toml"), &["duty=0.6".into()], case, o, 0.125)
    }

    /// The raw JSON token of a top-level field.
    fn token<'a>(json: &'a str, key: &str) -> &'a str {
        let start = json.find(&format!("\"{key}\": ")).map(|i| i + key.len() + 4).expect("field present");
        let rest = &json[start..];
        &rest[..rest.find([',', '\n', '}']).unwrap_or(rest.len())]
    }

    #[test]
    fn json_is_flat_si_and_round_trips_floats() {
        let d = doc();
        let text = d.to_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for k in [
            "efficiency",
            "efficiency_absolute",
            "flow_duty",
            "control_valve_duty",
            "energy_load_j",
            "energy_pump_j",
            "peak_switch_pressure_pa",
            "peak_back_pressure_pa",
            "max_piston_displacement_m",
            "unlock_time_s",
            "reseat_time_s",
            "hits_stop",
            "verdict",
            "periods_simulated",
            "steps",
            "wall_time_s",
            "preset",
            "circuit",
            "stats",
            "ledger",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
        let r = &run().1.report;
        // Full precision: the printed token parses (correctly rounded) back to the same bits.
        for (k, x) in [
            ("efficiency", r.period.efficiency),
            ("energy_pump_j", r.period.energy_pump_j),
            ("peak_switch_pressure_pa", r.period.peak_switch_pressure_pa),
        ] {
            let back: f64 = token(&text, k).parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{k}: {} vs {x:?}", token(&text, k));
        }
        assert_eq!(v["verdict"], r.period.verdict.name());
        assert_eq!(v["wall_time_s"].as_f64(), Some(0.125));
        assert_eq!(v["steps"].as_u64(), Some(r.steps));
        assert_eq!(v["overrides"][0], "duty=0.6");
    }

    #[test]
    fn no_unlock_is_null() {
        let mut d = doc();
        d.report.period.unlock_time_s = None;
        d.report.period.unlock_relative_s = None;
        let v: serde_json::Value = serde_json::from_str(&d.to_json().unwrap()).unwrap();
        assert!(v["unlock_time_s"].is_null());
        assert!(format_table(&d, false).contains("unlock time (phase)                    none"));
    }

    #[test]
    fn table_shows_thesis_units_from_the_report() {
        let d = doc();
        let r = &d.report;
        let t = format_table(&d, false);
        for want in [
            format!("{:.2} %", r.period.efficiency * 100.0),
            format!("{:.2} %", r.period.efficiency_absolute * 100.0),
            format!("{:.3} MPa", r.period.peak_switch_pressure_pa * 1e-6),
            format!("{:.3} MPa", r.period.peak_back_pressure_pa * 1e-6),
            format!("{:.3} mm", r.period.max_piston_displacement_m * 1e3),
            format!("{:.6} J", r.period.ledger.closure_error_j),
            format!("{} / {}", r.steps, r.period.period_steps),
            r.period.verdict.describe().to_string(),
            "overrides: duty=0.6".to_string(),
        ] {
            assert!(t.contains(&want), "table lacks {want:?}:\n{t}");
        }
        if let Some(u) = r.period.unlock_time_s {
            assert!(t.contains(&format!("{:.3} ms", u * 1e3)));
        }
        assert!(!t.contains("rhs evaluations"), "stats only with --stats");
        assert!(format_table(&d, true).contains(&format!("rhs evaluations{}", " ".repeat(23))));
    }

    #[test]
    fn table_names_failing_criteria() {
        let mut d = doc();
        d.report.period.verdict = Verdict::EarlyUnlock;
        d.report.period.failures.early_unlock = true;
        d.report.period.failures.no_reseat = true;
        let t = format_table(&d, false);
        assert!(
            t.contains("early unlock (before the spool starts moving toward tank) [failing: early unlock, no reseat]"),
            "{t}"
        );
        assert_eq!(failing_criteria(&d.report.period), vec!["early unlock", "no reseat"]);
    }

    #[test]
    fn solver_flags_follow_the_sets() {
        let a = Args {
            preset: "p.toml".into(),
            set: vec!["duty=0.5".into(), "time_step_s=1e-6".into()],
            out: None,
            json: false,
            sample_interval_us: 10.0,
            stats: false,
            solver: crate::SolverArgs {
                solver: Some("adaptive".into()),
                dt: Some("2e-6".into()),
                rtol: Some("1e-8".into()),
                atol: None,
            },
        };
        assert_eq!(a.overrides(), ["duty=0.5", "time_step_s=1e-6", "solver=adaptive", "time_step_s=2e-6", "rtol=1e-8"]);
    }

    #[test]
    fn trace_csv_has_header_and_exact_values() {
        let rows = [TraceRow { t: 0.1, p_switch: 5.62e6 + 1.0 / 3.0, period: 4, command: 1.0, ..Default::default() }];
        let p = std::env::temp_dir().join(format!("softswitch-trace-test-{}.csv", std::process::id()));
        write_trace_csv(&p, &rows, &Case::default()).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let _ = std::fs::remove_file(&p);
        let mut lines = text.lines();
        // the thesis circuit's 22 columns: no passive piston or relief valve columns
        assert_eq!(lines.next().unwrap(), TraceRow::COLUMNS[..22].join(","));
        let vals: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(vals.len(), 22);
        assert_eq!((vals[0], vals[2], vals[3]), ("0.1", "4", "1"));
        assert_eq!(vals[8].parse::<f64>().unwrap().to_bits(), rows[0].p_switch.to_bits());
        assert!(lines.next().is_none());
    }
}
