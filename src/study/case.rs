//! One case of a study (docs/design.md#10-outputs): the seat objective's settings for a criterion
//! and a variable set on a vehicle, and one optimisation run of it with its Ω_ref trajectory (paper
//! eq. 22) and the seat accelerations before and after.

use super::error::Result;
use super::starts::{StartPoint, StartedAt};
use super::tracking::OmegaRefTracker;
use crate::model::Model;
use crate::objective::variables::{VariableSet, VariableSettings};
use crate::objective::{CriterionKind, Metrics, Objective, SeatObjective, SeatObjectiveSettings};
use crate::optimise::{Budget, Executor, Observer, Optimiser, OptimiserKind, RunRecord};
use crate::simulation::manoeuvre::Manoeuvre;

/// The objective settings for a case, with the vehicle's reference seat.
pub fn case_settings(
    model: &Model,
    criterion: CriterionKind,
    set: VariableSet,
    duration: f64,
) -> SeatObjectiveSettings {
    let mut variables = VariableSettings::new(set);
    variables.duration = duration;
    if let Some(seat) = &model.seat {
        variables.reference_stiffness = seat.reference_stiffness;
        variables.reference_damping = seat.reference_damping;
    }
    SeatObjectiveSettings::new(criterion, variables)
}

/// One optimisation run with its Ω_ref trajectory and the seat accelerations before/after.
pub struct CaseRun {
    /// The optimiser's record.
    pub record: RunRecord,
    /// Ω_ref at the best point after each history point.
    pub omega_ref_trajectory: Vec<f64>,
    /// Variable names.
    pub names: Vec<String>,
    /// Seat acceleration at the start point.
    pub signal_before: Vec<f64>,
    /// Seat acceleration at the best point.
    pub signal_after: Vec<f64>,
    /// Every criterion at the start point.
    pub metrics_before: Metrics,
    /// Every criterion at the best point.
    pub metrics_after: Metrics,
}

/// Runs `kind` on the case from the reference design; `interrupt` stops it early
/// (Termination::Interrupted).
pub fn run_case(
    manoeuvre: &Manoeuvre<'_>,
    settings: SeatObjectiveSettings,
    kind: OptimiserKind,
    budget: f64,
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    observers: &mut [&mut dyn Observer],
) -> Result<CaseRun> {
    let from = StartPoint::Reference;
    run_case_from(
        manoeuvre,
        settings,
        (kind.build().as_ref(), &from),
        budget,
        interrupt,
        observers,
    )
}

/// Runs `method` on the case from `start`
/// (docs/design.md#11-certified-optima-and-the-benchmark-protocol, instances).
pub fn run_case_from(
    manoeuvre: &Manoeuvre<'_>,
    settings: SeatObjectiveSettings,
    (method, start): (&dyn Optimiser, &StartPoint),
    budget: f64,
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    observers: &mut [&mut dyn Observer],
) -> Result<CaseRun> {
    let seat = SeatObjective::new(manoeuvre, settings)?;
    let objective = StartedAt::new(&seat, start.point(&seat))?;
    let mut tracker = OmegaRefTracker::new(&objective);
    let mut exec = Executor::new(Budget::simulations(budget));
    if let Some(flag) = interrupt {
        exec = exec.with_interrupt(flag);
    }
    let mut all: Vec<&mut dyn Observer> = vec![&mut tracker];
    all.extend(observers.iter_mut().map(|o| &mut **o as &mut dyn Observer));
    let record = exec.run(method, &objective, &mut all)?;
    drop(all);
    let signal_before = objective.signal(&objective.start())?.values;
    let signal_after = objective.signal(&record.x_best)?.values;
    Ok(CaseRun {
        omega_ref_trajectory: tracker.into_trajectory(),
        names: objective.variable_names(),
        metrics_before: seat.metrics(&signal_before),
        metrics_after: seat.metrics(&signal_after),
        record,
        signal_before,
        signal_after,
    })
}
