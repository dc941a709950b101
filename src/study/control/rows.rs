//! The control study's results as flat rows (one per scenario, criterion and controller, the
//! admissible limit as controller `limit`), with the Δ against the reference seat and the
//! fraction of the admissible limit: what the tables, the CSV and the figure are built from.

use super::controllers::ControllerKind;
use super::results::{delta_percent, fraction_of_limit, LimitResult, RunResult};
use super::scenario::Scenario;
use crate::objective::CriterionKind;
use crate::simulation::controlled::ComputeTimes;

/// One row of `control.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row<'r> {
    /// The scenario.
    pub scenario: &'r Scenario,
    /// The criterion.
    pub criterion: CriterionKind,
    /// The controller; `None` for the admissible limit.
    pub controller: Option<ControllerKind>,
    /// The criterion's value.
    pub criterion_value: f64,
    /// Its change against the reference seat, %.
    pub delta_percent: f64,
    /// (J_reference − J) / (J_reference − J_limit); NaN without a limit.
    pub fraction_of_limit: f64,
    /// a_w, m/s².
    pub a_w: f64,
    /// Change of a_w against the reference seat, %.
    pub delta_a_w_percent: f64,
    /// SEAT-style ratio (W_k r.m.s. seat over floor).
    pub seat_ratio: f64,
    /// Largest seat travel, mm.
    pub travel_mm: f64,
    /// Travel beyond the end stops.
    pub end_stop_hit: bool,
    /// Per-step compute (None for the limit, which is not a controller).
    pub step: Option<ComputeTimes>,
    /// Wall time per step (None for the limit).
    pub step_wall: Option<ComputeTimes>,
}

impl Row<'_> {
    /// The controller's name as the tables write it (`limit` for the limit).
    pub fn name(&self) -> &'static str {
        self.controller.map_or("limit", |c| c.name())
    }
}

/// The rows of every run, each followed by its scenario's limit where there is one.
pub fn rows<'r>(runs: &'r [RunResult], limits: &'r [LimitResult]) -> Vec<Row<'r>> {
    let mut out = Vec::new();
    for r in runs {
        let Some(reference) = r.reference() else {
            continue;
        };
        let (j_ref, aw_ref) = (reference.criterion_value, reference.metrics.a_w);
        let limit = limits
            .iter()
            .find(|l| l.scenario == r.scenario.id && l.criterion == r.criterion);
        let j_limit = limit.map_or(f64::NAN, |l| l.criterion_value);
        let row = |controller, j: f64, a_w: f64| Row {
            scenario: &r.scenario,
            criterion: r.criterion,
            controller,
            criterion_value: j,
            delta_percent: delta_percent(j, j_ref),
            fraction_of_limit: fraction_of_limit(j_ref, j, j_limit),
            a_w,
            delta_a_w_percent: delta_percent(a_w, aw_ref),
            seat_ratio: f64::NAN,
            travel_mm: 0.0,
            end_stop_hit: false,
            step: None,
            step_wall: None,
        };
        for o in &r.outcomes {
            out.push(Row {
                seat_ratio: o.seat_ratio,
                travel_mm: o.travel_m * 1e3,
                end_stop_hit: o.end_stop_hit,
                step: Some(o.step),
                step_wall: Some(o.step_wall),
                ..row(Some(o.controller), o.criterion_value, o.metrics.a_w)
            });
        }
        if let Some(l) = limit {
            out.push(Row {
                seat_ratio: l.seat_ratio,
                travel_mm: l.travel_m * 1e3,
                end_stop_hit: l.end_stop_hit,
                ..row(None, l.criterion_value, l.metrics.a_w)
            });
        }
    }
    out
}
