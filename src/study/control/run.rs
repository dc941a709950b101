//! One scenario and criterion of the control study (docs/control.md#the-control-study): every
//! applicable controller built for the scenario, run through the same sampling and actuator,
//! and scored; the admissible limit on the same scenario.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::results::{ControllerOutcome, LimitResult, RunResult};
use super::scenario::{model, prepare, Integration, Prepared, Scenario};
use super::score::{criterion_value, score};
use super::simulate::{build_controller, run_controlled, solve_admissible_limit, LimitReplay};
use crate::model::Model;
use crate::objective::CriterionKind;
use crate::simulation::controlled::ControlledRun;
use crate::simulation::signals::col;
use crate::study::error::Result;
use crate::study::robustness::designs::DesignSet;

/// Runs every controller of the study that applies on `scenario` for `criterion`; `set` holds
/// the designs optimised for `criterion` on the scenario's design case. `mpc-oracle` is handed
/// the floor motion recorded under `mpc` (under the reference seat if `mpc` is not run).
pub fn run_scenario(
    study: &ControlStudy,
    scenario: &Scenario,
    criterion: CriterionKind,
    set: &DesignSet,
    key: &str,
) -> Result<RunResult> {
    let cpu = cpu_time::ThreadTime::now();
    let model = model(study, scenario)?;
    let prepared = prepare(study, scenario, &model, Integration::Study)?;
    let mut outcomes = Vec::new();
    let mut floor = None;
    for &kind in study.controllers.iter().filter(|&&k| applies(k, scenario)) {
        let oracle = (kind == ControllerKind::MpcOracle)
            .then(|| floor.clone())
            .flatten();
        let mut controller = build_controller(kind, study, criterion, set, &prepared, oracle)?;
        let run = run_controlled(study, &prepared, controller.as_mut())?;
        let signals = &run.run.signals;
        if kind == ControllerKind::Mpc || (kind == ControllerKind::Reference && floor.is_none()) {
            floor = Some((run.step, signals.column(col::CABIN_ACC)));
        }
        outcomes.push(outcome(study, &model, &prepared, kind, criterion, &run));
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

/// A controlled run scored.
fn outcome(
    study: &ControlStudy,
    model: &Model,
    prepared: &Prepared<'_>,
    controller: ControllerKind,
    criterion: CriterionKind,
    run: &ControlledRun,
) -> ControllerOutcome {
    let scores = score(model, &run.run.signals, prepared.window);
    ControllerOutcome {
        controller,
        criterion_value: criterion_value(&scores.metrics, criterion),
        metrics: scores.metrics,
        seat_ratio: scores.seat_ratio,
        travel_m: scores.travel_m,
        end_stop_hit: scores.travel_m > study.base.end_stop_m,
        step: run.compute_times(),
        step_wall: run.wall_times(),
        periods: run.command_seconds.len(),
    }
}

/// The admissible limit on `scenario` for `criterion` (a bump or CSV-road scenario), solved
/// on the limit's integration from the design case's passive optimum, then replayed through
/// the study's sampling and actuator and scored like every controller.
pub fn run_limit(
    study: &ControlStudy,
    scenario: &Scenario,
    criterion: CriterionKind,
    set: &DesignSet,
    key: &str,
) -> Result<LimitResult> {
    let cpu = cpu_time::ThreadTime::now();
    let model = model(study, scenario)?;
    let solved = prepare(study, scenario, &model, Integration::Limit)
        .and_then(|prepared| solve_admissible_limit(study, &prepared, criterion, set));
    // A solver that fails is an outcome of this scenario, recorded, not the study's end.
    let limit = match solved {
        Ok(limit) => limit,
        Err(e) => return Ok(failed_limit(scenario, criterion, key, &e.to_string(), &cpu)),
    };
    let prepared = prepare(study, scenario, &model, Integration::Study)?;
    let run = run_controlled(study, &prepared, &mut LimitReplay(limit.schedule.clone()))?;
    let o = outcome(
        study,
        &model,
        &prepared,
        ControllerKind::Reference,
        criterion,
        &run,
    );
    let kept = limit.rounds.iter().filter(|r| r.accepted).count();
    Ok(LimitResult {
        scenario: scenario.id.clone(),
        criterion,
        key: key.to_string(),
        criterion_value: o.criterion_value,
        metrics: o.metrics,
        seat_ratio: o.seat_ratio,
        travel_m: o.travel_m,
        end_stop_hit: o.end_stop_hit,
        own_criterion_value: limit.criterion,
        own_travel_m: limit.travel_m,
        criterion_at_half_step: limit.criterion_at_half_step,
        status: format!("{kept} of {} rounds kept", limit.rounds.len()),
        cpu_seconds: cpu.elapsed().as_secs_f64(),
    })
}

/// The record of a limit whose solver failed: no values, the error as its status.
fn failed_limit(
    scenario: &Scenario,
    criterion: CriterionKind,
    key: &str,
    error: &str,
    cpu: &cpu_time::ThreadTime,
) -> LimitResult {
    LimitResult {
        scenario: scenario.id.clone(),
        criterion,
        key: key.to_string(),
        criterion_value: f64::NAN,
        metrics: Default::default(),
        seat_ratio: f64::NAN,
        travel_m: f64::NAN,
        end_stop_hit: false,
        own_criterion_value: f64::NAN,
        own_travel_m: f64::NAN,
        criterion_at_half_step: f64::NAN,
        status: format!("failed: {error}"),
        cpu_seconds: cpu.elapsed().as_secs_f64(),
    }
}

/// Whether `kind` runs on `scenario`.
pub fn applies(kind: ControllerKind, scenario: &Scenario) -> bool {
    !(kind.needs_bump() && scenario.bump.is_none())
}
