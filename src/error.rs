//! Error types of the model and simulation layers.

use thiserror::Error;

/// A vehicle description that could not be read or is not a valid tree.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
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
