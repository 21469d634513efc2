//! Eq 4.3 for a valve command that arrives from outside: which way the spool moves after the
//! command's last edges, with the valve's load delay l_d and tank delay t_d.
//!
//! Eq 4.3 is written for the periodic command (on at phase 0 for t_off): the spool keeps moving
//! toward tank for l_d after the command switches on, then moves toward load; after it switches
//! off the spool holds for t_d, then moves toward tank; a hold that runs past the next switch-on
//! continues first. [`Command`] states the same rules in terms of the last rising and falling
//! edges, so a periodic command given edge by edge moves the spool exactly as the schedule does.

use softswitch_core::valve::SpoolMotion;

/// The command's state: its value and the times of its last edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    on: bool,
    last_on: f64,
    last_off: f64,
    load_delay: f64,
    tank_delay: f64,
}

impl Command {
    /// An off command that has never switched (the spool moves toward tank), for a valve with
    /// load delay `load_delay` and tank delay `tank_delay`, s.
    pub fn new(load_delay: f64, tank_delay: f64) -> Self {
        Command { on: false, last_on: f64::NEG_INFINITY, last_off: f64::NEG_INFINITY, load_delay, tank_delay }
    }

    /// Whether the command is on.
    pub fn is_on(&self) -> bool {
        self.on
    }

    /// The command becomes `on` at time `t` (nothing happens if it already is).
    pub fn set(&mut self, on: bool, t: f64) {
        if on != self.on {
            self.on = on;
            if on {
                self.last_on = t;
            } else {
                self.last_off = t;
            }
        }
    }

    /// Eq 4.3: the commanded spool motion at time `t` (after the last edge).
    pub fn motion(&self, t: f64) -> SpoolMotion {
        let hold_until = self.last_off + self.tank_delay;
        let tank_until = self.last_on + self.load_delay;
        if self.on {
            if t < hold_until {
                SpoolMotion::Hold
            } else if t < tank_until {
                SpoolMotion::TowardTank
            } else {
                SpoolMotion::TowardLoad
            }
        } else if t < tank_until {
            SpoolMotion::TowardTank
        } else if t < hold_until {
            SpoolMotion::Hold
        } else {
            SpoolMotion::TowardTank
        }
    }

    /// The first instant after `t` at which [`Command::motion`] can change without a new edge
    /// (a delay running out), or infinity.
    pub fn next_change(&self, t: f64) -> f64 {
        [self.last_on + self.load_delay, self.last_off + self.tank_delay]
            .into_iter()
            .filter(|&x| x > t)
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use softswitch_core::valve::Schedule;

    /// A periodic command given edge by edge moves the spool as Eq 4.3's schedule does, also
    /// when the tank delay runs past the period and when t_off is shorter than l_d.
    #[test]
    fn periodic_edges_reproduce_the_schedule() {
        for (t_off, l_d, t_d) in [(0.09, 0.044, 0.007), (0.14, 0.044, 0.02), (0.03, 0.044, 0.007), (0.09, 0.0, 0.0)] {
            let period = 0.15;
            let s = Schedule { period, t_off, load_delay: l_d, tank_delay: t_d };
            let mut c = Command::new(l_d, t_d);
            for k in 0..3 {
                let t0 = k as f64 * period;
                c.set(true, t0);
                for i in 0..1500 {
                    let phase = (i as f64 + 0.5) * 1e-4;
                    if phase >= t_off {
                        c.set(false, t0 + t_off);
                    }
                    // the very first period has no previous hold to carry over
                    if k > 0 || phase >= t_off + t_d - period {
                        assert_eq!(
                            c.motion(t0 + phase),
                            s.motion(phase),
                            "t_off {t_off} l_d {l_d} period {k} phase {phase}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn delays_end_at_the_next_change() {
        let mut c = Command::new(0.044, 0.007);
        assert_eq!(c.motion(0.0), SpoolMotion::TowardTank);
        assert_eq!(c.next_change(0.0), f64::INFINITY);
        c.set(true, 0.1);
        assert_eq!(c.motion(0.12), SpoolMotion::TowardTank);
        assert_eq!(c.next_change(0.12), 0.1 + 0.044);
        assert_eq!(c.motion(0.15), SpoolMotion::TowardLoad);
        c.set(false, 0.2);
        assert_eq!(c.motion(0.203), SpoolMotion::Hold);
        assert_eq!(c.next_change(0.203), 0.2 + 0.007);
        assert_eq!(c.motion(0.21), SpoolMotion::TowardTank);
        assert!(!c.is_on());
    }
}
