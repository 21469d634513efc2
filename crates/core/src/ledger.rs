//! The energy ledger: its lines, each declared once. A component books what it dissipates (or
//! delivers) on a [`Line`]; the period's [`Ledger`] has a field of the same name per line, plus
//! the run's own terms (stored energy, cavitation, closure). One table below makes both, so a
//! new line is one row: its enum variant, its JSON name and its field cannot drift apart.

/// Builds [`Line`] (with `ALL`, `LINES`, `name`) and [`Ledger`] (with `line_mut`) from one
/// table: `Variant => field_j`, a row marked `[omit_zero]` left out of the JSON when exactly
/// zero; then the run's own terms.
macro_rules! ledger_lines {
    (
        lines { $( $(#[doc = $doc:literal])* $line:ident => $field:ident $([$omit:ident])?, )* }
        run { $( $(#[doc = $rdoc:literal])* $run:ident, )* }
    ) => {
        /// An energy ledger line: where a component's dissipated (or delivered) energy is
        /// booked. The JSON names of [`Ledger`] are these lines' names ([`Line::name`]).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Line {
            $( $(#[doc = $doc])* $line, )*
        }

        /// Number of [`Line`]s.
        pub const LINES: usize = [$(stringify!($line)),*].len();

        impl Line {
            /// Every line, in ledger order (the order of [`Ledger`]'s fields).
            pub const ALL: [Line; LINES] = [$(Line::$line),*];

            /// Index in [`Line::ALL`].
            #[inline(always)]
            pub const fn index(self) -> usize {
                self as usize
            }

            /// Its field's name in [`Ledger`] and in the JSON report (`ledger.NAME`).
            pub const fn name(self) -> &'static str {
                match self {
                    $( Line::$line => stringify!($field), )*
                }
            }
        }

        /// Energy per period by mechanism, J. Pressures are measured from the tank line
        /// (model-notes), so fluid returned to tank carries no energy. `pump` equals the sum of
        /// the others.
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        pub struct Ledger {
            $(
                $(#[doc = $doc])*
                $(
                    #[doc = concat!("\n\nLeft out of the JSON when exactly zero (`", stringify!($omit), "`): every")]
                    #[doc = "circuit or run without the component keeps its report's bytes."]
                    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_zero"))]
                )?
                pub $field: f64,
            )*
            $( $(#[doc = $rdoc])* pub $run: f64, )*
        }

        impl Ledger {
            /// The lines left out of the JSON when exactly zero (their names).
            pub const OMITTED_WHEN_ZERO: &'static [&'static str] = &[$( $( { let _ = stringify!($omit); stringify!($field) }, )? )*];

            /// The value of a component line, to add to.
            #[inline(always)]
            pub fn line_mut(&mut self, line: Line) -> &mut f64 {
                match line {
                    $( Line::$line => &mut self.$field, )*
                }
            }

            /// The field named `name` (a line's or one of the run's own terms, as in the JSON:
            /// `pump_j`, `stored_change_j`, ...), `None` for any other name.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($field) => Some(self.$field), )*
                    $( stringify!($run) => Some(self.$run), )*
                    _ => None,
                }
            }

            /// The field named `name`, to set (`None` for any other name).
            pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $( stringify!($field) => Some(&mut self.$field), )*
                    $( stringify!($run) => Some(&mut self.$run), )*
                    _ => None,
                }
            }
        }
    };
}

ledger_lines! {
    lines {
        /// Hydraulic energy from the pump, integral (P_switch - P_tank) Q_pump dt (the
        /// ledger's input).
        Pump => pump_j,
        /// Delivered to load through the valve load path (numerator of Eq 4.1); with rig option
        /// `load_line`, what the load relief valve takes from the load line, (P_L - P_tank)
        /// Q_relief (the rig's Eq 4.1 numerator: the gear meter sits downstream of the
        /// accumulator).
        Load => load_j,
        /// Delivered to load from the back volume through the back check valve (0 with rig
        /// option `load_line`: that flow enters the load line, whose relief valve delivers).
        LoadViaBackCv => load_via_back_cv_j,
        /// Throttled in the valve load port and load-line check valve.
        ValveLoadPath => valve_load_path_j,
        /// Throttled in the valve tank port.
        ValveTankPort => valve_tank_port_j,
        /// Throttled in the check valves behind the piston.
        BackCheckValves => back_check_valves_j,
        /// Throttled in the lock port (and internal piston port).
        LockPort => lock_port_j,
        /// Dissipated by laminar leakage past the piston.
        PistonLeakage => piston_leakage_j,
        /// Dissipated by viscous friction on the pistons (locking and passive).
        ViscousFriction => viscous_friction_j,
        /// Kinetic energy removed by the piston stops (locking and passive).
        PistonStops => piston_stops_j,
        /// Throttled in the relief valve (circuit `relief`).
        ReliefValve => relief_valve_j,
        /// Throttled in the accumulator's inlet (circuit `accumulator`).
        AccumulatorInlet => accumulator_inlet_j [omit_zero],
        /// Dissipated by the pump's leakage to tank (rig option `pump_leakage_lpm_mpa`).
        PumpLeakage => pump_leakage_j [omit_zero],
    }
    run {
        /// Change over the period of the energy stored in fluid compression, the pistons' motion
        /// and springs.
        stored_change_j,
        /// Energy lost where the cavitation clamp held a pressure at the floor.
        cavitation_j,
        /// pump - (all the above): what the ledger fails to explain (discretisation).
        closure_error_j,
    }
}

/// Whether a ledger line is exactly zero (then left out of the JSON).
#[cfg(feature = "serde")]
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each line's name is its field's: booking on a line moves that field and no other.
    #[test]
    fn each_line_books_on_the_field_of_its_name() {
        assert_eq!(Line::ALL.len(), LINES);
        for (i, line) in Line::ALL.into_iter().enumerate() {
            assert_eq!(line.index(), i);
            let mut l = Ledger::default();
            *l.line_mut(line) = 1.0;
            let fields = [
                ("pump_j", l.pump_j),
                ("load_j", l.load_j),
                ("load_via_back_cv_j", l.load_via_back_cv_j),
                ("valve_load_path_j", l.valve_load_path_j),
                ("valve_tank_port_j", l.valve_tank_port_j),
                ("back_check_valves_j", l.back_check_valves_j),
                ("lock_port_j", l.lock_port_j),
                ("piston_leakage_j", l.piston_leakage_j),
                ("viscous_friction_j", l.viscous_friction_j),
                ("piston_stops_j", l.piston_stops_j),
                ("relief_valve_j", l.relief_valve_j),
                ("accumulator_inlet_j", l.accumulator_inlet_j),
                ("pump_leakage_j", l.pump_leakage_j),
                ("stored_change_j", l.stored_change_j),
            ];
            let set: Vec<&str> = fields.iter().filter(|(_, v)| *v != 0.0).map(|(n, _)| *n).collect();
            assert_eq!(set, [line.name()], "{line:?}");
        }
        assert_eq!(Ledger::OMITTED_WHEN_ZERO, ["accumulator_inlet_j", "pump_leakage_j"]);
    }

    /// A field found by its name is that field, lines and the run's own terms alike; other
    /// names are none.
    #[test]
    fn a_field_by_name_is_that_field() {
        let mut l = Ledger::default();
        *l.field_mut("closure_error_j").unwrap() = 2.0;
        *l.field_mut("lock_port_j").unwrap() = 3.0;
        assert_eq!((l.closure_error_j, l.lock_port_j), (2.0, 3.0));
        assert_eq!(
            (l.get("closure_error_j"), l.get("lock_port_j"), l.get("pump_j")),
            (Some(2.0), Some(3.0), Some(0.0))
        );
        assert!(l.get("ledger.pump_j").is_none() && l.field_mut("nothing").is_none());
    }
}
