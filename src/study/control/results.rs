//! What the control study stores per scenario and criterion (docs/control.md#the-control-study):
//! each controller's criterion, metrics, travel and per-step compute, and the admissible limit.

use serde::{Deserialize, Deserializer, Serialize};

use super::controllers::ControllerKind;
use super::scenario::Scenario;
use crate::objective::{CriterionKind, Metrics};
use crate::simulation::controlled::ComputeTimes;

/// One controller's run on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerOutcome {
    /// The controller.
    pub controller: ControllerKind,
    /// The study's criterion over the scored window.
    #[serde(deserialize_with = "nan_if_null")]
    pub criterion_value: f64,
    /// Every metric over the scored window.
    pub metrics: Metrics,
    /// SEAT-style ratio over the window: W_k r.m.s. of the seat over that of the floor.
    #[serde(deserialize_with = "nan_if_null")]
    pub seat_ratio: f64,
    /// Largest |z − z(0)| of the seat coordinate, m.
    #[serde(deserialize_with = "nan_if_null")]
    pub travel_m: f64,
    /// Whether the travel exceeds the end stops.
    pub end_stop_hit: bool,
    /// The controller's own compute per period (its thread's CPU time).
    pub step: ComputeTimes,
    /// The wall time per period (the compute plus the shared machine's scheduling delays).
    pub step_wall: ComputeTimes,
    /// Control periods in the run.
    pub periods: usize,
}

/// The admissible limit on one scenario and criterion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitResult {
    /// The scenario's id.
    pub scenario: String,
    /// The criterion.
    pub criterion: CriterionKind,
    /// Inputs key for reuse.
    pub key: String,
    /// The limit's criterion: its command schedule replayed through the study's sampling and
    /// actuator, scored like every controller's.
    #[serde(deserialize_with = "nan_if_null")]
    pub criterion_value: f64,
    /// Its metrics.
    pub metrics: Metrics,
    /// SEAT-style ratio.
    #[serde(deserialize_with = "nan_if_null")]
    pub seat_ratio: f64,
    /// Its largest seat travel, m.
    #[serde(deserialize_with = "nan_if_null")]
    pub travel_m: f64,
    /// Whether it exceeds the end stops.
    pub end_stop_hit: bool,
    /// J_limit as the limit's own run scores it (its integration, before the replay).
    #[serde(deserialize_with = "nan_if_null")]
    pub own_criterion_value: f64,
    /// Its own run's largest travel, m.
    #[serde(deserialize_with = "nan_if_null")]
    pub own_travel_m: f64,
    /// Its own schedule's criterion replayed at half its step (the criterion's resolution).
    #[serde(deserialize_with = "nan_if_null")]
    pub criterion_at_half_step: f64,
    /// How it ended (rounds kept of those run).
    pub status: String,
    /// CPU seconds.
    pub cpu_seconds: f64,
}

/// Every controller on one scenario and criterion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The scenario.
    pub scenario: Scenario,
    /// The criterion.
    pub criterion: CriterionKind,
    /// Inputs key for reuse.
    pub key: String,
    /// Scored window [t_start, t_end], s.
    pub window_s: (f64, f64),
    /// One per applicable controller, in the study's order.
    pub outcomes: Vec<ControllerOutcome>,
    /// CPU seconds.
    pub cpu_seconds: f64,
}

impl RunResult {
    /// The reference seat's outcome.
    pub fn reference(&self) -> Option<&ControllerOutcome> {
        self.outcomes
            .iter()
            .find(|o| o.controller == ControllerKind::Reference)
    }
}

/// JSON writes a NaN (a failed limit's values) as null: read it back as NaN.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// fraction_of_limit = (J_reference − J) / (J_reference − J_limit).
pub fn fraction_of_limit(reference: f64, value: f64, limit: f64) -> f64 {
    (reference - value) / (reference - limit)
}

/// Change of `value` against `reference`, %.
pub fn delta_percent(value: f64, reference: f64) -> f64 {
    100.0 * (value - reference) / reference
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fraction_is_zero_at_the_reference_and_one_at_the_limit() {
        assert_eq!(fraction_of_limit(80.0, 80.0, 20.0), 0.0);
        assert_eq!(fraction_of_limit(80.0, 20.0, 20.0), 1.0);
        assert!((fraction_of_limit(80.0, 35.0, 20.0) - 0.75).abs() < 1e-15);
        assert!((delta_percent(60.0, 80.0) + 25.0).abs() < 1e-12);
    }

    #[test]
    fn a_failed_limit_s_nan_values_survive_the_json_round_trip() {
        let text = r#"{"scenario": "s", "criterion": "omega1", "key": "k",
            "criterion_value": null, "metrics": {"omega1": 0.0, "omega2": 0.0,
            "omega_ref": 0.0, "a_w": 0.0, "vdv": 0.0, "peak_acc": 0.0, "rms_acc": 0.0},
            "seat_ratio": null, "travel_m": null, "end_stop_hit": false,
            "own_criterion_value": null, "own_travel_m": 0.07,
            "criterion_at_half_step": null, "status": "failed: x", "cpu_seconds": 1.0}"#;
        let l: LimitResult = serde_json::from_str(text).unwrap();
        assert!(l.criterion_value.is_nan() && l.travel_m.is_nan());
        assert_eq!(l.own_travel_m, 0.07);
    }
}
