//! Errors of the optimise layer (docs/design.md#9-optimisers): refused settings, budgets and
//! problems, and objective failures that leave no feasible point to report.

use thiserror::Error;

use crate::objective::ObjectiveError;

/// Why an optimisation could not start or could not produce a record.
///
/// Outcomes of a run that did start (converged, budget spent, a subproblem failed) are not
/// errors: they are a [`super::Termination`] in the [`super::RunRecord`].
#[derive(Debug, Error)]
pub enum OptimiseError {
    /// A solver setting was refused.
    #[error("{solver}: setting {field} = {value} refused: {reason}")]
    InvalidSetting {
        /// Solver that refused it.
        solver: &'static str,
        /// Name of the setting.
        field: &'static str,
        /// Refused value, as given.
        value: String,
        /// What is required.
        reason: &'static str,
    },
    /// A setting name that the solver does not have.
    #[error("{solver}: unknown setting '{field}' = {value}")]
    UnknownSetting {
        /// Solver asked.
        solver: &'static str,
        /// The unknown name.
        field: String,
        /// The value given.
        value: f64,
    },
    /// A budget field was refused.
    #[error("budget: {field} = {value} refused: must be finite and > 0")]
    InvalidBudget {
        /// Name of the budget field.
        field: &'static str,
        /// Refused value.
        value: f64,
    },
    /// The problem's dimension, bounds or start point are unusable.
    #[error("problem: {0}")]
    InvalidProblem(String),
    /// The objective failed before any feasible point was evaluated, or with an error
    /// that is not a recoverable simulation failure.
    #[error("objective failed")]
    Objective(#[from] ObjectiveError),
}

impl OptimiseError {
    /// A refused setting of `solver`: `field` = `value`, with the requirement `reason`.
    pub fn setting(
        solver: &'static str,
        field: &'static str,
        value: impl ToString,
        reason: &'static str,
    ) -> Self {
        OptimiseError::InvalidSetting {
            solver,
            field,
            value: value.to_string(),
            reason,
        }
    }
}

/// Checks that `value` is finite and strictly positive, else names `solver` and `field`.
pub(crate) fn positive(
    solver: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), OptimiseError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(OptimiseError::setting(
            solver,
            field,
            value,
            "must be finite and > 0",
        ))
    }
}

/// Checks that `value` lies in the open interval (0, 1), else names `solver` and `field`.
pub(crate) fn unit_open(
    solver: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), OptimiseError> {
    if value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(OptimiseError::setting(
            solver,
            field,
            value,
            "must lie in (0, 1)",
        ))
    }
}
