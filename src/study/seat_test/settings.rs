//! The seat test's settings: the seat, the rig's sampling and actuator, the controllers run
//! and their design, the signals (docs/seat-test.md#study-seat-test).

use crate::control::build::ControlSettings;
use crate::control::laws::{by_name, LawDesign};
use crate::error::SettingsError;
use crate::simulation::controller::{Controller, EndStops, SeatCommand};

use super::rig::Rig;
use super::spectra::TestClass;

/// The laws of `control::laws` the rig runs, in table order.
pub const RIG_LAWS: [&str; 4] = ["passive", "skyhook", "groundhook", "hybrid"];

/// Every controller the rig runs by default, in table order: the laws, then the control
/// study's (`lqr-clipped`; `mpc` with the forecast from the measured floor alone;
/// `mpc-oracle` and `lqr-preview-oracle`, handed the rig's drive signal: upper bounds).
pub const RIG_CONTROLLERS: [&str; 8] = [
    "passive",
    "skyhook",
    "groundhook",
    "hybrid",
    "lqr-clipped",
    "mpc",
    "mpc-oracle",
    "lqr-preview-oracle",
];

/// The controllers that read the rig's drive signal ahead (not causal: upper bounds).
pub const ORACLES: [&str; 2] = ["mpc-oracle", "lqr-preview-oracle"];

/// The controllers whose compute sets the run's length (the receding-horizon MPCs).
pub const RECEDING_HORIZON: [&str; 2] = ["mpc", "mpc-oracle"];

/// Settings of the seat test (defaults: the built-in vehicle's seat, ISO 7096's two operators).
#[derive(Clone, Debug, PartialEq)]
pub struct SeatTestSettings {
    /// Driver masses, kg (default [55, 98]: ISO 7096's light 52–55 kg and heavy 98–103 kg operators).
    pub driver_masses_kg: Vec<f64>,
    /// Mass of the seat's suspended frame, kg (default 25, the built-in vehicle's seat).
    pub seat_frame_mass_kg: f64,
    /// Passive stiffness c₀, N/m (default 9e4, the reference seat).
    pub stiffness: f64,
    /// Passive damping d₀, N·s/m (default 1500, the reference seat).
    pub damping: f64,
    /// Stiffness bounds, N/m (default (1e4, 1.5e5), the decision variables').
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds, N·s/m (default (10, 4000), the decision variables').
    pub damping_bounds: (f64, f64),
    /// Skyhook gain g_sky, N·s/m (default 2000).
    pub sky_gain: f64,
    /// Groundhook gain g_ground, N·s/m (default 1000).
    pub ground_gain: f64,
    /// Hybrid gains (g_sky, g_ground), N·s/m (default (2000, 1000)).
    pub hybrid_gains: (f64, f64),
    /// Free travel either side of mid-travel, m (default 0.075, the robustness study's).
    pub end_stop_travel_m: f64,
    /// End-stop linear stiffness, N/m (default 2e5).
    pub end_stop_stiffness: f64,
    /// End-stop cubic stiffness, N/m³ (default 1e9).
    pub end_stop_progressive: f64,
    /// Rig step, s (default 0.0025; the floor is sampled at half of it; the recorded roads are
    /// resampled to it).
    pub step_s: f64,
    /// Rig steps between controller calls (default 2: T_c = 5 ms, the control study's).
    pub control_every: usize,
    /// Actuator time constant τ, s (default 0.01, the control study's; 0: no lag).
    pub actuator_lag_s: f64,
    /// The controllers run, by name ([`RIG_CONTROLLERS`], the default, in table order).
    pub controllers: Vec<String>,
    /// The control study's controller settings (horizon, prediction step, weights, the
    /// travel margin; default `ControlSettings::default()`).
    pub control: ControlSettings,
    /// Order p of `mpc`'s autoregressive floor forecast (default 16; 0: the present
    /// measurement decaying as e^{−t/τ_c} alone).
    pub forecast_order: usize,
    /// Memory of the forecast's online fit, s (default 10).
    pub forecast_memory_s: f64,
    /// Measured time before the forecast's fit is used, s (default 1).
    pub forecast_warmup_s: f64,
    /// Rig steps per period of the signals the receding-horizon MPCs run on
    /// ([`RECEDING_HORIZON`]; ~100 µs a call, ~10³ times the laws'); None: `period_steps`
    /// (default 8192: 20.5 s periods, lines 0.049 Hz apart, so that the default run stays
    /// under 5 min on two cores).
    pub mpc_period_steps: Option<usize>,
    /// Rig steps in one period of the periodic test signal (default 16384: 41 s, lines
    /// 0.024 Hz apart).
    pub period_steps: usize,
    /// Periods analysed after one period of warm-up (default 2).
    pub periods: usize,
    /// Highest line of the test signals, Hz (default 40).
    pub f_max_hz: f64,
    /// Seed of the signals' phases (default 1).
    pub seed: u64,
    /// The classes run (default all sixteen, then the broadband transmissibility input).
    pub classes: Vec<TestClass>,
    /// Whether the recorded road floor motions run too (default true).
    pub roads: bool,
    /// Only the smooth bump among the roads (default false; `--quick` sets it).
    pub quick_roads: bool,
    /// Length of the ISO 8608 road, m (default 250).
    pub road_length_m: f64,
    /// Class whose transmissibility curves the figure draws (default broadband).
    pub figure_class: TestClass,
}

impl Default for SeatTestSettings {
    fn default() -> Self {
        Self {
            driver_masses_kg: vec![55.0, 98.0],
            seat_frame_mass_kg: 25.0,
            stiffness: 9.0e4,
            damping: 1500.0,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
            sky_gain: 2000.0,
            ground_gain: 1000.0,
            hybrid_gains: (2000.0, 1000.0),
            end_stop_travel_m: 0.075,
            end_stop_stiffness: 2e5,
            end_stop_progressive: 1e9,
            step_s: 0.0025,
            control_every: 2,
            actuator_lag_s: 0.01,
            controllers: RIG_CONTROLLERS.iter().map(|c| c.to_string()).collect(),
            control: ControlSettings::default(),
            forecast_order: 16,
            forecast_memory_s: 10.0,
            forecast_warmup_s: 1.0,
            mpc_period_steps: Some(8192),
            period_steps: 16384,
            periods: 2,
            f_max_hz: 40.0,
            seed: 1,
            classes: TestClass::ALL
                .into_iter()
                .chain([TestClass::Broadband])
                .collect(),
            roads: true,
            quick_roads: false,
            road_length_m: 250.0,
            figure_class: TestClass::Broadband,
        }
    }
}

impl SeatTestSettings {
    /// The settings `--quick` runs: periods of 4096 steps (10.2 s; the MPCs' 512, 1.28 s), one
    /// analysed, the smooth bump.
    pub fn quick() -> Self {
        Self {
            period_steps: 4096,
            mpc_period_steps: Some(512),
            periods: 1,
            quick_roads: true,
            ..Self::default()
        }
    }

    /// The control period T_c, s.
    pub fn control_period(&self) -> f64 {
        self.control_every as f64 * self.step_s
    }

    /// Rig steps per period for `controller`'s runs.
    pub fn period_steps_for(&self, controller: &str) -> usize {
        match self.mpc_period_steps {
            Some(n) if RECEDING_HORIZON.contains(&controller) => n,
            _ => self.period_steps,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> std::result::Result<(), SettingsError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SettingsError::new(name, v, "must be finite and > 0"))
            }
        };
        if self.driver_masses_kg.is_empty() {
            return Err(SettingsError::new(
                "driver_masses_kg",
                "[]",
                "needs at least one mass",
            ));
        }
        for &m in &self.driver_masses_kg {
            positive("driver_masses_kg", m)?;
        }
        positive("stiffness", self.stiffness)?;
        positive("damping", self.damping)?;
        positive("end_stop_travel_m", self.end_stop_travel_m)?;
        positive("step_s", self.step_s)?;
        positive("f_max_hz", self.f_max_hz)?;
        positive("forecast_memory_s", self.forecast_memory_s)?;
        if !(self.actuator_lag_s >= 0.0 && self.actuator_lag_s.is_finite()) {
            return Err(SettingsError::new(
                "actuator_lag_s",
                self.actuator_lag_s,
                "must be finite and ≥ 0",
            ));
        }
        if self.f_max_hz >= 0.25 / self.step_s {
            return Err(SettingsError::new(
                "f_max_hz",
                self.f_max_hz,
                "must be below a quarter of the rig's sample rate",
            ));
        }
        for n in [Some(self.period_steps), self.mpc_period_steps]
            .into_iter()
            .flatten()
        {
            if n < 64 || !n.is_power_of_two() {
                return Err(SettingsError::new(
                    "period_steps / mpc_period_steps",
                    n,
                    "must be a power of two ≥ 64",
                ));
            }
        }
        if self.periods == 0 || self.control_every == 0 {
            return Err(SettingsError::new(
                "periods",
                self.periods,
                "periods and control_every must be ≥ 1",
            ));
        }
        if let Some(bad) = self
            .controllers
            .iter()
            .find(|c| !RIG_CONTROLLERS.contains(&c.as_str()))
        {
            return Err(SettingsError::new(
                "controllers",
                bad,
                "unknown on the rig (expected passive, skyhook, groundhook, hybrid, \
                 lqr-clipped, mpc, mpc-oracle, lqr-preview-oracle)",
            ));
        }
        self.control.validate()
    }

    /// The rig for driver mass `driver_kg`.
    pub fn rig(&self, driver_kg: f64) -> Rig {
        Rig {
            mass: self.seat_frame_mass_kg + driver_kg,
            stiffness_bounds: self.stiffness_bounds,
            damping_bounds: self.damping_bounds,
            end_stops: EndStops {
                travel: self.end_stop_travel_m,
                stiffness: self.end_stop_stiffness,
                progressive_stiffness: self.end_stop_progressive,
            },
            control_every: self.control_every,
            actuator_lag: self.actuator_lag_s,
            initial: self.nominal(),
        }
    }

    /// The nominal seat (c₀, d₀).
    pub fn nominal(&self) -> SeatCommand {
        SeatCommand {
            stiffness: self.stiffness,
            damping: self.damping,
        }
    }

    /// The laws of `control::laws` on the rig ([`RIG_LAWS`]), built by `by_name`: passive,
    /// skyhook, groundhook, hybrid (the time and distance schedules need a bump's timing,
    /// which a shaker has not). The control study's controllers: [`Self::controller`].
    pub fn controllers(&self) -> Vec<Box<dyn Controller>> {
        RIG_LAWS
            .iter()
            .map(|name| by_name(name, &self.law_design()).expect("the rig's laws need no schedule"))
            .collect()
    }

    /// The design of the laws: the nominal seat and the gains.
    pub fn law_design(&self) -> LawDesign {
        LawDesign {
            passive: self.nominal(),
            schedule: None,
            design_arrival: 0.0,
            design_speed: 0.0,
            skyhook: self.sky_gain,
            groundhook: self.ground_gain,
            hybrid: self.hybrid_gains,
            damping_bounds: self.damping_bounds,
        }
    }
}
