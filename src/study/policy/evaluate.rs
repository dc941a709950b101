//! A policy on one case outside the control study (the Python package's
//! `seatopt.evaluate_policy`): a bump at a speed for a criterion, the policy beside the
//! reference seat and skyhook (and, if asked, the MPC it imitates), run and scored exactly as
//! `study control` runs them.

use std::path::PathBuf;

use crate::objective::CriterionKind;
use crate::study::control::controllers::ControllerKind;
use crate::study::control::definition::ControlStudy;
use crate::study::control::design_set;
use crate::study::control::results::RunResult;
use crate::study::control::run::run_scenario;
use crate::study::control::scenario::{Group, Scenario};
use crate::study::error::Result;
use crate::study::robustness::definition::Bump;

/// One case for [`evaluate_policy`].
#[derive(Clone, Debug)]
pub struct PolicyCase {
    /// The policy file.
    pub policy: PathBuf,
    /// The bump.
    pub bump: Bump,
    /// The criterion.
    pub criterion: CriterionKind,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Whether the MPC runs too (about 1–2 s of CPU per simulated second).
    pub with_mpc: bool,
    /// The quick control study's designs (small budgets: seconds, not a minute; tests).
    pub quick: bool,
    /// A results folder whose `designs/<bump>_<criterion>.json` holds the design sets (as
    /// `study control` and `study dataset --source mpc` write them); a missing one is
    /// optimised and written there (about a minute).
    pub folder: PathBuf,
}

/// Runs the policy on `case` beside the reference seat and skyhook (and MPC).
pub fn evaluate_policy(case: &PolicyCase) -> Result<RunResult> {
    let mut study = ControlStudy::default_study(case.quick)?;
    study.policy_file = case.policy.clone();
    study.controllers = vec![ControllerKind::Reference, ControllerKind::Skyhook];
    if case.with_mpc {
        study.controllers.push(ControllerKind::Mpc);
    }
    study.controllers.push(ControllerKind::Policy);
    let set = design_set(&study, case.bump, case.criterion, &case.folder)?;
    let scenario = Scenario {
        id: format!("{}-{}", case.bump.name(), case.speed_kmh),
        group: Group::Speed,
        bump: Some(case.bump),
        speed_kmh: case.speed_kmh,
        arrival_shift_s: 0.0,
        height_factor: 1.0,
        driver_mass_kg: study.base.nominal_driver_mass_kg,
        road_class: None,
        road_file: None,
    };
    run_scenario(&study, &scenario, case.criterion, &set, "")
}
