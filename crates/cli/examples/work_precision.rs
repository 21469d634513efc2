//! Work-precision benchmark of the solvers (issue 6): error in efficiency (and every figure of
//! the accuracy bar) against right-hand-side evaluations and wall time per period, for the
//! thesis Euler solver at several steps and the adaptive Rosenbrock formulas at several
//! tolerances, on the baseline and an early-unlock case, measured side by side in one run.
//!
//! `cargo run --release -p softswitch-cli --example work_precision -- --out out/work-precision`
//!
//! The adaptive variants include the kept LU of the W-methods (`ros34pw2+lu`, `ros34pw3+lu`,
//! `Options::kept_lu`; more settings with `--kept RATIO,AGE,true|false`). `--cases a,b` (or
//! `all`: every preset), `--plot-cases a,b`, `--methods a,b`, `--no-euler`, `--quick` (three
//! tolerances), `--reference-dt S`. docs/work-precision.svg is
//! `-- --cases baseline,design,accumulator` (39 s); docs/solver.md has the tables.
//!
//! Writes `work_precision.csv` and the log-log plot `work_precision.png` / `.svg` (efficiency
//! error against right-hand sides and against wall time, one row of panels per case), and prints
//! the adaptive default against Euler at 1e-6 s. The reference is Euler at 5e-8 s (half the
//! accuracy bar's reference step, so the finest settings are still measured against something
//! better). Wall times are the median of `--repeat` runs (default 5); the machine is shared, so
//! the ratios within one run are what counts.

use anyhow::{Context, Result};
use plotters::prelude::*;
use softswitch_core::params::{DEFAULT_ATOL, DEFAULT_RTOL};
use softswitch_core::preset::load;
use softswitch_core::simulate::{NoObserver, Outcome};
use softswitch_core::solver::adaptive::{self, DEFAULT_METHOD, KeptLu, Method, Options};
use softswitch_core::solver::reference::{Deviation, Figures, euler_fine};
use softswitch_core::{Case, Solver};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// One measured setting.
struct Point {
    case: String,
    solver: String,
    setting: String,
    rhs: f64,
    wall_ms: f64,
    steps: f64,
    /// Jacobian evaluations per period (0 for Euler).
    jacobians: f64,
    /// LU factorisations per period (0 for Euler).
    lus: f64,
    efficiency: f64,
    d: Deviation,
    default: bool,
}

fn timed(repeat: usize, mut f: impl FnMut() -> Result<Outcome>) -> Result<(Outcome, f64)> {
    let mut times = Vec::new();
    let mut out = None;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let o = f()?;
        times.push(t0.elapsed().as_secs_f64());
        out = Some(o);
    }
    times.sort_by(f64::total_cmp);
    Ok((out.context("no run")?, times[times.len() / 2]))
}

/// The adaptive variants measured: a name, the formula and the kept LU (issue 23).
fn variants() -> Vec<(&'static str, Method, Option<KeptLu>)> {
    vec![
        ("ros4", Method::Ros4, None),
        ("ros34pw2", Method::Ros34Pw2, None),
        ("ros34pw2+lu", Method::Ros34Pw2, Some(KeptLu::DEFAULT)),
        ("ros34pw3+lu", Method::Ros34Pw3, Some(KeptLu::DEFAULT)),
        ("ros23", Method::Rosenbrock23, None),
    ]
}

/// The tolerances (rtol, atol) measured; `quick`: three of them.
fn tolerances(quick: bool) -> Vec<(f64, f64)> {
    if quick {
        vec![(1e-4, 1e-5), (3e-5, 3e-6), (3e-6, 3e-7)]
    } else {
        vec![(1e-4, 1e-5), (3e-5, 3e-6), (1e-5, 1e-6), (3e-6, 3e-7), (1e-6, 1e-7), (3e-7, 3e-8)]
    }
}

fn measure(case: &Case, name: &str, repeat: usize, reference: &Figures, cfg: &Config) -> Result<Vec<Point>> {
    let mut points = Vec::new();
    let mut push = |solver: &str, setting: String, o: &Outcome, wall: f64, default: bool| {
        let periods = o.report.periods_simulated as f64;
        let f = Figures::of(&o.report.period);
        points.push(Point {
            case: name.to_string(),
            solver: solver.to_string(),
            setting,
            rhs: o.stats.rhs_evals as f64 / periods,
            wall_ms: 1e3 * wall / periods,
            steps: o.stats.steps as f64 / periods,
            jacobians: o.stats.jacobians as f64 / periods,
            lus: o.stats.lu_factorizations as f64 / periods,
            efficiency: f.efficiency,
            d: Deviation::of(&f, reference),
            default,
        });
    };
    if cfg.euler {
        for dt in [4e-6, 2e-6, 1e-6, 5e-7, 2.5e-7] {
            let mut c = *case;
            c.settings.solver = Solver::Euler;
            c.settings.time_step = dt;
            let (o, wall) = timed(repeat, || Ok(softswitch_core::simulate::simulate(&c)?))?;
            push("euler", format!("dt={dt:e}"), &o, wall, false);
        }
    }
    let mut all: Vec<(String, Method, Option<KeptLu>)> =
        variants().into_iter().map(|(n, m, k)| (n.to_string(), m, k)).collect();
    for k in &cfg.kept {
        all.push((
            format!("ros34pw2+lu({};{};{})", k.max_ratio, k.jac_max_age, k.refresh_on_reject),
            Method::Ros34Pw2,
            Some(*k),
        ));
    }
    let chosen: Vec<_> =
        all.iter().filter(|v| v.0.contains('(') || cfg.methods.as_ref().is_none_or(|m| m.contains(&v.0))).collect();
    for (rtol, atol) in tolerances(cfg.quick) {
        // the variants side by side at each tolerance, alternating, so that the shared
        // machine's drift falls on all of them alike
        let mut runs = Vec::new();
        for &(label, method, kept_lu) in &chosen {
            let label = label.as_str();
            let mut c = *case;
            c.settings.solver = Solver::Adaptive;
            c.settings.rtol = rtol;
            c.settings.atol = atol;
            let mut opts = Options::from_case(&c);
            opts.method = *method;
            opts.kept_lu = *kept_lu;
            match adaptive::simulate_with(&c, &opts, &mut NoObserver) {
                Ok(o) => runs.push((label, *method, *kept_lu, c, opts, o, Vec::new())),
                Err(e) => eprintln!("{name} {label} rtol {rtol:e}: {e}"),
            }
        }
        for _ in 0..repeat {
            for r in runs.iter_mut() {
                let t0 = Instant::now();
                let o = adaptive::simulate_with(&r.3, &r.4, &mut NoObserver)?;
                r.6.push(t0.elapsed().as_secs_f64());
                r.5 = o;
            }
        }
        for (label, method, kept_lu, _, _, o, mut times) in runs {
            times.sort_by(f64::total_cmp);
            let wall = times[times.len() / 2];
            let default = method == DEFAULT_METHOD && kept_lu.is_none() && rtol == DEFAULT_RTOL && atol == DEFAULT_ATOL;
            push(label, format!("rtol={rtol:e};atol={atol:e}"), &o, wall, default);
        }
    }
    Ok(points)
}

/// What to measure.
struct Config {
    euler: bool,
    quick: bool,
    methods: Option<Vec<String>>,
    /// Further kept-LU settings of ros34pw2 to measure (`--kept RATIO,AGE,true|false`).
    kept: Vec<KeptLu>,
}

fn csv(points: &[Point]) -> String {
    let mut s = String::from(
        "case,solver,setting,default,rhs_evals_per_period,wall_ms_per_period,steps_per_period,\
         jacobians_per_period,lu_factorizations_per_period,efficiency,\
         efficiency_error_pp,flow_duty_error_pp,peak_error_pct,times_error_ms,same_verdict,within_bar\n",
    );
    for p in points {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.0},{:.4},{:.0},{:.0},{:.0},{:.6},{:.5},{:.5},{:.4},{:.5},{},{}",
            p.case,
            p.solver,
            p.setting,
            p.default,
            p.rhs,
            p.wall_ms,
            p.steps,
            p.jacobians,
            p.lus,
            p.efficiency,
            p.d.efficiency_pp,
            p.d.flow_duty_pp,
            p.d.peak_pct,
            p.d.times_ms,
            p.d.same_verdict,
            p.d.within_bar()
        );
    }
    s
}

/// Smallest error drawn on the log axis, percentage points.
const ERROR_FLOOR: f64 = 1e-4;

fn plot<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    points: &[Point],
    cases: &[String],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("plot: {err:?}");
    root.fill(&WHITE).map_err(e)?;
    let root =
        root.titled("Work-precision: efficiency error against work per period", ("sans-serif", 22)).map_err(e)?;
    let rows = root.split_evenly((cases.len(), 2));
    let mut solvers: Vec<&str> = Vec::new();
    for p in points {
        if !solvers.contains(&p.solver.as_str()) {
            solvers.push(&p.solver);
        }
    }
    for (ci, case) in cases.iter().enumerate() {
        for (k, area) in rows[2 * ci..2 * ci + 2].iter().enumerate() {
            let pts: Vec<&Point> = points.iter().filter(|p| &p.case == case).collect();
            let x = |p: &Point| if k == 0 { p.rhs } else { p.wall_ms };
            let (x0, x1) = pts.iter().map(|p| x(p)).fold((f64::MAX, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            let y1 = pts.iter().map(|p| p.d.efficiency_pp).fold(0.1f64, f64::max) * 2.0;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{case}: against {}", if k == 0 { "right-hand sides" } else { "wall time" }),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((x0 / 1.5..x1 * 1.5).log_scale(), (ERROR_FLOOR..y1).log_scale())
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(if k == 0 { "right-hand sides per period" } else { "wall time per period, ms" })
                .y_desc("efficiency error, pp")
                .x_label_formatter(&|v| softswitch_cli::plot::tick_label(*v))
                .y_label_formatter(&|v| softswitch_cli::plot::tick_label(*v))
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(e)?;
            // the accuracy bar
            chart
                .draw_series(LineSeries::new([(x0 / 1.5, 0.1), (x1 * 1.5, 0.1)], BLACK.mix(0.4)))
                .map_err(e)?
                .label("accuracy bar 0.1 pp")
                .legend(|(a, b)| PathElement::new([(a, b), (a + 16, b)], BLACK.mix(0.4)));
            for (si, solver) in solvers.iter().enumerate() {
                // Euler in grey; each line joins its settings in order of tolerance (or step)
                let color =
                    if *solver == "euler" { RGBColor(110, 110, 110) } else { softswitch_cli::plot::palette(si) };
                let line: Vec<(f64, f64)> = pts
                    .iter()
                    .filter(|p| p.solver == *solver)
                    .map(|p| (x(p), p.d.efficiency_pp.max(ERROR_FLOOR)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
                    .map_err(e)?
                    .label(*solver)
                    .legend(move |(a, b)| PathElement::new([(a, b), (a + 16, b)], color.stroke_width(2)));
                chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(e)?;
            }
            // the default setting, ringed
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.default)
                        .map(|p| Circle::new((x(p), p.d.efficiency_pp.max(ERROR_FLOOR)), 7, BLACK.stroke_width(2))),
                )
                .map_err(e)?;
            softswitch_cli::plot::draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out = PathBuf::from("out/work-precision");
    let mut repeat = 5;
    let mut cases = vec!["baseline".to_string(), "unlock-low".to_string()];
    let mut cfg = Config { euler: true, quick: false, methods: None, kept: Vec::new() };
    let mut reference_dt = 5e-8;
    let mut plot_cases: Option<Vec<String>> = None;
    let mut i = 0;
    while i < args.len() {
        let value = |i: usize| args.get(i + 1).cloned().with_context(|| format!("{} needs a value", args[i]));
        match args[i].as_str() {
            "--out" => out = PathBuf::from(value(i)?),
            "--repeat" => repeat = value(i)?.parse().context("--repeat: a whole number")?,
            "--cases" => cases = value(i)?.split(',').map(String::from).collect(),
            "--plot-cases" => plot_cases = Some(value(i)?.split(',').map(String::from).collect()),
            "--methods" => cfg.methods = Some(value(i)?.split(',').map(String::from).collect()),
            "--kept" => {
                let v = value(i)?;
                let f: Vec<&str> = v.split(',').collect();
                anyhow::ensure!(f.len() == 3, "--kept RATIO,AGE,true|false");
                cfg.kept.push(KeptLu {
                    max_ratio: f[0].parse().context("--kept: ratio")?,
                    jac_max_age: f[1].parse().context("--kept: age")?,
                    refresh_on_reject: f[2].parse().context("--kept: true or false")?,
                });
            }
            "--reference-dt" => reference_dt = value(i)?.parse().context("--reference-dt: seconds")?,
            "--no-euler" => {
                cfg.euler = false;
                i += 1;
                continue;
            }
            "--quick" => {
                cfg.quick = true;
                i += 1;
                continue;
            }
            other => anyhow::bail!(
                "unknown argument {other} (--out DIR, --repeat N, --cases a,b|all, --plot-cases a,b, \
                 --methods a,b, --reference-dt S, --no-euler, --quick)"
            ),
        }
        i += 2;
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets");
    if cases == ["all"] {
        cases = std::fs::read_dir(&dir)?
            .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".toml").map(String::from))
            .collect();
        cases.sort();
    }
    let mut points = Vec::new();
    for name in &cases {
        let case = load(&dir.join(format!("{name}.toml")))?.case;
        eprintln!("{name}: reference (Euler at {reference_dt:e} s) ...");
        let reference = euler_fine(&case, reference_dt)?;
        points.extend(measure(&case, name, repeat, &reference, &cfg)?);
    }
    let cases = plot_cases.unwrap_or(cases);
    std::fs::write(out.join("work_precision.csv"), csv(&points))?;
    softswitch_cli::plot::init_fonts();
    let size = (1200, 450 * cases.len() as u32 + 40);
    plot(BitMapBackend::new(&out.join("work_precision.png"), size).into_drawing_area(), &points, &cases)?;
    plot(SVGBackend::new(&out.join("work_precision.svg"), size).into_drawing_area(), &points, &cases)?;
    for name in &cases {
        let euler = points.iter().find(|p| &p.case == name && p.solver == "euler" && p.setting == "dt=1e-6");
        let def = points.iter().find(|p| &p.case == name && p.default);
        if let (Some(e), Some(a)) = (euler, def) {
            println!(
                "{name}: adaptive default ({} {}) {:.0} rhs and {:.2} ms per period, error {:.4} pp, within bar {}; \
                 Euler 1e-6 s {:.0} rhs and {:.2} ms, error {:.4} pp: {:.1}x fewer rhs, {:.1}x less wall time",
                a.solver,
                a.setting,
                a.rhs,
                a.wall_ms,
                a.d.efficiency_pp,
                a.d.within_bar(),
                e.rhs,
                e.wall_ms,
                e.d.efficiency_pp,
                e.rhs / a.rhs,
                e.wall_ms / a.wall_ms
            );
        }
    }
    eprintln!("wrote {}/work_precision.csv, .png, .svg", out.display());
    Ok(())
}
