//! The scenarios of the control study (docs/control.md#the-control-study): the robustness
//! study's (speed, bump arrival, bump height, driver mass, ISO 8608 roads) and the CSV roads
//! given on the command line, each with the vehicle and road it runs on.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::definition::ControlStudy;
use crate::model::Model;
use crate::simulation::manoeuvre::{front_contact_x, step_for_speed, Manoeuvre, ManoeuvreSettings};
use crate::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
use crate::simulation::road::{BumpShape, HeightProfile};
use crate::simulation::roads::Road;
use crate::study::error::Result;
use crate::study::limit::admissible::limit_manoeuvre_settings;
use crate::study::robustness::definition::Bump;
use crate::study::robustness::designs::bump_shape;
use crate::study::robustness::scenario::{
    self as robustness_scenario, design_manoeuvre_settings, scaled, scenario_model, DESIGN_DURATION,
};

/// The group a scenario belongs to (one table and figure panel each).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    /// Speed off the design speed.
    Speed,
    /// Bump arrival time off the design.
    Arrival,
    /// Bump height scaled.
    Height,
    /// Driver mass off the nominal.
    Driver,
    /// ISO 8608 random road.
    RandomRoad,
    /// A CSV road from the command line.
    CsvRoad,
}

impl Group {
    /// Every group, in table order, with its title.
    pub const ALL: [(Group, &'static str); 6] = [
        (Group::Speed, "Speed"),
        (Group::Arrival, "Bump arrival time"),
        (Group::Height, "Bump height"),
        (Group::Driver, "Driver mass"),
        (Group::RandomRoad, "ISO 8608 random roads"),
        (Group::CsvRoad, "CSV roads"),
    ];

    /// Whether the admissible limit is computed on this group's scenarios (not on the long
    /// random roads, where it is too costly).
    pub fn has_limit(self) -> bool {
        self != Group::RandomRoad
    }
}

/// A CSV road given on the command line (`--road FILE.csv --speed KMH`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CsvRoad {
    /// The height profile (x, h) in world coordinates, as `study simulate` reads it.
    pub path: PathBuf,
    /// Speed, km/h.
    pub speed_kmh: f64,
}

/// One scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Id (file names, tables).
    pub id: String,
    /// Group.
    pub group: Group,
    /// The bump (None on a random or CSV road).
    pub bump: Option<Bump>,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Arrival shift of the bump, s (positive: later).
    pub arrival_shift_s: f64,
    /// Bump height factor.
    pub height_factor: f64,
    /// Driver mass, kg.
    pub driver_mass_kg: f64,
    /// Random road class.
    pub road_class: Option<RoadClass>,
    /// The CSV road.
    pub road_file: Option<PathBuf>,
}

/// Every scenario of the study, in table order: the robustness study's, then the CSV roads.
pub fn scenarios(study: &ControlStudy, roads: &[CsvRoad]) -> Vec<Scenario> {
    let mut out: Vec<Scenario> = robustness_scenario::scenarios(&study.base)
        .into_iter()
        .map(|s| Scenario {
            id: s.id,
            group: match s.group {
                robustness_scenario::Group::Speed => Group::Speed,
                robustness_scenario::Group::Arrival => Group::Arrival,
                robustness_scenario::Group::Height => Group::Height,
                robustness_scenario::Group::Driver => Group::Driver,
                robustness_scenario::Group::RandomRoad => Group::RandomRoad,
            },
            bump: s.bump,
            speed_kmh: s.speed_kmh,
            arrival_shift_s: s.arrival_shift_s,
            height_factor: s.height_factor,
            driver_mass_kg: s.driver_mass_kg,
            road_class: s.road_class,
            road_file: None,
        })
        .collect();
    for r in roads {
        let stem = Road::ProfileFile(r.path.clone()).short_name();
        out.push(Scenario {
            id: format!("csv-{stem}-{}", r.speed_kmh),
            group: Group::CsvRoad,
            bump: None,
            speed_kmh: r.speed_kmh,
            arrival_shift_s: 0.0,
            height_factor: 1.0,
            driver_mass_kg: study.base.nominal_driver_mass_kg,
            road_class: None,
            road_file: Some(r.path.clone()),
        });
    }
    out
}

impl Scenario {
    /// Whether it is a design case: a bump at the design speed in the speed group (nominal
    /// driver, no shift, nominal height).
    pub fn is_design_case(&self, study: &ControlStudy) -> bool {
        self.group == Group::Speed && self.speed_kmh == study.base.design_speed_kmh
    }

    /// The design case whose designs run here: its bump, else the study's road design case.
    pub fn design_case(&self, study: &ControlStudy) -> Bump {
        self.bump.unwrap_or(study.base.road_design_case)
    }
}

/// The vehicle of a scenario.
pub fn model(study: &ControlStudy, s: &Scenario) -> Result<Model> {
    scenario_model(
        s.speed_kmh,
        s.driver_mass_kg,
        study.base.nominal_driver_mass_kg,
    )
}

/// A scenario's prepared manoeuvre and, on a random road, the road it runs on instead of the
/// manoeuvre's own profile.
pub struct Prepared<'m> {
    /// The manoeuvre (vehicle, initial state, grid, its own road).
    pub manoeuvre: Manoeuvre<'m>,
    /// The ISO 8608 road, where the scenario has one.
    pub random_road: Option<TwoTrackRoad>,
    /// Scored window [t_start, t_end], s.
    pub window: (f64, f64),
    /// For a bump: (design-case arrival time, this scenario's, v₀/v), the distance
    /// schedule's time mapping about the front tyres' arrival at the bump's leading edge.
    pub timing: (f64, f64, f64),
}

/// How a scenario is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integration {
    /// As the robustness study: the design case's integrator at the speed's step.
    Study,
    /// As the admissible limit needs it: frozen-mass RK4 at 1.25 ms (a divisor of T_c).
    Limit,
}

/// Prepares the scenario `s` on `model` (as the robustness study does: the design case's
/// settings, the speed's step or the limit's integration, the stable integrator).
pub fn prepare<'m>(
    study: &ControlStudy,
    s: &Scenario,
    model: &'m Model,
    integration: Integration,
) -> Result<Prepared<'m>> {
    if let Some(bump) = s.bump {
        let shape = scaled(bump_shape(bump), s.height_factor);
        return prepare_bump(
            study,
            shape,
            (s.speed_kmh, s.arrival_shift_s),
            model,
            integration,
        );
    }
    if let Some(path) = &s.road_file {
        let settings = ManoeuvreSettings {
            step: integration_step(s.speed_kmh, integration),
            duration: study.csv_road_duration_s,
            ..base_settings(integration)
        };
        let manoeuvre = Manoeuvre::new(model, &Road::ProfileFile(path.clone()), &settings)?
            .with_stable_integrator();
        return Ok(Prepared {
            manoeuvre,
            random_road: None,
            window: (0.0, settings.duration),
            timing: (0.0, 0.0, 1.0),
        });
    }
    let class = s.road_class.expect("a random road scenario has a class");
    let road = (class, study.base.road_seed, study.base.road_length_m);
    prepare_random_road(road, s.speed_kmh, model, integration)
}

/// The design case's manoeuvre settings as `integration` needs them.
fn base_settings(integration: Integration) -> ManoeuvreSettings {
    let base = design_manoeuvre_settings();
    match integration {
        Integration::Study => base,
        Integration::Limit => limit_manoeuvre_settings(base.duration),
    }
}

/// The integration step at `speed_kmh` for `integration`.
fn integration_step(speed_kmh: f64, integration: Integration) -> f64 {
    match integration {
        Integration::Study => step_for_speed(speed_kmh),
        Integration::Limit => base_settings(integration).step,
    }
}

/// A bump of any `shape` at (speed km/h, arrival shift s) on `model`, prepared as the
/// study's bump scenarios are (the design case's settings, the duration stretched at lower
/// speeds, the bump moved by the shift).
pub fn prepare_bump<'m>(
    study: &ControlStudy,
    shape: BumpShape,
    (speed_kmh, arrival_shift_s): (f64, f64),
    model: &'m Model,
    integration: Integration,
) -> Result<Prepared<'m>> {
    let v = speed_kmh / 3.6;
    let v0 = study.base.design_speed_kmh / 3.6;
    let base = base_settings(integration);
    let settings = ManoeuvreSettings {
        step: integration_step(speed_kmh, integration),
        duration: (DESIGN_DURATION * v0 / v).max(DESIGN_DURATION),
        bump_distance: base.bump_distance + v * arrival_shift_s,
        ..base.clone()
    };
    let manoeuvre = Manoeuvre::with_bump(model, shape, &settings)?.with_stable_integrator();
    Ok(Prepared {
        manoeuvre,
        random_road: None,
        window: (0.0, settings.duration),
        timing: (base.bump_distance / v0, settings.bump_distance / v, v0 / v),
    })
}

/// An ISO 8608 road (class, seed, length m) at `speed_kmh` on `model`, prepared as the
/// study's random-road scenarios are.
pub fn prepare_random_road(
    (class, seed, length_m): (RoadClass, u64, f64),
    speed_kmh: f64,
    model: &Model,
    integration: Integration,
) -> Result<Prepared<'_>> {
    let v = speed_kmh / 3.6;
    let flat = HeightProfile::flat(-20.0, 20.0)?;
    let lead = 2.0; // m from the front tyres to the road's start
    let settings = ManoeuvreSettings {
        step: integration_step(speed_kmh, integration),
        duration: (lead + length_m - 1.0) / v,
        ..base_settings(integration)
    };
    let manoeuvre = Manoeuvre::on_profile(model, &flat, &settings)?.with_stable_integrator();
    let x0 = front_contact_x(model, &flat, &manoeuvre.initial)? + lead;
    let road_settings = IsoRoadSettings::new(class, seed, x0, length_m);
    let road = TwoTrackRoad::iso8608(&road_settings)?;
    // Scored once the fade-in has passed under the rear axle too (wheelbase < 6 m).
    let window = ((lead + road_settings.ramp_in + 6.0) / v, settings.duration);
    Ok(Prepared {
        manoeuvre,
        random_road: Some(road),
        window,
        timing: (0.0, 0.0, 1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenarios_are_the_robustness_study_s_then_the_csv_roads() {
        let study = ControlStudy::default_study(false).unwrap();
        let roads = [CsvRoad {
            path: PathBuf::from("roads/pothole.csv"),
            speed_kmh: 30.0,
        }];
        let all = scenarios(&study, &roads);
        // 2 bumps × (6 speeds + 4 shifts + 2 heights + 2 drivers) + 3 classes × 3 speeds + 1.
        assert_eq!(all.len(), 2 * 14 + 9 + 1);
        let last = all.last().unwrap();
        assert_eq!(last.id, "csv-pothole-30");
        assert_eq!(last.group, Group::CsvRoad);
        assert!(last.group.has_limit() && !Group::RandomRoad.has_limit());
        assert_eq!(last.design_case(&study), Bump::Smooth);
        let ids: std::collections::HashSet<&str> = all.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids.len(), all.len(), "ids are unique");
    }
}
