//! The writers of `softswitch reproduce`'s items: each runs its compute step of the engine
//! ([`softswitch_study::reproduce::items`]) and turns the typed results into plots, CSVs and
//! report text.

// Every `Panel` literal ends in `..Panel::default()`, also where it names all of today's
// fields, so the items keep compiling when the shared plot module gains a field.
#![allow(clippy::needless_update)]

use anyhow::Result;
use softswitch_core::RunReport;
use softswitch_core::metrics::{ValveEvents, throttling_efficiency};
use softswitch_core::simulate::Outcome;
use softswitch_core::trace::TraceRow;

use super::table::{Table, fixed, fixed_opt, sig_digits, write_numeric_csv};
use super::{Ctx, ItemDoc, TableRef, protocol};
use crate::plot::bars::{Bars, save_bars};
use crate::plot::{Panel, Series, save_panels};
use softswitch_study::StudyError;
use softswitch_study::reproduce::{self, Run, TABLE_4_2, Used, items};
use softswitch_study::sweep::spec::Target;

const MS: f64 = 1e3;
const MM: f64 = 1e3;
const MPA: f64 = 1e-6;
const MM2: f64 = 1e6;
const PCT: f64 = 100.0;
const WIDTH: u32 = 1100;
/// Name of the spike row in the summaries (the tests look it up).
const SPIKE_ROW: &str = "pressure spike: peak P_switch after the load port closes (t3)";

/// Run an item's compute step of the engine; its error as the command reports it.
fn compute<T>(ctx: &Ctx, step: impl FnOnce(&reproduce::Inputs) -> Result<T, StudyError>) -> Result<T> {
    step(&ctx.inputs).map_err(StudyError::into_inner)
}

/// List the presets an item used (and the files they extend) in its document.
fn add_used(doc: &mut ItemDoc, used: &Used) {
    for p in &used.presets {
        if !doc.presets.contains(p) {
            doc.presets.push(p.clone());
        }
    }
    for f in &used.files {
        if !doc.preset_files.contains(f) {
            doc.preset_files.push(f.clone());
        }
    }
}

fn new_doc(id: &str) -> ItemDoc {
    let title = super::ITEMS.iter().find(|i| i.id == id).map_or("", |i| i.title);
    ItemDoc { id: id.into(), title: title.into(), ..ItemDoc::default() }
}

fn line(label: &str, color: usize, points: Vec<(f64, f64)>) -> Series {
    Series { label: label.into(), points, color }
}

/// (phase in ms, value) for every trace row.
fn over_phase(rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.phase * MS, f(r))).collect()
}

/// t1-t4 as vertical markers, ms. Labels of events closer than `MERGE_MS` share one text
/// ("t1,t2") on the first line so they do not print over each other.
fn event_markers(ev: &ValveEvents) -> Vec<(f64, String)> {
    const MERGE_MS: f64 = 4.0;
    let mut out: Vec<(f64, String)> = Vec::new();
    let mut anchor: Option<usize> = None;
    for (n, t) in [("t1", ev.tank_close_s), ("t2", ev.load_open_s), ("t3", ev.load_close_s), ("t4", ev.tank_open_s)] {
        let Some(t) = t else { continue };
        let x = t * MS;
        match anchor {
            Some(a) if (x - out[a].0).abs() < MERGE_MS => {
                out[a].1.push(',');
                out[a].1.push_str(n);
                out.push((x, String::new()));
            }
            _ => {
                anchor = Some(out.len());
                out.push((x, n.to_string()));
            }
        }
    }
    out
}

/// The verdict, with the failed validity checks when the report is not valid, so that no table
/// shows a flagged figure as a plain result.
fn verdict(r: &RunReport) -> String {
    if r.valid { r.period.verdict.name().to_string() } else { format!("{} [{}]", r.period.verdict.name(), validity(r)) }
}

/// "valid", or the failed checks (docs/simulate.md, validity checks).
fn validity(r: &RunReport) -> String {
    if r.valid {
        "valid".into()
    } else {
        let checks: Vec<&str> = r.warnings.iter().map(|w| w.check.name()).collect();
        format!("NOT VALID ({})", checks.join(", "))
    }
}

fn steady(r: &RunReport) -> String {
    if r.steady_state_reached {
        format!("yes ({} periods)", r.periods_simulated)
    } else {
        format!("no (cap of {} periods hit)", r.periods_simulated)
    }
}

/// The path to hand to the plot writers for `<dir>/<name>.png` and `.svg`: they call
/// `with_extension`, which would cut an id like `fig-2.6` at its dot, so a placeholder extension
/// is added for them to replace.
fn stem(dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    dir.join(format!("{name}.plot"))
}

fn rel(doc_dir: &str, file: &str) -> String {
    format!("{doc_dir}/{file}")
}

/// Write the usual last-period trace (phase, piston, pressures) of a run.
fn write_profile_csv(path: &std::path::Path, run: &Run) -> Result<()> {
    let rows: Vec<Vec<f64>> =
        run.rows.iter().map(|r| vec![r.phase * MS, r.x_piston * MM, r.p_switch * MPA, r.p_back * MPA]).collect();
    write_numeric_csv(path, &["phase_ms", "x_piston_mm", "p_switch_mpa", "p_back_mpa"], &rows, 7)
}

/// A summary table of quantity / model / measured / unit.
fn summary_table() -> Table {
    Table::new(&["quantity", "model", "thesis measured", "unit"])
}

fn q(t: &mut Table, name: &str, model: String, measured: Option<String>, unit: &str) {
    t.push(vec![name.into(), model, measured.unwrap_or_else(|| "-".into()), unit.into()]);
}

fn event_rows(t: &mut Table, ev: &ValveEvents) {
    for (n, v) in [
        ("t1: tank port closes", ev.tank_close_s),
        ("t2: load port opens", ev.load_open_s),
        ("t3: load port closes", ev.load_close_s),
        ("t4: tank port opens", ev.tank_open_s),
    ] {
        q(t, n, fixed_opt(v.map(|x| x * MS), 2), None, "ms into the period");
    }
}

// ---------------------------------------------------------------------------------------------

/// Fig 2.6: valve command, spool displacement and port areas, design model, 60 % duty, two periods.
pub fn fig_2_6(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::fig_2_6)?;
    add_used(&mut doc, &c.used);
    let (case, run, t0) = (c.case, &c.run, c.t0);
    let rows: Vec<Vec<f64>> = run
        .rows
        .iter()
        .map(|r| vec![(r.t - t0) * MS, r.command, r.spool * MM, r.area_load * MM2, r.area_tank * MM2])
        .collect();
    write_numeric_csv(
        &dir.join("trace.csv"),
        &["time_ms", "command_load", "spool_mm", "area_load_mm2", "area_tank_mm2"],
        &rows,
        7,
    )?;
    let pts = |k: usize| rows.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
    let stroke = case.params.spool_stroke() * MM;
    let panels = vec![
        Panel {
            title: "Valve command (1 = load, 0 = tank)".into(),
            x_label: "time (ms)".into(),
            y_label: "command".into(),
            series: vec![line("", 0, pts(1))],
            y_range: Some((-0.1, 1.15)),
            ..Panel::default()
        },
        Panel {
            title: format!("Spool displacement (0 = load port fully open, {stroke:.3} mm = tank port fully open)"),
            x_label: "time (ms)".into(),
            y_label: "spool (mm)".into(),
            series: vec![line("", 0, pts(2))],
            y_range: Some((-0.08 * stroke, 1.12 * stroke)),
            ..Panel::default()
        },
        Panel {
            title: "Valve port areas (geometric, before Cd)".into(),
            x_label: "time (ms)".into(),
            y_label: "area (mm^2)".into(),
            series: vec![line("load port A_l", 1, pts(3)), line("tank port A_t", 2, pts(4))],
            ..Panel::default()
        },
    ];
    save_panels(&stem(&dir, id), "Fig 2.6 (model): design model, 60 % command duty, two periods", &panels, WIDTH, 260)?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.data.push(rel(id, "trace.csv"));

    let r = run.report();
    let cd = case.params.discharge_coefficient;
    let (max_l, max_t) = (c.max_area_load, c.max_area_tank);
    let mut t = summary_table();
    q(&mut t, "command duty", fixed(case.params.duty * PCT, 1), None, "%");
    q(&mut t, "control valve duty (load port open)", fixed(r.period.control_valve_duty * PCT, 2), None, "%");
    event_rows(&mut t, &r.period.valve_events);
    q(&mut t, "full-open load port A_l", sig_digits(max_l * MM2, 4), None, "mm^2");
    q(&mut t, "full-open load port Cd*A_l", sig_digits(cd * max_l * MM2, 4), None, "mm^2");
    q(&mut t, "full-open tank port A_t", sig_digits(max_t * MM2, 4), None, "mm^2");
    q(&mut t, "full-open tank port Cd*A_t", sig_digits(cd * max_t * MM2, 4), None, "mm^2");
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables.push(TableRef {
        caption: "Valve timing and areas (last simulated period)".into(),
        csv: rel(id, "summary.csv"),
    });
    doc.text.push(
        "The valve schedule of the design model (no delays, Eq 2.2) at 60 % command duty over two periods: \
         command, spool position (Eq 2.3, constant-velocity travel, 12 ms toward load and 22 ms toward tank) and \
         the geometric load and tank port areas (Eqs 2.4-2.6). The valve does not depend on the pressures, so \
         this figure is exact for any run of the design model."
            .into(),
    );
    Ok(doc)
}

/// Fig 2.9: piston displacement over one cycle, design model.
pub fn fig_2_9(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, |i| items::profile(i, "design"))?;
    add_used(&mut doc, &c.used);
    let (case, run) = (c.case, &c.run);
    write_profile_csv(&dir.join("trace.csv"), run)?;
    let r = run.report();
    let markers = event_markers(&r.period.valve_events);
    let xu = case.params.unlock_distance() * MM;
    let xmax = case.params.max_displacement * MM;
    let tp = case.params.period * MS;
    let panels = vec![
        Panel {
            title: "Soft switch piston displacement".into(),
            x_label: "time in period (ms)".into(),
            y_label: "x_p (mm)".into(),
            series: vec![
                line("piston", 0, over_phase(&run.rows, |r| r.x_piston * MM)),
                line(&format!("unlock distance {xu:.2} mm"), 2, vec![(0.0, xu), (tp, xu)]),
                line(&format!("maximum displacement {xmax:.1} mm"), 6, vec![(0.0, xmax), (tp, xmax)]),
            ],
            markers: markers.clone(),
            y_range: Some((-0.5, xmax * 1.12)),
            ..Panel::default()
        },
        Panel {
            title: "Pressures".into(),
            x_label: "time in period (ms)".into(),
            y_label: "pressure (MPa)".into(),
            series: vec![
                line("switched volume P_switch", 1, over_phase(&run.rows, |r| r.p_switch * MPA)),
                line("behind the piston P_back", 0, over_phase(&run.rows, |r| r.p_back * MPA)),
            ],
            markers,
            ..Panel::default()
        },
    ];
    save_panels(
        &stem(&dir, id),
        "Fig 2.9 (model): design model, one cycle at cyclic steady state",
        &panels,
        WIDTH,
        330,
    )?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.data.push(rel(id, "trace.csv"));
    let mut t = summary_table();
    q(&mut t, "command duty", fixed(case.params.duty * PCT, 1), None, "%");
    q(&mut t, "maximum piston displacement", fixed(r.period.max_piston_displacement_m * MM, 3), None, "mm");
    q(&mut t, "unlock distance x_unlock", fixed(xu, 3), None, "mm");
    q(&mut t, "unlock time", fixed_opt(r.period.unlock_time_s.map(|x| x * MS), 2), None, "ms into the period");
    q(&mut t, "unlock relative to t_off + t_d", fixed_opt(r.period.unlock_relative_s.map(|x| x * MS), 2), None, "ms");
    q(&mut t, "reseat time", fixed_opt(r.period.reseat_time_s.map(|x| x * MS), 2), None, "ms into the period");
    q(&mut t, "peak P_switch", fixed(r.period.peak_switch_pressure_pa * MPA, 3), None, "MPa");
    q(&mut t, "efficiency (Eq 4.1)", fixed(r.period.efficiency * PCT, 2), None, "%");
    q(&mut t, "flow duty", fixed(r.period.flow_duty * PCT, 2), None, "%");
    q(&mut t, "verdict (section 4.1)", verdict(r), None, "");
    q(&mut t, "steady state", steady(r), None, "");
    q(&mut t, "validity", validity(r), None, "");
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables.push(TableRef { caption: "Piston events (last period)".into(), csv: rel(id, "summary.csv") });
    doc.text.push(
        "Piston displacement and the two pressures of the design model over its last simulated period (cyclic \
         steady state), with the valve phases t1-t4 marked. The thesis' text describes this cycle: a first \
         displacement as the valve moves to load, a slow creep from leakage while it is open, unlock during the \
         transition to tank, vibration in the open position below the 12.7 mm stop, and reseating."
            .into(),
    );
    Ok(doc)
}

/// Fig 3.7: energy lost in the internal piston ports per cycle against the port area.
pub fn fig_3_7(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::fig_3_7)?;
    add_used(&mut doc, &c.used);
    let (case, r) = (c.case, &c.report);
    let designed = c.designed_area;
    let load = r.period.energy_load_j;
    let rows: Vec<Vec<f64>> = c.curve.iter().map(|&(a_mm2, l)| vec![a_mm2, l, l / load * PCT]).collect();
    write_numeric_csv(&dir.join("curve.csv"), &["area_mm2", "loss_j_per_cycle", "loss_pct_of_load_energy"], &rows, 6)?;
    let ld = c.loss_designed;
    let blocked = case.params.internal_port_area;
    let panels = vec![Panel {
        title: format!(
            "Energy to load per cycle: {load:.2} J; loss at the designed area: {ld:.3} J ({:.2} % of it)",
            ld / load * PCT
        ),
        x_label: "internal piston port area (mm^2)".into(),
        y_label: "energy lost per cycle (J)".into(),
        series: vec![
            line("loss in the internal ports", 0, rows.iter().map(|r| (r[0], r[1])).collect()),
            line(
                &format!("designed: six 2.54 mm holes, {:.1} mm^2", designed * MM2),
                1,
                vec![(designed * MM2 - 4.0, ld), (designed * MM2 + 4.0, ld)],
            ),
        ],
        markers: vec![
            (designed * MM2, format!(" {:.1} designed", designed * MM2)),
            (blocked * MM2, format!(" {:.1} A_t,in", blocked * MM2)),
        ],
        ..Panel::default()
    }];
    save_panels(&stem(&dir, id), "Fig 3.7 (model): design model at 60 % duty", &panels, WIDTH, 520)?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.data.push(rel(id, "curve.csv"));
    let mut t = summary_table();
    q(&mut t, "designed internal port area (six 2.54 mm holes)", fixed(designed * MM2, 2), None, "mm^2");
    q(&mut t, "energy lost at the designed area", sig_digits(ld, 4), None, "J per cycle");
    q(&mut t, "energy to load (Eq 4.1 numerator)", sig_digits(load, 4), None, "J per cycle");
    q(&mut t, "loss over energy to load", fixed(ld / load * PCT, 3), None, "%");
    q(&mut t, "energy from the pump", sig_digits(r.period.energy_pump_j, 4), None, "J per cycle");
    q(&mut t, "energy lost at the spring-blocked area A_t,in", sig_digits(c.loss_blocked, 4), None, "J per cycle");
    q(&mut t, "integral of abs(Q_lock)^3 dt", format!("{:.4e}", r.period.lock_flow_cubed_integral), None, "m^9/s^2");
    q(&mut t, "verdict (section 4.1)", verdict(r), None, "");
    q(&mut t, "steady state", steady(r), None, "");
    q(&mut t, "validity", validity(r), None, "");
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables
        .push(TableRef { caption: "Internal port loss at the designed area".into(), csv: rel(id, "summary.csv") });
    doc.text.push(
        "The design model has no internal piston port in its dynamics (Eq 2.19), so, as model-notes describes, \
         the loss is a post-processing of its own lock flow: for an internal port area A, E_loss = integral of \
         rho/2 |Q_lock|^3 / (Cd A)^2 dt over the last period (Cd = 0.6). The curve is exact in 1/A^2; the \
         marker is the designed area (six 2.54 mm holes); the 16.5 mm^2 line is the area left by the spring \
         (section 4.2), shown for reference. The thesis' own numbers for this figure are withheld; ours are \
         stated in the table."
            .into(),
    );
    Ok(doc)
}

/// Figs 4.1 and 4.2: piston displacement, P_switch and P_back of one case with t1-t4 marked.
fn profiles(ctx: &Ctx, id: &str, name: &str, fig: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, |i| items::profile(i, name))?;
    add_used(&mut doc, &c.used);
    let (case, run, preset_name) = (c.case, &c.run, &c.name);
    write_profile_csv(&dir.join("trace.csv"), run)?;
    let r = run.report();
    let markers = event_markers(&r.period.valve_events);
    let xu = case.params.unlock_distance() * MM;
    let tp = case.params.period * MS;
    let piston_title = match case.circuit.held_at() {
        Some(x) => format!("Piston displacement (held at {:.2} mm)", x * MM),
        None => "Piston displacement".into(),
    };
    let panels = vec![
        Panel {
            title: piston_title,
            x_label: "time in period (ms)".into(),
            y_label: "x_p (mm)".into(),
            series: vec![
                line("piston", 0, over_phase(&run.rows, |r| r.x_piston * MM)),
                line(&format!("unlock distance {xu:.2} mm"), 2, vec![(0.0, xu), (tp, xu)]),
            ],
            markers: markers.clone(),
            y_range: Some((
                -0.5,
                (case.params.max_displacement * MM).max(r.period.max_piston_displacement_m * MM) * 1.1,
            )),
            ..Panel::default()
        },
        Panel {
            title: "Switched-volume pressure P_switch".into(),
            x_label: "time in period (ms)".into(),
            y_label: "P_switch (MPa)".into(),
            series: vec![line("", 1, over_phase(&run.rows, |r| r.p_switch * MPA))],
            markers: markers.clone(),
            ..Panel::default()
        },
        Panel {
            title: "Back-volume pressure P_back".into(),
            x_label: "time in period (ms)".into(),
            y_label: "P_back (MPa)".into(),
            series: vec![line("", 0, over_phase(&run.rows, |r| r.p_back * MPA))],
            markers,
            ..Panel::default()
        },
    ];
    let title = format!("Fig {fig} (model): {preset_name} case, last period");
    save_panels(&stem(&dir, id), &title, &panels, WIDTH, 260)?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.data.push(rel(id, "trace.csv"));
    let m = &ctx.inputs.measured;
    let mut t = summary_table();
    let spike = m.spike(name);
    q(&mut t, SPIKE_ROW, fixed_opt(run.spike.map(|p| p * MPA), 3), spike.map(|s| fixed(s.value_mpa, 2)), "MPa");
    q(&mut t, "peak P_switch over the whole period", fixed(r.period.peak_switch_pressure_pa * MPA, 3), None, "MPa");
    for c in m.caption_value.iter().filter(|c| c.case == name) {
        q(&mut t, &format!("{} ({})", c.quantity, c.source), "-".into(), Some(fixed(c.value, 2)), &c.unit);
    }
    q(&mut t, "peak P_back", fixed(r.period.peak_back_pressure_pa * MPA, 3), None, "MPa");
    q(&mut t, "maximum piston displacement", fixed(r.period.max_piston_displacement_m * MM, 3), None, "mm");
    q(&mut t, "unlock relative to t_off + t_d", fixed_opt(r.period.unlock_relative_s.map(|x| x * MS), 2), None, "ms");
    event_rows(&mut t, &r.period.valve_events);
    let eff = m.efficiency(name);
    q(&mut t, "efficiency (Eq 4.1)", fixed(r.period.efficiency * PCT, 2), eff.map(|e| fixed(e.value_pct, 1)), "%");
    let fd = m.flow_duty(name);
    q(&mut t, "flow duty", fixed(r.period.flow_duty * PCT, 2), fd.map(|e| fixed(e.value_pct, 1)), "%");
    q(&mut t, "command duty", fixed(case.params.duty * PCT, 1), None, "%");
    q(&mut t, "control valve duty", fixed(r.period.control_valve_duty * PCT, 2), None, "%");
    q(&mut t, "verdict (section 4.1)", verdict(r), None, "");
    q(&mut t, "steady state", steady(r), None, "");
    q(&mut t, "validity", validity(r), None, "");
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables.push(TableRef { caption: format!("{preset_name} case (last period)"), csv: rel(id, "summary.csv") });
    let sources: Vec<String> =
        [spike.map(|s| s.source.clone()), eff.map(|e| e.source.clone()), fd.map(|f| f.source.clone())]
            .into_iter()
            .flatten()
            .collect();
    doc.text.push(format!(
        "Piston displacement, switched-volume and back-volume pressures of the `{}` preset over its last simulated \
         period, with the valve phases marked: t1 tank port closes, t2 load port opens, t3 load port closes, t4 \
         tank port opens. Measured values: {}.",
        preset_name,
        if sources.is_empty() { "none".to_string() } else { sources.join("; ") }
    ));
    Ok(doc)
}

/// Fig 4.1: control case.
pub fn fig_4_1(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    profiles(ctx, id, "control", "4.1")
}

/// Fig 4.2: baseline case.
pub fn fig_4_2(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    profiles(ctx, id, "baseline", "4.2")
}

/// Figs 4.3-4.7: each Table 4.2 case beside the baseline.
pub fn figs_4_3_4_7(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::figs_4_3_4_7)?;
    add_used(&mut doc, &c.used);
    let (names, presets, cases, runs) = (&c.names, &c.presets, &c.cases, &c.runs);
    for (n, run) in names.iter().zip(runs) {
        write_profile_csv(&dir.join(format!("trace-{n}.csv")), run)?;
        doc.data.push(rel(id, &format!("trace-{n}.csv")));
    }
    let base = &runs[0];
    for (k, (fig, param, high, low)) in TABLE_4_2.iter().enumerate() {
        let mut panels = Vec::new();
        for (j, (tag, name)) in [("(a) high", high), ("(b) low", low)].into_iter().enumerate() {
            let i = 1 + 2 * k + j;
            let run = &runs[i];
            let desc = presets[i].description.clone().unwrap_or_else(|| name.to_string());
            let label = format!("{name} ({})", verdict(run.report()));
            let base_label = format!("baseline ({})", verdict(base.report()));
            panels.push(Panel {
                title: format!("{tag}: {desc}"),
                x_label: "time in period (ms)".into(),
                y_label: "x_p (mm)".into(),
                series: vec![
                    line(&base_label, 0, over_phase(&base.rows, |r| r.x_piston * MM)),
                    line(&label, 1, over_phase(&run.rows, |r| r.x_piston * MM)),
                ],
                y_range: Some((-0.5, cases[i].params.max_displacement * MM * 1.15)),
                ..Panel::default()
            });
            panels.push(Panel {
                title: format!("{tag}: switched-volume pressure"),
                x_label: "time in period (ms)".into(),
                y_label: "P_switch (MPa)".into(),
                series: vec![
                    line("baseline", 0, over_phase(&base.rows, |r| r.p_switch * MPA)),
                    line(name, 1, over_phase(&run.rows, |r| r.p_switch * MPA)),
                ],
                ..Panel::default()
            });
        }
        let name = format!("fig-{fig}");
        save_panels(
            &stem(&dir, &name),
            &format!("Fig {fig} (model): {param}, beside the baseline"),
            &panels,
            WIDTH,
            240,
        )?;
        doc.images.push(rel(id, &format!("{name}.png")));
    }
    let m = &ctx.inputs.measured;
    let mut t = Table::new(&[
        "figure",
        "case",
        "command duty (%)",
        "model flow duty (%)",
        "measured flow duty (%)",
        "model spike after t3 (MPa)",
        "model max x_p (mm)",
        "model unlock - (t_off + t_d) (ms)",
        "model verdict",
        "model efficiency (%)",
    ]);
    for (i, (n, run)) in names.iter().zip(runs).enumerate() {
        let r = run.report();
        let fig = if i == 0 {
            "-".to_string()
        } else {
            format!("{}{}", TABLE_4_2[(i - 1) / 2].0, if i % 2 == 1 { "a" } else { "b" })
        };
        t.push(vec![
            fig,
            n.to_string(),
            fixed(cases[i].params.duty * PCT, 1),
            fixed(r.period.flow_duty * PCT, 2),
            m.flow_duty(n).map_or("-".into(), |e| fixed(e.value_pct, 1)),
            fixed_opt(run.spike.map(|p| p * MPA), 3),
            fixed(r.period.max_piston_displacement_m * MM, 3),
            fixed_opt(r.period.unlock_relative_s.map(|x| x * MS), 2),
            verdict(r),
            fixed(r.period.efficiency * PCT, 2),
        ]);
    }
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables
        .push(TableRef { caption: "The Table 4.2 cases (last period of each)".into(), csv: rel(id, "summary.csv") });
    doc.text.push(
        "Each figure overlays one parameter's high case (a) and low case (b) on the baseline: piston \
         displacement and switched-volume pressure over the last simulated period. The cases are the presets \
         of Table 4.2, each on the baseline (Updated Model 3) with the command duty of the table; the thesis \
         adjusted the duty on the rig to hold the flow duty near 30 %, so the measured flow duty is shown beside \
         the model's. Verdicts are the section 4.1 criteria as the core evaluates them."
            .into(),
    );
    Ok(doc)
}

/// Fig 4.10: the design model and Updated Models 1-3 at the baseline operating point.
pub fn fig_4_10(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::fig_4_10)?;
    add_used(&mut doc, &c.used);
    let (names, bp, cases, runs) = (c.names, c.baseline, &c.cases, &c.runs);
    for (n, c) in names.iter().zip(cases) {
        let header = format!(
            "{n}.toml with the baseline's period_s, duty and pump_flow_lpm (softswitch reproduce, {id}).\n\
             Every key is stated; run it with `softswitch simulate` to get this curve again."
        );
        let file = format!("case-{n}.toml");
        std::fs::write(dir.join(&file), softswitch_core::preset::to_toml(c, &header))?;
        doc.data.push(rel(id, &file));
    }
    for (n, run) in names.iter().zip(runs) {
        write_profile_csv(&dir.join(format!("trace-{n}.csv")), run)?;
        doc.data.push(rel(id, &format!("trace-{n}.csv")));
    }
    let label = |n: &str, r: &RunReport| format!("{n} ({})", verdict(r));
    let panels = vec![
        Panel {
            title: "Piston displacement".into(),
            x_label: "time in period (ms)".into(),
            y_label: "x_p (mm)".into(),
            series: names
                .iter()
                .zip(runs)
                .enumerate()
                .map(|(i, (n, run))| line(&label(n, run.report()), i, over_phase(&run.rows, |r| r.x_piston * MM)))
                .collect(),
            y_range: Some((-0.5, bp.max_displacement * MM * 1.15)),
            ..Panel::default()
        },
        Panel {
            title: "Switched-volume pressure".into(),
            x_label: "time in period (ms)".into(),
            y_label: "P_switch (MPa)".into(),
            series: names
                .iter()
                .zip(runs)
                .enumerate()
                .map(|(i, (n, run))| line(n, i, over_phase(&run.rows, |r| r.p_switch * MPA)))
                .collect(),
            ..Panel::default()
        },
    ];
    save_panels(
        &stem(&dir, id),
        "Fig 4.10 (model): model updates at the baseline operating point (T, duty, pump flow of baseline.toml)",
        &panels,
        WIDTH,
        340,
    )?;
    doc.images.push(rel(id, &format!("{id}.png")));
    let mut t = Table::new(&[
        "model",
        "unlock distance (mm)",
        "max x_p (mm)",
        "unlock time (ms)",
        "reseat time (ms)",
        "peak P_switch (MPa)",
        "efficiency (%)",
        "flow duty (%)",
        "verdict",
    ]);
    for (i, (n, run)) in names.iter().zip(runs).enumerate() {
        let r = run.report();
        t.push(vec![
            n.to_string(),
            fixed(cases[i].params.unlock_distance() * MM, 3),
            fixed(r.period.max_piston_displacement_m * MM, 3),
            fixed_opt(r.period.unlock_time_s.map(|x| x * MS), 2),
            fixed_opt(r.period.reseat_time_s.map(|x| x * MS), 2),
            fixed(r.period.peak_switch_pressure_pa * MPA, 3),
            fixed(r.period.efficiency * PCT, 2),
            fixed(r.period.flow_duty * PCT, 2),
            verdict(r),
        ]);
    }
    t.write_csv(&dir.join("summary.csv"))?;
    doc.tables
        .push(TableRef { caption: "Model updates on the baseline (last period)".into(), csv: rel(id, "summary.csv") });
    doc.text.push(format!(
        "\"On the baseline\" is read as the baseline's operating point: each model preset is run with the \
         switching period ({:.3} s), command duty ({:.0} %) and pump flow ({:.2} L/min) of `baseline.toml`, and \
         keeps everything Table 4.4 lists as a model update (delays, tank pressure, viscosity, load pressure, \
         check valve, spring preload and rate, shim, hole diameter, air, gap). Applying the baseline's load \
         pressure or preload too would erase the difference between Updated Models 1 and 2, which Table 4.4 \
         makes in exactly those rows. Updated Model 3 at this point is the baseline case itself. The thesis' \
         figure also shows the measured baseline trace, which is not in the repository.",
        bp.period,
        bp.duty * PCT,
        bp.pump_flow * 60e3
    ));
    Ok(doc)
}

/// Table 4.3: switched-volume pressure spike per case, model beside measured.
pub fn table_4_3(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::table_4_3)?;
    add_used(&mut doc, &c.used);
    let (names, cases, runs) = (&c.names, &c.cases, &c.runs);
    let m = &ctx.inputs.measured;
    let mut t = Table::new(&[
        "case",
        "thesis row",
        "model verdict",
        "model spike (MPa)",
        "measured spike (MPa)",
        "model - measured (MPa)",
        "model spike - P_tank (MPa)",
        "model peak over the whole period (MPa)",
        "load pressure (MPa)",
    ]);
    let mut model_v = Vec::new();
    let mut meas_v = Vec::new();
    for (i, (n, run)) in names.iter().zip(runs).enumerate() {
        let r = run.report();
        let s = m.spike(n);
        let pk = run.spike.map(|p| p * MPA);
        model_v.push(pk);
        meas_v.push(s.map(|s| s.value_mpa));
        let diff = match (pk, s) {
            (Some(a), Some(b)) => fixed(a - b.value_mpa, 3),
            _ => "-".into(),
        };
        t.push(vec![
            n.to_string(),
            s.map_or("-".into(), |s| s.thesis_row.clone()),
            verdict(r),
            fixed_opt(pk, 3),
            s.map_or("-".into(), |s| fixed(s.value_mpa, 2)),
            diff,
            fixed_opt(pk.map(|p| p - cases[i].params.tank_pressure * MPA), 3),
            fixed(r.period.peak_switch_pressure_pa * MPA, 3),
            fixed(cases[i].params.load_pressure * MPA, 2),
        ]);
    }
    t.write_csv(&dir.join("table.csv"))?;
    doc.tables
        .push(TableRef { caption: "Table 4.3: switched-volume pressure spike".into(), csv: rel(id, "table.csv") });
    let bars = Bars {
        title: "Table 4.3: switched-volume pressure spike (peak after t3), model (absolute) and measured".into(),
        y_label: "pressure (MPa)".into(),
        categories: names.iter().map(|s| s.to_string()).collect(),
        series: vec![("model".into(), model_v), ("measured (Table 4.3)".into(), meas_v)],
        reference: Some((cases[1].params.load_pressure * MPA, "baseline load pressure".into())),
    };
    save_bars(&stem(&dir, id), &bars, WIDTH + 300, 520)?;
    doc.images.push(rel(id, &format!("{id}.png")));
    let sources: Vec<String> = m.pressure_spike.iter().map(|s| format!("{}: {}", s.case, s.source)).collect();
    doc.text.push(
        "The model's switched-volume pressure spike of each preset, beside the spike measured on the prototype \
         (Table 4.3). The thesis' spike happens during the valve's transition to tank (its baseline value, 2.43 \
         MPa, is far below the load pressure), so the model's spike is the peak P_switch from the moment the \
         load port closes (t3) to the end of the last simulated period, taken at every solver step; the peak \
         over the whole period, which includes the load-port-open plateau, is listed too. The model's values \
         are absolute; the thesis does not say whether its transducers read gauge pressure, so the spike above \
         the tank pressure is listed as well. The thesis row says whether the thesis saw an early or a late \
         unlock; the model verdict is ours (section 4.1 criteria)."
            .into(),
    );
    doc.text.push(format!("Sources of the measured values: {}.", sources.join("; ")));
    Ok(doc)
}

/// Table 4.5: efficiency per case, model beside measured.
pub fn table_4_5(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::table_4_5)?;
    add_used(&mut doc, &c.used);
    let (names, cases, outs) = (&c.names, &c.cases, &c.outs);
    let m = &ctx.inputs.measured;
    let mut t = Table::new(&[
        "case",
        "command duty (%)",
        "model flow duty (%)",
        "measured flow duty (%)",
        "model efficiency (%)",
        "measured efficiency (%)",
        "model - measured (points)",
        "model efficiency, absolute pressures (%)",
        "model efficiency with back-volume flow (%)",
        "model verdict",
    ]);
    let mut model_v = Vec::new();
    let mut meas_v = Vec::new();
    for (i, (n, o)) in names.iter().zip(outs).enumerate() {
        let r = &o.report;
        let e = m.efficiency(n);
        let eta = r.period.efficiency * PCT;
        model_v.push(Some(eta));
        meas_v.push(e.map(|e| e.value_pct));
        t.push(vec![
            n.to_string(),
            fixed(cases[i].params.duty * PCT, 1),
            fixed(r.period.flow_duty * PCT, 2),
            m.flow_duty(n).map_or("-".into(), |f| fixed(f.value_pct, 1)),
            fixed(eta, 2),
            e.map_or("-".into(), |e| fixed(e.value_pct, 1)),
            e.map_or("-".into(), |e| fixed(eta - e.value_pct, 2)),
            fixed(r.period.efficiency_absolute * PCT, 2),
            fixed(r.period.efficiency_with_back_flow * PCT, 2),
            verdict(r),
        ]);
    }
    t.write_csv(&dir.join("table.csv"))?;
    doc.tables.push(TableRef { caption: "Table 4.5: efficiency".into(), csv: rel(id, "table.csv") });
    let verdict_note = protocols(ctx, &mut doc, id, &c)?;
    let at_flow_v = c
        .resolved
        .iter()
        .map(|r| r.as_ref().and_then(|r| r.found.as_ref().ok()).map(|f| f.report.period.efficiency * PCT))
        .collect();
    let bars = Bars {
        title: "Table 4.5: efficiency (Eq 4.1, tank-referenced), model at both protocols and measured".into(),
        y_label: "efficiency (%)".into(),
        categories: names.iter().map(|s| s.to_string()).collect(),
        series: vec![
            ("model at the command duty".into(), model_v),
            ("model at the measured flow duty".into(), at_flow_v),
            ("measured (Table 4.5)".into(), meas_v),
        ],
        reference: None,
    };
    save_bars(&stem(&dir, id), &bars, WIDTH + 300, 520)?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.text.push(
        "Efficiency (Eq 4.1) of each preset's last simulated period with pressures measured from the tank \
         line, beside the prototype's measured efficiency (Table 4.5, experiment rows). The thesis' model row \
         is withheld. The same ratio with absolute pressures and the efficiency that also counts the back \
         volume's flow to load are listed for reference, labelled; the thesis leaves that flow out. Flow duty \
         differs between model and rig because the presets keep Table 4.2's command duty rather than re-tuning \
         it to the measured flow duty; the second table re-tunes it (below)."
            .into(),
    );
    doc.text.push(format!(
        "Two protocols, side by side. At the command duty: each preset as it is, at Table 4.2's command duty \
         (the first table). At the measured flow duty, section 4.1's own protocol: the rig's command duty was \
         adjusted until the flow duty held near 30 %, so each case's command duty is re-solved on the model \
         until its flow duty equals the flow duty measured for that case (Tables 4.1 and 4.2), within {} \
         percentage points (half the last printed digit). The search is the one of `sweep \
         --target-flow-duty` (docs/sweep.md), started at the preset's command duty, over command duties \
         {:.0}-{:.0} % with at most {} runs, with the preset's own solver. A case whose search fails (the \
         measured flow duty is not bracketed, or no run lands) shows no model figure and says why; a case \
         whose run fails a validity check keeps its figures with NOT VALID in its verdict. Neither enters \
         the RMS of the valid rows; the RMS over every row with a figure is listed too, labelled. Nothing is \
         fitted: only the command duty moves, and only to match the measured flow duty.",
        fixed(protocol::TOLERANCE * PCT, 2),
        Target::DUTY_RANGE.0 * PCT,
        Target::DUTY_RANGE.1 * PCT,
        Target::MAX_EVALUATIONS
    ));
    doc.text.push(verdict_note);
    let sources: Vec<String> = m
        .efficiency
        .iter()
        .map(|e| format!("{}: {}", e.case, e.source))
        .chain(m.flow_duty.iter().map(|f| format!("{} flow duty: {}", f.case, f.source)))
        .collect();
    doc.text.push(format!("Sources of the measured values: {}.", sources.join("; ")));
    Ok(doc)
}

/// Thesis section 4.1: Table 4.5 under both protocols (at the command duty; at the measured flow
/// duty, the command duty re-solved), with the verdicts and each protocol's RMS residual. Writes
/// `protocols.csv` and `rms.csv`; returns each case's re-solved run (`None`: no measured flow duty)
/// and a sentence naming the cases whose verdict changes between the protocols.
fn protocols(ctx: &Ctx, doc: &mut ItemDoc, id: &str, c: &items::Table45) -> Result<String> {
    let dir = ctx.item_dir(id)?;
    let m = &ctx.inputs.measured;
    let (names, cases, outs, resolved, tally) = (&c.names, &c.cases, &c.outs, &c.resolved, &c.tally);
    let mut t = Table::new(&[
        "case",
        "thesis row (Table 4.3)",
        "measured flow duty (%)",
        "measured efficiency (%)",
        "command duty (%)",
        "at command duty: model flow duty (%)",
        "at command duty: model efficiency (%)",
        "at command duty: model - measured (points)",
        "at command duty: model verdict",
        "re-solved command duty (%)",
        "at measured flow duty: model flow duty (%)",
        "at measured flow duty: model efficiency (%)",
        "at measured flow duty: model - measured (points)",
        "at measured flow duty: model verdict",
        "search",
    ]);
    for (i, n) in names.iter().enumerate() {
        let r = &outs[i].report;
        let e = m.efficiency(n).map(|e| e.value_pct);
        let dash = || "-".to_string();
        let mut row = vec![
            n.to_string(),
            m.spike(n).map_or_else(dash, |s| s.thesis_row.clone()),
            m.flow_duty(n).map_or_else(dash, |f| fixed(f.value_pct, 1)),
            e.map_or_else(dash, |e| fixed(e, 1)),
            fixed(cases[i].params.duty * PCT, 1),
            fixed(r.period.flow_duty * PCT, 2),
            fixed(r.period.efficiency * PCT, 2),
            e.map_or_else(dash, |e| fixed(r.period.efficiency * PCT - e, 2)),
            verdict(r),
        ];
        match &resolved[i] {
            None => {
                row.extend([dash(), dash(), dash(), dash(), dash()]);
                row.push("not searched: no measured flow duty".into());
            }
            Some(res) => match &res.found {
                Err(err) => {
                    row.extend([dash(), dash(), dash(), dash(), dash()]);
                    row.push(format!("FAILED after {} runs: {}", res.work.simulations, err.replace(['\n', '\r'], " ")));
                }
                Ok(f) => {
                    let rr = &f.report;
                    row.extend([
                        fixed(f.duty * PCT, 3),
                        fixed(rr.period.flow_duty * PCT, 3),
                        fixed(rr.period.efficiency * PCT, 2),
                        e.map_or_else(dash, |e| fixed(rr.period.efficiency * PCT - e, 2)),
                        verdict(rr),
                        format!("{} runs", f.evaluations),
                    ]);
                }
            },
        }
        t.push(row);
    }
    t.write_csv(&dir.join("protocols.csv"))?;
    doc.tables.push(TableRef {
        caption: "Table 4.5 under both protocols: at the command duty and at the measured flow duty".into(),
        csv: rel(id, "protocols.csv"),
    });

    let mut s = Table::new(&[
        "protocol",
        "rows",
        "cases compared",
        "RMS of model - measured (points)",
        "mean of model - measured (points)",
        "largest |model - measured| (points)",
        "valid rows with proper operation",
        "left out",
    ]);
    let label = ["at the command duty", "at the measured flow duty (command duty re-solved)"];
    // the valid rows, then every row with a figure (the NOT VALID ones are then not left out)
    for (rows, only_valid) in [("valid rows only", true), ("every row with a figure (NOT VALID ones included)", false)]
    {
        for (k, tk) in tally.iter().enumerate() {
            let st = protocol::stats(if only_valid { &tk.valid } else { &tk.every });
            s.push(vec![
                label[k].into(),
                rows.into(),
                st.map_or("0".into(), |x| x.n.to_string()),
                st.map_or("-".into(), |x| fixed(x.rms, 2)),
                st.map_or("-".into(), |x| fixed(x.mean, 2)),
                st.map_or("-".into(), |x| fixed(x.max_abs, 2)),
                if only_valid { tk.proper.to_string() } else { "-".into() },
                {
                    let l: Vec<&String> =
                        tk.left_out.iter().filter(|x| only_valid || !x.ends_with("(not valid)")).collect();
                    if l.is_empty() {
                        "none".into()
                    } else {
                        l.iter().map(|x| x.as_str()).collect::<Vec<_>>().join("; ")
                    }
                },
            ]);
        }
    }
    s.write_csv(&dir.join("rms.csv"))?;
    doc.tables.push(TableRef {
        caption: "Residuals against Table 4.5's measured efficiencies, per protocol".into(),
        csv: rel(id, "rms.csv"),
    });
    let note = if c.changed.is_empty() {
        "No case changes verdict between the two protocols.".into()
    } else {
        let changed: Vec<String> =
            c.changed.iter().map(|(n, a, b)| format!("{n} ({} -> {})", a.name(), b.name())).collect();
        format!("Cases whose verdict changes between the protocols: {}.", changed.join("; "))
    };
    Ok(note)
}

/// Fig 4.13: efficiency against control valve duty: throttling, PWM without and with soft switch.
pub fn fig_4_13(ctx: &Ctx, id: &str) -> Result<ItemDoc> {
    let dir = ctx.item_dir(id)?;
    let mut doc = new_doc(id);
    let c = compute(ctx, items::fig_4_13)?;
    add_used(&mut doc, &c.used);
    let mut t = Table::new(&[
        "command duty (%)",
        "soft switch: control valve duty (%)",
        "soft switch: flow duty (%)",
        "soft switch: efficiency (%)",
        "soft switch: verdict",
        "no soft switch: control valve duty (%)",
        "no soft switch: flow duty (%)",
        "no soft switch: efficiency (%)",
        "throttling at the soft switch's control valve duty (%)",
    ]);
    let cell = |o: &Result<Outcome, softswitch_core::Error>, f: &dyn Fn(&RunReport) -> String| match o {
        Ok(o) => f(&o.report),
        Err(e) => format!("error: {e}"),
    };
    let mut curves: [Vec<(f64, f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for p in &c.points {
        let (d, ss, none) = (p.duty, &p.soft, &p.none);
        for (j, o) in [ss, none].into_iter().enumerate() {
            if let Ok(o) = o {
                let r = &o.report;
                curves[j].push((
                    r.period.control_valve_duty * PCT,
                    r.period.flow_duty * PCT,
                    r.period.efficiency * PCT,
                ));
            }
        }
        t.push(vec![
            fixed(d * PCT, 1),
            cell(ss, &|r| fixed(r.period.control_valve_duty * PCT, 2)),
            cell(ss, &|r| fixed(r.period.flow_duty * PCT, 2)),
            cell(ss, &|r| fixed(r.period.efficiency * PCT, 2)),
            cell(ss, &|r| verdict(r)),
            cell(none, &|r| fixed(r.period.control_valve_duty * PCT, 2)),
            cell(none, &|r| fixed(r.period.flow_duty * PCT, 2)),
            cell(none, &|r| fixed(r.period.efficiency * PCT, 2)),
            cell(ss, &|r| fixed(throttling_efficiency(r.period.control_valve_duty) * PCT, 2)),
        ]);
    }
    t.write_csv(&dir.join("table.csv"))?;
    write_ranges(&dir.join("ranges.csv"), &c.ranges)?;
    let throttle = vec![(0.0, 0.0), (100.0, 100.0)];
    let panel = |x: usize, x_label: &str, title: &str| Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "efficiency (%)".into(),
        series: vec![
            line("throttling (efficiency = duty)", 6, throttle.clone()),
            line(
                "PWM without soft switch",
                1,
                curves[1].iter().map(|c| (if x == 0 { c.0 } else { c.1 }, c.2)).collect(),
            ),
            line("PWM with soft switch", 0, curves[0].iter().map(|c| (if x == 0 { c.0 } else { c.1 }, c.2)).collect()),
        ],
        y_range: Some((0.0, 105.0)),
        ..Panel::default()
    };
    let panels = vec![
        panel(
            0,
            "control valve duty: fraction of the period the load port is open (%)",
            "Against control valve duty (the thesis' axis)",
        ),
        panel(1, "flow duty: load volume over pump volume (%)", "Against flow duty (alternative axis)"),
    ];
    save_panels(
        &stem(&dir, id),
        "Fig 4.13 (model): baseline parameters, command duty 5-95 % in 2.5 % steps",
        &panels,
        WIDTH,
        420,
    )?;
    doc.images.push(rel(id, &format!("{id}.png")));
    doc.tables.push(TableRef {
        caption: "Where one strategy beats another, on the 2.5 % grid of command duty".into(),
        csv: rel(id, "ranges.csv"),
    });
    doc.tables.push(TableRef { caption: "Efficiency per command duty".into(), csv: rel(id, "table.csv") });
    doc.text.push(
        "The baseline preset run at command duties from 5 % to 95 % in 2.5 % steps, once with the soft switch \
         and once with the piston held at 0 (PWM without soft switch, `circuit = none`). The x axis is the \
         control valve duty, the fraction of the period the load port is open, which differs from the command \
         duty through the 44 ms / 7 ms delays and the transition times. The throttling reference is \
         efficiency = duty (a throttle passing that fraction of the pump flow at load pressure). The thesis' \
         thresholds are withheld; the table gives ours point by point."
            .into(),
    );
    Ok(doc)
}

/// The runs of consecutive command duties where each comparison of the strategies holds, as
/// rows of command duty and control valve duty ranges (Fig 4.13's withheld thresholds, ours).
fn write_ranges(path: &std::path::Path, ranges: &[(&str, Vec<items::Span>)]) -> Result<()> {
    let mut t = Table::new(&[
        "comparison",
        "command duty from (%)",
        "command duty to (%)",
        "control valve duty from (%)",
        "control valve duty to (%)",
    ]);
    for (name, spans) in ranges {
        for &(d0, d1, c0, c1) in spans {
            t.push(vec![
                name.to_string(),
                fixed(d0 * PCT, 1),
                fixed(d1 * PCT, 1),
                fixed(c0 * PCT, 2),
                fixed(c1 * PCT, 2),
            ]);
        }
        if spans.is_empty() {
            t.push(vec![name.to_string(), "-".into(), "-".into(), "-".into(), "-".into()]);
        }
    }
    t.write_csv(path)
}
