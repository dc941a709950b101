//! The design case that the robustness, limit and dataset studies share: the paper's two
//! bumps, the built-in vehicle at a speed with a driver mass, the design manoeuvre's settings,
//! and the certified optimum of `studies/best-known.json`
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol), read through
//! [`BestKnownFile::read`].

use crate::error::ModelError;
use crate::model::spec::VehicleSpec;
use crate::model::Model;
use crate::model::{DEFAULT_VEHICLE_NAME, DEFAULT_VEHICLE_TOML};
use crate::objective::variables::VariableSet;
use crate::objective::CriterionKind;
use crate::simulation::manoeuvre::ManoeuvreSettings;
use crate::simulation::road::BumpShape;
use crate::study::certify::BestKnownFile;
use crate::study::error::Result;
use std::path::Path;

/// Duration of the design case, s (docs/design.md#6-initial-state-and-integration).
pub const DESIGN_DURATION: f64 = 3.0;

/// Where a certified optimum may be found (written by the benchmark protocol,
/// docs/design.md#11-certified-optima-and-the-benchmark-protocol).
pub const BEST_KNOWN_FILE: &str = "studies/best-known.json";

pub use crate::simulation::road::Bump;

/// The bump shape of a design case.
pub fn bump_shape(bump: Bump) -> BumpShape {
    bump.shape()
}

/// The built-in vehicle at `speed_kmh` with a driver of `driver_mass_kg` (the seat body's mass
/// changed by the difference to the `nominal_driver_kg` the vehicle file includes, its inertia
/// scaled with the mass).
pub fn scenario_model(
    speed_kmh: f64,
    driver_mass_kg: f64,
    nominal_driver_kg: f64,
) -> Result<Model> {
    let mut spec: VehicleSpec =
        toml::from_str(DEFAULT_VEHICLE_TOML).map_err(|e| ModelError::Parse {
            file: "the built-in vehicle".into(),
            message: e.to_string(),
        })?;
    if let Some(d) = spec.drive.as_mut() {
        d.speed_kmh = speed_kmh;
    }
    let seat_body = spec
        .seat
        .as_ref()
        .map(|s| s.body.clone())
        .unwrap_or_default();
    if let Some(body) = spec.bodies.iter_mut().find(|b| b.name == seat_body) {
        let mass = body.mass + driver_mass_kg - nominal_driver_kg;
        let scale = mass / body.mass;
        body.mass = mass;
        body.inertia.iter_mut().for_each(|i| *i *= scale);
    }
    Ok(Model::from_spec(&spec, DEFAULT_VEHICLE_NAME)?)
}

/// The design case's manoeuvre settings (the default integrator and step, 3 s, bump 1 m
/// ahead); a scenario at another speed takes [`crate::simulation::manoeuvre::step_for_speed`]'s step.
pub fn design_manoeuvre_settings() -> ManoeuvreSettings {
    ManoeuvreSettings {
        duration: DESIGN_DURATION,
        ..ManoeuvreSettings::default()
    }
}

/// The certified 15-node d3 optimum x* of `bump` and `criterion` in [`BEST_KNOWN_FILE`], if
/// the file exists, reads as a best-known file and has that case.
pub fn best_known(bump: Bump, criterion: CriterionKind) -> Option<Vec<f64>> {
    best_known_in(Path::new(BEST_KNOWN_FILE), bump, criterion)
}

/// [`best_known`] from the file at `path`.
pub fn best_known_in(path: &Path, bump: Bump, criterion: CriterionKind) -> Option<Vec<f64>> {
    let file = BestKnownFile::read(path).ok()?;
    file.cases
        .iter()
        .find(|c| {
            c.bump == bump.name()
                && c.criterion == criterion.name()
                && c.variables == VariableSet::D3
        })
        .map(|c| c.x_star.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The repository's best-known file has all four certified d3 optima, 30 values each.
    #[test]
    fn reads_the_certified_d3_optima() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(BEST_KNOWN_FILE);
        for bump in [Bump::Smooth, Bump::Sharp] {
            for criterion in [CriterionKind::Omega1, CriterionKind::Omega2] {
                let x = best_known_in(&path, bump, criterion).expect("a certified optimum");
                assert_eq!(x.len(), 30, "{} {}", bump.name(), criterion.name());
            }
        }
        assert!(best_known_in(
            Path::new("no/such/file.json"),
            Bump::Smooth,
            CriterionKind::Omega1
        )
        .is_none());
    }
}
