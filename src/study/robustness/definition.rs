//! The robustness study as data (docs/design.md#13-robustness-and-real-time-alternatives): designs,
//! optimisation budgets and scenarios read from TOML (`studies/robustness.toml`, built in),
//! validated with errors that name the file, the field and the value.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::objective::CriterionKind;
use crate::optimise::OptimiserKind;
use crate::simulation::random_road::RoadClass;
use crate::study::error::{DefinitionError, Result, StudyError};

/// The default study, embedded so that `study robustness` works anywhere.
pub const DEFAULT_STUDY_TOML: &str = include_str!("../../../studies/robustness.toml");

/// Name under which the embedded study reports errors.
pub const DEFAULT_STUDY_NAME: &str = "studies/robustness.toml (built in)";

/// A seat design compared across the scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// The vehicle's reference seat (constant c, d).
    Reference,
    /// Constant c and d optimised on the design case.
    Passive,
    /// The optimised 15-node time schedule c(t), d(t), applied open loop.
    TimeSchedule,
    /// The same schedule in distance from the bump's leading edge (preview-triggered).
    DistanceSchedule,
    /// Skyhook semi-active damping on the passive optimum.
    Skyhook,
    /// Groundhook semi-active damping on the passive optimum.
    Groundhook,
    /// Skyhook and groundhook together on the passive optimum.
    Hybrid,
}

impl Design {
    /// Every design, in table order.
    pub const ALL: [Design; 7] = [
        Self::Reference,
        Self::Passive,
        Self::TimeSchedule,
        Self::DistanceSchedule,
        Self::Skyhook,
        Self::Groundhook,
        Self::Hybrid,
    ];

    /// The name in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Passive => "passive",
            Self::TimeSchedule => "time-schedule",
            Self::DistanceSchedule => "distance-schedule",
            Self::Skyhook => "skyhook",
            Self::Groundhook => "groundhook",
            Self::Hybrid => "hybrid",
        }
    }

    /// Whether the design needs a bump to be defined (the schedules are tied to it).
    pub fn needs_bump(self) -> bool {
        matches!(self, Self::TimeSchedule | Self::DistanceSchedule)
    }
}

impl fmt::Display for Design {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Design {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                let all: Vec<&str> = Self::ALL.iter().map(|d| d.name()).collect();
                format!("unknown design '{s}' (expected one of {})", all.join(", "))
            })
    }
}

/// The bump of a design case: the simulation's [`Bump`], named here for the studies that
/// import it from the robustness study.
pub use crate::simulation::road::Bump;

/// Optimisation budgets, simulation-equivalents per run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budgets {
    /// Passive optimum (2 variables).
    pub passive: f64,
    /// Time schedule (30 variables).
    pub schedule: f64,
    /// Gains of each semi-active law (1–2 variables).
    pub gains: f64,
}

/// The scenario lists as written in the file (strings checked by [`StudyFile::validate`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioLists {
    /// Bumps of the bump scenarios (each is also a design case).
    pub bumps: Vec<String>,
    /// Speeds, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Arrival-time shifts of the bump at the design speed, s (positive: later).
    pub arrival_shifts_s: Vec<f64>,
    /// Bump height factors.
    pub height_factors: Vec<f64>,
    /// Driver masses, kg.
    pub driver_masses_kg: Vec<f64>,
    /// ISO 8608 road classes.
    pub road_classes: Vec<String>,
    /// Speeds on the random roads, km/h.
    pub road_speeds_kmh: Vec<f64>,
    /// Length of each random road, m.
    pub road_length_m: f64,
}

/// The study file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Criterion every optimised design minimises.
    pub criterion: String,
    /// Optimiser of the time schedule.
    pub schedule_optimiser: String,
    /// Design speed, km/h.
    pub design_speed_kmh: f64,
    /// Driver mass of the vehicle file (included in the seat body), kg.
    pub nominal_driver_mass_kg: f64,
    /// End-stop setting: allowed relative seat travel ±, m.
    pub end_stop_m: f64,
    /// Seed of the random roads.
    pub road_seed: u64,
    /// Which bump's designs drive the random roads.
    pub road_design_case: String,
    /// The designs compared.
    pub designs: Vec<String>,
    /// Budgets of the full study.
    pub budgets: Budgets,
    /// Scenarios of the full study.
    pub scenarios: ScenarioLists,
    /// Budgets and scenarios of `--quick`.
    pub quick: QuickSection,
}

/// What `--quick` runs instead.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickSection {
    /// Budgets.
    pub budgets: Budgets,
    /// Scenarios.
    pub scenarios: ScenarioLists,
}

/// A validated study (for one mode, full or quick).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobustnessStudy {
    /// Criterion of the optimised designs.
    pub criterion: CriterionKind,
    /// Optimiser of the time schedule.
    pub schedule_optimiser: OptimiserKind,
    /// Design speed, km/h.
    pub design_speed_kmh: f64,
    /// Nominal driver mass, kg.
    pub nominal_driver_mass_kg: f64,
    /// End stop, m.
    pub end_stop_m: f64,
    /// Random-road seed.
    pub road_seed: u64,
    /// Bump whose designs run on the random roads.
    pub road_design_case: Bump,
    /// Designs.
    pub designs: Vec<Design>,
    /// Budgets.
    pub budgets: Budgets,
    /// Bumps (design cases).
    pub bumps: Vec<Bump>,
    /// Speeds, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Arrival shifts, s.
    pub arrival_shifts_s: Vec<f64>,
    /// Height factors.
    pub height_factors: Vec<f64>,
    /// Driver masses, kg.
    pub driver_masses_kg: Vec<f64>,
    /// Road classes.
    pub road_classes: Vec<RoadClass>,
    /// Random-road speeds, km/h.
    pub road_speeds_kmh: Vec<f64>,
    /// Random-road length, m.
    pub road_length_m: f64,
}

impl RobustnessStudy {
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
}

/// A field check: `file: field 'field' = value: rule`.
fn field_error(file: &str, field: &str, value: impl fmt::Display, rule: &str) -> DefinitionError {
    DefinitionError::field(file, field, value, rule)
}

/// Parses every string of a list with `parse`, naming the entry on failure.
fn parse_list<T>(
    file: &str,
    field: &str,
    items: &[String],
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, DefinitionError> {
    items
        .iter()
        .enumerate()
        .map(|(i, s)| {
            parse(s).map_err(|e| field_error(file, &format!("{field}[{i}]"), format!("'{s}'"), &e))
        })
        .collect()
}

/// Checks that every number of a list satisfies `ok`.
fn check_numbers(
    file: &str,
    field: &str,
    values: &[f64],
    ok: impl Fn(f64) -> bool,
    rule: &str,
) -> Result<(), DefinitionError> {
    for (i, &v) in values.iter().enumerate() {
        if !(v.is_finite() && ok(v)) {
            return Err(field_error(file, &format!("{field}[{i}]"), v, rule));
        }
    }
    Ok(())
}

impl StudyFile {
    /// Validates the file for the full (`quick = false`) or the quick study.
    pub fn validate(&self, file: &str, quick: bool) -> Result<RobustnessStudy, DefinitionError> {
        let (budgets, lists, prefix) = if quick {
            (&self.quick.budgets, &self.quick.scenarios, "quick.")
        } else {
            (&self.budgets, &self.scenarios, "")
        };
        // Both sections are checked, so a bad quick section is found by the full run too.
        check_lists(file, &self.scenarios, "scenarios")?;
        check_lists(file, &self.quick.scenarios, "quick.scenarios")?;
        check_budgets(file, &self.budgets, "budgets")?;
        check_budgets(file, &self.quick.budgets, "quick.budgets")?;
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(field_error(file, field, v, "must be > 0"))
            }
        };
        Ok(RobustnessStudy {
            criterion: parse_field(file, "criterion", &self.criterion)?,
            schedule_optimiser: parse_field(file, "schedule_optimiser", &self.schedule_optimiser)?,
            road_design_case: parse_field(file, "road_design_case", &self.road_design_case)?,
            design_speed_kmh: positive("design_speed_kmh", self.design_speed_kmh)?,
            nominal_driver_mass_kg: positive(
                "nominal_driver_mass_kg",
                self.nominal_driver_mass_kg,
            )?,
            end_stop_m: positive("end_stop_m", self.end_stop_m)?,
            road_seed: self.road_seed,
            designs: parse_list(file, "designs", &self.designs, str::parse)?,
            budgets: budgets.clone(),
            bumps: parse_list(
                file,
                &format!("{prefix}scenarios.bumps"),
                &lists.bumps,
                str::parse,
            )?,
            speeds_kmh: lists.speeds_kmh.clone(),
            arrival_shifts_s: lists.arrival_shifts_s.clone(),
            height_factors: lists.height_factors.clone(),
            driver_masses_kg: lists.driver_masses_kg.clone(),
            road_classes: parse_list(
                file,
                &format!("{prefix}scenarios.road_classes"),
                &lists.road_classes,
                str::parse,
            )?,
            road_speeds_kmh: lists.road_speeds_kmh.clone(),
            road_length_m: lists.road_length_m,
        })
    }
}

/// Parses the name `text` of field `field`, quoting it in the error.
fn parse_field<T: FromStr<Err = String>>(
    file: &str,
    field: &str,
    text: &str,
) -> Result<T, DefinitionError> {
    text.parse()
        .map_err(|e: String| field_error(file, field, format!("'{text}'"), &e))
}

/// Checks that every budget of section `p` is at least one simulation.
fn check_budgets(file: &str, b: &Budgets, p: &str) -> Result<(), DefinitionError> {
    for (name, v) in [
        ("passive", b.passive),
        ("schedule", b.schedule),
        ("gains", b.gains),
    ] {
        if !(v.is_finite() && v >= 1.0) {
            return Err(field_error(file, &format!("{p}.{name}"), v, "must be ≥ 1"));
        }
    }
    Ok(())
}

/// Checks the numbers and names of one scenario section.
fn check_lists(file: &str, l: &ScenarioLists, p: &str) -> Result<(), DefinitionError> {
    parse_list(file, &format!("{p}.bumps"), &l.bumps, Bump::from_str)?;
    parse_list(
        file,
        &format!("{p}.road_classes"),
        &l.road_classes,
        RoadClass::from_str,
    )?;
    let speed_rule = "a speed must be > 0 and ≤ 120 km/h";
    check_numbers(
        file,
        &format!("{p}.speeds_kmh"),
        &l.speeds_kmh,
        |v| v > 0.0 && v <= 120.0,
        speed_rule,
    )?;
    check_numbers(
        file,
        &format!("{p}.road_speeds_kmh"),
        &l.road_speeds_kmh,
        |v| v > 0.0 && v <= 120.0,
        speed_rule,
    )?;
    check_numbers(
        file,
        &format!("{p}.arrival_shifts_s"),
        &l.arrival_shifts_s,
        |v| v.abs() <= 0.3,
        "a shift must lie in [−0.3, 0.3] s",
    )?;
    check_numbers(
        file,
        &format!("{p}.height_factors"),
        &l.height_factors,
        |v| v > 0.0 && v <= 3.0,
        "must lie in (0, 3]",
    )?;
    check_numbers(
        file,
        &format!("{p}.driver_masses_kg"),
        &l.driver_masses_kg,
        |v| (30.0..=200.0).contains(&v),
        "must lie in [30, 200] kg",
    )?;
    if !(l.road_length_m.is_finite() && l.road_length_m >= 20.0 && l.road_length_m <= 5000.0) {
        return Err(field_error(
            file,
            &format!("{p}.road_length_m"),
            l.road_length_m,
            "must lie in [20, 5000] m",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_study_is_valid_in_both_modes() {
        let full = RobustnessStudy::default_study(false).unwrap();
        assert_eq!(full.speeds_kmh, vec![5.0, 7.5, 10.0, 12.5, 15.0, 20.0]);
        assert_eq!(
            full.road_classes,
            vec![RoadClass::A, RoadClass::B, RoadClass::C]
        );
        assert_eq!(full.designs.len(), 7);
        let quick = RobustnessStudy::default_study(true).unwrap();
        assert!(quick.budgets.schedule < full.budgets.schedule);
    }

    fn with(from: &str, to: &str) -> String {
        assert!(DEFAULT_STUDY_TOML.contains(from), "{from}");
        DEFAULT_STUDY_TOML.replacen(from, to, 1)
    }

    #[test]
    fn bad_files_name_file_field_and_value() {
        let cases = [
            (
                with("\"skyhook\"", "\"skyhok\""),
                "field 'designs[4]' = 'skyhok'",
            ),
            (
                with("speeds_kmh = [5.0", "speeds_kmh = [-5.0"),
                "field 'scenarios.speeds_kmh[0]' = -5",
            ),
            (
                with("road_classes = [\"A\"", "road_classes = [\"D\""),
                "field 'scenarios.road_classes[0]' = 'D'",
            ),
        ];
        for (text, want) in cases {
            let e = RobustnessStudy::from_toml(&text, "x.toml", false)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.toml: ") && e.contains(want), "{e}");
        }
    }
}
