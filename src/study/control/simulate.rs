//! The seams of the control study to the layers below: a controller built by name for a
//! scenario, its sampled run through the actuator, and the admissible limit.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::scenario::Prepared;
use crate::control::laws::{self, LawDesign, Passive};
use crate::objective::CriterionKind;
use crate::simulation::controlled::{simulate_controlled_on_road, ControlSettings, ControlledRun};
use crate::simulation::controller::{Controller, SeatCommand};
use crate::simulation::signals::Signals;
use crate::study::error::{Result, StudyError};
use crate::study::robustness::designs::{damping_bounds, DesignSet};

/// The admissible limit's replay and how its solver ended.
pub struct LimitRun {
    /// Its full-vehicle signals.
    pub signals: Signals,
    /// How it ended.
    pub status: String,
}

/// The controllers' settings in the run files' key.
pub fn settings_key() -> String {
    String::new()
}

/// The limit's settings in the limit files' key.
pub fn limit_settings_key() -> String {
    String::new()
}

/// The sampled interface's settings of the study (the paper's bounds).
pub fn control_settings(study: &ControlStudy) -> ControlSettings {
    let s = &study.sampling;
    ControlSettings {
        control_period: s.control_period_ms * 1e-3,
        actuator_time_constant: s.actuator_lag_ms * 1e-3,
        preview_range: s.preview_range_m,
        preview_spacing: s.preview_spacing_m,
        preview_noise_std: s.preview_noise_m,
        ..ControlSettings::default()
    }
}

/// The designs of a design case as the sampled laws take them.
fn law_design(set: &DesignSet, prepared: &Prepared<'_>, design_speed: f64) -> Result<LawDesign> {
    Ok(LawDesign {
        passive: SeatCommand {
            stiffness: set.passive.0,
            damping: set.passive.1,
        },
        schedule: Some(set.time_schedule()?),
        design_arrival: prepared.timing.0,
        design_speed,
        skyhook: set.skyhook,
        groundhook: set.groundhook,
        hybrid: set.hybrid,
        damping_bounds: damping_bounds(),
    })
}

/// The controller `kind` for `criterion` on the prepared scenario.
pub fn build_controller(
    kind: ControllerKind,
    study: &ControlStudy,
    _criterion: CriterionKind,
    set: &DesignSet,
    prepared: &Prepared<'_>,
) -> Result<Box<dyn Controller>> {
    let refused = |e: String| StudyError::Design(format!("controller {kind}: {e}"));
    match kind {
        ControllerKind::Reference => Ok(Box::new(Passive(SeatCommand {
            stiffness: set.reference.0,
            damping: set.reference.1,
        }))),
        k if laws::NAMES.contains(&k.name()) => {
            let design = law_design(set, prepared, study.base.design_speed_kmh / 3.6)?;
            laws::by_name(k.name(), &design).map_err(refused)
        }
        _ => Err(refused("not available in this build".into())),
    }
}

/// Runs `controller` on the prepared scenario through the study's sampling and actuator.
pub fn run_controlled(
    study: &ControlStudy,
    prepared: &Prepared<'_>,
    controller: &mut dyn Controller,
) -> Result<ControlledRun> {
    let settings = control_settings(study);
    let m = &prepared.manoeuvre;
    Ok(match &prepared.random_road {
        Some(road) => simulate_controlled_on_road(m, road, controller, &settings)?,
        None => m.simulate_controlled(controller, &settings)?,
    })
}

/// The admissible limit on the prepared scenario for `criterion`.
pub fn solve_admissible_limit(
    _study: &ControlStudy,
    _prepared: &Prepared<'_>,
    _criterion: CriterionKind,
) -> Result<LimitRun> {
    Err(StudyError::Results(
        "the admissible limit is not available yet".into(),
    ))
}
