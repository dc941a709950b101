//! The records of `study certify` (docs/design.md#11-certified-optima-and-the-benchmark-protocol):
//! one best-known optimum per case with its certificate and the runs behind it, and
//! `best-known.json` with the nesting check f*(d3) ≤ min(f*(d1), f*(d2), f(best constant seat)) per
//! bump × criterion.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::super::definition::Case;
use crate::objective::variables::VariableSet;
use crate::optimise::certificate::Certificate;
use crate::optimise::{OptimiserKind, RunRecord};
use crate::study::error::StudyError;

/// One run of the certification: its start, optimiser and result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartResult {
    /// Start label ("reference", "lhs-1", "d1-optimum", "constant-seat", …).
    pub start: String,
    /// Optimiser.
    pub optimiser: String,
    /// Criterion at the start point.
    pub start_value: f64,
    /// Best criterion the run reached.
    pub best: f64,
    /// Simulation-equivalents spent.
    pub evaluations: f64,
    /// CPU seconds spent.
    pub cpu_seconds: f64,
    /// Why it stopped.
    pub termination: String,
}

impl StartResult {
    /// The summary of `record`, run by `kind` from start `label`.
    pub fn of(label: &str, kind: OptimiserKind, record: &RunRecord) -> Self {
        StartResult {
            start: label.to_string(),
            optimiser: kind.name().to_string(),
            start_value: record.criterion_start,
            best: record.criterion_best,
            evaluations: record.evaluations,
            cpu_seconds: record.cpu_seconds,
            termination: record.termination.to_string(),
        }
    }
}

/// The best-known optimum of one case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestKnown {
    /// Case id, e.g. "smooth-omega1-d3".
    pub case: String,
    /// Road name.
    pub bump: String,
    /// Criterion name.
    pub criterion: String,
    /// Variable set.
    pub variables: VariableSet,
    /// Variable names.
    pub names: Vec<String>,
    /// f*: the unpenalised criterion at x*.
    pub f_star: f64,
    /// x*: the best-known feasible point.
    pub x_star: Vec<f64>,
    /// Ω_ref at x*.
    pub omega_ref: f64,
    /// Ω_ref of the reference seat.
    pub omega_ref_reference: f64,
    /// Δ = (Ω_ref(reference) − Ω_ref(x*)) / Ω_ref(reference) · 100 %.
    pub delta_percent: f64,
    /// The certificate of x*.
    pub certificate: Certificate,
    /// The optimiser whose run gave the point that was polished into x*.
    pub found_by: String,
    /// The start of that run.
    pub start: String,
    /// Every run of the certification.
    pub runs: Vec<StartResult>,
    /// The command that certified it.
    pub command: String,
    /// The commit it ran.
    pub commit: String,
    /// Wall seconds of the case.
    pub wall_seconds: f64,
    /// Inputs key (a rerun reuses the case only when it matches).
    pub key: String,
}

impl BestKnown {
    /// The record of `case` at (x*, certificate); command, commit, time and key are filled
    /// in by the caller.
    pub fn new(
        case: &Case,
        names: Vec<String>,
        (x_star, certificate): (Vec<f64>, Certificate),
        (omega_ref, omega_ref_reference): (f64, f64),
        found: &StartResult,
        runs: Vec<StartResult>,
    ) -> Self {
        let delta_percent = if omega_ref_reference == 0.0 {
            0.0
        } else {
            (omega_ref_reference - omega_ref) / omega_ref_reference * 100.0
        };
        BestKnown {
            case: case.id(),
            bump: case.bump.name(),
            criterion: case.criterion.name().to_string(),
            variables: case.variables,
            names,
            f_star: certificate.f,
            x_star,
            omega_ref,
            omega_ref_reference,
            delta_percent,
            certificate,
            found_by: found.optimiser.clone(),
            start: found.start.clone(),
            runs,
            command: String::new(),
            commit: String::new(),
            wall_seconds: 0.0,
            key: String::new(),
        }
    }

    /// The best constant seat's criterion among this case's starts (d3 only).
    pub fn constant_seat(&self) -> Option<f64> {
        self.runs
            .iter()
            .filter(|r| r.start == "constant-seat")
            .map(|r| r.start_value)
            .reduce(f64::min)
    }
}

/// The nesting check of one bump × criterion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Nesting {
    /// Road name.
    pub bump: String,
    /// Criterion name.
    pub criterion: String,
    /// f*(d3).
    pub d3: f64,
    /// min(f*(d1), f*(d2), best constant seat).
    pub bound: f64,
    /// Whether f*(d3) ≤ the bound.
    pub holds: bool,
}

/// `best-known.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestKnownFile {
    /// Program version.
    pub version: String,
    /// The command that assembled it.
    pub command: String,
    /// The commit.
    pub commit: String,
    /// Wall seconds of all cases together.
    pub wall_seconds: f64,
    /// Whether every certificate passed.
    pub all_passed: bool,
    /// The nesting checks.
    pub nesting: Vec<Nesting>,
    /// The cases, in study order.
    pub cases: Vec<BestKnown>,
}

impl BestKnownFile {
    /// Reads a best-known file; errors name the path (unreadable, or not a best-known file).
    pub fn read(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(StudyError::io("cannot read", path))?;
        serde_json::from_str(&text).map_err(StudyError::json(path, "not a best-known file"))
    }

    /// The record of case `id`.
    pub fn case(&self, id: &str) -> Option<&BestKnown> {
        self.cases.iter().find(|c| c.case == id)
    }
}

/// `best-known.json` from the case records (in study order).
pub fn assemble(cases: Vec<BestKnown>, command: &str, commit: &str) -> BestKnownFile {
    let mut nesting = Vec::new();
    for d3 in cases.iter().filter(|c| c.variables == VariableSet::D3) {
        let same = |c: &&BestKnown| c.bump == d3.bump && c.criterion == d3.criterion;
        let bound = cases
            .iter()
            .filter(same)
            .filter(|c| c.variables != VariableSet::D3)
            .map(|c| c.f_star)
            .chain(d3.constant_seat())
            .fold(f64::INFINITY, f64::min);
        nesting.push(Nesting {
            bump: d3.bump.clone(),
            criterion: d3.criterion.clone(),
            d3: d3.f_star,
            bound,
            holds: d3.f_star <= bound,
        });
    }
    BestKnownFile {
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: command.to_string(),
        commit: commit.to_string(),
        wall_seconds: cases.iter().map(|c| c.wall_seconds).sum(),
        all_passed: cases.iter().all(|c| c.certificate.passed),
        nesting,
        cases,
    }
}
