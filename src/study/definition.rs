//! Study definitions (TOML): which bumps, criteria, variable sets and optimisers, the budget
//! per run and the manoeuvre settings; the default (the paper's analysis) is embedded.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::{DefinitionError, Result, StudyError};
use crate::objective::variables::VariableSet;
use crate::objective::CriterionKind;
use crate::optimise::{Optimiser, OptimiserKind, OptimiserSettings};
use crate::simulation::manoeuvre::ManoeuvreSettings;
use crate::simulation::road::Road;

/// The default study, embedded so that the bare command works anywhere.
pub const DEFAULT_STUDY_TOML: &str = include_str!("../../studies/paper.toml");

/// A study definition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyDefinition {
    /// Study name.
    pub name: String,
    /// Vehicle file relative to the study file (None: the built-in truck).
    #[serde(default)]
    pub vehicle: Option<PathBuf>,
    /// Roads.
    pub bumps: Vec<Road>,
    /// Minimised criteria.
    pub criteria: Vec<CriterionKind>,
    /// Variable sets.
    pub variables: Vec<VariableSet>,
    /// Optimisers run on every case.
    pub optimisers: Vec<OptimiserKind>,
    /// Budget per run, simulation-equivalents.
    pub budget: f64,
    /// Budget per run with --quick.
    pub quick_budget: f64,
    /// Starts per case and optimiser
    /// (docs/design.md#11-certified-optima-and-the-benchmark-protocol): the reference design and
    /// `starts − 1` seeded Latin-hypercube points, the same for every optimiser. Default 1.
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// Starts per case and optimiser with --quick (a smoke test of the pipeline). Default 1.
    #[serde(default = "default_starts")]
    pub quick_starts: usize,
    /// Settings of the optimisers by name (`[optimiser_settings.nelder-mead]`, e.g.
    /// `relative_sd_tolerance = 1e-6`): the study's stopping rules where they differ from a
    /// method's documented defaults (docs/benchmark.md). Default: none.
    #[serde(default)]
    pub optimiser_settings: BTreeMap<String, OptimiserSettings>,
    /// Manoeuvre settings.
    #[serde(default)]
    pub manoeuvre: ManoeuvreSettings,
}

fn default_starts() -> usize {
    1
}

/// One case: a road, a criterion and a variable set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Road.
    pub bump: Road,
    /// Criterion.
    pub criterion: CriterionKind,
    /// Variable set.
    pub variables: VariableSet,
}

impl Case {
    /// File-name friendly id, e.g. "sharp-omega2-d3".
    pub fn id(&self) -> String {
        format!(
            "{}-{}-{}",
            self.bump.short_name(),
            self.criterion.name(),
            self.variables
        )
    }
}

/// One run: a case and an optimiser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// The case.
    pub case: Case,
    /// The optimiser.
    pub optimiser: OptimiserKind,
    /// The start: 0 the reference design, k ≥ 1 the k-th Latin-hypercube point.
    #[serde(default)]
    pub start: usize,
}

impl RunSpec {
    /// File-name friendly id, e.g. "sharp-omega2-d3-scp" (reference start) or
    /// "sharp-omega2-d3-scp-lhs2".
    pub fn id(&self) -> String {
        match self.start {
            0 => format!("{}-{}", self.case.id(), self.optimiser.name()),
            k => format!("{}-{}-lhs{k}", self.case.id(), self.optimiser.name()),
        }
    }
}

impl StudyDefinition {
    /// The embedded default study.
    pub fn default_study() -> Self {
        Self::from_toml(DEFAULT_STUDY_TOML, "studies/paper.toml (built in)", None)
            .expect("the built-in study is valid (checked by tests)")
    }

    /// Reads a study file; a relative vehicle path is taken relative to the file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(StudyError::io("cannot read study file", path))?;
        Self::from_toml(&text, &path.display().to_string(), path.parent())
    }

    /// Parses and validates; `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str, dir: Option<&Path>) -> Result<Self> {
        let mut def: StudyDefinition =
            toml::from_str(text).map_err(|e| DefinitionError::parse(file, e))?;
        if let (Some(v), Some(dir)) = (&def.vehicle, dir) {
            if v.is_relative() {
                def.vehicle = Some(dir.join(v));
            }
        }
        def.validate(file)?;
        Ok(def)
    }

    fn validate(&self, file: &str) -> Result<(), DefinitionError> {
        for (field, empty) in [
            ("bumps", self.bumps.is_empty()),
            ("criteria", self.criteria.is_empty()),
            ("variables", self.variables.is_empty()),
            ("optimisers", self.optimisers.is_empty()),
        ] {
            if empty {
                return Err(DefinitionError::Empty {
                    file: file.into(),
                    field: field.into(),
                });
            }
        }
        for (field, v) in [("starts", self.starts), ("quick_starts", self.quick_starts)] {
            if v == 0 {
                let reason = "must be ≥ 1 (the reference design)";
                return Err(DefinitionError::field(file, field, 0, reason));
            }
        }
        for (field, v) in [("budget", self.budget), ("quick_budget", self.quick_budget)] {
            if !(v.is_finite() && v >= 1.0) {
                let reason = "must be a finite number ≥ 1";
                return Err(DefinitionError::field(file, field, v, reason));
            }
        }
        for (name, settings) in &self.optimiser_settings {
            let field = format!("optimiser_settings.{name}");
            let Some(kind) = OptimiserKind::named(name) else {
                let reason = format!("not an optimiser (one of {})", OptimiserKind::names());
                return Err(DefinitionError::field(file, field, name, reason));
            };
            if let Err(e) = kind.build_with(settings) {
                return Err(DefinitionError::field(
                    file,
                    field,
                    format!("{settings:?}"),
                    e.to_string(),
                ));
            }
        }
        Ok(())
    }

    /// The settings the study gives `kind` (empty: its documented defaults).
    pub fn settings_of(&self, kind: OptimiserKind) -> OptimiserSettings {
        self.optimiser_settings
            .get(kind.name())
            .cloned()
            .unwrap_or_default()
    }

    /// The method `kind` with the study's settings for it.
    pub fn optimiser(&self, kind: OptimiserKind) -> Box<dyn Optimiser> {
        kind.build_with(&self.settings_of(kind))
            .expect("settings checked when the study was read")
    }

    /// The definition as `--quick` runs it: the quick starts in place of the starts (the
    /// budget is chosen by the runner).
    pub fn for_quick(&self, quick: bool) -> StudyDefinition {
        let mut d = self.clone();
        if quick {
            d.starts = d.quick_starts;
        }
        d
    }

    /// Every case, in table order (bump, criterion, variables).
    pub fn cases(&self) -> Vec<Case> {
        let mut out = Vec::new();
        for bump in &self.bumps {
            for &criterion in &self.criteria {
                for &variables in &self.variables {
                    out.push(Case {
                        bump: bump.clone(),
                        criterion,
                        variables,
                    });
                }
            }
        }
        out
    }

    /// Every run, in table order (case, then optimiser, then start).
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::new();
        for case in self.cases() {
            for &optimiser in &self.optimisers {
                for start in 0..self.starts {
                    out.push(RunSpec {
                        case: case.clone(),
                        optimiser,
                        start,
                    });
                }
            }
        }
        out
    }
}

/// A slice k of N (1-based) of a study's runs, for job arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This slice, 1..=count.
    pub index: usize,
    /// Number of slices.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard '{s}': expected k/N with 1 ≤ k ≤ N, e.g. 2/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether the run with position `i` in the study belongs to this slice (round robin).
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}
