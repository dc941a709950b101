//! Back to the truck (docs/design.md#12-multi-fidelity-optimisation): a schedule optimised on the
//! seat-decoupled model is replayed in the full vehicle, and the multi-fidelity loop re-records the
//! floor motion at the new schedule, corrects the decoupled model there (zeroth order, as
//! [`DecoupledObjective`]: a_full − a_decoupled at the anchor), re-solves, and stops when the full
//! model's criterion stops improving. Every value it keeps is a full simulation's.

use serde::{Deserialize, Serialize};

use super::cases::pick;
use crate::control::ocp::controls::Controls;
use crate::control::ocp::scp::{self, criticality, ScpSettings};
use crate::control::ocp::transcription::{Transcription, TravelBound};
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
    /// The full model's largest travel at the new schedule, m (travel-bounded loops).
    #[serde(default)]
    pub travel_m: Option<f64>,
}

/// The travel bound of a loop: no kept schedule's full-model travel exceeds `end_stops`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TravelLimit {
    /// The end stops' free travel, m.
    pub end_stops: f64,
    /// The transcription's bound lies this far inside the end stops, m.
    pub margin: f64,
    /// Penalty weight: a violation of 1 % of the bound costs this many % of the start's
    /// criterion.
    pub penalty_weight: f64,
}

/// How each round of the loop poses its optimal-control problem.
#[derive(Clone, Copy, Debug)]
pub struct Posing {
    /// The decision variables.
    pub controls: Controls,
    /// The travel bound, if any.
    pub travel: Option<TravelLimit>,
}

impl Posing {
    /// Node values, no bound (the schedules and the unconstrained limit).
    pub const NODES: Posing = Posing {
        controls: Controls::Nodes,
        travel: None,
    };
}

/// What the loop returns.
#[derive(Clone, Debug)]
pub struct LoopOutcome {
    /// The best schedule's decision variables (d3 layout: nodes or commands).
    pub x: Vec<f64>,
    /// Its realised node values (d3 layout).
    pub nodes: Vec<f64>,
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

/// Runs the loop from node values x0 for at most `rounds` rounds; `tolerance` is the
/// relative full-model decrease below which a round counts as no improvement.
pub fn multi_fidelity(
    objective: &SeatObjective<'_>,
    x0: &[f64],
    settings: &ScpSettings,
    rounds: usize,
    tolerance: f64,
) -> Result<LoopOutcome> {
    posed_loop(
        objective,
        None,
        x0,
        Posing::NODES,
        (settings, rounds, tolerance),
    )
}

/// The loop for any posing from decision variables x0; a travel-bounded posing needs the
/// manoeuvre (the full model's travel corrects the decoupled one's, and a round is kept only
/// if the full model's travel stays within the end stops).
pub fn posed_loop(
    objective: &SeatObjective<'_>,
    manoeuvre: Option<&Manoeuvre<'_>>,
    x0: &[f64],
    posing: Posing,
    (settings, rounds, tolerance): (&ScpSettings, usize, f64),
) -> Result<LoopOutcome> {
    let form = objective.form();
    let n_d = objective.variables().node_times().len();
    let realise = |x: &[f64]| -> Result<Vec<f64>> {
        match (posing.controls, manoeuvre) {
            (Controls::Nodes, _) => Ok(x.to_vec()),
            (c, Some(m)) => c
                .realise(x, (m.grid.steps, m.grid.step), n_d)
                .map_err(StudyError::Limit),
            (_, None) => Err(StudyError::Limit(
                "lagged controls need the manoeuvre".into(),
            )),
        }
    };
    let full_at = |nodes: &[f64]| -> Result<(f64, Option<Vec<f64>>)> {
        match (posing.travel, manoeuvre) {
            (None, _) => Ok((full_value(objective, nodes)?, None)),
            (Some(_), Some(m)) => {
                let schedule = objective
                    .variables()
                    .schedule(nodes)
                    .map_err(StudyError::Design)?;
                let run = full_run(objective, m, &schedule)?;
                Ok((
                    pick(&run.metrics, objective.settings().criterion),
                    Some(run.travel),
                ))
            }
            (Some(_), None) => Err(StudyError::Limit(
                "a travel bound needs the manoeuvre".into(),
            )),
        }
    };
    let mut x = x0.to_vec();
    let mut nodes = realise(&x)?;
    let (mut full, mut z_full) = full_at(&nodes)?;
    let penalty = posing
        .travel
        .map(|t| t.penalty_weight * full.abs() / (t.end_stops - t.margin));
    let mut record = Vec::new();
    let mut chi = f64::NAN;
    for _ in 0..rounds {
        let model = anchored(objective, &nodes)?;
        let problem = || {
            Transcription::new(
                model.seat(),
                seat_output(objective),
                model.correction(),
                objective.variables(),
                (objective.scoring(), form),
            )?
            .with_controls(posing.controls)
        };
        let plain = problem().map_err(StudyError::Limit)?;
        let dz = match &z_full {
            Some(z) => {
                travel_correction(z, &plain.trajectory(&x).map_err(StudyError::Limit)?.states)
            }
            None => Vec::new(),
        };
        let problem = match (posing.travel, penalty) {
            (Some(t), Some(penalty)) => plain
                .with_travel_bound(TravelBound {
                    max_travel: t.end_stops - t.margin,
                    correction: &dz,
                    penalty,
                })
                .map_err(StudyError::Limit)?,
            _ => plain,
        };
        let out = scp::run(&problem, &x, settings).map_err(StudyError::Limit)?;
        let trial_nodes = realise(&out.best.x)?;
        let (trial, trial_z) = full_at(&trial_nodes)?;
        let trial_travel = trial_z.as_ref().map(|z| largest(z));
        let inside = match (posing.travel, trial_travel) {
            (Some(t), Some(v)) => v <= t.end_stops,
            _ => true,
        };
        let accepted = inside && trial < full * (1.0 - tolerance);
        record.push(Round {
            anchor: full,
            predicted: out.best.criterion,
            full: trial,
            decoupling_error: (out.best.criterion - trial).abs()
                / trial.abs().max(f64::MIN_POSITIVE),
            scp_iterations: out.iterations,
            accepted,
            travel_m: trial_travel,
        });
        // NaN where Clarabel cannot solve the small-ball model (reported as such).
        chi = criticality(&problem, &out.best, 1e-3, settings).unwrap_or(f64::NAN);
        if !accepted {
            break;
        }
        (x, nodes, full, z_full) = (out.best.x, trial_nodes, trial, trial_z);
    }
    Ok(LoopOutcome {
        x,
        nodes,
        full,
        rounds: record,
        criticality: chi,
    })
}

/// The largest |v| of a series.
fn largest(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// δz_k = (z_full,k − z_full,0) − (z_dec,k − z_dec,0): the full model's travel less the
/// decoupled model's at the same schedule (the travel's zeroth-order correction).
fn travel_correction(z_full: &[f64], decoupled: &[[f64; 2]]) -> Vec<f64> {
    let d0 = decoupled[0][0];
    z_full
        .iter()
        .zip(decoupled)
        .map(|(zf, s)| zf - (s[0] - d0))
        .collect()
}

/// Every criterion of one full run, the seat's largest relative travel |z − z(0)| (m), the
/// seat acceleration and the cabin-floor acceleration under the seat.
pub struct FullRun {
    /// Criteria of the seat acceleration.
    pub metrics: Metrics,
    /// Largest |z − z(0)|, m.
    pub travel_m: f64,
    /// The seat's travel z(t) − z(0) at every sample, m.
    pub travel: Vec<f64>,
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
    let travel: Vec<f64> = seat
        .and_then(|name| s.index(&format!("q_{name}_m")))
        .map_or_else(
            || vec![0.0; signal.len()],
            |c| {
                let z = s.column(c);
                z.iter().map(|v| v - z[0]).collect()
            },
        );
    let travel_m = largest(&travel);
    let floor = s
        .index(FLOOR_COLUMNS[2])
        .map_or_else(|| vec![0.0; signal.len()], |c| s.column(c));
    Ok(FullRun {
        metrics: objective.metrics(&signal),
        travel_m,
        travel,
        signal,
        floor,
    })
}

/// The decoupling error of the model itself at x: the uncorrected decoupled criterion on the floor
/// motion recorded at x against the full model's, |Ω_dec − Ω_full| / Ω_full (the seat's reaction on
/// the cabin is all the decoupled model leaves out, docs/design.md#12-multi-fidelity-optimisation).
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
