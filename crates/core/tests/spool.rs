//! The driven spool and the 3-way valve's flow forces (rig option `spool_flow_force_coefficient`,
//! docs/model.md "Driven spool and spool flow forces"): off is the prescribed spool bit for bit,
//! a huge drive force approaches the prescribed motion, the forces have the signs and sizes of
//! the orifice flows they come from, an overwhelmed drive stalls, and the adaptive solver (which
//! steps the spool as a state) agrees with the thesis Euler solver.
#![cfg(feature = "preset")]

use softswitch_core::components::{SPOOL, node_slot};
use softswitch_core::simulate::{Clock, simulate};
use softswitch_core::solver::{adaptive, euler};
use softswitch_core::valve::SpoolMotion;
use softswitch_core::{Case, Model, Solver, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

fn with(base: &Case, sets: &[&str]) -> Case {
    let mut c = *base;
    preset::apply_overrides(&mut c, &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        .unwrap_or_else(|e| panic!("{sets:?}: {e}"));
    c
}

fn driven(base: &Case, k_f: f64, drive_n: f64) -> Case {
    with(
        base,
        &[
            &format!("spool_flow_force_coefficient={k_f}"),
            &format!("spool_drive_force_tank_n={drive_n}"),
            &format!("spool_drive_force_load_n={drive_n}"),
        ],
    )
}

/// With K_f = 0 the drive-force keys change nothing: no driven spool in the model, and the
/// run's report, counters and final state are the prescribed spool's, bit for bit (the goldens
/// check every preset the same way).
#[test]
fn option_off_is_the_prescribed_spool_bit_for_bit() {
    for name in ["baseline.toml", "control.toml"] {
        let base = case(name);
        let off = with(
            &base,
            &["spool_flow_force_coefficient=0", "spool_drive_force_tank_n=3", "spool_drive_force_load_n=7"],
        );
        let (a, b) = (Model::new(&base).unwrap(), Model::new(&off).unwrap());
        assert!(a.c.spool_drive.is_none() && b.c.spool_drive.is_none(), "{name}");
        assert_eq!(a.c.system, b.c.system, "{name}");
        let (ra, rb) = (simulate(&base).unwrap(), simulate(&off).unwrap());
        assert_eq!(ra.report, rb.report, "{name}");
        assert_eq!(ra.stats, rb.stats, "{name}");
        assert_eq!(ra.final_state, rb.final_state, "{name}");
        assert!(ra.report.period.spool.is_none(), "{name}: no spool report with the option off");
    }
}

/// A drive force far above any flow force makes the driven spool the prescribed one: over one
/// period from the same state, the spool's largest departure from the prescribed path falls
/// with the drive force (about as 1 / F_d), and the run's figures approach the prescribed ones.
#[test]
fn a_huge_drive_force_converges_to_the_prescribed_motion() {
    let base = case("control.toml");
    let start = simulate(&base).unwrap().final_state;
    let dt = base.settings.time_step;
    let clock = Clock::new(base.params.period, dt);
    let prescribed = Model::new(&base).unwrap();
    let departure = |drive: f64| {
        let m = Model::new(&driven(&base, 0.72, drive)).unwrap();
        let (mut y0, mut y1, mut worst) = (start, start, 0.0f64);
        for n in 0..150_000u64 {
            y0 = euler::step(&prescribed, clock.phase(n), dt, &y0).next;
            y1 = euler::step(&m, clock.phase(n), dt, &y1).next;
            worst = worst.max((y1.y[SPOOL] - y0.y[SPOOL]).abs());
        }
        worst
    };
    let d = [50.0, 500.0, 5000.0].map(departure);
    let stroke = prescribed.c.spool_stroke;
    assert!(d[0] > 1e-3 * stroke, "the flow force moves the spool at 50 N: {d:?}");
    assert!(d[1] < 0.2 * d[0] && d[2] < 0.2 * d[1], "departure falls with the drive force: {d:?}");
    assert!(d[2] < 1e-3 * stroke, "{d:?}");
    for name in ["control.toml", "baseline.toml"] {
        let c = case(name);
        let (r0, r1) = (simulate(&c).unwrap().report, simulate(&driven(&c, 0.72, 1e4)).unwrap().report);
        // the baseline's soft switch settles on a neighbouring steady period from any small
        // change of the spool (docs/model.md), so the bar is the Euler step error's order
        assert!(
            (r1.period.efficiency - r0.period.efficiency).abs() < 1e-3,
            "{name}: {} {}",
            r1.period.efficiency,
            r0.period.efficiency
        );
        assert!((r1.period.flow_duty - r0.period.flow_duty).abs() < 1e-3, "{name}");
        let dp = (r1.period.peak_switch_pressure_pa - r0.period.peak_switch_pressure_pa).abs();
        assert!(dp < 5e-3 * r0.period.peak_switch_pressure_pa, "{name}: {dp}");
        let (e0, e1) = (r0.period.valve_events, r1.period.valve_events);
        for (a, b) in
            [(e0.tank_close_s, e1.tank_close_s), (e0.load_close_s, e1.load_close_s), (e0.tank_open_s, e1.tank_open_s)]
        {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!((a - b).abs() <= 3.0 * dt + 1e-12, "{name}: valve event {a} against {b}");
        }
    }
}

/// The forces are Merritt's jet forces of the model's own orifice flows: on each port
/// K_f Cd A dP with dP recovered from the port's flow, Q = Cd A sqrt(2 dP / rho) (the load
/// port's share of Eq 2.16's series drop), so F = rho Q^2 / (Cd A) cos(theta) x 2 / 2. And the
/// signs: a tank port opening under pressure is slowed (its force closes it), a move toward
/// load is sped up by the tank port's force and slowed by the open load port's, a move toward
/// tank is sped up by the open load port's; at tank pressure nothing changes.
#[test]
fn flow_forces_have_the_signs_and_sizes_of_the_port_flows() {
    let k_f = 0.72;
    let c = driven(&case("baseline.toml"), k_f, 50.0);
    let m = Model::new(&c).unwrap();
    let k = &m.c;
    let d = k.spool_drive.unwrap();
    let (x_max, v_l, v_t) = (k.spool_stroke, k.spool_speed_load, k.spool_speed_tank);
    let cd = c.params.discharge_coefficient;
    let root = (2.0 / c.params.density).sqrt();
    let roles = k.roles;
    let state = |s: f64, p: f64| {
        let mut y = m.initial_state();
        y.y[SPOOL] = s;
        y.y[node_slot(0)] = p;
        y
    };
    // the tank port a third open, the switched volume at the load pressure
    let s_tank = k.tank_start + 0.3 * (x_max - k.tank_start);
    let y = state(s_tank, c.params.load_pressure);
    let p = m.pressures(&y);
    let e = m.eval(&y);
    let (a_t, q_t) = (e.areas[roles.tank_port], e.flows[roles.tank_port]);
    let dp_t = (q_t / (cd * a_t * root)).powi(2);
    let f = d.forces(&k.env, &p, s_tank);
    let expected = k_f * cd * a_t * dp_t;
    assert!((f.tank_port - expected).abs() <= 1e-9 * expected, "{} against {expected}", f.tank_port);
    assert!(f.tank_port > 1.0 && f.load_port == 0.0, "{f:?}");
    let v = m.spool_velocity(s_tank, SpoolMotion::TowardTank, &p);
    assert!(v > 0.0 && v < v_t, "opening under pressure is slowed: {v} against {v_t}");
    assert!((v - v_t * (1.0 - f.tank_port / 50.0)).abs() <= 1e-12 * v_t);
    let v = m.spool_velocity(s_tank, SpoolMotion::TowardLoad, &p);
    assert!(v < -v_l, "the tank port's force helps the move toward load: {v}");
    let at_tank = m.pressures(&state(s_tank, c.params.tank_pressure));
    assert_eq!(m.spool_velocity(s_tank, SpoolMotion::TowardTank, &at_tank), v_t);
    // the load port half open, the switched volume 1 MPa over the check valve's cracking
    let s_load = 0.5 * k.load_port_height;
    let y = state(s_load, c.params.load_pressure + c.params.load_line_crack + 1e6);
    let p = m.pressures(&y);
    let e = m.eval(&y);
    let (a_l, q_l) = (e.areas[roles.load_path], e.flows[roles.load_path]);
    let dp_l = (q_l / (cd * a_l * root)).powi(2);
    assert!(dp_l > 0.0 && dp_l < 1e6, "the port takes part of the series drop: {dp_l}");
    let f = d.forces(&k.env, &p, s_load);
    let expected = k_f * cd * a_l * dp_l;
    assert!((f.load_port - expected).abs() <= 1e-9 * expected, "{} against {expected}", f.load_port);
    assert_eq!(f.tank_port, 0.0, "the tank port is shut at {s_load}");
    let v = m.spool_velocity(s_load, SpoolMotion::TowardLoad, &p);
    assert!(v < 0.0 && v > -v_l, "opening the load port under flow is slowed: {v}");
    assert!(m.spool_velocity(s_load, SpoolMotion::TowardTank, &p) > v_t, "closing it is helped");
    // below the check valve's cracking there is no flow and no force
    let shut = m.pressures(&state(s_load, c.params.load_pressure));
    assert_eq!(d.forces(&k.env, &shut, s_load).load_port, 0.0);
    // the rhs gives the same driven velocity
    let (dy, _) = m.rhs(0.0, &y);
    assert_eq!(dy.y[SPOOL], m.spool_velocity(s_load, m.motion(0.0), &p));
}

/// A drive weaker than the flow force against it stalls the spool where it is: no reversal,
/// no motion, and the step leaves it in place; on hold and at its limits it is held.
#[test]
fn an_overwhelmed_drive_stalls_the_spool() {
    let c = driven(&case("control.toml"), 2.0, 1.0);
    let m = Model::new(&c).unwrap();
    let k = &m.c;
    let s = k.tank_start + 0.5 * (k.spool_stroke - k.tank_start);
    let mut y = m.initial_state();
    y.y[SPOOL] = s;
    y.y[node_slot(0)] = 15e6;
    let p = m.pressures(&y);
    let f = k.spool_drive.unwrap().forces(&k.env, &p, s);
    assert!(f.tank_port > 1.0, "{f:?}");
    assert_eq!(m.spool_velocity(s, SpoolMotion::TowardTank, &p), 0.0);
    assert_eq!(m.spool_velocity(s, SpoolMotion::Hold, &p), 0.0);
    // a phase of the move toward tank: the step leaves the spool where it was
    let sched = k.schedule;
    let phase = (sched.t_off + sched.tank_delay + 1e-4) % sched.period;
    assert_eq!(m.motion(phase), SpoolMotion::TowardTank);
    assert_eq!(euler::step(&m, phase, c.settings.time_step, &y).next.y[SPOOL], s);
    // in a run the weak drive holds the tank port where its flow force meets the drive (the
    // spool creeps there, v = v_t (1 - F / F_d)): the opening is force-limited, and the
    // report's opposing peak is the drive
    let r = simulate(&c).unwrap_or_else(|e| panic!("{e}")).report;
    let sp = r.period.spool.unwrap();
    assert_eq!(sp.drive_force_tank_n, 1.0);
    assert!(sp.peak_opposing_toward_tank_n > 0.99, "{sp:?}");
    assert!(
        r.period.peak_switch_pressure_pa > 2.0 * case("control.toml").params.load_pressure,
        "{}",
        r.period.peak_switch_pressure_pa
    );
}

/// The report's spool figures: present with the option on, the forces positive, the opposing
/// peak no larger than the port forces that make it.
#[test]
fn the_report_carries_the_peak_spool_forces() {
    let r = simulate(&driven(&case("control.toml"), 0.72, 50.0)).unwrap().report;
    let sp = r.period.spool.unwrap();
    assert_eq!((sp.drive_force_tank_n, sp.drive_force_load_n), (50.0, 50.0));
    assert!(sp.peak_tank_port_force_n > 1.0 && sp.peak_load_port_force_n > 0.0, "{sp:?}");
    assert!(sp.peak_opposing_toward_tank_n <= sp.peak_tank_port_force_n, "{sp:?}");
    assert!(sp.peak_opposing_toward_load_n <= sp.peak_load_port_force_n, "{sp:?}");
    assert_eq!(sp.stall_time_s, 0.0, "50 N is never overwhelmed here: {sp:?}");
}

/// The keys' ranges are refused, naming the key and its bound; the adaptive solver (periodic
/// and co-simulation stepping) accepts the option.
#[test]
fn bad_values_are_refused_and_the_adaptive_solver_runs_the_option() {
    let base = case("baseline.toml");
    for (set, key, bound) in [
        ("spool_flow_force_coefficient=2.5", "spool_flow_force_coefficient", "2"),
        ("spool_flow_force_coefficient=-0.1", "spool_flow_force_coefficient", "0"),
        ("spool_drive_force_tank_n=0.5", "spool_drive_force_tank_n", "10000"),
        ("spool_drive_force_load_n=20000", "spool_drive_force_load_n", "10000"),
    ] {
        let mut c = base;
        let err = preset::apply_overrides(&mut c, &[set.to_string()]).unwrap_err().to_string();
        assert!(err.contains(key) && err.contains(bound), "{set}: {err}");
    }
    let mut c = driven(&base, 0.72, 50.0);
    c.settings.solver = Solver::Adaptive;
    assert!(adaptive::advance::model(&c, &adaptive::Options::from_case(&c)).is_ok());
    let r = simulate(&c).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.report.period.spool.is_some());
}

/// The adaptive solver steps the driven spool as a state (its port edges and travel limits state
/// events): on the baseline and the locked control case at K_f = 0.72 and 20 N it agrees with
/// the thesis Euler solver within docs/solver.md's accuracy bar (0.1 pp of efficiency, peaks
/// within 1 %, the same verdict) and, within 5 %, the same peak flow forces (sampled at step ends
/// by the adaptive solver, every 1 us by Euler).
#[test]
fn the_adaptive_solver_agrees_with_euler_on_the_driven_spool() {
    for name in ["baseline.toml", "control.toml"] {
        let mut c = driven(&case(name), 0.72, 20.0);
        c.settings.solver = Solver::Euler;
        let e = simulate(&c).unwrap_or_else(|e| panic!("{name}: {e}"));
        c.settings.solver = Solver::Adaptive;
        let a = simulate(&c).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (re, ra) = (&e.report, &a.report);
        let (se, sa) = (re.period.spool.unwrap(), ra.period.spool.unwrap());
        eprintln!(
            "{name}: efficiency euler {:.5} adaptive {:.5} ({:+.3} pp); peak {:.4} / {:.4} MPa; \
             verdicts {:?} / {:?}; tank force {:.3} / {:.3} N, load force {:.3} / {:.3} N; \
             stall {:e} / {:e} s; closure {:+.2e} / {:+.2e}; steps {} / {}",
            re.period.efficiency,
            ra.period.efficiency,
            100.0 * (ra.period.efficiency - re.period.efficiency),
            re.period.peak_switch_pressure_pa / 1e6,
            ra.period.peak_switch_pressure_pa / 1e6,
            re.period.verdict,
            ra.period.verdict,
            se.peak_tank_port_force_n,
            sa.peak_tank_port_force_n,
            se.peak_load_port_force_n,
            sa.peak_load_port_force_n,
            se.stall_time_s,
            sa.stall_time_s,
            re.period.closure_error_fraction,
            ra.period.closure_error_fraction,
            e.stats.steps,
            a.stats.steps,
        );
        assert!(
            (ra.period.efficiency - re.period.efficiency).abs() < 1e-3,
            "{name}: {} against {}",
            ra.period.efficiency,
            re.period.efficiency
        );
        let peak = (ra.period.peak_switch_pressure_pa - re.period.peak_switch_pressure_pa).abs()
            / re.period.peak_switch_pressure_pa;
        assert!(
            peak < 0.01,
            "{name}: peak {} against {}",
            ra.period.peak_switch_pressure_pa,
            re.period.peak_switch_pressure_pa
        );
        assert_eq!(ra.period.verdict, re.period.verdict, "{name}");
        let close = |x: f64, y: f64| (x - y).abs() <= 0.05 * y.abs().max(1e-3);
        assert!(close(sa.peak_tank_port_force_n, se.peak_tank_port_force_n), "{name}: {sa:?} against {se:?}");
        assert!(close(sa.peak_load_port_force_n, se.peak_load_port_force_n), "{name}: {sa:?} against {se:?}");
    }
}

/// A written preset carries the keys and loads back to the same case.
#[test]
fn presets_carry_the_keys() {
    let c = driven(&case("baseline.toml"), 0.72, 35.0);
    let text = preset::to_toml(&c, "test");
    for key in
        ["spool_flow_force_coefficient = 0.72", "spool_drive_force_tank_n = 35.0", "spool_drive_force_load_n = 35.0"]
    {
        assert!(text.contains(key), "{key} missing:\n{text}");
    }
    let file = std::env::temp_dir().join(format!("softswitch-spool-{}.toml", std::process::id()));
    std::fs::write(&file, &text).unwrap();
    let back = preset::load(&file).unwrap_or_else(|e| panic!("{e}")).case;
    let _ = std::fs::remove_file(&file);
    assert_eq!(back.params, c.params);
}

/// Sweeps and the explorer prefer the adaptive solver where a preset leaves it open, with the
/// driven spool on too (the adaptive solver runs it); a chosen solver is kept.
#[test]
fn a_preset_with_the_driven_spool_follows_the_preferred_solver() {
    let dir = std::env::temp_dir().join(format!("softswitch-spool-prefer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets/baseline.toml");
    let file = |name: &str, extra: &str| {
        let f = dir.join(name);
        std::fs::write(&f, format!("extends = \"{}\"\n{extra}", base.display())).unwrap();
        preset::load(&f).unwrap_or_else(|e| panic!("{e}"))
    };
    let plain = file("plain.toml", "");
    let on = file("on.toml", "spool_flow_force_coefficient = 0.72\n");
    let chosen = file("chosen.toml", "spool_flow_force_coefficient = 0.72\nsolver = \"euler\"\n");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(plain.case_preferring(Solver::Adaptive).settings.solver, Solver::Adaptive);
    assert_eq!(on.case_preferring(Solver::Adaptive).settings.solver, Solver::Adaptive);
    assert_eq!(chosen.case_preferring(Solver::Adaptive).settings.solver, Solver::Euler, "a chosen solver is kept");
    assert!(simulate(&on.case_preferring(Solver::Adaptive)).is_ok());
}
