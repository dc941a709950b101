//! The one file that knows the seatopt library's API (docs/design.md#14-python-and-cluster-runs):
//! it builds the vehicle, the manoeuvre and the seat objective of a case exactly as `study
//! evaluate` does, runs a constant-seat simulation as `study simulate` does, and words errors as
//! the CLI prints them. The Python classes in `case.rs` and `lib.rs` see only what this file
//! exposes, so a change of the library's API is absorbed here.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use seatopt::model::Model;
use seatopt::objective::variables::VariableSet;
use seatopt::objective::{CriterionKind, Metrics, Objective, Scoring, SeatObjective};
use seatopt::optimise::gradient::criterion_gradient;
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::Road;
use seatopt::simulation::seat::SeatSchedule;
use seatopt::simulation::signals::col;
use seatopt::study::case::case_settings;
use seatopt::study::commands::compare::load_definition;
use seatopt::study::inputs::load_vehicle;
use seatopt::study::starts::StartPoint;
use self_cell::self_cell;

/// The error and its causes joined by ": ", as the `study` binary prints them after "error: "
/// (a cause that the text already ends with is not repeated).
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if !text.ends_with(&s) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&s);
        }
    }
    text
}

/// Parses a road name as the CLI's `--bump` does.
pub fn parse_bump(bump: &str) -> Result<Road> {
    bump.parse::<Road>().map_err(anyhow::Error::msg)
}

/// Manoeuvre settings: the CLI's defaults where a value is not given.
pub fn manoeuvre_settings(step: Option<f64>, duration: Option<f64>) -> ManoeuvreSettings {
    let defaults = ManoeuvreSettings::default();
    ManoeuvreSettings {
        step: step.unwrap_or(defaults.step),
        duration: duration.unwrap_or(defaults.duration),
        ..defaults
    }
}

/// One constant-seat simulation: the signal columns (names as in signals.csv) and the criteria.
pub struct Simulation {
    /// Column names with units, as in signals.csv.
    pub names: Vec<String>,
    /// One vector per column.
    pub columns: Vec<Vec<f64>>,
    /// The criteria of the seat acceleration, by name (as in summary.json's "criteria").
    pub criteria: Vec<(String, f64)>,
    /// CPU seconds of the simulation.
    pub cpu_seconds: f64,
}

/// Runs `study simulate`'s simulation without writing files.
pub fn simulate(
    vehicle: Option<PathBuf>,
    bump: &str,
    damping: Option<f64>,
    stiffness: Option<f64>,
    settings: &ManoeuvreSettings,
) -> Result<Simulation> {
    let bump = parse_bump(bump)?;
    let model = load_vehicle(vehicle.as_deref())?;
    let seat = model
        .seat
        .as_ref()
        .context("the vehicle has no [seat] section")?;
    let c = stiffness.unwrap_or(seat.reference_stiffness);
    let d = damping.unwrap_or(seat.reference_damping);
    for (name, v) in [("stiffness", c), ("damping", d)] {
        anyhow::ensure!(
            v.is_finite() && v >= 0.0,
            "{name} = {v}: must be a finite value ≥ 0"
        );
    }
    let manoeuvre = Manoeuvre::new(&model, &bump, settings)?;
    let run = manoeuvre.simulate(&SeatSchedule::constant(c, d))?;
    let signals = &run.signals;
    let columns: Vec<Vec<f64>> = (0..signals.names.len())
        .map(|k| signals.column(k))
        .collect();
    let metrics = Scoring::paper(&manoeuvre.grid).metrics(&columns[col::SEAT_ACC]);
    Ok(Simulation {
        names: signals.names.clone(),
        columns,
        criteria: metrics_pairs(&metrics)?,
        cpu_seconds: run.cpu_seconds,
    })
}

/// The criteria as (name, value) pairs, named as in the JSON files.
pub fn metrics_pairs(m: &Metrics) -> Result<Vec<(String, f64)>> {
    let value = serde_json::to_value(m).context("serialising the criteria")?;
    let map = value
        .as_object()
        .context("criteria are not a JSON object")?;
    Ok(map
        .iter()
        .filter_map(|(k, v)| v.as_f64().map(|f| (k.clone(), f)))
        .collect())
}

self_cell!(
    /// A vehicle with its prepared manoeuvre (the manoeuvre borrows the vehicle).
    struct PreparedManoeuvre {
        owner: Model,
        #[covariant]
        dependent: Manoeuvre,
    }
);

self_cell!(
    /// A prepared manoeuvre with the seat objective of one case (which borrows it).
    struct PreparedCase {
        owner: PreparedManoeuvre,
        #[covariant]
        dependent: SeatObjective,
    }
);

/// What a case was built from.
#[derive(Clone, Debug)]
pub struct CaseSpec {
    /// Road name as given.
    pub bump: String,
    /// Criterion name.
    pub criterion: CriterionKind,
    /// Variable set.
    pub variables: VariableSet,
}

/// One case of the study (road, criterion, variable set) as an owned objective.
pub struct SeatCase {
    id: String,
    spec: CaseSpec,
    prepared: PreparedCase,
}

/// A one-shot view of the objective's work spent so far.
#[derive(Clone, Copy, Debug)]
pub struct Spent {
    /// Simulation-equivalents.
    pub simulation_equivalents: f64,
    /// CPU seconds of every thread the objective used.
    pub cpu_seconds: f64,
}

impl SeatCase {
    /// Builds the case as `study evaluate` does (simulates the reference seat once).
    pub fn new(
        vehicle: Option<PathBuf>,
        bump: &str,
        criterion: &str,
        variables: &str,
        settings: &ManoeuvreSettings,
    ) -> Result<Self> {
        let road = parse_bump(bump)?;
        let criterion: CriterionKind = criterion.parse().map_err(anyhow::Error::msg)?;
        let set: VariableSet = variables.parse().map_err(anyhow::Error::msg)?;
        let model = load_vehicle(vehicle.as_deref())?;
        let manoeuvre = PreparedManoeuvre::try_new(model, |m| Manoeuvre::new(m, &road, settings))?;
        let duration = settings.duration;
        let prepared = PreparedCase::try_new(manoeuvre, |pm| -> Result<_> {
            let model = pm.borrow_owner();
            let objective_settings = case_settings(model, criterion, set, duration);
            Ok(SeatObjective::new(
                pm.borrow_dependent(),
                objective_settings,
            )?)
        })?;
        Ok(Self {
            id: format!("{}-{}-{set}", road.short_name(), criterion.name()),
            spec: CaseSpec {
                bump: road.name(),
                criterion,
                variables: set,
            },
            prepared,
        })
    }

    fn objective(&self) -> &SeatObjective<'_> {
        self.prepared.borrow_dependent()
    }

    /// What the case was built from.
    pub fn spec(&self) -> &CaseSpec {
        &self.spec
    }

    /// The study's case id, e.g. "sharp-omega2-d3".
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Start `k` of a study with `starts` starts per case
    /// (docs/design.md#11-certified-optima-and-the-benchmark-protocol), as `compare-optimisers`
    /// starts its runs: 0 the reference seat, k ≥ 1 point k of the case's seeded Latin hypercube of
    /// `starts − 1` points.
    pub fn start_point(&self, k: usize, starts: usize) -> Vec<f64> {
        StartPoint::of(&self.id, k, starts).point(self.objective())
    }

    /// Number of variables.
    pub fn dimension(&self) -> usize {
        self.objective().dimension()
    }

    /// Lower and upper bounds.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let o = self.objective();
        (o.lower_bounds().to_vec(), o.upper_bounds().to_vec())
    }

    /// The reference seat's x.
    pub fn start(&self) -> Vec<f64> {
        self.objective().start()
    }

    /// Variable names.
    pub fn names(&self) -> Vec<String> {
        self.objective().variable_names()
    }

    /// Sample times of the signal, s.
    pub fn times(&self) -> Vec<f64> {
        let grid = &self.prepared.borrow_owner().borrow_dependent().grid;
        (0..=grid.steps).map(|k| grid.time(k)).collect()
    }

    /// The length check of `study evaluate`, with its message.
    pub fn check_length(&self, x: &[f64]) -> Result<()> {
        let o = self.objective();
        if x.len() != o.dimension() {
            bail!(
                "x has {} values; variables {} need {} ({}, …)",
                x.len(),
                self.spec.variables,
                o.dimension(),
                o.variable_names()[0]
            );
        }
        Ok(())
    }

    /// The length and bounds checks of `study evaluate`, with their messages.
    pub fn check_feasible(&self, x: &[f64]) -> Result<()> {
        self.check_length(x)?;
        self.objective()
            .variables()
            .check_bounds(x)
            .map_err(anyhow::Error::msg)
    }

    /// Unpenalised criterion at a feasible x.
    pub fn value(&self, x: &[f64]) -> Result<f64> {
        self.check_feasible(x)?;
        Ok(self.objective().value(x)?)
    }

    /// Criterion at the projection of x onto the box plus the exterior penalty (eq. 15).
    pub fn penalised_value(&self, x: &[f64]) -> Result<f64> {
        self.check_length(x)?;
        if let Some((k, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            bail!(
                "x value {} ({}) is {v}, not a finite number",
                k + 1,
                self.names()[k]
            );
        }
        Ok(self.objective().penalised_value(x)?)
    }

    /// The sampled seat acceleration at a feasible x.
    pub fn signal(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.check_feasible(x)?;
        Ok(self.objective().signal(x)?.values)
    }

    /// ∂a/∂x at a feasible x: (samples, variables, column-major values).
    pub fn jacobian(&self, x: &[f64]) -> Result<(usize, usize, Vec<f64>)> {
        self.check_feasible(x)?;
        let lin = self.objective().linearise(x)?;
        let j = lin.jacobian;
        Ok((j.nrows(), j.ncols(), j.as_slice().to_vec()))
    }

    /// ∇_x of the criterion by the chain rule Jᵀ ∇_a Ω (extrema frozen), at a feasible x.
    pub fn gradient(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.check_feasible(x)?;
        let o = self.objective();
        let lin = o.linearise(x)?;
        Ok(criterion_gradient(&o.form(), &lin))
    }

    /// Ω_ref at a feasible x.
    pub fn omega_ref(&self, x: &[f64]) -> Result<f64> {
        self.check_feasible(x)?;
        Ok(self.objective().omega_ref(x)?)
    }

    /// Every criterion at a feasible x.
    pub fn metrics(&self, x: &[f64]) -> Result<Vec<(String, f64)>> {
        self.check_feasible(x)?;
        metrics_pairs(&self.objective().evaluate_metrics(x)?)
    }

    /// Work spent so far (the reference run at construction is not counted).
    pub fn cost(&self) -> Spent {
        let c = self.objective().cost();
        Spent {
            simulation_equivalents: c.simulation_equivalents,
            cpu_seconds: c.cpu_seconds,
        }
    }
}

/// Parses `text` as the run record of a run file (`RunRecord`), naming the first mismatch.
pub fn check_run_record(text: &str) -> Result<()> {
    let _: seatopt::optimise::RunRecord = serde_json::from_str(text).context("not a run record")?;
    Ok(())
}

/// The study definition (the built-in paper study when `path` is None) as JSON.
pub fn study_definition(path: Option<PathBuf>) -> Result<String> {
    let def = load_definition(path.as_deref())?;
    serde_json::to_string(&def).context("serialising the study definition")
}

/// The key that the study's run files carry at `budget` (None: the study's budget).
pub fn run_key(path: Option<PathBuf>, budget: Option<f64>, quick: bool) -> Result<String> {
    let def = load_definition(path.as_deref())?.for_quick(quick);
    Ok(seatopt::study::runner::inputs_key(
        &def,
        budget.unwrap_or(def.budget),
    ))
}

/// Parses `text` as a run file (`RunFile`) of `compare-optimisers`, the optimiser's name
/// aside (the study layer's type lists only the Rust methods), naming the first mismatch.
pub fn check_run_file(text: &str) -> Result<()> {
    let mut value: serde_json::Value = serde_json::from_str(text).context("not JSON")?;
    let spec = value
        .get_mut("spec")
        .and_then(|s| s.as_object_mut())
        .context("not a run file: no object 'spec'")?;
    spec.insert("optimiser".into(), "hooke-jeeves".into());
    let _: seatopt::study::runner::RunFile =
        serde_json::from_value(value).context("not a run file")?;
    Ok(())
}

/// A learned policy's evaluation on one bump case, as `study control` runs it: per controller
/// (name, criterion value, largest seat travel m, step CPU p99 µs).
pub fn evaluate_policy(
    policy: PathBuf,
    bump: &str,
    criterion: &str,
    speed_kmh: f64,
    (with_mpc, quick): (bool, bool),
    folder: PathBuf,
) -> Result<Vec<(String, f64, f64, f64)>> {
    use seatopt::study::policy::evaluate::{evaluate_policy, PolicyCase};
    use seatopt::study::robustness::definition::Bump;
    let bump = match bump {
        "smooth" => Bump::Smooth,
        "sharp" => Bump::Sharp,
        other => bail!("bump '{other}': expected smooth or sharp"),
    };
    let criterion: CriterionKind = criterion.parse().map_err(anyhow::Error::msg)?;
    let run = evaluate_policy(&PolicyCase {
        policy: policy.clone(),
        bump,
        criterion,
        speed_kmh,
        with_mpc,
        quick,
        folder,
    })
    .with_context(|| format!("evaluating the policy {}", policy.display()))?;
    Ok(run
        .outcomes
        .iter()
        .map(|o| {
            (
                o.controller.name().to_string(),
                o.criterion_value,
                o.travel_m,
                o.step.p99_us,
            )
        })
        .collect())
}
