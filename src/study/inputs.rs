//! Command inputs shared by the CLI and the studies (DESIGN §10): the vehicle (built-in or a
//! file) and lists of numbers, with errors that name the file, the option and the value.
//! The road is [`crate::simulation::road::Road`] from the command line on.

use std::path::Path;

use anyhow::Result;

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
    text.split(',')
        .map(|t| t.trim())
        .enumerate()
        .map(|(i, t)| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(anyhow::anyhow!(
                "{option}: value {} '{t}' is not a finite number",
                i + 1
            )),
        })
        .collect()
}
