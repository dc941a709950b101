//! The seams of the control study to the layers below: a controller built by name for a
//! scenario, its sampled run through the actuator, and the admissible limit.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::scenario::Prepared;
use crate::objective::CriterionKind;
use crate::simulation::controller::Controller;
use crate::simulation::signals::Signals;
use crate::study::error::{Result, StudyError};
use crate::study::robustness::designs::DesignSet;

/// A sampled run: the signals and the controller's own compute per period, s.
pub struct ControlledRun {
    /// Recorded signals.
    pub signals: Signals,
    /// The controller's compute in each period, s.
    pub step_seconds: Vec<f64>,
}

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

/// The controller `kind` for `criterion` on the prepared scenario.
pub fn build_controller(
    kind: ControllerKind,
    _study: &ControlStudy,
    _criterion: CriterionKind,
    _set: &DesignSet,
    _prepared: &Prepared<'_>,
) -> Result<Box<dyn Controller>> {
    Err(StudyError::Results(format!(
        "controller {kind}: not available yet"
    )))
}

/// Runs `controller` on the prepared scenario through the study's sampling and actuator.
pub fn run_controlled(
    _study: &ControlStudy,
    _prepared: &Prepared<'_>,
    _controller: &mut dyn Controller,
) -> Result<ControlledRun> {
    Err(StudyError::Results(
        "the sampled simulation is not available yet".into(),
    ))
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
