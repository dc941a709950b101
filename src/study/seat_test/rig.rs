//! The seat alone on a vertical shaker (docs/design.md#16-what-seat-laboratories-measure): the
//! 1-DOF seat and driver, level-controlled to mid-travel, on a prescribed floor acceleration
//! a_f(t), its suspension set by a [`Controller`] and limited by its [`EndStops`]:
//!
//!   m z̈ = −c z − d ż + F_stop(z) − m a_f,   a_seat = a_f + z̈
//!
//! (z the travel from mid-travel; the preload cancels gravity). Classical RK4 with step 2·h on a
//! floor record of step h (the odd samples are the half steps); the controller is called every
//! `control_every` steps (t_k = k·T_c) with the sensors' values at t_k, and its command,
//! clipped to the bounds, is held until the next call and realised through the first-order
//! actuator lag τ ṡ = u − s of the control study (docs/control.md#the-sampled-interface),
//! solved exactly at every stage time (τ = 0: realised at once). The seat starts realised at
//! [`Rig::initial`].

use std::f64::consts::PI;

use nalgebra::Complex;

use super::spectra::FloorMotion;
use crate::simulation::controller::{Controller, EndStops, Measurement, SeatCommand};

/// The rig's seat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rig {
    /// Suspended mass m (seat frame + driver), kg.
    pub mass: f64,
    /// Stiffness bounds (c_min, c_max), N/m.
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds (d_min, d_max), N·s/m.
    pub damping_bounds: (f64, f64),
    /// The end stops.
    pub end_stops: EndStops,
    /// Rig steps between two controller calls (≥ 1).
    pub control_every: usize,
    /// Actuator time constant τ, s (0: no lag).
    pub actuator_lag: f64,
    /// The seat realised at t = 0 (the nominal seat).
    pub initial: SeatCommand,
}

/// One rig run, one value per rig step (2·h) from t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct RigRun {
    /// Rig step, s.
    pub step: f64,
    /// Floor acceleration a_f, m/s².
    pub floor: Vec<f64>,
    /// Seat acceleration a_f + z̈, m/s².
    pub seat: Vec<f64>,
    /// Travel z, m.
    pub travel: Vec<f64>,
    /// Rig steps at which the seat entered an end stop (|z| crossing the free travel outwards).
    pub end_stop_entries: Vec<usize>,
}

impl Rig {
    /// z̈ for the command `cmd`, floor acceleration `a_f` and state (z, ż).
    fn acceleration(&self, cmd: SeatCommand, a_f: f64, s: [f64; 2]) -> f64 {
        let force = -cmd.stiffness * s[0] - cmd.damping * s[1] + self.end_stops.force(s[0]);
        force / self.mass - a_f
    }

    /// The command clipped to the bounds.
    fn clip(&self, cmd: SeatCommand) -> SeatCommand {
        SeatCommand {
            stiffness: cmd
                .stiffness
                .clamp(self.stiffness_bounds.0, self.stiffness_bounds.1),
            damping: cmd
                .damping
                .clamp(self.damping_bounds.0, self.damping_bounds.1),
        }
    }

    /// Runs `controller` on `floor` from rest at mid-travel.
    pub fn run(&self, floor: &FloorMotion, controller: &mut dyn Controller) -> RigRun {
        controller.reset();
        let (a, v) = (&floor.acceleration, &floor.velocity);
        let steps = (a.len().saturating_sub(1)) / 2;
        let h = 2.0 * floor.step;
        let mut run = RigRun {
            step: h,
            floor: Vec::with_capacity(steps + 1),
            seat: Vec::with_capacity(steps + 1),
            travel: Vec::with_capacity(steps + 1),
            // An entry needs a step outside after one inside: at most one per two steps.
            end_stop_entries: Vec::with_capacity(steps / 2 + 1),
        };
        let mut s = [0.0, 0.0];
        let mut realised = self.initial;
        let mut cmd = realised;
        let decay = |frac: f64| {
            if self.actuator_lag > 0.0 {
                (-frac * h / self.actuator_lag).exp()
            } else {
                0.0
            }
        };
        let (half, whole) = (decay(0.5), decay(1.0));
        let toward = |from: SeatCommand, to: SeatCommand, d: f64| SeatCommand {
            stiffness: to.stiffness + (from.stiffness - to.stiffness) * d,
            damping: to.damping + (from.damping - to.damping) * d,
        };
        let mut outside = false;
        for k in 0..=steps {
            let i = 2 * k;
            if k % self.control_every.max(1) == 0 {
                let m = Measurement {
                    time: k as f64 * h,
                    speed: 0.0,
                    travel: s[0],
                    relative_velocity: s[1],
                    seat_velocity: v[i] + s[1],
                    // At t_k⁻: the realised seat before the new command acts.
                    seat_acceleration: a[i] + self.acceleration(realised, a[i], s),
                    floor_acceleration: a[i],
                    preview: &[],
                    preview_spacing: 0.0,
                };
                cmd = self.clip(controller.command(&m));
                if self.actuator_lag <= 0.0 {
                    realised = cmd;
                }
            }
            let (c1, c2, c4) = (
                realised,
                toward(realised, cmd, half),
                toward(realised, cmd, whole),
            );
            let k1 = [s[1], self.acceleration(c1, a[i], s)];
            run.floor.push(a[i]);
            run.seat.push(a[i] + k1[1]);
            run.travel.push(s[0]);
            let now_outside = s[0].abs() > self.end_stops.travel;
            if now_outside && !outside {
                run.end_stop_entries.push(k);
            }
            outside = now_outside;
            if k == steps {
                break;
            }
            let stage = |s: [f64; 2], d: [f64; 2], f: f64| [s[0] + f * d[0], s[1] + f * d[1]];
            let s2 = stage(s, k1, 0.5 * h);
            let k2 = [s2[1], self.acceleration(c2, a[i + 1], s2)];
            let s3 = stage(s, k2, 0.5 * h);
            let k3 = [s3[1], self.acceleration(c2, a[i + 1], s3)];
            let s4 = stage(s, k3, h);
            let k4 = [s4[1], self.acceleration(c4, a[i + 2], s4)];
            for j in 0..2 {
                s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            realised = c4;
        }
        run
    }
}

/// The analytic transmissibility |a_seat/a_f| of a passive linear seat (mass `m`, stiffness
/// `c`, damping `d`) at `f` Hz: |(c + jωd) / (c − ω²m + jωd)|.
pub fn passive_transmissibility(m: f64, c: f64, d: f64, f: f64) -> f64 {
    let w = 2.0 * PI * f;
    (Complex::new(c, w * d) / Complex::new(c - w * w * m, w * d)).norm()
}
