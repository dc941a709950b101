//! The control study as data (docs/control.md#the-control-study): criteria, controllers, the
//! sampling every controller goes through, design budgets and the robustness study's
//! scenario lists, read from TOML (`studies/control.toml`, built in) and validated with errors
//! that name the file, the field and the value.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::controllers::ControllerKind;
use crate::control::build::ControlSettings as PreviewSettings;
use crate::objective::CriterionKind;
use crate::study::error::{DefinitionError, Result, StudyError};
use crate::study::limit::admissible::AdmissibleSettings;
use crate::study::robustness::definition::{
    Budgets, QuickSection, RobustnessStudy, ScenarioLists, StudyFile as RobustnessFile,
};

/// The default study, embedded so that `study control` works anywhere.
pub const DEFAULT_STUDY_TOML: &str = include_str!("../../../studies/control.toml");

/// Name under which the embedded study reports errors.
pub const DEFAULT_STUDY_NAME: &str = "studies/control.toml (built in)";

/// How every controller is sampled and actuated, and what its preview sensor sees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sampling {
    /// Control period T_c, ms (default 5).
    pub control_period_ms: f64,
    /// First-order actuator lag τ, ms (default 10; 0: none).
    pub actuator_lag_ms: f64,
    /// Range of the road preview ahead of the front axle, m (default 8).
    pub preview_range_m: f64,
    /// Spacing of the preview samples, m (default 0.05).
    pub preview_spacing_m: f64,
    /// Standard deviation of the preview's additive noise, m (default 0).
    pub preview_noise_m: f64,
}

impl Default for Sampling {
    fn default() -> Self {
        Self {
            control_period_ms: 5.0,
            actuator_lag_ms: 10.0,
            preview_range_m: 8.0,
            preview_spacing_m: 0.05,
            preview_noise_m: 0.0,
        }
    }
}

impl Sampling {
    /// Checks every field; errors name `file`, the field (under `sampling.`) and the value.
    pub fn validate(&self, file: &str) -> Result<(), DefinitionError> {
        let checks = [
            (
                "control_period_ms",
                self.control_period_ms,
                self.control_period_ms > 0.0,
            ),
            (
                "actuator_lag_ms",
                self.actuator_lag_ms,
                self.actuator_lag_ms >= 0.0,
            ),
            (
                "preview_range_m",
                self.preview_range_m,
                self.preview_range_m >= 0.0,
            ),
            (
                "preview_spacing_m",
                self.preview_spacing_m,
                self.preview_spacing_m > 0.0,
            ),
            (
                "preview_noise_m",
                self.preview_noise_m,
                self.preview_noise_m >= 0.0,
            ),
        ];
        for (field, value, ok) in checks {
            if !(value.is_finite() && ok) {
                let rule = if field == "control_period_ms" || field == "preview_spacing_m" {
                    "must be > 0"
                } else {
                    "must be ≥ 0"
                };
                return Err(DefinitionError::field(
                    file,
                    format!("sampling.{field}"),
                    value,
                    rule,
                ));
            }
        }
        Ok(())
    }
}

/// Which scenarios get the admissible limit (never the long random roads).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimitScope {
    /// Every bump and CSV-road scenario.
    All,
    /// The design cases only (each bump at the design speed, nominal driver): the others get
    /// no fraction.
    DesignCases,
    /// None: no fractions.
    None,
}

/// The study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The criteria; each controller's gains and cost are tuned per criterion.
    pub criteria: Vec<String>,
    /// The controllers compared.
    pub controllers: Vec<String>,
    /// Where to compute the admissible limit: `all` bump / CSV-road scenarios, the four
    /// `design-cases` only, or `none`.
    pub limits: LimitScope,
    /// Optimiser of each design case's time schedule.
    pub schedule_optimiser: String,
    /// Design speed, km/h.
    pub design_speed_kmh: f64,
    /// Driver mass of the vehicle file, kg.
    pub nominal_driver_mass_kg: f64,
    /// End stops ±, m (a run beyond them is flagged).
    pub end_stop_m: f64,
    /// Seed of the ISO 8608 roads.
    pub road_seed: u64,
    /// Which bump's designs run on the random and CSV roads.
    pub road_design_case: String,
    /// Simulated time on a CSV road, s.
    pub csv_road_duration_s: f64,
    /// The learned policy's file (controller `policy`), relative to the working directory
    /// (default `studies/policy.json`, written by `study train`).
    #[serde(default = "default_policy_file")]
    pub policy_file: PathBuf,
    /// Sampling and actuator of every controller.
    #[serde(default)]
    pub sampling: Sampling,
    /// Settings of the LQR and MPC controllers (`control::build`'s defaults).
    #[serde(default)]
    pub preview_controllers: PreviewSettings,
    /// Settings of the admissible limit (its defaults; the end stops, T_c and τ are the
    /// study's).
    #[serde(default)]
    pub admissible: AdmissibleSettings,
    /// Budgets of the designs' optimisations.
    pub budgets: Budgets,
    /// Scenarios of the full study.
    pub scenarios: ScenarioLists,
    /// What `--quick` runs instead.
    pub quick: QuickControl,
}

fn default_policy_file() -> PathBuf {
    PathBuf::from("studies/policy.json")
}

/// The `[quick]` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickControl {
    /// Criteria.
    pub criteria: Vec<String>,
    /// Controllers.
    pub controllers: Vec<String>,
    /// Budgets.
    pub budgets: Budgets,
    /// Scenarios.
    pub scenarios: ScenarioLists,
    /// The admissible limit's settings instead of the full study's.
    #[serde(default)]
    pub admissible: Option<AdmissibleSettings>,
}

/// A validated study (for one mode, full or quick).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControlStudy {
    /// The criteria.
    pub criteria: Vec<CriterionKind>,
    /// The controllers.
    pub controllers: Vec<ControllerKind>,
    /// Where the admissible limit is computed.
    pub limits: LimitScope,
    /// Sampling and actuator.
    pub sampling: Sampling,
    /// Simulated time on a CSV road, s.
    pub csv_road_duration_s: f64,
    /// The learned policy's file.
    pub policy_file: PathBuf,
    /// LQR and MPC settings.
    pub preview_controllers: PreviewSettings,
    /// The admissible limit's settings (end stops, T_c and τ set from the study).
    pub admissible: AdmissibleSettings,
    /// The scenarios, design cases and budgets, as the robustness study holds them (its
    /// `criterion` is the first of `criteria`; [`Self::design_study`] gives each).
    pub base: RobustnessStudy,
}

impl ControlStudy {
    /// The built-in study.
    pub fn default_study(quick: bool) -> Result<Self> {
        Self::from_toml(DEFAULT_STUDY_TOML, DEFAULT_STUDY_NAME, quick)
    }

    /// Reads and validates a study file.
    pub fn from_file(path: &Path, quick: bool) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(StudyError::io("cannot read the study file", path))?;
        Self::from_toml(&text, &path.display().to_string(), quick)
    }

    /// Parses and validates TOML text; `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str, quick: bool) -> Result<Self> {
        let raw: StudyFile = toml::from_str(text).map_err(|e| DefinitionError::parse(file, e))?;
        Ok(raw.validate(file, quick)?)
    }

    /// The robustness study whose designs are optimised for `criterion`.
    pub fn design_study(&self, criterion: CriterionKind) -> RobustnessStudy {
        RobustnessStudy {
            criterion,
            ..self.base.clone()
        }
    }
}

/// Parses every name of a list, naming the entry on failure; an empty list is refused.
fn names<T: std::str::FromStr<Err = String>>(
    file: &str,
    field: &str,
    items: &[String],
) -> Result<Vec<T>, DefinitionError> {
    if items.is_empty() {
        return Err(DefinitionError::Empty {
            file: file.into(),
            field: field.into(),
        });
    }
    items
        .iter()
        .enumerate()
        .map(|(i, s)| {
            s.parse().map_err(|e: String| {
                DefinitionError::field(file, format!("{field}[{i}]"), format!("'{s}'"), e)
            })
        })
        .collect()
}

impl StudyFile {
    /// Validates the file for the full (`quick = false`) or the quick study.
    pub fn validate(&self, file: &str, quick: bool) -> Result<ControlStudy, DefinitionError> {
        // Both sections are checked, so a bad quick section is found by the full run too.
        let full_criteria = names::<CriterionKind>(file, "criteria", &self.criteria)?;
        let full_controllers = names::<ControllerKind>(file, "controllers", &self.controllers)?;
        let quick_criteria = names::<CriterionKind>(file, "quick.criteria", &self.quick.criteria)?;
        let quick_controllers =
            names::<ControllerKind>(file, "quick.controllers", &self.quick.controllers)?;
        self.sampling.validate(file)?;
        self.preview_controllers.validate().map_err(|e| {
            let field = e.field.trim_start_matches("control.");
            DefinitionError::field(
                file,
                format!("preview_controllers.{field}"),
                e.value,
                e.reason,
            )
        })?;
        let mut admissible = match (&self.quick.admissible, quick) {
            (Some(a), true) => a.clone(),
            _ => self.admissible.clone(),
        };
        admissible.end_stop_travel = self.end_stop_m;
        admissible.control_period = self.sampling.control_period_ms * 1e-3;
        admissible.actuator_time_constant = self.sampling.actuator_lag_ms * 1e-3;
        admissible
            .validate()
            .map_err(|e| DefinitionError::field(file, "admissible", e.to_string(), "refused"))?;
        let d = self.csv_road_duration_s;
        if !(d.is_finite() && (0.5..=120.0).contains(&d)) {
            return Err(DefinitionError::field(
                file,
                "csv_road_duration_s",
                d,
                "must lie in [0.5, 120] s",
            ));
        }
        let (criteria, controllers) = if quick {
            (quick_criteria, quick_controllers)
        } else {
            (full_criteria, full_controllers)
        };
        // The scenario lists, budgets and design settings are the robustness study's, checked
        // by its own validation (same field names).
        let robustness = RobustnessFile {
            criterion: criteria[0].name().into(),
            schedule_optimiser: self.schedule_optimiser.clone(),
            design_speed_kmh: self.design_speed_kmh,
            nominal_driver_mass_kg: self.nominal_driver_mass_kg,
            end_stop_m: self.end_stop_m,
            road_seed: self.road_seed,
            road_design_case: self.road_design_case.clone(),
            designs: Vec::new(),
            budgets: self.budgets.clone(),
            scenarios: self.scenarios.clone(),
            quick: QuickSection {
                budgets: self.quick.budgets.clone(),
                scenarios: self.quick.scenarios.clone(),
            },
        };
        Ok(ControlStudy {
            criteria,
            controllers,
            limits: self.limits,
            sampling: self.sampling.clone(),
            csv_road_duration_s: d,
            policy_file: self.policy_file.clone(),
            preview_controllers: self.preview_controllers.clone(),
            admissible,
            base: robustness.validate(file, quick)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_study_is_valid_in_both_modes() {
        let full = ControlStudy::default_study(false).unwrap();
        assert_eq!(
            full.criteria,
            vec![CriterionKind::Omega1, CriterionKind::Omega2]
        );
        assert_eq!(full.controllers.len(), ControllerKind::ALL.len());
        assert_eq!(full.sampling, Sampling::default());
        assert_eq!(full.base.speeds_kmh.len(), 6);
        let quick = ControlStudy::default_study(true).unwrap();
        assert!(quick.base.budgets.schedule < full.base.budgets.schedule);
        assert_eq!(quick.criteria, vec![CriterionKind::Omega1]);
        let sky = quick.design_study(CriterionKind::Omega2);
        assert_eq!(sky.criterion, CriterionKind::Omega2);
    }

    fn with(from: &str, to: &str) -> String {
        assert!(DEFAULT_STUDY_TOML.contains(from), "{from}");
        DEFAULT_STUDY_TOML.replacen(from, to, 1)
    }

    #[test]
    fn bad_files_name_file_field_and_value() {
        let cases = [
            (
                with("\"lqr-clipped\"", "\"lqr-clipt\""),
                "field 'controllers[7]' = 'lqr-clipt'",
            ),
            (
                with("criteria = [\"omega1\"", "criteria = [\"omega3\""),
                "field 'criteria[0]' = 'omega3'",
            ),
            (
                with("control_period_ms = 5.0", "control_period_ms = 0.0"),
                "field 'sampling.control_period_ms' = 0",
            ),
            (
                with("speeds_kmh = [5.0", "speeds_kmh = [-5.0"),
                "field 'scenarios.speeds_kmh[0]' = -5",
            ),
            (
                with("csv_road_duration_s = 3.0", "csv_road_duration_s = 0.1"),
                "field 'csv_road_duration_s' = 0.1",
            ),
        ];
        for (text, want) in cases {
            let e = ControlStudy::from_toml(&text, "x.toml", false)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.toml: ") && e.contains(want), "{e}");
        }
    }
}
