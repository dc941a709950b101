//! Errors of the study layer (docs/design.md#10-outputs): refused study files (file, field, value,
//! reason), files that cannot be read or written (the path, once), and the typed errors of the
//! lower layers (model, simulation, objective, optimise, figures) carried by `#[from]`.
//!
//! Rule for every message in the crate: a message never repeats its source's text; the
//! source is returned by `source()`, and the `study` binary prints the chain joined by ": ".

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::error::{ModelError, SettingsError, SimulationError};
use crate::figures::FigureError;
use crate::objective::ObjectiveError;
use crate::optimise::OptimiseError;

/// A study file (study definition, robustness study) that did not parse or was refused.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum DefinitionError {
    /// The TOML did not parse or did not match the schema.
    #[error("{file}: {message}")]
    Parse {
        /// The file, as named to the user.
        file: String,
        /// The parser's message (names the line and the field).
        message: String,
    },
    /// A field has a refused value.
    #[error("{file}: field '{field}' = {value}: {reason}")]
    Field {
        /// The file, as named to the user.
        file: String,
        /// The field, qualified by its section and index (e.g. `scenarios.speeds_kmh[0]`).
        field: String,
        /// The refused value, as given (strings quoted).
        value: String,
        /// What is required.
        reason: String,
    },
    /// A list that must not be empty is empty.
    #[error("{file}: field '{field}' is empty")]
    Empty {
        /// The file, as named to the user.
        file: String,
        /// The empty field.
        field: String,
    },
}

impl DefinitionError {
    /// Field `field` of `file` = `value` refused because it must satisfy `reason`.
    pub fn field(
        file: &str,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Self::Field {
            file: file.into(),
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// `file` did not parse: the parser's `error`.
    pub fn parse(file: &str, error: impl std::fmt::Display) -> Self {
        Self::Parse {
            file: file.into(),
            message: error.to_string(),
        }
    }
}

/// Why a study command could not run or finish.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A file or folder could not be read or written (the I/O error is the source).
    #[error("{action} {}", path.display())]
    Io {
        /// What was being done, e.g. "cannot read", "creating".
        action: String,
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A JSON file did not parse as what it should hold (the parser's error is the source).
    #[error("{}: {what}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// What is wrong, e.g. "not a reference file".
        what: String,
        /// The parser's error.
        source: serde_json::Error,
    },
    /// A result could not be serialised.
    #[error("serialising JSON")]
    Serialise(#[source] serde_json::Error),
    /// A report's text could not be formatted.
    #[error("formatting a report")]
    Format(#[from] std::fmt::Error),
    /// A study file was refused.
    #[error(transparent)]
    Definition(#[from] DefinitionError),
    /// The vehicle has no seat to optimise or score.
    #[error("the vehicle has no [seat] section")]
    NoSeat,
    /// A command-line value was refused (names the option and the value).
    #[error("{0}")]
    Input(String),
    /// A design or point refused by the objective's checks (decision variables, seat
    /// schedule, bounds); the text names the value.
    #[error("{0}")]
    Design(String),
    /// Result folders that do not match the study (missing runs, other inputs).
    #[error("{0}")]
    Results(String),
    /// The semi-active limit's transcription or its SCP failed (the text says why).
    #[error("{0}")]
    Limit(String),
    /// The vehicle description could not be read or is invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A simulation could not run.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// A refused setting.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// An objective could not be built or evaluated.
    #[error(transparent)]
    Objective(#[from] ObjectiveError),
    /// An optimisation could not start or produce a record.
    #[error(transparent)]
    Optimise(#[from] OptimiseError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// What was being done when `source` happened, e.g. "run smooth-omega1-d1-scp".
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// The error.
        source: Box<StudyError>,
    },
}

/// Results of the study layer.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;

impl StudyError {
    /// A mapper for `map_err`: the I/O error of `action` on `path`.
    pub fn io(action: &str, path: &Path) -> impl FnOnce(std::io::Error) -> StudyError {
        let (action, path) = (action.to_string(), path.to_path_buf());
        move |source| StudyError::Io {
            action,
            path,
            source,
        }
    }

    /// A mapper for `map_err`: `path` is not `what` (a JSON parse error).
    pub fn json(path: &Path, what: &str) -> impl FnOnce(serde_json::Error) -> StudyError {
        let (path, what) = (path.to_path_buf(), what.to_string());
        move |source| StudyError::Json { path, what, source }
    }
}

/// Adds what was being done to an error, as a [`StudyError::Context`].
pub trait Context<T> {
    /// Wraps the error in `context()`.
    fn within(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<StudyError>> Context<T> for std::result::Result<T, E> {
    fn within(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| StudyError::Context {
            context: context(),
            source: Box::new(e.into()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error and its sources joined by ": ", as the binary prints them.
    fn chain(e: &dyn std::error::Error) -> String {
        let mut text = e.to_string();
        let mut source = e.source();
        while let Some(s) = source {
            text += &format!(": {s}");
            source = s.source();
        }
        text
    }

    #[test]
    fn a_chain_names_each_cause_and_path_once() {
        let objective = ObjectiveError::Invalid("x1 = NaN".into());
        let e: Result<()> = Err(OptimiseError::from(objective)).within(|| "run r1".into());
        assert_eq!(chain(&e.unwrap_err()), "run r1: objective failed: x1 = NaN");
        let missing = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = StudyError::io("cannot read", Path::new("a/b.json"))(missing);
        assert_eq!(chain(&e), "cannot read a/b.json: gone");
        let figure = FigureError::Io {
            path: "f.svg".into(),
            source: std::io::Error::other("disk full"),
        };
        assert_eq!(
            chain(&StudyError::from(figure)),
            "f.svg: cannot write figure: disk full"
        );
    }

    #[test]
    fn definition_errors_name_file_field_value_and_reason() {
        let e = DefinitionError::field("s.toml", "budget", 0.5, "must be ≥ 1");
        assert_eq!(e.to_string(), "s.toml: field 'budget' = 0.5: must be ≥ 1");
        let e = StudyError::from(e);
        assert!(matches!(
            &e,
            StudyError::Definition(DefinitionError::Field { field, .. }) if field == "budget"
        ));
    }
}
