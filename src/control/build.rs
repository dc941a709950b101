//! Controllers by name (`lqr-clipped`, `lqr-preview-clipped`, `mpc`, `mpc-oracle`): one
//! constructor that the control study and `study simulate --controller` call, its settings
//! (one flat struct with documented defaults) and the scenario data a controller needs.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use super::floor::{FirForecast, FloorForecast, RecordedFloor};
use super::identify::{identify, FloorModel, IdentificationSettings};
use super::lqr::{Lqr, LqrSetup, StiffnessMode};
use super::mpc::{Mpc, MpcCost, MpcSetup};
use crate::error::{SettingsError, SimulationError};
use crate::model::Model;
use crate::objective::CriterionKind;
use crate::simulation::controller::{Controller, SeatCommand};

/// The controller names this module builds.
pub const CONTROLLER_NAMES: [&str; 4] = ["lqr-clipped", "lqr-preview-clipped", "mpc", "mpc-oracle"];

/// What the scenario gives a controller.
#[derive(Clone, Debug)]
pub struct ControlContext<'a> {
    /// The vehicle at the scenario's speed and driver (the floor forecast is identified on
    /// it; it is never simulated over the scenario's road).
    pub model: &'a Model,
    /// The seat the controllers are designed for (the nominal seat: the reference or the
    /// passive optimum; the criterion: the study's).
    pub seat: SeatDesign,
    /// The true floor acceleration under the seat, (record step s, values from t = 0):
    /// only `mpc-oracle` reads it.
    pub true_floor: Option<(f64, Vec<f64>)>,
}

/// Settings of the controllers (defaults in brackets; `validate` checks them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSettings {
    /// Prediction / forecast step Δ, s [0.01].
    pub prediction_step: f64,
    /// MPC horizon, s [0.6] (0.5–1.5 s).
    pub horizon: f64,
    /// MPC blocks of one step at the start of the horizon \[4\].
    pub fine_blocks: usize,
    /// MPC prediction steps per block after them \[4\].
    pub coarse_block_steps: usize,
    /// Margin kept inside the end stops' travel, m [0.005].
    pub travel_margin: f64,
    /// Weight β of the mean square beside Ω1's peak terms [0.1].
    pub mean_square_weight: f64,
    /// Peak rows only where |ā_k| ≥ this fraction of its lobe's peak [0.5].
    pub peak_row_fraction: f64,
    /// Peak variables of the MPC (lobes in the horizon; later ones share the last) \[6\].
    pub lobes: usize,
    /// Acceleration floor ε of the weights, m/s² [0.3].
    pub weight_floor: f64,
    /// Terminal weight on the travel and relative velocity at the horizon's end \[0\].
    pub terminal_time: f64,
    /// Levenberg weight of the subproblem, relative to the Hessian's mean diagonal [1e-4].
    pub regularisation: f64,
    /// QP tolerance [1e-4].
    pub qp_tolerance: f64,
    /// QP iteration cap \[15\].
    pub qp_max_iterations: usize,
    /// MPC trust region per iteration, as a fraction of each control's range [0.3].
    pub trust_radius: f64,
    /// Correction time τ_c of the forecast's measured error, s [0.05].
    pub correction_time: f64,
    /// LQR travel weight frequency f_z, Hz [1.0].
    pub lqr_travel_frequency: f64,
    /// LQR relative-velocity weight frequency f_v, Hz [0.5].
    pub lqr_velocity_frequency: f64,
    /// LQR floor-velocity decay time T_f, s [1.0].
    pub lqr_floor_velocity_time: f64,
    /// LQR preview length, s [1.0].
    pub lqr_preview: f64,
    /// LQR stiffness switched (true) or nominal (false) [false].
    pub lqr_switched_stiffness: bool,
    /// Memory of the identified FIR beyond the wheelbase's delay, s [1.5].
    pub identification_settling: f64,
    /// Simulated time of the identification run, s \[40\].
    pub identification_duration: f64,
    /// The identified FIR's input: the front tyre's wheel path over the road (true) or the
    /// road height under the axle (false) [true]
    /// (docs/control.md#the-floor-forecast-and-its-error).
    pub identification_wheel_path: bool,
    /// Largest bump heights of the identification roads, m, increasing [0.10, 0.16]: one FIR
    /// per height, each forecast using the first that covers the road in its window.
    pub identification_heights: Vec<f64>,
}

impl Default for ControlSettings {
    fn default() -> Self {
        ControlSettings {
            prediction_step: 0.01,
            horizon: 0.6,
            fine_blocks: 4,
            coarse_block_steps: 4,
            travel_margin: 0.005,
            mean_square_weight: 0.1,
            peak_row_fraction: 0.5,
            lobes: 6,
            weight_floor: 0.3,
            terminal_time: 0.0,
            regularisation: 1e-4,
            qp_tolerance: 1e-4,
            qp_max_iterations: 15,
            trust_radius: 0.3,
            correction_time: 0.05,
            lqr_travel_frequency: 1.0,
            lqr_velocity_frequency: 0.5,
            lqr_floor_velocity_time: 1.0,
            lqr_preview: 1.0,
            lqr_switched_stiffness: false,
            identification_settling: 1.5,
            identification_duration: 40.0,
            identification_wheel_path: true,
            identification_heights: vec![0.10, 0.16],
        }
    }
}

impl ControlSettings {
    /// Checks every field; the error names it and its value.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = [
            ("prediction_step", self.prediction_step),
            ("mean_square_weight", self.mean_square_weight),
            ("weight_floor", self.weight_floor),
            ("qp_tolerance", self.qp_tolerance),
            ("trust_radius", self.trust_radius),
            ("lqr_floor_velocity_time", self.lqr_floor_velocity_time),
            ("identification_settling", self.identification_settling),
            ("identification_duration", self.identification_duration),
        ];
        for (field, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SettingsError::new(
                    format!("control.{field}"),
                    v,
                    "must be positive",
                ));
            }
        }
        let non_negative = [
            ("travel_margin", self.travel_margin),
            ("peak_row_fraction", self.peak_row_fraction),
            ("terminal_time", self.terminal_time),
            ("regularisation", self.regularisation),
            ("correction_time", self.correction_time),
            ("lqr_travel_frequency", self.lqr_travel_frequency),
            ("lqr_velocity_frequency", self.lqr_velocity_frequency),
            ("lqr_preview", self.lqr_preview),
        ];
        for (field, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SettingsError::new(
                    format!("control.{field}"),
                    v,
                    "must be ≥ 0",
                ));
            }
        }
        if !(0.5..=1.5).contains(&self.horizon) {
            return Err(SettingsError::new(
                "control.horizon",
                self.horizon,
                "must lie in [0.5, 1.5] s",
            ));
        }
        if self.horizon < 2.0 * self.prediction_step {
            return Err(SettingsError::new(
                "control.prediction_step",
                self.prediction_step,
                "must be at most half the horizon",
            ));
        }
        if self.coarse_block_steps == 0 || self.qp_max_iterations == 0 {
            return Err(SettingsError::new(
                "control.coarse_block_steps / qp_max_iterations",
                format!("{} / {}", self.coarse_block_steps, self.qp_max_iterations),
                "must be at least 1",
            ));
        }
        let heights = &self.identification_heights;
        if heights.is_empty()
            || heights.iter().any(|h| !(h.is_finite() && *h > 0.0))
            || heights.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(SettingsError::new(
                "control.identification_heights",
                format!("{heights:?}"),
                "must be one or more positive heights, increasing",
            ));
        }
        Ok(())
    }
}

/// The floor model of `model` at its speed on the first (lowest) of the identification
/// heights ([`identified_floor_at`]).
pub fn identified_floor(
    model: &Model,
    settings: &ControlSettings,
    seat_mass: f64,
) -> Result<Arc<FloorModel>, SimulationError> {
    let first = settings
        .identification_heights
        .first()
        .copied()
        .unwrap_or(0.10);
    identified_floor_at(model, settings, seat_mass, first)
}

/// The causal forecast of `model` for horizons of `len` points: the bank of floor models,
/// one per identification height.
pub fn causal_forecast(
    model: &Model,
    settings: &ControlSettings,
    seat_mass: f64,
    len: usize,
) -> Result<FirForecast, SimulationError> {
    let mut forecast = FirForecast::new(
        (*identified_floor(model, settings, seat_mass)?).clone(),
        len,
        settings.correction_time,
    );
    for &height in settings.identification_heights.iter().skip(1) {
        let band = identified_floor_at(model, settings, seat_mass, height)?;
        forecast = forecast
            .with_band((*band).clone())
            .map_err(SimulationError::Input)?;
    }
    Ok(forecast)
}

/// The floor model of `model` at its speed, identified on bumps up to `max_height`, once per
/// (speed, seat mass, height, settings) in this process and shared.
pub fn identified_floor_at(
    model: &Model,
    settings: &ControlSettings,
    seat_mass: f64,
    max_height: f64,
) -> Result<Arc<FloorModel>, SimulationError> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<FloorModel>>>> = OnceLock::new();
    let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
    let key = format!(
        "{speed:e}/{seat_mass:e}/{max_height:e}/{}/{}/{}/{}/{}",
        settings.prediction_step,
        settings.identification_settling,
        settings.identification_duration,
        settings.identification_wheel_path,
        model.dof()
    );
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(found) = cache.lock().map_err(|_| poisoned())?.get(&key) {
        return Ok(found.clone());
    }
    let id = IdentificationSettings {
        step: settings.prediction_step,
        settling: settings.identification_settling,
        duration: settings.identification_duration,
        wheel_path: settings.identification_wheel_path,
        max_height,
        ..IdentificationSettings::default()
    };
    let floor = Arc::new(identify(model, &id)?);
    cache
        .lock()
        .map_err(|_| poisoned())?
        .insert(key, floor.clone());
    Ok(floor)
}

fn poisoned() -> SimulationError {
    SimulationError::Input("the floor-model cache was poisoned by a panic".into())
}

/// The controller called `name` for the scenario `ctx` with `settings`.
pub fn build_controller(
    name: &str,
    ctx: &ControlContext<'_>,
    settings: &ControlSettings,
) -> Result<Box<dyn Controller>, SimulationError> {
    settings.validate()?;
    let causal = |len: usize| -> Result<Box<dyn FloorForecast>, SimulationError> {
        Ok(Box::new(causal_forecast(
            ctx.model,
            settings,
            ctx.seat.seat_mass,
            len,
        )?))
    };
    let horizon_points = (settings.horizon / settings.prediction_step).round() as usize + 1;
    match name {
        "lqr-clipped" | "lqr-preview-clipped" => {
            let preview = if name == "lqr-clipped" {
                0.0
            } else {
                settings.lqr_preview
            };
            let forecast = if preview > 0.0 {
                Some(causal(
                    (preview / settings.prediction_step).round() as usize
                )?)
            } else {
                None
            };
            Ok(Box::new(Lqr::new(
                lqr_setup(name, &ctx.seat, settings, preview),
                forecast,
            )))
        }
        "mpc" => Ok(Box::new(Mpc::new(
            mpc_setup(name, &ctx.seat, settings),
            causal(horizon_points)?,
        ))),
        "mpc-oracle" => {
            let (record_step, values) = ctx.true_floor.clone().ok_or_else(|| {
                SimulationError::Input(
                    "mpc-oracle needs the true floor motion (ControlContext::true_floor)".into(),
                )
            })?;
            let oracle = RecordedFloor {
                record_step,
                values,
                step: settings.prediction_step,
            };
            Ok(Box::new(Mpc::new(
                mpc_setup(name, &ctx.seat, settings),
                Box::new(oracle),
            )))
        }
        other => Err(SimulationError::Input(format!(
            "unknown controller '{other}' (this constructor builds {})",
            CONTROLLER_NAMES.join(", ")
        ))),
    }
}

/// The seat a controller is designed for: the part of a [`ControlContext`] that a test rig
/// without a vehicle (`study seat-test`) also has, so that it builds the same controllers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeatDesign {
    /// Seat + driver mass m, kg.
    pub seat_mass: f64,
    /// Stiffness bounds, N/m.
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds, N·s/m.
    pub damping_bounds: (f64, f64),
    /// The nominal seat (LQR's stiffness, MPC's seat before its first command).
    pub nominal: SeatCommand,
    /// End-stop free travel, m.
    pub travel: f64,
    /// Control period T_c, s.
    pub control_period: f64,
    /// Actuator time constant τ, s.
    pub actuator_lag: f64,
    /// The criterion the MPC's weights fit.
    pub criterion: CriterionKind,
}

/// The clipped LQR's setup called `name` for `seat` with `preview` seconds of preview (0:
/// none; designed at T_c then, at the forecast's step Δ with a preview).
pub fn lqr_setup(name: &str, ctx: &SeatDesign, s: &ControlSettings, preview: f64) -> LqrSetup {
    LqrSetup {
        name: name.into(),
        mass: ctx.seat_mass,
        bounds: [ctx.stiffness_bounds, ctx.damping_bounds],
        nominal: [ctx.nominal.stiffness, ctx.nominal.damping],
        step: if preview > 0.0 {
            s.prediction_step
        } else {
            ctx.control_period
        },
        travel_frequency: s.lqr_travel_frequency,
        velocity_frequency: s.lqr_velocity_frequency,
        floor_velocity_time: s.lqr_floor_velocity_time,
        preview,
        stiffness: if s.lqr_switched_stiffness {
            StiffnessMode::Switched
        } else {
            StiffnessMode::Nominal
        },
    }
}

/// The MPC's setup called `name` for `seat` (its cost fitted to `seat.criterion`; the travel
/// bound the end stops' free travel less `s.travel_margin`).
pub fn mpc_setup(name: &str, ctx: &SeatDesign, s: &ControlSettings) -> MpcSetup {
    MpcSetup {
        name: name.into(),
        mass: ctx.seat_mass,
        bounds: [ctx.stiffness_bounds, ctx.damping_bounds],
        nominal: [ctx.nominal.stiffness, ctx.nominal.damping],
        travel: ctx.travel - s.travel_margin,
        period: ctx.control_period,
        lag: ctx.actuator_lag,
        criterion: ctx.criterion,
        cost: MpcCost::FitCriterion,
        horizon: s.horizon,
        fine_blocks: s.fine_blocks,
        coarse_block_steps: s.coarse_block_steps,
        mean_square_weight: s.mean_square_weight,
        peak_row_fraction: s.peak_row_fraction,
        lobes: s.lobes,
        weight_floor: s.weight_floor,
        terminal_time: s.terminal_time,
        regularisation: s.regularisation,
        tolerance: s.qp_tolerance,
        max_iterations: s.qp_max_iterations,
        trust_radius: s.trust_radius,
    }
}
