//! What a run is given and what it returns (docs/design.md#9-optimisers): the budget, the
//! termination reason, the history of the best feasible criterion against cost, and the run record.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::OptimiseError;

/// Limits on the cost of one run; `None` means unlimited.
///
/// The executor refuses a new objective call once a limit is reached, so a run stops at the
/// limit or just past it (by at most the cost of the call that crossed it). The first
/// evaluation of a run (at the start point) is never refused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Most simulation-equivalents the run may spend (one full simulation = 1).
    pub max_simulation_equivalents: Option<f64>,
    /// Most CPU seconds the run may spend (objective work plus the optimiser's own).
    pub max_cpu_seconds: Option<f64>,
}

impl Budget {
    /// No limit at all: the run ends only when its method stops.
    pub fn unlimited() -> Self {
        Budget::default()
    }

    /// A limit of `n` simulation-equivalents and no CPU limit.
    pub fn simulations(n: f64) -> Self {
        Budget {
            max_simulation_equivalents: Some(n),
            max_cpu_seconds: None,
        }
    }

    /// Checks that every given limit is finite and > 0.
    pub fn validate(&self) -> Result<(), OptimiseError> {
        let fields = [
            (
                "max_simulation_equivalents",
                self.max_simulation_equivalents,
            ),
            ("max_cpu_seconds", self.max_cpu_seconds),
        ];
        for (field, value) in fields {
            if let Some(v) = value {
                if !(v.is_finite() && v > 0.0) {
                    return Err(OptimiseError::InvalidBudget { field, value: v });
                }
            }
        }
        Ok(())
    }

    /// The limit reached by a run that has spent `simulations` and `cpu_seconds`, if any.
    pub fn spent(&self, simulations: f64, cpu_seconds: f64) -> Option<Termination> {
        if self
            .max_simulation_equivalents
            .is_some_and(|m| simulations >= m)
        {
            Some(Termination::SimulationBudgetSpent)
        } else if self.max_cpu_seconds.is_some_and(|m| cpu_seconds >= m) {
            Some(Termination::CpuBudgetSpent)
        } else {
            None
        }
    }
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Termination {
    /// The method's step (Hooke–Jeeves step, SCP trust radius) fell below its minimum.
    StepTolerance,
    /// A convergence test of the method passed; the text names the test.
    Converged(String),
    /// The simulation-equivalent budget is spent.
    SimulationBudgetSpent,
    /// The CPU-second budget is spent.
    CpuBudgetSpent,
    /// The executor's iteration limit was reached.
    MaxIterations,
    /// The convex subproblem kept failing until the trust radius collapsed (SCP); the text
    /// is the last solver status.
    SubproblemFailed(String),
    /// The method stopped with an error of its own (e.g. an argmin line search); the text
    /// is the method's message.
    SolverFailed(String),
    /// The objective failed after a feasible point had been found; the text is the error.
    ObjectiveFailed(String),
    /// The interrupt flag was raised.
    Interrupted,
}

impl Termination {
    /// A human-readable sentence.
    pub fn text(&self) -> String {
        match self {
            Termination::StepTolerance => "step fell below its minimum".into(),
            Termination::Converged(test) => format!("converged: {test}"),
            Termination::SimulationBudgetSpent => "simulation budget spent".into(),
            Termination::CpuBudgetSpent => "CPU-time budget spent".into(),
            Termination::MaxIterations => "iteration limit reached".into(),
            Termination::SubproblemFailed(s) => format!("convex subproblem failed: {s}"),
            Termination::SolverFailed(s) => format!("solver stopped: {s}"),
            Termination::ObjectiveFailed(s) => format!("objective failed: {s}"),
            Termination::Interrupted => "interrupted".into(),
        }
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text())
    }
}

/// One point of a run's history, recorded after each objective call.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HistoryPoint {
    /// Simulation-equivalents spent by the run so far.
    pub simulation_equivalents: f64,
    /// CPU seconds spent by the run so far.
    pub cpu_seconds: f64,
    /// Best unpenalised criterion at a feasible point so far.
    pub best_criterion: f64,
}

/// The result of one run, as written to results files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Name of the optimiser.
    pub optimiser: String,
    /// Best feasible point found.
    pub x_best: Vec<f64>,
    /// Unpenalised criterion at `x_best`.
    pub criterion_best: f64,
    /// Unpenalised criterion at the start point.
    pub criterion_start: f64,
    /// Ω_ref at the start point (not counted in the run's cost).
    pub omega_ref_before: f64,
    /// Ω_ref at `x_best` (not counted in the run's cost).
    pub omega_ref_after: f64,
    /// Improvement (before − after) / before · 100 % (0 when before is 0).
    pub delta_percent: f64,
    /// Simulation-equivalents spent by the run.
    pub evaluations: f64,
    /// CPU seconds spent by the run (objective work plus the optimiser's own).
    pub cpu_seconds: f64,
    /// Iterations of the method's state machine.
    pub iterations: usize,
    /// Why the run ended.
    pub termination: Termination,
    /// Remarks of the method (e.g. subproblems solved to reduced accuracy).
    pub notes: Vec<String>,
    /// Best feasible criterion after each objective call.
    pub history: Vec<HistoryPoint>,
}

/// Δ = (before − after) / before · 100 %, or 0 when `before` is 0.
pub(crate) fn delta_percent(before: f64, after: f64) -> f64 {
    if before == 0.0 {
        0.0
    } else {
        (before - after) / before * 100.0
    }
}
