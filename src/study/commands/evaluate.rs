//! `study evaluate`: every criterion of one seat schedule x (paper eq. 16, 17, 22;
//! docs/design.md#8-criteria); x defaults to the reference seat, or comes from a list or from an
//! optimiser's result.json.

use std::path::PathBuf;

use crate::study::error::{Result, StudyError};
use serde::{Deserialize, Serialize};

use crate::objective::variables::{VariableSet, VariableSettings};
use crate::objective::{
    seat_value_of_signals, CriterionKind, Metrics, Objective, SeatObjective, SeatObjectiveSettings,
};
use crate::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use crate::simulation::road::Road;
use crate::study::inputs::load_vehicle;

/// Options of `study evaluate`.
#[derive(Clone, Debug)]
pub struct EvaluateOptions {
    /// Vehicle file (None: built-in).
    pub vehicle: Option<PathBuf>,
    /// The road.
    pub bump: Road,
    /// The criterion reported as `value`.
    pub criterion: CriterionKind,
    /// The decision-variable set x belongs to.
    pub variables: VariableSet,
    /// x as given on the command line.
    pub x: Option<Vec<f64>>,
    /// A result.json whose field "x" holds x.
    pub x_file: Option<PathBuf>,
    /// Manoeuvre settings.
    pub manoeuvre: ManoeuvreSettings,
}

/// What `study evaluate` prints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvaluateReport {
    /// The chosen criterion's name.
    pub criterion: String,
    /// Its value at x (without penalties).
    pub value: f64,
    /// Every criterion at x.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// SEAT value (ISO 10326-1) of the run: a_w on the seat over a_w on the floor under it, on
    /// the floor motion the run recorded (1 = no isolation; None where the floor did not move).
    pub seat_value: Option<f64>,
    /// Simulation-equivalents spent.
    pub evaluations: f64,
    /// CPU seconds spent.
    pub cpu_seconds: f64,
}

/// Reads x from a result.json's "x" field.
fn read_x_file(path: &PathBuf) -> Result<Vec<f64>> {
    let text = std::fs::read_to_string(path).map_err(StudyError::io("cannot read", path))?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(StudyError::json(path, "not valid JSON"))?;
    let x = json
        .get("x")
        .ok_or_else(|| StudyError::Input(format!("{}: no field 'x'", path.display())))?;
    serde_json::from_value(x.clone())
        .map_err(StudyError::json(path, "field 'x' is not a list of numbers"))
}

/// Evaluates x and returns the report.
pub fn evaluate(opts: &EvaluateOptions) -> Result<EvaluateReport> {
    let model = load_vehicle(opts.vehicle.as_deref())?;
    let manoeuvre = Manoeuvre::new(&model, &opts.bump, &opts.manoeuvre)?;
    let mut variables = VariableSettings::new(opts.variables);
    variables.duration = opts.manoeuvre.duration;
    if let Some(seat) = &model.seat {
        variables.reference_stiffness = seat.reference_stiffness;
        variables.reference_damping = seat.reference_damping;
    }
    let objective = SeatObjective::new(
        &manoeuvre,
        SeatObjectiveSettings::new(opts.criterion, variables),
    )?;
    let x = match (&opts.x, &opts.x_file) {
        (Some(_), Some(_)) => {
            let both = "give either --x or --x-file, not both";
            return Err(StudyError::Input(both.into()));
        }
        (Some(x), None) => x.clone(),
        (None, Some(p)) => read_x_file(p)?,
        (None, None) => objective.start(),
    };
    if x.len() != objective.dimension() {
        return Err(StudyError::Input(format!(
            "x has {} values; variables {} need {} ({}, …)",
            x.len(),
            opts.variables,
            objective.dimension(),
            objective.variable_names()[0]
        )));
    }
    objective
        .variables()
        .check_bounds(&x)
        .map_err(StudyError::Design)?;
    let m = objective.evaluate_metrics(&x)?;
    let cost = objective.cost();
    // The run once more, for the floor's record (not counted in `evaluations`).
    let schedule = objective
        .variables()
        .schedule(&x)
        .map_err(StudyError::Design)?;
    let run = manoeuvre.simulate(&schedule)?;
    let seat_value = seat_value_of_signals(&run.signals, 0).filter(|v| v.is_finite());
    Ok(EvaluateReport {
        criterion: opts.criterion.name().into(),
        value: objective.value(&x)?,
        metrics: m,
        seat_value,
        evaluations: cost.simulation_equivalents,
        cpu_seconds: cost.cpu_seconds,
    })
}
