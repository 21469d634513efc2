//! The thesis shapes (components/mod.rs): which circuits have them, and that the hot loops
//! compiled for them (restrictions visited as their own types, ports, lines and displacements as
//! constants) give the same bits as the general loops over the system's lists.
#![cfg(feature = "preset")]

use softswitch_core::circuit::Architecture;
use softswitch_core::components::{AnyShape, KnownShape, MAX_STATES, Shape, Thesis};
use softswitch_core::model::{Eval, Model};
use softswitch_core::simulate::{Observer, Sample, simulate_with};
use softswitch_core::{Case, preset};
use std::path::PathBuf;

fn case(name: &str) -> Case {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets").join(name);
    preset::load(&p).unwrap_or_else(|e| panic!("{e}")).case
}

/// The baseline and the circuits with its lists have the thesis shape, the passive and dual
/// circuits its passive-piston variant, the relief circuit its relief-valve variant; circuits
/// with other components (a second switch, an accumulator, a rig option) have none.
#[test]
fn each_thesis_shape_is_found_where_the_circuit_has_it_and_only_there() {
    let base = case("baseline.toml");
    assert_eq!(Model::new(&base).unwrap().system().shape(), KnownShape::Thesis, "baseline");
    let mut found = Vec::new();
    for arch in Architecture::ALL {
        let Some(circuit) = arch.circuit(1e-3) else { continue };
        let model = Model::new(&Case { circuit, ..base }).unwrap();
        found.push((arch.name(), model.system().shape()));
    }
    // the locked and the no-switch circuits hold the piston in place, and the check-valve
    // circuit routes its load path through a check valve: the thesis circuit's lists
    use KnownShape::*;
    let want = [
        ("soft-switch", Thesis),
        ("locked", Thesis),
        ("none", Thesis),
        ("passive", Passive),
        ("dual", Passive),
        ("check-valve", Thesis),
        ("relief", Relief),
        ("twin", Other),
        ("accumulator", Other),
    ];
    assert_eq!(found, want, "the circuits' shapes");
    for name in ["twin.toml", "accumulator.toml"] {
        assert_eq!(Model::new(&case(name)).unwrap().system().shape(), Other, "{name}");
    }
    let mut leaky = base;
    leaky.params.rig.pump_leakage = 1e-12;
    assert_eq!(Model::new(&leaky).unwrap().system().shape(), Other, "the rig's pump leakage adds a restriction");
}

/// At every state of a run: the right-hand side, the net inflows, the volumes and the moduli
/// of shape `S` equal, bit for bit, those of the general loops.
struct SameBits<S> {
    shape: S,
    states: usize,
}

impl<S: Shape> Observer for SameBits<S> {
    fn observe(&mut self, s: &Sample) {
        let (m, y, t) = (s.model, s.state, s.t);
        let (mut d1, mut d2) = ([0.0; MAX_STATES], [0.0; MAX_STATES]);
        let (mut e1, mut e2) = (Eval::default(), Eval::default());
        let q1 = m.rhs_into_in(t, y, &mut d1[..m.len()], &mut e1, self.shape);
        let q2 = m.rhs_into_in(t, y, &mut d2[..m.len()], &mut e2, AnyShape);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&d1), bits(&d2), "derivative at t {t}");
        assert_eq!(bits(&e1.areas), bits(&e2.areas), "areas at t {t}");
        assert_eq!(bits(&e1.flows), bits(&e2.flows), "flows at t {t}");
        assert_eq!(bits(&q1), bits(&q2), "net inflows at t {t}");
        assert_eq!(bits(&m.volumes_in(y, self.shape)), bits(&m.volumes_in(y, AnyShape)), "volumes at t {t}");
        assert_eq!(bits(&m.bulk_moduli_in(y, self.shape)), bits(&m.bulk_moduli_in(y, AnyShape)), "moduli at t {t}");
        self.states += 1;
    }
}

/// Two adaptive periods of `preset`, which must have `want`, compared under shape `shape`.
fn same_bits<S: Shape>(preset: &str, want: KnownShape, shape: S) {
    let mut c = case(preset);
    c.settings.max_periods = 2;
    c.settings.solver = softswitch_core::Solver::Adaptive;
    assert_eq!(Model::new(&c).unwrap().system().shape(), want, "{preset}");
    let mut obs = SameBits { shape, states: 0 };
    simulate_with(&c, &mut obs).unwrap();
    assert!(obs.states > 100, "{preset}: {} states", obs.states);
}

#[test]
fn the_thesis_shapes_loops_give_the_general_loops_bits() {
    same_bits("baseline.toml", KnownShape::Thesis, Thesis::<false, false>);
    same_bits("passive.toml", KnownShape::Passive, Thesis::<true, false>);
    same_bits("dual.toml", KnownShape::Passive, Thesis::<true, false>);
    same_bits("relief.toml", KnownShape::Relief, Thesis::<false, true>);
}
