//! The controllers on the rig by name: the laws of `control::laws`, and the control study's
//! `lqr-clipped`, `mpc` (its floor forecast from the measured floor alone) and the oracles
//! `mpc-oracle` and `lqr-preview-oracle` (handed the rig's drive signal: upper bounds, not
//! causal controllers), as docs/seat-test.md#the-control-studys-controllers-on-the-rig says.

use crate::control::build::{lqr_setup, mpc_setup, SeatDesign};
use crate::control::floor::RecordedFloor;
use crate::control::laws::by_name;
use crate::control::lqr::Lqr;
use crate::control::measured_floor::{MeasuredFloor, MeasuredFloorSettings};
use crate::control::mpc::{Mpc, MpcCost};
use crate::error::SettingsError;
use crate::objective::CriterionKind;
use crate::simulation::controller::Controller;

use super::settings::{SeatTestSettings, RIG_LAWS};
use super::spectra::FloorMotion;

impl SeatTestSettings {
    /// The seat the control study's controllers are designed for, with driver `driver_kg`:
    /// the nominal seat (c₀, d₀), the bounds, the end stops' travel, T_c and τ of the rig.
    pub fn seat_design(&self, driver_kg: f64) -> SeatDesign {
        SeatDesign {
            seat_mass: self.seat_frame_mass_kg + driver_kg,
            stiffness_bounds: self.stiffness_bounds,
            damping_bounds: self.damping_bounds,
            nominal: self.nominal(),
            travel: self.end_stop_travel_m,
            control_period: self.control_period(),
            actuator_lag: self.actuator_lag_s,
            // Unused by the rig's mean-square MPC cost; Ω2 is the r.m.s.-like criterion.
            criterion: CriterionKind::Omega2,
        }
    }

    /// `mpc`'s causal forecast: the AR predictor on the measured floor samples.
    pub fn measured_floor(&self) -> MeasuredFloor {
        let period = self.control_period();
        MeasuredFloor::new(MeasuredFloorSettings {
            step: self.control.prediction_step,
            period,
            order: self.forecast_order,
            memory: self.forecast_memory_s,
            warmup: (self.forecast_warmup_s / period).round() as usize,
            correction_time: self.control.correction_time,
            horizon: self.control.horizon,
        })
    }

    /// The controller called `name` for driver `driver_kg`. `drive` is the rig's drive signal
    /// (the floor acceleration the shaker will play, from t = 0); only the oracles
    /// (`mpc-oracle`, `lqr-preview-oracle`) are handed it.
    pub fn controller(
        &self,
        name: &str,
        driver_kg: f64,
        drive: &FloorMotion,
    ) -> Result<Box<dyn Controller>, SettingsError> {
        let unknown = |why: String| SettingsError::new("controllers", name, why);
        if RIG_LAWS.contains(&name) {
            return by_name(name, &self.law_design()).map_err(unknown);
        }
        let seat = self.seat_design(driver_kg);
        let c = &self.control;
        let oracle = || RecordedFloor {
            record_step: drive.step,
            values: drive.acceleration.clone(),
            step: c.prediction_step,
        };
        let mpc = |name: &str| {
            let mut setup = mpc_setup(name, &seat, c);
            setup.cost = MpcCost::MeanSquare;
            setup
        };
        Ok(match name {
            "lqr-clipped" => Box::new(Lqr::new(lqr_setup(name, &seat, c, 0.0), None)),
            "lqr-preview-oracle" => Box::new(Lqr::new(
                lqr_setup(name, &seat, c, c.lqr_preview),
                Some(Box::new(oracle())),
            )),
            "mpc" => Box::new(Mpc::new(mpc(name), Box::new(self.measured_floor()))),
            "mpc-oracle" => Box::new(Mpc::new(mpc(name), Box::new(oracle()))),
            _ => return Err(unknown("unknown on the rig".into())),
        })
    }
}
