//! The thesis shape (components/mod.rs): which circuits have it, and that the hot loops compiled
//! for it (restrictions visited as their own types, ports, lines and displacements as constants)
//! give the same bits as the general loops over the system's lists.
#![cfg(feature = "preset")]

use softswitch_core::circuit::Architecture;
use softswitch_core::components::{AnyShape, MAX_STATES, ThesisShape};
use softswitch_core::model::{Eval, Model};
use softswitch_core::simulate::{Observer, Sample, simulate_with};
use softswitch_core::{Case, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

/// The baseline and the circuits with its lists have the thesis shape; circuits with other
/// components (a passive chamber, a relief valve, a second switch, an accumulator, a rig
/// option) do not.
#[test]
fn the_thesis_shape_is_found_where_the_circuit_has_it_and_only_there() {
    let base = case("baseline.toml");
    assert!(Model::new(&base).unwrap().system().thesis_shape().is_some(), "baseline");
    let mut with = Vec::new();
    for arch in Architecture::ALL {
        let Some(circuit) = arch.circuit(1e-3) else { continue };
        let model = Model::new(&Case { circuit, ..base }).unwrap();
        if model.system().thesis_shape().is_some() {
            with.push(arch.name());
        }
    }
    // the locked and the no-switch circuits hold the piston in place, and the check-valve
    // circuit routes its load path through a check valve: the same lists
    assert_eq!(with, ["soft-switch", "locked", "none", "check-valve"], "the circuits of the thesis shape");
    for name in ["twin.toml", "accumulator.toml"] {
        assert!(Model::new(&case(name)).unwrap().system().thesis_shape().is_none(), "{name}");
    }
    let mut leaky = base;
    leaky.params.rig.pump_leakage = 1e-12;
    assert!(Model::new(&leaky).unwrap().system().thesis_shape().is_none(), "the rig's pump leakage adds a restriction");
}

/// At every state of a baseline run: the right-hand side, the net inflows, the volumes and the
/// moduli of the thesis shape equal, bit for bit, those of the general loops.
struct SameBits {
    states: usize,
}

impl Observer for SameBits {
    fn observe(&mut self, s: &Sample) {
        let (m, y) = (s.model, s.state);
        assert!(m.system().thesis_shape().is_some(), "the run's model has the thesis shape");
        let (mut d1, mut d2) = ([0.0; MAX_STATES], [0.0; MAX_STATES]);
        let (mut e1, mut e2) = (Eval::default(), Eval::default());
        let q1 = m.rhs_into_in(s.t, y, &mut d1[..m.len()], &mut e1, ThesisShape);
        let q2 = m.rhs_into_in(s.t, y, &mut d2[..m.len()], &mut e2, AnyShape);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&d1), bits(&d2), "derivative at t {}", s.t);
        assert_eq!(bits(&e1.areas), bits(&e2.areas), "areas at t {}", s.t);
        assert_eq!(bits(&e1.flows), bits(&e2.flows), "flows at t {}", s.t);
        assert_eq!(bits(&q1), bits(&q2), "net inflows at t {}", s.t);
        assert_eq!(bits(&m.volumes_in(y, ThesisShape)), bits(&m.volumes_in(y, AnyShape)), "volumes at t {}", s.t);
        assert_eq!(bits(&m.bulk_moduli_in(y, ThesisShape)), bits(&m.bulk_moduli_in(y, AnyShape)), "moduli");
        self.states += 1;
    }
}

#[test]
fn the_thesis_shapes_loops_give_the_general_loops_bits() {
    let mut base = case("baseline.toml");
    base.settings.max_periods = 2;
    base.settings.solver = softswitch_core::Solver::Adaptive;
    let mut obs = SameBits { states: 0 };
    simulate_with(&base, &mut obs).unwrap();
    assert!(obs.states > 100, "{} states", obs.states);
}
