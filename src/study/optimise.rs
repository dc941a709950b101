//! `study optimise`: one optimiser on one case (issue 5, item 7), writing result.json and
//! history.csv; and the optimiser choice shared with the studies.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::inputs::{load_vehicle, BumpArg};
use super::io::{write_json_atomic, write_text_atomic};
use super::tracking::TrackedObjective;
use crate::model::Model;
use crate::objective::variables::{VariableSet, VariableSettings};
use crate::objective::{CriterionKind, Metrics, Objective, SeatObjective, SeatObjectiveSettings};
use crate::optimise::{
    Budget, Executor, HookeJeeves, Lbfgs, MultiFidelity, NelderMead, Observer, Optimiser,
    RunRecord, Scp,
};
use crate::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};

/// The optimisers of the project, by command-line name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OptimiserKind {
    /// Hooke–Jeeves pattern search (the paper's).
    HookeJeeves,
    /// Nelder–Mead simplex (argmin).
    NelderMead,
    /// L-BFGS with box constraints by reparametrisation (argmin).
    Lbfgs,
    /// Sequential convex programming with Clarabel.
    Scp,
    /// Multi-fidelity trust region on the seat-decoupled model (DESIGN §12).
    MultiFidelity,
}

impl OptimiserKind {
    /// All, in table order.
    pub const ALL: [OptimiserKind; 5] = [
        Self::HookeJeeves,
        Self::NelderMead,
        Self::Lbfgs,
        Self::Scp,
        Self::MultiFidelity,
    ];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::HookeJeeves => "hooke-jeeves",
            Self::NelderMead => "nelder-mead",
            Self::Lbfgs => "lbfgs",
            Self::Scp => "scp",
            Self::MultiFidelity => "multi-fidelity",
        }
    }

    /// The method with its documented default settings.
    pub fn build(self) -> Box<dyn Optimiser> {
        match self {
            Self::HookeJeeves => Box::new(HookeJeeves::default()),
            Self::NelderMead => Box::new(NelderMead::default()),
            Self::Lbfgs => Box::new(Lbfgs::default()),
            Self::Scp => Box::new(Scp::default()),
            Self::MultiFidelity => Box::new(MultiFidelity::default()),
        }
    }
}

impl FromStr for OptimiserKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown optimiser '{s}' (expected hooke-jeeves, nelder-mead, lbfgs, scp or multi-fidelity)"
                )
            })
    }
}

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

/// Runs `kind` on the case; `interrupt` stops it early (Termination::Interrupted).
pub fn run_case(
    manoeuvre: &Manoeuvre<'_>,
    settings: SeatObjectiveSettings,
    kind: OptimiserKind,
    budget: f64,
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    observers: &mut [&mut dyn Observer],
) -> Result<CaseRun> {
    let objective = SeatObjective::new(manoeuvre, settings)?;
    let tracked = TrackedObjective::new(&objective);
    let mut exec = Executor::new(Budget::simulations(budget));
    if let Some(flag) = interrupt {
        exec = exec.with_interrupt(flag);
    }
    let method = kind.build();
    let record = exec.run(method.as_ref(), &tracked, observers)?;
    let signal_before = objective.signal(&objective.start())?;
    let signal_after = objective.signal(&record.x_best)?;
    Ok(CaseRun {
        omega_ref_trajectory: tracked.omega_ref_trajectory(),
        names: objective.variable_names(),
        metrics_before: objective.metrics(&signal_before),
        metrics_after: objective.metrics(&signal_after),
        record,
        signal_before,
        signal_after,
    })
}

/// Options of `study optimise`.
#[derive(Clone, Debug)]
pub struct OptimiseOptions {
    /// Vehicle file.
    pub vehicle: Option<PathBuf>,
    /// The road.
    pub bump: BumpArg,
    /// Minimised criterion.
    pub criterion: CriterionKind,
    /// Variable set.
    pub variables: VariableSet,
    /// Method.
    pub optimiser: OptimiserKind,
    /// Budget, simulation-equivalents.
    pub budget: f64,
    /// Manoeuvre settings.
    pub manoeuvre: ManoeuvreSettings,
    /// Output folder.
    pub out: PathBuf,
}

/// result.json of `study optimise`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OptimiseResult {
    /// Program version.
    pub version: String,
    /// Optimiser name.
    pub optimiser: String,
    /// Criterion name.
    pub criterion: String,
    /// Variable set.
    pub variables: VariableSet,
    /// Road.
    pub bump: String,
    /// Variable names.
    pub names: Vec<String>,
    /// Best feasible x.
    pub x: Vec<f64>,
    /// Its unpenalised criterion.
    pub criterion_value: f64,
    /// Ω_ref of the reference seat.
    pub omega_ref_before: f64,
    /// Ω_ref at x.
    pub omega_ref_after: f64,
    /// Δ, %.
    pub delta_percent: f64,
    /// Simulation-equivalents spent.
    pub evaluations: f64,
    /// CPU seconds spent.
    pub cpu_seconds: f64,
    /// Why it stopped.
    pub termination: String,
}

/// Runs one optimisation and writes its files.
pub fn optimise(
    opts: &OptimiseOptions,
    observers: &mut [&mut dyn Observer],
) -> Result<OptimiseResult> {
    let model = load_vehicle(opts.vehicle.as_deref())?;
    let manoeuvre = Manoeuvre::new(&model, &opts.bump.road()?, &opts.manoeuvre)?;
    let settings = case_settings(
        &model,
        opts.criterion,
        opts.variables,
        opts.manoeuvre.duration,
    );
    let run = run_case(
        &manoeuvre,
        settings,
        opts.optimiser,
        opts.budget,
        None,
        observers,
    )?;
    let r = &run.record;
    let result = OptimiseResult {
        version: env!("CARGO_PKG_VERSION").into(),
        optimiser: r.optimiser.clone(),
        criterion: opts.criterion.name().into(),
        variables: opts.variables,
        bump: opts.bump.name(),
        names: run.names.clone(),
        x: r.x_best.clone(),
        criterion_value: r.criterion_best,
        omega_ref_before: r.omega_ref_before,
        omega_ref_after: r.omega_ref_after,
        delta_percent: r.delta_percent,
        evaluations: r.evaluations,
        cpu_seconds: r.cpu_seconds,
        termination: r.termination.to_string(),
    };
    write_json_atomic(&opts.out.join("result.json"), &result)?;
    write_history(&opts.out.join("history.csv"), &run)?;
    Ok(result)
}

/// history.csv: one row per objective call.
fn write_history(path: &Path, run: &CaseRun) -> Result<()> {
    let mut text = Vec::new();
    writeln!(
        text,
        "simulation_equivalents,cpu_seconds,best_criterion,best_omega_ref"
    )?;
    for (k, h) in run.record.history.iter().enumerate() {
        let r = run.omega_ref_trajectory.get(k).copied().unwrap_or(f64::NAN);
        writeln!(
            text,
            "{},{},{},{}",
            h.simulation_equivalents, h.cpu_seconds, h.best_criterion, r
        )?;
    }
    write_text_atomic(path, &String::from_utf8(text).context("history text")?)
}
