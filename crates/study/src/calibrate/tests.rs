//! The calibration machinery against a known truth, and its input errors.

use super::*;
use std::path::Path;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh scratch folder under the target folder.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("softswitch-calibrate-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Deterministic standard normal draws (splitmix64 and Box-Muller), so the test's noise is the
/// same on every machine.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Cases whose efficiency is smooth in Cd and air around the truth (no change of unlock regime
/// between the start and the truth; the thesis cases' regime jumps are docs/calibrate.md's topic).
const CASES: [&str; 5] = ["baseline", "control", "pressure-low", "unlock-low", "unlock-high"];

/// The cases with a measured pressure series: two, so that every leave-one-out fit keeps one
/// (without a series the efficiencies alone trade Cd against air, and the fit drifts along it).
/// Not unlock-high: its late unlock puts steep edges in its trace that shift with the
/// parameters, and the fit then stops short of the minimum (docs/calibrate.md).
const SERIES: [&str; 2] = ["baseline", "control"];

fn calibration_text(series: bool) -> String {
    let mut t = String::from(
        "[calibrate]\n\
         data = \"measured.toml\"\n\
         presets = \"PRESETS\"\n\
         protocol = \"command-duty\"\n\
         cases = [\"baseline\", \"control\", \"pressure-low\", \"unlock-low\", \"unlock-high\"]\n\
         efficiency_sigma_pct = 0.2\n\
         set = { solver = \"adaptive\" }\n\
         \n\
         [[calibrate.parameter]]\n\
         key = \"discharge_coefficient\"\n\
         min = 0.5\n\
         max = 0.8\n\
         source = \"test\"\n\
         \n\
         [[calibrate.parameter]]\n\
         key = \"air_switch_pct\"\n\
         min = 2.0\n\
         max = 7.0\n\
         source = \"test\"\n",
    );
    if series {
        for c in SERIES {
            t.push_str(&format!(
                "\n[[calibrate.series]]\nfile = \"{c}.csv\"\ncase = \"{c}\"\nsigma = {{ switch_pressure_mpa = 0.05 }}\n"
            ));
        }
    }
    t.replace("PRESETS", &repo().join("presets").display().to_string().replace('\\', "/"))
}

/// Synthetic measurements from the model at known values plus known noise (efficiency 0.2
/// points, switched pressure 0.05 MPa over 40 samples of a period of two cases): the fit finds
/// the values inside its reported 95 % intervals, the intervals are narrower than the bounds,
/// and leave-one-out predicts the left-out cases to about the noise level, far better than the
/// mean of the others.
#[test]
fn calibrate_recovers_known_values_and_the_noise_level() {
    let dir = scratch("truth");
    let truth = [0.63, 3.5];
    let (sigma_eff, sigma_p) = (0.2, 0.05);
    // 1. a placeholder data file to load the cases, then the model's answers at the truth
    let mut data = String::new();
    for c in CASES {
        data.push_str(&format!("[[efficiency]]\ncase = \"{c}\"\nvalue_pct = 0.0\nsource = \"synthetic\"\n\n"));
    }
    std::fs::write(dir.join("measured.toml"), &data).unwrap();
    let file = dir.join("calibration.toml");
    std::fs::write(&file, calibration_text(false)).unwrap();
    let placeholder = spec::load(&file).unwrap();
    let mut with_series = placeholder.clone();
    let mut phases = Vec::new();
    for c in SERIES {
        let i = CASES.iter().position(|n| *n == c).unwrap();
        let period = placeholder.cases[i].case.params.period;
        let ph: Vec<f64> = (0..40).map(|k| k as f64 * period / 40.0).collect();
        with_series.series.push(spec::Series {
            file: dir.join(format!("{c}.csv")),
            case: i,
            phase_s: ph.clone(),
            columns: vec![(0, sigma_p, vec![0.0; ph.len()])],
        });
        phases.push(ph);
    }
    let mut noise = Noise(7);
    let mut data = String::new();
    for (i, c) in CASES.iter().enumerate() {
        let run = eval::run_case(&with_series, i, &truth, &crate::runner::never, None);
        assert!(run.ok() && run.valid, "{c} at the truth: {run:?}");
        let e = run.efficiency * 100.0 + sigma_eff * noise.normal();
        data.push_str(&format!("[[efficiency]]\ncase = \"{c}\"\nvalue_pct = {e}\nsource = \"synthetic\"\n\n"));
        if let Some(k) = SERIES.iter().position(|n| n == c) {
            let mut csv = String::from("time_s,switch_pressure_mpa\n");
            for (t, p) in phases[k].iter().zip(&run.series[0][0]) {
                csv.push_str(&format!("{t},{}\n", p * 1e-6 + sigma_p * noise.normal()));
            }
            std::fs::write(dir.join(format!("{c}.csv")), csv).unwrap();
        }
    }
    std::fs::write(dir.join("measured.toml"), data).unwrap();
    std::fs::write(&file, calibration_text(true)).unwrap();

    // 2. calibrate from the presets' values (Cd 0.6, air 4 %)
    let spec = spec::load(&file).unwrap();
    assert_eq!(spec.series.len(), SERIES.len());
    let progress = |_: usize| {};
    let ev = Evaluator::new(&spec, Vec::new(), None, &crate::runner::never, &progress);
    let cal = calibrate(&spec, &ev, &Args::default(), true, &|| {}).unwrap();
    for (j, p) in spec.parameters.iter().enumerate() {
        let (x, se) = (cal.fit.x[j], cal.statistics.std_error[j]);
        assert!((x - truth[j]).abs() <= report::Z95 * se, "{}: fitted {x} +- {se}, truth {}", p.key, truth[j]);
        assert!(2.0 * report::Z95 * se < 0.5 * (p.max - p.min), "{}: interval +-{se} is not informative", p.key);
        assert!((p.start - truth[j]).abs() > 2.0 * report::Z95 * se, "{}: the start is already inside", p.key);
    }
    let h = report::headline(&spec, &cal);
    let (loo, others) = (h.loo_efficiency_rms[0].unwrap(), h.loo_efficiency_rms[1].unwrap());
    assert!(loo > 0.25 * sigma_eff && loo < 3.0 * sigma_eff, "leave-one-out RMS {loo} against noise {sigma_eff}");
    assert!(loo < 0.5 * others, "leave-one-out {loo} against the mean of the others {others}");
    assert_eq!(cal.left_out.len(), CASES.len());

    // 3. the output folder, and a resume that replays the journal without a new run
    let out = dir.join("out");
    let args = Args { file: file.clone(), out: Some(out.clone()), threads: Some(1), ..Args::default() };
    // one leave-one-out fit is enough for the files
    let args = Args { leave_out: vec!["unlock-low".into()], ..args };
    run(&args, &crate::NoFront).unwrap();
    let first: Vec<String> = ["summary.md", "parameters.csv", "cases.csv", "leave-one-out.csv", "calibrated.toml"]
        .iter()
        .map(|f| std::fs::read_to_string(out.join(f)).unwrap())
        .collect();
    let journal = std::fs::read_to_string(out.join("journal.jsonl")).unwrap();
    let resumed = Args { resume: true, threads: Some(2), ..args };
    run(&resumed, &crate::NoFront).unwrap();
    let again: Vec<String> = ["summary.md", "parameters.csv", "cases.csv", "leave-one-out.csv", "calibrated.toml"]
        .iter()
        .map(|f| std::fs::read_to_string(out.join(f)).unwrap())
        .collect();
    assert_eq!(first, again, "a resumed calibration on two threads writes the same bytes");
    assert_eq!(std::fs::read_to_string(out.join("journal.jsonl")).unwrap(), journal, "the resume made no new run");
    // calibrated.toml is a full preset at the fitted values
    let preset = softswitch_core::preset::load(&out.join("calibrated.toml")).unwrap();
    let cd = (softswitch_core::keys::spec("discharge_coefficient").unwrap().get)(&preset.case);
    assert!((cd - cal.fit.x[0]).abs() < 1e-12, "calibrated.toml holds Cd {cd}, the fit {}", cal.fit.x[0]);
}

fn bad(text: &str) -> String {
    let dir = scratch("bad");
    std::fs::copy(repo().join("data/thesis-measured.toml"), dir.join("measured.toml")).unwrap();
    let presets = repo().join("presets").display().to_string().replace('\\', "/");
    let file = dir.join("bad.toml");
    std::fs::write(&file, text.replace("PRESETS", &presets)).unwrap();
    match spec::load(&file) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "[calibrate]\ndata = \"measured.toml\"\npresets = \"PRESETS\"\n";
const CD: &str = "[[calibrate.parameter]]\nkey = \"discharge_coefficient\"\nmin = 0.5\nmax = 0.8\nsource = \"s\"\n";

/// Bad tables are refused before anything runs, naming the key and line.
#[test]
fn bad_calibration_tables_name_the_key_and_line() {
    let e = bad(&format!("{HEAD}protocol = \"fast\"\n{CD}"));
    assert!(e.contains("protocol") && e.contains(":4:") && e.contains("flow-duty"), "{e}");
    let e =
        bad(&format!("{HEAD}\n[[calibrate.parameter]]\nkey = \"gap_um\"\nmin = 20.0\nmax = 2000.0\nsource = \"s\"\n"));
    assert!(e.contains("max") && e.contains("out of range") && e.contains("1000"), "{e}");
    let e =
        bad(&format!("{HEAD}\n[[calibrate.parameter]]\nkey = \"period_s\"\nmin = 0.1\nmax = 0.2\nsource = \"s\"\n"));
    assert!(e.contains("period_s") && e.contains("differs between the cases"), "{e}");
    let e =
        bad(&format!("{HEAD}\n[[calibrate.parameter]]\nkey = \"gapp_um\"\nmin = 20.0\nmax = 40.0\nsource = \"s\"\n"));
    assert!(e.contains("unknown key `gapp_um`"), "{e}");
    let e = bad(&format!("{HEAD}\n[[calibrate.parameter]]\nkey = \"gap_um\"\nmin = 20.0\nmax = 40.0\n"));
    assert!(e.contains("source"), "{e}");
    let e = bad(HEAD);
    assert!(e.contains("parameter"), "{e}");
    let e = bad(&format!("{HEAD}cases = [\"baseline\", \"nosuch\"]\n{CD}"));
    assert!(e.contains("nosuch"), "{e}");
    let e = bad(&format!("{HEAD}reference = \"updated-1\"\n{CD}"));
    assert!(e.contains("reference") && e.contains("not one of the cases"), "{e}");
    let e = bad(&format!(
        "{HEAD}{CD}\n[[calibrate.series]]\nfile = \"none.csv\"\ncase = \"baseline\"\nsigma = {{ switch_pressure_mpa = 0.1 }}\n"
    ));
    assert!(e.contains("none.csv") && e.contains("cannot read"), "{e}");
    let e = bad(&format!(
        "{HEAD}{CD}\n[[calibrate.series]]\nfile = \"x.csv\"\ncase = \"baseline\"\nsigma = {{ pressure = 0.1 }}\n"
    ));
    assert!(e.contains("unknown signal `pressure`"), "{e}");
}

/// A series whose times leave the period is refused with the CSV's line.
#[test]
fn a_series_outside_the_period_names_its_line() {
    let dir = scratch("series");
    std::fs::copy(repo().join("data/thesis-measured.toml"), dir.join("measured.toml")).unwrap();
    std::fs::write(dir.join("rig.csv"), "time_s,switch_pressure_mpa\n0.0,5.0\n0.2,5.1\n").unwrap();
    let presets = repo().join("presets").display().to_string().replace('\\', "/");
    let text = format!(
        "{HEAD}{CD}\n[[calibrate.series]]\nfile = \"rig.csv\"\ncase = \"baseline\"\nsigma = {{ switch_pressure_mpa = 0.1 }}\n"
    )
    .replace("PRESETS", &presets);
    let file = dir.join("c.toml");
    std::fs::write(&file, text).unwrap();
    let e = spec::load(&file).unwrap_err();
    assert_eq!(e.line, Some(3), "{e}");
    assert!(e.to_string().contains("rig.csv") && e.to_string().contains("0.15"), "{e}");
}

/// Verdicts are matched to Table 4.3's rows as the thesis reads them.
#[test]
fn verdicts_agree_with_the_rows_they_should() {
    use softswitch_core::metrics::Verdict::*;
    assert_eq!(report::agrees("Baseline", Proper), Some(true));
    assert_eq!(report::agrees("Early Unlock", LateUnlock), Some(false));
    assert_eq!(report::agrees("Late Unlock", LateUnlock), Some(true));
    assert_eq!(report::agrees("Not late (row label: except Flow)", EarlyUnlock), Some(true));
    assert_eq!(report::agrees("Not late (row label: except Flow)", LateUnlock), Some(false));
    assert_eq!(report::agrees("Control", NotApplicable), None);
}

/// The shipped calibration files load: the twelve measured cases, their parameters, every
/// fitted key the same in every case (or the file would be refused).
#[test]
fn the_shipped_calibrations_load() {
    for (name, keys) in
        [("thesis", 4), ("hose", 5), ("leakage", 5), ("rig", 6), ("instrument", 6), ("load-line", 5), ("spool", 6)]
    {
        let s = spec::load(&repo().join(format!("presets/calibrate/{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.cases.len(), 12, "{name}");
        assert_eq!(s.parameters.len(), keys, "{name}");
        assert_eq!(s.cases[s.reference].name, "baseline", "{name}");
        assert!(s.cases.iter().all(|c| c.efficiency_pct.is_some() && c.flow_duty.is_some()), "{name}");
        assert_eq!(s.protocol, spec::Protocol::FlowDuty, "{name}");
    }
}
