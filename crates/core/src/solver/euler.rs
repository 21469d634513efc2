//! The thesis solver (section 2.3): explicit Euler at a fixed step, in the thesis' order.
//!
//! One step: spool position; port areas; flows from the pressures and positions at the start of
//! the step; piston and disc accelerations, then v += a dt, x += v dt (new v), then the stops;
//! then bulk moduli and pressures, whose volume terms use the new x_p and v_p (model-notes).

use crate::model::{Eval, Model};
use crate::piston::apply_stops;
use crate::pressure;
use crate::state::State;
use crate::valve::{self, SpoolMotion};

/// Everything one Euler step computed, for metrics and traces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// State at the end of the step.
    pub next: State,
    /// Areas and flows used by the step (new spool, old everything else).
    pub eval: Eval,
    /// Commanded spool motion during the step.
    pub motion: SpoolMotion,
    /// Net inflows of the switched and back volumes used by the step, m^3/s.
    pub net_inflow: (f64, f64),
    /// Pressure changes before the cavitation clamp, Pa.
    pub dp_unclamped: (f64, f64),
    /// Compliance V / beta_e of the two chambers used by the step, m^3/Pa.
    pub compliance: (f64, f64),
    /// Kinetic energy the piston brought into a stop in this step (from its velocity at the start
    /// of the step; a piston resting on a stop brings none), J.
    pub stop_energy: f64,
    /// Whether the cavitation clamp acted on (switch, back).
    pub clamped: (bool, bool),
}

/// One thesis Euler step from `y` at phase `phase` (t mod T) with step `dt`.
#[inline]
pub fn step(model: &Model, phase: f64, dt: f64, y: &State) -> StepOutcome {
    let c = &model.c;
    // 1. spool position (Eq 4.3)
    let motion = model.c.schedule.motion(phase);
    let spool = valve::spool_step(y.spool, motion, c.spool_stroke, c.spool_speed_load, c.spool_speed_tank, dt);
    // 2-3. areas and flows: new spool, old pressures and positions
    let at = State { spool, ..*y };
    let eval = model.eval(&at);
    // 4. piston and discs (Eqs 2.25-2.35)
    let (x_p, v_p, stop_energy) = match c.piston_hold {
        Some(x) => (x, 0.0, 0.0),
        None => {
            let v = y.v_piston + model.piston_acceleration(y) * dt;
            let (x, v_after, stopped) = apply_stops(y.x_piston + v * dt, v, c.max_displacement);
            (x, v_after, if stopped { 0.5 * c.piston_mass * y.v_piston * y.v_piston } else { 0.0 })
        }
    };
    let v_l = y.v_load_cv + model.load_disc_acceleration(y) * dt;
    let (x_l, v_l, _) = apply_stops(y.x_load_cv + v_l * dt, v_l, c.load_disc.max_lift);
    let v_t = y.v_tank_cv + model.tank_disc_acceleration(y) * dt;
    let (x_t, v_t, _) = apply_stops(y.x_tank_cv + v_t * dt, v_t, c.tank_disc.max_lift);
    // 5. bulk moduli (old pressures) and pressures (new x_p, v_p)
    let (b_s, b_b) = model.bulk_moduli(y);
    let (vol_s, vol_b) = model.volumes(x_p);
    let (q_s, q_b) = model.net_inflows(&eval.flows, v_p);
    let dp_s = pressure::rate(b_s, vol_s, q_s) * dt;
    let dp_b = pressure::rate(b_b, vol_b, q_b) * dt;
    let floor = c.pressure_floor;
    let p_s = y.p_switch + dp_s;
    let p_b = y.p_back + dp_b;
    let next = State {
        spool,
        p_switch: if p_s < floor { floor } else { p_s },
        p_back: if p_b < floor { floor } else { p_b },
        x_piston: x_p,
        v_piston: v_p,
        x_load_cv: x_l,
        v_load_cv: v_l,
        x_tank_cv: x_t,
        v_tank_cv: v_t,
    };
    StepOutcome {
        next,
        eval,
        motion,
        net_inflow: (q_s, q_b),
        dp_unclamped: (dp_s, dp_b),
        compliance: (vol_s / b_s, vol_b / b_b),
        stop_energy,
        clamped: (p_s < floor, p_b < floor),
    }
}
