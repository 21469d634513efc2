//! The rig's instruments (thesis section 3.3.1, Figs 3.13-3.14, Table 3.2; section 4.3): what
//! the data acquisition reports of the simulated signals, and the "as measured" efficiency
//! (Eq 4.1), flow duty and pressure spike (Table 4.3) computed from those readings as section 4.1
//! computes them. Off by default (rig option `instrument`, docs/model.md "Instrument model").
//!
//! A post-processor: the solvers show it each step (or accepted span) of every period, and it
//! never changes the dynamics. Its filters run continuously from the start of the run, so in
//! the reported period they are in the same periodic state as the rig's meters, which had been
//! running for many cycles. Per channel:
//!
//! - switched-volume and load pressure transducers (N, P): a first-order lag of bandwidth f_c
//!   (tau = 1 / (2 pi f_c)) on the gauge pressure, a calibration gain error, then quantised to
//!   the resolution;
//! - the gear meter on the load flow (R): reverse flow drives nothing (reads 0), the gears'
//!   inertia a first-order lag, and below its minimum flow the reading is 0;
//! - the Coriolis meter on the pump flow (L): a first-order lag (its damping), accurate mean;
//! - every reading sampled at the acquisition rate, at phases k / f_s from each period's start.

use crate::components::{Line, Port, node_slot};
use crate::model::Model;
use crate::params::InstrumentParams;
use crate::state::State;

/// A period's figures as the rig's instruments report them (thesis section 4.1 computes its
/// Table 4.3 and 4.5 values from these readings). Pressures absolute, like the model's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct AsMeasured {
    /// Eq 4.1 from the readings, pressures from the tank line: mean load-pressure reading times
    /// the gear meter's volume over the mean Coriolis reading times the integral of the
    /// switched-pressure reading (fraction, like [`crate::PeriodReport::efficiency`]).
    pub efficiency: f64,
    /// Gear meter volume over Coriolis volume, per period.
    pub flow_duty: f64,
    /// Peak switched-pressure reading after the load port closes (t3), Pa absolute: Table
    /// 4.3's spike as the rig reads it (the whole period's peak reading if the load port does not
    /// close after opening in the period).
    pub pressure_spike_pa: f64,
    /// The model's own spike over the same window, at every solver step, Pa absolute.
    pub model_pressure_spike_pa: f64,
    /// Peak switched-pressure reading over the period, Pa absolute.
    pub peak_switch_pressure_pa: f64,
    /// Volume the gear meter reads per period, m^3.
    pub volume_load_m3: f64,
    /// Volume the Coriolis meter reads per period, m^3.
    pub volume_pump_m3: f64,
    /// Samples in the period.
    pub samples: u32,
}

/// The signals the instruments see at one instant: switched and load pressure (Pa absolute),
/// valve load-path flow and pump delivery (m^3/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Signals {
    /// Switched-volume pressure, Pa absolute.
    pub p_switch: f64,
    /// Load pressure, Pa absolute (the load-line node's with rig option `load_line`).
    pub p_load: f64,
    /// Flow the gear meter sees: through the valve's load path Q_HSV,l, or with rig option
    /// `load_line` through the load relief valve (the meter is downstream of the accumulator,
    /// Fig 3.13), m^3/s.
    pub q_load: f64,
    /// Flow the Coriolis meter sees: the pump's, less its leakage (the rig's case drain returns
    /// between the meter and the pump, section 3.3.1), m^3/s.
    pub q_pump: f64,
}

impl Signals {
    /// The signals at state `y` with restriction flows `flows`.
    pub fn at(model: &Model, y: &State, flows: &[f64]) -> Self {
        let r = &model.c.roles;
        let mut q_pump = flows[r.pump];
        for (m, q) in model.system().meta().iter().zip(flows) {
            if m.line == Line::PumpLeakage {
                q_pump -= q;
            }
        }
        // with the load line (rig option `load_line`) the load transducer reads the line and the
        // gear meter, downstream of the accumulator (Fig 3.13), the relief valve's flow
        let (p_load, q_load) = match (r.load_line, r.load_relief) {
            (Some(n), Some(relief)) => (y.y[node_slot(n)], flows[relief]),
            _ => (model.pressure(Port::LOAD, y), flows[r.load_path]),
        };
        Signals { p_switch: y.y[node_slot(0)], p_load, q_load, q_pump }
    }

    fn lerp(&self, o: &Signals, th: f64) -> Signals {
        let f = |a: f64, b: f64| a + (b - a) * th;
        Signals {
            p_switch: f(self.p_switch, o.p_switch),
            p_load: f(self.p_load, o.p_load),
            q_load: f(self.q_load, o.q_load),
            q_pump: f(self.q_pump, o.q_pump),
        }
    }
}

/// First-order lag tau dy/dt = u - y over a step h, u linear from u0 to u1: the exact solution
/// y1 = u1 - s tau + (y0 - u0 + s tau) e^(-h/tau), s = (u1 - u0)/h. tau = 0: y1 = u1.
pub fn lag_step(y0: f64, u0: f64, u1: f64, h: f64, tau: f64) -> f64 {
    if tau <= 0.0 {
        return u1;
    }
    if h <= 0.0 {
        return y0;
    }
    let e = libm::exp(-h / tau);
    let st = (u1 - u0) / h * tau;
    u1 - st + (y0 - u0 + st) * e
}

/// A reading quantised to the resolution `res` (round to the nearest step; 0: unchanged).
pub fn quantise(x: f64, res: f64) -> f64 {
    if res > 0.0 { libm::round(x / res) * res } else { x }
}

/// Gear meter reading (section 4.3: blind to small flow pulses) of its gears' flow q: 0 below
/// the minimum flow `min`, else q.
pub fn gear_reading(q: f64, min: f64) -> f64 {
    if q > 0.0 && q >= min { q } else { 0.0 }
}

/// The instruments' own states, carried from period to period: the filters' outputs (Pa
/// absolute, m^3/s) in the order switched pressure, load pressure, gear meter, Coriolis meter,
/// and their values at the start of the period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Meters {
    primed: bool,
    y: [f64; 4],
    start: [f64; 4],
}

impl Meters {
    /// Fresh meters for `model`, or `None` with the instrument model off.
    pub fn for_model(model: &Model) -> Option<Self> {
        model.case.params.rig.instrument.enabled.then(Meters::default)
    }

    /// The filters' inputs: the gear meter sees no reverse flow (section 4.3's gear meter).
    fn inputs(u: &Signals) -> [f64; 4] {
        [u.p_switch, u.p_load, u.q_load.max(0.0), u.q_pump]
    }

    /// Advance every filter over `h` with its inputs linear from `u0` to `u1` (section 3.3.1's
    /// instruments, first-order each).
    fn advance(&mut self, u0: &Signals, u1: &Signals, h: f64, taus: &[f64; 4]) {
        let (a, b) = (Self::inputs(u0), Self::inputs(u1));
        if !self.primed {
            *self = Meters { primed: true, y: a, start: a };
        }
        for (((y, &u0), &u1), &tau) in self.y.iter_mut().zip(&a).zip(&b).zip(taus) {
            *y = lag_step(*y, u0, u1, h, tau);
        }
    }

    /// At a period's start: each filter put in the periodic state of the last period's input,
    /// as on the rig, whose meters had run for many cycles. A first-order lag over a period T
    /// ends at y(T) = E y(0) + F, E = e^(-T/tau); the periodic state is F / (1 - E). Without it
    /// a meter slower than the run (tau near the simulated time) would still be settling.
    fn settle_periodic(&mut self, period: f64, taus: &[f64; 4]) {
        if !self.primed {
            return;
        }
        for ((y, &y0), &tau) in self.y.iter_mut().zip(&self.start).zip(taus) {
            let e = if tau > 0.0 { libm::exp(-period / tau) } else { 0.0 };
            if e < 1.0 {
                *y = (*y - e * y0) / (1.0 - e);
            }
        }
        self.start = self.y;
    }
}

/// The time constants of the four filters ([`Meters`] order): the transducers'
/// 1 / (2 pi f_c), the gear meter's, the Coriolis meter's, s.
fn taus(c: &InstrumentParams) -> [f64; 4] {
    let tau_p = 1.0 / (2.0 * core::f64::consts::PI * c.transducer_bandwidth);
    [tau_p, tau_p, c.gear_meter_time_constant, c.coriolis_time_constant]
}

/// The sums of one period's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sums {
    n: u32,
    /// Index of the next sample within the period (phase k / f_s).
    next: u64,
    p_switch: f64,
    p_load: f64,
    q_gear: f64,
    q_coriolis: f64,
    peak: f64,
    spike: Option<f64>,
    model_spike: Option<f64>,
    load_was_open: bool,
}

/// One period of the instruments: their carried state and the period's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstrumentTrack {
    c: InstrumentParams,
    /// Time constants of the four filters ([`Meters`] order), s.
    taus: [f64; 4],
    dt_s: f64,
    p_atm: f64,
    p_tank: f64,
    meters: Meters,
    sums: Sums,
}

impl InstrumentTrack {
    /// A period of `model` starting with the meters in state `meters` (`None`: off).
    pub fn start(model: &Model, meters: Option<Meters>) -> Option<Self> {
        let mut meters = meters?;
        let p = &model.case.params;
        let c = p.rig.instrument;
        let taus = taus(&c);
        meters.settle_periodic(p.period, &taus);
        Some(InstrumentTrack {
            c,
            taus,
            dt_s: 1.0 / c.sample_rate,
            p_atm: p.atmospheric_pressure,
            p_tank: p.tank_pressure,
            meters,
            sums: Sums { next: 1, ..Sums::default() },
        })
    }

    /// The meters' state now (for the next period).
    pub fn meters(&self) -> Meters {
        self.meters
    }

    /// Show the instruments the span of the period from phase `t0` to `t1`, with signals linear
    /// from `u0` to `u1` and the valve's load port open or not during it; every sample instant
    /// k / f_s in (t0, t1] is read.
    pub fn span(&mut self, t0: f64, t1: f64, u0: &Signals, u1: &Signals, load_open: bool) {
        // Table 4.3's window: from the load port's closing (t3) to the period's end
        let window = !load_open && self.sums.load_was_open;
        if load_open {
            self.sums.load_was_open = true;
        }
        let (mut t, mut ua) = (t0, *u0);
        let slack = 1e-9 * self.dt_s;
        loop {
            let ts = self.sums.next as f64 * self.dt_s;
            if ts > t1 + slack {
                break;
            }
            let th = if t1 > t0 { ((ts - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 1.0 };
            let us = u0.lerp(u1, th);
            self.meters.advance(&ua, &us, (ts - t).max(0.0), &self.taus);
            self.sample(window);
            (t, ua) = (ts.max(t), us);
            self.sums.next += 1;
        }
        self.meters.advance(&ua, u1, (t1 - t).max(0.0), &self.taus);
        if window {
            let p = u1.p_switch;
            self.sums.model_spike = Some(self.sums.model_spike.map_or(p, |m| m.max(p)));
        }
    }

    /// A pressure transducer's reading of the lagged absolute pressure `p`, Pa absolute: gain
    /// error on the gauge pressure, then the resolution (Table 3.2's transducers read gauge).
    fn read_pressure(&self, p: f64, gain_error: f64) -> f64 {
        quantise((1.0 + gain_error) * (p - self.p_atm), self.c.transducer_resolution) + self.p_atm
    }

    /// Read every instrument at a sample instant (section 3.3.2: the DAQ samples each channel).
    fn sample(&mut self, window: bool) {
        let [p_switch, p_load, q_gear, q_coriolis] = self.meters.y;
        let p_sw = self.read_pressure(p_switch, self.c.switch_transducer_gain_error);
        let p_ld = self.read_pressure(p_load, self.c.load_transducer_gain_error);
        let s = &mut self.sums;
        s.n += 1;
        s.p_switch += p_sw - self.p_tank;
        s.p_load += p_ld - self.p_tank;
        s.q_gear += gear_reading(q_gear, self.c.gear_meter_min_flow);
        s.q_coriolis += q_coriolis;
        s.peak = if s.n == 1 { p_sw } else { s.peak.max(p_sw) };
        if window {
            s.spike = Some(s.spike.map_or(p_sw, |x| x.max(p_sw)));
        }
    }

    /// Eq 4.1 as section 4.1 evaluates it from the readings: P_load and Q_pump are constants
    /// (the period means of their readings), the integrals sums of samples; flow duty and
    /// Table 4.3's spike from the same readings.
    pub fn figures(&self) -> AsMeasured {
        let s = &self.sums;
        let ratio = |a: f64, b: f64| if b != 0.0 && a.is_finite() { a / b } else { 0.0 };
        let n = f64::from(s.n.max(1));
        let p_load = s.p_load / n;
        let q_pump = s.q_coriolis / n;
        AsMeasured {
            efficiency: ratio(p_load * s.q_gear, q_pump * s.p_switch),
            flow_duty: ratio(s.q_gear, s.q_coriolis),
            pressure_spike_pa: s.spike.unwrap_or(s.peak),
            model_pressure_spike_pa: s.model_spike.unwrap_or(0.0),
            peak_switch_pressure_pa: s.peak,
            volume_load_m3: s.q_gear * self.dt_s,
            volume_pump_m3: s.q_coriolis * self.dt_s,
            samples: s.n,
        }
    }
}

crate::params::param_specs! {
    /// Rig option: the instrument model (docs/model.md).
    pub PARAMS;
    "instrument", "(bool)", 1.0, 0.0, 1.0, false, Bool, Instrument, |c| c.params.rig.instrument.enabled, "Rig option: the instrument model, as-measured efficiency, flow duty and spike from the rig's instruments (section 3.3.1, Table 3.2; section 4.3); false off (docs/model.md)";
    "sample_rate_khz", "kHz", 1e3, 0.0, 1000.0, true, Real, Instrument, |c| c.params.rig.instrument.sample_rate, "Instrument model: acquisition rate (thesis Appendix, the DAQ code: 10 kHz)";
    "transducer_bandwidth_hz", "Hz", 1.0, 0.0, 1e7, true, Real, Instrument, |c| c.params.rig.instrument.transducer_bandwidth, "Instrument model: pressure transducer bandwidth, first-order (our choice, 1000: no rig value, docs/model.md)";
    "transducer_resolution_mpa", "MPa", 1e6, 0.0, 10.0, false, Real, Instrument, |c| c.params.rig.instrument.transducer_resolution, "Instrument model: pressure reading resolution, 0 none (our choice, 0.01: no rig value; a 16-bit DAQ reads the 100 mV transducers of Table 3.2 to 1-60 kPa by its range, docs/model.md)";
    "switch_transducer_gain_error_pct", "%", 1e-2, -50.0, 50.0, false, Real, Instrument, |c| c.params.rig.instrument.switch_transducer_gain_error, "Instrument model: calibration gain error of the switched-volume transducer (our choice, 0: section 4.3 names a low-resolution dial-gauge calibration, no figure)";
    "load_transducer_gain_error_pct", "%", 1e-2, -50.0, 50.0, false, Real, Instrument, |c| c.params.rig.instrument.load_transducer_gain_error, "Instrument model: calibration gain error of the load transducer (our choice, 0, as above)";
    "gear_meter_time_constant_ms", "ms", 1e-3, 0.0, 10000.0, false, Real, Instrument, |c| c.params.rig.instrument.gear_meter_time_constant, "Instrument model: gear meter response time constant, its gears' inertia (our choice, 10: section 4.3 gives none, docs/model.md)";
    "gear_meter_min_flow_lpm", "L/min", 1e-3 / 60.0, 0.0, 100.0, false, Real, Instrument, |c| c.params.rig.instrument.gear_meter_min_flow, "Instrument model: flow below which the gear meter reads 0 (our choice, 0.0757: 1 % of its 7.57 L/min range, Table 3.2)";
    "coriolis_time_constant_ms", "ms", 1e-3, 0.0, 10000.0, false, Real, Instrument, |c| c.params.rig.instrument.coriolis_time_constant, "Instrument model: Coriolis meter damping time constant (our choice, 100: no rig value; Eq 4.1 uses its mean)";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DEFAULT_INSTRUMENT;

    fn track(c: InstrumentParams) -> InstrumentTrack {
        InstrumentTrack {
            taus: taus(&c),
            dt_s: 1.0 / c.sample_rate,
            c,
            p_atm: 101e3,
            p_tank: 827e3,
            meters: Meters::default(),
            sums: Sums { next: 1, ..Sums::default() },
        }
    }

    fn sig(p: f64, q: f64) -> Signals {
        Signals { p_switch: p, p_load: p, q_load: q, q_pump: q }
    }

    /// Feed `f(t)` at 1 us steps (flows constant over each step, as the thesis solver's) over
    /// `[0, t_end]`; the track and the gear readings at each sample.
    fn run(c: InstrumentParams, t_end: f64, f: impl Fn(f64) -> Signals) -> (InstrumentTrack, std::vec::Vec<f64>) {
        let mut t = track(c);
        let mut reads = std::vec::Vec::new();
        let dt = 1e-6;
        let n = libm::round(t_end / dt) as u64;
        for i in 0..n {
            let (t0, t1) = (i as f64 * dt, (i + 1) as f64 * dt);
            let u = f(t0);
            let before = t.sums.n;
            t.span(t0, t1, &u, &u, true);
            if t.sums.n > before {
                reads.push(gear_reading(t.meters.y[2], c.gear_meter_min_flow));
            }
        }
        (t, reads)
    }

    #[test]
    fn a_constant_pressure_reads_quantised_to_the_resolution() {
        let c = InstrumentParams { transducer_resolution: 10e3, ..DEFAULT_INSTRUMENT };
        // 5.6234 MPa gauge reads 5.62 MPa gauge; the mean of the load reading is that exactly
        let p = 101e3 + 5.6234e6;
        let (t, _) = run(c, 0.01, |_| sig(p, 1e-5));
        let m = t.figures();
        assert_eq!(m.samples, 100);
        let read = t.sums.p_load / f64::from(t.sums.n) + 827e3 - 101e3;
        assert!((read - 5.62e6).abs() < 1e-6, "{read}");
        assert!((m.peak_switch_pressure_pa - (101e3 + 5.62e6)).abs() < 1e-6);
        // a reading is a whole number of steps of the resolution
        let c2 = InstrumentParams { transducer_resolution: 0.5e6, ..c };
        let (t2, _) = run(c2, 0.01, |_| sig(p, 1e-5));
        assert!((t2.figures().peak_switch_pressure_pa - (101e3 + 5.5e6)).abs() < 1e-6);
    }

    #[test]
    fn a_gain_error_scales_the_gauge_reading() {
        let c =
            InstrumentParams { transducer_resolution: 0.0, switch_transducer_gain_error: 0.02, ..DEFAULT_INSTRUMENT };
        let p = 101e3 + 5e6;
        let (t, _) = run(c, 0.005, |_| sig(p, 1e-5));
        assert!((t.figures().peak_switch_pressure_pa - (101e3 + 5.1e6)).abs() < 1e-3);
    }

    #[test]
    fn a_pulse_shorter_than_the_gear_meter_time_constant_is_under_read() {
        // 2 ms pulse of 4 L/min against a 10 ms meter: the peak reading is a fraction of it
        let q = 4e-3 / 60.0;
        let c = InstrumentParams { gear_meter_min_flow: 0.0, ..DEFAULT_INSTRUMENT };
        let pulse = |t: f64| sig(1e6, if (0.005..0.007).contains(&t) { q } else { 0.0 });
        let (_, reads) = run(c, 0.1, pulse);
        let peak = reads.iter().cloned().fold(0.0, f64::max);
        let expect = q * (1.0 - libm::exp(-2.0 / 10.0));
        assert!((peak - expect).abs() < 0.02 * q, "peak {peak} expected about {expect}");
        // a linear lag keeps the volume: what it misses at the peak it reads in the tail
        let vol: f64 = reads.iter().sum::<f64>() * 1e-4;
        assert!((vol - q * 2e-3).abs() < 0.01 * q * 2e-3, "{vol}");
        // blind below its minimum flow, the meter loses the tail, and so volume
        let c_min = InstrumentParams { gear_meter_min_flow: 0.2 * q, ..c };
        let (_, reads) = run(c_min, 0.1, pulse);
        let vol_min: f64 = reads.iter().sum::<f64>() * 1e-4;
        assert!(vol_min < 0.8 * vol, "{vol_min} vs {vol}");
        // a pulse far longer than the time constant reads its full value
        let long = |t: f64| sig(1e6, if (0.005..0.080).contains(&t) { q } else { 0.0 });
        let (_, reads) = run(c, 0.1, long);
        assert!((reads.iter().cloned().fold(0.0, f64::max) - q).abs() < 1e-3 * q);
    }

    #[test]
    fn reverse_flow_reads_zero() {
        let q = 2e-3 / 60.0;
        let c = InstrumentParams { gear_meter_time_constant: 0.0, gear_meter_min_flow: 0.0, ..DEFAULT_INSTRUMENT };
        let (t, reads) = run(c, 0.02, |t| sig(1e6, if t < 0.01 { -q } else { q }));
        assert!(reads[..99].iter().all(|&r| r == 0.0), "{:?}", &reads[..5]);
        assert!(reads[100..].iter().all(|&r| (r - q).abs() < 1e-15));
        // the Coriolis meter's mean sees both signs: the flow duty counts only the forward half
        let m = t.figures();
        assert!(m.volume_load_m3 > 0.9 * q * 0.01 && m.volume_load_m3 < 1.1 * q * 0.01, "{m:?}");
    }

    #[test]
    fn the_transducer_lag_under_reads_a_short_spike() {
        // a 0.2 ms, 10 MPa spike through a 1 kHz transducer reads lower, and 100 kHz reads it
        let base = 101e3 + 1e6;
        let spike = |t: f64| sig(if (0.0050..0.0052).contains(&t) { base + 10e6 } else { base }, 1e-5);
        let slow = InstrumentParams { transducer_resolution: 0.0, ..DEFAULT_INSTRUMENT };
        let fast = InstrumentParams { transducer_bandwidth: 1e6, sample_rate: 1e6, ..slow };
        let (a, _) = run(slow, 0.01, spike);
        let (b, _) = run(fast, 0.01, spike);
        let (pa, pb) = (a.figures().peak_switch_pressure_pa, b.figures().peak_switch_pressure_pa);
        assert!(pa < base + 8e6, "{pa}");
        assert!(pb > base + 9.9e6, "{pb}");
    }

    #[test]
    fn the_lag_step_is_exact_for_a_ramp_and_for_a_constant() {
        let tau = 0.01;
        // one step of 5 ms equals 5000 steps of 1 us
        let (mut y, u0, u1) = (0.0, 1.0, 3.0);
        let big = lag_step(0.0, u0, u1, 5e-3, tau);
        for i in 0..5000 {
            let a = u0 + (u1 - u0) * i as f64 / 5000.0;
            let b = u0 + (u1 - u0) * (i + 1) as f64 / 5000.0;
            y = lag_step(y, a, b, 1e-6, tau);
        }
        assert!((big - y).abs() < 1e-9, "{big} vs {y}");
        assert_eq!(lag_step(2.0, 2.0, 2.0, 1e-3, tau), 2.0);
        assert_eq!(lag_step(0.0, 1.0, 5.0, 1e-3, 0.0), 5.0);
    }
    #[test]
    fn a_slow_meter_starts_each_period_in_its_periodic_state() {
        // a 45 ms pulse every 150 ms through a 2 s lag: after one period and the periodic reset,
        // the next period ends where it starts, and reads the pulse train's mean
        let q = 4e-3 / 60.0;
        let c = InstrumentParams { gear_meter_time_constant: 2.0, gear_meter_min_flow: 0.0, ..DEFAULT_INSTRUMENT };
        let mut t = track(c);
        let dt = 1e-5;
        let period = |t: &mut InstrumentTrack| {
            t.sums = Sums { next: 1, ..Sums::default() };
            for i in 0..15_000u64 {
                let (t0, t1) = (i as f64 * dt, (i + 1) as f64 * dt);
                let u = sig(1e6, if (0.05..0.095).contains(&t0) { q } else { 0.0 });
                t.span(t0, t1, &u, &u, true);
            }
        };
        period(&mut t);
        t.meters.settle_periodic(0.15, &t.taus);
        let start = t.meters.y[2];
        period(&mut t);
        let end = t.meters.y[2];
        assert!((end - start).abs() < 1e-9 * q, "{start} vs {end}");
        let mean = t.figures().volume_load_m3 / 0.15;
        assert!((mean - 0.3 * q).abs() < 1e-3 * q, "{mean}");
    }
}
