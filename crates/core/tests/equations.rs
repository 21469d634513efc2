//! Unit tests per equation group, against values worked by hand from the thesis' tables.

use softswitch_core::components::body::apply_stops;
use softswitch_core::components::leakage::{LeakGeometry, annulus_conductance};
use softswitch_core::components::load_path::load_port_area;
use softswitch_core::components::lock_port::lock_port_area;
use softswitch_core::components::tank_port::{tank_depth_per_travel, tank_port_depth, tank_port_start};
use softswitch_core::components::{Port, SPOOL, node_slot};
use softswitch_core::fluid::BulkModulus;
use softswitch_core::orifice::{self, circular_segment};
use softswitch_core::valve::{self, Schedule, SpoolMotion};
use softswitch_core::{Case, Model, Params};
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
}

/// Eqs 2.4, 2.6 (with theta/2, model-notes): the fully open tank port gives Cd*A = 5.98 mm^2.
#[test]
fn tank_port_full_open_matches_table_2_1() {
    let p = Params::design();
    let model = Model::new(&Case::default()).unwrap();
    let mut y = model.initial_state();
    y.y[SPOOL] = p.spool_stroke();
    let a = model.eval(&y).areas;
    let roles = &model.c.roles;
    let cda_mm2 = p.discharge_coefficient * a[roles.tank_port] * 1e6;
    assert!((cda_mm2 - 5.98).abs() < 0.005, "Cd*A_t = {cda_mm2} mm^2");
    assert_eq!(a[roles.load_path], 0.0);
}

/// Eqs 2.4-2.5: the fully open load port gives Cd*A = 6.34 mm^2 (Table 2.1 prints 6.35).
#[test]
fn load_port_full_open_matches_table_2_1() {
    let p = Params::design();
    let a = load_port_area(0.0, p.load_port_height, p.load_port_base);
    assert!((p.discharge_coefficient * a * 1e6 - 6.336).abs() < 1e-9);
    // the load port closes exactly at s = x_l; the tank port opens after the overlap
    assert_eq!(load_port_area(p.load_port_height, p.load_port_height, p.load_port_base), 0.0);
    let start = tank_port_start(p.load_port_height, p.port_overlap);
    let k = tank_depth_per_travel(p.tank_port_radius, p.tank_port_angle, p.tank_port_height);
    assert_eq!(tank_port_depth(start, start, k), 0.0);
    assert!(tank_port_depth(start + 1e-6, start, k) > 0.0);
}

/// Eq 2.6 helper: a circular segment is half the circle at h = r and the whole circle at 2r.
#[test]
fn circular_segment_limits() {
    let r = 2.0e-3;
    assert!(close(circular_segment(r, r), 0.5 * PI * r * r, 1e-12));
    assert!(close(circular_segment(r, 2.0 * r), PI * r * r, 1e-15));
    assert_eq!(circular_segment(r, 0.0), 0.0);
    assert_eq!(circular_segment(r, -1.0), 0.0);
    // monotone in depth
    let mut last = 0.0;
    for i in 1..=100 {
        let a = circular_segment(r, 2.0 * r * i as f64 / 100.0);
        assert!(a >= last);
        last = a;
    }
}

/// Eq 2.8 as printed (w = d), evaluated independently of the general form.
fn eq_2_8_printed(s: f64, d: f64, n: f64) -> f64 {
    if s < 0.0 {
        0.0
    } else if s < d {
        let a = (1.0 - 2.0 * s / d).acos();
        n * d * d / 8.0 * (2.0 * a - (2.0 * a).sin())
    } else {
        let a = (3.0 - 2.0 * s / d).acos();
        n * d * d / 8.0 * (2.0 * PI - 2.0 * a + (2.0 * a).sin())
    }
}

/// Eq 2.8: the general form equals the printed one when the groove width equals the hole diameter.
#[test]
fn lock_port_area_reduces_to_eq_2_8() {
    let d = 5.08e-3;
    for i in 0..=200 {
        let u = 2.0 * d * i as f64 / 200.0;
        let general = lock_port_area(u, d, d, 6.0);
        let printed = eq_2_8_printed(u, d, 6.0);
        assert!((general - printed).abs() < 1e-12, "u = {u}: {general} vs {printed}");
    }
    // fully open six 5.08 mm holes
    assert!(close(lock_port_area(d, d, d, 6.0), 6.0 * PI * d * d / 4.0, 1e-12));
    assert_eq!(lock_port_area(0.0, d, d, 6.0), 0.0);
    assert_eq!(lock_port_area(2.0 * d + 1e-6, d, d, 6.0), 0.0);
}

/// Eq 2.8 with w < d (Updated Model 3: d = 5.59 mm, w = 5.08 mm): never fully open, closes at w + d.
#[test]
fn lock_port_area_narrow_groove() {
    let (d, w) = (5.59e-3, 5.08e-3);
    let full = 6.0 * PI * d * d / 4.0;
    let peak = (0..=1000).map(|i| lock_port_area((w + d) * i as f64 / 1000.0, d, w, 6.0)).fold(0.0, f64::max);
    assert!(peak < full && peak > 0.9 * full, "peak {peak} of {full}");
    assert_eq!(lock_port_area(w + d, d, w, 6.0), 0.0);
}

/// Eq 2.10 against the formula written out with powf, at a few pressures.
#[test]
fn bulk_modulus_eq_2_10() {
    let (beta, gamma, p0, r) = (1.9e9, 1.4, 101e3, 0.02);
    let b = BulkModulus::new(beta, gamma, p0, r, 1e3);
    let reference = |p: f64| {
        let x = (p / p0).powf(1.0 / gamma) * ((p0 - p) / beta).exp();
        beta * (x + r) / (r / gamma * beta / p + x)
    };
    for p in [101e3, 827e3, 1e6, 5.62e6, 9e6, 2e7] {
        assert!(close(b.at(p), reference(p), 1e-12), "P = {p}");
    }
    // At atmospheric pressure the air dominates: beta (1 + R) / (R beta / (gamma P0) + 1) ~ 7.19 MPa.
    assert!((b.at(p0) / 1e6 - 7.19).abs() < 0.01, "{}", b.at(p0));
    // Guarded below the floor.
    assert_eq!(b.at(-5.0), b.at(1e3));
    // Stiffer at higher pressure, never above beta.
    assert!(b.at(5e6) > b.at(1e6) && b.at(5e7) < beta);
}

/// Eq 2.16: two orifices in series combine as 1/CdA^2 = 1/a^2 + 1/b^2.
#[test]
fn series_orifice() {
    let (a, b) = (6.336e-6, 3.3e-6);
    let s = orifice::series(a, b);
    assert!(close(1.0 / (s * s), 1.0 / (a * a) + 1.0 / (b * b), 1e-12));
    assert_eq!(orifice::series(0.0, b), 0.0);
    assert_eq!(orifice::series(0.0, 0.0), 0.0);
    // The load path conducts only above P_load + P_ll.
    let k = (2.0f64 / 876.0).sqrt();
    assert_eq!(orifice::load_path_flow(a, b, k, -1.0), 0.0);
    assert_eq!(orifice::load_path_flow(a, b, k, 0.0), 0.0);
    assert!(close(orifice::load_path_flow(a, b, k, 1e6), s * k * 1e3, 1e-12));
}

/// Eq 2.3: Q = Cd A sqrt(2 dP / rho); 1 MPa across 6 mm^2 of oil.
#[test]
fn orifice_flow_hand_value() {
    let k = (2.0f64 / 876.0).sqrt();
    let q = orifice::flow(6e-6, k, 1e6);
    assert!(close(q, 6e-6 * (2.0e6f64 / 876.0).sqrt(), 1e-14));
    assert_eq!(orifice::flow(6e-6, k, -1e6), -q);
}

/// Eqs 2.21-2.24: leakage lengths by branch and the parallel back paths.
#[test]
fn leakage_lengths_and_flows() {
    let g = LeakGeometry {
        front_land: 7.62e-3,
        rear_land: 15.2e-3,
        shim: 2.54e-3,
        close_travel: 2.29e-3 + 5.08e-3,
        open_travel: 2.29e-3,
        min_len: 10e-6,
        conductance: annulus_conductance(12.7e-3, 31.2e-6, 0.0275),
    };
    // Eq 2.21 branches
    assert!(close(g.front_length(0.0), 7.62e-3 - 2.54e-3, 1e-12));
    assert!(close(g.front_length(3e-3), 7.62e-3, 1e-12));
    assert!(close(g.front_length(11e-3), 7.62e-3 + 7.37e-3 + 2.54e-3 - 11e-3, 1e-12));
    // Eq 2.22a/b
    assert!(close(g.back_right_length(0.0), 7.6e-3 - 2.54e-3, 1e-12));
    assert!(close(g.back_right_length(12e-3), 15.2e-3, 1e-12));
    assert!(close(g.back_left_length(1e-3), 2.29e-3 + 2.54e-3 - 1e-3, 1e-12));
    // the floor at the unlock point
    assert_eq!(g.back_left_length(4.83e-3), 10e-6);
    // Eq 2.24: two paths in parallel before unlock
    let x = 1e-3;
    let (l, r) = (g.back_left_length(x), g.back_right_length(x));
    let q = g.back_flow(x, 2e6, 827e3);
    assert!(close(q, g.conductance * (2e6 - 827e3) * (1.0 / l + 1.0 / r), 1e-12));
    // Eq 2.23 with h_p = c_p / 2
    let h: f64 = 15.6e-6;
    assert!(close(g.conductance, 2.0 * PI * 12.7e-3 * h.powi(3) / (3.0 * 0.0275), 1e-12));
    assert!(g.front_flow(0.0, 5e6, 1e6) > 0.0 && g.front_flow(0.0, 1e6, 5e6) < 0.0);
}

/// Eqs 2.25, 2.28: a seated piston stays seated under its preload; stops zero inbound velocity.
#[test]
fn piston_dynamics_and_stops() {
    let mut p = Params::design();
    (p.piston_area, p.piston_mass, p.spring_rate, p.preload) = (127e-6, 0.017, 5e3, 22.2);
    let model = Model::new(&Case { params: p, ..Case::default() }).unwrap();
    let piston = model.c.roles.piston.unwrap();
    let back = model.c.roles.back.unwrap();
    // pressure difference balancing the preload: F_s / A_p
    let dp = 22.2 / 127e-6;
    let mut y = model.initial_state();
    y.y[node_slot(back)] = 1e6;
    y.y[node_slot(0)] = 1e6 + dp;
    assert!(model.acceleration(piston, &y).abs() < 1e-6);
    y.y[node_slot(0)] = 1e6 + 0.9 * dp;
    assert!(model.acceleration(piston, &y) < 0.0);
    assert_eq!(apply_stops(-1e-6, -0.5, 12.7e-3), (0.0, 0.0, true));
    assert_eq!(apply_stops(13e-3, 0.5, 12.7e-3), (12.7e-3, 0.0, true));
    assert_eq!(apply_stops(1e-3, -0.5, 12.7e-3), (1e-3, -0.5, false));
    assert_eq!(apply_stops(0.0, 0.5, 12.7e-3), (0.0, 0.5, false));
}

/// Eqs 2.29-2.32: a closed disc starts to open exactly above its cracking pressure.
#[test]
fn check_valve_cracks_at_its_pressure() {
    let model = Model::new(&Case::default()).unwrap();
    let p = Params::design();
    let mut y = model.initial_state();
    let roles = &model.c.roles;
    let (load_disc, tank_disc) = (roles.load_cv.unwrap().1, roles.tank_cv.unwrap().1);
    let back = node_slot(roles.back.unwrap());
    assert_eq!(model.system().nodes[roles.back.unwrap()].key, "back");
    y.y[back] = p.load_pressure + p.load_cv.crack_pressure * 1.01;
    assert!(model.acceleration(load_disc, &y) > 0.0);
    y.y[back] = p.load_pressure + p.load_cv.crack_pressure * 0.99;
    assert!(model.acceleration(load_disc, &y) < 0.0);
    y.y[back] = p.tank_pressure - p.tank_cv.crack_pressure * 1.01;
    assert!(model.acceleration(tank_disc, &y) > 0.0);
    assert_eq!(model.pressure(Port::TANK, &y), p.tank_pressure);
    // Eq 2.7 area
    assert!(close(
        softswitch_core::components::check_valve::open_area(3.09e-3, 1.02e-3),
        PI * 3.09e-3 * 1.02e-3,
        1e-15
    ));
}

/// Eq 4.3 schedule: delays, hold, and the carry-over of the hold past the period end.
#[test]
fn valve_schedule_eq_4_3() {
    let s = Schedule { period: 0.15, t_off: 0.09, load_delay: 0.044, tank_delay: 0.007 };
    assert_eq!(s.motion(0.0), SpoolMotion::TowardTank);
    assert_eq!(s.motion(0.0439), SpoolMotion::TowardTank);
    assert_eq!(s.motion(0.045), SpoolMotion::TowardLoad);
    assert_eq!(s.motion(0.092), SpoolMotion::Hold);
    assert_eq!(s.motion(0.098), SpoolMotion::TowardTank);
    // duty 1: t_off + t_d = 0.157 carries 7 ms into the next period
    let c = Schedule { t_off: 0.15, ..s };
    assert_eq!(c.motion(0.003), SpoolMotion::Hold);
    assert_eq!(c.motion(0.008), SpoolMotion::TowardTank);
    assert_eq!(c.motion(0.149), SpoolMotion::TowardLoad);
    // without delays Eq 4.3 is Eq 2.2
    let d = Schedule { period: 0.15, t_off: 0.09, load_delay: 0.0, tank_delay: 0.0 };
    assert_eq!(d.motion(0.0), SpoolMotion::TowardLoad);
    assert_eq!(d.motion(0.09), SpoolMotion::TowardTank);
    // spool limits of Eq 2.2
    assert_eq!(valve::spool_step(1e-6, SpoolMotion::TowardLoad, 1.574e-3, 1.0, 1.0, 1e-5), 0.0);
    assert_eq!(valve::spool_step(1.57e-3, SpoolMotion::TowardTank, 1.574e-3, 1.0, 1.0, 1e-4), 1.574e-3);
}
