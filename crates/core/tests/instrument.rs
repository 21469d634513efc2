//! The instrument model (rig option `instrument`, docs/model.md "Instrument model"): a
//! post-processor that leaves the model's figures alone, off by default, and reads the baseline
//! the way its parts say it should.
#![cfg(feature = "preset")]

use softswitch_core::simulate::simulate;
use softswitch_core::{Case, PeriodReport, RunReport, Solver, preset};
use std::path::PathBuf;

fn case(name: &str, set: &[&str]) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    let mut c = preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case;
    preset::apply_overrides(&mut c, &set.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
    c
}

/// The report without its as-measured part, to compare the model's figures.
fn model_part(r: &RunReport) -> RunReport {
    RunReport { period: PeriodReport { as_measured: None, ..r.period }, ..*r }
}

/// Off (the default, or any instrument key set with `instrument = false`): no as-measured part,
/// the same report bit for bit and the same JSON (no `as_measured` field). On: the model's own
/// figures are exactly those of the run with it off, on either solver (it only reads).
#[test]
fn the_instrument_model_only_reads_and_is_off_by_default() {
    for solver in [Solver::Euler, Solver::Adaptive] {
        let fast = |mut c: Case| {
            if solver == Solver::Adaptive {
                c.settings = softswitch_core::Settings::fast();
            }
            c
        };
        let base = fast(case("baseline.toml", &[]));
        assert!(!base.params.rig.instrument.enabled);
        let off = simulate(&base).unwrap().report;
        assert_eq!(off.period.as_measured, None);
        let json = serde_json::to_string(&off).unwrap();
        assert!(!json.contains("as_measured"), "{solver:?}");
        let tuned_off = fast(case("baseline.toml", &["gear_meter_time_constant_ms=50", "transducer_bandwidth_hz=10"]));
        let r = simulate(&tuned_off).unwrap().report;
        assert_eq!(r, off, "{solver:?}: instrument keys without instrument = true change nothing");
        assert_eq!(serde_json::to_string(&r).unwrap(), json);
        let on = fast(case("baseline.toml", &["instrument=true"]));
        let r = simulate(&on).unwrap().report;
        assert!(r.period.as_measured.is_some(), "{solver:?}");
        assert_eq!(model_part(&r), off, "{solver:?}: the instruments change none of the model's figures");
    }
}

/// Ideal instruments (no lag, no resolution, no gain error, no dead band, sampled at every thesis
/// step) read Eq 4.1, the flow duty and the spike after t3 as the model computes them.
#[test]
fn ideal_instruments_read_the_model_s_figures() {
    let ideal = [
        "instrument=true",
        "sample_rate_khz=1000",
        "transducer_bandwidth_hz=1e7",
        "transducer_resolution_mpa=0",
        "gear_meter_time_constant_ms=0",
        "gear_meter_min_flow_lpm=0",
        "coriolis_time_constant_ms=0",
    ];
    for name in ["baseline.toml", "control.toml"] {
        let r = simulate(&case(name, &ideal)).unwrap().report;
        let m = r.period.as_measured.unwrap();
        assert_eq!(m.samples, 150_000, "{name}");
        assert!(
            (m.efficiency - r.period.efficiency).abs() < 2e-4,
            "{name}: {} vs {}",
            m.efficiency,
            r.period.efficiency
        );
        assert!((m.flow_duty - r.period.flow_duty).abs() < 2e-4, "{name}: {} vs {}", m.flow_duty, r.period.flow_duty);
        assert!((m.volume_pump_m3 / r.period.volume_pump_m3 - 1.0).abs() < 1e-9, "{name}");
        // a 1e7 Hz transducer lags 16 ns: the spike reading is the model's to a few kPa
        let d = m.pressure_spike_pa - m.model_pressure_spike_pa;
        assert!(d.abs() < 20e3, "{name}: spike {} vs {}", m.pressure_spike_pa, m.model_pressure_spike_pa);
        assert!((m.peak_switch_pressure_pa - r.period.peak_switch_pressure_pa).abs() < 20e3, "{name}");
    }
}

/// The default instruments on the baseline and the locked control case, both solvers: the gear
/// meter's dead band under-reads the load volume (so the as-measured flow duty and efficiency are
/// lower), the Coriolis meter reads the pump volume, and the 1 kHz transducer reads the spike
/// lower than it is; the two solvers agree.
#[test]
fn the_default_instruments_read_low_in_the_expected_direction() {
    for name in ["baseline.toml", "control.toml"] {
        let mut by_solver = Vec::new();
        for solver in [Solver::Euler, Solver::Adaptive] {
            let mut c = case(name, &["instrument=true"]);
            if solver == Solver::Adaptive {
                c.settings = softswitch_core::Settings::fast();
            }
            let r = simulate(&c).unwrap().report;
            let m = r.period.as_measured.unwrap();
            let what = format!("{name} {solver:?}: {m:?}");
            assert_eq!(m.samples, 1500, "{what}");
            assert!(m.flow_duty < r.period.flow_duty && m.flow_duty > r.period.flow_duty - 0.01, "{what}");
            assert!(m.efficiency < r.period.efficiency && m.efficiency > r.period.efficiency - 0.01, "{what}");
            assert!(m.volume_load_m3 < r.period.volume_load_m3, "{what}");
            assert!((m.volume_pump_m3 / r.period.volume_pump_m3 - 1.0).abs() < 1e-6, "{what}");
            assert!(m.pressure_spike_pa < m.model_pressure_spike_pa, "{what}");
            assert!(m.pressure_spike_pa > 0.5 * m.model_pressure_spike_pa, "{what}");
            by_solver.push(m);
        }
        let (e, a) = (by_solver[0], by_solver[1]);
        assert!((e.efficiency - a.efficiency).abs() < 5e-3, "{name}: {e:?} vs {a:?}");
        assert!((e.pressure_spike_pa - a.pressure_spike_pa).abs() < 0.3e6, "{name}: {e:?} vs {a:?}");
    }
}

/// Eq 4.1's pressures come from the two transducers: a 2 % high load transducer raises the
/// as-measured efficiency by 2 % of its tank-referenced load pressure's share, a 2 % high
/// switched-volume transducer lowers it, and neither touches the flow duty.
#[test]
fn transducer_gain_errors_move_the_as_measured_efficiency() {
    let base = ["instrument=true", "transducer_resolution_mpa=0"];
    let read = |extra: &str| {
        let mut set = base.to_vec();
        set.push(extra);
        simulate(&case("baseline.toml", &set)).unwrap().report
    };
    let r0 = read("load_transducer_gain_error_pct=0");
    let (m0, c) = (r0.period.as_measured.unwrap(), case("baseline.toml", &[]).params);
    let m_load = read("load_transducer_gain_error_pct=2").period.as_measured.unwrap();
    let m_switch = read("switch_transducer_gain_error_pct=2").period.as_measured.unwrap();
    // (1.02 (P_l - P_0) + P_0 - P_t) / (P_l - P_t)
    let (pl, p0, pt) = (c.load_pressure, c.atmospheric_pressure, c.tank_pressure);
    let expect = (1.02 * (pl - p0) + p0 - pt) / (pl - pt);
    assert!((m_load.efficiency / m0.efficiency - expect).abs() < 1e-9, "{m_load:?} vs {m0:?}");
    assert!(m_switch.efficiency < m0.efficiency);
    assert_eq!(m_load.flow_duty, m0.flow_duty);
    assert_eq!(m_switch.flow_duty, m0.flow_duty);
}
