//! `study optimise`: one optimiser on one case (docs/design.md#9-optimisers to #10-outputs),
//! writing result.json and history.csv (best criterion and best Ω_ref against cost).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::objective::variables::VariableSet;
use crate::objective::CriterionKind;
use crate::optimise::{Observer, OptimiserKind};
use crate::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use crate::simulation::road::Road;
use crate::study::case::{case_settings, run_case, CaseRun};
use crate::study::error::Result;
use crate::study::inputs::load_vehicle;
use crate::study::io::{write_json_atomic, write_text_atomic};

/// Options of `study optimise`.
#[derive(Clone, Debug)]
pub struct OptimiseOptions {
    /// Vehicle file.
    pub vehicle: Option<PathBuf>,
    /// The road.
    pub bump: Road,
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
    let manoeuvre = Manoeuvre::new(&model, &opts.bump, &opts.manoeuvre)?;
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
    let mut text =
        String::from("simulation_equivalents,cpu_seconds,best_criterion,best_omega_ref\n");
    for (k, h) in run.record.history.iter().enumerate() {
        let r = run.omega_ref_trajectory.get(k).copied().unwrap_or(f64::NAN);
        text += &format!(
            "{},{},{},{}\n",
            h.simulation_equivalents, h.cpu_seconds, h.best_criterion, r
        );
    }
    write_text_atomic(path, &text)
}
