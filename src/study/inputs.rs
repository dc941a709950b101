//! Command inputs shared by the CLI and the studies: the vehicle (built-in or a file) and the
//! road (a built-in bump or a CSV profile), with errors that name the file and field.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::model::Model;
use crate::simulation::manoeuvre::RoadChoice;
use crate::simulation::road::{BumpShape, HeightProfile};

/// Loads the vehicle file, or the built-in fire truck when `path` is `None`.
pub fn load_vehicle(path: Option<&Path>) -> Result<Model> {
    match path {
        None => Ok(Model::default_vehicle()),
        Some(p) => Ok(Model::from_file(p)?),
    }
}

/// The road of a command: `smooth`, `sharp` or the path of a CSV profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum BumpArg {
    /// The smooth bump (0.06 m sin², 0.5 m).
    Smooth,
    /// The sharp bump (0.10 m trapezoid).
    Sharp,
    /// A CSV height profile (x, h) in world coordinates.
    Csv(PathBuf),
}

impl FromStr for BumpArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "smooth" => Ok(Self::Smooth),
            "sharp" => Ok(Self::Sharp),
            p if p.ends_with(".csv") => Ok(Self::Csv(PathBuf::from(p))),
            other => Err(format!(
                "unknown bump '{other}' (expected smooth, sharp or a .csv file)"
            )),
        }
    }
}

impl TryFrom<String> for BumpArg {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<BumpArg> for String {
    fn from(b: BumpArg) -> String {
        b.name()
    }
}

impl BumpArg {
    /// Short name for files and tables.
    pub fn name(&self) -> String {
        match self {
            Self::Smooth => "smooth".into(),
            Self::Sharp => "sharp".into(),
            Self::Csv(p) => p.display().to_string(),
        }
    }

    /// File-name friendly name: `smooth`, `sharp`, or a CSV file's stem.
    pub fn short_name(&self) -> String {
        match self {
            Self::Csv(p) => p
                .file_stem()
                .map_or("road".into(), |s| s.to_string_lossy().into_owned()),
            b => b.name(),
        }
    }

    /// The road it describes (reads the CSV file).
    pub fn road(&self) -> Result<RoadChoice> {
        Ok(match self {
            Self::Smooth => RoadChoice::Bump(BumpShape::smooth()),
            Self::Sharp => RoadChoice::Bump(BumpShape::sharp()),
            Self::Csv(p) => RoadChoice::Profile(
                HeightProfile::from_csv(p)
                    .with_context(|| format!("reading road profile {}", p.display()))?,
            ),
        })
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
