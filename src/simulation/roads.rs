//! The [`Road`] a manoeuvre is given (docs/design.md#4-road-and-contact-point), one type from the
//! command line and the study files to the contact search: a built-in speed bump or a CSV height
//! profile.

use std::path::PathBuf;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::bump::{Bump, BumpShape};

/// The road of a manoeuvre, from the command line to the contact search
/// (docs/design.md#4-road-and-contact-point): a built-in speed bump, placed ahead of the vehicle's
/// front contact points, or a CSV height profile in world coordinates. Written and read as
/// `smooth`, `sharp` or the file's path (command line, study files and result files alike).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Road {
    /// One of the paper's two bumps.
    Bump(Bump),
    /// A CSV height profile (x, h) in world coordinates ([`crate::simulation::road::HeightProfile::from_csv`]).
    ProfileFile(PathBuf),
}

impl FromStr for Road {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "smooth" => Ok(Self::Bump(Bump::Smooth)),
            "sharp" => Ok(Self::Bump(Bump::Sharp)),
            p if p.ends_with(".csv") => Ok(Self::ProfileFile(PathBuf::from(p))),
            other => Err(format!(
                "unknown bump '{other}' (expected smooth, sharp or a .csv file)"
            )),
        }
    }
}

impl TryFrom<String> for Road {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<Road> for String {
    fn from(r: Road) -> String {
        r.name()
    }
}

impl Road {
    /// Its name: `smooth`, `sharp` or the file's path.
    pub fn name(&self) -> String {
        match self {
            Self::Bump(b) => b.name().into(),
            Self::ProfileFile(p) => p.display().to_string(),
        }
    }

    /// File-name friendly name: `smooth`, `sharp`, or the CSV file's stem.
    pub fn short_name(&self) -> String {
        match self {
            Self::ProfileFile(p) => p
                .file_stem()
                .map_or("road".into(), |s| s.to_string_lossy().into_owned()),
            r => r.name(),
        }
    }

    /// The bump's shape, for a built-in bump.
    pub fn bump_shape(&self) -> Option<BumpShape> {
        match self {
            Self::Bump(b) => Some(b.shape()),
            Self::ProfileFile(_) => None,
        }
    }
}
