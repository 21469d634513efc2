//! The report of a run: the last period's figures ([`PeriodReport`], from [`crate::metrics`])
//! with the run's judgements of them ([`SteadyState`] from [`crate::steady`], [`Warnings`] from
//! [`crate::validity`]) and the run's counters. The period driver ([`crate::periodic`])
//! assembles it; the modules that judge never see it, so none of them imports another back.

use crate::metrics::PeriodReport;
use crate::steady::SteadyState;
use crate::validity::Warnings;

/// Everything reported for a run: its last period's figures and the run's judgements of them.
///
/// `period` holds what was measured over that one period (the rule is in [`PeriodReport`]'s
/// doc); the other fields are the run's: the counters, the steady-state test (which needs the
/// period before) and the validity checks (which need the solver's evidence and the limits).
///
/// In JSON the report is one flat object, the period's figures and the judgements side by side,
/// in the order the report has always had (the CLI's goldens compare it byte for byte). That
/// order interleaves the two: `periods_simulated` ... `euler_step_error` sit between
/// `lock_flow_cubed_integral` and `period_steps`, `steps` between `period_steps` and the
/// optional figure groups. `#[serde(flatten)]` would need the period cut into three parts that
/// mean nothing, and it serialises the container as a map, which the sweep's flattener
/// (`softswitch_study::sweep::flat`) does not take. So `Serialize` is written by hand
/// (with the `serde` feature), listing every field in order; it takes the period's figures apart
/// field by field without `..`, so a figure added to [`PeriodReport`] does not build until it has
/// its place here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunReport {
    /// The figures of the last simulated period.
    pub period: PeriodReport,
    /// Periods simulated in the run.
    pub periods_simulated: u32,
    /// Whether the run reached cyclic steady state before the period cap (every criterion of
    /// [`Self::steady_state`] held).
    pub steady_state_reached: bool,
    /// The steady-state test of the last period ([`crate::steady::judge`]): each criterion's
    /// change, tolerance and verdict.
    pub steady_state: SteadyState,
    /// Whether every validity check passed ([`crate::validity`]): a report that is not valid
    /// must not be used as a result. False, with no warnings, in the reports an observer sees
    /// while the run goes on (validity is checked once, when the run ends).
    pub valid: bool,
    /// The validity checks that failed.
    pub warnings: Warnings,
    /// The thesis solver's estimated error of efficiency and flow duty (the larger), from its
    /// step check, a rerun at twice the step (None for the adaptive solver).
    pub euler_step_error: Option<f64>,
    /// Steps in the whole run.
    pub steps: u64,
}

impl RunReport {
    /// A period's figures with nothing judged yet: no periods or steps counted, steady state
    /// not reached, not valid, no warnings (the start a caller fills in, or a report whose
    /// field names alone are read, as a sweep's column list).
    pub fn unjudged(period: PeriodReport) -> Self {
        RunReport {
            period,
            periods_simulated: 0,
            steady_state_reached: false,
            steady_state: SteadyState::default(),
            valid: false,
            warnings: Warnings::default(),
            euler_step_error: None,
            steps: 0,
        }
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for RunReport {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let PeriodReport {
            efficiency,
            efficiency_absolute,
            efficiency_with_back_flow,
            flow_duty,
            flow_duty_with_back_flow,
            control_valve_duty,
            energy_load_j,
            energy_pump_j,
            ledger,
            closure_error_fraction,
            volume_pump_m3,
            volume_load_m3,
            volume_back_to_load_m3,
            peak_switch_pressure_pa,
            peak_back_pressure_pa,
            max_piston_displacement_m,
            max_passive_displacement_m,
            passive_hits_stop,
            unlock_time_s,
            unlock_relative_s,
            reseat_time_s,
            hits_stop,
            cavitation_steps,
            verdict,
            failures,
            valve_events,
            lock_flow_cubed_integral,
            period_steps,
            second_switch,
            as_measured,
            load_line,
            spool,
        } = &self.period;
        // the optional figure groups are left out of the JSON when off
        let optional = [second_switch.is_some(), as_measured.is_some(), load_line.is_some(), spool.is_some()];
        let len = 35 + optional.iter().filter(|on| **on).count();
        let mut st = s.serialize_struct("RunReport", len)?;
        st.serialize_field("efficiency", efficiency)?;
        st.serialize_field("efficiency_absolute", efficiency_absolute)?;
        st.serialize_field("efficiency_with_back_flow", efficiency_with_back_flow)?;
        st.serialize_field("flow_duty", flow_duty)?;
        st.serialize_field("flow_duty_with_back_flow", flow_duty_with_back_flow)?;
        st.serialize_field("control_valve_duty", control_valve_duty)?;
        st.serialize_field("energy_load_j", energy_load_j)?;
        st.serialize_field("energy_pump_j", energy_pump_j)?;
        st.serialize_field("ledger", ledger)?;
        st.serialize_field("closure_error_fraction", closure_error_fraction)?;
        st.serialize_field("volume_pump_m3", volume_pump_m3)?;
        st.serialize_field("volume_load_m3", volume_load_m3)?;
        st.serialize_field("volume_back_to_load_m3", volume_back_to_load_m3)?;
        st.serialize_field("peak_switch_pressure_pa", peak_switch_pressure_pa)?;
        st.serialize_field("peak_back_pressure_pa", peak_back_pressure_pa)?;
        st.serialize_field("max_piston_displacement_m", max_piston_displacement_m)?;
        st.serialize_field("max_passive_displacement_m", max_passive_displacement_m)?;
        st.serialize_field("passive_hits_stop", passive_hits_stop)?;
        st.serialize_field("unlock_time_s", unlock_time_s)?;
        st.serialize_field("unlock_relative_s", unlock_relative_s)?;
        st.serialize_field("reseat_time_s", reseat_time_s)?;
        st.serialize_field("hits_stop", hits_stop)?;
        st.serialize_field("cavitation_steps", cavitation_steps)?;
        st.serialize_field("verdict", verdict)?;
        st.serialize_field("failures", failures)?;
        st.serialize_field("valve_events", valve_events)?;
        st.serialize_field("lock_flow_cubed_integral", lock_flow_cubed_integral)?;
        st.serialize_field("periods_simulated", &self.periods_simulated)?;
        st.serialize_field("steady_state_reached", &self.steady_state_reached)?;
        st.serialize_field("steady_state", &self.steady_state)?;
        st.serialize_field("valid", &self.valid)?;
        st.serialize_field("warnings", &self.warnings)?;
        st.serialize_field("euler_step_error", &self.euler_step_error)?;
        st.serialize_field("period_steps", period_steps)?;
        st.serialize_field("steps", &self.steps)?;
        optional_field(&mut st, "second_switch", second_switch)?;
        optional_field(&mut st, "as_measured", as_measured)?;
        optional_field(&mut st, "load_line", load_line)?;
        optional_field(&mut st, "spool", spool)?;
        st.end()
    }
}

/// Serialise an optional figure group when it is there, skip it (left out of the JSON) when not.
#[cfg(feature = "serde")]
fn optional_field<S: serde::ser::SerializeStruct, T: serde::Serialize>(
    st: &mut S,
    key: &'static str,
    value: &Option<T>,
) -> Result<(), S::Error> {
    match value {
        Some(_) => st.serialize_field(key, value),
        None => st.skip_field(key),
    }
}

#[cfg(all(test, feature = "serde"))]
mod tests {
    use super::*;
    use crate::instrument::AsMeasured;
    use crate::metrics::{LoadLineReport, PeriodAccumulator, SpoolReport, SwitchReport};
    use crate::model::Model;
    use crate::params::Case;

    /// The top-level keys of a JSON object, in the order of its text.
    struct Keys(Vec<String>);

    impl<'de> serde::Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = Keys;
                fn expecting(&self, f: &mut core::fmt::Formatter) -> core::fmt::Result {
                    f.write_str("an object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Keys, A::Error> {
                    let mut k = Vec::new();
                    while let Some((key, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                        k.push(key);
                    }
                    Ok(Keys(k))
                }
            }
            d.deserialize_map(V)
        }
    }

    /// The keys of `r`'s JSON object, in order.
    fn keys(r: &RunReport) -> Vec<String> {
        let text = serde_json::to_string(r).unwrap();
        serde_json::from_str::<Keys>(&text).unwrap().0
    }

    /// A report's JSON keeps the order the goldens pin: the figures, the judgements between
    /// `lock_flow_cubed_integral` and `period_steps`, `steps`, then the optional figure groups,
    /// each only when present.
    #[test]
    fn the_json_interleaves_figures_and_judgements_in_the_golden_order() {
        let model = Model::new(&Case::default()).unwrap();
        let y = model.initial_state();
        let period = PeriodAccumulator::new(&model, &y).finish(&model, &y);
        let mut r = RunReport { periods_simulated: 1, ..RunReport::unjudged(period) };
        let head = "efficiency efficiency_absolute efficiency_with_back_flow flow_duty \
                    flow_duty_with_back_flow control_valve_duty energy_load_j energy_pump_j ledger \
                    closure_error_fraction volume_pump_m3 volume_load_m3 volume_back_to_load_m3 \
                    peak_switch_pressure_pa peak_back_pressure_pa max_piston_displacement_m \
                    max_passive_displacement_m passive_hits_stop unlock_time_s unlock_relative_s \
                    reseat_time_s hits_stop cavitation_steps verdict failures valve_events \
                    lock_flow_cubed_integral periods_simulated steady_state_reached steady_state \
                    valid warnings euler_step_error period_steps steps";
        let head: Vec<String> = head.split_whitespace().map(String::from).collect();
        r.period.second_switch = None;
        r.period.as_measured = None;
        r.period.load_line = None;
        r.period.spool = None;
        assert_eq!(keys(&r), head);
        r.period.second_switch = Some(SwitchReport::HELD);
        r.period.as_measured = Some(AsMeasured::default());
        r.period.load_line = Some(LoadLineReport::default());
        r.period.spool = Some(SpoolReport::default());
        let mut all = head.clone();
        all.extend(["second_switch", "as_measured", "load_line", "spool"].map(String::from));
        assert_eq!(keys(&r), all);
        r.period.as_measured = None;
        r.period.spool = None;
        let mut some = head;
        some.extend(["second_switch", "load_line"].map(String::from));
        assert_eq!(keys(&r), some);
    }
}
