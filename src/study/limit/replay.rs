//! Back to the truck (DESIGN §12): a schedule optimised on the seat-decoupled model is
//! replayed in the full vehicle, and the multi-fidelity loop re-records the floor motion at
//! the new schedule, corrects the decoupled model there (zeroth order, as
//! [`DecoupledObjective`]: a_full − a_decoupled at the anchor), re-solves, and stops when the
//! full model's criterion stops improving. Every value it keeps is a full simulation's.

use serde::{Deserialize, Serialize};

use crate::control::ocp::scp::{self, criticality, ScpSettings};
use crate::control::ocp::transcription::Transcription;
use crate::objective::{DecoupledObjective, Metrics, Objective, SeatObjective, SignalKind};
use crate::simulation::decoupled_seat::{SeatOutput, FLOOR_COLUMNS};
use crate::simulation::manoeuvre::Manoeuvre;
use crate::simulation::seat::SeatSchedule;
use crate::study::error::{Result, StudyError};

/// One round of the loop: the decoupled prediction at the new schedule and its replay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Round {
    /// Criterion of the full model at the anchor.
    pub anchor: f64,
    /// Criterion the corrected decoupled model predicts at the new schedule.
    pub predicted: f64,
    /// Criterion of the full model at the new schedule.
    pub full: f64,
    /// |predicted − full| / full: the decoupling error at this step.
    pub decoupling_error: f64,
    /// SCP subproblems solved.
    pub scp_iterations: usize,
    /// Whether the full model improved (the schedule was kept).
    pub accepted: bool,
}

/// What the loop returns.
#[derive(Clone, Debug)]
pub struct LoopOutcome {
    /// The best schedule's variables (d3 layout).
    pub x: Vec<f64>,
    /// Its full-model criterion.
    pub full: f64,
    /// The rounds.
    pub rounds: Vec<Round>,
    /// First-order measure of the last accepted SCP point on its corrected model.
    pub criticality: f64,
}

/// The decoupled model's signal kind for the objective's.
pub fn seat_output(objective: &SeatObjective<'_>) -> SeatOutput {
    match objective.settings().signal {
        SignalKind::Absolute => SeatOutput::Absolute,
        SignalKind::Relative => SeatOutput::Relative,
    }
}

/// The corrected decoupled model of `objective` anchored at `x` (one full run there).
pub fn anchored<'o>(objective: &'o SeatObjective<'o>, x: &[f64]) -> Result<DecoupledObjective<'o>> {
    DecoupledObjective::at(objective, x)
        .ok_or_else(|| {
            StudyError::Limit("the vehicle's seat cannot be decoupled (no prismatic slider)".into())
        })?
        .map_err(Into::into)
}

/// Full-model criterion of `objective` at x.
pub fn full_value(objective: &SeatObjective<'_>, x: &[f64]) -> Result<f64> {
    Ok(objective.signal(x)?.criterion(&objective.form()))
}

/// Runs the loop from x0 for at most `rounds` rounds; `tolerance` is the relative full-model
/// decrease below which a round counts as no improvement.
pub fn multi_fidelity(
    objective: &SeatObjective<'_>,
    x0: &[f64],
    settings: &ScpSettings,
    rounds: usize,
    tolerance: f64,
) -> Result<LoopOutcome> {
    let form = objective.form();
    let mut x = x0.to_vec();
    let mut full = full_value(objective, &x)?;
    let mut record = Vec::new();
    let mut chi = f64::NAN;
    for _ in 0..rounds {
        let model = anchored(objective, &x)?;
        let problem = Transcription::new(
            model.seat(),
            seat_output(objective),
            model.correction(),
            objective.variables(),
            (objective.scoring(), form),
        )
        .map_err(StudyError::Limit)?;
        let out = scp::run(&problem, &x, settings).map_err(StudyError::Limit)?;
        let trial = full_value(objective, &out.best.x)?;
        let accepted = trial < full * (1.0 - tolerance);
        record.push(Round {
            anchor: full,
            predicted: out.best.value,
            full: trial,
            decoupling_error: (out.best.value - trial).abs() / trial.abs().max(f64::MIN_POSITIVE),
            scp_iterations: out.iterations,
            accepted,
        });
        chi = criticality(&problem, &out.best, 1e-3, settings).map_err(StudyError::Limit)?;
        if !accepted {
            break;
        }
        x = out.best.x;
        full = trial;
    }
    Ok(LoopOutcome {
        x,
        full,
        rounds: record,
        criticality: chi,
    })
}

/// Every criterion of one full run, the seat's largest relative travel |z − z(0)| (m), the
/// seat acceleration and the cabin-floor acceleration under the seat.
pub struct FullRun {
    /// Criteria of the seat acceleration.
    pub metrics: Metrics,
    /// Largest |z − z(0)|, m.
    pub travel_m: f64,
    /// Seat acceleration a(t), m/s².
    pub signal: Vec<f64>,
    /// Cabin-floor vertical acceleration a_Q,z(t), m/s².
    pub floor: Vec<f64>,
}

/// Simulates `schedule` in the full vehicle.
pub fn full_run(
    objective: &SeatObjective<'_>,
    manoeuvre: &Manoeuvre<'_>,
    schedule: &SeatSchedule,
) -> Result<FullRun> {
    let run = manoeuvre.simulate(schedule)?;
    let s = &run.signals;
    let signal = s.column(crate::simulation::signals::col::SEAT_ACC);
    let model = manoeuvre.model;
    let seat = model
        .seat
        .as_ref()
        .map(|st| &model.coordinates[st.coordinate]);
    let travel_m = seat
        .and_then(|name| s.index(&format!("q_{name}_m")))
        .map_or(0.0, |c| {
            let z = s.column(c);
            z.iter().fold(0.0, |m: f64, v| m.max((v - z[0]).abs()))
        });
    let floor = s
        .index(FLOOR_COLUMNS[2])
        .map_or_else(|| vec![0.0; signal.len()], |c| s.column(c));
    Ok(FullRun {
        metrics: objective.metrics(&signal),
        travel_m,
        signal,
        floor,
    })
}

/// The decoupling error of the model itself at x: the uncorrected decoupled criterion on the
/// floor motion recorded at x against the full model's, |Ω_dec − Ω_full| / Ω_full (the seat's
/// reaction on the cabin is all the decoupled model leaves out, DESIGN §12).
pub fn own_floor_error(objective: &SeatObjective<'_>, x: &[f64]) -> Result<f64> {
    let model = anchored(objective, x)?;
    let zero = vec![0.0; model.correction().len()];
    let problem = Transcription::new(
        model.seat(),
        seat_output(objective),
        &zero,
        objective.variables(),
        (objective.scoring(), objective.form()),
    )
    .map_err(StudyError::Limit)?;
    let decoupled = problem.trajectory(x).map_err(StudyError::Limit)?.value;
    let full = full_value(objective, x)?;
    Ok((decoupled - full).abs() / full.abs().max(f64::MIN_POSITIVE))
}
