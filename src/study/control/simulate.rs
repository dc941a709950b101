//! The seams of the control study to the layers below: a controller built by name for a
//! scenario (the sampled laws of `control::laws`, LQR and MPC of `control::build`), its
//! sampled run through the actuator, and the admissible limit, replayed as a controller
//! through the same sampling and actuator.

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::scenario::Prepared;
use crate::control::build::{self, ControlContext, SeatDesign};
use crate::control::laws::{self, LawDesign, Passive};
use crate::control::policy::{
    forecast_len, FeatureTracker, PolicyController, PolicyFile, PolicyNetwork,
};
use crate::objective::CriterionKind;
use crate::simulation::controlled::{simulate_controlled_on_road, ControlSettings, ControlledRun};
use crate::simulation::controller::{Controller, Measurement, SeatCommand};
use crate::simulation::seat::SeatSchedule;
use crate::study::error::{Result, StudyError};
use crate::study::limit::admissible::{admissible_limit, AdmissibleLimit, CommandSchedule};
use crate::study::robustness::designs::{damping_bounds, DesignSet};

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

/// The study's (control period, actuator lag), s.
pub fn actuator(study: &ControlStudy) -> (f64, f64) {
    (
        study.sampling.control_period_ms * 1e-3,
        study.sampling.actuator_lag_ms * 1e-3,
    )
}

/// The designs of a design case as the sampled laws take them.
fn law_design(set: &DesignSet, prepared: &Prepared<'_>, design_speed: f64) -> Result<LawDesign> {
    Ok(LawDesign {
        passive: passive(set),
        schedule: Some(set.time_schedule()?),
        design_arrival: prepared.timing.0,
        design_speed,
        skyhook: set.skyhook,
        groundhook: set.groundhook,
        hybrid: set.hybrid,
        damping_bounds: damping_bounds(),
    })
}

/// The design case's passive optimum.
fn passive(set: &DesignSet) -> SeatCommand {
    SeatCommand {
        stiffness: set.passive.0,
        damping: set.passive.1,
    }
}

/// The seat's suspended mass (seat body with its driver) in the prepared scenario, kg.
fn seat_mass(prepared: &Prepared<'_>) -> Result<f64> {
    let model = prepared.manoeuvre.model;
    let seat = model.seat.as_ref().ok_or(StudyError::NoSeat)?;
    Ok(model.bodies[seat.body].inertia.mass)
}

/// The learned policy's feature tracker for `criterion` on the prepared scenario, around the
/// design case's passive seat, with the scenario's suspended mass and causal floor forecast
/// (the MPC's).
pub fn policy_tracker(
    study: &ControlStudy,
    criterion: CriterionKind,
    set: &DesignSet,
    prepared: &Prepared<'_>,
) -> Result<FeatureTracker> {
    let model = prepared.manoeuvre.model;
    let seat_mass = seat_mass(prepared)?;
    let step = study.preview_controllers.prediction_step;
    let forecast = build::causal_forecast(
        model,
        &study.preview_controllers,
        seat_mass,
        forecast_len(step),
    )?;
    FeatureTracker::new(
        (passive(set), criterion, seat_mass),
        actuator(study),
        forecast,
    )
    .map_err(|e| StudyError::Design(format!("controller policy: {e}")))
}

/// The controller `kind` for `criterion` on the prepared scenario; `true_floor` (record step,
/// the cabin floor's acceleration from t = 0) is what `mpc-oracle` is handed.
pub fn build_controller(
    kind: ControllerKind,
    study: &ControlStudy,
    criterion: CriterionKind,
    set: &DesignSet,
    prepared: &Prepared<'_>,
    true_floor: Option<(f64, Vec<f64>)>,
) -> Result<Box<dyn Controller>> {
    let refused = |e: String| StudyError::Design(format!("controller {kind}: {e}"));
    if kind == ControllerKind::Reference {
        return Ok(Box::new(Passive(SeatCommand {
            stiffness: set.reference.0,
            damping: set.reference.1,
        })));
    }
    if kind == ControllerKind::Policy {
        let file = PolicyFile::read(&study.policy_file)?;
        let network = PolicyNetwork::new(file)?;
        // Past road samples reused between calls (the features to the last digits of the
        // dataset's, which reads them anew: docs/policy.md#real-time).
        let tracker = policy_tracker(study, criterion, set, prepared)?.reusing_past();
        return Ok(Box::new(PolicyController::new(network, tracker)));
    }
    if laws::NAMES.contains(&kind.name()) {
        let design = law_design(set, prepared, study.base.design_speed_kmh / 3.6)?;
        return laws::by_name(kind.name(), &design).map_err(refused);
    }
    let model = prepared.manoeuvre.model;
    let bounds = ControlSettings::default();
    let ctx = ControlContext {
        model,
        seat: SeatDesign {
            seat_mass: seat_mass(prepared)?,
            stiffness_bounds: bounds.stiffness_bounds,
            damping_bounds: bounds.damping_bounds,
            nominal: passive(set),
            travel: study.base.end_stop_m,
            control_period: study.sampling.control_period_ms * 1e-3,
            actuator_lag: study.sampling.actuator_lag_ms * 1e-3,
            criterion,
        },
        true_floor,
    };
    Ok(build::build_controller(
        kind.name(),
        &ctx,
        &study.preview_controllers,
    )?)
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

/// The admissible limit on `prepared` (a scenario prepared with the limit's integration) for
/// `criterion`, from the design case's passive optimum.
pub fn solve_admissible_limit(
    study: &ControlStudy,
    prepared: &Prepared<'_>,
    criterion: CriterionKind,
    set: &DesignSet,
) -> Result<AdmissibleLimit> {
    let start = SeatSchedule::constant(set.passive.0, set.passive.1);
    admissible_limit(&prepared.manoeuvre, criterion, &start, &study.admissible)
}

/// The admissible limit's command schedule replayed on the sampled interface: each period's
/// command as the limit chose it, held and lagged by the same actuator as every controller.
pub struct LimitReplay(pub CommandSchedule);

impl Controller for LimitReplay {
    fn name(&self) -> &str {
        "limit"
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        self.0.command(m.time)
    }
}
