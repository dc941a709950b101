//! Error types shared by the layers (docs/design.md#1-multibody-formalism): a refused setting, the
//! vehicle description (model) and the simulation. Each message names its file or field once;
//! causes are chained as sources, not repeated in the text.

use std::fmt::Display;

use thiserror::Error;

/// A setting refused by validation: which field, the value given and what is required.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{field} = {value}: {reason}")]
pub struct SettingsError {
    /// The field, qualified by its section (e.g. `penalty.c1`, `variables.duration`).
    pub field: String,
    /// The refused value, as given.
    pub value: String,
    /// What is required.
    pub reason: String,
}

impl SettingsError {
    /// Field `field` = `value` refused because it must satisfy `reason`.
    pub fn new(field: impl Into<String>, value: impl Display, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// A vehicle description that could not be read or is not a valid tree.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The file could not be read (the I/O error is the source).
    #[error("{file}: cannot read")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The TOML did not parse or did not match the schema.
    #[error("{file}: {message}")]
    Parse {
        /// File name.
        file: String,
        /// Parser message (names the line and field).
        message: String,
    },
    /// A field has an invalid value.
    #[error("{file}: body '{body}', field '{field}': {message}")]
    Invalid {
        /// File name.
        file: String,
        /// Body (or element) name.
        body: String,
        /// Field name.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
}

/// A simulation that could not run or stopped.
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The state became non-finite or a tyre penetrated too deep.
    #[error("simulation failed at t = {time:.4} s, body '{body}': {message}")]
    Diverged {
        /// Time of failure.
        time: f64,
        /// Offending body.
        body: String,
        /// What happened.
        message: String,
    },
    /// Bad input to the simulation.
    #[error("{0}")]
    Input(String),
    /// A refused setting (bump shape, road sampling).
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// Road file problems.
    #[error("{file}: line {line}: {message}")]
    Road {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The initial equilibrium did not converge.
    #[error(
        "equilibrium did not converge: residual {residual:.3e} N after {iterations} iterations"
    )]
    Equilibrium {
        /// Final residual norm.
        residual: f64,
        /// Iterations done.
        iterations: usize,
    },
}
