//! Property tests: orifice laws are odd and monotone; random valid parameter sets never panic.

use proptest::prelude::*;
use softswitch_core::keys::PARAM_SPECS;
use softswitch_core::params::Kind;
use softswitch_core::simulate::simulate;
use softswitch_core::{Case, Circuit, orifice};

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Eq 2.3: orifice flow is odd in the pressure drop and monotone.
    #[test]
    fn orifice_flow_odd_and_monotone(cda in 1e-9f64..1e-4, dp in -1e8f64..1e8, ddp in 0.0f64..1e7) {
        let k = (2.0f64 / 876.0).sqrt();
        prop_assert_eq!(orifice::flow(cda, k, -dp), -orifice::flow(cda, k, dp));
        prop_assert!(orifice::flow(cda, k, dp + ddp) >= orifice::flow(cda, k, dp));
    }

    /// Eqs 2.16 / 4.2: the series combination is below each orifice and symmetric.
    #[test]
    fn series_below_each(a in 1e-9f64..1e-4, b in 1e-9f64..1e-4) {
        let s = orifice::series(a, b);
        prop_assert!(s <= a.min(b) * (1.0 + 1e-12));
        prop_assert_eq!(s, orifice::series(b, a));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random parameter sets (each physical parameter scaled by 0.5-2x from the design model and
    /// clipped to its documented range, duty anywhere in [0, 1]) simulate or return a clear error;
    /// they never panic and never report non-finite figures.
    #[test]
    fn random_parameters_never_panic(
        factors in proptest::collection::vec(0.5f64..2.0, PARAM_SPECS.len()),
        duty in 0.0f64..=1.0,
        circuit in 0u8..3,
    ) {
        let mut c = Case::default();
        for (spec, f) in PARAM_SPECS.iter().zip(&factors) {
            if spec.kind != Kind::Real || matches!(spec.key, "time_step_s" | "steady_tolerance" | "period_s"
                | "pressure_floor_kpa" | "pressure_limit_mpa" | "atmospheric_kpa") {
                continue;
            }
            let v = ((spec.get)(&c) / spec.scale * f).clamp(spec.min, spec.max) * spec.scale;
            (spec.set)(&mut c, v);
        }
        c.params.duty = duty;
        c.circuit = match circuit { 0 => Circuit::SoftSwitch, 1 => Circuit::Locked { displacement: 0.0 }, _ => Circuit::NoSoftSwitch };
        c.settings.max_periods = 2;
        match simulate(&c) {
            Ok(o) => {
                let r = o.report;
                prop_assert!(r.period.efficiency.is_finite() && r.period.flow_duty.is_finite());
                prop_assert!(r.period.peak_switch_pressure_pa.is_finite() && r.period.closure_error_fraction.is_finite());
                prop_assert!(o.final_state.is_finite());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
