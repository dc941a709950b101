//! One scenario and criterion of the control study (docs/control.md#the-control-study): every
//! applicable controller built for the scenario, run through the same sampling and actuator,
//! and scored; the admissible limit on the same scenario.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::results::{ControllerOutcome, LimitResult, RunResult};
use super::scenario::{model, prepare, Scenario};
use super::score::{criterion_value, score};
use super::simulate::{build_controller, run_controlled, solve_admissible_limit};
use crate::objective::CriterionKind;
use crate::study::error::Result;
use crate::study::robustness::designs::DesignSet;

/// Runs every controller of the study that applies on `scenario` for `criterion`; `set` holds
/// the designs optimised for `criterion` on the scenario's design case.
pub fn run_scenario(
    study: &ControlStudy,
    scenario: &Scenario,
    criterion: CriterionKind,
    set: &DesignSet,
    key: &str,
) -> Result<RunResult> {
    let cpu = cpu_time::ThreadTime::now();
    let model = model(study, scenario)?;
    let prepared = prepare(study, scenario, &model)?;
    let mut outcomes = Vec::new();
    for &kind in &study.controllers {
        if !applies(kind, scenario) {
            continue;
        }
        let mut controller = build_controller(kind, study, criterion, set, &prepared)?;
        let run = run_controlled(study, &prepared, controller.as_mut())?;
        let scores = score(&model, &run.run.signals, prepared.window);
        outcomes.push(ControllerOutcome {
            controller: kind,
            criterion_value: criterion_value(&scores.metrics, criterion),
            metrics: scores.metrics,
            seat_ratio: scores.seat_ratio,
            travel_m: scores.travel_m,
            end_stop_hit: scores.travel_m > study.base.end_stop_m,
            step: run.compute_times(),
            periods: run.command_seconds.len(),
        });
    }
    Ok(RunResult {
        scenario: scenario.clone(),
        criterion,
        key: key.to_string(),
        window_s: prepared.window,
        outcomes,
        cpu_seconds: cpu.elapsed().as_secs_f64(),
    })
}

/// The admissible limit on `scenario` for `criterion` (a bump or CSV-road scenario).
pub fn run_limit(
    study: &ControlStudy,
    scenario: &Scenario,
    criterion: CriterionKind,
    key: &str,
) -> Result<LimitResult> {
    let cpu = cpu_time::ThreadTime::now();
    let model = model(study, scenario)?;
    let prepared = prepare(study, scenario, &model)?;
    let limit = solve_admissible_limit(study, &prepared, criterion)?;
    let scores = score(&model, &limit.signals, prepared.window);
    Ok(LimitResult {
        scenario: scenario.id.clone(),
        criterion,
        key: key.to_string(),
        criterion_value: criterion_value(&scores.metrics, criterion),
        metrics: scores.metrics,
        seat_ratio: scores.seat_ratio,
        travel_m: scores.travel_m,
        end_stop_hit: scores.travel_m > study.base.end_stop_m,
        status: limit.status,
        cpu_seconds: cpu.elapsed().as_secs_f64(),
    })
}

/// Whether `kind` runs on `scenario`.
pub fn applies(kind: ControllerKind, scenario: &Scenario) -> bool {
    !(kind.needs_bump() && scenario.bump.is_none())
}
