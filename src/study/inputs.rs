//! Command inputs shared by the CLI and the studies (DESIGN §10): the vehicle (built-in or a
//! file) and lists of numbers, with errors that name the file, the option and the value.
//! The road is [`crate::simulation::road::Road`] from the command line on.

use std::path::Path;

use super::error::{Result, StudyError};
use crate::model::Model;

/// Loads the vehicle file, or the built-in fire truck when `path` is `None`.
pub fn load_vehicle(path: Option<&Path>) -> Result<Model> {
    match path {
        None => Ok(Model::default_vehicle()),
        Some(p) => Ok(Model::from_file(p)?),
    }
}

/// Parses a comma-separated list of numbers for option `option`, naming the bad token.
pub fn parse_vector(option: &str, text: &str) -> Result<Vec<f64>> {
    parse_tokens(option, text, None)
}

/// Parses one comma-separated number per name in `names` (e.g. the coordinates q); errors
/// name the option, the count expected, and the bad token with its name.
pub fn parse_named_vector(option: &str, text: &str, names: &[String]) -> Result<Vec<f64>> {
    parse_tokens(option, text, Some(names))
}

fn parse_tokens(option: &str, text: &str, names: Option<&[String]>) -> Result<Vec<f64>> {
    let tokens: Vec<&str> = text.split(',').map(str::trim).collect();
    if let Some(names) = names.filter(|n| n.len() != tokens.len()) {
        return Err(StudyError::Input(format!(
            "{option}: expected {} comma-separated values ({}), got {}",
            names.len(),
            names.join(","),
            tokens.len()
        )));
    }
    tokens
        .iter()
        .enumerate()
        .map(|(i, t)| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => match names {
                Some(names) => Err(StudyError::Input(format!(
                    "{option}: value {} ('{}') is '{t}', not a finite number \
                     (expected {} comma-separated numbers)",
                    i + 1,
                    names[i],
                    names.len()
                ))),
                None => Err(StudyError::Input(format!(
                    "{option}: value {} '{t}' is not a finite number",
                    i + 1
                ))),
            },
        })
        .collect()
}
