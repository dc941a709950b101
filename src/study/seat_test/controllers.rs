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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::controller::{Measurement, SeatCommand};
    use crate::study::seat_test::class_floor;
    use crate::study::seat_test::settings::ORACLES;
    use crate::study::seat_test::spectra::TestClass;

    /// Delegates to `inner` and records (t, command) of every call.
    struct Recording {
        inner: Box<dyn Controller>,
        commands: Vec<(f64, SeatCommand)>,
    }

    impl Controller for Recording {
        fn name(&self) -> &str {
            self.inner.name()
        }
        fn reset(&mut self) {
            self.inner.reset();
            self.commands.clear();
        }
        fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
            let c = self.inner.command(m);
            self.commands.push((m.time, c));
            c
        }
    }

    /// `drive` up to `t_change`, then 10 times it (the velocity integrated again).
    fn changed_after(drive: &FloorMotion, t_change: f64) -> FloorMotion {
        let mut out = drive.clone();
        let from = (t_change / drive.step).round() as usize + 1;
        for j in from..out.acceleration.len() {
            out.acceleration[j] *= 10.0;
            out.velocity[j] = out.velocity[j - 1]
                + 0.5 * drive.step * (out.acceleration[j - 1] + out.acceleration[j]);
        }
        out
    }

    /// The commands of `name` on the rig (driver 98 kg) over `drive`, handed `drive`.
    fn commands(s: &SeatTestSettings, name: &str, drive: &FloorMotion) -> Vec<(f64, SeatCommand)> {
        let mut c = Recording {
            inner: s.controller(name, 98.0, drive).unwrap(),
            commands: Vec::new(),
        };
        s.rig(98.0).run(drive, &mut c);
        c.commands
    }

    /// The causal `mpc` never reads the drive ahead: two drives equal up to t = 2 s (its
    /// forecast fitted past its 1 s warm-up) and ten times apart after it give identical
    /// commands up to 2 s, each handed its own drive; the oracles, handed the same drives,
    /// command differently before 2 s (so the comparison can see a forecast that reads ahead).
    #[test]
    fn causal_mpc_never_sees_the_drive_ahead() {
        let s = SeatTestSettings {
            periods: 1,
            ..SeatTestSettings::default()
        };
        let a = class_floor(&s, TestClass::Broadband, 512);
        let t_change = 2.0;
        let b = changed_after(&a, t_change);
        assert_ne!(a.acceleration, b.acceleration);
        for name in ["mpc", "lqr-clipped", "mpc-oracle", "lqr-preview-oracle"] {
            let (ca, cb) = (commands(&s, name, &a), commands(&s, name, &b));
            let before = |c: &[(f64, SeatCommand)]| -> Vec<(f64, SeatCommand)> {
                c.iter()
                    .copied()
                    .filter(|(t, _)| *t <= t_change + 1e-9)
                    .collect()
            };
            let (pa, pb) = (before(&ca), before(&cb));
            assert_eq!(pa.len(), 401, "{name}");
            if ORACLES.contains(&name) {
                assert_ne!(pa, pb, "{name} reads the drive ahead");
            } else {
                assert_eq!(pa, pb, "{name} must not read the drive ahead");
                assert_ne!(ca, cb, "{name}: the change is seen once measured");
            }
        }
    }
}
