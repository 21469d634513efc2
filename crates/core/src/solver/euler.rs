//! The thesis solver (section 2.3): explicit Euler at a fixed step, in the thesis' order.
//!
//! One step: spool position; port areas; flows from the pressures and positions at the start of
//! the step; each body's acceleration, then v += a dt, x += v dt (new v), then the stops; then
//! bulk moduli and pressures, whose volume terms use the new positions and velocities
//! (model-notes). The bodies are the layout's ([`Body::ALL`]).

use crate::circuit::Presence;
use crate::layout::Body;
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
    // 4. pistons and discs (Eqs 2.25-2.35): every body of the layout, from the old state
    let old = y.to_array();
    let mut new = at.to_array();
    let mut stop_energy = 0.0;
    for body in Body::ALL {
        let (ix, iv) = body.slots();
        let (x, v) = match model.presence(body) {
            Presence::Free => {
                let v = old[iv] + model.acceleration(body, y) * dt;
                let (x, v_after, stopped) = apply_stops(old[ix] + v * dt, v, model.travel(body));
                if stopped && body.in_ledger() {
                    stop_energy += 0.5 * model.mass(body) * old[iv] * old[iv];
                }
                (x, v_after)
            }
            p => (p.hold().unwrap_or(0.0), 0.0),
        };
        new[ix] = x;
        new[iv] = v;
    }
    let bodies = State::from_array(new);
    // 5. bulk moduli (old pressures) and pressures (new x_p, v_p)
    let (b_s, b_b) = model.bulk_moduli(y);
    let (vol_s, vol_b) = model.volumes(bodies.x_piston, bodies.x_passive);
    let (q_s, q_b) = model.net_inflows(&eval.flows, bodies.v_piston, bodies.v_passive);
    let dp_s = pressure::rate(b_s, vol_s, q_s) * dt;
    let dp_b = pressure::rate(b_b, vol_b, q_b) * dt;
    let floor = c.pressure_floor;
    let p_s = y.p_switch + dp_s;
    let p_b = y.p_back + dp_b;
    let next = State {
        p_switch: if p_s < floor { floor } else { p_s },
        p_back: if p_b < floor { floor } else { p_b },
        ..bodies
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
